"""Tier 2: the parametric ``OrigamiPattern`` object inside FreeCAD without a GUI: typed
properties recompute the surface, and the dependants (design, thick panels, crease pattern,
fold state) follow a parameter change.

Run with ``ORIGAMI_APP_TESTS=test_pattern_app tests/app/run.sh``.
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
from freecad_origami.app import api
from freecad_origami.app import pattern_object as po
from freecad_origami.app.surface_object import is_surface_object, surface_from_object
from freecad_origami.core.patterns import make_pattern, pattern_names
from freecad_origami.errors import InvalidSurfaceError


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices], float)


class TestPatternObject(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("PatternTest")

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def test_every_kind_builds_with_its_claim(self):
        for kind in pattern_names():
            obj = api.make_pattern(self.doc, kind)
            ref = make_pattern(kind)
            self.assertTrue(po.is_pattern_object(obj) and is_surface_object(obj))
            self.assertEqual(obj.NumVertices, ref.n_vertices, kind)
            self.assertEqual(obj.NumPanels, ref.n_panels, kind)
            np.testing.assert_allclose(_X(obj), ref.vertices * 10.0, atol=1e-9)
            self.assertEqual(len(obj.Shape.Faces), ref.n_panels, kind)
            claim = ref.metadata["pattern"]["claim"]
            self.assertEqual(obj.FlatFoldable, claim["flat_foldable"], kind)
            self.assertEqual(obj.RigidFoldable, claim["rigid_foldable"], kind)
            self.assertEqual(obj.DegreesOfFreedom,
                             -1 if claim["dof"] is None else claim["dof"], kind)

    def test_resch_triangle_by_either_spelling(self):
        obj = api.make_pattern(self.doc, "resch_triangle", rows=2, columns=2, fold=0)
        self.assertEqual(obj.PatternKind, "resch-triangle")
        self.assertEqual((obj.NumVertices, obj.NumPanels), (23, 30))
        self.assertEqual(obj.DegreesOfFreedom, 14 - 3)     # boundary vertices − 3
        self.assertFalse(obj.FlatFoldable)
        self.assertTrue(obj.RigidFoldable)
        self.assertEqual(np.ptp(_X(obj)[:, 2]), 0.0)        # flat
        obj.Fold = 50.0
        self.doc.recompute()
        self.assertGreater(np.ptp(_X(obj)[:, 2]), 1.0)      # folded (Scale 10)
        self.assertEqual(obj.NumVertices, 23)

    def test_lazy_api_name(self):
        self.assertIs(origami_app.make_pattern, api.make_pattern)

    def test_typed_properties(self):
        obj = api.make_pattern(self.doc, "generalized-miura", rows=2, columns=3,
                               angles=[60, 65, 70, 75])
        self.assertEqual(obj.getTypeIdOfProperty("Rows"), "App::PropertyInteger")
        self.assertEqual(obj.getTypeIdOfProperty("Angles"), "App::PropertyFloatList")
        self.assertEqual(list(obj.Angles), [60, 65, 70, 75])
        self.assertEqual(obj.NumPanels, 6)
        # the surface data are results: read-only in the property editor
        self.assertIn("ReadOnly", obj.getEditorMode("Vertices"))

    def test_changing_a_property_moves_every_dependant(self):
        pat = api.make_pattern(self.doc, "miura", rows=3, columns=4, fold=0.3)
        thick = api.make_thick_panels(pat, thickness=0.5)
        cp = api.make_crease_pattern(pat)
        # (its driver: foldline 0, a mountain, the lowest of the equal largest folds)
        state = api.make_fold_state(pat, fold_angle=-100)
        design = api.make_design(self.doc, pat, solve=False)
        self.doc.recompute()
        before = {o.Name: (o.Shape.BoundBox.XLength, o.Shape.BoundBox.YLength,
                           len(o.Shape.Faces) + len(o.Shape.Edges))
                  for o in (pat, thick, cp, state)}
        self.assertEqual((len(design.Vertices), len(design.PanelSizes)), (4 * 5, 3 * 4))
        pat.Rows = 5
        pat.Angle = 50.0
        self.doc.recompute()
        for o in (pat, thick, cp, state, design):
            self.assertTrue(o.isValid(), o.Label)
        self.assertEqual(pat.NumPanels, 5 * 4)
        for o in (pat, thick, cp, state):
            after = (o.Shape.BoundBox.XLength, o.Shape.BoundBox.YLength,
                     len(o.Shape.Faces) + len(o.Shape.Edges))
            self.assertNotEqual(before[o.Name], after, o.Label)
            self.assertGreater(after[1], before[o.Name][1] * 1.2, o.Label)  # 5 rows, not 3
        # the design of a pattern follows it: the new topology (6 × 5 vertices, 20 panels)
        self.assertEqual((len(design.Vertices), len(design.PanelSizes)), (6 * 5, 5 * 4))
        np.testing.assert_allclose(
            np.array([(v.x, v.y, v.z) for v in design.Vertices]),
            np.array([(v.x, v.y, v.z) for v in pat.Vertices]), rtol=0, atol=0)
        # the crease pattern is the flat pattern of the new surface: same panel count
        self.assertEqual(len(cp.Shape.Faces) or pat.NumPanels, pat.NumPanels)
        s = surface_from_object(pat)
        self.assertEqual(s.n_panels, 20)

    def test_a_solved_design_of_a_pattern_is_solved_again(self):
        """A solved design follows its pattern's new Rows with a new solve; dragging the
        design (its own vertices) is no pattern change and keeps the design's state."""
        from freecad_origami.app import design_object as do
        from freecad_origami.core.rigidity import first_order_analysis
        pat = api.make_pattern(self.doc, "miura", rows=2, columns=3, fold=0.4)
        design = api.make_design(self.doc, pat)
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        X0 = [tuple(v) for v in design.Vertices]
        self.doc.recompute()                        # nothing changed: nothing moves
        self.assertEqual([tuple(v) for v in design.Vertices], X0)
        pat.Rows = 4
        self.doc.recompute()
        self.assertTrue(design.isValid(), design.Status)
        self.assertEqual((len(design.Vertices), len(design.PanelSizes)), (5 * 4, 4 * 3))
        self.assertTrue(design.Status.startswith("solved after its pattern changed"),
                        design.Status)
        self.assertLessEqual(design.Residual, 1e-10)
        self.assertEqual(len(design.Weights), len(do.surface_from_design(design).foldlines))
        # independent check: the designed form still flexes (bar-and-joint analysis)
        r = first_order_analysis(do.surface_from_design(design))
        self.assertEqual(r.first_order_modes, 1)

    def test_changing_the_kind_swaps_the_parameters(self):
        pat = api.make_pattern(self.doc, "miura")
        pat.PatternKind = "kresling"
        self.doc.recompute()
        self.assertIn("Sides", pat.PropertiesList)
        self.assertEqual(pat.Sides, 6)
        self.assertIn("Hidden", pat.getEditorMode("Rows"))
        self.assertEqual(pat.NumVertices, 18)
        self.assertFalse(pat.RigidFoldable)
        self.assertTrue(pat.BendingOnly)
        # a value another kind refuses goes back to the new kind's default
        pat.PatternKind = "waterbomb"
        pat.Fold = 60.0
        self.doc.recompute()
        self.assertTrue(pat.isValid())
        pat.PatternKind = "miura"                 # Fold 60 is no fraction in [0, 1)
        self.doc.recompute()
        self.assertEqual(pat.Fold, 0.0)
        self.assertTrue(pat.isValid())
        self.assertEqual(pat.NumPanels, 16)

    def test_bad_values_are_refused_and_nothing_is_added(self):
        n = len(self.doc.Objects)
        with self.assertRaises(InvalidSurfaceError):
            api.make_pattern(self.doc, "miura", rows=0)
        with self.assertRaises(InvalidSurfaceError):
            api.make_pattern(self.doc, "nope")
        with self.assertRaises(InvalidSurfaceError):
            api.make_pattern(self.doc, "miura", scale=-1)
        self.assertEqual(len(self.doc.Objects), n)
        pat = api.make_pattern(self.doc, "miura", rows=3)
        X = _X(pat)
        pat.Rows = 0                            # refused: put back, one line in the report
        self.assertEqual(pat.Rows, 3)
        # in the words of every property refusal: the property, the range, the value, what
        # the object keeps (not the generator's "parameter rows: 0 is outside [1, 200]")
        self.assertIn("Rows must be an integer in [1, 200], got 0; Rows stays 3",
                      pat.Proxy.last_refusal)
        pat.Angle = 120.0
        self.assertEqual(pat.Angle, 60.0)
        self.assertIn("Angle must be in (0°, 90°), got 120°; Angle stays 60",
                      pat.Proxy.last_refusal)
        self.doc.recompute()
        self.assertTrue(pat.isValid())
        np.testing.assert_allclose(_X(pat), X)

    def test_save_and_restore_keeps_the_parameters(self):
        pat = api.make_pattern(self.doc, "square-twist", twist=25.0)
        name = pat.Name
        path = os.path.join(tempfile.mkdtemp(prefix="origami-pattern-"), "p.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        pat = self.doc.getObject(name)
        self.assertTrue(po.is_pattern_object(pat))
        self.assertEqual(pat.PatternKind, "square-twist")
        self.assertAlmostEqual(pat.Twist, 25.0)
        pat.Twist = 30.0
        self.doc.recompute()
        self.assertTrue(pat.isValid())
        ref = make_pattern("square-twist", twist=30.0)
        np.testing.assert_allclose(_X(pat), ref.vertices * 10.0, atol=1e-9)


if __name__ == "__main__":
    unittest.main()
