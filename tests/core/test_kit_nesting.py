"""True-shape nesting (fabrication.kit.nesting.nest), checked by polygons, not boxes:
non-overlap by nets.find_overlaps and the spacing by point-to-segment distances written here."""
import math

import numpy as np
import pytest

from freecad_origami.errors import OrigamiError
from freecad_origami.fabrication.kit.nesting import nest, transform
from freecad_origami.fabrication.nets import find_overlaps


def _seg_dist(q, a, b):
    t = np.clip(np.dot(q - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return float(np.hypot(*(q - (a + t * (b - a)))))


def _distance(A, B):
    """Smallest distance between the outlines of two polygons that do not overlap."""
    d = math.inf
    for P, Q in ((A, B), (B, A)):
        for q in P:
            for j in range(len(Q)):
                d = min(d, _seg_dist(q, Q[j], Q[(j + 1) % len(Q)]))
    return d


def _placed(outlines, places):
    return [transform(P, pl.angle, pl.offset) for P, pl in zip(outlines, places)]


def _check(outlines, places, n, W, H, margin, spacing):
    Ps = _placed(outlines, places)
    for s in range(n):
        mine = [P for P, pl in zip(Ps, places) if pl.sheet == s]
        assert mine, s
        assert find_overlaps(mine, 0.0) == []
        for i in range(len(mine)):
            for j in range(i + 1, len(mine)):
                assert _distance(mine[i], mine[j]) >= spacing - 1e-9
        for P in mine:
            assert P.min() >= margin - 1e-9
            assert P[:, 0].max() <= W - margin + 1e-9 and P[:, 1].max() <= H - margin + 1e-9
    for P, Q in zip(outlines, Ps):       # rigid motions: same side lengths
        e = lambda R: np.hypot(*(np.roll(R, -1, axis=0) - R).T)
        assert e(P) == pytest.approx(e(Q))


def test_two_triangles_share_the_box_one_of_them_would_need():
    T = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 60.0]])
    W, H, margin, spacing = 120.0, 80.0, 5.0, 2.0
    places, n = nest([T, T.copy()], W, H, margin=margin, spacing=spacing)
    # boxes of 100 × 60 cannot both go inside 110 × 70; the triangles can, turned head to toe
    assert n == 1
    _check([T, T], places, n, W, H, margin, spacing)


def test_concave_parts_interlock():
    # a C shape 80 × 60 with a 50 × 30 notch, and a 44 × 24 block that fits in the notch
    C = np.array([[0, 0], [80, 0], [80, 15], [30, 15], [30, 45], [80, 45], [80, 60], [0, 60]],
                 float)
    B = np.array([[0, 0], [44, 0], [44, 12], [0, 12]], float)
    W, H, margin, spacing = 90.0, 70.0, 4.0, 2.0
    places, n = nest([C, B], W, H, margin=margin, spacing=spacing)
    assert n == 1                         # the block sits inside the C's box
    _check([C, B], places, n, W, H, margin, spacing)


def test_many_random_parts_over_several_sheets():
    rng = np.random.default_rng(7)
    parts = []
    for _ in range(14):
        k = int(rng.integers(3, 9))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = rng.uniform(10, 35, k)
        parts.append(np.column_stack([rad * np.cos(ang), rad * np.sin(ang)]) + 50)
    W, H, margin, spacing = 150.0, 100.0, 5.0, 3.0
    places, n = nest(parts, W, H, margin=margin, spacing=spacing)
    assert n >= 2
    _check(parts, places, n, W, H, margin, spacing)
    # every sheet after the first was opened because a part found no room on the others
    assert sorted({pl.sheet for pl in places}) == list(range(n))


def test_a_part_larger_than_the_sheet_is_named():
    big = np.array([[0, 0], [300, 0], [300, 10], [0, 10]], float)
    with pytest.raises(OrigamiError, match="part wing .* does not fit"):
        nest([big], 200, 150, names=["wing"])


def _nearest(Ps):
    """Each part's distance to its nearest neighbour on the sheet."""
    return [min(_distance(P, Q) for j, Q in enumerate(Ps) if j != i) for i, P in enumerate(Ps)]


def test_parts_slide_until_they_touch():
    # identical squares in a row: after sliding, each ends exactly the spacing from the
    # next (the raster alone left up to 1.1 mm more) and the first on the margin
    S = np.array([[0, 0], [20, 0], [20, 20], [0, 20]], float)
    W, H, margin, spacing = 100.0, 40.0, 5.0, 3.0
    places, n = nest([S] * 4, W, H, margin=margin, spacing=spacing)
    assert n == 1
    _check([S] * 4, places, n, W, H, margin, spacing)
    Ps = _placed([S] * 4, places)
    assert min(P[:, 0].min() for P in Ps) == pytest.approx(margin, abs=1e-6)
    assert all(P[:, 1].min() == pytest.approx(margin, abs=1e-6) for P in Ps)
    assert _nearest(Ps) == pytest.approx([spacing] * 4, abs=1e-6)


def test_parallelograms_interlock_at_the_exact_spacing():
    # slanted (45°) parallelograms 60 × 20: five in a row, each 2 mm from the previous one's
    # slanted side, take 60 + 4 × (40 + 2√2) = 231.3 mm; the usable 233 mm holds them only
    # when each slides until it touches (their boxes would take 5 × 62 mm; a 21 mm high
    # strip leaves no other rotation)
    P = np.array([[0, 0], [40, 0], [60, 20], [20, 20]], float)
    W, H, margin, spacing = 243.0, 31.0, 5.0, 2.0
    places, n = nest([P] * 5, W, H, margin=margin, spacing=spacing)
    _check([P] * 5, places, n, W, H, margin, spacing)
    assert n == 1
    Ps = _placed([P] * 5, places)
    assert _nearest(Ps) == pytest.approx([spacing] * 5, abs=1e-6)
