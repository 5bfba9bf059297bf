"""Tier 2: ``app.api.export`` — the one export call of the app layer — inside FreeCAD without a
GUI: every kind of document object to its files through ``io.write``, STEP through FreeCAD's
Part (cadquery never loaded into FreeCAD), errors as OrigamiError with nothing written.

Run with ``ORIGAMI_APP_TESTS=test_export_app tests/app/run.sh``.
"""
import json
import os
import shutil
import sys
import tempfile
import unittest

try:
    import FreeCAD
    import Part
except ImportError:  # collected by pytest outside FreeCAD: not this tier
    if "pytest" in sys.modules:
        import pytest
        pytest.skip("runs inside FreeCAD (tests/*/run.sh)", allow_module_level=True)
    raise

import numpy as np

from freecad_origami import io
from freecad_origami.app import api
from freecad_origami.app import surface_object as so
from freecad_origami.app import thick_object as to
from freecad_origami.app import crease_pattern_object as cpo
from freecad_origami.core.examples_basic import miura_ori
from freecad_origami.errors import FileFormatError, OrigamiError
from freecad_origami.fabrication.thick import thick_panels


def _miura(fold=0.5):
    return miura_ori(4, 4, a=20.0, b=20.0, fold=fold, name="Miura")


class TestExport(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-export-")
        self.doc = FreeCAD.newDocument("OrigamiExportTest")
        self.src = so.make_surface_object(self.doc, _miura(), name="Surface")

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiExportTest"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def p(self, name):
        return os.path.join(self.tmp, name)

    def test_crease_pattern_and_surface_to_drawings(self):
        import ezdxf
        pat = cpo.make_crease_pattern(self.doc, self.src)
        r = api.export(pat, self.p("cp.dxf"), profile="laser")
        self.assertEqual((r["format"], r["profile"]), ("dxf", "laser"))
        d = ezdxf.readfile(self.p("cp.dxf"))
        self.assertTrue({"MOUNTAIN", "VALLEY", "CUT"} <= {l.dxf.name for l in d.layers})
        r = api.export(pat, self.p("fit.dxf"), fit=300)
        pts = np.array([tuple(v)[:2] for e in ezdxf.readfile(self.p("fit.dxf")).modelspace()
                        if e.dxftype() == "LINE" for v in (e.dxf.start, e.dxf.end)])
        # fit: the longest side of the drawing (boundary lines included) is 300 mm
        self.assertAlmostEqual(float(np.ptp(pts, axis=0).max()), 300.0, delta=1e-6)
        seg = np.array([(v.x, v.y) for v in pat.Segments])      # the pattern, in model units
        self.assertAlmostEqual(r["scale"] * float(np.ptp(seg, axis=0).max()), 300.0,
                               delta=1e-6)
        # a surface unfolds; its SVG reads back as the same pattern
        api.export(self.src, self.p("s.svg"))
        back = io.read(self.p("s.svg"))
        self.assertEqual(back.n_panels, 16)
        self.assertIn(f"<title>{self.src.Label}</title>", open(self.p("s.svg")).read())

    def test_surface_files(self):
        r = api.export(self.src, self.p("s.fold"))
        self.assertEqual((r["vertices"], r["panels"]), (25, 16))
        data = json.load(open(self.p("s.fold")))
        self.assertEqual(len(data["faces_vertices"]), 16)
        api.export(self.src, self.p("s.obj"))
        self.assertEqual(io.read(self.p("s.obj")).n_panels, 16)

    def test_step_through_freecad_part(self):
        thick = to.make_thick_panels(self.doc, self.src, thickness=2.0, rho_max=120)
        r = api.export(thick, self.p("t.step"))
        self.assertEqual((r["solids"], r["thick"]), (16, True))
        back = Part.read(self.p("t.step"))
        self.assertEqual(len(back.Solids), 16)
        self.assertLess(abs(back.Volume - thick.Volume.Value), 1e-6 * back.Volume)
        # the numpy solids too, through the writer app/part_step registered
        tp = thick_panels(_miura(), 1.0, rho_max=120, hinge_gap=None)
        n = io.write(tp, self.p("np.step"))
        self.assertEqual(n, 16)
        vol = sum(s.Volume for s in Part.read(self.p("np.step")).Solids)
        self.assertLess(abs(vol - tp.total_volume), 1e-6 * tp.total_volume)
        self.assertNotIn("cadquery", sys.modules)
        self.assertNotIn("OCP", sys.modules)

    def test_step_of_thick_panels_matches_the_dxf_at_the_same_sheet_size(self):
        """The DXF was scaled to the sheet size (longest side 300 mm) while the STEP of the
        thick panels stayed at 1 mm per model unit: the printed parts were a quarter of the
        cut ones. At the same sheet size both are of the same size now, the thickness kept
        in mm (as ``export --fit --step``). Read back by ezdxf and FreeCAD's Part, a flat
        pattern so that the panels' plan is the drawing's."""
        import ezdxf
        flat = so.make_surface_object(self.doc, _miura(fold=0.0), name="Flat")
        thick = to.make_thick_panels(self.doc, flat, thickness=2.0, rho_max=170,
                                     method="offset")
        r_dxf = api.export(flat, self.p("cut.dxf"), fit=300)
        r_step = api.export(thick, self.p("print.step"), fit=300)
        self.assertGreater(r_dxf["scale"], 3.0)
        self.assertEqual(r_step["scale"], r_dxf["scale"])
        pts = np.array([tuple(v)[:2] for e in ezdxf.readfile(self.p("cut.dxf")).modelspace()
                        if e.dxftype() == "LINE" for v in (e.dxf.start, e.dxf.end)])
        dxf_size = np.sort(np.ptp(pts, axis=0))
        self.assertAlmostEqual(float(dxf_size[-1]), 300.0, delta=1e-6)
        back = Part.read(self.p("print.step"))
        self.assertEqual(len(back.Solids), 16)
        bb = back.BoundBox
        step_size = np.sort([bb.XLength, bb.YLength, bb.ZLength])
        # the plan of the panels is the drawing's, less the hinge gaps (5 % of 2 mm)
        np.testing.assert_allclose(step_size[1:], dxf_size, atol=0.5)
        # without a sheet size both stay at 1 mm per model unit, as before
        self.assertEqual(api.export(thick, self.p("one.step"))["scale"], 1.0)
        bb1 = Part.read(self.p("one.step")).BoundBox
        self.assertAlmostEqual(max(bb1.XLength, bb1.YLength) * r_dxf["scale"], 300.0,
                               delta=1.0)
        # the thickness is the material's, in mm, at any sheet size
        self.assertAlmostEqual(step_size[0], bb1.ZLength, delta=1e-6)
        with self.assertRaisesRegex(OrigamiError, "apply to thick panels"):
            api.export(flat, self.p("flat.step"), fit=300)
        self.assertFalse(os.path.exists(self.p("flat.step")))

    def test_errors_write_nothing(self):
        thick = to.make_thick_panels(self.doc, self.src, thickness=2.0, rho_max=120)
        pre = self.p("pre.dxf")
        with open(pre, "w") as fh:
            fh.write("existing")
        with self.assertRaises(OrigamiError):
            api.export(thick, pre)                       # thick panels have no pattern
        with self.assertRaises(FileFormatError):
            api.export(self.src, self.p("x.pdf"))
        pat = cpo.make_crease_pattern(self.doc, self.src)
        with self.assertRaises(OrigamiError):
            api.export(pat, pre, fit=-1.0)
        with self.assertRaises(OrigamiError):
            api.export(pat, pre, profile="cnc")
        with self.assertRaises(OrigamiError):
            api.export(None, pre)
        self.assertEqual(open(pre).read(), "existing")
        self.assertEqual(sorted(os.listdir(self.tmp)), ["pre.dxf"])


    def test_step_of_touching_panels_is_refused_as_by_the_cli(self):
        """Thick panels that touch (HingeGap 0: along every hinge) are refused by the STEP
        export inside FreeCAD as by ``export --step``: one OverlappingSolidsError naming
        the first pair and what to change, no file (an existing one kept); overlap="warn"
        (the CLI's --allow-overlap, Yes to the Export command's "write anyway?") writes every solid
        with a warning. The pairs are those of the library's test (the same search)."""
        import warnings
        from freecad_origami.errors import OverlappingSolidsError
        from freecad_origami.tolerances import MERGE_REL
        thick = to.make_thick_panels(self.doc, self.src, thickness=2.0, rho_max=120,
                                     hinge_gap=0.0)
        out = self.p("touch.step")
        with open(out, "w") as fh:
            fh.write("existing")
        with self.assertRaises(OverlappingSolidsError) as ctx:
            api.export(thick, out)
        msg = str(ctx.exception)
        self.assertRegex(msg, r"panel \d+ and panel \d+ touch or overlap")
        for word in (thick.Label, "RhoMax", "Thickness", 'overlap="warn"'):
            self.assertIn(word, msg)
        self.assertEqual(open(out).read(), "existing")
        self.assertEqual(sorted(os.listdir(self.tmp)), ["touch.step"])
        pairs = ctx.exception.pairs
        # with no gap, panels meet along each of the 4 x 4 Miura's 2 * 4 * 3 interior
        # creases and, diagonally, at each of its 3 * 3 interior vertices (2 pairs each)
        self.assertEqual(len(pairs), 24 + 18)
        size = thick.Shape.BoundBox.DiagonalLength
        self.assertTrue(all(i < j and d <= MERGE_REL * size for i, j, d in pairs))
        # the same panels, written by the numpy writer with overlap="refuse": same pairs
        tp = to.thick_panels_of(thick)
        with self.assertRaises(OverlappingSolidsError) as ctx2:
            io.write(tp, self.p("np.step"), overlap="refuse")
        self.assertEqual([(i, j) for i, j, _ in ctx2.exception.pairs],
                         [(i, j) for i, j, _ in pairs])
        self.assertFalse(os.path.exists(self.p("np.step")))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = api.export(thick, out, overlap="warn")
        self.assertEqual(r["solids"], 16)
        self.assertEqual(len(Part.read(out).Solids), 16)
        self.assertTrue(any("touch or overlap" in str(w.message) for w in caught))
        # with the default hinge gap the same panels are apart: written without a word
        thick.HingeGap = 0.1
        self.doc.recompute()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            self.assertEqual(api.export(thick, self.p("gap.step"))["solids"], 16)
        with self.assertRaises(OrigamiError):
            api.export(thick, self.p("bad.step"), overlap="maybe")
        self.assertFalse(os.path.exists(self.p("bad.step")))

    def test_step_pieces_of_one_panel_are_not_a_pair(self):
        """A non-convex (L-shaped) panel is several touching convex solids: one panel, so its
        STEP is written; Part's search without the groups does see them touch."""
        from freecad_origami.app.part_step import part_touching_pairs
        from freecad_origami.core.surface import Surface
        X = np.array([[0, 0, 0], [20, 0, 0], [20, 10, 0], [10, 10, 0], [10, 20, 0],
                      [0, 20, 0.]])
        src = so.make_surface_object(self.doc, Surface(X, [[0, 1, 2, 3, 4, 5]]), name="L")
        thick = to.make_thick_panels(self.doc, src, thickness=1.0)
        n = int(thick.NumPanelSolids)
        self.assertGreaterEqual(n, 2)
        self.assertNotEqual(part_touching_pairs(thick.Shape.Solids), [])
        self.assertEqual(api.export(thick, self.p("l.step"))["solids"], n)

    def test_fold_range_error_is_typed_through_the_object(self):
        """The fall-back hint is chosen by the error's type (FoldRangeError), not by "180"
        in its text, and the type and max_fold_degrees survive the object's wrapping."""
        from freecad_origami.errors import FoldRangeError
        thick = to.make_thick_panels(self.doc, self.src, thickness=2.0, rho_max=120)
        thick.RhoMax = 0.0                 # the Miura's targets are ±180°
        with self.assertRaises(FoldRangeError) as ctx:
            to.thick_panels_of(thick)
        self.assertEqual(ctx.exception.max_fold_degrees, 180.0)
        self.assertIn("set RhoMax below 180 deg", str(ctx.exception))
        self.assertIn("OrigamiThickPanels", str(ctx.exception))


if __name__ == "__main__":
    unittest.main()
