"""Small mends of the command line (session 7): each text reaches the user once, in words the
user can act on."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import cli, io
from freecad_origami.core import generators as G


def _main(argv, capsys):
    rc = cli.main([str(a) for a in argv])
    o = capsys.readouterr()
    return rc, o.out, o.err


def _warped(tmp_path):
    """A 3 × 3 quad grid with one corner of its centre panel lifted: not planar."""
    s = G.quad_grid(3, 3)
    X = s.vertices.copy()
    X[10, 2] += 0.6 * float(s.edge_lengths.mean())
    src = tmp_path / "warped.fold"
    io.write(s.with_vertices(X), src)
    return src


# ------------------------------------------------- a report's warnings are not repeated
def test_analyze_warnings_printed_once_on_stdout_not_again_on_stderr(tmp_path, capsys):
    src = _warped(tmp_path)
    for _ in range(2):              # the second call: whatever the first left in the registry
        rc, out, err = _main(["analyze", src], capsys)
        assert rc == 2
        shown = [ln for ln in out.splitlines() if ln.startswith("warning: ")]
        assert len(shown) >= 1 and any("not planar" in ln for ln in shown), out
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), err
        assert "not planar" in lines[0]


def test_print_warnings_drops_texts_already_reported(capsys):
    from freecad_origami.errors import OrigamiWarning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for text in ("shown on stdout", "new news", "new news", "part of the error"):
            warnings.warn(text, OrigamiWarning)
    cli._print_warnings(caught, {"shown on stdout", "analyze: x: part of the error, and more"})
    assert capsys.readouterr().err.splitlines() == ["warning: new news"]


# ---------------------------------------------- a fold range refused, in the reader's words
def _single_crease(rho_deg):
    """Two 1 × 2 rectangles joined along the y axis, folded by rho (valley +)."""
    from freecad_origami.core.surface import Surface
    r = np.radians(rho_deg)
    c, s = np.cos(r / 2), np.sin(r / 2)
    X = np.array([[-c, 0, s], [0, 0, 0], [c, 0, s], [-c, 2, s], [0, 2, 0], [c, 2, s]])
    return Surface(X, [[0, 1, 4, 3], [1, 2, 5, 4]])


API_WORDS = ("rho_max", "method=", "side=", "method='", "--")


def test_fold_range_error_names_what_to_change_in_plain_words():
    """The library's text is read through the CLI and the FreeCAD object alike: no keyword
    of one interface (``method='offset'``, ``rho_max``), the change in words."""
    from freecad_origami.errors import FoldRangeError
    from freecad_origami.fabrication.thick import thick_panels
    s = _single_crease(179.0)
    with pytest.raises(FoldRangeError) as ei:
        thick_panels(s, 0.1, rho_max=180.0)
    msg = str(ei.value)
    assert "the offset method" in msg and "a smaller maximum fold angle" in msg, msg
    assert not any(w in msg for w in API_WORDS), msg
    with pytest.raises(FoldRangeError) as ei:        # offset: both sides need 90° when flat
        thick_panels(_single_crease(0.0), 0.1, method="offset", rho_max=180.0)
    msg = str(ei.value)
    assert "a smaller maximum fold angle" in msg and "other side" in msg, msg
    assert not any(w in msg for w in API_WORDS), msg


def test_fold_range_cli_error_keeps_the_option_names(tmp_path, capsys):
    src = tmp_path / "crease.fold"
    io.write(_single_crease(179.0), src)
    rc, out, err = _main(["export", src, "--step", tmp_path / "p.step", "--rho-max", "180"],
                         capsys)
    assert rc == 2 and not (tmp_path / "p.step").exists()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: export --step: "), err
    assert "--method offset" in lines[0] and "--rho-max below 180" in lines[0], err
    assert "rho_max" not in lines[0] and "method='" not in lines[0], err
    # one wording (session 7): the command's hint only, not the library's words beside it
    assert "the offset method" not in lines[0] and "maximum fold angle" not in lines[0], err
    assert " -- " not in lines[0], err


# ------------------------------------------- convert says when it rewrites M/V letters
BOX = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "external" / \
    "fold-spec" / "box.fold"


def test_convert_says_how_many_letters_it_rewrote_and_why(tmp_path, capsys):
    """box.fold names M and V from the other side of its panels: the written file's letters
    are its geometry's, all 58 swapped, and convert says so in one line; the written file
    converts again without one."""
    if not BOX.exists():
        pytest.skip(f"{BOX} not available")
    given = io.read(BOX)
    rc, out, err = _main(["convert", BOX, tmp_path / "box.fold"], capsys)
    assert rc == 0 and err == "", err
    note = [ln for ln in out.splitlines() if ln.startswith("warning: ")]
    assert len(note) == 1 and note[0].startswith("warning: 58 M/V letters rewritten"), out
    assert "other side of its panels" in note[0]
    written = io.read(tmp_path / "box.fold")
    mv = np.isin(given.assignment, ("M", "V"))
    assert mv.sum() == 58 and np.all(written.assignment[mv] != given.assignment[mv])
    assert set(written.assignment[mv]) == {"M", "V"}
    rc, out, err = _main(["convert", tmp_path / "box.fold", tmp_path / "again.obj"], capsys)
    assert rc == 0 and "warning" not in out + err, out + err


def test_letter_rewrites_counts_each_kind():
    """A folded Miura given one crease's letter swapped and one crease unassigned: two
    letters rewritten, each kind counted (the writer's letters checked independently: the
    sign of the dihedral)."""
    from freecad_origami.core.surface import Surface
    from freecad_origami.io.fold_write import letter_rewrites, meaningful_edge_data
    s = G.miura(3, 3, H=0.5)
    a = np.array(s.assignment, dtype="<U1")
    fl = s.foldlines
    a[fl[0]] = {"M": "V", "V": "M"}[a[fl[0]]]
    a[fl[1]] = "U"
    t = Surface(s.vertices, [list(p) for p in s.panels], assignment=a, name="miura")
    n, why = letter_rewrites(t)
    assert n == 2, why
    assert "1 M and V swapped" in why and "1 given no M or V" in why, why
    written = meaningful_edge_data(t)[0]
    rho = t.fold_angles[fl[:2]]
    assert list(written[fl[:2]]) == ["V" if r > 0 else "M" for r in rho]
    assert letter_rewrites(s) == (0, "")


def test_kit_hinge_gaps_that_eat_a_panel_name_the_change_per_interface(tmp_path, capsys):
    """Plywood panels of a 3 mm-per-unit Miura folded to 170°: the hinge gaps leave nothing
    of a panel. The library says what to change in words (the workbench adds its field
    names); the CLI adds its options and its command, in one error line, no kit written."""
    from freecad_origami.core.patterns import make_pattern
    from freecad_origami.errors import FoldRangeError
    from freecad_origami.fabrication.kit import make_kit
    s = make_pattern("miura")
    with pytest.raises(FoldRangeError) as ei:
        make_kit(s.with_vertices(s.vertices * 3.0), "plywood", (300.0, 200.0),
                 fit_sheet=False, net=None, tabs=True, rho=170.0)
    msg = str(ei.value)
    assert ei.value.max_fold_degrees is None
    assert "leave nothing of it" in msg and "make the panels larger" in msg, msg
    assert "--" not in msg, msg
    src = tmp_path / "miura.fold"
    io.write(s, src)
    rc, out, err = _main(["export", src, "--kit", tmp_path / "kit", "--material", "plywood",
                          "--sheet", "300x200", "--scale", "3", "--rho-max", "170"], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, err
    assert lines[0].startswith("error: export --kit: panel ") and "--fit/--scale" in lines[0]
    assert not (tmp_path / "kit").exists()
