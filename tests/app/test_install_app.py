"""Tier 2: the workbench is loaded from FreeCAD's user Mod folder, installed as
``tools/link_mod.py`` put it there: a link to the checkout, or (``ORIGAMI_MOD_INSTALL=copy``)
a copy of it, the way the Addon Manager installs a workbench (issue 12).

``tests/app/run.sh`` exports ``ORIGAMI_MOD_PATH`` (the installed folder).
"""
import os
import sys
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD
    import pytest
    pytest.skip("runs inside FreeCAD (tests/app/run.sh)", allow_module_level=True)

import freecad_origami


class TestInstalledWorkbench(unittest.TestCase):
    def setUp(self):
        self.mod = os.environ.get("ORIGAMI_MOD_PATH")
        if not self.mod:
            self.skipTest("ORIGAMI_MOD_PATH not set (run through tests/app/run.sh)")

    def test_mod_folder_is_freecads(self):
        want = os.path.join(FreeCAD.getUserAppDataDir(), "Mod", os.path.basename(self.mod))
        self.assertEqual(os.path.normpath(self.mod), os.path.normpath(want))
        for name in ("Init.py", "InitGui.py", "package.xml"):
            self.assertTrue(os.path.isfile(os.path.join(self.mod, name)), name)

    def test_package_imported_from_the_installed_folder(self):
        # FreeCAD put <Mod>/Origami on sys.path; nothing else may supply the package
        self.assertEqual(os.path.realpath(freecad_origami.ROOT_DIR), os.path.realpath(self.mod))
        self.assertTrue(any(os.path.realpath(p) == os.path.realpath(self.mod)
                            for p in sys.path if p), "the Mod folder is not on sys.path")

    def test_install_kind(self):
        kind = os.environ.get("ORIGAMI_MOD_INSTALL", "link")
        if kind == "copy":
            self.assertFalse(os.path.islink(self.mod))
            self.assertTrue(os.path.isfile(os.path.join(self.mod, ".origami-mod-copy")))
            self.assertFalse(os.path.exists(os.path.join(self.mod, ".venv")))
            # a working copy: the example pipeline runs from it
            from freecad_origami.core.recipes import design_example
            d = design_example("snub-dodecahedron")
            self.assertLess(d.summary()["equilibrium_residual"], 1e-9)
        else:
            self.assertTrue(os.path.islink(self.mod))


if __name__ == "__main__":
    unittest.main()
