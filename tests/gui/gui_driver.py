"""Run the GUI tests inside a started FreeCAD: ``freecad tests/gui/gui_driver.py``.

FreeCAD executes this file once its main window is up. It runs the unittest names in
ORIGAMI_GUI_TESTS (default ``test_gui test_design_gui test_fabrication_gui test_api_gui
test_workflow_gui test_kit_gui test_pattern_gui test_fit_gui test_user_session_gui
test_refusal_gui test_first_user_gui``) under a window manager (openbox) it starts on the display, prints the
usual unittest report to stdout, closes every document (an unsaved one would block the exit
on a dialog) and leaves with ``os._exit(0)`` on success, 1 on failure, 2 if the tests could not even be loaded.
"""
import os
import sys
import traceback
import unittest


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


_main()
