"""Constraints of the design problem: analytic sparse Jacobians against central finite
differences, hole closure mode counts (square tube), flat second-order condition (Eq. 10)."""
import numpy as np
import pytest
import scipy.sparse as sp

from freecad_origami.core.surface import Surface
from freecad_origami.core import constraints as cs
from freecad_origami.core.design import DesignState


# ------------------------------------------------------------------ fixtures
def grid_surface(nx, ny, *, tri=False, hole=None, rng=None, zamp=0.0, jitter=0.0):
    """(nx+1)×(ny+1) vertex grid; quads or triangles; optional rectangular hole of cells."""
    rng = np.random.default_rng(0) if rng is None else rng
    idx = lambda i, j: j * (nx + 1) + i
    X = np.array([[i, j, 0.0] for j in range(ny + 1) for i in range(nx + 1)], float)
    X[:, :2] += jitter * rng.uniform(-1, 1, (len(X), 2))
    X[:, 2] += zamp * rng.uniform(-1, 1, len(X))
    panels = []
    for j in range(ny):
        for i in range(nx):
            if hole is not None and hole[0] <= i < hole[1] and hole[2] <= j < hole[3]:
                continue
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            if tri:
                panels += [[a, b, c], [a, c, d]]
            else:
                panels.append([a, b, c, d])
    used = sorted({v for p in panels for v in p})
    remap = {v: k for k, v in enumerate(used)}
    return Surface(X[used], [[remap[v] for v in p] for p in panels])


def square_tube(side=1.0, height=1.0):
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) * side
    X = np.vstack([np.column_stack([sq, np.zeros(4)]), np.column_stack([sq, np.full(4, height)])])
    panels = [[i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i] for i in range(4)]
    return Surface(X, panels)


def degree4_vertex(sectors, r=1.0):
    """Flat degree-4 vertex at the origin: creases at the cumulative sector angles."""
    ang = np.concatenate([[0.0], np.cumsum(sectors)[:-1]])
    X = np.vstack([[0, 0, 0], np.column_stack([r * np.cos(ang), r * np.sin(ang), np.zeros(4)])])
    panels = [[0, 1 + i, 1 + (i + 1) % 4] for i in range(4)]
    return Surface(X, panels)


def fd_check(c, z, h=1e-6):
    J = c.jacobian(z)
    assert sp.issparse(J) and J.shape == (c.n_rows, len(z))
    J = J.toarray()
    Jfd = np.zeros_like(J)
    for j in range(len(z)):
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        Jfd[:, j] = (c.residual(zp) - c.residual(zm)) / (2 * h)
    scale = max(np.abs(Jfd).max(), 1e-300)
    err = np.abs(J - Jfd).max() / scale
    return err, scale


def random_z(surface, rng, wscale=1.0):
    X = surface.vertices.copy()
    X += 0.05 * rng.standard_normal(X.shape)
    W = wscale * rng.uniform(0.5, 1.5, len(surface.foldlines)) * rng.choice([-1, 1],
                                                                        len(surface.foldlines))
    return np.concatenate([X.ravel(), W])


# ------------------------------------------------------------------ FD checks
@pytest.mark.parametrize("seed", [0, 1])
def test_equilibrium_jacobian_fd(seed):
    rng = np.random.default_rng(seed)
    s = grid_surface(4, 3, tri=True, rng=rng, zamp=0.3, jitter=0.2)
    c = cs.Equilibrium(s, rate=0.7)
    assert c.n_rows == 3 * len(s.interior_vertices) > 0
    err, scale = fd_check(c, random_z(s, rng))
    assert scale > 0.1 and err < 1e-6


def test_equilibrium_residual_matches_definition():
    rng = np.random.default_rng(3)
    s = grid_surface(3, 3, rng=rng, zamp=0.2)
    c = cs.Equilibrium(s)
    z = random_z(s, rng)
    X, W = z[:3 * s.n_vertices].reshape(-1, 3), z[3 * s.n_vertices:]
    r = c.residual(z).reshape(-1, 3)
    fv = s.foldline_vertices
    for k, v in enumerate(c.vertices):
        f = np.zeros(3)
        for e, (a, b) in enumerate(fv):
            if a == v:
                f += W[e] * (X[b] - X[a])
            elif b == v:
                f += W[e] * (X[a] - X[b])
        assert np.allclose(r[k], f, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_hole_closure_jacobian_fd(seed):
    rng = np.random.default_rng(seed)
    s = grid_surface(5, 5, hole=(2, 3, 2, 4), rng=rng, zamp=0.3)
    assert len(s.holes) == 1 and len(s.interior_vertices) > 0
    c = cs.HoleClosure(s, rate=1.3, length=0.8, origin=(0.3, -0.2, 0.1))
    assert c.n_rows == 6
    err, scale = fd_check(c, random_z(s, rng))
    assert scale > 0.1 and err < 1e-6


def test_flat_second_order_jacobian_fd():
    rng = np.random.default_rng(5)
    s = grid_surface(4, 4, rng=rng, jitter=0.2)
    c = cs.FlatSecondOrder(s, rate=0.9)
    assert c.n_rows == 3 * len(s.interior_vertices)
    # a generic (not flat) z too, and a rotated frame
    err, scale = fd_check(c, random_z(s, rng))
    assert scale > 0.1 and err < 1e-6
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    c2 = cs.FlatSecondOrder(s, frame=q)
    err, scale = fd_check(c2, random_z(s, rng))
    assert scale > 0.1 and err < 1e-6


def test_margin_jacobian_fd():
    rng = np.random.default_rng(2)
    s = grid_surface(3, 3, rng=rng, zamp=0.1)
    E = len(s.foldlines)
    signs = rng.choice([-1.0, 1.0, 0.0, np.nan], E)
    c = cs.Margin(s, signs, alpha=0.8)
    z = random_z(s, rng)
    err, scale = fd_check(c, z)
    assert err < 1e-6 and scale > 0.1
    r = c.residual(z)
    W = z[3 * s.n_vertices:]
    sw = np.where(np.isnan(c.signs), np.abs(W[c.edges]), c.signs * W[c.edges])
    assert np.allclose(r, np.maximum(0, 0.8 - sw) / 0.8)
    assert c.n_rows == int((signs != 0).sum())


@pytest.mark.parametrize("cls", ["planarity", "developability", "kawasaki", "fixed", "scale",
                                 "keep", "closeness"])
def test_optional_jacobians_fd(cls):
    rng = np.random.default_rng(7)
    if cls == "planarity":
        # pentagon + quads: several rows per panel
        s = Surface([[0, 0, 0], [2, 0, 0], [3, 1, 0], [1.5, 2.5, 0], [-0.5, 1.5, 0],
                     [4, 0, 0], [5, 2, 0]], [[0, 1, 2, 3, 4], [1, 5, 6, 2]])
        c = cs.Planarity(s, length=1.7)
        assert c.n_rows == 2 + 1
    elif cls in ("developability", "kawasaki"):
        s = grid_surface(4, 4, rng=rng, zamp=0.2, jitter=0.15)
        c = (cs.Developability(s) if cls == "developability" else cs.FlatFoldability(s))
        assert c.n_rows == len(s.interior_vertices)
    elif cls == "fixed":
        s = grid_surface(2, 2)
        c = cs.FixedCoordinates(s, {0: [0, 0, 0], 4: {2: 0.5}}, length=2.0)
        assert c.n_rows == 4
    elif cls == "scale":
        s = grid_surface(3, 2, rng=rng, zamp=0.3)
        c = cs.ScaleFix(s, length=1.1)
    elif cls == "keep":
        s = grid_surface(3, 2, rng=rng, zamp=0.3)
        c = cs.KeepInPlane(s, (0.2, 0.1, 1.0), (0, 0, 0.1), length=1.5)
    else:
        s = grid_surface(2, 2)
        c = cs.Closeness(s, s.vertices, weight=0.3, length=1.2)
    err, scale = fd_check(c, random_z(s, rng))
    assert err < 1e-6 and scale > 1e-3


def test_planarity_zero_iff_planar():
    s = Surface([[0, 0, 0], [2, 0, 0], [3, 1, 0], [1.5, 2.5, 0], [-0.5, 1.5, 0]],
                [[0, 1, 2, 3, 4]])
    c = cs.Planarity(s)
    z = np.concatenate([s.vertices.ravel(), np.zeros(0)])
    assert np.abs(c.residual(z)).max() < 1e-14
    # a rigid rotation keeps it planar
    q, _ = np.linalg.qr(np.random.default_rng(0).standard_normal((3, 3)))
    assert np.abs(c.residual((s.vertices @ q.T).ravel())).max() < 1e-12
    X = s.vertices.copy()
    X[3, 2] = 0.1
    assert np.abs(c.residual(X.ravel())).max() > 1e-2


def test_sparsity_pattern_reused():
    s = grid_surface(3, 3, tri=True, zamp=0.2)
    c = cs.Equilibrium(s)
    rng = np.random.default_rng(0)
    J1 = c.jacobian(random_z(s, rng))
    J2 = c.jacobian(random_z(s, rng))
    assert np.array_equal(J1.indices, J2.indices) and np.array_equal(J1.indptr, J2.indptr)
    assert J1.nnz <= 9 * 2 * 2 * len(s.foldlines)


# ------------------------------------------------------------ modes: holes, flat
def nullity(J, gap_ratio=1e6):
    """Nullity of a dense matrix with a clear singular value gap (asserted)."""
    J = np.asarray(J.toarray() if sp.issparse(J) else J)
    n = J.shape[1]
    s = np.linalg.svd(J, compute_uv=False) if J.shape[0] else np.zeros(0)
    s = np.concatenate([s, np.zeros(max(0, n - len(s)))])[:n]
    smax = s.max() if len(s) and s.max() > 0 else 1.0
    small = s <= 1e-10 * smax
    k = int(small.sum())
    if 0 < k < n:
        assert s[~small].min() / max(s[small].max(), 1e-300) > gap_ratio
    return k


def test_square_tube_mode_count():
    s = square_tube()
    assert len(s.holes) == 1 and len(s.interior_vertices) == 0 and len(s.foldlines) == 4
    without = DesignState(s, holes=False)
    assert without.weight_jacobian().shape[0] == 0
    assert nullity(np.zeros((0, 4))) == 4
    st = DesignState(s)
    J = st.weight_jacobian()
    assert J.shape == (6, 4)
    assert nullity(J) == 1
    # the one mode: square ↔ rhombus, alternating weights
    _, _, vt = np.linalg.svd(J.toarray())
    m = vt[-1] / vt[-1][np.argmax(np.abs(vt[-1]))]
    assert np.allclose(np.abs(m), 1.0, atol=1e-12)
    assert np.allclose(m * np.roll(m, 1), -1.0, atol=1e-12)
    # a non-square (generic quadrilateral) tube still has exactly one mode
    X = s.vertices.copy()
    X[2, :2] = X[6, :2] = [1.3, 0.8]
    assert nullity(DesignState(s.with_vertices(X)).weight_jacobian()) == 1


def test_hole_rows_hold_for_a_true_motion():
    """Finite-difference the fold angles of an actual rigid motion of the tube (rhombus):
    the fold rates divided by hinge length satisfy the closure rows."""
    s = square_tube()
    st = DesignState(s)

    def tube(phi):
        p = np.array([[0, 0], [1, 0], [1 + np.cos(phi), np.sin(phi)], [np.cos(phi), np.sin(phi)]])
        return np.vstack([np.column_stack([p, np.zeros(4)]), np.column_stack([p, np.ones(4)])])

    h = 1e-6
    phi = 1.2
    rho = lambda ph: s.with_vertices(tube(ph)).fold_angles[s.foldlines]
    rate = (rho(phi + h) - rho(phi - h)) / (2 * h)
    L = s.with_vertices(tube(phi)).edge_lengths[s.foldlines]
    w = rate / L
    c = st.constraint_dict()["hole closure"]
    z = np.concatenate([tube(phi).ravel(), w])
    assert np.abs(c.residual(z)).max() < 1e-8
    # and a wrong rate vector does not
    z2 = np.concatenate([tube(phi).ravel(), np.abs(w)])
    assert np.abs(c.residual(z2)).max() > 0.1


def _flat_modes(surface):
    """Weight vectors (unit) of the lines satisfying Eq. 10 at a single flat vertex."""
    c = cs.FlatSecondOrder(surface)
    V = surface.n_vertices
    X = surface.vertices.ravel()
    Jw = c.jacobian(np.concatenate([X, np.ones(4)])).toarray()[:2, 3 * V:]  # in-plane rows
    _, sv, vt = np.linalg.svd(Jw)
    N = vt[2:]  # 2D null space of the in-plane rows
    assert sv[1] > 1e-3
    # A_z(c1 n1 + c2 n2) is a quadratic form in (c1, c2): sample to recover it
    area = lambda w: c.signed_areas(np.concatenate([X, w]))[0]
    q11, q22 = area(N[0]), area(N[1])
    q12 = 0.5 * (area(N[0] + N[1]) - q11 - q22)
    Q = np.array([[q11, q12], [q12, q22]])
    ev, evec = np.linalg.eigh(Q)
    if ev[0] * ev[1] >= 0:
        return [], c, N
    # roots of the indefinite form: c = (t, 1) with q11 t² + 2 q12 t + q22 = 0
    roots = np.roots([q11, 2 * q12, q22])
    modes = []
    for t in roots:
        w = t * N[0] + N[1]
        modes.append(w / np.linalg.norm(w))
    return modes, c, N


def test_flat_degree4_flatfoldable_two_modes():
    a, b = np.radians(70.0), np.radians(50.0)
    s = degree4_vertex([a, b, np.pi - a, np.pi - b], r=1.0)
    modes, c, N = _flat_modes(s)
    assert len(modes) == 2
    # creases numbered counter-clockwise from the +x axis: foldline of vertex 1..4
    fl = s.foldline_vertices
    order = [int(np.flatnonzero((fl == [0, k]).all(axis=1))[0]) for k in (1, 2, 3, 4)]
    rA = -np.cos((a + b) / 2) / np.cos((a - b) / 2)
    rB = np.sin((a + b) / 2) / np.sin((a - b) / 2)
    modeA = np.array([1.0, rA, 1.0, -rA])
    modeB = np.array([1.0, rB, -1.0, rB])
    want = []
    for m in (modeA, modeB):
        w = np.zeros(4)
        w[order] = m  # all creases have unit length, so w = ρ̇
        want.append(w / np.linalg.norm(w))
    for w in want:
        best = max(abs(float(w @ m)) for m in modes)
        assert best > 1 - 1e-10
        # and the Eq. 10 residual vanishes on it
        z = np.concatenate([s.vertices.ravel(), w])
        assert np.abs(c.residual(z)).max() < 1e-12
    # a generic combination of the in-plane solutions violates the area row
    w = N[0] + 0.37 * N[1]
    r = c.residual(np.concatenate([s.vertices.ravel(), w]))
    assert np.abs(r[:2]).max() < 1e-12 and abs(r[2]) > 1e-3


def test_flat_degree4_random_vertex_is_not_flatfoldable_mode():
    rng = np.random.default_rng(11)
    while True:
        sec = rng.uniform(0.5, 1.0, 4)
        sec *= 2 * np.pi / sec.sum()
        if (abs(sec[0] + sec[2] - np.pi) > 0.2 and abs(sec[0] + sec[1] - np.pi) > 0.2
                and abs(sec[0] - sec[1]) > 0.2):
            break  # clearly not Kawasaki, no degenerate ratios
    s = degree4_vertex(sec)
    modes, c, N = _flat_modes(s)
    fl = s.foldline_vertices
    order = [int(np.flatnonzero((fl == [0, k]).all(axis=1))[0]) for k in (1, 2, 3, 4)]
    # the flat-foldable mode patterns (ρ1 = ±ρ3, ρ4 = ∓ρ2) with the formulas' ratios fail
    a, b = sec[0], sec[1]
    for m in (np.array([1.0, -np.cos((a + b) / 2) / np.cos((a - b) / 2), 1.0,
                        np.cos((a + b) / 2) / np.cos((a - b) / 2)]),
              np.array([1.0, np.sin((a + b) / 2) / np.sin((a - b) / 2), -1.0,
                        np.sin((a + b) / 2) / np.sin((a - b) / 2)])):
        w = np.zeros(4)
        w[order] = m
        assert np.abs(c.residual(np.concatenate([s.vertices.ravel(), w]))).max() > 1e-2
    # whatever the second-order modes are, none has ρ1 = ±ρ3
    for m in modes:
        mm = m[order]
        assert abs(abs(mm[0]) - abs(mm[2])) > 1e-3


def test_assignment_signs():
    s = grid_surface(2, 1)
    fl = s.foldlines
    a = s.assignment.copy()
    assert len(fl) == 1
    a[fl[0]] = "M"
    s2 = s.with_edge_data(assignment=a)
    assert cs.assignment_signs(s2).tolist() == [-1.0]
    a[fl[0]] = "U"
    s3 = s.with_edge_data(assignment=a)
    assert cs.assignment_signs(s3).tolist() == [0.0]
    assert np.isnan(cs.assignment_signs(s3, "abs")).all()


def test_closeness_per_vertex_weights_fd():
    rng = np.random.default_rng(9)
    s = grid_surface(2, 2)
    wv = rng.uniform(0, 2, s.n_vertices)
    wv[0] = 0.0
    c = cs.Closeness(s, s.vertices, weight=wv, length=1.3)
    z = random_z(s, rng)
    err, scale = fd_check(c, z)
    assert err < 1e-6 and scale > 0.1
    r = c.residual(z).reshape(-1, 3)
    assert np.allclose(r[0], 0.0)
    with pytest.raises(cs.DesignError):
        cs.Closeness(s, s.vertices, weight=-1.0)


def test_design_state_jacobian_fd_all_options():
    """The stacked Jacobian of a state with every option active (holes, planarity,
    developability, Kawasaki, pins, scale) against finite differences."""
    rng = np.random.default_rng(12)
    s = grid_surface(5, 5, hole=(2, 3, 2, 4), rng=rng, zamp=0.2, jitter=0.1)
    st = DesignState(s, developable="all", flat_foldable="all",
                     fixed={0: [0.0, 0.0, 0.0], 7: {1: 1.0}})
    names = set(st.constraint_dict())
    assert names == {"equilibrium", "hole closure", "planarity", "developability",
                     "flat-foldability", "fixed", "scale"}
    z = random_z(s, rng)
    st2 = st.with_z(z)
    J = st2.jacobian()
    assert sp.isspmatrix_csr(J) and J.shape == (len(st2.residuals()), st.n_vars)

    class Stacked:
        n_rows = J.shape[0]

        def residual(self, q):
            return st.with_z(q).residuals()

        def jacobian(self, q):
            return st.with_z(q).jacobian()

    err, scale = fd_check(Stacked(), z)
    assert err < 1e-6 and scale > 0.1


@pytest.mark.parametrize("tri", [False, True])
def test_hole_closure_loop_independence(tri):
    """The closure around the hole and around the outer boundary are the same condition once
    Eq. 11 holds at the interior vertices (they bound the same annulus): r_outer = −r_hole.
    This checks the choice and orientation of the crossed foldlines (chords included)."""
    rng = np.random.default_rng(4)
    s = grid_surface(5, 5, tri=tri, hole=(2, 3, 2, 3) if tri else (1, 3, 1, 4), rng=rng,
                     zamp=0.3, jitter=0.1)
    assert len(s.holes) == 1
    if tri:  # a diagonal with both ends on a boundary loop: chord of that loop's ring
        on = np.zeros(s.n_vertices, bool)
        on[s.outer_boundary] = True
        fv = s.foldline_vertices
        assert (on[fv[:, 0]] & on[fv[:, 1]]).any()
    eq = cs.Equilibrium(s)
    X = s.vertices.ravel()
    Jw = eq.jacobian(np.concatenate([X, np.ones(len(s.foldlines))])).toarray()[:, 3 * s.n_vertices:]
    _, sv, vt = np.linalg.svd(Jw)
    N = vt[len(sv[sv > 1e-10 * sv.max()]):] if len(Jw) else np.eye(len(s.foldlines))
    assert len(N) > 0
    w = N.T @ rng.standard_normal(len(N))
    z = np.concatenate([X, w])
    assert np.abs(eq.residual(z)).max() < 1e-12
    h = cs.HoleClosure(s, holes=[s.holes[0]], origin=(0.2, 0.1, 0.0))
    o = cs.HoleClosure(s, holes=[s.outer_boundary], origin=(0.2, 0.1, 0.0))
    rh, ro = h.residual(z), o.residual(z)
    assert np.abs(rh).max() > 1e-3  # a nontrivial condition
    assert np.allclose(ro, -rh, atol=1e-12)


def _every_constraint():
    """One instance of every constraint class on a surface it applies to."""
    rng = np.random.default_rng(11)
    s = grid_surface(4, 4, rng=rng, zamp=0.2, jitter=0.1)
    sh = grid_surface(5, 5, hole=(2, 3, 2, 4), rng=rng, zamp=0.3)
    sf = grid_surface(4, 4, rng=rng, jitter=0.2)
    signs = rng.choice([-1.0, 1.0, 0.0, np.nan], len(s.foldlines))
    return [(s, cs.Equilibrium(s, rate=1.3)),
            (sh, cs.HoleClosure(sh, rate=1.3, length=0.8, origin=(0.3, -0.2, 0.1))),
            (sf, cs.FlatSecondOrder(sf, rate=0.9)),
            (s, cs.Margin(s, signs, alpha=0.8)),
            (s, cs.Planarity(s, length=1.7)), (s, cs.Developability(s)),
            (s, cs.FlatFoldability(s)), (s, cs.FixedCoordinates(s, {0: [0, 0, 0]}, length=2)),
            (s, cs.ScaleFix(s, length=1.1)),
            (s, cs.KeepInPlane(s, (0.2, 0.1, 1.0), (0, 0, 0.1), length=1.5)),
            (s, cs.Closeness(s, s.vertices, weight=0.3, length=1.2))]


@pytest.mark.parametrize("k", [1.0037, 1.9])
def test_w_degrees_are_the_homogeneity_in_W(k):
    """The drag step scales the residual after its Eq. 12 rescaling W ← k W by k^d instead of
    evaluating it again (core/drag.py ``_rescaled_residual``): each row's declared degree d is
    checked here against an evaluation at k W. The margin rows are not homogeneous: None."""
    rng = np.random.default_rng(3)
    for s, c in _every_constraint():
        z = random_z(s, rng)
        V3 = 3 * s.n_vertices
        zk = np.concatenate([z[:V3], k * z[V3:]])
        deg = c.w_degrees()
        if isinstance(c, cs.Margin):
            assert deg is None
            continue
        assert deg is not None and deg.shape == (c.n_rows,), type(c).__name__
        r, rk = c.residual(z), c.residual(zk)
        assert np.abs(r).max() > 1e-3, type(c).__name__        # a test that can fail
        assert np.allclose(rk, r * k ** deg, rtol=1e-12, atol=1e-14), type(c).__name__
    degs = {type(c).__name__: set(c.w_degrees().tolist()) for _, c in _every_constraint()
            if c.w_degrees() is not None}
    assert degs["Equilibrium"] == {1} and degs["FlatSecondOrder"] == {1, 2}
    assert degs["Planarity"] == {0} and degs["HoleClosure"] == {1}
