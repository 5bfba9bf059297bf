"""Pictures: `render FILE --out design.png` and `fold FILE --gif motion.gif` (headless)."""
import json
import os

import numpy as np
import pytest

PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")

from freecad_origami import io  # noqa: E402
from freecad_origami.cli import main  # noqa: E402
from freecad_origami.core.patterns import make_pattern  # noqa: E402
from freecad_origami.io.render import LETTER_STYLE, motion_gif, render_surface  # noqa: E402


def _rgb(hex_colour):
    return np.array([int(hex_colour[k:k + 2], 16) for k in (1, 3, 5)])


def _share(img, letter, tol=40):
    """Fraction of the picture's pixels within ``tol`` of the letter's colour."""
    a = np.asarray(img.convert("RGB"), dtype=int)
    d = np.abs(a - _rgb(LETTER_STYLE[letter][0])).sum(axis=2)
    return float((d <= tol).mean())


def test_png_shows_mountains_and_valleys(tmp_path):
    out = tmp_path / "m.png"
    render_surface(make_pattern("miura", fold=0.4), str(out))
    img = PIL.open(out)
    assert img.size == (700, 550)
    assert _share(img, "M") > 1e-3 and _share(img, "V") > 1e-3
    a = np.asarray(img.convert("RGB"), dtype=int)
    assert (a.sum(axis=2) < 700).mean() > 0.1          # panels drawn, not a blank page


def test_only_mountains_no_blue(tmp_path):
    s = make_pattern("miura", fold=0.4)
    a = np.where(s.assignment == "V", "M", s.assignment)
    out = tmp_path / "allm.png"
    render_surface(s.with_edge_data(assignment=a), str(out))
    assert _share(PIL.open(out), "V") == 0.0


def test_render_cli_with_reciprocal_figure(tmp_path):
    fold = tmp_path / "snub.fold"
    assert main(["design", "--example", "snub-dodecahedron", "--out", str(fold)]) == 0
    png = tmp_path / "snub.png"
    assert main(["render", str(fold), "--out", str(png)]) == 0
    img = PIL.open(png)
    assert img.size == (1400, 550)                     # the figure beside the surface
    right = np.asarray(img.convert("L"))[:, 760:]
    assert (right < 120).mean() > 2e-3                  # the reciprocal figure's lines


def test_render_refuses_bad_input_and_writes_nothing(tmp_path, capsys):
    src = tmp_path / "m.fold"
    io.write(make_pattern("miura"), str(src))
    assert main(["render", str(src), "--out", str(tmp_path / "x.jpg")]) == 2
    assert main(["render", str(tmp_path / "none.fold"), "--out", str(tmp_path / "x.png")]) == 2
    data = json.loads(src.read_text())
    data["file_frames"] = [{"frame_title": "reciprocal figure", "frame_classes": ["graph"],
                            "vertices_coords": [[0, 0, "x"]], "edges_vertices": []}]
    bad = tmp_path / "bad.fold"
    bad.write_text(json.dumps(data))
    assert main(["render", str(bad), "--out", str(tmp_path / "y.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 3 and "reciprocal figure" in err and "Traceback" not in err
    assert sorted(os.listdir(tmp_path)) == ["bad.fold", "m.fold"]


def test_fold_gif_frames_move(tmp_path, capsys):
    src = tmp_path / "m.fold"
    assert main(["pattern", "miura", "--rows", "3", "--columns", "4", "--fold", "0.2",
                 "--out", str(src)]) == 0
    gif = tmp_path / "m.gif"
    assert main(["fold", str(src), "--to", "150", "--frames", "6", "--gif", str(gif)]) == 0
    img = PIL.open(gif)
    assert img.n_frames == 7 + 5                        # forth and back
    img.seek(0)
    first = np.asarray(img.convert("RGB"), dtype=int)
    img.seek(6)
    last = np.asarray(img.convert("RGB"), dtype=int)
    assert np.abs(first - last).sum(axis=2).astype(bool).mean() > 0.02
    assert not (tmp_path / "m.fold.out").exists()
    assert main(["fold", str(src), "--to", "150"]) == 2   # neither --out nor --gif
    assert main(["fold", str(src), "--gif", str(tmp_path / "m.png")]) == 2
    assert sorted(os.listdir(tmp_path)) == ["m.fold", "m.gif"]


def test_motion_gif_of_no_frames_is_an_error(tmp_path):
    from freecad_origami.errors import OrigamiError
    with pytest.raises(OrigamiError, match="no frames"):
        motion_gif(make_pattern("miura"), [], str(tmp_path / "x.gif"))
    assert os.listdir(tmp_path) == []


def _big_colours(a, share=0.01):
    """Paper colours (warm greys: not white, not a crease's red, blue or black) covering more
    than ``share`` of the region ``a``'s pixels."""
    flat = a.reshape(-1, 3)
    r, g, b = flat.T
    flat = flat[(flat.sum(axis=1) < 3 * 250) & (np.abs(r - g) < 30) & (r - b > 10)]
    cols, counts = np.unique(flat, axis=0, return_counts=True)
    return int((counts > share * len(a.reshape(-1, 3))).sum())


def test_render_sheet_panels_flat_blank_and_shaded(tmp_path):
    """Three panels in a row: a flat Miura from above (its panels one shade, both letters
    drawn), an empty panel with only its text, and the folded Miura (lit from the side: its
    panels in several shades)."""
    from freecad_origami.io.render import TOP_VIEW, render_sheet
    out = tmp_path / "sheet.png"
    flat, folded = make_pattern("miura", fold=0.0), make_pattern("miura", fold=0.5)
    render_sheet([(flat, "flat", TOP_VIEW), (None, "nothing here", None),
                  (folded, "folded", (35.0, -50.0))], str(out), columns=3, size=(3.0, 2.5))
    img = PIL.open(out).convert("RGB")
    assert img.size == (900, 250)
    a = np.asarray(img, dtype=int)[25:-25]             # below the titles, above the legend
    left, middle, right = a[:, :300], a[:, 300:600], a[:, 600:]
    for part, letters in ((left, True), (middle, False), (right, True)):
        sub = PIL.fromarray(part.astype(np.uint8))
        assert (_share(sub, "M") > 1e-3 and _share(sub, "V") > 1e-3) == letters
    assert _big_colours(left) == 1                      # flat, seen from above: one shade
    assert _big_colours(right) >= 3                     # folded: the relief is shaded
    assert (middle.sum(axis=2) < 3 * 250).mean() < 0.02   # only the text


def test_render_sheet_of_nothing_is_an_error(tmp_path):
    from freecad_origami.errors import OrigamiError
    from freecad_origami.io.render import render_sheet
    with pytest.raises(OrigamiError, match="nothing to draw"):
        render_sheet([], str(tmp_path / "x.png"))
    assert not (tmp_path / "x.png").exists()
