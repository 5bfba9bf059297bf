"""Origami workbench commands.

Each command is a thin GUI shell around a plain function that tests and macros can call:

* ``Origami_ImportSurface`` → :func:`import_surface` (FOLD / OBJ / SVG via
  ``freecad_origami.io.read``)
* ``Origami_NewExample`` → :func:`add_example` (one of :func:`available_examples`)
"""
from __future__ import annotations

import os
import traceback

import FreeCAD
import FreeCADGui

from ..errors import OrigamiError

IMPORT_FILTER = ("Origami surfaces (*.fold *.obj *.svg);;FOLD (*.fold);;"
                 "Wavefront OBJ (*.obj);;SVG crease pattern (*.svg);;All files (*)")


def _icon(name):
    import freecad_origami
    return os.path.join(freecad_origami.ICONS_DIR, name)


def _qt():
    from PySide import QtCore, QtGui
    try:
        from PySide import QtWidgets
    except ImportError:  # FreeCAD 0.20 (PySide2 via the PySide shim) has no PySide.QtWidgets
        QtWidgets = QtGui
    return QtCore, QtGui, QtWidgets


def _report(title, message, error=True):
    """Show a problem in the report view and, in the GUI, in a message box."""
    (FreeCAD.Console.PrintError if error else FreeCAD.Console.PrintWarning)(
        f"Origami: {title}: {message}\n")
    if FreeCAD.GuiUp and not os.environ.get("ORIGAMI_NO_DIALOGS"):
        _, _, QtWidgets = _qt()
        QtWidgets.QMessageBox.warning(FreeCADGui.getMainWindow(), f"Origami: {title}",
                                      str(message))


# ----------------------------------------------------------------- examples
def available_examples():
    """The built-in examples: a list of ``(key, label, build)``; ``build()`` returns a Surface.

    Generators from :mod:`freecad_origami.core` are added here as they land.
    """
    from ..core import examples_basic

    return [
        ("miura", "Miura-ori, 4 × 4 crease pattern (flat, 20 mm panels)",
         lambda: examples_basic.miura_ori(4, 4, a=20.0, b=20.0, name="Miura-ori")),
        ("miura_folded", "Miura-ori, 4 × 4, partly folded (20 mm panels)",
         lambda: examples_basic.miura_ori(4, 4, a=20.0, b=20.0, fold=0.4,
                                          name="Miura-ori folded")),
    ]


def add_example(key="miura", doc=None):
    """Add example ``key`` of :func:`available_examples` to ``doc`` (default: the active
    document, created if there is none) as one undoable step; return the new object."""
    examples = {k: (label, build) for k, label, build in available_examples()}
    if key not in examples:
        raise KeyError(f"unknown example {key!r}; available: {', '.join(examples)}")
    label, build = examples[key]
    return _add_surface(doc, build, f"Add example {label}")


def import_surface(path, doc=None):
    """Read ``path`` with ``freecad_origami.io.read`` and add it as one undoable step."""
    def build():
        try:
            from .. import io
            read = io.read
        except (ImportError, AttributeError):
            raise OrigamiError("the file readers (freecad_origami.io.read) are not available "
                               "in this version") from None
        surface = read(path)
        if not surface.name:
            surface.name = os.path.splitext(os.path.basename(path))[0]
        return surface

    return _add_surface(doc, build, f"Import {os.path.basename(path)}", source_file=path)


def _add_surface(doc, build, title, source_file=""):
    from ..app.surface_object import make_surface_object

    new_doc = False
    if doc is None:
        doc = FreeCAD.ActiveDocument
        if doc is None:
            doc = FreeCAD.newDocument("Origami")
            new_doc = True
    surface = build()  # errors here leave the document untouched
    doc.openTransaction(title)
    try:
        obj = make_surface_object(doc, surface, source_file=source_file)
    except Exception:
        doc.abortTransaction()
        raise
    doc.commitTransaction()
    if FreeCAD.GuiUp:
        gdoc = FreeCADGui.getDocument(doc.Name)
        view = getattr(gdoc, "ActiveView", None) if gdoc else None
        if view is not None and hasattr(view, "fitAll"):
            if new_doc and hasattr(view, "viewIsometric"):
                view.viewIsometric()
            view.fitAll()
    return obj


# ----------------------------------------------------------------- commands
class _Command:
    name = ""
    icon = ""
    menu = ""
    tooltip = ""

    def GetResources(self):
        return {"Pixmap": _icon(self.icon), "MenuText": self.menu, "ToolTip": self.tooltip}

    def IsActive(self):
        return True

    def Activated(self):
        try:
            self.run()
        except OrigamiError as exc:  # expected problems: a clear message, no traceback
            _report(self.menu.replace("&", "").rstrip("."), exc)
        except Exception as exc:  # a bug: keep the traceback in the report view
            FreeCAD.Console.PrintError(traceback.format_exc())
            _report(self.menu.replace("&", "").rstrip("."), f"unexpected error: {exc}")

    def run(self):
        raise NotImplementedError


class ImportSurfaceCommand(_Command):
    name = "Origami_ImportSurface"
    icon = "Origami_ImportSurface.svg"
    menu = "&Import surface..."
    tooltip = ("Import a polyhedral surface or crease pattern from a FOLD, OBJ or SVG file "
               "as an Origami surface")

    def run(self):
        _, _, QtWidgets = _qt()
        start = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Origami").GetString(
            "LastImportDir", os.path.expanduser("~"))
        path, _filter = QtWidgets.QFileDialog.getOpenFileName(
            FreeCADGui.getMainWindow(), "Import origami surface", start, IMPORT_FILTER)
        if not path:
            return
        FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Origami").SetString(
            "LastImportDir", os.path.dirname(path))
        import_surface(path)


class NewExampleCommand(_Command):
    name = "Origami_NewExample"
    icon = "Origami_NewExample.svg"
    menu = "&New example..."
    tooltip = "Add a built-in example surface (Miura-ori crease pattern, ...)"

    def run(self):
        examples = available_examples()
        if len(examples) == 1:
            add_example(examples[0][0])
            return
        _, _, QtWidgets = _qt()
        labels = [label for _k, label, _b in examples]
        label, ok = QtWidgets.QInputDialog.getItem(
            FreeCADGui.getMainWindow(), "New origami example", "Example:", labels, 0, False)
        if ok and label:
            add_example(examples[labels.index(label)][0])


COMMAND_CLASSES = (ImportSurfaceCommand, NewExampleCommand)
#: command names in the order of the toolbar and of the menu
TOOLBAR_COMMANDS = tuple(c.name for c in COMMAND_CLASSES)
MENU_COMMANDS = TOOLBAR_COMMANDS


def register():
    """Register the commands with FreeCADGui (idempotent)."""
    for cls in COMMAND_CLASSES:
        FreeCADGui.addCommand(cls.name, cls())


register()
