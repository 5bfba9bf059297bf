"""FreeCAD document objects (FeaturePython proxies). Imports FreeCAD and Part, never the GUI.

Import the submodules explicitly (``from freecad_origami.app import surface_object``): this
package's ``__init__`` stays empty so that the math layers can be imported without FreeCAD.
"""

# The scripting API (app/api.py), loaded lazily so that importing this package alone does
# not import FreeCAD: ``from freecad_origami.app import make_design``.
_API = ("make_surface", "make_design", "make_reciprocal_figure", "make_thick_panels",
        "make_crease_pattern", "make_fold_state", "make_pattern")


def __getattr__(name):
    if name in _API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
_API += ("analyze", "export", "export_kit", "fit_to_face")
