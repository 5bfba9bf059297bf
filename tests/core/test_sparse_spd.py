"""The nested-dissection LDLᵀ (core/sparse_spd.py) and the low-rank split of the LM normal
equations (solver._normal_matrix): accuracy against dense linear algebra, and fill."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from freecad_origami.core import solver
from freecad_origami.core.sparse_spd import (SPDFactor, nested_dissection, ordering,
                                             spd_solve_operator)


def grid_laplacian(k, shift=1e-3):
    """5-point Laplacian of a k × k grid (+ shift·I): SPD, the pattern of a mesh."""
    T = sp.diags([-np.ones(k - 1), 2 * np.ones(k), -np.ones(k - 1)], [-1, 0, 1])
    I = sp.identity(k)
    return (sp.kron(T, I) + sp.kron(I, T) + shift * sp.identity(k * k)).tocsc()


def superlu_fill(A, spec):
    lu = spla.splu(sp.csc_matrix(A), permc_spec=spec, diag_pivot_thresh=0.0,
                   options=dict(SymmetricMode=True))
    return lu.L.nnz + lu.U.nnz


def test_ordering_is_a_permutation_with_dense_rows_and_components():
    A = sp.block_diag([grid_laplacian(20), grid_laplacian(15), sp.identity(7)]).tolil()
    n = A.shape[0]
    A[3, :] = 1.0          # a dense row/column (a global constraint)
    A[:, 3] = 1.0
    A[3, 3] = n + 1.0
    p = nested_dissection(A.tocsr())
    assert sorted(p.tolist()) == list(range(n))
    assert p[-1] == 3      # the dense node is eliminated last


def test_nested_dissection_fills_less_than_superlu_orderings_on_a_mesh():
    A = grid_laplacian(70)                       # 4,900 unknowns
    p = nested_dissection(A)
    nd = superlu_fill(A[p][:, p], "NATURAL")
    colamd = superlu_fill(A, "COLAMD")
    natural = superlu_fill(A, "NATURAL")         # banded: O(n^1.5) fill
    assert nd < colamd
    assert nd < 0.5 * natural


@pytest.mark.parametrize("k,how", [(20, "dense"), (40, "small"), (40, "nd"), (40, "colamd")])
def test_factor_solves_and_reports_pivots_in_the_matrix_order(k, how):
    rng = np.random.default_rng(k)
    A = grid_laplacian(k)
    kw = {"dense": {}, "small": {}, "colamd": {"small_ordering": "COLAMD"},
          "nd": {"perm": nested_dissection(A)}}[how]
    # a symmetric random reordering so that no ordering is the identity by accident
    q = rng.permutation(A.shape[0])
    A = A[q][:, q].tocsc()
    if how == "nd":
        kw = {"perm": nested_dissection(A)}
    f = SPDFactor(A, **kw)
    assert (f.perm is not None) == (how == "nd")
    assert (f._chol is not None) == (how == "dense")
    b = rng.standard_normal((A.shape[0], 3))
    x = f.solve(b)
    assert np.abs(A @ x - b).max() < 1e-10 * np.abs(b).max() * 1e3
    x1 = f.solve(b[:, 0])
    assert np.allclose(x1, x[:, 0], atol=1e-12)
    # LDLᵀ: the product of the pivots is det A
    sign, logdet = np.linalg.slogdet(A.toarray())
    assert sign > 0
    assert np.isclose(np.log(f.pivots).sum(), logdet, rtol=1e-10)
    # diagonal matrix: pivots are the diagonal, in the matrix's own order
    Dm = sp.diags(rng.uniform(1, 2, A.shape[0])).tocsc()
    if how == "nd":
        kw = {"perm": rng.permutation(A.shape[0])}
    assert np.allclose(SPDFactor(Dm, **kw).pivots, Dm.diagonal(), rtol=1e-14)


def test_large_matrices_use_nested_dissection():
    from freecad_origami.core import sparse_spd
    A = grid_laplacian(int(np.ceil(np.sqrt(sparse_spd.ND_MIN))) + 1)
    f = SPDFactor(A)
    assert f.perm is not None
    b = np.ones(A.shape[0])
    assert np.abs(A @ f.solve(b) - b).max() < 1e-8


@pytest.mark.parametrize("perm", [None, "nd"])
def test_singular_matrix_raises(perm):
    """(900 unknowns: the dense Cholesky fails first, then the LDLᵀ finds the zero pivot)"""
    A = grid_laplacian(30)
    keep = np.ones(A.shape[0])
    keep[5] = 0.0                                # row and column 5 zeroed
    A = (sp.diags(keep) @ A @ sp.diags(keep)).tocsc()
    with pytest.raises(RuntimeError):
        SPDFactor(A, perm=None if perm is None else nested_dissection(A))


def test_ordering_cache_is_by_pattern():
    A = grid_laplacian(25)
    p1 = ordering(A)
    B = A.copy()
    B.data = B.data * 3.0                        # same pattern, other values
    assert ordering(B) is p1
    C = (A + sp.eye(A.shape[0], k=5)).tocsc()    # other pattern
    assert ordering(C) is not p1


def test_shift_invert_operator_matches_dense_eigenvalues():
    A = grid_laplacian(25, shift=0.0)
    sigma = -1e-3
    op = spd_solve_operator(A - sigma * sp.identity(A.shape[0], format="csc"))
    lam = np.sort(spla.eigsh(A, k=4, sigma=sigma, which="LM", OPinv=op,
                             return_eigenvectors=False))
    ref = np.linalg.eigvalsh(A.toarray())[:4]
    assert np.allclose(lam, ref, rtol=1e-8, atol=1e-12)


def test_normal_matrix_splits_dense_rows_and_woodbury_solves_exactly():
    rng = np.random.default_rng(3)
    n = 1200                                   # above DENSE_MAX (below it JᵀJ is not split)
    J = sp.random(2000, n, density=4.0 / n, random_state=4, format="csr")
    dense = sp.csr_matrix(rng.standard_normal((2, n)))          # e.g. a scale row
    J = sp.vstack([J, dense, sp.identity(n, format="csr")]).tocsr()
    A, U = solver._normal_matrix(J)
    assert U is not None and U.shape == (n, 2)
    JtJ = (J.T @ J).toarray()
    assert np.abs(A.toarray() + U @ U.T - JtJ).max() < 1e-12 * np.abs(JtJ).max()
    assert A.nnz < 0.1 * n * n                                   # the split keeps A sparse
    b = rng.standard_normal(n)
    x = solver._solve_low_rank_update(SPDFactor(A), A, U, b)
    assert np.abs(JtJ @ x - b).max() < 1e-9 * np.abs(b).max()
    A2, U2 = solver._normal_matrix(J[:2000])
    assert U2 is None


def test_empty_matrix_and_bad_permutation():
    f = SPDFactor(sp.csc_matrix((0, 0)))
    assert f.solve(np.zeros(0)).shape == (0,)
    assert f.pivots.shape == (0,)
    A = grid_laplacian(5)
    with pytest.raises(ValueError, match="permutation"):
        SPDFactor(A, perm=np.zeros(25, dtype=int))
    assert not ordering(grid_laplacian(150)).flags.writeable   # the cached ordering is shared


def test_woodbury_step_stays_accurate_when_the_dense_row_fixes_the_scale():
    """The difference rows leave the constant direction to the damping alone; the dense row
    (weight 1e3) fixes it. Woodbury alone loses ~cond·eps there; the refined solve does not."""
    n = 1500                                   # above DENSE_MAX: the split is used
    D = sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n))
    J = sp.vstack([D, sp.csr_matrix(1e3 * np.ones((1, n)) / n)]).tocsr()
    A, U = solver._normal_matrix(J)
    assert U is not None
    lam = 1e-12
    Dg = np.maximum(A.diagonal() + np.einsum("ij,ij->i", U, U), 1e-10)
    M = (A + sp.diags(lam * Dg)).tocsc()
    b = np.random.default_rng(0).standard_normal(n)
    F = SPDFactor(M)
    full = (M + sp.csr_matrix(U @ U.T)).toarray()
    x_ref = np.linalg.solve(full, b)
    x0 = solver._solve_low_rank_update(F, M, U, b, refine=0)
    x = solver._solve_low_rank_update(F, M, U, b)
    res0, res = np.abs(full @ x0 - b).max(), np.abs(full @ x - b).max()
    assert res < 1e-5 * np.abs(b).max()
    assert res < 1e-2 * res0                   # refinement recovers what the formula loses
    assert np.abs(x - x_ref).max() < 1e-7 * np.abs(x_ref).max()
