"""Fitting a design to a target surface (issue #17): targets, the fit, its acceptance."""
import numpy as np
import pytest

from freecad_origami.core.fitting import FitResult, fit_to_target
from freecad_origami.core.patterns import make_pattern
from freecad_origami.core.targets import (CylinderTarget, MeshTarget, SaddleTarget,
                                          _closest_on_triangles, cylinder_over, saddle_over)
from freecad_origami.errors import DesignError, InvalidSurfaceError
from surface_checks import congruence_error   # the pattern claims' own measure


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
    for kw in ({"tol": 0.0}, {"max_seconds": -1}, {"max_step_rel": float("nan")}):
        with pytest.raises(DesignError, match=next(iter(kw))):
            fit_to_target(make_pattern("miura", fold=0.5), CylinderTarget(10.0), **kw)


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


# ------------------------------------------------------------------ acceptance (issue #17)
# A 10 × 10 Miura (a = b = 1, γ = 60°, fold 0.5: 9.6 × 8.3, diagonal 12.7) fitted to STEP
# faces made with cadquery: a cylinder patch of radius = the pattern's width (9.6, bent
# across its straight creases, ±32° of arc) and the saddle z = k·x·y, k = 1/diagonal, over a
# square of side 1.1 × the width (corners ±2.2 above and below the centre). Rigidly placed
# as well as possible, the unbent Miura is off both by more than 2 % of their size.
def _cq():
    return pytest.importorskip("cadquery", reason="cadquery (optional) is not installed")


def _cylinder_face(path):
    """The STEP face of ``cylinder_over`` the acceptance Miura, built with cadquery."""
    cq = _cq()
    s = _miura(10, 10)
    exact = cylinder_over(s)
    R = exact.radius
    span = exact.angles[1] - exact.angles[0]
    H = exact.height[1] - exact.height[0]
    face = [f for f in cq.Solid.makeCylinder(R, H, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1),
                                             span).Faces() if f.geomType() == "CYLINDER"][0]
    # centre the arc on +y, turn the axis z onto −y (+y → +z), move it over the pattern
    face = face.rotate(cq.Vector(0, 0, 0), cq.Vector(0, 0, 1), 90 - span / 2)
    face = face.rotate(cq.Vector(0, 0, 0), cq.Vector(1, 0, 0), 90)
    c = exact.center
    face = face.translate(cq.Vector(c[0], exact.height[1], c[2]))
    cq.exporters.export(cq.Workplane().add(face), str(path))
    return s, exact


def _saddle_face(path):
    """The STEP face of ``saddle_over`` the acceptance Miura, built with cadquery."""
    cq = _cq()
    s = _miura(10, 10)
    exact = saddle_over(s)
    k, h, c = exact.k, exact.half, exact.center
    P = lambda x, y: cq.Vector(c[0] + x, c[1] + y, c[2] + k * x * y)
    # the doubly ruled surface between two skew edges is exactly the hyperbolic paraboloid
    face = cq.Face.makeRuledSurface(cq.Edge.makeLine(P(-h, -h), P(h, -h)),
                                    cq.Edge.makeLine(P(-h, h), P(h, h)))
    cq.exporters.export(cq.Workplane().add(face), str(path))
    return s, exact


@pytest.fixture(scope="module", params=["cylinder/step", "saddle/step", "cylinder/mesh",
                                        "saddle/mesh"])
def acceptance_fit(request, tmp_path_factory):
    """The fit to the STEP face (cadquery), or — where cadquery is missing, e.g. with
    Debian's Python — to the exact patch's own triangulation."""
    kind, source = request.param.split("/")
    if source == "step":
        from freecad_origami.io.target import read_target
        path = tmp_path_factory.mktemp("fit") / f"{kind}.step"
        s, exact = (_cylinder_face if kind == "cylinder" else _saddle_face)(path)
        mesh = read_target(path)
    else:
        s = _miura(10, 10)
        exact = cylinder_over(s) if kind == "cylinder" else saddle_over(s)
        mesh = exact.mesh()
    return request.param, s, exact, mesh, fit_to_target(s, mesh)


def test_acceptance_the_step_face_is_the_analytic_patch(acceptance_fit):
    kind, s, exact, mesh, r = acceptance_fit
    assert exact.distances(mesh.vertices).max() <= 1e-9 * exact.size
    assert abs(mesh.size - exact.size) <= 0.02 * exact.size, (mesh.size, exact.size)
    # the fit had work to do: the rigidly aligned Miura is farther than 2 %
    assert r.aligned and r.initial_max_distance > 0.02 * r.target_size, r.initial_max_distance


def test_acceptance_distance_within_2_percent(acceptance_fit):
    kind, s, exact, mesh, r = acceptance_fit
    assert r.points == "panels" and r.target_size == mesh.size
    # measured independently of the tessellation and of the fit's own numbers: the fitted
    # surface's panel centroids against the exact surface
    d = exact.distances(r.surface.panel_centroids)
    assert d.max() <= 0.02 * exact.size, (kind, d.max() / exact.size)
    assert abs(d.max() - r.max_distance) <= 1e-3 * exact.size
    # the vertices: the Miura keeps its fold, its two layers lie either side of the face
    assert exact.distances(r.surface.vertices).max() <= 0.03 * exact.size
    print(f"{kind}: max {d.max() / exact.size:.3%}, rms "
          f"{np.sqrt(np.mean(d ** 2)) / exact.size:.3%} of {exact.size:.3f}, residual "
          f"{r.residual:.1e}, {r.accepted} steps, {r.time:.2f} CPU s")


def test_acceptance_constraints_hold(acceptance_fit):
    kind, s, exact, mesh, r = acceptance_fit
    assert r.success, r.message
    assert r.state.max_residual() <= 1e-10
    # the geometry itself, from the surface (not the constraint code): planar quads,
    # developable and flat-foldable (Kawasaki) interior vertices
    f = r.surface
    iv = f.interior_vertices
    assert f.planarity_error.max() <= 1e-10 * f.scale
    assert np.abs(f.angle_defects[iv]).max() <= 1e-10
    assert np.nanmax(f.kawasaki_error()[iv]) <= 1e-10
    # it is a different shape from the start, and still folded (not flattened onto the face)
    rho = np.degrees(np.abs(f.fold_angles[f.foldlines]))
    assert rho.min() > 20.0, rho.min()


def test_acceptance_still_rigid_foldable_by_the_independent_oracle(acceptance_fit):
    import warnings

    from freecad_origami.core.folding import simulate_folding
    from freecad_origami.core.rigidity import first_order_analysis
    kind, s, exact, mesh, r = acceptance_fit
    f = r.surface
    report = first_order_analysis(f)
    assert report.first_order_modes >= 1 and report.gap_ratio > 1e4, report.summary()
    # the flex is a motion: the fitted surface folds on, 30° and more, panels congruent
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(f, frames=4)
    peak = [float(np.abs(np.radians(a)).max()) for a in res.fold_angles]
    assert len(res.frames) == 5 and peak[-1] >= peak[0] + np.radians(30.0), \
        (res.message, np.degrees(peak))
    assert congruence_error(f, res.frames) <= 1e-9


def test_an_unreachable_target_is_reported_not_claimed():
    """A sphere of radius 0.3 cannot hold the 16 panel centroids of a 4 × 4 Miura of unit
    panels (its scale is kept; folding it almost flat packs them within a few per cent): the
    fit says how far it got, and that distance is the true one; the constraints still hold."""
    from freecad_origami.core.targets import _grid_triangles
    s = _miura(4, 4)
    c = s.vertices.mean(axis=0)
    th, ph = np.meshgrid(np.linspace(0, np.pi, 13), np.linspace(0, 2 * np.pi, 25),
                         indexing="ij")
    unit = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    tg = MeshTarget(0.3 * unit.reshape(-1, 3) + c, _grid_triangles(12, 24))
    r = fit_to_target(s, tg, max_seconds=5)
    assert not r.reached_tol
    assert r.relative_max_distance > 0.02
    assert any("above the" in w for w in r.warnings)
    d = np.abs(np.linalg.norm(r.surface.panel_centroids - c, axis=1) - 0.3)
    # the exact sphere against its facets: they differ by the chord error (≤ 0.003)
    assert abs(d.max() - r.max_distance) <= 0.003
    assert r.success and r.state.max_residual() <= 1e-10


def test_normal_only_and_vertices_points():
    s = _miura(4, 4)
    lo, hi = s.vertices.min(0), s.vertices.max(0)
    c = (lo + hi) / 2
    tg = SaddleTarget(0.1, half=0.6 * float(hi[0] - lo[0]), center=c)
    r = fit_to_target(s, tg, normal_only=True)
    assert r.normal_only and r.state.max_residual() <= 1e-10
    assert r.max_distance < r.initial_max_distance
    # vertices on the face: a folded Miura's two layers pulled onto one surface unfold it
    rv = fit_to_target(s, tg, points="vertices", max_seconds=5)
    fv = rv.surface
    assert rv.points == "vertices"
    assert (np.abs(fv.fold_angles[fv.foldlines]).max()
            < np.abs(r.surface.fold_angles[r.surface.foldlines]).max())
    with pytest.raises(DesignError, match="points"):
        fit_to_target(s, tg, points="edges")


# ------------------------------------------------------------------ command line
@pytest.fixture(scope="module")
def cli_files(tmp_path_factory):
    _cq()
    import cadquery as cq

    from freecad_origami import io
    d = tmp_path_factory.mktemp("fitcli")
    s, _ = _saddle_face(d / "saddle.step")
    io.write(s, str(d / "miura.fold"))
    io.write(make_pattern("miura", rows=4, columns=4), str(d / "flat.fold"))
    cq.exporters.export(cq.Workplane().add(cq.Edge.makeLine(cq.Vector(0, 0, 0),
                                                            cq.Vector(1, 1, 0))),
                        str(d / "edge.step"))
    cq.exporters.export(cq.Workplane().add(cq.Solid.makeBox(1, 1, 1)), str(d / "box.step"))
    (d / "junk.step").write_text("this is not a STEP file\n")
    return d


def test_cli_design_target_prints_distances_and_writes_the_fit(cli_files, capsys):
    import json

    from freecad_origami.cli import main
    out = cli_files / "fitted.fold"
    rc = main(["design", "--from", str(cli_files / "miura.fold"), "--target",
               str(cli_files / "saddle.step"), "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "max distance" in text and "RMS" in text and "constraint residual" in text
    fit = json.loads(out.read_text())["file_origami:design"]["fit"]
    assert fit["relative_max_distance"] <= 0.02 and fit["residual"] <= 1e-10
    assert fit["constraints"][:4] == ["equilibrium", "planarity", "developability",
                                      "flat-foldability"]
    # the file holds the fitted surface: its centroids are on the exact saddle
    from freecad_origami import io
    _, exact = _saddle_face(cli_files / "again.step")
    f = io.read(str(out))
    assert exact.distances(f.panel_centroids).max() <= 0.02 * exact.size


@pytest.mark.parametrize("args,expect", [
    (["--target", "edge.step"], "holds no face"),
    (["--target", "box.step", "--target-face", "6"], "face 6 asked for, the file has 6 faces"),
    (["--target", "box.step", "--target-face", "-1"], "face -1 asked for"),
    (["--target", "nothere.step"], "no such file"),
    (["--target", "miura.fold"], "must be a STEP or BREP file"),
    (["--target-face", "0"], "--target-face needs --target"),
    (["--target", "saddle.step", "--flat"], "do not apply"),
])
def test_cli_bad_target_one_error_line_nothing_written(cli_files, capsys, args, expect):
    from freecad_origami.cli import main
    out = cli_files / "never.fold"
    argv = ["design", "--from", str(cli_files / "miura.fold"), "--out", str(out)]
    argv += [str(cli_files / a) if a.endswith((".step", ".fold")) else a for a in args]
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expect in lines[0], cap.err
    assert "Traceback" not in cap.err and cap.out == ""
    assert not out.exists()


def test_cli_flat_design_is_refused(cli_files, capsys):
    from freecad_origami.cli import main
    out = cli_files / "never.fold"
    rc = main(["design", "--from", str(cli_files / "flat.fold"), "--target",
               str(cli_files / "saddle.step"), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and "flat" in err and not out.exists()
    # the command line names its own commands that fold (the library does not)
    assert len(err.strip().splitlines()) == 1
    assert "`pattern KIND --fold F`" in err and "`fold FILE --to DEG" in err, err


@pytest.mark.parametrize("given", ["surface", "design"])
def test_the_library_states_the_flat_problem_without_command_line_words(given):
    """FreeCAD shows the library's messages too: the library says what is wrong ("fold it
    first") and leaves the command to each front end (the command line's `fold FILE --to
    DEG`, FreeCAD's Fold property); ``problem`` is the message without that hint."""
    from freecad_origami.core import recipes
    from freecad_origami.errors import FlatFitError
    flat = make_pattern("miura", rows=2, columns=2)
    src = flat if given == "surface" else recipes.design_surface(flat)
    with pytest.raises(FlatFitError) as err:
        fit_to_target(src, CylinderTarget(10.0))
    text = str(err.value)
    assert isinstance(err.value, DesignError)
    assert "flat" in text and "fold it first" in text
    assert "`" not in text and "--" not in text and "FILE" not in text, text
    assert text.startswith(err.value.problem) and "fold it first" not in err.value.problem


def test_cli_unreadable_step_one_line_even_from_the_kernel(cli_files):
    """OpenCASCADE prints its parse errors on the process's stdout: the command shows only
    its own error line (checked in a subprocess, where that output would appear)."""
    import subprocess
    import sys
    out = cli_files / "never.fold"
    p = subprocess.run([sys.executable, "-m", "freecad_origami", "design", "--from",
                        str(cli_files / "miura.fold"), "--target", str(cli_files / "junk.step"),
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 2
    assert p.stdout == "", p.stdout
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "cannot read STEP" in lines[0]
    assert not out.exists()


# ------------------------------------------------------------- render --target
def _pale_target_pixels(path):
    """Pixels within 12 levels of the target's translucent blue over the white background."""
    from PIL import Image

    from freecad_origami.io.render import _TARGET_FACE
    r, g, b, a = _TARGET_FACE
    want = np.array([255 * (1 - a * (1 - c)) for c in (r, g, b)])
    img = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    return int((np.abs(img - want).max(axis=2) <= 12).sum())


def test_cli_render_target_draws_the_face_faintly(cli_files, capsys):
    pytest.importorskip("PIL")
    from freecad_origami.cli import main
    plain, faint = cli_files / "plain.png", cli_files / "with-target.png"
    assert main(["render", str(cli_files / "miura.fold"), "--out", str(plain)]) == 0
    assert main(["render", str(cli_files / "miura.fold"), "--out", str(faint), "--target",
                 str(cli_files / "saddle.step"), "--target-face", "0"]) == 0
    out = capsys.readouterr().out
    assert "with saddle.step face 0" in out
    assert plain.read_bytes() != faint.read_bytes()
    n_plain, n_faint = _pale_target_pixels(plain), _pale_target_pixels(faint)
    assert n_faint > 2000 and n_faint > 10 * max(n_plain, 1), (n_plain, n_faint)


@pytest.mark.parametrize("args,expect", [
    (["--target", "nothere.step"], "no such file"),
    (["--target", "junk.step"], "cannot read STEP"),
    (["--target", "box.step", "--target-face", "9"], "face 9 asked for"),
    (["--target", "miura.fold"], "must be a STEP or BREP file"),
    (["--target-face", "0"], "--target-face needs --target"),
])
def test_cli_render_bad_target_one_error_no_picture(cli_files, capsys, args, expect):
    from freecad_origami.cli import main
    out = cli_files / "never.png"
    argv = ["render", str(cli_files / "miura.fold"), "--out", str(out)]
    argv += [str(cli_files / a) if a.endswith((".step", ".fold")) else a for a in args]
    rc = main(argv)
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: ") \
        and expect in lines[0], cap.err
    assert "Traceback" not in cap.err and cap.out == ""
    assert not out.exists()
