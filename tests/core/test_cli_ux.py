"""The command line says what it does: findings of a fresh user (session 6), each run as a user
runs it (``python -m freecad_origami …`` in a subprocess)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))
EXTERNAL = SHARED / "data" / "external"
SIM = EXTERNAL / "origami-simulator"
BOX = EXTERNAL / "fold-spec" / "box.fold"


def run(*args, stdout=subprocess.PIPE):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)],
                          stdout=stdout, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
                          timeout=300)


def one_error(p):
    """Exit 2 with exactly one line on stderr, ``error: …``, and no traceback."""
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    assert "Traceback" not in p.stderr
    return lines[0]


def needs(path):
    if not path.exists():
        pytest.skip(f"{path} not available")


# ------------------------------------------------------------ 1. fold --snap, and the hint
def test_fold_of_a_drawing_that_does_not_fold_names_snap_and_design(tmp_path):
    needs(SIM / "miura-ori.svg")
    out = tmp_path / "x.fold"
    line = one_error(run("fold", SIM / "miura-ori.svg", "--to", 150, "--out", out))
    assert "does not fold" in line
    assert "--snap" in line and "design --from" in line, line
    assert not out.exists()


def test_fold_takes_snap(tmp_path):
    needs(SIM / "simpleVertex.svg")
    out = tmp_path / "x.fold"
    p = run("fold", SIM / "simpleVertex.svg", "--snap", "--to", 150, "--frames", 5,
            "--out", out, "--json")
    assert p.returncode == 0, p.stderr
    info = json.loads(p.stdout)
    assert len(info["driver_angles"]) == 6
    assert abs(abs(info["driver_angles"][-1]) - 150.0) < 1e-6
    assert len(json.loads(out.read_text())["file_frames"]) == 5


def test_the_design_route_the_hint_names_folds(tmp_path):
    """The hint is honest: ``design --from`` the drawing gives a surface that folds."""
    needs(SIM / "miura-ori.svg")
    designed, motion = tmp_path / "d.fold", tmp_path / "m.fold"
    assert run("design", "--from", SIM / "miura-ori.svg", "--out", designed).returncode == 0
    p = run("fold", designed, "--to", 150, "--frames", 4, "--out", motion, "--json")
    assert p.returncode == 0, p.stderr
    assert abs(json.loads(p.stdout)["driver_angles"][-1] - 150.0) < 1e-6


# ------------------------------------------------------- 2. the CLI's words in its warnings
def _flat_miura(tmp_path):
    """A flat Miura pattern whose driver crease is M: ``--to 150`` would fold its mirror image.
    (Its driver is edge 3 under every numpy since the deterministic branch order:
    tests/core/test_branch_choice.py.)"""
    flat = tmp_path / "flat.fold"
    assert run("pattern", "miura", "--fold", 0, "--out", flat).returncode == 0
    return flat


def test_fold_warning_names_the_cli_option_not_the_api(tmp_path):
    p = run("fold", _flat_miura(tmp_path), "--to", 150, "--frames", 3,
            "--out", tmp_path / "x.fold")
    assert p.returncode == 0, p.stderr
    text = p.stdout + p.stderr
    assert "--to 150 would fold the mirror image" in text, text
    assert "to_degrees=" not in text
    assert "(mirror=True folds" not in text


def test_the_python_api_keeps_its_names(tmp_path):
    from freecad_origami import io
    from freecad_origami.core.folding import simulate_folding
    res = simulate_folding(io.read(str(_flat_miura(tmp_path))), to_degrees=150, frames=3)
    assert any("to_degrees=+150°" in w for w in res.warnings), res.warnings


# ------------------------------------------------------------ 3. --fit means one thing
def test_fit_is_the_flat_patterns_side_whatever_outputs(tmp_path):
    pytest.importorskip("cadquery")
    needs(BOX)
    scales = []
    for extra in ([], ["--dxf", tmp_path / "b.dxf"]):
        # box.fold folds panels flat onto each other: its STEP is refused without
        # --allow-overlap (tests/core/test_step_overlap.py); here only the scale matters
        p = run("export", BOX, "--fit", 200, "--rho-max", 170, "--allow-overlap",
                "--step", tmp_path / f"b{len(extra)}.step", *extra, "--json")
        assert p.returncode == 0, p.stderr
        scales.append(json.loads(p.stdout)["scale"])
    from freecad_origami import io
    from freecad_origami.fabrication.unfold import as_drawing, drawing_extent
    k = 200.0 / drawing_extent(as_drawing(io.read(str(BOX))))
    assert scales[0] == pytest.approx(k, rel=1e-12)
    assert scales[1] == pytest.approx(k, rel=1e-12)


def test_export_prints_the_scale_and_what_it_measured(tmp_path):
    needs(BOX)
    p = run("export", BOX, "--fit", 200, "--svg", tmp_path / "b.svg")
    assert p.returncode == 0, p.stderr
    first = p.stdout.splitlines()[0]
    assert first.startswith("scaled by 25 ") and "flat pattern" in first, first
    assert "8 model units" in first


# --------------------------------------------------- 4. options that would change nothing
@pytest.mark.parametrize("opts, words", [
    (["--tabs"], "--tabs needs --net"),
    (["--kerf", "0.1"], "--kerf 0.1 changes nothing"),
    (["--kerf", "0.1", "--profile", "oripa"], "--kerf 0.1 changes nothing"),
])
def test_ignored_export_options_are_refused(tmp_path, opts, words):
    needs(BOX)
    out = tmp_path / "b.dxf"
    line = one_error(run("export", BOX, "--fit", 200, "--dxf", out, *opts))
    assert words in line, line
    assert not out.exists()


def test_kerf_with_an_svg_only_is_refused(tmp_path):
    needs(BOX)
    out = tmp_path / "b.svg"
    line = one_error(run("export", BOX, "--fit", 200, "--svg", out, "--kerf", 0.1))
    assert "--kerf 0.1 changes nothing" in line and "SVG" in line, line
    assert not out.exists()


def test_kerf_with_the_laser_profile_is_accepted(tmp_path):
    needs(BOX)
    out = tmp_path / "b.dxf"
    p = run("export", BOX, "--fit", 200, "--dxf", out, "--profile", "laser", "--kerf", 0.1)
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 0


def test_fold_to_the_start_angle_is_refused(tmp_path):
    pattern, out = tmp_path / "m.fold", tmp_path / "z.fold"
    assert run("pattern", "miura", "--out", pattern).returncode == 0
    line = one_error(run("fold", pattern, "--to", 0, "--out", out))
    assert "already is at --to 0" in line, line
    assert not out.exists()
    p = run("fold", pattern, "--to", 30, "--frames", 3, "--out", out)   # the same file folds
    assert p.returncode == 0, p.stderr
    assert len(json.loads(out.read_text())["file_frames"]) == 3


# ---------------------------------------------------------------- 5. a closed pipe
@pytest.mark.parametrize("cmd", [["info"], ["analyze"]])
def test_a_closed_pipe_ends_quietly(cmd):
    needs(BOX)
    r, w = os.pipe()
    os.close(r)                      # nobody reads: the first write meets a broken pipe
    try:
        p = run(*cmd, BOX, stdout=w)
    finally:
        os.close(w)
    assert p.returncode == 141, (p.returncode, p.stderr)
    assert p.stderr == "", p.stderr


# ------------------------------------------------------- 6. which mode count is which
def test_mode_counts_are_named(tmp_path):
    needs(SIM / "huffmanWaterbomb.svg")
    p = run("analyze", SIM / "huffmanWaterbomb.svg")
    q = run("analyze", SIM / "huffmanWaterbomb.svg", "--json")
    assert q.returncode in (0, 3), q.stderr
    rep = json.loads(q.stdout)
    raw, modes = rep["first_order_modes_raw"], rep["first_order_modes"]
    assert raw > modes > 0
    line = next(l for l in p.stdout.splitlines() if "first_order_modes:" in l)
    assert line.split(":", 1)[1].strip().startswith(
        f"{modes} (of the {raw} raw first-order modes of the hinge model"), line
    warn = next(l for l in p.stdout.splitlines() if l.startswith(f"warning: {raw} "))
    assert warn.startswith(f"warning: {raw} raw first-order modes of the hinge model "
                           f"(first_order_modes_raw; first_order_modes is"), warn
