"""The second round of analysis speed (issue 16, "no cliff"; issue 14, "no real file over 5 s"):
block inverse iteration for the sparse first order, a folding corrector that replays a
repeated first step, reuses its factorisation after small steps and grows its step back, and
a dense reference for the folding simulation. Each must leave the evidence as it was: the null spaces are compared
with a dense SVD, the replayed corrector with a fresh one, the frames with the default run;
the verdicts of the real files are pinned in test_external_verdicts.py."""
import math

import numpy as np
import pytest

from freecad_origami.core import folding as F
from freecad_origami.core import generators as G
from freecad_origami.core.kinematics import (compatibility_matrix, first_order, hinge,
                                             locally_flat_vertices)
from freecad_origami.core.folding import RigidPanelModel, simulate_folding
from freecad_origami.errors import OrigamiError
from freecad_origami import tolerances as tol


def _flat_pattern():
    surf = G.miura(8, 8)
    assert surf.is_flat
    C, _ = compatibility_matrix(surf, flat=False)
    flat_idx, _ = locally_flat_vertices(surf)
    assert len(flat_idx) == len(surf.interior_vertices)     # every row's normal vanishes
    return surf, C, len(flat_idx)


@pytest.mark.parametrize("rank_tol", [1e-10, 1e-4])   # SVD count, and the Gram count
def test_block_inverse_iteration_finds_the_dense_null_space(rank_tol, monkeypatch):
    surf, C, n_deg = _flat_pattern()

    def no_lanczos(*a, **k):
        raise AssertionError("the block iteration should have answered")

    monkeypatch.setattr(hinge, "small_singular", no_lanczos)
    sparse = first_order(C, rank_tol, "sparse", degenerate_rows=n_deg)
    dense = first_order(C, rank_tol, "dense")
    assert sparse.method == "sparse" and dense.method == "dense"
    assert sparse.n_modes == dense.n_modes > 0
    # the same subspace: every principal angle between the two bases is ~0
    cosines = np.linalg.svd(dense.modes.T @ sparse.modes, compute_uv=False)
    assert np.min(cosines) > 1 - 1e-10
    # and genuinely null: |C n| at the rounding level
    assert np.max(np.abs(C @ sparse.modes)) < 1e-12 * sparse.smax


def test_block_iteration_hands_over_when_the_block_is_too_small(monkeypatch):
    """Told to expect fewer zero singular values than there are, the block cannot reach
    above the search limit: the Lanczos search answers, with the same count as dense."""
    surf, C, n_deg = _flat_pattern()
    calls = []
    real = hinge.small_singular

    def counted(*a, **k):
        calls.append(k["k0"])
        return real(*a, **k)

    monkeypatch.setattr(hinge, "small_singular", counted)
    dense = first_order(C, 1e-10, "dense")
    smax, sv, V = hinge.sparse_small_singular(C, 1e-10, k0=8, block=True)
    assert calls, "the Lanczos search was not asked"
    assert int(np.sum(sv <= 1e-10 * smax)) == dense.n_modes > 8


def _off_flat_start():
    surf = G.miura(5, 5)
    model = RigidPanelModel(surf, pin_panel=0)
    rates = np.where(surf.assignment[surf.foldlines] == "V", 1.0, -1.0)
    from freecad_origami.core.kinematics import singular_branches
    br = singular_branches(surf, guide=rates).branches[0]
    k = int(np.argmax(np.abs(br.rates)))
    vel = F.hinge_rates_to_vertex_velocities(surf, br.rates / br.rates[k], surf.vertices)
    h = math.radians(1.0)
    return surf, model, surf.vertices + h * vel, k, h


def test_the_corrector_replays_a_repeated_start_exactly(monkeypatch):
    surf, model, Xp, k, h = _off_flat_start()
    strict = 1e-14 * model.scale
    loose = 1e-7 * model.scale
    memo = []
    first = F._corrector(model, Xp, k, h, strict, max_iter=12, memo=memo)
    assert len(first[3]) >= 2 and first[3][-1] < loose     # it went past the looser target
    fresh = F._corrector(model, Xp, k, h, loose, max_iter=12)
    calls = []
    real = F._ls_solver
    monkeypatch.setattr(F, "_ls_solver", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    again = F._corrector(model, Xp, k, h, loose, max_iter=12, memo=memo)
    assert calls == []                                      # nothing factorised again
    assert np.array_equal(again[0], fresh[0])
    assert again[1:4] == fresh[1:4]                         # ok, iterations, history
    rhs = np.random.default_rng(1).standard_normal(model.n_rows + 1)
    assert np.array_equal(again[4](rhs), fresh[4](rhs))     # the same factorisation next


def _count_factorisations(monkeypatch):
    calls = []
    real = F._ls_solver

    def counted(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(F, "_ls_solver", counted)
    return calls


def test_economical_steps_reach_the_same_frames_with_fewer_factorisations(monkeypatch):
    surf = G.miura(6, 6, H=0.5)
    calls = _count_factorisations(monkeypatch)
    # 5° steps: the corrector needs three iterations, the last after a small step
    full = simulate_folding(surf, to_degrees=40.0, frames=4, check_collisions=False,
                            step_degrees=5.0)
    n_full = len(calls)
    calls.clear()
    thrifty = simulate_folding(surf, to_degrees=40.0, frames=4, check_collisions=False,
                               step_degrees=5.0, grow_steps=True)
    assert full.stopped_because == thrifty.stopped_because == "target"
    assert len(calls) < n_full
    assert thrifty.newton_iterations == full.newton_iterations
    target = tol.STRICT_RESIDUAL * surf.scale
    assert max(thrifty.residuals) <= max(target, 100 * tol.EPS * np.max(np.abs(surf.vertices)))
    for a, b in zip(full.frames, thrifty.frames):
        assert np.max(np.abs(a - b)) < 1e-9 * surf.scale


def test_a_shared_model_gives_the_fresh_results_and_must_match():
    surf = G.miura(5, 5, H=0.5)
    model = RigidPanelModel(surf, pin_panel=0)
    a = simulate_folding(surf, to_degrees=30.0, frames=3)
    b = simulate_folding(surf, to_degrees=30.0, frames=3, model=model)
    c = simulate_folding(surf, to_degrees=30.0, frames=3, model=model)   # caches filled
    for x, y, z in zip(a.frames, b.frames, c.frames):
        assert np.array_equal(x, y) and np.array_equal(x, z)
    other = G.miura(4, 4, H=0.5)
    with pytest.raises(OrigamiError, match="not one of this surface"):
        simulate_folding(other, to_degrees=30.0, frames=3, model=model)
    with pytest.raises(OrigamiError, match="not one of this surface"):
        simulate_folding(surf, to_degrees=30.0, frames=3, model=model, pin_panel=1)


def test_folding_has_a_dense_reference():
    surf = G.miura(6, 6, H=0.5)
    runs = {m: simulate_folding(surf, to_degrees=30.0, frames=2, linear_solver=m,
                                check_collisions=False)
            for m in ("auto", "dense", "sparse")}
    assert all(r.stopped_because == "target" for r in runs.values())
    for a, b in zip(runs["dense"].frames, runs["sparse"].frames):
        assert np.max(np.abs(a - b)) < 1e-9 * surf.scale
    with pytest.raises(OrigamiError, match="linear_solver must be one of"):
        simulate_folding(surf, to_degrees=30.0, linear_solver="lu")


# ------------------------------------------------------------ the sparse path's stress test
@pytest.fixture(scope="module")
def shaky_snub():
    """The designed snub dodecahedron: one first-order mode, 31 self-stresses, shaky (the
    dense stress test says so), no flat vertex."""
    import warnings
    from freecad_origami.core.recipes import design_example
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return design_example("snub-dodecahedron").surface


def test_projected_stress_forms_have_the_dense_forms_norm(shaky_snub):
    """Σ (ωᵀ q)² over an orthonormal self-stress basis W (dense SVD) equals the squared
    norm of the projected forms at every mode combination: the same second-order test."""
    from freecad_origami.core.kinematics import projected_stress_forms, second_order_forms
    s = shaky_snub
    C, _ = compatibility_matrix(s, flat=False)
    fo = first_order(C, 1e-10, "dense")
    assert fo.n_modes >= 1 and fo.stresses.shape[1] > 0
    _, stress = second_order_forms(s, fo.modes, fo.stresses)
    proj = projected_stress_forms(s, C, fo.modes, fo.smax)
    assert 0 < len(proj) <= fo.n_modes * (fo.n_modes + 1) // 2
    rng = np.random.default_rng(3)
    for _ in range(5):
        c = rng.standard_normal(fo.n_modes)
        a = np.linalg.norm(np.einsum("kij,i,j->k", stress, c, c))
        b = np.linalg.norm(np.einsum("kij,i,j->k", proj, c, c))
        assert a > 1e-6 and abs(a - b) <= 1e-9 * a


def test_the_sparse_path_runs_the_stress_test(shaky_snub):
    from freecad_origami.core.analysis import analyze
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dense = analyze(shaky_snub, method="dense")
        sparse = analyze(shaky_snub, method="sparse")
    assert dense.classification == sparse.classification == "infinitesimal"
    assert "stress test" in sparse.reason and sparse.continuation is None
    assert sparse.second_order["method"] == "projected on the self-stresses"
    assert sparse.second_order["n_branches"] == 0
    assert any("projected on the self-stresses" in w for w in sparse.warnings)


def test_large_regular_states_take_the_sparse_path(monkeypatch):
    """Above SPARSE_REGULAR_MIN foldlines a state with no flat vertex is analysed sparse
    (the cliff of issue 16); the verdict is the dense one."""
    import warnings
    from freecad_origami.core.analysis import analyze, classify
    surf = G.miura(6, 6, H=0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dense = analyze(surf)
        monkeypatch.setattr(classify, "SPARSE_REGULAR_MIN", len(surf.foldlines) - 1)
        sparse = analyze(surf)
    assert dense.classification == sparse.classification == "finite"
    assert dense.dof == sparse.dof == 1
    assert dense.bar_joint and not sparse.bar_joint       # the dense cross-check only
    assert any("sparse analysis" in w for w in sparse.warnings)
    assert not any("sparse analysis" in w for w in dense.warnings)
    assert sparse.second_order["method"] == "projected on the self-stresses"
