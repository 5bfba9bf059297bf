"""Tier 3: the fabrication commands in a real FreeCAD GUI (under Xvfb).

Run by ``tests/gui/run.sh`` (the driver runs test_gui, then this module). Screenshots go to
``test-output/gui/``: thick_panels.png (thick panels of a folded Miura, isometric),
crease_pattern.png (the surface and its crease pattern, from the top), fold_panel.png
(the window with the Fold task panel open).
"""
import json
import os
import shutil
import tempfile
import time
import unittest

from gui_driver import grab_window, gui_out, import_freecad, qt as _qt, settle as _settle

FreeCAD, FreeCADGui, Part = import_freecad("FreeCAD", "FreeCADGui", "Part")

import numpy as np

import freecad_origami

OUT = gui_out()


def _pixels(path):
    """Counts of pixel classes of an image: tan (thick panels), dark (edges), red, blue,
    paper (light, not white), white; and the number of distinct colours."""
    _, QtGui, _ = _qt()
    img = QtGui.QImage(path)
    if img.isNull():
        return {"w": 0, "h": 0}
    w, h = img.width(), img.height()
    out = dict(w=w, h=h, tan=0, dark=0, red=0, blue=0, paper=0, white=0)
    colours = set()
    for y in range(0, h, 2):
        for x in range(0, w, 2):
            p = img.pixel(x, y)
            r, g, b = (p >> 16) & 255, (p >> 8) & 255, p & 255
            colours.add(p & 0xFFFFFF)
            if r > 245 and g > 245 and b > 245:
                out["white"] += 4
            elif r > 150 and g < 90 and b < 90:
                out["red"] += 4
            elif b > 150 and r < 100 and g < 130:
                out["blue"] += 4
            elif r < 70 and g < 70 and b < 70:
                out["dark"] += 4
            elif r > g > b and r - b > 40 and r > 90:
                out["tan"] += 4
            elif min(r, g, b) > 180:
                out["paper"] += 4
    out["colours"] = len(colours)
    return out


def _miura_object(doc, fold=0.5):
    from freecad_origami.app.surface_object import make_surface_object
    from freecad_origami.core.examples_basic import miura_ori
    return make_surface_object(doc, miura_ori(4, 4, a=20.0, b=20.0, fold=fold,
                                              name="Miura folded"), name="Surface")


def _export_with_dialogs(obj, widgets):
    """Run the Export command on ``obj`` with dialogs on, its Qt widgets ``widgets`` (the
    tests' stubs of the file and input dialogs)."""
    from freecad_origami.gui.commands import base as command_base
    real_qt, real_dialogs = command_base._qt, command_base._dialogs
    QtCore, QtGui, _ = real_qt()
    command_base._qt = lambda: (QtCore, QtGui, widgets)
    command_base._dialogs = lambda: True
    try:
        _select(obj)
        FreeCADGui.runCommand("Origami_Export")
        _settle()
    finally:
        command_base._qt, command_base._dialogs = real_qt, real_dialogs


def _select(obj):
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(obj)


def _view(doc):
    return FreeCADGui.getDocument(doc.Name).ActiveView


class TestFabricationCommands(unittest.TestCase):
    def setUp(self):
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        from freecad_origami.gui import fabrication_commands as fc
        self.fc = fc
        self.tmp = tempfile.mkdtemp(prefix="origami-fabgui-")
        self.doc = FreeCAD.newDocument("OrigamiFabGui")
        FreeCAD.setActiveDocument(self.doc.Name)
        os.makedirs(OUT, exist_ok=True)

    def tearDown(self):
        if FreeCADGui.Control.activeDialog():
            FreeCADGui.Control.closeDialog()
        FreeCADGui.Selection.clearSelection()
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiFabGui"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_1_commands_registered_with_icons(self):
        fc = self.fc
        self.assertEqual(fc.COMMANDS, ["Origami_ThickPanels", "Origami_CreasePattern",
                                       "Origami_Export", "Origami_ExportKit",
                                       "Origami_Fold"])
        names = FreeCADGui.listCommands()
        for cls in fc.COMMAND_CLASSES:
            self.assertIn(cls.name, names)
            res = cls().GetResources()
            self.assertTrue(os.path.isfile(res["Pixmap"]), res["Pixmap"])
            self.assertTrue(res["ToolTip"] and res["MenuText"])
            _, QtGui, _ = _qt()
            self.assertFalse(QtGui.QIcon(res["Pixmap"]).pixmap(32, 32).isNull(), res["Pixmap"])
        FreeCADGui.Selection.clearSelection()
        self.assertFalse(fc.ThickPanelsCommand().IsActive())
        self.assertFalse(fc.FoldCommand().IsActive())
        obj = _miura_object(self.doc)
        _select(obj)
        for cls in fc.COMMAND_CLASSES:
            self.assertTrue(cls().IsActive(), cls.name)

    def test_2_thick_panels_command_and_screenshot(self):
        from freecad_origami.app.thick_object import is_thick_object
        from freecad_origami.gui.thick_viewprovider import ViewProviderThickPanels
        src = _miura_object(self.doc)
        _select(src)
        undo0 = self.doc.UndoCount
        FreeCADGui.runCommand("Origami_ThickPanels")
        _settle()
        thick = [o for o in self.doc.Objects if is_thick_object(o)]
        self.assertEqual(len(thick), 1, "the command made no thick panels")
        obj = thick[0]
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual(obj.NumSolids, 16)
        self.assertAlmostEqual(obj.RhoMax.Value, 120.0)  # Miura targets ±180°: fallback
        self.assertIsInstance(obj.ViewObject.Proxy, ViewProviderThickPanels)
        self.assertFalse(src.ViewObject.Visibility)
        self.assertEqual(self.doc.UndoCount, undo0 + 1)  # one undo step
        self.doc.undo()
        self.assertEqual([o.Name for o in self.doc.Objects], [src.Name])
        self.doc.redo()
        obj = self.doc.getObject(obj.Name)
        self.assertIsNotNone(obj)

        # the plain function with explicit parameters
        obj2 = self.fc.make_thick_panels(src, thickness=1.0, rho_max=150, hinges="knuckle")
        self.assertGreater(obj2.NumSolids, 16)
        obj2.ViewObject.Visibility = False

        FreeCADGui.Selection.clearSelection()
        view = _view(self.doc)
        view.viewIsometric()
        view.fitAll()
        _settle(10)
        shot = os.path.join(OUT, "thick_panels.png")
        view.saveImage(shot, 1000, 750, "White")
        st = _pixels(shot)
        print(f"\nthick_panels.png: {st}")
        self.assertEqual((st["w"], st["h"]), (1000, 750))
        self.assertGreater(st["tan"], 0.08 * 1000 * 750, "panel colour not visible")
        self.assertGreater(st["dark"], 1500, "panel edges not visible")
        self.assertGreater(st["colours"], 8)  # shaded faces

    def test_3_crease_pattern_command_and_screenshot(self):
        from freecad_origami.app.crease_pattern_object import is_crease_pattern_object
        from freecad_origami.gui.thick_viewprovider import ViewProviderCreasePattern
        src = _miura_object(self.doc)
        _select(src)
        FreeCADGui.runCommand("Origami_CreasePattern")
        _settle()
        pats = [o for o in self.doc.Objects if is_crease_pattern_object(o)]
        self.assertEqual(len(pats), 1)
        obj = pats[0]
        self.assertEqual(obj.Mode, "unfold")
        vp = obj.ViewObject.Proxy
        self.assertIsInstance(vp, ViewProviderCreasePattern)
        self.assertEqual(obj.ViewObject.DisplayMode, "Crease")
        kinds = obj.Kinds
        self.assertEqual(vp.line_sets["MountainColor"].coordIndex.getNum(), 3 * kinds.count("M"))
        self.assertEqual(vp.line_sets["ValleyColor"].coordIndex.getNum(), 3 * kinds.count("V"))
        self.assertEqual(vp.line_sets["BoundaryColor"].coordIndex.getNum(), 3 * kinds.count("B"))
        self.assertEqual(vp.faces.numVertices.getNum(), 16)
        self.assertGreater(obj.Shape.BoundBox.XMin, src.Shape.BoundBox.XMax)

        FreeCADGui.Selection.clearSelection()  # not in the selection colour
        view = _view(self.doc)
        view.viewTop()
        view.fitAll()
        _settle(10)
        shot = os.path.join(OUT, "crease_pattern.png")
        view.saveImage(shot, 1000, 600, "White")
        st = _pixels(shot)
        print(f"\ncrease_pattern.png: {st}")
        self.assertGreater(st["red"], 800, "mountain lines not visible in red")
        self.assertGreater(st["blue"], 800, "valley lines not visible in blue")
        self.assertGreater(st["dark"], 500, "boundary not visible")
        self.assertGreater(st["paper"], 0.05 * 1000 * 600, "paper not drawn")

    def test_4_export_formats(self):
        import ezdxf
        from freecad_origami.app.thick_object import make_thick_panels
        src = _miura_object(self.doc)
        pat = self.fc.make_crease_pattern(src)
        thick = make_thick_panels(self.doc, src, thickness=2.0, rho_max=120)
        p = lambda name: os.path.join(self.tmp, name)
        r = self.fc.export_object(pat, p("cp.dxf"), profile="laser")
        self.assertEqual(r["format"], "dxf")
        d = ezdxf.readfile(p("cp.dxf"))
        self.assertEqual(d.header.get("$INSUNITS"), 4)
        self.assertTrue({"MOUNTAIN", "VALLEY", "CUT"} <= {l.dxf.name for l in d.layers})
        self.fc.export_object(src, p("surface.dxf"), profile="oripa")  # a surface unfolds
        self.assertIn("MountainLine", {l.dxf.name for l in ezdxf.readfile(p("surface.dxf")).layers})
        self.fc.export_object(pat, p("cp.svg"))
        self.assertIn("#0000ff", open(p("cp.svg")).read())
        r = self.fc.export_object(src, p("s.fold"))
        data = json.load(open(p("s.fold")))
        self.assertEqual(len(data["vertices_coords"]), 25)
        self.assertEqual(len(data["faces_vertices"]), 16)
        r = self.fc.export_object(thick, p("thick.step"))
        self.assertEqual(r["solids"], 16)
        back = Part.read(p("thick.step"))
        self.assertEqual(len(back.Solids), 16)
        self.assertLess(abs(back.Volume - thick.Volume.Value), 1e-6 * back.Volume)
        with self.assertRaises(freecad_origami.OrigamiError):
            self.fc.export_object(thick, p("thick.dxf"))
        # the command itself, path from the environment (no dialog)
        _select(thick)
        os.environ["ORIGAMI_EXPORT_PATH"] = p("cmd.step")
        try:
            self.assertTrue(self.fc.ExportCommand().IsActive())
            FreeCADGui.runCommand("Origami_Export")
            _settle()
        finally:
            del os.environ["ORIGAMI_EXPORT_PATH"]
        self.assertTrue(os.path.isfile(p("cmd.step")), "Origami_Export wrote nothing")
        self.assertEqual(len(Part.read(p("cmd.step")).Solids), 16)
        # with dialogs: the file dialog (a stub) picks the laser DXF filter, no extension
        fc = self.fc
        from freecad_origami.gui.commands import base as command_base
        real_qt, real_dialogs = command_base._qt, command_base._dialogs
        QtCore, QtGui, QtWidgets = real_qt()
        asked = {}

        class FakeFileDialog:
            @staticmethod
            def getSaveFileName(parent, caption, start, filters):
                asked["filters"] = filters.split(";;")
                return p("dialog"), asked["filters"][1]

        class FakeInputDialog:
            @staticmethod
            def getDouble(parent, title, label, value, lo, hi, decimals):
                asked["sheet"] = (label, value)
                return 0.0, True  # 0: one model unit per mm

        class FakeWidgets:
            QFileDialog = FakeFileDialog
            QInputDialog = FakeInputDialog
            QMessageBox = QtWidgets.QMessageBox

        _export_with_dialogs(pat, FakeWidgets)
        self.assertEqual(len(asked["filters"]), len(fc.EXPORT_FORMATS))
        self.assertIn("Sheet size", asked["sheet"][0])  # the sheet size is asked for
        self.assertTrue(os.path.isfile(p("dialog.dxf")), "no DXF from the dialog path")
        types = [e.dxftype() for e in ezdxf.readfile(p("dialog.dxf")).modelspace()]
        self.assertEqual(types.count("LWPOLYLINE"), 1)  # the laser profile's cut outline

    def test_4c_export_dialog_scales_the_step_of_thick_panels_as_the_dxf(self):
        """The Export command asks the sheet size for the STEP of thick panels too (its
        question says the panels are scaled as the DXF, the thickness kept in mm): printed
        from that STEP the panels are as large as those cut from the DXF of that size."""
        import ezdxf
        from freecad_origami.app import api
        from freecad_origami.app.thick_object import make_thick_panels
        from freecad_origami.gui.commands import base as command_base
        flat = _miura_object(self.doc, fold=0.0)
        thick = make_thick_panels(self.doc, flat, thickness=2.0, rho_max=170)
        p = lambda n: os.path.join(self.tmp, n)
        QtCore, QtGui, QtWidgets = command_base._qt()
        asked = {}

        class FakeFileDialog:
            @staticmethod
            def getSaveFileName(parent, caption, start, filters):
                step = next(f for f in filters.split(";;") if "STEP" in f)
                return p("printed"), step

        class FakeInputDialog:
            @staticmethod
            def getDouble(parent, title, label, value, lo, hi, decimals):
                asked["sheet"] = label
                return 300.0, True

        class FakeWidgets:
            QFileDialog = FakeFileDialog
            QInputDialog = FakeInputDialog
            QMessageBox = QtWidgets.QMessageBox

        _export_with_dialogs(thick, FakeWidgets)
        self.assertIn("Sheet size", asked.get("sheet", ""))
        self.assertIn("Thickness, HingeGap and Kerf stay in mm", asked["sheet"])
        bb = Part.read(p("printed.step")).BoundBox
        r = api.export(flat, p("cut.dxf"), fit=300.0)
        pts = np.array([tuple(v)[:2] for e in ezdxf.readfile(p("cut.dxf")).modelspace()
                        if e.dxftype() == "LINE" for v in (e.dxf.start, e.dxf.end)])
        np.testing.assert_allclose(sorted([bb.XLength, bb.YLength]),
                                   sorted(np.ptp(pts, axis=0)), atol=0.5)
        self.assertGreater(r["scale"], 3.0)

    def test_4b_export_command_refuses_touching_panels(self):
        """The Export command on thick panels that touch (HingeGap 0): refused as by
        ``export --step`` (no file, one report line naming a pair, no traceback), unless
        the user answers Yes to "write anyway?" (without dialogs:
        ORIGAMI_EXPORT_ALLOW_OVERLAP=1), as ``--allow-overlap``."""
        from freecad_origami.app.thick_object import make_thick_panels
        from freecad_origami.gui.commands import base as command_base
        from test_refusal_gui import report_text
        thick = make_thick_panels(self.doc, _miura_object(self.doc), thickness=2.0,
                                  rho_max=120, hinge_gap=0.0)
        path = os.path.join(self.tmp, "touch.step")
        _select(thick)

        def run(env=None):
            before = report_text()
            os.environ["ORIGAMI_EXPORT_PATH"] = path
            os.environ.update(env or {})
            try:
                FreeCADGui.runCommand("Origami_Export")
                _settle()
            finally:
                for k in ["ORIGAMI_EXPORT_PATH"] + list(env or {}):
                    os.environ.pop(k, None)
            for _ in range(200):               # the report view shows the line soon after
                lines = [l for l in report_text()[len(before):].splitlines()
                         if "Origami: Export" in l]
                if lines:
                    break
                _settle(1)
            return lines

        lines = run()
        self.assertFalse(os.path.exists(path), "a STEP of touching panels was written")
        refusals = [l for l in lines if "touch or overlap" in l]
        self.assertEqual(len(refusals), 1, lines)
        self.assertRegex(refusals[0], r"Export: .*panel \d+ and panel \d+ touch or overlap")
        self.assertNotIn("unexpected error", "\n".join(lines))
        lines = run({"ORIGAMI_EXPORT_ALLOW_OVERLAP": "1"})
        self.assertEqual(len(Part.read(path).Solids), 16)
        self.assertTrue(any("written although" in l for l in lines), lines)
        os.remove(path)
        # with dialogs: a question, No (the default) writes nothing, Yes writes
        QtCore, QtGui, QtWidgets = command_base._qt()
        asked = []

        class FakeBox:
            Yes, No = 1, 2
            answer = 2

            @classmethod
            def question(cls, parent, title, text, buttons, default):
                asked.append((text, default))
                return cls.answer

            @staticmethod
            def warning(parent, title, text):
                asked.append(("warning", text))

        class FakeFileDialog:
            @staticmethod
            def getSaveFileName(parent, caption, start, filters):
                return path, filters.split(";;")[-1]

        class FakeInputDialog:      # the sheet size of thick panels' STEP: 1 unit per mm
            @staticmethod
            def getDouble(parent, title, label, value, lo, hi, decimals):
                return 0.0, True

        class FakeWidgets:
            QFileDialog = FakeFileDialog
            QInputDialog = FakeInputDialog
            QMessageBox = FakeBox

        real_qt, real_dialogs = command_base._qt, command_base._dialogs
        command_base._qt = lambda: (QtCore, QtGui, FakeWidgets)
        command_base._dialogs = lambda: True
        try:
            FreeCADGui.runCommand("Origami_Export")
            _settle()
            self.assertFalse(os.path.exists(path))
            self.assertEqual(len(asked), 2, asked)         # the question, then the refusal
            self.assertIn("write the step file anyway", asked[0][0].lower())
            self.assertEqual(asked[0][1], FakeBox.No)
            self.assertEqual(asked[1][0], "warning")
            FakeBox.answer = FakeBox.Yes
            FreeCADGui.runCommand("Origami_Export")
            _settle()
        finally:
            command_base._qt, command_base._dialogs = real_qt, real_dialogs
        self.assertEqual(len(Part.read(path).Solids), 16)

    def test_5_fold_panel_changes_only_the_display(self):
        try:
            import freecad_origami.core.folding  # noqa: F401
            have_sim = True
        except ImportError:
            have_sim = False
        src = _miura_object(self.doc)
        FreeCADGui.Selection.clearSelection()
        verts0 = [tuple(v) for v in src.Vertices]
        undo0 = self.doc.UndoCount
        panel = self.fc.open_fold(src)
        _settle()
        self.assertIs(FreeCADGui.Control.activeDialog(), True)
        if not have_sim:
            self.assertIsNone(panel.frames)
            self.assertIn("not available", panel.info.text())
            panel.reject()
            return
        self.assertIsNotNone(panel.frames, panel.info.text())
        n = len(panel.frames)
        self.assertGreater(n, 10)
        self.assertEqual(panel.slider.maximum(), n - 1)
        shown0 = panel.displayed_points()
        np.testing.assert_allclose(shown0, np.array(verts0), atol=1e-9)
        np.testing.assert_allclose(panel.frames[panel.start], np.array(verts0), atol=1e-6)
        # drag the slider to the last frame (folded further)
        panel.slider.setValue(n - 1)
        _settle()
        shown = panel.displayed_points()
        self.assertGreater(np.abs(shown - shown0).max(), 1.0, "the display did not change")
        np.testing.assert_allclose(shown, panel.frames[-1], atol=1e-9)
        self.assertGreater(abs(panel.angles[-1]), abs(panel.angles[panel.start]))
        # ... and the document did not
        self.assertEqual([tuple(v) for v in src.Vertices], verts0)
        self.assertEqual(self.doc.UndoCount, undo0)
        self.assertNotIn("Touched", src.State)
        # the window with the task panel, half-way between the start and flat-folded
        panel.slider.setValue((panel.start + n - 1) // 2)
        mw = FreeCADGui.getMainWindow()
        mw.showMaximized()
        view = _view(self.doc)
        view.viewIsometric()
        view.fitAll()
        _settle(20)
        win = os.path.join(OUT, "fold_panel.png")
        grab_window(win)
        self.assertTrue(os.path.getsize(win) > 0)
        # Play animates from the start
        panel.slider.setValue(0)
        panel.toggle_play()
        t0 = time.time()
        while time.time() - t0 < 1.0:
            _settle(1)
        played = panel.slider.value()
        panel.toggle_play()
        self.assertGreater(played, 3, "Play did not advance the slider")
        self.assertFalse(panel.timer.isActive())
        # Cancel restores the display and writes nothing
        panel.reject()
        _settle()
        self.assertFalse(FreeCADGui.Control.activeDialog())
        np.testing.assert_allclose(src.ViewObject.Proxy.coords.point.getNum(), len(verts0))
        restored = np.array([tuple(p.getValue()) for p in src.ViewObject.Proxy.coords.point])
        np.testing.assert_allclose(restored, np.array(verts0), atol=1e-9)
        self.assertEqual([tuple(v) for v in src.Vertices], verts0)
        self.assertEqual(self.doc.UndoCount, undo0)

        # OK with "apply": the shown state is written in one undoable step
        _select(src)
        FreeCADGui.runCommand("Origami_Fold")
        _settle()
        self.assertIs(FreeCADGui.Control.activeDialog(), True)
        panel2 = self.fc.open_fold(src, motion=(panel.frames, panel.angles, panel.start, ""))
        k = n - 2
        panel2.set_frame(k)
        panel2.apply_box.setChecked(True)
        panel2.accept()
        _settle()
        self.assertFalse(FreeCADGui.Control.activeDialog())
        np.testing.assert_allclose(np.array([tuple(v) for v in src.Vertices]),
                                   panel.frames[k], atol=1e-9)
        self.assertEqual(self.doc.UndoCount, undo0 + 1)
        self.assertTrue(src.isValid(), src.State)
        self.doc.undo()
        self.assertEqual([tuple(v) for v in src.Vertices], verts0)

    def test_6_save_reopen_keeps_the_view_providers(self):
        from freecad_origami.app.thick_object import make_thick_panels
        from freecad_origami.app.crease_pattern_object import make_crease_pattern
        from freecad_origami.gui.thick_viewprovider import (ViewProviderThickPanels,
                                                            ViewProviderCreasePattern)
        src = _miura_object(self.doc)
        thick = make_thick_panels(self.doc, src, thickness=2.0, rho_max=120)
        pat = make_crease_pattern(self.doc, src)
        pat.ViewObject.MountainColor = (1.0, 0.5, 0.0)
        names = (thick.Name, pat.Name)
        path = os.path.join(self.tmp, "fab.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        doc = FreeCAD.openDocument(path)
        try:
            thick, pat = doc.getObject(names[0]), doc.getObject(names[1])
            self.assertIsInstance(thick.ViewObject.Proxy, ViewProviderThickPanels)
            self.assertIsInstance(pat.ViewObject.Proxy, ViewProviderCreasePattern)
            self.assertEqual(pat.ViewObject.DisplayMode, "Crease")
            self.assertAlmostEqual(pat.ViewObject.MountainColor[1], 0.5, places=2)
            vp = pat.ViewObject.Proxy
            self.assertEqual(vp.line_sets["MountainColor"].coordIndex.getNum(),
                             3 * pat.Kinds.count("M"))
            self.assertTrue(os.path.isfile(thick.ViewObject.Proxy.getIcon()))
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_7_fold_panel_overlay_for_other_sources(self):
        """A design-like object without the Origami view provider: the panel draws its own
        overlay, changes nothing in the document and removes the overlay on Cancel."""
        from freecad_origami.core.examples_basic import miura_ori
        s = miura_ori(3, 3, a=20.0, b=20.0, fold=0.4)
        d = self.doc.addObject("App::FeaturePython", "Design")
        for typ, name in (("App::PropertyVectorList", "Vertices"),
                          ("App::PropertyIntegerList", "PanelSizes"),
                          ("App::PropertyIntegerList", "PanelIndices"),
                          ("App::PropertyIntegerList", "EdgeVertices"),
                          ("App::PropertyString", "Assignment"),
                          ("App::PropertyFloatList", "FoldAngles"),
                          ("App::PropertyPlacement", "Placement")):
            d.addProperty(typ, name, "Origami", "")
        d.Vertices = [FreeCAD.Vector(*map(float, x)) for x in s.vertices]
        d.PanelSizes = [int(x) for x in s.panel_sizes]
        d.PanelIndices = [int(i) for p in s.panels for i in p]
        d.EdgeVertices = [int(i) for i in s.edges.ravel()]
        d.Assignment = "".join(s.assignment)
        self.doc.recompute()
        verts0 = [tuple(v) for v in d.Vertices]
        undo0 = self.doc.UndoCount
        frames = [s.vertices, miura_ori(3, 3, a=20.0, b=20.0, fold=0.7).vertices]
        panel = self.fc.open_fold(d, motion=(frames, [50.0, 90.0], 0, ""))
        _settle()
        self.assertIsNotNone(panel.display.overlay)
        sg = _view(self.doc).getSceneGraph()
        self.assertGreaterEqual(sg.findChild(panel.display.overlay), 0)
        panel.set_frame(1)
        np.testing.assert_allclose(panel.displayed_points(), frames[1], atol=1e-9)
        self.assertEqual([tuple(v) for v in d.Vertices], verts0)
        self.assertEqual(self.doc.UndoCount, undo0)
        overlay = panel.display.overlay
        panel.reject()
        _settle()
        self.assertEqual(sg.findChild(overlay), -1)
        self.assertEqual([tuple(v) for v in d.Vertices], verts0)
