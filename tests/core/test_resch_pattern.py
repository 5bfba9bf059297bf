"""Ron Resch's triangle tessellation (`resch-triangle`): its topology, measured on the built
surface (counts, degrees, sector angles, letters), its flat-foldability conditions, and its
rigid folding checked by the folding simulation (core/folding.py) and the independent
bar-and-joint count of flexes (core/rigidity.py), never by the generator's formulas."""
import math
import warnings

import numpy as np
import pytest

from freecad_origami.core import patterns as P
from freecad_origami.core.examples.resch import fold_guide, resch_triangle
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.rigidity import first_order_analysis
from freecad_origami.errors import InvalidSurfaceError
from test_patterns import _congruence_error

#: (columns, rows) → vertices, panels, edges, M, V, B (counted on the built surfaces)
COUNTS = {(1, 1): (7, 6, 12, 3, 3, 6), (2, 2): (23, 30, 52, 26, 12, 14),
          (3, 3): (47, 70, 116, 67, 27, 22), (4, 3): (61, 94, 154, 92, 36, 26)}


def _star(s, v):
    """The edges at vertex ``v`` in angular order: (angle, length, letter)."""
    E = s.edges
    out = []
    for e in np.flatnonzero((E[:, 0] == v) | (E[:, 1] == v)):
        u = E[e, 1] if E[e, 0] == v else E[e, 0]
        d = s.vertices[u] - s.vertices[v]
        out.append((math.degrees(math.atan2(d[1], d[0])) % 360.0, float(np.linalg.norm(d)),
                    str(s.assignment[e])))
    return sorted(out)


def _sectors(star):
    ang = [a for a, _, _ in star]
    return [(ang[(k + 1) % len(ang)] - ang[k]) % 360.0 for k in range(len(ang))]


@pytest.mark.parametrize("size", sorted(COUNTS))
def test_topology_per_size(size):
    columns, rows = size
    a = 1.3
    s = resch_triangle(columns, rows, a=a)
    nv, nf, ne, nm, nval, nb = COUNTS[size]
    assert (s.n_vertices, s.n_panels, len(s.edges)) == (nv, nf, ne)
    assert s.n_vertices - len(s.edges) + s.n_panels == 1          # a disk
    letters = list(s.assignment)
    assert (letters.count("M"), letters.count("V"), letters.count("B")) == (nm, nval, nb)
    assert all(len(p) == 3 for p in s.panels)                       # triangulated
    centres, lattice = [], []
    for v in s.interior_vertices:
        star = _star(s, v)
        assert len(star) == 6
        sec = _sectors(star)
        if np.allclose(sec, 60.0):
            centres.append(v)
            # star centre: valleys to the corners (2a/√3), mountains to the midpoints (a/√3)
            kinds = [(round(ln / a, 6), m) for _, ln, m in star]
            assert sorted(kinds) == sorted([(round(1 / math.sqrt(3), 6), "M")] * 3 +
                                           [(round(2 / math.sqrt(3), 6), "V")] * 3)
            assert [m for _, _, m in star] in (["M", "V"] * 3, ["V", "M"] * 3)
        else:
            lattice.append(v)
            k = int(np.argmin([abs(x - 30.0) for x in sec]))
            cyc = sec[k:] + sec[:k]              # start at a 30° sector
            assert np.allclose(cyc, [30, 60, 90, 90, 60, 30]) or \
                np.allclose(cyc, [30, 30, 60, 90, 90, 60]), sec
            assert [m for _, _, m in star].count("V") == 1
    assert len(centres) == columns * rows           # one star each
    assert len(lattice) == len(s.interior_vertices) - len(centres)
    # every valley is a star's half median to a corner: three per star
    assert letters.count("V") == 3 * columns * rows


def test_flat_state_kawasaki_holds_maekawa_does_not():
    s = resch_triangle(4, 3)
    iv = s.interior_vertices
    assert np.abs(s.angle_defects[iv]).max() <= 1e-9
    assert np.nanmax(s.kawasaki_error()[iv]) <= 1e-9
    E = s.edges
    for v in iv:
        at = (E[:, 0] == v) | (E[:, 1] == v)
        m, vv = int((s.assignment[at] == "M").sum()), int((s.assignment[at] == "V").sum())
        assert (m, vv) in ((5, 1), (3, 3))
    claim = P.pattern_kind("resch-triangle").claim({})
    assert not claim.flat_foldable and claim.rigid_foldable


def _agreement(s, X, inner=False):
    """Share of the foldlines folded with their letter's sign (or not at all); ``inner``:
    of those with no end on the sheet's boundary only."""
    fl = s.foldlines
    rho = s.with_vertices(X).fold_angles[fl]
    want = np.where(s.assignment[fl] == "V", 1.0, -1.0)
    ok = (np.sign(rho) == want) | (np.abs(rho) <= 1e-3)
    if inner:
        on_edge = np.zeros(s.n_vertices, bool)
        on_edge[s.edges[s.is_boundary_edge].ravel()] = True
        ok = ok[~(on_edge[s.edges[fl, 0]] | on_edge[s.edges[fl, 1]])]
    return float(np.mean(ok))


@pytest.mark.parametrize("columns,rows", [(3, 3), (2, 4)])
def test_folds_rigidly_from_flat_with_boundary_minus_3_flexes(columns, rows):
    s = P.make_pattern("resch-triangle", columns=columns, rows=rows, fold=0)
    assert s.is_flat
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=150.0, frames=5, branch=fold_guide(s))
    assert len(res.frames) == 6 and res.stopped_because == "target", res.message
    assert max(np.abs(a).max() for a in res.fold_angles) >= 150.0 - 0.5
    assert max(res.residuals) <= 1e-10 * s.scale
    assert _congruence_error(s, res.frames) <= 1e-9
    # most letters kept: all away from the sheet's edge, most at it
    assert all(_agreement(s, X, inner=True) == 1.0 for X in res.frames[1:])
    assert all(_agreement(s, X) >= 0.85 for X in res.frames[1:])
    # the independent count at a partly folded state: boundary vertices − 3 flexes
    mid = s.with_vertices(res.frames[2])
    report = first_order_analysis(mid)
    n_boundary = len(np.unique(s.edges[s.is_boundary_edge]))
    assert report.first_order_modes == n_boundary - 3 == P.pattern_kind(
        "resch-triangle").claim(dict(columns=columns, rows=rows)).dof, report.summary()
    assert report.self_stresses == 0


def test_the_flex_count_can_fail():
    """The count is not a formula: the two panels beside one valley of a folded sheet glued
    into one rigid (non-planar) panel lose a flex in the bar-and-joint check."""
    s = resch_triangle(2, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=40.0, frames=2, branch=fold_guide(s))
    folded = s.with_vertices(res.frames[-1])
    base = first_order_analysis(folded).first_order_modes
    e = int(np.flatnonzero(s.assignment == "V")[0])
    f, g = (int(x) for x in s.edge_panels[e])
    u, v = (int(x) for x in s.edges[e])
    pf, pg = list(s.panels[f]), list(s.panels[g])
    wf = [x for x in pf if x not in (u, v)][0]
    wg = [x for x in pg if x not in (u, v)][0]
    from freecad_origami.core.surface import Surface
    quad = [wf, u, wg, v] if pf.index(u) == (pf.index(v) + 1) % 3 else [wf, v, wg, u]
    panels = [list(p) for k, p in enumerate(s.panels) if k not in (f, g)] + [quad]
    stiff = Surface(folded.vertices, panels)
    assert first_order_analysis(stiff).first_order_modes < base


@pytest.mark.parametrize("columns,rows,fold", [(2, 3, 70.0), (3, 3, 120.0), (4, 2, 30.0)])
def test_fold_parameter_folds_every_star(columns, rows, fold):
    """``fold`` is the mean fold angle of the valleys with no end on the sheet's edge,
    measured here on the folded surface; the panels stay congruent to the flat pattern's and
    every star folds (each inner valley by at least a tenth of the mean)."""
    flat = P.make_pattern("resch-triangle", rows=rows, columns=columns, fold=0)
    folded = P.make_pattern("resch-triangle", rows=rows, columns=columns, fold=fold)
    assert folded.n_vertices == flat.n_vertices and not folded.is_flat
    on_edge = np.zeros(flat.n_vertices, bool)
    on_edge[flat.edges[flat.is_boundary_edge].ravel()] = True
    inner_v = (flat.assignment == "V") & ~on_edge[flat.edges].any(axis=1)
    rho = np.degrees(folded.fold_angles[inner_v])
    assert rho.mean() == pytest.approx(fold, abs=1e-6)
    assert rho.min() >= 0.1 * fold
    assert _congruence_error(flat, [folded.vertices]) <= 1e-9
    assert _agreement(flat, folded.vertices) >= 0.95
    assert _agreement(flat, folded.vertices, inner=True) == 1.0


def test_fold_beyond_the_motion_is_one_clear_error():
    with pytest.raises(InvalidSurfaceError, match="fold.*folded flat"):
        P.make_pattern("resch-triangle", fold=150.0)


def test_kind_names_and_bad_parameters():
    assert P.pattern_kind("resch_triangle") is P.pattern_kind("resch-triangle")
    assert "resch-triangle" in P.pattern_names()
    s = P.make_pattern("resch_triangle", rows=1, columns=1, fold=0)
    assert P.pattern_info(s)["kind"] == "resch-triangle"
    for params, words in (({"rows": 0}, "rows"), ({"a": -1}, "a"), ({"fold": 180}, "fold"),
                          ({"sides": 3}, "unknown parameter")):
        with pytest.raises(InvalidSurfaceError, match=words):
            P.make_pattern("resch-triangle", **params)


#: rings → vertices, panels, edges, M, V, B of the hexagonal patch (counted on the built surfaces)
HEX_COUNTS = {1: (37, 54, 90, 51, 21, 18), 2: (91, 150, 240, 153, 57, 30)}


@pytest.mark.parametrize("rings", sorted(HEX_COUNTS))
def test_hexagonal_patch_is_complete_and_threefold_symmetric(rings):
    """``rings`` builds a hexagon of 3r² + 3r + 1 complete stars with the tiles between them:
    measured on the surface, every star centre has its six panels, every vertex of the sheet
    lies on a star, and the vertex set (with its letters) is unchanged by a 120° turn about
    the middle star's centre (a star is a triangle) — a block of stars (rings=0) is not."""
    a = 0.7
    s = P.make_pattern("resch-triangle", rings=rings, a=a, fold=0)
    nv, nf, ne, nm, nval, nb = HEX_COUNTS[rings]
    assert (s.n_vertices, s.n_panels, len(s.edges)) == (nv, nf, ne)
    letters = list(s.assignment)
    assert (letters.count("M"), letters.count("V"), letters.count("B")) == (nm, nval, nb)
    assert s.n_vertices - len(s.edges) + s.n_panels == 1
    stars = 3 * rings * rings + 3 * rings + 1
    centres = [v for v in s.interior_vertices if np.allclose(_sectors(_star(s, v)), 60.0)]
    assert len(centres) == stars and letters.count("V") == 3 * stars
    assert np.nanmax(s.kawasaki_error()[s.interior_vertices]) <= 1e-9

    def turned_set(surface):
        X = surface.vertices[:, :2]
        mid = X[int(np.argmin(np.linalg.norm(X - X.mean(axis=0), axis=1)))]
        c, t = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
        Y = (X - mid) @ np.array([[c, t], [-t, c]])
        key = lambda Z: {tuple(np.round(z / a, 6)) for z in Z}  # noqa: E731
        return key(X - mid), key(Y)
    before, after = turned_set(s)
    assert before == after
    block_before, block_after = turned_set(resch_triangle(3, 3, a=a))
    assert block_before != block_after


def test_hexagonal_patch_folds_every_star_with_boundary_minus_3_flexes():
    flat = P.make_pattern("resch-triangle", rings=1, fold=0)
    folded = P.make_pattern("resch-triangle", rings=1, fold=75.0)
    on_edge = np.zeros(flat.n_vertices, bool)
    on_edge[flat.edges[flat.is_boundary_edge].ravel()] = True
    inner_v = (flat.assignment == "V") & ~on_edge[flat.edges].any(axis=1)
    rho = np.degrees(folded.fold_angles[inner_v])
    assert rho.mean() == pytest.approx(75.0, abs=1e-6) and rho.min() >= 7.5
    assert _congruence_error(flat, [folded.vertices]) <= 1e-9
    assert _agreement(flat, folded.vertices, inner=True) == 1.0
    report = first_order_analysis(folded)
    n_boundary = len(np.unique(flat.edges[flat.is_boundary_edge]))
    assert report.first_order_modes == n_boundary - 3 == P.pattern_kind(
        "resch-triangle").claim(dict(rings=1)).dof, report.summary()


def test_fold_errors_name_the_sheet_size():
    with pytest.raises(InvalidSurfaceError, match=r"3 × 3 stars.*folded flat"):
        P.make_pattern("resch-triangle", fold=150.0)
    with pytest.raises(InvalidSurfaceError, match=r"1 rings \(7 stars\).*folded flat"):
        P.make_pattern("resch-triangle", rings=1, fold=178.0)
    with pytest.raises(InvalidSurfaceError, match="rings"):
        P.make_pattern("resch-triangle", rings=-1)


def test_large_sheet_that_cannot_leave_flat_is_one_error_naming_its_size():
    """Known limit: from 10 × 10 stars on, the branch search from flat fails; the error says
    so with the sheet's size."""
    with pytest.raises(InvalidSurfaceError, match=r"10 × 10 stars does not leave its flat"):
        P.make_pattern("resch-triangle", rows=10, columns=10, fold=30.0)
