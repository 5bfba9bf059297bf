"""Run the GUI tests inside a started FreeCAD: ``freecad tests/gui/gui_driver.py``.

FreeCAD executes this file once its main window is up. It runs the unittest names in
ORIGAMI_GUI_TESTS (default ``test_gui test_design_gui test_fabrication_gui test_api_gui
test_workflow_gui test_kit_gui test_pattern_gui test_fit_gui test_user_session_gui
test_refusal_gui test_first_user_gui``) under a window manager (openbox) it starts on the display, prints the
usual unittest report to stdout, closes every document (an unsaved one would block the exit
on a dialog) and leaves with ``os._exit(0)`` on success, 1 on failure, 2 if the tests could not even be loaded.

The test modules import their shared set-up from here (``from gui_driver import settle``):
the FreeCAD imports that skip under pytest, the screenshot folder, the Qt modules, the event
pump, the 3D view's GL widget and the window screenshot. Imported as a module this file only
defines them; the tests run when FreeCAD's GUI loads it at start-up.
"""
import os
import shutil
import subprocess
import sys
import traceback
import unittest


# ---- shared set-up of the GUI test modules -------------------------------------------------

def import_freecad(*names):
    """The FreeCAD modules ``names`` (e.g. "FreeCAD", "FreeCADGui", "Part"); outside FreeCAD,
    collected by pytest, the calling module is skipped (this tier runs in tests/*/run.sh)."""
    import importlib
    try:
        return tuple(importlib.import_module(n) for n in names)
    except ImportError:
        if "pytest" in sys.modules:
            import pytest
            pytest.skip("runs inside FreeCAD (tests/*/run.sh)", allow_module_level=True)
        raise


def gui_out():
    """The screenshot folder: $ORIGAMI_GUI_OUT, else test-output/gui of the installed package."""
    import freecad_origami
    return os.environ.get("ORIGAMI_GUI_OUT") or os.path.join(freecad_origami.ROOT_DIR,
                                                             "test-output", "gui")


def qt():
    """(QtCore, QtGui, QtWidgets) through FreeCAD's PySide shim (QtGui where the shim has no
    QtWidgets)."""
    from PySide import QtCore, QtGui
    try:
        from PySide import QtWidgets
    except ImportError:
        QtWidgets = QtGui
    return QtCore, QtGui, QtWidgets


def pyside():
    """(QtCore, QtGui, QtWidgets) of the real binding: PySide6 (FreeCAD 1.0), else PySide2."""
    try:
        from PySide6 import QtCore, QtGui, QtWidgets
    except ImportError:
        from PySide2 import QtCore, QtGui, QtWidgets
    return QtCore, QtGui, QtWidgets


def settle(n=5):
    """``n`` rounds of Qt's event loop and FreeCAD's GUI update."""
    import FreeCADGui
    _, _, QtWidgets = qt()
    for _ in range(n):
        QtWidgets.QApplication.processEvents()
        FreeCADGui.updateGui()


def gl_widget():
    """The largest visible QOpenGLWidget of the main window: the active 3D view's."""
    import FreeCADGui
    _, _, QtWidgets = pyside()
    mw = FreeCADGui.getMainWindow()
    cands = [w for w in mw.findChildren(QtWidgets.QOpenGLWidget) if w.isVisible()]
    assert cands, "no visible QOpenGLWidget"
    return max(cands, key=lambda w: w.width() * w.height())


def grab_window(path):
    """A screenshot of the whole screen into ``path`` with ImageMagick's ``import`` (what
    the X server shows); without it or without a display, Qt's grab of the main window."""
    import FreeCADGui
    grabber = shutil.which("import")
    if grabber and os.environ.get("DISPLAY"):
        subprocess.run([grabber, "-window", "root", path], check=True, timeout=60)
    else:
        FreeCADGui.getMainWindow().grab().save(path)
    return path


# ---- the driver ----------------------------------------------------------------------------


def _start_window_manager():
    """A small window manager (openbox) on the Xvfb display, so focus, activation and
    maximizing work as on a desktop and xdotool input reaches the focused widget; None when
    there is no display or no openbox (the xdotool tests then fail, naming it)."""
    import shutil
    import subprocess
    exe = shutil.which("openbox")
    if not exe or not os.environ.get("DISPLAY"):
        print("note: no window manager (openbox or DISPLAY missing)")
        return None
    proc = subprocess.Popen([exe, "--sm-disable"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    os.environ["ORIGAMI_WINDOW_MANAGER"] = "openbox"
    return proc


def _main():
    here = os.environ.get("ORIGAMI_GUI_TESTS_DIR")
    if not here:
        try:
            here = os.path.dirname(os.path.abspath(__file__))
        except NameError:
            here = os.getcwd()
    if here not in sys.path:
        sys.path.insert(0, here)
    code = 2
    # the report goes to the process's own stdout: FreeCAD 1.0's GUI redirects sys.stdout to
    # its report view (run.sh reads that through --log-file)
    out = sys.__stdout__ or sys.stdout
    wm = _start_window_manager()
    try:
        import FreeCAD
        # FreeCAD 1.0 animates view changes (viewIsometric, viewTop: 500 ms on a timer); a
        # screenshot taken after fitAll would catch the camera still moving
        FreeCAD.ParamGet("User parameter:BaseApp/Preferences/View").SetBool(
            "UseNavigationAnimations", False)
        names = os.environ.get("ORIGAMI_GUI_TESTS",
                               "test_gui test_design_gui test_fabrication_gui test_api_gui "
                               "test_workflow_gui test_kit_gui test_pattern_gui test_fit_gui "
                               "test_user_session_gui test_refusal_gui test_first_user_gui").split()
        suite = unittest.defaultTestLoader.loadTestsFromNames(names)
        result = unittest.TextTestRunner(stream=out, verbosity=2).run(suite)
        code = 0 if result.wasSuccessful() and result.testsRun > 0 else 1
        for name in list(FreeCAD.listDocuments()):
            FreeCAD.closeDocument(name)
    except BaseException:
        traceback.print_exc(file=out)
    finally:
        out.flush()
        if wm is not None:
            wm.terminate()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


#: set while the driver runs: a test module importing the helpers above never starts a second
#: run (FreeCAD 0.20 imports this file as the module ``gui_driver``; a FreeCAD that executes
#: it as a script leaves ``import gui_driver`` to load a second copy)
RUNNING = "ORIGAMI_GUI_DRIVER_RUNNING"


def _started_by_freecad():
    """True when FreeCAD's GUI runs this file at start-up; False when pytest collects a test
    module that imports it (no FreeCADGui) or when a test imports it during a run."""
    return not os.environ.get(RUNNING) and "FreeCADGui" in sys.modules


if _started_by_freecad():
    os.environ[RUNNING] = "1"
    _main()
