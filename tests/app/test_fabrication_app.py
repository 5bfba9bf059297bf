"""Tier 2: the fabrication document objects inside FreeCAD (no GUI).

``OrigamiThickPanels`` (freecad_origami.app.thick_object) and ``OrigamiCreasePattern``
(freecad_origami.app.crease_pattern_object). Run by ``tests/app/run.sh`` (after test_app).
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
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

import freecad_origami
from freecad_origami.app import surface_object as so
from freecad_origami.app import thick_object as to
from freecad_origami.app import crease_pattern_object as cpo
from freecad_origami.core.examples_basic import miura_ori
from freecad_origami.fabrication.thick import thick_panels

A = B = 20.0


def _miura(fold):
    return miura_ori(4, 4, a=A, b=B, fold=fold, name="Miura")


def _set_vertices(obj, X):
    obj.Vertices = [FreeCAD.Vector(*map(float, x)) for x in X]


def _shape_points(shape):
    return np.array(sorted((round(v.X, 6), round(v.Y, 6), round(v.Z, 6))
                           for v in shape.Vertexes))


def _poly_points(polys):
    return np.array(sorted((round(x, 6), round(y, 6), round(z, 6))
                           for P in polys for x, y, z in P.vertices))


def _rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


class _DocCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-fab-")
        self.doc = FreeCAD.newDocument("OrigamiFabTest")

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiFabTest"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def surface(self, fold=0.5):
        return so.make_surface_object(self.doc, _miura(fold), name="Surface")


class TestThickPanelsObject(_DocCase):
    def test_default_hinge_gap_keeps_panels_apart(self):
        """Issue 11 item 9: with a hinge gap of 0 the panels touch along their hinges and
        FreeCAD's shape check calls the compound self-intersecting; the default gap is 5 % of
        the thickness and no two solids touch."""
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120)
        self.assertAlmostEqual(obj.HingeGap.Value, 0.1, places=12)
        touching = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120,
                                        hinge_gap=0.0, name="Touching")
        for o, apart in ((obj, True), (touching, False)):
            sol = o.Shape.Solids
            d = min(sol[i].distToShape(sol[j])[0]
                    for i in range(len(sol)) for j in range(i + 1, len(sol)))
            if apart:
                self.assertGreater(d, 1e-3, o.Name)
            else:
                self.assertLess(d, 1e-7, o.Name)

    def test_folded_miura_gives_one_valid_solid_per_panel(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, hinge_gap=0.0)
        self.assertTrue(to.is_thick_object(obj))
        self.assertTrue(obj.isValid(), obj.State)
        self.assertNotIn("Touched", obj.State)
        shape = obj.Shape
        self.assertEqual(len(shape.Solids), 16)
        self.assertEqual((obj.NumSolids, obj.NumPanelSolids), (16, 16))
        for k, sol in enumerate(shape.Solids):
            self.assertTrue(sol.isValid(), k)
            self.assertTrue(all(sh.isClosed() for sh in sol.Shells), k)
            self.assertGreater(sol.Volume, 0, k)
        # the numpy side: tapered, half the total thickness on each side
        tp = thick_panels(_miura(0.5), 1.0, method="tapered", rho_max=120)
        self.assertLess(_rel(obj.Volume.Value, tp.total_volume), 1e-6)
        self.assertLess(_rel(shape.Volume, tp.total_volume), 1e-6)
        np.testing.assert_allclose(sorted(s.Volume for s in shape.Solids),
                                   sorted(tp.volumes), rtol=1e-6)
        np.testing.assert_allclose(_shape_points(shape), _poly_points(tp.solids), atol=2e-6)
        # panels 2 mm thick, 20 mm edges, folded at 0.5: no two non-touching panels collide
        self.assertGreater(obj.MinClearance.Value, 0.0)
        self.assertEqual(obj.SchemaVersion, to.SCHEMA_VERSION)
        self.assertEqual(obj.getEditorMode("SchemaVersion"), ["Hidden"])
        self.assertEqual(obj.getEditorMode("Volume"), ["ReadOnly"])
        self.assertEqual(list(obj.getEnumerationsOfProperty("Method")), to.METHODS)

    def test_offset_method_matches_numpy(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=1.5, method="offset", rho_max=150,
                                   hinge_gap=0.0)
        tp = thick_panels(_miura(0.5), 1.5, method="offset", rho_max=150, side="auto")
        self.assertEqual(obj.NumSolids, 16)
        self.assertLess(_rel(obj.Volume.Value, tp.total_volume), 1e-6)

    def test_panels_follow_the_design(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, hinge_gap=0.0)
        before = _shape_points(obj.Shape)
        _set_vertices(src, _miura(0.8).vertices)
        self.assertIn("Touched", src.State)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        after = _shape_points(obj.Shape)
        self.assertGreater(np.abs(after - before).max(), 1.0)  # the solids moved
        tp = thick_panels(_miura(0.8), 1.0, rho_max=120)
        np.testing.assert_allclose(after, _poly_points(tp.solids), atol=2e-6)
        self.assertLess(_rel(obj.Volume.Value, tp.total_volume), 1e-6)
        # RhoMax = 0: the bevels come from the design's own fold range (targets unknown
        # here), so folding further cuts deeper bevels and the volume drops
        src.FoldAngles = []
        obj.RhoMax = 0
        self.doc.recompute()
        v08 = obj.Volume.Value
        want = thick_panels(so.surface_from_object(src), 1.0).total_volume
        self.assertLess(_rel(v08, want), 1e-6)
        _set_vertices(src, _miura(0.9).vertices)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertLess(obj.Volume.Value, v08 * (1 - 1e-3))
        want = thick_panels(so.surface_from_object(src), 1.0).total_volume
        self.assertLess(_rel(obj.Volume.Value, want), 1e-6)

    def test_follows_the_source_placement(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, hinge_gap=0.0)
        bb0 = obj.Shape.BoundBox
        src.Placement = FreeCAD.Placement(FreeCAD.Vector(100, 0, 0), FreeCAD.Rotation())
        self.doc.recompute()
        bb1 = obj.Shape.BoundBox
        self.assertAlmostEqual(bb1.XMin - bb0.XMin, 100.0, delta=1e-6)
        self.assertAlmostEqual(obj.Shape.Volume, to.thick_panels_of(obj).total_volume,
                               delta=1e-6 * obj.Shape.Volume)

    def test_hinges_add_valid_solids(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, hinges="knuckle",
                                   hinge_gap=0.0)
        n_fold = len(_miura(0.5).foldlines)
        self.assertEqual(obj.NumPanelSolids, 16)
        self.assertEqual(obj.NumSolids, 16 + n_fold * 4)  # 3 knuckles + 1 pin per crease
        self.assertTrue(all(s.isValid() for s in obj.Shape.Solids))
        obj.Hinges = "membrane"
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual(obj.NumSolids, 16 + 2 * n_fold)  # folded: two half strips each
        self.assertAlmostEqual(obj.Volume.Value, obj.Shape.Volume, delta=1e-6 * obj.Shape.Volume)

    def test_design_like_source_without_sourcefile(self):
        # any object with the surface properties (e.g. an OrigamiDesign) is a valid Source
        s = _miura(0.5)
        d = self.doc.addObject("App::FeaturePython", "Design")
        for typ, name in (("App::PropertyVectorList", "Vertices"),
                          ("App::PropertyIntegerList", "PanelSizes"),
                          ("App::PropertyIntegerList", "PanelIndices"),
                          ("App::PropertyIntegerList", "EdgeVertices"),
                          ("App::PropertyString", "Assignment")):
            d.addProperty(typ, name, "Origami", "")  # no FoldAngles, no SourceFile
        _set_vertices(d, s.vertices)
        d.PanelSizes = [int(x) for x in s.panel_sizes]
        d.PanelIndices = [int(i) for p in s.panels for i in p]
        d.EdgeVertices = [int(i) for i in s.edges.ravel()]
        d.Assignment = "".join(s.assignment)
        obj = to.make_thick_panels(self.doc, d, thickness=2.0, rho_max=120, hinge_gap=0.0)
        self.assertEqual(obj.NumSolids, 16)
        pat = cpo.make_crease_pattern(self.doc, d)
        self.assertEqual(pat.NumSegments, len(s.edges))

    def test_origami_design_source(self):
        try:
            from freecad_origami.app import design_object
        except ImportError:
            self.skipTest("app.design_object not available")
        src = self.surface(0.5)
        design = design_object.make_design_object(self.doc, base=src)
        # a design has no target angles: RhoMax 0 takes the current fold angles
        obj = to.make_thick_panels(self.doc, design, thickness=2.0, rho_max=0, hinge_gap=0.0)
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual(obj.NumSolids, 16)
        want = thick_panels(design_object.surface_from_design(design), 1.0).total_volume
        self.assertLess(_rel(obj.Volume.Value, want), 1e-6)
        pat = cpo.make_crease_pattern(self.doc, design)
        self.assertEqual(pat.NumSegments, len(_miura(0.5).edges))
        # the design changes (e.g. after a solve or a drag): both follow
        _set_vertices(design, _miura(0.7).vertices)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        want = thick_panels(design_object.surface_from_design(design), 1.0).total_volume
        self.assertLess(_rel(obj.Volume.Value, want), 1e-6)
        np.testing.assert_allclose(
            _shape_points(obj.Shape),
            _poly_points(thick_panels(_miura(0.7).with_edge_data(
                assignment=_miura(0.7).assignment,
                fold_angle=np.full(len(_miura(0.7).edges), np.nan)), 1.0).solids), atol=2e-6)

    def test_status_names_the_fold_limit_used(self):
        """RhoMax 0 means auto (the design's fold range): Status says so and gives the
        largest fold the bevels allow, the current dihedral fold of the Miura-ori measured
        here from its vertices (the Miura folded at 0.5 has no target fold angles)."""
        m = _miura(0.5)
        surface = m.with_edge_data(assignment=m.assignment,
                                   fold_angle=np.full(len(m.edges), np.nan))  # no targets
        src = so.make_surface_object(self.doc, surface, name="NoTargets")
        auto = to.make_thick_panels(self.doc, src, thickness=1.0, rho_max=0.0)
        self.assertIn("0 = auto", auto.getDocumentationOfProperty("RhoMax"))
        self.assertTrue(auto.Status.startswith("16 panel solids, fold limit auto (the "
                                               "design's fold range: up to "), auto.Status)
        used = float(auto.Status.rsplit("up to ", 1)[1].rstrip("°)"))
        X = surface.vertices
        folds = []
        for f, g in surface.foldline_panels:
            n = [np.cross(X[p[1]] - X[p[0]], X[p[2]] - X[p[0]]) for p in
                 (surface.panels[f], surface.panels[g])]
            c = np.dot(n[0], n[1]) / np.linalg.norm(n[0]) / np.linalg.norm(n[1])
            folds.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
        self.assertAlmostEqual(used, max(folds), delta=0.01)
        fixed = to.make_thick_panels(self.doc, src, thickness=1.0, rho_max=150.0)
        self.assertEqual(fixed.Status, "16 panel solids, fold limit 150°")

    def test_old_length_properties_migrate_to_signed_lengths(self):
        """A file of the earlier layout (Thickness, Kerf, … as App::PropertyLength) opens with
        the signed-length type and the same values, and then refuses a negative Kerf."""
        from freecad_origami.app.feature import LENGTH
        obj = to.make_thick_panels(self.doc, self.surface(0.5), thickness=2.0, rho_max=120,
                                   kerf=0.25)
        for name in ("Thickness", "Kerf", "HingeGap", "HingeSize"):
            v = float(getattr(obj, name).Value)
            obj.removeProperty(name)
            obj.addProperty("App::PropertyLength", name, "Thick panels", "old layout")
            setattr(obj, name, v)
        path = os.path.join(self.tmp, "OrigamiFabTestOld.FCStd")   # closed by tearDown
        self.doc.saveAs(path)
        name = obj.Name
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        obj = self.doc.getObject(name)
        for prop, want in (("Thickness", 2.0), ("Kerf", 0.25)):
            self.assertEqual(obj.getTypeIdOfProperty(prop), LENGTH, prop)
            self.assertAlmostEqual(float(getattr(obj, prop).Value), want, msg=prop)
        obj.Kerf = -1.0
        self.assertAlmostEqual(float(obj.Kerf.Value), 0.25)
        self.assertIn("Kerf must be >= 0 mm, got -1 mm", obj.Proxy.last_refusal)
        obj.touch()
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)

    def test_bad_parameters_raise_clear_errors(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, hinge_gap=0.0)
        # values the property itself refuses: put back at once, one line, no recompute
        for prop, value, message in (("Thickness", 0.0, "Thickness must be > 0 mm"),
                                     ("RhoMax", 200.0, "RhoMax must be in [0°, 180°)"),
                                     # a kerf wider than the narrowest panel would cut it away
                                     ("Kerf", 50.0, "Kerf must be below")):
            good = getattr(obj, prop).Value
            setattr(obj, prop, value)
            self.assertAlmostEqual(getattr(obj, prop).Value, good, msg=prop)
            self.assertIn(message, obj.Proxy.last_refusal)
            self.assertIn(f"{prop} stays", obj.Proxy.last_refusal)
            to.build(obj)  # still builds
        cases = [
            ("RhoMax", 0.0, "set RhoMax below 180 deg"),  # Miura targets are ±180°
        ]
        for prop, value, message in cases:
            good = getattr(obj, prop)
            setattr(obj, prop, value)
            with self.assertRaises(freecad_origami.OrigamiError) as ctx:
                to.build(obj)
            self.assertIn(message, str(ctx.exception), prop)
            self.assertIn("OrigamiThickPanels 'Miura thick'", str(ctx.exception))
            setattr(obj, prop, good)
        obj.Source = None
        with self.assertRaises(freecad_origami.OrigamiError) as ctx:
            to.build(obj)
        self.assertIn("Source is empty", str(ctx.exception))
        obj.Source = src
        self.doc.recompute()
        self.assertTrue(obj.isValid())
        # the factory refuses a non-surface without leaving anything behind
        n = len(self.doc.Objects)
        box = self.doc.addObject("Part::Box", "Box")
        with self.assertRaises(freecad_origami.InvalidSurfaceError):
            to.make_thick_panels(self.doc, box, thickness=1.0, hinge_gap=0.0)
        with self.assertRaises(freecad_origami.OrigamiError):
            to.make_thick_panels(self.doc, src, thickness=1.0, rho_max=0, hinge_gap=0.0)
        self.assertEqual(len(self.doc.Objects), n + 1)

    def test_save_close_reopen(self):
        src = self.surface(0.5)
        obj = to.make_thick_panels(self.doc, src, thickness=2.0, rho_max=120, kerf=0.1,
                                   hinge_gap=0.2)
        vol, name = obj.Volume.Value, obj.Name
        path = os.path.join(self.tmp, "thick.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        doc = FreeCAD.openDocument(path)
        try:
            obj = doc.getObject(name)
            self.assertTrue(to.is_thick_object(obj), "proxy not restored")
            self.assertIs(obj.Source, doc.getObject("Surface"))
            self.assertEqual((obj.Method, obj.Hinges), ("tapered", "none"))
            self.assertAlmostEqual(obj.Kerf.Value, 0.1)
            self.assertAlmostEqual(obj.HingeGap.Value, 0.2)
            self.assertAlmostEqual(obj.Volume.Value, vol, delta=1e-9 * vol)
            self.assertEqual(len(obj.Shape.Solids), 16)
            obj.touch()
            doc.recompute()
            self.assertTrue(obj.isValid(), obj.State)
            self.assertLess(_rel(obj.Shape.Volume, vol), 1e-9)
            # kerf and gap take material off
            tp = thick_panels(_miura(0.5), 1.0, rho_max=120)
            self.assertLess(vol, tp.total_volume * (1 - 1e-3))
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_migration_is_idempotent(self):
        obj = to.make_thick_panels(self.doc, self.surface(0.5), thickness=2.0, rho_max=120)
        obj.removeProperty("SchemaVersion")
        obj.removeProperty("HingeSize")
        to.migrate(obj)
        self.assertEqual(obj.SchemaVersion, to.SCHEMA_VERSION)
        props = sorted(obj.PropertiesList)
        to.migrate(obj)
        self.assertEqual(sorted(obj.PropertiesList), props)
        self.assertIn("HingeSize", props)
        self.doc.recompute()
        self.assertTrue(obj.isValid())

    def test_step_export_and_reimport_with_part(self):
        obj = to.make_thick_panels(self.doc, self.surface(0.5), thickness=2.0, rho_max=120)
        path = os.path.join(self.tmp, "thick.step")
        Part.export([obj], path)  # FreeCAD's own STEP exporter (no cadquery)
        self.assertGreater(os.path.getsize(path), 1000)
        back = Part.read(path)
        self.assertEqual(len(back.Solids), 16)
        self.assertTrue(all(s.isValid() for s in back.Solids))
        self.assertLess(_rel(back.Volume, obj.Volume.Value), 1e-6)
        self.assertNotIn("cadquery", sys.modules)

    def test_box_pleat_pyramid_part_at_179_degrees_exports_closed_solids(self):
        """#14: the 23 panels of BoxPleatPyramid around six whose thick solids at RhoMax
        179° were open (tests/box_pleat_part.py): FreeCAD's STEP writer (no vertex merging)
        refused the first of them ("its faces do not form a closed shell"); now every
        solid is written, and read back by Part.read: 23 solids, each valid with closed
        shells and a positive volume, their sum the object's."""
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        from box_pleat_part import box_pleat_part
        from freecad_origami.app import api
        got = box_pleat_part()
        self.assertIsNotNone(got, "the shared data (BoxPleatPyramid.fold) is missing")
        part, _ = got
        src = so.make_surface_object(self.doc, part, name="BoxPleatPart")
        obj = api.make_thick_panels(src, thickness=0.3, rho_max=179.0)
        self.doc.recompute()
        self.assertTrue(obj.isValid())
        path = os.path.join(self.tmp, "box-pleat.step")
        res = api.export(obj, path)
        self.assertTrue(os.path.exists(res["path"]))
        back = Part.read(path)
        self.assertEqual(len(back.Solids), 23)
        bad = [k for k, S in enumerate(back.Solids)
               if not (S.isValid() and S.Shells and all(sh.isClosed() for sh in S.Shells)
                       and S.Volume > 0)]
        self.assertEqual(bad, [])
        self.assertLess(_rel(sum(S.Volume for S in back.Solids), obj.Volume.Value), 1e-6)
        self.assertNotIn("cadquery", sys.modules)


class TestCreasePatternObject(_DocCase):
    def test_unfold_mode_is_isometric_and_beside_the_source(self):
        src = self.surface(0.5)
        obj = cpo.make_crease_pattern(self.doc, src)
        self.assertTrue(cpo.is_crease_pattern_object(obj))
        self.assertTrue(obj.isValid(), obj.State)
        s = _miura(0.5)
        self.assertEqual(obj.NumSegments, len(s.edges))
        self.assertEqual(len(obj.Shape.Edges), len(s.edges))
        self.assertEqual(obj.NumIslands, 1)
        self.assertLess(obj.ClosureError, 1e-9)
        self.assertEqual(sorted(obj.Kinds), sorted(s.assignment))
        # in a plane parallel to XY, right of the surface
        bb, sbb = obj.Shape.BoundBox, src.Shape.BoundBox
        self.assertAlmostEqual(bb.ZLength, 0.0, delta=1e-9)
        self.assertGreater(bb.XMin, sbb.XMax)
        # isometric: the drawn edge lengths are the 3D ones, the area is the panels' area
        lengths = sorted(e.Length for e in obj.Shape.Edges)
        np.testing.assert_allclose(lengths, sorted(s.edge_lengths), atol=1e-9)
        flat = miura_ori(4, 4, a=A, b=B)
        self.assertEqual(sum(obj.PanelSizes), sum(len(p) for p in flat.panels))

    def test_pattern_follows_the_design(self):
        src = self.surface(0.5)
        obj = cpo.make_crease_pattern(self.doc, src)
        seg0 = [(v.x, v.y) for v in obj.Segments]
        _set_vertices(src, _miura(0.8).vertices)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertNotIn("Touched", obj.State)
        # the same flat pattern (rigid folding is isometric), drawn at the new place
        L0 = sorted(np.hypot(seg0[2 * i][0] - seg0[2 * i + 1][0],
                             seg0[2 * i][1] - seg0[2 * i + 1][1]) for i in range(len(seg0) // 2))
        L1 = sorted(e.Length for e in obj.Shape.Edges)
        np.testing.assert_allclose(L1, L0, atol=1e-9)
        self.assertGreater(obj.Shape.BoundBox.XMin, src.Shape.BoundBox.XMax)

    def test_dxf_export_layers_and_units(self):
        import ezdxf
        src = self.surface(0.5)
        obj = cpo.make_crease_pattern(self.doc, src)
        s = _miura(0.5)
        path = os.path.join(self.tmp, "miura.dxf")
        res = cpo.export(obj, path, profile="plain")
        self.assertEqual(res["profile"], "plain")
        doc = ezdxf.readfile(path)
        self.assertEqual(doc.header.get("$INSUNITS"), 4)  # millimetres
        self.assertEqual(doc.units, ezdxf.units.MM)
        layers = {l.dxf.name for l in doc.layers}
        self.assertTrue({"MOUNTAIN", "VALLEY", "BOUNDARY"} <= layers, layers)
        msp = doc.modelspace()
        count = lambda layer: sum(1 for e in msp if e.dxftype() == "LINE"
                                  and e.dxf.layer == layer)
        self.assertEqual(count("MOUNTAIN"), int(np.sum(s.assignment == "M")))
        self.assertEqual(count("VALLEY"), int(np.sum(s.assignment == "V")))
        self.assertEqual(count("BOUNDARY"), int(np.sum(s.assignment == "B")))
        # pattern coordinates (not the display offset): the mountain lines have the 3D lengths
        m_len = sorted(math.dist(tuple(e.dxf.start)[:2], tuple(e.dxf.end)[:2])
                       for e in msp if e.dxftype() == "LINE" and e.dxf.layer == "MOUNTAIN")
        np.testing.assert_allclose(m_len, sorted(s.edge_lengths[s.assignment == "M"]),
                                   atol=1e-9)
        # laser and ORIPA profiles, SVG by extension
        res = cpo.export(obj, os.path.join(self.tmp, "laser.dxf"), profile="laser", kerf=0.2)
        self.assertEqual(res["outlines"], 1)
        lz = ezdxf.readfile(os.path.join(self.tmp, "laser.dxf"))
        self.assertEqual(sum(1 for e in lz.modelspace() if e.dxftype() == "LWPOLYLINE"), 1)
        cpo.export(obj, os.path.join(self.tmp, "oripa.dxf"), profile="oripa")
        oz = ezdxf.readfile(os.path.join(self.tmp, "oripa.dxf"))
        self.assertTrue({"MountainLine", "ValleyLine", "CutLine"}
                        <= {l.dxf.name for l in oz.layers})
        svg = os.path.join(self.tmp, "miura.svg")
        cpo.export(obj, svg)
        text = open(svg).read()
        self.assertEqual(text.count("#ff0000"), int(np.sum(s.assignment == "M")))
        with self.assertRaises(freecad_origami.FileFormatError):
            cpo.export(obj, os.path.join(self.tmp, "x.pdf"))

    def test_net_mode_with_tabs(self):
        try:
            from freecad_origami.core.generators import square_tube
        except ImportError:
            self.skipTest("core.generators not available")
        tube = so.make_surface_object(self.doc, square_tube(20.0, 40.0), name="Tube")
        with self.assertRaises(freecad_origami.OrigamiError):
            cpo.make_crease_pattern(self.doc, tube, mode="unfold")  # a tube needs a cut
        n = len(self.doc.Objects)
        obj = cpo.make_crease_pattern(self.doc, tube, mode="net", tabs=True)
        self.assertEqual(len(self.doc.Objects), n + 1)
        self.assertTrue(obj.isValid(), obj.State)
        self.assertGreaterEqual(obj.NumCutPairs, 1)
        self.assertIn("C", obj.Kinds)
        self.assertIn("T", obj.Kinds)
        self.assertEqual(len(obj.Shape.Edges), obj.NumSegments)

    def test_save_close_reopen(self):
        src = self.surface(0.5)
        obj = cpo.make_crease_pattern(self.doc, src)
        name, kinds = obj.Name, obj.Kinds
        path = os.path.join(self.tmp, "cp.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        doc = FreeCAD.openDocument(path)
        try:
            obj = doc.getObject(name)
            self.assertTrue(cpo.is_crease_pattern_object(obj))
            self.assertEqual(obj.Kinds, kinds)
            self.assertEqual(obj.Mode, "unfold")
            obj.touch()
            doc.recompute()
            self.assertTrue(obj.isValid(), obj.State)
            self.assertEqual(obj.Kinds, kinds)
        finally:
            FreeCAD.closeDocument(doc.Name)


class TestRecomputeFailureInFreeCAD(unittest.TestCase):
    """Thickness 0 is refused by the property (one line, no traceback, still valid). A bad
    parameter the property cannot judge (a RhoMax below the fold range) fails the real
    recompute: the object is marked invalid, the message is reported as ONE line
    ``Origami: …`` without a Python traceback, the previous shape stays, FreeCAD does not
    crash; a design whose stored topology is broken says why in its ``Status``. Afterwards a
    genuine bug elsewhere still prints its traceback. In a child freecadcmd, to read what
    FreeCAD itself prints."""

    SCRIPT = textwrap.dedent("""
        import sys, json
        sys.path.insert(0, {root!r})
        import FreeCAD
        from freecad_origami.app.surface_object import make_surface_object
        from freecad_origami.app.thick_object import make_thick_panels
        from freecad_origami.core.examples_basic import miura_ori
        doc = FreeCAD.newDocument("Bad")
        src = make_surface_object(doc, miura_ori(4, 4, a=20, b=20, fold=0.5))
        obj = make_thick_panels(doc, src, thickness=2.0, rho_max=120)
        vol = obj.Shape.Volume
        obj.Thickness = 0.0  # refused by the property: no recompute failure, no traceback
        doc.recompute()
        print("REFUSED " + json.dumps(dict(valid=obj.isValid(), t=obj.Thickness.Value)),
              flush=True)
        obj.RhoMax = 0.0  # the Miura's fold range reaches 180 deg: the recompute fails
        doc.recompute()
        r = dict(state=obj.State, valid=obj.isValid(), same=abs(obj.Shape.Volume - vol) < 1e-9,
                 solids=len(obj.Shape.Solids))
        print("RESULT " + json.dumps(r), flush=True)
        obj.RhoMax = 120.0
        doc.recompute()
        print("FIXED " + json.dumps(dict(valid=obj.isValid())), flush=True)
        from freecad_origami.app.design_object import make_design_object
        design = make_design_object(doc, src)
        print("DESIGN-BEGIN", flush=True)
        design.PanelIndices = [int(i) + (99 if k == 3 else 0)
                               for k, i in enumerate(design.PanelIndices)]
        doc.recompute()
        print("DESIGN " + json.dumps(dict(valid=design.isValid(), status=design.Status)),
              flush=True)

        class Buggy:
            def execute(self, fp):
                raise ZeroDivisionError("a genuine bug")
        bug = doc.addObject("App::FeaturePython", "Bug")
        Buggy.__module__ = "__main__"
        bug.Proxy = Buggy()
        print("BUG-BEGIN", flush=True)
        doc.recompute()
        print("BUG-END " + json.dumps(dict(limit=getattr(sys, "tracebacklimit", None))),
              flush=True)
    """)

    def test_bad_thickness_marks_object_invalid(self):
        exe = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
        self.assertIsNotNone(exe, "freecadcmd not found")
        tmp = tempfile.mkdtemp(prefix="origami-fab-bad-")
        try:
            script = os.path.join(tmp, "bad.py")
            with open(script, "w") as fh:
                fh.write(self.SCRIPT.format(root=freecad_origami.ROOT_DIR))
            res = subprocess.run([exe, script], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 text=True, timeout=300, cwd=tmp)  # one stream, in order
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        out = res.stdout
        self.assertEqual(res.returncode, 0, out[-2000:])
        lines = [l for l in out.splitlines() if "RESULT " in l or "FIXED " in l]
        self.assertEqual(len(lines), 2, out[-2000:])
        r = json.loads(lines[0].split("RESULT ", 1)[1])
        f = json.loads(lines[1].split("FIXED ", 1)[1])
        self.assertIn("Invalid", r["state"])
        self.assertFalse(r["valid"])
        self.assertTrue(r["same"], "a failed recompute changed the shape")
        self.assertEqual(r["solids"], 16)
        self.assertIn("Origami: OrigamiThickPanels 'Miura-ori thick': Thickness must be > 0 mm,"
                      " got 0 mm; Thickness stays 2", out)
        before = out.split("REFUSED ", 1)[0]
        self.assertNotIn("Traceback", before)  # a refused value prints one line only
        self.assertNotIn("Recompute failed", before)
        q = json.loads(out.split("REFUSED ", 1)[1].splitlines()[0])
        self.assertTrue(q["valid"])
        self.assertEqual(q["t"], 2.0)
        self.assertIn("set RhoMax below 180 deg", out)
        self.assertTrue(f["valid"], f)
        # the failed recompute: one line, no traceback (issue 14)
        failed = out.split("REFUSED ", 1)[1].split("RESULT ", 1)[0]
        self.assertNotIn("Traceback", failed)
        # ours is one "Origami: ..." line (FreeCAD 1.0 adds its own "<Label>: <message>"
        # recompute log line, which is FreeCAD's, not a second report of ours)
        hits = [l.strip() for l in failed.splitlines() if "set RhoMax below 180 deg" in l
                and l.strip().startswith("Origami:")]
        self.assertEqual(len(hits), 1, failed)
        self.assertTrue(hits[0].startswith("Origami: OrigamiThickPanels 'Miura-ori thick': "),
                        hits[0])
        # a design whose stored topology is broken: Status says why, one line, no traceback
        part = out.split("DESIGN-BEGIN", 1)[1].split("BUG-BEGIN", 1)[0]
        self.assertNotIn("Traceback", part)
        d = json.loads(part.split("DESIGN ", 1)[1].splitlines()[0])
        self.assertFalse(d["valid"])
        self.assertIn("recompute failed", d["status"])
        self.assertIn("PanelIndices[3]", d["status"])
        self.assertEqual(len([l for l in part.splitlines() if "PanelIndices[3]" in l
                              and l.strip().startswith("Origami:")]), 1, part)
        # the limit was put back: a genuine bug afterwards keeps its traceback
        bug = out.split("BUG-BEGIN", 1)[1]
        self.assertIn("Traceback", bug.split("BUG-END", 1)[0])
        self.assertIn("ZeroDivisionError", bug)
        self.assertIsNone(json.loads(bug.split("BUG-END ", 1)[1].splitlines()[0])["limit"])


if __name__ == "__main__":
    unittest.main()
