"""A STEP of touching or overlapping panels is not written silently: ``export --step``
runs the overlap test of ``check`` (io.step.touching_pairs, one implementation) before it
writes, refuses with one error naming the first pair (no file), and ``--allow-overlap``
writes with a warning. A Miura-ori folded part way is still written and ``check`` clean.
cadquery (optional) is needed: the tests skip without it."""
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.core.examples import patterns
from freecad_origami.core.surface import Surface
from freecad_origami.errors import OverlappingSolidsError
from freecad_origami.fabrication.thick import thick_panels
from freecad_origami.tolerances import MERGE_REL

pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))
BOX = SHARED / "data" / "external" / "fold-spec" / "box.fold"


def run(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "freecad_origami", *map(str, args)],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)


def _box():
    if not BOX.is_file():
        pytest.skip(f"shared data missing ({BOX})")
    return BOX


def miura(H):
    """A 3 × 3 Miura-ori of 10 mm panels part way folded (height H of the zig-zag)."""
    return patterns.miura(nx=3, ny=3, a=10.0, b=10.0, H=H)


def test_box_folded_flat_is_refused_with_the_first_pair_named(tmp_path):
    """box.fold is folded flat: with --method offset --side top its panels lie on each
    other. Before, the STEP was written (exit 0) and `check` found 21 problems in it; now:
    exit 2, one `error:` line naming two panels and the options, no file at all (the DXF
    asked for in the same command is not written either)."""
    step, dxf = tmp_path / "box.step", tmp_path / "box.dxf"
    p = run("export", _box(), "--method", "offset", "--side", "top", "--step", step,
            "--dxf", dxf)
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    assert "Traceback" not in p.stderr
    m = re.search(r"panel (\d+) and panel (\d+) touch or overlap", lines[0])
    assert m and int(m.group(1)) != int(m.group(2)), lines[0]
    for opt in ("--rho-max", "--method", "--thickness", "--allow-overlap"):
        assert opt in lines[0], opt
    assert not step.exists() and not dxf.exists()
    assert list(tmp_path.iterdir()) == []          # no temporary file left either


def test_allow_overlap_writes_with_a_warning_and_check_agrees(tmp_path):
    """--allow-overlap writes the same panels with a warning; `check` on that file finds
    exactly the pairs the exporter counted (one test: touching_pairs)."""
    step = tmp_path / "box.step"
    p = run("export", _box(), "--method", "offset", "--side", "top", "--step", step,
            "--allow-overlap")
    assert p.returncode == 0, p.stderr
    warn = [l for l in p.stdout.splitlines() if l.startswith("warning: ")]
    assert len(warn) == 1 and "touch or overlap" in warn[0], p.stdout
    n_more = int(re.search(r"(\d+) more pair", warn[0]).group(1))
    from freecad_origami.io.check import check
    rep = check(str(step))
    touch = [q for q in rep.problems if q.code == "step-touch"]
    # the check names 20 pairs and one line "… and N more"
    named = [q for q in touch if q.message.startswith("solids ")]
    rest = [int(re.search(r"and (\d+) more", q.message).group(1)) for q in touch
            if q.message.startswith("…")]
    assert len(named) + sum(rest) == n_more + 1


def test_write_step_api_refuse_warn_allow(tmp_path):
    """The library: write_step(..., overlap=) refuse → OverlappingSolidsError, no file;
    warn → written with a UserWarning naming the pair; allow (default) → written quietly
    (hinge_gap=0 panels touch along their hinges by design)."""
    from freecad_origami.io.step import write_step
    s = miura(6.0)
    tp = thick_panels(s, 0.5, rho_max=120, hinge_gap=0.0)       # touching hinges
    out = tmp_path / "t.step"
    with pytest.raises(OverlappingSolidsError) as ei:
        write_step(tp, out, overlap="refuse")
    assert not out.exists() and ei.value.pairs
    i, j, d = ei.value.pairs[0]
    assert i < j and d <= MERGE_REL * s.scale
    assert f"panel {i} and panel {j}" in str(ei.value)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert write_step(tp, out, overlap="warn") == 9
    assert out.exists() and any("touch or overlap" in str(w.message) for w in caught)
    out.unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert write_step(tp, out) == 9
    with pytest.raises(Exception, match="overlap must be one of"):
        write_step(tp, tmp_path / "u.step", overlap="maybe")
    # with the product's hinge gap the same panels are apart: refuse writes them
    tp = thick_panels(s, 0.5, rho_max=120, hinge_gap=None)
    assert write_step(tp, tmp_path / "g.step", overlap="refuse") == 9


def test_pieces_of_one_panel_are_not_a_pair(tmp_path):
    """A non-convex (L-shaped) panel is built as touching convex pieces: those are one
    panel and never refused; touching_pairs without groups does see them touch."""
    from freecad_origami.io.step import polyhedra_to_cadquery, touching_pairs, write_step
    X = np.array([[0, 0, 0], [20, 0, 0], [20, 10, 0], [10, 10, 0], [10, 20, 0], [0, 20, 0.]])
    tp = thick_panels(Surface(X, [[0, 1, 2, 3, 4, 5]]), 1.0)
    assert len(tp.solids) >= 2 and set(tp.panel_of) == {0}
    cs = polyhedra_to_cadquery(tp.solids)
    assert touching_pairs(cs) != []
    assert touching_pairs(cs, groups=list(tp.panel_of)) == []
    assert write_step(tp, tmp_path / "l.step", overlap="refuse") == len(tp.solids)


def test_miura_part_way_folded_is_written_and_check_clean(tmp_path):
    """A Miura-ori half folded, the export defaults (5 % hinge gap): written (exit 0) and
    `check` finds no problem in the file (no touching pair)."""
    src = tmp_path / "miura.fold"
    io.write(miura(6.0), src)
    step = tmp_path / "miura.step"
    p = run("export", src, "--step", step, "--thickness", "0.5", "--rho-max", "120")
    assert p.returncode == 0 and "warning" not in p.stdout, p.stdout + p.stderr
    assert step.is_file()
    c = run("check", step)
    assert c.returncode == 0, c.stdout + c.stderr
    from freecad_origami.io.step import read_step_solids
    assert len(read_step_solids(step)) == 9
