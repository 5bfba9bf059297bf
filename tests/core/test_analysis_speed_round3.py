"""The third round of analysis speed (issue 14's "no real file over 5 s", issue 16's
BoxPleat targets): the folding corrector factorises its normal equations sparsely at every
size, builds the Jacobian's pattern once, orders large models on the vertex graph, compares
the rank only at the ends of an economical run, and in a run with a loosened target starts
each corrector with the last accepted state's factorisation. Each must leave the evidence as
it was: the matrices are compared entry by entry with the old construction, the solves with
a dense one, the frames and targets with the runs that factorise afresh; the verdicts of the
real files are pinned in test_external_verdicts.py."""
import math

import numpy as np
import pytest
import scipy.sparse as sp

from freecad_origami.core import folding as F
from freecad_origami.core import generators as G
from freecad_origami.core import sparse_spd
from freecad_origami.core.folding import RigidPanelModel, simulate_folding
from freecad_origami import tolerances as tol

GAMMA = math.radians(60.0)


def _coo_jacobian(model, X, free_only):
    """The Jacobian as the code before the cached pattern built it (COO → CSR each call)."""
    P = model.pairs
    d = (X[P[:, 0]] - X[P[:, 1]]) / model.scale
    vals = np.concatenate([np.column_stack([d, -d]).ravel(), model._vals_a])
    rows = np.concatenate([model._rows_p, model._rows_a])
    cols = np.concatenate([model._cols_p, model._cols_a])
    n = 3 * len(X)
    if free_only:
        new = np.full(n, -1)
        new[model.free_cols] = np.arange(len(model.free_cols))
        cols = new[cols]
        keep = cols >= 0
        rows, cols, vals, n = rows[keep], cols[keep], vals[keep], len(model.free_cols)
    return sp.coo_matrix((vals, (rows, cols)), shape=(model.n_rows, n)).tocsr()


@pytest.mark.parametrize("free_only", [True, False])
def test_the_cached_jacobian_pattern_gives_the_same_matrix(free_only):
    surf = G.miura(4, 5, H=0.4)                  # quads: affine rows too
    model = RigidPanelModel(surf, pin_panel=0)
    rng = np.random.default_rng(3)
    for _ in range(3):                                  # the template is reused
        X = surf.vertices + 0.05 * rng.standard_normal(surf.vertices.shape)
        J, J0 = model.jacobian(X, free_only=free_only), _coo_jacobian(model, X, free_only)
        assert J.shape == J0.shape
        assert np.array_equal(J.indptr, J0.indptr) and np.array_equal(J.indices, J0.indices)
        assert np.array_equal(J.data, J0.data)
    # a caller changing the returned matrix does not change the next one
    J.data[:] = 0.0
    J.indices[:] = 0
    assert np.array_equal(model.jacobian(X, free_only=free_only).data, J0.data)


def test_one_fold_angle_is_the_one_of_all():
    surf = G.miura(3, 3, H=0.5)
    model = RigidPanelModel(surf, pin_panel=0)
    allr = model.fold_angles(surf.vertices)
    for k in (0, 5, len(allr) - 1):
        assert model.fold_angles(surf.vertices, k)[0] == allr[k]


def test_the_corrector_factorises_sparsely_and_solves_as_dense(monkeypatch):
    surf = G.miura(12, 12, H=0.5)
    model = RigidPanelModel(surf, pin_panel=0)
    A, _ = F._augmented(model, surf.vertices, 0, None)
    # SPDFactor's 'auto' would go dense
    assert F.FOLD_SPARSE_MIN <= A.shape[1] <= sparse_spd.DENSE_MAX
    made = []
    real = sparse_spd.SPDFactor.__init__

    def seen(self, *a, **k):
        real(self, *a, **k)
        made.append(self.method)

    monkeypatch.setattr(sparse_spd.SPDFactor, "__init__", seen)
    rhs = np.random.default_rng(0).standard_normal(A.shape[0])
    x_auto = F._ls_solver(A)(rhs)
    x_dense = F._ls_solver(A, method="dense")(rhs)
    assert made == ["sparse", "dense"]
    assert np.max(np.abs(x_auto - x_dense)) <= 1e-9 * np.max(np.abs(x_dense))
    # a small model keeps the dense factor
    small = RigidPanelModel(G.miura(3, 3, H=0.5), pin_panel=0)
    As, _ = F._augmented(small, small.surface.vertices, 0, None)
    assert As.shape[1] < F.FOLD_SPARSE_MIN
    made.clear()
    F._ls_solver(As)
    assert made == ["dense"]


def test_the_vertex_graph_ordering_keeps_each_vertex_together(monkeypatch):
    surf = G.miura(6, 6, gamma=GAMMA)
    base = simulate_folding(surf, to_degrees=-40.0, frames=3)
    monkeypatch.setattr(F, "FOLD_ND_MIN", 1)
    model = RigidPanelModel(surf, pin_panel=0)
    perm = F._normal_ordering(model)
    n = len(model.free_cols)
    assert sorted(perm.tolist()) == list(range(n))     # a permutation of the columns
    triples = perm.reshape(-1, 3)
    assert np.array_equal(triples % 3, np.tile([0, 1, 2], (n // 3, 1)))
    assert np.all(triples // 3 == triples[:, :1] // 3)  # x, y, z of one vertex in a row
    res = simulate_folding(surf, to_degrees=-40.0, frames=3, model=model)
    assert res.stopped_because == "target"
    for a, b in zip(res.frames, base.frames):
        assert np.max(np.abs(a - b)) < 1e-8 * surf.scale


def _count_nullity(monkeypatch, values=None):
    calls = []
    real = F._nullity

    def counted(model, X, *a, **k):
        calls.append(1)
        if values is not None:
            return values[len(calls) - 1]
        return real(model, X, *a, **k)

    monkeypatch.setattr(F, "_nullity", counted)
    return calls


def test_the_economical_run_compares_the_rank_at_its_ends(monkeypatch):
    surf = G.miura(4, 4, gamma=GAMMA)
    calls = _count_nullity(monkeypatch)
    full = simulate_folding(surf, to_degrees=-30.0, frames=5, check_collisions=False)
    assert full.stopped_because == "target" and len(calls) == 5      # every frame
    calls.clear()
    thrifty = simulate_folding(surf, to_degrees=-30.0, frames=5, check_collisions=False,
                               grow_steps=True)
    assert thrifty.stopped_because == "target" and len(calls) == 2   # first and last
    # a change between the two ends is a bifurcation, named with both driver angles
    _count_nullity(monkeypatch, values=[1, 2])
    forked = simulate_folding(surf, to_degrees=-30.0, frames=5, check_collisions=False,
                              grow_steps=True)
    assert forked.stopped_because == "bifurcation" and not forked.success
    assert "1 → 2 modes" in forked.message and "between driver angle" in forked.message


def test_a_failing_economical_run_counts_no_rank(monkeypatch):
    surf = G.miura(4, 4, gamma=GAMMA)
    calls = _count_nullity(monkeypatch)
    res = simulate_folding(surf, to_degrees=-30.0, frames=5, check_collisions=False,
                           grow_steps=True, max_steps=2)
    assert res.stopped_because == "failure" and calls == []


def _loose_run(surf, monkeypatch, reuse):
    made = []
    real_ls, real_corr = F._ls_solver, F._corrector
    monkeypatch.setattr(F, "_ls_solver", lambda *a, **k: made.append(1) or real_ls(*a, **k))
    if not reuse:
        monkeypatch.setattr(F, "_corrector",
                            lambda *a, **k: real_corr(*a, **{**k, "solve0": None}))
    loose = 1e-5 * surf.scale
    res = simulate_folding(surf, to_degrees=40.0, frames=4, check_collisions=False,
                           grow_steps=True, residual_tol=loose, step_degrees=0.5)
    monkeypatch.undo()
    return res, len(made), loose


def test_a_loose_run_reuses_the_last_factorisation(monkeypatch):
    surf = G.miura(6, 6, H=0.5)
    fresh, n_fresh, loose = _loose_run(surf, monkeypatch, reuse=False)
    kept, n_kept, _ = _loose_run(surf, monkeypatch, reuse=True)
    assert fresh.stopped_because == kept.stopped_because == "target"
    assert n_kept < n_fresh / 2                       # 63 against 13 when written
    # every accepted chord step cut the residual as a Newton step does: no more iterations
    assert max(kept.newton_iterations) <= max(fresh.newton_iterations)
    assert max(kept.residuals) <= loose
    # a genuine motion: panels congruent and the driver where it was asked, frame by frame
    for X in kept.frames:
        assert F.panel_distance_error(surf, X) <= 10 * loose / surf.scale
    assert np.allclose([a[kept.driver] for a in kept.fold_angles],
                       [a[fresh.driver] for a in fresh.fold_angles], atol=1e-6)


def test_a_strict_run_factorises_as_before(monkeypatch):
    """A strict target is judged on Newton's own iterates: no earlier factorisation is
    handed to the corrector (a shaky drawing must not creep along at the tolerance)."""
    surf = G.miura(5, 5, H=0.5)
    handed = []
    real = F._corrector

    def spy(*a, **k):
        handed.append(k.get("solve0"))
        return real(*a, **k)

    monkeypatch.setattr(F, "_corrector", spy)
    res = simulate_folding(surf, to_degrees=40.0, frames=4, check_collisions=False,
                           grow_steps=True)
    assert res.stopped_because == "target" and handed
    assert all(s is None for s in handed)
    assert max(res.residuals) <= max(tol.STRICT_RESIDUAL * surf.scale,
                                     100 * tol.EPS * np.max(np.abs(surf.vertices)))
