"""Reciprocal figure: closes iff Eq. 11 (and the holes' rotation closure) holds."""
import numpy as np
import pytest

from freecad_origami.core.surface import Surface
from freecad_origami.core.design import DesignState
from freecad_origami.core.reciprocal import reciprocal_figure
from freecad_origami.core.solver import initial_solution, weight_modes
from freecad_origami.errors import InvalidSurfaceError


def miura_surface(nx=3, ny=3, H=0.5, a=1.0, b=1.0, gamma=np.radians(60)):
    L = np.sqrt(a * a - H * H)
    S = a * b * np.cos(gamma) / L
    Wd = np.sqrt(b * b - S * S)
    X = np.array([[i * L + (j % 2) * S, j * Wd, (i % 2) * H] for j in range(ny + 1)
                  for i in range(nx + 1)])
    idx = lambda i, j: j * (nx + 1) + i
    P = [[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
         for j in range(ny) for i in range(nx)]
    s = Surface(X, P)
    fa = s.fold_angles
    return s.with_edge_data(assignment=np.where(s.is_boundary_edge, "B",
                                                np.where(fa > 0, "V", "M")))


def square_tube():
    sq = np.array([[0, 0], [1, 0], [1.2, 1.1], [0, 1]], float)
    X = np.vstack([np.column_stack([sq, np.zeros(4)]), np.column_stack([sq, np.ones(4)])])
    return Surface(X, [[i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i] for i in range(4)])


@pytest.fixture(scope="module")
def solved():
    res = initial_solution(DesignState(miura_surface()))
    assert res.success
    return res.state


def test_closes_on_a_solution(solved):
    rf = reciprocal_figure(solved)
    assert rf.nodes.shape == (solved.surface.n_panels, 3)
    assert rf.segments.shape == (solved.n_weights, 2, 3)
    assert rf.relative_closure_error <= 1e-12
    assert rf.tree.sum() == solved.surface.n_panels - 1
    # segments are parallel to their foldlines and as long as the fold rates |w| ℓ
    s = solved.surface
    uv = s.foldline_vertices
    d = solved.X[uv[:, 0]] - solved.X[uv[:, 1]]
    seg = rf.segments[:, 0] - rf.segments[:, 1]
    assert np.abs(np.cross(seg, d)).max() <= 1e-12
    assert np.allclose(np.linalg.norm(seg, axis=1),
                       np.abs(solved.W) * np.linalg.norm(d, axis=1), atol=1e-12)


def test_large_error_off_solution(solved):
    rng = np.random.default_rng(0)
    W = solved.W * (1 + 0.3 * rng.standard_normal(solved.n_weights))
    rf = reciprocal_figure(solved.surface.with_vertices(solved.X), W)
    assert rf.relative_closure_error > 1e-2
    # and closure error ≈ 0 exactly when Eq. 11 holds: compare with the residual
    st = solved.with_W(W)
    assert st.equilibrium_residual() > 1e-2
    # perturb one weight: the figure opens at the loops through that foldline
    W2 = solved.W.copy()
    W2[3] *= 1.5
    rf2 = reciprocal_figure(solved.with_W(W2))
    assert rf2.relative_closure_error > 1e-3


def test_closure_iff_equilibrium_random_states(solved):
    rng = np.random.default_rng(1)
    k, _, N, _ = weight_modes(solved.with_W(np.zeros(solved.n_weights)))
    assert k >= 1
    for _ in range(5):
        w = N.T @ rng.standard_normal(k)            # in the null space: Eq. 11 holds
        assert reciprocal_figure(solved, w).relative_closure_error <= 1e-10
        w2 = w + 0.1 * np.abs(w).max() * rng.standard_normal(len(w))  # generic: does not
        assert reciprocal_figure(solved, w2).relative_closure_error > 1e-4
        assert solved.with_W(w2).equilibrium_residual() > 1e-6


def test_hole_needs_rotation_closure():
    s = square_tube()
    st = DesignState(s)
    k, _, N, _ = weight_modes(st)
    assert k == 1
    rf = reciprocal_figure(st, N[0])
    assert rf.relative_closure_error <= 1e-12
    # no interior vertex, so Eq. 11 is empty; but the figure does not close unless the
    # rotation rows of the hole closure (Σ w (x_a − x_b) = 0 around the hole) hold
    rf2 = reciprocal_figure(st, np.ones(4))
    assert rf2.relative_closure_error > 0.1


def test_bad_weights_raise():
    s = square_tube()
    with pytest.raises(InvalidSurfaceError):
        reciprocal_figure(s, np.ones(3))
    with pytest.raises(InvalidSurfaceError):
        reciprocal_figure(s)


def test_snub_reciprocal_closes():
    gen = pytest.importorskip("freecad_origami.core.generators")
    res = initial_solution(DesignState(gen.snub_dodecahedron()))
    assert res.success
    rf = reciprocal_figure(res.state)
    assert rf.relative_closure_error <= 1e-10
    assert len(rf.nodes) == 92


def _walked_nodes(surface, X, W, root=0):
    """The figure's nodes by the definition, one panel at a time: a breadth-first walk of
    the dual graph from ``root`` (placed at 0) sets x'_g = x'_f ∓ w_e (x_u − x_v) across
    each foldline e it crosses first (x'_left − x'_right = w_e (x_u − x_v)). Also returns
    the foldlines the walk crossed."""
    uv, fg = surface.foldline_vertices, surface.foldline_panels
    vec = np.asarray(W, float)[:, None] * (X[uv[:, 0]] - X[uv[:, 1]])
    nbr = {f: [] for f in range(surface.n_panels)}
    for e, (f, g) in enumerate(fg):
        nbr[int(f)].append((int(g), e))
        nbr[int(g)].append((int(f), e))
    nodes = {root: np.zeros(3)}
    crossed = set()
    todo = [root]
    while todo:
        f = todo.pop(0)
        for g, e in sorted(nbr[f], key=lambda t: t[1]):
            if g not in nodes:
                nodes[g] = nodes[f] - vec[e] if fg[e, 0] == f else nodes[f] + vec[e]
                crossed.add(e)
                todo.append(g)
    return np.array([nodes[f] for f in range(surface.n_panels)]), crossed


@pytest.mark.parametrize("nx, ny, root", [(3, 3, 0), (9, 6, 17), (31, 31, 480)])
def test_nodes_equal_the_panel_by_panel_walk(nx, ny, root):
    """The figure's path sums (computed once per surface topology, then vectorised: the
    drag panel redraws it at every mouse move) give the nodes of the walk by definition,
    on and off a solution, for any root; the spanning tree is a tree of the dual graph."""
    s = miura_surface(nx, ny)
    rng = np.random.default_rng(nx)
    for trial in range(2):
        X = s.vertices + 0.05 * rng.standard_normal(s.vertices.shape)
        W = rng.standard_normal(len(s.foldlines))
        rf = reciprocal_figure(s.with_vertices(X), W, root=root, origin=(1.0, -2.0, 0.5))
        ref, crossed = _walked_nodes(s, X, W, root)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(rf.nodes, ref + [1.0, -2.0, 0.5], atol=1e-12 * scale)
        assert set(np.flatnonzero(rf.tree)) == crossed
        assert rf.tree.sum() == s.n_panels - 1
        # on the tree foldlines the segment is the foldline's vector (to rounding)
        seg = rf.segments[:, 0] - rf.segments[:, 1]
        assert np.abs(seg - rf.vectors)[rf.tree].max() <= 1e-12 * scale
        assert rf.mismatch[~rf.tree].max() > 1e-3  # random W: the loops do not close


def test_same_surface_same_tree_new_weights():
    """The second figure of a surface reuses its spanning tree and still follows the new
    X and W (a cached figure would not)."""
    s = miura_surface(4, 4)
    W = np.ones(len(s.foldlines))
    a = reciprocal_figure(s, W)
    b = reciprocal_figure(s, 2.0 * W)
    np.testing.assert_allclose(b.nodes, 2.0 * a.nodes, atol=1e-12)
    c = reciprocal_figure(s.with_vertices(1.5 * s.vertices), W)
    np.testing.assert_allclose(c.nodes, 1.5 * a.nodes, atol=1e-12)
    assert not np.shares_memory(a.tree, b.tree)
