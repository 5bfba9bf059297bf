"""Tier 2: bad values given to the ``freecad_origami.app`` API and typed into properties.

Table-driven: each row calls one API function with one bad argument (NaN, inf, negative,
zero, the wrong type, a value outside the motion) and expects a clear
:class:`~freecad_origami.errors.OrigamiError` naming the argument, with the document exactly
as it was (same objects, nothing touched). A second table sets bad property values the way
the property editor does: the value is refused (put back) with one line, the object stays
valid. Run with ``ORIGAMI_APP_TESTS=test_bad_values_app tests/app/run.sh``.
"""
import math
import os
import shutil
import subprocess
import tempfile
import textwrap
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
        ("make_thick_panels", {"rho_max": 200.0}, "rho_max must be in [0°, 180°)"),
        ("make_thick_panels", {"rho_max": -5.0}, "got -5°"),
        ("make_thick_panels", {"hinge_size": -1.0}, "hinge_size must be >= 0 mm (0: automatic)"),
        ("make_thick_panels", {"rho_max": NAN}, "rho_max must be finite"),
        ("make_thick_panels", {"method": "round"}, "unknown thick-panel method"),
        ("make_crease_pattern", {"tab_width": NAN}, "tab_width must be finite"),
        ("make_crease_pattern", {"tab_width": -2.0}, "tab_width must be >= 0"),
        ("make_crease_pattern", {"tab_width": [1]}, "tab_width must be a number"),
        ("make_crease_pattern", {"mode": "flat"}, "unknown crease-pattern mode"),
        ("make_fold_state", {"fold_angle": NAN}, "fold_angle must be finite"),
        ("make_fold_state", {"fold_angle": -INF}, "fold_angle must be finite"),
        ("make_fold_state", {"fold_angle": "90"}, "fold_angle must be a number"),
        ("make_fold_state", {"fold_angle": 120.0}, "must be in the motion"),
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
        for bad, words in ((NAN, "finite"), (120.0, "must be in the motion"),
                           (fs.MaxAngle.Value + 30.0, "must be in the motion")):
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
            (thick, "Thickness", NAN, "Thickness must be finite, got nan"),
            (thick, "RhoMax", 180.0, "RhoMax must be in [0°, 180°)"),
            (self.design, "Rate", -1.0, "Rate must be > 0 (the reference fold rate c), got -1"),
            (self.design, "Rate", 0.0, "must be > 0"),
            (self.design, "Rate", NAN, "Rate must be finite"),
        ]
        for obj, prop, bad, words in rows:
            with self.subTest(prop=prop, bad=bad):
                self.assertRefused(obj, prop, bad, words)
        self.assertTrue(math.isfinite(thick.Volume.Value) and thick.Volume.Value > 0)

    def assertRefused(self, obj, prop, bad, words, recompute=True):
        """``obj.prop = bad`` as the property editor does it: put back to the last good
        value, the refusal holds ``words``; the object then recomputes valid."""
        good = getattr(obj, prop)
        good = getattr(good, "Value", good)
        obj.Proxy.__dict__.pop("last_refusal", None)
        setattr(obj, prop, bad)
        now = getattr(obj, prop)
        self.assertEqual(getattr(now, "Value", now), good)
        self.assertIn(words, obj.Proxy.__dict__.get("last_refusal", ""))
        self.assertIn(f"; {prop} stays", obj.Proxy.last_refusal)
        if recompute:
            self.doc.recompute()
            self.assertTrue(obj.isValid(), obj.State)

    def test_every_property_domain_refuses_naming_property_and_value(self):
        """One row per numeric input property with a domain: a value outside it (negative,
        zero where it must be positive, NaN, past the maximum) is refused at once, the
        message names the property AND the value, the last good value stays and the object
        recomputes valid. A negative length is not turned into 0 in silence."""
        from freecad_origami.app.feature import LENGTH
        thick = api.make_thick_panels(self.design, thickness=1.0, rho_max=150.0)
        cp = api.make_crease_pattern(self.design, mode="net", tabs=True)
        pattern = api.make_pattern(self.doc, "miura", rows=2, columns=2)
        rows = [
            (thick, "Thickness", -1.0, "Thickness must be > 0 mm, got -1 mm"),
            (thick, "Thickness", INF, "Thickness must be finite"),
            (thick, "Kerf", -1.0, "Kerf must be >= 0 mm, got -1 mm"),
            (thick, "Kerf", NAN, "Kerf must be finite, got nan"),
            (thick, "HingeGap", -0.5, "HingeGap must be >= 0 mm, got -0.5 mm"),
            (thick, "HingeSize", -2.0, "HingeSize must be >= 0 mm (0: automatic), got -2 mm"),
            (thick, "RhoMax", -5.0, "RhoMax must be in [0°, 180°) (0: the design's fold "
                                    "range), got -5°"),
            (thick, "RhoMax", 200.0, "got 200°"),
            (cp, "TabWidth", -2.0, "TabWidth must be >= 0 mm (0: automatic), got -2 mm"),
            (cp, "TabWidth", NAN, "TabWidth must be finite"),
            (pattern, "Scale", -1.0, "Scale must be > 0, got -1 mm"),
            (self.design, "Rate", 0.0, "Rate must be > 0 (the reference fold rate c), got 0"),
        ]
        for obj, prop, bad, words in rows:
            with self.subTest(prop=prop, bad=bad):
                self.assertRefused(obj, prop, bad, words)
        # the input lengths keep their sign (App::PropertyLength would clamp -1 to 0)
        for obj, prop in ((thick, "Thickness"), (thick, "Kerf"), (thick, "HingeGap"),
                          (thick, "HingeSize"), (cp, "TabWidth"), (pattern, "Scale")):
            self.assertEqual(obj.getTypeIdOfProperty(prop), LENGTH, prop)

    def test_fit_domains(self):
        """The fit's Tolerance and MaxSeconds: refused outside their domains (the fit object
        itself, without a fit: its Target is left empty)."""
        from freecad_origami.app.fit_object import OrigamiFit
        obj = self.doc.addObject("Part::FeaturePython", "BadFit")
        try:
            OrigamiFit(obj)
            for prop, bad, words in (("Tolerance", -0.1, "Tolerance must be >= 0 mm "
                                      "(0: automatic), got -0.1 mm"),
                                     ("MaxSeconds", 0.0, "MaxSeconds must be > 0 s, got 0 s"),
                                     ("MaxSeconds", NAN, "MaxSeconds must be finite")):
                with self.subTest(prop=prop, bad=bad):
                    self.assertRefused(obj, prop, bad, words, recompute=False)
            self.assertIn("0 = auto", obj.getDocumentationOfProperty("Tolerance"))
        finally:
            self.doc.removeObject(obj.Name)


class TestRefusalPrintedOnce(unittest.TestCase):
    """The property editor commits a typed value twice (on the change and on Return): the
    refusal is one line, not two; a later refusal after an accepted value is printed again.
    Run in a fresh freecadcmd, whose output is the report (one stream, in order)."""

    SCRIPT = textwrap.dedent("""
        import sys
        sys.path.insert(0, {root!r})
        import FreeCAD
        from freecad_origami.app import api
        doc = FreeCAD.newDocument("Once")
        design = api.make_design(doc, "miura-folded")
        thick = api.make_thick_panels(design, thickness=1.0, rho_max=150.0)
        print("BEGIN", flush=True)
        thick.Thickness = -1.0
        thick.Thickness = -1.0      # the editor's second commit of the same text
        print("MIDDLE", flush=True)
        thick.Thickness = 2.0       # accepted
        thick.Thickness = -1.0      # news again
        print("END", thick.Thickness.Value, flush=True)
        import os
        os._exit(0)
    """)

    def test_refusal_printed_once(self):
        import freecad_origami
        exe = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
        tmp = tempfile.mkdtemp(prefix="origami-once-")
        try:
            script = os.path.join(tmp, "once.py")
            with open(script, "w") as fh:
                fh.write(self.SCRIPT.format(root=os.path.dirname(os.path.dirname(
                    os.path.abspath(freecad_origami.__file__)))))
            res = subprocess.run([exe, script], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, timeout=300, cwd=tmp)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        out = res.stdout
        self.assertIn("END 2.0", out, out[-2000:])
        first = out.split("BEGIN", 1)[1].split("MIDDLE", 1)[0]
        second = out.split("MIDDLE", 1)[1].split("END", 1)[0]
        line = "Thickness must be > 0 mm, got -1 mm"
        self.assertEqual(first.count(line), 1, first)
        self.assertEqual(second.count(line), 1, second)
        self.assertIn("Thickness stays 1.00 mm", first)
        self.assertIn("Thickness stays 2.00 mm", second)
        self.assertNotIn("Traceback", out)


if __name__ == "__main__":
    unittest.main()
