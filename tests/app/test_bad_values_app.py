"""Tier 2: bad values given to the ``freecad_origami.app`` API and typed into properties.

Table-driven: each row calls one API function with one bad argument (NaN, inf, negative,
zero, the wrong type, a value outside the motion) and expects a clear
:class:`~freecad_origami.errors.OrigamiError` naming the argument, with the document exactly
as it was (same objects, nothing touched). A second table sets bad property values the way
the property editor does: the value is refused (put back) with one line, the object stays
valid. Run with ``ORIGAMI_APP_TESTS=test_bad_values_app tests/app/run.sh``.
"""
import math
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD: these tests need freecadcmd
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

from freecad_origami.app import api
from freecad_origami.errors import OrigamiError

NAN, INF = float("nan"), float("inf")


def _snapshot(doc):
    return [(o.Name, tuple(o.State), o.Label) for o in doc.Objects]


class TestBadApiValues(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.doc = FreeCAD.newDocument("OrigamiBadValues")
        cls.design = api.make_design(cls.doc, "miura-folded")
        cls.surface = cls.design.Base
        cls.doc.recompute()

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)

    # (function, positional args builder, keyword arguments, words the message must hold)
    ROWS = [
        ("make_thick_panels", {"thickness": 0.0}, "thickness must be > 0"),
        ("make_thick_panels", {"thickness": -1.0}, "thickness must be > 0"),
        ("make_thick_panels", {"thickness": NAN}, "thickness must be finite"),
        ("make_thick_panels", {"thickness": INF}, "thickness must be finite"),
        ("make_thick_panels", {"thickness": "2"}, "thickness must be a number"),
        ("make_thick_panels", {"kerf": -1.0}, "kerf must be >= 0"),
        ("make_thick_panels", {"kerf": NAN}, "kerf must be finite"),
        ("make_thick_panels", {"hinge_gap": -0.5}, "hinge_gap must be >= 0"),
        ("make_thick_panels", {"hinge_size": INF}, "hinge_size must be finite"),
        ("make_thick_panels", {"rho_max": 200.0}, "rho_max must be < 180"),
        ("make_thick_panels", {"rho_max": -5.0}, "rho_max must be >= 0"),
        ("make_thick_panels", {"rho_max": NAN}, "rho_max must be finite"),
        ("make_thick_panels", {"method": "round"}, "unknown thick-panel method"),
        ("make_crease_pattern", {"tab_width": NAN}, "tab_width must be finite"),
        ("make_crease_pattern", {"tab_width": -2.0}, "tab_width must be >= 0"),
        ("make_crease_pattern", {"tab_width": [1]}, "tab_width must be a number"),
        ("make_crease_pattern", {"mode": "flat"}, "unknown crease-pattern mode"),
        ("make_fold_state", {"fold_angle": NAN}, "fold_angle must be finite"),
        ("make_fold_state", {"fold_angle": -INF}, "fold_angle must be finite"),
        ("make_fold_state", {"fold_angle": "90"}, "fold_angle must be a number"),
        ("make_fold_state", {"fold_angle": 120.0}, "outside the motion"),
    ]

    def test_bad_arguments_raise_and_leave_the_document_unchanged(self):
        for fn, kw, words in self.ROWS:
            with self.subTest(fn=fn, kw=kw):
                before = _snapshot(self.doc)
                with self.assertRaises(OrigamiError) as ctx:
                    getattr(api, fn)(self.design, **kw)
                self.assertIn(words, str(ctx.exception))
                self.assertEqual(_snapshot(self.doc), before)

    def test_bad_sources(self):
        for source, words in ((42, "cannot make a surface from a int"),
                              ("no-such-example", "neither an existing file nor an example"),
                              (None, "cannot make a surface from a NoneType")):
            with self.subTest(source=source):
                before = _snapshot(self.doc)
                with self.assertRaises(OrigamiError) as ctx:
                    api.make_design(self.doc, source)
                self.assertIn(words, str(ctx.exception))
                self.assertEqual(_snapshot(self.doc), before)

    def test_nan_fold_angle_property_is_refused_without_traceback(self):
        fs = api.make_fold_state(self.design)
        a0 = fs.FoldAngle.Value
        for bad, words in ((NAN, "finite"), (120.0, "outside the motion"),
                           (fs.MaxAngle.Value + 30.0, "outside the motion")):
            with self.subTest(bad=bad):
                fs.FoldAngle = bad
                self.assertEqual(fs.FoldAngle.Value, a0)
                self.assertIn(words, fs.Proxy.last_refusal)
                self.doc.recompute()
                self.assertTrue(fs.isValid(), fs.State)
        # the sign convention is named when the sign is the likely mistake
        fs.FoldAngle = 120.0
        self.assertIn("mountain", fs.Proxy.last_refusal)

    def test_bad_property_values_are_refused(self):
        thick = api.make_thick_panels(self.design, thickness=1.0, rho_max=150.0)
        rows = [
            (thick, "Thickness", 0.0, "Thickness must be > 0 mm"),
            (thick, "Thickness", NAN, "Thickness must be a finite length"),
            (thick, "RhoMax", 180.0, "RhoMax must be in [0°, 180°)"),
            (self.design, "Rate", -1.0, "Rate (the reference fold rate c) must be > 0"),
            (self.design, "Rate", 0.0, "must be > 0"),
            (self.design, "Rate", NAN, "must be > 0"),
        ]
        for obj, prop, bad, words in rows:
            with self.subTest(prop=prop, bad=bad):
                good = getattr(obj, prop)
                good = getattr(good, "Value", good)
                setattr(obj, prop, bad)
                now = getattr(obj, prop)
                self.assertEqual(getattr(now, "Value", now), good)
                self.assertIn(words, obj.Proxy.last_refusal)
                self.doc.recompute()
                self.assertTrue(obj.isValid(), obj.State)
        self.assertTrue(math.isfinite(thick.Volume.Value) and thick.Volume.Value > 0)


if __name__ == "__main__":
    unittest.main()
