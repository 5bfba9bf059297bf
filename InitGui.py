# FreeCAD runs this file (exec, ``__file__`` undefined) when the GUI starts.
# Thin: paths come from freecad_origami; commands are imported in Initialize().
import FreeCADGui


class OrigamiWorkbench(FreeCADGui.Workbench):
    """Design flexible origami: import surfaces, edit and fold them (Tachi's method)."""

    MenuText = "Origami"
    ToolTip = ("Design infinitesimally and finitely flexible origami "
               "(import FOLD/OBJ/SVG, examples, folding)")

    def __init__(self):
        import os
        import freecad_origami
        self.__class__.Icon = os.path.join(freecad_origami.ICONS_DIR, "Origami_Workbench.svg")

    def Initialize(self):
        from freecad_origami.gui import workbench
        workbench.initialize(self)

    def Activated(self):
        from freecad_origami.gui import workbench
        workbench.activated(self)

    def Deactivated(self):
        pass

    def ContextMenu(self, recipient):
        from freecad_origami.gui import workbench
        workbench.context_menu(self, recipient)

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(OrigamiWorkbench())
