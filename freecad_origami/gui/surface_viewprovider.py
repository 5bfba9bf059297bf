"""View provider of ``OrigamiSurface``: shaded panels and crease lines coloured by assignment.

Display mode "Crease" (default) is our own Coin scene::

    SoSeparator root
      SoCoordinate3                  the vertices (shared)
      SoSeparator panels: SoShapeHints (two-sided, non-convex allowed), SoMaterial,
                          SoPolygonOffset (panels pushed back so lines stay visible),
                          SoIndexedFaceSet
      SoSeparator lines:  SoLightModel BASE_COLOR, then one SoSeparator per line kind
                          {SoMaterial, SoDrawStyle, SoIndexedLineSet}:
                          mountain red, valley blue, boundary / cut black, flat and
                          unassigned grey

Part's own modes ("Flat Lines", "Shaded", "Wireframe", "Points") stay available in the
DisplayMode property, since the object is a ``Part::FeaturePython`` with a real ``Shape``.
The proxy is stateless (``dumps`` returns None); Coin nodes are rebuilt in ``attach``.
"""
from __future__ import annotations

import os


#: (property, tooltip, default RGB) of the colours; the line kinds map FOLD letters to them
_COLORS = (
    ("MountainColor", "Colour of mountain folds (M)", (0.85, 0.10, 0.10)),
    ("ValleyColor", "Colour of valley folds (V)", (0.10, 0.25, 0.90)),
    ("BoundaryColor", "Colour of boundary edges and cuts (B, C)", (0.0, 0.0, 0.0)),
    ("OtherColor", "Colour of flat, unassigned and join edges (F, U, J)", (0.55, 0.55, 0.55)),
    ("PanelColor", "Colour of the panels", (0.97, 0.88, 0.68)),
)
#: line kind → (colour property, letters)
LINE_KINDS = (
    ("MountainColor", "M"),
    ("ValleyColor", "V"),
    ("BoundaryColor", "BC"),
    ("OtherColor", "FUJ"),
)


def _icon(name):
    import freecad_origami
    return os.path.join(freecad_origami.ICONS_DIR, name)


def _rgb(color):
    return tuple(float(c) for c in tuple(color)[:3])


class ViewProviderOrigamiSurface:
    """Coin display of an origami surface (see the module docstring)."""

    def __init__(self, vobj):
        self._add_properties(vobj)
        vobj.Proxy = self

    @staticmethod
    def _add_properties(vobj):
        have = set(vobj.PropertiesList)
        for name, tip, rgb in _COLORS:
            if name not in have:
                vobj.addProperty("App::PropertyColor", name, "Origami", tip)
                setattr(vobj, name, rgb)
        if "CreaseWidth" not in have:
            vobj.addProperty("App::PropertyFloat", "CreaseWidth", "Origami",
                             "Line width of the creases in pixels")
            vobj.CreaseWidth = 3.0
        if "PanelTransparency" not in have:
            vobj.addProperty("App::PropertyPercent", "PanelTransparency", "Origami",
                             "Transparency of the panels in the Crease display mode")
            vobj.PanelTransparency = 0

    # ------------------------------------------------------------ Coin scene
    def attach(self, vobj):
        from pivy import coin

        self._add_properties(vobj)
        self.ViewObject = vobj
        self.Object = vobj.Object
        self.root = coin.SoSeparator()
        self.coords = coin.SoCoordinate3()
        self.root.addChild(self.coords)

        panels = coin.SoSeparator()
        hints = coin.SoShapeHints()
        hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
        hints.shapeType = coin.SoShapeHints.UNKNOWN_SHAPE_TYPE  # two-sided lighting
        hints.faceType = coin.SoShapeHints.UNKNOWN_FACE_TYPE  # non-convex panels tessellated
        hints.creaseAngle = 0.0
        self.panel_material = coin.SoMaterial()
        offset = coin.SoPolygonOffset()
        offset.factor = 1.0
        offset.units = 1.0
        self.faces = coin.SoIndexedFaceSet()
        for node in (hints, self.panel_material, offset, self.faces):
            panels.addChild(node)
        self.root.addChild(panels)

        lines = coin.SoSeparator()
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        lines.addChild(light)
        self.line_materials, self.line_styles, self.line_sets = {}, {}, {}
        for prop, _letters in LINE_KINDS:
            sep = coin.SoSeparator()
            mat = coin.SoMaterial()
            style = coin.SoDrawStyle()
            lset = coin.SoIndexedLineSet()
            for node in (mat, style, lset):
                sep.addChild(node)
            lines.addChild(sep)
            self.line_materials[prop] = mat
            self.line_styles[prop] = style
            self.line_sets[prop] = lset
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
        # "Shape" changes once per successful recompute (and on restore): redraw then,
        # not on every property write (they come one by one and are inconsistent in between)
        if prop == "Shape" and getattr(self, "root", None) is not None:
            self._update_geometry(obj)

    def onChanged(self, vobj, prop):
        if getattr(self, "root", None) is None:
            return
        if prop in [c[0] for c in _COLORS] or prop in ("CreaseWidth", "PanelTransparency"):
            self._update_style(vobj)

    def getIcon(self):
        return _icon("OrigamiSurface.svg")

    # ---------------------------------------------------------- internals
    def _update_style(self, vobj):
        if "PanelColor" not in vobj.PropertiesList:
            return
        self.panel_material.diffuseColor.setValue(*[0.75 * c for c in _rgb(vobj.PanelColor)])
        self.panel_material.ambientColor.setValue(*[0.20 * c for c in _rgb(vobj.PanelColor)])
        # a little self-light keeps panels facing away from the headlight readable
        self.panel_material.emissiveColor.setValue(*[0.30 * c for c in _rgb(vobj.PanelColor)])
        self.panel_material.specularColor.setValue(0.05, 0.05, 0.05)
        self.panel_material.shininess.setValue(0.2)
        self.panel_material.transparency.setValue(vobj.PanelTransparency / 100.0)
        width = max(float(vobj.CreaseWidth), 0.5)
        for prop, _letters in LINE_KINDS:
            self.line_materials[prop].diffuseColor.setValue(*_rgb(getattr(vobj, prop)))
            self.line_styles[prop].lineWidth.setValue(width)

    def _update_geometry(self, obj):
        """Refill the Coin nodes from the object's properties (cheap: no validation).

        Inconsistent data (the object then fails to recompute) leaves an empty display.
        """
        pts = [(v.x, v.y, v.z) for v in obj.Vertices] if "Vertices" in obj.PropertiesList \
            else []
        sizes = list(getattr(obj, "PanelSizes", []))
        idx = list(getattr(obj, "PanelIndices", []))
        ev = list(getattr(obj, "EdgeVertices", []))
        letters = getattr(obj, "Assignment", "") or ""
        n = len(pts)
        ok = (n > 0 and sum(sizes) == len(idx) and all(0 <= i < n for i in idx)
              and all(0 <= i < n for i in ev) and len(ev) % 2 == 0)
        if not ok:
            self.coords.point.setNum(0)
            self.faces.coordIndex.setNum(0)
            for lset in self.line_sets.values():
                lset.coordIndex.setNum(0)
            return
        self.coords.point.setNum(n)
        self.coords.point.setValues(0, n, pts)
        face_index, k = [], 0
        for s in sizes:
            face_index.extend(idx[k:k + s])
            face_index.append(-1)
            k += s
        self.faces.coordIndex.setNum(len(face_index))
        self.faces.coordIndex.setValues(0, len(face_index), face_index)
        # edges: the stored list (with letters), plus panel edges missing from it as "other"
        pairs = [(ev[2 * e], ev[2 * e + 1]) for e in range(len(ev) // 2)]
        if len(letters) != len(pairs):
            letters = "U" * len(pairs)
        seen = {(min(u, v), max(u, v)) for u, v in pairs}
        k = 0
        for s in sizes:
            p = idx[k:k + s]
            k += s
            for a, b in zip(p, p[1:] + p[:1]):
                key = (min(a, b), max(a, b))
                if key not in seen:
                    seen.add(key)
                    pairs.append(key)
                    letters += "U"
        for prop, kinds in LINE_KINDS:
            line_index = []
            for (u, v), c in zip(pairs, letters):
                if c in kinds:
                    line_index.extend((u, v, -1))
            lset = self.line_sets[prop]
            lset.coordIndex.setNum(len(line_index))
            if line_index:
                lset.coordIndex.setValues(0, len(line_index), line_index)

    # -------------------------------------------------------- serialization
    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def attach_view_provider(vobj):
    """Attach the Origami view provider to ``vobj`` (used by make_surface_object)."""
    ViewProviderOrigamiSurface(vobj)
    return vobj.Proxy
