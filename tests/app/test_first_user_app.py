"""Tier 2: what a first user found in FreeCAD, headless (session 7).

* A HingeGap (or Kerf) wider than the narrowest panel is refused when it is typed, in one
  line naming the property and the largest value these panels allow; a later recompute of
  the document says nothing more about it.
* A design made from a flat, flat-foldable crease pattern gets the constraints the CLI's
  ``design --from`` gives it (developable and flat-foldable at every interior vertex), so
  solving and dragging it keep Kawasaki's theorem.

Run with ``ORIGAMI_APP_TESTS=test_first_user_app tests/app/run.sh``.
"""
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD: these tests need freecadcmd
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

import numpy as np

from freecad_origami.app import api
from freecad_origami.app import design_object as do

#: Kawasaki and 2π sums after a solve / drag (radians)
ANGLE_TOL = 1e-7


def _sector_sums(obj):
    """(max |Σθ − 2π|, max |Σ alternate θ − π|) over the interior vertices of the design
    ``obj``, computed here from its Vertices and PanelIndices (not by the solver)."""
    s = do.surface_from_design(obj)
    X = np.array([(v.x, v.y, v.z) for v in obj.Vertices])
    angles = {}
    for panel in s.panels:
        k = len(panel)
        for j in range(k):
            v, a, b = panel[j], panel[j - 1], panel[(j + 1) % k]
            e1, e2 = X[a] - X[v], X[b] - X[v]
            c = np.dot(e1, e2) / (np.linalg.norm(e1) * np.linalg.norm(e2))
            angles.setdefault(int(v), []).append((int(a), int(b), float(np.arccos(np.clip(c, -1, 1)))))
    dev = kaw = 0.0
    for v in s.interior_vertices:
        sectors = angles[int(v)]
        # order the sectors around v: each sector (a, b) is followed by the one starting at b
        nxt = {a: (b, t) for a, b, t in sectors}
        start = sectors[0][0]
        order, cur = [], start
        for _ in sectors:
            cur, t = nxt[cur]
            order.append(t)
        dev = max(dev, abs(sum(order) - 2 * np.pi))
        kaw = max(kaw, abs(sum(order[0::2]) - np.pi))
    return dev, kaw


class _Doc(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("OrigamiFirstUser")

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)


class TestHingeGapTooWide(_Doc):
    def setUp(self):
        super().setUp()
        self.design = api.make_design(self.doc, "miura-folded")
        self.thick = api.make_thick_panels(self.design, thickness=1.0)
        self.gap = self.thick.HingeGap.Value

    def test_typed_gap_wider_than_a_panel_is_refused_in_one_line(self):
        from freecad_origami.fabrication.thick import narrowest_panel
        i, width = narrowest_panel(do.surface_from_design(self.design))
        self.thick.HingeGap = 500.0
        msg = self.thick.Proxy.__dict__.get("last_refusal")
        self.assertIsNotNone(msg, "HingeGap 500 mm was accepted")
        self.assertAlmostEqual(self.thick.HingeGap.Value, self.gap)
        self.assertIn("HingeGap must be below", msg)
        self.assertIn(f"{width:.3g} mm", msg)
        self.assertIn(f"panel {i}", msg)
        self.assertIn("got 500 mm", msg)
        self.assertNotIn("half-spaces", msg)
        self.assertEqual(msg.count("\n"), 0)
        self.doc.recompute()
        self.assertTrue(self.thick.isValid(), self.thick.State)
        # a gap just below the width is accepted (the rule is the width, not a guess)
        self.thick.Proxy.__dict__.pop("last_refusal", None)
        self.thick.HingeGap = 0.5 * width
        self.assertIsNone(self.thick.Proxy.__dict__.get("last_refusal"))
        self.assertAlmostEqual(self.thick.HingeGap.Value, 0.5 * width)

    def test_kerf_and_gap_together_are_refused_naming_the_rest(self):
        from freecad_origami.fabrication.thick import narrowest_panel
        _, width = narrowest_panel(do.surface_from_design(self.design))
        self.thick.Kerf = 0.6 * width
        self.assertAlmostEqual(self.thick.Kerf.Value, 0.6 * width)
        self.thick.HingeGap = 0.6 * width
        msg = self.thick.Proxy.__dict__.get("last_refusal")
        self.assertIsNotNone(msg)
        self.assertIn(f"HingeGap must be below {0.4 * width:.3g} mm", msg)
        self.assertIn("less Kerf", msg)
        self.assertAlmostEqual(self.thick.HingeGap.Value, self.gap)

    def test_recompute_of_a_too_wide_gap_fails_in_one_line(self):
        """A gap that slips past the editor (set while the document restores) fails the
        recompute with the same one line, not one message per empty panel."""
        from freecad_origami.app.thick_object import cut_problem, thick_panels_of
        self.thick.Proxy._refusing = True         # what a restore does: no check
        try:
            self.thick.HingeGap = 500.0
        finally:
            self.thick.Proxy._refusing = False
        self.assertEqual(self.thick.HingeGap.Value, 500.0)
        self.assertIn("HingeGap must be below", cut_problem(self.thick))
        with self.assertRaises(Exception) as ctx:
            thick_panels_of(self.thick)
        self.assertIn("HingeGap must be below", str(ctx.exception))
        self.assertNotIn("no material left", str(ctx.exception))


class TestFlatPatternDesignDefaults(_Doc):
    def test_flat_pattern_design_is_developable_and_flat_foldable_like_the_cli(self):
        from freecad_origami.core.recipes import recipe_options
        pattern = api.make_pattern(self.doc, "miura", rows=4, columns=4)
        self.doc.recompute()
        from freecad_origami.app.surface_object import surface_from_object
        surface = surface_from_object(pattern)
        opts = recipe_options(surface)              # what `design --from` uses
        self.assertEqual(opts.get("developable"), "all")
        self.assertEqual(opts.get("flat_foldable"), "all")
        design = do.make_design_object(self.doc, base=pattern)
        self.assertTrue(design.Developability)
        self.assertTrue(design.FlatFoldability)
        do.solve(design)
        self.assertTrue(str(design.Status).startswith("solved"), design.Status)
        dev, kaw = _sector_sums(design)
        self.assertLess(dev, ANGLE_TOL)
        self.assertLess(kaw, ANGLE_TOL)
        # a drag in the plane of the pattern (what moves a flat pattern) keeps 2π and
        # Kawasaki at every interior vertex
        X0 = np.array([(v.x, v.y, v.z) for v in design.Vertices])
        ses = do.DragSession(design)
        ses.radius = 3.0 * do.ref_length(design)
        ses.begin([12])
        oks = [ses.step(X0[12] + np.array([0.4, 0.2, 0.0]) * do.ref_length(design))
               for _ in range(5)]
        self.assertTrue(any(r is not None and r.success for r in oks), oks)
        self.assertTrue(ses.commit())
        X1 = np.array([(v.x, v.y, v.z) for v in design.Vertices])
        self.assertGreater(np.linalg.norm(X1 - X0), 0.1 * do.ref_length(design))
        dev, kaw = _sector_sums(design)
        self.assertLess(dev, ANGLE_TOL)
        self.assertLess(kaw, ANGLE_TOL)

    def test_folded_surface_gets_no_flat_constraints(self):
        design = api.make_design(self.doc, "tube", solve=False)
        self.assertFalse(design.Developability)
        self.assertFalse(design.FlatFoldability)


if __name__ == "__main__":
    unittest.main()
