"""What the Origami workbench does when FreeCAD initializes and activates it.

``InitGui.OrigamiWorkbench`` forwards to these functions, so the Init file stays thin and
this code can be imported and tested like any module.

Toolbars / menus: "Origami" (import, examples, solve, drag, analyze) and, when
``freecad_origami.gui.fabrication_commands`` imports, "Origami fabrication" with its
``COMMANDS``. A failing import of that module is reported in the report view (one line if
the module is simply absent, the traceback for any other error).
"""
import traceback

import FreeCAD

TOOLBAR = "Origami"
MENU = "&Origami"
FAB_TOOLBAR = "Origami fabrication"
FAB_MENU = "Fabrication"

#: the fabrication command names that were added (empty if the module is not available)
FABRICATION_COMMANDS = []


def fabrication_commands():
    """Import the optional fabrication commands; return their names ([] on failure, which is
    printed to the report view)."""
    name = "freecad_origami.gui.fabrication_commands"
    try:
        import importlib
        mod = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            FreeCAD.Console.PrintWarning(
                "Origami: fabrication commands not available (no module "
                "freecad_origami.gui.fabrication_commands)\n")
        else:
            FreeCAD.Console.PrintError("Origami: fabrication commands failed to load:\n"
                                       + traceback.format_exc())
        return []
    except Exception:
        FreeCAD.Console.PrintError("Origami: fabrication commands failed to load:\n"
                                   + traceback.format_exc())
        return []
    names = [str(n) for n in getattr(mod, "COMMANDS", [])]
    if not names:
        FreeCAD.Console.PrintWarning("Origami: fabrication_commands defines no COMMANDS\n")
    return names


def initialize(workbench):
    """Register the commands and build the toolbars and menus (called once)."""
    from . import commands
    commands.register()
    workbench.appendToolbar(TOOLBAR, list(commands.TOOLBAR_COMMANDS))
    workbench.appendMenu(MENU, list(commands.MENU_COMMANDS))
    fab = fabrication_commands()
    FABRICATION_COMMANDS[:] = fab
    if fab:
        workbench.appendToolbar(FAB_TOOLBAR, list(fab))
        workbench.appendMenu([MENU, FAB_MENU], list(fab))


def activated(workbench):
    FreeCAD.Console.PrintLog("Origami workbench activated\n")


def context_menu(workbench, recipient):
    from . import commands
    if recipient == "View":
        workbench.appendContextMenu("Origami", list(commands.TOOLBAR_COMMANDS))
