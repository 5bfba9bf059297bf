"""Tier 2: ``app.api.export_kit`` on document objects (a solved design, a fold state),
inside FreeCAD without a GUI (0.20 here; the freecad1 tier runs this folder in 1.0).

Run with ``ORIGAMI_APP_TESTS=test_kit_app tests/app/run.sh``.
"""
import json
import math
import os
import shutil
import tempfile
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD: these tests need freecadcmd
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

import numpy as np

from freecad_origami.app import api
from freecad_origami.app.topology import surface_of
from freecad_origami.errors import OrigamiError
from freecad_origami.io.check import check
from freecad_origami.io.kit import kit_files


class TestExportKit(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.doc = FreeCAD.newDocument("OrigamiKitApp")
        cls.design = api.make_design(cls.doc, "miura")
        cls.doc.recompute()

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-kitapp-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_design_to_kit(self):
        import ezdxf
        out = os.path.join(self.tmp, "kit")
        kit = api.export_kit(self.design, out, material="cardstock", sheet=(300, 200),
                             fit_sheet=True)
        names = kit_files(kit)
        self.assertEqual(sorted(os.listdir(out)), sorted(names))
        self.assertEqual(len(names), 2 * 2 * len(kit.sheets) + 3)   # front+back, DXF+SVG
        # the kit is of the design's own surface: one panel per panel, every panel labelled
        surface = surface_of(self.design)
        self.assertEqual(sum(len(p.panels) for p in kit.parts), surface.n_panels)
        self.assertEqual(sorted(f for p in kit.parts for f in p.panels),
                         list(range(surface.n_panels)))
        for n in names:
            path = os.path.join(out, n)
            if n.endswith((".dxf", ".svg")):
                rep = check(path)
                self.assertTrue(rep.ok, (n, rep.text()))
            if n.endswith("-front.dxf"):
                msp = ezdxf.readfile(path).modelspace()
                loops = [e for e in msp if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "CUT"]
                self.assertGreaterEqual(len(loops), 1)
                P = np.array([(p[0], p[1]) for e in loops for p in e.get_points("xy")])
                self.assertTrue((P >= 0).all() and (P[:, 0] <= 300).all()
                                and (P[:, 1] <= 200).all())
        data = json.load(open(os.path.join(out, "kit.json")))
        self.assertEqual(data["summary"]["sheet_mm"], [300.0, 200.0])
        self.assertEqual(data["summary"]["material"], "cardstock")
        self.assertAlmostEqual(data["summary"]["utilisation"], kit.utilisation)

    def test_fold_state_and_bad_sheet(self):
        state = api.make_fold_state(self.design, fold_angle=-90)
        self.doc.recompute()
        out = os.path.join(self.tmp, "state")
        kit = api.export_kit(state, out, material="paper", sheet=(400, 300), fit_sheet=True)
        self.assertEqual(len(os.listdir(out)), len(kit_files(kit)))
        # a sheet with no room inside its border: one clear error, nothing written
        bad = os.path.join(self.tmp, "bad")
        with self.assertRaises(OrigamiError) as cm:
            api.export_kit(self.design, bad, material="cardstock", sheet=(10, 10))
        self.assertIn("10 × 10 mm", str(cm.exception))
        self.assertFalse(os.path.exists(bad))
        before = {f: open(os.path.join(out, f), "rb").read() for f in os.listdir(out)}
        with self.assertRaises(OrigamiError):
            api.export_kit(self.design, out, material="nonsense", sheet=(400, 300))
        self.assertEqual({f: open(os.path.join(out, f), "rb").read()
                          for f in os.listdir(out)}, before)

    def miura(self):
        """A folded Miura-ori surface object of 20 mm panels whose creases' targets are
        ±180° (flat-folded)."""
        from freecad_origami.app.surface_object import make_surface_object
        from freecad_origami.core.examples_basic import miura_ori
        if getattr(self, "_miura", None) is None:
            self._miura = make_surface_object(
                self.doc, miura_ori(4, 4, a=20.0, b=20.0, fold=0.5, name="Miura folded"),
                name="MiuraSurface")
        return self._miura

    def test_a_smaller_kit_removes_the_earlier_sheets_and_says_so(self):
        """``export_kit`` forwards what ``write_kit`` reports: the files written and the
        sheet files of the earlier, bigger kit in the folder that it removed."""
        out = os.path.join(self.tmp, "kit")
        big = api.export_kit(self.miura(), out, material="plywood", sheet=(120, 120),
                             scale=2.0, rho=150.0)
        n = len(big.sheets)
        self.assertGreater(n, 1)
        self.assertEqual(big.removed, [])
        self.assertEqual(sorted(big.files), sorted(os.listdir(out)))
        small = api.export_kit(self.miura(), out, material="plywood", sheet=(600, 400),
                               scale=2.0, rho=150.0)
        self.assertEqual(len(small.sheets), 1)
        gone = sorted(f"sheet-{i}-front.{ext}" for i in range(2, n + 1) for ext in ("dxf", "svg"))
        self.assertEqual(sorted(small.removed), gone)
        self.assertEqual(sorted(os.listdir(out)), sorted(small.files))
        self.assertFalse(set(gone) & set(os.listdir(out)))
        # the folder's kit.json is the new kit's
        data = json.load(open(os.path.join(out, "kit.json")))
        self.assertEqual(data["summary"]["sheets"], 1)

    def test_fold_limit_reaches_the_hinge_gaps(self):
        """``rho`` (the dialog's Fold limit, ``--rho-max``): an acrylic kit of a design whose
        creases fold to 180° is refused with the fold named; at 150° every panel side is
        pulled back by one of the offset rule's gaps for 150° (computed here from the
        rule: t·tan(ρ/2) with material on both sides, t·tan(ρ − 90°) on one, 0 on none, plus
        the hinge clearance; 0 on the border)."""
        from freecad_origami.errors import FoldRangeError
        from freecad_origami.fabrication.kit import get_material
        bad = os.path.join(self.tmp, "refused")
        with self.assertRaises(FoldRangeError) as cm:
            api.export_kit(self.miura(), bad, material="acrylic", sheet=(600, 400), scale=3.0)
        self.assertIn("cannot fold to 180", str(cm.exception))
        self.assertFalse(os.path.exists(bad))
        out = os.path.join(self.tmp, "acrylic")
        kit = api.export_kit(self.miura(), out, material="acrylic", sheet=(600, 400),
                             scale=3.0, rho=150.0)
        m = get_material("acrylic")
        t, c = m.thickness, m.hinge_clearance
        allowed = [0.0, c, c + t * math.tan(math.radians(75.0)),
                   c + t * math.tan(math.radians(60.0))]
        gaps = [g for p in kit.parts for g in p.gaps]
        self.assertTrue(all(min(abs(g - a) for a in allowed) < 1e-9 for g in gaps), gaps)
        self.assertGreater(max(gaps), c + 5.0)


if __name__ == "__main__":
    unittest.main()
