"""Issue acceptance for fabrication on the designed examples: the thick panels of the shaky snub
dodecahedron (a shaky polyhedron has no finite motion: its one state is the sample) and of a
folded Miura along its simulated motion do not interpenetrate; the check can fail."""
import numpy as np
import pytest

from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.generators import make_example
from freecad_origami.core.recipes import design_example
from freecad_origami.fabrication.thick import thick_panels, interference


@pytest.fixture(scope="module")
def snub():
    return design_example("snub-dodecahedron").surface


@pytest.mark.parametrize("method", ["tapered", "offset"])
def test_snub_design_thick_panels_do_not_interpenetrate(snub, method):
    t = 0.03 * snub.scale
    fn = lambda S: thick_panels(S, t, method=method)
    tp = fn(snub)
    assert len(tp.solids) == snub.n_panels == 92
    assert all(p.is_valid for p in tp.solids)
    rep = interference([snub], fn)
    assert rep.ok, (rep.pair, rep.min_clearance)
    assert rep.min_clearance >= -1e-9 * snub.scale


def test_untrimmed_thick_panels_are_caught(snub):
    # ten times thicker and no bevels (ρ_max ≈ 0): the valley grooves must collide
    fn = lambda S: thick_panels(S, 0.3 * S.scale, method="tapered", rho_max=1e-3)
    rep = interference([snub], fn)
    assert not rep.ok and rep.min_clearance < -1e-3 * snub.scale


def test_folded_miura_thick_panels_along_the_motion():
    s = make_example("miura-folded")
    res = simulate_folding(s, to_degrees=150.0, frames=8)
    assert res.frames and max(np.abs(a).max() for a in res.fold_angles) >= 149.0
    frames = res.surfaces()
    t = 0.02 * s.scale
    fn = lambda S: thick_panels(S, t, frames=frames)
    rep = interference(frames, fn)
    assert rep.ok, (rep.frame, rep.pair, rep.min_clearance)
    assert len(rep.per_frame) == len(frames)
