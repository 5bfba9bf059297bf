"""Tier 2: the ``OrigamiFit`` object (a design fitted to a Part face) inside FreeCAD without a
GUI: the fit reports its distances and residual, follows the face when it moves or changes
size, feeds thick panels / crease pattern / fold state, and fails cleanly.

The distances are checked against the exact cylinder (distance to its axis minus the radius),
not the mesh the fit used; the fitted form's flexibility by the bar-and-joint rigidity matrix
(``core/rigidity.py``) and a folding simulation, not by the fitting code.

Run with ``ORIGAMI_APP_TESTS=test_fit_app tests/app/run.sh``.
"""
import os
import tempfile
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD: these tests need freecadcmd
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

import numpy as np

from freecad_origami import app as origami_app
from freecad_origami import tolerances as tol
from freecad_origami.app import api
from freecad_origami.app import fit_object as fo
from freecad_origami.app.topology import surface_of
from freecad_origami.errors import OrigamiError


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices], float)


def _global(obj, X):
    """``X`` (the object's own coordinates) in the document's coordinates."""
    m = obj.getGlobalPlacement().toMatrix()
    M = np.array([[m.A11, m.A12, m.A13, m.A14], [m.A21, m.A22, m.A23, m.A24],
                  [m.A31, m.A32, m.A33, m.A34]], float)
    return X @ M[:, :3].T + M[:, 3]


def fitted_points(fit):
    """The points the fit pulls onto the face: the panel centroids (vertex means) or the
    vertices, as ``fit.FittedPoints`` says."""
    X = _X(fit)
    if fit.FittedPoints != "panels":
        return X
    return np.array([X[p].mean(axis=0) for p in surface_of(fit).panels])


def cylinder_distances(cyl, P):
    """|distance to the axis − radius| of the points ``P`` (global): the exact face."""
    pl = cyl.getGlobalPlacement()        # the cylinder may lie in a moved App::Part
    base = np.array(tuple(pl.Base), float)
    axis = np.array(tuple(pl.Rotation.multVec(FreeCAD.Vector(0, 0, 1))), float)
    d = P - base
    radial = d - np.outer(d @ axis, axis)
    return np.abs(np.linalg.norm(radial, axis=1) - float(cyl.Radius.Value))


def add_cylinder_under(doc, design, radius_factor=1.0, angle=90.0, name="Cylinder"):
    """A Part cylinder patch (its curved face is Face1) whose axis runs along y below the
    design, its top line touching the design's middle: a Miura bends onto it."""
    bb = design.Shape.BoundBox
    R = radius_factor * bb.DiagonalLength
    cyl = doc.addObject("Part::Cylinder", name)
    cyl.Radius = R
    cyl.Height = 2.0 * bb.YLength
    cyl.Angle = angle
    # the cylinder's own z axis along +y, its angular range centred on +z
    rot = FreeCAD.Rotation(FreeCAD.Vector(1, 0, 0), -90).multiply(
        FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), -90 - angle / 2))
    cyl.Placement = FreeCAD.Placement(
        FreeCAD.Vector(bb.Center.x, bb.YMin - 0.5 * bb.YLength, bb.Center.z - R), rot)
    doc.recompute()
    return cyl


class FitCase(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("FitTest")
        self.pattern = api.make_pattern(self.doc, "miura", rows=4, columns=4, fold=0.4)
        self.design = api.make_design(self.doc, self.pattern)
        self.assertTrue(self.design.Status.startswith("solved"), self.design.Status)
        self.cyl = add_cylinder_under(self.doc, self.design)

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def assertOnCylinder(self, fit, cyl=None):
        cyl = cyl or self.cyl
        self.assertTrue(fit.isValid(), fit.Status)
        self.assertTrue(fit.Status.startswith("fitted"), fit.Status)
        # a folded Miura-ori is fitted by its mid-surface: the panel centroids
        self.assertEqual(fit.FittedPoints, "panels")
        d = cylinder_distances(cyl, _global(fit, fitted_points(fit)))
        size = float(fit.TargetSize.Value)
        self.assertGreater(size, 0)
        # issue #17's acceptance: within 2 % of the patch size, constraints to 1e-10
        self.assertLessEqual(d.max(), 0.02 * size)
        self.assertLessEqual(fit.Residual, 1e-10)
        # the reported distance is the measured one (up to the mesh's chord error)
        self.assertAlmostEqual(float(fit.MaxDistance.Value), d.max(),
                               delta=2e-3 * size + 1e-9)
        self.assertLessEqual(float(fit.RMSDistance.Value), float(fit.MaxDistance.Value))
        return d


class TestFitObject(FitCase):
    def test_fit_to_a_cylinder_face(self):
        before = _X(self.design)
        centroids = np.array([before[p].mean(axis=0) for p in surface_of(self.design).panels])
        d0 = cylinder_distances(self.cyl, _global(self.design, centroids))
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        self.assertTrue(fo.is_fit_object(fit))
        self.assertEqual(fit.Design, self.design)
        self.assertEqual(fit.Target[0], self.cyl)
        self.assertEqual(list(fit.Target[1]), ["Face1"])
        d = self.assertOnCylinder(fit)
        # the fit moved the design onto the face: much closer than the design itself
        self.assertGreater(d0.max(), 5 * max(d.max(), 1e-6))
        # the vertices stay on both sides of the face (the fold is kept, not flattened)
        dv = cylinder_distances(self.cyl, _global(fit, _X(fit)))
        self.assertGreater(dv.max(), 0.2 * float(self.pattern.Shape.BoundBox.ZLength))
        # the design itself is untouched
        np.testing.assert_array_equal(_X(self.design), before)
        # the same topology, the design's panel count
        s = surface_of(fit)
        self.assertEqual((s.n_vertices, s.n_panels), (25, 16))
        self.assertEqual(len(fit.Weights), len(s.foldlines))
        self.assertEqual(len(fit.Shape.Faces), 16)
        # independent check: the fitted form still folds (bar-and-joint rigidity matrix) ...
        from freecad_origami.core.rigidity import first_order_analysis
        modes = first_order_analysis(s).first_order_modes
        print(f"fitted: {modes} first-order flex(es), residual {fit.Residual:.2e}, "
              f"max distance {fit.MaxDistance}, {fit.Iterations} steps")
        self.assertGreaterEqual(modes, 1)
        # stored corrected onto the constraints to the polish's residual
        self.assertLessEqual(fit.Residual, tol.FIT_POLISH_RESIDUAL)
        # ... and a folding simulation moves it with rigid panels
        from freecad_origami.core.folding import panel_distance_error, simulate_folding
        sim = simulate_folding(s, frames=5)
        self.assertGreaterEqual(sim.n_frames, 2)
        moved = np.abs(np.asarray(sim.frames[-1]) - s.vertices).max()
        self.assertGreater(moved, 1e-3 * s.scale)
        self.assertLess(panel_distance_error(s, np.asarray(sim.frames[-1])), 1e-8)

    def test_moving_or_resizing_the_face_refits(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        X1 = _X(fit)
        self.cyl.Radius = 0.7 * float(self.cyl.Radius.Value)   # a tighter cylinder
        self.doc.recompute()
        d = self.assertOnCylinder(fit)
        X2 = _X(fit)
        self.assertGreater(np.abs(X2 - X1).max(), 10 * max(d.max(), 1e-6))
        # on the old (larger) cylinder the new fit is no longer within its distance
        shift = FreeCAD.Vector(0, 0, 3.0)
        self.cyl.Placement = FreeCAD.Placement(self.cyl.Placement.Base + shift,
                                               self.cyl.Placement.Rotation)
        self.doc.recompute()
        self.assertOnCylinder(fit)
        X3 = _X(fit)
        self.assertGreater((X3 - X2)[:, 2].mean(), 2.0)       # followed the face up
        self.assertLess((X3 - X2)[:, 2].mean(), 4.0)

    def test_changing_the_design_refits(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        self.design.Placement = FreeCAD.Placement(FreeCAD.Vector(0, 0, 1.5),
                                                  FreeCAD.Rotation())
        self.doc.recompute()
        self.assertOnCylinder(fit)
        self.assertEqual(fit.Placement, self.design.Placement)

    def test_dependants_take_the_fit(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        thick = api.make_thick_panels(fit, thickness=0.5)
        cp = api.make_crease_pattern(fit)
        state = api.make_fold_state(fit)
        self.doc.recompute()
        for o in (thick, cp, state):
            self.assertTrue(o.isValid(), o.Label)
        # every panel a solid (a panel that is not convex is cut into convex pieces)
        self.assertGreaterEqual(len(thick.Shape.Solids), 16)
        fb, tb = fit.Shape.BoundBox, thick.Shape.BoundBox
        for a, b in ((fb.XMin, tb.XMin), (fb.YMin, tb.YMin), (fb.XMax, tb.XMax),
                     (fb.YMax, tb.YMax)):
            self.assertAlmostEqual(a, b, delta=1.0)       # 0.5 mm panels on the fitted form
        np.testing.assert_allclose(_X(state), _X(fit), atol=1e-6 * surface_of(fit).scale)
        self.assertGreater(state.Frames, 1)
        zspan = thick.Shape.BoundBox.ZLength
        self.cyl.Radius = 0.6 * float(self.cyl.Radius.Value)
        self.doc.recompute()
        for o in (fit, thick, cp, state):
            self.assertTrue(o.isValid(), o.Label)
        self.assertGreater(thick.Shape.BoundBox.ZLength, zspan)  # bent more
        # the fold state folds the new fit (at its FoldAngle): panels congruent to the fit's
        from freecad_origami.app.fold_state_object import surface_hash
        from freecad_origami.core.folding import panel_distance_error
        s = surface_of(fit)
        self.assertEqual(state.SourceHash, surface_hash(s))
        self.assertLess(panel_distance_error(s, _X(state)), 1e-8)

    def test_lazy_api_name(self):
        self.assertIs(origami_app.fit_to_face, api.fit_to_face)

    def test_save_and_restore(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        name, X = fit.Name, _X(fit)
        path = os.path.join(tempfile.mkdtemp(prefix="origami-fit-"), "fit.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        fit = self.doc.getObject(name)
        self.assertTrue(fo.is_fit_object(fit))
        np.testing.assert_array_equal(_X(fit), X)
        self.cyl = self.doc.getObject("Cylinder")
        self.cyl.Radius = 0.8 * float(self.cyl.Radius.Value)
        self.doc.recompute()
        self.assertOnCylinder(fit)


class TestFitDetails(FitCase):
    def test_an_unreachable_goal_stops_short_and_says_so(self):
        # the vertices of a folded Miura-ori lie on two layers: they cannot all lie on one
        # cylinder while the sheet keeps its fold, so the distance goal is out of reach
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        self.assertTrue(fit.Status.startswith("fitted:"), fit.Status)
        fit.Points = "vertices"
        self.doc.recompute()
        self.assertTrue(fit.isValid(), fit.Status)
        self.assertEqual(fit.FittedPoints, "vertices")
        # the constraints hold, the distance goal is not reached, and Status says both
        self.assertTrue(fit.Status.startswith("fitted, stopped short of the face ("),
                        fit.Status)
        self.assertIn("above the", fit.Status)
        self.assertLessEqual(fit.Residual, 1e-10)
        size = float(fit.TargetSize.Value)
        self.assertGreater(float(fit.RelativeMaxDistance), tol.FIT_DISTANCE_REL)
        # the numbers are the measured ones: exact distances of the vertices to the cylinder
        d = cylinder_distances(self.cyl, _global(fit, _X(fit)))
        self.assertGreater(d.max(), tol.FIT_DISTANCE_REL * size)
        self.assertAlmostEqual(float(fit.MaxDistance.Value), d.max(), delta=2e-3 * size)
        self.assertAlmostEqual(float(fit.RMSDistance.Value), np.sqrt(np.mean(d * d)),
                               delta=2e-3 * size)
        self.assertIn(f"max distance {float(fit.MaxDistance.Value):.3g} mm", fit.Status)

    def test_reciprocal_figure_of_a_fit(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        of_design = api.make_reciprocal_figure(self.design)
        of_fit = api.make_reciprocal_figure(fit)
        self.doc.recompute()
        self.assertTrue(of_fit.isValid())
        self.assertEqual(of_fit.Source, fit)
        self.assertEqual(of_fit.Segments, len(fit.Weights))
        # Eq. 11 holds for the fitted vertices and weights: the figure closes
        self.assertLess(float(of_fit.RelativeClosureError), 1e-9)
        # it is the fitted design's figure, not the design's
        seg = lambda o: np.array([tuple(v.Point) for v in o.Shape.Vertexes], float)
        self.assertEqual(seg(of_fit).shape, seg(of_design).shape)
        self.assertGreater(np.abs(seg(of_fit) - seg(of_design)).max(), 1e-6)
        # and it follows a re-fit
        before = seg(of_fit)
        self.cyl.Radius = 0.7 * float(self.cyl.Radius.Value)
        self.doc.recompute()
        self.assertTrue(of_fit.isValid())
        self.assertGreater(np.abs(seg(of_fit) - before).max(), 1e-6)
        self.assertLess(float(of_fit.RelativeClosureError), 1e-9)

    def _in_part(self, obj, placement, name):
        part = self.doc.addObject("App::Part", name)
        part.Placement = placement
        part.addObject(obj)
        self.doc.recompute()
        return part

    def test_a_face_in_a_moved_part(self):
        moved = FreeCAD.Placement(FreeCAD.Vector(5.0, -3.0, 4.0),
                                  FreeCAD.Rotation(FreeCAD.Vector(1, 0, 0), 10))
        self._in_part(self.cyl, moved, "PartOfFace")
        self.assertNotEqual(self.cyl.getGlobalPlacement(), self.cyl.Placement)
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        # on the cylinder where it is shown (the Part's placement applied)
        self.assertOnCylinder(fit)

    def test_a_design_in_a_moved_part(self):
        moved = FreeCAD.Placement(FreeCAD.Vector(0.0, 0.0, 2.5),
                                  FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), 5))
        self._in_part(self.design, moved, "PartOfDesign")
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        self.assertOnCylinder(fit)
        # the fit lies at the document's root, where the design is shown
        P = np.eye(3)
        np.testing.assert_allclose(_global(fit, P), _global(self.design, P), atol=1e-9)
        self.assertNotEqual(fit.Placement, self.design.Placement)


class TestFitFollowsItsContainersAndReuses(FitCase):
    """Finding 5: moving only the App::Part that holds the face refits; finding 6: a
    recompute with the inputs of the last fit reuses it (``fo.FITS_RUN`` counts the fits
    that run; the distances are measured on the exact cylinder, not by the fit)."""

    def test_moving_only_the_container_of_the_face_refits(self):
        part = self.doc.addObject("App::Part", "Holder")
        part.addObject(self.cyl)
        self.doc.recompute()
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        self.assertOnCylinder(fit)
        before = _global(fit, _X(fit))
        runs = fo.FITS_RUN[0]
        part.Placement = FreeCAD.Placement(FreeCAD.Vector(0, 0, 3.0), FreeCAD.Rotation())
        self.assertIn("Touched", fit.State)           # the container's move touched the fit
        self.doc.recompute()
        self.assertEqual(fo.FITS_RUN[0], runs + 1)
        self.assertOnCylinder(fit)                   # on the cylinder where it now is
        shift = (_global(fit, _X(fit)) - before)[:, 2].mean()
        self.assertGreater(shift, 2.0)
        self.assertLess(shift, 4.0)

    def test_unchanged_inputs_reuse_the_last_fit(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        runs, X, status = fo.FITS_RUN[0], _X(fit), fit.Status
        self.assertEqual(len(fit.InputHash), 64)
        fit.touch()
        self.doc.recompute()
        self.assertEqual(fo.FITS_RUN[0], runs, "the same inputs were fitted again")
        np.testing.assert_array_equal(_X(fit), X)
        self.assertEqual(fit.Status, status)
        self.assertTrue(fit.isValid())
        # design and face moved together (one container): the same inputs in the design's
        # coordinates, so the fit is reused and only placed where the design now is
        part = self.doc.addObject("App::Part", "Both")
        part.addObject(self.design)
        part.addObject(self.cyl)
        self.doc.recompute()
        runs = fo.FITS_RUN[0]
        P = np.eye(3)
        part.Placement = FreeCAD.Placement(FreeCAD.Vector(7.0, 0, 0), FreeCAD.Rotation())
        self.doc.recompute()
        self.assertEqual(fo.FITS_RUN[0], runs)
        np.testing.assert_allclose(_global(fit, P), _global(self.design, P), atol=1e-9)
        self.assertOnCylinder(fit)
        # each input that changes fits again: a parameter, the face's geometry
        fit.MaxSeconds = float(fit.MaxSeconds) + 1.0
        self.doc.recompute()
        self.assertEqual(fo.FITS_RUN[0], runs + 1)
        self.cyl.Radius = 0.8 * float(self.cyl.Radius.Value)
        self.doc.recompute()
        self.assertEqual(fo.FITS_RUN[0], runs + 2)
        self.assertOnCylinder(fit)

    def test_auto_tolerance_is_named_in_status(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        used = tol.TARGET_TESSELLATION_REL * float(
            self.cyl.Shape.Faces[0].BoundBox.DiagonalLength)
        self.assertEqual(float(fit.Tolerance.Value), 0.0)
        self.assertIn(f"mesh tolerance auto ({used:.3g} mm)", fit.Status)
        fit.Tolerance = 0.5
        self.doc.recompute()
        self.assertIn("mesh tolerance 0.5 mm", fit.Status)
        self.assertNotIn("auto", fit.Status)


GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden_fit")


def make_golden(folder=GOLDEN):
    """Write the golden file of this schema version (once per release, by hand):
    ``ORIGAMI_MAKE_GOLDEN=1 ORIGAMI_APP_TESTS=test_fit_app.TestFitGolden tests/app/run.sh``."""
    os.makedirs(folder, exist_ok=True)
    ver = ".".join(FreeCAD.Version()[:2])
    doc = FreeCAD.newDocument("OrigamiFitGolden")
    pattern = api.make_pattern(doc, "miura", rows=4, columns=4, fold=0.4)
    design = api.make_design(doc, pattern)
    cyl = add_cylinder_under(doc, design)
    fit = api.fit_to_face(design, (cyl, "Face1"), name="Fit")
    fit.MaxSeconds = 20.0
    doc.recompute()
    path = os.path.join(folder, f"fit_schema{fo.SCHEMA_VERSION}_freecad{ver}.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    return path


class TestFitGolden(unittest.TestCase):
    """Fits saved by earlier releases open with their properties, migrate and re-fit: a change
    of the proxy's properties that breaks old documents fails here."""

    def test_golden_fits_restore(self):
        if os.environ.get("ORIGAMI_MAKE_GOLDEN"):
            print("\nwrote", make_golden())
        files = sorted(f for f in os.listdir(GOLDEN) if f.endswith(".FCStd")) \
            if os.path.isdir(GOLDEN) else []
        self.assertTrue(files, f"no golden fit files in {GOLDEN}")
        for fn in files:
            doc = FreeCAD.openDocument(os.path.join(GOLDEN, fn))
            try:
                fit, cyl = doc.getObject("Fit"), doc.getObject("Cylinder")
                self.assertTrue(fo.is_fit_object(fit), fn)
                self.assertEqual(fit.SchemaVersion, fo.SCHEMA_VERSION, fn)
                self.assertEqual(fit.MaxSeconds, 20.0, fn)
                # an input length saved as App::PropertyLength is now a signed length
                from freecad_origami.app.feature import LENGTH
                self.assertEqual(fit.getTypeIdOfProperty("Tolerance"), LENGTH, fn)
                self.assertEqual(float(fit.Tolerance.Value), 0.0, fn)
                self.assertIn("InputHash", fit.PropertiesList, fn)
                self.assertEqual(fit.Design, doc.getObject("Design"), fn)
                self.assertEqual((fit.Target[0], list(fit.Target[1])), (cyl, ["Face1"]), fn)
                self.assertTrue(fit.Status.startswith("fitted:"), (fn, fit.Status))
                # the stored fit is on the face (exact cylinder), as saved
                size = float(fit.TargetSize.Value)
                d = cylinder_distances(cyl, _global(fit, fitted_points(fit)))
                self.assertLessEqual(d.max(), 0.02 * size, fn)
                self.assertEqual(len(fit.Shape.Faces), 16, fn)
                # and it re-fits when the face changes
                cyl.Radius = 0.8 * float(cyl.Radius.Value)
                doc.recompute()
                self.assertTrue(fit.isValid(), (fn, fit.Status))
                d = cylinder_distances(cyl, _global(fit, fitted_points(fit)))
                self.assertLessEqual(d.max(), 0.02 * float(fit.TargetSize.Value), fn)
                self.assertLessEqual(fit.Residual, 1e-10, fn)
            finally:
                FreeCAD.closeDocument(doc.Name)


class TestFitErrors(FitCase):
    def test_bad_links_add_nothing(self):
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(OrigamiError, "Edge1 is not a face"):
            api.fit_to_face(self.design, (self.cyl, "Edge1"))
        with self.assertRaisesRegex(OrigamiError, "has no Face9"):
            api.fit_to_face(self.design, (self.cyl, "Face9"))
        with self.assertRaisesRegex(OrigamiError, "has 5 faces"):
            api.fit_to_face(self.design, self.cyl)
        with self.assertRaisesRegex(OrigamiError, "is not an Origami design"):
            api.fit_to_face(self.pattern, (self.cyl, "Face1"))
        unsolved = api.make_design(self.doc, self.pattern, solve=False)
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(OrigamiError, "is not solved"):
            api.fit_to_face(unsolved, (self.cyl, "Face1"))
        with self.assertRaisesRegex(OrigamiError, "max_seconds must be > 0"):
            api.fit_to_face(self.design, (self.cyl, "Face1"), max_seconds=0)
        self.assertEqual(len(self.doc.Objects), n)

    def test_a_flat_design_cannot_bend_onto_the_face(self):
        flat = api.make_pattern(self.doc, "miura", rows=2, columns=2, fold=0.0)
        design = api.make_design(self.doc, flat)
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(OrigamiError, "flat") as err:
            api.fit_to_face(design, (self.cyl, "Face1"))
        self.assertEqual(len(self.doc.Objects), n)
        # FreeCAD's own way of folding it, not the command line's
        text = str(err.exception)
        self.assertIn("give its pattern a Fold above 0", text)
        self.assertNotIn("`", text)
        self.assertNotIn("--", text)

    def test_a_failed_refit_keeps_the_last_good_fit(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        X, nfaces = _X(fit), len(fit.Shape.Faces)
        fit.Target = (self.cyl, ["Edge1"])
        self.doc.recompute()
        self.assertFalse(fit.isValid())
        self.assertTrue(fit.Status.startswith("fit failed:"), fit.Status)
        self.assertIn("Edge1 is not a face", fit.Status)
        self.assertIn("last good fit is kept", fit.Status)
        np.testing.assert_array_equal(_X(fit), X)
        self.assertEqual(len(fit.Shape.Faces), nfaces)
        # the face back: fitted again
        fit.Target = (self.cyl, ["Face1"])
        self.doc.recompute()
        self.assertOnCylinder(fit)

    def test_bad_property_values_are_refused(self):
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        fit.MaxSeconds = -1.0
        self.assertEqual(fit.MaxSeconds, fo.MAX_SECONDS)
        fit.Tolerance = -1.0
        self.assertEqual(float(fit.Tolerance.Value), 0.0)


class TestFitTargetScale(FitCase):
    """A face of any size is meshed the same (scaled to tolerances.TARGET_MESH_SCALE): a
    0.01 mm sphere face meshed at its own size did not finish; a huge or far face is fitted
    with warnings that say so."""

    def sphere(self, radius, name):
        sph = self.doc.addObject("Part::Sphere", name)
        sph.Radius = radius
        self.doc.recompute()
        return sph

    def test_a_tiny_sphere_face_is_meshed_like_a_large_one(self):
        tiny = self.sphere(0.01, "Tiny").Shape.Faces[0]
        big = self.sphere(5.0, "Big").Shape.Faces[0]
        Vt, Tt = fo.face_mesh(tiny)
        Vb, Tb = fo.face_mesh(big)
        self.assertEqual(len(Tt), len(Tb))
        self.assertLessEqual(len(Tb), tol.TARGET_MAX_TRIANGLES)
        np.testing.assert_allclose(Vt * 500.0, Vb, atol=1e-9 * 10.0)
        self.assertLessEqual(np.abs(np.linalg.norm(Vt, axis=1) - 0.01).max(), 1e-12)

    def test_a_tolerance_finer_than_auto_is_raised_to_it(self):
        face = self.sphere(5.0, "Big").Shape.Faces[0]
        auto = tol.TARGET_TESSELLATION_REL * float(face.BoundBox.DiagonalLength)
        self.assertEqual(fo.mesh_tolerance(face, 1e-9), auto)
        self.assertEqual(fo.mesh_tolerance(face, 0.5), 0.5)
        fit = api.fit_to_face(self.design, (self.cyl, "Face1"))
        fit.Tolerance = 1e-9
        self.doc.recompute()
        self.assertIn("(raised from 1e-09 mm: the finest is auto)", fit.Status)

    def test_a_face_over_the_triangle_budget_is_one_error(self):
        face = self.sphere(5.0, "Big").Shape.Faces[0]
        saved = tol.TARGET_MAX_TRIANGLES
        tol.TARGET_MAX_TRIANGLES = 100
        try:
            with self.assertRaisesRegex(OrigamiError, "too finely curved for a mesh of at "
                                                      "most 100 triangles"):
                fo.face_mesh(face)
        finally:
            tol.TARGET_MAX_TRIANGLES = saved

    def test_a_far_huge_face_is_fitted_with_warnings(self):
        box = self.doc.addObject("Part::Box", "FarBox")
        box.Length = box.Width = box.Height = 1000.0
        box.Placement.Base = FreeCAD.Vector(1e4, 0, 0)
        self.doc.recompute()
        fit = api.fit_to_face(self.design, (box, "Face1"))
        self.assertTrue(fit.Status.startswith("fitted"), fit.Status)
        self.assertIn("the design covers a small part of the target", fit.Status)
        self.assertIn("the rigid alignment moved the design by", fit.Status)
        self.assertIn("rigidly moved", fit.Status)
        # the fitted points lie on the face x = 1e4 (Face1 of a box is its x = 0 side)
        self.assertLessEqual(np.abs(_global(fit, fitted_points(fit))[:, 0] - 1e4).max(), 1e-6)


if __name__ == "__main__":
    unittest.main()
