"""The app layer's shared pieces, inside FreeCAD without a GUI: ``feature.transaction``, the
topology helper ``app/topology.py``, ``api.analyze`` (checked against the independent
bar-and-joint count of ``core/rigidity.py``), the drag session's own threshold and figure, and
the typed ``FoldRangeError`` of thick panels."""
import json
import unittest

import numpy as np

import FreeCAD

from freecad_origami import tolerances as tol
from freecad_origami import app as origami_app
from freecad_origami.app import api, topology
from freecad_origami.app import design_object as do
from freecad_origami.app.feature import transaction
from freecad_origami.app.surface_object import make_surface_object
from freecad_origami.core.examples_basic import miura_ori
from freecad_origami.core.generators import make_example
from freecad_origami.core.rigidity import first_order_analysis
from freecad_origami.errors import (FoldRangeError, InvalidSurfaceError, OrigamiError,
                                    SolverError)


class _Doc(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("OrigamiStructure")
        self.doc.UndoMode = 1

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiStructure"):
                FreeCAD.closeDocument(name)


class TestTransaction(_Doc):
    def _names(self):
        return sorted(o.Name for o in self.doc.Objects)

    def test_commit_abort_and_commit_on(self):
        undo0 = self.doc.UndoCount
        with transaction(self.doc, "Add one"):
            self.doc.addObject("App::FeaturePython", "A")
        self.assertEqual(self._names(), ["A"])
        self.assertEqual(self.doc.UndoCount, undo0 + 1)
        self.assertEqual(self.doc.UndoNames[0], "Add one")
        # an error inside: the document as before, no undo step, the error propagates
        with self.assertRaises(ValueError):
            with transaction(self.doc, "Add and fail"):
                self.doc.addObject("App::FeaturePython", "B")
                raise ValueError("boom")
        self.assertEqual(self._names(), ["A"])
        self.assertEqual(self.doc.UndoCount, undo0 + 1)
        # commit_on: what the block did stays (one undo step), the error still propagates
        with self.assertRaises(SolverError):
            with transaction(self.doc, "Keep on solver error", commit_on=SolverError):
                self.doc.addObject("App::FeaturePython", "C")
                raise SolverError("did not converge")
        self.assertEqual(self._names(), ["A", "C"])
        self.assertEqual(self.doc.UndoCount, undo0 + 2)
        # ... but only for those types
        with self.assertRaises(InvalidSurfaceError):
            with transaction(self.doc, "Other error", commit_on=SolverError):
                self.doc.addObject("App::FeaturePython", "D")
                raise InvalidSurfaceError("bad")
        self.assertEqual(self._names(), ["A", "C"])
        self.doc.undo()
        self.assertEqual(self._names(), ["A"])

    def test_disabled_runs_inside_the_callers_transaction(self):
        undo0 = self.doc.UndoCount
        with transaction(self.doc, "Outer"):
            with transaction(self.doc, "Inner", enabled=False):
                self.doc.addObject("App::FeaturePython", "A")
            self.doc.addObject("App::FeaturePython", "B")
        self.assertEqual(self.doc.UndoCount, undo0 + 1)
        self.doc.undo()
        self.assertEqual(self._names(), [])


class TestTopology(_Doc):
    def test_round_trip_and_lenient_read(self):
        s = miura_ori(3, 3, a=10.0, b=10.0, fold=0.4)
        obj = make_surface_object(self.doc, s)
        faces, pairs, letters = topology.read_topology(obj)
        self.assertEqual([list(map(int, p)) for p in s.panels], [list(f) for f in faces])
        self.assertEqual(pairs, [tuple(map(int, e)) for e in s.edges])
        self.assertEqual(letters, "".join(s.assignment))
        self.assertEqual(topology.topology_values(s)["PanelSizes"], list(obj.PanelSizes))
        panels = topology.panels_of(obj, "here")
        self.assertEqual(len(panels), s.n_panels)
        # broken data: the display reader gives nothing, the checked one names the property
        obj.PanelIndices = [int(i) + (100 if k == 2 else 0)
                            for k, i in enumerate(obj.PanelIndices)]
        self.assertEqual(topology.read_topology(obj), ([], [], ""))
        with self.assertRaises(InvalidSurfaceError) as cm:
            topology.panels_of(obj, "here")
        self.assertTrue(str(cm.exception).startswith("here: PanelIndices[2] = "), cm.exception)
        self.assertIn("(panel 0) is out of range", str(cm.exception))

    def test_surface_of_asks_the_proxy_and_refuses_the_rest(self):
        design = api.make_design(self.doc, "snub-dodecahedron", solve=False)
        X = do.vertices_array(design) * 1.5
        design.Vertices = [FreeCAD.Vector(*map(float, p)) for p in X]
        s = topology.surface_of(design)  # the design's own vertices, not its base's
        np.testing.assert_allclose(s.vertices, X)
        self.assertEqual(s.n_panels, 92)
        box = self.doc.addObject("Part::Box", "Box")
        with self.assertRaises(InvalidSurfaceError) as cm:
            topology.surface_of(box)
        self.assertIn("'Box' is not an origami surface", str(cm.exception))
        self.assertFalse(topology.is_surface_like(box))
        self.assertFalse(topology.is_surface_like(None))
        # the old home keeps the names
        from freecad_origami.app import thick_object
        self.assertIs(thick_object.surface_of, topology.surface_of)
        self.assertIs(thick_object.is_surface_like, topology.is_surface_like)


class TestAnalyze(_Doc):
    def test_surface_and_design_against_the_bar_joint_count(self):
        self.assertIs(origami_app.analyze, api.analyze)
        base = api.make_surface(self.doc, "snub-dodecahedron")
        rigid = api.analyze(base)
        self.assertTrue(rigid.success)
        self.assertEqual(rigid.first_order_modes, 0)
        self.assertEqual(rigid.classification, "rigid")
        self.assertEqual((rigid.vertices, rigid.panels, rigid.foldlines), (60, 92, 150))
        self.assertIsNone(rigid.residual)
        # independent: the bar-and-joint framework of the same surface has no flex
        self.assertEqual(first_order_analysis(make_example("snub-dodecahedron"))
                         .first_order_modes, 0)
        design = api.make_design(self.doc, base)
        shaky = api.analyze(design)
        self.assertEqual(shaky.first_order_modes, 1)
        self.assertIn(shaky.classification, ("infinitesimal", "finite"))
        self.assertLessEqual(shaky.residual, 1e-9)
        self.assertGreaterEqual(
            first_order_analysis(do.surface_from_design(design)).first_order_modes, 1)
        d = json.loads(json.dumps(shaky.to_dict()))
        self.assertEqual(d["first_order_modes"], 1)
        self.assertEqual(d["label"], design.Label)
        self.assertIn("first-order modes (weights at fixed shape): 1", shaky.message)
        self.assertIn(f"classification: {shaky.classification}", shaky.message)

    def test_a_drawing_exact_only_to_its_precision_names_freecads_command(self):
        """The library's reason says the drawing is rigid-foldable only to its precision
        and that designing it makes that exact; FreeCAD names its own command for it, not
        the command line's ``design --from FILE``."""
        import os
        import freecad_origami
        shared = os.environ.get("ORIGAMI_SHARED") or os.path.join(
            os.path.dirname(os.path.realpath(freecad_origami.ROOT_DIR)), "shared")
        path = os.path.join(shared, "data", "external", "origami-simulator", "miura-ori.svg")
        self.assertTrue(os.path.isfile(path), f"{path} missing (set ORIGAMI_SHARED)")
        res = api.analyze(api.make_surface(self.doc, path))
        self.assertEqual(res.classification, "finite")
        self.assertIn("designing it (Eq. 10)", res.reason)
        self.assertTrue(res.reason.endswith("; Origami → Solve design on the surface does "
                                            "that"), res.reason)
        self.assertEqual(res.reason.count("Eq. 10"), 1, res.reason)   # said once, not twice
        self.assertNotIn("`", res.message)
        self.assertNotIn("--", res.message)

    def test_not_an_origami_object(self):
        box = self.doc.addObject("Part::Box", "Box")
        with self.assertRaises(OrigamiError) as cm:
            api.analyze(box)
        self.assertIn("neither an Origami surface nor a design", str(cm.exception))


class TestDragSessionKnowsItsRoom(_Doc):
    def test_threshold_figure_and_weights(self):
        design = api.make_design(self.doc, "snub-dodecahedron")
        session = do.DragSession(design)
        self.assertIsNone(session.weights)  # set by begin(), declared in __init__
        self.assertEqual(session.residual_threshold, tol.RESIDUAL_REL)
        st = session.make_state()
        self.assertTrue(session.satisfied(st))
        P = session.reciprocal_segments(st)
        self.assertEqual(P.shape, (2 * 150, 3))
        # segment e of the figure is w_e times foldline e (Tachi, Theorem 1): |w_e| × length
        s = do.surface_from_design(design)
        E = s.edges[s.foldlines]
        lengths = np.linalg.norm(s.vertices[E[:, 0]] - s.vertices[E[:, 1]], axis=1)
        seg = np.linalg.norm(P[0::2] - P[1::2], axis=1)
        W = np.abs(np.asarray(list(design.Weights), float))
        np.testing.assert_allclose(seg, W * lengths, rtol=1e-6, atol=1e-9 * W.max())
        session.begin([0])
        self.assertEqual(session.weights.shape, (60,))
        session.cancel()
        rng = np.random.default_rng(1)
        bent = session.make_state(X=st.X + 0.05 * st.ref_length * rng.standard_normal(st.X.shape))
        self.assertFalse(session.satisfied(bent))


class TestFoldRangeError(unittest.TestCase):
    def test_thick_panels_raise_it_typed(self):
        from freecad_origami.fabrication.thick import thick_panels
        s = miura_ori(4, 4, a=20.0, b=20.0, fold=0.5)  # flat-folded targets: ±180°
        with self.assertRaises(FoldRangeError) as cm:
            thick_panels(s, 1.0, method="tapered", side="both")
        self.assertEqual(cm.exception.max_fold_degrees, 180.0)
        thick_panels(s, 1.0, method="tapered", side="both", rho_max=120.0)  # reachable


if __name__ == "__main__":
    unittest.main()
