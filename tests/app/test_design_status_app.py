"""Tier 2 (issue 14): a design with no first-order mode is a failure in FreeCAD's Status, not
"solved … 0 first-order mode(s)".

Run with ``ORIGAMI_APP_TESTS=test_design_status_app tests/app/run.sh``.
"""
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD: these tests need freecadcmd
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

import numpy as np

from freecad_origami.app import design_object as do
from freecad_origami.app.surface_object import make_surface_object
from freecad_origami.core.surface import Surface
from freecad_origami.errors import SolverError


def _cube():
    """A unit cube with no mountain/valley assignment: w = 0 satisfies Eq. 11."""
    X = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                  [1, 1, 1], [0, 1, 1]], float) * 10.0
    P = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return Surface(X, P, name="cube")


class TestNoModeDesign(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("OrigamiStatusTest")
        self.doc.UndoMode = 1
        self.obj = do.make_design_object(self.doc, make_surface_object(self.doc, _cube()))

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def test_zero_modes_is_a_failure_and_changes_nothing(self):
        obj = self.obj
        n_undo = self.doc.UndoCount
        with self.assertRaises(SolverError) as ctx:
            do.solve(obj)
        self.assertIn("no flexible form found", str(ctx.exception))
        self.assertTrue(obj.Status.startswith("failed:"), obj.Status)
        self.assertIn("no flexible form found", obj.Status)
        self.assertNotIn("solved", obj.Status)
        self.assertEqual(len(obj.Weights), 0)
        self.assertEqual(self.doc.UndoCount, n_undo)


if __name__ == "__main__":
    unittest.main()
