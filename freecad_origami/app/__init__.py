"""FreeCAD document objects (FeaturePython proxies). Imports FreeCAD and Part, never the GUI.

Import the submodules explicitly (``from freecad_origami.app import surface_object``): this
package's ``__init__`` stays empty so that the math layers can be imported without FreeCAD.
"""
