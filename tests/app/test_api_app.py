"""Tier 2: the scripting API (app/api.py), the fold-state and reciprocal-figure objects and
the Mesh / Part import conversion, inside FreeCAD without a GUI.

Run with ``ORIGAMI_APP_TESTS=test_api_app tests/app/run.sh``.
"""
import json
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

import Part
import Mesh

from freecad_origami import app as origami_app
from freecad_origami.app import api
from freecad_origami.app import fold_state_object as fso
from freecad_origami.app import reciprocal_object as ro
from freecad_origami.app import design_object as do
from freecad_origami.app.surface_object import surface_from_object, is_surface_object
from freecad_origami.core.generators import make_example
from freecad_origami.core.folding import panel_distance_error
from freecad_origami.errors import InvalidSurfaceError, OrigamiError
from freecad_origami.app import shape_import as ims


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices], float)


def _panel_areas(surface, X):
    out = []
    for p in surface.panels:
        P = X[np.asarray(p)]
        c = P.mean(axis=0)
        out.append(0.5 * np.linalg.norm(np.cross(P - c, np.roll(P, -1, axis=0) - c).sum(axis=0)))
    return np.asarray(out)


class _DocCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-api-")
        self.doc = FreeCAD.newDocument("OrigamiApiTest")

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiApiTest"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)


class TestApi(_DocCase):
    def test_reexported(self):
        for name in ("make_design", "make_reciprocal_figure", "make_thick_panels",
                     "make_crease_pattern", "make_fold_state"):
            self.assertIs(getattr(origami_app, name), getattr(api, name))

    def test_design_from_example_and_reciprocal(self):
        design = api.make_design(self.doc, "snub-dodecahedron")
        self.assertTrue(do.is_design_object(design))
        self.assertTrue(is_surface_object(design.Base))
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        self.assertLessEqual(design.Residual, 1e-9)
        s = do.surface_from_design(design)
        fig = api.make_reciprocal_figure(design)  # doc=None: the design's document
        self.assertIs(fig.Document, self.doc)
        self.assertTrue(ro.is_reciprocal_object(fig))
        self.assertEqual(len(fig.Shape.Edges), len(s.foldlines))
        self.assertEqual(fig.Segments, len(s.foldlines))
        W = np.abs(np.asarray(list(design.Weights)))
        scale = float(W.max() * s.scale)  # figure units: fold rates |w| l
        self.assertGreater(scale, 0)
        self.assertLessEqual(fig.ClosureError, 1e-9 * scale)
        # fabrication wrappers, doc=None
        cp = api.make_crease_pattern(design, mode="net")
        self.assertTrue(cp.isValid())
        self.assertIs(cp.Source, design)
        thick = api.make_thick_panels(design, thickness=0.05)
        self.assertTrue(thick.isValid())
        self.assertAlmostEqual(thick.Thickness.Value if hasattr(thick.Thickness, "Value")
                               else thick.Thickness, 0.05)

    def test_design_from_fold_file(self):
        s = make_example("miura-folded")
        data = {"file_spec": 1.1, "file_creator": "test_api_app",
                "vertices_coords": s.vertices.tolist(),
                "faces_vertices": [[int(v) for v in p] for p in s.panels]}
        path = os.path.join(self.tmp, "miura.fold")
        with open(path, "w") as fh:
            json.dump(data, fh)
        design = api.make_design(self.doc, path)
        self.assertEqual(design.Base.SourceFile, path)
        self.assertEqual(design.Base.NumPanels, s.n_panels)
        self.assertTrue(design.Status.startswith("solved"), design.Status)
        self.assertEqual(len(design.Weights), len(s.foldlines))

    def test_bad_source(self):
        n = len(self.doc.Objects)
        with self.assertRaises(OrigamiError):
            api.make_design(self.doc, "no-such-example-or-file")
        self.assertEqual(len(self.doc.Objects), n)

    def test_reciprocal_of_unsolved_design(self):
        design = api.make_design(self.doc, "snub-dodecahedron", solve=False)
        n = len(self.doc.Objects)
        with self.assertRaises(OrigamiError):
            api.make_reciprocal_figure(design)
        self.assertEqual(len(self.doc.Objects), n)


class TestCreasePatternDefault(_DocCase):
    """make_crease_pattern without a mode: a surface that develops is unfolded in one piece,
    a closed one (the snub dodecahedron) gets its net (issue 12)."""

    def test_closed_design_gives_its_net_and_survives_reopen(self):
        from freecad_origami.app import crease_pattern_object as cpo
        design = api.make_design(self.doc, "snub-dodecahedron")
        s = do.surface_from_design(design)
        self.assertEqual(s.kind, "closed")
        mode, why = cpo.choose_mode(s)
        self.assertEqual(mode, "net")
        self.assertIn("closed surface", why)
        self.assertIn("does not develop", why)
        # the reason quotes the error's finding (a field, not a cut of its text)
        from freecad_origami.fabrication.unfold import unfold, NotDevelopableError
        with self.assertRaises(NotDevelopableError) as err:
            unfold(s)
        self.assertIn(f"({err.exception.finding})", why)
        self.assertNotIn("unfold:", err.exception.finding)
        self.assertNotIn("net with cuts", err.exception.finding)
        cp = api.make_crease_pattern(design)
        self.assertTrue(cp.isValid(), cp.State)
        self.assertEqual(cp.Mode, "net")
        self.assertTrue(cp.Label.endswith("net"), cp.Label)
        # counted from the surface, not from the net: a closed surface has no boundary, each
        # island is a spanning tree of its panels, every other edge is a cut pair drawn twice
        E, F = len(s.edges), s.n_panels
        self.assertEqual((E, F), (150, 92))
        joined = F - cp.NumIslands
        self.assertEqual(cp.NumCutPairs, E - joined)
        self.assertEqual(cp.Kinds.count("C"), 2 * cp.NumCutPairs)
        self.assertEqual(sum(cp.Kinds.count(k) for k in "MVF"), joined)
        self.assertEqual(cp.Kinds.count("B"), 0)
        self.assertEqual(len(cp.Shape.Edges), cp.NumSegments)
        # every panel drawn once: its polygon's area equals the 3D panel's
        sizes = list(cp.PanelSizes)
        self.assertEqual(sorted(sizes), sorted(len(p) for p in s.panels))
        P = np.array([(v.x, v.y) for v in cp.PanelPoints], float)
        areas2d, k = [], 0
        for n in sizes:
            Q = P[k:k + n]
            k += n
            areas2d.append(0.5 * abs(np.dot(Q[:, 0], np.roll(Q[:, 1], -1))
                                     - np.dot(np.roll(Q[:, 0], -1), Q[:, 1])))
        want = _panel_areas(s, s.vertices)
        self.assertLess(abs(sum(areas2d) - want.sum()), 1e-9 * want.sum())
        # save, close, reopen: still a net with the same drawing
        name, kinds, n = cp.Name, cp.Kinds, cp.NumSegments
        path = os.path.join(self.tmp, "snub-net.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        doc = FreeCAD.openDocument(path)
        self.doc = doc
        obj = doc.getObject(name)
        self.assertEqual(obj.Mode, "net")
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual((obj.Kinds, obj.NumSegments), (kinds, n))

    def test_developable_surface_unfolds_in_one_piece(self):
        surf = api.make_surface(self.doc, "miura-folded")
        cp = api.make_crease_pattern(surf)
        self.assertTrue(cp.isValid(), cp.State)
        self.assertEqual(cp.Mode, "unfold")
        self.assertEqual(cp.NumIslands, 1)
        self.assertEqual(cp.NumCutPairs, 0)
        self.assertLess(cp.ClosureError, 1e-9)

    def test_unfold_asked_of_a_closed_surface_is_an_error(self):
        surf = api.make_surface(self.doc, "snub-dodecahedron")
        n = len(self.doc.Objects)
        with self.assertRaises(OrigamiError) as cm:
            api.make_crease_pattern(surf, mode="unfold")
        self.assertIn("net", str(cm.exception))
        self.assertEqual(len(self.doc.Objects), n)


class TestCreasePatternReason(_DocCase):
    def test_the_reason_keeps_a_finding_that_holds_a_semicolon(self):
        """choose_mode used to cut the message at its first ";" and strip known prefixes:
        any finding worded otherwise came out cut or with the prefix."""
        from unittest import mock
        from freecad_origami.app import crease_pattern_object as cpo
        from freecad_origami.fabrication import unfold as uf
        finding = "vertex 3 has a defect of 2°; vertex 5 one of 1°"
        boom = uf.NotDevelopableError(f"unfold: surely not: {finding}; use a net",
                                      finding=finding)
        with mock.patch.object(uf, "unfold", side_effect=boom):
            mode, why = cpo.choose_mode(make_example("snub-dodecahedron"))
        self.assertEqual(mode, "net")
        self.assertTrue(why.endswith(f"does not develop into one piece ({finding})"), why)
        self.assertNotIn("unfold:", why)


class TestFoldState(_DocCase):
    def test_two_angles_save_reopen(self):
        surf = api.make_surface(self.doc, "miura-folded")
        src = surface_from_object(surf)
        fs = api.make_fold_state(surf, fold_angle=-90.0)
        self.assertTrue(fso.is_fold_state_object(fs))
        self.assertTrue(fs.isValid(), fs.State)
        self.assertGreater(fs.Frames, 10)
        self.assertLess(fs.MinAngle, -150.0)
        self.assertGreater(fs.MaxAngle, -30.0)
        self.assertEqual(len(fs.MotionVertices), fs.Frames * src.n_vertices)
        X1 = _X(fs)
        r1 = fs.Residual
        shape1 = fs.Shape.copy()
        fs.FoldAngle = -130.0
        self.doc.recompute()
        self.assertTrue(fs.isValid(), fs.State)
        X2 = _X(fs)
        self.assertGreater(np.abs(X1 - X2).max(), 0.05 * src.scale)
        self.assertFalse(shape1.isSame(fs.Shape))
        self.assertGreater(np.abs(np.array(shape1.BoundBox.XLength)
                                  - fs.Shape.BoundBox.XLength) + np.abs(
            shape1.BoundBox.YLength - fs.Shape.BoundBox.YLength)
            + np.abs(shape1.BoundBox.ZLength - fs.Shape.BoundBox.ZLength), 1e-3 * src.scale)
        for X, r in ((X1, r1), (X2, fs.Residual)):
            self.assertLessEqual(r, 1e-9)
            self.assertLessEqual(panel_distance_error(src, X), 1e-9)
            np.testing.assert_allclose(_panel_areas(src, X), _panel_areas(src, src.vertices),
                                       rtol=1e-9, atol=1e-12 * src.scale ** 2)
        # the shown driver angle is the requested one
        from freecad_origami.core.folding import RigidPanelModel
        m = RigidPanelModel(src)
        k = int(np.flatnonzero(src.foldlines == fs.DriverEdge)[0])
        self.assertAlmostEqual(float(np.degrees(m.fold_angles(X2)[k])), -130.0, places=6)
        area = sum(f.Area for f in fs.Shape.Faces)
        self.assertAlmostEqual(area, float(_panel_areas(src, src.vertices).sum()), places=6)
        # save -> close -> reopen
        props = {p: getattr(fs, p) for p in ("Frames", "Residual", "MinAngle", "MaxAngle",
                                              "DriverEdge", "SourceHash", "SchemaVersion")}
        angles = list(fs.MotionAngles)
        path = os.path.join(self.tmp, "fold.FCStd")
        self.doc.saveAs(path)
        name = fs.Name
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        fs = self.doc.getObject(name)
        self.assertTrue(fso.is_fold_state_object(fs))
        for p, v in props.items():
            if isinstance(v, float):  # PropertyFloat is saved with 12 significant digits
                self.assertAlmostEqual(getattr(fs, p), v, delta=1e-11 * max(1.0, abs(v)),
                                       msg=p)
            else:
                self.assertEqual(getattr(fs, p), v, p)
        self.assertEqual(list(fs.MotionAngles), angles)
        self.assertAlmostEqual(fs.FoldAngle.Value if hasattr(fs.FoldAngle, "Value")
                               else fs.FoldAngle, -130.0)
        np.testing.assert_array_equal(_X(fs), X2)
        fs.FoldAngle = -100.0
        self.doc.recompute()
        self.assertTrue(fs.isValid(), fs.State)
        self.assertEqual(fs.SourceHash, props["SourceHash"])  # no re-simulation
        self.assertLessEqual(fs.Residual, 1e-9)
        # migration is idempotent
        fso.migrate(fs)
        fso.migrate(fs)
        self.assertEqual(fs.SchemaVersion, fso.SCHEMA_VERSION)

    def test_a_folded_state_unfolds_to_the_flat_state(self):
        """Session 8: the motion of a folded Miura is also followed back to the flat state
        (before: to 1°, because folding on to 0 stopped with 'bifurcation' at the flat
        state, a rank change every flat state has). FoldAngle 0 shows the flat sheet:
        every fold 0, measured from the shown panels' normals."""
        surf = api.make_surface(self.doc, "miura-folded")
        src = surface_from_object(surf)
        fs = api.make_fold_state(surf, fold_angle=-90.0)
        self.assertIn("backward: flat", fs.Status)
        self.assertAlmostEqual(fs.MaxAngle.Value if hasattr(fs.MaxAngle, "Value")
                               else fs.MaxAngle, 0.0, places=9)
        fs.FoldAngle = 0.0
        self.doc.recompute()
        self.assertTrue(fs.isValid(), fs.State)
        X = _X(fs)
        # every fold 0, measured by Surface.fold_angles (the panels' normals)
        rho = src.with_vertices(X).fold_angles
        self.assertLess(float(np.max(np.abs(rho))), 1e-9)
        self.assertLessEqual(panel_distance_error(src, X), 1e-9)
        # a sign slip still names the convention at a range that ends at 0
        fs.FoldAngle = 120.0
        self.assertIn("the driving fold is a mountain", fs.Proxy.last_refusal)

    def test_resimulates_when_source_changes(self):
        surf = api.make_surface(self.doc, "miura-folded")
        fs = api.make_fold_state(surf)
        h = fs.SourceHash
        X = _X(surf) * 2.0
        surf.Vertices = [FreeCAD.Vector(*p) for p in X]
        self.doc.recompute()
        fs.touch()
        self.doc.recompute()
        self.assertTrue(fs.isValid(), fs.State)
        self.assertNotEqual(fs.SourceHash, h)
        self.assertLessEqual(fs.Residual, 1e-9)


class TestImportShape(_DocCase):
    def _add(self, typ, name, data):
        o = self.doc.addObject(typ, name)
        if typ.startswith("Mesh"):
            o.Mesh = data
        else:
            o.Shape = data
        self.doc.recompute()
        return o

    def test_part_box(self):
        box = self._add("Part::Feature", "Box", Part.makeBox(10, 20, 30))
        obj = ims.import_object(box)
        self.assertTrue(is_surface_object(obj))
        s = surface_from_object(obj)
        self.assertEqual(s.n_panels, 6)
        self.assertEqual(s.n_vertices, 8)
        self.assertEqual(s.kind, "closed")
        self.assertEqual(len(s.boundary_edges), 0)
        self.assertAlmostEqual(sum(f.Area for f in obj.Shape.Faces), 2 * (200 + 300 + 600), 6)

    def test_mesh_of_box(self):
        shape = Part.makeBox(10, 20, 30)
        mesh = Mesh.Mesh(shape.tessellate(0.1))
        self.assertGreaterEqual(mesh.CountFacets, 12)
        mo = self._add("Mesh::Feature", "BoxMesh", mesh)
        obj = ims.import_object(mo)
        s = surface_from_object(obj)
        self.assertEqual(s.kind, "closed")
        self.assertEqual(s.n_panels, 6)
        self.assertLessEqual(float(np.max(s.planarity_error)), 1e-9 * s.scale)
        raw = ims.mesh_to_surface(mesh, merge_coplanar=False)
        self.assertEqual(raw.n_panels, mesh.CountFacets)
        self.assertEqual(raw.kind, "closed")

    def test_sphere_is_refused(self):
        sph = self._add("Part::Feature", "Ball", Part.makeSphere(5))
        names = [o.Name for o in self.doc.Objects]
        with self.assertRaises(InvalidSurfaceError) as cm:
            ims.import_object(sph)
        self.assertIn("Face1", str(cm.exception))
        self.assertIn("curved", str(cm.exception))
        self.assertEqual([o.Name for o in self.doc.Objects], names)

    def test_polygons_to_surface_merges(self):
        # two triangles given with duplicated points (1e-9 apart): one shared edge
        P = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 0, 1e-9), (0, 1, 0), (1, 1, 0)]
        s = ims.polygons_to_surface(P, [[0, 1, 2], [3, 5, 4]])
        self.assertEqual(s.n_vertices, 4)
        self.assertEqual(len(s.foldlines), 1)
        with self.assertRaises(InvalidSurfaceError):
            ims.polygons_to_surface(P, [[0, 2, 4]])  # 2 distinct points

    def test_old_import_path_keeps_its_names(self):
        """gui/import_shape.py, imported headless, still offers what it had (macros)."""
        from freecad_origami.gui import import_shape
        from freecad_origami.io import mesh
        self.assertIs(import_shape.import_object, ims.import_object)
        self.assertIs(import_shape.merge_points, mesh.merge_points)
        self.assertEqual(import_shape.MERGE_REL, mesh.MERGE_REL)
        self.assertEqual(import_shape.COMMAND_NAMES, ("Origami_ImportShape", "Origami_FoldState",
                                                      "Origami_ReciprocalFigure"))


if __name__ == "__main__":
    unittest.main()
