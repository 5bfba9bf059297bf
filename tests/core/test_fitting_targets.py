"""Fitting: reading STEP targets of any scale (a bounded tessellation) and the fit's report of
its rigid alignment and of how much of the target the design covers."""
import numpy as np
import pytest

from freecad_origami import tolerances as tol
from freecad_origami.core.fitting import fit_to_target
from freecad_origami.core.patterns import make_pattern
from freecad_origami.core.targets import MeshTarget, saddle_over
from freecad_origami.errors import FileFormatError


def _miura():
    return make_pattern("miura", rows=4, columns=4, fold=0.5)


@pytest.fixture(scope="module")
def steps(tmp_path_factory):
    cq = pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")
    d = tmp_path_factory.mktemp("targets")
    cq.exporters.export(cq.Workplane("XY").sphere(0.01), str(d / "tiny.step"))
    cq.exporters.export(cq.Workplane("XY").sphere(5.0), str(d / "sphere5.step"))
    # every edge filleted: the 8 corner faces are 0.01-radius sphere patches
    cq.exporters.export(cq.Workplane().box(10, 10, 10).edges().fillet(0.01),
                        str(d / "fillet.step"))
    cq.exporters.export(cq.Workplane().box(1000, 0.001, 0.001).edges().fillet(0.0001)
                        .translate((1e4, 0, 0)), str(d / "needle.step"))
    cq.exporters.export(cq.Workplane().box(1000, 1000, 1000).translate((1e4, 0, 0)),
                        str(d / "farbox.step"))
    return d


def _on_sphere(target, radius):
    return np.abs(np.linalg.norm(target.vertices, axis=1) - radius).max()


def test_a_tiny_sphere_is_meshed_like_a_large_one(steps):
    """F1: the 0.01-radius sphere did not finish meshing (the chord error asked was
    1e-4 × its size², below the kernel's own tolerances); now it is meshed at the scale of
    the radius-5 sphere: the same triangles, scaled."""
    from freecad_origami.io.target import read_target
    tiny, big = read_target(steps / "tiny.step"), read_target(steps / "sphere5.step")
    assert len(tiny.triangles) == len(big.triangles) <= tol.TARGET_MAX_TRIANGLES
    assert tiny.mesh_tolerance == pytest.approx(
        tol.TARGET_FILE_TESSELLATION_REL * tiny.size, rel=1e-3)
    assert big.mesh_tolerance == pytest.approx(
        tol.TARGET_FILE_TESSELLATION_REL * big.size, rel=1e-3)
    np.testing.assert_allclose(tiny.vertices * 500.0, big.vertices, atol=1e-9 * big.size)
    assert _on_sphere(tiny, 0.01) <= 1e-9 and _on_sphere(big, 5.0) <= 1e-9 * 5


def test_a_part_with_tiny_fillets_fitted_to_all_faces(steps):
    """One chord tolerance for the whole file: the tiny corner faces are meshed coarsely
    (relative to the part), not finely by their own size."""
    from freecad_origami.io.target import read_target
    t = read_target(steps / "fillet.step")
    assert t.size == pytest.approx(np.sqrt(300.0), rel=1e-6)
    assert t.mesh_tolerance == pytest.approx(
        tol.TARGET_FILE_TESSELLATION_REL * t.size, rel=1e-3)
    assert 1000 < len(t.triangles) < 20_000, len(t.triangles)
    # the mesh is the box's surface: every vertex within the fillet of the box's faces
    assert np.abs(t.vertices).max() <= 5.0 + 1e-9


def test_the_acceptance_saddle_is_meshed_as_before(tmp_path):
    """A normal target: the acceptance saddle keeps about the triangles it had (1,292) and
    its vertices lie on the exact surface."""
    pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")
    from test_fitting import _saddle_face

    from freecad_origami.io.target import read_target
    s, exact = _saddle_face(tmp_path / "saddle.step")
    t = read_target(tmp_path / "saddle.step")
    assert 1000 <= len(t.triangles) <= 2000, len(t.triangles)
    assert exact.distances(t.vertices).max() <= 1e-9 * exact.size
    # the chord error: triangle centroids within the tolerance asked (and well under 1e-3)
    cen = t.vertices[t.triangles].mean(axis=1)
    assert exact.distances(cen).max() <= min(t.mesh_tolerance, 1e-3 * exact.size)


def test_a_target_over_the_triangle_budget_is_one_error_naming_the_face(steps, monkeypatch,
                                                                        capsys):
    from freecad_origami.cli import main
    from freecad_origami.io.target import read_target
    monkeypatch.setattr(tol, "TARGET_MAX_TRIANGLES", 2000)
    with pytest.raises(FileFormatError, match=r"the target face \d+ is too finely curved "
                                              r"for a mesh of at most 2,000 triangles"):
        read_target(steps / "fillet.step")
    with pytest.raises(FileFormatError, match="the target face 0 is too finely curved"):
        read_target(steps / "sphere5.step", face=0)
    out = steps / "never.fold"
    from freecad_origami import io
    io.write(_miura(), str(steps / "miura.fold"))
    rc = main(["design", "--from", str(steps / "miura.fold"), "--target",
               str(steps / "fillet.step"), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: ")
    assert "too finely curved" in err[0] and "--target-face" in err[0]
    assert not out.exists()


# ------------------------------------------------------------------ F6: the fit's report
def _far_plane(offset=1e4, half=500.0):
    """A square of side 2·half in the plane x = offset (two triangles)."""
    V = np.array([[offset, -half, -half], [offset, half, -half], [offset, half, half],
                  [offset, -half, half]], dtype=float)
    return MeshTarget(V, [[0, 1, 2], [0, 2, 3]], name="far plane")


def test_a_far_huge_target_is_fitted_with_warnings_and_the_motion_reported():
    s = _miura()
    c0 = s.panel_centroids.mean(axis=0)
    r = fit_to_target(s, _far_plane())
    assert r.success and r.aligned
    # the rigid motion: the centroids' move (the design lies in z = const., turned onto x)
    c1 = r.surface.panel_centroids.mean(axis=0)
    np.testing.assert_allclose(r.alignment_translation, c1 - c0, atol=1e-6)
    assert abs(c1[0] - 1e4) <= 1e-6 and np.linalg.norm(r.alignment_translation) > 9000
    assert abs(r.alignment_rotation - 90.0) <= 1e-6
    ext = np.ptp(r.surface.panel_centroids, axis=0)
    assert r.size_ratio == pytest.approx(np.linalg.norm(ext) / r.target_size)
    assert r.size_ratio < tol.FIT_SMALL_COVER
    assert any("covers a small part of the target" in w for w in r.warnings), r.warnings
    assert any("moved the design by" in w for w in r.warnings), r.warnings
    assert "rigid alignment: moved" in r.message
    d = r.to_dict()
    assert d["size_ratio"] == r.size_ratio and len(d["alignment_translation"]) == 3


def test_a_target_of_the_designs_size_nearby_gives_no_placement_warning():
    s = _miura()
    r = fit_to_target(s, saddle_over(s).mesh())
    assert r.reached_tol and r.warnings == []
    assert 0.5 < r.size_ratio <= 1.5
    assert np.linalg.norm(r.alignment_translation) < tol.FIT_FAR_MOVE_REL * r.target_size
    # without alignment nothing moved rigidly
    r0 = fit_to_target(s, saddle_over(s).mesh(), align=False, max_iterations=1)
    assert r0.alignment_translation == [0.0, 0.0, 0.0] and r0.alignment_rotation == 0.0


def test_cli_far_box_exit_0_with_the_warnings(steps, capsys):
    from freecad_origami import io
    from freecad_origami.cli import main
    io.write(_miura(), str(steps / "miura.fold"))
    out = steps / "far.fold"
    rc = main(["design", "--from", str(steps / "miura.fold"), "--target",
               str(steps / "farbox.step"), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0 and out.exists()
    assert "warning: the design covers a small part of the target" in cap.err
    assert "warning: the rigid alignment moved the design by" in cap.err
    assert "rigidly moved" in cap.out and "design/target size" in cap.out
