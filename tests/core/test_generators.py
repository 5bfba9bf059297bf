"""Tests of the example generators: counts, exact geometry, symmetry, assignments."""
import math

import numpy as np
import pytest

from freecad_origami.core import generators as g
from freecad_origami.core.surface import Surface
from freecad_origami.errors import OrigamiError


# ------------------------------------------------------------------ helpers
def _interior_fan_angles(s, v):
    """Sector angles around interior vertex v, CCW (θ1 between crease 1 and crease 2, …)."""
    return s.sector_angles[s.vertex_fans[v]]


def _maekawa_ok(s):
    for v in s.interior_vertices:
        letters = s.assignment[s.halfedge_edge[s.vertex_fans[v]]]
        if abs(int((letters == "M").sum()) - int((letters == "V").sum())) != 2:
            return False
    return True


def _vertex_set_invariant(X, M, tol=1e-9):
    Y = X @ M.T
    D = np.linalg.norm(Y[:, None, :] - X[None, :, :], axis=2)
    return bool(D.min(axis=1).max() < tol)


# ---------------------------------------------------------- snub dodecahedron
@pytest.fixture(scope="module")
def snub():
    return g.snub_dodecahedron()


def test_snub_counts_and_shape(snub):
    assert snub.n_vertices == 60
    assert len(snub.edges) == 150
    sizes = snub.panel_sizes
    assert (sizes == 3).sum() == 80 and (sizes == 5).sum() == 12 and snub.n_panels == 92
    assert snub.kind == "closed" and snub.euler_characteristic == 2
    assert snub.name == "snub-dodecahedron"
    # all edges equal, unit mean edge
    assert np.abs(snub.edge_lengths - 1.0).max() < 1e-12
    # circumradius / edge = 2.15583737… (known value of the snub dodecahedron)
    R = np.linalg.norm(snub.vertices - snub.vertices.mean(axis=0), axis=1)
    assert np.ptp(R) < 1e-12
    assert abs(R.mean() - 2.1558373751156) < 1e-9
    # pentagons planar and regular (interior angle 108°)
    pent = np.flatnonzero(sizes == 5)
    assert snub.planarity_error[pent].max() < 1e-12
    corner_pent = np.isin(snub.halfedge_panel, pent)
    assert np.abs(snub.sector_angles[corner_pent] - math.radians(108)).max() < 1e-12
    # vertex figure 3.3.3.3.5
    for v in range(60):
        fan_sizes = sorted(sizes[snub.halfedge_panel[snub.vertex_fans[v]]].tolist())
        assert fan_sizes == [3, 3, 3, 3, 5]


def test_snub_icosahedral_symmetry(snub):
    G = g.icosahedral_rotations()
    assert G.shape == (60, 3, 3)
    X = snub.vertices - snub.vertices.mean(axis=0)
    assert all(_vertex_set_invariant(X, M) for M in G)
    # chiral: a mirror does not map it to itself
    assert not _vertex_set_invariant(X, np.diag([-1.0, 1.0, 1.0]))


def test_snub_convex_geometry_all_mountain_but_flipped_labelled(snub):
    rho = snub.fold_angles
    assert (rho < -math.radians(10)).all()  # every edge convex: mountain, valley-positive convention
    a = snub.assignment
    assert (a == "M").sum() == 120 and (a == "V").sum() == 30
    assert set(np.flatnonzero(a == "V").tolist()) == set(snub.metadata["flipped_edges"])
    convex = g.snub_dodecahedron(flip=None)
    assert (convex.assignment == "M").all()
    np.testing.assert_array_equal(convex.vertices, snub.vertices)


def test_snub_flipped_edges_form_perfect_matching(snub):
    flipped = np.asarray(snub.metadata["flipped_edges"])
    sizes = snub.panel_sizes
    ep = snub.edge_panels
    # the 60 triangles sharing an edge with a pentagon
    touching = set()
    for f, h in ep:
        if sizes[f] == 5:
            touching.add(int(h))
        if sizes[h] == 5:
            touching.add(int(f))
    assert len(touching) == 60 and all(sizes[t] == 3 for t in touching)
    matched = ep[flipped].ravel().tolist()
    assert len(matched) == 60 and set(matched) == touching  # each exactly once
    # the other 30 triangle–triangle edges… there are 90 in all; the remaining 60 join a
    # pentagon-adjacent triangle to one of the 20 "central" triangles
    tt = [e for e in range(150) if sizes[ep[e, 0]] == 3 and sizes[ep[e, 1]] == 3]
    assert len(tt) == 90


def test_snub_each_vertex_on_exactly_one_flipped_edge(snub):
    flipped = snub.edges[snub.metadata["flipped_edges"]]
    assert sorted(flipped.ravel().tolist()) == list(range(60))
    assert _every_vertex_has_both_letters(snub)


def test_snub_flipped_edges_lie_on_twofold_axes(snub):
    X = snub.vertices - snub.vertices.mean(axis=0)
    flipped = snub.metadata["flipped_edges"]
    mids = []
    for e in flipped:
        u, v = snub.edges[e]
        m = 0.5 * (X[u] + X[v])
        mids.append(m / np.linalg.norm(m))
        M = g._rotation(m, math.pi)
        assert _vertex_set_invariant(X, M), f"edge {e}: midpoint is not a 2-fold axis"
        # the half-turn swaps the edge's two ends
        np.testing.assert_allclose(X[u] @ M.T, X[v], atol=1e-12)
    mids = np.array(mids)
    # 15 axes, each through two antipodal flipped edges
    D = np.linalg.norm(mids[:, None, :] + mids[None, :, :], axis=2)
    assert (D.min(axis=1) < 1e-12).all()
    # a non-flipped triangle–triangle edge midpoint is not on a 2-fold axis
    other = [e for e in range(150) if e not in set(flipped)
             and (snub.panel_sizes[snub.edge_panels[e]] == 3).all()]
    u, v = snub.edges[other[0]]
    assert not _vertex_set_invariant(X, g._rotation(X[u] + X[v], math.pi))


def test_flip_assignments(snub):
    convex = g.snub_dodecahedron(flip=None)
    flipped = g.flip_assignments(convex, snub.metadata["flipped_edges"])
    np.testing.assert_array_equal(flipped.assignment, snub.assignment)
    np.testing.assert_array_equal(flipped.vertices, convex.vertices)
    back = g.flip_assignments(flipped, snub.metadata["flipped_edges"])
    assert (back.assignment == "M").all()
    tube = g.square_tube()
    with pytest.raises(OrigamiError, match="boundary edge"):
        g.flip_assignments(tube, tube.boundary_edges[:1])
    with pytest.raises(OrigamiError, match="out of range"):
        g.flip_assignments(tube, [99])


def test_snub_bad_flip():
    with pytest.raises(OrigamiError, match="unknown flip"):
        g.snub_dodecahedron(flip="greedy")


# --------------------------------------------------------------------- tower
def _every_vertex_has_both_letters(s):
    for v in range(s.n_vertices):
        letters = set(s.assignment[s.halfedge_edge[s.vertex_fans[v]]].tolist())
        if not {"M", "V"} <= letters:
            return False
    return True


def test_tower_structure_and_assignment():
    n, levels = 6, 3
    t = g.tower(n=n, levels=levels)
    assert t.kind == "closed"
    assert t.n_vertices == n * (levels + 1) + 2
    assert t.n_panels == 2 * n * levels + 2 * n
    assert len(t.edges) == 3 * t.n_vertices - 6  # closed triangulated sphere
    diag = np.asarray(t.metadata["diagonal_edges"])
    cap = np.asarray(t.metadata["cap_edges"])
    assert len(diag) == n * levels and len(cap) == 2 * n
    rho = t.fold_angles
    # the designed valleys are geometrically reflex, every other edge convex
    assert (rho[diag] > 0.1).all()
    others = np.setdiff1d(np.arange(len(t.edges)), diag)
    assert (rho[others] < -0.1).all()
    assert (t.assignment[diag] == "V").all() and (t.assignment[others] == "M").all()
    # alternate caps: M, V, M, V, … around each apex (labels only), every vertex mixed
    alt = g.tower(n=n, levels=levels, cap="alternate")
    np.testing.assert_array_equal(alt.vertices, t.vertices)
    assert alt.assignment[cap].tolist() == (["M", "V"] * (n // 2)) * 2
    np.testing.assert_array_equal(alt.assignment[np.setdiff1d(others, cap)], "M")
    assert _every_vertex_has_both_letters(alt)
    assert not _every_vertex_has_both_letters(t)  # the apexes have M only
    # developable: the intermediate rings (Gauss–Bonnet: not all of them), apexes excluded
    dev = g.tower_side_vertices(t)
    np.testing.assert_array_equal(dev, np.arange(n, n * levels))
    assert t.metadata["side_vertices"] == list(range(n * (levels + 1)))
    apexes = t.metadata["apex_vertices"]
    assert set(apexes).isdisjoint(dev.tolist())
    assert sorted(t.vertex_degree[apexes].tolist()) == [n, n]
    # Gauss–Bonnet holds: total angle defect 4π
    assert abs(t.angle_defects.sum() - 4 * math.pi) < 1e-12
    # congruent twisted rings: intermediate ring vertices are already developable,
    # the end rings (next to the caps) are not
    sums = t.vertex_angle_sums
    assert np.abs(sums[dev] - 2 * math.pi).max() < 1e-12
    ends = np.r_[np.arange(n), np.arange(n * levels, n * (levels + 1))]
    assert (sums[ends] < 2 * math.pi - 0.1).all()


def test_tower_zigzag_and_errors():
    t = g.tower(n=5, levels=2, valleys="zigzag")
    # diagonals (5·2) plus the one intermediate ring (5) are valleys
    assert (t.assignment == "V").sum() == 15
    assert (g.tower(n=5, levels=2, valleys="zigzag", cap="alternate").assignment == "V").sum() \
        == 15 + 2 + 2
    with pytest.raises(OrigamiError, match="cap"):
        g.tower(cap="valley")
    with pytest.raises(OrigamiError):
        g.tower(n=6, twist=2.0)  # beyond 2π/n
    with pytest.raises(OrigamiError):
        g.tower(n=2)
    with pytest.raises(OrigamiError, match="valleys"):
        g.tower(valleys="random")
    with pytest.raises(OrigamiError, match="not made by tower"):
        g.tower_side_vertices(g.square_tube())


# ---------------------------------------------------------------------- tubes
def test_tube_is_annulus_with_assignment_matching_geometry():
    s = g.tube(n=6, levels=2)
    assert s.kind == "disk with holes"
    assert len(s.boundary_loops) == 2 and len(s.holes) == 1
    assert len(s.interior_vertices) == 6
    diag = np.asarray(s.metadata["diagonal_edges"])
    rho = s.fold_angles
    assert (rho[diag] > 0.1).all() and (s.assignment[diag] == "V").all()
    inner = np.setdiff1d(s.foldlines, diag)
    assert (rho[inner] < -0.1).all() and (s.assignment[inner] == "M").all()
    assert (s.assignment[s.boundary_edges] == "B").all()
    # normals point away from the axis
    c = s.panel_centroids.copy()
    c[:, 2] = 0
    assert (np.einsum("ij,ij->i", s.panel_normals, c) > 0).all()


def test_square_tube():
    s = g.square_tube()
    assert s.n_vertices == 8 and s.n_panels == 4
    assert len(s.foldlines) == 4 and len(s.boundary_loops) == 2 and len(s.holes) == 1
    np.testing.assert_allclose(np.degrees(s.fold_angles[s.foldlines]), -90.0, atol=1e-12)
    assert (s.assignment[s.foldlines] == "M").all()
    np.testing.assert_allclose(s.fold_angle[s.foldlines], -90.0, atol=1e-12)
    assert set(np.round(s.vertices[:, 2], 12).tolist()) == {0.0, 1.0}


# ---------------------------------------------------------------------- Miura
def test_miura_fold_angles_method_notes_numbers():
    st, zz = g.miura_fold_angles(math.radians(60), 0.5)
    assert abs(math.degrees(zz) - 70.5288) < 1e-4
    assert abs(zz - math.acos(1 / 3)) < 1e-12
    assert abs(math.degrees(st) - 38.9424) < 1e-4
    for gamma, H in [(0.7, 0.1), (1.2, 0.8), (0.4, 0.3)]:
        st, zz = g.miura_fold_angles(gamma, H)
        assert abs(math.tan(st / 2) - math.cos(gamma) * math.tan(zz / 2)) < 1e-12
    assert g.miura_fold_angles(1.0, 0.0) == (0.0, 0.0)
    with pytest.raises(OrigamiError):
        g.miura_fold_angles(math.radians(60), 0.9)  # H ≥ a sin γ


@pytest.mark.parametrize("gamma,H,a,b", [(math.radians(60), 0.5, 1.0, 1.0),
                                         (math.radians(45), 0.3, 1.0, 1.5),
                                         (math.radians(70), 1.2, 2.0, 1.0)])
def test_miura_folded_geometry_matches_analytic(gamma, H, a, b):
    m = g.miura(4, 3, a=a, b=b, gamma=gamma, H=H)
    assert m.kind == "disk" and m.n_panels == 12
    assert m.planarity_error.max() < 1e-12
    st_e, zz_e = np.asarray(m.metadata["straight_edges"]), np.asarray(m.metadata["zigzag_edges"])
    np.testing.assert_allclose(m.edge_lengths[st_e], a, atol=1e-12)
    np.testing.assert_allclose(m.edge_lengths[zz_e], b, atol=1e-12)
    sa = m.sector_angles
    assert np.minimum(np.abs(sa - gamma), np.abs(sa - (math.pi - gamma))).max() < 1e-12
    st, zz = g.miura_fold_angles(gamma, H, a, b)
    rho = m.fold_angles
    inner_st = np.intersect1d(st_e, m.foldlines)
    inner_zz = np.intersect1d(zz_e, m.foldlines)
    np.testing.assert_allclose(np.abs(rho[inner_st]), st, atol=1e-12)
    np.testing.assert_allclose(np.abs(rho[inner_zz]), zz, atol=1e-12)
    # stored fold angles = current geometry in degrees
    np.testing.assert_allclose(m.fold_angle[m.foldlines], np.degrees(rho[m.foldlines]), atol=1e-10)
    # assignment follows the fold sign; zigzag lines one letter each, straight alternate
    assert ((m.assignment[m.foldlines] == "V") == (rho[m.foldlines] > 0)).all()
    assert (m.assignment[m.boundary_edges] == "B").all()
    assert _maekawa_ok(m)


def test_miura_flat_pattern():
    m = g.miura(4, 4)
    assert np.abs(m.vertices[:, 2]).max() == 0.0
    assert np.abs(m.fold_angles).max() < 1e-12
    kw = m.kawasaki_error()[m.interior_vertices]
    assert np.nanmax(kw) < 1e-12
    assert np.abs(m.vertex_angle_sums[m.interior_vertices] - 2 * math.pi).max() < 1e-12
    folded = g.miura(4, 4, H=0.4)
    np.testing.assert_array_equal(m.assignment, folded.assignment)
    np.testing.assert_array_equal(m.edges, folded.edges)
    # same edge lengths and sector angles: an isometric (rigid) folding
    np.testing.assert_allclose(m.edge_lengths, folded.edge_lengths, atol=1e-12)
    np.testing.assert_allclose(m.sector_angles, folded.sector_angles, atol=1e-12)
    assert _maekawa_ok(m)


def test_flat_pattern_assignment_rule_reproduces_miura_folding():
    """The mode-B rule used for flat patterns gives the Miura's geometric M/V (up to swap)."""
    m = g.miura(5, 4)
    rule = g._mv_for_flat_pattern(m)
    swap = np.where(rule == "M", "V", np.where(rule == "V", "M", rule))
    assert (rule == m.assignment).all() or (swap == m.assignment).all()
    assert not (rule == m.assignment).all() or not (swap == m.assignment).all()


# -------------------------------------------- developable + flat-foldable patterns
def _check_bdff(s, tol=1e-9):
    iv = s.interior_vertices
    assert len(iv) > 0
    assert np.abs(s.vertices[:, 2]).max() == 0.0  # a flat crease pattern
    # developable
    assert np.abs(s.vertex_angle_sums[iv] - 2 * math.pi).max() < tol
    # Kawasaki
    assert np.nanmax(s.kawasaki_error()[iv]) < tol
    for v in iv:
        th = _interior_fan_angles(s, v)
        assert len(th) == 4
        # opposite sector angles supplementary (developable + Kawasaki at degree 4)
        assert abs(th[0] + th[2] - math.pi) < tol and abs(th[1] + th[3] - math.pi) < tol
        assert (th > 0.05).all()
    assert _maekawa_ok(s)
    assert (s.assignment[s.boundary_edges] == "B").all()
    assert set(s.assignment[s.foldlines].tolist()) == {"M", "V"}
    # every panel convex and counter-clockwise seen from +z: no overlap anywhere
    assert (s.panel_normals[:, 2] > 0.999999).all()
    assert (s.sector_angles < math.pi).all()


def test_generalized_miura_exact_and_varying():
    s = g.generalized_miura()
    _check_bdff(s)
    # angles really vary across the columns
    assert len(np.unique(np.round(s.sector_angles, 9))) > 4
    s2 = g.generalized_miura(3, 2, widths=[1, 2, 1], heights=[1, 0.5],
                             angles=np.radians([50, 60, 70, 80]))
    _check_bdff(s2)
    with pytest.raises(OrigamiError):
        g.generalized_miura(3, 2, angles=[1.0, 1.0])


@pytest.mark.parametrize("kw", [{}, {"nx": 16, "ny": 8, "radius": 10.0},
                                {"nx": 6, "ny": 3, "drift": 0.0}, {"ny": 1}])
def test_curved_pattern_exact(kw):
    s = g.curved_pattern(**kw)
    assert s.name == "curved"
    if s.metadata["ny"] >= 2:
        _check_bdff(s)
    # the rows lie on their circles (the construction's length rule), exactly
    nx = s.metadata["nx"]
    for j in range(s.metadata["ny"] + 1):
        row = s.vertices[j * (nx + 1):(j + 1) * (nx + 1), :2]
        c = np.array([s.metadata["drift"] * s.metadata["spacing"] * j, 0.0])
        r = s.metadata["radius"] - j * s.metadata["spacing"]
        np.testing.assert_allclose(np.linalg.norm(row - c, axis=1), r, atol=1e-9)


def test_curved_pattern_rows_are_curved():
    s = g.curved_pattern()
    nx = s.metadata["nx"]
    row = s.vertices[2 * (nx + 1):3 * (nx + 1), :2]
    # consecutive row segments turn: not a straight line
    d = np.diff(row, axis=0)
    turn = np.abs(np.diff(np.arctan2(d[:, 1], d[:, 0])))
    assert turn.min() > 1e-3


def test_curved_pattern_bad_parameters():
    with pytest.raises(OrigamiError, match="too small"):
        g.curved_pattern(radius=2.0, spacing=1.0, ny=3)
    with pytest.raises(OrigamiError, match="pattern construction failed at row"):
        g.curved_pattern(offset=3.0)


def test_eggbox_opposite_angles_equal():
    s = g.eggbox()
    assert s.planarity_error.max() < 1e-12
    for v in s.interior_vertices:
        th = _interior_fan_angles(s, v)
        assert abs(th[0] - th[2]) < 1e-12 and abs(th[1] - th[3]) < 1e-12
    assert (np.abs(s.vertex_angle_sums[s.interior_vertices] - 2 * math.pi) > 1e-3).all()


# ----------------------------------------------------------- small test meshes
def test_triangulated_disk():
    s = g.triangulated_disk()
    assert s.kind == "disk"
    assert all(len(p) == 3 for p in s.panels)
    assert 3 * len(s.interior_vertices) < len(s.foldlines)  # the paper's "3V < E" case
    s2 = g.triangulated_disk(seed=0)
    np.testing.assert_array_equal(s.vertices, s2.vertices)  # deterministic
    s3 = g.triangulated_disk(height=0.3, rings=3, seed=4)
    assert s3.kind == "disk" and not s3.is_flat
    assert set(s3.assignment[s3.foldlines].tolist()) <= {"M", "V"}
    assert ((s3.assignment[s3.foldlines] == "V") == (s3.fold_angles[s3.foldlines] > 0)).all()


def test_quad_grid_variants():
    s = g.quad_grid(3, 2)
    assert s.n_vertices == 12 and s.n_panels == 6 and s.is_flat
    assert (s.assignment[s.foldlines] == "U").all()
    j = g.quad_grid(3, 3, jitter=0.2)
    assert j.is_flat and np.abs(j.vertices - g.quad_grid(3, 3).vertices).max() > 0.01
    assert np.nanmax(j.kawasaki_error()) > 1e-3  # generic: not flat-foldable
    b = g.quad_grid(3, 2, bend=0.3)
    assert b.planarity_error.max() < 1e-12
    rho = b.fold_angles[b.foldlines]
    bent = np.abs(np.abs(rho) - 0.3) < 1e-12
    assert bent.sum() == 2 * 2 and (np.abs(rho[~bent]) < 1e-12).all()
    with pytest.raises(OrigamiError):
        g.quad_grid(2, 2, jitter=0.1, bend=0.2)


# ------------------------------------------------------------------ registry
def test_examples_registry():
    for name in ("snub-dodecahedron", "tower", "tube", "square-tube", "miura", "curved"):
        assert name in g.EXAMPLES
    for name in g.example_names():
        s = g.make_example(name)
        assert isinstance(s, Surface) and s.name
        assert len(s.assignment) == len(s.edges)
        assert (s.assignment[s.boundary_edges] == "B").all()
        assert set(s.assignment[s.foldlines].tolist()) <= {"M", "V", "U"}
        assert s.planarity_error.max() < 1e-9 * s.scale


def test_make_example_unknown_lists_names():
    with pytest.raises(OrigamiError) as info:
        g.make_example("dodo")
    msg = str(info.value)
    assert "dodo" in msg and "snub-dodecahedron" in msg and "square-tube" in msg
