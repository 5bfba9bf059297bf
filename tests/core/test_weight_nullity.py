"""The sparse count of first-order weight modes (core/weight_nullity.py) against the dense
SVD of solver.weight_modes: the same integer, on designs and on matrices of known rank."""
import numpy as np
import pytest
import scipy.sparse as sp

from freecad_origami import tolerances as tol
from freecad_origami.core.design import DesignState
from freecad_origami.core.examples.patterns import miura
from freecad_origami.core.examples.tessellations import waterbomb
from freecad_origami.core.examples.resch import resch_triangle
from freecad_origami.core.solver import initial_solution, weight_modes
from freecad_origami.core.weight_nullity import nullity, weight_nullity


def _dense_count(A):
    s = np.linalg.svd(A.toarray(), compute_uv=False)
    s = np.concatenate([s, np.zeros(max(0, A.shape[1] - len(s)))])
    return int(np.sum(s <= tol.WEIGHT_MODE_REL * s.max()))


def _scaled(state):
    return sp.csr_matrix(state.weight_jacobian()) * float(state.alpha)


@pytest.mark.parametrize("k_true", [0, 1, 3, 9])
def test_known_rank_sparse_matrix(k_true):
    rng = np.random.default_rng(7 + k_true)
    m, E = 900, 600
    R = sp.random(m, E, density=0.01, random_state=rng, format="csc") + sp.eye(m, E)
    R = R.tolil()
    for j in range(k_true):  # column j becomes a combination of two others: rank drops by one
        a, b = E - 1 - 2 * j, E - 2 - 2 * j
        R[:, j] = 0.7 * R[:, a].toarray() - 1.3 * R[:, b].toarray()
    A = sp.csr_matrix(R)
    k, gap, method = nullity(A)
    assert method == "sparse"
    assert k == k_true == _dense_count(A)
    if k:
        assert gap > 1e6


def test_more_columns_than_rows_counts_every_free_column():
    rng = np.random.default_rng(3)
    A = sp.random(450, 520, density=0.02, random_state=rng, format="csr") + sp.eye(450, 520)
    k, _, method = nullity(A)
    assert method == "sparse"
    assert k == 70 == _dense_count(sp.csr_matrix(A))


def _designs():
    yield "miura-15-solved", initial_solution(DesignState(miura(15, 15, H=0.5))).state
    yield "miura-8-unsolved", DesignState(miura(8, 8, H=0.5))
    yield "waterbomb", initial_solution(DesignState(waterbomb(3, 3))).state
    yield "resch", DesignState(resch_triangle(3, 3))


@pytest.mark.parametrize("name,state", list(_designs()), ids=lambda v: v if isinstance(v, str) else "")
def test_same_count_as_weight_modes(name, state):
    k_dense = weight_modes(state)[0]
    k, gap, method = nullity(_scaled(state), sparse_min=10)
    assert method == "sparse", name
    assert k == k_dense, name
    assert weight_nullity(state)[0] == k_dense


def test_miura_above_the_dense_threshold_takes_the_sparse_path():
    st = initial_solution(DesignState(miura(15, 15, H=0.5))).state
    A = _scaled(st)
    assert A.shape[1] > tol.NULLITY_SPARSE_MIN
    k, gap, method = nullity(A)
    assert (k, method) == (1, "sparse")
    k_dense, _, _, gap_dense = weight_modes(st)
    assert k_dense == 1
    # both gaps are the kept value over a rounding-level one: the same order of magnitude
    assert 0.1 < gap / gap_dense < 10


def test_a_wide_multiple_null_space_is_counted_whole():
    """A rigid-panel Jacobian has more columns than rows and a null space of a few hundred
    (the folded waterbomb's flexes): shift-invert Lanczos returns a multiple eigenvalue only
    as often as rounding splits it, and the sparse count came out 91 of 221 here. The count
    is checked (no fewer than columns − rows, no null direction missed) and decided densely
    when the check fails: the same integer as the dense SVD and the folding simulator's own
    rank count."""
    from freecad_origami.core.folding import _nullity
    from freecad_origami.core.rigid_panels import RigidPanelModel
    s = waterbomb(8, 8)
    model = RigidPanelModel(s, pin_panel=0)
    J = sp.csr_matrix(model.jacobian(s.vertices))
    assert J.shape[0] < J.shape[1] > tol.NULLITY_SPARSE_MIN
    k, gap, method = nullity(J, tol.NULLITY_REL)
    s_all = np.linalg.svd(J.toarray(), compute_uv=False)
    dense = J.shape[1] - int(np.sum(s_all > tol.NULLITY_REL * s_all.max()))
    assert k == dense == _nullity(model, s.vertices) == 221
    assert gap > 1e6


def test_a_missed_null_space_too_large_for_the_dense_svd_is_an_error():
    from freecad_origami.core.rigid_panels import RigidPanelModel
    from freecad_origami.errors import SolverError
    s = waterbomb(8, 8)
    J = RigidPanelModel(s, pin_panel=0).jacobian(s.vertices)
    with pytest.raises(SolverError, match="missed part of a multiple null space"):
        nullity(J, tol.NULLITY_REL, dense_limit=100)
