"""The Origami workbench commands, gathered in one package.

* :mod:`.base` — the :class:`~.base._Command` base, the Qt shim, the error report, the
  dialogs switch;
* :mod:`.design` — import a file, new example, solve, drag, analyze;
* :mod:`.shapes` — import a Mesh/Part shape, fold state, reciprocal figure;
* :mod:`.patterns` — a new parametric pattern (Miura-ori, Kresling tube, …);
* :mod:`.fitting` — fit a design to a face of the model;
* :mod:`.fabrication` — thick panels, crease pattern, export, fold.

The plain functions behind the design commands are re-exported here under the names this
module had (``freecad_origami.gui.commands.add_example`` …). Importing the package registers
every command (:func:`register`).
"""
from . import base, design, fabrication, fitting, patterns, shapes
from .base import _Command, _report, _qt, _icon  # noqa: F401
from .design import (IMPORT_FILTER, EXAMPLE_EDGE, available_examples, add_example,  # noqa: F401
                     import_surface, make_and_solve, solve_selected, analyze_object,
                     ImportSurfaceCommand, NewExampleCommand, SolveCommand, DragCommand,
                     AnalyzeCommand, COMMAND_CLASSES)

#: command names in the order of the "Origami" toolbar and menu
TOOLBAR_COMMANDS = (tuple(c.name for c in design.COMMAND_CLASSES) + patterns.COMMAND_NAMES
                    + fitting.COMMAND_NAMES + shapes.COMMAND_NAMES)
MENU_COMMANDS = TOOLBAR_COMMANDS
#: the "Origami fabrication" toolbar and menu
FABRICATION_COMMANDS = tuple(fabrication.COMMANDS)


def register():
    """Register every command, the view providers of the objects they make, the document
    observer and the preferences page (idempotent)."""
    from .. import document_observer, preferences
    design.register()
    shapes.register()
    patterns.register()
    fitting.register()
    fabrication.register()
    document_observer.install()
    preferences.register()


register()
