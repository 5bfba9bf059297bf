"""Tier 2: the document-object layer inside FreeCAD (no GUI).

Run with ``tests/app/run.sh`` (it links the checkout as a Mod and calls
``freecadcmd -t test_app`` with this folder on PYTHONPATH).
"""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

import FreeCAD
import Part

import numpy as np

import freecad_origami
from freecad_origami.app import surface_object as so
from freecad_origami.core.examples_basic import miura_ori
from freecad_origami.core.surface import Surface


def _vectors(obj):
    return [(v.x, v.y, v.z) for v in obj.Vertices]


def _panels(obj):
    sizes, idx = list(obj.PanelSizes), list(obj.PanelIndices)
    out, k = [], 0
    for s in sizes:
        out.append(tuple(idx[k:k + s]))
        k += s
    return out


def _same_floats(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


class _DocCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-app-")
        self.doc = FreeCAD.newDocument("OrigamiAppTest")

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiAppTest"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)


class TestEnvironment(unittest.TestCase):
    def test_package_imports_inside_freecad(self):
        import scipy
        import freecad_origami.core.surface  # noqa: F401
        import freecad_origami.app.surface_object  # noqa: F401
        print(f"\nFreeCAD {'.'.join(FreeCAD.Version()[:3])}, Python {sys.version.split()[0]}, "
              f"numpy {np.__version__}, scipy {scipy.__version__}, "
              f"freecad_origami {freecad_origami.__version__} from {freecad_origami.PACKAGE_DIR}")
        self.assertFalse(FreeCAD.GuiUp)
        self.assertTrue(os.path.isfile(os.path.join(freecad_origami.ROOT_DIR, "InitGui.py")))
        for icon in ("Origami_Workbench.svg", "Origami_ImportSurface.svg",
                     "Origami_NewExample.svg", "OrigamiSurface.svg"):
            self.assertTrue(os.path.isfile(os.path.join(freecad_origami.ICONS_DIR, icon)), icon)

    def test_app_layer_does_not_import_the_gui(self):
        self.assertNotIn("FreeCADGui", sys.modules)
        self.assertNotIn("freecad_origami.gui", sys.modules)


class TestMiuraExample(unittest.TestCase):
    def test_flat_pattern_counts_and_flat_foldability(self):
        s = miura_ori(4, 4)
        self.assertEqual((s.n_vertices, s.n_panels, len(s.edges), len(s.foldlines)),
                         (25, 16, 40, 24))
        self.assertEqual(s.kind, "disk")
        self.assertTrue(s.is_flat)
        letters = s.assignment
        self.assertTrue(np.all(letters[s.boundary_edges] == "B"))
        self.assertTrue(set(letters[s.foldlines]) <= {"M", "V"})
        # Maekawa |M − V| = 2 and Kawasaki at every interior vertex
        for v in s.interior_vertices:
            at = (s.edges[:, 0] == v) | (s.edges[:, 1] == v)
            m, vv = int(np.sum(letters[at] == "M")), int(np.sum(letters[at] == "V"))
            self.assertEqual(abs(m - vv), 2, f"vertex {v}: {m} M, {vv} V")
        self.assertLess(np.nanmax(s.kawasaki_error()), 1e-12)
        self.assertLess(np.max(np.abs(s.angle_defects[s.interior_vertices])), 1e-12)

    def test_folded_state_is_isometric_and_matches_assignment(self):
        flat = miura_ori(4, 4)
        for fold in (0.3, 0.6, 0.9):
            s = miura_ori(4, 4, fold=fold)
            self.assertLess(np.max(np.abs(s.edge_lengths - flat.edge_lengths)), 1e-12)
            self.assertLess(np.max(np.abs(s.sector_angles - flat.sector_angles)), 1e-12)
            self.assertLess(s.planarity_error.max(), 1e-12)
            self.assertFalse(s.is_flat)
            rho = s.fold_angles[s.foldlines]
            a = s.assignment[s.foldlines]
            self.assertTrue(np.all(rho[a == "M"] < 0) and np.all(rho[a == "V"] > 0), fold)


class TestSurfaceObject(_DocCase):
    def test_create_recompute_shape(self):
        s = miura_ori(4, 4)
        obj = so.make_surface_object(self.doc, s)
        self.assertTrue(so.is_surface_object(obj))
        self.assertTrue(obj.isValid(), obj.State)
        self.assertNotIn("Touched", obj.State)
        shape = obj.Shape
        self.assertTrue(shape.isValid())
        self.assertEqual(shape.ShapeType, "Compound")
        self.assertEqual(len(shape.Faces), s.n_panels)
        self.assertEqual(len(shape.Edges), len(s.edges))  # edges shared between panels
        # face normals follow the panels' orientation (+z for a flat pattern)
        for face in shape.Faces:
            self.assertGreater(face.normalAt(0, 0).z, 0.999)
        # neighbouring faces share one edge: sewing finds nothing left to join
        shell = Part.Shell(shape.Faces)
        self.assertTrue(shell.isValid())
        self.assertEqual(len(shell.Edges), len(s.edges))
        self.assertAlmostEqual(shape.Area, float(s.panel_areas.sum()), delta=1e-9 * shape.Area)
        self.assertEqual((obj.NumVertices, obj.NumPanels, obj.NumEdges, obj.NumFoldlines,
                          obj.NumHoles, obj.Kind), (25, 16, 40, 24, 0, "disk"))
        self.assertEqual(obj.Label, "Miura-ori")
        self.assertEqual(obj.SchemaVersion, so.SCHEMA_VERSION)
        self.assertEqual(obj.getEditorMode("SchemaVersion"), ["Hidden"])
        self.assertEqual(obj.getEditorMode("NumPanels"), ["ReadOnly"])
        self.assertEqual(len(obj.Assignment), len(s.edges))

    def test_object_round_trips_the_surface(self):
        s = miura_ori(3, 5, fold=0.5)
        obj = so.make_surface_object(self.doc, s, label="folded")
        back = so.surface_from_object(obj)
        self.assertEqual(back.name, "folded")
        np.testing.assert_array_equal(back.vertices, s.vertices)
        self.assertEqual([tuple(p) for p in back.panels], [tuple(p) for p in s.panels])
        np.testing.assert_array_equal(back.edges, s.edges)
        np.testing.assert_array_equal(back.assignment, s.assignment)
        # border edges do not fold: stored as 0 (issue 13: the property editor showed nan)
        want = np.where(np.isnan(s.fold_angle) & (s.assignment == "B"), 0.0, s.fold_angle)
        self.assertTrue(_same_floats(back.fold_angle, want))
        self.assertFalse(np.isnan(np.asarray(obj.FoldAngles)[s.assignment == "B"]).any())
        # folded shape: same area as the flat pattern (isometry), one face per panel
        self.assertAlmostEqual(obj.Shape.Area, float(miura_ori(3, 5).panel_areas.sum()),
                               delta=1e-9 * obj.Shape.Area)
        self.assertEqual(len(obj.Shape.Faces), 15)

    def test_mixed_panels_and_hole(self):
        # a square ring of 4 quads around a square hole, plus a triangle on one side
        X = [(0, 0), (3, 0), (3, 3), (0, 3), (1, 1), (2, 1), (2, 2), (1, 2), (1.5, -1)]
        P = [(0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7), (0, 8, 1)]
        s = Surface(X, P, assignment={(0, 4): "M", (1, 5): "V"}, name="ring")
        obj = so.make_surface_object(self.doc, s)
        self.assertEqual((obj.NumPanels, obj.NumHoles, obj.Kind), (5, 1, "disk with holes"))
        self.assertEqual(len(obj.Shape.Faces), 5)
        self.assertAlmostEqual(obj.Shape.Area, 9 - 1 + 1.5, delta=1e-9)
        back = so.surface_from_object(obj)
        self.assertEqual(back.assignment[back.edge_index(0, 4)], "M")
        self.assertEqual(back.assignment[back.edge_index(1, 5)], "V")

    def test_non_planar_panel_becomes_a_triangle_fan(self):
        X = [(0, 0, 0), (1, 0, 0), (1, 1, 0.3), (0, 1, 0), (2, 0, 0), (2, 1, 0)]
        s = Surface(X, [(0, 1, 2, 3), (1, 4, 5, 2)], validate=False, name="warped")
        obj = so.make_surface_object(self.doc, s)
        self.assertTrue(obj.isValid())
        self.assertEqual(len(obj.Shape.Faces), 4)  # each warped quad: 2 triangles
        tri = lambda a, b, c: 0.5 * np.linalg.norm(np.cross(np.subtract(b, a), np.subtract(c, a)))
        want = (tri(X[0], X[1], X[2]) + tri(X[0], X[2], X[3])
                + tri(X[1], X[4], X[5]) + tri(X[1], X[5], X[2]))
        self.assertAlmostEqual(obj.Shape.Area, want, delta=1e-9)

    def test_external_fold_files(self):
        from freecad_origami import io
        shared = os.environ.get("ORIGAMI_SHARED") or os.path.join(
            os.path.dirname(os.path.realpath(freecad_origami.ROOT_DIR)), "shared")
        base = os.path.join(shared, "data", "external") + "/"
        self.assertTrue(os.path.isdir(base), f"{base} missing (set ORIGAMI_SHARED)")
        for name, nv, nf in (("fold-spec/simple.fold", 6, 4), ("fold-spec/box.fold", 39, 42),
                             ("origami-simulator/miura-ori.svg", None, None)):
            s = io.read(base + name)
            obj = so.make_surface_object(self.doc, s, source_file=base + name)
            self.assertTrue(obj.isValid(), name)
            if nv is not None:
                self.assertEqual((obj.NumVertices, obj.NumPanels), (nv, nf), name)
            self.assertEqual(len(obj.Shape.Faces), s.n_panels, name)
            self.assertAlmostEqual(obj.Shape.Area, float(s.panel_areas.sum()),
                                   delta=1e-9 * obj.Shape.Area, msg=name)
            back = so.surface_from_object(obj)
            np.testing.assert_array_equal(back.assignment, s.assignment)

    def test_save_close_reopen(self):
        s = miura_ori(4, 4)
        obj = so.make_surface_object(self.doc, s)
        obj.SourceFile = ""  # nothing to embed
        verts, panels = _vectors(obj), _panels(obj)
        assignment, angles, edges = obj.Assignment, list(obj.FoldAngles), list(obj.EdgeVertices)
        # border edges do not fold: 0, never the property editor's nan (issue 13 item 9)
        self.assertFalse(any(math.isnan(a) for a, c in zip(angles, assignment) if c == "B"))
        self.assertTrue(any(a == 0.0 for a, c in zip(angles, assignment) if c == "B"))
        name = obj.Name
        path = os.path.join(self.tmp, "miura.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.assertTrue(os.path.getsize(path) > 0)
        doc = FreeCAD.openDocument(path)
        try:
            obj = doc.getObject(name)
            self.assertIsNotNone(obj)
            self.assertTrue(so.is_surface_object(obj), "proxy not restored")
            self.assertEqual(_vectors(obj), verts)
            self.assertEqual(_panels(obj), panels)
            self.assertEqual(obj.Assignment, assignment)
            self.assertEqual(list(obj.EdgeVertices), edges)
            self.assertTrue(_same_floats(list(obj.FoldAngles), angles))
            self.assertEqual(obj.SchemaVersion, so.SCHEMA_VERSION)
            obj.touch()
            doc.recompute()
            self.assertTrue(obj.isValid(), obj.State)
            self.assertEqual(len(obj.Shape.Faces), 16)
            self.assertAlmostEqual(obj.Shape.Area, float(s.panel_areas.sum()), delta=1e-9)
            back = so.surface_from_object(obj)
            np.testing.assert_array_equal(back.vertices, s.vertices)
            np.testing.assert_array_equal(back.assignment, s.assignment)
        finally:
            FreeCAD.closeDocument(doc.Name)

    def test_migration_from_schema_0_is_idempotent(self):
        s = miura_ori(2, 2)
        obj = so.make_surface_object(self.doc, s)
        edges = list(obj.EdgeVertices)
        # a version-0 object: no EdgeVertices, no SchemaVersion, letters aligned with edges
        obj.removeProperty("EdgeVertices")
        obj.removeProperty("SchemaVersion")
        so.migrate(obj)
        self.assertEqual(list(obj.EdgeVertices), edges)
        self.assertEqual(obj.SchemaVersion, so.SCHEMA_VERSION)
        props = sorted(obj.PropertiesList)
        so.migrate(obj)
        self.assertEqual(sorted(obj.PropertiesList), props)
        self.assertEqual(list(obj.EdgeVertices), edges)
        self.doc.recompute()
        self.assertTrue(obj.isValid())
        np.testing.assert_array_equal(so.surface_from_object(obj).assignment, s.assignment)

    def test_make_rejects_non_surface_without_touching_the_document(self):
        n = len(self.doc.Objects)
        with self.assertRaises(TypeError):
            so.make_surface_object(self.doc, {"vertices": []})
        self.assertEqual(len(self.doc.Objects), n)

    def test_inconsistent_properties_raise_clear_errors(self):
        obj = so.make_surface_object(self.doc, miura_ori(2, 2))
        cases = [
            ("PanelSizes", lambda o: setattr(o, "PanelSizes", list(o.PanelSizes)[:-1]),
             "PanelSizes add up to"),
            ("PanelIndices", lambda o: setattr(o, "PanelIndices", [99] + list(o.PanelIndices)[1:]),
             "PanelIndices[0] = 99"),
            ("Assignment", lambda o: setattr(o, "Assignment", "X" + o.Assignment[1:]),
             "Assignment letter 0 is 'X'"),
            ("Assignment", lambda o: setattr(o, "Assignment", o.Assignment[:-1]),
             "Assignment has"),
            ("EdgeVertices", lambda o: setattr(o, "EdgeVertices", [0, 8] + list(o.EdgeVertices)[2:]),
             "is not an edge of the panels"),
            ("FoldAngles", lambda o: setattr(o, "FoldAngles", [1.0]), "FoldAngles has 1 values"),
            ("FoldAngles", lambda o: setattr(o, "FoldAngles", [200.0] * (len(o.EdgeVertices) // 2)),
             "FoldAngles[0] must be in [-180°, 180°], got 200°"),
            ("EdgeVertices", lambda o: setattr(o, "EdgeVertices", list(o.EdgeVertices)[:2] * 2
                                               + list(o.EdgeVertices)[4:]), "is listed twice"),
        ]
        for prop, spoil, message in cases:
            good = getattr(obj, prop)
            spoil(obj)
            with self.assertRaises(freecad_origami.InvalidSurfaceError) as ctx:
                so.surface_from_object(obj)
            self.assertIn(message, str(ctx.exception), prop)
            self.assertIn("OrigamiSurface 'Miura-ori'", str(ctx.exception))
            setattr(obj, prop, good)
        self.doc.recompute()
        self.assertTrue(obj.isValid())


class TestGoldenFiles(unittest.TestCase):
    """Files saved by earlier releases (tests/app/golden, written by make_golden.py) still
    open, migrate to the current schema and recompute to the same surfaces."""

    GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden")
    EXPECTED = {
        "Flat": lambda: miura_ori(4, 4),
        "Folded": lambda: miura_ori(4, 4, fold=0.5),
        "Small": lambda: miura_ori(2, 3, a=10, b=15, angle=70),
    }

    def test_golden_files_restore(self):
        files = sorted(f for f in os.listdir(self.GOLDEN) if f.endswith(".FCStd"))
        self.assertTrue(files, "no golden files")
        for fn in files:
            doc = FreeCAD.openDocument(os.path.join(self.GOLDEN, fn))
            try:
                for name, build in self.EXPECTED.items():
                    obj = doc.getObject(name)
                    self.assertIsNotNone(obj, (fn, name))
                    self.assertTrue(so.is_surface_object(obj), (fn, name))
                    self.assertEqual(obj.SchemaVersion, so.SCHEMA_VERSION, (fn, name))
                    want = build()
                    got = so.surface_from_object(obj)
                    np.testing.assert_allclose(got.vertices, want.vertices, rtol=0, atol=1e-12)
                    np.testing.assert_array_equal(got.assignment, want.assignment)
                    self.assertTrue(_same_floats(got.fold_angle, want.fold_angle))
                    obj.touch()
                doc.recompute()
                for name, build in self.EXPECTED.items():
                    obj = doc.getObject(name)
                    self.assertTrue(obj.isValid(), (fn, name, obj.State))
                    self.assertEqual(len(obj.Shape.Faces), build().n_panels)
            finally:
                FreeCAD.closeDocument(doc.Name)


class TestRecomputeFailureInFreeCAD(unittest.TestCase):
    """Bad data during a real recompute: FreeCAD marks the object invalid, reports the error,
    keeps the previous shape and the other properties, and does not crash.

    Runs in a child freecadcmd: FreeCAD prints the (expected) Python traceback of the failed
    execute(), which must not appear in this tier's log.
    """

    SCRIPT = textwrap.dedent("""
        import sys, json
        sys.path.insert(0, {root!r})
        import FreeCAD
        from freecad_origami.app.surface_object import make_surface_object
        from freecad_origami.core.examples_basic import miura_ori
        doc = FreeCAD.newDocument("Bad")
        obj = make_surface_object(doc, miura_ori(4, 4))
        before = dict(verts=len(obj.Vertices), letters=obj.Assignment, faces=len(obj.Shape.Faces))
        idx = list(obj.PanelIndices); idx[5] = 99; obj.PanelIndices = idx
        doc.recompute()
        after = dict(verts=len(obj.Vertices), letters=obj.Assignment, faces=len(obj.Shape.Faces))
        print("RESULT " + json.dumps(dict(state=obj.State, valid=obj.isValid(),
              same=before == after, faces=after["faces"])))
        idx[5] = {good}; obj.PanelIndices = idx
        doc.recompute()
        n = len(doc.Objects)
        from freecad_origami.core.surface import Surface
        from freecad_origami.errors import InvalidSurfaceError
        broken = Surface([(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1, 2, 3)], validate=False)
        broken._vertices = broken._vertices.copy(); broken._vertices[2] = float("nan")
        try:
            make_surface_object(doc, broken, name="Broken")
            refused = False
        except InvalidSurfaceError as exc:
            refused = "Broken" in str(exc) or "vertex 2" in str(exc)
        print("FIXED " + json.dumps(dict(state=obj.State, valid=obj.isValid(), refused=refused,
              unchanged=len(doc.Objects) == n)))
    """)

    def test_bad_panel_index_marks_object_invalid(self):
        exe = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
        self.assertIsNotNone(exe, "freecadcmd not found")
        good = miura_ori(4, 4).panels[1][1]
        tmp = tempfile.mkdtemp(prefix="origami-bad-")
        try:
            script = os.path.join(tmp, "bad.py")
            with open(script, "w") as fh:
                fh.write(self.SCRIPT.format(root=freecad_origami.ROOT_DIR, good=int(good)))
            res = subprocess.run([exe, script], capture_output=True, text=True, timeout=300,
                                 cwd=tmp)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        out = res.stdout + res.stderr
        self.assertEqual(res.returncode, 0, out[-2000:])
        import json
        lines = [l for l in out.splitlines() if "RESULT " in l or "FIXED " in l]
        self.assertEqual(len(lines), 2, out[-2000:])
        r = json.loads(lines[0].split("RESULT ", 1)[1])
        f = json.loads(lines[1].split("FIXED ", 1)[1])
        self.assertIn("Invalid", r["state"])
        self.assertFalse(r["valid"])
        self.assertTrue(r["same"], "a failed recompute changed the object's data")
        self.assertEqual(r["faces"], 16)
        self.assertIn("Origami: OrigamiSurface 'Miura-ori': PanelIndices[5] = 99 (panel 1) "
                      "is out of range", out)
        self.assertTrue(f["valid"], f)
        self.assertTrue(f["refused"], f)  # make_surface_object raised a clear error ...
        self.assertTrue(f["unchanged"], f)  # ... and removed its half-made object


if __name__ == "__main__":
    unittest.main()
