"""Boundary conditions and the map from unknowns to all degrees of freedom.

The extended dof vector is ``z = [u (3N), ε (macro strains of a periodic cell)]``.
Every boundary condition is a small frozen object; :func:`dof_map` turns a tuple of
them into the linear map ``z = T q + λ g`` (``q`` the unknowns, ``λ`` the load factor)
and the load pattern ``F`` (external force per unit ``λ``, in ``z`` space).

* :class:`Support` — ``u = 0`` on node dofs.
* :class:`Prescribed` — ``u = λ · value`` (displacement control).
* :class:`NodalLoad` — force ``λ · value`` (load control).
* :class:`RigidTie` — nodes follow a reference node's translation (a rigid cap whose
  rotation is locked, as a gripped end cap is).
* :class:`LinearTie` — a node's dofs are a linear combination of other nodes' (``u = Σ c u_ref``: the
  caps of an actuator, ``u_mean ∓ u_stroke / 2``).
* :class:`Periodic` — node pairs on opposite boundaries of a cell:
  ``u_slave = u_master + H · (shift · lattice)``, ``H = [[εx, γ], [γ, εy]]`` in plane,
  equal out-of-plane displacement; the macro strains are extra unknowns (γ only with
  ``shear=True``).
* :class:`MacroStrain` — prescribe a macro strain ``ε = λ · value``.
* :class:`MacroLoad` — a resultant force ``λ · value`` across the cell, conjugate to
  ``ε`` (generalised force ``value · |a|``, ``a`` the lattice vector along it).

>>> import numpy as np
>>> dm = dof_map(2, (Support(np.array([0])), Prescribed(np.array([1]), "x", 0.5)))
>>> dm.n_free, dm.g[:6].tolist()
(2, [0.0, 0.0, 0.0, 0.5, 0.0, 0.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np
import scipy.sparse as sp

from kiriskin.errors import AnalysisError, bad_value

_AXES = {"x": 0, "y": 1, "z": 2}
MacroName = Literal["xx", "yy", "xy"]


def _nodes(v) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=np.int64))
    return a


def _dofs(s: str) -> tuple[int, ...]:
    if not s or any(c not in _AXES for c in s):
        raise bad_value("dofs", "a string of x, y, z", s)
    return tuple(_AXES[c] for c in s)


@dataclass(frozen=True)
class Support:
    nodes: np.ndarray
    dofs: str = "xyz"


@dataclass(frozen=True)
class Prescribed:
    nodes: np.ndarray
    dofs: str
    value: float | np.ndarray = 1.0


@dataclass(frozen=True)
class NodalLoad:
    nodes: np.ndarray
    dofs: str
    value: float | np.ndarray = 1.0


@dataclass(frozen=True)
class RigidTie:
    nodes: np.ndarray
    ref: int


@dataclass(frozen=True)
class LinearTie:
    """``u[node, d] = Σ c · u[ref, d]`` over ``terms = ((ref, c), ...)`` for each axis ``d`` of ``dofs``."""

    node: int
    terms: tuple
    dofs: str = "x"


@dataclass(frozen=True)
class Periodic:
    masters: np.ndarray
    slaves: np.ndarray
    shifts: np.ndarray  # (k, 2) integer lattice shifts from master to slave
    lattice: np.ndarray  # (2, 2) rows a1, a2 (reference)
    shear: bool = False

    @property
    def components(self) -> tuple[str, ...]:
        return ("xx", "yy", "xy") if self.shear else ("xx", "yy")


@dataclass(frozen=True)
class MacroStrain:
    component: MacroName
    value: float = 1.0


@dataclass(frozen=True)
class MacroLoad:
    component: MacroName
    value: float = 1.0


@dataclass(frozen=True)
class ConstraintMap:
    """``z = T q + λ g`` and load pattern ``F`` (see module docstring); ``λ`` the load factor.

    The mechanism's free-dof index is
    :class:`kiriskin.mechanism.assembly.FreeDofMap`.
    """

    n_nodes: int
    T: sp.csr_matrix
    g: np.ndarray
    F: np.ndarray
    macro: tuple[str, ...] = ()
    lattice: np.ndarray | None = field(default=None)

    @property
    def n_free(self) -> int:
        return self.T.shape[1]

    @property
    def n_z(self) -> int:
        return self.T.shape[0]

    @property
    def Tu(self) -> sp.csr_matrix:
        return self.T[: 3 * self.n_nodes]

    def expand(self, q: np.ndarray, lam: float) -> np.ndarray:
        return self.T @ q + lam * self.g

    def macro_index(self, name: str) -> int:
        return 3 * self.n_nodes + self.macro.index(name)


def dof_map(n_nodes: int, bcs: Sequence[object]) -> ConstraintMap:
    """Resolve boundary conditions into a :class:`ConstraintMap` (chains of ties/pairs allowed)."""
    periodic = [b for b in bcs if isinstance(b, Periodic)]
    if len(periodic) > 1:
        raise AnalysisError(f"at most one Periodic condition is allowed, got {len(periodic)}")
    macro = periodic[0].components if periodic else ()
    nu = 3 * n_nodes
    nz = nu + len(macro)
    fixed = np.zeros(nz, bool)
    g = np.zeros(nz)
    F = np.zeros(nz)
    slave: dict[int, list[tuple[int, float]]] = {}

    def check_nodes(name, nodes):
        if nodes.size and (nodes.min() < 0 or nodes.max() >= n_nodes):
            raise bad_value(name, f"node indices in [0, {n_nodes})", (int(nodes.min()), int(nodes.max())))

    def add_slave(d, rel, what):
        if d in slave or fixed[d]:
            raise AnalysisError(f"dof {d} (node {d // 3}, {'xyz'[d % 3] if d < nu else 'macro'}) is "
                                f"constrained twice (second: {what})")
        slave[d] = rel

    def macro_dof(name):
        if name not in macro:
            raise AnalysisError(f"macro strain {name!r} needs a Periodic condition with it; have {macro}")
        return nu + macro.index(name)

    for b in bcs:
        if isinstance(b, (Support, Prescribed, NodalLoad)):
            nodes = _nodes(b.nodes)
            check_nodes(type(b).__name__ + ".nodes", nodes)
            dofs = np.array(_dofs(b.dofs))
            idx = (3 * nodes[:, None] + dofs[None]).ravel()
            if isinstance(b, NodalLoad):
                np.add.at(F, idx, np.broadcast_to(np.asarray(b.value, float).reshape(-1, 1)
                                                  if np.ndim(b.value) else b.value, (len(nodes), len(dofs))).ravel())
                continue
            if np.any(fixed[idx]) or any(int(i) in slave for i in idx):
                raise AnalysisError(f"{type(b).__name__}: some dofs are already constrained "
                                    f"(nodes {sorted(set((idx[fixed[idx]] // 3).tolist()))[:5]})")
            fixed[idx] = True
            if isinstance(b, Prescribed):
                val = np.asarray(b.value, float)
                g[idx] = np.broadcast_to(val.reshape(-1, 1) if val.ndim else val, (len(nodes), len(dofs))).ravel()
        elif isinstance(b, RigidTie):
            nodes = _nodes(b.nodes)
            check_nodes("RigidTie.nodes", np.append(nodes, b.ref))
            for n in nodes:
                if n == b.ref:
                    continue
                for d in range(3):
                    add_slave(3 * int(n) + d, [(3 * int(b.ref) + d, 1.0)], "RigidTie")
        elif isinstance(b, LinearTie):
            refs = np.array([int(r) for r, _ in b.terms], np.int64)
            check_nodes("LinearTie nodes", np.append(refs, b.node))
            if int(b.node) in refs.tolist() or len(set(refs.tolist())) < len(refs) or not len(refs):
                raise bad_value("LinearTie", "a node and one or more other, different reference nodes",
                                (int(b.node), tuple(refs.tolist())))
            for d in _dofs(b.dofs):
                add_slave(3 * int(b.node) + d, [(3 * int(r) + d, float(c)) for r, c in b.terms], "LinearTie")
        elif isinstance(b, Periodic):
            ms, ss = _nodes(b.masters), _nodes(b.slaves)
            check_nodes("Periodic.masters", ms)
            check_nodes("Periodic.slaves", ss)
            off = np.asarray(b.shifts, float).reshape(-1, 2) @ np.asarray(b.lattice, float)
            if not (len(ms) == len(ss) == len(off)):
                raise AnalysisError(f"Periodic needs as many masters, slaves and shifts, got "
                                    f"{len(ms)}, {len(ss)}, {len(off)}")
            exx, eyy = nu, nu + 1
            for mnode, snode, (ax, ay) in zip(ms, ss, off):
                relx = [(3 * int(mnode), 1.0), (exx, ax)]
                rely = [(3 * int(mnode) + 1, 1.0), (eyy, ay)]
                if b.shear:
                    relx.append((nu + 2, ay))
                    rely.append((nu + 2, ax))
                add_slave(3 * int(snode), relx, "Periodic")
                add_slave(3 * int(snode) + 1, rely, "Periodic")
                add_slave(3 * int(snode) + 2, [(3 * int(mnode) + 2, 1.0)], "Periodic")
        elif isinstance(b, MacroStrain):
            d = macro_dof(b.component)
            if fixed[d]:
                raise AnalysisError(f"macro strain {b.component!r} prescribed twice")
            fixed[d] = True
            g[d] = b.value
        elif isinstance(b, MacroLoad):
            d = macro_dof(b.component)
            lat = np.asarray(periodic[0].lattice, float)
            length = np.linalg.norm(lat[0]) if b.component in ("xx", "xy") else np.linalg.norm(lat[1])
            F[d] += b.value * length
        else:
            raise AnalysisError(f"unknown boundary condition {b!r}")

    free = np.flatnonzero(~fixed & ~np.isin(np.arange(nz), np.fromiter(slave, int, len(slave))))
    col = -np.ones(nz, np.int64)
    col[free] = np.arange(len(free))
    memo: dict[int, tuple[dict[int, float], float]] = {}

    def resolve(d, depth=0):
        if d in memo:
            return memo[d]
        if depth > 64:
            raise AnalysisError(f"constraint cycle through dof {d} (node {d // 3})")
        if col[d] >= 0:
            out = ({int(col[d]): 1.0}, 0.0)
        elif fixed[d]:
            out = ({}, float(g[d]))
        else:
            row: dict[int, float] = {}
            gv = 0.0
            for m, c in slave[d]:
                r, gm = resolve(m, depth + 1)
                for k, v in r.items():
                    row[k] = row.get(k, 0.0) + c * v
                gv += c * gm
            out = (row, gv)
        memo[d] = out
        return out

    rows, cols, vals = [free], [np.arange(len(free))], [np.ones(len(free))]
    for d in slave:
        r, gv = resolve(d)
        g[d] = gv
        rows.append(np.full(len(r), d))
        cols.append(np.fromiter(r.keys(), np.int64, len(r)))
        vals.append(np.fromiter(r.values(), float, len(r)))
    T = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nz, len(free)))
    # loads applied to slave dofs act on their masters through T^T; loads on fixed dofs are reactions
    lat = np.asarray(periodic[0].lattice, float) if periodic else None
    return ConstraintMap(n_nodes, T, g, F, macro, lat)
