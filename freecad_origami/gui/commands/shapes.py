"""Commands that make objects from other objects: ``Origami_ImportShape`` (a Mesh or Part
object as an Origami surface, :func:`freecad_origami.app.shape_import.import_object`),
``Origami_FoldState`` (:func:`freecad_origami.app.api.make_fold_state`) and
``Origami_ReciprocalFigure`` (:func:`freecad_origami.app.api.make_reciprocal_figure`), each
one undoable step per selected object."""
from __future__ import annotations

import FreeCAD
import FreeCADGui

from ...errors import FoldingSimulationError, OrigamiError
from ...app.feature import transaction
from . import base
from .base import _Command


def _selected_shapes():
    from ...app.surface_object import is_surface_object
    out = []
    for o in FreeCADGui.Selection.getSelection():
        if is_surface_object(o) or getattr(getattr(o, "Proxy", None), "Type", "").startswith(
                "Origami"):
            continue
        if o.isDerivedFrom("Mesh::Feature") or o.isDerivedFrom("Part::Feature"):
            out.append(o)
    return out


class ImportShapeCommand(_Command):
    name = "Origami_ImportShape"
    icon = "Origami_ImportShape.svg"
    menu = "Import &shape as surface"
    tooltip = ("Make an Origami surface from the selected Mesh or Part object: mesh "
               "facets (coplanar neighbours merged into panels) or the planar faces of "
               "a shape")

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and bool(_selected_shapes())

    def run(self):
        from ...app.shape_import import import_object
        sel = _selected_shapes()
        if not sel:
            raise OrigamiError("select a Mesh or Part object")
        base.select([import_object(o) for o in sel])


def _fold_state_hint(obj):
    """What a designer can do when the motion of ``obj`` cannot be followed: a design solved
    or dragged without both Developability and FlatFoldability is only known to fold to first
    order (an infinitesimal mode); with both, a quad mesh with planar panels folds finitely
    (Tachi, §5). "" when that is not the case."""
    if not (hasattr(obj, "Developability") and hasattr(obj, "FlatFoldability")):
        return ""
    if obj.Developability and obj.FlatFoldability:
        return ""
    return (f"'{obj.Label}' is flexible to first order, which need not give a finite motion; "
            "a quad design folds finitely when it is solved or dragged with Developable and "
            "Flat-foldable on (Tachi, §5)")


class FoldStateCommand(_Command):
    name = "Origami_FoldState"
    icon = "Origami_FoldState.svg"
    menu = "Fold &state"
    tooltip = ("Add a fold state of the selected Origami surface or design: its rigid "
               "folding motion is simulated once, the FoldAngle property picks the state")

    SOURCES = ("OrigamiSurface", "OrigamiDesign", "OrigamiFit")

    def IsActive(self):
        return bool(base.selected_with_type(self.SOURCES))

    def run(self):
        from ...app.api import make_fold_state
        made = []
        for o in base.selected_with_type(self.SOURCES):
            try:
                with transaction(o.Document, f"Fold state of {o.Label}"):
                    # hides its source: the state replaces it on screen
                    made.append(make_fold_state(o))
            except FoldingSimulationError as exc:
                hint = _fold_state_hint(o)
                if not hint:
                    raise
                raise FoldingSimulationError(f"{exc}.\n{hint}") from exc
        base.select(made)


class ReciprocalFigureCommand(_Command):
    name = "Origami_ReciprocalFigure"
    icon = "Origami_ReciprocalFigure.svg"
    menu = "&Reciprocal figure"
    tooltip = ("Add the reciprocal figure of the selected solved Origami design (or of a "
               "design fitted to a face) as line geometry beside it (exportable; "
               "ClosureError checks Eq. 11)")
    #: a design, or a fit of one (its fitted vertices and weights)
    SOURCES = ("OrigamiDesign", "OrigamiFit")

    def IsActive(self):
        return bool(base.selected_with_type(self.SOURCES))

    def run(self):
        from ...app.api import make_reciprocal_figure
        made = []
        for o in base.selected_with_type(self.SOURCES):
            with transaction(o.Document, f"Reciprocal figure of {o.Label}"):
                made.append(make_reciprocal_figure(o))
        base.select(made)


COMMAND_CLASSES = (ImportShapeCommand, FoldStateCommand, ReciprocalFigureCommand)
#: command names, in toolbar order
COMMAND_NAMES = tuple(c.name for c in COMMAND_CLASSES)


def register():
    """Register these commands and the view providers of the objects they make
    (idempotent)."""
    from ...app import fold_state_object, reciprocal_object
    from .. import fold_state_viewprovider, reciprocal_viewprovider
    fold_state_object.set_view_provider_factory(fold_state_viewprovider.attach_view_provider)
    reciprocal_object.set_view_provider_factory(reciprocal_viewprovider.attach_view_provider)
    base.register_classes(COMMAND_CLASSES)
