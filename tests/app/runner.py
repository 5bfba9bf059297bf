"""Run app-tier test modules inside freecadcmd: ``freecadcmd tests/app/runner.py``.

The test names come from ``ORIGAMI_APP_TESTS`` (unittest names, space separated, e.g.
``test_app`` or ``test_api_app.TestApi``); this folder is put on ``sys.path`` here, so
discovery does not depend on ``PYTHONPATH`` (FreeCAD 1.0 does not pass it on the way 0.20
does) nor on ``freecadcmd -t``. Prints the usual unittest report and leaves with
``os._exit``: 0 when every test passed and at least one ran, 1 on a failure, 2 if the tests
could not be loaded. Works on FreeCAD 0.20 (the script runs as ``__main__``) and 1.x (it
runs under its file's module name), so nothing here is guarded by ``__name__``.
"""
import os
import sys
import traceback
import unittest


def _here():
    d = os.environ.get("ORIGAMI_APP_TESTS_DIR")
    if d:
        return d
    try:
        return os.path.dirname(os.path.abspath(__file__))
    except NameError:  # exec()'d without a file name
        return os.path.join(os.getcwd(), "tests", "app")


def _main():
    here = _here()
    if here not in sys.path:
        sys.path.insert(0, here)
    code = 2
    try:
        names = os.environ.get("ORIGAMI_APP_TESTS", "").split()
        if not names:
            print("runner: ORIGAMI_APP_TESTS names no test", file=sys.stderr)
        else:
            suite = unittest.defaultTestLoader.loadTestsFromNames(names)
            result = unittest.TextTestRunner(stream=sys.stderr, verbosity=2).run(suite)
            code = 0 if result.wasSuccessful() and result.testsRun > 0 else 1
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


_main()
