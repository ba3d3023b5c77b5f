"""Sparse factorisation of a symmetric tangent in a fill-reducing order fixed per problem.

The tangent of a sheet or tube is the matrix of a two-dimensional mesh graph. SuperLU's
default column ordering (COLAMD, meant for unsymmetric matrices) gives it a fill of about 400
entries per dof at 10⁴ dofs. A minimum-degree order on ``K + Kᵀ`` with SuperLU in symmetric
mode (diagonal pivots preferred, threshold pivoting kept for indefinite tangents) gives 240,
and computed once per problem (:meth:`kiriskin.sim.problem.Problem.factorize`) it costs
nothing at later factorisations: :class:`SymmetricLU` factors ``K[p][:, p]`` in natural order.
A nested-dissection order does little better at these sizes (METIS's has a few per cent less
fill and fewer flops; a plain level-structure bisection has more fill; measured:
docs/notes/README.md): the factorisation's flops grow like ``n^1.8`` (``n^1.6`` in METIS's order)
at 10³–10⁴ dofs.

What does better is a faster kernel for the common case. When the optional ``cvxopt`` is
installed (extra ``kiriskin[cholmod]``), a positive definite tangent — a stable equilibrium —
is factored by CHOLMOD's supernodal ``LLᵀ`` (:class:`SparseCholesky`: the same order, half the
flops, dense blocks by BLAS-3): several times faster than the LU at 10⁴ dofs, and as accurate
(both are backward stable). A tangent that is indefinite (an unstable branch, a snap) or has a
pivot ``L_jj² < CHOLESKY_MIN_PIVOT · K_jj`` (near a mechanism) is left to the LU, so that such
tangents are solved, and exactly singular ones reported, exactly as without ``cvxopt``.

>>> import numpy as np, scipy.sparse as sp
>>> n = 12
>>> K = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
>>> p = np.r_[0:n:2, 1:n:2]
>>> lu = SymmetricLU(K, p)
>>> bool(np.allclose(K @ lu.solve(np.ones(n)), 1.0))
True
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from kiriskin.errors import KiriskinError

#: SuperLU's diagonal pivot threshold in symmetric mode (0: never pivot, 1: partial pivoting).
DIAG_PIVOT_THRESHOLD: float = 0.01
#: A Cholesky pivot ``L_jj²`` below this fraction of ``K_jj`` sends the tangent to the LU: the dof
#: is dependent on the others to within 10⁻¹² (a mechanism, or round-off of an exact zero). Real
#: tangents of the test suite, soft folds included, stay above 5·10⁻⁷.
CHOLESKY_MIN_PIVOT: float = 1e-12
#: Options of cvxopt's CHOLMOD: supernodal ``LLᵀ`` in the given order only (no AMD tried against
#: it) and not post-ordered again, so that the factor's rows are those of ``K[p][:, p]``.
_CHOLMOD_OPTIONS = {"supernodal": 2, "postorder": False, "nmethods": 1}


class SymmetricLU:
    """LU factor of ``K[p][:, p]`` (SuperLU, symmetric mode, natural column order); solves ``K x = b``.

    ``permuted``: ``K[p][:, p]`` (CSC) if the caller has it already.
    """

    def __init__(self, K: sp.spmatrix, perm: np.ndarray, *, permuted: sp.csc_matrix | None = None):
        self.perm = np.asarray(perm)
        Kp = permuted if permuted is not None else sp.csc_matrix(K)[self.perm][:, self.perm].tocsc()
        self.lu = spla.splu(Kp, permc_spec="NATURAL", diag_pivot_thresh=DIAG_PIVOT_THRESHOLD,
                            options=dict(SymmetricMode=True))
        self.shape = Kp.shape

    @property
    def nnz(self) -> int:
        """Entries of the factors L and U."""
        return int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        x = np.empty_like(b)
        x[self.perm] = self.lu.solve(np.ascontiguousarray(b[self.perm]))
        return x


def ldl_pivots(K: sp.spmatrix, perm: np.ndarray) -> np.ndarray | None:
    """The pivots ``D`` of ``K[p][:, p] = L D Lᵀ`` for a symmetric ``K``: the diagonal of SuperLU's ``U``
    in symmetric mode with no pivoting (without row exchanges ``U = D Lᵀ``); by Sylvester's law of
    inertia their signs are those of ``K``'s eigenvalues. ``None`` when the factorisation fails or
    exchanged rows anyway (an exactly zero pivot)."""
    Kp = sp.csc_matrix(K)[perm][:, perm].tocsc()
    n = Kp.shape[0]
    try:
        lu = spla.splu(Kp, permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    except RuntimeError:
        return None
    if not np.array_equal(lu.perm_r, np.arange(n)) or not np.array_equal(lu.perm_c, np.arange(n)):
        return None
    return lu.U.diagonal()


def cvxopt_module():
    """The ``cvxopt`` package with its CHOLMOD module loaded, or ``None`` if it is not installed."""
    try:
        import cvxopt
        import cvxopt.cholmod  # noqa: F401
    except ImportError:
        return None
    return cvxopt


#: CHOLMOD's options are one global dict of cvxopt: calls from several threads (an ensemble or a
#: map on the thread executor) take turns, so no thread restores the options under another's call.
_CHOLMOD_LOCK = threading.RLock()


@contextmanager
def _cholmod_options(cholmod):
    """CHOLMOD options of this module for one call, the caller's (a global dict) restored after it;
    one thread at a time (:data:`_CHOLMOD_LOCK`)."""
    with _CHOLMOD_LOCK:
        old = dict(cholmod.options)
        cholmod.options.update(_CHOLMOD_OPTIONS)
        try:
            yield cholmod
        finally:
            cholmod.options.clear()
            cholmod.options.update(old)


def lower_positions(indptr: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions in a CSC data array of the entries on and below the diagonal, and the position of
    each column's diagonal among those (``-1`` where a column has none).

    >>> import scipy.sparse as sp
    >>> A = sp.csc_matrix([[4.0, 1, 0], [1, 3, 2], [0, 2, 5]])
    >>> low, diag = lower_positions(A.indptr, A.indices)
    >>> A.data[low].tolist(), diag.tolist()
    ([4.0, 1.0, 3.0, 2.0, 5.0], [0, 2, 4])
    """
    n = len(indptr) - 1
    cols = np.repeat(np.arange(n), np.diff(indptr))
    low = np.flatnonzero(indices >= cols)
    diag = np.full(n, -1, np.int64)
    on = indices[low] == cols[low]
    diag[cols[low][on]] = np.flatnonzero(on)
    return low, diag


class CholeskyPattern:
    """The symbolic ``LLᵀ`` analysis (CHOLMOD, through cvxopt) of one fixed CSC pattern, done once.

    ``indptr``, ``indices``: the pattern of the already permuted symmetric matrix (both triangles,
    sorted, with its diagonal); it is factored in natural order. :meth:`factor` takes the data
    array of a matrix on that pattern.
    """

    def __init__(self, cvxopt, indptr: np.ndarray, indices: np.ndarray):
        n = len(indptr) - 1
        self.n = n
        self.low, self.diag = lower_positions(indptr, indices)
        if np.any(self.diag < 0):
            raise KiriskinError("indices must contain every diagonal entry of the pattern, "
                             f"got {int(np.sum(self.diag < 0))} columns without one")
        cols = np.repeat(np.arange(n), np.diff(indptr))[self.low]
        self._cvx = cvxopt
        self._values = cvxopt.matrix(np.zeros(len(self.low)))  # the factor's values, written in place
        self._A = cvxopt.spmatrix(np.ones(len(self.low)), indices[self.low].astype(np.int64),
                                  cols.astype(np.int64), (n, n))
        with _cholmod_options(cvxopt.cholmod) as ch:
            self._F = ch.symbolic(self._A, p=cvxopt.matrix(np.arange(n, dtype=np.int64)), uplo="L")
        self._holder = None  # the SparseCholesky whose numbers are in _F
        self._factor_nnz: int | None = None

    def factor(self, data: np.ndarray, perm: np.ndarray | None = None) -> "SparseCholesky | None":
        """Cholesky factor of the matrix with CSC data ``data`` on this pattern, or ``None`` if it is
        not positive definite or has a pivot ``L_jj² < CHOLESKY_MIN_PIVOT · K_jj``. ``perm``: the
        order ``p`` the pattern is of ``K[p][:, p]`` in, for solves in ``K``'s own numbering."""
        f = SparseCholesky(self, np.asarray(data, dtype=float)[self.low], perm)
        return f if self._numeric(f) else None

    def _numeric(self, f: "SparseCholesky") -> bool:
        """Factor ``f``'s values into the shared numeric factor; ``False`` if they are refused."""
        self._holder = None
        np.frombuffer(self._values, dtype=float)[:] = f.values
        self._A.V = self._values
        with _cholmod_options(self._cvx.cholmod) as ch:
            try:
                ch.numeric(self._A, self._F)
            except ArithmeticError:  # not positive definite (the column where it failed)
                return False
            d = np.frombuffer(ch.diag(self._F), dtype=float)
        kjj = f.values[self.diag]
        if not np.all(d * d >= CHOLESKY_MIN_PIVOT * kjj):
            return False
        self._holder = f
        return True

    def factor_nnz(self, f: "SparseCholesky") -> int:
        """Entries of L, counted once on a separate factor of ``f``'s matrix (reading the factor
        out turns CHOLMOD's supernodal factor into a simplicial one)."""
        if self._factor_nnz is None:
            A = self._cvx.spmatrix(f.values, self._A.I, self._A.J, (self.n, self.n))
            with _cholmod_options(self._cvx.cholmod) as ch:
                F = ch.symbolic(A, p=self._cvx.matrix(np.arange(self.n, dtype=np.int64)), uplo="L")
                ch.numeric(A, F)
                self._factor_nnz = int(len(ch.getfactor(F).V))
        return self._factor_nnz

    def solve(self, f: "SparseCholesky", b: np.ndarray) -> np.ndarray:
        """``K⁻¹ b`` for ``K`` the matrix of ``f`` (factored again first if another matrix has
        been factored on this pattern since)."""
        if self._holder is not f and not self._numeric(f):
            raise RuntimeError("a matrix accepted by the Cholesky factorisation was refused on refactoring")
        B = self._cvx.matrix(np.asfortranarray(b.reshape(self.n, -1)))
        with _cholmod_options(self._cvx.cholmod) as ch:
            ch.solve(self._F, B)
        x = np.array(memoryview(B))  # (n, columns of b)
        return x if b.ndim == 2 else x[:, 0]


class SparseCholesky:
    """``LLᵀ`` factor of one positive definite ``K[p][:, p]`` on a :class:`CholeskyPattern`;
    ``solve(b)`` solves ``K x = b`` (in the original numbering when ``perm`` is given)."""

    def __init__(self, pattern: CholeskyPattern, values: np.ndarray, perm: np.ndarray | None = None):
        self.pattern = pattern
        self.values = values  # lower triangle of K[p][:, p], in the pattern's order
        self.perm = None if perm is None else np.asarray(perm)
        self.shape = (pattern.n, pattern.n)

    @property
    def nnz(self) -> int:
        """Entries of the factor L (the same for every matrix on the pattern)."""
        return self.pattern.factor_nnz(self)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        if self.perm is None:
            return self.pattern.solve(self, b)
        x = np.empty_like(b)
        x[self.perm] = self.pattern.solve(self, b[self.perm])
        return x
