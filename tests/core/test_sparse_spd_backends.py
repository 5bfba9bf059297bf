"""The two back ends of SPDFactor (core/sparse_spd.py): CHOLMOD's supernodal LLᵀ through
cvxopt (when installed) and SuperLU's LDLᵀ. Both must give the same solves and the same
pivots, in A's own row order, on the matrices the solvers factorise; CHOLMOD's failures (not
positive definite) must fall back to SuperLU, which keeps the RuntimeError of an exactly
singular matrix; the switch (ORIGAMI_SPD_BACKEND, use_backend) must do what it says."""
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from freecad_origami import tolerances as tol
from freecad_origami.core import folding, sparse_spd
from freecad_origami.core.sparse_spd import SPDFactor, nested_dissection, use_backend
from freecad_origami.errors import ParameterError

HAVE_CHOLMOD = sparse_spd._cholmod() is not None
needs_cholmod = pytest.mark.skipif(not HAVE_CHOLMOD,
                                   reason="cvxopt.cholmod is not installed (pip install cvxopt)")
BOTH = ["superlu", pytest.param("cholmod", marks=needs_cholmod)]
#: agreement of the two back ends' solves (relative to the solution) and pivots (relative)
SAME_SOLVE = 1e-8
SAME_PIVOT = 1e-8
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def grid_laplacian(k, shift=1e-3):
    T = sp.diags([-np.ones(k - 1), 2 * np.ones(k), -np.ones(k - 1)], [-1, 0, 1])
    I = sp.identity(k)
    return (sp.kron(T, I) + sp.kron(I, T) + shift * sp.identity(k * k)).tocsc()


def drag_K(k=12):
    """K = C Cᵀ + ε² I of the drag step (core/drag.py MinNormSolver) on a solved Miura."""
    from freecad_origami.core.design import DesignState
    from freecad_origami.core.generators import miura
    from freecad_origami.core.solver import initial_solution
    r = initial_solution(DesignState(miura(k, k, H=0.5)))
    assert r.success
    C = (r.state.jacobian() @ sp.diags(r.state.variable_scale)).tocsr()
    rn2 = np.asarray(C.multiply(C).sum(axis=1)).ravel()
    eps2 = tol.DRAG_RANK_REL ** 2 * float(rn2.max())
    return (C @ C.T + eps2 * sp.identity(C.shape[0])).tocsc()


def folding_normal_matrices(monkeypatch):
    """The damped normal matrices (and orderings) the folding corrector factorises."""
    from freecad_origami.core.generators import miura
    seen = []

    class Spy(SPDFactor):
        def __init__(self, A, perm=None, **kw):
            seen.append((sp.csc_matrix(A).copy(), None if perm is None else np.array(perm)))
            super().__init__(A, perm=perm, **kw)

    monkeypatch.setattr(folding, "SPDFactor", Spy)
    s = miura(6, 6, H=0.5)
    rho = math.degrees(float(np.max(np.abs(s.fold_angles[s.foldlines]))))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        folding.simulate_folding(s, to_degrees=rho + 4.0, frames=2, check_collisions=False)
    monkeypatch.undo()
    assert seen, "the folding corrector factorised nothing"
    return seen


def compare(A, **kw):
    """Factorise A with both back ends; assert equal solves (vector and block) and pivots."""
    rng = np.random.default_rng(A.shape[0])
    b = rng.standard_normal(A.shape[0])
    B = rng.standard_normal((A.shape[0], 3))
    with use_backend("superlu"):
        ref = SPDFactor(A, **kw)
    with use_backend("cholmod"):
        cm = SPDFactor(A, **kw)
    assert ref.backend in ("superlu", "lapack")
    assert cm.backend == "cholmod"
    for rhs in (b, B):
        x0, x1 = ref.solve(rhs), cm.solve(rhs)
        assert x1.shape == rhs.shape
        assert np.linalg.norm(x1 - x0) <= SAME_SOLVE * np.linalg.norm(x0)
        # and each one solves the system (not merely the same wrong answer)
        assert np.linalg.norm(A @ x1 - rhs) <= SAME_SOLVE * np.linalg.norm(A @ x1) + \
            SAME_SOLVE * np.linalg.norm(rhs)
    if cm.perm is not None:
        # the same elimination order: the same LDLᵀ, pivot by pivot
        assert np.allclose(cm.pivots, ref.pivots, rtol=SAME_PIVOT, atol=0.0)
    else:
        # CHOLMOD's AMD and SuperLU's MMD eliminate in different orders: the pivots differ,
        # their product (det A) does not
        assert math.isclose(np.log(cm.pivots).sum(), np.log(ref.pivots).sum(),
                            rel_tol=SAME_PIVOT, abs_tol=SAME_PIVOT * A.shape[0])
        sign, logdet = np.linalg.slogdet(A.toarray())
        assert sign > 0 and math.isclose(np.log(cm.pivots).sum(), logdet,
                                         rel_tol=SAME_PIVOT, abs_tol=SAME_PIVOT * A.shape[0])
    return ref, cm


@needs_cholmod
def test_backends_agree_on_the_drag_matrix():
    K = drag_K()
    ref, cm = compare(K, small_ordering="ND", method="sparse")
    assert cm.perm is not None and np.array_equal(cm.perm, ref.perm)
    assert cm.nnz > 0


@needs_cholmod
def test_backends_agree_on_the_folding_normal_equations(monkeypatch):
    mats = folding_normal_matrices(monkeypatch)
    for M, perm in mats[:3]:
        compare(M, perm=perm if perm is not None else nested_dissection(M), method="sparse")


@needs_cholmod
def test_backends_agree_on_a_shifted_eigen_matrix():
    """AᵀA − σI (σ slightly below 0) of the shift-invert eigensolves (small_singular): the
    small path, where CHOLMOD orders with its AMD instead of SuperLU's MMD."""
    rng = np.random.default_rng(3)
    A = sp.random(900, 700, density=0.01, random_state=rng, format="csr") + \
        sp.eye(900, 700, format="csr")
    M = (A.T @ A).tocsc()
    sigma = -1e-6 * float(M.diagonal().max())
    S = (M - sigma * sp.identity(M.shape[0], format="csc")).tocsc()
    ref, cm = compare(S)
    assert cm.perm is None and ref.perm is None
    # and through the eigensolver: the same smallest singular values
    with use_backend("superlu"):
        s0, _ = sparse_spd.small_singular(A, k0=4, s_stop=0.0, sigma=sigma)
    with use_backend("cholmod"):
        s1, _ = sparse_spd.small_singular(A, k0=4, s_stop=0.0, sigma=sigma)
    assert np.allclose(s1[:4], s0[:4], rtol=1e-8, atol=1e-12)


@needs_cholmod
def test_pivots_are_in_the_rows_order_of_A():
    """A random symmetric reordering and a given (random) perm: CHOLMOD's postordered factor
    must be re-indexed to A's rows; a diagonal matrix shows it exactly."""
    rng = np.random.default_rng(7)
    q = rng.permutation(1600)
    A = grid_laplacian(40)[q][:, q].tocsc()
    compare(A, perm=rng.permutation(1600))
    compare(A)                                   # CHOLMOD's own ordering
    d = rng.uniform(1.0, 2.0, 1600)
    with use_backend("cholmod"):
        for kw in ({}, {"perm": rng.permutation(1600)}, {"small_ordering": "ND"}):
            f = SPDFactor(sp.diags(d).tocsc(), **kw)
            assert f.backend == "cholmod"
            assert np.allclose(f.pivots, d, rtol=1e-14)


@needs_cholmod
def test_cholmod_is_used_when_available(monkeypatch):
    """With cvxopt installed the default (auto) back end is CHOLMOD, and a factor on the
    nested-dissection path never calls SuperLU."""
    monkeypatch.setattr(sparse_spd, "_requested", None)
    monkeypatch.delenv(sparse_spd.BACKEND_ENV, raising=False)
    assert sparse_spd.backend() == "cholmod"

    def no_superlu(*a, **k):
        raise AssertionError("SuperLU was called")

    monkeypatch.setattr(spla, "splu", no_superlu)
    K = drag_K()
    assert K.shape[0] >= sparse_spd.CHOLMOD_DENSE_MIN      # not the dense path
    f = SPDFactor(K, small_ordering="ND")
    assert f.backend == "cholmod" and f.method == "sparse"
    b = np.ones(K.shape[0])
    assert np.linalg.norm(K @ f.solve(b) - b) <= SAME_SOLVE * np.linalg.norm(b)


@pytest.mark.parametrize("name", BOTH)
def test_not_positive_definite_falls_back_to_superlu(name):
    """An indefinite (nonsingular) symmetric matrix: CHOLMOD refuses, SuperLU's LDLᵀ solves."""
    A = grid_laplacian(30, shift=0.0).tolil()
    A[0, 0] = -1.0                                # one negative pivot
    A = A.tocsc()
    b = np.arange(A.shape[0], dtype=float)
    for kw in ({}, {"small_ordering": "ND"}, {"perm": nested_dissection(A)}):
        with use_backend(name):
            f = SPDFactor(A, method="sparse", **kw)
        assert f.backend == "superlu"
        assert np.linalg.norm(A @ f.solve(b) - b) <= SAME_SOLVE * np.linalg.norm(b)


@pytest.mark.parametrize("name", BOTH)
@pytest.mark.parametrize("how", ["small", "nd", "dense-size"])
def test_exactly_singular_matrix_raises_on_both_backends(name, how):
    A = grid_laplacian(30 if how != "dense-size" else 20)
    keep = np.ones(A.shape[0])
    keep[5] = 0.0
    A = (sp.diags(keep) @ A @ sp.diags(keep)).tocsc()
    kw = {"nd": {"small_ordering": "ND"}}.get(how, {})
    with use_backend(name), pytest.raises(RuntimeError):
        SPDFactor(A, **kw)


@pytest.mark.parametrize("name", BOTH)
def test_orders_zero_and_one_and_block_right_hand_sides(name):
    with use_backend(name):
        f0 = SPDFactor(sp.csc_matrix((0, 0)), small_ordering="ND")
        assert f0.solve(np.zeros(0)).shape == (0,)
        assert f0.solve(np.zeros((0, 2))).shape == (0, 2)
        assert f0.pivots.shape == (0,) and f0.nnz == 0
        A1 = sp.csc_matrix(np.array([[4.0]]))
        for kw in ({"small_ordering": "ND"}, {"method": "sparse"}, {"perm": np.array([0])}):
            f1 = SPDFactor(A1, **kw)
            assert np.allclose(f1.solve(np.array([2.0])), [0.5], rtol=1e-15)
            assert np.allclose(f1.solve(np.array([[2.0, 4.0, 8.0]])), [[0.5, 1.0, 2.0]],
                               rtol=1e-15)
            assert np.allclose(f1.pivots, [4.0], rtol=1e-15)
        A = grid_laplacian(25)
        f = SPDFactor(A, small_ordering="ND")
        B = np.random.default_rng(1).standard_normal((A.shape[0], 4))
        X = f.solve(B)
        assert X.shape == B.shape
        assert np.abs(A @ X - B).max() <= SAME_SOLVE * np.abs(B).max()
        assert np.allclose(f.solve(B[:, 2]), X[:, 2], rtol=0, atol=1e-12)
        Bf = np.asfortranarray(B[:, :2])            # non-contiguous and Fortran inputs
        assert np.allclose(f.solve(B[:, ::2]), X[:, ::2], atol=1e-12)
        assert np.allclose(f.solve(Bf), X[:, :2], atol=1e-12)


def test_the_switch_and_its_errors(monkeypatch):
    monkeypatch.setattr(sparse_spd, "_requested", None)
    monkeypatch.setenv(sparse_spd.BACKEND_ENV, "superlu")
    assert sparse_spd.backend() == "superlu"
    monkeypatch.setenv(sparse_spd.BACKEND_ENV, "cholmod")
    assert sparse_spd.backend() == "superlu"     # read once: the first value stays
    monkeypatch.setattr(sparse_spd, "_requested", None)
    monkeypatch.setenv(sparse_spd.BACKEND_ENV, "Fast")
    with pytest.raises(ParameterError, match=r"ORIGAMI_SPD_BACKEND.*'Fast'"):
        sparse_spd.backend()
    with pytest.raises(ParameterError, match="ORIGAMI_SPD_BACKEND"):
        SPDFactor(grid_laplacian(5), small_ordering="ND")
    monkeypatch.setattr(sparse_spd, "_requested", None)
    monkeypatch.setenv(sparse_spd.BACKEND_ENV, " AUTO ")
    assert sparse_spd.backend() == ("cholmod" if HAVE_CHOLMOD else "superlu")
    with pytest.raises(ParameterError, match="use_backend"):
        with use_backend("umfpack"):
            pass
    with use_backend("superlu"):
        assert sparse_spd.backend() == "superlu"
        assert SPDFactor(grid_laplacian(40)).backend == "superlu"
    assert sparse_spd.backend() == ("cholmod" if HAVE_CHOLMOD else "superlu")


def test_without_cvxopt_auto_is_superlu_and_cholmod_is_an_error(monkeypatch):
    monkeypatch.setattr(sparse_spd, "_cvxopt", False)         # as if not importable
    with use_backend("auto"):
        assert sparse_spd.backend() == "superlu"
        assert SPDFactor(grid_laplacian(40), small_ordering="ND").backend == "superlu"
    with pytest.raises(ParameterError, match="cvxopt"):
        with use_backend("cholmod"):
            pass


def test_the_environment_switch_in_a_fresh_process(tmp_path):
    """ORIGAMI_SPD_BACKEND as a user sets it: superlu is obeyed; an invalid value is one
    clear error line from the command line, no traceback."""
    from freecad_origami import io
    from freecad_origami.core.generators import miura
    code = ("from freecad_origami.core import sparse_spd as s; import scipy.sparse as sp; "
            "print(s.backend(), s.SPDFactor(sp.identity(30, format='csc'), "
            "small_ordering='ND', method='sparse').backend)")
    env = dict(os.environ, ORIGAMI_SPD_BACKEND="superlu", PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120, cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["superlu", "superlu"]
    src = tmp_path / "miura.fold"
    io.write(miura(4, 4, H=0.5), src)
    env["ORIGAMI_SPD_BACKEND"] = "fastest"
    out = subprocess.run([sys.executable, "-m", "freecad_origami", "analyze", str(src)],
                         env=env, capture_output=True, text=True, timeout=300,
                         cwd=str(tmp_path))
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "fastest" in lines[0], \
        out.stderr


@needs_cholmod
def test_cholmod_libraries_keep_the_one_thread_default(tmp_path):
    """The thread policy (freecad_origami/threads.py) with cvxopt loaded after it: every BLAS
    and OpenMP pool threadpoolctl sees is at one thread after a CHOLMOD factorisation (Debian's
    CHOLMOD brings an OpenMP runtime of its own, the PyPI wheel an OpenBLAS)."""
    pytest.importorskip("threadpoolctl")
    code = ("import json, scipy.sparse as sp\n"
            "from freecad_origami.core import sparse_spd as s\n"
            "f = s.SPDFactor(sp.identity(600, format='csc') * 2.0, small_ordering='ND')\n"
            "from threadpoolctl import threadpool_info\n"
            "print(json.dumps([f.backend, [(i['user_api'], i['num_threads']) "
            "for i in threadpool_info()]]))\n")
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                        "BLIS_NUM_THREADS", "ORIGAMI_THREADS", "ORIGAMI_SPD_BACKEND")}
    env["PYTHONPATH"] = ROOT
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120, cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    import json
    backend, pools = json.loads(out.stdout.strip().splitlines()[-1])
    assert backend == "cholmod"
    assert pools and all(n == 1 for api, n in pools if api in ("blas", "openmp")), pools
