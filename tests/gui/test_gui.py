"""Tier 3: the workbench in a real FreeCAD GUI (under Xvfb).

Run with ``tests/gui/run.sh``: it starts ``freecad tests/gui/gui_driver.py`` under xvfb-run;
the driver runs this module with unittest and exits with its result. Screenshots go to
``test-output/gui/`` (``ORIGAMI_GUI_OUT``).
"""
import os
import shutil
import tempfile
import unittest

import FreeCAD
import FreeCADGui

import freecad_origami
from gui_driver import grab_window, gui_out, qt as _qt, settle as _settle

OUT = gui_out()
#: real input files, never copied into the repository: <shared>/data/external, where
#: <shared> is $ORIGAMI_SHARED or the folder "shared" next to the checkout
EXTERNAL = os.path.join(os.environ.get("ORIGAMI_SHARED") or os.path.join(
    os.path.dirname(os.path.realpath(freecad_origami.ROOT_DIR)), "shared"), "data", "external")
FOLD_SIMPLE = os.path.join(EXTERNAL, "fold-spec", "simple.fold")
SVG_MIURA = os.path.join(EXTERNAL, "origami-simulator", "miura-ori.svg")


def image_stats(path):
    """(width, height, distinct colours, grey-level std-dev, red pixels, blue pixels).

    Sets ``image_stats.last`` to a dict with the counts of dark (boundary) pixels and
    of "paper" pixels (neither white nor a line colour)."""
    _, QtGui, _ = _qt()
    img = QtGui.QImage(path)
    if img.isNull():
        return 0, 0, 0, 0.0, 0, 0
    w, h = img.width(), img.height()
    step = 1 if w * h <= 1_500_000 else 2
    colours, n, s, s2, red, blue, dark, paper = set(), 0, 0.0, 0.0, 0, 0, 0, 0
    for y in range(0, h, step):
        for x in range(0, w, step):
            p = img.pixel(x, y)
            r, g, b = (p >> 16) & 255, (p >> 8) & 255, p & 255
            colours.add(p & 0xFFFFFF)
            grey = 0.299 * r + 0.587 * g + 0.114 * b
            n += 1
            s += grey
            s2 += grey * grey
            if r > 150 and g < 90 and b < 90:
                red += 1
            elif b > 150 and r < 100 and g < 130:
                blue += 1
            elif r < 60 and g < 60 and b < 60:
                dark += 1
            elif min(r, g, b) < 245 and grey > 90:  # neither background nor a line
                paper += 1
    mean = s / n
    image_stats.last = {"dark": dark * step * step, "paper": paper * step * step}
    return w, h, len(colours), max(s2 / n - mean * mean, 0.0) ** 0.5, red, blue


class TestWorkbench(unittest.TestCase):
    def test_1_workbench_listed_and_activates(self):
        self.assertTrue(FreeCAD.GuiUp)
        wbs = FreeCADGui.listWorkbenches()
        self.assertIn("OrigamiWorkbench", wbs)
        wb = wbs["OrigamiWorkbench"]
        self.assertEqual(wb.MenuText, "Origami")
        self.assertTrue(os.path.isfile(wb.Icon), wb.Icon)
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        _settle()
        self.assertEqual(FreeCADGui.activeWorkbench().__class__.__name__, "OrigamiWorkbench")

    def test_2_commands_and_toolbar_registered(self):
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        _settle()
        from freecad_origami.gui import commands
        names = FreeCADGui.listCommands()
        for name in ("Origami_ImportSurface", "Origami_NewExample"):
            self.assertIn(name, names)
            if hasattr(FreeCADGui, "Command") and hasattr(FreeCADGui.Command, "get"):
                self.assertIsNotNone(FreeCADGui.Command.get(name))
        for cls in commands.COMMAND_CLASSES:
            res = cls().GetResources()
            self.assertTrue(os.path.isfile(res["Pixmap"]), res["Pixmap"])
            self.assertTrue(res["ToolTip"])
            if cls.name in ("Origami_ImportSurface", "Origami_NewExample"):
                self.assertTrue(cls().IsActive())  # the others need a selection
        _, _, QtWidgets = _qt()
        mw = FreeCADGui.getMainWindow()
        bars = [tb for tb in mw.findChildren(QtWidgets.QToolBar)
                if tb.windowTitle() == "Origami" or tb.objectName() == "Origami"]
        self.assertTrue(bars, "no Origami toolbar")
        texts = {a.text().replace("&", "") for tb in bars for a in tb.actions()}
        self.assertIn("Import surface...", texts)
        self.assertIn("New example...", texts)
        menus = [m.title().replace("&", "") for m in mw.menuBar().findChildren(QtWidgets.QMenu)]
        self.assertIn("Origami", menus)

    def test_3_example_miura_screenshot(self):
        from freecad_origami.gui import commands
        from freecad_origami.gui.surface_viewprovider import ViewProviderOrigamiSurface
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        doc = FreeCAD.newDocument("OrigamiGuiMiura")
        obj = commands.add_example("miura", doc)
        self.assertTrue(obj.isValid(), obj.State)
        vp = obj.ViewObject.Proxy
        self.assertIsInstance(vp, ViewProviderOrigamiSurface)
        self.assertEqual(obj.ViewObject.DisplayMode, "Crease")
        # Coin scene: one line per edge of each kind, all panels
        letters = obj.Assignment
        self.assertEqual(vp.line_sets["MountainColor"].coordIndex.getNum(), 3 * letters.count("M"))
        self.assertEqual(vp.line_sets["ValleyColor"].coordIndex.getNum(), 3 * letters.count("V"))
        self.assertEqual(vp.line_sets["BoundaryColor"].coordIndex.getNum(), 3 * letters.count("B"))
        self.assertEqual(vp.faces.coordIndex.getNum(), len(obj.PanelIndices) + obj.NumPanels)
        self.assertEqual(vp.coords.point.getNum(), obj.NumVertices)
        # one undo step removes it, redo brings it back
        self.assertEqual(len(doc.Objects), 1)
        doc.undo()
        self.assertEqual(len(doc.Objects), 0)
        doc.redo()
        self.assertEqual(len(doc.Objects), 1)
        obj = doc.Objects[0]

        os.makedirs(OUT, exist_ok=True)
        view = FreeCADGui.getDocument(doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        _settle(10)
        shot = os.path.join(OUT, "miura.png")
        if os.path.exists(shot):
            os.remove(shot)
        view.saveImage(shot, 1000, 750, "White")
        w, h, ncol, std, red, blue = image_stats(shot)
        extra = image_stats.last
        print(f"\nmiura.png {w}x{h}: {ncol} colours, grey std {std:.1f}, "
              f"{red} red, {blue} blue, {extra['dark']} dark, {extra['paper']} paper pixels")
        self.assertEqual((w, h), (1000, 750))
        self.assertGreaterEqual(ncol, 4)  # background, panels, red, blue (+ black)
        self.assertGreater(std, 5.0)
        self.assertGreater(extra["dark"], 300, "boundary not visible in black")
        self.assertGreater(extra["paper"], 0.1 * w * h, "panels not drawn")
        self.assertGreater(red, 500, "mountain folds not visible in red")
        self.assertGreater(blue, 500, "valley folds not visible in blue")

        # the partly folded example too (a view that shows the shading)
        fobj = commands.add_example("miura_folded", doc)
        obj.ViewObject.Visibility = False
        view.viewIsometric()
        view.fitAll()
        _settle(10)
        shot2 = os.path.join(OUT, "miura_folded.png")
        view.saveImage(shot2, 1000, 750, "White")
        w, h, ncol, std, red, blue = image_stats(shot2)
        print(f"miura_folded.png: {ncol} colours, grey std {std:.1f}, {red} red, {blue} blue")
        self.assertTrue(fobj.isValid())
        self.assertGreater(ncol, 6)  # folded: panels shaded differently
        self.assertGreater(red, 300)
        self.assertGreater(blue, 300)
        obj.ViewObject.Visibility = True
        fobj.ViewObject.Visibility = False
        view.fitAll()
        _settle(10)

        # the whole window (tree, toolbar, 3D view) from the X server
        _, _, QtWidgets = _qt()
        mw = FreeCADGui.getMainWindow()
        mw.showMaximized()
        _settle(20)
        win = os.path.join(OUT, "window.png")
        if os.path.exists(win):
            os.remove(win)
        grab_window(win)   # without ImageMagick: Qt's grab of the window
        w, h, ncol, std, red, blue = image_stats(win)
        print(f"window.png {w}x{h}: {ncol} colours, grey std {std:.1f}, {red} red, {blue} blue")
        self.assertGreater(w, 600)
        self.assertGreater(ncol, 50)
        self.assertGreater(std, 5.0)
        self.assertGreater(red, 100)
        self.assertGreater(blue, 100)
        FreeCAD.closeDocument(doc.Name)

    def test_4_import_command_function(self):
        from freecad_origami.gui import commands
        doc = FreeCAD.newDocument("OrigamiGuiImport")
        try:
            for path in (FOLD_SIMPLE, SVG_MIURA):
                if not os.path.isfile(path):
                    self.fail(f"test data missing: {path} (set ORIGAMI_SHARED)")
                obj = commands.import_surface(path, doc)
                self.assertTrue(obj.isValid(), (path, obj.State))
                self.assertEqual(obj.SourceFile, path)
                self.assertGreater(obj.NumPanels, 0)
                self.assertEqual(len(obj.Shape.Faces), obj.NumPanels)
                self.assertEqual(obj.ViewObject.DisplayMode, "Crease")
            simple = doc.Objects[0]
            self.assertEqual((simple.NumVertices, simple.NumPanels), (6, 4))
            # a picture of each import (the SVG crease pattern seen from the top)
            view = FreeCADGui.getDocument(doc.Name).ActiveView
            os.makedirs(OUT, exist_ok=True)
            for obj, name, top in ((doc.Objects[0], "import_fold.png", False),
                                   (doc.Objects[1], "import_svg.png", True)):
                for o in doc.Objects:
                    o.ViewObject.Visibility = o is obj
                view.viewTop() if top else view.viewIsometric()
                view.fitAll()
                _settle(5)
                shot = os.path.join(OUT, name)
                view.saveImage(shot, 800, 800, "White")
                w, h, ncol, std, red, blue = image_stats(shot)
                self.assertGreater(red + blue, 200, name)
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_5_import_error_reports_without_changing_the_document(self):
        from freecad_origami.gui import commands
        doc = FreeCAD.newDocument("OrigamiGuiBad")
        tmp = tempfile.mkdtemp(prefix="origami-gui-")
        try:
            bad = os.path.join(tmp, "broken.fold")
            with open(bad, "w") as fh:
                fh.write("{ this is not json")
            with self.assertRaises(freecad_origami.OrigamiError):
                commands.import_surface(bad, doc)
            self.assertEqual(len(doc.Objects), 0)
        finally:
            FreeCAD.closeDocument(doc.Name)
            shutil.rmtree(tmp, ignore_errors=True)

    def test_6_save_reopen_keeps_view_provider(self):
        from freecad_origami.gui import commands
        from freecad_origami.gui.surface_viewprovider import ViewProviderOrigamiSurface
        tmp = tempfile.mkdtemp(prefix="origami-gui-")
        doc = FreeCAD.newDocument("OrigamiGuiSave")
        obj = commands.add_example("miura", doc)
        obj.ViewObject.MountainColor = (1.0, 0.5, 0.0)
        path = os.path.join(tmp, "m.FCStd")
        doc.saveAs(path)
        FreeCAD.closeDocument(doc.Name)
        doc = FreeCAD.openDocument(path)
        try:
            obj = doc.getObject("Surface")
            self.assertIsInstance(obj.ViewObject.Proxy, ViewProviderOrigamiSurface)
            self.assertEqual(obj.ViewObject.DisplayMode, "Crease")
            self.assertAlmostEqual(obj.ViewObject.MountainColor[1], 0.5, places=2)
            self.assertEqual(obj.ViewObject.Proxy.line_sets["MountainColor"].coordIndex.getNum(),
                             3 * obj.Assignment.count("M"))
        finally:
            FreeCAD.closeDocument(doc.Name)
            shutil.rmtree(tmp, ignore_errors=True)

    def test_7_commands_run_through_freecadgui(self):
        """The real command objects, with the dialogs replaced by stubs."""
        from freecad_origami.gui import commands
        from freecad_origami.gui.commands import base as command_base
        real_qt = command_base._qt
        QtCore, QtGui, QtWidgets = real_qt()
        picked = {}

        class FakeInputDialog:
            @staticmethod
            def getItem(parent, title, label, items, current=0, editable=False):
                picked["items"] = list(items)
                return [i for i in items if "folded" in i][0], True  # the folded Miura

        class FakeFileDialog:
            path = SVG_MIURA

            @staticmethod
            def getOpenFileName(parent, caption, start, filters):
                picked["filters"] = filters
                return FakeFileDialog.path, filters.split(";;")[0]

        class FakeWidgets:
            QInputDialog = FakeInputDialog
            QFileDialog = FakeFileDialog
            QMessageBox = QtWidgets.QMessageBox

        command_base._qt = lambda: (QtCore, QtGui, FakeWidgets)
        tmp = tempfile.mkdtemp(prefix="origami-gui-")
        doc = FreeCAD.newDocument("OrigamiGuiCommands")
        try:
            FreeCADGui.runCommand("Origami_NewExample")
            _settle()
            self.assertEqual(len(picked["items"]), len(commands.available_examples()))
            folded = [b for _k, lab, b in commands.available_examples() if "folded" in lab]
            self.assertEqual(len(folded), 1)  # one folded Miura-ori in the list
            self.assertEqual([o.Label for o in doc.Objects], [folded[0]().name])
            FreeCADGui.runCommand("Origami_ImportSurface")
            _settle()
            self.assertIn("*.fold", picked["filters"])
            self.assertEqual(len(doc.Objects), 2)
            self.assertEqual(doc.Objects[1].SourceFile, SVG_MIURA)
            # a broken file: reported (no dialog under ORIGAMI_NO_DIALOGS), nothing added
            bad = os.path.join(tmp, "broken.obj")
            with open(bad, "w") as fh:
                fh.write("v 0 0 0\nf 1 2 3\n")
            FakeFileDialog.path = bad
            FreeCADGui.runCommand("Origami_ImportSurface")
            _settle()
            self.assertEqual(len(doc.Objects), 2)
        finally:
            command_base._qt = real_qt
            FreeCAD.closeDocument(doc.Name)
            shutil.rmtree(tmp, ignore_errors=True)

    def test_8_picking_a_panel_names_its_face(self):
        from freecad_origami.gui import commands
        from freecad_origami.app.surface_object import surface_from_object
        doc = FreeCAD.newDocument("OrigamiGuiPick")
        try:
            obj = commands.add_example("miura", doc)
            view = FreeCADGui.getDocument(doc.Name).ActiveView
            view.viewTop()
            view.fitAll()
            _settle(5)
            s = surface_from_object(obj)
            for f in (0, 5, 10, 15):
                c = s.panel_centroids[f]
                x, y = view.getPointOnScreen(FreeCAD.Vector(*map(float, c)))
                info = view.getObjectInfo((int(x), int(y)))
                self.assertIsNotNone(info, f"nothing picked at panel {f}")
                self.assertEqual(info["Object"], obj.Name)
                self.assertEqual(info["Component"], f"Face{f + 1}")
                self.assertAlmostEqual(info["x"], c[0], delta=0.05 * s.scale)
                self.assertAlmostEqual(info["y"], c[1], delta=0.05 * s.scale)
        finally:
            FreeCAD.closeDocument(doc.Name)
