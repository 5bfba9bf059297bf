"""SVG physical size (io/svg_write.py) and large overlap-free nets (fabrication/nets.py).

The overlap checks here are independent of the code under test: a plain-Python segment-
crossing + point-in-polygon routine over the pairs whose bounding boxes overlap (not the
separating-axis test nets.py uses)."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from freecad_origami.core.surface import Surface
from freecad_origami.fabrication.nets import find_overlaps, net
from freecad_origami.fabrication.unfold import unfold
from freecad_origami.io.svg_write import write_crease_svg

from test_nets import cube
from test_unfold import folded_miura


# ----------------------------------------------------------------- SVG width/height
def _root(path):
    return ET.parse(path).getroot()


def _mm(value):
    assert value is not None and value.endswith("mm"), value
    return float(value[:-2])


@pytest.mark.parametrize("what", ["miura", "net"])
def test_svg_has_mm_size_equal_to_viewbox(tmp_path, what):
    pat = unfold(folded_miura(ni=4, nj=3)) if what == "miura" else net(cube(), tabs=True)
    path = tmp_path / "a.svg"
    write_crease_svg(pat, path)
    root = _root(path)
    x0, y0, w, h = map(float, root.get("viewBox").split())
    assert w > 0 and h > 0
    # one user unit is 0.01 mm (Origami Simulator merges vertices within 3 user units)
    assert abs(_mm(root.get("width")) - 0.01 * w) <= 1e-9
    assert abs(_mm(root.get("height")) - 0.01 * h) <= 1e-9


def test_svg_size_keeps_reader_counts(tmp_path):
    """The reader gives the same pattern with and without the physical size."""
    svg = pytest.importorskip("freecad_origami.io.svg")
    for pat in (unfold(folded_miura(ni=4, nj=3)), net(cube(), tabs=True)):
        a, b = tmp_path / "sized.svg", tmp_path / "bare.svg"
        write_crease_svg(pat, a)
        write_crease_svg(pat, b, unit=None)
        assert _root(b).get("width") is None and _root(b).get("height") is None
        sa, sb = svg.read_svg(a), svg.read_svg(b)
        assert len(sa.vertices) == len(sb.vertices)
        assert len(sa.edges) == len(sb.edges)
        assert sorted(sa.assignment.tolist()) == sorted(sb.assignment.tolist())
        np.testing.assert_array_equal(sa.vertices, sb.vertices)


def test_svg_size_with_scale_and_other_units(tmp_path):
    cp = unfold(folded_miura(ni=2, nj=2))
    p1, p2 = tmp_path / "s1.svg", tmp_path / "s2.svg"
    write_crease_svg(cp, p1)
    write_crease_svg(cp, p2, scale=2.0)
    w1, w2 = _mm(_root(p1).get("width")), _mm(_root(p2).get("width"))
    assert w2 == pytest.approx(2 * w1, rel=1e-12)   # the margin scales with the drawing
    p3 = tmp_path / "in.svg"
    write_crease_svg(cp, p3, unit="in")
    r = _root(p3)
    assert r.get("width").endswith("in")
    assert float(r.get("width")[:-2]) == pytest.approx(0.01 * float(r.get("viewBox").split()[2]))
    with pytest.raises(ValueError):
        write_crease_svg(cp, tmp_path / "bad.svg", unit="furlong")


# ----------------------------------------------------------------- independent overlap check
def _seg_cross(a, b, c, d, tol):
    """Segments ab and cd cross properly (each one's ends strictly on both sides of the
    other's line, by more than ``tol``)."""
    def side(p, q, r):
        dx, dy = q[0] - p[0], q[1] - p[1]
        L = math.hypot(dx, dy)
        return (dx * (r[1] - p[1]) - dy * (r[0] - p[0])) / L if L > 0 else 0.0
    s1, s2 = side(a, b, c), side(a, b, d)
    s3, s4 = side(c, d, a), side(c, d, b)
    return ((s1 > tol and s2 < -tol) or (s1 < -tol and s2 > tol)) and \
        ((s3 > tol and s4 < -tol) or (s3 < -tol and s4 > tol))


def _dist_to_boundary(p, P):
    best = math.inf
    n = len(P)
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        dx, dy = b[0] - a[0], b[1] - a[1]
        L2 = dx * dx + dy * dy
        t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / L2))
        best = min(best, math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy))
    return best


def _strictly_inside(p, P, tol):
    """Ray casting, and farther than ``tol`` from the boundary."""
    inside = False
    n = len(P)
    for i in range(n):
        (x1, y1), (x2, y2) = P[i], P[(i + 1) % n]
        if (y1 > p[1]) != (y2 > p[1]):
            x = x1 + (p[1] - y1) * (x2 - x1) / (y2 - y1)
            if x > p[0]:
                inside = not inside
    return inside and _dist_to_boundary(p, P) > tol


def _probe_points(P):
    """Corners, edge midpoints and the vertex mean of P."""
    n = len(P)
    pts = [tuple(q) for q in P]
    pts += [((P[i][0] + P[(i + 1) % n][0]) / 2, (P[i][1] + P[(i + 1) % n][1]) / 2)
            for i in range(n)]
    pts.append((sum(q[0] for q in P) / n, sum(q[1] for q in P) / n))
    return pts


def _overlap(A, B, tol):
    n, m = len(A), len(B)
    for i in range(n):
        for j in range(m):
            if _seg_cross(A[i], A[(i + 1) % n], B[j], B[(j + 1) % m], tol):
                return True
    return any(_strictly_inside(p, B, tol) for p in _probe_points(A)) or \
        any(_strictly_inside(p, A, tol) for p in _probe_points(B))


def independent_overlaps(polygons, tol):
    """Pairs (i, j), i < j, of polygons whose interiors overlap, over the pairs whose
    bounding boxes overlap by more than ``tol``."""
    P = [[(float(x), float(y)) for x, y in np.asarray(p, float)] for p in polygons]
    bb = np.array([[min(q[0] for q in p), min(q[1] for q in p),
                    max(q[0] for q in p), max(q[1] for q in p)] for p in P])
    out = []
    for i in range(len(P)):
        j = np.arange(i + 1, len(P))
        ok = ((bb[j, 0] < bb[i, 2] - tol) & (bb[i, 0] < bb[j, 2] - tol) &
              (bb[j, 1] < bb[i, 3] - tol) & (bb[i, 1] < bb[j, 3] - tol))
        for k in j[ok]:
            if _overlap(P[i], P[int(k)], tol):
                out.append((i, int(k)))
    return out


def test_independent_checker_and_find_overlaps_agree_on_random_shapes():
    rng = np.random.default_rng(7)
    polys = []
    for k in range(240):
        c = rng.uniform(0, 12, 2)
        kind = k % 3
        if kind == 0:      # triangle
            a = np.sort(rng.uniform(0, 2 * np.pi, 3))
            P = c + np.c_[np.cos(a), np.sin(a)] * rng.uniform(0.3, 1.0)
        elif kind == 1:    # convex hexagon
            a = np.sort(rng.uniform(0, 2 * np.pi, 6))
            P = c + np.c_[np.cos(a), np.sin(a)] * rng.uniform(0.3, 1.0)
        else:              # L shape (non-convex), rotated
            L = np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], float) * 0.4
            t = rng.uniform(0, 2 * np.pi)
            R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
            P = c + L @ R.T
        polys.append(P)
    ref = independent_overlaps(polys, 1e-9)
    assert len(ref) > 50                     # the sample does contain overlaps
    assert find_overlaps(polys, 1e-9) == ref
    # touching along an edge / at a corner is not an overlap
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert independent_overlaps([sq, sq + [1, 0], sq + [1, 1]], 1e-9) == []
    assert find_overlaps([sq, sq + [1, 0], sq + [1, 1]], 1e-9) == []


# ----------------------------------------------------------------- large nets
def _fibonacci_sphere(n):
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = math.pi * (1 + 5 ** 0.5) * i
    X = np.c_[np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)]
    return X


def _random_ellipsoid(n, seed):
    X = np.random.default_rng(seed).normal(size=(n, 3))
    X /= np.linalg.norm(X, axis=1)[:, None]
    X[:, 2] *= 3.0
    return X


def _hull(X, name):
    s = ConvexHull(X).simplices.copy()
    c = X.mean(axis=0)
    for k, t in enumerate(s):
        a, b, d = X[t]
        if np.dot(np.cross(b - a, d - a), a - c) < 0:
            s[k] = t[[0, 2, 1]]                # outward normals
    return Surface(X, s.tolist(), name=name)


@pytest.mark.parametrize("surf, tree", [
    (lambda: _hull(_fibonacci_sphere(402), "fib-sphere"), "bfs"),
    (lambda: _hull(_random_ellipsoid(402, 1), "ellipsoid"), "longest"),
])
def test_large_net_is_overlap_free_independently(surf, tree):
    s = surf()
    F = s.n_panels
    assert F >= 400
    nt = net(s, tabs=True, tree=tree)
    assert nt.overlap_free
    # every panel and every tab, checked pairwise (bounding-box prefilter) by the
    # independent routine
    polys = list(nt.polygons) + [t.polygon for t in nt.tabs]
    assert independent_overlaps(polys, 1e-7 * nt.scale) == []
    # panels keep their 3D shape: edge lengths
    for f, p in enumerate(s.panels):
        P = nt.polygons[f]
        L2 = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
        X = s.vertices[p]
        L3 = np.linalg.norm(np.roll(X, -1, axis=0) - X, axis=1)
        np.testing.assert_allclose(L2, L3, atol=1e-9 * s.scale)
    # cut pairing: two C copies per pair, one from each panel of the edge, equal lengths
    interior = int((~s.is_boundary_edge).sum())
    assert nt.n_cut_pairs == interior - (F - nt.n_islands) - len(nt.rejoined)
    ep = s.edge_panels
    for pid in np.unique(nt.pair_id[nt.pair_id >= 0]):
        segs = np.flatnonzero(nt.pair_id == pid)
        assert len(segs) == 2 and set(nt.kinds[segs]) == {"C"}
        e = int(nt.segment_edge[segs[0]])
        assert int(nt.segment_edge[segs[1]]) == e
        assert sorted(nt.segment_panel[segs].tolist()) == sorted(ep[e].tolist())
        la, lb = (np.linalg.norm(nt.segments[k, 1] - nt.segments[k, 0]) for k in segs)
        assert la == pytest.approx(lb, abs=1e-9 * s.scale)
    # tabs: at most one per pair, on a C copy of that pair, the rest listed as failures
    tab_pairs = [t.pair_id for t in nt.tabs]
    assert len(set(tab_pairs)) == len(tab_pairs)
    for t in nt.tabs:
        assert nt.kinds[t.segment] == "C" and nt.pair_id[t.segment] == t.pair_id
        assert nt.segment_panel[t.segment] == t.panel
    assert sorted(tab_pairs + list(nt.tab_failures)) == list(range(nt.n_cut_pairs))
    # a displaced panel is caught by both checks (the checker is not vacuous)
    bad = list(polys)
    f0 = int(nt.islands[0][1])
    g0 = int(nt.parent[f0])
    bad[f0] = bad[f0] + 0.3 * (bad[g0].mean(axis=0) - bad[f0].mean(axis=0))
    ref = independent_overlaps(bad, 1e-7 * nt.scale)
    assert any(f0 in pair for pair in ref)
    assert find_overlaps(bad, 1e-9 * nt.scale) == ref
