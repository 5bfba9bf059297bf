"""Tier 3: fit a design to a face in the GUI, driven through the REAL window system.

A solved Miura-ori design lies on top of a Part cylinder patch. Real clicks (xdotool) select
the design in the 3D view and, with Ctrl, the cylinder's curved face; a click on the Origami
toolbar's "Fit design to face" button runs the command. The test then reads from the
document: one ``OrigamiFit`` linking the design and ``Cylinder`` ``Face1``, its fitted points
(the panel centroids of the folded Miura) on the exact cylinder within 2 % of the face's
size, residual ≤ 1e-10, one undo step, the design hidden, the fit selected (its results in
the property editor). Screenshot:
``fit_design.png`` (the fitted design on its face, the fit's properties beside it).
"""
import os
import sys
import unittest

import numpy as np

import FreeCAD
import FreeCADGui

from test_gui import image_stats
from test_pattern_gui import _widen_docks
from test_workflow_gui import (XDOTOOL, _click_widget, _property_rows, _pump,
                               _screen_of_point, _shot, _show_model_panel, _until, _widgets,
                               _xdo, close_document, open_workbench_document)

# the cylinder helpers of the app tier (the same scene, the same exact-distance check)
_APP = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "app")
if _APP not in sys.path:
    sys.path.insert(0, _APP)
from test_fit_app import (_X, _global, add_cylinder_under, cylinder_distances,  # noqa: E402
                          fitted_points)

COMMAND = "Origami_FitToFace"


def _toolbar_button(menu_text):
    """The visible tool button whose action's text is ``menu_text``."""
    _, _, QtWidgets = _widgets()
    for bar in FreeCADGui.getMainWindow().findChildren(QtWidgets.QToolBar):
        for action in bar.actions():
            if action.objectName() == COMMAND or action.text().replace("&", "") == menu_text:
                w = bar.widgetForAction(action)
                if w is not None and w.isVisible():
                    return w
    return None


def _click_at(x, y, ctrl=False):
    _xdo("mousemove", "--sync", x, y)
    _pump(3)
    if ctrl:
        _xdo("keydown", "ctrl")
    try:
        _xdo("click", 1)
    finally:
        if ctrl:
            _xdo("keyup", "ctrl")
    _pump(10)


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestFitGui(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        _, cls.doc = open_workbench_document("OrigamiFitGui", build=cls._build)

    @classmethod
    def _build(cls, doc):
        from freecad_origami.app import api
        cls.pattern = api.make_pattern(doc, "miura", rows=6, columns=6, fold=0.4)
        cls.design = api.make_design(doc, cls.pattern)
        cls.cyl = add_cylinder_under(doc, cls.design, radius_factor=0.7, angle=100.0)
        cls.pattern.ViewObject.Visibility = False
        cls.view = FreeCADGui.getDocument(doc.Name).ActiveView
        cls.view.viewIsometric()
        cls.view.fitAll()
        _pump(10)

    @classmethod
    def tearDownClass(cls):
        close_document(cls.doc)

    def _fits(self):
        from freecad_origami.app.fit_object import is_fit_object
        return [o for o in self.doc.Objects if is_fit_object(o)]

    def _pick_point(self, P, name, face_prefix):
        """The root pixel of 3D point P, checked to pick object ``name``'s face there."""
        sx, sy = self.view.getPointOnScreen(FreeCAD.Vector(*map(float, P)))
        info = self.view.getObjectInfo((int(sx), int(sy)))
        self.assertIsNotNone(info, f"nothing under {P}")
        self.assertEqual(info["Object"], name)
        self.assertTrue(info["Component"].startswith(face_prefix), info)
        return _screen_of_point(self.view, P), info["Component"]

    def test_1_select_design_and_face_with_clicks_then_the_toolbar(self):
        from freecad_origami.app.topology import surface_of
        from freecad_origami.gui.commands.fitting import FitToFaceCommand
        FreeCADGui.Selection.clearSelection()
        _pump(5)
        self.assertFalse(FitToFaceCommand().IsActive())     # nothing selected yet
        # the design: a click on a panel in the middle
        s = surface_of(self.design)
        c = s.panel_centroids[int(np.argmin(np.linalg.norm(
            s.panel_centroids - s.vertices.mean(axis=0), axis=1)))]
        (x, y), _ = self._pick_point(c, self.design.Name, "")  # a panel or a crease
        _click_at(x, y)
        self.assertEqual([o.Name for o in FreeCADGui.Selection.getSelection()],
                         [self.design.Name])
        self.assertFalse(FitToFaceCommand().IsActive())     # the face is missing
        # the cylinder's curved face beyond the design (its top line, outside the pattern)
        bb = self.design.Shape.BoundBox
        top = np.array([bb.Center.x, bb.YMax + 0.3 * bb.YLength, 0.0])
        base = np.array(tuple(self.cyl.Placement.Base), float)
        top[2] = base[2] + float(self.cyl.Radius.Value)
        (x, y), face = self._pick_point(top, self.cyl.Name, "Face1")
        _click_at(x, y, ctrl=True)
        sel = {(s.Object.Name, tuple(s.SubElementNames))
               for s in FreeCADGui.Selection.getSelectionEx()}
        self.assertIn((self.cyl.Name, ("Face1",)), sel)
        self.assertTrue(any(n == self.design.Name for n, _subs in sel), sel)
        self.assertTrue(FitToFaceCommand().IsActive())
        # the command, from the toolbar
        n_undo = len(self.doc.UndoNames)
        button = _toolbar_button(FitToFaceCommand.menu.replace("&", ""))
        self.assertIsNotNone(button, "no visible 'Fit design to face' tool button")
        _click_widget(button)
        self.assertTrue(_until(lambda: self._fits()), "no OrigamiFit was added")
        (fit,) = self._fits()
        self.assertTrue(fit.isValid(), fit.Status)
        self.assertEqual(fit.Design, self.design)
        self.assertEqual((fit.Target[0], list(fit.Target[1])), (self.cyl, ["Face1"]))
        # on the exact cylinder (not the mesh the fit used), constraints kept
        d = cylinder_distances(self.cyl, _global(fit, fitted_points(fit)))
        self.assertLessEqual(d.max(), 0.02 * float(fit.TargetSize.Value))
        self.assertLessEqual(fit.Residual, 1e-10)
        self.assertTrue(fit.Status.startswith("fitted"), fit.Status)
        # one undo step; the fit shown instead of the design, and selected
        self.assertEqual(len(self.doc.UndoNames), n_undo + 1)
        self.assertTrue(self.doc.UndoNames[0].startswith("Fit "), self.doc.UndoNames[0])
        self.assertFalse(self.design.ViewObject.Visibility)
        self.assertTrue(fit.ViewObject.Visibility)
        self.assertEqual(FreeCADGui.Selection.getSelection(), [fit])
        vp = fit.ViewObject.Proxy
        self.assertEqual(vp.coords.point.getNum(), len(fit.Vertices))
        np.testing.assert_allclose(
            np.array([tuple(p) for p in vp.coords.point.getValues()]), _X(fit), atol=1e-4)
        type(self).fit = fit

    def test_2_properties_and_screenshot(self):
        fit = getattr(type(self), "fit", None)
        if fit is None:
            self.skipTest("test_1 made no fit")
        FreeCADGui.Selection.clearSelection()
        # selected for the property editor, without the 3D view's selection colour over
        # the creases in the picture
        fit.ViewObject.Selectable = False
        FreeCADGui.Selection.addSelection(fit)
        _show_model_panel()
        _widen_docks(420)
        self.cyl.ViewObject.ShapeColor = (0.72, 0.78, 0.86)
        self.cyl.ViewObject.Transparency = 55   # the panels below the mid-surface show
        self.view.viewIsometric()
        self.view.fitAll()
        _pump(20)
        rows = _property_rows()
        for name in ("MaxDistance", "RMSDistance", "Residual", "Status", "Design", "Target"):
            self.assertIn(name, rows)
        self.assertTrue(rows["Status"].startswith("fitted"), rows["Status"])
        self.assertIn("mm", rows["MaxDistance"])
        path = _shot("fit_design.png")
        fit.ViewObject.Selectable = True
        w, h, ncol, std, red, blue = image_stats(path)
        self.assertGreater(ncol, 50)
        self.assertGreater(red, 100, "mountain folds not visible")
        self.assertGreater(blue, 100, "valley folds not visible")

    def test_3_reciprocal_figure_command_takes_the_fit(self):
        from freecad_origami.app.reciprocal_object import is_reciprocal_object
        from freecad_origami.gui.commands.shapes import ReciprocalFigureCommand
        fit = getattr(type(self), "fit", None)
        if fit is None:
            self.skipTest("test_1 made no fit")
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(fit)
        self.assertTrue(ReciprocalFigureCommand().IsActive())
        FreeCADGui.runCommand(ReciprocalFigureCommand.name)
        self.assertTrue(_until(lambda: [o for o in self.doc.Objects
                                        if is_reciprocal_object(o) and o.Source == fit]),
                        "no reciprocal figure of the fit was added")
        (rf,) = [o for o in self.doc.Objects if is_reciprocal_object(o) and o.Source == fit]
        self.assertTrue(rf.isValid())
        self.assertEqual(rf.Segments, len(fit.Weights))
        self.assertLess(float(rf.RelativeClosureError), 1e-9)    # Eq. 11 of the fitted state


if __name__ == "__main__":
    unittest.main()
