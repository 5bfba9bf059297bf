"""Tier 3: the parametric pattern object in the GUI, driven through the REAL window system.

A click (xdotool) on the Origami toolbar's "New pattern" button opens the kind picker; keys
choose a kind and Return accepts it; the new ``OrigamiPattern`` is selected and the property
editor shows its typed parameters. Rows typed into the property editor (keys, Return)
recompute the pattern and the solved design made from it; the counts are read from the
document. Screenshot: ``pattern_properties.png`` (the pattern with its property editor).
"""
import os
import unittest

import FreeCAD
import FreeCADGui

import test_workflow_gui as _wf
from test_workflow_gui import (XDOTOOL, _click_widget, _property_rows, _pump, _shot,
                               _show_model_panel, _until, _widgets, _xdo, close_document,
                               open_workbench_document)

#: the kind chosen in the picker, and the Rows typed into the property editor
KIND = "miura"
NEW_ROWS = 6


def _edit_property(name, text=None):
    """Double-click property ``name``'s value in the property editor, type ``text`` and
    Return (xdotool); the workflow tests' helper (it uses no test state)."""
    return _wf.TestWorkflow._edit_property(None, name, text)


def _property_values(name):
    """Every value shown in the property editor in a row named ``name``."""
    _, _, QtWidgets = _widgets()
    QtCore, _, _ = _widgets()
    out = []
    for v in FreeCADGui.getMainWindow().findChildren(QtWidgets.QTreeView):
        if not (v.metaObject().className().endswith("PropertyEditor") and v.isVisible()):
            continue
        m = v.model()

        def walk(parent):
            for r in range(m.rowCount(parent)):
                i0 = m.index(r, 0, parent)
                if str(m.data(i0) or "").replace(" ", "") == name:
                    out.append(str(m.data(m.index(r, 1, parent)) or ""))
                walk(i0)
        walk(QtCore.QModelIndex())
    return out


def _widen_docks(width):
    """The tree / property editor dock ``width`` pixels wide (for the picture)."""
    QtCore, _, QtWidgets = _widgets()
    mw = FreeCADGui.getMainWindow()
    docks = [d for d in mw.findChildren(QtWidgets.QDockWidget)
             if d.isVisible() and d.objectName() in ("Combo View", "Model", "Property view")]
    if docks and hasattr(mw, "resizeDocks"):
        mw.resizeDocks(docks, [width] * len(docks), QtCore.Qt.Horizontal)
        _pump(10)


def _toolbar_button(command):
    """The visible tool button of FreeCAD command ``command`` (its action's objectName or
    its menu text)."""
    _, _, QtWidgets = _widgets()
    mw = FreeCADGui.getMainWindow()
    text = FreeCADGui.Command.get(command).getInfo()["menuText"].replace("&", "") \
        if hasattr(FreeCADGui, "Command") and hasattr(FreeCADGui.Command, "get") else None
    for bar in mw.findChildren(QtWidgets.QToolBar):
        for action in bar.actions():
            name = action.objectName()
            label = action.text().replace("&", "")
            if name == command or (text and label == text) or label.startswith("New pattern"):
                w = bar.widgetForAction(action)
                if w is not None and w.isVisible():
                    return w
    return None


class _Picker:
    """Answers the modal kind picker with keys (xdotool) from inside its event loop: a
    timer polls for the dialog, presses Down until the combo box shows ``label``, then
    Return. ``seen`` keeps the items the picker offered."""

    def __init__(self, label):
        QtCore, _, _ = _widgets()
        self.label = label
        self.seen = None
        self.chosen = None
        self.error = None
        self.timer = QtCore.QTimer()
        self.timer.setInterval(100)
        self.timer.timeout.connect(self._tick)
        self.timer.start()

    def _tick(self):
        _, _, QtWidgets = _widgets()
        dlg = QtWidgets.QApplication.activeModalWidget()
        if not isinstance(dlg, QtWidgets.QInputDialog):
            return
        self.timer.stop()
        try:
            combo = dlg.findChild(QtWidgets.QComboBox)
            self.seen = [combo.itemText(i) for i in range(combo.count())]
            combo.setFocus()
            for _ in range(len(self.seen) + 1):
                if combo.currentText() == self.label:
                    break
                _xdo("key", "Down")
                for _ in range(10):
                    QtWidgets.QApplication.processEvents()
            self.chosen = combo.currentText()
            if self.chosen != self.label:
                raise AssertionError(f"the picker shows {self.chosen!r}, wanted {self.label!r}")
            _xdo("key", "Return")
        except Exception as exc:  # noqa: BLE001 - reported by the test, the dialog closed
            self.error = exc
            dlg.reject()


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestPatternGui(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        _, cls.doc = open_workbench_document("OrigamiPatternGui")

    @classmethod
    def tearDownClass(cls):
        close_document(cls.doc)

    def _patterns(self):
        from freecad_origami.app.pattern_object import is_pattern_object
        return [o for o in self.doc.Objects if is_pattern_object(o)]

    def test_1_new_pattern_through_the_toolbar_and_the_picker(self):
        from freecad_origami.core.patterns import PATTERNS
        from freecad_origami.gui.commands.patterns import pattern_choices
        button = _toolbar_button("Origami_NewPattern")
        self.assertIsNotNone(button, "no visible 'New pattern' tool button")
        label = dict(pattern_choices())[KIND]
        picker = _Picker(label)
        _click_widget(button)                        # the picker's loop runs inside
        self.assertTrue(_until(lambda: self._patterns()), "no OrigamiPattern was added")
        picker.timer.stop()
        self.assertIsNone(picker.error)
        # the picker offered every kind, each with its claim
        self.assertEqual(len(picker.seen), len(PATTERNS))
        self.assertEqual(picker.chosen, label)
        (pat,) = self._patterns()
        self.assertEqual(pat.PatternKind, KIND)
        self.assertTrue(pat.isValid(), pat.State)
        # selected: the property editor shows its typed parameters and its claim
        self.assertEqual(FreeCADGui.Selection.getSelection(), [pat])
        _show_model_panel()
        _pump(10)
        rows = _property_rows()
        for name, type_id in (("Rows", "App::PropertyInteger"),
                              ("Columns", "App::PropertyInteger"),
                              ("Angle", "App::PropertyAngle"), ("Fold", "App::PropertyFloat"),
                              ("PatternKind", "App::PropertyEnumeration")):
            self.assertEqual(pat.getTypeIdOfProperty(name), type_id, name)
            self.assertIn(name, rows)
        self.assertEqual(rows["Rows"].strip(), str(pat.Rows))
        self.assertEqual(rows["PatternKind"].strip(), KIND)
        self.assertEqual(rows["DegreesOfFreedom"].strip(), "1")
        # "Claim" names the group and the property: the property's row carries the text
        self.assertTrue(any("rigid-foldable (1 DOF)" in text
                            for text in _property_values("Claim")), _property_values("Claim"))
        type(self).pattern = pat

    def test_2_rows_typed_in_the_property_editor_recompute_pattern_and_design(self):
        from freecad_origami.app import api
        from freecad_origami.app.design_object import surface_from_design
        from freecad_origami.core.rigidity import first_order_analysis
        pat = getattr(type(self), "pattern", None) or api.make_pattern(self.doc, KIND)
        rows0, cols = pat.Rows, pat.Columns
        self.assertNotEqual(rows0, NEW_ROWS)
        pat.Fold = 0.4                       # a folded Miura-ori: its design is solvable
        self.doc.recompute()
        design = api.make_design(self.doc, pat)
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        self.assertEqual(len(design.Vertices), (rows0 + 1) * (cols + 1))
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(pat)
        _pump(10)
        self.assertTrue(_edit_property("Rows", str(NEW_ROWS)), "Rows row not edited")
        self.assertTrue(_until(lambda: pat.Rows == NEW_ROWS), f"Rows is {pat.Rows}")
        if "Touched" in pat.State or "Touched" in design.State:
            _xdo("key", "ctrl+r")            # Std_Refresh, the recompute shortcut
            _pump(20)
        self.assertTrue(_until(lambda: "Touched" not in pat.State
                               and "Touched" not in design.State), (pat.State, design.State))
        self.assertTrue(pat.isValid() and design.isValid(), design.Status)
        n_v, n_p = (NEW_ROWS + 1) * (cols + 1), NEW_ROWS * cols
        self.assertEqual((pat.NumVertices, pat.NumPanels), (n_v, n_p))
        self.assertEqual(len(pat.Shape.Faces), n_p)
        self.assertEqual((len(design.Vertices), len(design.PanelSizes)), (n_v, n_p))
        self.assertEqual(len(design.Shape.Faces), n_p)
        self.assertTrue(design.Status.startswith("solved after its pattern changed"),
                        design.Status)
        self.assertLessEqual(design.Residual, 1e-10)
        # independently: the new design still folds with one degree of freedom
        self.assertEqual(first_order_analysis(surface_from_design(design)).first_order_modes, 1)
        # the property editor shows the new value; the picture: pattern and its properties
        design.ViewObject.Visibility = False
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(pat)
        view = FreeCADGui.getDocument(self.doc.Name).ActiveView
        view.viewIsometric()
        view.fitAll()
        _pump(20)
        rows = _property_rows()
        self.assertEqual(rows["Rows"].strip(), str(NEW_ROWS))
        _widen_docks(560)                    # the claim's sentence readable in the picture
        _edit_property("Rows")               # in sight for the picture
        _pump(10)
        path = _shot("pattern_properties.png")
        self.assertGreater(os.path.getsize(path), 10000)


if __name__ == "__main__":
    unittest.main()
