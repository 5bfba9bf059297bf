"""Sparse symmetric positive definite solves: one factorisation routine for every solver.

Every linear system the design and analysis code solves repeatedly is sparse and symmetric
positive definite: the drag projection's K = C Cᵀ + ε² I, the damped normal equations of the
Levenberg–Marquardt and folding steps, the shifted matrices of the shift-invert eigensolves.
:class:`SPDFactor` factorises them with SuperLU as an LDLᵀ (diagonal pivots, no numerical
pivoting: safe for an SPD matrix) of the symmetrically permuted matrix P A Pᵀ, where P is a
fill-reducing **nested-dissection** ordering computed here (:func:`nested_dissection`).

Why our own ordering. SuperLU's column orderings are made for unsymmetric LU: on the K of a
10,000-vertex Miura mesh COLAMD gives 28 M factor entries (325 MiB, 36 ms per solve) and
MMD(Aᵀ + A) 32 M after a 25 s ordering. Meshes of surfaces have small separators (O(√n)
for a disk), which nested dissection exploits: 19 M entries, 21 ms per solve and a 3× faster
factorisation on the same matrix, in pure numpy/scipy (it runs inside FreeCAD's Python too).
Below :data:`ND_MIN` unknowns SuperLU's own orderings are as good and cheaper, and are kept.

The ordering (:func:`nested_dissection`)
--------------------------------------
George's automatic nested dissection with BFS level structures:

1. Rows whose degree exceeds ``10 √n`` (global constraints such as a fixed scale, which touch
   every variable and would make every separator useless) are ordered last.
2. A connected part S of more than ``leaf`` nodes is split by a level set of a breadth-first
   search started at a pseudo-peripheral node (the farthest node from a minimum-degree node):
   among the levels holding the middle 30–70 % of S the smallest one is the separator L.
   Nodes of L without a neighbour in the next level are moved to the first half, which thins
   the separator without breaking it (edges join only equal or adjacent levels).
3. The order is (first half, second half, separator), each half ordered recursively;
   disconnected parts are ordered one after the other; a part of ≤ ``leaf`` nodes keeps its
   order (it fills in completely anyway).

Orderings depend only on the sparsity pattern. :func:`ordering` caches them by a digest of the
pattern, so the repeated factorisations of a Newton, LM or continuation loop (same pattern, new
values) order once; any permutation is valid for an SPD matrix, so a stale or foreign ordering
could only cost fill, never correctness.

Back ends (:func:`backend`)
---------------------------
Where the factor uses the project's ordering (the nested-dissection path: ``perm`` given,
order ≥ :data:`ND_MIN`, or ``small_ordering="ND"`` — the drag step's K, the folding
corrector's normal equations, the large LM and eigensolver matrices), :class:`SPDFactor`
uses CHOLMOD's supernodal LLᵀ (SuiteSparse, through ``cvxopt.cholmod``) when cvxopt is
installed, with the same ordering handed over (``symbolic(A, p)``, CHOLMOD told to try no
other ordering); its supernodal kernels run dense BLAS on the separators' blocks where
SuperLU runs its LU kernels on the LDLᵀ. SuperLU stays the back end without cvxopt, the
reference of the tests, and the judge of a matrix CHOLMOD finds not positive definite (an
exactly singular SPSD matrix then raises SuperLU's ``RuntimeError`` as before). Measured,
CHOLMOD also wins in place of SuperLU's minimum-degree path (its own AMD ordering, several
times faster to compute than MMD) and in place of the dense Cholesky from order
:data:`CHOLMOD_DENSE_MIN`; below that, and for ``method="dense"`` (the benchmark's
reference), LAPACK stays (docs/method.md §8, "Linear algebra").
``ORIGAMI_SPD_BACKEND=superlu|cholmod|auto`` (read once; :func:`use_backend` changes it in a
block) chooses.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from .. import threads
from ..errors import ParameterError

# the package's thread policy (freecad_origami.threads): one BLAS thread by default, now that
# numpy's and SciPy's BLAS are both loaded; large dense factorisations widen it locally
threads.apply_default()

__all__ = ["nested_dissection", "ordering", "SPDFactor", "spd_solve_operator",
           "small_singular", "backend", "use_backend", "BACKENDS", "BACKEND_ENV"]

#: below this order SuperLU orders (``small_ordering``): measured on the solvers' matrices, its
#: minimum-degree orderings are then as good and cheaper than a Python-level dissection (e.g.
#: 0.05 s instead of 0.3 s for the 8,100-column continuation matrices of BoxPleatPyramid); from
#: here on nested dissection wins on fill, memory and time (49,404-column LM normal equations:
#: 22 M factor entries in 4.5 s against 43 M in 7.6 s; K of the drag step, 38,614 rows: 19 M in
#: 2.2 s against COLAMD's 28 M in 4.2 s and MMD's 32 M in 25 s)
ND_MIN = 20000

#: up to this order a dense Cholesky (LAPACK) is faster than any sparse factorisation (snub
#: dodecahedron's 330-unknown LM steps: initial solution 0.36 s sparse, 0.25 s dense)
DENSE_MAX = 1000

#: why a factor that is *solved with many times* takes nested dissection below ND_MIN too
#: (``small_ordering="ND"``): SuperLU's triangular solves run on its supernodes, and the
#: dissection's separators make large dense supernodes where COLAMD's ordering makes many
#: small ones. Measured on K = C Cᵀ + ε² I of the folded Miura (drag step, same matrix, same
#: run): 3,662 rows (1,024 vertices) 1.03 M factor entries either way, one solve 0.85 ms
#: against 1.31 ms; 9,314 rows (2,500 vertices) 3.43 M against 3.94 M entries, 8.8 ms against
#: 15.4 ms, and a faster factorisation too (0.80 s against 1.21 s). The LM and eigensolver
#: matrices, factorised about as often as they are solved with, keep the rule of ND_MIN.
SOLVE_ORDERING = "ND"

#: with CHOLMOD (:func:`backend`) a sparse matrix from this order on is factorised by CHOLMOD
#: (its AMD ordering) instead of densely. Measured on K of the folded Miura (CPU, Debian's
#: Python, load ≈ 14): order 274, LAPACK 1.7–2.8 ms against CHOLMOD 2.6–3.3 ms; order 422,
#: 3.7–5.7 against 3.6–4.3 ms; order 932, 44–240 ms against 15–17 ms
CHOLMOD_DENSE_MIN = 500

#: parts of at most this many nodes are not dissected further
LEAF = 64

_CACHE: "OrderedDict[bytes, np.ndarray]" = OrderedDict()
_CACHE_SIZE = 16


def _pattern_graph(A):
    """Symmetric 0/1 adjacency of A's pattern without the diagonal (CSR, int8)."""
    C = sp.coo_matrix(A)
    off = C.row != C.col
    r, c = C.row[off], C.col[off]
    n = A.shape[0]
    G = sp.csr_matrix((np.ones(2 * len(r), dtype=np.int8),
                       (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(n, n))
    G.data[:] = 1                    # duplicates were summed
    return G


def _bfs_distance(H, start):
    return csgraph.shortest_path(H, method="D", unweighted=True, indices=[int(start)],
                                 directed=False)[0]


def nested_dissection(A, leaf=LEAF):
    """Fill-reducing symmetric permutation of the sparse matrix A (its pattern only).

    Returns ``perm`` (int array): factorise ``A[perm][:, perm]``. See the module docstring."""
    n = A.shape[0]
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"nested_dissection needs a square matrix, got {A.shape}")
    G = _pattern_graph(A)
    deg = np.diff(G.indptr)
    dense = deg > max(16.0, 10.0 * np.sqrt(n))
    out = []

    def split(S):
        if len(S) <= leaf:
            out.append(S)
            return
        H = G[S][:, S]
        ncomp, label = csgraph.connected_components(H, directed=False)
        if ncomp > 1:
            for c in range(ncomp):
                split(S[label == c])
            return
        far = int(np.argmax(_bfs_distance(H, int(np.argmin(np.diff(H.indptr))))))
        d = _bfs_distance(H, far).astype(np.int64)
        nlev = int(d.max()) + 1
        if nlev < 3:                     # (nearly) a clique: nothing to dissect
            out.append(S)
            return
        count = np.bincount(d, minlength=nlev)
        before = np.cumsum(count) - count
        m = len(S)
        # levels starting within the middle 30–70 % of the part
        cand = np.flatnonzero((before >= 0.3 * m) & (before <= 0.7 * m))
        cand = cand[(cand > 0) & (cand < nlev - 1)]
        if len(cand):
            L = int(cand[np.argmin(count[cand])])
        else:
            L = int(np.clip(np.searchsorted(before + count, m / 2), 1, nlev - 2))
        at = d == L
        touches_next = (H @ (d == L + 1).astype(np.int32)) > 0
        sep = at & touches_next
        split(S[(d < L) | (at & ~touches_next)])
        split(S[d > L])
        out.append(S[sep])

    rest = np.flatnonzero(~dense)
    if len(rest):
        split(rest)
    out.append(np.flatnonzero(dense))
    perm = np.concatenate(out).astype(np.int64)
    assert len(perm) == n
    return perm


def _digest(A):
    A = sp.csr_matrix(A)
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray(A.shape, np.int64).tobytes())
    h.update(np.ascontiguousarray(A.indptr, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(A.indices, dtype=np.int64).tobytes())
    return h.digest()


def ordering(A, cache=True):
    """:func:`nested_dissection` of A, cached by A's sparsity pattern (LRU of 16 patterns)."""
    if not cache:
        return nested_dissection(A)
    key = _digest(A)
    perm = _CACHE.get(key)
    if perm is None:
        perm = nested_dissection(A)
        perm.setflags(write=False)       # shared by every factor of this pattern
        _CACHE[key] = perm
        if len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return perm


#: the back ends of the sparse factor (:func:`backend`); "auto": CHOLMOD when cvxopt imports
BACKENDS = ("auto", "superlu", "cholmod")
#: the environment variable that chooses among :data:`BACKENDS` (read once, on first use)
BACKEND_ENV = "ORIGAMI_SPD_BACKEND"

_requested = None        # the choice in force: one of BACKENDS (None: not read yet)
_cvxopt = None           # (cvxopt, cvxopt.cholmod) once imported; False: not importable
_CM_CACHE: "OrderedDict[bytes, tuple]" = OrderedDict()   # lower-triangle copies, by pattern


def _check_backend(name, where):
    v = str(name).strip().lower()
    if v not in BACKENDS:
        raise ParameterError(f"{where} must be one of {', '.join(BACKENDS)}, not {name!r}")
    return v


def _requested_backend():
    global _requested
    if _requested is None:
        _requested = _check_backend(os.environ.get(BACKEND_ENV, "").strip() or "auto",
                                    BACKEND_ENV)
    return _requested


def _cholmod():
    """(cvxopt, cvxopt.cholmod), or None when cvxopt is not installed (imported on first use:
    the package's start-up does not pay for it)."""
    global _cvxopt
    if _cvxopt is None:
        try:
            import cvxopt
            import cvxopt.cholmod
        except ImportError:
            _cvxopt = False
        else:
            _cvxopt = (cvxopt, cvxopt.cholmod)
            threads.cover_new_libraries()    # its BLAS and OpenMP pools: one thread too
    return _cvxopt or None


def backend():
    """The back end a new sparse factor on the nested-dissection path would use now:
    ``"cholmod"`` or ``"superlu"``. Raises :class:`~freecad_origami.errors.ParameterError`
    for an invalid ``ORIGAMI_SPD_BACKEND``, or when it asks for ``cholmod`` and cvxopt is
    missing."""
    req = _requested_backend()
    if req == "superlu":
        return "superlu"
    if _cholmod() is None:
        if req == "cholmod":
            raise ParameterError(f"{BACKEND_ENV}=cholmod, but cvxopt.cholmod cannot be imported "
                                 "(install cvxopt: pip install cvxopt, or apt python3-cvxopt)")
        return "superlu"
    return "cholmod"


@contextlib.contextmanager
def use_backend(name):
    """Inside the block, new factors use back end ``name`` (one of :data:`BACKENDS`)."""
    global _requested
    name = _check_backend(name, "use_backend: the back end")
    prev = _requested
    _requested = name
    try:
        backend()                        # "cholmod" without cvxopt: the error here
        yield
    finally:
        _requested = prev


def _lower_copy(A):
    """A's lower triangle as a cvxopt ``spmatrix`` (A: canonical CSC). The row and column
    indices of a pattern are made once and cached (the drag's and Newton's repeated
    factorisations share them); only the values are copied for each matrix."""
    cvxopt = _cholmod()[0]
    h = hashlib.blake2b(digest_size=16)
    h.update(np.asarray(A.shape, np.int64).tobytes())
    h.update(A.indptr.tobytes())
    h.update(A.indices.tobytes())
    key = h.digest()
    hit = _CM_CACHE.get(key)
    if hit is None:
        n = A.shape[0]
        cols = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
        rows = A.indices.astype(np.int64)
        keep = np.flatnonzero(rows >= cols)
        hit = (keep, cvxopt.matrix(rows[keep]), cvxopt.matrix(cols[keep]))
        _CM_CACHE[key] = hit
        if len(_CM_CACHE) > _CACHE_SIZE:
            _CM_CACHE.popitem(last=False)
    else:
        _CM_CACHE.move_to_end(key)
    keep, I, J = hit
    return cvxopt.spmatrix(cvxopt.matrix(A.data[keep]), I, J, A.shape)


class _CholmodLLT:
    """CHOLMOD's supernodal LLᵀ of P A Pᵀ with the given ordering P (``perm``); raises
    ``ArithmeticError`` when A is not numerically positive definite."""

    def __init__(self, A, perm):
        cvxopt, cholmod = _cholmod()
        M = _lower_copy(A)
        opts = cholmod.options
        saved = dict(opts)
        # perm given: exactly it (nmethods 1: no AMD/METIS tried beside it); None: CHOLMOD's
        # AMD (nmethods 2 without a perm: AMD only, the same in every build of CHOLMOD).
        # Postordered, which keeps the factor's entries and only renumbers them (see pivots)
        opts.update(supernodal=2, nmethods=1 if perm is not None else 2, postorder=True)
        try:
            if perm is None:
                self.F = cholmod.symbolic(M)
            else:
                self.F = cholmod.symbolic(M, p=cvxopt.matrix(np.asarray(perm, np.int64)))
            cholmod.numeric(M, self.F)
        finally:
            opts.clear()
            opts.update(saved)
        self.n = A.shape[0]

    def solve(self, b):
        cvxopt, cholmod = _cholmod()
        B = cvxopt.matrix(np.asfortranarray(b, dtype=float))
        cholmod.solve(self.F, B)
        return np.array(B).reshape(b.shape)

    def pivots(self):
        """D of the LDLᵀ = diag(L)², indexed like A's rows. CHOLMOD's L is of the postordered
        P A Pᵀ: its final permutation (sys=7, x = P b, applied to 0…n−1) maps them back."""
        cvxopt, cholmod = _cholmod()
        d = np.array(cholmod.diag(self.F)).ravel() ** 2
        P = cvxopt.matrix(np.arange(self.n, dtype=float))
        cholmod.solve(self.F, P, sys=7)
        out = np.empty(self.n)
        out[np.rint(np.array(P).ravel()).astype(np.int64)] = d
        return out

    def nnz(self):
        """Entries of L (its strictly lower part counted twice, like SuperLU's L + U)."""
        L = _cholmod()[1].getfactor(self.F)
        return 2 * int(L.V.size[0]) - self.n


class SPDFactor:
    """LDLᵀ factorisation of a sparse symmetric positive definite matrix A.

    ``perm``: a symmetric ordering to use; default :func:`ordering` (nested dissection) of A
    from order :data:`ND_MIN` on, SuperLU's ``small_ordering`` (``"MMD_AT_PLUS_A"`` or
    ``"COLAMD"``) below — or nested dissection at every order with ``small_ordering="ND"``
    (:data:`SOLVE_ORDERING`, what the drag step asks for) — and a dense Cholesky up to order
    :data:`DENSE_MAX` (unless it finds
    A not numerically positive definite). Raises ``RuntimeError`` (SuperLU's) when it meets
    an exactly zero column — for a positive semi-definite A, an exactly singular one; a matrix
    singular only to rounding, or with NaNs, is not detected (the callers check their
    residuals). ``ValueError`` if ``perm`` is not a permutation. Attributes: ``n``, ``perm`` (None: SuperLU or CHOLMOD ordered), ``nnz``
    (entries of L + U, computed on request; CHOLMOD's supernodal L counts the zeros stored in
    its dense blocks), ``pivots`` (|D| of the LDLᵀ, in A's own row order),
    ``method`` (``"dense"`` or ``"sparse"``: what was used), ``backend`` (``"lapack"``,
    ``"superlu"`` or ``"cholmod"``: who factorised; see :func:`backend` — CHOLMOD's LLᵀ on
    the nested-dissection path when cvxopt is installed, SuperLU when CHOLMOD finds A not
    positive definite).

    ``method``: ``"auto"`` (the rule above), ``"dense"`` (a dense Cholesky at any order —
    the reference the benchmark compares against; falls back to the sparse LDLᵀ when A is not
    numerically positive definite) or ``"sparse"`` (never dense)."""

    METHODS = ("auto", "dense", "sparse")

    def __init__(self, A, perm=None, small_ordering="MMD_AT_PLUS_A", method="auto"):
        if method not in self.METHODS:
            raise ValueError(f"SPDFactor: method must be one of {', '.join(self.METHODS)}, "
                             f"not {method!r}")
        A = sp.csc_matrix(A)
        n = A.shape[0]
        self.n = n
        self._chol = self._cm = None
        self.method = "sparse"
        self.backend = "superlu"
        if n == 0:
            self.perm = self._iperm = self._lu = None
            return
        cm = (perm is None and method != "dense" and backend() == "cholmod")
        dense = (method == "dense" or (method == "auto" and n <= DENSE_MAX
                                       and not (cm and n >= CHOLMOD_DENSE_MIN)))
        if cm and not dense and small_ordering != "ND" and n < ND_MIN:
            # CHOLMOD's own AMD ordering in place of SuperLU's small_ordering (the project's
            # ordering, on the other path, is handed to CHOLMOD below)
            if not A.has_canonical_format:
                A = A.copy()
                A.sum_duplicates()
            try:
                self._cm = _CholmodLLT(A, None)
            except ArithmeticError:      # not numerically PD: SuperLU's LDLᵀ decides below
                self._cm = None
            else:
                self.perm = self._iperm = self._lu = None
                self.backend = "cholmod"
                return
        if perm is None and dense:
            try:
                with threads.dense(n):
                    self._chol = sla.cho_factor(A.toarray(), lower=True, check_finite=False)
            except np.linalg.LinAlgError:
                pass                     # not numerically SPD: the LDLᵀ decides below
            else:
                self.perm = self._iperm = self._lu = None
                self.method = "dense"
                self.backend = "lapack"
                return
        if perm is None and n < ND_MIN and small_ordering != "ND":
            self.perm = None
            self._lu = spla.splu(A, permc_spec=small_ordering, diag_pivot_thresh=0.0,
                                 options=dict(SymmetricMode=True))
            self._iperm = None
        else:
            p = ordering(A) if perm is None else np.asarray(perm, dtype=np.int64)
            if p.shape != (n,) or np.bincount(p, minlength=n).max(initial=0) != 1:
                raise ValueError(f"SPDFactor: perm is not a permutation of {n} indices")
            self.perm = p
            self._iperm = np.empty_like(p)
            self._iperm[p] = np.arange(n)
            self._lu = None
            if backend() == "cholmod":
                if not A.has_canonical_format:
                    A = A.copy()
                    A.sum_duplicates()
                try:                     # the same ordering, CHOLMOD's supernodal LLᵀ
                    self._cm = _CholmodLLT(A, p)
                except ArithmeticError:  # not numerically PD: SuperLU's LDLᵀ decides
                    self._cm = None
                else:
                    self.backend = "cholmod"
                    return
            Ap = A[p][:, p].tocsc()
            self._lu = spla.splu(Ap, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                                 options=dict(SymmetricMode=True))

    @property
    def nnz(self):
        """Entries of L + U (builds copies of both factors: for diagnostics only)."""
        if self.n == 0:
            return 0
        if self._chol is not None:
            return self.n * (self.n + 1)
        if self._cm is not None:
            return self._cm.nnz()
        return int(self._lu.L.nnz + self._lu.U.nnz)

    @property
    def pivots(self):
        """|D| of the LDLᵀ, indexed like A's rows."""
        if self.n == 0:
            return np.zeros(0)
        if self._chol is not None:
            return np.diag(self._chol[0]) ** 2
        if self._cm is not None:
            return self._cm.pivots()
        lu = self._lu
        d = np.abs(lu.U.diagonal())
        # U is the factor of Pr A' Pc (A' = our permuted A): column j of A' is column
        # perm_c[j] of U
        piv = d[lu.perm_c]
        if self._iperm is None:
            return piv
        return piv[self._iperm]

    def solve(self, b):
        """A⁻¹ b for a vector or an (n, k) block."""
        b = np.asarray(b, dtype=float)
        if self.n == 0:
            return np.zeros_like(b)
        if self._chol is not None:
            return sla.cho_solve(self._chol, b, check_finite=False)
        if self._cm is not None:
            return self._cm.solve(b)
        if self.perm is None:
            return self._lu.solve(b)
        x = self._lu.solve(np.ascontiguousarray(b[self.perm]))
        return x[self._iperm]


def spd_solve_operator(A, **kw):
    """A :class:`scipy.sparse.linalg.LinearOperator` applying A⁻¹ (one :class:`SPDFactor`,
    ``kw`` passed on), e.g. the ``OPinv`` of a shift-invert ``eigsh``."""
    f = SPDFactor(A, **kw)
    return spla.LinearOperator(A.shape, matvec=f.solve, matmat=f.solve, dtype=float)


def small_singular(A, *, k0, s_stop, sigma, k_max=None, AtA=None, perm=None, tol=0.0):
    """Every singular value of the sparse A below ``s_stop``, with right singular vectors.

    Shift-invert ``eigsh`` on the SPD AᵀA − σ I (``sigma`` slightly below 0; one
    :class:`SPDFactor` for the whole search) for k eigenvectors, then a Rayleigh–Ritz step: the
    SVD of A·Q on that subspace gives the small singular values of A directly (accurate to
    ~eps·s_max, where the square roots of AᵀA's eigenvalues would only resolve
    ~sqrt(eps)·s_max). k starts at max(k0, 8) and doubles until the largest refined value
    exceeds ``s_stop`` (so every smaller one is inside the subspace) or reaches the order of AᵀA.
    ``AtA``: AᵀA when the caller has it already; ``perm``: the ordering of the factor
    (:class:`SPDFactor`'s); ``tol``: ARPACK's relative tolerance (0: machine precision).
    Returns (s ascending, V with matching
    columns), or None when more than ``k_max`` eigenvectors would be needed.

    ARPACK starts from a fixed pseudo-random vector (seed 0), not its own random one, so the
    same matrix gives the same subspace — and an analysis the same branches — on every run."""
    M = sp.csc_matrix(A.T @ A if AtA is None else AtA)
    n = M.shape[0]
    k = min(max(k0, 8), n - 1)
    op = spd_solve_operator(M - sigma * sp.identity(n, format="csc"), perm=perm)
    v0 = np.random.default_rng(0).standard_normal(n)
    while True:
        _, vecs = spla.eigsh(M, k=k, sigma=sigma, which="LM", OPinv=op, v0=v0, tol=tol)
        Q, _ = np.linalg.qr(vecs)
        AQ = A @ Q
        _, sv, Wt = np.linalg.svd(AQ, full_matrices=AQ.shape[0] < AQ.shape[1])
        sv = np.concatenate([sv, np.zeros(Q.shape[1] - len(sv))])
        order = np.argsort(sv)
        sv, V = sv[order], Q @ Wt.T[:, order]
        if sv[-1] > s_stop or k >= n - 1:
            return sv, V
        if k_max is not None and k >= k_max:
            return None
        k = min(2 * k, n - 1)
