"""The analysis's verdicts and the command line's exit status: 0 when a classification is
given, 3 when it is undetermined because a bounded search gave up (the message names the
step and why), 2 for bad input."""
import json
import math
import warnings

import numpy as np
import pytest

from freecad_origami import cli, io
from freecad_origami.core import generators as G
from freecad_origami.core import analysis as A
from freecad_origami.core.analysis import INPUT_CHECK, Budget, analyze, data_precision
from freecad_origami.core.folding import panel_distance_error, simulate_folding
from freecad_origami.core.rigidity import first_order_analysis, stress_test_second_order


def quiet(fn, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **kw)


def test_an_inconclusive_search_exits_3_naming_the_step(tmp_path, monkeypatch, capsys):
    """A second-order search cut by its budget close to a solution (a real report: a nearly
    flat-foldable grid with a 3-iteration budget) is 'undetermined' with the step named, and
    the command line says so with exit status 3, not the bad-input status 2."""
    s = G.quad_grid(4, 4, jitter=1e-6, seed=3)
    rep = quiet(analyze, s, budget=Budget(cone_flops=0, min_cone_iterations=3))
    assert rep.classification == "undetermined" and not rep.success
    assert rep.undetermined_step == "second order (Eq. 9)"
    assert "at step 'second order (Eq. 9)'" in rep.reason and "budget" in rep.reason
    src = tmp_path / "grid.fold"
    io.write(s, src)
    monkeypatch.setattr(A, "analyze_file_report", lambda surface, **kw: rep.to_dict())
    code = quiet(cli.main, ["analyze", str(src), "--json"])
    out, err = capsys.readouterr()
    assert code == 3
    d = json.loads(out)
    assert d["classification"] == "undetermined" and d["undetermined_step"] == rep.undetermined_step
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("undetermined: ")
    assert "second order (Eq. 9)" in lines[0] and "Traceback" not in err


def test_bad_input_stays_exit_2(tmp_path, capsys):
    """A panel far off its plane is bad input, not an undecided search: the report names the
    input check, and the command line exits 2 with one error line."""
    s = G.quad_grid(3, 3)
    X = s.vertices.copy()
    X[10, 2] += 0.6 * float(s.edge_lengths.mean())
    bad = s.with_vertices(X)
    rep = quiet(analyze, bad)
    assert rep.classification == "undetermined" and rep.undetermined_step == INPUT_CHECK
    src = tmp_path / "warped.fold"
    io.write(bad, src)
    code = quiet(cli.main, ["analyze", str(src)])
    err = capsys.readouterr().err
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "not planar" in lines[0]


def test_a_classified_file_exits_0(tmp_path, capsys):
    src = tmp_path / "miura.fold"
    io.write(G.miura(3, 3, H=0.5), src)
    code = quiet(cli.main, ["analyze", str(src), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["classification"] == "finite" and d["undetermined_step"] is None


SQUARETWIST = __import__("pathlib").Path(__file__).resolve().parents[2].parent / "shared" / \
    "data" / "external" / "fold-spec" / "squaretwist.fold"


@pytest.mark.skipif(not SQUARETWIST.is_file(), reason="../shared/data/external missing")
def test_squaretwist_is_finite_by_the_independent_checks():
    """The FOLD specification's square twist (frame title 'Rigidly folded square twist'; a
    data listing calls it 'not rigidly foldable'): the classifier says 'finite', and the
    independent computations agree. The bar-and-joint model (core/rigidity.py, its own
    matrices) has one non-trivial flex that passes its own second-order stress test, and the
    folding simulation folds it rigidly through about 90° (its driver from 65° to about 157°)
    with the panel constraints held to the data's precision and at most 3 corrector
    iterations per step. So this folded state is a mechanism; the listing's 'not rigidly
    foldable' is not what the file's geometry shows (whether the motion reaches the flat
    sheet is not checked here)."""
    s = io.read(SQUARETWIST)
    rep = quiet(analyze, s)
    assert (rep.classification, rep.dof) == ("finite", 1)
    bj = first_order_analysis(s)
    assert bj.first_order_modes == 1
    assert stress_test_second_order(bj).verdict == "second-order flexible"
    res = quiet(simulate_folding, s, frames=20, check_collisions=False)
    drv = res.driver
    swept = abs(float(res.fold_angles[-1][drv] - res.fold_angles[0][drv]))
    assert swept > 60.0
    assert max(res.residuals) <= 10 * rep.data_precision * s.scale
    assert max(res.newton_iterations) <= 3
    for X in res.frames[1:]:
        assert panel_distance_error(s, X) <= 10 * rep.data_precision * s.scale


# ------------------------------------------------------- verdicts at the data's precision
def test_float32_coordinates_have_float32_precision():
    """Origami Simulator's FOLD export writes float32 values with 17 digits
    (-0.7071067690849304): they are as precise as float32, not as float64. Random doubles
    and decimals keep their own precision."""
    rng = np.random.default_rng(1)
    X = rng.uniform(-1.0, 1.0, (400, 3))
    X32 = X.astype(np.float32).astype(float)
    p32 = data_precision(X32, 1.0)
    assert 2.0 ** -26 <= p32 <= 2.0 ** -24          # half a float32 ulp at |x| ≤ 1
    assert data_precision(X, 1.0) < 1e-15
    # 7 decimal digits are not float32 data even though float32 holds about 7 digits
    assert data_precision(np.round(X * 100, 5), 100.0) == pytest.approx(5e-8, rel=0.5)


def test_a_float32_surface_is_judged_at_float32_precision():
    """A flat Miura whose coordinates went through float32: its second-order and
    continuation tolerances come from float32 precision, and the verdict is 'finite'
    within that precision (before, the data counted as exact, and the float32 rounding
    was taken for a failure of the motion)."""
    s = G.miura(4, 4)
    s32 = s.with_vertices(s.vertices.astype(np.float32).astype(float))
    rep = quiet(analyze, s32)
    p = rep.tolerances["data_precision"]
    assert p >= 2.0 ** -26 / s32.scale
    assert rep.tolerances["second_order"] >= 100 * p
    assert (rep.classification, rep.dof) == ("finite", 1)
    assert rep.tolerances["continuation_residual"] <= 10 * p * s32.scale * (1 + 1e-12)


MIURA_SHARP = SQUARETWIST.parents[1] / "origami-simulator" / "miura_sharpangle.svg"


@pytest.mark.skipif(not MIURA_SHARP.is_file(), reason="../shared/data/external missing")
def test_a_coarse_drawing_says_what_it_does_within_its_precision():
    """miura_sharpangle.svg (Origami Simulator's rigid-foldable Miura, 3–4 digits, relative
    precision about 5e-5) without --snap: as drawn it does not leave the flat state at the
    strict target ('infinitesimal' is what was checked), and within its precision it folds;
    at that precision the fold cannot tell a mechanism from a shaky pattern (a rounded
    generic grid folds too), so the report says both, with the tolerances and the fold
    angle, instead of claiming either. Before, the looser run was not made at all above a
    precision of 1e-5 and nothing but 'infinitesimal' was said."""
    s = io.read(MIURA_SHARP)
    rep = quiet(analyze, s)
    p = rep.data_precision
    assert p > 1e-5
    assert rep.classification == "infinitesimal"
    near = rep.continuation.at_precision
    assert near["finite"] is True
    assert near["residual_tol"] == pytest.approx(10 * p * s.scale)
    assert math.radians(near["degrees"]) ** 2 >= 100 * 10 * p * (1 - 1e-9)
    assert "within the drawing's precision" in rep.reason
    # the library names the problem; each front end its own way to make the drawing exact
    assert "making the drawing exact would tell" in rep.reason
    assert "`" not in rep.reason and "--" not in rep.reason, rep.reason
    assert rep.continuation.details["exact_by"] == "snap"
    assert rep.to_dict()["continuation"]["exact_by"] == "snap"
    rep_cli = cli.exact_hint(rep.to_dict(), "m.svg")
    assert rep_cli["reason"].endswith("; `analyze m.svg --snap` or `design --from m.svg "
                                      "--out F.fold` make such a drawing exact")
    assert any("within the data's precision" in w and "does not tell" in w
               for w in rep.warnings)
