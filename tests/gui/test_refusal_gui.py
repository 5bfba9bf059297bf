"""Tier 3: a bad value typed into the property editor, through the REAL window system.

xdotool double-clicks the value of a property in the property editor, types a bad value and
presses Return, as a user does. The value is refused: the property keeps its last good
value, the object stays valid, and the report view holds exactly ONE line saying so, which
names the property and the value typed (the editor commits a typed value more than once:
on the change and again on Return).
"""
import os
import unittest

import FreeCAD
import FreeCADGui

from test_workflow_gui import (XDOTOOL, _pump, _until, _widgets, close_document,
                               open_workbench_document)
import test_workflow_gui as _wf
from freecad_origami.gui import refusal_lines


def _wait_ms(ms):
    """Let the event loop run for about ``ms`` milliseconds."""
    import time
    end = time.monotonic() + ms / 1000.0
    while time.monotonic() < end:
        _pump(1)


def report_text():
    """The report view's text (its QTextEdit; '' when FreeCAD has none)."""
    _, _, QtWidgets = _widgets()
    mw = FreeCADGui.getMainWindow()
    edits = [w for w in mw.findChildren(QtWidgets.QTextEdit)
             if w.metaObject().className().endswith("ReportOutput")]
    return edits[0].toPlainText() if edits else ""


@unittest.skipUnless(XDOTOOL and os.environ.get("DISPLAY"), "xdotool or DISPLAY missing")
class TestRefusedValues(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        _, cls.doc = open_workbench_document("OrigamiRefusal", build=cls._build)

    @classmethod
    def _build(cls, doc):
        from freecad_origami.app import api
        cls.design = api.make_design(doc, "miura-folded")
        cls.thick = api.make_thick_panels(cls.design, thickness=1.5, rho_max=150.0)
        cls.pattern = api.make_pattern(doc, "miura", rows=4, columns=4)
        doc.recompute()

    @classmethod
    def tearDownClass(cls):
        close_document(cls.doc)

    def _type_into(self, obj, prop, text, refused=True):
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        _pump(10)
        before = report_text()
        obj.Proxy.__dict__.pop("last_refusal", None)
        self.assertTrue(_wf.TestWorkflow._edit_property(None, prop, text),
                        f"{prop} row not found in the property editor")
        if refused:
            self.assertTrue(_until(lambda: obj.Proxy.__dict__.get("last_refusal")),
                            f"{prop} {text} was not refused")
        # the editor closes (focus elsewhere): a pending commit would print again; the line
        # comes once the commits have stopped for refusal_lines.QUIET_MS
        FreeCADGui.Selection.clearSelection()
        if refused:
            _until(lambda: f"; {prop} stays" in report_text()[len(before):])
        _wait_ms(3 * refusal_lines.QUIET_MS)   # long enough for a second line to show
        new = report_text()[len(before):]
        return [line for line in new.splitlines() if f"; {prop} stays" in line]

    def test_0_rows_zero_on_a_pattern_refused_once(self):
        """The integer editor commits 0 on the key and again on Return: one line."""
        lines = self._type_into(self.pattern, "Rows", "0")
        self.assertEqual(len(lines), 1, lines)
        self.assertIn("Rows must be an integer in [1, 200], got 0; Rows stays 4", lines[0])
        self.assertEqual(self.pattern.Rows, 4)
        self.doc.recompute()
        self.assertTrue(self.pattern.isValid(), self.pattern.State)
        self.assertEqual(self.pattern.NumPanels, 16)

    def test_1_negative_thickness_refused_once_naming_the_value(self):
        vol = self.thick.Volume.Value
        lines = self._type_into(self.thick, "Thickness", "-1")
        self.assertEqual(len(lines), 1, lines)
        self.assertIn("Thickness must be > 0 mm, got -1", lines[0])
        self.assertIn("Thickness stays 1.50 mm", lines[0])
        self.assertAlmostEqual(self.thick.Thickness.Value, 1.5)
        self.doc.recompute()
        self.assertTrue(self.thick.isValid(), self.thick.State)
        self.assertAlmostEqual(self.thick.Volume.Value, vol, places=9)

    def test_2_zero_thickness_refused_once(self):
        lines = self._type_into(self.thick, "Thickness", "0")
        self.assertEqual(len(lines), 1, lines)
        self.assertIn("Thickness must be > 0 mm, got 0 mm", lines[0])
        self.assertAlmostEqual(self.thick.Thickness.Value, 1.5)

    def test_3_negative_kerf_refused_once(self):
        lines = self._type_into(self.thick, "Kerf", "-0.5")
        self.assertEqual(len(lines), 1, lines)
        self.assertIn("Kerf must be >= 0 mm, got -0.5", lines[0])
        self.assertEqual(self.thick.Kerf.Value, 0.0)
        self.assertTrue(self.thick.isValid(), self.thick.State)

    def test_4_hinge_gap_wider_than_a_panel_refused_once(self):
        """HingeGap 500 mm on sub-millimetre panels: one line naming HingeGap and the largest
        gap these panels allow, not a failed recompute listing every empty panel."""
        # with its unit: the editor shows the gap in µm, where a bare 500 is 0.5 mm. The
        # quantity editor commits as it is typed ("500" = 0.5 mm is accepted, "500 m" is
        # refused too): ONE line, for the value typed in the end (two before, "got
        # 500000 mm" first)
        lines = self._type_into(self.thick, "HingeGap", "500 mm")
        self.assertEqual(len(lines), 1, lines)
        self.assertIn("HingeGap must be below 0.866 mm (the narrowest panel", lines[0])
        self.assertIn("got 500 mm", lines[0])
        self.assertNotIn("half-spaces", "".join(lines))
        self.assertLess(self.thick.HingeGap.Value, 0.866)
        self.doc.recompute()
        self.assertTrue(self.thick.isValid(), self.thick.State)


    def test_5_a_refusal_on_the_way_to_a_good_value_is_not_shown(self):
        """Typing "0.6 mm" into HingeGap (shown in µm) commits "0.6 m" on the way (600 mm,
        refused) and then 0.6 mm, which is accepted: nothing to report (before, the line of
        600 mm). (Were the gap shown in mm, "0.6" would already be 0.6 mm and FreeCAD would
        commit nothing for the unchanged "0.6 mm": the 600 mm line would stand.)"""
        self.thick.HingeGap = 0.075
        self.doc.recompute()
        lines = self._type_into(self.thick, "HingeGap", "0.6 mm", refused=False)
        self.assertEqual(lines, [])
        self.assertAlmostEqual(self.thick.HingeGap.Value, 0.6)
        self.doc.recompute()
        self.assertTrue(self.thick.isValid(), self.thick.State)


if __name__ == "__main__":
    unittest.main()
