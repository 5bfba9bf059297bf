"""Tier 3: what a first user found in the FreeCAD GUI (session 7), through real input.

* A failed recompute started from the GUI (Ctrl+R typed into the main window, the Refresh
  command) shows ONE line in the report view, ``Origami: <message>``, and no Python
  traceback; the object's Status keeps the reason. (A headless ``doc.recompute()`` was
  already quiet; the GUI printed the traceback because PySide's import hook ran between
  the raise and FreeCAD's printing.)
* New example, answered with Return in its real dialog, leaves the new surface selected,
  so Solve design is active at once; the design of that flat Miura-ori is made
  developable and flat-foldable, as the CLI's ``design --from`` makes it.
"""
import os
import unittest

import FreeCAD
import FreeCADGui

from test_refusal_gui import report_text
from test_workflow_gui import (XDOTOOL, _pump, _until, _widgets, _xdo, close_document,
                               open_workbench_document)


def _action(name):
    """The main window's QAction of command ``name`` (None when there is none)."""
    _, _, QtWidgets = _widgets()
    QAction = getattr(QtWidgets, "QAction", None) or _widgets()[1].QAction
    for a in FreeCADGui.getMainWindow().findChildren(QAction):
        if a.objectName() == name:
            return a
    return None


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestFirstUser(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.mw, cls.doc = open_workbench_document("OrigamiFirstUser")

    @classmethod
    def tearDownClass(cls):
        close_document(cls.doc)

    def test_0_failed_recompute_from_the_gui_prints_one_line_no_traceback(self):
        from freecad_origami.app import api
        from freecad_origami.core.examples_basic import miura_ori
        src = api.make_surface(self.doc, miura_ori(4, 4, a=20, b=20, fold=0.5))
        thick = api.make_thick_panels(src, thickness=2.0, rho_max=120.0)
        self.assertTrue(thick.isValid())
        _pump(10)
        before = report_text()
        # RhoMax 0: the Miura's fold range reaches 180 deg, so the recompute must fail
        thick.RhoMax = 0.0
        self.assertIn("Touched", thick.State)
        refresh = _action("Std_Refresh")
        self.assertIsNotNone(refresh, "no Std_Refresh action")
        keys = [k.toString() for k in refresh.shortcuts()]
        self.assertTrue(keys, "Std_Refresh has no shortcut")
        # the action is enabled by FreeCAD's timer once the document is touched
        self.assertTrue(_until(refresh.isEnabled, 200), "Refresh stays disabled")
        _xdo("windowactivate", "--sync", int(self.mw.winId()))
        _pump(10)
        *mods, key = keys[0].split("+")             # "F5" (0.20.2), "Ctrl+R"
        _xdo("key", "+".join([m.lower() for m in mods] + [key.lower() if len(key) == 1
                                                          else key]))  # typed
        self.assertTrue(_until(lambda: "Invalid" in thick.State, 300),
                        f"{keys} did not recompute ({thick.State}, focus "
                        f"{_widgets()[2].QApplication.focusWidget()})")
        thick.touch()
        FreeCADGui.runCommand("Std_Refresh")        # the toolbar's Refresh
        _pump(20)
        new = report_text()[len(before):]
        self.assertNotIn("Traceback", new)
        self.assertNotIn("feature.py", new)
        # (the report view may put the time before each line)
        lines = [l for l in new.splitlines() if "Origami: OrigamiThickPanels" in l]
        self.assertEqual(len(lines), 2, new[-3000:])     # one line per recompute
        self.assertIn("set RhoMax below 180 deg", lines[0])
        self.assertIn("set RhoMax below 180 deg", thick.Status)
        # the limit is back: a genuine bug still gets its traceback
        import sys
        self.assertNotEqual(getattr(sys, "tracebacklimit", None), 0)
        thick.RhoMax = 120.0
        self.doc.recompute()
        self.assertTrue(thick.isValid(), thick.State)

    def test_1_new_example_leaves_it_selected_and_solve_active(self):
        _, _, QtWidgets = _widgets()
        QtCore = _widgets()[0]
        FreeCADGui.Selection.clearSelection()
        n = len(self.doc.Objects)
        seen = {}

        def answer():
            dlg = QtWidgets.QApplication.activeModalWidget()
            seen["dialog"] = type(dlg).__name__ if dlg is not None else None
            if dlg is None:
                return
            _xdo("windowactivate", "--sync", int(dlg.winId()))
            _xdo("key", "Return")                   # the first item: the flat Miura-ori
            QtCore.QTimer.singleShot(3000, lambda: dlg.isVisible() and dlg.reject())

        QtCore.QTimer.singleShot(500, answer)
        FreeCADGui.runCommand("Origami_NewExample")
        _pump(20)
        self.assertEqual(seen.get("dialog"), "QInputDialog", seen)
        self.assertEqual(len(self.doc.Objects), n + 1, "no example was added")
        new = self.doc.Objects[-1]
        self.assertTrue(new.Label.startswith("Miura"), new.Label)
        self.assertEqual([o.Name for o in FreeCADGui.Selection.getSelection()], [new.Name])
        solve = _action("Origami_Solve")
        self.assertIsNotNone(solve, "no Origami_Solve action")
        self.assertTrue(_until(solve.isEnabled, 200), "Solve design stays greyed out")
        solve.trigger()
        _pump(20)
        design = self.doc.Objects[-1]
        self.assertEqual(getattr(design.Proxy, "Type", None), "OrigamiDesign")
        self.assertTrue(str(design.Status).startswith("solved"), design.Status)
        self.assertTrue(design.Developability)
        self.assertTrue(design.FlatFoldability)
        self.assertEqual([o.Name for o in FreeCADGui.Selection.getSelection()], [design.Name])


if __name__ == "__main__":
    unittest.main()
