"""The second-order forms built factored (kinematics/closure_forms.py) are the forms of the
old dense construction: every closure row's m × m form N_vᵀ A N_v in one rows × m × m array,
then contracted with the normals of the flat vertices, the hole directions and the
self-stresses. That construction is kept here as the reference (``reference_forms``); the
product never builds the rows × m × m array."""
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami import tolerances as tol
from freecad_origami.core.kinematics import (auto_rank_tol, compatibility_matrix,
                                             first_order, hole_second_order_forms,
                                             locally_flat_vertices, quadratic_cone_branches,
                                             second_order_forms, surface_precision,
                                             vertex_second_order_forms)
from freecad_origami.core.kinematics import closure_forms
from freecad_origami.core.kinematics.closure_forms import ClosureForms
from freecad_origami.core import generators as G
from test_analysis import _flat_ring

ROOT = Path(__file__).resolve().parents[2]
EXTERNAL = ROOT.parent / "shared" / "data" / "external"
need_data = pytest.mark.skipif(not EXTERNAL.is_dir(), reason=f"{EXTERNAL} missing")


def reference_rows(surface, N):
    """Every closure row's form on the modes, vertex by vertex (the session-5 loop)."""
    m = N.shape[1]
    forms = vertex_second_order_forms(surface)
    hforms = hole_second_order_forms(surface) if surface.holes else []
    nv = 3 * len(forms)
    B = np.zeros((nv + 6 * len(hforms), m, m))
    for i, (ks, A) in enumerate(forms):
        Nv = N[ks]
        B[3 * i:3 * i + 3] = np.matmul(Nv.T[None], np.matmul(A, Nv[None]))
    for hi, (ks, A, xi) in enumerate(hforms):
        if len(ks):
            Nh = N[ks]
            B[nv + 6 * hi:nv + 6 * hi + 6] = np.matmul(Nh.T[None], np.matmul(A, Nh[None]))
    return B, forms, hforms


def reference_forms(surface, N, W, rel_flat):
    """The dense construction the product used before (session 5)."""
    m = N.shape[1]
    B, forms, hforms = reference_rows(surface, N)
    nv = 3 * len(forms)
    triv = []
    flat_idx, normals = locally_flat_vertices(surface, None, rel_flat)
    for i, nrm in zip(flat_idx, normals):
        triv.append(np.tensordot(nrm, B[3 * i:3 * i + 3], axes=1))
    for hi, (ks, A, xi) in enumerate(hforms):
        r0 = nv + 6 * hi
        if len(ks):
            _, sv, Vt = np.linalg.svd(xi, full_matrices=True)
            rank = int(np.sum(sv > rel_flat * max(float(sv[0]), tol.TINY)))
            dirs = Vt[rank:]
        else:
            dirs = np.eye(6)
        for d in dirs:
            triv.append(np.tensordot(d, B[r0:r0 + 6], axes=1))
    trivial = np.asarray(triv, float).reshape(-1, m, m)
    if W is None or np.size(W) == 0:
        return trivial, np.zeros((0, m, m))
    return trivial, np.tensordot(np.asarray(W, float)[:len(B)], B, axes=(0, 0))


def _modes(surface):
    prec = surface_precision(surface)
    rank_tol = auto_rank_tol(prec)
    C, _ = compatibility_matrix(surface, flat=False)
    fo = first_order(C, rank_tol, "dense")
    return fo.modes, fo.stresses, max(rank_tol, tol.FLAT_VERTEX_REL)


def _read(rel):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return io.read(EXTERNAL / rel)


SURFACES = {
    "ring with a hole": lambda: _flat_ring(8, 0.15),
    "square tube": lambda: G.square_tube(),
    "folded Miura": lambda: G.miura(3, 3, gamma=math.radians(60), H=0.5),
    "flat Miura": lambda: G.miura(4, 3, gamma=math.radians(60), H=0.0),
}


def _cases():
    cases = [pytest.param(f, id=k) for k, f in SURFACES.items()]
    for rel in ("fold-spec/box.fold", "origami-simulator/mapfold.svg",
                "origami-simulator/waterbomb.svg"):
        cases.append(pytest.param(lambda rel=rel: _read(rel), id=rel,
                                  marks=need_data))
    return cases


@pytest.mark.parametrize("make", _cases())
def test_forms_equal_the_dense_construction(make):
    """Dense forms, factored residual and Jacobian, and the 'any entry above a level' test
    all agree with the old construction to rounding."""
    s = make()
    N, W, rel_flat = _modes(s)
    m = N.shape[1]
    ref_t, ref_s = reference_forms(s, N, W, rel_flat)
    new_t, new_s = second_order_forms(s, N, W, rel_flat=rel_flat)
    assert new_t.shape == ref_t.shape and new_s.shape == ref_s.shape
    scale = max(1.0, float(np.max(np.abs(ref_s), initial=0.0)))
    assert np.max(np.abs(new_t - ref_t), initial=0.0) <= 1e-13 * scale
    assert np.max(np.abs(new_s - ref_s), initial=0.0) <= 1e-13 * scale
    ft, fs = second_order_forms(s, N, W, rel_flat=rel_flat, factored=True)
    assert isinstance(ft, ClosureForms) and (len(ft), len(fs)) == (len(ref_t), len(ref_s))
    both = ft.stack(fs)
    ref = np.concatenate([ref_t, ref_s])
    assert both.shape == ref.shape
    assert np.max(np.abs(both.dense() - ref), initial=0.0) <= 1e-13 * scale
    rng = np.random.default_rng(7)
    for _ in range(3):
        c = rng.standard_normal(m)
        q, Qc = both.residual(c)
        assert q.shape == (len(ref),) and Qc.shape == (len(ref), m)
        if len(ref):
            assert np.max(np.abs(q - np.einsum("kij,i,j->k", ref, c, c))) <= 1e-12 * scale
            assert np.max(np.abs(Qc - np.einsum("kij,j->ki", ref, c))) <= 1e-12 * scale
    for forms in (ft, fs):
        dense = forms.dense()
        top = float(np.max(np.abs(dense), initial=0.0))
        levels = [0.0, 10 * top + 1, tol.TINY]
        if top > 1e-12 * scale:         # forms that are not rounding noise
            levels += [0.5 * top, 0.999 * top, 1.001 * top]
        for level in levels:
            assert forms.max_abs_exceeds(level) == bool(dense.size and top > level)


@pytest.mark.parametrize("make", _cases()[:4])
def test_closure_vectors_equal_the_vertex_loop(make):
    """The rows' forms of the projected stress test (batched by degree) are the loop's."""
    from freecad_origami.core.kinematics.second_order import _closure_vectors
    s = make()
    N, _, _ = _modes(s)
    B, _ = _closure_vectors(s, N)
    ref, _, _ = reference_rows(s, N)
    assert B.shape == ref.shape
    assert np.max(np.abs(B - ref), initial=0.0) <= 1e-14 * max(1.0, np.max(np.abs(ref)))


def test_a_level_between_the_bounds_is_decided_exactly():
    """Between the diagonal (lower) and the norm (upper) bound the dense forms decide."""
    s = _flat_ring(8, 0.15)
    N, W, rel_flat = _modes(s)
    ft, _ = second_order_forms(s, N, W, rel_flat=rel_flat, factored=True)
    d = ft.dense()
    top = float(np.max(np.abs(d)))
    diag = float(np.max(np.abs(np.einsum("kii->ki", d))))
    assert diag < top                   # off-diagonal entries are the largest here
    for level in (0.5 * (diag + top), top * (1 - 1e-9), top * (1 + 1e-9)):
        assert ft.max_abs_exceeds(level) == (top > level)


@need_data
@pytest.mark.parametrize("rel", ["origami-simulator/waterbomb.svg",
                                 "origami-simulator/mapfold.svg", "fold-spec/box.fold"])
@pytest.mark.parametrize("evaluate", ["factored", "auto"])
def test_branches_equal_those_of_the_dense_forms(rel, evaluate, monkeypatch):
    """The multi-start search on the factored forms finds the branches it finds on the
    old dense forms: same count, search record and dimensions; an isolated branch (tangent
    dimension ≤ 1) has the same rates to rounding. On a family (dimension ≥ 2) the point
    reached depends on rounding already in the old code (the damped step weighs the
    Jacobian's rounding-level singular directions), so there each branch is checked to
    solve the other construction's forms."""
    if evaluate == "factored":          # never through a dense copy, however small
        monkeypatch.setattr(closure_forms, "DENSE_EVAL_ENTRIES", 0)
    s = _read(rel)
    N, W, rel_flat = _modes(s)
    ref_t, ref_s = reference_forms(s, N, W, rel_flat)
    ft, fs = second_order_forms(s, N, W, rel_flat=rel_flat, factored=True)
    guide = np.sign(s.fold_angles[s.foldlines])
    q_rel = tol.SECOND_ORDER_MIN
    for dense, fact in ((ref_t, ft), (np.concatenate([ref_t, ref_s]), ft.stack(fs))):
        a = quadratic_cone_branches(dense, N, guide=guide, rel=q_rel)
        b = quadratic_cone_branches(fact, N, guide=guide, rel=q_rel)
        assert a.search == b.search
        assert len(a.branches) == len(b.branches)
        assert sorted(x.tangent_dim for x in a.branches) == \
            sorted(y.tangent_dim for y in b.branches)
        for x in a.branches:
            if x.tangent_dim <= 1:
                assert min(np.max(np.abs(x.rates - y.rates)) for y in b.branches) <= 1e-8
        for y in b.branches:
            c = N.T @ y.rates
            c /= np.linalg.norm(c)
            assert np.max(np.abs(np.einsum("kij,i,j->k", dense, c, c))) <= q_rel
        assert a.min_residual <= q_rel and b.min_residual <= q_rel
