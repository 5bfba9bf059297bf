"""Tier 3: the laser-cut kit in the workbench (``Origami_ExportKit``), in a real FreeCAD GUI.

``test_1``: the command with its dialog replaced through ``commands.base._qt`` (as the other
command tests do). ``test_2`` / ``test_3``: the real dialog, filled through the window system
with ``xdotool`` (pointer clicks and typed keys, under the driver's openbox); the result
message and the error message are real message boxes, closed by a click on their OK button.
The files are then checked: their count (from the kit's own summary), ``check`` clean, every
DXF opened by ezdxf with the sheet's size in its header, and nothing written (or changed)
when the sheet is too small. Screenshot: ``kit_dialog.png``.
"""
import json
import math
import os
import shutil
import tempfile
import types
import unittest

import numpy as np

from gui_driver import import_freecad, settle as _settle

FreeCAD, FreeCADGui = import_freecad("FreeCAD", "FreeCADGui")

from test_workflow_gui import (XDOTOOL, _click_widget, _global, _pump, _shot, _widgets, _xdo,
                               close_document, open_workbench_document)
from test_fabrication_gui import _miura_object, _select
from freecad_origami.gui.commands.base import fit_view


#: the dialog's remembered values (reset after each class, so runs do not depend on order)
KIT_PARAMS = (("String", "LastKitDir"), ("String", "KitMaterial"), ("Float", "KitSheetWidth"),
              ("Float", "KitSheetHeight"), ("Bool", "KitNet"), ("Bool", "KitFit"),
              ("Float", "KitFoldLimit"), ("Float", "KitScale"), ("String", "KitMaterialsFile"),
              ("Float", "KitFitMM"))


def _forget_kit_params():
    from freecad_origami.gui.commands.base import PARAMS
    g = FreeCAD.ParamGet(PARAMS)
    for kind, name in KIT_PARAMS:
        getattr(g, "Rem" + kind)(name)


def _click_check(box):
    """A real click on a check box's indicator (its stretched row may be wider than its
    text, where a click does nothing)."""
    x, y = _global(box, 8, box.height() / 2)
    _xdo("mousemove", "--sync", x, y)
    _pump(3)
    _xdo("click", 1)
    _pump(5)


def _pick_material(dlg, QtWidgets, material, seen):
    """Choose ``material`` in the dialog's list (set, not typed); ``seen`` gets the names
    offered and the material's description."""
    combo = dlg.findChild(QtWidgets.QComboBox, "Material")
    seen["names"] = names = [combo.itemData(i) for i in range(combo.count())]
    combo.setCurrentIndex(names.index(material))
    seen["info"] = dlg.findChild(QtWidgets.QLabel, "MaterialInfo").text()


def _snapshot(folder):
    return {f: open(os.path.join(folder, f), "rb").read() for f in sorted(os.listdir(folder))}


class _KitCase(unittest.TestCase):
    def _check_kit_folder(self, folder, material, sheet):
        """The files of the kit in ``folder``: the list kit.json names and nothing else (but
        ``extra``), each DXF/SVG ``check`` clean, each DXF opened by ezdxf at the sheet's
        size; returns kit.json's data."""
        import ezdxf
        from freecad_origami.io.check import check
        data = json.load(open(os.path.join(folder, "kit.json")))
        s = data["summary"]
        self.assertEqual(s["material"], material)
        self.assertEqual(s["sheet_mm"], [float(sheet[0]), float(sheet[1])])
        sides = 2 if s["double_sided"] else 1
        self.assertGreaterEqual(s["sheets"], 1)
        # 2 files (DXF, SVG) per pass and sheet, cut list, overview, kit.json
        self.assertEqual(len(data["files"]), 2 * sides * s["sheets"] + 3)
        self.assertEqual(sorted(os.listdir(folder)), sorted(data["files"]))
        cut_loops = 0
        for name in data["files"]:
            path = os.path.join(folder, name)
            if name.endswith((".dxf", ".svg")):
                rep = check(path)
                self.assertTrue(rep.ok, (name, rep.text()))
            if name.endswith(".dxf"):
                doc = ezdxf.readfile(path)
                ext = doc.header["$EXTMAX"]
                self.assertAlmostEqual(ext[0], sheet[0], places=6)
                self.assertAlmostEqual(ext[1], sheet[1], places=6)
                if name.endswith("-front.dxf"):
                    cut_loops += sum(1 for e in doc.modelspace()
                                     if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "CUT")
        # every part's outline is cut once, on its sheet's front pass
        self.assertGreaterEqual(cut_loops, s["parts"])
        return data


class TestKitCommandStubbed(_KitCase):
    """The command with its dialog and message boxes replaced (``commands.base._qt``)."""

    def setUp(self):
        FreeCADGui.activateWorkbench("OrigamiWorkbench")
        self.tmp = tempfile.mkdtemp(prefix="origami-kitgui-")
        self.doc = FreeCAD.newDocument("OrigamiKitGui")
        FreeCAD.setActiveDocument(self.doc.Name)

    def tearDown(self):
        _forget_kit_params()
        FreeCADGui.Selection.clearSelection()
        if self.doc.Name in FreeCAD.listDocuments():
            FreeCAD.closeDocument(self.doc.Name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def _run(self, fill):
        """Run Origami_ExportKit with a dialog that ``fill(dialog)`` answers; returns what
        the message boxes said: [(kind, text)]."""
        from freecad_origami.gui.commands import base as command_base
        real_qt, real_dialogs = command_base._qt, command_base._dialogs
        QtCore, QtGui, QtWidgets = real_qt()
        said = []

        class AutoDialog(QtWidgets.QDialog):
            def exec_(self):
                return fill(self)
            exec = exec_

        class Box:
            @staticmethod
            def information(parent, title, text):
                said.append(("information", text))

            @staticmethod
            def warning(parent, title, text):
                said.append(("warning", text))

        fake = types.SimpleNamespace(**{n: getattr(QtWidgets, n) for n in dir(QtWidgets)
                                        if n.startswith("Q")})
        fake.QDialog, fake.QMessageBox = AutoDialog, Box
        command_base._qt = lambda: (QtCore, QtGui, fake)
        command_base._dialogs = lambda: True
        try:
            FreeCADGui.runCommand("Origami_ExportKit")
            _settle()
        finally:
            command_base._qt, command_base._dialogs = real_qt, real_dialogs
        return said

    def test_1_dialog_values_reach_the_kit(self):
        from freecad_origami.gui import fabrication_commands as fc
        _, _, QtWidgets = _widgets()
        src = _miura_object(self.doc)
        _select(src)
        self.assertTrue(fc.ExportKitCommand().IsActive())
        out = os.path.join(self.tmp, "kit")
        seen = {}

        def fill(dlg):
            _pick_material(dlg, QtWidgets, "polypropylene", seen)
            dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetWidth").setValue(250.0)
            dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetHeight").setValue(180.0)
            dlg.findChild(QtWidgets.QCheckBox, "Net").setChecked(True)
            dlg.findChild(QtWidgets.QLineEdit, "Folder").setText(out)
            return 1
        said = self._run(fill)
        self.assertTrue({"paper", "cardstock", "polypropylene", "plywood", "acrylic"}
                        <= set(seen["names"]))
        self.assertIn("thickness 0.5 mm", seen["info"])   # polypropylene's thickness shown
        self.assertEqual(len(said), 1, said)
        self.assertEqual(said[0][0], "information")
        data = self._check_kit_folder(out, "polypropylene", (250.0, 180.0))
        s = data["summary"]
        self.assertIn(f"Wrote {len(data['files'])} files", said[0][1])
        self.assertIn(f"{s['sheets']} sheet(s) of 250 × 180 mm", said[0][1])
        self.assertIn(f"material used {100 * s['utilisation']:.0f} %", said[0][1])
        self.assertIn(f"cut {s['cut_length_mm'] / 1000:.2f} m", said[0][1])
        self.assertIn(f"about {s['cut_time_s'] / 60:.1f} min", said[0][1])
        # Cancel writes nothing
        out2 = os.path.join(self.tmp, "cancelled")

        def cancel(dlg):
            dlg.findChild(QtWidgets.QLineEdit, "Folder").setText(out2)
            return 0
        self.assertEqual(self._run(cancel), [])
        self.assertFalse(os.path.exists(out2))

    def test_1b_materials_file_fold_limit_and_scale_reach_the_kit(self):
        """The options the CLI has beside the dialog's first ones: a materials file (its
        material appears in the list), the fold limit (``--rho-max``) and a scale instead
        of filling the sheet (``--scale``); remembered for the next dialog."""
        from freecad_origami.gui.commands.base import PARAMS
        _, _, QtWidgets = _widgets()
        src = _miura_object(self.doc)
        _select(src)
        mats = os.path.join(self.tmp, "my-materials.json")
        with open(mats, "w") as fh:
            json.dump({"materials": {"thin-acrylic": {"base": "acrylic", "thickness": 2.0}}},
                      fh)
        out = os.path.join(self.tmp, "kit")
        seen = {}

        def fill(dlg):
            edit = dlg.findChild(QtWidgets.QLineEdit, "MaterialsFile")
            edit.setText(mats)
            edit.editingFinished.emit()
            _pick_material(dlg, QtWidgets, "thin-acrylic", seen)
            dlg.findChild(QtWidgets.QDoubleSpinBox, "FoldLimit").setValue(150.0)
            dlg.findChild(QtWidgets.QCheckBox, "FitSheet").setChecked(False)
            seen["scale_enabled"] = dlg.findChild(QtWidgets.QDoubleSpinBox, "Scale").isEnabled()
            dlg.findChild(QtWidgets.QDoubleSpinBox, "Scale").setValue(3.0)
            dlg.findChild(QtWidgets.QLineEdit, "Folder").setText(out)
            return 1
        said = self._run(fill)
        self.assertIn("thin-acrylic", seen["names"])
        self.assertIn("thickness 2 mm", seen["info"])
        self.assertTrue(seen["scale_enabled"])
        self.assertEqual([k for k, _ in said], ["information"], said)
        data = self._check_kit_folder(out, "thin-acrylic", (600.0, 400.0))
        self.assertAlmostEqual(data["summary"]["scale"], 3.0)
        # the offset rule at 150° for 2 mm, plus the 0.2 mm clearance (acrylic's)
        gaps = [g for p in data["parts"] for g in p["gaps_mm"]]
        self.assertAlmostEqual(max(gaps), 0.2 + 2.0 * math.tan(math.radians(75.0)), places=9)
        g = FreeCAD.ParamGet(PARAMS)
        self.assertEqual((g.GetFloat("KitFoldLimit"), g.GetFloat("KitScale"),
                          g.GetString("KitMaterialsFile")), (150.0, 3.0, mats))

    def test_1c_options_from_the_environment_without_dialogs(self):
        """ORIGAMI_NO_DIALOGS (macros, tests): the kit options come from ORIGAMI_KIT_*; a
        fold limit and a scale reach the kit like the dialog's; a fold limit that is not a
        number writes nothing."""
        src = _miura_object(self.doc)
        _select(src)
        out = os.path.join(self.tmp, "env-kit")
        env = {"ORIGAMI_NO_DIALOGS": "1", "ORIGAMI_KIT_DIR": out,
               "ORIGAMI_KIT_MATERIAL": "acrylic", "ORIGAMI_KIT_RHO": "150",
               "ORIGAMI_KIT_FIT": "0", "ORIGAMI_KIT_SCALE": "3"}
        old = {k: os.environ.get(k) for k in env}
        os.environ.update(env)
        try:
            FreeCADGui.runCommand("Origami_ExportKit")
            _settle()
            data = self._check_kit_folder(out, "acrylic", (600.0, 400.0))
            self.assertAlmostEqual(data["summary"]["scale"], 3.0)
            gaps = [g for p in data["parts"] for g in p["gaps_mm"]]
            self.assertAlmostEqual(max(gaps), 0.2 + 3.0 * math.tan(math.radians(75.0)),
                                   places=9)
            bad = os.path.join(self.tmp, "env-bad")
            os.environ.update(ORIGAMI_KIT_DIR=bad, ORIGAMI_KIT_RHO="lots")
            FreeCADGui.runCommand("Origami_ExportKit")
            _settle()
            self.assertFalse(os.path.exists(bad))
        finally:
            for k, v in old.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def test_2_no_selection_is_one_message(self):
        from freecad_origami.gui import fabrication_commands as fc
        FreeCADGui.Selection.clearSelection()
        self.assertFalse(fc.ExportKitCommand().IsActive())
        with self.assertRaises(freecad_origami_error()):
            fc.export_kit_object(None, self.tmp)


def freecad_origami_error():
    from freecad_origami.errors import OrigamiError
    return OrigamiError


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestKitDialogRealInput(_KitCase):
    """The real dialog and message boxes, answered through the X server (xdotool)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="origami-kitgui-x-")
        _, cls.doc = open_workbench_document("OrigamiKitGuiX", 10, build=cls._build)

    @classmethod
    def _build(cls, doc):
        cls.src = _miura_object(doc)
        _pump(5)
        fit_view(doc, isometric=True)             # the whole surface in the screenshots

    @classmethod
    def tearDownClass(cls):
        _forget_kit_params()
        FreeCADGui.Selection.clearSelection()
        close_document(cls.doc)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def _type_into(self, widget, text):
        _click_widget(widget)
        _xdo("key", "ctrl+a")
        _xdo("type", "--delay", 20, text)
        _pump(5)

    def _run_with_input(self, material, width, height, folder, net=False, shot=None,
                        rho=None, scale=None, fit_mm=None):
        """Origami_ExportKit with the real dialog: choose ``material`` with the keyboard in
        the open list, type the sheet size and the folder, tick Net, type the fold limit
        ``rho`` (0: each crease's own), untick Fit and type ``scale`` (or the largest extent
        ``fit_mm``) when given, click OK;
        then click OK on the message box that follows. Returns (dialog values seen,
        [(class, text)])."""
        QtCore, _, QtWidgets = _widgets()
        seen, boxes, state = {}, [], {"busy": False, "dialog": False}

        def fill(dlg):
            combo = dlg.findChild(QtWidgets.QComboBox, "Material")
            names = [combo.itemData(i) for i in range(combo.count())]
            _click_widget(combo)                      # opens the list
            for _ in range(combo.count()):
                _xdo("key", "Up")
            for _ in range(names.index(material)):
                _xdo("key", "Down")
            _xdo("key", "Return")
            _pump(8)
            self._type_into(dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetWidth"), str(width))
            self._type_into(dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetHeight"),
                            str(height))
            net_box = dlg.findChild(QtWidgets.QCheckBox, "Net")
            if net_box.isChecked() != net:
                _click_check(net_box)
            if rho is not None:
                self._type_into(dlg.findChild(QtWidgets.QDoubleSpinBox, "FoldLimit"), str(rho))
            fit_box = dlg.findChild(QtWidgets.QCheckBox, "FitSheet")
            if fit_box.isChecked() != (scale is None and fit_mm is None):
                _click_check(fit_box)
            if fit_mm is not None:
                self._type_into(dlg.findChild(QtWidgets.QDoubleSpinBox, "FitMM"), str(fit_mm))
            if scale is not None:
                self._type_into(dlg.findChild(QtWidgets.QDoubleSpinBox, "Scale"), str(scale))
            self._type_into(dlg.findChild(QtWidgets.QLineEdit, "Folder"), folder)
            seen.update(material=combo.currentData(), net=net_box.isChecked(),
                        width=dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetWidth").value(),
                        height=dlg.findChild(QtWidgets.QDoubleSpinBox, "SheetHeight").value(),
                        folder=dlg.findChild(QtWidgets.QLineEdit, "Folder").text(),
                        rho=dlg.findChild(QtWidgets.QDoubleSpinBox, "FoldLimit").value(),
                        fit=fit_box.isChecked(),
                        scale=dlg.findChild(QtWidgets.QDoubleSpinBox, "Scale").value(),
                        fit_mm=dlg.findChild(QtWidgets.QDoubleSpinBox, "FitMM").value(),
                        scale_enabled=dlg.findChild(QtWidgets.QDoubleSpinBox,
                                                    "Scale").isEnabled(),
                        info=dlg.findChild(QtWidgets.QLabel, "MaterialInfo").text())
            if shot:
                _shot(shot)
            ok = [b for b in dlg.findChildren(QtWidgets.QPushButton)
                  if b.text().replace("&", "") == "OK"]
            _click_widget(ok[0])

        def poll():
            if state["busy"]:
                return
            state["busy"] = True
            try:
                w = QtWidgets.QApplication.activeModalWidget()
                if w is None:
                    return
                if w.objectName() == "OrigamiKitDialog" and not state["dialog"]:
                    state["dialog"] = True
                    fill(w)
                elif isinstance(w, QtWidgets.QMessageBox):
                    boxes.append((w.icon(), w.text()))
                    ok = [b for b in w.findChildren(QtWidgets.QPushButton)]
                    _click_widget(ok[0])
                    _pump(5)
                    if QtWidgets.QApplication.activeModalWidget() is w:
                        w.done(0)                # never leave a modal box open
            except Exception as exc:
                seen["error"] = repr(exc)
                w = QtWidgets.QApplication.activeModalWidget()
                if w is not None:
                    w.done(0)
            finally:
                state["busy"] = False

        timer = QtCore.QTimer()
        timer.setInterval(300)
        timer.timeout.connect(poll)
        timer.start()
        os.environ.pop("ORIGAMI_NO_DIALOGS", None)
        try:
            _select(self.src)
            FreeCADGui.runCommand("Origami_ExportKit")
            _pump(10)
        finally:
            os.environ["ORIGAMI_NO_DIALOGS"] = "1"
            timer.stop()
        self.assertNotIn("error", seen)
        self.assertTrue(state["dialog"], "the kit dialog did not open")
        return seen, boxes

    def test_3_typed_options_write_a_checked_kit(self):
        _, _, QtWidgets = _widgets()
        out = os.path.join(self.tmp, "kit")
        seen, boxes = self._run_with_input("paper", 300, 200, out, net=True,
                                           shot="kit_dialog.png")
        self.assertEqual((seen["material"], seen["width"], seen["height"], seen["net"]),
                         ("paper", 300.0, 200.0, True))
        self.assertEqual(seen["folder"], out)
        self.assertIn("thickness 0.2 mm", seen["info"])
        self.assertEqual(len(boxes), 1, boxes)
        icon, text = boxes[0]
        self.assertEqual(icon, QtWidgets.QMessageBox.Information)
        data = self._check_kit_folder(out, "paper", (300.0, 200.0))
        self.assertIn(f"Wrote {len(data['files'])} files to {out}", text)
        self.assertIn(f"material used {100 * data['summary']['utilisation']:.0f} %", text)
        type(self).kit_folder = out

    def test_4_bad_sheet_is_one_message_and_writes_nothing(self):
        _, _, QtWidgets = _widgets()
        # a new folder: not even created
        out = os.path.join(self.tmp, "tiny")
        seen, boxes = self._run_with_input("cardstock", 12, 12, out)
        self.assertEqual((seen["width"], seen["height"]), (12.0, 12.0))
        self.assertEqual(len(boxes), 1, boxes)
        icon, text = boxes[0]
        self.assertEqual(icon, QtWidgets.QMessageBox.Warning)
        self.assertIn("12 × 12 mm leaves no room", text)
        self.assertNotIn("Traceback", text)
        self.assertFalse(os.path.exists(out))
        # the folder of test_3's kit: left exactly as it was
        folder = getattr(type(self), "kit_folder", None)
        self.assertIsNotNone(folder, "test_3 wrote no kit")
        before = _snapshot(folder)
        seen, boxes = self._run_with_input("cardstock", 14, 400, folder)
        self.assertEqual(len(boxes), 1, boxes)
        self.assertIn("leaves no room", boxes[0][1])
        self.assertEqual(_snapshot(folder), before)

    def test_5_fold_limit_typed_makes_an_acrylic_kit_of_a_flat_folding_design(self):
        """The Miura's creases fold to 180° (its targets): 3 mm acrylic is refused with one
        message naming the fold and the dialog's Fold limit, nothing written; the same
        dialog with 150 typed into Fold limit and 3 into Scale writes the kit, every hinge
        gap one of the offset rule's for 150° (computed here from the rule)."""
        from freecad_origami.fabrication.kit import get_material
        _, _, QtWidgets = _widgets()
        out = os.path.join(self.tmp, "acrylic")
        seen, boxes = self._run_with_input("acrylic", 600, 400, out, rho=0, scale=3)
        self.assertEqual((seen["material"], seen["rho"], seen["fit"], seen["scale"]),
                         ("acrylic", 0.0, False, 3.0))
        self.assertEqual(len(boxes), 1, boxes)
        icon, text = boxes[0]
        self.assertEqual(icon, QtWidgets.QMessageBox.Warning)
        self.assertIn("cannot fold to 180°", text)
        self.assertIn("set the Fold limit below 180°", text)
        self.assertNotIn("Traceback", text)
        self.assertFalse(os.path.exists(out))
        seen, boxes = self._run_with_input("acrylic", 600, 400, out, rho=150, scale=3,
                                           shot="kit_dialog_fold_limit.png")
        self.assertEqual((seen["rho"], seen["fit"], seen["scale"]), (150.0, False, 3.0))
        self.assertEqual(len(boxes), 1, boxes)
        self.assertEqual(boxes[0][0], QtWidgets.QMessageBox.Information)
        data = self._check_kit_folder(out, "acrylic", (600.0, 400.0))
        self.assertAlmostEqual(data["summary"]["scale"], 3.0)
        m = get_material("acrylic")
        t, c = m.thickness, m.hinge_clearance
        allowed = [0.0, c, c + t * math.tan(math.radians(75.0)),
                   c + t * math.tan(math.radians(60.0))]
        gaps = [g for p in data["parts"] for g in p["gaps_mm"]]
        self.assertEqual(len(data["parts"]), 16)
        self.assertTrue(all(min(abs(g - a) for a in allowed) < 1e-9 for g in gaps), gaps)
        self.assertAlmostEqual(max(gaps), allowed[2], places=9)

    def test_6_fit_largest_extent_typed_scales_the_kit_and_is_remembered(self):
        """``--fit MM`` in the dialog: 250 typed into "Fit largest extent" (Fill the sheet
        unticked) writes a kit whose scale makes the flat pattern's longest side 250 mm
        (computed here from the unfolded pattern's points); the next dialog shows 250."""
        from freecad_origami.app.topology import surface_of
        from freecad_origami.fabrication.unfold import unfold
        out = os.path.join(self.tmp, "fit250")
        seen, boxes = self._run_with_input("cardstock", 600, 400, out, fit_mm=250)
        self.assertEqual((seen["fit"], seen["fit_mm"], seen["scale_enabled"]),
                         (False, 250.0, False))
        self.assertEqual(len(boxes), 1, boxes)
        _, _, QtWidgets = _widgets()
        self.assertEqual(boxes[0][0], QtWidgets.QMessageBox.Information, boxes)
        data = self._check_kit_folder(out, "cardstock", (600.0, 400.0))
        P = unfold(surface_of(self.src)).points2d
        extent = float(max(np.ptp(P[:, 0]), np.ptp(P[:, 1])))
        self.assertAlmostEqual(data["summary"]["scale"], 250.0 / extent, places=9)
        self.assertIn(f"scale {250.0 / extent:.4g} mm per model unit", boxes[0][1])
        # remembered: the next dialog opens with 250 (then filling the sheet, as before)
        out2 = os.path.join(self.tmp, "fit-again")
        seen, boxes = self._run_with_input("cardstock", 600, 400, out2)
        self.assertEqual((seen["fit"], seen["fit_mm"]), (True, 250.0))
        self.assertEqual(len(boxes), 1, boxes)


if __name__ == "__main__":
    unittest.main()
