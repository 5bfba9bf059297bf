"""The design commands of the Origami workbench.

Each command is a thin GUI shell around a plain function that tests and macros can call:

* ``Origami_ImportSurface`` → :func:`import_surface` (FOLD / OBJ / SVG via
  ``freecad_origami.io.read``)
* ``Origami_NewExample`` → :func:`add_example` (one of :func:`available_examples`)
* ``Origami_Solve`` → :func:`solve_selected` / :func:`make_and_solve` (an ``OrigamiDesign``
  from an ``OrigamiSurface``, the two-step initial solution of Tachi §3)
* ``Origami_Drag`` → :func:`freecad_origami.gui.drag_taskpanel.open_drag_panel` (the design's
  edit mode)
* ``Origami_Analyze`` → :func:`analyze_object` → :func:`freecad_origami.app.api.analyze`
  (first-order modes and the flexibility classification)
"""
from __future__ import annotations

import os

import numpy as np

import FreeCAD
import FreeCADGui

from ...errors import OrigamiError, SolverError
from ...app.feature import transaction
from . import base
from .base import _Command

IMPORT_FILTER = ("Origami surfaces (*.fold *.obj *.svg);;FOLD (*.fold);;"
                 "Wavefront OBJ (*.obj);;SVG crease pattern (*.svg);;All files (*)")


# ----------------------------------------------------------------- examples
def available_examples():
    """The built-in examples: a list of ``(key, label, build)``; ``build()`` returns a Surface
    (the basic Miura-ori, then the generators of :mod:`freecad_origami.core.generators`)."""
    from ...core import examples_basic, generators  # the example catalogue itself (data)

    out = [
        ("miura", "Miura-ori, 4 × 4 crease pattern (flat, 20 mm panels)",
         lambda: examples_basic.miura_ori(4, 4, a=20.0, b=20.0, name="Miura-ori")),
    ]
    names = list(generators.example_names())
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
    from ...core import generators  # the catalogue, scaled for the view below
    s = generators.make_example(name)
    X = np.asarray(s.vertices, dtype=float)
    factor = EXAMPLE_EDGE / float(s.scale) if s.scale > 0 else EXAMPLE_EDGE
    out = s.with_vertices(X * factor)
    out.name = s.name or name
    return out


def _miura_partly_folded():
    from ...core import examples_basic  # the catalogue (data)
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
        from ... import io  # read first: a bad file leaves the document untouched
        surface = io.read(path)
        if not surface.name:
            surface.name = os.path.splitext(os.path.basename(path))[0]
        return surface

    return _add_surface(doc, build, f"Import {os.path.basename(path)}", source_file=path)


def _add_surface(doc, build, title, source_file=""):
    from ...app.surface_object import make_surface_object

    new_doc = False
    if doc is None:
        doc = FreeCAD.ActiveDocument
        if doc is None:
            doc = FreeCAD.newDocument("Origami")
            new_doc = True
    surface = build()  # errors here leave the document untouched
    with transaction(doc, title):
        obj = make_surface_object(doc, surface, source_file=source_file)
    base.select(obj)
    base.fit_view(doc, isometric=new_doc)
    return obj


# ----------------------------------------------------------------- commands
class ImportSurfaceCommand(_Command):
    name = "Origami_ImportSurface"
    icon = "Origami_ImportSurface.svg"
    menu = "&Import surface..."
    tooltip = ("Import a polyhedral surface or crease pattern from a FOLD, OBJ or SVG file "
               "as an Origami surface")

    def run(self):
        _, _, QtWidgets = base._qt()
        start = FreeCAD.ParamGet(base.PARAMS).GetString("LastImportDir",
                                                        os.path.expanduser("~"))
        path, _filter = QtWidgets.QFileDialog.getOpenFileName(
            FreeCADGui.getMainWindow(), "Import origami surface", start, IMPORT_FILTER)
        if not path:
            return
        FreeCAD.ParamGet(base.PARAMS).SetString("LastImportDir", os.path.dirname(path))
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
        _, _, QtWidgets = base._qt()
        labels = [label for _k, label, _b in examples]
        label, ok = QtWidgets.QInputDialog.getItem(
            FreeCADGui.getMainWindow(), "New origami example", "Example:", labels, 0, False)
        if ok and label:
            add_example(examples[labels.index(label)][0])


# ------------------------------------------------------------- design commands
def _selected(kind=None):
    """Selected document objects of ``kind`` ('surface', 'design' or None for both)."""
    from ...app.surface_object import is_surface_object
    from ...app.design_object import is_design_object
    out = []
    for o in FreeCADGui.Selection.getSelection():
        if kind in (None, "surface") and is_surface_object(o):
            out.append(o)
        elif kind in (None, "design") and is_design_object(o):
            out.append(o)
    return out


def make_and_solve(source, doc=None):
    """Make an ``OrigamiDesign`` from the ``OrigamiSurface`` ``source`` and solve it, as ONE
    undoable step. A failed solve keeps the (complete, unsolved) design with ``Status`` saying
    why and re-raises the :class:`SolverError`. Returns the design."""
    from ...app import design_object as do
    doc = doc or source.Document
    # a failed solve keeps the complete, unsolved design (its Status says why)
    with transaction(doc, f"Solve {source.Label}", commit_on=SolverError):
        obj = do.make_design_object(doc, source)
        do.solve(obj, transaction=False)
    base.hide(source)
    return obj


def solve_selected():
    """Solve the selected designs and make (and solve) designs of the selected surfaces."""
    from ...app import design_object as do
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
    if out:  # the new (or re-solved) designs are what the user works on
        base.select(out)
    return out


def _fit():
    base.fit_view()


def analyze_object(obj):
    """:func:`freecad_origami.app.api.analyze` of ``obj`` as ``(text, dict)``: the report text
    (also printed to the report view) and the result's ``to_dict()``."""
    from ...app import api
    res = api.analyze(obj)
    return res.message, res.to_dict()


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
        from .. import drag_taskpanel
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
            _, _, QtWidgets = base._qt()
            QtWidgets.QMessageBox.information(FreeCADGui.getMainWindow(), "Origami analysis",
                                              "\n\n".join(texts))


COMMAND_CLASSES = (ImportSurfaceCommand, NewExampleCommand, SolveCommand, DragCommand,
                   AnalyzeCommand)


def register():
    """Register these commands and the design view provider (idempotent)."""
    from ...app import design_object
    from ..design_viewprovider import attach_view_provider
    design_object.set_view_provider_factory(attach_view_provider)
    base.register_classes(COMMAND_CLASSES)
