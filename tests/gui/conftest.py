# These tests run inside the FreeCAD GUI under Xvfb (tests/gui/run.sh), not in pytest.
collect_ignore = ["test_gui.py", "gui_driver.py", "test_refusal_gui.py", "test_design_gui.py", "test_fabrication_gui.py",
                  "test_kit_gui.py", "test_pattern_gui.py", "test_user_session_gui.py"]
