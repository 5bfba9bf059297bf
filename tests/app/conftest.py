# These tests run inside FreeCAD (tests/app/run.sh → freecadcmd -t test_app), not in pytest.
collect_ignore = ["test_app.py"]
