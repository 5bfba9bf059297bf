"""The number of first-order weight modes of a design without a dense SVD.

:func:`~freecad_origami.core.solver.weight_modes` counts the null space of the weight
Jacobian A = ∂(Eq. 11/10 + hole rows)/∂W (columns scaled by α) with a dense SVD: at 1,024
vertices that is a 2,700 × 1,860 matrix and 20 s on a loaded machine, for one integer that
the FreeCAD object shows after every Solve and every drag. :func:`weight_nullity` gives the
same count from the sparse matrix:

1. the largest singular value s_max of A (a few Lanczos steps on the Gram matrix AᵀA);
2. the eigenvectors of the ``m`` smallest eigenvalues of AᵀA by shift-invert Lanczos with a
   sparse LDLᵀ of AᵀA + σI (σ > 0 a small shift, so the factor exists for a singular A);
3. their Rayleigh–Ritz values on A itself: the singular values of the thin product A V. The
   Gram matrix squares the condition (its own small eigenvalues are only accurate to
   ε · s_max², i.e. singular values to √ε · s_max ≈ the cut), but a vector accurate to that
   gives ‖A v‖ to ε · s_max / gap: the count is decided on A's scale, as the dense SVD does;
4. ``m`` doubles while every value found is below the cut (the kept side must be seen).

A value within :data:`~freecad_origami.tolerances.NULLITY_AMBIGUOUS` decades of the cut, or a
null space wider than :data:`~freecad_origami.tolerances.NULLITY_SPARSE_MAX_MODES`, sends the
question to the dense SVD (values only) when the matrix is small enough for it.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from .. import tolerances as tol
from ..errors import SolverError

__all__ = ["weight_nullity", "nullity"]


def _dense(A, rel_tol):
    E = A.shape[1]
    s = np.linalg.svd(A.toarray(), compute_uv=False) if A.shape[0] else np.zeros(0)
    s = np.concatenate([s, np.zeros(max(0, E - len(s)))])[:E]
    return _count(np.sort(s)[::-1], rel_tol, float(s.max()) if len(s) else 0.0)


def _count(s_desc, rel_tol, s_max):
    """(nullity, gap) of the descending values ``s_desc`` (the smallest ones of A, or all)."""
    cut = rel_tol * s_max
    dropped = s_desc[s_desc <= cut]
    kept = s_desc[s_desc > cut]
    k = len(dropped)
    gap = (kept.min() / max(dropped.max(), tol.TINY)) if (k and len(kept)) else math.inf
    return k, float(gap)


def nullity(A, rel_tol=tol.WEIGHT_MODE_REL, dense_limit=tol.NULLITY_DENSE_MAX,
            sparse_min=tol.NULLITY_SPARSE_MIN):
    """(k, gap, method) for a sparse (m, E) matrix ``A``: k = the number of singular values
    ≤ ``rel_tol`` · s_max counted over all E columns (so k ≥ E − m), gap = smallest kept /
    largest dropped value; method ``"dense"`` or ``"sparse"`` (tried from ``sparse_min``
    columns on)."""
    from scipy.sparse.linalg import LinearOperator, eigsh, ArpackError
    from .sparse_spd import SPDFactor
    A = sp.csr_matrix(A, dtype=float)
    m, E = A.shape
    if E == 0:
        return 0, math.inf, "dense"
    if m == 0 or A.nnz == 0:
        return E, math.inf, "dense"
    if E <= sparse_min:
        return (*_dense(A, rel_tol), "dense")
    G = (A.T @ A).tocsc()
    try:
        lam_max = float(eigsh(G, k=1, which="LA", return_eigenvectors=False,
                              tol=tol.NULLITY_LANCZOS_TOL)[0])
    except ArpackError:
        lam_max = float(abs(G).sum(axis=0).max())  # ‖G‖₁ ≥ λ_max: a safe (higher) cut
    s_max = math.sqrt(max(lam_max, 0.0))
    if s_max == 0.0:
        return E, math.inf, "dense"
    shift = tol.NULLITY_SHIFT_REL * lam_max
    fac = SPDFactor(G + shift * sp.identity(E, format="csc"))
    op = LinearOperator((E, E), matvec=fac.solve, dtype=float)
    cut = rel_tol * s_max
    why = "no clear gap in the sparse count"
    want = max(tol.NULLITY_FIRST_MODES, E - m + tol.NULLITY_FIRST_MODES)
    while want < min(E - 1, tol.NULLITY_SPARSE_MAX_MODES):
        try:
            _, V = eigsh(G, k=want, sigma=-shift, which="LM", OPinv=op)
        except ArpackError:
            break
        Q, _ = np.linalg.qr(V)
        s = np.sort(np.linalg.svd(A @ Q, compute_uv=False))[::-1]
        if not (s > cut).any():
            want *= 2
            continue
        s = np.concatenate([s, np.zeros(Q.shape[1] - len(s))])   # A Q has ≤ m values
        near = (s > cut / tol.NULLITY_AMBIGUOUS) & (s < cut * tol.NULLITY_AMBIGUOUS)
        if near.any():
            break
        k, gap = _count(s, rel_tol, s_max)
        if k < E - m or _missed_null_vector(A, fac, Q, s, cut):
            # Lanczos finds a multiple eigenvalue only as often as rounding splits it: a
            # wide null space (a rigid-panel Jacobian with more columns than rows) came
            # out short (waterbomb.svg's: 42 of 192). A count below E − m is impossible;
            # a null direction the search did not return shows it short too
            why = (f"the sparse count ({k}) missed part of a multiple null space "
                   f"(at least {max(E - m, k + 1)})")
            break
        return k, gap, "sparse"
    if E > dense_limit:
        raise SolverError(f"first-order modes: {E} columns and {why}, too many for a "
                          f"dense SVD")
    return (*_dense(A, rel_tol), "dense")


def _missed_null_vector(A, fac, Q, s, cut):
    """Whether a null direction of A is missing from the span of the Ritz vectors Q: a
    few steps of block inverse iteration with the shifted factor ``fac`` from random
    vectors kept orthogonal to the null vectors found. A missed null vector is amplified by
    (λ/shift)² ≥ 10¹⁰ per two steps over everything above the cut, so its Rayleigh value
    on A falls below ``cut``; with none missed every value stays above it."""
    E = A.shape[1]
    _, sv, Wt = np.linalg.svd(A @ Q, full_matrices=True)
    sv = np.concatenate([sv, np.zeros(Q.shape[1] - len(sv))])
    N = Q @ Wt.T[:, sv <= cut]                       # the null vectors found
    Y = np.random.default_rng(0).standard_normal((E, tol.NULLITY_CHECK_BLOCK))
    for _ in range(tol.NULLITY_CHECK_STEPS):
        Y -= N @ (N.T @ Y)
        Y, _ = np.linalg.qr(fac.solve(Y))
    Y -= N @ (N.T @ Y)
    Y, _ = np.linalg.qr(Y)
    return bool(np.min(np.linalg.svd(A @ Y, compute_uv=False)) <= cut) if A.shape[0] \
        else True


def weight_nullity(state, rel_tol=tol.WEIGHT_MODE_REL, dense_limit=tol.NULLITY_DENSE_MAX):
    """(k, gap) — the number of first-order modes at fixed X that
    :func:`~freecad_origami.core.solver.weight_modes` reports, without its basis."""
    J = sp.csr_matrix(state.weight_jacobian())
    a = np.asarray(state.alpha, dtype=float)
    A = J * float(a) if a.ndim == 0 else J @ sp.diags(a)   # normalised W columns
    k, gap, _ = nullity(A, rel_tol, dense_limit)
    return k, gap
