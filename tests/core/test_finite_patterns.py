"""Paper §5 (Fig. 8): a bi-directionally flat-foldable quadrivalent crease pattern, made
finitely rigid-foldable by imposing Eq. 10 with developability and flat-foldability, folds by
simulation from flat to beyond 120°; the input before the condition does not (Fig. 8a vs 8b).
The panel congruence along the motion is measured independently (pairwise distances)."""
import os

import numpy as np
import pytest

from freecad_origami import io
from freecad_origami.core import generators as gen
from freecad_origami.core.analysis import analyze
from freecad_origami.core.folding import simulate_folding
from freecad_origami.core.recipes import design_surface
from surface_checks import congruence_error as _max_congruence_error

SHARED = os.environ.get("ORIGAMI_SHARED", os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared"))
MIURA_SVG = os.path.join(SHARED, "data", "external", "origami-simulator", "miura-ori.svg")


def _fold_check(designed, min_degrees=120.0):
    res = simulate_folding(designed, to_degrees=None, frames=12)
    assert res.frames, res.message
    largest = max(np.abs(a).max() for a in res.fold_angles)
    assert largest >= min_degrees, (res.stopped_because, largest, res.message)
    assert max(res.residuals) <= 1e-10 * designed.scale
    assert _max_congruence_error(designed, res.frames) <= 1e-10
    return res


def test_curved_pattern_becomes_finitely_foldable():
    raw = gen.curved_pattern()
    before = analyze(raw)
    assert before.classification != "finite"          # Fig. 8a: developable, flat-foldable, stuck
    d = design_surface(raw, name="curved", preset="curved")
    after = analyze(d.surface)
    assert after.classification == "finite" and after.dof >= 1   # Fig. 8b
    s = d.surface
    iv = s.interior_vertices
    assert np.abs(s.angle_defects[iv]).max() <= 1e-9
    assert np.nanmax(s.kawasaki_error()[iv]) <= 1e-9
    _fold_check(s)


def test_imported_svg_miura_goes_through_the_same_pipeline():
    raw = io.read(MIURA_SVG, snap=True)
    d = design_surface(raw, name="miura-ori.svg")
    assert d.success and d.state.equilibrium_residual() <= 1e-10
    assert analyze(d.surface).classification == "finite"
    _fold_check(d.surface)
