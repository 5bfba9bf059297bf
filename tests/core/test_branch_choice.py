"""The branch and the driver a folding from flat takes are chosen by rules on the branches' own
numbers, never by the signs or the order LAPACK happens to return (issue 16): simpleVertex.svg
has two second-order branches agreeing with 3 of its 4 letters, and a flat Miura pattern many
foldlines of the same largest rate; numpy 1.24 and 2.x used to fold the first to opposite sides
and drive the second by different foldlines. This file runs in both core tiers (the venv's
numpy 2.x and Debian's numpy 1.24), so each pinned value below is the same on both."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import io, tolerances as tol
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.kinematics import Branch, singular_branches
from freecad_origami.core.kinematics.second_order import _branch, branch_order
from freecad_origami.core.linalg import largest_entry
from freecad_origami.core.patterns import make_pattern

SIM = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "external" / \
    "origami-simulator"


def _signs(s):
    a = s.assignment[s.foldlines]
    return np.where(a == "V", 1.0, np.where(a == "M", -1.0, 0.0))


def test_largest_entry_breaks_ties_by_the_lowest_index():
    assert largest_entry([0.5, -1.0, 1.0 - 1e-12, 1.0]) == 1
    assert largest_entry([0.5, 1.0 - 1e-3, -1.0]) == 2
    assert largest_entry([3.0]) == 0


def test_orientation_does_not_depend_on_the_sign_of_the_solution_or_of_its_zeros():
    """Both orientations agree with 3 of 4 letters: the driver (largest rate, lowest index)
    folds as its letter says, whatever sign the solver gave c or its rounding-sized zeros."""
    N = np.eye(4)
    g = np.array([-1.0, -1.0, -1.0, 1.0])            # M M M V
    picks = set()
    for c in ([1e-17, -1e-17, 1.0, 1.0], [-1e-17, 1e-17, -1.0, -1.0],
              [-1e-17, -1e-17, 1.0, 1.0 - 1e-13]):
        b = _branch(N, np.array(c), 0.0, 1, g)
        assert b.sign_agreement == 0.75
        picks.add(tuple(np.round(b.rates, 9) + 0.0))
    assert picks == {(0.0, 0.0, -1.0, -1.0)}
    # without a guide the driver rate is positive
    b = _branch(N, np.array([0.0, -0.5, -1.0, 1.0]), 0.0, 1, None)
    assert b.rates[2] == 1.0


def test_equal_agreement_is_ordered_on_the_rates_not_the_residual():
    a = Branch(rates=np.array([1.0, 0.0, 0.5]), residual=1e-16, tangent_dim=1,
               sign_agreement=0.75)
    b = Branch(rates=np.array([0.0, 1.0, 0.5]), residual=1e-17, tangent_dim=1,
               sign_agreement=0.75)
    best = Branch(rates=np.array([0.0, 1.0, 0.5]), residual=1e-13, tangent_dim=1,
                  sign_agreement=1.0)
    for order in ([a, b, best], [b, a, best], [best, b, a]):
        assert sorted(order, key=branch_order) == [best, a, b]
    # rates equal to BRANCH_TIE_REL are the same key whatever the residual
    c = Branch(rates=np.array([1.0, 1e-3 * tol.BRANCH_TIE_REL, 0.5]), residual=0.0,
               tangent_dim=1, sign_agreement=0.75)
    assert branch_order(c) == branch_order(a)


def test_flat_miura_is_driven_by_the_same_foldline_with_every_numpy():
    s = make_pattern("miura", fold=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=150, frames=2)
    br = singular_branches(s, guide=_signs(s), n_starts=4).branches[0]
    assert br.sign_agreement == 1.0
    k = largest_entry(br.rates)
    # the lowest foldline among the tied largest rates drives: edge 3 (numpy 1.24 took 25,
    # numpy 2.x 21 — both tied with it)
    assert res.driver == int(s.foldlines[k]) == 3
    assert np.sum(np.abs(br.rates) >= 1.0 - tol.BRANCH_TIE_REL) > 1
    assert res.success and abs(res.fold_angles[-1][3] + 150.0) < 1e-6   # M: folds to −150


@pytest.mark.skipif(not (SIM / "simpleVertex.svg").is_file(), reason="external data missing")
def test_simple_vertex_folds_to_the_same_side_with_every_numpy():
    s = io.read(str(SIM / "simpleVertex.svg"))
    g = _signs(s)
    br = singular_branches(s, guide=g, n_starts=4).branches
    assert [b.sign_agreement for b in br] == [0.75, 0.5]
    first = np.round(br[0].rates, 6) + 0.0
    assert first.tolist() == [0.0, 0.0, -1.0, -1.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(s, to_degrees=150, frames=3)
    # the driver, foldline 2 (edge 6, M), folds as its letter says: to −150°, mirrored target
    assert res.driver == 6 and s.assignment[6] == "M"
    assert abs(res.fold_angles[-1][6] + 150.0) < 1e-6
    assert any("would fold the mirror image" in w for w in res.warnings)


def test_folded_start_driver_does_not_depend_on_rounding():
    """A folded Miura pattern has nine foldlines of equal largest |fold angle|, mountains
    and valleys. np.argmax took the one rounding made largest: foldline 1 (a valley) as
    generated, another (and another sign) after a change of the coordinates in their last
    digits. Now the lowest foldline of the tie drives, whatever the rounding."""
    s = make_pattern("miura", rows=3, columns=4, fold=0.3)
    rho = np.abs(s.fold_angles[s.foldlines])
    tied = np.flatnonzero(rho >= rho.max() * (1.0 - tol.BRANCH_TIE_REL))
    assert len(tied) > 2 and len(set(np.sign(s.fold_angles[s.foldlines[tied]]))) == 2
    rng = np.random.default_rng(7)
    drivers = set()
    for i in range(6):
        X = s.vertices * (1.0 + (4e-16 * rng.standard_normal(s.vertices.shape) if i else 0.0))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = simulate_folding(s.with_vertices(X), frames=1, check_rank=False)
        drivers.add(res.driver)
    assert drivers == {int(s.foldlines[tied[0]])}
    # asked for a target, the lowest of the tied folds with its sign drives (no mirrored
    # target, no warning)
    for want in (-100.0, 100.0):
        same = [j for j in tied if np.sign(s.fold_angles[s.foldlines[j]]) == np.sign(want)]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            res = simulate_folding(s, to_degrees=want, frames=2, check_rank=False)
        assert res.driver == int(s.foldlines[same[0]])
        assert abs(res.fold_angles[-1][res.driver] - want) < 1e-9
