"""The strain along a crawling skin from the bar-and-hinge tube run (``kiriskin crawl --strain tube``).

The reduced crawl's default strain is uniform: every section at the tube's mean strain. A real tube
opens unevenly — the cells near the caps, held by the uncut end strips, open less than those in the
middle, and a snapping tube opens cell by cell. :func:`tube_strain` runs the 5 × 4 tube of the design
between its caps to the stroke (:func:`kiriskin.sim.analysis.run_tube`, displacement control with
jumps past limit points, as :func:`kiriskin.friction.tube.predict_tube` opens it) and reads, at
every increment, the axial position of each ring of panels (the mean of its panels' centroids;
in the mechanism the panel centres follow the lattice, so their spacing stretches with the
cells' εx). The skin's material coordinate runs over the panels, ``X = 0`` at the rear edge of the
first ring to ``X = L = 2 n_axial Lx`` at the front edge of the last; the edges follow the caps (the
uncut end strips taken as rigid). Between these knots the skin's position is linear in ``X``, so a
section's strain is its stretch over its length, and the opening of a section is its cells' θ at
that strain (strains outside ``[0, εx*]`` clipped for the friction's opening). At a stroke fraction
between two increments of the run the knots' positions are interpolated linearly; the contraction
retraces the opening (no hysteresis of the snaps).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from kiriskin.design import Design
from kiriskin.errors import AnalysisError
from kiriskin.locomotion import table as T


@dataclass(frozen=True)
class TubeStrain:
    """The tube's knots: material ``X`` (K,) mm from the rear panel edge, their positions ``x``
    (n_increments, K) at the cap displacements ``opening`` (n_increments,) of the run, and the
    run's wall time ``seconds``. ``self(u, X)``: section strains at the stroke fraction ``u`` of
    ``stroke_mm`` for sections between the nodes ``X`` (their centres' neighbours are the midpoints)."""

    design: Design
    stroke_mm: float
    knots: np.ndarray
    x: np.ndarray
    opening: np.ndarray
    seconds: float

    @property
    def length_mm(self) -> float:
        return float(self.knots[-1] - self.knots[0])

    def positions(self, u: float) -> np.ndarray:
        """Knot positions at the stroke fraction ``u`` (linear between the run's increments)."""
        d = float(u) * self.stroke_mm
        return np.array([np.interp(d, self.opening, self.x[:, k]) for k in range(self.x.shape[1])])

    def __call__(self, u, centres):
        """Strains of the sections centred at ``centres`` (equal sections of the body, mm)."""
        c = np.asarray(centres, float)
        half = 0.5 * (c[1] - c[0]) if len(c) > 1 else 0.5 * self.length_mm
        xs = self.positions(u)
        lo, hi = c - half, c + half
        return (np.interp(hi, self.knots, xs) - np.interp(lo, self.knots, xs)) / (hi - lo) - 1.0


def tube_strain(design: Design, stroke_mm: float, *, n_axial: int = T.N_AXIAL, n_circ: int = T.N_CIRC,
                preset=None) -> TubeStrain:
    """Open the design's tube by ``stroke_mm`` and tabulate its panels' rings (module docstring)."""
    from kiriskin.friction.params import SKIN_PRESET
    from kiriskin.sim.analysis import run_tube
    from kiriskin.sim.stepping import Stepping
    from kiriskin.specimen import Tube

    T.require_mechanism(design)
    preset = SKIN_PRESET if preset is None else preset
    start = time.perf_counter()
    r = run_tube(design, Tube(n_axial=n_axial, n_circ=n_circ), preset=preset,
                 stepping=Stepping(increments=max(10, int(math.ceil(2 * stroke_mm))), snap=True),
                 displacement=float(stroke_mm))
    seconds = time.perf_counter() - start
    lam = np.asarray(r.path.lam, float)
    if not r.path.completed or lam[-1] < stroke_mm * (1 - 1e-9):
        raise AnalysisError(f"the tube of {design.label()} opened to {lam[-1]:.4g} of {stroke_mm:.4g} mm only "
                            f"({r.path.message}): no tube strain for --strain tube")
    km = r.km
    n = km.model.n_nodes
    X0 = np.asarray(km.model.nodes, float)
    oc = np.asarray(km.octagons)
    cx0 = X0[oc].mean(axis=1)[:, 0]
    rows, inv = np.unique(np.round(cx0, 9), return_inverse=True)
    counts = np.bincount(inv)
    pitch = float(np.median(np.diff(rows)))
    cap0, cap1 = km.ref_nodes[0], km.ref_nodes[1]
    edge0, edge1 = rows[0] - 0.5 * pitch, rows[-1] + 0.5 * pitch  # the outer edges of the end panels
    z = np.array([np.asarray(zz[: 3 * n], float).reshape(n, 3)[:, 0] for zz in r.path.z])  # (inc, n) x-dof
    cx = (X0[:, 0][None, :] + z)[:, oc].mean(axis=2)  # (inc, panels)
    ring = np.stack([np.bincount(inv, weights=row, minlength=len(rows)) / counts for row in cx])
    front = X0[cap1, 0] + z[:, cap1] - (X0[cap1, 0] - edge1)
    rear = X0[cap0, 0] + z[:, cap0] + (edge0 - X0[cap0, 0])
    knots = np.concatenate([[edge0], rows, [edge1]]) - edge0
    x = np.column_stack([rear, ring, front]) - edge0
    return TubeStrain(design, float(stroke_mm), knots, x, lam, seconds)
