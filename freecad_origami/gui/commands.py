"""Origami workbench commands.

Each command is a thin GUI shell around a plain function that tests and macros can call:

* ``Origami_ImportSurface`` → :func:`import_surface` (FOLD / OBJ / SVG via
  ``freecad_origami.io.read``)
* ``Origami_NewExample`` → :func:`add_example` (one of :func:`available_examples`)
* ``Origami_Solve`` → :func:`solve_selected` / :func:`make_and_solve` (an ``OrigamiDesign``
  from an ``OrigamiSurface``, two-step initial solution of paper §3)
* ``Origami_Drag`` → :func:`freecad_origami.gui.drag_taskpanel.open_drag_panel`
* ``Origami_Analyze`` → :func:`analyze_object` (first-order modes, and the flexibility
  classification of ``core.analysis`` when present)
"""
from __future__ import annotations

import os
import traceback

import numpy as np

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

    out = [
        ("miura", "Miura-ori, 4 × 4 crease pattern (flat, 20 mm panels)",
         lambda: examples_basic.miura_ori(4, 4, a=20.0, b=20.0, name="Miura-ori")),
    ]
    try:
        from ..core import generators
        names = list(getattr(generators, "example_names", lambda: sorted(generators.EXAMPLES))())
    except Exception as exc:  # written in parallel: the basic examples still work
        FreeCAD.Console.PrintLog(f"Origami: generator examples unavailable ({exc})\n")
        return out
    have = {k for k, _l, _b in out}
    first = [n for n in ("snub-dodecahedron", "tower", "tube", "miura-folded", "curved")
             if n in names]
    for name in first + [n for n in names if n not in first]:
        if name in have:
            continue
        out.append((name, f"{_GENERATOR_LABELS.get(name, name)} ({EXAMPLE_EDGE:g} mm edges)",
                    lambda n=name: _generator_example(n)))
    return out


#: mean edge length (mm) the generator examples are scaled to (they are built with unit edges)
EXAMPLE_EDGE = 20.0
_GENERATOR_LABELS = {
    "snub-dodecahedron": "Snub dodecahedron with flipped edges (shaky polyhedron, paper Fig. 6)",
    "snub-dodecahedron-convex": "Snub dodecahedron, convex",
    "tower": "Twisted tower, closed (paper Fig. 7)",
    "tube": "Twisted triangulated tube",
    "square-tube": "Square tube",
    "miura-folded": "Miura-ori 4 × 4, folded",
    "generalized-miura": "Generalized Miura crease pattern (paper Fig. 8a)",
    "curved": "Discrete curved-folding crease pattern",
    "eggbox": "Eggbox quad mesh",
    "triangulated-disk": "Triangulated disk",
    "quad-grid": "Quad grid",
}


def _generator_example(name):
    from ..core import generators
    s = generators.make_example(name)
    X = np.asarray(s.vertices, dtype=float)
    factor = EXAMPLE_EDGE / float(s.scale) if s.scale > 0 else EXAMPLE_EDGE
    out = s.with_vertices(X * factor)
    out.name = s.name or name
    return out


def _miura_partly_folded():
    from ..core import examples_basic
    return examples_basic.miura_ori(4, 4, a=20.0, b=20.0, fold=0.4, name="Miura-ori folded")


#: examples add_example still accepts but the New-example list no longer shows (the list had
#: two near-identical folded Miura-ori; "miura-folded" of the generators stays)
_UNLISTED = {"miura_folded": ("Miura-ori, 4 × 4, partly folded (20 mm panels)",
                              _miura_partly_folded)}


def add_example(key="miura", doc=None):
    """Add example ``key`` of :func:`available_examples` to ``doc`` (default: the active
    document, created if there is none) as one undoable step; return the new object."""
    examples = {k: (label, build) for k, label, build in available_examples()}
    examples.update({k: v for k, v in _UNLISTED.items() if k not in examples})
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
    tooltip = ("Add a built-in example surface (Miura-ori, shaky snub dodecahedron, twisted "
               "tower and tube, curved-folding pattern, ...)")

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


# ------------------------------------------------------------- design commands
def _selected(kind=None):
    """Selected document objects of ``kind`` ('surface', 'design' or None for both)."""
    from ..app.surface_object import is_surface_object
    from ..app.design_object import is_design_object
    out = []
    for o in FreeCADGui.Selection.getSelection():
        if kind in (None, "surface") and is_surface_object(o):
            out.append(o)
        elif kind in (None, "design") and is_design_object(o):
            out.append(o)
    return out


def make_and_solve(base, doc=None):
    """Make an ``OrigamiDesign`` from the ``OrigamiSurface`` ``base`` and solve it, as ONE
    undoable step. A failed solve keeps the (complete, unsolved) design with ``Status`` saying
    why and re-raises the :class:`SolverError`. Returns the design."""
    from ..app import design_object as do
    doc = doc or base.Document
    doc.openTransaction(f"Solve {base.Label}")
    try:
        obj = do.make_design_object(doc, base)
    except Exception:
        doc.abortTransaction()
        raise
    try:
        do.solve(obj, transaction=False)
    except OrigamiError:
        doc.commitTransaction()
        raise
    except Exception:
        doc.abortTransaction()
        raise
    doc.commitTransaction()
    if FreeCAD.GuiUp:
        try:
            base.ViewObject.Visibility = False
        except Exception:
            pass
    return obj


def solve_selected():
    """Solve the selected designs and make (and solve) designs of the selected surfaces."""
    from ..app import design_object as do
    objs = _selected()
    if not objs:
        raise OrigamiError("select an Origami surface (or a design to solve again)")
    out = []
    for o in objs:
        if do.is_design_object(o):
            do.solve(o)
            out.append(o)
        else:
            out.append(make_and_solve(o))
    _fit()
    if FreeCAD.GuiUp and out:  # the new (or re-solved) designs are what the user works on
        FreeCADGui.Selection.clearSelection()
        for o in out:
            FreeCADGui.Selection.addSelection(o)
    return out


def _fit():
    if FreeCAD.GuiUp and FreeCADGui.ActiveDocument is not None:
        view = getattr(FreeCADGui.ActiveDocument, "ActiveView", None)
        if view is not None and hasattr(view, "fitAll"):
            view.fitAll()


def analyze_object(obj):
    """First-order modes of a surface or design and, when ``core.analysis`` exists, its
    classification. Returns (text, dict); the text is also printed to the report view."""
    from ..app.surface_object import is_surface_object, surface_from_object
    from ..app import design_object as do
    from ..core.design import DesignState
    from ..core.solver import weight_modes
    info = {"label": obj.Label}
    if do.is_design_object(obj):
        state = do.design_state_from_object(obj)
        surface = state.current_surface()
        info["residual"] = float(state.max_residual())
    elif is_surface_object(obj):
        surface = surface_from_object(obj)
        state = DesignState(surface)
    else:
        raise OrigamiError(f"'{obj.Label}' is neither an Origami surface nor a design")
    k, sv, _basis, gap = weight_modes(state)
    info["first_order_modes"] = int(k)
    info["gap"] = float(gap)
    lines = [f"{obj.Label}: {surface.n_vertices} vertices, {surface.n_panels} panels, "
             f"{len(surface.foldlines)} foldlines ({surface.kind})",
             f"first-order modes (weights at fixed shape): {k}"
             + (f" (singular-value gap {gap:.2g})" if k and np.isfinite(gap) else "")]
    if "residual" in info:
        lines.append(f"design residual: {info['residual']:.2e}")
    try:
        from ..core import analysis
    except ImportError:
        analysis = None
    if analysis is not None and hasattr(analysis, "analyze"):
        try:
            rep = analysis.analyze(surface)
            info["classification"] = rep.classification
            info["dof"] = int(rep.dof)
            info["self_stresses"] = int(rep.self_stresses)
            lines.append(f"classification: {rep.classification} (dof {rep.dof}, "
                         f"{rep.first_order_modes} first-order modes, "
                         f"{rep.self_stresses} self-stresses)")
            if getattr(rep, "reason", ""):
                lines.append(f"reason: {rep.reason}")
        except OrigamiError as exc:
            lines.append(f"classification not available: {exc}")
    text = "\n".join(lines)
    FreeCAD.Console.PrintMessage(f"Origami analysis: {text}\n")
    return text, info


class SolveCommand(_Command):
    name = "Origami_Solve"
    icon = "Origami_Solve.svg"
    menu = "&Solve design"
    tooltip = ("Make a flexible design from the selected Origami surface: the two-step "
               "solution (paper §3) moves the vertices and finds fold-rate weights so that an "
               "infinitesimal folding mode exists; re-solves a selected design")

    def IsActive(self):
        return bool(_selected())

    def run(self):
        solve_selected()


class DragCommand(_Command):
    name = "Origami_Drag"
    icon = "Origami_Drag.svg"
    menu = "&Drag vertices..."
    tooltip = ("Drag vertices of the selected solved design in the 3D view; every motion keeps "
               "the design flexible (constrained projection and Newton steps)")

    def IsActive(self):
        sel = _selected("design")
        return len(sel) == 1 and not FreeCADGui.Control.activeDialog()

    def run(self):
        from . import drag_taskpanel
        sel = _selected("design")
        if len(sel) != 1:
            raise OrigamiError("select one Origami design")
        drag_taskpanel.open_drag_panel(sel[0])


class AnalyzeCommand(_Command):
    name = "Origami_Analyze"
    icon = "Origami_Analyze.svg"
    menu = "&Analyze flexibility"
    tooltip = ("Count the first-order folding modes of the selected surface or design and "
               "classify it (rigid, infinitesimally or finitely flexible)")

    def IsActive(self):
        return bool(_selected())

    def run(self):
        texts = [analyze_object(o)[0] for o in _selected()]
        if not texts:
            raise OrigamiError("select an Origami surface or design")
        if not os.environ.get("ORIGAMI_NO_DIALOGS"):
            _, _, QtWidgets = _qt()
            QtWidgets.QMessageBox.information(FreeCADGui.getMainWindow(), "Origami analysis",
                                              "\n\n".join(texts))


COMMAND_CLASSES = (ImportSurfaceCommand, NewExampleCommand, SolveCommand, DragCommand,
                   AnalyzeCommand)
#: command names in the order of the toolbar and of the menu
TOOLBAR_COMMANDS = tuple(c.name for c in COMMAND_CLASSES) + (
    "Origami_ImportShape", "Origami_FoldState", "Origami_ReciprocalFigure")  # import_shape.py
MENU_COMMANDS = TOOLBAR_COMMANDS


def register():
    """Register the commands with FreeCADGui (idempotent) and the design view provider."""
    from ..app import design_object
    from .design_viewprovider import attach_view_provider
    design_object.set_view_provider_factory(attach_view_provider)
    for cls in COMMAND_CLASSES:
        FreeCADGui.addCommand(cls.name, cls())
    from . import document_observer, preferences
    document_observer.install()
    preferences.register()
    from . import import_shape  # Origami_ImportShape, Origami_FoldState, Origami_ReciprocalFigure
    import_shape.register()


register()
