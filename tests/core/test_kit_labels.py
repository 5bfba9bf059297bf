"""Labels engraved as single strokes (fabrication.kit.stroke_font, labels, io.kit): glyphs on
their grid, strokes inside the label box and the panel, and the text kept as metadata."""
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from freecad_origami.fabrication.kit.labels import panel_labels
from freecad_origami.fabrication.kit.stroke_font import (CAP_RATIO, CHAR_WIDTH, GLYPHS, glyph,
                                                         stroke_length, text_strokes)


def inside(pt, P):
    x, y = pt
    c = False
    for i in range(len(P)):
        (x1, y1), (x2, y2) = P[i], P[(i + 1) % len(P)]
        if (y1 > y) != (y2 > y) and x < x1 + (x2 - x1) * (y - y1) / (y2 - y1):
            c = not c
    return c


def test_every_glyph_is_on_its_grid_and_drawn():
    need = set("0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-+/():.,_#=×→?'")
    assert need <= set(GLYPHS)
    for ch, strokes in GLYPHS.items():
        if ch == " ":
            assert strokes == []
            continue
        assert strokes, ch
        for S in strokes:
            assert len(S) >= 2 and S[:, 0].min() >= 0 and S[:, 0].max() <= 4, ch
            assert S[:, 1].min() >= 0 and S[:, 1].max() <= 6, ch
            assert np.hypot(*np.diff(S, axis=0).T).min() > 0, ch     # no zero-length piece
    # digits differ from each other (a label must read unambiguously)
    shapes = {tuple(np.round(np.vstack(GLYPHS[d]), 3).ravel()) for d in "0123456789"}
    assert len(shapes) == 10
    assert glyph("a") is GLYPHS["A"] and glyph("€") is GLYPHS["?"]


@pytest.mark.parametrize("angle", [0.0, 30.0, -90.0, 157.0])
def test_strokes_stay_in_the_label_box(angle):
    text, h, pos = "12→305", 4.0, np.array([50.0, 20.0])
    strokes = text_strokes(text, pos, h, angle)
    assert len(strokes) == sum(len(glyph(c)) for c in text)
    a = math.radians(angle)
    t, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    half_w, cap = 0.5 * CHAR_WIDTH * h * len(text), CAP_RATIO * h
    along = np.concatenate([(S - pos) @ t for S in strokes])
    across = np.concatenate([(S - pos) @ n for S in strokes])
    assert along.min() >= -half_w - 1e-9 and along.max() <= half_w + 1e-9
    assert across.min() == pytest.approx(-cap / 2) and across.max() == pytest.approx(cap / 2)
    # the path length is the sum of the pieces, at this height
    L = sum(np.hypot(*np.diff(S, axis=0).T).sum() for S in strokes)
    assert stroke_length(text, h) == pytest.approx(L)


def test_panel_labels_strokes_inside_a_concave_panel():
    # an L-shaped panel: the centroid is outside it, the labels must still be inside
    P = np.array([[0, 0], [40, 0], [40, 10], [10, 10], [10, 40], [0, 40]], float)
    labs, missed = panel_labels(P, 17, [3, -1, 5, -1, 8, 11], 4.0, pad=0.5)
    assert not missed
    assert {lab.text for lab in labs} == {"17", "3", "5", "8", "11"}
    for lab in labs:
        for S in lab.strokes():
            assert all(inside(q, P) for q in S), lab.text


def test_kit_files_carry_the_label_texts(tmp_path):
    from freecad_origami.core.generators import make_example
    from freecad_origami.fabrication.kit import make_kit
    from freecad_origami.io.kit import write_kit
    kit = make_kit(make_example("snub-dodecahedron"), "cardstock", (300, 200), fit_sheet=True,
                   net=True)
    write_kit(kit, tmp_path / "k")
    data = json.loads((tmp_path / "k" / "kit.json").read_text())
    labs = [lab for p in kit.parts for lab in p.labels]
    assert [(d["text"], d["panel"], d["neighbour"]) for d in data["labels"]] == \
        [(lab.text, lab.panel, lab.neighbour) for lab in labs]
    assert all(d["sheet"] == 1 for d in data["labels"])
    root = ET.parse(tmp_path / "k" / "sheet-1-front.svg").getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    paths = root.findall(".//s:g[@id='ENGRAVE']/s:path", ns)
    assert [p.find("s:title", ns).text for p in paths][:-1] == [lab.text for lab in labs]
    assert "<text" not in (tmp_path / "k" / "sheet-1-front.svg").read_text()
    # each label's SVG path, back in mm (y up), lies in its panel (the sheet's group scales
    # millimetres to user units, so path coordinates are mm)
    H = kit.sheet_size[1]
    assert root.find("s:g", ns).get("transform") == "scale(100)"
    for p, lab in zip(paths, labs):
        P = next(q for q in kit.parts if q.index == lab.part).panel_polygons[lab.panel]
        nums = p.get("d").replace("M", " ").replace("L", " ").split()
        pts = np.array([[float(v) for v in xy.split(",")] for xy in nums])
        pts = np.column_stack([pts[:, 0], H - pts[:, 1]])
        assert all(inside(q, P) for q in pts), lab.text


def test_rotation_ambiguous_ids_are_underlined():
    from freecad_origami.fabrication.kit.labels import rotation_ambiguous
    from freecad_origami.fabrication.kit.stroke_font import glyph
    for t in ("6", "9", "16", "91", "86", "10", "66"):
        assert rotation_ambiguous(t), t
    for t in ("8", "11", "69", "96", "3", "25", "0", "181", "A6"):
        assert not rotation_ambiguous(t), t
    # a square panel 6 whose sides name 9, 8, 16 and 3
    P = np.array([[0, 0], [40, 0], [40, 40], [0, 40]], float)
    labs, missed = panel_labels(P, 6, [9, 8, 16, 3], 4.0, pad=0.5)
    assert not missed
    for lab in labs:
        S = lab.strokes()
        n_glyph = sum(len(glyph(ch)) for ch in lab.text)
        assert len(S) == n_glyph + (1 if lab.text in ("6", "9", "16") else 0), lab.text
        assert all(inside(q, P) for Q in S for q in Q)
        # every stroke inside the label's box (the underline too)
        B = lab.box
        assert all(inside(q, B + 1e-9 * (B - B.mean(axis=0))) for Q in S for q in Q)
        if lab.underlined:
            # the underline: a straight stroke as long as the glyphs' row, under all of
            # them in the label's own frame
            U = S[-1]
            a = math.radians(lab.angle)
            R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            loc = lambda Q: (np.asarray(Q) - lab.position) @ R
            y = loc(U)[:, 1]
            assert y[0] == pytest.approx(y[1])
            assert all(loc(Q)[:, 1].min() > y[0] for Q in S[:-1])
        assert lab.stroke_length == pytest.approx(
            sum(np.hypot(*np.diff(Q, axis=0).T).sum() for Q in S))
