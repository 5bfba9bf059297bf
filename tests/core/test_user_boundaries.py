"""What a first user meets at the product's boundaries: the real files of
../shared/data/external and the small drawing mistakes designers make, read, checked and
written again (session 6, branch eyes).

Each test reproduces something the earlier code got wrong:

* ``check`` called Origami Simulator's own sample drawings broken: line end points that the
  drawing rounds to 3 decimals (0.002 units apart, meant as one vertex, merged by our reader and
  by Origami Simulator alike) were reported as vertices Origami Simulator would lose;
* a crease line that stops short of the line it should meet bounds no panel and was dropped
  without a word (Origami Simulator joins ends closer than 3 units and folds it);
* a folded FOLD file whose M/V letters are all seen from the other side of its panels
  (the FOLD specification's own ``box.fold``) was written back with the letters the geometry
  can judge corrected but those of panels folded onto each other (±180°, which the geometry
  cannot judge) left from the other side: a pattern that mixes both sides;
* the command line printed the library's warnings in Python's format, with a source file and a
  line of code.
"""
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami.errors import OrigamiWarning
from freecad_origami.io import check, read, write
from freecad_origami.io.svg import read_svg

ROOT = Path(__file__).resolve().parents[2]
# the command line of this checkout, also for an interpreter without the package installed
# (Debian's python3 in the core-system tier)
_CLI_ENV = dict(os.environ, PYTHONPATH=str(ROOT))
EXTERNAL = ROOT.parent / "shared" / "data" / "external"
OS_FILES = EXTERNAL / "origami-simulator"
needs_external = pytest.mark.skipif(not EXTERNAL.is_dir(), reason="../shared/data/external missing")

HEAD = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 1000">'
SQUARE = ('<line x1="0" y1="0" x2="1000" y2="0" stroke="#000"/>'
          '<line x1="1000" y1="0" x2="1000" y2="1000" stroke="#000"/>'
          '<line x1="1000" y1="1000" x2="0" y2="1000" stroke="#000"/>'
          '<line x1="0" y1="1000" x2="0" y2="0" stroke="#000"/>')


def codes(rep, code):
    return [p for p in rep.problems if p.code == code]


# ------------------------------------------------------------------------ check, os-merge
@needs_external
@pytest.mark.parametrize("name", ["miura-ori.svg", "reschTriTessellation.svg",
                                  "singlesquaretwist.svg"])
def test_check_does_not_call_drawing_round_off_a_lost_vertex(name):
    """These drawings' end points differ by 0.001-0.006 units where lines meet (3 decimals);
    our reader and Origami Simulator both read one vertex there. Before: 21 os-merge problems
    each (20 pairs and '… and N more'), exit status 1 on Origami Simulator's own samples."""
    path = OS_FILES / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = read_svg(path)
    V = np.asarray(s.vertices)[:, :2]
    d = np.hypot(*(V[:, None, :] - V[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() > 3.0          # independent: no two vertices of the reading within 3 units
    rep = check(path)
    assert codes(rep, "os-merge") == []


def test_check_still_reports_two_vertices_closer_than_three_units(tmp_path):
    """Two crease ends 2 units apart in a 1000-unit drawing are two vertices for us (2e-3 of
    the drawing, above the reader's merge) and one for Origami Simulator: reported, once."""
    svg = (HEAD + SQUARE + '<line x1="0" y1="0" x2="500" y2="500" stroke="#f00"/>'
           '<line x1="502" y1="500" x2="1000" y2="1000" stroke="#f00"/>'
           '<line x1="500" y1="500" x2="502" y2="500" stroke="#f00"/>'
           '<line x1="500" y1="500" x2="0" y2="1000" stroke="#00f"/>'
           '<line x1="502" y1="500" x2="1000" y2="0" stroke="#00f"/></svg>')
    p = tmp_path / "near.svg"
    p.write_text(svg)
    merge = codes(check(p), "os-merge")
    assert len(merge) == 1
    assert "(500, 500) and (502, 500)" in merge[0].message or \
        "(502, 500) and (500, 500)" in merge[0].message
    assert "2 user units apart" in merge[0].message


# ---------------------------------------------------------------- SVG: a line left out
def test_a_crease_that_stops_short_is_named_in_a_warning(tmp_path):
    """A mountain diagonal ending 4.24 units short of the corner bounds no panel. Before: the
    surface was read as one square panel with no warning at all."""
    p = tmp_path / "short.svg"
    p.write_text(HEAD + SQUARE + '<line x1="0" y1="0" x2="997" y2="997" stroke="#f00"/></svg>')
    with pytest.warns(OrigamiWarning) as rec:
        s = read_svg(p)
    assert len(s.panels) == 1 and s.metadata["svg:dropped_edges"] == 1
    msgs = [str(w.message) for w in rec if "bound no panel" in str(w.message)]
    assert len(msgs) == 1
    m = msgs[0]
    assert "short.svg" in m and "1 line piece(s)" in m and "mountain line" in m
    assert "(997, 997)" in m and "4.24 user units from the vertex (1000, 1000)" in m


def test_a_complete_drawing_gives_no_such_warning(tmp_path):
    p = tmp_path / "full.svg"
    p.write_text(HEAD + SQUARE + '<line x1="0" y1="0" x2="1000" y2="1000" stroke="#f00"/></svg>')
    with warnings.catch_warnings():
        warnings.simplefilter("error", OrigamiWarning)
        s = read_svg(p)
    assert len(s.panels) == 2


@needs_external
def test_hypar_dangling_line_is_named():
    """hypar.svg: one undriven line ends 2.95 units from the vertex (630, 522) it was drawn to
    (Origami Simulator joins them); we leave it out, and now say which."""
    with pytest.warns(OrigamiWarning, match=r"1 line piece\(s\) bound no panel.*\(629\.168, "
                                             r"524\.834\) is 2\.95 user units from the vertex "
                                             r"\(630, 522\)"):
        read_svg(OS_FILES / "hypar.svg")


# ------------------------------------------------- FOLD writer: letters from the other side
def _letters_vs_geometry(frame):
    """(given letter, dihedral in degrees from the file's own numbers, valley +) per two-panel
    edge; computed here, not with the package (the panels are convex: the normal of a panel
    is that of its first three corners)."""
    X = np.array([list(p) + [0.0] * (3 - len(p)) for p in frame["vertices_coords"]], float)
    faces = frame["faces_vertices"]

    def normal(f):
        n = np.cross(X[f[1]] - X[f[0]], X[f[2]] - X[f[0]])
        return n / np.linalg.norm(n)

    side = {}
    for k, f in enumerate(faces):
        for i in range(len(f)):
            side[(f[i], f[(i + 1) % len(f)])] = k
    out = []
    for (a, b), letter in zip(frame["edges_vertices"], frame["edges_assignment"]):
        f, g = side.get((a, b)), side.get((b, a))
        if f is None or g is None or letter not in "MV":
            continue
        n1, n2 = normal(faces[f]), normal(faces[g])
        e = (X[b] - X[a]) / np.linalg.norm(X[b] - X[a])
        ang = -np.degrees(np.arctan2(np.dot(np.cross(n1, n2), e), np.dot(n1, n2)))
        out.append((letter, ang))
    return out


@needs_external
def test_box_letters_seen_from_the_other_side_are_flipped_together(tmp_path):
    """box.fold: each of its 19 creases the geometry can judge (45°, 90°, 135°) has the letter
    opposite to its dihedral, so the file names M and V from the other side of its panels.
    Before: those 19 were corrected and the 39 creases folded flat onto each other kept the
    file's letters — 17 of the file's 34 valleys written M, the other 17 kept V. After: all 58
    letters are flipped together, and ``check`` finds the written file consistent."""
    src = EXTERNAL / "fold-spec" / "box.fold"
    given = json.loads(src.read_text())
    judged = [(l, a) for l, a in _letters_vs_geometry(given) if 1.0 < abs(a) < 179.0]
    assert len(judged) == 19
    assert all((l == "V") == (a < 0) for l, a in judged)     # every one the other way round
    out = tmp_path / "box.fold"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write(read(src), out)
    got = json.loads(out.read_text())
    flip = {"M": "V", "V": "M", "B": "B"}
    assert got["edges_assignment"] == [flip[x] for x in given["edges_assignment"]]
    assert all((l == "V") == (a > 0) for l, a in _letters_vs_geometry(got) if 1.0 < abs(a) < 179.0)
    assert not [p for p in check(out).problems if p.code == "letter-geometry"]
    # written again: nothing changes any more
    out2 = tmp_path / "box2.fold"
    write(read(out), out2)
    assert json.loads(out2.read_text())["edges_assignment"] == got["edges_assignment"]


@needs_external
def test_letters_that_agree_with_the_geometry_keep_the_stacked_ones(tmp_path):
    """simple.fold: its one judgeable crease (V at +90°) agrees, so the two creases folded
    flat onto each other keep their M."""
    src = EXTERNAL / "fold-spec" / "simple.fold"
    write(read(src), tmp_path / "simple.fold")
    got = json.loads((tmp_path / "simple.fold").read_text())
    assert got["edges_assignment"] == json.loads(src.read_text())["edges_assignment"]
    assert got["edges_foldAngle"][:3] == pytest.approx([90.0, -180.0, -180.0])


# ------------------------------------------------------------- the command line's warnings
def test_cli_prints_library_warnings_as_one_warning_line(tmp_path):
    """A scrap outside the sheet's outline is dropped with a warning. Before:
    ``…/io/__init__.py:NN: OrigamiWarning: …`` and the code line below it."""
    p = tmp_path / "scrap.svg"
    scrap = "".join(f'<line x1="{a}" y1="{b}" x2="{c}" y2="{d}" stroke="#000"/>' for a, b, c, d in
                    [(2000, 0, 2100, 0), (2100, 0, 2100, 100), (2100, 100, 2000, 100),
                     (2000, 100, 2000, 0)])
    p.write_text(HEAD + SQUARE + scrap +
                 '<line x1="0" y1="0" x2="1000" y2="1000" stroke="#f00"/></svg>')
    r = subprocess.run([sys.executable, "-m", "freecad_origami", "info", str(p)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300, env=_CLI_ENV)
    assert r.returncode == 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "scrap.svg" in lines[0]
    assert "separate piece" in lines[0]
    assert "OrigamiWarning" not in r.stderr and ".py:" not in r.stderr


# ----------------------------------------------------------------- kit: the unit of a size
def test_a_panel_too_large_for_the_sheet_is_measured_in_mm(tmp_path):
    """A unit square cut at 1,000 mm per model unit: its panels are 1,000 mm wide on a
    300 × 200 sheet. Before: "(1e+03 × 1e+03 model units, with its tabs)" — millimetres
    called model units."""
    from freecad_origami.errors import OrigamiError
    from freecad_origami.fabrication.kit import make_kit
    p = tmp_path / "sq.fold"
    p.write_text(json.dumps({"vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
                             "faces_vertices": [[0, 1, 2], [0, 2, 3]],
                             "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]],
                             "edges_assignment": ["B", "B", "B", "B", "V"],
                             "edges_foldAngle": [0, 0, 0, 0, 90]}))
    with pytest.raises(OrigamiError, match=r"\(1000 × 1000 mm, with its tabs\) does not fit"):
        make_kit(read(p), "paper", (300, 200), scale=1000.0)


# ------------------------------------------------------------ check of a broken STEP file
def test_check_of_a_broken_step_prints_one_error_line_and_nothing_else(tmp_path):
    """Before: OpenCASCADE's ``**** ERR StepFile : …`` (with terminal colour codes) on stdout
    above the error line."""
    pytest.importorskip("cadquery")
    p = tmp_path / "fake.step"
    p.write_text("not a step file\n")
    r = subprocess.run([sys.executable, "-m", "freecad_origami", "check", str(p)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300, env=_CLI_ENV)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "fake.step" in lines[0]
