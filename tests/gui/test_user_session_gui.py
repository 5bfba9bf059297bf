"""Tier 3: one designer's session with the workbench, driven through the REAL window system.

A user who has never seen the product does, in one document and in order, with xdotool
clicks and keys: "New pattern" from the toolbar (the kind picker answered with keys), a Fold
typed into the property editor, "Solve design" from the toolbar, a vertex dragged in the drag
task panel and Ctrl+Z / Ctrl+Shift+Z, thick panels, a crease pattern and a fold state from the
toolbar, bad values typed into the property editor (Rows 0, Thickness -1), save and reopen.
After each step the test reads the document (counts, residuals, undo names) and compares the
view providers' Coin coordinates with the document's vertices: the screen must show what the
document holds. Screenshots: ``session_*.png``.
"""
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

import FreeCAD
import FreeCADGui

import test_workflow_gui as _wf
from test_gui import _settle
import test_kit_gui as _kit   # a module: its TestCase classes must not run again here
from test_pattern_gui import _Picker
from test_workflow_gui import (XDOTOOL, _click_widget, _coin, _focus_view,
                               _property_rows, _pump, _shot,
                               _show_model_panel, _until, _widgets, _X, _xdo)

# the cylinder of the app tier's fit tests (the same scene, the same exact-distance check)
_APP = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "app")
if _APP not in sys.path:
    sys.path.insert(0, _APP)
from test_fit_app import (_global, add_cylinder_under, cylinder_distances,  # noqa: E402
                          fitted_points)

KIND = "miura"
FOLD = 0.4          # a folded Miura-ori: its design solves (a flat sheet has no 3D motion)


def _button(command):
    """The visible tool button of FreeCAD command ``command`` (action name or menu text)."""
    _, _, QtWidgets = _widgets()
    text = FreeCADGui.Command.get(command).getInfo()["menuText"].replace("&", "")
    for bar in FreeCADGui.getMainWindow().findChildren(QtWidgets.QToolBar):
        for action in bar.actions():
            if action.objectName() == command or action.text().replace("&", "") == text:
                w = bar.widgetForAction(action)
                if w is not None and w.isVisible():
                    return w
    return None


def _select(*objs):
    FreeCADGui.Selection.clearSelection()
    for o in objs:
        FreeCADGui.Selection.addSelection(o)
    _pump(8)


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestUserSession(unittest.TestCase):
    """One document, the steps in order; each step starts from the previous one's objects."""

    # the drag helpers of the workflow tests read self.design and self.view
    _vertex = _wf.TestWorkflow._vertex
    _drag = _wf.TestWorkflow._drag
    _edit_property = _wf.TestWorkflow._edit_property
    # the kit dialog answered through the X server, and the kit folder's checks
    _run_with_input = _kit.TestKitDialogRealInput._run_with_input
    _type_into = _kit.TestKitDialogRealInput._type_into
    _check_kit_folder = _kit._KitCase._check_kit_folder

    @classmethod
    def setUpClass(cls):
        cls.mw, cls.doc = _wf.open_workbench_document("OrigamiUserSession")
        cls.tmp = tempfile.mkdtemp(prefix="origami-session-")
        cls.path = os.path.join(cls.tmp, "session.FCStd")

    @classmethod
    def tearDownClass(cls):
        # the workflow tests' clean-up: a drag panel accepted, a task dialog closed, the
        # (reopened) document closed
        _wf.TestWorkflow.tearDownClass.__func__(cls)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @property
    def view(self):
        return FreeCADGui.getDocument(self.doc.Name).ActiveView

    def _click(self, command):
        button = _button(command)
        self.assertIsNotNone(button, f"no visible tool button for {command}")
        # FreeCAD updates the buttons' states on a timer after a selection change
        self.assertTrue(_until(button.isEnabled, 100), f"{command}'s tool button is disabled")
        _click_widget(button)

    def _click_answering_boxes(self, command):
        """Click ``command``'s tool button with the message boxes on (as a user has them);
        each box that opens is read and closed with a real click on its button. Returns
        [(icon, text)]."""
        QtCore, _, QtWidgets = _widgets()
        boxes = []

        def poll():
            w = QtWidgets.QApplication.activeModalWidget()
            if isinstance(w, QtWidgets.QMessageBox) and not any(b[2] is w for b in boxes):
                boxes.append((w.icon(), w.text(), w))
                _click_widget(w.findChildren(QtWidgets.QPushButton)[0])
                if QtWidgets.QApplication.activeModalWidget() is w:
                    w.done(0)                    # never leave a modal box open
        timer = QtCore.QTimer()
        timer.setInterval(200)
        timer.timeout.connect(poll)
        timer.start()
        os.environ.pop("ORIGAMI_NO_DIALOGS", None)
        try:
            self._click(command)
            _pump(20)
        finally:
            os.environ["ORIGAMI_NO_DIALOGS"] = "1"
            timer.stop()
        return [(icon, text) for icon, text, _w in boxes]

    def _assert_view_is_document(self, obj):
        """The view provider's Coin points are the document's vertices (float32)."""
        vp = obj.ViewObject.Proxy
        np.testing.assert_allclose(_coin(vp.coords.point), _X(obj), rtol=0, atol=1e-4)

    def _designs(self):
        return [o for o in self.doc.Objects if hasattr(o, "PanelSizes")
                and hasattr(o, "Residual") and hasattr(o, "Vertices")]

    def _objects_of(self, module, test):
        import importlib
        m = importlib.import_module(f"freecad_origami.app.{module}")
        return [o for o in self.doc.Objects if getattr(m, test)(o)]

    # ------------------------------------------------------------------ steps
    def test_1_new_pattern_and_a_typed_fold(self):
        from freecad_origami.gui.commands.patterns import pattern_choices
        picker = _Picker(dict(pattern_choices())[KIND])
        self._click("Origami_NewPattern")
        self.assertTrue(_until(lambda: self._objects_of("pattern_object", "is_pattern_object")))
        picker.timer.stop()
        self.assertIsNone(picker.error)
        (pat,) = self._objects_of("pattern_object", "is_pattern_object")
        self.assertEqual(pat.PatternKind, KIND)
        self.assertEqual(FreeCADGui.Selection.getSelection(), [pat])
        n_faces = len(pat.Shape.Faces)
        self.assertEqual(n_faces, pat.Rows * pat.Columns)
        z0 = pat.Shape.BoundBox.ZLength
        self.assertTrue(self._edit_property("Fold", str(FOLD)), "Fold row not edited")
        self.assertTrue(_until(lambda: abs(pat.Fold - FOLD) < 1e-12), f"Fold is {pat.Fold}")
        if "Touched" in pat.State:
            _xdo("key", "ctrl+r")
        self.assertTrue(_until(lambda: "Touched" not in pat.State), pat.State)
        self.assertTrue(pat.isValid(), pat.State)
        self.assertGreater(pat.Shape.BoundBox.ZLength, z0 + 1.0, "the pattern did not fold")
        self.assertEqual(len(pat.Shape.Faces), n_faces)
        # the view follows the document
        self.view.viewIsometric()
        self.view.fitAll()
        _pump(10)
        self.assertEqual(_property_rows()["Fold"].strip().split()[0].rstrip("0").rstrip("."),
                         str(FOLD).rstrip("0"))
        _shot("session_1_pattern.png")
        type(self).pattern = pat

    def test_2_solve_from_the_toolbar(self):
        from freecad_origami.app.design_object import surface_from_design
        from freecad_origami.core.rigidity import first_order_analysis
        pat = self.pattern
        _select(pat)
        n_undo = self.doc.UndoCount
        self._click("Origami_Solve")
        self.assertTrue(_until(lambda: self._designs()), "Solve added no design")
        designs = self._designs()
        self.assertEqual(len(designs), 1, [o.Name for o in self.doc.Objects])
        design = designs[0]
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        self.assertLessEqual(design.Residual, 1e-10)
        self.assertEqual(len(design.Vertices), (pat.Rows + 1) * (pat.Columns + 1))
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        # independently: the design folds
        self.assertGreaterEqual(first_order_analysis(surface_from_design(design))
                                .first_order_modes, 1)
        self.assertEqual(FreeCADGui.Selection.getSelection(), [design])
        self._assert_view_is_document(design)
        # the pattern is hidden: the design is drawn alone, not on top of its source
        self.assertFalse(pat.ViewObject.Visibility and design.ViewObject.Visibility,
                         "pattern and design both shown")
        self.view.fitAll()
        _pump(10)
        _shot("session_2_design.png")
        type(self).design = design

    def test_3_drag_then_undo_redo_keys(self):
        from freecad_origami.gui import drag_taskpanel
        design = self.design
        _select(design)
        self._click("Origami_Drag")
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is not None
                               and drag_taskpanel.ACTIVE.overlay.shown), "no drag panel")
        panel = drag_taskpanel.ACTIVE
        X0 = _X(design)
        n = self.doc.UndoCount
        self._drag(panel, steps=8)
        self.assertTrue(_until(lambda: not panel.session.active), "the drag is stuck")
        X1 = _X(design)
        self.assertGreater(np.abs(X1 - X0).max(), 1e-3, "the drag moved nothing")
        self.assertEqual(self.doc.UndoCount, n + 1)
        self.assertEqual(self.doc.UndoNames[0], "Drag vertices")
        self.assertLessEqual(design.Residual, 1e-8)
        np.testing.assert_allclose(_coin(panel.overlay.coords.point), X1, atol=1e-4)
        _shot("session_3_drag.png")
        # OK, then Ctrl+Z in the 3D view: the document and the picture go back
        panel.accept()
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is None))
        _focus_view(self.view)
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n), "Ctrl+Z did not undo")
        _pump(10)
        np.testing.assert_allclose(_X(design), X0, atol=1e-9)
        self._assert_view_is_document(design)
        _xdo("key", "ctrl+shift+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n + 1), "Ctrl+Shift+Z")
        _pump(10)
        np.testing.assert_allclose(_X(design), X1, atol=1e-9)
        self._assert_view_is_document(design)
        self.assertTrue(design.isValid())

    def test_4_fold_state_thick_panels_crease_pattern_from_the_toolbar(self):
        design = self.design
        n_p = len(design.PanelSizes)
        # the dragged design (Developable / Flat-foldable off) is infinitesimally flexible
        # only: "Fold state" refuses with one message and leaves the document as it was
        names, n_undo = {o.Name for o in self.doc.Objects}, self.doc.UndoCount
        _select(design)
        boxes = self._click_answering_boxes("Origami_FoldState")
        _, _, QtWidgets = _widgets()
        self.assertEqual(len(boxes), 1, boxes)
        icon, text = boxes[0]
        self.assertEqual(icon, QtWidgets.QMessageBox.Warning)
        self.assertIn("folding simulation failed", text)
        # the message says why and what to do (not only the corrector's numbers)
        self.assertIn("flexible to first order", text)
        self.assertIn("Developable and Flat-foldable on", text)
        self.assertNotIn("Traceback", text)
        self.assertEqual({o.Name for o in self.doc.Objects}, names)
        self.assertEqual(self.doc.UndoCount, n_undo)
        self.assertTrue(design.ViewObject.Visibility, "the refused fold state hid its design")
        self._assert_view_is_document(design)
        # Ctrl+Z: the solved (finitely foldable) Miura-ori comes back and folds
        _focus_view(self.view)
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n_undo - 1), "Ctrl+Z")
        _pump(10)
        self._assert_view_is_document(design)
        for command, check in (("Origami_FoldState", "FoldAngle"),
                               ("Origami_ThickPanels", "Volume"),
                               ("Origami_CreasePattern", None)):
            before = {o.Name for o in self.doc.Objects}
            n_undo = self.doc.UndoCount
            _select(design)
            self._click(command)
            self.assertTrue(_until(lambda: {o.Name for o in self.doc.Objects} - before),
                            f"{command} added nothing")
            _settle()
            self.assertEqual(self.doc.UndoCount, n_undo + 1, command)
            new = [self.doc.getObject(n) for n in {o.Name for o in self.doc.Objects} - before]
            main = [o for o in new if check is None or hasattr(o, check)]
            self.assertTrue(main, (command, [o.Name for o in new]))
            for o in new:
                self.assertTrue(o.isValid(), (o.Name, o.State))
            if command == "Origami_ThickPanels":
                thick = main[0]
                self.assertEqual(len(thick.Shape.Solids), n_p)
                self.assertGreater(thick.Volume.Value, 0.0)
                type(self).thick = thick
            elif command == "Origami_CreasePattern":
                cp = [o for o in new if o.Shape.Edges][0]
                self.assertAlmostEqual(cp.Shape.BoundBox.ZLength, 0.0, places=6)
                # the solved Miura-ori is developable: its net is one piece, every crease
                # and boundary edge drawn once
                r, c = self.pattern.Rows, self.pattern.Columns
                self.assertEqual((cp.NumIslands, cp.NumCutPairs), (1, 0))
                self.assertEqual(len(cp.PanelSizes), n_p)
                self.assertEqual(cp.NumSegments, r * (c + 1) + c * (r + 1))
                self.assertEqual(len(cp.Shape.Edges), cp.NumSegments)
                type(self).crease = cp
            else:
                fs = main[0]
                self.assertFalse(design.ViewObject.Visibility)   # the state replaces it
                self.assertEqual(len(fs.Shape.Faces), n_p)
                # Ctrl+Z: the state goes and its design is drawn again; Ctrl+Shift+Z: back
                name = fs.Name
                _focus_view(self.view)
                _xdo("key", "ctrl+z")
                self.assertTrue(_until(lambda: self.doc.getObject(name) is None), "Ctrl+Z")
                _pump(10)
                self.assertTrue(design.ViewObject.Visibility, "design hidden after Undo")
                _xdo("key", "ctrl+shift+z")
                self.assertTrue(_until(lambda: self.doc.getObject(name) is not None))
                _pump(10)
                fs = self.doc.getObject(name)
                self.assertTrue(_until(lambda: "Touched" not in fs.State), fs.State)
                self.assertFalse(design.ViewObject.Visibility)
                self.assertEqual(len(fs.Shape.Faces), n_p)
                type(self).fold_state = fs
        self.doc.recompute()
        self.view.viewIsometric()
        self.view.fitAll()
        _pump(10)
        _shot("session_4_fabrication.png")

    def test_5_bad_values_in_the_property_editor(self):
        pat, design, thick = self.pattern, self.design, self.thick
        rows, nv = pat.Rows, len(design.Vertices)
        _select(pat)
        self.assertTrue(self._edit_property("Rows", "0"))
        _pump(20)
        if "Touched" in pat.State:
            _xdo("key", "ctrl+r")
            _pump(20)
        # the editor refuses 0 (its minimum) or the object reports it; nothing half-changed
        self.assertGreaterEqual(pat.Rows, 1)
        self.doc.recompute()
        self.assertEqual(len(design.Vertices), (pat.Rows + 1) * (pat.Columns + 1))
        if pat.Rows == rows:
            self.assertEqual(len(design.Vertices), nv)
        _shot("session_5_rows0.png")
        vol = thick.Volume.Value
        t = thick.Thickness.Value
        _select(thick)
        self.assertTrue(self._edit_property("Thickness", "-1"))
        _pump(20)
        self.doc.recompute()
        self.assertAlmostEqual(thick.Thickness.Value, t)
        self.assertTrue(thick.isValid(), thick.State)
        self.assertAlmostEqual(thick.Volume.Value, vol, places=6)
        _shot("session_5_thickness.png")

    def test_6_save_and_reopen(self):
        names = sorted(o.Name for o in self.doc.Objects)
        X, design_name = _X(self.design), self.design.Name
        self.doc.saveAs(self.path)
        name = self.doc.Name
        FreeCAD.closeDocument(name)
        _pump(10)
        doc = FreeCAD.openDocument(self.path)
        type(self).doc = doc
        _pump(20)
        self.assertEqual(sorted(o.Name for o in doc.Objects), names)
        design = doc.getObject(design_name)
        np.testing.assert_allclose(_X(design), X, atol=1e-12)
        for o in doc.Objects:
            self.assertTrue(o.isValid(), (o.Name, o.State))
        design.ViewObject.Visibility = True
        _pump(5)
        self._assert_view_is_document(design)
        type(self).design = design
        FreeCADGui.getDocument(doc.Name).ActiveView.fitAll()
        _pump(10)
        _shot("session_6_reopened.png")

    def test_7_fit_to_face_then_undo_redo(self):
        from freecad_origami.app.fit_object import is_fit_object
        doc, design = self.doc, self.design
        fs = [o for o in doc.Objects if hasattr(o, "FoldAngle")]
        for o in fs:
            o.ViewObject.Visibility = False
        for o in doc.Objects:
            if hasattr(o, "Thickness") or hasattr(o, "NumIslands"):
                o.ViewObject.Visibility = False
        design.ViewObject.Visibility = True
        cyl = add_cylinder_under(doc, design, radius_factor=0.7, angle=100.0)
        view = FreeCADGui.getDocument(doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        _pump(10)
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(design)
        FreeCADGui.Selection.addSelection(cyl, "Face1")
        _pump(8)
        n_undo = doc.UndoCount
        self._click("Origami_FitToFace")
        fits = lambda: [o for o in doc.Objects if is_fit_object(o)]  # noqa: E731
        self.assertTrue(_until(fits), "no OrigamiFit was added")
        (fit,) = fits()
        self.assertTrue(fit.isValid(), fit.Status)
        self.assertLessEqual(fit.Residual, 1e-10)
        d = cylinder_distances(cyl, _global(fit, fitted_points(fit)))
        self.assertLessEqual(d.max(), 0.02 * float(fit.TargetSize.Value))
        self.assertEqual(doc.UndoCount, n_undo + 1)
        self.assertFalse(design.ViewObject.Visibility)
        self._assert_view_is_document(fit)
        _shot("session_7_fit.png")
        # Ctrl+Z: the fit goes, the design is drawn again; Ctrl+Shift+Z: the fit is back
        name = fit.Name
        _focus_view(view)
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: doc.getObject(name) is None), "Ctrl+Z kept the fit")
        _pump(10)
        self.assertTrue(design.ViewObject.Visibility, "the design stays hidden after Undo")
        self._assert_view_is_document(design)
        _xdo("key", "ctrl+shift+z")
        self.assertTrue(_until(lambda: doc.getObject(name) is not None), "Ctrl+Shift+Z")
        _pump(10)
        fit = doc.getObject(name)
        self.assertTrue(_until(lambda: "Touched" not in fit.State))
        self.assertTrue(fit.isValid(), fit.State)
        self.assertFalse(design.ViewObject.Visibility)
        self._assert_view_is_document(fit)
        type(self).fit = fit

    @property
    def src(self):
        """The kit's source (the kit helpers select it)."""
        return self.design

    def test_8_kit_through_its_dialog_bad_then_good(self):
        _, _, QtWidgets = _widgets()
        out = os.path.join(self.tmp, "kit")
        # a sheet too small: one warning, nothing written
        seen, boxes = self._run_with_input("cardstock", 12, 12, out)
        self.assertEqual(len(boxes), 1, boxes)
        self.assertEqual(boxes[0][0], QtWidgets.QMessageBox.Warning)
        self.assertIn("leaves no room", boxes[0][1])
        self.assertFalse(os.path.exists(out))
        seen, boxes = self._run_with_input("paper", 300, 200, out, net=True,
                                           shot="session_8_kit_dialog.png")
        self.assertEqual(len(boxes), 1, boxes)
        self.assertEqual(boxes[0][0], QtWidgets.QMessageBox.Information, boxes)
        data = self._check_kit_folder(out, "paper", (300.0, 200.0))
        # Net: the developable Miura-ori is one part of all its panels
        self.assertEqual(len(data["parts"]), 1)
        self.assertIn(f"1 part(s), {len(self.design.PanelSizes)} panels", boxes[0][1])


if __name__ == "__main__":
    unittest.main()
