"""Multi-step driver with frictional contact: quasi-static Newton with step cutting, HHT-α steps.

A run is a list of :class:`Step`; each moves some node dofs by a total ``Δ`` (held in later steps)
and translates the rigid surface by ``surface_move``, in ``increments`` equal increments. The
loads and prescribed values of the boundary conditions (``bcs``: :mod:`kiriskin.sim.bc` objects)
are applied in the first step and held. ``z0`` is the nodal displacement at the start (an opened
tube): supports hold it, moves and prescribed values add to it, and where a tie's nodes had moved
apart in it they keep that distance (a rigid tie with an offset).

The history has one record per converged increment, and one more (with the same increment
number and its fractional time) for the last equilibrium reached by cut sub-increments before a
dynamic crossing: the peak force before a jump.

Quasi-static increments are solved by Newton from a linear predictor, with the contact state
(slip anchors, Uzawa multipliers) committed per converged increment. An increment fails when
Newton does not converge or when a node moves by more than the stepping's ``max_move`` in it (default
``JUMP_FRACTION`` median bar lengths): a smooth path passes that test once the increment is cut small enough, a jump (a snap or a
slip that releases stored energy, after which a quasi-static solve could land on any branch)
does not. A failed increment is cut in half up to ``max_cuts``
times; if it still fails it is crossed dynamically
(:class:`~kiriskin.sim.contact.dynamics.Crossing`) unless ``Inertia(crossing=None)``. A step with
``dynamic=True`` is integrated by HHT-α over ``duration`` seconds in ``increments`` time steps.

Every converged increment is recorded in a :class:`ContactHistory`. Tangential forces are those
the surface exerts on the body. A **slip event** is a fall of the total friction force ``|T|``
from a peak, over the increments while it keeps falling, during which nodes slip that were stuck
at some increment since the last trough (so the elastic unloading of a reversal, and the
fluctuations of a steady slide, are not events); it is reported at the peak's time when the drop
exceeds ``slip_drop`` N (default 1 % of the largest ``|T|`` of the run).
:func:`slip_events` applies the same test to any force signal (a driver's reaction: in dynamics
the friction force also carries the ringing of stuck nodes on their tangential penalty).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, fields, replace
from typing import Callable, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from kiriskin.errors import AnalysisError, bad_value
from kiriskin.sim import vec3
from kiriskin.sim.assembly import element_state, element_state_later
from kiriskin.sim.bc import Support
from kiriskin.sim.contact.dynamics import Crossing, Dynamics, lumped_mass
from kiriskin.sim.contact.law import MAX_UZAWA, Contact, ContactState, commit, respond, uzawa
from kiriskin.sim.contact.surfaces import Plane
from kiriskin.sim.equilibrium import Tolerances, converged_step, solver_floors
from kiriskin.sim.problem import Problem, SolverError
from kiriskin.sim.stepping import Stepping

log = logging.getLogger(__name__)

_AXIS = {"x": 0, "y": 1, "z": 2, 0: 0, 1: 1, 2: 2}
#: Largest nodal move of one Newton correction, in median bar lengths (a trust region).
MAX_MOVE: float = 0.25
#: Default largest nodal move of a quasi-static increment, in median bar lengths (see the module docstring).
JUMP_FRACTION: float = 0.05
#: Relative size (to ``max |z0|``) below which the part of ``z0`` the constraints cannot express is
#: round-off of the least-squares unknowns, not an offset the run keeps (:class:`_System`).
Z0_OFFSET_TOL: float = 1e-9
#: Tangential penalty factor of the frequency estimate of a dynamic crossing (friction let go).
FREE_SLIP: float = 1e-9
#: A node out of contact is let through the surface by at most this fraction of the largest move
#: in one Newton correction.
CONTACT_LANDING: float = 1e-3





@dataclass(frozen=True)
class Step:
    """One step of a run: ``move`` ``[(node, axis, Δ), ...]`` (axis 0/1/2 or "x"/"y"/"z", Δ in mm,
    the total of the step), ``surface_move`` ``(dx, dy, dz)`` of the rigid surface, ``increments``,
    ``dynamic`` (HHT-α over ``duration`` s, parameters ``dynamics``) or quasi-static (``duration``
    is then the step's pseudo-time, default 1)."""

    move: Sequence = ()
    surface_move: Sequence[float] = (0.0, 0.0, 0.0)
    increments: int = 10
    dynamic: bool = False
    duration: float | None = None
    dynamics: Dynamics = Dynamics()
    #: quasi-static: start Newton from the linear (stick) predictor; ``False`` starts from the last
    #: converged state — for a surface moved far in one increment into steady sliding, where the
    #: stick predictor would drag the contact nodes along with the surface
    predictor: bool = True

    def __post_init__(self) -> None:
        mv = []
        for i, entry in enumerate(self.move):
            try:
                node, axis, delta = entry
                node = int(node)
                axis = _AXIS[axis]
                delta = float(delta)
            except (TypeError, ValueError, KeyError):
                raise bad_value(f"move[{i}]", "(node, axis 0/1/2 or x/y/z, delta)", entry) from None
            if node < 0 or not np.isfinite(delta):
                raise bad_value(f"move[{i}]", "a node index >= 0 and a finite delta", entry)
            mv.append((node, axis, delta))
        object.__setattr__(self, "move", tuple(mv))
        sm = np.asarray(self.surface_move, float).reshape(-1)
        if sm.shape != (3,) or not np.all(np.isfinite(sm)):
            raise bad_value("surface_move", "three finite numbers", self.surface_move)
        object.__setattr__(self, "surface_move", tuple(sm.tolist()))
        if not (int(self.increments) == self.increments and self.increments >= 1):
            raise bad_value("increments", "an integer >= 1", self.increments)
        if self.dynamic and not (self.duration is not None and self.duration > 0):
            raise bad_value("duration", "duration > 0 (seconds) for a dynamic step", self.duration)
        if self.duration is not None and not self.duration > 0:
            raise bad_value("duration", "duration > 0", self.duration)


@dataclass
class ContactHistory:
    """Per converged increment (lists, arrays after :meth:`finish`): ``step``, ``increment``,
    ``time`` (pseudo-time of quasi-static steps: one per step; seconds in dynamic steps),
    ``z`` displacements, ``reactions`` (n, m): the forces the supports and drivers exert on the body
    at ``reaction_dofs`` (m, 2) ``[node, axis]`` (every
    supported or moved dof), ``normal_N`` total normal force on the surface, ``tangential_N``
    (n, 3) total friction force and ``surface_force`` (n, 3) total force (normal + friction) of
    the surface on the body, ``node_force`` (n, nc, 3) the force of the surface on each of the
    ``contact_nodes`` (nc,), ``sliding`` / ``in_contact`` node arrays, ``surface_offset`` (n, 3),
    ``max_penetration`` (mm), ``dissipation`` (cumulative friction work, N·mm), ``energy``
    (elastic, N·mm), ``kinetic`` (N·mm), ``iterations``, ``residuals`` (Newton residual norms of
    the last solve), ``dynamic`` (integrated by HHT-α or crossed dynamically), ``latched`` (contact
    points the increment's solves latched onto kinetic friction: :data:`LATCH_RESTICKS`), and
    ``slip_events`` ``[(time, force_drop_N, nodes)]``; ``dropped_blocks`` (blocks a batch gave
    up, see ``drop_after`` of :func:`run_steps`); ``completed``/``message``."""

    reaction_dofs: np.ndarray
    contact_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    step: list = field(default_factory=list)
    increment: list = field(default_factory=list)
    time: list = field(default_factory=list)
    z: list = field(default_factory=list)
    reactions: list = field(default_factory=list)
    normal_N: list = field(default_factory=list)
    tangential_N: list = field(default_factory=list)
    surface_force: list = field(default_factory=list)
    node_force: list = field(default_factory=list)
    sliding: list = field(default_factory=list)
    in_contact: list = field(default_factory=list)
    surface_offset: list = field(default_factory=list)
    max_penetration: list = field(default_factory=list)
    dissipation: list = field(default_factory=list)
    energy: list = field(default_factory=list)
    kinetic: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    residuals: list = field(default_factory=list)
    dynamic: list = field(default_factory=list)
    latched: list = field(default_factory=list)
    slip_events: list = field(default_factory=list)
    dropped_blocks: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    completed: bool = True
    message: str = ""

    @property
    def n(self) -> int:
        return len(self.step)

    def reaction(self, node: int, axis) -> np.ndarray:
        """Reaction history (n,) at one supported or moved dof."""
        ax = _AXIS[axis]
        hit = np.flatnonzero((self.reaction_dofs[:, 0] == node) & (self.reaction_dofs[:, 1] == ax))
        if not len(hit):
            raise bad_value("node, axis", "a supported or moved dof", (node, axis), AnalysisError)
        return np.asarray(self.reactions)[:, hit[0]]

    def finish(self, slip_drop: float | None) -> "ContactHistory":
        for key in ("step", "increment", "time", "z", "reactions", "normal_N", "tangential_N", "surface_force",
                    "node_force",
                    "surface_offset", "max_penetration", "dissipation", "energy", "kinetic", "iterations",
                    "dynamic", "latched"):
            setattr(self, key, np.asarray(getattr(self, key)))
        self.slip_events = slip_events(self.time, self.tangential_N, self.sliding, slip_drop, self.step)
        return self


#: A slip event's smallest force drop when none is given: this fraction of the largest force of the run.
SLIP_DROP_FRACTION: float = 0.01


def slip_threshold(force) -> float:
    """The default smallest drop (N) of a slip event in the force signal ``force`` (any shape; its
    magnitude): :data:`SLIP_DROP_FRACTION` of its largest value."""
    T = np.abs(np.asarray(force, float))
    return SLIP_DROP_FRACTION * float(T.max()) if T.size else 0.0


def slip_events(time, tangential, sliding, slip_drop: float | None = None, segment=None) -> list:
    """Slip events ``[(time, drop_N, nodes)]`` of a history: falls of the force ``|tangential|``
    (n, 3) — or of any force signal — from a peak, while nodes that were stuck since the last trough
    slip; ``time`` is the peak's, ``nodes`` those nodes (see the module docstring). ``segment`` (per
    record, e.g. the step): each run of equal segments is searched on its own, so no fall crosses a
    stroke's reversal (the elastic unloading there is not a slip, nor merged with the slip before it).

    >>> import numpy as np
    >>> T, sl = np.array([0.0, 1.0, 2.0, 2.0, 1.0, 0.0]), [[], [], [], [0], [], []]
    >>> [round(e[1], 3) for e in slip_events(np.arange(6.0), T, sl, 0.1)]
    [2.0]
    >>> slip_events(np.arange(6.0), T, sl, 0.1, segment=[1, 1, 1, 1, 2, 2])  # the fall is the reversal's
    []
    """
    F = np.asarray(tangential, float).reshape(len(time), -1)
    T = np.linalg.norm(F, axis=1) if F.shape[1] > 1 else np.abs(F[:, 0])
    thr = slip_threshold(T) if slip_drop is None else float(slip_drop)
    sliding = [np.asarray(s, np.int64) for s in sliding]
    if segment is None:
        bounds = [0, len(T)]
    else:
        seg = np.asarray(segment).reshape(-1)
        bounds = [0, *(np.flatnonzero(seg[1:] != seg[:-1]) + 1).tolist(), len(T)]
    events = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        events += _falls(time, T, sliding, thr, a, b)
    return events


def _falls(time, T, sliding, thr: float, a: int, b: int) -> list:
    """The slip events of :func:`slip_events` among the records ``a .. b-1``."""
    events = []
    trough = a
    i = a + 1
    while i < b:
        if T[i] < T[i - 1] and (i == a + 1 or T[i - 1] >= T[i - 2]):
            j = i
            while j + 1 < b and T[j + 1] < T[j]:
                j += 1
            slipped = np.unique(np.concatenate(sliding[i - 1:j + 1]))
            stuck = np.zeros(len(slipped), bool)  # stuck at some increment since the last trough
            for k in range(trough, i):
                stuck |= ~np.isin(slipped, sliding[k])
            drop = float(T[i - 1] - T[j])
            if stuck.any() and drop > thr:
                events.append((float(time[i - 1]), drop, slipped[stuck]))
            trough = j
            i = j + 1
            continue
        i += 1
    return events


@dataclass
class _Eval:
    """One evaluation; its tangent ``K`` and element tangents ``kb``, ``kh`` (``None`` without a
    tangent) are formed when first asked for (Newton never asks for a converged iterate's)."""

    q: np.ndarray
    z: np.ndarray
    R: np.ndarray
    tangent: Callable | None  # () -> (K, kb, kh), formed at the first call and kept
    contact: object
    f_int: np.ndarray
    f_c: np.ndarray
    energy: float
    scale: float
    unsymmetric: bool
    offset: np.ndarray
    latched: int = 0  # contact points the solve that ended here latched onto kinetic friction

    @property
    def K(self) -> sp.csc_matrix | None:
        return None if self.tangent is None else self.tangent()[0]

    @property
    def kb(self) -> np.ndarray | None:
        return None if self.tangent is None else self.tangent()[1]

    @property
    def kh(self) -> np.ndarray | None:
        return None if self.tangent is None else self.tangent()[2]


def _move_followers(n_nodes: int, bcs, moved: np.ndarray) -> sp.csc_matrix:
    """``S`` (n_z, len(moved)): how every dof follows the moved dofs — a step's move ``Δ`` (at the moved
    dofs) is ``S Δ`` in all dofs, so that the nodes tied to a moved reference (a
    :class:`~kiriskin.sim.bc.RigidTie`'s ``ref``, a periodic master, a :class:`~kiriskin.sim.bc.LinearTie`
    term) move with it. ``bcs`` are the conditions without the moved dofs' supports, in which the moved
    dofs are unknowns: ``S``'s column of a moved dof is its column of that map's ``T``."""
    from kiriskin.sim.bc import dof_map

    T = dof_map(n_nodes, bcs).T.tocsr()
    own = T[moved]
    count = np.diff(own.indptr)
    if np.any(count != 1):  # a dof tied to several others (a tie with more than one term)
        d = int(moved[np.flatnonzero(count != 1)[0]])
        raise bad_value("Step.move", "dofs that are not tied to others (a tied dof follows its references)",
                        f"node {d // 3} axis {'xyz'[d % 3]}")
    return sp.csc_matrix(T.tocsc()[:, own.indices])


class _System:
    """The problem with its moved dofs, the contact and the pieces of the evaluation."""

    def __init__(self, model, bcs, steps, contact: Contact | None, z0, blocks=None):
        self.model = model
        nu = 3 * model.n_nodes
        moved = sorted({3 * n + a for s in steps for n, a, _ in s.move})
        if moved and moved[-1] >= nu:
            raise bad_value("Step.move", f"node indices < {model.n_nodes}", moved[-1] // 3)
        moved_set = set(moved)
        kept = []
        for b in bcs:  # a supported dof that a step moves is moved instead
            if isinstance(b, Support) and moved_set:
                nodes = np.atleast_1d(np.asarray(b.nodes, np.int64))
                for c in b.dofs:
                    ax = _AXIS[c]
                    keep = nodes[[3 * int(n) + ax not in moved_set for n in nodes]]
                    if len(keep):
                        kept.append(Support(keep, c))
            else:
                kept.append(b)
        if moved:
            mv = np.array(moved)
            follow = _move_followers(model.n_nodes, kept, mv)
            for ax in range(3):
                sel = mv[mv % 3 == ax] // 3
                if len(sel):
                    kept.append(Support(sel, "xyz"[ax]))
        self.problem = Problem.build(model, kept)
        d = self.problem.dofs
        self.nu = nu
        self.T = d.T
        self.TT = sp.csr_matrix(d.T.T)
        self.Tu = sp.csr_matrix(d.Tu)
        self.g = d.g
        self.F = d.F
        self.moved = np.array(moved, dtype=np.int64)
        constrained = np.flatnonzero(np.diff(self.Tu.indptr) == 0)
        self.constrained = constrained
        # a move's followers: S (all dofs x moved dofs), and the part of it on dofs with unknowns of their
        # own, whose share of a moved reference's reaction is not reported at a constrained dof
        self.follow = follow if moved else None
        if moved:
            open_rows = np.r_[np.diff(self.Tu.indptr) > 0, np.zeros(d.n_z - nu, bool)]
            self.follow_open = sp.csr_matrix(sp.diags(open_rows.astype(float)) @ follow)
            self.moved_at = np.searchsorted(constrained, self.moved)
        z0 = np.zeros(nu) if z0 is None else np.asarray(z0, float).reshape(-1)
        if z0.shape != (nu,):
            raise bad_value("z0", f"a displacement vector of length 3 n_nodes = {nu}", z0.shape)
        self.z0 = z0
        # the unknowns of z0 (least squares through T: exact for supports, ties and periodic pairs)
        TtT = (self.Tu.T @ self.Tu).tocsc()
        self.q0 = spla.spsolve(TtT, self.Tu.T @ z0) if d.n_free else np.zeros(0)
        if d.n_free and not np.ndim(self.q0):
            self.q0 = np.atleast_1d(self.q0)
        self.zp0 = np.zeros(d.n_z)
        self.zp0[constrained] = z0[constrained]
        # what the ties cannot express stays a constant offset: a tie whose slave and reference had
        # moved apart in z0 (the caps of an opened tube tied as one rod) keeps their distance
        off = z0 - self.Tu @ self.q0 if d.n_free else z0
        apart = np.abs(off) > Z0_OFFSET_TOL * max(1.0, float(np.max(np.abs(z0), initial=0.0)))
        self.zp0[: nu][apart] = off[apart]
        self.setup = contact.setup(model) if contact is not None else None
        self.contact_scatter = None
        L = np.linalg.norm(model.nodes[model.bars[:, 1]] - model.nodes[model.bars[:, 0]], axis=1)
        self.max_move = MAX_MOVE * float(np.median(L)) if len(L) else np.inf
        self.max_increment_move = JUMP_FRACTION * float(np.median(L)) if len(L) else np.inf
        if self.setup is not None:
            # on a rough surface the profile is evaluated at the candidates only: respond's, the nodes that
            # may press, and limit's, the nodes a Newton correction may land
            self.setup = replace(self.setup, candidates=True)
            if self.setup.W is None:
                cd = (3 * self.setup.nodes[:, None] + np.arange(3)).ravel()
                self.Tc = sp.csr_matrix(self.Tu[cd])
            else:  # facet points: their dofs interpolate the nodes'
                self.Tc = sp.csr_matrix(sp.kron(self.setup.W, sp.identity(3, format="csr")) @ self.Tu)
            self.contact_scatter = _ContactScatter.build(self.Tc, self.problem.reduced)
        self.floors = None
        # independent blocks (unconnected models solved together): the step limit acts per block
        self.dof_block = None
        if blocks is not None:
            nb = np.asarray(blocks, dtype=np.int64).reshape(-1)
            if nb.shape != (model.n_nodes,):
                raise bad_value("blocks", f"one block index per node ({model.n_nodes})", nb.shape)
            Tc = sp.csc_matrix(self.Tu)
            first = Tc.indices[Tc.indptr[:-1]] if Tc.nnz else np.zeros(0, np.int64)
            self.dof_block = nb[first // 3]
            self.node_block = nb
            self.n_blocks = int(nb.max(initial=-1)) + 1
        if self.setup is not None:  # the block of every contact point (one block: 0)
            nb = self.node_block if self.dof_block is not None else np.zeros(model.n_nodes, np.int64)
            self.point_block = nb[self.setup.anchor_nodes]
            self.point_reach = _reach(self.setup.W, self.setup.n)
        #: blocks dropped by Newton (see ``drop_after`` of :func:`run_steps`), held where they were
        self.dropped = np.zeros(1 if self.dof_block is None else self.n_blocks, bool)
        self.drop_after = None

    def live(self, v: np.ndarray) -> np.ndarray:
        """``v`` (reduced dofs) with the entries of dropped blocks zeroed (``v`` itself if there are none)."""
        if self.dof_block is None or not self.dropped.any():
            return v
        return np.where(self.dropped[self.dof_block], 0.0, v)

    def limit(self, dq: np.ndarray, ev: "_Eval | None" = None) -> np.ndarray:
        """A Newton correction scaled so that no node moves more than ``max_move`` and no contact node
        out of contact at ``ev`` is carried deeper than ``CONTACT_LANDING`` × ``max_move`` through the
        surface (to first order): it lands on the surface and is in contact at the next iterate,
        instead of taking the step of an unsupported node. With ``blocks`` (independent models solved
        together) each block's correction is scaled on its own, as if it were solved alone."""
        du = self.Tu @ dq
        nb = 1 if self.dof_block is None else self.n_blocks
        node_block = np.zeros(self.model.n_nodes, np.int64) if self.dof_block is None else self.node_block
        move = np.zeros(nb)
        np.maximum.at(move, node_block, np.max(np.abs(du.reshape(-1, 3)), axis=1))
        s = np.where(move > self.max_move, self.max_move / np.where(move > 0, move, 1.0), 1.0)
        if ev is not None and ev.contact is not None and len(self.setup.nodes):
            c = ev.contact
            cs = self.setup
            surf = cs.contact.surface
            floor = -CONTACT_LANDING * self.max_move
            pb = self.point_block
            # c.gap is the gap or a lower bound of it, and the move changes the gap by at most |G| |s du|
            # (|G| = 1 on a plane, at most sqrt(1 + slope²) on a rough one): only nodes for which
            # gap - |G| |s du| falls below the floor can land (the others are not evaluated)
            gmax = 1.0 if isinstance(surf, Plane) else float(np.hypot(1.0, surf.slope_bound))
            m = gmax * np.minimum(s[pb], 1.0)
            # |du| at a point is at most its reach times its block's largest move, so where even that
            # keeps the gap above the floor the test below fails (rounding included): only the other
            # points are interpolated and tested
            # a coupled foam's dip lowers the surface a point lands on: its clearance, not its gap, and the
            # dip taken as it is (a point in a dip below the undeformed surface would otherwise be held there)
            gap = c.gap if c.clearance is None else c.clearance
            near = np.flatnonzero(~c.active & (gap - m * (self.point_reach * move[pb]) < floor))
            dup = cs.points_at(du.reshape(-1, 3), near)
            hit = gap[near] - m[near] * vec3.norm(dup) < floor
            out = near[hit]
            if len(out):
                x = cs.points_at(self.model.nodes + ev.z[: self.nu].reshape(-1, 3), out)
                g, G, _ = surf.gap(x, ev.offset, hessian=False)
                if c.clearance is not None:
                    g = g + (c.clearance[out] - c.gap[out])
                dg = np.sum(G * dup[hit], axis=1)
                b = pb[out]
                need = (g + s[b] * dg < floor) & (dg < 0)
                if np.any(need):
                    land = np.full(nb, np.inf)
                    np.minimum.at(land, b[need], (floor - g[need]) / dg[need])
                    s = np.maximum(np.minimum(s, land), 0.0)
        if np.all(s >= 1.0):
            return dq
        if self.dof_block is None:
            return dq * float(s[0])
        return dq * np.minimum(s, 1.0)[self.dof_block]

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, q, lam, zp, off, state: ContactState | None, *, tangent=True, stick=False) -> _Eval:
        z = self.T @ q + lam * self.g + zp
        u = z[: self.nu]
        if tangent:
            el, elements = element_state_later(self.model, self.problem.assembler, u)
        else:
            el, _, _ = element_state(self.model, self.problem.assembler, u, tangent=False)
        fz = np.zeros(len(z))
        fz[: self.nu] = el.force
        ext = lam * self.F
        fc = np.zeros(len(z))
        resp = None
        unsym = False
        if self.setup is not None:
            x = self.setup.points(self.model.nodes + u.reshape(-1, 3))
            resp = respond(self.setup, x, off, state, tangent=tangent, stick=stick)
            fc[: self.nu] = self.setup.to_nodes(resp.force, self.model.n_nodes).ravel()
            unsym = bool(np.any(resp.active))
        R = self.TT @ (ext + fc - fz)
        scale = max(float(np.linalg.norm(el.force)), float(np.linalg.norm(ext)), float(np.linalg.norm(fc)))
        tangent_of = _kept(lambda: self._tangent(elements, resp, unsym)) if tangent else None
        return _Eval(q, z, R, tangent_of, resp, fz, fc, el.energy, scale, unsym, np.asarray(off, float))

    def _tangent(self, elements, resp, unsym: bool):
        """``(K, kb, kh)``: the reduced tangent of the elements' tangents ``elements()`` and the
        contact response ``resp``."""
        kb, kh = elements()
        K = self.problem.reduced.matrix(kb, kh)
        if unsym and self.contact_scatter is not None:  # into K's own pattern: one bincount
            # the entries of the active points only, point after point
            at, w, pos = self.contact_scatter.of(np.flatnonzero(resp.active))
            K.data += np.bincount(pos, weights=w * resp.K.reshape(-1)[at], minlength=K.nnz)
        elif unsym:
            K = K + self._contact_matrix(resp)
        if unsym and resp.coupling is not None:
            K = K + self._coupling_matrix(resp)
        return K, kb, kh

    def _coupling_matrix(self, resp) -> sp.csc_matrix:
        """``Tᵀ K_c T`` of a coupled foam's blocks between different active points (``resp.coupling``), dense
        on the dofs the active points touch."""
        ia = np.flatnonzero(resp.active)
        na = len(ia)
        Tc = sp.csr_matrix(self.Tc[(3 * ia[:, None] + np.arange(3)).ravel()])
        cols = np.unique(Tc.indices)
        Ts = Tc[:, cols].toarray()
        M = resp.coupling.transpose(0, 2, 1, 3).reshape(3 * na, 3 * na)
        Kt = Ts.T @ (M @ Ts)
        n = Tc.shape[1]
        return sp.csc_matrix((Kt.ravel(), (np.repeat(cols, len(cols)), np.tile(cols, len(cols)))), shape=(n, n))

    def _contact_matrix(self, resp) -> sp.csc_matrix:
        """``Tᵀ K_c T`` of the active contact nodes (their 3 × 3 blocks), as a sparse product (the
        route when the contact blocks fall outside the tangent's pattern, and the tests' reference
        of :class:`_ContactScatter`)."""
        ia = np.flatnonzero(resp.active)
        na = len(ia)
        r = 3 * np.arange(na)[:, None] + np.arange(3)
        B = sp.csr_matrix((resp.K.reshape(-1), (np.repeat(r, 3, axis=1).ravel(), np.tile(r, (1, 3)).ravel())),
                          shape=(3 * na, 3 * na))
        Tc = self.Tc[(3 * ia[:, None] + np.arange(3)).ravel()]
        return (Tc.T @ B @ Tc).tocsc()

    def factor(self, ev: _Eval, K=None):
        """Factor of the tangent; with frictional contact (unsymmetric) always the LU."""
        return self.problem.factorize(ev.K if K is None else K, solver="lu" if ev.unsymmetric else "auto")

    def k_times(self, ev: _Eval, dz_u: np.ndarray, doff) -> np.ndarray:
        """``K_full dz`` (nodal) with the surface moved by ``doff`` (contact force depends on ``x - o``)."""
        out = self.problem.assembler.matvec(ev.kb, ev.kh, dz_u)
        if ev.contact is not None and np.any(ev.contact.active):
            ia = np.flatnonzero(ev.contact.active)
            cs = self.setup
            rel = cs.points(dz_u.reshape(-1, 3))[ia] - np.asarray(doff, float)
            kv = np.zeros((cs.n, 3))
            kv[ia] = np.einsum("nij,nj->ni", ev.contact.K, rel)
            if ev.contact.coupling is not None:  # a coupled foam's blocks between points
                kv[ia] += np.einsum("miab,ib->ma", ev.contact.coupling, rel)
            out = out + cs.to_nodes(kv, self.model.n_nodes).ravel()
        return out

    def reactions(self, ev: _Eval, lam: float) -> np.ndarray:
        """``f - λF - f_c`` at the constrained dofs: the force the supports and drivers exert on the body (at a
        moved dof, with the forces of the dofs that follow it and have unknowns of their own)."""
        r = ev.f_int - lam * self.F - ev.f_c
        out = r[self.constrained]
        if self.follow is not None:  # a moved reference carries the forces of its open followers
            out[self.moved_at] += self.follow_open.T @ r
        return out

    def spread(self, dz: np.ndarray) -> np.ndarray:
        """A step's move ``dz`` (at the moved dofs) carried to the dofs that follow them."""
        return dz if self.follow is None else self.follow @ dz[self.moved]


class _ContactScatter:
    """Where the contact points' 3 × 3 blocks go in the reduced tangent: for every contribution
    ``w K_c[point][entry]`` to ``Tᵀ K_c T``, its ``(entry, w, position)`` in the CSC data of the
    reduced pattern (``Tc``: the rows of ``T_u`` of the contact points' dofs, sorted), each point's
    contributions in one run. A point's are found the first time it is active and kept: few of a
    skin's facet points ever touch the foam (0.4 % of a strip's)."""

    def __init__(self, Tc: sp.csr_matrix, keys: np.ndarray):
        self.Tc = Tc
        self.keys = keys  # column-major keys col·n + row of the reduced pattern (sorted)
        n = Tc.shape[0] // 3
        self.start = np.full(n, -1, np.int64)  # where a point's run starts (-1: not found yet)
        self.count = np.zeros(n, np.int64)
        self.entry, self.w, self.pos = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
        self.last = None  # (points, the answer of of(points))

    @classmethod
    def build(cls, Tc: sp.spmatrix, reduced) -> "_ContactScatter | None":
        """The scatter of ``Tc`` into ``reduced``'s pattern, or ``None`` when some contribution falls
        outside it (then the tangent takes the sparse product)."""
        Tc = sp.csr_matrix(Tc)
        Tc.sort_indices()
        n = Tc.shape[1]
        indptr, indices = np.asarray(reduced.indptr, np.int64), np.asarray(reduced.indices, np.int64)
        # a point's contributions fill S × S, S the columns of its three rows of Tc: all are in the
        # pattern iff it holds the pattern of Σ 1_S 1_Sᵀ over the points (positive sums: no cancellation)
        P = sp.csr_matrix((np.ones(Tc.nnz), Tc.indices, Tc.indptr[::3]), shape=(Tc.shape[0] // 3, n))
        pattern = sp.csc_matrix((np.ones(len(indices)), indices, indptr), shape=(n, n))
        if (sp.csc_matrix(P.T @ P) + pattern).nnz != pattern.nnz:
            return None
        keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr)) * n + indices
        return cls(Tc, keys)

    def of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(at, w, pos)`` of the contributions of ``points`` (ascending), point after point: ``at``
        the entry's place in the blocks ``(len(points), 3, 3)`` of those points, flattened. The last
        answer is kept: Newton's iterates often share their active set."""
        if self.last is not None and np.array_equal(points, self.last[0]):
            return self.last[1]
        new = points[self.start[points] < 0]
        if len(new):
            self._add(new)
        cnt = self.count[points]
        sel = _runs(self.start[points], cnt)
        out = 9 * np.repeat(np.arange(len(points)), cnt) + self.entry[sel], self.w[sel], self.pos[sel]
        self.last = (points.copy(), out)
        return out

    def _add(self, points: np.ndarray) -> None:
        node, entry, w, pos = _contact_scatter(self.Tc[(3 * points[:, None] + np.arange(3)).ravel()], self.keys)
        cnt = np.bincount(node, minlength=len(points))
        self.start[points] = len(self.entry) + np.cumsum(cnt) - cnt
        self.count[points] = cnt
        self.entry = np.concatenate([self.entry, entry])
        self.w = np.concatenate([self.w, w])
        self.pos = np.concatenate([self.pos, pos])


def _runs(start: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The indices of the runs ``start[i] .. start[i] + count[i] - 1``, one after the other."""
    return np.repeat(start, count) + (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count))


#: Relative margin of :func:`_reach` over the round-off of the interpolated moves it bounds (~1e-15).
REACH_MARGIN: float = 1e-9


def _reach(W, n: int) -> np.ndarray:
    """Per contact point, a bound of its move over its block's largest nodal move component
    (``max |du_i|``): ``√3 Σ_j |W_pj|`` (``√3`` at a node), with :data:`REACH_MARGIN` to spare."""
    w = np.ones(n) if W is None else np.asarray(abs(W).sum(axis=1)).reshape(-1)
    return (1.0 + REACH_MARGIN) * np.sqrt(3.0) * w


def _kept(f: Callable) -> Callable:
    """``f`` called once, at the first call; its value returned to every call."""
    kept = []

    def once():
        if not kept:
            kept.append(f())
        return kept[0]

    return once


def _contact_scatter(Tc: sp.csr_matrix, keys: np.ndarray) -> tuple:
    """For every contribution ``w K_c[point][entry]`` of the points of ``Tc`` (sorted CSR, three rows per
    point) to ``Tᵀ K_c T``, its ``(point, entry, w, position)``: the position in the CSC data of the
    pattern whose column-major ``keys`` are given (every contribution is in it: :class:`_ContactScatter`)."""
    nc = Tc.shape[0] // 3
    node = np.repeat(np.arange(nc), 9)
    entry = np.tile(np.arange(9), nc)
    r = 3 * node + entry // 3  # rows of Tc of the entry's row and column dofs
    c = 3 * node + entry % 3
    rl = np.diff(Tc.indptr)
    cnt = rl[r] * rl[c]
    src = np.repeat(np.arange(len(r)), cnt)
    local = np.arange(len(src)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    a = Tc.indptr[r[src]] + local // rl[c[src]]
    b = Tc.indptr[c[src]] + local % rl[c[src]]
    row, col = Tc.indices[a], Tc.indices[b]
    w = Tc.data[a] * Tc.data[b]
    n = Tc.shape[1]
    # position of (row, col) in the CSC pattern, whose column-major keys col·n + row are sorted
    pos = np.searchsorted(keys, col.astype(np.int64) * n + row)
    return node[src], entry[src], w, pos


#: Newton damping against active-set cycles (:func:`_newton`, quasi-static solves): from this iteration on, a residual
#: above ``STALL_RATIO`` times the one two iterations before halves the step, down to ``MIN_DAMPING``.
STALL_START: int = 4
STALL_RATIO: float = 0.9
MIN_DAMPING: float = 1.0 / 64
#: Dropping the stragglers of a batch (``drop_after`` of :func:`run_steps`): from that iteration on, a
#: block whose residual is above ``DROP_RESIDUAL`` times the force scale (far from Newton's quadratic
#: range) is dropped if such blocks are at most ``DROP_SHARE`` of the blocks still solved.
DROP_RESIDUAL: float = 1e-4
DROP_SHARE: float = 0.25
#: The static-to-kinetic latch (:func:`_newton`): a contact point at rest that the iterations find slipping and
#: then sticking again this many times has broken loose; kinetic friction tests it for the rest of the solve.
#: (With ``µs > µk`` the return mapping jumps from ``µs p`` to ``µk p`` on the cone: such a point can have no
#: state at all — sticking, its trial force exceeds ``µs p``; slipping at ``µk p``, the others' reply brings it
#: back inside — and Newton flips it at every iteration. A point that broke loose slides until its trial force
#: falls to ``µk p``, and that law is continuous. A solve without such a cycle is not touched.)
LATCH_RESTICKS: int = 2


def _newton(sy: _System, q, lam, zp, off, state, *, tol: Tolerances, max_iter: int, q_start,
            dyn=None) -> tuple[_Eval, int, list]:
    """Newton at fixed loading; ``dyn`` the HHT-α terms ``(c_m, c_k, Mr, Cr, rhs_fn)``."""
    ffloor, lfloor = sy.floors
    dq_norm = prev = np.inf
    hist = []
    # damping per block (independent models solved together): a block that cycles does not slow the others
    nb = 1 if sy.dof_block is None else sy.n_blocks
    damping = np.ones(nb)
    block_hist = []
    slipped = resticks = None
    latched = 0
    for it in range(max_iter + 1):
        ev = sy.evaluate(q, lam, zp, off, state)
        if state is not None and ev.contact is not None and ev.contact.active.any():
            slipped, resticks, caught = _latch(state, ev.contact, slipped, resticks)
            latched += caught
        ev.latched = latched
        R = sy.live(ev.R if dyn is None else dyn.residual(q, ev))
        rn = float(np.linalg.norm(R))
        hist.append(rn)
        block_hist.append(np.array([rn]) if sy.dof_block is None else
                          np.sqrt(np.bincount(sy.dof_block, weights=R * R, minlength=nb)))
        if not np.isfinite(rn):
            raise SolverError("non-finite residual")
        scale = ev.scale if dyn is None else max(ev.scale, dyn.scale)
        if dyn is None and sy.drop_after is not None and it >= sy.drop_after and nb > 1:
            # stragglers of a batch: blocks still far from converged are dropped if they are few
            far = ~sy.dropped & (block_hist[-1] > DROP_RESIDUAL * scale)
            if far.any() and far.sum() <= DROP_SHARE * (~sy.dropped).sum():
                sy.dropped |= far
                log.info("dropped blocks %s after %d iterations", np.flatnonzero(far).tolist(), it)
                R = sy.live(R)
                rn = float(np.linalg.norm(R))
                hist[-1] = rn
                block_hist[-1] = np.where(sy.dropped, 0.0, block_hist[-1])
        if len(q) == 0:  # everything prescribed
            return ev, it, hist
        ok_r = rn <= max(tol.force * scale, ffloor)
        if ok_r and (it == 0 and rn == 0.0 or converged_step(dq_norm, prev, q, q_start, tol, lfloor)):
            log.debug("newton residuals %s", " ".join(f"{v:.3e}" for v in hist))
            return ev, it, hist
        if it == max_iter:
            break
        K = ev.K if dyn is None else dyn.tangent(ev)
        # a residual that has not fallen over two iterations is a cycle of the contact active set (a
        # node in, out, in ...): shorter steps until it falls again, then longer ones back to full
        if dyn is None and getattr(sy, "damp_cycles", True):  # an HHT step keeps full Newton steps
            r = block_hist[-1]
            stall = r > STALL_RATIO * block_hist[-3] if it >= STALL_START else np.zeros(nb, bool)
            fall = r < block_hist[-2] if it >= 1 else np.zeros(nb, bool)
            damping = np.where(stall, np.maximum(damping * 0.5, MIN_DAMPING),
                               np.where(fall, np.minimum(2.0 * damping, 1.0), damping))
        dq = sy.live(sy.limit(sy.factor(ev, K).solve(R), ev))
        dq = dq * (damping[0] if sy.dof_block is None else damping[sy.dof_block])
        q = q + dq
        prev, dq_norm = dq_norm, float(np.linalg.norm(dq))
    raise SolverError(f"Newton did not converge in {max_iter} iterations (|R| = {rn:.3e}; "
                      f"residuals {' '.join(f'{v:.1e}' for v in hist[-6:])})")


def _latch(state: ContactState, c, slipped, resticks) -> tuple[np.ndarray, np.ndarray, int]:
    """Count the re-sticks of the points at rest (slipping at the last iteration, sticking at this one) and put
    those with :data:`LATCH_RESTICKS` of them on kinetic friction (``state.sliding``, the solve's own copy:
    :func:`_trial_state`); the points slipping now, the counts and how many points were latched now."""
    now = c.slip & c.active
    if slipped is None:
        return now, np.zeros(len(now), np.int64), 0
    resticks = resticks + (slipped & ~now & c.active & ~state.sliding)
    caught = resticks >= LATCH_RESTICKS
    n = int(caught.sum())
    if n:
        state.sliding[caught] = True
        resticks[caught] = 0
        log.info("latched %d contact point(s) flipping between stick and slip onto kinetic friction", n)
    return now, resticks, n


class _HHT:
    """The HHT-α residual and tangent of one time step from ``(q0, v0, a0)``."""

    def __init__(self, sy, dynp: Dynamics, dt, Mr, Cr, q0, v0, a0, R0):
        self.b, self.gm, self.al = dynp.beta, dynp.gamma, dynp.alpha
        self.dt, self.Mr, self.Cr = dt, Mr, Cr
        self.q0, self.v0, self.a0, self.R0 = q0, v0, a0, R0
        self.scale = float(np.linalg.norm(R0))

    def kin(self, q):
        b, gm, dt = self.b, self.gm, self.dt
        a = (q - self.q0 - dt * self.v0) / (b * dt * dt) - (0.5 / b - 1.0) * self.a0
        v = self.v0 + dt * ((1.0 - gm) * self.a0 + gm * a)
        return v, a

    def residual(self, q, ev):
        v, a = self.kin(q)
        al = self.al
        Cv1 = self.Cr @ v if self.Cr is not None else 0.0
        Cv0 = self.Cr @ self.v0 if self.Cr is not None else 0.0
        ma = self.Mr @ a
        self.scale = max(self.scale, float(np.linalg.norm(ma)))
        return (1 + al) * (ev.R - Cv1) - al * (self.R0 - Cv0) - ma

    def tangent(self, ev):
        b, gm, dt, al = self.b, self.gm, self.dt, self.al
        K = self.Mr / (b * dt * dt) + (1 + al) * ev.K
        if self.Cr is not None:
            K = K + (1 + al) * gm / (b * dt) * self.Cr
        return sp.csc_matrix(K)


@dataclass
class _Cursor:
    """The converged state: unknowns, loading, surface offset, contact state, velocity, acceleration."""

    q: np.ndarray
    lam: float
    zp: np.ndarray
    off: np.ndarray
    state: ContactState | None
    ev: _Eval
    v: np.ndarray
    a: np.ndarray
    time: float
    dissipation: float = 0.0
    ke: float = 0.0  # kinetic energy ½ vᵀ M v (N·mm)
    ev_its: int = 0
    ev_res: list = field(default_factory=list)
    latched: int = 0  # contact points latched onto kinetic friction since the last record


@dataclass(frozen=True)
class Inertia:
    """How inertia enters a run: the lumped masses (``mass`` per node in t, or from ``density`` in
    t/mm³ — default the PETG material's — and the panels' ``thickness``) and the dynamic ``crossing``
    of increments quasi-static Newton cannot follow (:class:`~kiriskin.sim.contact.dynamics.Crossing`;
    ``None``: such a run stops)."""

    crossing: Crossing | None = Crossing()
    density: float | None = None
    thickness: object = None
    mass: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.crossing is not None and not isinstance(self.crossing, Crossing):
            raise bad_value("crossing", "a Crossing or None", self.crossing)


@dataclass(frozen=True)
class Batch:
    """Several unconnected models solved together: ``blocks`` (N,) the block index of every node
    (the Newton step limit acts on each block alone, so a batch follows the same iterates per block
    as the models would alone); ``drop_after``: the Newton iteration from which the stragglers of a
    batch are dropped (:data:`DROP_RESIDUAL`, :data:`DROP_SHARE`): a dropped block is held where it
    was for the rest of the run, left out of every convergence test, and listed in the history's
    ``dropped_blocks`` (its results are meaningless: solve it alone). ``None``: never."""

    blocks: np.ndarray = field(compare=False)
    drop_after: int | None = None

    def __post_init__(self) -> None:
        d = self.drop_after
        if d is not None and (isinstance(d, bool) or int(d) != d or d < 1):
            raise bad_value("drop_after", "an integer >= 1 or None", d)


#: The contact driver's stepping (:class:`~kiriskin.sim.stepping.Stepping`): tight tolerances, 30
#: iterations, 6 cuts, Newton steps halved while the residual cycles.
CONTACT = Stepping(tol=Tolerances(force=1e-9, disp=1e-9), max_iter=30, max_cuts=6)


def run_steps(model, bcs: Sequence[object], steps: Sequence[Step], *, contact: Contact | None = None,
              z0: np.ndarray | None = None, progress: Callable | None = None, stepping: Stepping = CONTACT,
              inertia: Inertia = Inertia(), batch: Batch | None = None) -> ContactHistory:
    """Run ``steps`` on ``model`` with boundary conditions ``bcs`` and optional ``contact``.

    Parameters
    ----------
    model : :class:`~kiriskin.sim.model.Model`; bcs : boundary conditions (loads and prescribed
        values ramped in the first step); steps : :class:`Step` list.
    contact : a :class:`~kiriskin.sim.contact.law.Contact` or ``None``.
    z0 : (3 N,) initial nodal displacement.
    progress : ``progress(history)`` called after every converged increment.
    stepping : :class:`~kiriskin.sim.stepping.Stepping` (default :data:`CONTACT`): its ``tol``,
        ``max_iter``, ``max_cuts``, ``max_move`` (the largest nodal move, mm, of a quasi-static
        increment before it counts as a jump and is cut; ``None``: ``JUMP_FRACTION`` × the median
        bar length) and ``damping``: ``"cycles"`` halves the quasi-static Newton step while the
        residual cycles (:data:`STALL_RATIO`); ``"off"``: full steps (some states converge only so);
        ``"retry"``: a quasi-static increment is solved with full steps and, if that fails (its cuts
        and crossing included), again from the same state with damped ones (:data:`RETRY_MODES`); a
        failed attempt leaves no record (for runs whose increments need one or the other: see
        ``docs/contact.md``).
    inertia : lumped masses and the dynamic crossing (:class:`Inertia`).
    batch : several unconnected models solved together (:class:`Batch`), or ``None``.

    Returns
    -------
    ContactHistory (``completed = False`` and a ``message`` if the run stopped early).
    """
    return run_branches(model, bcs, steps, [()], contact=contact, z0=z0, progress=progress, stepping=stepping,
                        inertia=inertia, batch=batch)[0]


def run_branches(model, bcs: Sequence[object], trunk: Sequence[Step], branches: Sequence[Sequence[Step]], *,
                 contact: Contact | None = None, z0: np.ndarray | None = None, progress: Callable | None = None,
                 stepping: Stepping = CONTACT, inertia: Inertia = Inertia(),
                 batch: Batch | None = None) -> list[ContactHistory]:
    """The histories of ``run_steps(model, bcs, trunk + branch)`` for every branch (a list of steps) of
    ``branches``, with the system set up once and the trunk solved once: each branch runs from a copy of
    the trunk's end (its state, records, dropped blocks), so its history is the same as that run's. A
    branch moves only dofs that the trunk moves (a ``Step.move`` of 0 in the trunk holds a dof that a
    branch moves), as the system's prescribed dofs are the trunk's. Parameters as :func:`run_steps`;
    ``progress`` is called with the history of the trunk, then of the branch being run.
    """
    if not isinstance(stepping, Stepping):
        raise bad_value("stepping", "a kiriskin.sim.stepping.Stepping", stepping)
    if not isinstance(inertia, Inertia):
        raise bad_value("inertia", "a kiriskin.sim.contact.driver.Inertia", inertia)
    tol, max_iter, max_cuts = stepping.tol, stepping.max_iter, stepping.max_cuts
    crossing, density, thickness, mass = inertia.crossing, inertia.density, inertia.thickness, inertia.mass
    blocks = None if batch is None else batch.blocks
    damp_cycles = {"cycles": True, "off": False, "retry": "retry"}[stepping.damping]
    steps = _steps(trunk, "steps")
    if not steps:
        raise bad_value("steps", "at least one Step", steps)
    forks = [_steps(b, f"branches[{i}]") for i, b in enumerate(branches)]
    if not forks:
        raise bad_value("branches", "at least one list of steps", branches)
    held = {(n, a) for s in steps for n, a, _ in s.move}
    for i, b in enumerate(forks):
        extra = {(n, a) for s in b for n, a, _ in s.move} - held
        if extra:
            raise bad_value(f"branches[{i}]", "moves of dofs the trunk moves (a move of 0 there holds one)",
                            sorted(extra)[0])
    sy = _System(model, bcs, steps, contact, z0, blocks)
    sy.damp_mode = damp_cycles
    sy.damp_cycles = damp_cycles is True
    if batch is not None and batch.drop_after is not None:
        sy.drop_after = int(batch.drop_after)
    sy.floors = solver_floors(sy.problem, tol)
    if stepping.max_move is not None:
        sy.max_increment_move = float(stepping.max_move)
    node_axis = np.stack([sy.constrained // 3, sy.constrained % 3], axis=1)
    hist = ContactHistory(node_axis, sy.setup.nodes.copy() if sy.setup is not None else np.zeros(0, np.int64))
    off0 = np.zeros(3)
    x0 = model.nodes + sy.z0.reshape(-1, 3)
    state = sy.setup.initial_state(x0, off0) if sy.setup is not None else None
    q = sy.q0.copy()
    n_free = len(q)
    masses = {}

    def get_mass():
        if "Mr" not in masses:
            from kiriskin.sim.calibration import PETG_PANELS

            m = (np.asarray(mass, float) if mass is not None else
                 lumped_mass(model, PETG_PANELS.material.density if density is None else density, thickness=thickness))
            if m.shape != (model.n_nodes,) or np.any(~(m >= 0)):
                raise bad_value("mass", f"{model.n_nodes} masses >= 0", m.shape)
            masses["Mr"] = (sy.Tu.T @ sp.diags(np.repeat(m, 3)) @ sy.Tu).tocsc()
        return masses["Mr"]

    if steps[0].dynamic:  # a dynamic run starts from z0 at rest, as it is (not an equilibrium)
        ev = sy.evaluate(q, 0.0, sy.zp0.copy(), off0, state)
        its, res = 0, [float(np.linalg.norm(ev.R))]
        a0 = np.atleast_1d(spla.spsolve(get_mass(), ev.R)) if n_free else np.zeros(0)
        cur = _Cursor(q, 0.0, sy.zp0.copy(), off0, state, ev, np.zeros(n_free), a0, 0.0)
        cur = _commit(sy, cur, ev, at_rest=False)
    else:
        ev, its, res = _solve_static(sy, q, 0.0, sy.zp0.copy(), off0, state, tol=tol, max_iter=max_iter, q_start=q)
        cur = _Cursor(ev.q, 0.0, sy.zp0.copy(), off0, state, ev, np.zeros(n_free), np.zeros(n_free), 0.0)
        cur = _commit(sy, cur, ev, at_rest=True)
    _record(sy, hist, cur, 0, 0, its, res, False)
    t_step0 = 0.0
    cur, t_step0 = _advance(sy, hist, cur, steps, 0, t_step0, tol=tol, max_iter=max_iter, max_cuts=max_cuts,
                            crossing=crossing, get_mass=get_mass, progress=progress)
    out = []
    fork = _Fork(sy, hist, cur) if len(forks) > 1 else None
    for b in forks:
        if fork is not None:
            hist, cur = fork.start(sy)
        if hist.completed:
            cur, _ = _advance(sy, hist, cur, b, len(steps), t_step0, tol=tol, max_iter=max_iter, max_cuts=max_cuts,
                              crossing=crossing, get_mass=get_mass, progress=progress)
        hist.dropped_blocks = (np.flatnonzero(sy.dropped) if sy.dof_block is not None
                               else np.zeros(0, np.int64))
        out.append(hist.finish(None))
    return out


def _steps(steps, name: str) -> list:
    """``steps`` as a list, each checked to be a :class:`Step` (``name`` in the error)."""
    steps = list(steps)
    for i, s in enumerate(steps):
        if not isinstance(s, Step):
            raise bad_value(f"{name}[{i}]", "a Step", s)
    return steps


class _Fork:
    """The end of a trunk (:func:`run_branches`): copies of its cursor, history and of the system's
    mutable parts (the dropped blocks, the damping mode, the rough surface's height memo), from
    which every branch starts afresh."""

    def __init__(self, sy, hist: ContactHistory, cur: _Cursor):
        self.hist, self.cur = _copy_history(hist), _copy_cursor(cur)
        self.dropped, self.damp_cycles = sy.dropped.copy(), sy.damp_cycles
        self.heights = _copy_memo(sy.setup.heights) if sy.setup is not None else None

    def start(self, sy) -> tuple[ContactHistory, _Cursor]:
        """The trunk's end for one branch: its own history and cursor; the system reset to the trunk's end."""
        sy.dropped[:] = self.dropped
        sy.damp_cycles = self.damp_cycles
        if sy.setup is not None:
            sy.setup.heights.clear()
            sy.setup.heights.update(_copy_memo(self.heights))
        return _copy_history(self.hist), _copy_cursor(self.cur)


def _copy_memo(memo: dict) -> dict:
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in memo.items()}


def _copy_history(hist: ContactHistory) -> ContactHistory:
    """A history whose record lists are its own (the records themselves are never changed)."""
    return replace(hist, **{f.name: list(getattr(hist, f.name)) for f in fields(hist)
                            if isinstance(getattr(hist, f.name), list)})


def _copy_cursor(cur: _Cursor) -> _Cursor:
    """A cursor whose arrays and contact state are its own (its evaluation is shared: never changed)."""
    st = cur.state
    state = None if st is None else ContactState(st.anchor.copy(), st.sliding.copy(), st.lam.copy())
    return replace(cur, q=cur.q.copy(), zp=cur.zp.copy(), off=np.array(cur.off, float), state=state,
                   v=cur.v.copy(), a=cur.a.copy(), ev_res=list(cur.ev_res))


def _advance(sy, hist: ContactHistory, cur: _Cursor, steps, first: int, t_step0: float, *, tol, max_iter,
             max_cuts, crossing, get_mass, progress) -> tuple[_Cursor, float]:
    """Run ``steps`` (numbered from ``first``) from ``cur``, recording into ``hist``: the cursor and the
    time reached (``hist.completed`` is False if a step stopped)."""
    for si, s in enumerate(steps, start=first):
        if sy.setup is not None and sy.setup.contact.kinetic_persists and cur.state is not None:
            # a step changes the motion (a stroke's reversal, the approach's end): the sliding stops
            cur.state = _at_rest(cur.state)
        dz = np.zeros(len(sy.zp0))
        for n, a, dlt in s.move:
            dz[3 * n + a] += dlt / s.increments
        dz = sy.spread(dz)
        doff = np.asarray(s.surface_move, float) / s.increments
        dlam = (1.0 / s.increments) if si == 0 else 0.0
        duration = s.duration if s.duration is not None else 1.0
        dt = duration / s.increments
        try:
            if s.dynamic:
                Mr = get_mass()
                Cr = None
                dp = s.dynamics
                if dp.mass_damping or dp.stiffness_damping:
                    # stiffness-proportional on the elastic tangent (not on the contact penalties)
                    K0 = sy.problem.reduced.matrix(cur.ev.kb, cur.ev.kh)
                    Cr = (dp.mass_damping * Mr + dp.stiffness_damping * K0).tocsc()
            for k in range(s.increments):
                target = (cur.lam + dlam, cur.zp + dz, cur.off + doff)
                if s.dynamic:
                    cur = _dynamic_increment(sy, cur, target, dt, dp, Mr, Cr, tol=tol, max_iter=max_iter,
                                             max_cuts=max_cuts)
                    dyn = True
                else:
                    def before_jump(c, frac, k=k, si=si, dt=dt):  # the last equilibrium before a crossing
                        c.time = t_step0 + (k + frac) * dt
                        _record(sy, hist, c, si, k + 1, c.ev_its, c.ev_res, False)

                    # "retry": full Newton steps, then damped ones (RETRY_MODES); otherwise the one mode.
                    # With kinetic persistence the sliding state is tried first with full steps and cuts
                    # only; an increment it cannot follow is a snap, after which the contacts are at rest
                    # (an inertial slip ends when its overshoot stops), so every further attempt starts
                    # from rest (static friction tests every node) and may cross dynamically
                    modes = RETRY_MODES if sy.damp_mode == "retry" else (sy.damp_cycles,)
                    persists = sy.setup is not None and sy.setup.contact.kinetic_persists
                    attempts = ([(modes[0], False, 1, None)] + [(damp, True, 1, crossing) for damp in modes]
                                if persists else [(damp, False, 1, crossing) for damp in modes])
                    if sy.damp_mode == "retry":  # the last resort: twice the iterations
                        attempts.append((modes[-1], persists, LAST_ATTEMPT_ITER_FACTOR, crossing))
                    for attempt, (damp, from_rest, factor, cross) in enumerate(attempts):
                        sy.damp_cycles = damp
                        if from_rest:
                            cur.state = _at_rest(cur.state)
                        saved, n_saved = replace(cur), hist.n
                        try:
                            cur, dyn = _static_increment(sy, cur, target, tol=tol, max_iter=factor * max_iter,
                                                         max_cuts=max_cuts, crossing=cross, get_mass=get_mass,
                                                         before_jump=before_jump, predictor=s.predictor)
                            break
                        except SolverError as exc:
                            if attempt == len(attempts) - 1:
                                raise
                            log.info("increment %d of step %d failed (damped steps: %s: %s); tried again%s",
                                     k + 1, si, damp, exc,
                                     " from rest" if attempts[attempt + 1][1] else "")
                            cur = saved
                            _truncate(hist, n_saved)
                    cur.time = t_step0 + (k + 1) * dt
                _record(sy, hist, cur, si, k + 1, cur.ev_its, cur.ev_res, dyn)
                if progress is not None:
                    progress(hist)
        except SolverError as exc:
            hist.completed = False
            hist.message = f"stopped in step {si}, after {hist.n} increments: {exc}"
            log.warning(hist.message)
            break
        t_step0 += duration
    return cur, t_step0


#: The attempts of an increment with ``damping="retry"``, in order: damped Newton steps or not,
#: each with its cuts and the dynamic crossing. Full steps converge most sliding increments
#: fastest; the damped ones pass the active-set cycles where full steps cannot. (Each attempt
#: includes the crossing: trying both kinds of steps without it first is slower on the drags;
#: measured: docs/notes/README.md.)
RETRY_MODES: tuple[bool, ...] = (False, True)
#: With ``damping="retry"``, a quasi-static increment that fails every attempt is tried a last time
#: with this many times the iterations (a snap landed far from the last state can need them; giving
#: them to every increment lets Newton wander onto other branches).
LAST_ATTEMPT_ITER_FACTOR: int = 2


def _at_rest(state: ContactState) -> ContactState:
    """The contact state with every node at rest (static friction tests each one next)."""
    return replace(state, sliding=np.zeros_like(state.sliding))


def _truncate(hist: ContactHistory, n: int) -> None:
    """Forget the records after the first ``n``: those of an increment's attempt that failed and is
    tried again (the slip events are found only when the run ends, :meth:`ContactHistory.finish`)."""
    for f in fields(hist):
        v = getattr(hist, f.name)
        if isinstance(v, list):
            del v[n:]


def _solve_static(sy, q, lam, zp, off, state, *, tol, max_iter, q_start):
    """Newton plus, for the augmented Lagrangian, Uzawa updates until the penetration is ``gap_tol``."""
    ev, its, res = _newton(sy, q, lam, zp, off, state, tol=tol, max_iter=max_iter, q_start=q_start)
    if sy.setup is None or sy.setup.contact.method != "augmented":
        return ev, its, res
    for _ in range(MAX_UZAWA):
        pen = _penetration(ev)
        if pen <= sy.setup.contact.gap_tol:
            return ev, its, res
        state.lam[:] = uzawa(sy.setup, state, ev.contact).lam  # the increment's own copy (see _commit)
        latched = ev.latched
        ev, its2, res = _newton(sy, ev.q, lam, zp, off, state, tol=tol, max_iter=max_iter, q_start=q_start)
        ev.latched += latched
        its += its2
    raise SolverError(f"augmented Lagrangian: penetration {_penetration(ev):.3e} mm > gap_tol after "
                      f"{MAX_UZAWA} Uzawa updates")


def _penetration(ev) -> float:
    c = ev.contact
    return float(np.max(-c.gap[c.active], initial=0.0)) if c is not None else 0.0


def _commit(sy, cur: _Cursor, ev: _Eval, *, at_rest: bool) -> _Cursor:
    cur.ev = ev
    cur.latched += ev.latched
    cur.q = ev.q
    if sy.setup is not None:
        x = sy.setup.points(sy.model.nodes + ev.z[: sy.nu].reshape(-1, 3))
        cur.state, diss = commit(sy.setup, x, cur.off, cur.state, ev.contact, at_rest=at_rest)
        cur.dissipation += float(diss.sum())
    cur.ke = 0.0 if at_rest else cur.ke
    return cur


def _trial_state(cur: _Cursor):
    """A copy of the committed contact state for one increment's solves (Uzawa updates its multipliers)."""
    if cur.state is None:
        return None
    s = cur.state
    return ContactState(s.anchor, s.sliding.copy(), s.lam.copy())


def _static_increment(sy, cur: _Cursor, target, *, tol, max_iter, max_cuts, crossing, get_mass,
                      before_jump=None, predictor=True):
    """One quasi-static increment to ``target = (λ, zp, offset)``, cut in half on failure."""
    lam1, zp1, off1 = target
    start = (cur.lam, cur.zp, cur.off)
    frac, sub = 0.0, 1.0
    cuts = 0
    while frac < 1.0 - 1e-12:
        f1 = min(1.0, frac + sub)
        lam = start[0] + f1 * (lam1 - start[0])
        zp = start[1] + f1 * (zp1 - start[1])
        off = start[2] + f1 * (off1 - start[2])
        try:
            q_pred = (_predict(sy, cur, lam - cur.lam, zp - cur.zp, off - cur.off) if predictor
                      else cur.q.copy())
            st = _trial_state(cur)
            ev, its, res = _solve_static(sy, q_pred, lam, zp, off, st, tol=tol, max_iter=max_iter, q_start=cur.q)
            jump = float(np.max(np.abs(sy.Tu @ sy.live(ev.q - cur.q)), initial=0.0))
            if jump > sy.max_increment_move:  # too long an increment, or a jump: it does not shrink when cut
                raise SolverError(f"a node moves {jump:.3g} mm in one increment "
                                  f"(> the stepping's max_move = {sy.max_increment_move:.3g} mm)")
        except SolverError as exc:
            cuts += 1
            sub *= 0.5
            log.info("increment cut to %.4g (%s)", sub, exc)
            if cuts > max_cuts:
                if crossing is None:
                    raise
                log.info("crossing the increment dynamically")
                if before_jump is not None and frac > 0:
                    before_jump(cur, frac)
                cur = _cross(sy, cur, (lam1, zp1, off1), crossing, get_mass(), tol=tol, max_iter=max_iter)
                return cur, True
            continue
        cur.lam, cur.zp, cur.off = lam, zp, off
        if st is not None:
            cur.state = st
        cur = _commit(sy, cur, ev, at_rest=True)
        cur.ev_its, cur.ev_res = its, res
        frac = f1
        sub = min(2 * sub, 1.0 - frac) if frac < 1.0 else sub
    return cur, False


def _predict(sy, cur: _Cursor, dlam, dzp, doff) -> np.ndarray:
    """Linear predictor ``q + K⁻¹ (Tᵀ F Δλ - T_uᵀ K Δz)`` from the tangent of the committed state
    (at rest: contact nodes stick)."""
    if not (dlam or np.any(dzp) or np.any(doff)) or len(cur.q) == 0:
        return cur.q.copy()
    ev = sy.evaluate(cur.q, cur.lam, cur.zp, cur.off, cur.state, stick=True) if sy.setup is not None else cur.ev
    dz_u = (dlam * sy.g + dzp)[: sy.nu]
    rhs = sy.T.T @ (dlam * sy.F) - sy.Tu.T @ sy.k_times(ev, dz_u, doff)
    if not np.any(rhs):  # nothing loaded, moved or touching (a surface that has yet to reach the body)
        return cur.q.copy()
    return cur.q + sy.live(sy.limit(sy.factor(ev).solve(rhs), ev))


def _dynamic_increment(sy, cur: _Cursor, target, dt, dp: Dynamics, Mr, Cr, *, tol, max_iter, max_cuts):
    """One HHT-α time step (cut into sub-steps on failure) to ``target`` at ``time + dt``."""
    lam1, zp1, off1 = target
    start = (cur.lam, cur.zp.copy(), cur.off.copy())
    frac, sub, cuts = 0.0, 1.0, 0
    its_all, res = 0, []
    while frac < 1.0 - 1e-12:
        f1 = min(1.0, frac + sub)
        lam = start[0] + f1 * (lam1 - start[0])
        zp = start[1] + f1 * (zp1 - start[1])
        off = start[2] + f1 * (off1 - start[2])
        h = (f1 - frac) * dt
        try:
            cur, its, res = _hht_step(sy, cur, lam, zp, off, h, dp, Mr, Cr, tol=tol, max_iter=max_iter)
        except SolverError:
            cuts += 1
            sub *= 0.5
            if cuts > max_cuts:
                raise
            continue
        its_all += its
        frac = f1
    cur.ev_its, cur.ev_res = its_all, res
    return cur


def _hht_step(sy, cur: _Cursor, lam, zp, off, h, dp, Mr, Cr, *, tol, max_iter):
    R0 = cur.ev.R
    hht = _HHT(sy, dp, h, Mr, Cr, cur.q, cur.v, cur.a, R0)
    q_pred = cur.q + h * cur.v + 0.5 * h * h * cur.a
    st = _trial_state(cur)
    ev, its, res = _newton(sy, q_pred, lam, zp, off, st, tol=tol, max_iter=max_iter, q_start=cur.q, dyn=hht)
    v, a = hht.kin(ev.q)
    cur.lam, cur.zp, cur.off = lam, zp, off
    if st is not None:
        cur.state = st
    cur = _commit(sy, cur, ev, at_rest=False)
    cur.v, cur.a = v, a
    cur.ke = 0.5 * float(v @ (Mr @ v))
    cur.time += h
    return cur, its, res


def lowest_frequency(K: sp.spmatrix, Mr: sp.spmatrix) -> float:
    """Lowest natural circular frequency ``ω₁`` (rad/s) of ``(K_sym, M)`` by shift-invert Lanczos."""
    Ks = sp.csc_matrix(0.5 * (K + K.T))
    n = Ks.shape[0]
    try:
        if n <= 3:
            import scipy.linalg as sla

            w = sla.eigh(Ks.toarray(), Mr.toarray(), eigvals_only=True)
        else:
            # a fixed start vector: ARPACK's default is random, and the time step (so the crossing's
            # path and the force trace) would differ from run to run
            w = spla.eigsh(Ks, k=1, M=sp.csc_matrix(Mr), sigma=0.0, which="LM", return_eigenvectors=False,
                           v0=np.linspace(1.0, 2.0, n))
        w = np.asarray(w)[np.asarray(w) > 0]
        if len(w):
            return float(np.sqrt(w.min()))
    except Exception:  # noqa: BLE001 — an eigen-solver failure falls back to the diagonal estimate
        pass
    d = Ks.diagonal() / np.maximum(Mr.diagonal(), 1e-300)
    return float(np.sqrt(np.min(d[d > 0]))) if np.any(d > 0) else 1.0


def _cross(sy, cur: _Cursor, target, cr: Crossing, Mr, *, tol, max_iter) -> _Cursor:
    """Cross an increment by damped HHT-α dynamics, then polish by quasi-static Newton (see Crossing)."""
    # the time scale of the motion that follows: the lowest frequency without the friction's
    # stick stiffness (a node that breaks loose moves on the structure's own stiffness)
    K = cur.ev.K
    if sy.setup is not None:
        full = sy.setup
        sy.setup = replace(full, kt=full.kt * FREE_SLIP)
        try:
            K = sy.evaluate(cur.q, cur.lam, cur.zp, cur.off, cur.state, stick=True).K
        finally:
            sy.setup = full
    w1 = lowest_frequency(K, Mr)
    period = 2 * np.pi / w1
    dt = period / cr.steps_per_period
    dp = Dynamics(alpha=cr.alpha, mass_damping=2 * cr.damping_ratio * w1)
    Cr = (dp.mass_damping * Mr).tocsc()
    lam1, zp1, off1 = target
    start = (cur.lam, cur.zp.copy(), cur.off.copy())
    cur.v = np.zeros_like(cur.q)
    cur.a = np.zeros_like(cur.q)
    t0 = cur.time
    n_max = int(cr.max_periods * cr.steps_per_period)
    ffloor = sy.floors[0]
    polished = None
    for k in range(n_max):
        f = min(1.0, (k + 1) / cr.ramp_steps)
        lam = start[0] + f * (lam1 - start[0])
        zp = start[1] + f * (zp1 - start[1])
        off = start[2] + f * (off1 - start[2])
        cur = _dynamic_increment(sy, cur, (lam, zp, off), dt, dp, Mr, Cr, tol=tol, max_iter=max_iter,
                                 max_cuts=6)
        if f >= 1.0:
            ke = 0.5 * float(cur.v @ (Mr @ cur.v))
            rn = float(np.linalg.norm(cur.ev.R))
            if ke <= 1e-10 * max(cur.ev.energy, 1e-300) and rn <= max(1e-6 * cur.ev.scale, ffloor):
                break
            if (cr.polish_every and (k + 1 - cr.ramp_steps) % cr.polish_every == 0
                    and ke <= cr.polish_ke * max(cur.ev.energy, 1e-300)):
                polished = _polish(sy, cur, (lam1, zp1, off1), cr, tol=tol)
                if polished is None:
                    continue
                break
    else:
        raise SolverError(f"dynamic crossing did not settle in {cr.max_periods} periods")
    log.info("crossed dynamically in %d steps of %.3g s%s", k + 1, dt, " (polished while creeping)" if polished else "")
    if polished is not None:
        (ev, its, res), st = polished
    else:
        st = _trial_state(cur)
        ev, its, res = _solve_static(sy, cur.q, lam1, zp1, off1, st, tol=tol, max_iter=max_iter, q_start=cur.q)
    if st is not None:
        cur.state = st
    cur.lam, cur.zp, cur.off = lam1, zp1, off1
    cur = _commit(sy, cur, ev, at_rest=True)
    cur.v = np.zeros_like(cur.q)
    cur.a = np.zeros_like(cur.q)
    cur.ke = 0.0
    cur.time = t0
    cur.ev_its, cur.ev_res = its + k + 1, res
    return cur


def _polish(sy, cur: _Cursor, target, cr: Crossing, *, tol):
    """Quasi-static Newton from a crossing's nearly resting state (:class:`Crossing`): first with the contact
    points as they move (the equilibrium the skin creeps to), then, with ``cr.polish_at_rest``, with every
    point at rest (static friction tests each one). ``((ev, its, res), state)`` of the first that converges,
    or ``None``."""
    lam1, zp1, off1 = target
    states = [_trial_state(cur)]
    if cr.polish_at_rest and cur.state is not None and cur.state.sliding.any():
        states.append(_at_rest(_trial_state(cur)))
    for st in states:
        try:
            return _solve_static(sy, cur.q, lam1, zp1, off1, st, tol=tol, max_iter=cr.polish_iter, q_start=cur.q), st
        except SolverError as exc:
            log.info("polish %s failed: %s", "with the points at rest" if st is not states[0] else "while moving", exc)
    return None


def _record(sy, hist: ContactHistory, cur: _Cursor, step, inc, its, res, dyn) -> None:
    ev = cur.ev
    hist.step.append(step)
    hist.increment.append(inc)
    hist.time.append(cur.time)
    hist.z.append(ev.z[: sy.nu].copy())
    hist.reactions.append(sy.reactions(ev, cur.lam))
    c = ev.contact
    if c is not None:
        hist.normal_N.append(c.total_normal())
        hist.tangential_N.append(c.friction.sum(axis=0))
        hist.surface_force.append(c.force.sum(axis=0))
        hist.node_force.append(c.force.copy())
        hist.sliding.append(sy.setup.nodes[c.slip & c.active])
        hist.in_contact.append(sy.setup.nodes[c.active])
        hist.max_penetration.append(_penetration(ev))
    else:
        hist.normal_N.append(0.0)
        hist.tangential_N.append(np.zeros(3))
        hist.surface_force.append(np.zeros(3))
        hist.node_force.append(np.zeros((0, 3)))
        hist.sliding.append(np.zeros(0, np.int64))
        hist.in_contact.append(np.zeros(0, np.int64))
        hist.max_penetration.append(0.0)
    hist.surface_offset.append(np.asarray(cur.off, float).copy())
    hist.dissipation.append(cur.dissipation)
    hist.energy.append(ev.energy)
    hist.kinetic.append(cur.ke)
    hist.iterations.append(int(its))
    hist.residuals.append(list(res))
    hist.dynamic.append(bool(dyn))
    hist.latched.append(cur.latched)
    cur.latched = 0
