"""Tests of the independent bar-and-joint rigidity check (docs/method.md §6)."""
import math
import time

import numpy as np
import pytest

from freecad_origami.core import generators as g
from freecad_origami.core import rigidity as r
from freecad_origami.core.surface import Surface
from freecad_origami.errors import OrigamiError


def _cube():
    X = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
    F = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return Surface(X, F, name="cube")


def _in_span(v, basis, tol=1e-8):
    """Relative residual of projecting v onto the column span of basis."""
    Q, _ = np.linalg.qr(basis)
    res = v - Q @ (Q.T @ v)
    return np.linalg.norm(res) / np.linalg.norm(v) < tol


def _trivial_on(points):
    return r.trivial_motions(points)


# ----------------------------------------------------------------- building blocks
def test_rigidity_matrix_rows():
    rng = np.random.default_rng(1)
    P = rng.normal(size=(5, 3))
    B = np.array([[0, 1], [1, 2], [2, 3], [0, 4], [1, 4]])
    R = r.rigidity_matrix(P, B)
    assert R.shape == (5, 15)
    q = rng.normal(size=(5, 3))
    expect = [(P[i] - P[j]) @ (q[i] - q[j]) for i, j in B]
    np.testing.assert_allclose(R @ q.ravel(), expect, atol=1e-12)
    Rn = r.rigidity_matrix(P, B, normalize=True)
    L = np.linalg.norm(P[B[:, 0]] - P[B[:, 1]], axis=1)
    np.testing.assert_allclose(Rn @ q.ravel(), np.asarray(expect) / L, atol=1e-12)
    # rigid-body motions are in the null space
    T = r.trivial_motions(P)
    assert T.shape == (15, 6)
    assert np.abs(R @ T).max() < 1e-12


def test_trivial_motion_counts():
    assert r.trivial_motions([[0, 0, 0]]).shape[1] == 3
    assert r.trivial_motions([[0, 0, 0], [1, 2, 3]]).shape[1] == 5
    assert r.trivial_motions([[0, 0, 0], [1, 0, 0], [3, 0, 0]]).shape[1] == 5
    assert r.trivial_motions([[0, 0, 0], [1, 0, 0], [0, 1, 0]]).shape[1] == 6  # a flat set
    assert r.trivial_motions(np.eye(3)).shape[1] == 6


def test_bar_joint_framework_bracing():
    pent = Surface([[math.cos(t), math.sin(t), 0] for t in np.linspace(0, 2 * math.pi, 6)[:-1]],
                   [[0, 1, 2, 3, 4]])
    P, B, n0 = r.bar_joint_framework(pent, apex_fraction=0.5)
    assert n0 == 5 and len(P) == 6
    assert len(B) == 5 + 5 + 5  # edges, diagonals, apex bars
    apex = P[5]
    np.testing.assert_allclose(apex[:2], 0, atol=1e-12)
    assert abs(abs(apex[2]) - 0.5 * pent.scale) < 1e-12
    _, Bd, _ = r.bar_joint_framework(pent, brace="diagonals")
    _, Bn, _ = r.bar_joint_framework(pent, brace="none")
    assert len(Bd) == 10 and len(Bn) == 5
    with pytest.raises(OrigamiError, match="brace"):
        r.bar_joint_framework(pent, brace="cables")
    tri = Surface([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    P, B, n0 = r.bar_joint_framework(tri)
    assert len(P) == 3 and len(B) == 3


# ------------------------------------------------------------------ boundary cases
def test_single_triangle_and_tetrahedron():
    tri = Surface([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    rep = r.first_order_analysis(tri)
    assert (rep.n_joints, rep.n_bars, rep.rank, rep.trivial) == (3, 3, 3, 6)
    assert rep.first_order_modes == 0 and rep.self_stresses == 0 and rep.infinitesimally_rigid
    tet = Surface([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                  [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    rep = r.first_order_analysis(tet)
    assert (rep.n_joints, rep.n_bars, rep.rank) == (4, 6, 6)
    assert rep.first_order_modes == 0 and rep.self_stresses == 0


def test_collinear_chain_is_shaky_but_prestress_stable():
    P = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    rep = r.analyse_framework(P, [[0, 1], [1, 2], [0, 2]])
    assert rep.trivial == 5
    assert rep.first_order_modes == 2 and rep.self_stresses == 1
    # the flexes move the middle joint perpendicular to the line
    m = rep.modes_full
    assert np.abs(m[:, :, 0]).max() < 1e-12
    so = r.stress_test_second_order(rep)
    assert so.verdict == "prestress stable"
    assert so.residual > 1e6 * so.threshold


# ----------------------------------------------------------- polyhedra (Cauchy/Dehn)
def test_convex_snub_dodecahedron_is_infinitesimally_rigid():
    s = g.snub_dodecahedron()
    r.first_order_analysis(s)  # warm-up (imports, BLAS)
    t0 = time.perf_counter()
    rep = r.first_order_analysis(s)
    dt = time.perf_counter() - t0
    print(f"\nsnub dodecahedron rigidity analysis: {dt * 1e3:.1f} ms "
          f"({rep.n_joints} joints, {rep.n_bars} bars, {rep.method})")
    assert rep.n_joints == 60 + 12 and rep.n_bars == 150 + 12 * 10
    assert rep.rank == 3 * 72 - 6
    assert rep.first_order_modes == 0
    assert rep.self_stresses == 60  # 3 per braced pentagon + 2 extra per rigid pentagon
    assert rep.gap_ratio > 1e10
    assert rep.singular_values.min() < 1e-13 and rep.singular_values.max() > 1e-2
    so = r.stress_test_second_order(rep)
    assert so.verdict == "rigid"


def test_cube_rigid_with_apex_and_spurious_modes_without():
    cube = _cube()
    rep = r.first_order_analysis(cube)
    assert rep.n_joints == 14 and rep.n_bars == 12 + 6 * 6
    assert rep.first_order_modes == 0 and rep.self_stresses == 12
    # unbraced square panels: the cube of 12 bars is a mechanism (spurious modes)
    bare = r.first_order_analysis(cube, brace="none")
    assert bare.first_order_modes == 6
    # note: face diagonals alone happen to make the cube rigid (the two inscribed
    # tetrahedra), so the cube does not show why the apex is needed — a flat quad does:
    diag = r.first_order_analysis(cube, brace="diagonals")
    assert diag.first_order_modes == 0


def test_apex_removes_out_of_plane_flexes_of_coplanar_joints():
    quad = Surface([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2, 3]])
    assert r.first_order_analysis(quad).first_order_modes == 0
    d = r.first_order_analysis(quad, brace="diagonals")
    assert d.first_order_modes == 1
    np.testing.assert_allclose(np.abs(d.modes[0][:, 2]), 0.5, atol=1e-12)  # out of plane
    miura = g.miura(2, 2, H=0.5)
    assert r.first_order_analysis(miura).first_order_modes == 1
    assert r.first_order_analysis(miura, brace="diagonals").first_order_modes == 5
    tube = g.square_tube()
    assert r.first_order_analysis(tube, brace="diagonals").first_order_modes > 1


# ---------------------------------------------------------------------- mechanisms
def test_flat_miura_shows_first_order_modes():
    rep = r.first_order_analysis(g.miura(2, 2))
    assert rep.first_order_modes == 2  # flat degree-4 vertex: 4 creases − 2 in-plane rows
    so = r.stress_test_second_order(rep)
    assert so.verdict == "second-order flexible"  # the two rigid-folding branches


def test_folded_miura_has_exactly_one_mode_and_it_is_the_folding():
    gamma, H, h = math.radians(60), 0.5, 1e-6
    m = g.miura(2, 2, gamma=gamma, H=H)
    rep = r.first_order_analysis(m)
    assert rep.first_order_modes == 1 and rep.gap_ratio > 1e10
    # the analytic motion d x(i,j)/dH lies in span(mode, rigid motions) on the vertices
    dX = (g.miura(2, 2, gamma=gamma, H=H + h).vertices
          - g.miura(2, 2, gamma=gamma, H=H - h).vertices) / (2 * h)
    basis = np.column_stack([rep.modes[0].ravel(), _trivial_on(m.vertices)])
    assert _in_span(dX.ravel(), basis, tol=1e-7)
    # and it is not a rigid motion
    assert not _in_span(dX.ravel(), _trivial_on(m.vertices), tol=1e-3)
    assert r.stress_test_second_order(rep).verdict == "second-order flexible"


def test_square_tube_has_exactly_one_mode_square_to_rhombus():
    s = g.square_tube()
    rep = r.first_order_analysis(s)
    assert rep.first_order_modes == 1 and rep.gap_ratio > 1e10
    # square → rhombus: vertices 2, 3 (and 6, 7) slide along −x, 0, 1, 4, 5 stay
    shear = np.zeros((8, 3))
    shear[[2, 3, 6, 7], 0] = -1.0
    basis = np.column_stack([rep.modes[0].ravel(), _trivial_on(s.vertices)])
    assert _in_span(shear.ravel(), basis, tol=1e-9)
    so = r.stress_test_second_order(rep)
    assert so.verdict == "second-order flexible" and so.residual <= so.threshold


def test_curved_pattern_is_shaky_not_flexible_generalized_miura_passes():
    """Fig. 8a: developable + flat-foldable is not enough. The curved pattern has first-order
    modes in its flat state but every one is blocked at second order; the generalized Miura
    (varying angles per column, rigid-foldable) passes the test."""
    c = r.first_order_analysis(g.curved_pattern())
    assert c.first_order_modes > 0
    sc = r.stress_test_second_order(c)
    assert sc.verdict in ("second-order rigid", "prestress stable")
    assert sc.residual > 1e3 * sc.threshold
    gm = r.first_order_analysis(g.generalized_miura())
    sg = r.stress_test_second_order(gm)
    assert sg.verdict == "second-order flexible"


def test_generic_flat_quad_grid_first_order_count():
    s = g.quad_grid(3, 3, jitter=0.3, seed=1)
    rep = r.first_order_analysis(s)
    # docs/method.md §4: #interior creases − 2·#interior vertices
    assert rep.first_order_modes == len(s.foldlines) - 2 * len(s.interior_vertices) == 4
    assert r.stress_test_second_order(rep).verdict in ("second-order rigid", "prestress stable")


def test_unmodified_tower_is_rigid_tube_is_not():
    assert r.first_order_analysis(g.tower()).first_order_modes == 0
    t = g.tube(n=6, levels=2)
    rep = r.first_order_analysis(t)
    assert rep.first_order_modes == 3 * t.n_vertices - 6 - len(t.edges) == 6


# -------------------------------------------------------------------- numerics
def test_rank_tolerance_for_rounded_coordinates():
    m = g.miura(4, 4, H=0.5)
    m6 = m.with_vertices(np.round(m.vertices, 6))
    strict = r.first_order_analysis(m6)
    assert strict.first_order_modes == 0  # the rounding-level singular value is kept
    assert strict.singular_values.min() < 1e-12
    loose = r.first_order_analysis(m6, rank_tol=1e-6)
    assert loose.first_order_modes == 1 and loose.gap_ratio > 1e5


def test_sparse_path_agrees_with_dense():
    m = g.miura(5, 4, H=0.4)
    d = r.first_order_analysis(m, method="dense")
    s = r.first_order_analysis(m, method="sparse", stresses=True)
    assert s.method == "sparse" and d.method == "dense"
    assert (s.rank, s.first_order_modes, s.self_stresses) == (d.rank, d.first_order_modes,
                                                              d.self_stresses) == \
        (s.rank, 1, d.n_bars - d.rank)
    # same mode up to sign
    a, b = d.modes_full[0].ravel(), s.modes_full[0].ravel()
    assert abs(abs(a @ b) - 1) < 1e-8
    assert s.stresses.shape == d.stresses.shape
    # stresses satisfy equilibrium
    R = r.rigidity_matrix(s.points, s.bars, normalize=True)
    assert np.abs(R.T @ s.stresses.T).max() < 1e-8
    assert r.stress_test_second_order(s).verdict == "second-order flexible"


def _principal_cos(A, B):
    """Cosines of the principal angles between the row spaces of A and B (flattened)."""
    qa, _ = np.linalg.qr(A.reshape(len(A), -1).T)
    qb, _ = np.linalg.qr(B.reshape(len(B), -1).T)
    return np.linalg.svd(qa.T @ qb, compute_uv=False)


@pytest.mark.parametrize("joint_ordering", [False, True])
def test_sparse_and_dense_agree_on_flex_counts_of_several_models(monkeypatch, joint_ordering):
    """The sparse path (shift-invert Lanczos at a loose ARPACK tolerance + Rayleigh–Ritz, with
    or without the joint-graph ordering) finds the same rank, flex count and flex space as the
    dense SVD, on models with 0, 1, several and many first-order flexes, triangulated and
    quad ones, flat and folded, and on a symmetric sphere (clusters of equal singular
    values)."""
    import sys
    from pathlib import Path
    bench = str(Path(__file__).resolve().parents[2] / "benchmarks")
    sys.path.insert(0, bench)
    try:
        import loads                 # the benchmark's geodesic sphere
    finally:
        sys.path.remove(bench)
    monkeypatch.setattr(r, "JOINT_ORDERING_MIN", 0 if joint_ordering else 10 ** 9)
    models = [(g.snub_dodecahedron(), "apex", 0), (g.miura(6, 5, H=0.4), "apex", 1),
              (g.square_tube(), "apex", 1), (g.tube(n=6, levels=2), "apex", 6),
              (g.quad_grid(3, 3, jitter=0.3, seed=1), "apex", 4),
              (g.miura(3, 3, H=0.5), "diagonals", None), (_cube(), "none", 6),
              (loads.make("sphere", 300), "apex", 0)]
    seen = set()
    for s, brace, expect in models:
        d = r.first_order_analysis(s, method="dense", brace=brace)
        sp_ = r.first_order_analysis(s, method="sparse", brace=brace)
        assert sp_.method == "sparse"
        assert (sp_.rank, sp_.first_order_modes, sp_.self_stresses) == \
            (d.rank, d.first_order_modes, d.self_stresses), s.name
        if expect is not None:
            assert d.first_order_modes == expect, s.name
        seen.add(d.first_order_modes)
        if d.first_order_modes:
            # the same flex space (modes orthogonal to the rigid motions, all joints)
            assert _principal_cos(d.modes_full, sp_.modes_full).min() > 1 - 1e-8, s.name
        assert sp_.gap_ratio > 1e6 and d.gap_ratio > 1e6
    assert len(seen) >= 4            # 0, 1, 4, 6 and the diagonals-only Miura's count


def test_auto_uses_sparse_for_large_frameworks():
    m = g.miura(16, 16, H=0.4)  # 289 + 256 joints = 1635 columns
    old = r.DENSE_MAX_COLUMNS
    try:
        r.DENSE_MAX_COLUMNS = 1000
        rep = r.first_order_analysis(m)
    finally:
        r.DENSE_MAX_COLUMNS = old
    assert rep.method == "sparse" and rep.first_order_modes == 1 and rep.stresses is None
    with pytest.raises(OrigamiError, match="self-stress basis"):
        r.stress_test_second_order(rep)


def test_summary_is_json_ready():
    import json
    rep = r.first_order_analysis(g.square_tube())
    d = rep.summary()
    json.dumps(d)
    assert d["first_order_modes"] == 1 and d["trivial"] == 6


def test_independent_check_of_the_solvers_shaky_snub():
    """Cross-check (docs/method.md §14.9): the two-step solve of the flipped snub dodecahedron
    gives a shaky polyhedron — exactly one first-order mode by the bar-joint model, with the
    flipped edges now reflex — that is not flexible (blocked at second order)."""
    design = pytest.importorskip("freecad_origami.core.design")
    solver = pytest.importorskip("freecad_origami.core.solver")
    s = g.snub_dodecahedron()
    res = solver.initial_solution(design.DesignState(s))
    assert res.success, res.message
    shaky = s.with_vertices(res.state.X)
    assert (shaky.fold_angles[s.assignment == "V"] > 0).all()
    assert (shaky.fold_angles[s.assignment == "M"] < 0).all()
    rep = r.first_order_analysis(shaky)
    assert rep.first_order_modes == 1 and rep.gap_ratio > 1e6
    assert rep.self_stresses == 61  # one more than the convex snub's 60
    so = r.stress_test_second_order(rep)
    assert so.verdict in ("second-order rigid", "prestress stable")


@pytest.mark.parametrize("cap", ["mountain", "alternate"])
def test_independent_check_of_the_solvers_shaky_tower(cap):
    """Fig. 7: the tower solved with its intermediate rings developable is shaky (one
    first-order mode by the bar-joint model, not the collapsed many-mode state), and blocked
    at second order; with cap='mountain' the apexes come out flat, with 'alternate' they keep
    an angle defect."""
    design = pytest.importorskip("freecad_origami.core.design")
    solver = pytest.importorskip("freecad_origami.core.solver")
    s = g.tower(n=6, levels=3, cap=cap)
    dev = g.tower_side_vertices(s)
    res = solver.initial_solution(design.DesignState(s, developable=list(dev)))
    assert res.success, res.message
    shaky = s.with_vertices(res.state.X)
    assert np.abs(shaky.angle_defects[dev]).max() < 1e-9
    assert np.linalg.svd(shaky.vertices - shaky.vertices.mean(axis=0), compute_uv=False).min() > 1
    rep = r.first_order_analysis(shaky)
    assert rep.first_order_modes == 1 and rep.gap_ratio > 1e6
    assert r.stress_test_second_order(rep).verdict in ("second-order rigid", "prestress stable")
    apex_defect = np.abs(shaky.angle_defects[s.metadata["apex_vertices"]]).max()
    if cap == "mountain":
        assert apex_defect < 1e-2  # nearly flat (the apex sits in the hull of its ring)
    else:
        assert apex_defect > 0.1
