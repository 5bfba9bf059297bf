"""Rigid folding simulation: Miura-ori from flat to flat-folded, drivers, frames, checks."""
import json
import math

import numpy as np
import pytest

from freecad_origami.core import generators as G
from freecad_origami.core.folding import (
    RigidPanelModel, panel_distance_error, panels_interpenetrate, simulate_folding)
from freecad_origami.core.surface import Surface
from freecad_origami.errors import OrigamiError

GAMMA = math.radians(60.0)


def _straight_zigzag(surf):
    fl = set(surf.foldlines.tolist())
    st = [e for e in surf.metadata["straight_edges"] if e in fl]
    zz = [e for e in surf.metadata["zigzag_edges"] if e in fl]
    return np.array(st), np.array(zz)


def _check_miura_frames(surf, res, reference):
    st, zz = _straight_zigzag(surf)
    worst_cong, worst_rel = 0.0, 0.0
    for X, a in zip(res.frames, res.fold_angles):
        # panels congruent to the crease pattern: all pairwise distances within each panel
        worst_cong = max(worst_cong, panel_distance_error(surf, X, reference))
        rs = np.radians(np.abs(a[st]))
        rz = np.radians(np.abs(a[zz]))
        assert np.ptp(rs) < 1e-8 and np.ptp(rz) < 1e-8
        worst_rel = max(worst_rel, float(np.max(np.abs(
            np.tan(rs / 2) - math.cos(GAMMA) * np.tan(rz / 2)))))
    return worst_cong, worst_rel


@pytest.mark.parametrize("n", [4, 5])
def test_miura_folds_from_flat_to_flat_folded(n):
    surf = G.miura(n, n, gamma=GAMMA)
    assert surf.is_flat
    res = simulate_folding(surf, frames=20)
    assert res.success and res.stopped_because == "flat-folded"
    assert len(res.frames) == 21
    cong, rel = _check_miura_frames(surf, res, surf.vertices)
    assert cong < 1e-10
    assert rel < 1e-8
    # reached nearly flat-folded
    assert np.max(np.abs(res.fold_angles[-1])) > 179.0
    # the branch follows the M/V assignment: signs match at every frame after the start
    fl = surf.foldlines
    want = np.where(surf.assignment[fl] == "V", 1.0, -1.0)
    for a in res.fold_angles[1:]:
        assert np.all(np.sign(a[fl]) == want)
    # quadratic convergence: 1–4 corrector iterations per step
    assert max(res.newton_iterations) <= 4
    assert max(res.residuals) < 1e-11 * surf.scale


def test_miura_from_nearly_flat_with_target_and_frames():
    surf = G.miura(4, 4, gamma=GAMMA, H=0.05)
    ref = G.miura(4, 4, gamma=GAMMA).vertices
    res = simulate_folding(surf, to_degrees=150.0, frames=10, reference=ref)
    assert res.stopped_because == "target" and res.success
    assert len(res.frames) == 11
    d = res.driver
    assert abs(res.fold_angles[-1][d] - 150.0) < 1e-9
    steps = np.diff([a[d] for a in res.fold_angles])
    assert np.allclose(steps, steps[0], rtol=1e-9)       # evenly spaced frames
    cong, rel = _check_miura_frames(surf, res, ref)
    assert cong < 1e-10 and rel < 1e-8
    # the final state matches the analytic Miura with the same zigzag angle
    st, zz = _straight_zigzag(surf)
    rz = math.radians(abs(res.fold_angles[-1][zz[0]]))
    rs_expected = 2 * math.atan(math.cos(GAMMA) * math.tan(rz / 2))
    assert abs(math.radians(abs(res.fold_angles[-1][st[0]])) - rs_expected) < 1e-9


def test_chosen_driver_and_unfolding():
    surf = G.miura(3, 3, H=0.5)
    st, zz = _straight_zigzag(surf)
    u, v = surf.edges[st[0]]
    start = math.degrees(surf.fold_angles[st[0]])
    target = start / 2.0
    res = simulate_folding(surf, driver=(int(u), int(v)), to_degrees=target, frames=4)
    assert res.driver == st[0]
    assert res.stopped_because == "target"
    assert abs(res.fold_angles[-1][st[0]] - target) < 1e-9
    cong, rel = _check_miura_frames(surf, res, surf.vertices)
    assert cong < 1e-10 and rel < 1e-8


def test_fold_frames_export():
    surf = G.miura(3, 3, H=0.3)
    res = simulate_folding(surf, to_degrees=120.0, frames=3)
    from freecad_origami.io.fold import folding_frames
    ff = folding_frames(res)
    assert len(ff) == 4
    for f, X, a in zip(ff, res.frames, res.fold_angles):
        assert np.allclose(f["vertices_coords"], X)
        assert len(f["edges_foldAngle"]) == len(surf.edges)
        assert np.allclose(f["edges_foldAngle"], a)
    json.dumps(ff, allow_nan=False)
    json.dumps(res.to_dict(), allow_nan=False)
    # frames as surfaces: fold angles agree with the Surface's own (Newell) computation
    last = res.surfaces()[-1]
    assert np.allclose(np.degrees(last.fold_angles), res.fold_angles[-1], atol=1e-8)


def test_square_tube_is_a_four_bar():
    surf = G.square_tube()
    res = simulate_folding(surf, frames=8)
    assert res.success
    fl = surf.foldlines
    for a in res.fold_angles:
        r = a[fl]
        # opposite hinges equal, neighbours sum to the square's exterior angles
        assert abs(r[0] - r[2]) < 1e-8 and abs(r[1] - r[3]) < 1e-8
        assert abs(abs(r[0]) + abs(r[1]) - 180.0) < 1e-8
    assert panel_distance_error(surf, res.frames[-1]) < 1e-10


def test_flat_generic_grid_cannot_fold():
    surf = G.quad_grid(4, 4, jitter=0.2, seed=2)
    with pytest.warns(Warning):
        res = simulate_folding(surf, frames=5)
    assert not res.success and res.stopped_because == "failure"
    assert "second order" in res.message
    assert len(res.frames) == 1


def test_fold_angle_gradient_matches_finite_differences():
    surf = G.miura(2, 2, H=0.4)
    model = RigidPanelModel(surf)
    rng = np.random.default_rng(0)
    X = surf.vertices + 1e-3 * rng.standard_normal(surf.vertices.shape)
    rho = model.fold_angles(X)
    assert np.allclose(model.fold_angles(surf.vertices), surf.fold_angles[surf.foldlines],
                       atol=1e-12)
    h = 1e-6
    for k in range(len(model.foldlines)):
        g = model.fold_angle_gradient(X, k)
        fd = np.zeros_like(g)
        for i in range(len(g)):
            Xp = X.copy().ravel()
            Xp[i] += h
            Xm = X.copy().ravel()
            Xm[i] -= h
            fd[i] = (model.fold_angles(Xp.reshape(-1, 3))[k] -
                     model.fold_angles(Xm.reshape(-1, 3))[k]) / (2 * h)
        assert np.allclose(g, fd, atol=1e-7), k
    # constraint Jacobian too
    J = model.jacobian(X, free_only=False).toarray()
    r0 = model.residual(X)
    i = 7
    Xp = X.copy().ravel()
    Xp[i] += h
    col = (model.residual(Xp.reshape(-1, 3)) - r0) / h
    assert np.allclose(J[:, i], col, atol=1e-5)
    assert np.all(np.isfinite(rho))


def test_interpenetration_check():
    # a strip of three unit panels with both hinges folded by the same angle θ:
    # the end panels meet at θ = 120° and cross beyond
    def strip(theta):
        th = math.radians(theta)
        A0, A1 = np.array([0.0, 0, 0]), np.array([0.0, 1, 0])
        B0, B1 = np.array([1.0, 0, 0]), np.array([1.0, 1, 0])
        d_left = np.array([-math.cos(th), 0, math.sin(th)])
        d_right = np.array([math.cos(th), 0, math.sin(th)])
        X = np.array([A0 + d_left, A1 + d_left, A0, A1, B0, B1, B0 + d_right, B1 + d_right])
        P = [[0, 2, 3, 1], [2, 4, 5, 3], [4, 6, 7, 5]]
        return Surface(X, P)
    assert panels_interpenetrate(strip(100.0), strip(100.0).vertices) is None
    s = strip(150.0)
    hit = panels_interpenetrate(s, s.vertices)
    assert hit is not None and set(hit) == {0, 2}


def test_bad_driver_raises():
    surf = G.miura(2, 2, H=0.3)
    b = int(surf.boundary_edges[0])
    with pytest.raises(OrigamiError, match="not a foldline"):
        simulate_folding(surf, driver=b)


def test_unfolding_to_flat_lands_on_the_flat_state(recwarn):
    """Folding a folded Miura back to 0: the flat end state has more first-order modes than
    the motion (every flat state is a bifurcation point). Before: 'bifurcation', success
    False, and the end frame 0.0145° off flat on a neighbouring branch. Now the motion lands
    on the flat state (every fold 0 to round-off, measured by Surface.fold_angles from the panels' normals,
    not by the model's hinge angles) and
    reports it as 'flat', a success; the rank change is confirmed by the bar-and-joint
    analysis (core.rigidity), not by the simulation's own count."""
    from freecad_origami.core.rigidity import first_order_analysis
    surf = G.miura(3, 3, H=0.5)
    res = simulate_folding(surf, to_degrees=0.0, frames=5)
    assert res.stopped_because == "flat" and res.success, res.message
    assert not [w for w in recwarn if "rank change" in str(w.message)]
    assert "flat state" in res.message
    end = res.frames[-1]
    assert np.max(np.abs(surf.with_vertices(end).fold_angles)) < 1e-9
    assert np.max(np.abs(surf.with_vertices(res.frames[0]).fold_angles)) > 0.5   # folded start
    assert panel_distance_error(surf, end) < 1e-10
    before, last = (first_order_analysis(surf.with_vertices(X)).first_order_modes
                    for X in res.frames[-2:])
    assert last > before
    assert res.modes_at_ends is not None and res.modes_at_ends[1] > res.modes_at_ends[0]


def test_generalised_miura_folded_back_lands_exactly_flat(recwarn):
    """Session 7's case: a generalised Miura folded to 120°, then back to 0: the last frame
    was 0.0145° short of flat (the driver's corrector stopped on a branch next to it)."""
    from freecad_origami.core.patterns import make_pattern
    s = make_pattern("generalized-miura")
    folded = s.with_vertices(simulate_folding(s, to_degrees=120.0, frames=6).frames[-1])
    res = simulate_folding(folded, to_degrees=0.0, frames=6)
    assert res.stopped_because == "flat" and res.success and len(res.frames) == 7
    assert np.max(np.abs(folded.with_vertices(res.frames[-1]).fold_angles)) < 1e-9
    assert np.max(np.abs(folded.with_vertices(res.frames[0]).fold_angles)) > math.radians(100.0)
    assert res.residuals[-1] < 1e-10


def test_the_flat_landing_needs_an_end_next_to_flat(monkeypatch, recwarn):
    """The landing is only for an end whose folds are all within FOLD_FLAT_END_DEG of 0: with
    a limit no end meets, the flat end is a rank change found by the motion (the old stop)."""
    from freecad_origami import tolerances as T
    monkeypatch.setattr(T, "FOLD_FLAT_END_DEG", 0.0)
    res = simulate_folding(G.miura(3, 3, H=0.5), to_degrees=0.0, frames=5)
    assert res.stopped_because == "bifurcation" and not res.success


def test_a_rank_change_before_the_flat_end_still_stops(monkeypatch, recwarn):
    """A rank change at a frame before the last one stops the motion even when the target
    is the flat state (the counts are made to change at the third frame)."""
    from freecad_origami.core import folding as F
    real, calls = F._nullity, []

    def counted(model, X, rel=None):
        calls.append(1)
        return real(model, X) + (1 if len(calls) >= 3 else 0)

    monkeypatch.setattr(F, "_nullity", counted)
    res = simulate_folding(G.miura(3, 3, H=0.5), to_degrees=0.0, frames=5)
    assert res.stopped_because == "bifurcation" and not res.success
    assert len(res.frames) == 4


def test_a_folded_start_keeps_its_side(recwarn):
    """Asked for +150° (or +30°) from a folded Miura whose driver is a mountain (given: by
    default a tied valley would drive), the old code
    unfolded through the flat state and folded on to the M/V mirror image, silently. Now
    a folded start follows the same rule as a flat one: the driver's own side, the number's
    magnitude, a warning; every crease keeps its sign (measured by Surface.fold_angles)."""
    surf = G.miura(3, 3, H=0.5)
    d = simulate_folding(surf, frames=1).driver
    side = math.copysign(1.0, float(surf.fold_angles[d]))
    for want in (150.0, 30.0):
        res = simulate_folding(surf, to_degrees=-side * want, frames=4, driver=d)
        assert res.success and res.driver == d and not res.mirrored
        assert abs(res.fold_angles[-1][d] - side * want) < 1e-9
        assert any("would fold the mirror image" in w for w in res.warnings)
        fl = surf.foldlines
        start = np.sign(surf.fold_angles[fl])
        for X in res.frames:
            assert np.array_equal(np.sign(surf.with_vertices(X).fold_angles[fl]), start)
    # mirror=True is the way through the flat state to the mirror image
    mir = simulate_folding(surf, to_degrees=-side * 150.0, frames=4, mirror=True,
                           check_rank=False, driver=d)
    assert abs(mir.fold_angles[-1][d] + side * 150.0) < 1e-9


def test_given_branch_is_used_as_is():
    from freecad_origami.core.analysis import flat_branches
    surf = G.miura(3, 3)
    signs = np.where(surf.assignment[surf.foldlines] == "V", 1.0, -1.0)
    br = flat_branches(surf, guide=signs).branches[0]
    res = simulate_folding(surf, branch=br, to_degrees=None, frames=4)
    assert res.success
    fl = surf.foldlines
    assert np.all(np.sign(res.fold_angles[-1][fl]) == np.sign(br.rates))


def _degree4(alpha, beta):
    """A flat degree-4 vertex with sectors α, β, π−α, π−β counter-clockwise from crease 1
    (flat-foldable: Kawasaki holds)."""
    th = np.array([0.0, alpha, alpha + beta, math.pi + beta])
    R = np.column_stack([np.cos(th), np.sin(th), np.zeros(4)])
    mid = np.array([th[k] + ((th[(k + 1) % 4] - th[k]) % (2 * math.pi)) / 2 for k in range(4)])
    Cn = 1.4 * np.column_stack([np.cos(mid), np.sin(mid), np.zeros(4)])
    X = np.vstack([[0, 0, 0], R, Cn])
    P = [[0, 1 + k, 5 + k, 1 + (k + 1) % 4] for k in range(4)]
    s = Surface(X, P)
    creases = [s.edge_index(0, 1 + k) for k in range(4)]
    return s, creases


@pytest.mark.parametrize("alpha,beta", [(math.radians(70), math.radians(50)),
                                        (math.radians(100), math.radians(35))])
def test_degree4_flat_foldable_vertex_modes(alpha, beta):
    """docs/method.md §11.1: the two rigid folding modes of a flat-foldable degree-4 vertex, with
    tan-ratios that stay constant along the whole motion."""
    from freecad_origami.core.analysis import flat_branches
    s, cr = _degree4(alpha, beta)
    pos = [int(np.flatnonzero(s.foldlines == e)[0]) for e in cr]
    out = flat_branches(s)
    assert len(out.branches) == 2
    kA = -math.cos((alpha + beta) / 2) / math.cos((alpha - beta) / 2)
    kB = math.sin((alpha + beta) / 2) / math.sin((alpha - beta) / 2)
    seen = set()
    for b in out.branches:
        r = b.rates[pos]
        if abs(r[0] - r[2]) < 1e-8:        # mode A: ρ1 = ρ3, ρ4 = −ρ2
            assert abs(r[3] + r[1]) < 1e-8 and abs(r[1] / r[0] - kA) < 1e-8
            seen.add("A")
        else:                               # mode B: ρ3 = −ρ1, ρ4 = ρ2
            assert abs(r[2] + r[0]) < 1e-8 and abs(r[3] - r[1]) < 1e-8
            assert abs(r[1] / r[0] - kB) < 1e-8
            seen.add("B")
        # fold along this branch: the tan ratio stays constant
        res = simulate_folding(s, branch=b, driver=cr[int(np.argmax(np.abs(r)))],
                               to_degrees=None, frames=8)
        assert res.success
        k = kA if abs(r[0] - r[2]) < 1e-8 else kB
        for a in res.fold_angles[1:]:
            rho = np.radians(a[cr])
            assert abs(math.tan(rho[1] / 2) / math.tan(rho[0] / 2) - k) < 1e-8
        assert panel_distance_error(s, res.frames[-1]) < 1e-10
    assert seen == {"A", "B"}


def test_eggbox_invariant_along_motion():
    """docs/method.md §11.1: for the eggbox vertex tan(ρ1/2)·tan(ρ2/2) is constant."""
    surf = G.eggbox(4, 4)
    res = simulate_folding(surf, to_degrees=None, frames=6)
    assert len(res.frames) > 3
    v = int(surf.interior_vertices[0])
    nb = [e for e in range(len(surf.edges)) if v in surf.edges[e]]
    # the two crease directions at v: x-parallel and y-parallel edges
    X0 = surf.vertices
    ex = [e for e in nb if abs(X0[surf.edges[e][0], 1] - X0[surf.edges[e][1], 1]) < 1e-12][0]
    ey = [e for e in nb if abs(X0[surf.edges[e][0], 0] - X0[surf.edges[e][1], 0]) < 1e-12][0]
    vals = [math.tan(math.radians(a[ex]) / 2) * math.tan(math.radians(a[ey]) / 2)
            for a in res.fold_angles]
    assert np.ptp(vals) < 1e-8 * max(1.0, abs(vals[0]))
    assert abs(res.fold_angles[-1][ex] - res.fold_angles[0][ex]) > 5.0   # it moved


def test_interpenetration_of_panels_sharing_only_a_vertex():
    # two triangles meeting at vertex 0; the second one is rotated so that it cuts through
    # the first (the surface is valid: a fan of two panels with a gap between them)
    X0 = np.array([[0, 0, 0], [2, -1, 0], [2, 1, 0], [1.5, 0.5, -1], [1.5, -0.5, 1.0]], float)
    s = Surface(X0, [[0, 1, 2], [0, 3, 4]], validate=False)
    hit = panels_interpenetrate(s, X0)
    assert hit == (0, 1) or hit == (1, 0)
    # moved apart (second triangle lifted above the first): no crossing
    X1 = X0.copy()
    X1[3, 2], X1[4, 2] = 0.5, 1.5
    assert panels_interpenetrate(s, X1) is None


def _disagreeing_creases(surf, res):
    """Creases (over all frames after the start) whose angle sign contradicts the letter."""
    a = surf.assignment
    sign = np.where(a == "V", 1.0, np.where(a == "M", -1.0, 0.0))
    bad = 0
    for ang in res.fold_angles[1:]:
        bad += int(np.count_nonzero((sign != 0) & (np.sign(ang) != sign)))
    return bad


def test_target_of_the_wrong_sign_follows_the_assignment():
    """Issue 11 item 1: asked for +150° on a driver whose branch goes negative, the old code
    folded the M/V mirror image (every crease against its letter); now the motion follows
    the assignment and says so, and mirror=True is the only way to the mirror image."""
    surf = G.miura(4, 4, gamma=GAMMA)
    first = simulate_folding(surf, to_degrees=150.0, frames=4, check_rank=False)
    k = first.driver
    # the side the assignment sends the driver to
    side = 1.0 if surf.assignment[k] == "V" else -1.0
    res = simulate_folding(surf, to_degrees=-side * 150.0, frames=4, check_rank=False)
    assert res.success and not res.mirrored
    assert _disagreeing_creases(surf, res) == 0
    assert abs(res.fold_angles[-1][res.driver] - side * 150.0) < 1e-6
    assert any("mirror" in w for w in res.warnings)
    mir = simulate_folding(surf, to_degrees=-side * 150.0, frames=4, check_rank=False,
                           mirror=True)
    assert mir.mirrored
    n_creases = int(np.count_nonzero(np.isin(surf.assignment, ("M", "V"))))
    assert _disagreeing_creases(surf, mir) == 4 * n_creases
    # its FOLD frames carry the swapped letters of their own geometry
    from freecad_origami.io.fold import write_fold
    from freecad_origami.io.check import check
    d = write_fold(surf, frames=mir.surfaces()[1:])
    assert "mirror image" in d["file_frames"][0]["frame_description"]
    assert check(d).ok, check(d).text()
