"""Node-to-surface frictional contact: normal penalty or augmented Lagrangian, Coulomb friction
by return mapping, and its consistent tangent — all contact nodes at once.

Notation (per contact node; ``x`` its current position, ``o`` the surface's offset, ``y = x - o``
the position in the surface's frame; :mod:`~kiriskin.sim.contact.surfaces` for ``g, G, H``):

* Normal: pressure function ``p_n = ⟨λ_n - κ g⟩`` (``λ_n = 0`` for the penalty method; the
  Uzawa multiplier of the augmented Lagrangian otherwise), normal force on the body
  ``f_N = p_n G``, of magnitude ``p = p_n |G|``. On a nonlinear foundation (penalty method)
  ``p_n = f(-g)``, the foundation's force ``A σ(-g/t)``, and ``κ`` in the tangent below is its
  slope ``f'(-g) = A σ'(-g/t)/t`` (:mod:`~kiriskin.sim.contact.foundation`); a Winkler layer is
  the penalty law with ``κ = E A/t``. On a coupled foam (:class:`~kiriskin.sim.contact.pasternak.Pasternak`)
  the ``p_n`` of all points are one complementarity problem's forces, and ``∂p_n/∂x`` adds blocks
  between points to the tangent (``ContactResponse.coupling``).
* Tangential: with ``ν = G/|G|``, ``P = I - ν νᵀ`` and the committed slip anchor ``a`` (in
  the surface frame), the elastic predictor is ``t* = -κ_t P (y - a)``. If ``|t*| ≤ µ p`` the
  node sticks and ``t = t*``; otherwise it slips and the radial return gives
  ``t = µ_k p t*/|t*|``. The test coefficient ``µ`` is ``µ_s`` for a node at rest at the last
  committed state and ``µ_k`` for a node that was sliding (dynamics); a quasi-static increment
  starts at rest unless ``Contact.kinetic_persists`` (then a node that slipped is still sliding).
  After convergence the anchor is committed: ``a ← y + t/κ_t`` when
  slipping (the elastic part of the tangential gap is ``-t/κ_t``), ``a ← y`` when out of contact.
* Force of the surface on the body ``f = f_N + t`` (this is the sign of every reported
  tangential force: what the surface exerts on the body, so dragging the surface along ``+x``
  under a body at rest gives friction along ``+x``).
* Candidates: the gaps of all contact nodes are computed at once; on a rough plane (with
  ``candidates``: in the driver) only the nodes whose gap's lower bound — the plane's gap less a bound
  of the profile's height, ``Σ|a_m|`` or the height last evaluated under the node plus the largest
  slope times its move since — is below the gap at which they would press evaluate the profile;
  the others keep the lower bound as their gap.
  The active set is ``p_n > 0``; derivatives are formed for it only.
* Consistent tangent ``K_c = -∂f/∂x`` (3 × 3 per node), exact including the curvature of the
  surface (``H``, ``∂ν/∂x = P H/|G|``):
  ``∂f_N = -κ G Gᵀ + p_n H``, ``∂p = -κ |G| G + p_n H ν``,
  ``∂t* = -κ_t (P - ν (∂νᵀ r) - (ν·r) ∂ν)`` with ``r = y - a``, and in slip
  ``∂t = µ_k (d ∂pᵀ + p (I - d dᵀ) ∂t*/|t*|)``, ``d = t*/|t*|`` — unsymmetric (``d ∂pᵀ``), so
  a tangent with frictional contact is factorised by the LU, never by Cholesky.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal, Sequence

import numpy as np

from kiriskin.errors import AnalysisError, bad_value
from kiriskin.sim import vec3
from kiriskin.sim.contact.foundation import Foundation, tributary_area
from kiriskin.sim.contact.quadrature import CornerRefinement, check_subdivisions
from kiriskin.sim.contact.surfaces import Plane, RoughPlane

#: Default normal penalty as a multiple of the median axial bar stiffness ``EA/L`` of the model.
DEFAULT_PENALTY_FACTOR: float = 10.0
#: Default tangential penalty as a fraction of the normal one.
DEFAULT_TANGENTIAL_RATIO: float = 1.0
#: Uzawa updates of the augmented Lagrangian per increment, at most.
MAX_UZAWA: int = 30


@dataclass(frozen=True)
class Contact:
    """Frictional contact of model nodes with one rigid surface (parameters; see module docstring).

    ``nodes``: node indices or ``"all"``; ``mu`` static and ``mu_kinetic`` (default ``mu``)
    kinetic Coulomb coefficients, ``mu >= mu_kinetic >= 0``; ``method`` ``"penalty"`` or
    ``"augmented"`` (Uzawa updates until the largest penetration is at most ``gap_tol`` mm);
    ``penalty`` N/mm per node (``None``: ``DEFAULT_PENALTY_FACTOR`` × the median ``EA/L`` of the
    bars); ``tangential_penalty`` (``None``: the normal penalty); ``foundation`` a
    :class:`~kiriskin.sim.contact.foundation.Winkler` layer, whose stiffness ``E A_i / t`` replaces
    the penalty, or a nonlinear foam (:class:`~kiriskin.sim.contact.foundation.CrushableFoam`,
    :class:`~kiriskin.sim.contact.foundation.TabulatedFoam`), whose force ``A_i σ(δ/t)`` replaces
    the penalty law (its initial stiffness ``E A_i / t`` sets the tangential penalty); ``area``: the
    tributary areas in mm², scalar or per contact node; ``None``: from the model's panels;
    ``subdivisions``: 1, contact at the nodes; ``s > 1``, at the points of a lattice of ``s``
    subdivisions per edge on every facet of the model (:mod:`kiriskin.sim.contact.quadrature`: the
    foam's pressure integrated over the facets and their edges; the facets whose nodes are all in
    ``nodes``; the areas are the lattice's, so ``area`` must be ``None``); ``corner``: finer points
    where the foam can reach (:class:`~kiriskin.sim.contact.quadrature.CornerRefinement`, facet points
    then even with ``subdivisions`` 1).
    """

    surface: Plane | RoughPlane
    nodes: Sequence[int] | np.ndarray | str = "all"
    mu: float = 0.0
    mu_kinetic: float | None = None
    method: Literal["penalty", "augmented"] = "penalty"
    penalty: float | None = None
    tangential_penalty: float | None = None
    #: with ``tangential_penalty=None``: the tangential penalty of each node as a multiple of its normal
    #: one (a stiffer one shortens the elastic stick range, about ``µ δ / ratio`` at a penetration ``δ``)
    tangential_ratio: float = DEFAULT_TANGENTIAL_RATIO
    gap_tol: float = 1e-4
    foundation: Foundation | None = None
    area: float | np.ndarray | None = None
    #: ``True``: a node that slipped in a quasi-static increment is still sliding at the next one of the
    #: same step (kinetic friction tests it; a node that sticks comes to rest; every step starts at rest,
    #: as a stroke's reversal passes through zero velocity, and so does an increment the sliding state
    #: cannot follow, a snap: the driver), for a body sliding continuously along the
    #: surface (the friction drag); ``False``: every quasi-static increment starts at rest (static friction
    #: tests every node), so a spring-dragged block slips, stops and reloads: a saw-tooth
    kinetic_persists: bool = False
    subdivisions: int = 1
    corner: CornerRefinement | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.surface, (Plane, RoughPlane)):
            raise bad_value("surface", "a Plane or RoughPlane", self.surface)
        mk = self.mu if self.mu_kinetic is None else self.mu_kinetic
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise bad_value("mu", "mu >= 0", self.mu)
        if not (np.isfinite(mk) and 0 <= mk <= self.mu):
            raise bad_value("mu_kinetic", f"0 <= mu_kinetic <= mu = {self.mu}", mk)
        object.__setattr__(self, "mu_kinetic", float(mk))
        if self.method not in ("penalty", "augmented"):
            raise bad_value("method", "'penalty' or 'augmented'", self.method)
        if not (np.isfinite(self.tangential_ratio) and self.tangential_ratio > 0):
            raise bad_value("tangential_ratio", "tangential_ratio > 0", self.tangential_ratio)
        for key in ("penalty", "tangential_penalty"):
            v = getattr(self, key)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise bad_value(key, f"{key} > 0 or None", v)
        if not (np.isfinite(self.gap_tol) and self.gap_tol > 0):
            raise bad_value("gap_tol", "gap_tol > 0", self.gap_tol)
        if self.foundation is not None and not isinstance(self.foundation, Foundation):
            raise bad_value("foundation", "a Winkler, CrushableFoam, TabulatedFoam or None", self.foundation)
        if self.foundation is not None and self.method != "penalty":
            raise bad_value("method", "'penalty' with a foundation (its penetration is the foam's "
                            "compression)", self.method)
        if isinstance(self.nodes, str) and self.nodes != "all":
            raise bad_value("nodes", "node indices or 'all'", self.nodes)
        check_subdivisions("subdivisions", self.subdivisions)
        if self.corner is not None and not isinstance(self.corner, CornerRefinement):
            raise bad_value("corner", "a CornerRefinement or None", self.corner)
        if self.facet_contact and self.area is not None:
            raise bad_value("area", "None with subdivisions > 1 or a corner refinement (the facet points' areas "
                            "are the lattice's)",
                            "given")

    @property
    def facet_contact(self) -> bool:
        """The foam meets facet points (``subdivisions > 1`` or a ``corner`` refinement), not the nodes."""
        return self.subdivisions > 1 or self.corner is not None

    def setup(self, model) -> "ContactSetup":
        """Resolve the contact points (the nodes, or the facet points) and their penalties on ``model``."""
        n = model.n_nodes
        idx = (np.arange(n) if isinstance(self.nodes, str)
               else np.unique(np.asarray(self.nodes, dtype=np.int64).reshape(-1)))
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise bad_value("Contact.nodes", f"node indices in [0, {n})", (int(idx.min()), int(idx.max())))
        W = facet = None
        if self.facet_contact:
            idx, area, W, facet = self._facet_points(model, idx)
        elif self.foundation is not None:
            area = tributary_area(model)[idx] if self.area is None else np.broadcast_to(
                np.asarray(self.area, float), idx.shape).copy()
            if np.any(~(area > 0)):
                raise bad_value("Contact.area", "tributary areas > 0", area[~(area > 0)][:3])
        if self.foundation is not None:
            kappa = self.foundation.stiffness(area)  # the initial (small-strain) stiffness E A / t
        else:
            area = None
            kappa = np.full(len(idx), default_penalty(model) if self.penalty is None else float(self.penalty))
        kt = (kappa * self.tangential_ratio if self.tangential_penalty is None
              else np.full(len(idx), float(self.tangential_penalty)))
        return ContactSetup(self, idx, kappa, kt, area=area, W=W, facet=facet)

    def _facet_points(self, model, idx: np.ndarray):
        """``(ids, area, W, facet)`` of the facet points whose nodes are all in ``idx``."""
        from kiriskin.sim.contact.quadrature import facet_points

        fp = facet_points(model, self.subdivisions, self.corner)
        inside = np.zeros(model.n_nodes, bool)
        inside[idx] = True
        W = fp.W.tocsr()
        # a point whose nodes are all contact nodes (a facet of contact nodes)
        keep = np.flatnonzero(np.minimum.reduceat(inside[W.indices].astype(np.int64), W.indptr[:-1]) > 0)
        return fp.ids(model.n_nodes)[keep], fp.area[keep], W[keep], fp.facet[keep]


def default_penalty(model) -> float:
    """``DEFAULT_PENALTY_FACTOR`` × the median ``EA/L`` of the bars (N/mm)."""
    if len(model.bars):
        L = np.linalg.norm(model.nodes[model.bars[:, 1]] - model.nodes[model.bars[:, 0]], axis=1)
        return DEFAULT_PENALTY_FACTOR * float(np.median(model.bar_area * model.bar_modulus / L))
    raise AnalysisError("Contact.penalty is needed for a model without bars")


@dataclass(frozen=True)
class ContactSetup:
    """A :class:`Contact` resolved on a model: node indices, normal and tangential penalties (with a
    foundation ``kappa`` is its initial stiffness ``E A/t``), and the tributary ``area`` of each
    contact node (mm², with a foundation; ``None`` otherwise)."""

    contact: Contact
    nodes: np.ndarray
    kappa: np.ndarray
    kt: np.ndarray
    #: on a rough surface, evaluate the profile at the candidates only (module docstring; the driver's)
    candidates: bool = False
    area: np.ndarray | None = None
    #: (n, N) interpolation of the contact points from the nodes (``Contact.subdivisions > 1``; ``nodes``
    #: are then the points' ids: a node's index, or ``N + k`` for a point between nodes); ``None``: the
    #: contact points are the nodes ``nodes``
    W: object = None
    #: per contact point, a facet (index into ``model.panels``) it lies on (facet points only)
    facet: np.ndarray | None = None
    #: the rough surface's heights last evaluated under each point (``respond``'s candidate bound; a
    #: cache, not state: any value gives the same forces)
    heights: dict = field(default_factory=dict, compare=False, repr=False)

    def points(self, X: np.ndarray) -> np.ndarray:
        """The contact points' values (n, 3) of a nodal field ``X`` (N, 3): positions, displacements."""
        return X[self.nodes] if self.W is None else self.W @ X

    def points_at(self, X: np.ndarray, rows) -> np.ndarray:
        """``points(X)[rows]``, interpolating those points only (each row is its own sum: the same numbers)."""
        return X[self.nodes[rows]] if self.W is None else self.W[rows] @ X

    def to_nodes(self, f: np.ndarray, n_nodes: int) -> np.ndarray:
        """Point forces ``f`` (n, 3) as nodal forces (N, 3) (``Wᵀ f``)."""
        if self.W is None:
            out = np.zeros((n_nodes, 3))
            np.add.at(out, self.nodes, f)
            return out
        return np.asarray(self.W.T @ f)

    @property
    def anchor_nodes(self) -> np.ndarray:
        """Per contact point: a node it moves with (the node itself, or the first of its facet's)."""
        return self.nodes if self.W is None else self.W.indices[self.W.indptr[:-1]]

    @property
    def nonlinear(self) -> bool:
        """True when the normal law is a nonlinear foundation's (not the penalty ``κ ⟨-g⟩``)."""
        f = self.contact.foundation
        return f is not None and not f.linear

    @property
    def coupled(self) -> bool:
        """True when the foundation couples the points' forces (a Pasternak foam)."""
        f = self.contact.foundation
        return f is not None and f.coupled

    @property
    def n(self) -> int:
        return len(self.nodes)

    def initial_state(self, x: np.ndarray, offset) -> "ContactState":
        """State at positions ``x`` (N, 3) of all nodes: anchors where the nodes are, at rest."""
        y = self.points(x) - np.asarray(offset, float)
        return ContactState(y.copy(), np.zeros(self.n, bool), np.zeros(self.n))


@dataclass(frozen=True)
class ContactState:
    """History per contact node, committed at convergence: slip ``anchor`` (n, 3, surface frame),
    ``sliding`` (kinetic friction applies), Uzawa multiplier ``lam`` (N)."""

    anchor: np.ndarray
    sliding: np.ndarray
    lam: np.ndarray


@dataclass(frozen=True)
class ContactResponse:
    """Contact forces at one configuration (arrays over the contact nodes; ``K`` over the active ones)."""

    gap: np.ndarray
    active: np.ndarray  # bool (n,)
    slip: np.ndarray  # bool (n,)
    force: np.ndarray  # (n, 3) total force of the surface on each node
    normal_force: np.ndarray  # (n, 3)
    friction: np.ndarray  # (n, 3)
    pressure: np.ndarray  # p = p_n |G| (n,)
    trial_norm: np.ndarray  # |t*| (n,)
    K: np.ndarray | None  # (n_active, 3, 3) = -∂f/∂x
    normal: np.ndarray  # mean-plane normal of the surface
    #: a coupled foam's (Pasternak) blocks ``-∂f_m/∂x_i`` between active points ``m ≠ i`` (n_active, n_active,
    #: 3, 3), with a zero diagonal (those blocks are in ``K``)
    coupling: np.ndarray | None = None
    #: a coupled foam's heights of the points above its *depressed* surface (``Solution.clearance``): where a
    #: point out of contact may land (its ``gap`` is to the undeformed surface, which a dip lowers)
    clearance: np.ndarray | None = None

    def total_normal(self) -> float:
        """Total normal force on the surface (N, along the plane's normal; positive in compression)."""
        return float(np.sum(self.normal_force @ self.normal))


def respond(setup: ContactSetup, x: np.ndarray, offset, state: ContactState, *,
            tangent: bool = True, stick: bool = False) -> ContactResponse:
    """Contact forces (and tangent) of the contact nodes at positions ``x`` (n, 3) of those nodes.

    ``stick``: every active node sticks (the tangent of a state at rest, for the predictor of the
    next increment: at a committed slipping node ``|t*| = µ p`` exactly, on the cone).
    """
    c = setup.contact
    surf = c.surface
    off = np.asarray(offset, float)
    n = setup.n
    if isinstance(surf, RoughPlane) and setup.candidates:
        # candidates: the plane's gap less a bound of the profile's height is a lower bound of the gap;
        # nodes farther keep that bound as their gap (they are out of contact). The
        # height bound is the profile's largest, or — where the node's height was last evaluated at r'
        # — that height plus the largest slope times the node's move in the plane since
        gp = surf.plane.gap(x, off, derivatives=False)[0]
        r = x - surf.plane.point - off
        ub = np.full(n, surf.bound)
        memo = setup.heights
        if memo.get("r") is not None and memo["r"].shape == r.shape:
            dr = r - memo["r"]
            dr -= np.outer(dr @ surf.plane.normal, surf.plane.normal)
            ub = np.minimum(ub, memo["h"] + memo["slope"] * np.linalg.norm(dr, axis=1))
        g = gp - ub
        # exact where the node may press (its lower bound below the gap at which it would: 0, or λ/κ
        # with an augmented multiplier); the driver's step limit evaluates the others it needs itself
        near = np.flatnonzero(g < np.maximum(state.lam / setup.kappa, 0.0))
        if len(near):
            g[near] = surf.gap(x[near], off, derivatives=False)[0]
            if memo.get("r") is None or memo["r"].shape != r.shape:
                memo.update(r=r.copy(), h=np.full(n, np.inf), slope=surf.slope_bound)
            memo["r"][near], memo["h"][near] = r[near], gp[near] - g[near]
    else:
        g, _, _ = surf.gap(x, off, derivatives=False)
    found = setup.contact.foundation if setup.nonlinear else None
    normal = surf.normal  # a rough plane's is its mean plane's
    sol = None
    if setup.coupled:  # a foam with shear: the forces of all points at once
        sol = _coupled(setup, x, g, normal, tangent)
        pn_all = sol.force
    elif found is not None:  # a nonlinear foam: its force A σ(δ/t) at the penetration δ = -g (penalty method)
        pn_all = found.force(setup.area, -g)
    else:
        pn_all = state.lam - setup.kappa * g
    active = pn_all > 0.0
    f = np.zeros((n, 3))
    fN = np.zeros((n, 3))
    ft = np.zeros((n, 3))
    pres = np.zeros(n)
    tnorm = np.zeros(n)
    slip = np.zeros(n, bool)
    K = coupling = None
    ia = np.flatnonzero(active)
    clearance = None if sol is None else sol.clearance
    if len(ia) == 0:
        return ContactResponse(g, active, slip, f, fN, ft, pres, tnorm, np.zeros((0, 3, 3)) if tangent else None,
                               normal, None, clearance)
    xa = x[ia]
    flat = isinstance(surf, Plane)  # a plane's gap has no curvature: H = 0, and every term with it vanishes
    _, G, H = surf.gap(xa, off, hessian=not flat)
    kt = setup.kt[ia]
    pn = pn_all[ia]
    # ∂p_n/∂(-g): the penalty, or the foam's slope A σ'(δ/t)/t at the active nodes
    if sol is not None:  # ∂p_n/∂x comes from the coupled solve, below
        kap = np.zeros(len(ia))
    else:
        kap = setup.kappa[ia] if found is None else found.force_derivative(setup.area[ia], -g[ia])
    Gn = vec3.norm(G)
    nu = G / Gn[:, None]
    p = pn * Gn
    r = (xa - off) - state.anchor[ia]
    nr = vec3.dot(nu, r)
    e = r - nr[:, None] * nu
    t_tr = -kt[:, None] * e
    tn = vec3.norm(t_tr)
    mu_test = np.where(state.sliding[ia], c.mu_kinetic, c.mu)
    sl = (tn > mu_test * p) & (not stick)
    d = np.where(tn[:, None] > 0, t_tr / np.where(tn > 0, tn, 1.0)[:, None], 0.0)
    t = np.where(sl[:, None], (c.mu_kinetic * p)[:, None] * d, t_tr)
    fNa = pn[:, None] * G
    fN[ia], ft[ia], f[ia] = fNa, t, fNa + t
    pres[ia], tnorm[ia], slip[ia] = p, tn, sl
    if tangent:
        I3 = np.eye(3)
        P = I3 - nu[:, :, None] * nu[:, None, :]
        dfN = -kap[:, None, None] * G[:, :, None] * G[:, None, :]
        dp = -(kap * Gn)[:, None] * G
        Pt = P
        if not flat:  # the curvature's parts (each an exact zero on a plane)
            dfN = dfN + pn[:, None, None] * H
            dp = dp + pn[:, None] * np.einsum("nij,nj->ni", H, nu)
            Dnu = np.einsum("nij,njk->nik", P, H) / Gn[:, None, None]
            rDnu = np.einsum("ni,nij->nj", r, Dnu)
            Pt = P - nu[:, :, None] * rDnu[:, None, :] - nr[:, None, None] * Dnu
        dtt = -kt[:, None, None] * Pt
        safe = np.where(tn > 0, tn, 1.0)
        dts = c.mu_kinetic * (d[:, :, None] * dp[:, None, :]
                              + (p / safe)[:, None, None] * np.einsum(
                                  "nij,njk->nik", I3 - d[:, :, None] * d[:, None, :], dtt))
        dt = np.where(sl[:, None, None], dts, dtt)
        K = -(dfN + dt)
        if sol is not None:  # -∂f_m/∂x_i = -a_m ⊗ ∂P_m/∂x_i, a_m = ∂f_m/∂P_m (the normal and, slipping, µk)
            a = G + np.where(sl, c.mu_kinetic * Gn, 0.0)[:, None] * d
            Q = sol.derivative(G)
            B = -a[:, None, :, None] * Q[:, :, None, :]
            own = np.arange(len(ia))
            K = K + B[own, own]
            B[own, own] = 0.0
            coupling = B
    return ContactResponse(g, active, slip, f, fN, ft, pres, tnorm, K, normal, coupling, clearance)


def coupled_forces(setup: "ContactSetup", x: np.ndarray, rows: np.ndarray, offset, surface=None) -> np.ndarray:
    """A coupled foam's normal forces (N) at the contact points ``rows`` of ``setup`` at positions ``x`` (those
    rows'), the problem solved over those points alone (all the pressed points: the others do not touch);
    ``surface``: the foam's (default the contact's)."""
    from kiriskin.sim.contact.pasternak import in_plane, solve

    surf = setup.contact.surface if surface is None else surface
    delta = -surf.gap(x, offset, derivatives=False)[0]
    return solve(setup.contact.foundation, in_plane(x, surf.normal), setup.area[rows], delta).force


def _coupled(setup: "ContactSetup", x: np.ndarray, g: np.ndarray, normal, tangent: bool):
    """The coupled foam's solution at the points ``x`` with gaps ``g`` on the foam of mean-plane ``normal``, from
    the last active set (a cache)."""
    from kiriskin.sim.contact.pasternak import in_plane, solve

    memo = setup.heights
    guess = memo.get("coupled_active")
    if guess is not None and guess.shape != g.shape:
        guess = None
    sol = solve(setup.contact.foundation, in_plane(x, normal), setup.area, -g, guess=guess, tangent=tangent)
    memo["coupled_active"] = sol.active.copy()
    return sol


def commit(setup: ContactSetup, x: np.ndarray, offset, state: ContactState, resp: ContactResponse, *,
           at_rest: bool) -> tuple[ContactState, np.ndarray]:
    """The state after a converged increment and the friction dissipation of each node (N·mm).

    ``at_rest``: a quasi-static increment ends with every node at rest (static friction next);
    otherwise (a dynamic step) a node that slipped stays on kinetic friction.
    """
    y = x - np.asarray(offset, float)
    anchor = state.anchor.copy()
    sl = resp.slip & resp.active
    new = np.where(sl[:, None], y + resp.friction / setup.kt[:, None], anchor)
    new = np.where(resp.active[:, None], new, y)  # out of contact: anchored where it is
    # the slip is the anchor's move in the tangent plane: its normal part is the node pressing deeper
    # (or rising) while it stuck, which the tangential law never sees (t* = -κ_t P (y - a))
    fn = vec3.norm(resp.normal_force)
    nu = np.where(fn[:, None] > 0, resp.normal_force / np.where(fn > 0, fn, 1.0)[:, None], 0.0)
    step = new - anchor
    slip = step - vec3.dot(step, nu)[:, None] * nu
    dissipated = np.where(sl, vec3.norm(resp.friction) * vec3.norm(slip), 0.0)
    sliding = sl if (not at_rest or setup.contact.kinetic_persists) else np.zeros(setup.n, bool)
    return replace(state, anchor=new, sliding=sliding), dissipated


def uzawa(setup: ContactSetup, state: ContactState, resp: ContactResponse) -> ContactState:
    """One Uzawa update of the multipliers, ``λ_n ← ⟨λ_n - κ g⟩``."""
    return replace(state, lam=np.maximum(state.lam - setup.kappa * resp.gap, 0.0))
