"""Tier 3: the API commands in a real FreeCAD GUI (under Xvfb): Origami_ImportShape on a
selected Part box, then Origami_FoldState and Origami_ReciprocalFigure.

Run by ``tests/gui/run.sh`` (gui_driver.py lists this module); a Traceback anywhere in the
log fails the tier (run.sh scans for it).
"""
import os
import unittest

from gui_driver import gui_out, import_freecad, settle as _settle

FreeCAD, FreeCADGui, Part = import_freecad("FreeCAD", "FreeCADGui", "Part")

OUT = gui_out()


def _origami(doc, typ):
    return [o for o in doc.Objects
            if getattr(getattr(o, "Proxy", None), "Type", None) == typ]


class TestApiCommands(unittest.TestCase):
    def setUp(self):
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        self.doc = FreeCAD.newDocument("OrigamiApiGui")
        FreeCADGui.Selection.clearSelection()

    def tearDown(self):
        FreeCADGui.Selection.clearSelection()
        FreeCAD.closeDocument(self.doc.Name)

    def test_1_import_box(self):
        from freecad_origami.gui import import_shape
        from freecad_origami.gui.surface_viewprovider import ViewProviderOrigamiSurface
        for name in import_shape.COMMAND_NAMES:
            cmd = FreeCADGui.Command.get(name) if hasattr(FreeCADGui, "Command") else None
            if cmd is not None:
                self.assertTrue(cmd.getInfo()["toolTip"] if hasattr(cmd, "getInfo") else True)
        for cls in import_shape.command_classes():
            res = cls().GetResources()
            self.assertTrue(os.path.isfile(res["Pixmap"]), res["Pixmap"])
            self.assertTrue(res["ToolTip"])
        box = self.doc.addObject("Part::Feature", "Box")
        box.Shape = Part.makeBox(20, 30, 40)
        self.doc.recompute()
        cls = import_shape.command_classes()[0]
        self.assertFalse(cls().IsActive())  # nothing selected
        FreeCADGui.Selection.addSelection(box)
        self.assertTrue(cls().IsActive())
        n_undo = self.doc.UndoCount
        FreeCADGui.runCommand("Origami_ImportShape")
        _settle()
        surfs = _origami(self.doc, "OrigamiSurface")
        self.assertEqual(len(surfs), 1)
        s = surfs[0]
        self.assertTrue(s.isValid(), s.State)
        self.assertEqual(s.NumPanels, 6)
        self.assertEqual(s.Kind, "closed")
        self.assertIsInstance(s.ViewObject.Proxy, ViewProviderOrigamiSurface)
        self.assertEqual(self.doc.UndoCount, n_undo + 1)

    def test_2_fold_state_and_reciprocal(self):
        from freecad_origami.app import api
        from freecad_origami.gui.fold_state_viewprovider import ViewProviderOrigamiFoldState
        design = api.make_design(self.doc, "miura-folded")
        FreeCADGui.Selection.addSelection(design)
        FreeCADGui.runCommand("Origami_ReciprocalFigure")
        _settle()
        figs = _origami(self.doc, "OrigamiReciprocalFigure")
        self.assertEqual(len(figs), 1)
        self.assertEqual(len(figs[0].Shape.Edges), len(design.Weights))
        # the command leaves what it made selected; the fold state is of the design
        self.assertEqual([o.Name for o in FreeCADGui.Selection.getSelection()],
                         [figs[0].Name])
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(design)
        FreeCADGui.runCommand("Origami_FoldState")
        _settle()
        states = _origami(self.doc, "OrigamiFoldState")
        self.assertEqual(len(states), 1)
        fs = states[0]
        self.assertTrue(fs.isValid(), fs.State)
        vp = fs.ViewObject.Proxy
        self.assertIsInstance(vp, ViewProviderOrigamiFoldState)
        self.assertEqual(vp.coords.point.getNum(), len(fs.Vertices))
        fs.FoldAngle = 0.5 * (fs.MinAngle + fs.MaxAngle)
        self.doc.recompute()
        _settle()
        self.assertTrue(fs.isValid(), fs.State)
        self.assertLessEqual(fs.Residual, 1e-9)
        v = FreeCADGui.ActiveDocument.ActiveView
        v.viewIsometric()
        v.fitAll()
        _settle()
        os.makedirs(OUT, exist_ok=True)
        v.saveImage(os.path.join(OUT, "fold_state.png"), 800, 600, "White")

    def test_3_fold_panel_unfolds_to_flat_without_a_bifurcation_note(self):
        """Session 8: the Fold task panel's motion of a folded Miura runs back to the flat
        state; before, that half ended with 'rank change of the constraint Jacobian at
        driver angle 0°', shown as the panel's note, and a first frame off flat. Now no note
        and a flat first frame (every fold 0, from the panels' normals)."""
        import numpy as np
        from freecad_origami.app import api
        from freecad_origami.app.topology import surface_of
        from freecad_origami.gui.fold_taskpanel import simulated_motion
        surface = surface_of(api.make_surface(self.doc, "miura-folded"))
        frames, angles, start, note = simulated_motion(surface)
        self.assertIsNotNone(frames, note)
        self.assertNotIn("rank change", note)
        self.assertNotIn("bifurcation", note)
        self.assertGreater(start, 0)
        self.assertLess(abs(angles[0]), 1e-9)
        X = np.asarray(frames[0], float)
        # every fold 0, measured by Surface.fold_angles (the panels' normals)
        rho = surface.with_vertices(X).fold_angles
        self.assertLess(float(np.max(np.abs(rho))), 1e-9)


if __name__ == "__main__":
    unittest.main()
