"""View provider of ``OrigamiDesign``: shaded panels, creases coloured by assignment
(mountain red, valley blue, boundary black, others grey), and the reciprocal figure drawn
beside the surface (offset to the side, scaled to the surface's size, green; property
``ShowReciprocal``).

Display mode "Design"::

    SoSeparator root
      SoSwitch body (whichChild -1 while the drag overlay shows the live state)
        SoCoordinate3, panels {SoShapeHints, SoMaterial, SoPolygonOffset, SoIndexedFaceSet},
        lines {SoLightModel BASE_COLOR, SoDrawStyle, one {SoMaterial, SoIndexedLineSet} per kind}
      SoSwitch reciprocal {SoLightModel, SoMaterial, SoDrawStyle, SoCoordinate3, SoLineSet}

Vertex markers (SoMarkerSet) are shown in edit mode by the drag overlay
(:mod:`freecad_origami.gui.coin_overlay`). Double-click opens the drag task panel.
The proxy is stateless (``dumps`` returns None).
"""
from __future__ import annotations

import os

import numpy as np

_COLORS = (
    ("MountainColor", "Colour of mountain folds (M)", (0.85, 0.10, 0.10)),
    ("ValleyColor", "Colour of valley folds (V)", (0.10, 0.25, 0.90)),
    ("BoundaryColor", "Colour of boundary edges and cuts (B, C)", (0.0, 0.0, 0.0)),
    ("OtherColor", "Colour of flat and unassigned edges (F, U, J)", (0.55, 0.55, 0.55)),
    ("PanelColor", "Colour of the panels", (0.97, 0.88, 0.68)),
    ("ReciprocalColor", "Colour of the reciprocal figure", (0.05, 0.60, 0.25)),
)
LINE_KINDS = (("MountainColor", "M"), ("ValleyColor", "V"), ("BoundaryColor", "BC"),
              ("OtherColor", "FUJ"))


def _icon(name):
    import freecad_origami
    return os.path.join(freecad_origami.ICONS_DIR, name)


def _rgb(c):
    return tuple(float(x) for x in tuple(c)[:3])


def topology_lists(obj):
    """(faces: list of index lists, pairs: list of (u, v), letters) of a design object."""
    sizes = list(obj.PanelSizes)
    idx = list(obj.PanelIndices)
    faces, k = [], 0
    for s in sizes:
        faces.append(idx[k:k + s])
        k += s
    ev = list(obj.EdgeVertices)
    pairs = [(ev[2 * e], ev[2 * e + 1]) for e in range(len(ev) // 2)]
    letters = obj.Assignment or ""
    if len(letters) != len(pairs):
        letters = "U" * len(pairs)
    return faces, pairs, letters


def line_indices(pairs, letters):
    """Kind (colour property) → flat coordIndex list [u, v, -1, …]."""
    out = {}
    for prop, kinds in LINE_KINDS:
        li = []
        for (u, v), c in zip(pairs, letters):
            if c in kinds:
                li.extend((u, v, -1))
        out[prop] = li
    return out


def reciprocal_placement(X, segment_points, gap=0.25, size=0.7):
    """(scale, offset) that put the reciprocal figure beside the surface: display point =
    scale · p + offset; the figure's bounding-box diagonal is ``size`` × the surface's, its
    box starts ``gap`` × the surface's diagonal to the +X side of the surface's box, centred in
    Y and Z."""
    X = np.asarray(X, float)
    P = np.asarray(segment_points, float).reshape(-1, 3)
    if not len(X) or not len(P) or not np.isfinite(P).all():
        return 1.0, np.zeros(3)
    lo, hi = X.min(axis=0), X.max(axis=0)
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    plo, phi = P.min(axis=0), P.max(axis=0)
    pdiag = float(np.linalg.norm(phi - plo))
    s = size * diag / pdiag if pdiag > 0 else 1.0
    centre = 0.5 * (lo + hi)
    pc = 0.5 * (plo + phi)
    target = centre.copy()
    target[0] = hi[0] + gap * diag + 0.5 * s * (phi[0] - plo[0])
    return s, target - s * pc


class ViewProviderOrigamiDesign:
    """Coin display of an origami design (see the module docstring)."""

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
        if "ShowReciprocal" not in have:
            vobj.addProperty("App::PropertyBool", "ShowReciprocal", "Origami",
                             "Draw the reciprocal figure beside the surface")
            vobj.ShowReciprocal = True
        if "HiddenCreases" not in have:
            vobj.addProperty("App::PropertyBool", "HiddenCreases", "Origami",
                             "Draw creases hidden behind panels as thin pale lines")
            vobj.HiddenCreases = True
        if "PanelTransparency" not in have:
            vobj.addProperty("App::PropertyPercent", "PanelTransparency", "Origami",
                             "Transparency of the panels")
            vobj.PanelTransparency = 0

    def attach(self, vobj):
        from pivy import coin
        self._add_properties(vobj)
        self.ViewObject = vobj
        self.Object = vobj.Object
        self.root = coin.SoSeparator()
        self.body = coin.SoSwitch()
        self.body.whichChild = coin.SO_SWITCH_ALL
        self.root.addChild(self.body)
        self.coords = coin.SoCoordinate3()
        self.body.addChild(self.coords)
        panels = coin.SoSeparator()
        hints = coin.SoShapeHints()
        hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
        hints.shapeType = coin.SoShapeHints.UNKNOWN_SHAPE_TYPE
        hints.faceType = coin.SoShapeHints.UNKNOWN_FACE_TYPE
        hints.creaseAngle = 0.0
        self.panel_material = coin.SoMaterial()
        offset = coin.SoPolygonOffset()
        offset.factor = 1.0
        offset.units = 1.0
        self.faces = coin.SoIndexedFaceSet()
        for n in (hints, self.panel_material, offset, self.faces):
            panels.addChild(n)
        self.body.addChild(panels)
        lines = coin.SoSeparator()
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        lines.addChild(light)
        self.line_materials, self.line_sets = {}, {}
        # hidden creases first: thin pale lines where the depth test fails (behind panels)
        self.hidden_switch = coin.SoSwitch()
        hidden = coin.SoSeparator()
        if hasattr(coin, "SoDepthBuffer"):
            depth = coin.SoDepthBuffer()
            depth.function = coin.SoDepthBuffer.GREATER
            depth.write = False
            hidden.addChild(depth)
            self.hidden_switch.addChild(hidden)
        hstyle = coin.SoDrawStyle()
        hstyle.lineWidth = 1.0
        hidden.addChild(hstyle)
        self.hidden_materials = {}
        self.line_style = coin.SoDrawStyle()
        visible = coin.SoSeparator()
        visible.addChild(self.line_style)
        for prop, _ in LINE_KINDS:
            ls = coin.SoIndexedLineSet()
            for group, mats in ((visible, self.line_materials),
                                (hidden, self.hidden_materials)):
                sep = coin.SoSeparator()
                mat = coin.SoMaterial()
                sep.addChild(mat)
                sep.addChild(ls)  # the same line set in both passes
                group.addChild(sep)
                mats[prop] = mat
            self.line_sets[prop] = ls
        lines.addChild(self.hidden_switch)
        lines.addChild(visible)
        self.body.addChild(lines)
        # reciprocal figure
        self.rec_switch = coin.SoSwitch()
        rsep = coin.SoSeparator()
        rl = coin.SoLightModel()
        rl.model = coin.SoLightModel.BASE_COLOR
        self.rec_material = coin.SoMaterial()
        self.rec_style = coin.SoDrawStyle()
        self.rec_coords = coin.SoCoordinate3()
        self.rec_lines = coin.SoLineSet()
        for n in (rl, self.rec_material, self.rec_style, self.rec_coords, self.rec_lines):
            rsep.addChild(n)
        self.rec_switch.addChild(rsep)
        self.root.addChild(self.rec_switch)
        vobj.addDisplayMode(self.root, "Design")
        self._update_style(vobj)
        self._update_geometry(vobj.Object)

    def getDisplayModes(self, vobj):
        return ["Design"]

    def getDefaultDisplayMode(self):
        return "Design"

    def setDisplayMode(self, mode):
        return mode

    def updateData(self, obj, prop):
        if prop in ("Shape", "ReciprocalSegments") and getattr(self, "root", None) is not None:
            self._update_geometry(obj)

    def onChanged(self, vobj, prop):
        if getattr(self, "root", None) is None:
            return
        if prop in [c[0] for c in _COLORS] or prop in ("CreaseWidth", "PanelTransparency",
                                                       "ShowReciprocal", "HiddenCreases"):
            self._update_style(vobj)

    def getIcon(self):
        return _icon("OrigamiDesign.svg")

    def claimChildren(self):
        base = getattr(self.Object, "Base", None) if hasattr(self, "Object") else None
        return [base] if base is not None else []

    def doubleClicked(self, vobj):
        import FreeCAD
        from ..errors import OrigamiError
        from . import drag_taskpanel
        try:
            drag_taskpanel.open_drag_panel(vobj.Object)
        except OrigamiError as exc:
            FreeCAD.Console.PrintWarning(f"Origami: {exc}\n")
        return True

    def setupContextMenu(self, vobj, menu):
        from PySide import QtGui
        try:
            from PySide import QtWidgets
        except ImportError:
            QtWidgets = QtGui
        action = QtWidgets.QAction("Drag vertices...", menu)
        action.triggered.connect(lambda: self.doubleClicked(vobj))
        menu.addAction(action)

    # ---------------------------------------------------------- edit display
    def set_live(self, live):
        """Hide the body while an overlay shows the live state (``live=True``)."""
        from pivy import coin
        self._live = bool(live)
        if getattr(self, "body", None) is not None:
            self.body.whichChild = -1 if live else coin.SO_SWITCH_ALL
            self._update_style(self.ViewObject)

    # --------------------------------------------------------------- internals
    def _update_style(self, vobj):
        from pivy import coin
        if "PanelColor" not in vobj.PropertiesList:
            return
        pc = _rgb(vobj.PanelColor)
        self.panel_material.diffuseColor.setValue(*[0.75 * c for c in pc])
        self.panel_material.ambientColor.setValue(*[0.20 * c for c in pc])
        self.panel_material.emissiveColor.setValue(*[0.30 * c for c in pc])
        self.panel_material.specularColor.setValue(0.05, 0.05, 0.05)
        self.panel_material.shininess.setValue(0.2)
        self.panel_material.transparency.setValue(vobj.PanelTransparency / 100.0)
        width = max(float(vobj.CreaseWidth), 0.5)
        self.line_style.lineWidth.setValue(width)
        for prop, _ in LINE_KINDS:
            rgb = _rgb(getattr(vobj, prop))
            self.line_materials[prop].diffuseColor.setValue(*rgb)
            self.hidden_materials[prop].diffuseColor.setValue(*[0.35 * c + 0.65 for c in rgb])
        self.hidden_switch.whichChild = (coin.SO_SWITCH_ALL if vobj.HiddenCreases
                                         and self.hidden_switch.getNumChildren() else -1)
        self.rec_material.diffuseColor.setValue(*_rgb(vobj.ReciprocalColor))
        self.rec_style.lineWidth.setValue(max(0.5 * width, 1.0))
        show = vobj.ShowReciprocal and not getattr(self, "_live", False)
        self.rec_switch.whichChild = coin.SO_SWITCH_ALL if show else -1

    def _update_geometry(self, obj):
        pts = [(v.x, v.y, v.z) for v in getattr(obj, "Vertices", [])]
        faces, pairs, letters = topology_lists(obj)
        n = len(pts)
        flat = [i for f in faces for i in f]
        ok = n > 0 and all(0 <= i < n for i in flat) and all(0 <= i < n for p in pairs for i in p)
        if not ok:
            self.coords.point.setNum(0)
            self.faces.coordIndex.setNum(0)
            for ls in self.line_sets.values():
                ls.coordIndex.setNum(0)
            self.rec_coords.point.setNum(0)
            self.rec_lines.numVertices.setNum(0)
            return
        self.coords.point.setNum(n)
        self.coords.point.setValues(0, n, pts)
        fi = []
        for f in faces:
            fi.extend(f)
            fi.append(-1)
        self.faces.coordIndex.setNum(len(fi))
        self.faces.coordIndex.setValues(0, len(fi), fi)
        for prop, li in line_indices(pairs, letters).items():
            ls = self.line_sets[prop]
            ls.coordIndex.setNum(len(li))
            if li:
                ls.coordIndex.setValues(0, len(li), li)
        self.set_reciprocal(np.array(pts), [(v.x, v.y, v.z)
                                            for v in getattr(obj, "ReciprocalSegments", [])])

    def set_reciprocal(self, X, segment_points, placement=None):
        """Draw the reciprocal figure's segments (2 points each) beside the surface X."""
        P = np.asarray(segment_points, float).reshape(-1, 3)
        if not len(P):
            self.rec_coords.point.setNum(0)
            self.rec_lines.numVertices.setNum(0)
            return
        s, off = placement or reciprocal_placement(X, P)
        D = s * P + off
        pts = [tuple(map(float, p)) for p in D]
        self.rec_coords.point.setNum(len(pts))
        self.rec_coords.point.setValues(0, len(pts), pts)
        k = len(pts) // 2
        self.rec_lines.numVertices.setNum(k)
        self.rec_lines.numVertices.setValues(0, k, [2] * k)

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def attach_view_provider(vobj):
    ViewProviderOrigamiDesign(vobj)
    return vobj.Proxy
