"""The fit's time limit holds inside its steps, the sphere target, the mesh target's
closest-point search on points deep inside a closed target, and the mode counts of the
recipes and the fit without a dense SVD."""
import time

import numpy as np
import pytest

from freecad_origami.core.fitting import design_for_fitting, fit_to_target, fitting_state
from freecad_origami.core.patterns import make_pattern
from freecad_origami.core.targets import SphereTarget, _closest_on_triangles


class SlowTarget:
    """A target whose closest-point search costs ``cost`` CPU seconds a call (as on a fine
    tessellation with the points deep inside it); counts its calls."""

    def __init__(self, target, cost):
        self.target, self.cost, self.calls = target, cost, 0
        self.size = target.size

    def closest_points(self, P):
        self.calls += 1
        end = time.process_time() + self.cost
        while time.process_time() < end:
            pass
        return self.target.closest_points(P)


def _miura_and_tiny_sphere(at="centre"):
    """A folded 6 × 6 Miura and a sphere of radius a tenth of its diagonal, at the sheet's
    centre or at its corner (a Part sphere at the origin: the rigid alignment then takes six
    iterations, 13 closest-point searches)."""
    s = make_pattern("miura", rows=6, columns=6, fold=0.5)
    lo, hi = s.vertices.min(0), s.vertices.max(0)
    return s, SphereTarget(0.1 * float(np.linalg.norm(hi - lo)),
                           center=(lo + hi) / 2 if at == "centre" else lo)


def test_sphere_target_closest_points_exact():
    sph = SphereTarget(2.0, center=(1.0, -1.0, 0.5))
    rng = np.random.default_rng(4)
    P = rng.uniform(-5, 5, (50, 3))
    Q, N = sph.closest_points(P)
    assert np.allclose(np.linalg.norm(Q - sph.center, axis=1), 2.0)
    assert np.allclose(np.cross(P - Q, N), 0.0, atol=1e-12)
    assert sph.size == pytest.approx(4 * np.sqrt(3))
    Q, N = sph.closest_points(sph.center[None])
    assert np.allclose(N, [[0, 0, 1]]) and np.allclose(Q, sph.center + [0, 0, 2])
    mesh = sph.mesh(32, 16)
    assert sph.distances(mesh.vertices).max() < 1e-12


def test_mesh_closest_points_deep_inside_a_sphere_are_exact():
    """Points near the centre of a tessellated sphere have every sample within reach: the
    triangle-level search (bounding spheres and planes) must still find the nearest one."""
    mesh = SphereTarget(1.0).mesh(48, 24)
    rng = np.random.default_rng(5)
    P = rng.normal(size=(30, 3))
    P *= rng.uniform(0.0, 0.3, (30, 1)) / np.linalg.norm(P, axis=1)[:, None]
    P = np.vstack([P, [[0.0, 0.0, 0.0]], rng.uniform(-2, 2, (10, 3))])
    Q, _ = mesh.closest_points(P)
    brute = []
    for p in P:
        q, _ = _closest_on_triangles(np.tile(p, (mesh.n_triangles, 1)), mesh._A, mesh._B,
                                     mesh._C)
        brute.append(np.linalg.norm(q - p, axis=1).min())
    assert np.allclose(np.linalg.norm(Q - P, axis=1), brute, atol=1e-12)


@pytest.mark.parametrize("align", [True, False])
def test_a_slow_fit_stops_at_its_cpu_budget_and_says_why(align):
    """Each closest-point search costs 0.4 CPU s: with max_seconds=2 the fit may start no
    search after the budget is spent, in the rigid alignment (which used to run its 50
    iterations regardless) or in the drag steps (the budget was checked only before the
    search, so a step followed a late search)."""
    s, sphere = _miura_and_tiny_sphere("corner")
    state = fitting_state(s)
    slow = SlowTarget(sphere, 0.4)
    r = fit_to_target(state, slow, max_seconds=2.0, align=align)
    # 2 s / 0.4 s = 5 searches fit in the budget; the one that crosses it and the final
    # distances add 2 (the alignment alone used to make 13)
    assert slow.calls <= 8, slow.calls
    assert r.iterations <= 5
    assert not r.reached_tol and r.success          # constraints kept, distance not reached
    assert "time budget of 2 CPU s" in r.stopped_because
    assert "time budget" in r.message and any("time budget" in w for w in r.warnings)
    assert r.residual <= 1e-10


def test_tiny_sphere_fit_reports_how_far_it_got():
    """A 6 × 6 Miura on a sphere of a tenth of its diagonal cannot reach 0.2 %: the fit stops
    (short of its step limit) with the constraints kept and a reason."""
    s, sphere = _miura_and_tiny_sphere()
    r = fit_to_target(s, sphere.mesh(64, 32), max_seconds=2.0)
    assert r.success and not r.reached_tol
    assert r.iterations < 400 and r.stopped_because
    assert r.max_distance < r.initial_max_distance
    assert r.warnings and r.stopped_because in r.warnings[0]


def test_fitting_state_does_not_count_modes_design_for_fitting_does(monkeypatch):
    import freecad_origami.core.fitting as F
    calls = []
    real = F.weight_nullity
    monkeypatch.setattr(F, "weight_nullity", lambda st: calls.append(1) or real(st))
    s = make_pattern("miura", rows=4, columns=4, fold=0.5)
    st = fitting_state(s)
    assert calls == [] and st.max_residual() <= 1e-10
    d = design_for_fitting(s)
    assert calls == [1] and d.first_order_modes >= 1
    assert np.allclose(d.state.X, st.X)


@pytest.mark.parametrize("name", ["snub-dodecahedron", "tower", "tube", "square-tube",
                                  "miura", "curved"])
def test_recipe_mode_counts_agree_with_the_dense_svd(name):
    from freecad_origami.core.recipes import design_example
    from freecad_origami.core.solver import weight_modes
    d = design_example(name)
    k, _, _, gap = weight_modes(d.state)
    assert d.first_order_modes == k >= 1
    # the gap is smallest kept / largest dropped singular value; a dropped value at round-off
    # (gap above 1e8) is noise in either method, so there only the decade is compared
    if np.isinf(gap) or gap > 1e8:
        assert np.isinf(d.mode_gap) == np.isinf(gap)
        assert np.isinf(gap) or abs(np.log10(d.mode_gap / gap)) < 2, (d.mode_gap, gap)
    else:
        assert d.mode_gap == pytest.approx(gap, rel=1e-3)


def test_fitted_design_and_freeform_counts_agree_with_the_dense_svd():
    from freecad_origami.core.fitting import fitted_design
    from freecad_origami.core.recipes import design_example, freeform_variation
    from freecad_origami.core.solver import weight_modes
    from freecad_origami.core.targets import cylinder_over
    s = make_pattern("miura", rows=4, columns=4, fold=0.5)
    d = design_for_fitting(s)
    assert d.first_order_modes == weight_modes(d.state)[0]
    fit = fit_to_target(d, cylinder_over(s), max_seconds=5)
    out = fitted_design(d, fit)
    assert out.first_order_modes == weight_modes(out.state)[0] >= 1
    free = freeform_variation(design_example("snub-dodecahedron"), steps=5)
    assert free.first_order_modes == weight_modes(free.state)[0] >= 1
