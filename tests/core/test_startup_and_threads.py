"""Start-up imports, the thread policy and the solvers' linear_solver option."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from freecad_origami import threads
from freecad_origami.core import generators as g
from freecad_origami.core import solver
from freecad_origami.core.design import DesignState
from freecad_origami.core.surface import _components

REPO = Path(__file__).resolve().parents[2]


#: what ``info`` on a FOLD file must not import (start-up time): the libraries of other
#: commands, the thread controller, the checks, the writers, the pattern catalogue (the
#: ``pattern`` command's options), the analysis, and the standard library's temporary files
#: (writers only)
NOT_FOR_INFO = ("scipy", "ezdxf", "cadquery", "OCP", "matplotlib", "PIL", "threadpoolctl",
                "freecad_origami.threads", "freecad_origami.io.check_fold",
                "freecad_origami.io.check_formats", "freecad_origami.io.fold_write",
                "freecad_origami.core.patterns", "freecad_origami.core.examples",
                "freecad_origami.core.analysis", "freecad_origami.core.sparse_spd",
                "tempfile", "glob")


def test_info_imports_only_what_reading_needs(tmp_path):
    """`python -m freecad_origami info FILE` (a fresh interpreter, the real entry point) loads
    none of NOT_FOR_INFO — and still prints the topology; the same interpreter can still
    reach every lazily re-exported name (io.fold.write_fold, io.check) afterwards."""
    from freecad_origami.io import write
    path = tmp_path / "snub.fold"
    write(g.snub_dodecahedron(), str(path))
    code = ("import sys, io, contextlib, runpy, json\n"
            f"sys.argv = ['freecad_origami', 'info', {str(path)!r}, '--json']\n"
            "buf = io.StringIO()\n"
            "with contextlib.redirect_stdout(buf):\n"
            "    try:\n"
            "        runpy.run_module('freecad_origami', run_name='__main__')\n"
            "    except SystemExit as e:\n"
            "        rc = e.code\n"
            f"bad = sorted(m for m in sys.modules if any(m == n or m.startswith(n + '.') "
            f"for n in {NOT_FOR_INFO!r}))\n"
            "from freecad_origami.io import fold, check\n"
            "ok = callable(fold.write_fold) and callable(check) and fold.FLAT_EDGE_RAD > 0\n"
            "print(json.dumps([rc, json.loads(buf.getvalue())['vertices'], bad, ok]))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=str(REPO), timeout=120)
    assert p.returncode == 0, p.stderr
    rc, vertices, bad, ok = json.loads(p.stdout)
    assert rc == 0 and vertices == 60 and ok
    assert bad == []


def test_components_match_scipy():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 150))
        P = rng.integers(0, n, (int(rng.integers(0, 2 * n)), 2))
        A = sp.coo_matrix((np.ones(len(P)), (P[:, 0], P[:, 1])), shape=(n, n))
        c1, l1 = connected_components(A, directed=False)
        c2, l2 = _components(n, P)
        assert c1 == c2 and np.array_equal(l1, l2)
    # a long path reversed (the worst order for label propagation) is one component
    n = 5000
    c, lab = _components(n, np.c_[np.arange(n - 1), np.arange(1, n)][::-1])
    assert c == 1 and not lab.any()


def _run_policy(env_extra):
    code = ("import json, numpy, scipy.linalg\n"
            "from threadpoolctl import threadpool_info\n"
            "def n(): return sorted({i['num_threads'] for i in threadpool_info() "
            "if i['user_api'] == 'blas'})\n"
            "before = n()\n"
            "from freecad_origami import threads\n"
            "import freecad_origami.core.sparse_spd\n"
            "after = n()\n"
            "with threads.limit(2):\n"
            "    inside = n()\n"
            "print(json.dumps([before, after, inside, n(), threads.policy_active()]))\n")
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                        "BLIS_NUM_THREADS", "ORIGAMI_THREADS")}
    env.update(env_extra)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=str(REPO), timeout=120, env=env)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_thread_policy_one_thread_by_default_and_restored():
    pytest.importorskip("threadpoolctl")
    before, after, inside, end, active = _run_policy({})
    assert active is True
    assert after == [1] and end == [1]          # the default: one thread, restored after
    assert inside == [2]                        # a phase may widen it


def test_thread_policy_leaves_an_explicit_environment_alone():
    pytest.importorskip("threadpoolctl")
    before, after, inside, end, active = _run_policy({"OPENBLAS_NUM_THREADS": "2"})
    assert active is False and after == before == inside == end
    before, after, inside, end, active = _run_policy({"ORIGAMI_THREADS": "inherit"})
    assert active is False and after == before == end


def test_thread_policy_is_a_no_op_without_threadpoolctl(monkeypatch):
    monkeypatch.setattr(threads, "_controller", None)
    monkeypatch.setattr(threads, "_unavailable", True)
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
              "BLIS_NUM_THREADS", "ORIGAMI_THREADS"):
        monkeypatch.delenv(k, raising=False)
    assert threads.policy_active() is False
    with threads.single():
        with threads.dense(10 ** 6):
            x = np.linalg.solve(np.eye(3) * 2.0, np.ones(3))
    assert np.allclose(x, 0.5)


def test_idle_cores_is_within_the_machine():
    n = threads.idle_cores()
    assert 1 <= n <= (os.cpu_count() or 1)


@pytest.fixture(scope="module")
def solved_grid():
    s = g.miura(4, 4, H=0.5)
    res = solver.initial_solution(DesignState(s))
    assert res.success, res.message
    return s, res


def test_linear_solver_dense_is_the_same_algorithm(solved_grid):
    """linear_solver='dense' (the benchmark's reference) gives the same solution, rank and
    drag step as the default, through the documented option (no patching)."""
    s, res = solved_grid
    dense = solver.initial_solution(DesignState(s), linear_solver="dense")
    assert dense.success and dense.linear_solver == "dense"
    assert dense.rank == res.rank and dense.steps == res.steps
    assert np.abs(dense.x - res.x).max() <= 1e-8 * np.abs(res.x).max()
    d = np.zeros((s.n_vertices, 3))
    d[7] = 0.01 * res.state.ref_length * np.array([0.3, -0.2, 0.5])
    a = solver.drag_step(res.state, d, linear_solver="sparse")
    b = solver.drag_step(res.state, d, linear_solver="dense")
    assert a.success and b.success and a.residual <= 1e-10 and b.residual <= 1e-10
    assert a.rank == b.rank
    assert np.abs(a.state.X - b.state.X).max() <= 1e-8 * res.state.ref_length
    # each made (and cached) its own factorisation of K
    keys = [k for k in res.state._model if isinstance(k, tuple) and k[0] == "drag solver"]
    assert {k[-1] for k in keys} >= {"sparse", "dense"}
    mn = solver.MinNormSolver(sp.random(30, 50, density=0.2, random_state=0),
                              linear_solver="dense")
    assert mn.factor.method == "dense"


def test_linear_solver_bad_value_is_one_clear_error(solved_grid):
    s, res = solved_grid
    for call in (lambda: solver.initial_solution(DesignState(s), linear_solver="lu"),
                 lambda: solver.drag_step(res.state, np.zeros((s.n_vertices, 3)),
                                          linear_solver="lu"),
                 lambda: solver.MinNormSolver(sp.eye(3), linear_solver="lu")):
        with pytest.raises(ValueError, match="linear_solver must be one of auto, dense, "
                                             "sparse, not 'lu'"):
            call()


def test_step_result_is_a_result(solved_grid):
    from freecad_origami.results import Result
    s, res = solved_grid
    d = np.zeros((s.n_vertices, 3))
    d[3] = 0.01 * res.state.ref_length * np.array([0.1, 0.4, -0.3])
    r = solver.drag_step(res.state, d)
    assert isinstance(r, Result) and r.success and r.nit == r.newton_iterations >= 1
    out = r.to_dict()
    assert out["success"] is True and out["nit"] == r.nit and "state" not in out
    assert out["residual"] <= 1e-10
