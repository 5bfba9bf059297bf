"""Tier 2: the ``OrigamiDesign`` document object inside FreeCAD (no GUI).

Run with ``ORIGAMI_APP_TESTS=test_design_app tests/app/run.sh`` (or through test_app, which
should import this module: see the report of the workbench issue).
"""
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

from freecad_origami.app import design_object as do
from freecad_origami.app.surface_object import make_surface_object
from freecad_origami.errors import SolverError

TOL = 1e-10


def _example():
    """The shaky-polyhedron example of paper §4 (snub dodecahedron), 20 mm edges; a small
    triangulated disk while core.generators is not there."""
    try:
        from freecad_origami.core import generators as gen
        s = gen.snub_dodecahedron()
    except ImportError:
        from freecad_origami.core.examples_basic import miura_ori
        s = miura_ori(3, 3, fold=0.5)
    return s.with_vertices(np.asarray(s.vertices) * (20.0 / s.scale))


def _X(obj):
    return np.array([(v.x, v.y, v.z) for v in obj.Vertices])


def _equilibrium(obj):
    """Independent check of Eq. 11: max_v |Σ_u w_uv (x_u − x_v)| over interior vertices
    (dimensionless: w ~ 1/length), computed from the stored properties only."""
    s = do.surface_from_design(obj)
    X = _X(obj)
    W = np.asarray(list(obj.Weights))
    uv = s.foldline_vertices
    f = np.zeros_like(X)
    np.add.at(f, uv[:, 0], W[:, None] * (X[uv[:, 1]] - X[uv[:, 0]]))
    np.add.at(f, uv[:, 1], W[:, None] * (X[uv[:, 0]] - X[uv[:, 1]]))
    return float(np.abs(f[s.interior_vertices]).max()), float(np.abs(W).max())


class _DocCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-design-")
        self.doc = FreeCAD.newDocument("OrigamiDesignTest")
        self.doc.UndoMode = 1
        self.base = make_surface_object(self.doc, _example())
        self.obj = do.make_design_object(self.doc, self.base)

    def tearDown(self):
        for name in list(FreeCAD.listDocuments()):
            if name.startswith("OrigamiDesignTest"):
                FreeCAD.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)


class TestDesignObject(_DocCase):
    def test_made_from_surface_not_solved(self):
        obj = self.obj
        self.assertTrue(do.is_design_object(obj))
        self.assertEqual(obj.Base, self.base)
        self.assertEqual(obj.Status, "not solved")
        self.assertEqual(len(obj.Weights), 0)
        self.assertEqual(len(obj.Vertices), self.base.NumVertices)
        self.assertEqual(len(obj.Shape.Faces), self.base.NumPanels)
        self.assertEqual(obj.SchemaVersion, do.SCHEMA_VERSION)
        self.assertTrue(obj.Planarity and obj.HoleClosure)
        self.assertEqual(len(obj.ReciprocalSegments), 0)

    def test_solve_recompute_save_reopen(self):
        obj = self.obj
        X0 = _X(obj)
        n_undo = self.doc.UndoCount
        res = do.solve(obj)
        self.assertTrue(res.success, res.message)
        self.assertTrue(obj.Status.startswith("solved"), obj.Status)
        self.assertLessEqual(obj.Residual, TOL)
        self.assertGreater(obj.SolveTime, 0.0)
        s = do.surface_from_design(obj)
        self.assertEqual(len(obj.Weights), len(s.foldlines))
        # the shape moved (the convex snub has no flexible state) and is still planar
        self.assertGreater(np.abs(_X(obj) - X0).max(), 1e-3)
        self.assertLessEqual(s.planarity_error.max(), 1e-9 * s.scale)
        # Eq. 11 checked independently; weights nonzero, signs as assigned (Eq. 12)
        eq, wmax = _equilibrium(obj)
        self.assertLessEqual(eq, 1e-9 * wmax * s.scale)
        W = np.asarray(list(obj.Weights))
        letters = s.assignment[s.foldlines]
        self.assertTrue((W[letters == "V"] > 0).all() and (W[letters == "M"] < 0).all())
        if s.n_vertices == 60:  # the snub dodecahedron: one first-order mode (paper §4)
            self.assertEqual(obj.FirstOrderModes, 1)
        # the state rebuilt from the object satisfies the constraints
        st = do.design_state_from_object(obj)
        self.assertLessEqual(st.max_residual(), TOL)
        # one undo step
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        self.assertTrue(self.doc.UndoNames[0].startswith("Solve"), self.doc.UndoNames)
        # shape and reciprocal figure recomputed
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual(len(obj.Shape.Faces), s.n_panels)
        self.assertEqual(len(obj.ReciprocalSegments), 2 * len(s.foldlines))
        self.assertLessEqual(obj.ReciprocalClosure, 1e-8)
        self.assertGreaterEqual(obj.ReciprocalClosure, 0.0)
        # save, reopen: identical data
        keep = {p: getattr(obj, p) for p in ("Weights", "PanelSizes", "PanelIndices",
                                             "EdgeVertices", "Assignment", "FixedVertices",
                                             "Planarity", "Developability", "FlatFoldability",
                                             "HoleClosure", "FlatSecondOrder", "Residual", "U",
                                             "FirstOrderModes", "Rank", "Status", "Reference")}
        Xs = _X(obj)
        path = os.path.join(self.tmp, "design.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        obj = self.doc.getObject("Design")
        self.assertTrue(do.is_design_object(obj))
        self.assertEqual(obj.Base.Name, "Surface")
        for p, v in keep.items():
            if p in ("Residual", "U"):  # PropertyFloat is saved as text with a few digits
                self.assertAlmostEqual(getattr(obj, p), v, delta=max(1e-3 * abs(v), 1e-15), msg=p)
            else:
                self.assertEqual(getattr(obj, p), v, p)
        np.testing.assert_array_equal(_X(obj), Xs)
        st2 = do.design_state_from_object(obj)
        self.assertLessEqual(st2.max_residual(), TOL)
        np.testing.assert_array_equal(st2.W, st.W)
        obj.touch()
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.State)
        self.assertEqual(len(obj.Shape.Faces), s.n_panels)

    def test_undo_restores_unsolved(self):
        obj = self.obj
        X0 = _X(obj)
        do.solve(obj)
        self.doc.undo()
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertEqual(len(obj.Weights), 0)
        self.assertEqual(obj.Status, "not solved")

    def test_failed_solve_leaves_document_unchanged(self):
        obj = self.obj
        do.solve(obj)
        obj.FixedVertices = list(range(len(obj.Vertices)))  # nothing may move …
        obj.Developability = True  # … and the polyhedron would have to become developable
        self.doc.recompute()
        before = {p: getattr(obj, p) for p in ("Weights", "Residual", "U", "FirstOrderModes",
                                               "ReciprocalSegments", "Reference")}
        X = _X(obj)
        n_undo = self.doc.UndoCount
        faces = len(obj.Shape.Faces)
        with self.assertRaises(SolverError) as ctx:
            do.solve(obj)
        self.assertIn(obj.Label, str(ctx.exception))
        np.testing.assert_array_equal(_X(obj), X)
        for p, v in before.items():
            self.assertEqual(getattr(obj, p), v, p)
        self.assertEqual(self.doc.UndoCount, n_undo)
        self.assertEqual(len(obj.Shape.Faces), faces)
        self.assertTrue(obj.Status.startswith("failed:"), obj.Status)
        self.assertIn("residual", obj.Status)

    def test_bad_topology_names_the_property(self):
        obj = self.obj
        idx = list(obj.PanelIndices)
        idx[3] = 999
        obj.PanelIndices = idx
        with self.assertRaises(SolverError) as ctx:
            do.solve(obj)
        self.assertIn("PanelIndices[3] = 999", str(ctx.exception))
        self.assertTrue(obj.Status.startswith("failed:"))

    def test_state_round_trip_and_migration(self):
        obj = self.obj
        do.solve(obj)
        st = do.design_state_from_object(obj)
        st2 = st.with_X(st.X + 0.0)
        do.write_design_state(obj, st2)
        st3 = do.design_state_from_object(obj)
        np.testing.assert_array_equal(st3.X, st.X)
        np.testing.assert_array_equal(st3.W, st.W)
        self.assertEqual(st3.ref_length, st.ref_length)
        self.assertEqual(do.ref_length(obj), st.ref_length)
        # migration: a file without newer properties gets them with defaults, twice is a no-op
        obj.removeProperty("Rate")
        obj.SchemaVersion = 0
        do.migrate(obj)
        do.migrate(obj)
        self.assertEqual(obj.Rate, 1.0)
        self.assertEqual(obj.SchemaVersion, do.SCHEMA_VERSION)


class TestDragSession(_DocCase):
    def test_drag_commit_is_one_undo_step(self):
        obj = self.obj
        do.solve(obj)
        obj.FixedVertices = [5, 6]
        self.doc.recompute()
        X0 = _X(obj)
        n_undo = self.doc.UndoCount
        ses = do.DragSession(obj)
        ses.radius = 1.5 * do.ref_length(obj)
        ses.begin([0, 1])
        target = X0[0] + np.array([4.0, 1.0, -2.0])
        oks = [ses.step(target) for _ in range(30)]
        # the shaky snub's edge (0, 5) starts at 166°: a few steps fold it to 180° and the
        # drag guard (issue 11) rejects the steps that would carry it through
        self.assertGreaterEqual(sum(bool(r and r.success) for r in oks), 3)
        for r in oks:
            if r is not None and not r.success:
                self.assertIn("through ±180°", r.message)
        # nothing written during the drag
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertEqual(self.doc.UndoCount, n_undo)
        self.assertTrue(ses.commit())
        X1 = _X(obj)
        self.assertLess(np.linalg.norm(X1[0] - target), np.linalg.norm(X0[0] - target) - 1.0)
        np.testing.assert_allclose(X1[[5, 6]], X0[[5, 6]], atol=1e-9 * do.ref_length(obj))
        st = do.design_state_from_object(obj)
        self.assertLessEqual(st.max_residual(), TOL)
        from freecad_origami.core.folding import panels_interpenetrate
        self.assertIsNone(panels_interpenetrate(st.current_surface(), st.X))
        eq, wmax = _equilibrium(obj)
        self.assertLessEqual(eq, 1e-9 * wmax * do.ref_length(obj))
        self.assertEqual(self.doc.UndoCount, n_undo + 1)
        self.assertEqual(self.doc.UndoNames[0], "Drag vertices")
        self.doc.undo()
        np.testing.assert_array_equal(_X(obj), X0)

    def test_cancel_writes_nothing_and_weights(self):
        obj = self.obj
        do.solve(obj)
        X0 = _X(obj)
        ses = do.DragSession(obj)
        ses.begin([3])
        ses.step(X0[3] + 2.0)
        self.assertTrue(ses.moved)
        st0 = ses.cancel()
        np.testing.assert_array_equal(st0.X, X0)
        np.testing.assert_array_equal(_X(obj), X0)
        self.assertFalse(ses.commit())
        w = do.neighbourhood_weights(X0, [3], 2 * do.ref_length(obj), fixed=[4])
        self.assertEqual(w[3], 1.0)
        self.assertEqual(w[4], 0.0)
        d = np.linalg.norm(X0 - X0[3], axis=1)
        self.assertTrue((w[d >= 2 * do.ref_length(obj)] == 0).all())
        inside = (d > 0) & (d < 2 * do.ref_length(obj))
        inside[4] = False
        self.assertTrue(((w[inside] > 0) & (w[inside] < 1)).all())


class TestPanelDragCost(_DocCase):
    """Issue 16: the drag panel's long steps keep the cached factor of K, and the counts the
    object shows after a drag come from the sparse mode count, equal to the dense SVD."""

    def test_long_steps_keep_the_factor_and_the_mode_count_matches(self):
        from freecad_origami.core.generators import miura
        from freecad_origami.core.solver import weight_modes
        obj = do.make_design_object(self.doc, surface=miura(9, 9, H=0.5), name="Miura")
        do.solve(obj)
        X0 = _X(obj)
        v = len(X0) // 2 + 2
        direction = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
        counts = {}
        for chords in (None, 4):
            ses = do.DragSession(obj)
            if chords is not None:
                ses.max_chord_iterations = chords
            ses.begin([v])
            target = X0[v] + 5.0 * do.ref_length(obj) * direction  # far ahead
            refactorized = 0
            for _ in range(12):
                r = ses.step(target)
                self.assertTrue(r.success, r.message)
                self.assertTrue(ses.limited)  # every step a full quarter edge
                self.assertLessEqual(r.state.max_residual(), TOL)
                refactorized += r.refactorized
            self.assertGreater(np.linalg.norm(ses.state.X[v] - X0[v]),
                               0.2 * do.ref_length(obj))
            counts[chords] = refactorized
            if chords is None:
                st = ses.state
                self.assertTrue(ses.commit())
                self.assertEqual(obj.FirstOrderModes, weight_modes(st)[0])
                self.assertGreaterEqual(obj.FirstOrderModes, 1)
            else:
                ses.cancel()
        self.assertLessEqual(counts[None], 3)   # the panel's limit: the factor is kept
        # the solver's default refactorises at least as often (≥ 6 of 12 before the drag
        # path's secant predictor, core/drag.py _DragPath; 4 with it; 1 since the corrector
        # mixes its corrections along a path, as often as the panel's own limit)
        self.assertGreaterEqual(counts[4], counts[None])


GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden_design")


def make_golden(folder=GOLDEN):
    """Write the golden file of this schema version (run once per release, by hand):
    ``ORIGAMI_MAKE_GOLDEN=1 freecadcmd -t test_design_app.TestDesignGolden``."""
    os.makedirs(folder, exist_ok=True)
    ver = ".".join(FreeCAD.Version()[:2])
    doc = FreeCAD.newDocument("OrigamiDesignGolden")
    base = make_surface_object(doc, _example())
    obj = do.make_design_object(doc, base)
    do.solve(obj)
    obj.FixedVertices = [1, 2]
    doc.recompute()
    path = os.path.join(folder, f"design_schema{do.SCHEMA_VERSION}_freecad{ver}.FCStd")
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    return path


class TestDesignGolden(unittest.TestCase):
    """Designs saved by earlier releases still open, migrate and satisfy their constraints."""

    def test_golden_designs_restore(self):
        if os.environ.get("ORIGAMI_MAKE_GOLDEN"):
            print("\nwrote", make_golden())
        files = sorted(f for f in os.listdir(GOLDEN) if f.endswith(".FCStd")) \
            if os.path.isdir(GOLDEN) else []
        self.assertTrue(files, f"no golden design files in {GOLDEN}")
        for fn in files:
            doc = FreeCAD.openDocument(os.path.join(GOLDEN, fn))
            try:
                obj = doc.getObject("Design")
                self.assertTrue(do.is_design_object(obj), fn)
                self.assertEqual(obj.SchemaVersion, do.SCHEMA_VERSION, fn)
                self.assertEqual(list(obj.FixedVertices), [1, 2], fn)
                self.assertTrue(obj.Status.startswith("solved"), (fn, obj.Status))
                st = do.design_state_from_object(obj)
                self.assertLessEqual(st.max_residual(), TOL, fn)
                obj.touch()
                doc.recompute()
                self.assertTrue(obj.isValid(), (fn, obj.State))
                self.assertEqual(len(obj.Shape.Faces), len(obj.PanelSizes), fn)
                self.assertEqual(len(obj.ReciprocalSegments), 2 * len(obj.Weights), fn)
            finally:
                FreeCAD.closeDocument(doc.Name)


if __name__ == "__main__":
    unittest.main()
