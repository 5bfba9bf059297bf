"""View providers of the fabrication objects.

* :class:`ViewProviderThickPanels` (``OrigamiThickPanels``): Part's own display modes
  ("Flat Lines" by default) with a cardboard panel colour and dark, visible edges; only
  the icon and the default colours are ours.
* :class:`ViewProviderCreasePattern` (``OrigamiCreasePattern``): display mode "Crease", a
  Coin scene with the panels in paper colour and the lines coloured by kind (mountain
  red, valley blue, boundary black, cuts and tab outlines green, other creases grey),
  drawn from the object's hidden ``Segments``/``Kinds``/``PanelPoints``/``PanelSizes``.

Both proxies are stateless (``dumps`` returns None); Coin nodes are rebuilt in ``attach``.
The module path is stored in .FCStd files: keep an alias if a class moves.
"""
from __future__ import annotations

import os

#: default look of the thick panels
PANEL_RGB = (0.85, 0.70, 0.48)
EDGE_RGB = (0.15, 0.10, 0.05)

#: crease-pattern colours: (property, tooltip, RGB, kinds)
PATTERN_COLORS = (
    ("MountainColor", "Colour of mountain folds (M)", (0.85, 0.10, 0.10), "M"),
    ("ValleyColor", "Colour of valley folds (V)", (0.10, 0.25, 0.90), "V"),
    ("BoundaryColor", "Colour of the boundary (B)", (0.0, 0.0, 0.0), "B"),
    ("CutColor", "Colour of cuts and glue-tab outlines (C, T)", (0.0, 0.55, 0.15), "CT"),
    ("OtherColor", "Colour of flat, unassigned and join lines (F, U, J)",
     (0.55, 0.55, 0.55), "FUJ"),
)
PAPER_RGB = (0.99, 0.95, 0.84)


def _icon(name):
    import freecad_origami
    return os.path.join(freecad_origami.ICONS_DIR, name)


def _rgb(color):
    return tuple(float(c) for c in tuple(color)[:3])


# ============================================================== thick panels
class ViewProviderThickPanels:
    """Part display of the thick panels, with our icon and colours."""

    def __init__(self, vobj):
        vobj.Proxy = self
        style_thick_panels(vobj)

    def attach(self, vobj):
        self.ViewObject = vobj
        self.Object = vobj.Object

    def getIcon(self):
        return _icon("Origami_ThickPanels.svg")

    def updateData(self, obj, prop):
        pass

    def onChanged(self, vobj, prop):
        pass

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def style_thick_panels(vobj):
    """Cardboard panels with visible dark edges (works on 0.20 and 1.x)."""
    props = set(vobj.PropertiesList)
    if "ShapeAppearance" in props:  # FreeCAD 1.x: a material list beside ShapeColor
        try:
            import FreeCAD
            mat = FreeCAD.Material()
            mat.DiffuseColor = PANEL_RGB
            vobj.ShapeAppearance = (mat,)
        except Exception:
            pass
    for name, value in (("ShapeColor", PANEL_RGB), ("LineColor", EDGE_RGB),
                        ("LineWidth", 1.5), ("PointSize", 1.0)):
        if name in props:
            try:
                setattr(vobj, name, value)
            except Exception:
                pass
    if "DisplayMode" in vobj.PropertiesList:
        try:
            vobj.DisplayMode = "Flat Lines"
        except Exception:
            pass


def attach_thick_view_provider(vobj):
    ViewProviderThickPanels(vobj)
    return vobj.Proxy


# ============================================================ crease pattern
class ViewProviderCreasePattern:
    """Coin display of a crease pattern (see the module docstring)."""

    def __init__(self, vobj):
        self._add_properties(vobj)
        vobj.Proxy = self

    @staticmethod
    def _add_properties(vobj):
        have = set(vobj.PropertiesList)
        for name, tip, rgb, _k in PATTERN_COLORS:
            if name not in have:
                vobj.addProperty("App::PropertyColor", name, "Origami", tip)
                setattr(vobj, name, rgb)
        if "PaperColor" not in have:
            vobj.addProperty("App::PropertyColor", "PaperColor", "Origami",
                             "Colour of the panels")
            vobj.PaperColor = PAPER_RGB
        if "CreaseWidth" not in have:
            vobj.addProperty("App::PropertyFloat", "CreaseWidth", "Origami",
                             "Line width of the creases in pixels")
            vobj.CreaseWidth = 2.5

    def attach(self, vobj):
        from pivy import coin

        self._add_properties(vobj)
        self.ViewObject = vobj
        self.Object = vobj.Object
        self.root = coin.SoSeparator()
        panels = coin.SoSeparator()
        hints = coin.SoShapeHints()
        hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
        hints.shapeType = coin.SoShapeHints.UNKNOWN_SHAPE_TYPE
        hints.faceType = coin.SoShapeHints.UNKNOWN_FACE_TYPE
        light0 = coin.SoLightModel()
        light0.model = coin.SoLightModel.BASE_COLOR
        self.paper_material = coin.SoMaterial()
        offset = coin.SoPolygonOffset()
        offset.factor = 1.0
        offset.units = 1.0
        self.panel_coords = coin.SoCoordinate3()
        self.faces = coin.SoFaceSet()
        for node in (hints, light0, self.paper_material, offset, self.panel_coords,
                     self.faces):
            panels.addChild(node)
        self.root.addChild(panels)

        lines = coin.SoSeparator()
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        lines.addChild(light)
        self.line_coords = coin.SoCoordinate3()
        lines.addChild(self.line_coords)
        self.line_materials, self.line_styles, self.line_sets = {}, {}, {}
        for name, _tip, _rgb, _k in PATTERN_COLORS:
            sep = coin.SoSeparator()
            mat = coin.SoMaterial()
            style = coin.SoDrawStyle()
            lset = coin.SoIndexedLineSet()
            for node in (mat, style, lset):
                sep.addChild(node)
            lines.addChild(sep)
            self.line_materials[name] = mat
            self.line_styles[name] = style
            self.line_sets[name] = lset
        self.root.addChild(lines)
        vobj.addDisplayMode(self.root, "Crease")
        self._update_style(vobj)
        self._update_geometry(vobj.Object)

    def getDisplayModes(self, vobj):
        return ["Crease"]

    def getDefaultDisplayMode(self):
        return "Crease"

    def setDisplayMode(self, mode):
        return mode

    def updateData(self, obj, prop):
        if prop == "Shape" and getattr(self, "root", None) is not None:
            self._update_geometry(obj)

    def onChanged(self, vobj, prop):
        if getattr(self, "root", None) is None:
            return
        if prop in [c[0] for c in PATTERN_COLORS] or prop in ("CreaseWidth", "PaperColor"):
            self._update_style(vobj)

    def getIcon(self):
        return _icon("Origami_CreasePattern.svg")

    def _update_style(self, vobj):
        if "PaperColor" not in vobj.PropertiesList:
            return
        self.paper_material.diffuseColor.setValue(*_rgb(vobj.PaperColor))
        width = max(float(vobj.CreaseWidth), 0.5)
        for name, _tip, _rgb0, _k in PATTERN_COLORS:
            self.line_materials[name].diffuseColor.setValue(*_rgb(getattr(vobj, name)))
            self.line_styles[name].lineWidth.setValue(width)

    def _update_geometry(self, obj):
        segs = [(v.x, v.y, v.z) for v in getattr(obj, "Segments", [])]
        kinds = getattr(obj, "Kinds", "") or ""
        pts = [(v.x, v.y, v.z) for v in getattr(obj, "PanelPoints", [])]
        sizes = list(getattr(obj, "PanelSizes", []))
        if len(segs) != 2 * len(kinds) or sum(sizes) != len(pts):
            segs, kinds, pts, sizes = [], "", [], []
        self.panel_coords.point.setNum(len(pts))
        if pts:
            self.panel_coords.point.setValues(0, len(pts), pts)
        self.faces.numVertices.setNum(len(sizes))
        if sizes:
            self.faces.numVertices.setValues(0, len(sizes), sizes)
        self.line_coords.point.setNum(len(segs))
        if segs:
            self.line_coords.point.setValues(0, len(segs), segs)
        for name, _tip, _rgb0, letters in PATTERN_COLORS:
            idx = []
            for i, k in enumerate(kinds):
                if k in letters:
                    idx.extend((2 * i, 2 * i + 1, -1))
            lset = self.line_sets[name]
            lset.coordIndex.setNum(len(idx))
            if idx:
                lset.coordIndex.setValues(0, len(idx), idx)

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def attach_crease_view_provider(vobj):
    ViewProviderCreasePattern(vobj)
    return vobj.Proxy


def register():
    """Make the app-layer factories attach these view providers to new objects."""
    from ..app import thick_object, crease_pattern_object
    thick_object.set_view_provider_factory(attach_thick_view_provider)
    crease_pattern_object.set_view_provider_factory(attach_crease_view_provider)


register()
