"""What the Origami workbench does when FreeCAD initializes and activates it.

``InitGui.OrigamiWorkbench`` forwards to these functions, so the Init file stays thin and
this code can be imported and tested like any module.
"""
import FreeCAD

TOOLBAR = "Origami"
MENU = "&Origami"


def initialize(workbench):
    """Register the commands and build the toolbar and the menu (called once)."""
    from . import commands
    commands.register()
    workbench.appendToolbar(TOOLBAR, list(commands.TOOLBAR_COMMANDS))
    workbench.appendMenu(MENU, list(commands.MENU_COMMANDS))


def activated(workbench):
    FreeCAD.Console.PrintLog("Origami workbench activated\n")


def context_menu(workbench, recipient):
    from . import commands
    if recipient == "View":
        workbench.appendContextMenu("Origami", list(commands.TOOLBAR_COMMANDS))
