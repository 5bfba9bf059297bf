# These tests run inside FreeCAD (tests/app/run.sh → freecadcmd -t <module>), not in pytest.
import glob
import os

collect_ignore = [os.path.basename(p) for p in glob.glob(os.path.join(os.path.dirname(__file__), "*.py"))
                  if os.path.basename(p) != "conftest.py"]
