"""Tier freecad1: our package.xml as FreeCAD 1.0's own Addon Manager reads it, and the
workbench installed the way the Addon Manager installs it (a copy in the user's Mod folder).

Runs inside freecadcmd 1.0 (``tests/freecad1/run.sh`` → ``tests/app/run.sh`` with
``ORIGAMI_APP_TESTS_DIR=tests/freecad1``). Uses the Addon Manager's modules
(``addonmanager_metadata.MetadataReader``, ``Addon``, ``addonmanager_installer``) as
FreeCAD ships them; nothing is fetched from the network (the installer is given the local
allow-list, so it does not look for a newer one online).
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

try:
    import FreeCAD
except ImportError:  # collected by pytest outside FreeCAD
    import pytest
    pytest.skip("runs inside FreeCAD (tests/freecad1/run.sh)", allow_module_level=True)

CHECKOUT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PACKAGE_XML = os.path.join(CHECKOUT, "package.xml")
PYTHON_DEPS = {"numpy", "scipy", "ezdxf"}


def _addon_manager_dir():
    for p in sys.path:
        if os.path.isfile(os.path.join(p, "addonmanager_metadata.py")):
            return p
    d = os.path.join(FreeCAD.getHomePath(), "Mod", "AddonManager")
    if os.path.isfile(os.path.join(d, "addonmanager_metadata.py")):
        sys.path.append(d)
        return d
    return None


AM_DIR = _addon_manager_dir()
try:
    from addonmanager_metadata import MetadataReader, DependencyType
except ImportError:  # FreeCAD 0.20's Addon Manager has no pure-Python reader; 1.x must have it
    if int(FreeCAD.Version()[0]) >= 1:
        raise
    MetadataReader = None


@unittest.skipIf(MetadataReader is None, "this FreeCAD's Addon Manager has no MetadataReader")
class TestPackageXml(unittest.TestCase):
    def setUp(self):
        self.md = MetadataReader.from_file(PACKAGE_XML)

    def test_top_level(self):
        md = self.md
        self.assertEqual(md.name, "Origami")
        self.assertTrue(md.description)
        self.assertEqual(md.version.version_as_list[:3], [0, 1, 0])
        self.assertTrue(md.maintainer and md.maintainer[0].name)
        self.assertEqual([l.name for l in md.license], ["LGPL-2.1-or-later"])
        self.assertTrue(os.path.isfile(os.path.join(CHECKOUT, md.icon)), md.icon)

    def test_workbench_entry(self):
        wbs = self.md.content.get("workbench", [])
        self.assertEqual(len(wbs), 1)
        wb = wbs[0]
        self.assertEqual(wb.classname, "OrigamiWorkbench")
        self.assertEqual(os.path.normpath(os.path.join(CHECKOUT, wb.subdirectory)), CHECKOUT)
        self.assertTrue(os.path.isfile(os.path.join(CHECKOUT, wb.subdirectory, "InitGui.py")))
        with open(os.path.join(CHECKOUT, "InitGui.py")) as fh:
            self.assertIn(f"class {wb.classname}(", fh.read())
        self.assertTrue(os.path.isfile(os.path.join(CHECKOUT, wb.icon)), wb.icon)
        # the workbench claims 0.20 as its minimum; this FreeCAD (1.x) is above it
        self.assertEqual((wb.freecadmin.version_as_list[:2]), [0, 20])
        here = [int(x) for x in FreeCAD.Version()[:2]]
        self.assertGreaterEqual(here, wb.freecadmin.version_as_list[:2])

    def test_python_dependencies_are_allowed(self):
        wb = self.md.content["workbench"][0]
        deps = {d.package for d in wb.depend if d.dependency_type == DependencyType.python}
        self.assertEqual(deps, PYTHON_DEPS)
        allow = os.path.join(AM_DIR, "ALLOWED_PYTHON_PACKAGES.txt")
        with open(allow, encoding="utf8") as fh:
            allowed = {l.strip().lower() for l in fh if l.strip() and not l.startswith("#")}
        self.assertGreater(len(allowed), 10)
        self.assertEqual(deps - allowed, set(), "not on the Addon Manager's allow-list")


@unittest.skipIf(MetadataReader is None, "this FreeCAD's Addon Manager has no MetadataReader")
class TestAddonManagerInstall(unittest.TestCase):
    """The Addon Manager's own installer (its copy method, used for a local repository)
    installs the workbench; a fresh freecadcmd then loads the package from that copy."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="origami-addon-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_dependencies_resolve_and_copy_install_works(self):
        from Addon import Addon, MissingDependencies
        from addonmanager_installer import AddonInstaller, InstallationMethod
        # the repository as a clone has it: tracked files, no venv or test output
        src = os.path.join(self.tmp, "src", "freecad-origami")
        shutil.copytree(CHECKOUT, src, ignore=shutil.ignore_patterns(
            ".git", ".venv", "out", "test-output", "__pycache__", "*.egg-info", ".pytest_cache"))
        addon = Addon("Origami", url=src, branch="main")
        addon.load_metadata_file(os.path.join(src, "package.xml"))
        self.assertTrue(addon.contains_workbench())
        missing = MissingDependencies(addon, [addon])
        self.assertEqual(missing.python_requires, [], "FreeCAD's Python lacks a dependency")
        self.assertEqual(missing.external_addons, [])
        self.assertEqual(missing.wbs, [])

        home = os.path.join(self.tmp, "home")
        mod = os.path.join(home, ".local", "share", "FreeCAD", "Mod")  # 1.0's user Mod folder
        os.makedirs(mod)
        installer = AddonInstaller(addon, allow_list=sorted(PYTHON_DEPS))
        installer.installation_path = mod
        installer.macro_installation_path = os.path.join(self.tmp, "macros")
        failures = []
        installer.failure.connect(lambda a, msg: failures.append(msg))
        ok = installer.run(InstallationMethod.COPY)
        self.assertTrue(ok, failures)
        dest = os.path.join(mod, "Origami")
        self.assertTrue(os.path.isdir(dest) and not os.path.islink(dest))
        for name in ("Init.py", "InitGui.py", "package.xml", "freecad_origami/__init__.py"):
            self.assertTrue(os.path.isfile(os.path.join(dest, name)), name)

        # a new FreeCAD with that HOME loads the package from the copy and makes a net
        script = os.path.join(self.tmp, "probe.py")
        with open(script, "w") as fh:
            fh.write(PROBE)
        env = dict(os.environ, HOME=home)
        env.pop("PYTHONPATH", None)
        freecadcmd = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
        out = subprocess.run([freecadcmd, script], env=env, cwd=self.tmp, capture_output=True,
                             text=True, timeout=600)
        text = out.stdout + out.stderr
        self.assertNotIn("Traceback", text)
        lines = dict(l.split("=", 1) for l in text.splitlines() if l.startswith("PROBE_"))
        self.assertEqual(lines.get("PROBE_MOD_DIR"), os.path.join(mod, ""), text[-2000:])
        self.assertEqual(os.path.realpath(lines.get("PROBE_ROOT", "")), os.path.realpath(dest),
                         text[-2000:])
        self.assertEqual(lines.get("PROBE_MODE"), "net", text[-2000:])
        self.assertGreater(int(lines.get("PROBE_CUTS", "0")), 0)


PROBE = r'''
import os, sys
import FreeCAD
try:
    print("PROBE_MOD_DIR=" + os.path.join(FreeCAD.getUserAppDataDir(), "Mod", ""))
    import freecad_origami
    print("PROBE_ROOT=" + freecad_origami.ROOT_DIR)
    from freecad_origami.app import api
    doc = FreeCAD.newDocument("Probe")
    cp = api.make_crease_pattern(api.make_surface(doc, "snub-dodecahedron"))
    print("PROBE_MODE=" + str(cp.Mode))
    print("PROBE_CUTS=" + str(cp.NumCutPairs))
except BaseException:
    import traceback
    traceback.print_exc()
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
'''


if __name__ == "__main__":
    unittest.main()
