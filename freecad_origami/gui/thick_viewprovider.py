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

from . import coin_lines as cl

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


# ============================================================== thick panels
class ViewProviderThickPanels(cl.ViewProvider):
    """Part display of the thick panels, with our icon and colours."""

    ICON = "Origami_ThickPanels.svg"

    def __init__(self, vobj):
        super().__init__(vobj)
        style_thick_panels(vobj)

    def updateData(self, obj, prop):
        pass

    def onChanged(self, vobj, prop):
        pass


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
class ViewProviderCreasePattern(cl.CoinViewProvider):
    """Coin display of a crease pattern (see the module docstring)."""

    ICON = "Origami_CreasePattern.svg"
    DISPLAY_MODE = "Crease"
    PROPERTIES = cl.color_properties(PATTERN_COLORS) + (
        ("App::PropertyColor", "PaperColor", "Colour of the panels", PAPER_RGB),
        ("App::PropertyFloat", "CreaseWidth", "Line width of the creases in pixels", 2.5),
    )

    def _build_scene(self):
        from pivy import coin
        root = coin.SoSeparator()
        self.panel_coords = coin.SoCoordinate3()
        self.faces = coin.SoFaceSet()
        panels, self.paper_material = cl.panel_group(self.faces, coords=self.panel_coords,
                                                     lit=False)
        root.addChild(panels)
        self.line_coords = coin.SoCoordinate3()
        lines, self.line_materials, self.line_styles, self.line_sets = cl.line_kinds(
            [c[0] for c in PATTERN_COLORS], coords=self.line_coords)
        root.addChild(lines)
        return root

    def _update_style(self, vobj):
        self.paper_material.diffuseColor.setValue(*cl.rgb(vobj.PaperColor))
        cl.style_lines(vobj, self.line_materials, self.line_styles,
                       max(float(vobj.CreaseWidth), 0.5))

    def _update_geometry(self, obj):
        segs = [(v.x, v.y, v.z) for v in getattr(obj, "Segments", [])]
        kinds = getattr(obj, "Kinds", "") or ""
        pts = [(v.x, v.y, v.z) for v in getattr(obj, "PanelPoints", [])]
        sizes = list(getattr(obj, "PanelSizes", []))
        if len(segs) != 2 * len(kinds) or sum(sizes) != len(pts):
            segs, kinds, pts, sizes = [], "", [], []
        cl.set_values(self.panel_coords.point, pts)
        cl.set_values(self.faces.numVertices, sizes)
        cl.set_values(self.line_coords.point, segs)
        pairs = [(2 * i, 2 * i + 1) for i in range(len(kinds))]
        rows = [(c[0], c[3]) for c in PATTERN_COLORS]
        for name, index in cl.kind_indices(pairs, kinds, rows).items():
            cl.set_values(self.line_sets[name].coordIndex, index)


def attach_crease_view_provider(vobj):
    ViewProviderCreasePattern(vobj)
    return vobj.Proxy


def register():
    """Make the app-layer factories attach these view providers to new objects."""
    from ..app import thick_object, crease_pattern_object
    thick_object.set_view_provider_factory(attach_thick_view_provider)
    crease_pattern_object.set_view_provider_factory(attach_crease_view_provider)


register()
