"""``Origami_NewPattern``: add a parametric pattern (Miura-ori, Kresling tube, …).

A kind picker (one line per kind with what it can do); the new ``OrigamiPattern`` is selected
so that the property editor shows its typed parameters, which recompute it and everything
made from it. The work is :func:`add_pattern`, callable from macros and tests.
"""
from __future__ import annotations

import FreeCAD
import FreeCADGui

from . import base
from .base import _Command, _qt


def pattern_choices():
    """``[(kind, label)]`` for the picker: the kind's title and its claim."""
    from ...core.patterns import PATTERNS
    return [(name, f"{k.title} — {k.claim().sentence().split(' — ')[0]}")
            for name, k in PATTERNS.items()]


def add_pattern(kind, doc=None, **parameters):
    """Add an ``OrigamiPattern`` of ``kind`` to ``doc`` (default: the active document, else a
    new one), select it and fit the view; returns the object."""
    from ...app import api
    doc = doc or FreeCAD.ActiveDocument or FreeCAD.newDocument("Origami")
    obj = api.make_pattern(doc, kind, **parameters)
    base.select(obj)
    if FreeCAD.GuiUp:
        view = getattr(FreeCADGui.ActiveDocument, "ActiveView", None)
        if view is not None and hasattr(view, "fitAll"):
            view.fitAll()
    return obj


class NewPatternCommand(_Command):
    name = "Origami_NewPattern"
    icon = "Origami_NewExample.svg"
    menu = "New &pattern..."
    tooltip = ("Add a parametric pattern (Miura-ori, generalised Miura, eggbox, Kresling, "
               "Yoshimura, prismatic tube, square twist, waterbomb); its properties recompute it")

    def run(self):
        _, _, QtWidgets = _qt()
        choices = pattern_choices()
        labels = [label for _k, label in choices]
        label, ok = QtWidgets.QInputDialog.getItem(
            FreeCADGui.getMainWindow(), "New origami pattern", "Pattern:", labels, 0, False)
        if ok and label:
            add_pattern(choices[labels.index(label)][0])


COMMAND_CLASSES = (NewPatternCommand,)
COMMAND_NAMES = tuple(c.name for c in COMMAND_CLASSES)


def register():
    """Register the pattern command with FreeCADGui (idempotent)."""
    base.register_classes(COMMAND_CLASSES)
