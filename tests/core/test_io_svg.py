"""Tests of the Origami Simulator SVG reader."""
import glob
import math
import os
import re
import warnings

import numpy as np
import pytest

from freecad_origami.core.surface import Surface
from freecad_origami.errors import FileFormatError, OrigamiWarning
from freecad_origami.io.svg import (classify_colour, parse_colour, parse_path, parse_transform,
                                    read_svg, read_svg_segments)

DATA = os.path.join(os.path.join(os.environ.get("ORIGAMI_SHARED", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared")), "data", "external"), "origami-simulator")
SVG_FILES = sorted(glob.glob(os.path.join(DATA, "*.svg")))

HEAD = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 1000">\n'


def _write(tmp_path, body, name="t.svg", head=HEAD):
    p = tmp_path / name
    p.write_text(head + body + "\n</svg>\n")
    return str(p)


def _vertex_set(s, nd=6):
    return {tuple(np.round(v[:2], nd) + 0.0) for v in s.vertices}


def _edge_letters(s, nd=6):
    X = s.vertices
    def key(i):
        return tuple(np.round(X[i, :2], nd) + 0.0)
    return {tuple(sorted((key(u), key(v)))): a
            for (u, v), a in zip(s.edges, s.assignment)}


# ------------------------------------------------------------- real files
#: expected (vertices, panels, edges) after import, with the default tolerance
EXPECTED_COUNTS = {
    "MoosersTrainRigid-Gardner.svg": (530, 484, 1013),
    "cubeunwrapping.svg": (14, 6, 19),
    "huffmanWaterbomb.svg": (448, 718, 1165),
    "hypar.svg": (97, 187, 283),
    "mapfold.svg": (15, 8, 22),
    "miura-ori.svg": (182, 156, 337),
    "miura_sharpangle.svg": (325, 288, 612),
    "reschTriTessellation.svg": (243, 422, 664),
    "simpleVertex.svg": (9, 4, 12),
    "singlesquaretwist.svg": (16, 9, 24),
    "waterbomb.svg": (195, 330, 524),
}


def test_all_origami_simulator_files_are_covered():
    assert {os.path.basename(f) for f in SVG_FILES} == set(EXPECTED_COUNTS)


@pytest.mark.parametrize("path", SVG_FILES, ids=os.path.basename)
def test_every_origami_simulator_svg_loads(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrigamiWarning)  # huffman: scraps outside the outline
        s = read_svg(path)
    assert isinstance(s, Surface)
    assert s.kind == "disk"
    assert s.is_flat and np.allclose(s.vertices[:, 2], 0)
    assert (s.panel_areas > 0).all()
    # panels are CCW seen from +z (the y flip keeps the drawing unmirrored)
    assert (s.panel_normals[:, 2] > 0.999).all()
    # Euler: a disk has V - E + F = 1
    assert s.euler_characteristic == 1
    # all boundary edges are B (no cut lines in these files), no interior edge is B
    assert set(s.assignment[s.boundary_edges]) == {"B"}
    assert "B" not in set(s.assignment[s.foldlines])
    # fold angles: mountains negative, valleys positive, in [-180, 180]
    a, f = s.assignment, s.fold_angle
    assert (f[a == "M"] <= 0).all() and (f[a == "V"] >= 0).all()
    assert np.isnan(f[a == "B"]).all()
    assert np.nanmax(np.abs(f)) <= 180
    nv, nf, ne = EXPECTED_COUNTS[os.path.basename(path)]
    assert (s.n_vertices, s.n_panels, len(s.edges)) == (nv, nf, ne)
    assert s.metadata["svg:y_flipped"] is True


def test_opacity_gives_fold_angles_in_real_files():
    s = read_svg(os.path.join(DATA, "cubeunwrapping.svg"))   # red lines at opacity 0.5
    # a cube net: 6 squares joined by 5 folds
    assert s.n_panels == 6 and len(s.foldlines) == 5
    assert set(s.assignment[s.foldlines]) == {"M"}
    assert np.allclose(s.fold_angle[s.foldlines], -90.0)
    s = read_svg(os.path.join(DATA, "mapfold.svg"))          # opacity 1
    m, v = s.assignment == "M", s.assignment == "V"
    assert np.allclose(s.fold_angle[m], -180) and np.allclose(s.fold_angle[v], 180)


def _independent_miura_counts(path, tol=0.05):
    """M and V edge counts of the drawing computed without the package: read the path
    data with a regex (the file uses M, l, h only), merge end points greedily, and split
    every drawn segment at the drawn end points lying on it."""
    text = open(path).read()
    segs = {"M": [], "V": [], "B": []}
    colour = {"#FF0000": "M", "#0000FF": "V", "#000000": "B"}
    for stroke, d in re.findall(r'<path[^>]*stroke="(#[0-9A-F]{6})"[^>]*\sd="([^"]*)"', text):
        letter = colour[stroke]
        toks = re.findall(r"[Mlh]|-?\d*\.?\d+", d)
        i, cur, cmd = 0, None, None
        while i < len(toks):
            if toks[i] in ("M", "l", "h"):
                cmd = toks[i]
                i += 1
            if cmd == "M":
                cur = (float(toks[i]), float(toks[i + 1]))
                i += 2
                cmd = "l"
            elif cmd == "l":
                nxt = (cur[0] + float(toks[i]), cur[1] + float(toks[i + 1]))
                segs[letter].append((cur, nxt))
                cur = nxt
                i += 2
            elif cmd == "h":
                nxt = (cur[0] + float(toks[i]), cur[1])
                segs[letter].append((cur, nxt))
                cur = nxt
                i += 1
    verts = []
    for lst in segs.values():
        for a, b in lst:
            for p in (a, b):
                if not any(math.dist(p, q) < tol for q in verts):
                    verts.append(p)
    V = np.array(verts)
    counts = {}
    for letter in ("M", "V"):
        total = 0
        for a, b in segs[letter]:
            a, b = np.array(a), np.array(b)
            d = b - a
            t = (V - a) @ d / (d @ d)
            dist = np.linalg.norm(a + t[:, None] * d - V, axis=1)
            L = np.linalg.norm(d)
            inside = (dist < tol) & (t * L > tol) & ((1 - t) * L > tol)
            total += 1 + int(inside.sum())
        counts[letter] = total
    return counts, len(V)


def test_miura_ori_imports_as_degree4_quad_mesh():
    path = os.path.join(DATA, "miura-ori.svg")
    s = read_svg(path)
    assert set(s.panel_sizes.tolist()) == {4}
    iv = s.interior_vertices
    assert len(iv) == 132
    assert (s.vertex_degree[iv] == 4).all()
    expected, n_drawn_vertices = _independent_miura_counts(path)
    assert n_drawn_vertices == s.n_vertices
    got = {k: int(np.sum(s.assignment == k)) for k in ("M", "V")}
    assert got == expected
    assert got == {"M": 137, "V": 150}
    # developable and flat-foldable up to the drawing's precision: the file rounds
    # coordinates to 1e-3 units and its rows differ by up to 2e-3 units (e.g. y = 698.643
    # vs 698.645) on 80- and 92-unit edges, i.e. up to ~2e-3/80 = 2.5e-5 rad per sector;
    # 1e-6 rad is below what this file can express (see the exact Miura test below).
    k = s.kawasaki_error()[iv]
    assert np.isfinite(k).all()
    assert k.max() < 1e-4
    assert np.abs(s.angle_defects[iv]).max() < 1e-4


def _miura_svg(nx=6, ny=5, a=80.0, b=92.0, s_off=10.0, transform=""):
    """An exact Miura-ori drawn the Origami Simulator way: long row lines crossing zig-zag
    columns (T-junctions at the outline), written with full float precision."""
    def P(i, j):
        return (i * a + (s_off if j % 2 else 0.0), j * b)

    def fmt(p):
        return f"{p[0]!r},{p[1]!r}"
    body = []
    outline = [P(i, 0) for i in range(nx + 1)] + [P(nx, j) for j in range(1, ny + 1)] + \
        [P(i, ny) for i in range(nx - 1, -1, -1)] + [P(0, j) for j in range(ny - 1, 0, -1)]
    body.append('<polygon stroke="#000000" fill="none" points="%s"/>'
                % " ".join(fmt(p) for p in outline))
    n_m = n_v = 0
    for i in range(1, nx):       # zig-zag columns, mountain / valley alternating by column
        col = "#ff0000" if i % 2 else "#0000ff"
        body.append(f'<polyline style="stroke:{col};fill:none" points="%s"/>'
                    % " ".join(fmt(P(i, j)) for j in range(ny + 1)))
        if i % 2:
            n_m += ny
        else:
            n_v += ny
    for j in range(1, ny):       # rows drawn as single lines across the sheet
        col = "red" if j % 2 else "blue"
        p, q = P(0, j), P(nx, j)
        body.append(f'<line x1="{p[0]!r}" y1="{p[1]!r}" x2="{q[0]!r}" y2="{q[1]!r}" '
                    f'stroke="{col}"/>')
        if j % 2:
            n_m += nx
        else:
            n_v += nx
    g = "\n".join(body)
    if transform:
        g = f'<g transform="{transform}">\n{g}\n</g>'
    return g, n_m, n_v


@pytest.mark.parametrize("transform", ["", "translate(300,200) rotate(17)"])
def test_exact_miura_satisfies_kawasaki_to_1e6(tmp_path, transform):
    nx, ny = 6, 5
    body, n_m, n_v = _miura_svg(nx, ny, transform=transform)
    s = read_svg(_write(tmp_path, body))
    assert s.n_panels == nx * ny and set(s.panel_sizes.tolist()) == {4}
    iv = s.interior_vertices
    assert len(iv) == (nx - 1) * (ny - 1)
    assert (s.vertex_degree[iv] == 4).all()
    assert s.kawasaki_error()[iv].max() < 1e-6
    assert np.abs(s.angle_defects[iv]).max() < 1e-9
    assert int(np.sum(s.assignment == "M")) == n_m
    assert int(np.sum(s.assignment == "V")) == n_v
    assert int(np.sum(s.assignment == "B")) == 2 * (nx + ny)


# ------------------------------------------------------------- transforms
def test_parse_transform_matches_hand_matrices():
    c, s_ = math.cos(math.radians(30)), math.sin(math.radians(30))
    assert np.allclose(parse_transform("rotate(30)"), [[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    # rotate about a centre keeps the centre fixed
    R = parse_transform("rotate(90, 10, 20)")
    assert np.allclose(R @ [10, 20, 1], [10, 20, 1])
    assert np.allclose(R @ [11, 20, 1], [10, 21, 1])
    assert np.allclose(parse_transform("matrix(1 2 3 4 5 6)"), [[1, 3, 5], [2, 4, 6], [0, 0, 1]])
    assert np.allclose(parse_transform("translate(5)") @ [1, 1, 1], [6, 1, 1])
    assert np.allclose(parse_transform("scale(2,3)") @ [1, 1, 1], [2, 3, 1])
    assert np.allclose(parse_transform("skewX(45)") @ [1, 2, 1], [3, 2, 1])
    assert np.allclose(parse_transform("skewY(45)") @ [1, 2, 1], [1, 3, 1])
    # a list: the rightmost acts first
    T = parse_transform("translate(100,50) , scale(2)")
    assert np.allclose(T @ [1, 1, 1], [102, 52, 1])
    assert np.allclose(parse_transform(None), np.eye(3))
    for bad in ("rotate(", "shear(3)", "scale()", "matrix(1 2 3)", "translate(1 a)"):
        with pytest.raises(ValueError):
            parse_transform(bad)


def test_nested_groups_with_rotate_translate_skew_scale(tmp_path):
    # a 10 × 10 square in a rotated, translated group; its two diagonals drawn in other
    # groups with scale+translate and skewX.  By hand (SVG coordinates):
    #   rect corners (0,0) (10,0) (10,10) (0,10) --rotate(90)--> (0,0) (0,10) (-10,10) (-10,0)
    #   --translate(100,50)--> (100,50) (100,60) (90,60) (90,50)
    #   red line (5,0)-(0,5) --translate(45,25)--> (50,25)-(45,30) --scale(2)--> (100,50)-(90,60)
    #   blue line (50,0)-(50,10) --skewX(45)--> (50,0)-(60,10)
    #   --translate(40,50)--> (90,50)-(100,60)
    #   the diagonals cross at (95,55). After the y flip: (x, -y).
    body = """
<g transform="translate(100,50)">
  <g transform="rotate(90)"><rect x="0" y="0" width="10" height="10" stroke="#000"/></g>
</g>
<g transform="scale(2)"><g transform="translate(45,25)">
  <line x1="5" y1="0" x2="0" y2="5" style="stroke: #FF0000; stroke-opacity: 0.5"/>
</g></g>
<g transform="translate(40,50) skewX(45)" opacity="0.5">
  <path d="M50,0 v10" stroke="rgb(0,0,255)" opacity="0.8"/>
</g>
<defs><line x1="0" y1="0" x2="500" y2="500" stroke="#ff0000"/></defs>
"""
    s = read_svg(_write(tmp_path, body))
    expected = {(100, -50), (100, -60), (90, -60), (90, -50), (95, -55)}
    assert _vertex_set(s) == {(float(x), float(y)) for x, y in expected}
    assert s.n_panels == 4 and set(s.panel_sizes.tolist()) == {3}
    lett = _edge_letters(s)
    centre = (95.0, -55.0)
    assert lett[tuple(sorted(((100.0, -50.0), centre)))] == "M"
    assert lett[tuple(sorted(((90.0, -50.0), centre)))] == "V"
    assert lett[tuple(sorted(((90.0, -50.0), (100.0, -50.0))))] == "B"
    # fold angles: red at stroke-opacity 0.5 → -90°, blue at 0.5 (group) × 0.8 → +72°
    for (u, v), a, f in zip(s.edges, s.assignment, s.fold_angle):
        if a == "M":
            assert f == pytest.approx(-90.0)
        elif a == "V":
            assert f == pytest.approx(72.0)
        else:
            assert np.isnan(f)


def test_y_flip_keeps_the_drawing_unmirrored(tmp_path):
    # an L-shaped outline: in SVG the notch is at the top right (small y, large x)
    body = '<polygon stroke="#000" points="0,0 10,0 10,5 5,5 5,10 0,10"/>' \
           '<line x1="5" y1="0" x2="5" y2="5" stroke="#00f"/>'
    s = read_svg(_write(tmp_path, body))
    # after the flip (x, -y): point (10, 0) → (10, 0) is a corner; (10, -10) is not
    V = _vertex_set(s)
    assert (10.0, 0.0) in V and (10.0, -10.0) not in V and (0.0, -10.0) in V
    assert (s.panel_normals[:, 2] > 0).all()


# ----------------------------------------------------------------- path data
def test_parse_path_commands():
    polys = parse_path("M10,10 L20,10 l0,10 H10 v-5 z m5,0 h2 M0,0 1,1 2,0")
    assert polys[0] == [(10, 10), (20, 10), (20, 20), (10, 20), (10, 15), (10, 10)]
    assert polys[1] == [(15, 10), (17, 10)]        # after z, m is relative to the start
    assert polys[2] == [(0, 0), (1, 1), (2, 0)]    # implicit lineto after M
    # compact numbers as Illustrator writes them
    assert parse_path("M320.719,882.645l10-92")[0] == [(320.719, 882.645), (330.719, 790.645)]
    assert parse_path("M.5.5l1e1-1E0")[0] == [(0.5, 0.5), (10.5, -0.5)]
    # curves become chords by default, or n pieces through the curve
    assert parse_path("M0,0 C0,10 10,10 10,0")[0] == [(0, 0), (10, 0)]
    c4 = parse_path("M0,0 C0,10 10,10 10,0", curve_segments=4)[0]
    assert len(c4) == 5 and c4[2] == pytest.approx((5, 7.5))
    assert parse_path("M0,0 Q5,10 10,0 T20,0")[0] == [(0, 0), (10, 0), (20, 0)]
    assert parse_path("M0,0 a5,5 0 0,1 10,0 A5 5 0 1 0 20 0")[0] == [(0, 0), (10, 0), (20, 0)]
    assert parse_path("M0,0a5,5 0 0110,0")[0] == [(0, 0), (10, 0)]   # packed arc flags
    for bad in ("L0,0", "M0", "M0,0 Lx", "M0,0 A1,1 0 2 0 1,1"):
        with pytest.raises(ValueError):
            parse_path(bad)


# ------------------------------------------------------------------- colours
def test_parse_colour_forms():
    for txt in ("#ff0000", "#F00", "#FF0000", "rgb(255,0,0)", "rgb(100%, 0%, 0%)", "red", "RED",
                " red "):
        assert parse_colour(txt) == (255.0, 0.0, 0.0), txt
    assert parse_colour("none") is None and parse_colour(None) is None
    assert parse_colour("#0000ff") == (0, 0, 255)
    assert parse_colour("rgb(0 0 255)") == (0, 0, 255)
    for bad in ("#12", "#ggg", "rgb(1,2)", "notacolour", "url(#grad)"):
        with pytest.raises(ValueError):
            parse_colour(bad)


def test_classify_colour_nearest_with_tolerance():
    assert classify_colour((255, 0, 0)) == "M"
    assert classify_colour(parse_colour("#fe0203")) == "M"
    assert classify_colour(parse_colour("#0000f0")) == "V"
    assert classify_colour(parse_colour("#1a1a1a")) == "B"
    assert classify_colour(parse_colour("lime")) == "C"
    # CSS green #008000 is halfway between black and lime: ambiguous as a colour value
    # (the reader maps the *name* "green" to a cut, see test_colour_names_in_a_file)
    assert classify_colour(parse_colour("green")) is None
    assert classify_colour(parse_colour("#00c000")) == "C"
    assert classify_colour(parse_colour("#eeee00")) == "F"
    assert classify_colour(parse_colour("magenta")) == "U"
    assert classify_colour(parse_colour("gray")) is None       # far from every palette colour
    assert classify_colour(parse_colour("#ff8000")) is None    # ambiguous: red or yellow
    assert classify_colour(parse_colour("#fe0203"), tol=0.001) is None
    assert classify_colour(None) is None


def test_colour_names_in_a_file(tmp_path):
    # a 3 × 3 grid. The middle of the row y = 10 is drawn twice, as facet (yellow, the
    # whole row) and as a cut (green): the cut wins. That cut lies between two panels that
    # stay connected through the other cells, so it is kept as a C edge between two
    # panels (a Surface cannot open a slit).
    body = """
<rect x="0" y="0" width="30" height="30" style="stroke:black"/>
<line x1="10" y1="0" x2="10" y2="30" stroke="RED"/>
<line x1="20" y1="0" x2="20" y2="30" stroke="Blue"/>
<line x1="0" y1="10" x2="30" y2="10" stroke="yellow"/>
<line x1="10" y1="10" x2="20" y2="10" stroke="green"/>
<line x1="0" y1="20" x2="30" y2="20" stroke="fuchsia"/>
"""
    s = read_svg(_write(tmp_path, body))
    assert s.n_panels == 9
    got = {k: int(np.sum(s.assignment == k)) for k in "BMVFCU"}
    assert got == {"B": 12, "M": 3, "V": 3, "F": 2, "C": 1, "U": 3}
    lett = _edge_letters(s)
    assert lett[((10.0, -10.0), (20.0, -10.0))] == "C"
    assert lett[((0.0, -10.0), (10.0, -10.0))] == "F"
    e = s.edge_index(*[int(np.flatnonzero(np.all(np.isclose(s.vertices[:, :2], p), axis=1))[0])
                       for p in ((10, -10), (20, -10))])
    assert not s.is_boundary_edge[e]


def test_style_overrides_attribute_and_unmatched_colours_are_ignored(tmp_path):
    body = """
<rect x="0" y="0" width="10" height="10" stroke="#000"/>
<line x1="0" y1="0" x2="10" y2="10" stroke="#000" style="fill:none;stroke:#0000FF"/>
<line x1="0" y1="10" x2="10" y2="0" stroke="#808080"/>
<line x1="0" y1="5" x2="10" y2="5" stroke="none"/>
<circle cx="5" cy="5" r="2" stroke="#f00"/>
<g style="color:#ff0000"><line x1="5" y1="0" x2="5" y2="10" stroke="currentColor"/></g>
<line x1="0" y1="2" x2="10" y2="2" stroke="url(#gradient)"/>
"""
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        s = read_svg(_write(tmp_path, body))
    msgs = " ".join(str(w.message) for w in rec if issubclass(w.category, OrigamiWarning))
    assert "#808080" in msgs and "url(#gradient)" in msgs
    assert s.n_panels == 4         # the diagonal (style: blue) and the currentColor red line
    assert sorted(s.assignment.tolist()) == ["B"] * 6 + ["M", "M", "V", "V"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrigamiWarning)
        S, L, op, where, info = read_svg_segments(_write(tmp_path, body, "u.svg"))
    assert info["unmatched_colour"] == 2 and info["no_stroke"] == 1
    assert info["ignored_elements"] == 1      # the circle


def test_flat_and_undriven_lines(tmp_path):
    body = """
<rect x="0" y="0" width="10" height="10" stroke="#000"/>
<line x1="0" y1="0" x2="10" y2="10" stroke="#ffff00"/>
<line x1="0" y1="10" x2="10" y2="0" stroke="#ff00ff" opacity="0.3"/>
"""
    s = read_svg(_write(tmp_path, body))
    fl = s.foldlines
    assert sorted(s.assignment[fl].tolist()) == ["F", "F", "U", "U"]
    f = s.fold_angle
    assert (f[s.assignment == "F"] == 0).all()
    assert np.isnan(f[s.assignment == "U"]).all()


def test_boundary_override_and_overlap_priority(tmp_path):
    # the outline drawn partly in red (a mountain on the outer boundary becomes B);
    # an interior valley drawn twice, once also as a facet line (valley wins)
    body = """
<polyline points="0,0 10,0 10,10 0,10" stroke="#000"/>
<line x1="0" y1="10" x2="0" y2="0" stroke="#f00"/>
<line x1="0" y1="0" x2="10" y2="10" stroke="#ff0"/>
<line x1="10" y1="10" x2="0" y2="0" stroke="#00f"/>
"""
    s = read_svg(_write(tmp_path, body))
    assert s.n_panels == 2
    assert sorted(s.assignment.tolist()) == ["B"] * 4 + ["V"]


def test_cut_hole_connected_by_creases(tmp_path):
    # a square sheet with a square hole cut out (green), joined to the corners by valleys
    body = """
<rect x="0" y="0" width="40" height="40" stroke="#000"/>
<rect x="10" y="10" width="20" height="20" stroke="#00ff00"/>
<path d="M0,0 L10,10 M40,0 L30,10 M40,40 L30,30 M0,40 L10,30" stroke="#00f"/>
"""
    with pytest.warns(OrigamiWarning, match="dropped"):
        s = read_svg(_write(tmp_path, body))
    assert s.n_panels == 4 and s.kind == "disk with holes"
    assert len(s.holes) == 1 and len(s.holes[0]) == 4
    a = s.assignment
    assert int(np.sum(a == "C")) == 4 and int(np.sum(a == "B")) == 4
    assert int(np.sum(a == "V")) == 4
    assert set(a[s.boundary_edges]) == {"B", "C"}
    assert s.panel_areas.sum() == pytest.approx(40 * 40 - 20 * 20)


def test_disconnected_hole_raises(tmp_path):
    body = """
<rect x="0" y="0" width="40" height="40" stroke="#000"/>
<rect x="10" y="10" width="20" height="20" stroke="#00ff00" id="hole"/>
<line x1="0" y1="0" x2="40" y2="40" stroke="#00f" transform="translate(0,0)"/>
"""
    # the diagonal crosses the hole, so the hole is connected to the outline: fine
    with pytest.warns(OrigamiWarning, match="1 separate piece"):
        s = read_svg(_write(tmp_path, body))
    assert s.kind == "disk with holes" and s.n_panels == 2
    assert s.panel_areas.sum() == pytest.approx(40 * 40 - 20 * 20)
    # the same hole with the diagonal moved onto the outline: nothing reaches the hole
    body2 = body.replace('x1="0" y1="0" x2="40" y2="40"', 'x1="0" y1="0" x2="40" y2="0"')
    with pytest.raises(FileFormatError, match="inside"):
        read_svg(_write(tmp_path, body2, "h.svg"))


# ------------------------------------------------------------------ bad files
def test_bad_files_raise_file_format_error(tmp_path):
    p = tmp_path / "notxml.svg"
    p.write_text("this is not < xml")
    with pytest.raises(FileFormatError, match="notxml.svg"):
        read_svg(str(p))
    p = tmp_path / "html.svg"
    p.write_text("<html><body/></html>")
    with pytest.raises(FileFormatError, match="root element is <html>"):
        read_svg(str(p))
    with pytest.raises(FileFormatError, match="cannot be read"):
        read_svg(str(tmp_path / "missing.svg"))
    # no usable lines
    with pytest.raises(FileFormatError, match="no usable lines"):
        read_svg(_write(tmp_path, '<circle cx="1" cy="1" r="1" stroke="#f00"/>', "c.svg"))
    # lines that form no face
    with pytest.raises(FileFormatError, match="no closed face"):
        read_svg(_write(tmp_path, '<line x1="0" y1="0" x2="10" y2="10" stroke="#f00"/>'
                                  '<line x1="0" y1="10" x2="10" y2="0" stroke="#00f"/>', "x.svg"))
    # malformed element data names the element
    with pytest.raises(FileFormatError, match=r"<path id='crease7'>.*bad path data"):
        read_svg(_write(tmp_path, '<path id="crease7" d="M0,0 L1" stroke="#f00"/>', "p.svg"))
    with pytest.raises(FileFormatError, match=r"<g id='layer2'>.*transform"):
        read_svg(_write(tmp_path, '<g id="layer2" transform="spin(3)"><line x1="0" y1="0" '
                                  'x2="1" y2="1" stroke="#f00"/></g>', "g.svg"))
    with pytest.raises(FileFormatError, match=r"<line>.*x1"):
        read_svg(_write(tmp_path, '<line x1="zero" y1="0" x2="1" y2="1" stroke="#f00"/>',
                        "l.svg"))
    with pytest.raises(FileFormatError, match="unknown colour"):
        read_svg(_write(tmp_path, '<line x1="0" y1="0" x2="1" y2="1" stroke="reddish"/>',
                        "k.svg"))
    with pytest.raises(FileFormatError, match="points"):
        read_svg(_write(tmp_path, '<polyline points="0,0 1" stroke="#f00"/>', "q.svg"))


def test_hidden_and_foreign_elements_are_skipped(tmp_path):
    body = """
<rect x="0" y="0" width="10" height="10" stroke="#000"/>
<g style="display:none"><line x1="0" y1="0" x2="10" y2="10" stroke="#f00"/></g>
<line x1="0" y1="10" x2="10" y2="0" stroke="#f00" visibility="hidden"/>
<line x1="5" y1="0" x2="5" y2="10" stroke="#00f"/>
"""
    s = read_svg(_write(tmp_path, body))
    assert s.n_panels == 2
    assert sorted(s.assignment.tolist()) == ["B"] * 6 + ["V"]


def test_merge_tolerance_is_relative_to_the_drawing(tmp_path):
    # end points 0.05 units off in a 100-unit drawing: merged at 1e-3, not at 1e-4
    body = """
<polygon points="0,0 100,0 100,100 0,100" stroke="#000"/>
<line x1="50" y1="0.05" x2="50" y2="99.95" stroke="#f00"/>
"""
    s = read_svg(_write(tmp_path, body), merge_tol_rel=1e-3)
    assert s.n_panels == 2
    s2 = read_svg(_write(tmp_path, body, "b.svg"), merge_tol_rel=1e-4)
    assert s2.n_panels == 1        # the crease ends short of the outline: a dangling line
    assert s2.metadata["svg:dropped_edges"] == 1


def test_miura_svg_snapped_is_flat_foldable_to_1e6():
    """The drawing's 3-digit coordinates miss Kawasaki by ~4e-5 rad; snapping (the least vertex
    motion that restores it) gives every interior vertex Kawasaki to 1e-6 rad, keeps the quad
    mesh, the degree-4 vertices and the mountain/valley counts, and moves nothing visibly."""
    from freecad_origami import io
    path = os.path.join(DATA, "miura-ori.svg")
    raw = io.read(path)
    s = io.read(path, snap=True)
    iv = s.interior_vertices
    assert len(iv) == 132 and np.all(s.vertex_degree[iv] == 4)
    assert np.all(s.panel_sizes == 4)
    assert np.nanmax(s.kawasaki_error()[iv]) <= 1e-6
    assert np.nanmax(raw.kawasaki_error()[iv]) > 1e-5      # the snap did the work
    assert (s.assignment == "M").sum() == 137 and (s.assignment == "V").sum() == 150
    rep = s.metadata["svg:snap"]
    assert rep["max_displacement"] <= 1e-4 * s.scale
    np.testing.assert_allclose(s.edge_lengths, raw.edge_lengths, rtol=1e-4)
