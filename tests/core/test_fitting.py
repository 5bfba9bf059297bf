"""Fitting a design to a target surface (issue #17): targets, the fit, its acceptance."""
import numpy as np
import pytest

from freecad_origami.core.fitting import FitResult, fit_to_target, fitting_state
from freecad_origami.core.patterns import make_pattern
from freecad_origami.core.targets import (CylinderTarget, MeshTarget, SaddleTarget,
                                          _closest_on_triangles)
from freecad_origami.errors import DesignError, InvalidSurfaceError


def _brute_force(target, P):
    out = []
    A, B, C = target._A, target._B, target._C
    for p in P:
        Q, _ = _closest_on_triangles(np.tile(p, (len(A), 1)), A, B, C)
        out.append(np.linalg.norm(Q - p, axis=1).min())
    return np.array(out)


def test_mesh_target_closest_points_are_exact_and_on_the_triangles():
    saddle = SaddleTarget(0.05, half=3.0)
    mesh = saddle.mesh(12)
    rng = np.random.default_rng(1)
    P = rng.uniform(-4, 4, (80, 3))
    Q, N = mesh.closest_points(P)
    d = np.linalg.norm(Q - P, axis=1)
    assert np.allclose(d, _brute_force(mesh, P), atol=1e-12)
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)
    # the closest points lie on the (exact) saddle only up to the tessellation's chords
    assert saddle.distances(Q).max() < 0.02


def test_analytic_targets_closest_points_are_feet_of_perpendiculars():
    cyl = CylinderTarget(5.0, axis=(0, 1, 0), center=(1, 0, -5))
    rng = np.random.default_rng(2)
    P = rng.uniform(-2, 2, (40, 3))
    Q, N = cyl.closest_points(P)
    Y = Q - np.array([1, 0, -5])
    assert np.allclose(np.hypot(Y[:, 0], Y[:, 2]), 5.0)
    # P − Q is along the normal
    assert np.allclose(np.cross(P - Q, N), 0.0, atol=1e-12)
    sad = SaddleTarget(0.1, half=2.0)
    Q, N = sad.closest_points(P)
    assert np.allclose(Q[:, 2], 0.1 * Q[:, 0] * Q[:, 1], atol=1e-12)
    assert np.allclose(np.cross(P - Q, N), 0.0, atol=1e-10)


def test_bad_targets_are_named():
    with pytest.raises(InvalidSurfaceError, match="triangle"):
        MeshTarget(np.zeros((3, 3)) + np.eye(3), [[0, 1, 5]])
    with pytest.raises(InvalidSurfaceError, match="closest_points"):
        fit_to_target(make_pattern("miura", fold=0.5), object())
    with pytest.raises(DesignError, match="flat"):
        fit_to_target(make_pattern("miura"), CylinderTarget(10.0))


def _miura(rows=10, columns=10, fold=0.5):
    return make_pattern("miura", rows=rows, columns=columns, fold=fold)


def test_fit_small_miura_to_a_cylinder_keeps_the_constraints():
    s = _miura(4, 4)
    lo, hi = s.vertices.min(0), s.vertices.max(0)
    c = (lo + hi) / 2
    R = 2.0 * float(np.linalg.norm(hi - lo))
    tg = CylinderTarget(R, axis=(0, 1, 0), center=(c[0], 0, c[2] - R),
                        height=(lo[1], hi[1]), angles=(-100, -80))
    r = fit_to_target(s, tg, max_seconds=60)
    assert isinstance(r, FitResult)
    assert r.success, r.message
    assert r.residual <= 1e-10
    assert r.max_distance < r.initial_max_distance
    assert r.constraints[:4] == ["equilibrium", "planarity", "developability",
                                 "flat-foldability"]
    d = r.to_dict()
    assert d["max_distance"] == r.max_distance and "surface" not in d
