"""Reusable Coin pieces for interactive tools in the 3D view (docs/freecad.md §4).

* :class:`MeshOverlay` — a self-contained scene (SoCoordinate3, shaded panels, coloured line
  sets, vertex markers, highlighted picked / fixed markers, an optional second line figure with
  its own coordinates) that is updated by ``set_points`` only: no recompute, no Part work.
  Nodes are added to / removed from the view's scene graph through ``QTimer.singleShot(0)``,
  never inside a Coin callback.
* :class:`ViewInteraction` — event callbacks (mouse button, mouse move, keyboard) registered
  with ``addEventCallbackPivy``; motion events are coalesced by a single-shot ``QTimer(0)``
  that keeps only the latest position (the moves that arrive while a step runs are queued by
  Qt and delivered together before the timer fires: only the last is handled); every handled
  event gets ``setHandled()``.
* helpers: :func:`screen_points` (3D → Coin pixels, bottom-left origin), :func:`nearest_vertex`,
  :func:`view_ray`, :func:`ray_plane`, :func:`ray_line`.
"""
from __future__ import annotations

import numpy as np

from . import coin_lines as cl
from .. import tolerances as tol


_qt = cl.qt


def defer(fn, *args):
    """Run ``fn(*args)`` from the Qt event loop (outside any Coin traversal)."""
    QtCore, _, _ = _qt()
    QtCore.QTimer.singleShot(0, lambda: fn(*args))


# ------------------------------------------------------------------- geometry helpers
def _vec(p):
    import FreeCAD
    return FreeCAD.Vector(float(p[0]), float(p[1]), float(p[2]))


def screen_points(view, X):
    """(V, 2) Coin pixel coordinates (bottom-left origin) of the points X."""
    out = np.empty((len(X), 2))
    for i, p in enumerate(np.asarray(X, dtype=float)):
        s = view.getPointOnScreen(_vec(p))
        out[i] = (s[0], s[1])
    return out


def view_ray(view, x, y):
    """(origin, unit direction) of the view ray through Coin pixel (x, y)."""
    p = view.getPoint(int(round(x)), int(round(y)))
    p = np.array([p.x, p.y, p.z], dtype=float)
    d = view.getViewDirection()
    d = np.array([d.x, d.y, d.z], dtype=float)
    try:
        if "Perspective" in str(view.getCameraType()):
            cam = view.getCameraNode().position.getValue()
            c = np.array([cam[0], cam[1], cam[2]], dtype=float)
            if np.linalg.norm(p - c) > 0:
                d = p - c
    except Exception:  # an older or a different camera API: the view direction is fine
        pass
    return p, d / np.linalg.norm(d)


def nearest_vertex(view, X, x, y, radius_px=12.0, candidates=None):
    """Index of the vertex nearest (in pixels) to Coin pixel (x, y) within ``radius_px``;
    among vertices at almost the same pixel distance the one nearest the camera wins.
    None if nothing is close enough."""
    X = np.asarray(X, dtype=float)
    idx = np.arange(len(X)) if candidates is None else np.asarray(candidates, dtype=np.int64)
    if not len(idx):
        return None
    S = screen_points(view, X[idx])
    d = np.hypot(S[:, 0] - x, S[:, 1] - y)
    ok = d <= radius_px
    if not ok.any():
        return None
    vd = view.getViewDirection()
    depth = X[idx] @ np.array([vd.x, vd.y, vd.z])
    close = ok & (d <= d[ok].min() + 3.0)
    k = np.flatnonzero(close)
    return int(idx[k[np.argmin(depth[k])]])


def ray_plane(origin, direction, point, normal):
    """Intersection of a ray with the plane through ``point`` with ``normal`` (None if
    parallel)."""
    n = np.asarray(normal, float)
    den = float(direction @ n)
    if abs(den) < tol.RAY_PARALLEL:
        return None
    t = float((np.asarray(point, float) - origin) @ n) / den
    return origin + t * direction


def ray_line(origin, direction, point, axis):
    """The point of the line ``point + s·axis`` nearest to the ray (None if parallel)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    w0 = np.asarray(point, float) - origin
    b = float(a @ direction)
    den = 1.0 - b * b
    if den < tol.RAY_AXIS_PARALLEL:
        return None
    s = (b * float(direction @ w0) - float(a @ w0)) / den
    return np.asarray(point, float) + s * a


# --------------------------------------------------------------------- the overlay
class MeshOverlay:
    """Live display of a polyhedral mesh (see the module docstring).

    ``faces``: list of vertex-index lists; ``lines``: dict kind → (rgb, flat [u, v, -1, …]);
    ``figure_rgb``: colour of an optional second line figure with its own coordinates
    (``set_figure``); ``hidden_lines``: also draw the lines behind the panels, thin and pale.
    """

    def __init__(self, faces, lines, *, panel_rgb=(0.97, 0.88, 0.68), line_width=3.0,
                 marker_rgb=(0.15, 0.15, 0.15), figure_rgb=None, hidden_lines=True):
        from pivy import coin
        self.root = coin.SoSeparator()
        self.root.setName("OrigamiOverlay")
        # never hit by Coin's ray picks: the 3D view's preselection picks at every mouse
        # move (about 3 ms through this overlay at 1,024 vertices); the tools pick vertices
        # on screen (:func:`nearest_vertex`)
        unpickable = coin.SoPickStyle()
        unpickable.style = coin.SoPickStyle.UNPICKABLE
        self.root.addChild(unpickable)
        self.coords = coin.SoCoordinate3()
        self.root.addChild(self.coords)
        # panels
        sep = coin.SoSeparator()
        hints = coin.SoShapeHints()
        hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
        hints.shapeType = coin.SoShapeHints.UNKNOWN_SHAPE_TYPE
        hints.faceType = coin.SoShapeHints.UNKNOWN_FACE_TYPE
        mat = coin.SoMaterial()
        mat.diffuseColor.setValue(*[0.75 * c for c in panel_rgb])
        mat.ambientColor.setValue(*[0.2 * c for c in panel_rgb])
        mat.emissiveColor.setValue(*[0.3 * c for c in panel_rgb])
        off = coin.SoPolygonOffset()
        off.factor = 1.0
        off.units = 1.0
        self.faces = coin.SoIndexedFaceSet()
        idx = []
        for f in faces:
            idx.extend(int(i) for i in f)
            idx.append(-1)
        self.faces.coordIndex.setValues(0, len(idx), idx)
        for n in (hints, mat, off, self.faces):
            sep.addChild(n)
        self.root.addChild(sep)
        # lines
        lsep = coin.SoSeparator()
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        lsep.addChild(light)
        hidden = coin.SoSeparator()  # pale thin lines behind the panels
        if hidden_lines and hasattr(coin, "SoDepthBuffer"):
            depth = coin.SoDepthBuffer()
            depth.function = coin.SoDepthBuffer.GREATER
            depth.write = False
            hidden.addChild(depth)
            hs = coin.SoDrawStyle()
            hs.lineWidth = 1.0
            hidden.addChild(hs)
            lsep.addChild(hidden)
        style = coin.SoDrawStyle()
        style.lineWidth = float(line_width)
        style.pointSize = 7.0
        visible = coin.SoSeparator()
        visible.addChild(style)
        lsep.addChild(visible)
        self.line_sets = {}
        for kind, (rgb, index) in lines.items():
            ls = coin.SoIndexedLineSet()
            if len(index):
                ls.coordIndex.setValues(0, len(index), [int(i) for i in index])
            for group, colour in ((visible, rgb), (hidden, [0.35 * c + 0.65 for c in rgb])):
                s = coin.SoSeparator()
                m = coin.SoMaterial()
                m.diffuseColor.setValue(*colour)
                s.addChild(m)
                s.addChild(ls)
                group.addChild(s)
            self.line_sets[kind] = ls
        # all vertices as small dots: GL points (an SoMarkerSet draws one bitmap per point,
        # which a software OpenGL renders at about 0.1 ms a marker: 1,024 vertices, over
        # 30 ms of every frame of the drag)
        msep = coin.SoSeparator()
        m = coin.SoMaterial()
        m.diffuseColor.setValue(*marker_rgb)
        dots = coin.SoDrawStyle()
        dots.pointSize = 5.0
        self.markers = coin.SoPointSet()
        for n in (m, dots, self.markers):
            msep.addChild(n)
        lsep.addChild(msep)
        self.root.addChild(lsep)
        # picked and fixed vertices, drawn on top
        top = coin.SoAnnotation() if hasattr(coin, "SoAnnotation") else coin.SoSeparator()
        top_light = coin.SoLightModel()
        top_light.model = coin.SoLightModel.BASE_COLOR
        top.addChild(top_light)
        self.picked_coords, self.picked_markers = _marker_group(top, (1.0, 0.55, 0.0),
                                                                "CIRCLE_FILLED")
        self.fixed_coords, self.fixed_markers = _marker_group(top, (0.0, 0.0, 0.0),
                                                              "SQUARE_FILLED")
        self.root.addChild(top)
        # optional second figure (e.g. the reciprocal figure) with its own coordinates:
        # segments (two points each, ``set_figure``) or nodes joined by index pairs
        # (``set_figure_nodes``, a quarter of the points for a reciprocal figure)
        self.figure_coords = None
        self._figure_index = None  # the (pairs) index last written into figure_lines
        if figure_rgb is not None:
            gsep = coin.SoSeparator()
            gl = coin.SoLightModel()
            gl.model = coin.SoLightModel.BASE_COLOR
            self.figure_material = coin.SoMaterial()
            self._figure_rgb = tuple(float(c) for c in figure_rgb)
            self.figure_material.diffuseColor.setValue(*self._figure_rgb)
            self.figure_stale = False
            gs = coin.SoDrawStyle()
            gs.lineWidth = max(0.5 * float(line_width), 1.0)
            self.figure_coords = coin.SoCoordinate3()
            self.figure_lines = coin.SoIndexedLineSet()
            for n in (gl, self.figure_material, gs, self.figure_coords, self.figure_lines):
                gsep.addChild(n)
            self.root.addChild(gsep)
        self.view = None
        self._X = np.zeros((0, 3))

    # ---------------------------------------------------------------- updates
    def set_points(self, X):
        """Move the mesh: only SoCoordinate3 and the marker coordinates change."""
        X = np.asarray(X, dtype=float)
        self._X = X
        _set_points(self.coords, X)
        self._refresh_markers()

    def set_selection(self, picked=(), fixed=()):
        self._picked = [int(v) for v in picked]
        self._fixed = [int(v) for v in fixed]
        self._refresh_markers()

    def _refresh_markers(self):
        X = self._X
        for coords, which in ((self.picked_coords, getattr(self, "_picked", [])),
                              (self.fixed_coords, getattr(self, "_fixed", []))):
            _set_points(coords, X[[v for v in which if v < len(X)]])

    def set_figure(self, segments):
        """Draw the second figure: (k, 2, 3) segments (display coordinates)."""
        if self.figure_coords is None:
            return
        seg = np.asarray(segments, dtype=float).reshape(-1, 3)
        n = len(seg) // 2
        self._set_figure_index(("segments", n), lambda: np.arange(2 * n).reshape(n, 2))
        _set_points(self.figure_coords, seg)

    def set_figure_nodes(self, nodes, pairs):
        """Draw the second figure as (m, 3) ``nodes`` joined by the (k, 2) node index
        ``pairs``: a moving figure of fixed topology rewrites only its m points."""
        if self.figure_coords is None:
            return
        # the same pairs object (a surface's cached foldline_panels) means the same index:
        # the key holds its id, and the object is kept so the id stays its own
        self._set_figure_index(
            ("nodes", id(pairs), len(pairs)),
            lambda: np.asarray(pairs, dtype=np.int64).reshape(-1, 2), keep=pairs)
        _set_points(self.figure_coords, nodes)

    def _set_figure_index(self, key, make, keep=None):
        """Write the line index [a, b, -1, …] when it differs from the last one written
        (during a drag it stays: only the coordinates change)."""
        if self._figure_index is not None and self._figure_index[0] == key:
            return
        pairs = make()
        idx = np.column_stack([pairs, np.full(len(pairs), -1)]).ravel().tolist()
        self.figure_lines.coordIndex.setNum(len(idx))
        if idx:
            self.figure_lines.coordIndex.setValues(0, len(idx), idx)
        self._figure_index = (key, keep)  # keep: the pairs array whose id is in the key

    @property
    def figure_line_count(self):
        """Number of lines the second figure draws."""
        return 0 if self.figure_coords is None else self.figure_lines.coordIndex.getNum() // 3

    def set_figure_stale(self, stale):
        """Draw the second figure pale (``stale``: it shows an earlier state) or in its
        colour."""
        if self.figure_coords is None or bool(stale) == self.figure_stale:
            return
        self.figure_stale = bool(stale)
        c = self._figure_rgb
        self.figure_material.diffuseColor.setValue(
            *([0.3 * x + 0.7 for x in c] if stale else c))

    # ------------------------------------------------- scene graph (deferred)
    def show(self, view, now=False):
        """Add the overlay to ``view``'s scene graph (deferred unless ``now``)."""
        self.view = view
        if now:
            self._add()
        else:
            defer(self._add)

    def hide(self, now=False):
        if now:
            self._remove()
        else:
            defer(self._remove)

    def _add(self):
        if self.view is None:
            return
        sg = self.view.getSceneGraph()
        if sg.findChild(self.root) < 0:
            sg.addChild(self.root)

    def _remove(self):
        if self.view is None:
            return
        try:
            sg = self.view.getSceneGraph()
            if sg.findChild(self.root) >= 0:
                sg.removeChild(self.root)
        except Exception:  # the view was closed meanwhile
            pass
        self.view = None

    @property
    def shown(self):
        try:
            return self.view is not None and self.view.getSceneGraph().findChild(self.root) >= 0
        except Exception:
            return False


def _set_points(coords, P):
    """Write the (n, 3) points ``P`` into the SoCoordinate3 ``coords`` and change nothing
    else of the scene graph: the number of points only when it changes, the values straight
    from the numpy array where pivy takes one (no list of tuples), else from one ``tolist``."""
    global _NUMPY_FIELDS
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    field = coords.point
    if field.getNum() != len(P):
        field.setNum(len(P))
    if not len(P):
        return
    if _NUMPY_FIELDS:
        field.setValues(0, len(P), P)
        return
    if _NUMPY_FIELDS is None:  # first use: does this pivy read the array right?
        try:
            field.setValues(0, len(P), P)
            back = np.array([tuple(field[i].getValue()) for i in (0, len(P) - 1)])
            _NUMPY_FIELDS = bool(np.allclose(back, P[[0, -1]], rtol=tol.COIN_FLOAT_REL,
                                             atol=tol.COIN_FLOAT_REL * np.abs(P).max()))
        except Exception:  # a pivy without numpy typemaps: the list below
            _NUMPY_FIELDS = False
        if _NUMPY_FIELDS:
            return
    field.setValues(0, len(P), P.tolist())


#: does this pivy take numpy arrays in ``setValues``? (None: not tried yet)
_NUMPY_FIELDS = None


def _marker_group(parent, rgb, kind, size=9):
    """A separator under ``parent`` holding a material of colour ``rgb``, an empty
    coordinate node and a marker set of ``kind``; returns (coordinates, markers)."""
    from pivy import coin
    coords = coin.SoCoordinate3()
    coords.point.setNum(0)
    material = coin.SoMaterial()
    material.diffuseColor.setValue(*rgb)
    markers = coin.SoMarkerSet()
    markers.markerIndex = _marker(kind, size)
    sep = coin.SoSeparator()
    for n in (material, coords, markers):
        sep.addChild(n)
    parent.addChild(sep)
    return coords, markers


def _marker(kind, size):
    from pivy import coin
    name = f"{kind}_{size}_{size}"
    if hasattr(coin.SoMarkerSet, name):
        return getattr(coin.SoMarkerSet, name)
    return getattr(coin.SoMarkerSet, f"{kind}_7_7", 0)


# ------------------------------------------------------------------ interaction
class ViewInteraction:
    """Mouse and keyboard callbacks in a 3D view, with coalesced motion.

    ``on_press(x, y, shift, ctrl) -> bool`` (True: the press starts a drag and is handled),
    ``on_drag(x, y)`` (called from a QTimer(0) with the latest position only),
    ``on_release(x, y)``, ``on_escape() -> bool`` (True: a drag was cancelled). Esc key events
    are always consumed while the interaction is installed. Coordinates are Coin pixels.
    """

    def __init__(self, view, on_press, on_drag, on_release, on_escape, key_widgets=()):
        from pivy import coin
        QtCore, _, QtWidgets = _qt()
        self.view = view
        self.key_widgets = list(key_widgets)
        self.on_press, self.on_drag = on_press, on_drag
        self.on_release, self.on_escape = on_release, on_escape
        self.dragging = False
        self._latest = None
        #: motion events received during drags, and how many reached ``on_drag``: the
        #: difference was dropped (a newer position arrived before the older was handled)
        self.motion_events = 0
        self.moves_handled = 0
        #: positions handled again through :meth:`repeat` (no motion event)
        self.repeats = 0
        self._repeat = False  # the queued position is a repeat
        self._timer = QtCore.QTimer()
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)
        self._timer.timeout.connect(self._flush)
        self._callbacks = [
            (coin.SoMouseButtonEvent.getClassTypeId(), self._button),
            (coin.SoLocation2Event.getClassTypeId(), self._motion),
            (coin.SoKeyboardEvent.getClassTypeId(), self._key),
        ]
        self._registered = []
        self._redirect = None
        for typ, fn in self._callbacks:
            self._registered.append((typ, view.addEventCallbackPivy(typ, fn)))
        # events reach the scene graph (our callbacks) before the navigation style; what we
        # do not handle still orbits / zooms
        viewer = self._viewer()
        if viewer is not None and hasattr(viewer, "isRedirectedToSceneGraph"):
            self._redirect = viewer.isRedirectedToSceneGraph()
            viewer.setRedirectToSceneGraph(True)
        # Qt level: a release anywhere ends the drag (the selection or another widget may
        # take the Coin release event); Esc in the view or in ``key_widgets`` is ours, press
        # and release (nothing else sees it: not the task dialog's Cancel, not the viewer's
        # "leave edit mode")
        self._filter = _make_filter(self)
        self._app = QtWidgets.QApplication.instance()
        if self._app is not None and self._filter is not None:
            self._app.installEventFilter(self._filter)

    def _viewer(self):
        try:
            return self.view.getViewer()
        except Exception:
            return None

    def close(self):
        self._timer.stop()
        if getattr(self, "_filter", None) is not None and self._app is not None:
            try:
                self._app.removeEventFilter(self._filter)
            except Exception:
                pass
        self._filter = None
        for typ, cb in self._registered:
            try:
                self.view.removeEventCallbackPivy(typ, cb)
            except Exception:
                pass
        self._registered = []
        viewer = self._viewer()
        if viewer is not None and self._redirect is not None:
            try:
                viewer.setRedirectToSceneGraph(self._redirect)
            except Exception:
                pass
        self._redirect = None

    # --------------------------------------------------------- Coin callbacks
    def _button(self, cb):
        from pivy import coin
        ev = cb.getEvent()
        if ev.getButton() != coin.SoMouseButtonEvent.BUTTON1:
            return
        x, y = ev.getPosition().getValue()
        if ev.getState() == coin.SoButtonEvent.DOWN:
            if self.on_press(x, y, bool(ev.wasShiftDown()), bool(ev.wasCtrlDown())):
                self.dragging = True
                cb.setHandled()
        elif ev.getState() == coin.SoButtonEvent.UP and self.dragging:
            cb.setHandled()
            self._timer.stop()
            if self._latest is not None:  # the last motion before the release counts
                self._flush()
            self.dragging = False
            self.on_release(x, y)

    def _motion(self, cb):
        if not self.dragging:
            return
        x, y = cb.getEvent().getPosition().getValue()
        self._latest = (x, y)
        self._repeat = False
        self.motion_events += 1
        cb.setHandled()
        if not self._timer.isActive():
            self._timer.start()

    def _key(self, cb):
        from pivy import coin
        ev = cb.getEvent()
        if ev.getKey() == coin.SoKeyboardEvent.ESCAPE:
            if ev.getState() == coin.SoButtonEvent.DOWN and self.on_escape():
                self._timer.stop()
                self._latest = None
                self.dragging = False
            cb.setHandled()  # press and release: Esc belongs to the tool while it runs

    def _flush(self):
        pos, self._latest = self._latest, None
        if pos is not None and self.dragging:
            if self._repeat:
                self.repeats += 1
            else:
                self.moves_handled += 1
            self._repeat = False
            self.on_drag(*pos)

    def repeat(self, x, y):
        """Handle Coin pixel (x, y) once more from the event loop, unless a newer position
        arrives first: a tool that moved only part of the way towards the cursor goes on
        when the pointer stops."""
        if self.dragging and self._latest is None:
            self._latest = (x, y)
            self._repeat = True
            if not self._timer.isActive():
                self._timer.start()

    @property
    def repeat_pending(self):
        """True while a position queued by :meth:`repeat` waits for the event loop (no newer
        pointer position has replaced it)."""
        return self._latest is not None and self._repeat

    def end_drag(self):
        """End the drag now (the button went up somewhere): the last motion counts, then
        ``on_release``. Nothing happens when no drag runs."""
        if not self.dragging:
            return False
        self._timer.stop()
        if self._latest is not None:
            self._flush()
        self.dragging = False
        self.on_release(None, None)
        return True

    def escape(self):
        """Esc from the keyboard, wherever the focus is (the view or a key widget)."""
        if self.on_escape():
            self._timer.stop()
            self._latest = None
            self.dragging = False

    def owns_key_target(self, widget):
        """True for a widget whose Esc is ours: a key widget or inside one, or the 3D view."""
        w = widget
        while w is not None:
            if any(w is k for k in self.key_widgets):
                return True
            name = w.metaObject().className() if hasattr(w, "metaObject") else ""
            if name in ("QOpenGLWidget", "QGLWidget", "Gui::View3DInventor",
                        "Gui::View3DInventorViewer") or "QuarterWidget" in name:
                return True
            w = w.parentWidget() if hasattr(w, "parentWidget") else None
        return False


def _make_filter(interaction):
    """A QObject event filter for ``interaction`` (None without Qt)."""
    try:
        QtCore, _, QtWidgets = _qt()
    except ImportError:
        return None

    class _Filter(QtCore.QObject):
        def eventFilter(self, obj, ev):  # noqa: N802 (Qt's name)
            try:
                t = ev.type()
                it = interaction
                if t == QtCore.QEvent.MouseButtonRelease and it.dragging:
                    if ev.button() == QtCore.Qt.LeftButton:
                        defer(it.end_drag)
                elif t == QtCore.QEvent.MouseMove and it.dragging:
                    if not (ev.buttons() & QtCore.Qt.LeftButton):
                        defer(it.end_drag)  # the release went somewhere else
                elif t in (QtCore.QEvent.KeyPress, QtCore.QEvent.ShortcutOverride,
                           QtCore.QEvent.KeyRelease) \
                        and ev.key() == QtCore.Qt.Key_Escape \
                        and isinstance(obj, QtWidgets.QWidget) and it.owns_key_target(obj):
                    if t == QtCore.QEvent.KeyPress:
                        it.escape()
                    ev.accept()
                    return True
            except Exception:  # never break the event loop
                return False
            return False

    return _Filter()
