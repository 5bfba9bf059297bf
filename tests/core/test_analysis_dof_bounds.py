"""Honest degrees of freedom (issue 14): a 'finite' verdict from a folding run along a
second-order branch confirms one motion (dof ≥ 1); the first-order modes of the folded
states bound the freedom there from above. The report says both (``dof_bounds``,
``dof_evidence``) and warns when the claimed ``dof`` is above what was confirmed. The upper
bound is checked independently with the bar-and-joint model (core/rigidity.py) at the
frames the analysis's motion reaches."""
import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.core import generators as G
from freecad_origami.core.analysis import analyze
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.rigidity import first_order_analysis

EXTERNAL = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "external"


def _analyze(s):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return analyze(s)


def _fold_like_the_analysis(s, branch):
    """The strict run of the analysis's evidence (continuation._fold_a_little), frames kept."""
    rates = np.asarray(branch.rates, float)
    k = int(np.argmax(np.abs(rates)))
    rho = math.degrees(float(s.fold_angles[s.foldlines[k]]))
    if abs(rho + math.copysign(6.0, rates[k])) >= 180.0:
        rates = -rates
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_folding(s, to_degrees=rho + math.copysign(6.0, rates[k]), frames=4,
                                driver=int(s.foldlines[k]),
                                branch=dataclasses.replace(branch, rates=rates),
                                step_degrees=2.0, check_collisions=False,
                                stop_at_flat_folded=False, grow_steps=True,
                                follow_secant=True)


def test_a_one_dof_miura_is_confirmed_between_its_bounds():
    s = G.miura(4, 4)
    rep = _analyze(s)
    assert (rep.classification, rep.dof) == ("finite", 1)
    assert rep.dof_bounds == [1, 1]
    assert "1 and 1 first-order modes" in rep.dof_evidence
    assert not [w for w in rep.warnings if "not confirmed" in w]
    assert rep.to_dict()["dof_bounds"] == [1, 1]


@pytest.mark.skipif(not (EXTERNAL / "fold-spec" / "box.fold").is_file(),
                    reason="../shared/data/external missing")
def test_a_dof_above_the_folded_states_modes_is_not_claimed_as_confirmed():
    """fold-spec's box.fold: 12 first-order modes satisfy the second-order conditions at
    its start, but its folded states have 11 flexes (bar-and-joint, independent code)."""
    s = io.read(EXTERNAL / "fold-spec" / "box.fold")
    rep = _analyze(s)
    assert (rep.classification, rep.dof) == ("finite", 12)
    assert rep.dof_bounds == [1, 11]
    assert "dof 12 is not confirmed" in rep.dof_evidence
    assert any(w.startswith("dof 12 is not confirmed") for w in rep.warnings)
    res = _fold_like_the_analysis(s, rep.second_order["branches"][0])
    assert res.stopped_because == "target" and res.modes_at_ends == (11, 11)
    for X in (res.frames[1], res.frames[-1]):
        assert first_order_analysis(s.with_vertices(X)).first_order_modes == 11


def test_an_uncounted_upper_bound_is_said(monkeypatch):
    """Where the folded states' modes are not counted (large models: no dense count), the
    report says dof ≥ 1 only, and a dof above 1 gets the warning."""
    from freecad_origami.core import folding as F
    s = G.miura(4, 4)
    monkeypatch.setattr(F, "_nullity", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("no rank count expected")))
    real = F.simulate_folding

    def no_rank(*a, **k):
        return real(*a, **{**k, "check_rank": False})

    import freecad_origami.core.analysis.continuation as CT
    monkeypatch.setattr(CT, "simulate_folding", no_rank)
    rep = _analyze(s)
    assert (rep.classification, rep.dof) == ("finite", 1)
    assert rep.dof_bounds == [1, None]
    assert "were not counted" in rep.dof_evidence
    assert not [w for w in rep.warnings if "not confirmed" in w]    # dof 1 is confirmed
