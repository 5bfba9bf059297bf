"""Tier 3: the design commands and the constrained-drag task panel in a real FreeCAD GUI.

Run by ``tests/gui/run.sh`` (the driver runs ``test_gui`` and this module). Real mouse events
(QMouseEvent via QApplication.sendEvent to the 3D view's OpenGL widget) drag a vertex of the
shaky snub dodecahedron; ``TestDragTiming`` drags a 1,024-vertex Miura with real pointer input
through the X server (xdotool) and prints the per-phase times of the mouse moves. Screenshots: ``shaky_snub.png`` (the design and its reciprocal
figure), ``drag_window.png`` (the whole window with the drag task panel open).
"""
import os
import shutil
import subprocess
import unittest

import numpy as np

import FreeCAD
import FreeCADGui

from gui_driver import gl_widget as _gl_widget, grab_window, pyside as _widgets
from test_gui import OUT, image_stats, _settle, _qt

TOL = 1e-10


def _to_widget(view, gl, sx, sy):
    """Coin pixels (bottom-left origin) → widget pixels (docs/freecad.md §4)."""
    W, H = view.getSize()
    return sx * gl.width() / W, gl.height() - sy * gl.height() / H


def _mouse(gl, kind, qx, qy, shift=False):
    QtCore, QtGui, QtWidgets = _widgets()
    types = {"press": QtCore.QEvent.MouseButtonPress, "move": QtCore.QEvent.MouseMove,
             "release": QtCore.QEvent.MouseButtonRelease}
    button = QtCore.Qt.NoButton if kind == "move" else QtCore.Qt.LeftButton
    buttons = QtCore.Qt.NoButton if kind == "release" else QtCore.Qt.LeftButton
    mods = QtCore.Qt.ShiftModifier if shift else QtCore.Qt.NoModifier
    pos = QtCore.QPointF(qx, qy)
    ev = QtGui.QMouseEvent(types[kind], pos, gl.mapToGlobal(pos.toPoint()), button, buttons,
                           mods)
    QtWidgets.QApplication.sendEvent(gl, ev)


def _key_escape(gl):
    QtCore, QtGui, QtWidgets = _widgets()
    for t in (QtCore.QEvent.KeyPress, QtCore.QEvent.KeyRelease):
        QtWidgets.QApplication.sendEvent(gl, QtGui.QKeyEvent(t, QtCore.Qt.Key_Escape,
                                                             QtCore.Qt.NoModifier))


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices])


def _green(path, bluish=False):
    """Pixels of the reciprocal figure's green (or, ``bluish``: of any blue, saturated or
    the pale hidden-crease blue)."""
    _, QtGui, _ = _qt()
    img = QtGui.QImage(path)
    n = 0
    for y in range(0, img.height(), 2):
        for x in range(0, img.width(), 2):
            p = img.pixel(x, y)
            r, g, b = (p >> 16) & 255, (p >> 8) & 255, p & 255
            if bluish:
                if b > r + 35 and b > g + 15:
                    n += 4
            elif g > 110 and r < 90 and b < 120 and g > r + 50:
                n += 4
    return n


def _pick_vertex(obj, view, candidates=8):
    """(vertex, its Coin pixel position) of a vertex facing the camera, well inside the
    view, or None."""
    X = _X(obj)
    d = view.getViewDirection()
    d = np.array([d.x, d.y, d.z])
    c = X.mean(axis=0)
    front = np.argsort((X - c) @ d)[:candidates]  # nearest the camera
    W, H = view.getSize()
    for v in front:
        sx, sy = view.getPointOnScreen(FreeCAD.Vector(*map(float, X[v])))
        if 0.2 * W < sx < 0.8 * W and 0.2 * H < sy < 0.8 * H:
            return int(v), (sx, sy)
    return None


class TestDesignGui(unittest.TestCase):
    doc = None

    @classmethod
    def setUpClass(cls):
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        _settle()
        cls.doc = FreeCAD.newDocument("OrigamiDesignGui")
        from freecad_origami.gui import commands
        cls.surface = commands.add_example("snub-dodecahedron", cls.doc)

    @classmethod
    def tearDownClass(cls):
        if FreeCADGui.Control.activeDialog():
            FreeCADGui.Control.closeDialog()
        _settle()
        if cls.doc is not None and cls.doc.Name in FreeCAD.listDocuments():
            FreeCAD.closeDocument(cls.doc.Name)

    def _design(self):
        from freecad_origami.app.design_object import is_design_object
        ds = [o for o in self.doc.Objects if is_design_object(o)]
        self.assertEqual(len(ds), 1, [o.Label for o in self.doc.Objects])
        return ds[0]

    def test_1_commands_registered(self):
        from freecad_origami.gui import commands, workbench
        names = FreeCADGui.listCommands()
        for name in ("Origami_Solve", "Origami_Drag", "Origami_Analyze", "Origami_NewExample"):
            self.assertIn(name, names)
        for cls in commands.COMMAND_CLASSES:
            res = cls().GetResources()
            self.assertTrue(os.path.isfile(res["Pixmap"]), res["Pixmap"])
            self.assertTrue(res["ToolTip"])
        keys = [k for k, _l, _b in commands.available_examples()]
        self.assertEqual(keys[0], "miura")  # the basic one first
        # one folded Miura-ori in the list, not two near-identical ones
        self.assertEqual([k for k in keys if "miura" in k and "fold" in k], ["miura-folded"])
        for k in ("snub-dodecahedron", "tower", "tube", "curved"):
            self.assertIn(k, keys)
        _, _, QtWidgets = _qt()
        mw = FreeCADGui.getMainWindow()
        texts = {a.text().replace("&", "") for tb in mw.findChildren(QtWidgets.QToolBar)
                 if tb.windowTitle() == "Origami" for a in tb.actions()}
        for t in ("Solve design", "Drag vertices...", "Analyze flexibility"):
            self.assertIn(t, texts)
        # the fabrication toolbar exists exactly when its module loaded
        bars = [tb for tb in mw.findChildren(QtWidgets.QToolBar)
                if tb.windowTitle() == workbench.FAB_TOOLBAR]
        self.assertEqual(bool(bars), bool(workbench.FABRICATION_COMMANDS))

    def test_2_solve_analyze_screenshot(self):
        from freecad_origami.gui import commands
        from freecad_origami.gui.design_viewprovider import ViewProviderOrigamiDesign
        FreeCADGui.Selection.clearSelection()
        self.assertFalse(commands.SolveCommand().IsActive())
        FreeCADGui.Selection.addSelection(self.surface)
        self.assertTrue(commands.SolveCommand().IsActive())
        n_undo = self.doc.UndoCount
        FreeCADGui.runCommand("Origami_Solve")
        _settle()
        obj = self._design()
        self.assertTrue(obj.Status.startswith("solved"), obj.Status)
        self.assertLessEqual(obj.Residual, TOL)
        self.assertEqual(obj.FirstOrderModes, 1)
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        self.assertIsInstance(obj.ViewObject.Proxy, ViewProviderOrigamiDesign)
        vp = obj.ViewObject.Proxy
        self.assertEqual(vp.rec_lines.numVertices.getNum(), len(obj.ReciprocalSegments) // 2)
        letters = obj.Assignment
        self.assertEqual(vp.line_sets["ValleyColor"].coordIndex.getNum(), 3 * letters.count("V"))
        self.assertFalse(self.surface.ViewObject.Visibility)
        # analyze: command (report view only under ORIGAMI_NO_DIALOGS) and function
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        self.assertTrue(commands.AnalyzeCommand().IsActive())
        FreeCADGui.runCommand("Origami_Analyze")
        _settle()
        text, info = commands.analyze_object(obj)
        self.assertEqual(info["first_order_modes"], 1)
        self.assertIn("first-order modes", text)
        if "classification" in info:
            self.assertIn(info["classification"], ("infinitesimal", "finite"))
        _, info0 = commands.analyze_object(self.surface)  # the convex snub is rigid
        self.assertEqual(info0["first_order_modes"], 0)
        # picture: the shaky polyhedron and its reciprocal figure (not highlighted)
        FreeCADGui.Selection.clearSelection()
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        _settle(10)
        os.makedirs(OUT, exist_ok=True)
        shot = os.path.join(OUT, "shaky_snub.png")
        view.saveImage(shot, 1000, 750, "White")
        w, h, ncol, std, red, blue = image_stats(shot)
        green = _green(shot)
        bluish = _green(shot, bluish=True)
        print(f"\nshaky_snub.png: {ncol} colours, {red} red, {blue} blue ({bluish} bluish), "
              f"{green} green")
        self.assertGreater(red, 500)
        # the valleys of the shaky snub lie deep in grooves: mostly seen as hidden creases
        self.assertGreater(bluish, 300, "valley folds not visible")
        self.assertGreater(green, 500, "reciprocal figure not visible")
        obj.ViewObject.ShowReciprocal = False
        _settle(5)
        shot2 = os.path.join(OUT, "shaky_snub_noreciprocal.png")
        view.saveImage(shot2, 600, 450, "White")
        self.assertLess(_green(shot2), 50)
        obj.ViewObject.ShowReciprocal = True
        _settle(5)

    def _open_panel(self):
        from freecad_origami.gui import commands, drag_taskpanel
        obj = self._design()
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        self.assertTrue(commands.DragCommand().IsActive())
        FreeCADGui.runCommand("Origami_Drag")
        _settle(10)
        panel = drag_taskpanel.ACTIVE
        self.assertIsNotNone(panel, "the drag panel did not open")
        self.assertTrue(FreeCADGui.Control.activeDialog())
        self.assertTrue(panel.overlay.shown, "overlay not in the scene graph")
        self.assertFalse(commands.DragCommand().IsActive())  # one panel at a time
        return obj, panel

    def _pick_vertex(self, obj, view):
        """A vertex facing the camera, well inside the view, and its Coin pixel position."""
        picked = _pick_vertex(obj, view)
        if picked is None:
            self.fail("no vertex in the middle of the view")
        return picked

    def test_3_drag_with_real_mouse_events(self):
        obj, panel = self._open_panel()
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        _settle(10)
        gl = _gl_widget()
        X0 = _X(obj)
        v, (sx, sy) = self._pick_vertex(obj, view)
        n_undo = self.doc.UndoCount
        qx, qy = _to_widget(view, gl, sx, sy)
        _mouse(gl, "press", qx + 2, qy + 1)
        _settle(3)
        self.assertTrue(panel.session.active, "the press did not pick a vertex")
        self.assertEqual(panel.selection, [v])
        # move in a few steps (each move: one constrained step)
        for k in range(1, 9):
            _mouse(gl, "move", qx + 2 + 6 * k, qy + 1 - 4 * k)
            _settle(2)
        live = panel.session.state.X
        self.assertGreater(np.linalg.norm(live[v] - X0[v]), 1.0)
        # the overlay shows the live state, the document is untouched
        p = panel.overlay.coords.point.getValues()[v]
        np.testing.assert_allclose([p[0], p[1], p[2]], live[v], rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertEqual(self.doc.UndoCount, n_undo)
        self.assertIn("DOF", panel.rank_label.text())
        self.assertNotEqual(panel.newton_label.text(), "-")
        # the selection by vertex number, the locked vertices as a count
        self.assertEqual(panel.selection_label.text(),
                         f"Selected vertex {v} · {len(panel.session.fixed)} locked")
        self.assertTrue(panel.time_label.wordWrap())  # a long read-out wraps in the dock
        # the whole window with the task panel open, while dragging
        _, _, QtWidgets = _qt()
        mw = FreeCADGui.getMainWindow()
        mw.showMaximized()
        _settle(5)
        QtCore, _, QtW = _widgets()
        docks = [d for d in mw.findChildren(QtW.QDockWidget)
                 if d.objectName() in ("Combo View", "ComboView") and d.isVisible()]
        if docks and hasattr(mw, "resizeDocks"):  # room for the task panel
            mw.resizeDocks(docks, [380], QtCore.Qt.Horizontal)
        # a clean shot: the report view (opened by earlier tests' messages) out of the way
        hidden = [d for d in mw.findChildren(QtW.QDockWidget)
                  if d.objectName() in ("Report view", "ReportView", "Python console")
                  and d.isVisible()]
        for d in hidden:
            d.hide()
        view.fitAll()
        _settle(10)
        win = os.path.join(OUT, "drag_window.png")
        grab_window(win)
        for d in hidden:
            d.show()
        w, h, ncol, std, red, blue = image_stats(win)
        print(f"\ndrag_window.png {w}x{h}: {ncol} colours, {red} red, {blue} blue")
        self.assertGreater(red, 200)
        self.assertGreater(blue, 200)
        gl = _gl_widget()  # (maximizing may resize it; the release position is not used)
        _mouse(gl, "release", qx + 50, qy - 31)
        _settle(10)
        self.assertFalse(panel.session.active)
        X1 = _X(obj)
        self.assertGreater(np.linalg.norm(X1[v] - X0[v]), 1.0, "the vertex did not move")
        from freecad_origami.app import design_object as do
        st = do.design_state_from_object(obj)  # recomputed from the object's properties
        self.assertLessEqual(st.max_residual(), TOL)
        self.assertLessEqual(obj.Residual, TOL)
        self.assertEqual(obj.FirstOrderModes, 1)  # still shaky
        self.assertTrue(obj.isValid())
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        self.assertEqual(self.doc.UndoNames[0], "Drag vertices")
        # ONE undo restores the state before the drag
        self.doc.undo()
        _settle(3)
        np.testing.assert_array_equal(_X(obj), X0)
        self.doc.redo()
        _settle(3)
        np.testing.assert_array_equal(_X(obj), X1)

    def test_4_escape_restores_during_drag_and_ok_closes(self):
        from freecad_origami.gui import drag_taskpanel
        obj = self._design()
        panel = drag_taskpanel.ACTIVE
        if panel is None:
            obj, panel = self._open_panel()
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        view.fitAll()
        _settle(5)
        gl = _gl_widget()
        X0 = _X(obj)
        n_undo = self.doc.UndoCount
        v, (sx, sy) = self._pick_vertex(obj, view)
        qx, qy = _to_widget(view, gl, sx, sy)
        _mouse(gl, "press", qx, qy)
        _settle(2)
        self.assertTrue(panel.session.active)
        for k in range(1, 6):
            _mouse(gl, "move", qx - 5 * k, qy - 5 * k)
            _settle(2)
        self.assertGreater(np.linalg.norm(panel.session.state.X[v] - X0[v]), 0.5)
        _key_escape(gl)
        _settle(3)
        if panel.session.active:  # the key did not reach the Coin callback: the panel API
            print("note: Esc key event did not reach the view; calling panel.escape()")
            self.assertTrue(panel.escape())
        self.assertFalse(panel.session.active)
        q = panel.overlay.coords.point.getValues()[v]
        p = np.array([q[0], q[1], q[2]])
        np.testing.assert_allclose(p, X0[v], atol=1e-6)
        _mouse(gl, "release", qx - 25, qy - 25)
        _settle(5)
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertEqual(self.doc.UndoCount, n_undo)
        # lock a vertex through the panel: one undo step, shown as fixed
        panel.selection = [v]
        panel.set_locked([v], True)
        self.assertEqual(list(obj.FixedVertices), [v])
        self.assertEqual(panel.overlay.fixed_coords.point.getNum(), 1)
        # OK closes: overlay removed, own display back
        panel.accept()
        _settle(5)
        self.assertFalse(FreeCADGui.Control.activeDialog())
        self.assertIsNone(drag_taskpanel.ACTIVE)
        self.assertFalse(panel.overlay.shown)
        self.assertEqual(obj.ViewObject.Proxy.body.whichChild.getValue(), -3)  # SO_SWITCH_ALL
        self.assertEqual(list(obj.FixedVertices), [v])

    def test_5_cancel_undoes_the_panel_session(self):
        obj, panel = self._open_panel()
        X0 = _X(obj)
        fixed0 = list(obj.FixedVertices)
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        gl = _gl_widget()
        v, (sx, sy) = self._pick_vertex(obj, view)
        if v in fixed0:
            panel.set_locked([v], False)
        qx, qy = _to_widget(view, gl, sx, sy)
        # the drag of test_3 may end with a hinge at 180° (its steps go as far as the ±180°
        # guard lets them, issue 11): then every step to one side is rejected, and the drag
        # goes the other way (nothing is written by a drag that did not move)
        for sign in (1, -1):
            _mouse(gl, "press", qx, qy)
            for k in range(1, 5):
                _mouse(gl, "move", qx + sign * 5 * k, qy)
                _settle(2)
            _mouse(gl, "release", qx + sign * 20, qy)
            _settle(5)
            if np.linalg.norm(_X(obj)[v] - X0[v]) > 1e-3:
                break
        # it moved (the designed snub has 30 hinges at 166°: a drag may soon stop where one
        # would fold through 180°, issue 11 — so only "moved", not how far)
        self.assertGreater(np.linalg.norm(_X(obj)[v] - X0[v]), 1e-3)
        panel.reject()
        _settle(5)
        self.assertFalse(FreeCADGui.Control.activeDialog())
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertEqual(list(obj.FixedVertices), fixed0)


    def test_6_new_example_command_and_save_reopen(self):
        from freecad_origami.gui import commands
        from freecad_origami.gui.design_viewprovider import ViewProviderOrigamiDesign
        from freecad_origami.gui.commands import base as command_base
        real_qt = command_base._qt
        QtCore, QtGui, QtWidgets = real_qt()
        seen = {}

        class FakeInputDialog:
            @staticmethod
            def getItem(parent, title, label, items, current=0, editable=False):
                seen["items"] = list(items)
                return [i for i in items if i.startswith("Twisted tower")][0], True

        class FakeWidgets:
            QInputDialog = FakeInputDialog
            QMessageBox = QtWidgets.QMessageBox

        command_base._qt = lambda: (QtCore, QtGui, FakeWidgets)
        try:
            n = len(self.doc.Objects)
            FreeCADGui.runCommand("Origami_NewExample")
            _settle()
        finally:
            command_base._qt = real_qt
        self.assertEqual(len(seen["items"]), len(commands.available_examples()))
        self.assertEqual(len(self.doc.Objects), n + 1)
        tower = self.doc.Objects[-1]
        self.assertTrue(tower.isValid())
        self.assertAlmostEqual(float(np.mean([e.Length for e in tower.Shape.Edges])),
                               commands.EXAMPLE_EDGE, delta=0.5)
        # save and reopen: the design keeps its view provider and its reciprocal figure
        import tempfile
        tmp = tempfile.mkdtemp(prefix="origami-design-gui-")
        try:
            path = os.path.join(tmp, "d.FCStd")
            self.doc.saveAs(path)
            name = self.doc.Name
            FreeCAD.closeDocument(name)
            doc = FreeCAD.openDocument(path)
            type(self).doc = doc
            obj = self._design()
            vp = obj.ViewObject.Proxy
            self.assertIsInstance(vp, ViewProviderOrigamiDesign)
            self.assertEqual(obj.ViewObject.DisplayMode, "Design")
            self.assertEqual(vp.rec_lines.numVertices.getNum(), len(obj.Weights))
            self.assertEqual(vp.coords.point.getNum(), len(obj.Vertices))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_7_axis_constrained_target_and_neighbourhood(self):
        from freecad_origami.gui import drag_taskpanel
        obj, panel = self._open_panel()
        try:
            view = FreeCADGui.getDocument(self.doc.Name).ActiveView
            view.viewIsometric()
            view.fitAll()
            _settle(5)
            panel.plane_combo.setCurrentIndex(drag_taskpanel.PLANES.index("Z axis"))
            panel.radius_spin.setValue(1.5)
            self.assertEqual(panel.plane_mode, "Z axis")
            v, (sx, sy) = self._pick_vertex(obj, view)
            panel.set_locked(list(obj.FixedVertices), False)
            self.assertEqual(list(obj.FixedVertices), [])
            self.assertTrue(panel.press(sx, sy))
            self.assertTrue(panel.session.active)
            t = panel.target_for(sx + 15, sy + 40)
            d = t - panel._anchor
            self.assertLess(abs(d[0]) + abs(d[1]), 1e-9 * np.linalg.norm(d) + 1e-12)
            self.assertGreater(abs(d[2]), 0.1)
            # the neighbourhood moves along (weights between 0 and 1 near the vertex)
            w = panel.session.weights
            self.assertEqual(w[v], 1.0)
            self.assertTrue(((w > 0) & (w < 1)).any())
            res = panel.drag(sx + 15, sy + 40)
            self.assertIsNotNone(res)
            self.assertTrue(panel.escape())
            self.assertFalse(panel.session.active)
        finally:
            panel.accept()
            _settle(5)
        self.assertFalse(FreeCADGui.Control.activeDialog())


    def test_8_reciprocal_figure_above_the_live_limit_is_stale_until_redrawn(self):
        """A model above LIVE_RECIPROCAL_PANELS redraws its reciprocal figure at most every
        RECIPROCAL_REDRAW_SECONDS during a drag: in between the figure shows an earlier
        state, drawn pale; the release shows the document's figure in its colour."""
        from freecad_origami.core.reciprocal import reciprocal_figure
        from freecad_origami.gui import drag_taskpanel
        obj, panel = self._open_panel()
        every = drag_taskpanel.RECIPROCAL_REDRAW_SECONDS
        ov = panel.overlay

        def figure():
            nodes = np.array([tuple(p) for p in ov.figure_coords.point.getValues()])
            idx = np.array(ov.figure_lines.coordIndex.getValues()).reshape(-1, 3)
            return nodes[idx[:, :2]]

        try:
            panel._live_rec = False  # this snub's 92 panels stand for a large model
            drag_taskpanel.RECIPROCAL_REDRAW_SECONDS = 3600.0
            view = FreeCADGui.getDocument(self.doc.Name).ActiveView
            view.viewIsometric()
            view.fitAll()
            _settle(5)
            v, (sx, sy) = self._pick_vertex(obj, view)
            self.assertTrue(panel.press(sx, sy))
            s_, off = panel._rec_placement
            pos = [sx, sy]

            def move():
                """One successful drag step a few pixels on (whichever way the snub
                lets the vertex go: earlier tests fold some hinges close to 180°)."""
                for dx, dy in ((6, 4), (-6, -4), (6, -4), (-6, 4), (3, 2), (-3, -2)):
                    res = panel.drag(pos[0] + dx, pos[1] + dy)
                    if res is not None and res.success:
                        pos[:] = [pos[0] + dx, pos[1] + dy]
                        return res
                self.fail(f"no drag step succeeded from {pos}: {panel.message_label.text()}")

            res = move()  # the first move draws the figure
            first = s_ * reciprocal_figure(res.state).segments + off
            scale = np.abs(first).max()
            np.testing.assert_allclose(figure(), first, atol=1e-5 * scale)
            self.assertFalse(ov.figure_stale)
            res2 = move()  # within the interval: stale, pale
            self.assertGreater(np.abs(res2.state.X - res.state.X).max(), 0.0)
            np.testing.assert_allclose(figure(), first, atol=1e-5 * scale)
            self.assertTrue(ov.figure_stale)
            drag_taskpanel.RECIPROCAL_REDRAW_SECONDS = 0.0  # the interval is over
            res3 = move()
            np.testing.assert_allclose(
                figure(), s_ * reciprocal_figure(res3.state).segments + off,
                atol=1e-5 * scale)
            self.assertFalse(ov.figure_stale)
            drag_taskpanel.RECIPROCAL_REDRAW_SECONDS = 3600.0
            move()
            self.assertTrue(ov.figure_stale)
            panel._commit()  # the release: the document's figure, in its colour
            rec = np.array([(p.x, p.y, p.z) for p in obj.ReciprocalSegments]).reshape(-1, 2, 3)
            np.testing.assert_allclose(figure(), s_ * rec + off, atol=1e-5 * scale)
            self.assertFalse(ov.figure_stale)
            self.doc.undo()
            _settle(5)
        finally:
            drag_taskpanel.RECIPROCAL_REDRAW_SECONDS = every
            panel.accept()
            _settle(5)
        self.assertFalse(FreeCADGui.Control.activeDialog())


if __name__ == "__main__":
    unittest.main()


@unittest.skipUnless(shutil.which("xdotool") and os.environ.get("DISPLAY"),
                     "xdotool or DISPLAY missing")
class TestDragTiming(unittest.TestCase):
    """Issue 16: the drag panel's read-out shows the step time, and the whole handling of a
    mouse move (target, constrained step, overlay update, read-out) on a 1,024-vertex folded
    Miura is measured here through real pointer input (xdotool: the X server sends the
    motion events, 60 a second, as a user's mouse does) and printed per phase — not
    asserted: the GUI tier runs on a shared machine, and a timed assertion would test the
    machine's load. What is asserted: moves that arrive while a step runs are dropped (only
    the latest is handled), the overlay shows the session's state and its reciprocal
    figure after every move, the document is not touched during the drag, and the release
    is one undo step after which the screen shows the document."""

    BATCH = 60        # pointer moves per xdotool run (one second at 60 a second)
    MAX_BATCHES = 8
    MIN_MOVES = 12    # handled moves wanted for the medians

    def setUp(self):
        import test_workflow_gui as wf
        self.wf = wf
        wf._open_workbench_window()
        self.doc = FreeCAD.newDocument("OrigamiDragTiming")
        from freecad_origami.app import api, design_object as do
        from freecad_origami.core.design import DesignState
        from freecad_origami.core.generators import miura
        from freecad_origami.core.solver import initial_solution
        s = miura(31, 31, H=0.5, name="miura-1024")
        # solved by the library and written into the object: this test measures the drag,
        # not the object's Solve
        res = initial_solution(DesignState(s))
        self.assertTrue(res.success, res.message)
        self.obj = api.make_design(self.doc, s, solve=False)
        do.write_design_state(self.obj, res.state,
                              results={"Residual": float(res.state.max_residual())})
        self.doc.recompute()
        _settle(5)

    def tearDown(self):
        from freecad_origami.gui import drag_taskpanel
        panel = drag_taskpanel.ACTIVE
        if panel is not None and panel.session.active:  # a failed test left the button down
            self.wf._xdo("mouseup", 1)
            self.wf._until(lambda: not panel.session.active, 100)
        if FreeCADGui.Control.activeDialog():
            FreeCADGui.Control.closeDialog()
        _settle()
        FreeCAD.closeDocument(self.doc.Name)

    def test_mouse_move_time_at_1024_vertices(self):
        import time
        from freecad_origami.gui import drag_taskpanel
        wf, obj = self.wf, self.obj
        self.assertEqual(len(obj.Vertices), 1024)
        self.assertLessEqual(obj.Residual, TOL)
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        FreeCADGui.runCommand("Origami_Drag")
        _settle(10)
        panel = drag_taskpanel.ACTIVE
        self.assertIsNotNone(panel, "the drag panel did not open")
        self.assertEqual(panel.time_label.text(), "-")  # no step yet
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        wf._pump(10)
        gl = _gl_widget()
        picked = _pick_vertex(obj, view, candidates=64)
        self.assertIsNotNone(picked, "no vertex in the middle of the view")
        v, (sx, sy) = picked
        x0, y0 = wf._global(gl, *_to_widget(view, gl, sx, sy))
        X_doc, n_undo = _X(obj), self.doc.UndoCount
        rec_doc = np.array([(p.x, p.y, p.z) for p in obj.ReciprocalSegments])
        wf._xdo("mousemove", "--sync", x0, y0)
        wf._pump(5)
        wf._xdo("mousedown", 1)
        self.assertTrue(wf._until(lambda: panel.session.active, 200),
                        "the press did not pick a vertex")
        inter = panel.interaction
        events0, handled0, repeats0 = inter.motion_events, inter.moves_handled, inter.repeats
        # the figure's line index is written once (document segments → the nodes of the
        # moving figure), never again while the drag runs: a sensor counts its changes
        from pivy import coin
        index_writes = []
        sensor = coin.SoFieldSensor(lambda data, sensor: index_writes.append(1), None)
        sensor.setPriority(0)  # immediate: every write counts, not one per event loop round
        sensor.attach(panel.overlay.figure_lines.coordIndex)
        # the pointer moves 60 times a second, to and fro along a short line, whatever
        # FreeCAD does meanwhile (xdotool sleeps between the moves; FreeCAD runs its event
        # loop here), in batches until enough moves were handled (a loaded machine handles
        # fewer a second)
        t_start = time.perf_counter()
        k = 0
        for batch in range(self.MAX_BATCHES):
            chain = []
            for _ in range(self.BATCH):
                k += 1
                a = k % 80 if k % 160 < 80 else 80 - k % 80  # 0 … 80 … 0 px
                chain += ["mousemove", x0 + 2 * a, y0 - a, "sleep", "0.016"]
            mover = subprocess.Popen([shutil.which("xdotool")] + [str(c) for c in chain],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            while mover.poll() is None:
                _settle(1)
                time.sleep(0.001)
            self.assertEqual(mover.returncode, 0)
            if len(panel.move_log) >= self.MIN_MOVES:
                break
        wf._pump(20)
        # a step cut to the largest step goes on towards the pointer after it stopped
        self.assertTrue(wf._until(lambda: not panel.catching_up, 400), "no end of catch-up")
        seconds = time.perf_counter() - t_start
        events = inter.motion_events - events0
        handled = inter.moves_handled - handled0
        repeats = inter.repeats - repeats0
        moves = [m["move"][0] for m in panel.move_log]
        text = panel.time_label.text()
        phases = panel.move_medians()
        ms = 1e3 * np.array(moves)
        per = ", ".join(f"{name} {w:.2f}/{c:.2f}" for name, (w, c) in phases.items())
        print(f"\ndrag at 1,024 vertices, xdotool at 60 Hz, {k} pointer moves in "
              f"{seconds:.2f} s: {events} "
              f"motion events reached the view (Qt merges those queued while FreeCAD is "
              f"busy), {handled} handled ({events - handled} dropped while a step "
              f"ran) and {repeats} steps more towards a pointer that had stopped, "
              f"{(handled + repeats) / seconds:.0f} steps/s; first move {ms[0]:.0f} ms, then "
              f"whole move median {np.median(ms[1:]):.1f} ms (min {ms[1:].min():.1f}, max "
              f"{ms[1:].max():.1f}); per-phase medians, wall/CPU ms: {per}; read-out of the "
              f"last: {text!r}; load average {os.getloadavg()[0]:.1f}", flush=True)
        self.assertGreaterEqual(len(moves), self.MIN_MOVES, "too few mouse moves reached the "
                                                              "panel")
        # every handled position was a motion event; the others were dropped as newer ones
        # arrived, and the last position was handled (the vertex follows to the end)
        self.assertLessEqual(handled, events)
        self.assertEqual(len(panel.move_log), handled + repeats)
        self.assertIsNone(inter._latest, "a motion event was left unhandled")
        # the read-out shows this move's step time and the whole move's, in ms
        self.assertIn("ms (whole move", text)
        shown_step, shown_move = (float(t.split()[0]) for t in
                                  text.replace("(whole move", "|").split("|"))
        self.assertLessEqual(shown_step, shown_move + 0.05)   # the step is part of the move
        self.assertAlmostEqual(shown_move, 1e3 * panel.last_move_seconds, delta=0.051)
        st = panel.session.state
        self.assertLessEqual(st.max_residual(), TOL)
        self.assertGreater(np.abs(st.X - X_doc).max(), 0.0, "the drag did not move")
        # the overlay shows the session's state: its coordinates, and the reciprocal figure
        # of that state, one line per foldline between the nodes of its two panels
        ov = panel.overlay
        P = np.array([tuple(p) for p in ov.coords.point.getValues()])
        np.testing.assert_allclose(P, st.X, atol=1e-5)  # (Coin's float32)
        self.assertTrue(panel._live_rec)
        n_fold = len(st.surface.foldlines)
        self.assertEqual(ov.figure_line_count, n_fold)
        nodes = np.array([tuple(p) for p in ov.figure_coords.point.getValues()])
        idx = np.array(ov.figure_lines.coordIndex.getValues()).reshape(-1, 3)
        from freecad_origami.core.reciprocal import reciprocal_figure
        s_, off = panel._rec_placement
        want = s_ * reciprocal_figure(st).segments + off
        scale = np.abs(want).max()
        np.testing.assert_allclose(nodes[idx[:, :2]], want, atol=1e-5 * scale)
        self.assertFalse(ov.figure_stale)
        sensor.detach()
        self.assertLessEqual(len(index_writes), 2, "the figure's index was rewritten "
                                                   "during the drag")  # (setNum, setValues)
        # nothing reached the document during the drag
        np.testing.assert_array_equal(_X(obj), X_doc)
        self.assertEqual(self.doc.UndoCount, n_undo)
        X_drag = st.X.copy()
        wf._xdo("mouseup", 1)
        self.assertTrue(wf._until(lambda: not panel.session.active, 200), "no release")
        wf._pump(5)
        # the release: one undo step, the document holds the dragged shape, the overlay
        # shows the document (its vertices and its stored reciprocal figure)
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        np.testing.assert_allclose(_X(obj), X_drag, atol=1e-9)
        np.testing.assert_allclose(np.array([tuple(p) for p in ov.coords.point.getValues()]),
                                   _X(obj), atol=1e-5)
        rec = np.array([(p.x, p.y, p.z) for p in obj.ReciprocalSegments])
        fig = np.array([tuple(p) for p in ov.figure_coords.point.getValues()])
        np.testing.assert_allclose(fig, s_ * rec + off, atol=1e-5 * scale)
        self.assertGreater(np.abs(rec - rec_doc).max(), 0.0)
        # Undo: the document and the screen hold the shape before the drag again
        self.doc.undo()
        wf._pump(10)
        np.testing.assert_allclose(_X(obj), X_doc, atol=1e-12)
        np.testing.assert_allclose(np.array([tuple(p) for p in ov.coords.point.getValues()]),
                                   X_doc, atol=1e-5)
        fig = np.array([tuple(p) for p in ov.figure_coords.point.getValues()])
        np.testing.assert_allclose(fig, s_ * rec_doc + off, atol=1e-5 * scale)
        # the last step's read-out went with it: the panel shows the document
        self.assertEqual(panel.time_label.text(), "-")
        self.assertEqual(panel.newton_label.text(), "-")
