"""FreeCAD GUI layer: workbench set-up, commands, view providers (needs FreeCADGui).

Importing this package registers the Origami view provider with
:mod:`freecad_origami.app.surface_object`, so objects made by ``make_surface_object`` get it,
and the report lines of refused property values with :mod:`.refusal_lines` (the app layer
never imports the GUI itself).
"""


def _attach_view_provider(vobj):
    from .surface_viewprovider import attach_view_provider
    return attach_view_provider(vobj)


def _register():
    from ..app import surface_object
    from . import refusal_lines
    surface_object.set_view_provider_factory(_attach_view_provider)
    refusal_lines.register()       # one report line per refused edit, not per keystroke


_register()
