"""Issue 14 (part B): the analysis is bounded, does not depend on rounding luck, judges
drawings at their own precision, and never claims what it did not check.

The tests of reported bugs failed on the code before the fix (a hang, a wrong verdict, a
missing warning, a "success" without a mode, a partial output file). The LinAlgError that
`analyze miura-ori.svg` raised with one BLAS thread did not reproduce on this machine; the
cone step that raised it is tested by its contract (defined on rank-deficient Jacobians),
and any linear-algebra failure inside the analysis by its error path."""
import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.core import generators as G
from freecad_origami.core.analysis import (
    CLASSIFICATIONS, AnalysisGaveUp, Budget, analyze, quadratic_cone_branches,
    surface_precision, _solve_quadratic_cone)
from freecad_origami.core.surface import Surface
from freecad_origami.errors import OrigamiError, SolverError

ROOT = Path(__file__).resolve().parents[2]
EXTERNAL = ROOT.parent / "shared" / "data" / "external"
OSIM = EXTERNAL / "origami-simulator"
need_data = pytest.mark.skipif(not OSIM.is_dir() and os.environ.get("CI") != "true",
                               reason="../shared/data/external missing")


def run(*args, env=None, check=True):
    e = dict(os.environ, **(env or {}))
    p = subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)],
                       capture_output=True, text=True, cwd=ROOT, env=e, timeout=600)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def quiet(fn, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **kw)


def cube_unassigned():
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                  [1, 1, 1], [0, 1, 1]], float)
    P = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return Surface(X, P, name="cube")


def panel_distance_change(surface, X0, X1):
    """Largest change of a distance between two vertices of one panel (this test's own
    computation, not the folding code's): zero for a rigid-panel motion."""
    worst = 0.0
    for p in surface.panels:
        p = np.asarray(p)
        i, j = np.triu_indices(len(p), 1)
        d0 = np.linalg.norm(X0[p[i]] - X0[p[j]], axis=1)
        d1 = np.linalg.norm(X1[p[i]] - X1[p[j]], axis=1)
        worst = max(worst, float(np.max(np.abs(d1 - d0))))
    return worst


# ------------------------------------------------------------- bounded second order
@need_data
def test_waterbomb_analysis_is_bounded_and_reports_its_searches():
    """waterbomb.svg (195 vertices, 192 first-order modes) gave no answer in 60 s: an
    unbounded multi-start search. Now every search reports its budget and stays in it."""
    s = quiet(io.read, OSIM / "waterbomb.svg")
    rep = quiet(analyze, s)
    assert rep.classification in CLASSIFICATIONS
    searches = rep.budget["second_order_searches"]
    assert searches, "the second-order search must report what it used"
    for srch in searches:
        assert srch["iterations"] <= srch["iteration_budget"]
        assert srch["starts"] <= srch["max_starts"]
        assert srch["stopped_because"]
    # it stopped early (the cone is a family of dimension ≥ 2), not after 200 starts
    assert all(srch["starts"] < 20 for srch in searches)
    d = rep.to_dict()
    assert d["budget"]["second_order_searches"] == searches
    json.dumps(d)


def test_cone_search_stays_within_an_explicit_budget():
    """A generic flat quad grid cannot fold (docs/method.md §4): the search finds nothing, so
    only its budget stops it; the verdict says it was bounded."""
    s = G.quad_grid(5, 5, jitter=0.2, seed=4)
    tight = Budget(cone_flops=0, min_cone_iterations=25)
    rep = quiet(analyze, s, budget=tight)
    assert rep.classification == "rigid"
    srch = rep.second_order["search_flat"]
    assert srch["iterations"] <= 25 and srch["iteration_budget"] == 25
    assert "budget" in srch["stopped_because"]
    assert any("within this budget" in w for w in rep.warnings)
    # the default budget gives the same verdict (the grid is rigid: Eq. 9 has no solution)
    rep2 = quiet(analyze, s)
    assert rep2.classification == "rigid"
    assert rep2.second_order["min_residual"] > 1e-6


def test_a_search_cut_close_to_a_solution_claims_nothing():
    """A budget that runs out while the residual is within 1000× of the tolerance decides
    nothing: 'undetermined', not 'rigid' (the default budget then finds the direction)."""
    s = G.quad_grid(4, 4, jitter=1e-6, seed=3)
    rep = quiet(analyze, s, budget=Budget(cone_flops=0, min_cone_iterations=3))
    srch = rep.second_order["search_flat"]
    assert srch["iterations"] == 3 and "budget" in srch["stopped_because"]
    assert 0 < rep.second_order["min_residual"] < 1e3 * rep.second_order["tolerance"]
    assert rep.classification == "undetermined" and not rep.success
    assert "inconclusive" in rep.reason and rep.first_order_modes == rep.first_order_modes_raw
    full = quiet(analyze, s)
    assert full.classification != "undetermined"
    assert full.second_order["min_residual"] <= full.second_order["tolerance"]


def test_max_seconds_gives_up_naming_the_step():
    s = G.quad_grid(4, 4, jitter=0.2, seed=1)
    with pytest.raises(AnalysisGaveUp) as ei:
        quiet(analyze, s, max_seconds=0)
    assert isinstance(ei.value, SolverError)
    assert "gave up at step" in str(ei.value) and ei.value.step in str(ei.value)
    assert ei.value.step.startswith("second order")
    with pytest.raises(OrigamiError, match="max_seconds"):
        analyze(s, max_seconds=float("nan"))


def test_cli_max_seconds(tmp_path):
    src = tmp_path / "grid.fold"
    io.write(G.quad_grid(4, 4, jitter=0.2, seed=1), src)
    # a limit that runs out at once (0 itself is refused as bad input, like a negative
    # time: tests/core/test_cli_eyes.py)
    p = run("analyze", src, "--max-seconds", "1e-9", check=False)
    # the time limit decided nothing: 'undetermined' (exit 3), not bad input (exit 2)
    assert p.returncode == 3
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("undetermined: ")
    assert "analysis gave up at step" in lines[0]
    assert "Traceback" not in p.stderr
    ok = json.loads(run("analyze", src, "--json").stdout)
    assert ok["classification"] == "rigid" and ok["budget"]["max_seconds"] == 60.0


# ------------------------------------------------------------------- rounding luck
def test_cone_step_on_a_rank_deficient_jacobian_is_defined():
    """More modes than forms: the normal matrix of the Gauss–Newton step is singular. The
    old step solved it with a damping that could fall below rounding (LinAlgError with one
    BLAS thread); the SVD step with a floored damping is defined there and converges."""
    rng = np.random.default_rng(0)
    m = 12
    A = rng.standard_normal((m, m))
    Q = np.stack([np.diag(np.r_[1.0, -1.0, np.zeros(m - 2)]),   # c0² = c1²
                  (A + A.T) * 0.0])                            # a vanishing form
    for seed in range(20):
        c0 = np.random.default_rng(seed).standard_normal(m)
        c, res, it = _solve_quadratic_cone(Q, c0)
        assert np.isfinite(c).all() and abs(np.linalg.norm(c) - 1) < 1e-12
        assert res < 1e-12 and abs(c[0] ** 2 - c[1] ** 2) < 1e-12 and it <= 40
    # a zero gradient (every form vanishes at the start) is no error either
    c, res, it = _solve_quadratic_cone(np.zeros((3, m, m)), np.ones(m))
    assert res == 0.0 and it == 0


@need_data
def test_drawn_miura_analyses_with_one_blas_thread():
    """`analyze miura-ori.svg` raised LinAlgError: Singular matrix with
    OPENBLAS_NUM_THREADS=1 (and answered with two); it answers, with the right verdict."""
    env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    p = run("analyze", OSIM / "miura-ori.svg", "--json", env=env, check=False)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr
    rep = json.loads(p.stdout)
    assert rep["classification"] == "finite" and rep["dof"] == 1
    # the command line adds its own way to make the motion exact to the library's reason
    assert rep["continuation"]["exact_by"] == "design"
    assert rep["reason"].endswith(f"; `design --from {OSIM / 'miura-ori.svg'} --out F.fold` "
                                  f"does that"), rep["reason"]


# ------------------------------------------------------- the data's own precision
@need_data
@pytest.mark.parametrize("name, snap", [("miura-ori.svg", True), ("miura-ori.svg", False),
                                        ("miura_sharpangle.svg", True)])
def test_drawn_miura_is_finite_to_its_precision(name, snap):
    """The canonical rigid-foldable Miura drawn with few digits was called 'infinitesimal'
    ("corrector failed … residual 9.24e-11") against a 1e-12 target although the drawing
    is only good to ~1e-5 of its size. The verdict now uses the data's precision and says
    so."""
    s = quiet(io.read, OSIM / name, snap=snap)
    prec = surface_precision(s)
    assert 1e-6 < prec < 1e-4          # 3 decimals on coordinates of a few hundred units
    rep = quiet(analyze, s)
    assert rep.classification == "finite" and rep.dof == 1
    tol_c = rep.tolerances["continuation_residual"]
    assert tol_c == pytest.approx(10 * prec * s.scale)
    assert rep.tolerances["data_precision"] == pytest.approx(prec)
    assert rep.continuation.strict is False and rep.continuation.strict_result
    assert "precision" in rep.reason and "designing it (Eq. 10)" in rep.reason
    assert "`" not in rep.reason and "--" not in rep.reason, rep.reason
    assert rep.continuation.details["exact_by"] == "design"
    # independent evidence: fold the drawing 20° with rigid panels and measure, with this
    # test's own arithmetic, that no distance inside a panel changed beyond the data's
    # precision while the pattern really moved (unsnapped, the drawing's Kawasaki error of
    # ~4e-5 rad grows with the fold: at 33° it exceeds the target)
    from freecad_origami.core.folding import simulate_folding
    res = quiet(simulate_folding, s, to_degrees=20.0, frames=4, residual_tol=tol_c,
                check_collisions=False)
    assert res.stopped_because == "target", res.message
    X0, X1 = res.frames[0], res.frames[-1]
    assert panel_distance_change(s, X0, X1) <= 20 * prec * s.scale
    assert np.max(np.linalg.norm(X1 - X0, axis=1)) > 0.05 * s.scale
    assert np.ptp(X1[:, 2]) > 0.02 * s.scale            # it left the plane


def test_a_shaky_state_is_not_made_finite_by_the_precision():
    """The looser target is bounded by the motion's own size: the shaky cube with a flat
    centre vertex (first-order mode, no motion) stays 'infinitesimal'; a generic flat grid
    is not made 'finite' by rounding it to 3 decimals (to that precision it may have a
    second-order direction — 'infinitesimal' — but no motion)."""
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                  [1, 1, 1], [0, 1, 1], [0.5, 0.5, 1]], float)
    P = [[0, 3, 2, 1], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7],
         [4, 5, 8], [5, 6, 8], [6, 7, 8], [7, 4, 8]]
    rep = quiet(analyze, Surface(X, P, name="shaky-cube"))
    assert rep.classification == "infinitesimal"
    g = G.quad_grid(4, 4, a=100.0, b=100.0, jitter=0.2, seed=2)
    g = g.with_vertices(np.round(g.vertices, 3))
    assert surface_precision(g) > 1e-7
    rep = quiet(analyze, g)
    assert rep.classification in ("rigid", "infinitesimal")
    assert quiet(analyze, G.quad_grid(4, 4, a=100.0, b=100.0, jitter=0.2, seed=2)
                 ).classification == "rigid"


# ----------------------------------------------------------------- claims backed
def test_non_planar_panel_is_reported_not_classified(tmp_path):
    s = G.quad_grid(3, 3)
    L = float(s.edge_lengths.mean())
    X = s.vertices.copy()
    X[10, 2] += 0.6 * L                  # a corner of the centre panel (panel 4)
    t = s.with_vertices(X)
    # this test's own plane fit: the centre panel is far from planar
    p = np.asarray(t.panels[4])
    c = X[p].mean(axis=0)
    n = np.linalg.svd(X[p] - c)[2][-1]
    assert np.max(np.abs((X[p] - c) @ n)) / L > 0.1
    rep = quiet(analyze, t)
    assert rep.classification == "undetermined" and rep.success is False
    assert "not planar" in rep.message and rep.warnings
    worst = int(np.argmax(t.planarity_error))
    assert f"panel {worst} " in rep.message
    src = tmp_path / "warped.fold"
    io.write(t, src)
    p = run("analyze", src, check=False)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    err = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "not planar" in err[0]
    d = json.loads(run("analyze", src, "--json", check=False).stdout)
    assert d["success"] is False and d["warnings"] and d["tolerances"]["planarity"] > 0


def test_planar_input_is_a_success_with_its_tolerances():
    rep = quiet(analyze, G.miura(3, 3, H=0.5))
    assert rep.success and rep.classification == "finite" and not rep.warnings
    d = rep.to_dict()
    for k in ("data_precision", "rank_tol", "second_order", "planarity",
              "continuation_residual"):
        assert d["tolerances"][k] is not None and d["tolerances"][k] > 0
    assert d["message"].startswith("finite")


def test_design_with_no_first_order_mode_fails(tmp_path):
    """An unassigned cube: w = 0 satisfies Eq. 11 and the solver called it 'converged'
    with 0 first-order modes. No flexible form was found: it must say so."""
    from freecad_origami.core.design import DesignState
    from freecad_origami.core.recipes import design_surface
    from freecad_origami.core.solver import initial_solution
    from freecad_origami.core.rigidity import first_order_analysis
    cube = cube_unassigned()
    assert first_order_analysis(cube).first_order_modes == 0    # independent: rigid
    res = quiet(initial_solution, DesignState(cube))
    assert not res.success and "no flexible form found" in res.message
    with pytest.raises(SolverError, match="no flexible form found"):
        quiet(design_surface, cube)
    # Through the CLI: the FOLD writer gives a 3D state the letters its geometry means (every
    # cube edge convex: "M"), so the design from the file asks for mountains everywhere and
    # stalls instead; either way it is one honest error and no output.
    src, out = tmp_path / "cube.fold", tmp_path / "out.fold"
    io.write(cube, src)
    p = run("design", "--from", src, "--out", out, check=False)
    assert p.returncode == 2 and not out.exists()
    err = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and ("no flexible form found" in err[0]
                              or "did not converge" in err[0]), err


def test_eggbox_example_designs_and_moves():
    """`eggbox` stalled in step 2: its recipe asked for Eq. 10 (flat), developability and
    one M/V sign per hinge, none of which an eggbox has. It designs now, and the result is
    checked independently: a bar-and-joint mode, and a rigid-panel motion measured here."""
    from freecad_origami.core.folding import simulate_folding
    from freecad_origami.core.recipes import design_example
    from freecad_origami.core.rigidity import first_order_analysis
    d = quiet(design_example, "eggbox")
    assert d.success and d.first_order_modes == 1
    assert d.summary()["equilibrium_residual"] < 1e-10
    s = d.surface
    assert first_order_analysis(s).first_order_modes >= 1
    rho0 = s.fold_angles[s.foldlines]
    res = quiet(simulate_folding, s, to_degrees=math.degrees(rho0[0]) * 0.5 if rho0[0] else
                20.0, frames=4, driver=int(s.foldlines[0]), check_collisions=False)
    assert res.stopped_because == "target", res.message
    assert panel_distance_change(s, res.frames[0], res.frames[-1]) < 1e-8 * s.scale
    moved = np.max(np.abs(res.fold_angles[-1] - res.fold_angles[0]))
    assert moved > 5.0


def test_fold_of_a_rigid_input_is_one_error_and_writes_nothing(tmp_path):
    src = tmp_path / "grid.fold"
    io.write(G.quad_grid(3, 3, jitter=0.2), src)
    out = tmp_path / "motion.fold"
    p = run("fold", src, "--out", out, check=False)
    assert p.returncode == 2 and not out.exists()
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: fold:")
    assert "does not fold" in lines[0]
    out.write_bytes(b"old contents")
    p = run("fold", src, "--out", out, check=False)
    assert p.returncode == 2 and out.read_bytes() == b"old contents"


def test_a_failed_linear_solve_is_a_solver_error(monkeypatch):
    """Whatever linear solve fails inside the analysis (9 fuzz cases raised LinAlgError out
    of it), the caller gets one SolverError naming the surface, which the command line
    prints as one `error:` line."""
    import freecad_origami.core.kinematics.hinge as H

    def broken(*a, **k):
        raise np.linalg.LinAlgError("Singular matrix")
    monkeypatch.setattr(H, "numerical_rank", broken)
    with pytest.raises(SolverError, match="'hex-like'.*linear solve failed"):
        quiet(analyze, G.miura(2, 2, H=0.4, name="hex-like"))
