"""Assembly of all elements at once into one sparse matrix with a fixed pattern.

The CSR pattern of the tangent is computed once per model (:class:`Assembler`); each
evaluation scatters the element matrices of all bars and hinges into it with one
``bincount`` (the COO → CSR sum with a precomputed map). No ``K + εI`` shift is ever
added: a mechanism shows as a singular tangent.

>>> import numpy as np
>>> from kiriskin.sim.model import from_panels
>>> nodes = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
>>> from kiriskin.sim.model import Stiffness
>>> m = from_panels(nodes, [[0, 1, 2]], stiffness=Stiffness(E=1.0))
>>> s = evaluate(m, Assembler.from_model(m), np.zeros(9))
>>> float(np.abs(s.force).max()), s.tangent.shape
(0.0, (9, 9))
"""

from __future__ import annotations

import functools

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from kiriskin.sim.bars import bar_response
from kiriskin.sim.dihedral import BLOCK as DIHEDRAL_BLOCK, dihedral, dihedral_later
from kiriskin.sim.model import Model


def element_dofs(conn: np.ndarray) -> np.ndarray:
    """Global dof indices (n_el, 3·nodes) of elements with node connectivity ``conn``."""
    return (3 * conn[:, :, None] + np.arange(3)).reshape(len(conn), 3 * conn.shape[1])


@dataclass(frozen=True)
class Assembler:
    """Fixed CSR pattern of a model's tangent and the scatter map of every element entry."""

    n_dof: int
    bar_dofs: np.ndarray
    hinge_dofs: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    scatter: np.ndarray  # position in the CSR data of each bar entry, then each hinge entry

    @classmethod
    def from_model(cls, model: Model) -> "Assembler":
        n = model.n_dof
        bd, hd = element_dofs(model.bars), element_dofs(model.hinges)
        rows = np.concatenate([np.repeat(bd, 6, axis=1).ravel(), np.repeat(hd, 12, axis=1).ravel()])
        cols = np.concatenate([np.tile(bd, (1, 6)).ravel(), np.tile(hd, (1, 12)).ravel()])
        key = rows.astype(np.int64) * n + cols
        uniq, inverse = np.unique(key, return_inverse=True)
        r, c = np.divmod(uniq, n)
        indptr = np.zeros(n + 1, np.int64)
        np.add.at(indptr, r + 1, 1)
        return cls(n, bd, hd, np.cumsum(indptr), c.astype(np.int64), inverse.astype(np.int64))

    @property
    def nnz(self) -> int:
        return len(self.indices)

    def matrix(self, bar_k: np.ndarray, hinge_k: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices (nb, 6, 6) and (nh, 12, 12) into the fixed CSR pattern."""
        vals = np.concatenate([bar_k.reshape(-1), hinge_k.reshape(-1)])
        data = np.bincount(self.scatter, weights=vals, minlength=self.nnz)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n_dof, self.n_dof))

    def vector(self, bar_f: np.ndarray, hinge_f: np.ndarray) -> np.ndarray:
        """Sum element vectors (nb, 6) and (nh, 12) into a global vector."""
        return (np.bincount(self.bar_dofs.ravel(), weights=bar_f.ravel(), minlength=self.n_dof)
                + np.bincount(self.hinge_dofs.ravel(), weights=hinge_f.ravel(), minlength=self.n_dof))

    def matvec(self, bar_k: np.ndarray, hinge_k: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``K v`` from the element matrices, without assembling ``K``."""
        return self.vector(np.einsum("eij,ej->ei", bar_k, v[self.bar_dofs]),
                           np.einsum("eij,ej->ei", hinge_k, v[self.hinge_dofs]))


@dataclass(frozen=True)
class ReducedAssembler:
    """Assembly and reduction ``Tᵀ K T`` in one scatter, on the fixed pattern of the reduced tangent.

    Every element entry ``(i, j)`` of ``K`` contributes ``T[i, a] T[j, b] K_e[i, j]`` to entry
    ``(a, b)`` of the reduced tangent; the list of contributions (``source`` entry, ``weight``)
    and their positions in the reduced CSC data (``scatter``) are computed once per problem, so
    an evaluation is one gather and one ``bincount`` — no product of sparse matrices and no
    full-size ``K``. The result is the CSC matrix of ``Tᵀ K T`` (symmetric) with every
    structural entry kept, zeros included.
    """

    n: int
    indptr: np.ndarray
    indices: np.ndarray
    source: np.ndarray
    weight: np.ndarray | None  # None: all weights are 1
    scatter: np.ndarray
    n_bar_entries: int = 0  # element entries of the bars (36 per bar); the hinges' (144 each) follow
    n_hinge_entries: int = 0

    @classmethod
    def from_assembler(cls, asm: Assembler, Tu: sp.spmatrix) -> "ReducedAssembler":
        Tu = sp.csr_matrix(Tu)
        Tu.sort_indices()
        bd, hd = asm.bar_dofs, asm.hinge_dofs
        rows = np.concatenate([np.repeat(bd, 6, axis=1).ravel(), np.repeat(hd, 12, axis=1).ravel()])
        cols = np.concatenate([np.tile(bd, (1, 6)).ravel(), np.tile(hd, (1, 12)).ravel()])
        rl = np.diff(Tu.indptr)
        ci, cj = rl[rows], rl[cols]
        cnt = ci * cj
        src = np.repeat(np.arange(len(rows)), cnt)
        local = np.arange(len(src)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        a = Tu.indptr[rows[src]] + local // cj[src]
        b = Tu.indptr[cols[src]] + local % cj[src]
        w = Tu.data[a] * Tu.data[b]
        n = Tu.shape[1]
        key = Tu.indices[b].astype(np.int64) * n + Tu.indices[a]  # column-major: CSC order
        uniq, inverse = np.unique(key, return_inverse=True)
        c, r = np.divmod(uniq, n)
        indptr = np.zeros(n + 1, np.int64)
        np.add.at(indptr, c + 1, 1)
        return cls(n, np.cumsum(indptr), r.astype(np.int64), src.astype(np.int64),
                   None if np.all(w == 1.0) else w, inverse.astype(np.int64).ravel(), int(bd.size * 6),
                   int(hd.size * 12))

    @property
    def nnz(self) -> int:
        return len(self.indices)

    @functools.cached_property
    def _parts(self):
        """Per element kind (bars, hinges): the gather of its entries (``None``: every entry in
        order), their weights and their positions in the reduced data (``nnz``: dropped). Where
        every entry goes to one place with weight 1 (``T`` selects dofs: supports, prescribed
        dofs) the element matrices are scattered as they are, with no gather and no copy."""
        nb = self.n_bar_entries
        parts = []
        for sel, offset, size in ((self.source < nb, 0, nb), (self.source >= nb, nb, self.n_hinge_entries)):
            src = self.source[sel] - offset
            pos = self.scatter[sel]
            w = None if self.weight is None else self.weight[sel]
            if w is None and (len(src) == 0 or np.bincount(src, minlength=size).max() <= 1):  # each entry once
                full = np.full(size, self.nnz, np.int64)  # dropped entries go to a spare slot
                full[src] = pos
                parts.append((None, None, full))
            else:
                parts.append((src, w, pos))
        return parts

    def matrix(self, bar_k: np.ndarray, hinge_k: np.ndarray) -> sp.csc_matrix:
        """``Tᵀ K T`` (CSC) from element matrices (nb, 6, 6) and (nh, 12, 12)."""
        data = np.zeros(self.nnz + 1)
        for (src, w, pos), Ke in zip(self._parts, (bar_k, hinge_k)):
            flat = Ke.reshape(-1)
            vals = flat if src is None else flat[src]
            if w is not None:
                vals = vals * w
            if len(pos):
                data += np.bincount(pos, weights=vals, minlength=self.nnz + 1)
        data = data[: self.nnz]
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


@dataclass(frozen=True)
class ElementState:
    """Everything an evaluation at displacement ``u`` produced.

    ``energy_bars``/``energy_hinges`` per element; ``force`` (n_dof,) internal force;
    ``tangent`` CSR (or ``None``); ``bar_strain, bar_stress, bar_modulus`` per bar;
    ``theta, moment, hinge_stiffness`` per hinge.
    """

    energy_bars: np.ndarray
    energy_hinges: np.ndarray
    force: np.ndarray
    tangent: object
    bar_strain: np.ndarray
    bar_stress: np.ndarray
    bar_modulus: np.ndarray
    theta: np.ndarray
    moment: np.ndarray
    hinge_stiffness: np.ndarray
    hinge_grad: np.ndarray

    @property
    def energy(self) -> float:
        return float(self.energy_bars.sum() + self.energy_hinges.sum())


def hinge_laws_apply(model: Model, theta: np.ndarray):
    """Energy, moment and rotational stiffness of every hinge from its own law."""
    W = np.empty_like(theta)
    M = np.empty_like(theta)
    K = np.empty_like(theta)
    for code, law in enumerate(model.hinge_laws):
        sel = model.hinge_law == code
        if np.any(sel):
            W[sel], M[sel], K[sel] = law(theta[sel], model.hinge_rest[sel], model.hinge_k[sel],
                                         model.hinge_length[sel])
    return W, M, K


def element_response(model: Model, u: np.ndarray, *, tangent: bool = True):
    """All element kernels at displacement ``u``, unassembled: ``(bars, θ, ∇θ, ∇²θ, W, M, dM/dθ)``
    (``bars`` a :class:`~kiriskin.sim.bars.BarResponse`; the Hessian ``None`` unless ``tangent``)."""
    X = model.nodes
    x = X + np.asarray(u, dtype=float).reshape(-1, 3)
    br = bar_response(X[model.bars], x[model.bars], model.bar_area, model.bar_modulus, model.bar_law,
                      tangent=tangent)
    theta, grad, hess = dihedral(x[model.hinges], hessian=tangent)
    W, M, dM = hinge_laws_apply(model, theta)
    return br, theta, grad, hess, W, M, dM


def _assemble_state(asm: "Assembler", br, theta, grad, hess, W, M, dM, tangent: bool):
    state = _state(asm, br, theta, grad, W, M, dM)
    return state, br.stiffness, _hinge_tangent(hess, grad, M, dM) if tangent else None


def _state(asm: "Assembler", br, theta, grad, W, M, dM) -> ElementState:
    force = asm.vector(br.force, M[:, None] * grad)
    return ElementState(br.energy, W, force, None, br.strain, br.stress, br.modulus, theta, M, dM, grad)


def _hinge_tangent(hess: np.ndarray, grad: np.ndarray, M: np.ndarray, dM: np.ndarray) -> np.ndarray:
    """The hinges' tangents ``M ∇²θ + dM/dθ ∇θ ∇θᵀ``, formed in ``hess`` (this evaluation's own array)."""
    K_h = hess  # in place: the Hessian is this evaluation's own array, used nowhere else
    for i in range(0, len(K_h), DIHEDRAL_BLOCK):  # in blocks that stay in cache
        j = i + DIHEDRAL_BLOCK
        K_h[i:j] *= M[i:j, None, None]
        K_h[i:j] += (dM[i:j, None] * grad[i:j])[:, :, None] * grad[i:j, None, :]
    return K_h


def element_state(model: Model, asm: "Assembler", u: np.ndarray, *, tangent: bool = True):
    """Energies and internal force at ``u`` (an :class:`ElementState` with ``tangent=None``) and the
    element tangents ``(bar_k (nb, 6, 6), hinge_k (nh, 12, 12))`` (``None`` unless ``tangent``),
    for an assembler of one's own choice (:meth:`Assembler.matrix`, :class:`ReducedAssembler`)."""
    br, theta, grad, hess, W, M, dM = element_response(model, u, tangent=tangent)
    return _assemble_state(asm, br, theta, grad, hess, W, M, dM, tangent)


def element_state_later(model: Model, asm: "Assembler", u: np.ndarray):
    """:func:`element_state` at ``u`` with the element tangents formed only if they are asked for:
    ``(state, tangents)``, ``tangents()`` returning ``(bar_k, hinge_k)`` — the same numbers — formed
    at its first call and kept (a converged Newton iterate's tangent is never used)."""
    X = model.nodes
    x = X + np.asarray(u, dtype=float).reshape(-1, 3)
    br = bar_response(X[model.bars], x[model.bars], model.bar_area, model.bar_modulus, model.bar_law)
    theta, grad, hessian = dihedral_later(x[model.hinges])
    W, M, dM = hinge_laws_apply(model, theta)
    kept = []

    def tangents():
        if not kept:
            kept.append((br.stiffness, _hinge_tangent(hessian(), grad, M, dM)))
        return kept[0]

    return _state(asm, br, theta, grad, W, M, dM), tangents


def evaluate(model: Model, asm: Assembler, u: np.ndarray, *, tangent: bool = True) -> ElementState:
    """Energies, internal force and (optionally) tangent of the model at displacement ``u`` (n_dof,)."""
    state, kb, kh = element_state(model, asm, u, tangent=tangent)
    if not tangent:
        return state
    return replace(state, tangent=asm.matrix(kb, kh))


def energy_by_group(model: Model, state: ElementState) -> dict[str, float]:
    """Total energy of each element kind (bar groups, then hinge groups)."""
    out = {}
    eb = np.bincount(model.bar_group, weights=state.energy_bars, minlength=len(model.bar_groups))
    eh = np.bincount(model.hinge_group, weights=state.energy_hinges, minlength=len(model.hinge_groups))
    for name, v in zip(model.bar_groups, eb):
        out[f"bars_{name}"] = float(v)
    for name, v in zip(model.hinge_groups, eh):
        out[f"hinges_{name}"] = float(v)
    return out
