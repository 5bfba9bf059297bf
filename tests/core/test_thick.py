"""Thick panels (tapered / offset), polyhedra, clearance and the interference check."""
import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from freecad_origami.core.surface import Surface
from freecad_origami.errors import OrigamiError
from freecad_origami.fabrication.polyhedron import (
    Polyhedron, polyhedron_from_halfspaces, convex_clearance, convex_hull_polyhedron)
from freecad_origami.fabrication.thick import thick_panels, interference, fold_ranges
from freecad_origami.fabrication.hinges import (
    knuckle_hinges, membrane_hinges, prism, tube, box)


# ----------------------------------------------------------------- helpers
def miura_vertices(nx=3, ny=3, a=1.0, b=1.0, gamma=np.radians(60.0), H=0.5):
    """Miura-ori of docs/method.md §11.2 (independent of the generators module)."""
    L = np.sqrt(a * a - H * H)
    S = a * b * np.cos(gamma) / L
    W = np.sqrt(b * b - S * S)
    X = np.array([[i * L + (j % 2) * S, j * W, (i % 2) * H]
                  for j in range(ny + 1) for i in range(nx + 1)], dtype=float)
    vid = lambda i, j: j * (nx + 1) + i
    P = [[vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]
         for j in range(ny) for i in range(nx)]
    return X, P


def miura_motion(H_values, nx=3, ny=3):
    X, P = miura_vertices(nx, ny, H=0.5)
    base = Surface(X, P, name="miura")
    return base, [base.with_vertices(miura_vertices(nx, ny, H=h)[0]) for h in H_values]


def sheet_2x2():
    X = np.array([[i, j, 0.0] for j in range(3) for i in range(3)])
    P = [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]]
    return Surface(X, P, name="sheet")


def single_crease(rho_deg, w=1.0, L=2.0):
    """Two w × L rectangles joined along the y axis, folded by rho (valley +)."""
    r = np.radians(rho_deg)
    c, s = np.cos(r / 2), np.sin(r / 2)
    # panel A on x < 0 rotated up by r/2, panel B on x > 0 rotated up by r/2 → fold r
    X = np.array([[-w * c, 0, w * s], [0, 0, 0], [w * c, 0, w * s],
                  [-w * c, L, w * s], [0, L, 0], [w * c, L, w * s]])
    P = [[0, 1, 4, 3], [1, 2, 5, 4]]
    return Surface(X, P)


def halfspaces(poly):
    n = poly.face_normals
    c = np.array([n[i] @ poly.vertices[f[0]] for i, f in enumerate(poly.faces)])
    return n, c


def lp_depth(A, B):
    """Independent check (linprog): the largest s with N x + s ≤ c for the unit-normal
    half-spaces of both solids. s > 0: a ball of radius s fits in both (they
    interpenetrate); s ≈ 0: they touch; s < 0: they have no common point."""
    na, ca = halfspaces(A)
    nb, cb = halfspaces(B)
    N = np.vstack([na, nb])
    c = np.r_[ca, cb]
    Aub = np.column_stack([N, np.ones(len(N))])
    res = linprog([0, 0, 0, -1], A_ub=Aub, b_ub=c, bounds=[(None, None)] * 3 + [(None, 1)])
    if res.status == 2:
        return -np.inf
    assert res.status == 0
    return -res.fun


# ------------------------------------------------------------ polyhedron
def test_box_polyhedron_volume_and_checks():
    N = np.vstack([np.eye(3), -np.eye(3)])
    P = polyhedron_from_halfspaces(N, [1, 2, 3, 0, 0, 0], name="box")
    assert P.check() == []
    assert len(P.faces) == 6 and len(P.vertices) == 8
    assert P.volume == pytest.approx(6.0, rel=1e-12)
    assert P.is_convex
    # an open box and an inside-out face are reported
    open_box = Polyhedron(P.vertices, P.faces[:-1])
    assert any("open" in p for p in open_box.check())
    flipped = Polyhedron(P.vertices, [P.faces[0][::-1]] + list(P.faces[1:]))
    assert flipped.check()
    warped = P.vertices.copy()
    warped[0] += [0, 0, 0.01] if abs(warped[0, 2]) < 1e-12 else [0, 0, -0.01]
    assert any("planar" in p for p in Polyhedron(warped, P.faces).check())
    with pytest.raises(OrigamiError):
        polyhedron_from_halfspaces(N, [1, 2, 3, -2, 0, 0])      # empty


def test_hull_polyhedron_matches_scipy_volume():
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(1)
    pts = rng.random((40, 3))
    P = convex_hull_polyhedron(pts)
    assert P.check() == []
    assert P.volume == pytest.approx(ConvexHull(pts).volume, rel=1e-9)


def test_convex_clearance_exact_cases():
    N = np.vstack([np.eye(3), -np.eye(3)])
    A = polyhedron_from_halfspaces(N, [1, 1, 1, 0, 0, 0])
    # overlap by 0.2 along x: penetration depth 0.2
    assert convex_clearance(A, A.transformed(t=[0.8, 0.3, 0.1]))[0] == pytest.approx(-0.2)
    # face contact: 0; face–face gap 0.5
    assert abs(convex_clearance(A, A.transformed(t=[1, 0, 0]))[0]) < 1e-12
    assert convex_clearance(A, A.transformed(t=[1.5, 0, 0]))[0] == pytest.approx(0.5)
    # vertex–vertex: Euclidean distance sqrt(3)
    assert convex_clearance(A, A.transformed(t=[2, 2, 2]))[0] == pytest.approx(np.sqrt(3))
    # edge–edge: a box rotated 45° about x, its lowest edge 0.3 above A's top edge line
    c = np.cos(np.pi / 4)
    R = np.array([[1, 0, 0], [0, c, -c], [0, c, c]])
    B = A.transformed(t=-0.5 * np.ones(3)).transformed(R=R)
    zmin = B.vertices[:, 2].min()
    B = B.transformed(t=[0.5, 0.5, 1.3 - zmin])
    # lowest edge of B is along x at z = 1.3 over y = 0.5: distance to A's top face 0.3
    assert convex_clearance(A, B)[0] == pytest.approx(0.3, abs=1e-12)


# ------------------------------------------------------------ flat sheet
def test_flat_sheet_untrimmed_slabs():
    s = sheet_2x2()
    t = 0.1
    tp = thick_panels(s, t)
    assert len(tp.solids) == 4 and tp.check() == []
    np.testing.assert_allclose(tp.volumes, 2 * t, rtol=1e-12)      # 1 × 1 × 2t, no trim
    assert np.all(tp.bevel == 0)


@pytest.mark.parametrize("rho,gap,kerf", [(90.0, 0.0, 0.0), (60.0, 0.02, 0.0),
                                          (120.0, 0.02, 0.01)])
def test_flat_sheet_trimmed_volume_analytic(rho, gap, kerf):
    """Unknown fold direction: both sides bevelled. At height h the remaining square of a
    panel is (c − h k)² with k = tan(ρ/2), c = 1 − kerf − gap/2 (two crease edges, two
    boundary edges), so V = 2 ∫₀ᵗ (c − h k)² dh."""
    s = sheet_2x2()
    t = 0.1
    tp = thick_panels(s, t, rho_max=rho, hinge_gap=gap, kerf=kerf)
    assert tp.check() == []
    k = np.tan(np.radians(rho) / 2)
    c = 1 - kerf - gap / 2
    V = 2 * (c * c * t - c * k * t * t + k * k * t ** 3 / 3)
    np.testing.assert_allclose(tp.volumes, V, rtol=1e-10)
    # each panel: 8 corners at ±t, ±0 (mid-plane) … exactly convex and closed
    assert all(sol.is_convex for sol in tp.solids)


def test_one_sided_slabs():
    s = sheet_2x2()
    t = 0.1
    for side in ("top", "bottom"):
        tp = thick_panels(s, t, side=side, rho_max=90)
        k = 1.0
        np.testing.assert_allclose(tp.volumes, t - k * t * t + k * k * t ** 3 / 3, rtol=1e-10)
        z = np.concatenate([sol.vertices[:, 2] for sol in tp.solids])
        if side == "top":
            assert z.min() == pytest.approx(0, abs=1e-12) and z.max() == pytest.approx(t)
        else:
            assert z.max() == pytest.approx(0, abs=1e-12) and z.min() == pytest.approx(-t)


# ------------------------------------------------------------ single crease
@pytest.mark.parametrize("rho", [100.0, -100.0])
def test_single_crease_trim_on_the_fold_side(rho):
    w, L, t, gap = 1.0, 2.0, 0.1, 0.02
    s = single_crease(rho, w, L)
    assert np.degrees(s.fold_angles[s.foldlines][0]) == pytest.approx(rho)
    tp = thick_panels(s, t, hinge_gap=gap)
    assert tp.check() == []
    d = t * np.tan(np.radians(abs(rho)) / 2)
    V = L * ((w - gap / 2) * 2 * t - 0.5 * t * d)
    np.testing.assert_allclose(tp.volumes, V, rtol=1e-10)
    # the inset face is on the valley (normal) side for a valley fold, the other for mountain
    hinge = s.vertices[1]
    for f, sol in enumerate(tp.solids):
        n = s.panel_normals[f]
        h = (sol.vertices - hinge) @ n
        rel = sol.vertices - hinge
        rel[:, 1] = 0.0                                   # drop the component along the hinge
        dist = np.sqrt(np.maximum(np.einsum("ij,ij->i", rel, rel) - h * h, 0))
        near_top = dist[np.isclose(h, t)].min()
        near_bot = dist[np.isclose(h, -t)].min()
        trimmed, plain = (near_top, near_bot) if rho > 0 else (near_bot, near_top)
        assert trimmed == pytest.approx(gap / 2 + d, abs=1e-12)
        assert plain == pytest.approx(gap / 2, abs=1e-12)


def test_fold_ranges_from_frames_and_surface():
    base, frames = miura_motion(np.linspace(0, 0.8, 5))
    r = fold_ranges(base, frames)
    last = frames[-1].fold_angles[base.foldlines]
    np.testing.assert_allclose(r[:, 0], np.maximum(last, 0), atol=1e-12)
    np.testing.assert_allclose(r[:, 1], np.maximum(-last, 0), atol=1e-12)
    np.testing.assert_allclose(fold_ranges(frames[-1]), r, atol=1e-12)


def test_rho_180_raises_for_tapered_and_offset_allows_it():
    from freecad_origami.errors import FoldRangeError
    s = single_crease(179.0)
    with pytest.raises(FoldRangeError, match="offset") as ei:
        thick_panels(s, 0.1, rho_max=180.0)
    # typed, so callers fall back by type and value rather than by the message's text
    assert ei.value.max_fold_degrees == 180.0
    tp = thick_panels(s, 0.1, method="offset", rho_max=180.0)
    # a valley crease, material put on the mountain side of both panels: no trim needed
    assert np.all(tp.bevel == 0) and tp.check() == []
    np.testing.assert_allclose(tp.volumes, 2.0 * 0.1, rtol=1e-12)
    frames = [single_crease(a) for a in (0.0, 60.0, 120.0, 179.0)]
    rep = interference(frames, lambda q: thick_panels(q, 0.1, method="offset",
                                                      rho_max=180.0, frames=frames))
    assert rep.ok and rep.min_clearance > -rep.tolerance
    # without the motion the flat frame does not tell the fold direction: both sides
    # would need a 90° bevel, which is refused
    with pytest.raises(FoldRangeError, match="180"):
        thick_panels(frames[0], 0.1, method="offset", rho_max=180.0)
    # the same material with the tapered double-sided slab and no trim interferes
    rep = interference(frames, lambda q: thick_panels(q, 0.1, rho_max=0.0))
    assert not rep.ok and rep.frame >= 1


def test_per_foldline_rho_and_errors():
    s = sheet_2x2()
    n = len(s.foldlines)
    rho = np.linspace(10, 40, n)
    tp = thick_panels(s, 0.05, rho_max=rho)
    assert tp.check() == []
    # flat sheet, unknown direction: both sides of foldline k bevelled by rho_k / 2
    pos = {int(e): k for k, e in enumerate(s.foldlines)}
    for h, e in enumerate(s.halfedge_edge):
        want = np.radians(rho[pos[int(e)]]) / 2 if int(e) in pos else 0.0
        np.testing.assert_allclose(tp.bevel[h], [want, want], atol=1e-15)
    with pytest.raises(OrigamiError):
        thick_panels(s, 0.05, rho_max=np.ones(n + 1))
    with pytest.raises(OrigamiError):
        thick_panels(s, -1.0)
    with pytest.raises(OrigamiError, match="no material"):
        thick_panels(s, 0.05, kerf=1.2)           # kerf larger than the panels


def test_nonconvex_panel_pieces():
    X = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2], [3, 0], [3, 1]], float)
    P = [[0, 1, 2, 3, 4, 5], [1, 6, 7, 2]]
    s = Surface(X, P)
    tp = thick_panels(s, 0.1)
    assert len(tp.panel_solids[0]) >= 2 and len(tp.panel_solids[1]) == 1
    assert tp.check() == [] and all(sol.is_convex for sol in tp.solids)
    np.testing.assert_allclose(tp.volumes, [3 * 0.2, 1 * 0.2], rtol=1e-12)


# ------------------------------------------------------------ Miura motion
def test_miura_folded_solids_valid():
    base, frames = miura_motion([0.0, 0.5])
    vols = []
    for s in frames:
        # the fold directions come from the folded frame for both states
        tp = thick_panels(s, 0.05, rho_max=110.0, frames=frames[1:])
        assert len(tp.solids) == s.n_panels and tp.check() == []
        assert np.all(tp.volumes > 0)
        vols.append(tp.volumes)
    # rigid folding with the same trims: each panel solid is the same body, moved
    np.testing.assert_allclose(vols[1], vols[0], rtol=1e-10)
    # flat state without the motion: fold direction unknown → both sides bevelled → less
    both = thick_panels(frames[0], 0.05, rho_max=110.0).volumes
    assert np.all(both < vols[0] - 1e-6)


@pytest.mark.parametrize("kw", [dict(), dict(side="top"), dict(side="bottom"),
                                dict(method="offset"), dict(hinge_gap=0.01, kerf=0.004)])
def test_miura_motion_no_interference(kw):
    base, frames = miura_motion(np.linspace(0.0, 0.8, 9))
    assert np.degrees(np.abs(frames[-1].fold_angles).max()) > 130
    rep = interference(frames, lambda q: thick_panels(q, 0.1, frames=frames, **kw))
    assert rep.pairs_checked == 9 * 36
    assert rep.ok, rep.interfering[:3]
    assert rep.min_clearance > -rep.tolerance
    if not kw.get("hinge_gap"):
        assert rep.min_clearance < rep.tolerance        # adjacent panels touch at hinges
    else:
        assert rep.min_clearance > 0
    # independent check of the worst adjacent pair at the last state (LP)
    tp = thick_panels(frames[-1], 0.1, frames=frames, **kw)
    for f, g in frames[-1].foldline_panels[:6]:
        assert lp_depth(tp.solids[f], tp.solids[g]) < 1e-9


def test_miura_motion_interferes_without_trim_or_short_range():
    base, frames = miura_motion(np.linspace(0.0, 0.8, 9))
    rep = interference(frames, lambda q: thick_panels(q, 0.1, rho_max=0.0))
    assert not rep.ok and rep.min_clearance < -0.01
    k, f, g, c = rep.interfering[0]
    tp = thick_panels(frames[k], 0.1, rho_max=0.0)
    assert lp_depth(tp.solids[f], tp.solids[g]) > 1e-4     # LP confirms a shared interior
    # trims sized for the first half of the motion only: fails in the second half
    half = frames[:5]
    rep = interference(frames, lambda q: thick_panels(q, 0.1, frames=half))
    assert not rep.ok
    assert min(k for k, *_ in rep.interfering) >= 5
    assert all(c > -rep.tolerance for c in rep.per_frame[:5])


def test_interference_with_vertex_arrays():
    base, frames = miura_motion([0.2, 0.6])
    arrays = [f.vertices for f in frames]
    rep = interference(arrays, lambda q: thick_panels(q, 0.05, rho_max=120), base=base)
    assert rep.ok and len(rep.per_frame) == 2
    with pytest.raises(OrigamiError):
        interference(arrays, lambda q: thick_panels(q, 0.05))


# ------------------------------------------------------------ hinges
def test_hinge_pieces_valid_and_volumes():
    r, rp, n = 0.05, 0.02, 12
    A = lambda rad: 0.5 * n * rad * rad * np.sin(2 * np.pi / n)
    P = prism([0, 0, 0], [0, 0, 2], r, n)
    assert P.check() == [] and P.volume == pytest.approx(2 * A(r))
    T = tube([0, 0, 0], [1, 1, 0], r, rp, n)
    assert T.check() == [] and T.volume == pytest.approx(np.sqrt(2) * (A(r) - A(rp)))
    B = box([0, 0, 0], [0, 1, 0], [1, 0, 0], [0, 0, 2])
    assert B.check() == [] and B.volume == pytest.approx(2)
    base, (s,) = miura_motion([0.5])
    k = knuckle_hinges(s, r, pin_radius=rp, segments=3, sides=n, clearance=0.01)
    assert len(k) == 4 * len(s.foldlines)
    assert all(p.solid.check() == [] for p in k)
    seg = (1.0 - 4 * r - 2 * 0.01) / 3               # crease length 1, margins 2r
    knuck = [p for p in k if p.kind == "knuckle"]
    np.testing.assert_allclose([p.solid.volume for p in knuck], seg * (A(r) - A(rp + 0.005)),
                               rtol=1e-10)
    # knuckles alternate between the two panels of their crease
    e0 = [p for p in knuck if p.foldline == s.foldlines[0]]
    assert [p.panel for p in e0] == [e0[0].panel, e0[1].panel, e0[0].panel]
    assert e0[0].panel != e0[1].panel
    m = membrane_hinges(s, 0.1, 0.01)
    assert len(m) == 2 * len(s.foldlines) and all(p.solid.check() == [] for p in m)
    np.testing.assert_allclose([p.solid.volume for p in m], 0.05 * 1.0 * 0.01, rtol=1e-10)
    flat = membrane_hinges(sheet_2x2(), 0.1, 0.01)
    assert len(flat) == 4 and flat[0].solid.volume == pytest.approx(0.1 * 0.01)


def test_straight_corner_dropped_or_split():
    """A 2 × 1 panel over two unit squares: its bottom side has a straight corner at
    (1, 0) between two creases (a T-junction)."""
    X = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1], [0, -1], [1, -1], [2, -1]], float)
    P = [[0, 1, 2, 3, 4], [5, 6, 1, 0], [6, 7, 2, 1]]
    s = Surface(X, P)
    t = 0.05
    fl = [s.edge_index(0, 1), s.edge_index(1, 2), s.edge_index(1, 6)]
    order = {int(e): k for k, e in enumerate(s.foldlines)}
    rho = np.full(len(s.foldlines), 60.0)
    tp = thick_panels(s, t, rho_max=rho)
    # same planes on both sides of the straight corner: one solid, 5 → 4 corners
    assert len(tp.panel_solids[0]) == 1 and tp.check() == []
    k = np.tan(np.radians(30))
    # top panel: strip of width h·k removed along the bottom side (length 2), both sides
    assert tp.volumes[0] == pytest.approx(2 * (2 * t - 2 * k * t * t / 2), rel=1e-12)
    # different trims on the two sub-edges: the panel is split at the corner
    rho2 = rho.copy()
    rho2[order[fl[1]]] = 120.0
    tp2 = thick_panels(s, t, rho_max=rho2)
    assert len(tp2.panel_solids[0]) == 2 and tp2.check() == []
    k2 = np.tan(np.radians(60))
    lo = 2 * (2 * t - 2 * k2 * t * t / 2)
    hi = 2 * (2 * t - 2 * k * t * t / 2)
    assert lo + 1e-9 < tp2.volumes[0] < hi - 1e-9


def test_sat_sign_agrees_with_lp_on_random_pairs():
    rng = np.random.default_rng(7)
    n_over = n_apart = 0
    for trial in range(60):
        A = convex_hull_polyhedron(rng.normal(size=(12, 3)))
        B = convex_hull_polyhedron(rng.normal(size=(12, 3)) + rng.normal(size=3) * 2.5)
        c, axis = convex_clearance(A, B)
        depth = lp_depth(A, B)
        if depth > 1e-6:
            n_over += 1
            assert c < 0
        elif depth < -1e-6:
            n_apart += 1
            assert c > 0
            # a positive clearance is a lower bound of the distance: vertices of B are at
            # least c beyond A along the returned axis
            pa, pb = A.vertices @ axis, B.vertices @ axis
            assert max(pb.min() - pa.max(), pa.min() - pb.max()) == pytest.approx(c)
            if n_apart <= 8:
                # … and close to the distance: a feasible pair of points (SLSQP on convex
                # weights) gives an upper bound of the distance
                na, nb = len(A.vertices), len(B.vertices)
                gap = lambda w: w[:na] @ A.vertices - w[na:] @ B.vertices
                res = minimize(lambda w: gap(w) @ gap(w),
                               np.r_[np.full(na, 1 / na), np.full(nb, 1 / nb)],
                               bounds=[(0, 1)] * (na + nb), method="SLSQP",
                               constraints=[{"type": "eq", "fun": lambda w: w[:na].sum() - 1},
                                            {"type": "eq", "fun": lambda w: w[na:].sum() - 1}],
                               options={"ftol": 1e-14, "maxiter": 500})
                upper = float(np.linalg.norm(gap(res.x)))
                assert c <= upper + 1e-6
                assert c >= 0.95 * upper
    assert n_over >= 5 and n_apart >= 20 and n_over + n_apart >= 55


def strip3(r1_deg, r2_deg):
    """Three unit squares in a row: crease 1 (x = 0) valley r1, crease 2 (x = 1) mountain
    r2, the middle panel fixed in the xy-plane."""
    r1, r2 = np.radians(r1_deg), np.radians(r2_deg)
    xs = [(-np.cos(r1), np.sin(r1)), (0.0, 0.0), (1.0, 0.0),
          (1 + np.cos(r2), -np.sin(r2))]
    X = np.array([[x, y, z] for y in (0.0, 1.0) for x, z in xs])
    P = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6]]
    return Surface(X, P)


def test_offset_mixed_sides_one_sided_bevel():
    base = strip3(0.0, 0.0)              # orientation from the flat state (normal +z)
    frames = [base.with_vertices(strip3(a, b).vertices)
              for a, b in [(0.0, 0.0), (60.0, 50.0), (120.0, 100.0), (179.0, 150.0)]]
    s = frames[-1]
    r = np.degrees(s.fold_angles[s.foldlines])
    assert sorted(np.round(r, 6)) == [-150.0, 179.0]
    tp = thick_panels(s, 0.1, method="offset", frames=frames)
    # panel 0 (valley only) and panel 1 (valley range > mountain range) below, panel 2 above
    np.testing.assert_allclose(tp.thickness_bottom, [0.1, 0.1, 0.0])
    np.testing.assert_allclose(tp.thickness_top, [0.0, 0.0, 0.1])
    # only panel 1 has material on the mountain side of crease 2: β = 150° − 90° = 60°
    e2 = s.edge_index(2, 6)
    h1 = [h for h in range(len(s.halfedges)) if s.halfedge_edge[h] == e2
          and s.halfedge_panel[h] == 1][0]
    assert np.degrees(tp.bevel[h1, 1]) == pytest.approx(60.0)
    assert np.count_nonzero(tp.bevel) == 1
    assert tp.volumes[1] == pytest.approx(0.1 - 0.5 * 0.1 * 0.1 * np.tan(np.radians(60)))
    rep = interference(frames, lambda q: thick_panels(q, 0.1, method="offset",
                                                      frames=frames))
    assert rep.ok, rep.interfering
    # a bevel smaller than ρ − 90° lets panel 1 hit panel 2 at the last state
    rep = interference(frames, lambda q: thick_panels(q, 0.1, method="offset",
                                                      frames=frames[:3]))
    assert not rep.ok and {(f, g) for _, f, g, _ in rep.interfering} == {(1, 2)}


def test_default_hinge_gap_keeps_panels_apart():
    """Issue 11 item 9: with gap 0 neighbouring panels touch (clearance ~0, FreeCAD's shape
    check reports SelfIntersect on the STEP compound); the product default (None, used by
    export and the demo) keeps them apart."""
    import warnings
    from freecad_origami.core import generators as G
    from freecad_origami.core.folding import simulate_folding
    from freecad_origami.fabrication.thick import DEFAULT_GAP_REL, interference
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        surf = G.miura(3, 3)
        res = simulate_folding(surf, to_degrees=120.0, frames=4, check_rank=False)
    S = res.surfaces()
    t = 0.02 * S[2].scale
    touching = interference(S, lambda X: thick_panels(X, t, frames=S, hinge_gap=0.0))
    apart = interference(S, lambda X: thick_panels(X, t, frames=S, hinge_gap=None))
    assert abs(touching.min_clearance) < 1e-9 * t
    assert apart.min_clearance > 0.1 * DEFAULT_GAP_REL * t
    tp = thick_panels(S[2], t, frames=S, hinge_gap=None)
    assert tp.params["hinge_gap"] == pytest.approx(DEFAULT_GAP_REL * t)


def test_solid_beside_a_bevel_of_89_5_degrees_is_closed():
    """#14: BoxPleatPyramid at --fit 200 --thickness 0.3 --rho-max 179 gave 1,128 open panel
    solids. Panel 65 is this square (3.92 mm, ±0.3 mm) with bevels of 89.5° on three sides:
    the bevel planes are 0.5° from the top and bottom planes, so a corner of one lies within
    the old 10·tol distance test of the other and was put on both faces (an open, non-planar
    solid). Vertices now lie on the planes they were computed from."""
    from freecad_origami.fabrication.polyhedron import polyhedron_from_halfspaces
    k = np.tan(np.radians(89.5))
    x0, x1, z0, z1 = 92.16436580642939, 96.07092774891473, -45.09053820290852, \
        -41.183972045738344
    N = [[0, -1, 0], [0, 1, 0], [0, 0, -1], [0, -k, -1], [1, 0, 0], [1, k, 0], [0, 0, 1],
         [0, k, 1], [-1, 0, 0], [-1, -k, 0], [-1, k, 0]]
    c = [0.3, 0.3, -z0, -z0, -x0, -x0, z1, z1, x1, x1, x1]
    N = np.asarray(N, float) * [-1, 1, 1]            # the panel's x runs the other way
    P = polyhedron_from_halfspaces(N, c, name="panel 65", scale=3.921568553755676)
    assert P.check() == []
    assert P.volume > 0


# ------------------------------------------------ #14: BoxPleatPyramid at ρ_max 179°
def _open_edges(P):
    """Directed edges of a polyhedron's faces without the opposite edge in another face, and
    faces off their plane by more than 1e-9 of the solid's size (counted here, not by
    Polyhedron.check)."""
    X = P.vertices
    directed = [(int(a), int(b)) for f in P.faces for a, b in zip(f, np.roll(f, -1))]
    lonely = len(directed) - sum((b, a) in set(directed) for a, b in directed)
    size = float(np.linalg.norm(np.ptp(X, axis=0)))
    warped = 0
    for f in P.faces:
        Q = X[f] - X[f].mean(axis=0)
        warped += int(np.linalg.svd(Q, compute_uv=False)[-1] > 1e-9 * size)
    return lonely + warped + (len(set(directed)) != len(directed))


def test_box_pleat_pyramid_at_179_degrees_every_step_solid_is_closed(tmp_path):
    """#14: ``export BoxPleatPyramid.fold --fit 200 --thickness 0.3 --rho-max 179 --step``
    built 40 open panel solids (bevels of 89.5° beside 0.3 mm slabs: planes half a degree
    apart, edges of 1e-7 mm), whose plane-triple faces did not agree along an edge (the
    STEP writer's vertex merge hid it; FreeCAD's writer refused them, see the app tier).
    Here the 23 panels around six of those 40 (tests/box_pleat_part.py), through the CLI:
    every solid closed (counted here), and the STEP file read back with cadquery
    (OpenCASCADE): every solid valid, its shells closed, its volume positive."""
    cq = pytest.importorskip("cadquery")
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from box_pleat_part import box_pleat_part
    from freecad_origami import io
    from freecad_origami.cli import main
    got = box_pleat_part()
    if got is None:
        pytest.skip("shared data missing")
    part, centre = got
    src = tmp_path / "part.fold"
    io.write(part, src)
    out = tmp_path / "panels.step"
    assert main(["export", str(src), "--step", str(out), "--thickness", "0.3",
                 "--rho-max", "179"]) == 0
    tp = thick_panels(io.read(src), 0.3, rho_max=179.0, hinge_gap=None)
    # the six panels are those of the file: bevelled at 89.5° on their creases
    for f in centre:
        assert np.degrees(tp.bevel[part.panel_offsets[f]:part.panel_offsets[f + 1]]).max() \
            == pytest.approx(89.5)
    assert [k for k, P in enumerate(tp.solids) if _open_edges(P)] == []
    solids = cq.importers.importStep(str(out)).solids().vals()
    assert len(solids) == len(tp.solids) == part.n_panels == 23
    bad = [k for k, S in enumerate(solids)
           if not (S.isValid() and S.Shells() and all(sh.Closed() for sh in S.Shells())
                   and S.Volume() > 0)]
    assert bad == []
    assert sum(S.Volume() for S in solids) == pytest.approx(tp.total_volume, rel=1e-6)


def test_every_panel_that_cannot_be_made_is_named():
    """A kerf wider than the panels: one error naming the first MAX_NAMED_PANELS panels
    with their reason and how many more (it stopped at the first before)."""
    from freecad_origami.fabrication.thick import MAX_NAMED_PANELS
    X, P = miura_vertices(3, 3)
    s = Surface(X, P, name="miura")
    with pytest.raises(OrigamiError) as exc:
        thick_panels(s, 0.05, kerf=5.0)
    text = str(exc.value)
    assert [f"panel {f}: no material left" in text for f in range(9)] == \
        [True] * MAX_NAMED_PANELS + [False] * (9 - MAX_NAMED_PANELS)
    assert text.endswith(f"and {9 - MAX_NAMED_PANELS} more panel(s)")


def test_clip_halfspaces_matches_qhull_on_random_convex_regions():
    """The clipping builder against scipy's Qhull (HalfspaceIntersection, ConvexHull):
    same volume and vertices for random bounded regions, and a closed valid shell even
    for planes 0.5° apart (the near-flat bevels of #14)."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection
    from freecad_origami.fabrication.polyhedron import clip_halfspaces
    rng = np.random.default_rng(7)
    for trial in range(20):
        N = rng.normal(size=(12, 3))
        N /= np.linalg.norm(N, axis=1)[:, None]
        c = rng.uniform(0.5, 1.5, size=12)
        N = np.vstack([N, np.eye(3), -np.eye(3)])          # bounded: inside the unit box
        c = np.concatenate([c, np.full(6, 1.0)])
        P = clip_halfspaces(N, c, [-3, -3, -3], [3, 3, 3], 1e-12, name=f"trial {trial}")
        assert P.check() == []
        hs = HalfspaceIntersection(np.column_stack([N, -c]), np.zeros(3))
        hull = ConvexHull(hs.intersections)
        assert P.volume == pytest.approx(hull.volume, rel=1e-9)
    # a 4 × 4 × 0.6 slab bevelled at 89.5° on two sides: slivers, still closed
    k = np.tan(np.radians(89.5))
    N = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0],
                  [1, 0, k], [0, 1, -k]], float)
    c = np.array([0.3, 0.3, 2, 2, 2, 2, 2, 2])
    N, c = N / np.linalg.norm(N, axis=1)[:, None], c / np.linalg.norm(N, axis=1)
    P = clip_halfspaces(N, c, [-5, -5, -5], [5, 5, 5], 1e-12)
    assert P.check() == []
    hull = ConvexHull(HalfspaceIntersection(np.column_stack([N, -c]), np.zeros(3))
                      .intersections)
    assert P.volume == pytest.approx(hull.volume, rel=1e-9)
    with pytest.raises(OrigamiError, match="unbounded"):
        clip_halfspaces(N[:5], c[:5], [-5, -5, -5], [5, 5, 5], 1e-12)
    with pytest.raises(OrigamiError, match="empty"):
        clip_halfspaces(np.vstack([N, [[0, 0, 1]]]), np.append(c, -1.0), [-5] * 3, [5] * 3,
                        1e-12)
