"""Tier 3: the FreeCAD workflow as a user lives it, driven through the REAL window system.

The GUI driver starts a window manager (openbox) on the Xvfb display; these tests move the
pointer, press and release buttons and type keys with ``xdotool`` (XTest), so events take
the same path as a user's: the X server, Qt, FreeCAD's viewer, its selection node, the task
view's key handling, the main window's shortcuts. After each action the Coin coordinates of
the view providers (and of the drag overlay) are compared with the document's properties.

Issue 13's items: 1 the view after Cancel / Ctrl+Z / Esc, 2 a release over another object,
3 Ctrl+Z / Ctrl+Shift+Z with the panel open, 4 Esc with the focus in the panel, 5 Thickness 0,
6 FoldAngle outside the motion and Rate -1, 7 the reciprocal figure drawn once and the fold
state hiding its design, 8 double-click through setEdit without an empty undo step, 9 units
and digits in the property editor and the selection after Solve, 10 the preferences page
and the values the commands use, the GUI export's sheet size, the limited-step message.
Screenshots: ``drag_panel.png``, ``preferences.png``, ``property_error.png``.
"""
import os
import shutil
import subprocess
import sys
import time
import unittest

import numpy as np

import FreeCAD
import FreeCADGui

from gui_driver import gl_widget as _gl_widget, grab_window, pyside as _widgets
from test_gui import OUT, _settle

XDOTOOL = shutil.which("xdotool")


def _xdo(*args):
    subprocess.run([XDOTOOL] + [str(a) for a in args], check=True, timeout=30,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _pump(n=8):
    """Let FreeCAD process what the X server delivered (a few event-loop rounds)."""
    for _ in range(n):
        time.sleep(0.01)
        _settle(1)



def _open_workbench_window(pump=20):
    """The set-up of every real-input test class: a window manager runs on the display, the
    Origami workbench is active, the main window maximised; returns the main window."""
    if not os.environ.get("ORIGAMI_WINDOW_MANAGER"):
        raise AssertionError("no window manager runs on the display (openbox)")
    FreeCADGui.activateWorkbench("OrigamiWorkbench")
    mw = FreeCADGui.getMainWindow()
    mw.showMaximized()
    _pump(pump)
    return mw

def open_workbench_document(name, pump=20, build=None):
    """The set-up every real-input test class shares: the workbench window
    (:func:`_open_workbench_window`), a new document ``name`` made the active one,
    ``build(doc)`` (the class's objects, optional), and the X focus on FreeCAD's window (a
    window manager's job on a desktop). Returns ``(main window, document)``."""
    mw = _open_workbench_window(pump)
    doc = FreeCAD.newDocument(name)
    FreeCAD.setActiveDocument(doc.Name)
    if build is not None:
        build(doc)
    _pump(10)
    _xdo("windowactivate", "--sync", int(mw.winId()))
    _pump(10)
    return mw, doc


def close_document(doc):
    """The tear-down that goes with :func:`open_workbench_document` (the document may have
    been closed or reopened by the test)."""
    _settle()
    if doc is not None and doc.Name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(doc.Name)


def _until(cond, rounds=400):
    for _ in range(rounds):
        if cond():
            return True
        _pump(1)
    return bool(cond())


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices], float).reshape(-1, 3)


def _coin(field):
    return np.array([tuple(p) for p in field.getValues()], float).reshape(-1, 3) \
        if field.getNum() else np.zeros((0, 3))


def _global(widget, x, y):
    """Root-window (X server) pixel of widget point (x, y): Qt's global coordinates are
    device-independent, X's are physical (Qt scales by the screen's DPI here)."""
    QtCore, _, _ = _widgets()
    p = widget.mapToGlobal(QtCore.QPoint(int(round(x)), int(round(y))))
    r = float(widget.devicePixelRatioF()) if hasattr(widget, "devicePixelRatioF") else 1.0
    return int(round(p.x() * r)), int(round(p.y() * r))


def _screen_of_point(view, p):
    """Root-window pixel of the 3D point p (through Coin pixels and the GL widget)."""
    gl = _gl_widget()
    sx, sy = view.getPointOnScreen(FreeCAD.Vector(*map(float, p)))
    W, H = view.getSize()
    return _global(gl, sx * gl.width() / W, gl.height() - sy * gl.height() / H)


def _click_widget(w, double=False):
    x, y = _global(w, w.width() / 2, w.height() / 2)
    _xdo("mousemove", "--sync", x, y)
    _pump(3)
    _xdo("click", "--repeat", 2 if double else 1, "--delay", 80, 1)
    _pump(10)


def _focus_view(view):
    """A real click on an empty corner of the 3D view (keyboard focus into the view)."""
    gl = _gl_widget()
    x, y = _global(gl, 12, gl.height() - 12)
    _xdo("mousemove", "--sync", x, y)
    _xdo("click", 1)
    _pump(8)


def _show_model_panel():
    """Bring the tree and the property editor on screen: on 0.20 the Combo View's Model tab;
    on 1.0 the Model dock, tabified with the Tasks dock (a dock behind another tab reports
    itself visible but lies off screen, at negative coordinates)."""
    _, _, QtWidgets = _widgets()
    mw = FreeCADGui.getMainWindow()
    for tabs in mw.findChildren(QtWidgets.QTabWidget):
        for i in range(tabs.count()):
            if tabs.tabText(i).replace("&", "") == "Model":
                tabs.setCurrentIndex(i)
    for dock in mw.findChildren(QtWidgets.QDockWidget):
        if dock.objectName() == "Model":
            dock.show()
            dock.raise_()
    _pump(10)


def _property_rows():
    """{property name: text shown in the property editor} of the selected object."""
    _, _, QtWidgets = _widgets()
    mw = FreeCADGui.getMainWindow()
    views = [v for v in mw.findChildren(QtWidgets.QTreeView)
             if v.metaObject().className().endswith("PropertyEditor") and v.isVisible()]
    rows = {}
    for v in views:
        m = v.model()

        def walk(parent):
            for r in range(m.rowCount(parent)):
                i0 = m.index(r, 0, parent)
                name = str(m.data(i0) or "")
                val = m.data(m.index(r, 1, parent))
                # the editor shows "ReciprocalClosure" as "Reciprocal Closure"
                rows.setdefault(name.replace(" ", ""), "" if val is None else str(val))
                walk(i0)
        walk(QtCore_root(m))
    return rows


def QtCore_root(model):  # noqa: N802
    QtCore, _, _ = _widgets()
    return QtCore.QModelIndex()


def _shot(name):
    path = os.path.join(OUT, name)
    os.makedirs(OUT, exist_ok=True)
    return grab_window(path)


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestWorkflow(unittest.TestCase):
    """One document, used in order: snub design, its reciprocal figure object, a drag panel."""

    @classmethod
    def setUpClass(cls):
        _, cls.doc = open_workbench_document("OrigamiWorkflow", build=cls._build)

    @classmethod
    def _build(cls, doc):
        from freecad_origami.gui import commands
        from freecad_origami.app.reciprocal_object import make_reciprocal_object
        surface = commands.add_example("snub-dodecahedron", doc)
        cls.design = commands.make_and_solve(surface)
        # the solved state: tests that need a known starting shape go back to it (the shape
        # earlier drags leave depends on how many steps ran, so on the machine's load)
        cls.solved = {p: getattr(cls.design, p) for p in ("Vertices", "Weights", "Reference")}
        doc.openTransaction("Reciprocal figure")
        cls.figure = make_reciprocal_object(doc, cls.design)
        doc.commitTransaction()
        cls.gdoc = FreeCADGui.getDocument(doc.Name)
        cls.view = cls.gdoc.ActiveView
        cls.view.viewIsometric()
        cls.view.fitAll()
        _pump(10)

    @classmethod
    def tearDownClass(cls):
        from freecad_origami.gui import drag_taskpanel
        if drag_taskpanel.ACTIVE is not None:
            drag_taskpanel.ACTIVE.accept()
        if FreeCADGui.Control.activeDialog():
            FreeCADGui.Control.closeDialog()
        close_document(cls.doc)

    # ----------------------------------------------------------- helpers
    def _open_panel(self):
        from freecad_origami.gui import drag_taskpanel
        if drag_taskpanel.ACTIVE is not None:
            return drag_taskpanel.ACTIVE
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(self.design)
        FreeCADGui.runCommand("Origami_Drag")
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is not None
                               and drag_taskpanel.ACTIVE.overlay.shown))
        return drag_taskpanel.ACTIVE

    def _vertex(self, X):
        """A vertex facing the camera, inside the middle of the view."""
        d = self.view.getViewDirection()
        d = np.array([d.x, d.y, d.z])
        W, H = self.view.getSize()
        for v in np.argsort((X - X.mean(axis=0)) @ d)[:12]:
            sx, sy = self.view.getPointOnScreen(FreeCAD.Vector(*map(float, X[v])))
            if 0.3 * W < sx < 0.7 * W and 0.3 * H < sy < 0.7 * H:
                return int(v)
        self.fail("no vertex in the middle of the view")

    def _drag(self, panel, to=None, steps=8, release=True, dx=40, dy=-30):
        """A real press on a vertex, moves, and (``release``) a release at ``to`` (root
        pixels) or ``dx, dy`` away; returns (vertex, release point)."""
        X = _X(self.design)
        v = self._vertex(X)
        x0, y0 = _screen_of_point(self.view, X[v])
        x1, y1 = to if to is not None else (x0 + dx, y0 + dy)
        _xdo("mousemove", "--sync", x0, y0)
        _pump(4)
        _xdo("mousedown", 1)
        if not _until(lambda: panel.session.active, 200):
            _, QtGui, _ = _widgets()
            c = QtGui.QCursor.pos()
            gl = _gl_widget()
            o = gl.mapToGlobal(gl.rect().topLeft())
            _xdo("mouseup", 1)
            self.fail(f"the press picked nothing: cursor ({c.x()}, {c.y()}), wanted "
                      f"({x0}, {y0}); GL widget at ({o.x()}, {o.y()}) {gl.width()}x"
                      f"{gl.height()}, view {self.view.getSize()}, vertex {v} at "
                      f"{self.view.getPointOnScreen(FreeCAD.Vector(*map(float, X[v])))}, "
                      f"message {panel.message_label.text()!r}, "
                      f"selection {panel.selection}, last press "
                      f"{getattr(panel, 'last_press', None)}")
        for k in range(1, steps + 1):
            t = k / steps
            _xdo("mousemove", "--sync", int(x0 + t * (x1 - x0)), int(y0 + t * (y1 - y0)))
            _pump(4)
        if release:
            _xdo("mouseup", 1)
            _pump(10)
        return v, (x1, y1)

    def _back_to_solved(self):
        """The design back to its solved state (one undoable step, recomputed) when earlier
        tests' drags moved it. Those drags end wherever their steps got to, which depends on
        the load: at load 16 they once left two panels folded flat (179.9°) onto each other,
        and the next drag's every step was rightly refused (a fold through ±180°), so the
        document did not change and a test that expected a moved design failed."""
        X0 = np.array([(v.x, v.y, v.z) for v in self.solved["Vertices"]], float)
        moved = float(np.abs(_X(self.design) - X0).max())
        if moved == 0.0:
            return
        from freecad_origami.app.topology import surface_of
        rho = np.degrees(np.abs(np.asarray(surface_of(self.design).fold_angles, float)))
        print(f"note: the design had moved {moved:.3g} from its solved state (largest fold "
              f"{rho.max():.4g}°, load {os.getloadavg()[0]:.1f}); back to the solved state",
              file=sys.__stdout__, flush=True)
        doc = self.design.Document
        doc.openTransaction("Back to the solved state")
        for p, value in self.solved.items():
            setattr(self.design, p, value)
        self.design.touch()
        doc.recompute()
        doc.commitTransaction()
        self.assertTrue(_until(lambda: "Touched" not in self.design.State))
        _pump(10)
        self.assertEqual(np.abs(_X(self.design) - X0).max(), 0.0)

    def _drag_facts(self, panel):
        """What the panel saw of the last drag (the message of a failed drag assertion)."""
        it = panel.interaction
        s = panel.session
        return (f"motion events {it.motion_events}, handled {it.moves_handled}, repeats "
                f"{it.repeats}, steps ok {getattr(s, 'steps_ok', '?')}, rejected "
                f"{getattr(s, 'steps_rejected', '?')}, committed {panel.committed}, message "
                f"{panel.message_label.text()!r}, load {os.getloadavg()[0]:.1f}")

    def _assert_overlay_is_document(self, panel):
        # Coin stores float32: 1e-5 mm on a 30 mm model (a stale view is off by millimetres)
        np.testing.assert_allclose(_coin(panel.overlay.coords.point), _X(self.design),
                                   rtol=0, atol=1e-5)

    def _ctrl_z_in_the_view_restores(self, X_before):
        """Ctrl+Z typed in the 3D view undoes one step: the design is back at ``X_before``,
        nothing is left touched and the view providers show the document."""
        _focus_view(self.view)
        n = self.doc.UndoCount
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n - 1))
        self.assertTrue(_until(lambda: "Touched" not in self.design.State))
        _pump(10)
        self.assertLess(np.abs(_X(self.design) - X_before).max(), 1e-12)
        self._assert_view_is_document()
        self.assertNotIn("Touched", self.figure.State)

    def _assert_view_is_document(self, obj=None):
        obj = obj or self.design
        vp = obj.ViewObject.Proxy
        np.testing.assert_allclose(_coin(vp.coords.point), _X(obj), rtol=0, atol=1e-5)
        self.assertNotIn("Touched", obj.State)

    # ----------------------------------------------------------- 2, 3, 4
    def test_01_release_over_another_object_ends_the_drag(self):
        """Item 2: the button released over the reciprocal-figure object ends the drag; the
        vertex does not follow the mouse afterwards; nothing else gets picked."""
        panel = self._open_panel()
        n = self.doc.UndoCount
        bb = self.figure.Shape.BoundBox
        to = _screen_of_point(self.view, self.figure.Shape.Vertexes[0].Point)
        self.assertTrue(bb.isValid())
        v, _ = self._drag(panel, to=to, steps=10)
        self.assertTrue(_until(lambda: not panel.session.active), "the drag is stuck")
        self.assertFalse(panel.interaction.dragging)
        self.assertEqual(self.doc.UndoCount, n + 1)
        self.assertEqual(self.doc.UndoNames[0], "Drag vertices")
        X1 = _X(self.design)
        self._assert_overlay_is_document(panel)
        # no button held: moving the mouse moves nothing
        _xdo("mousemove", "--sync", to[0] - 60, to[1] + 40)
        _pump(10)
        _xdo("mousemove", "--sync", to[0] - 120, to[1] + 80)
        _pump(10)
        np.testing.assert_array_equal(_X(self.design), X1)
        self._assert_overlay_is_document(panel)
        self.assertEqual(self.doc.UndoCount, n + 1)
        self.assertEqual(FreeCADGui.Selection.getSelection(), [])
        type(self).X_after_drag = X1

    def test_02_undo_redo_keys_with_the_panel_open(self):
        """Item 3: Ctrl+Z / Ctrl+Shift+Z typed while the panel is open: the overlay and the
        read-out follow the document."""
        panel = self._open_panel()
        X1 = _X(self.design)
        n = self.doc.UndoCount
        self.assertEqual(self.doc.UndoNames[0], "Drag vertices")
        _focus_view(self.view)
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n - 1), "Ctrl+Z did not undo")
        _pump(10)
        X0 = _X(self.design)
        self.assertGreater(np.abs(X0 - X1).max(), 1e-3)
        self._assert_overlay_is_document(panel)
        self.assertIn("Undo", panel.message_label.text())
        _xdo("key", "ctrl+shift+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n), "Ctrl+Shift+Z did not redo")
        _pump(10)
        np.testing.assert_array_equal(_X(self.design), X1)
        self._assert_overlay_is_document(panel)
        # a drag in progress when Ctrl+Z comes: cancelled, the overlay shows the document
        self._drag(panel, release=False, steps=5)
        self.assertTrue(panel.session.active)
        _xdo("key", "ctrl+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n - 1))
        _pump(10)
        self.assertFalse(panel.session.active)
        self._assert_overlay_is_document(panel)
        _xdo("mouseup", 1)
        _pump(10)
        self.assertEqual(self.doc.UndoCount, n - 1)  # the release committed nothing
        self._assert_overlay_is_document(panel)
        _xdo("key", "ctrl+shift+z")
        self.assertTrue(_until(lambda: self.doc.UndoCount == n))
        _pump(10)
        self._assert_overlay_is_document(panel)

    def test_03_escape_with_the_focus_in_the_panel(self):
        """Item 4: Esc after clicking a widget of the panel does what the help text says
        (cancels a drag / clears the selection), never the dialog's Cancel."""
        from freecad_origami.gui import drag_taskpanel
        panel = self._open_panel()
        self.assertEqual(panel.help_label.text(), drag_taskpanel.HELP_TEXT)
        self.assertIn("it never closes the panel", drag_taskpanel.HELP_TEXT)
        X1 = _X(self.design)
        n = self.doc.UndoCount
        _click_widget(panel.radius_spin)
        _, _, QtWidgets = _widgets()
        fw = QtWidgets.QApplication.focusWidget()
        self.assertTrue(fw is not None and (fw is panel.radius_spin
                                            or panel.radius_spin.isAncestorOf(fw)),
                        f"the click did not focus the spin box ({fw})")
        _xdo("key", "Escape")
        _pump(15)
        self.assertIs(drag_taskpanel.ACTIVE, panel, "Esc closed the panel")
        self.assertTrue(FreeCADGui.Control.activeDialog())
        self.assertEqual(self.doc.UndoCount, n, "Esc undid the drags")
        np.testing.assert_array_equal(_X(self.design), X1)
        # Esc during a drag with the focus in the view: the shape before the drag is back
        self._drag(panel, release=False, steps=5)
        self.assertTrue(panel.session.active)
        _xdo("key", "Escape")
        self.assertTrue(_until(lambda: not panel.session.active))
        _pump(10)
        self.assertIs(drag_taskpanel.ACTIVE, panel, "Esc in the view closed the panel")
        self.assertIsNotNone(self.gdoc.getInEdit(), "Esc left the edit mode")
        self._assert_overlay_is_document(panel)
        _xdo("mouseup", 1)
        _pump(10)
        self.assertEqual(self.doc.UndoCount, n)
        np.testing.assert_array_equal(_X(self.design), X1)

    # --------------------------------------------------------------- 1
    def test_04_view_shows_the_document_after_cancel_ok_and_undo(self):
        """Item 1: after the panel's Cancel, after Ctrl+Z following OK, the design's own
        Coin coordinates are the document's, and nothing stays Touched."""
        from freecad_origami.gui import drag_taskpanel
        if drag_taskpanel.ACTIVE is not None:  # a fresh panel: Cancel undoes only its drags
            drag_taskpanel.ACTIVE.accept()
            _pump(10)
        self._back_to_solved()
        panel = self._open_panel()
        X_start = _X(self.design)
        self._drag(panel, steps=6)
        self.assertTrue(_until(lambda: not panel.session.active))
        self.assertGreater(np.abs(_X(self.design) - X_start).max(), 1e-3,
                           self._drag_facts(panel))
        # Cancel: a real click on the dialog's Cancel button
        _, _, QtWidgets = _widgets()
        mw = FreeCADGui.getMainWindow()
        cancel = [b for b in mw.findChildren(QtWidgets.QPushButton)
                  if b.isVisible() and b.text().replace("&", "") == "Cancel"]
        self.assertTrue(cancel, "no Cancel button")
        _click_widget(cancel[0])
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is None
                               and not FreeCADGui.Control.activeDialog()))
        self.assertTrue(_until(lambda: "Touched" not in self.design.State))
        _pump(10)
        self.assertLess(np.abs(_X(self.design) - X_start).max(), 1e-12)
        self._assert_view_is_document()
        self.assertNotIn("Touched", self.figure.State)
        # OK, then Ctrl+Z in the 3D view
        panel = self._open_panel()
        self._drag(panel, steps=6, dx=-40, dy=30)
        self.assertTrue(_until(lambda: not panel.session.active))
        X_drag = _X(self.design)
        self.assertGreater(np.abs(X_drag - X_start).max(), 1e-3, self._drag_facts(panel))
        ok = [b for b in mw.findChildren(QtWidgets.QPushButton)
              if b.isVisible() and b.text().replace("&", "") == "OK"]
        self.assertTrue(ok, "no OK button")
        _click_widget(ok[0])
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is None))
        _pump(10)
        self._assert_view_is_document()
        self._ctrl_z_in_the_view_restores(X_start)
        self.assertTrue(self.design.isValid() and self.figure.isValid())

    def test_04b_undo_on_a_reopened_document(self):
        """Item 1 on a saved and reopened document: OK after a drag, then Ctrl+Z — the view
        providers of the restored objects show the document."""
        from freecad_origami.gui import drag_taskpanel
        import tempfile
        if drag_taskpanel.ACTIVE is not None:
            drag_taskpanel.ACTIVE.accept()
            _pump(5)
        self._back_to_solved()
        cls = type(self)
        saved = cls.doc, cls.design, cls.figure, cls.gdoc, cls.view
        tmp = tempfile.mkdtemp(prefix="origami-reopen-")
        path = os.path.join(tmp, "reopen.FCStd")
        names = (self.design.Name, self.figure.Name)
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        doc = FreeCAD.openDocument(path)
        try:
            cls.doc, cls.design, cls.figure = doc, doc.getObject(names[0]), doc.getObject(names[1])
            cls.gdoc = FreeCADGui.getDocument(doc.Name)
            cls.view = cls.gdoc.ActiveView
            cls.view.viewIsometric()
            cls.view.fitAll()
            _pump(10)
            self._assert_view_is_document()
            X0 = _X(self.design)
            panel = self._open_panel()
            self._drag(panel, steps=6)
            self.assertTrue(_until(lambda: not panel.session.active))
            self.assertGreater(np.abs(_X(self.design) - X0).max(), 1e-3,
                               self._drag_facts(panel))
            panel.accept()
            _pump(10)
            self._ctrl_z_in_the_view_restores(X0)
        finally:
            # later tests keep working on the reopened document
            if cls.doc is not doc:
                cls.doc, cls.design, cls.figure, cls.gdoc, cls.view = saved
            shutil.rmtree(tmp, ignore_errors=True)

    # --------------------------------------------------------------- 8
    def test_05_double_click_opens_the_panel_through_set_edit(self):
        """Item 8: a real double-click on the design in the tree opens the drag panel as
        the design's edit mode; closing it leaves no empty undo step."""
        from freecad_origami.gui import drag_taskpanel
        _, _, QtWidgets = _widgets()
        mw = FreeCADGui.getMainWindow()
        if drag_taskpanel.ACTIVE is not None:
            drag_taskpanel.ACTIVE.accept()
            _pump(10)
        _show_model_panel()
        names0 = list(self.doc.UndoNames)
        trees = [t for t in mw.findChildren(QtWidgets.QTreeWidget)
                 if t.metaObject().className() == "Gui::TreeWidget" and t.isVisible()]
        self.assertTrue(trees, "no tree view")
        tree = trees[0]
        items = tree.findItems(self.design.Label, QtCore_flags(), 0)
        self.assertTrue(items, f"'{self.design.Label}' not in the tree")
        tree.scrollToItem(items[0])
        _pump(5)
        rect = tree.visualItemRect(items[0])
        x, y = _global(tree.viewport(), rect.x() + min(40, rect.width() / 2),
                       rect.y() + rect.height() / 2)
        _xdo("mousemove", "--sync", x, y)
        _pump(3)
        _xdo("click", "--repeat", 2, "--delay", 60, 1)
        self.assertTrue(_until(lambda: drag_taskpanel.ACTIVE is not None),
                        "double-click did not open the panel")
        _pump(10)
        self.assertIsNotNone(self.gdoc.getInEdit(), "not FreeCAD's edit mode")
        self.assertEqual(self.gdoc.getInEdit().Object.Name, self.design.Name)
        drag_taskpanel.ACTIVE.accept()
        _pump(10)
        self.assertIsNone(self.gdoc.getInEdit())
        self.assertFalse(FreeCADGui.Control.activeDialog())
        self.assertEqual(list(self.doc.UndoNames), names0, "an undo step appeared")

    # --------------------------------------------------------------- 7
    def test_06_reciprocal_figure_drawn_once(self):
        """Item 7: while the Reciprocal-figure object is shown, the design does not draw its
        own copy; hiding the object brings the design's back."""
        from freecad_origami.gui import drag_taskpanel
        if drag_taskpanel.ACTIVE is not None:  # (the panel hides the design's own display)
            drag_taskpanel.ACTIVE.accept()
            _pump(10)
        vp = self.design.ViewObject.Proxy
        self.assertTrue(self.figure.ViewObject.Visibility)
        self.assertTrue(self.design.ViewObject.ShowReciprocal)
        _pump(5)
        self.assertEqual(vp.rec_switch.whichChild.getValue(), -1, "figure drawn twice")
        self.figure.ViewObject.Visibility = False
        self.assertTrue(_until(lambda: vp.rec_switch.whichChild.getValue() == -3))
        self.figure.ViewObject.Visibility = True
        self.assertTrue(_until(lambda: vp.rec_switch.whichChild.getValue() == -1))

    # ------------------------------------------------------------- 5, 9
    def test_07_thickness_zero_in_the_property_editor(self):
        """Item 5: Thickness 0 typed into the property editor is refused with one line
        (the tier fails on any Traceback); the object stays valid and shows what it uses."""
        from freecad_origami.gui import fabrication_commands as fc
        thick = fc.make_thick_panels(self.design, thickness=1.5)
        self.doc.recompute()
        self.assertTrue(thick.isValid())
        vol = thick.Volume.Value
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(thick)
        _pump(10)
        self.assertTrue(self._edit_property("Thickness", "0"), "Thickness row not edited")
        self.assertTrue(_until(lambda: getattr(thick.Proxy, "last_refusal", None)))
        _pump(10)
        self.assertIn("Thickness must be > 0 mm", thick.Proxy.last_refusal)
        self.assertAlmostEqual(thick.Thickness.Value, 1.5)
        self.doc.recompute()
        self.assertTrue(thick.isValid(), thick.State)
        self.assertAlmostEqual(thick.Volume.Value, vol, places=9)
        rows = _property_rows()
        self.assertTrue(rows.get("Thickness", "").startswith("1.50"), rows.get("Thickness"))
        self._edit_property("Thickness")  # in sight for the picture
        _shot("property_error.png")
        # Undo of the panels' creation and redo: valid and not touched afterwards
        self.doc.undo()
        _pump(5)
        self.doc.redo()
        thick = self.doc.getObject(thick.Name)
        self.assertTrue(_until(lambda: "Touched" not in thick.State))
        self.assertTrue(thick.isValid())
        type(self).thick = thick

    def _edit_property(self, name, text=None):
        """Double-click the value of property ``name`` in the property editor, type
        ``text`` and Return (all through xdotool); ``text`` None: only scroll to it."""
        _show_model_panel()
        _, _, QtWidgets = _widgets()
        mw = FreeCADGui.getMainWindow()
        views = [v for v in mw.findChildren(QtWidgets.QTreeView)
                 if v.metaObject().className().endswith("PropertyEditor") and v.isVisible()]
        for v in views:
            m = v.model()
            hit = []

            def walk(parent):
                for r in range(m.rowCount(parent)):
                    i0 = m.index(r, 0, parent)
                    if str(m.data(i0)).replace(" ", "") == name:
                        hit.append(m.index(r, 1, parent))
                    if m.rowCount(i0):
                        v.expand(i0)
                        walk(i0)
            walk(QtCore_root(m))
            if not hit:
                continue
            v.scrollTo(hit[0])
            _pump(5)
            if text is None:
                return True
            rect = v.visualRect(hit[0])
            x, y = _global(v.viewport(), rect.x() + 10, rect.y() + rect.height() / 2)
            _xdo("mousemove", "--sync", x, y)
            _xdo("click", "--repeat", 2, "--delay", 80, 1)
            _pump(10)
            _xdo("key", "ctrl+a")
            _xdo("type", "--delay", 30, "--", text)  # "--": a text may start with "-"
            _xdo("key", "Return")
            _pump(15)
            return True
        return False

    def test_08_units_digits_and_selection_after_solve(self):
        """Item 9: angles and lengths carry units, small results show their digits, no
        nan / -0.0; Solve selects the new design."""
        from freecad_origami.gui import fold_taskpanel
        from freecad_origami.app import api
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(self.design)
        _pump(10)
        rows = _property_rows()
        self.assertIn("Residual", rows)
        for key in ("Residual", "ReciprocalClosure"):
            self.assertNotIn(rows[key].strip(), ("0.00", "0,00", "0"), (key, rows[key]))
            self.assertNotIn("nan", rows[key])
        self.assertEqual(self.design.getTypeIdOfProperty("Residual"), "App::PropertyPrecision")
        self.assertEqual(fold_taskpanel._angle_text(-0.04), "0.0°")
        fs = api.make_fold_state(api.make_surface(self.doc, "miura-folded"))
        for p in ("MinAngle", "MaxAngle", "FoldAngle"):
            self.assertEqual(fs.getTypeIdOfProperty(p), "App::PropertyAngle", p)
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(fs)
        _pump(10)
        rows = _property_rows()
        self.assertIn("°", rows.get("MinAngle", ""), rows.get("MinAngle"))
        type(self).fold_state = fs
        # Solve selects the new design
        from freecad_origami.gui import commands
        tower = commands.add_example("tower", self.doc)
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(tower)
        FreeCADGui.runCommand("Origami_Solve")
        _pump(10)
        sel = FreeCADGui.Selection.getSelection()
        self.assertEqual(len(sel), 1)
        self.assertEqual(getattr(sel[0].Proxy, "Type", None), "OrigamiDesign")
        self.assertIs(sel[0].Base, tower)

    # --------------------------------------------------------------- 6
    def test_09_fold_angle_outside_the_motion_and_rate(self):
        """Item 6: a FoldAngle outside the motion is refused (FoldAngle keeps what the view
        shows, the message names the sign convention); Rate -1 is refused."""
        fs = getattr(type(self), "fold_state", None)
        if fs is None:
            from freecad_origami.app import api
            fs = api.make_fold_state(api.make_surface(self.doc, "miura-folded"))
        self.assertLessEqual(fs.MaxAngle.Value, 0.0)
        a0 = fs.FoldAngle.Value
        X0 = _X(fs)
        self.doc.openTransaction("FoldAngle")
        fs.FoldAngle = 120.0
        self.doc.commitTransaction()
        self.doc.recompute()
        _pump(5)
        self.assertAlmostEqual(fs.FoldAngle.Value, a0)
        self.assertIn("mountain", fs.Proxy.last_refusal)
        np.testing.assert_allclose(_X(fs), X0, atol=1e-12)
        mid = 0.5 * (fs.MinAngle.Value + fs.MaxAngle.Value)
        fs.FoldAngle = mid
        self.doc.recompute()
        _pump(10)
        self.assertAlmostEqual(fs.FoldAngle.Value, mid)
        from freecad_origami.app.thick_object import surface_of
        from freecad_origami.core.folding import RigidPanelModel
        src = surface_of(fs.Source)
        k = int(np.flatnonzero(src.foldlines == fs.DriverEdge)[0])
        shown = float(np.degrees(RigidPanelModel(src).fold_angles(_X(fs))[k]))
        self.assertAlmostEqual(shown, mid, places=5)
        np.testing.assert_allclose(_coin(fs.ViewObject.Proxy.coords.point), _X(fs), atol=1e-5)
        # Rate -1
        self.design.Rate = -1.0
        self.assertEqual(self.design.Rate, 1.0)
        self.assertIn("Rate", self.design.Proxy.last_refusal)

    # -------------------------------------------------------------- 10
    def test_10_preferences_page_and_what_uses_it(self):
        """Item 10: Edit → Preferences → Origami exists; its values are what the commands
        use (default thickness, sheet size of the export, pick radius); a limited drag
        step says so."""
        from freecad_origami.gui import preferences, fabrication_commands as fc
        from freecad_origami.gui import drag_taskpanel
        QtCore, _, QtWidgets = _widgets()
        seen = {}

        def inspect():
            try:
                _inspect()
            except Exception as exc:  # never leave the modal dialog open
                seen["error"] = repr(exc)
                dlg = QtWidgets.QApplication.activeModalWidget()
                if dlg is not None:
                    dlg.reject()

        def _inspect():
            dlg = QtWidgets.QApplication.activeModalWidget()
            seen["dialog"] = dlg is not None
            if dlg is None:
                return
            lists = dlg.findChildren(QtWidgets.QListWidget)
            for lw in lists:
                it = lw.findItems("Origami", QtCore.Qt.MatchExactly)
                if it:
                    lw.setCurrentItem(it[0])
            _pump(10)
            page = [w for w in dlg.findChildren(QtWidgets.QWidget)
                    if w.objectName() == "OrigamiPreferences"]
            seen["page"] = bool(page)
            if page:
                spins = {s.objectName(): s for s in page[0].findChildren(
                    QtWidgets.QDoubleSpinBox)}
                seen["spins"] = sorted(spins)
                spins["DefaultThickness"].setValue(2.5)
                spins["SheetSize"].setValue(150.0)
                spins["PickRadius"].setValue(20.0)
                _pump(5)
                seen["shot"] = _shot("preferences.png")
            ok = [b for b in dlg.findChildren(QtWidgets.QPushButton)
                  if b.text().replace("&", "") == "OK"]
            seen["ok"] = bool(ok)
            if ok:
                ok[0].click()  # OK saves every page (inside the dialog's own event loop)
            else:
                dlg.reject()

        QtCore.QTimer.singleShot(1500, inspect)
        FreeCADGui.runCommand("Std_DlgPreferences")
        _pump(10)
        self.assertNotIn("error", seen)
        self.assertTrue(seen.get("dialog"), "no preferences dialog")
        self.assertTrue(seen.get("page"), "no Origami page")
        self.assertIn("DefaultThickness", seen["spins"])
        self.assertAlmostEqual(preferences.get_float("DefaultThickness"), 2.5)
        self.assertAlmostEqual(preferences.get_float("SheetSize"), 150.0)
        self.assertAlmostEqual(drag_taskpanel.pick_radius(), 20.0)
        # the command uses them
        thick = fc.make_thick_panels(self.design)
        self.assertAlmostEqual(thick.Thickness.Value, 2.5)
        import tempfile
        tmp = tempfile.mkdtemp(prefix="origami-workflow-")
        try:
            path = os.path.join(tmp, "snub.svg")
            os.environ["ORIGAMI_EXPORT_PATH"] = path
            FreeCADGui.Selection.clearSelection()
            FreeCADGui.Selection.addSelection(self.design.Base)
            from freecad_origami.gui import commands
            surf = commands.add_example("miura", self.doc)
            FreeCADGui.Selection.clearSelection()
            FreeCADGui.Selection.addSelection(surf)
            FreeCADGui.runCommand("Origami_Export")
            _pump(5)
            import re
            text = open(path).read()
            w = float(re.search(r'width="([0-9.]+)mm"', text).group(1))
            h = float(re.search(r'height="([0-9.]+)mm"', text).group(1))
            # the longest side of the pattern is 150 mm (plus the drawing's margin)
            self.assertGreater(max(w, h), 150.0)
            self.assertLess(max(w, h), 150.0 * 1.2)
        finally:
            os.environ.pop("ORIGAMI_EXPORT_PATH", None)
            shutil.rmtree(tmp, ignore_errors=True)
            preferences.set_float("DefaultThickness", 0.0)
            preferences.set_float("SheetSize", 0.0)
            preferences.set_float("PickRadius", 14.0)
        # a long move: the step is limited and the panel says so
        panel = self._open_panel()
        X = _X(self.design)
        v = self._vertex(X)
        sx, sy = self.view.getPointOnScreen(FreeCAD.Vector(*map(float, X[v])))
        W, H = self.view.getSize()
        # (a long move may also be refused by the ±180° guard on this spiky design, which says
        # so instead; try the four directions, Esc restoring the start between them)
        tried = []
        for dx, dy in ((0.4 * W, 0), (-0.4 * W, 0), (0, 0.4 * H), (0, -0.4 * H)):
            self.assertTrue(panel.press(sx, sy))
            panel.drag(sx + dx, sy + dy)
            limited, text = panel.session.limited, panel.message_label.text()
            panel.escape()
            tried.append(text)
            if "Step rejected" not in text:
                break
        self.assertTrue(limited, tried)
        self.assertIn("Step limited", text, tried)
        panel.accept()
        _pump(5)

    def test_11_drag_panel_screenshot(self):
        """The README's picture of the drag panel: a clean document, a real drag in
        progress; the overlay follows the live state, the document is untouched."""
        from freecad_origami.gui import commands, drag_taskpanel
        if drag_taskpanel.ACTIVE is not None:
            drag_taskpanel.ACTIVE.accept()
            _pump(5)
        self._back_to_solved()
        cls = type(self)
        saved = cls.doc, cls.design, cls.gdoc, cls.view
        doc = FreeCAD.newDocument("OrigamiDragPanel")
        try:
            cls.doc = doc
            cls.design = commands.make_and_solve(commands.add_example("snub-dodecahedron", doc))
            cls.gdoc = FreeCADGui.getDocument(doc.Name)
            cls.view = cls.gdoc.ActiveView
            cls.view.viewIsometric()
            cls.view.fitAll()
            _pump(10)
            panel = self._open_panel()
            X0 = _X(self.design)
            v, _ = self._drag(panel, release=False, steps=5, dx=45, dy=-25)
            _pump(10)
            live = panel.session.state.X
            # the vertex moved (on 1.0, whose view is larger, the same 45 px move is shorter and
            # the spiky design's ±180° guard may cut it short: 0.09 mm seen there, 0.5+ on 0.20)
            self.assertGreater(np.linalg.norm(live[v] - X0[v]), 0.02)
            np.testing.assert_allclose(_coin(panel.overlay.coords.point), live, atol=1e-5)
            np.testing.assert_array_equal(_X(self.design), X0)
            path = _shot("drag_panel.png")
            _xdo("mouseup", 1)
            self.assertTrue(_until(lambda: not panel.session.active))
            panel.accept()
            _pump(5)
            self.assertGreater(os.path.getsize(path), 10000)
        finally:
            cls.doc, cls.design, cls.gdoc, cls.view = saved
            FreeCAD.closeDocument(doc.Name)
            _pump(5)


def QtCore_flags():  # noqa: N802
    QtCore, _, _ = _widgets()
    return QtCore.Qt.MatchExactly | QtCore.Qt.MatchRecursive


if __name__ == "__main__":
    unittest.main()
