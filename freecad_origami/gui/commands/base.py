"""What every Origami command shares: the :class:`_Command` base, the Qt shim, the error
report, the dialogs switch and the selection helpers.

A command is a thin GUI shell: ``run()`` asks what it needs (selection, dialogs) and calls
one plain function of the app layer or of the command module, which tests and macros call
too. An :class:`~freecad_origami.errors.OrigamiError` from ``run()`` is an expected problem:
one line in the report view (and a message box in the GUI), no traceback; any other
exception is a bug and keeps its traceback in the report view.

Message boxes and dialogs are suppressed when the environment variable
``ORIGAMI_NO_DIALOGS`` is set. Tests replace :func:`_qt` or :func:`_dialogs` of this module
to stub the dialogs of every command at once.
"""
from __future__ import annotations

import os
import traceback

import FreeCAD
import FreeCADGui

from ...errors import OrigamiError
from .. import coin_lines as cl
from ..qt import qt as _qt_shim

#: parameter group of the workbench's own settings (last folders, preferences)
PARAMS = "User parameter:BaseApp/Preferences/Mod/Origami"

#: ``(QtCore, QtGui, QtWidgets)`` (the GUI's one shim, :func:`coin_lines.qt`)
_qt = _qt_shim
_icon = cl.icon


def _dialogs():
    """True when message boxes and file dialogs may be shown."""
    return FreeCAD.GuiUp and not os.environ.get("ORIGAMI_NO_DIALOGS")


def _report(title, message, error=True):
    """Show a problem in the report view and, in the GUI, in a message box."""
    (FreeCAD.Console.PrintError if error else FreeCAD.Console.PrintWarning)(
        f"Origami: {title}: {message}\n")
    if _dialogs():
        _, _, QtWidgets = _qt()
        QtWidgets.QMessageBox.warning(FreeCADGui.getMainWindow(), f"Origami: {title}",
                                      str(message))


def fit_view(doc=None, isometric=False):
    """Fit the 3D view of ``doc`` (default: the active GUI document) to its contents."""
    if not FreeCAD.GuiUp:
        return
    gdoc = FreeCADGui.getDocument(doc.Name) if doc is not None else FreeCADGui.ActiveDocument
    view = getattr(gdoc, "ActiveView", None) if gdoc is not None else None
    if view is not None and hasattr(view, "fitAll"):
        if isometric and hasattr(view, "viewIsometric"):
            view.viewIsometric()
        view.fitAll()


def hide(obj):
    """Hide ``obj`` in the 3D view (what replaces it on screen was just made)."""
    vobj = getattr(obj, "ViewObject", None)
    if FreeCAD.GuiUp and vobj is not None:
        vobj.Visibility = False


def select(objs):
    """Leave ``objs`` (one object or several) selected, and nothing else: what a command
    made is what the user works on next (the commands that need a selection, such as Solve,
    are then active at once)."""
    if not FreeCAD.GuiUp:
        return
    objs = [objs] if not isinstance(objs, (list, tuple)) else objs
    FreeCADGui.Selection.clearSelection()
    for o in objs:
        if o is not None:
            FreeCADGui.Selection.addSelection(o)


def selected_with_type(types):
    """The selected objects whose proxy ``Type`` is one of ``types``."""
    return [o for o in FreeCADGui.Selection.getSelection()
            if getattr(getattr(o, "Proxy", None), "Type", None) in types]


class _Command:
    """Base of the workbench commands: resources from the class attributes, ``Activated``
    runs :meth:`run` and reports its errors (see the module docstring)."""

    name = ""
    icon = ""
    menu = ""
    tooltip = ""

    def GetResources(self):
        return {"Pixmap": _icon(self.icon), "MenuText": self.menu, "ToolTip": self.tooltip}

    def IsActive(self):
        return True

    def Activated(self):
        title = self.menu.replace("&", "").rstrip(".")
        try:
            self.run()
        except OrigamiError as exc:  # expected problems: a clear message, no traceback
            _report(title, exc)
        except Exception as exc:  # a bug: keep the traceback in the report view
            FreeCAD.Console.PrintError(traceback.format_exc())
            _report(title, f"unexpected error: {exc}")

    def run(self):
        raise NotImplementedError


def register_classes(classes):
    """``FreeCADGui.addCommand`` for each command class (idempotent)."""
    for cls in classes:
        FreeCADGui.addCommand(cls.name, cls())
