"""Initial solution (paper §3, two steps) and constrained drag steps (Eq. 13–16)."""
import json
import time

import numpy as np
import pytest
import scipy.sparse as sp

from freecad_origami.core.surface import Surface
from freecad_origami.core.design import DesignState
from freecad_origami.core.solver import (initial_solution, drag_step, translation, rotation,
                                         MinNormSolver, weight_modes, _scaled_jacobian)
from freecad_origami.errors import FileFormatError

TOL = 1e-10


# ------------------------------------------------------------------ fixtures
def tri_disk(n=5, seed=0):
    rng = np.random.default_rng(seed)
    idx = lambda i, j: j * (n + 1) + i
    X = np.array([[i, j, 0.0] for j in range(n + 1) for i in range(n + 1)], float)
    X[:, :2] += 0.2 * rng.uniform(-1, 1, (len(X), 2))
    X[:, 2] = 0.3 * rng.uniform(-1, 1, len(X))
    P = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            P += [[a, b, c], [a, c, d]]
    return Surface(X, P)


def miura_surface(nx=3, ny=3, H=0.5, a=1.0, b=1.0, gamma=np.radians(60)):
    """Folded Miura-ori (docs/method.md §11.2) with M/V from its own fold angles."""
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
    letters = np.where(s.is_boundary_edge, "B", np.where(fa > 0, "V", "M"))
    return s.with_edge_data(assignment=letters)


def square_tube_mv():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    X = np.vstack([np.column_stack([sq, np.zeros(4)]), np.column_stack([sq, np.ones(4)])])
    s = Surface(X, [[i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i] for i in range(4)])
    a = s.assignment.copy()
    for k, e in enumerate(s.foldlines):
        u = s.edges[e, 0]
        a[e] = "V" if u % 2 == 0 else "M"
    return s.with_edge_data(assignment=a)


@pytest.fixture(scope="module")
def solved_miura():
    rng = np.random.default_rng(4)
    s = miura_surface(3, 3)
    X = s.vertices + 0.03 * rng.standard_normal(s.vertices.shape)
    st = DesignState(s.with_vertices(X))
    res = initial_solution(st)
    assert res.success, res.message
    return res.state


# ------------------------------------------------------------------ initial solution
def test_triangulated_disk_step1_alone():
    s = tri_disk()
    assert 3 * len(s.interior_vertices) < len(s.foldlines)
    probe = DesignState(s, signs=np.zeros(len(s.foldlines)))
    k, _, N, _ = weight_modes(probe)
    assert k == len(s.foldlines) - 3 * len(s.interior_vertices)
    w = N.T @ np.random.default_rng(1).standard_normal(k)
    st = DesignState(s, signs=np.sign(w))  # a sign pattern that admits a solution
    res = initial_solution(st)
    assert res.success and res.steps == 1, res.message
    assert res.U <= 1e-20
    assert res.equilibrium_residual <= TOL
    assert np.array_equal(res.state.X, st.X)  # X untouched by step 1
    assert res.state.margin_ok()
    assert np.all(np.sign(res.state.W) == np.sign(w))


def test_folded_quad_grid_converges():
    rng = np.random.default_rng(2)
    s = miura_surface(3, 3)
    X = s.vertices + 0.03 * rng.standard_normal(s.vertices.shape)
    st = DesignState(s.with_vertices(X))
    assert st.current_surface().planarity_error.max() > 1e-3  # generic: not planar
    res = initial_solution(st)
    assert res.success, res.message
    assert res.steps == 2
    out = res.state
    assert out.equilibrium_residual() <= TOL
    assert res.residual <= TOL and res.U <= 1e-20
    cur = out.current_surface()
    assert cur.planarity_error.max() <= 1e-9 * cur.scale
    assert abs(cur.edge_lengths.mean() - st.ref_length) <= 1e-9 * st.ref_length  # scale kept
    assert np.abs(out.X - X).max() < 0.5  # close to the start
    assert out.margin_ok()
    # fields of the result object
    for k in ("x", "success", "message", "U", "residual", "nit", "iterations", "time", "rank"):
        assert hasattr(res, k), k
    assert res.iterations == res.nit > 0
    assert np.allclose(res.x, out.z)
    # one result convention: a Result whose JSON leaves out the arrays and the state
    from freecad_origami.results import Result
    d = res.to_dict()
    assert isinstance(res, Result) and d["success"] is True and d["nit"] == res.nit
    assert "x" not in d and "state" not in d and d["residual"] == res.residual


def test_generic_flat_grid_first_vs_second_order():
    """Flat generic quad grid: Eq. 11 is trivially satisfiable at fixed X (flat degeneracy);
    the flat second-order condition Eq. 10 is not (step 1 alone reports failure); step 2
    either finds a pattern that satisfies it (kept flat) or reports a stall."""
    rng = np.random.default_rng(3)
    nx = ny = 4
    idx = lambda i, j: j * (nx + 1) + i
    X = np.array([[i, j, 0.0] for j in range(ny + 1) for i in range(nx + 1)], float)
    inner = [(i, j) for j in range(1, ny) for i in range(1, nx)]
    for i, j in inner:
        X[idx(i, j), :2] += 0.2 * rng.uniform(-1, 1, 2)
    P = [[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
         for j in range(ny) for i in range(nx)]
    s = Surface(X, P)
    r1 = initial_solution(DesignState(s, unassigned="abs"), step2=False)
    assert r1.success and r1.equilibrium_residual <= TOL
    st = DesignState(s, flat=True, unassigned="abs")
    r2a = initial_solution(st, step2=False)
    assert not r2a.success and r2a.U > 1e-6 and "stalled" in r2a.message
    assert np.array_equal(r2a.state.X, X)
    r2 = initial_solution(st)
    if r2.success:
        out = r2.state
        assert out.equilibrium_residual() <= TOL
        assert np.abs(out.X[:, 2]).max() <= 1e-10  # still flat
        c = out.constraint_dict()["flat second order"]
        assert np.abs(c.signed_areas(out.z)).max() <= 1e-10
    else:  # a stall, or equations met only by a degenerate shape (a panel flipped over)
        assert "stalled" in r2.message
        assert r2.U > 1e-12 or "degenerated" in r2.message


def test_convex_all_mountain_reports_stall():
    """On a closed surface no equilibrium with all weights negative exists (the vertex
    extreme in any direction cannot balance): step 2 must stall and say so."""
    X = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    idx = lambda i, j, k: 4 * i + 2 * j + k
    P = [[idx(0, 0, 0), idx(0, 1, 0), idx(1, 1, 0), idx(1, 0, 0)],
         [idx(0, 0, 1), idx(1, 0, 1), idx(1, 1, 1), idx(0, 1, 1)],
         [idx(0, 0, 0), idx(1, 0, 0), idx(1, 0, 1), idx(0, 0, 1)],
         [idx(0, 1, 0), idx(0, 1, 1), idx(1, 1, 1), idx(1, 1, 0)],
         [idx(0, 0, 0), idx(0, 0, 1), idx(0, 1, 1), idx(0, 1, 0)],
         [idx(1, 0, 0), idx(1, 1, 0), idx(1, 1, 1), idx(1, 0, 1)]]
    s = Surface(X + 0.01 * np.random.default_rng(0).standard_normal(X.shape), P)
    assert s.kind == "closed"
    letters = np.full(len(s.edges), "M")
    st = DesignState(s.with_edge_data(assignment=letters))
    res = initial_solution(st)
    assert not res.success
    assert res.U > 1e-6
    assert "stalled" in res.message


def test_square_tube_hole_closure_design():
    s = square_tube_mv()
    X = s.vertices.copy()
    X[2, :2] = [1.2, 1.1]  # a generic quadrilateral cross-section, hinges not parallel
    st = DesignState(s.with_vertices(X))
    assert "hole closure" in st.constraint_dict()
    res = initial_solution(st)
    assert res.success, res.message
    out = res.state
    c = out.constraint_dict()["hole closure"]
    assert np.abs(c.residual(out.z)).max() <= TOL
    assert weight_modes(out)[0] == 1


# ------------------------------------------------------------------ min-norm projection
def _dense_truncated_projection(C, d, rel=1e-8):
    U, s, Vt = np.linalg.svd(C, full_matrices=False)
    keep = s > rel * s.max()
    Vk = Vt[keep]
    return d - Vk.T @ (Vk @ d), int(keep.sum())


def test_min_norm_projection_matches_truncated_svd(solved_miura):
    st = solved_miura
    C = _scaled_jacobian(st, st.z, st.constraints, st.variable_scale)
    mn = MinNormSolver(C)
    rng = np.random.default_rng(0)
    Cd = C.toarray()
    for _ in range(3):
        d = rng.standard_normal(C.shape[1])
        p = mn.project(d)
        q, rank = _dense_truncated_projection(Cd, d)
        assert np.abs(p - q).max() <= 1e-6 * np.abs(d).max()
        assert np.abs(C @ p).max() <= 1e-8 * np.abs(C @ d).max()
    assert mn.rank == rank


def test_min_norm_rank_on_redundant_constraints():
    """A closed polyhedron: Eq. 11 rows satisfy Σ_v Δf_v ≡ 0 and, at a solution,
    Σ_v x_v × ∂Δf_v = 0: 6 redundant rows. The rank estimate must see them (docs/method.md §14.1)."""
    gen = pytest.importorskip("freecad_origami.core.generators")
    res = initial_solution(DesignState(gen.snub_dodecahedron()))
    assert res.success
    st = res.state
    C = _scaled_jacobian(st, st.z, st.constraints, st.variable_scale)
    s = np.linalg.svd(C.toarray(), compute_uv=False)
    dense_rank = int((s > 1e-8 * s.max()).sum())
    assert dense_rank == C.shape[0] - 6
    assert s[dense_rank - 1] / s[dense_rank] > 1e8  # clear gap
    assert MinNormSolver(C).rank == dense_rank == res.rank


def _miura_fit_solver(n):
    from freecad_origami.core.fitting import fitting_state
    from freecad_origami.core.patterns import make_pattern
    st = fitting_state(make_pattern("miura", rows=n, columns=n, fold=0.5))
    return MinNormSolver(_scaled_jacobian(st, st.z, st.constraints, st.variable_scale))


def test_rank_of_many_redundant_rows_by_inertia(monkeypatch):
    """A quad mesh held developable, flat-foldable and planar has many redundant rows (100 of
    750 at 12 × 12). Before, the rank took Lanczos for 2·100 + 6 eigenvalues (at 24 × 24:
    974 eigenvalues, 10 s of a 17 s design). Now one LDLᵀ of K − cut·I counts them
    (Sylvester's inertia); the count must equal the dense eigenvalue count of K."""
    import freecad_origami.core.drag as drag_mod
    from freecad_origami import tolerances as tol
    calls = []
    real = drag_mod.MinNormSolver._count_below
    monkeypatch.setattr(drag_mod.MinNormSolver, "_count_below",
                        lambda self, cut, cand: calls.append(real(self, cut, cand)) or calls[-1])
    mn = _miura_fit_solver(12)
    assert mn.m > 400                      # not the dense path
    lam = np.linalg.eigvalsh(mn.K.toarray())
    cut = tol.RANK_CUT_REL * mn.eps2
    dense_null = int((lam <= cut).sum())
    assert dense_null >= 50                # the case this is about
    assert mn.rank == mn.m - dense_null
    assert calls and calls[-1] == dense_null      # counted by inertia, not by the fallback


def test_rank_falls_back_to_lanczos_when_the_inertia_cannot_tell(monkeypatch):
    """An LDLᵀ that fails (or a count it cannot vouch for) leaves the rank to Lanczos."""
    import freecad_origami.core.drag as drag_mod
    monkeypatch.setattr(drag_mod.MinNormSolver, "_count_below", lambda self, cut, cand: None)
    mn = _miura_fit_solver(12)
    lam = np.linalg.eigvalsh(mn.K.toarray())
    from freecad_origami import tolerances as tol
    assert mn.m > 400                      # the Lanczos path, not the dense one
    assert mn.rank == int((lam > tol.RANK_CUT_REL * mn.eps2).sum())


# ------------------------------------------------------------------ drag steps
def _edge_stats(state):
    L = state.current_surface().edge_lengths
    return L.min(), L.mean()


def test_200_random_drag_steps(solved_miura):
    st = solved_miura
    rng = np.random.default_rng(7)
    ok = 0
    signs = np.sign(st.W)
    X_start = st.X.copy()
    for k in range(200):
        d = np.zeros((st.n_vertices, 3))
        v = rng.integers(st.n_vertices)
        d[v] = 0.05 * rng.standard_normal(3)
        r = drag_step(st, d)
        if r.success:
            ok += 1
            st = r.state
        assert r.residual <= TOL
        assert np.abs(st.residuals()).max() <= TOL
        for name, c in st.constraint_dict().items():
            assert np.abs(c.residual(st.z)).max() <= TOL, name
        lmin, lmean = _edge_stats(st)
        assert lmin >= 0.01 * lmean
        assert st.margin_ok()
        assert np.array_equal(np.sign(st.W), signs)
    assert ok >= 150
    assert np.abs(st.X - X_start).max() > 0.1  # the design really moved
    cur = st.current_surface()
    assert cur.planarity_error.max() <= 1e-9


def test_drag_follows_requested_motion_to_first_order(solved_miura):
    st = solved_miura
    # a rigid rotation of the whole model is a valid motion: projected ≈ requested
    d = rotation(st, axis=(0.3, 0.2, 1.0), angle=1e-3, pivot=st.X.mean(axis=0),
                 weights=np.ones(st.n_vertices))
    r = drag_step(st, d)
    assert r.success
    assert np.abs(r.displacement - d).max() <= 1e-5 * np.abs(d).max()
    # a weighted point-set translation: the dragged vertices move in the requested direction
    w = {0: 1.0, 1: 0.5}
    vec = np.array([0.0, 0.0, 0.01])
    d2 = translation(st, vec, w)
    assert np.allclose(d2[1], 0.5 * vec) and np.allclose(d2[5], 0)
    r2 = drag_step(st, vec, weights=w)
    assert r2.success
    assert r2.displacement[0] @ vec > 0
    # dict form is the same request
    r3 = drag_step(st, {0: vec, 1: 0.5 * vec})
    assert np.allclose(r3.state.X, r2.state.X, atol=1e-9)


def test_rejected_step_leaves_state_unchanged(solved_miura):
    st = solved_miura
    X, W = st.X.copy(), st.W.copy()
    d = np.zeros((st.n_vertices, 3))
    d[4] = [50.0, -30.0, 80.0]  # absurdly large
    r = drag_step(st, d)
    assert not r.success
    assert r.state is st
    assert np.array_equal(st.X, X) and np.array_equal(st.W, W)
    assert r.message and r.residual <= TOL
    # collapsing an edge is refused even if the constraints could follow
    e = st.surface.edges[0]
    d = np.zeros((st.n_vertices, 3))
    d[e[0]] = 0.995 * (st.X[e[1]] - st.X[e[0]])
    r = drag_step(st, d, min_edge_rel=0.5)
    assert not r.success and r.state is st


def test_drag_keeps_hole_closure():
    s = square_tube_mv()
    X = s.vertices.copy()
    X[2, :2] = [1.2, 1.1]
    st = initial_solution(DesignState(s.with_vertices(X))).state
    rng = np.random.default_rng(1)
    n_ok = 0
    for _ in range(30):
        d = np.zeros((8, 3))
        d[rng.integers(8)] = 0.05 * rng.standard_normal(3)
        r = drag_step(st, d)
        if r.success:
            st = r.state
            n_ok += 1
        c = st.constraint_dict()["hole closure"]
        assert np.abs(c.residual(st.z)).max() <= TOL
        assert st.current_surface().planarity_error.max() <= 1e-9
    assert n_ok >= 20


def test_state_dict_round_trip(solved_miura):
    st = solved_miura
    d = json.loads(json.dumps(st.to_dict()))
    st2 = DesignState.from_dict(d)
    assert np.array_equal(st2.X, st.X) and np.array_equal(st2.W, st.W)
    assert list(st2.constraint_dict()) == list(st.constraint_dict())
    assert np.allclose(st2.residuals(), st.residuals(), atol=1e-15)
    assert st2.ref_length == st.ref_length
    with pytest.raises(FileFormatError):
        DesignState.from_dict({"format": "nope"})


def test_state_with_options_round_trip():
    s = miura_surface(2, 2, H=0.3)
    st = DesignState(s, fixed={0: [0.0, 0.0, 0.0], 3: {2: 0.0}}, developable="all",
                     flat_foldable=[4])
    d = json.loads(json.dumps(st.to_dict()))
    st2 = DesignState.from_dict(d)
    assert list(st2.constraint_dict()) == list(st.constraint_dict())
    assert np.allclose(st2.residuals(), st.residuals())


# ------------------------------------------------------------------ paper examples
def _generators():
    return pytest.importorskip("freecad_origami.core.generators")


def test_snub_dodecahedron_design():
    """docs/method.md §14.9: flip the 30 triangle–triangle edges on the 2-fold axes, keep the
    pentagons planar, fix the scale → Eq. 11 residual ~1e-11, exactly one first-order mode."""
    gen = _generators()
    s = gen.snub_dodecahedron()
    assert (s.assignment == "V").sum() == 30
    st = DesignState(s)
    assert set(st.constraint_dict()) == {"equilibrium", "planarity", "scale"}
    best = np.inf
    for _ in range(2):
        t = time.perf_counter()
        res = initial_solution(st)
        best = min(best, time.perf_counter() - t)
    print(f"snub dodecahedron design: {best:.3f} s, {res.iterations} LM iterations")
    assert res.success, res.message
    out = res.state
    assert out.equilibrium_residual() <= TOL
    cur = out.current_surface()
    assert cur.planarity_error.max() <= 1e-10
    assert abs(cur.edge_lengths.mean() - 1.0) <= 1e-10
    k, sv, _, gap = weight_modes(out)
    assert k == 1 and gap > 1e8
    # independent check with the bar-and-joint model (docs/method.md §6)
    rig = pytest.importorskip("freecad_origami.core.rigidity")
    rep = rig.first_order_analysis(cur)
    assert rep.first_order_modes == 1


def test_snub_drag_preserves_shakiness():
    gen = _generators()
    st = initial_solution(DesignState(gen.snub_dodecahedron())).state
    rng = np.random.default_rng(5)
    n_ok = 0
    for _ in range(40):
        d = np.zeros((60, 3))
        d[rng.integers(60)] = 0.03 * rng.standard_normal(3)
        r = drag_step(st, d)
        if r.success:
            st = r.state
            n_ok += 1
    assert n_ok >= 35
    assert st.max_residual() <= TOL
    assert weight_modes(st)[0] == 1
    assert st.current_surface().planarity_error.max() <= 1e-9


def test_drag_timing_1000_vertices():
    """Amortised drag step cost on a ~1,000-vertex design (target ≤ 16 ms)."""
    s = miura_surface(31, 31, H=0.5)
    assert s.n_vertices == 1024
    res = initial_solution(DesignState(s))
    assert res.success and res.steps == 1
    st = res.state
    rng = np.random.default_rng(0)
    times = []
    for _ in range(20):
        d = np.zeros((st.n_vertices, 3))
        d[rng.integers(st.n_vertices)] = 0.01 * rng.standard_normal(3)
        r = drag_step(st, d)
        times.append(r.time)
        assert r.success
        st = r.state
    med = float(np.median(times))
    print(f"1024-vertex drag step: median {1e3 * med:.1f} ms, first {1e3 * times[0]:.1f} ms")
    assert st.max_residual() <= TOL


def test_rank_estimate_large_redundant():
    """m > 400: the rank comes from Lanczos on K⁻¹; duplicated rows are exact redundancies."""
    s = miura_surface(12, 12, H=0.5)
    st = initial_solution(DesignState(s)).state
    C = _scaled_jacobian(st, st.z, st.constraints, st.variable_scale)
    assert C.shape[0] > 400
    full = MinNormSolver(C)
    C2 = sp.vstack([C, C[:5], 2.0 * C[10:13]], format="csr")
    red = MinNormSolver(C2)
    assert red.rank == full.rank
    assert red.rank == int(np.linalg.matrix_rank(C.toarray()))
    # the projection is unaffected by the duplicated rows
    d = np.random.default_rng(0).standard_normal(C.shape[1])
    assert np.abs(full.project(d) - red.project(d)).max() <= 1e-8 * np.abs(d).max()


def test_curved_pattern_second_order_design():
    """Paper §5 / Fig. 8: a developable, flat-foldable quadrivalent pattern that is not
    rigid-foldable; Eq. 10 with developability, Kawasaki and flatness kept → solved."""
    gen = _generators()
    s = gen.curved_pattern(6, 4)
    st = DesignState(s, flat=True, developable="all", flat_foldable="all")
    assert st.main_condition.name == "flat second order"
    r0 = initial_solution(st, step2=False)
    assert not r0.success  # the given pattern does not satisfy Eq. 10
    res = initial_solution(st)
    assert res.success, res.message
    out = res.state
    assert out.equilibrium_residual() <= TOL
    cur = out.current_surface()
    assert np.abs(out.X[:, 2] - st.X[:, 2].mean()).max() <= 1e-10
    assert np.abs(cur.angle_defects[cur.interior_vertices]).max() <= 1e-9
    assert np.nanmax(cur.kawasaki_error()) <= 1e-9


def test_vertex_weighted_closeness():
    rng = np.random.default_rng(2)
    s = miura_surface(3, 3)
    X = s.vertices + 0.03 * rng.standard_normal(s.vertices.shape)
    st = DesignState(s.with_vertices(X))
    wv = np.ones(st.n_vertices)
    wv[:4] = 1e4  # keep the first row of vertices
    res = initial_solution(st, vertex_weights=wv)
    assert res.success
    moved = np.linalg.norm(res.state.X - X, axis=1)
    assert moved[:4].max() < moved[4:].max()


def test_tower_partial_developability():
    """Paper Fig. 7: a closed tower, developable except near the top and bottom. With the
    intermediate rings developable it solves (one first-order mode, confirmed by the
    bar-and-joint model); asking every ring vertex to be developable is infeasible by
    Gauss–Bonnet (the two apexes would need defect 2π each) and must be reported as a stall."""
    gen = _generators()
    s = gen.tower(n=6, levels=3)
    n, L = s.metadata["n"], s.metadata["levels"]
    mid = list(range(n, n * L))
    res = initial_solution(DesignState(s, developable=mid))
    assert res.success, res.message
    cur = res.state.current_surface()
    assert np.abs(cur.angle_defects[mid]).max() <= 1e-10
    assert res.state.equilibrium_residual() <= TOL
    assert weight_modes(res.state)[0] == 1
    rig = pytest.importorskip("freecad_origami.core.rigidity")
    assert rig.first_order_analysis(cur).first_order_modes == 1
    bad = initial_solution(DesignState(s, developable=list(range(n * (L + 1)))))
    assert not bad.success and bad.U > 1e-3 and "stalled" in bad.message


def test_drag_guard_rejects_a_dihedral_through_180():
    """Issue 11 item 5: the freeform snub was dragged until a "V" edge passed through 180°
    (its two triangles through each other); the guard names such a step."""
    import types
    from freecad_origami.core.solver import _through_180
    from freecad_origami.core.surface import Surface

    def hinge(deg):
        # two triangles on the x axis hinge; the second rotated about it by deg
        t = np.radians(deg)
        return np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0],
                         [0.5, -np.cos(t), np.sin(t)]], float)
    s = Surface(hinge(0.0), [[0, 1, 2], [1, 0, 3]])
    e = s.foldlines[0]
    a170 = np.degrees(s.with_vertices(hinge(170.0)).fold_angles[e])
    a190 = np.degrees(s.with_vertices(hinge(190.0)).fold_angles[e])
    assert abs(abs(a170) - 170) < 1e-9 and abs(abs(a190) - 170) < 1e-9 and a170 * a190 < 0
    st = types.SimpleNamespace(surface=s, X=hinge(170.0))
    msg = _through_180(st, hinge(190.0))
    assert "through ±180°" in msg and "(0, 1)" in msg
    assert _through_180(st, hinge(175.0)) == ""
    # through flat (0°) is the margin's business, not this guard's
    st0 = types.SimpleNamespace(surface=s, X=hinge(10.0))
    assert _through_180(st0, hinge(-10.0)) == ""


def test_large_gui_steps_and_the_chord_limit():
    """Issue 16: the drag panel takes steps of up to 0.25 mean edge lengths while the cursor
    runs ahead of the vertex. Without a predictor (session 5) the default limit of chord
    iterations refactorised K for nearly every such step (10 of 12 here) and
    ``max_chord_iterations=10`` kept the factor (a fresh one does not make such a step
    converge in fewer than about 5 iterations). Equal steps of one vertex now start the
    corrector at the secant prediction (core/drag.py ``_DragPath``): 7 of 12 with the limit
    4, none with 10; every step still ends on the constraint set."""
    from freecad_origami.core.generators import miura
    from freecad_origami.core.solver import MAX_CHORD_ITERATIONS
    s = miura(7, 7, H=0.5)
    direction = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    counts = {}
    for limit in (None, 10):
        st = initial_solution(DesignState(s)).state
        v = st.n_vertices // 2 + 2
        X0 = st.X.copy()
        n = 0
        for _ in range(12):
            r = drag_step(st, translation(st, 0.25 * st.ref_length * direction, {v: 1.0}),
                          max_chord_iterations=limit)
            assert r.success, r.message
            assert r.residual <= TOL and r.state.max_residual() <= TOL
            assert r.nit <= 2 * max(MAX_CHORD_ITERATIONS, 10)
            n += r.refactorized
            st = r.state
        assert np.linalg.norm(st.X[v] - X0[v]) > 0.2 * st.ref_length   # it did move
        counts[limit] = n
    assert MAX_CHORD_ITERATIONS == 4 and counts[None] <= 8
    assert counts[10] <= 1
