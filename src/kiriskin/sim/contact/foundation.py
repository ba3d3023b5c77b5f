"""A compliant foundation under a rigid counter-surface: the Winkler layer (the paper's foam).

A Winkler layer of thickness ``t`` and modulus ``E`` (a bed of independent springs) carries a
normal pressure ``E · δ / t`` at a penetration ``δ``. Lumped on the contact nodes with tributary
areas ``A_i`` it is a node-to-surface penalty of stiffness ``κ_i = E A_i / t`` (N/mm): the
penetration is then the foam's physical compression, not an error to be closed, so a foundation
is used with ``method="penalty"``.

>>> w = Winkler(thickness=10.0, modulus=0.05)
>>> float(w.stiffness(4.0))
0.02
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kiriskin.errors import bad_value


@dataclass(frozen=True)
class Winkler:
    """Winkler layer: ``thickness`` (mm) and ``modulus`` (MPa = N/mm²)."""

    thickness: float
    modulus: float

    def __post_init__(self) -> None:
        for key in ("thickness", "modulus"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise bad_value(key, f"{key} > 0", v)

    def stiffness(self, area) -> np.ndarray:
        """Normal stiffness per node ``E A / t`` (N/mm) of tributary areas ``area`` (mm²)."""
        return self.modulus * np.asarray(area, dtype=float) / self.thickness

    def pressure(self, penetration) -> np.ndarray:
        """Normal pressure ``E ⟨δ⟩ / t`` (MPa) at penetrations ``δ`` (mm)."""
        return self.modulus * np.maximum(np.asarray(penetration, dtype=float), 0.0) / self.thickness


def tributary_area(model) -> np.ndarray:
    """Tributary area (mm²) of every node: each panel's area shared equally by its vertices.

    Raises when the model has no panels (give ``Contact(area=...)`` then).
    """
    from kiriskin.errors import AnalysisError
    if not model.panels:
        raise AnalysisError("Contact.area is needed for a Winkler foundation on a model without panels")
    area = np.zeros(model.n_nodes)
    sizes = np.array([len(p) for p in model.panels])
    for k in np.unique(sizes):  # the panels of k vertices at once (the fan of _polygon_area_centroid)
        idx = np.array([p for p, n in zip(model.panels, sizes) if n == k], np.int64)
        P = model.nodes[idx]
        a = P - P.mean(axis=1, keepdims=True)
        cr = np.cross(a, np.roll(a, -1, axis=1))
        nvec = cr.sum(axis=1)
        unit = nvec / np.linalg.norm(nvec, axis=1, keepdims=True)
        A = np.abs(0.5 * np.einsum("pvi,pi->p", cr, unit))
        np.add.at(area, idx.ravel(), np.repeat(A / k, k))
    return area
