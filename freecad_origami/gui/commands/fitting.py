"""``Origami_FitToFace``: fit the selected solved design to the selected face of the model.

Select an ``OrigamiDesign`` (in the tree or the 3D view) and one face of another object (a
click on it in the 3D view, e.g. a Part cylinder's curved face), then run the command: an
``OrigamiFit`` (:func:`freecad_origami.app.api.fit_to_face`) is added in one undoable step,
shown instead of the design and selected, so the property editor shows its MaxDistance,
RMSDistance, Residual and Status. The work is :func:`fit_selected`, callable from macros and
tests.
"""
from __future__ import annotations

import FreeCAD
import FreeCADGui

from ...errors import OrigamiError
from ...app.feature import transaction
from . import base
from .base import _Command


def _is_origami(obj):
    return str(getattr(getattr(obj, "Proxy", None), "Type", "") or "").startswith("Origami")


def selected_design_and_face(selection=None):
    """``(design, (object, "FaceN"))`` of the selection (``Selection.getSelectionEx()``
    entries); either is None when it is not selected. A face of an Origami object (a panel
    of the design itself) is no target."""
    from ...app.design_object import is_design_object
    design = face = None
    for sel in (FreeCADGui.Selection.getSelectionEx() if selection is None else selection):
        obj = sel.Object
        if design is None and is_design_object(obj):
            design = obj
            continue
        if face is None and not _is_origami(obj):
            faces = [s for s in sel.SubElementNames if str(s).startswith("Face")]
            if faces:
                face = (obj, faces[0])
    return design, face


def fit_selected(selection=None):
    """Fit the selected design to the selected face (one undoable step); returns the new
    ``OrigamiFit``. Raises :class:`OrigamiError` saying what to select."""
    from ...app import api
    design, face = selected_design_and_face(selection)
    if design is None or face is None:
        missing = " and ".join(w for w, v in (("a solved Origami design", design),
                                              ("one face of another object", face)) if v is None)
        raise OrigamiError(f"select {missing} (Ctrl+click the face in the 3D view)")
    with transaction(design.Document, f"Fit {design.Label} to {face[0].Label} {face[1]}"):
        fit = api.fit_to_face(design, face)
    base.select(fit)
    base.fit_view(design.Document)
    return fit


class FitToFaceCommand(_Command):
    name = "Origami_FitToFace"
    icon = "Origami_FitToFace.svg"
    menu = "&Fit design to face"
    tooltip = ("Fit the selected solved Origami design to the selected face of another object "
               "(e.g. a cylinder's curved face), keeping the design's constraints; the fit "
               "follows the face when it moves or changes")

    def IsActive(self):
        if FreeCAD.ActiveDocument is None:
            return False
        design, face = selected_design_and_face()
        return design is not None and face is not None

    def run(self):
        fit_selected()


COMMAND_CLASSES = (FitToFaceCommand,)
COMMAND_NAMES = tuple(c.name for c in COMMAND_CLASSES)


def register():
    """Register the command and the fit's view provider (idempotent)."""
    from ...app import fit_object
    from .. import fit_viewprovider
    fit_object.set_view_provider_factory(fit_viewprovider.attach_view_provider)
    base.register_classes(COMMAND_CLASSES)
