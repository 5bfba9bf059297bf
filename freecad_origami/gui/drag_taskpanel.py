"""The constrained-drag task panel (paper §3, the interactive system).

Pick one vertex of an ``OrigamiDesign`` in the 3D view (the nearest vertex on screen within
``PICK_RADIUS_PX`` pixels; Shift+click adds or removes vertices) and drag it: every mouse move
runs ONE constrained :func:`~freecad_origami.core.solver.drag_step` (projection, Eq. 16, and
Newton–Raphson) towards the point where the mouse ray meets the drag plane (the view plane
through the picked vertex, or an axis / a coordinate plane through it). The surface (and its
reciprocal figure) updates live through the overlay's SoCoordinate3 only; the document is not
touched during the drag. Release commits ONE undoable transaction (Vertices, Weights, results;
recompute). Esc during a drag, or Cancel, restores the state before the drag; Cancel also
undoes what the panel committed; OK closes. Esc means the same wherever the keyboard focus
is (the 3D view or any widget of the panel): it cancels the drag in progress, else clears the
vertex selection; it never closes the panel. While the panel is open no other object in the
3D view can be picked, and a mouse release anywhere (over another object, outside the view)
ends the drag. Undo / Redo while the panel is open: a drag in progress is cancelled and the
overlay and the read-out show the document again (:mod:`.document_observer`).

The panel is FreeCAD's edit mode of the design: double-click, the context menu and
``Origami_Drag`` call ``setEdit``; OK and Cancel ``resetEdit``.

The logic lives in :class:`DragTaskPanel` methods that tests can call (``press``, ``drag``,
``release``, ``escape`` in Coin pixel coordinates), the Coin plumbing in
:mod:`freecad_origami.gui.coin_overlay`.
"""
from __future__ import annotations

import collections
import time
import traceback

import numpy as np

import FreeCAD
import FreeCADGui

from ..errors import OrigamiError
from ..app import design_object as do
from ..app.feature import transaction
from ..app.topology import read_topology
from . import coin_lines as cl
from . import coin_overlay as co

PICK_RADIUS_PX = 14.0
HELP_TEXT = (
    "Click a vertex and drag it: the design follows within its constraints. "
    "Shift+click adds or removes vertices (they move together). Each release is one undo "
    "step. Esc, in the 3D view or in this panel, cancels the drag in progress (the shape "
    "before it comes back), otherwise clears the vertex selection; it never closes the "
    "panel. OK keeps the drags; Cancel undoes every drag made since the panel opened. "
    "Undo and Redo work while the panel is open, and the panel follows them.")
PLANES = ("View plane", "X axis", "Y axis", "Z axis", "XY plane", "XZ plane", "YZ plane")
_AXES = {"X axis": (1, 0, 0), "Y axis": (0, 1, 0), "Z axis": (0, 0, 1)}
_NORMALS = {"XY plane": (0, 0, 1), "XZ plane": (0, 1, 0), "YZ plane": (1, 0, 0)}
#: largest model (panels) whose reciprocal figure is redrawn at every drag step; above it the
#: figure is redrawn at most every :data:`RECIPROCAL_REDRAW_SECONDS` during a drag (drawn
#: pale, "stale", in between) and from the document on release
LIVE_RECIPROCAL_PANELS = 3000
RECIPROCAL_REDRAW_SECONDS = 0.25
#: a step cut to the session's largest step is followed by another towards the same cursor
#: position (the pointer may have stopped) while each moves the vertex at least this part
#: of that largest step, at most :data:`CATCH_UP_STEPS` times per position
CATCH_UP_PROGRESS = 0.5
CATCH_UP_STEPS = 40
#: the phases of one mouse move, in order (see :attr:`DragTaskPanel.move_log`)
MOVE_PHASES = ("target", "step", "surface", "reciprocal", "readout")

#: the open panel (one at a time), for macros and tests
ACTIVE = None


_qt = cl.qt


class DragTaskPanel:
    """Task panel + view interaction for dragging the vertices of a design."""

    def __init__(self, obj):
        QtCore, QtGui, QtWidgets = _qt()
        if not do.is_design_object(obj):
            raise OrigamiError(f"'{obj.Label}' is not an Origami design")
        self.obj = obj
        self.doc = obj.Document
        gdoc = FreeCADGui.getDocument(self.doc.Name)
        self.view = gdoc.ActiveView
        if not hasattr(self.view, "addEventCallbackPivy"):
            raise OrigamiError("the active view is not a 3D view")
        self.session = do.DragSession(obj)
        self.selection = []
        #: seconds of the last mouse move's whole handling (step + overlay), None before one
        self.last_move_seconds = None
        #: the recent mouse moves: {phase: (wall s, CPU s of this thread)} per move, phases
        #: :data:`MOVE_PHASES` and "move" (all of them)
        self.move_log = collections.deque(maxlen=4096)
        self._figure_time = None  # perf_counter of the last live figure redraw in this drag
        self._catch_up = (None, 0)  # (cursor position, steps taken again towards it)
        self.committed = []  # transaction titles this panel committed (Cancel undoes them)
        self._undo0 = int(self.doc.UndoCount)  # Cancel undoes back to here
        self._writing = False  # the panel itself writes to the document
        self.plane_mode = PLANES[0]
        self.last_message = ""
        self._grab = self._anchor = None  # drag-plane point under the mouse at the press
        self._build_form(QtWidgets)
        # live overlay
        faces, pairs, letters = read_topology(obj)
        vobj = obj.ViewObject
        rgb = cl.design_colors(vobj)
        lines = {prop: (rgb[prop], idx)
                 for prop, idx in cl.design_line_indices(pairs, letters).items()}
        show_rec = bool(getattr(vobj, "ShowReciprocal", True)) and len(obj.Weights) > 0
        self.overlay = co.MeshOverlay(
            faces, lines, panel_rgb=rgb["PanelColor"],
            line_width=float(getattr(vobj, "CreaseWidth", 3.0)),
            figure_rgb=rgb["ReciprocalColor"] if show_rec else None,
            hidden_lines=bool(getattr(vobj, "HiddenCreases", True)))
        X = do.vertices_array(obj)
        self._rec_placement = None
        if show_rec and len(obj.ReciprocalSegments):
            P = np.array([(v.x, v.y, v.z) for v in obj.ReciprocalSegments])
            self._rec_placement = cl.reciprocal_placement(X, P)
        self._live_rec = show_rec and len(faces) <= LIVE_RECIPROCAL_PANELS
        self._show(X)
        self.overlay.show(self.view)
        self._vp = getattr(vobj, "Proxy", None)
        if hasattr(self._vp, "set_live"):
            self._vp.set_live(True)
        # nothing else in the 3D view takes the mouse while the panel is open: a selection
        # gate refuses every pick (a gate, not the view property Selectable: view properties
        # are recorded in the open edit transaction and would leave an "Edit" undo step)
        FreeCADGui.Selection.clearSelection()
        self._gate = _NoSelection()
        try:
            FreeCADGui.Selection.addSelectionGate(self._gate)
        except Exception:
            self._gate = None
        self.interaction = co.ViewInteraction(self.view, self.press, self.drag, self.release,
                                              self.escape, key_widgets=[self.form])
        self._observer = _ObjectObserver(self)
        FreeCAD.addDocumentObserver(self._observer)
        self._refresh_pending = False
        self._closed = False
        self._update_readout(self.session.make_state())

    # ------------------------------------------------------------------- form
    def _build_form(self, QtWidgets):
        obj = self.obj
        self.form = QtWidgets.QWidget()
        self.form.setWindowTitle("Drag vertices")
        lay = QtWidgets.QVBoxLayout(self.form)
        help_ = QtWidgets.QLabel(HELP_TEXT)
        self.help_label = help_
        help_.setWordWrap(True)
        lay.addWidget(help_)
        self.selection_label = QtWidgets.QLabel("Selected: none")
        self.selection_label.setWordWrap(True)
        lay.addWidget(self.selection_label)
        row = QtWidgets.QHBoxLayout()
        self.lock_button = QtWidgets.QPushButton("Lock")
        self.lock_button.setToolTip("Pin the selected vertices (FixedVertices)")
        self.unlock_button = QtWidgets.QPushButton("Unlock")
        self.unlock_button.setToolTip("Release the selected vertices")
        self.lock_button.clicked.connect(lambda: self.set_locked(self.selection, True))
        self.unlock_button.clicked.connect(lambda: self.set_locked(self.selection, False))
        row.addWidget(self.lock_button)
        row.addWidget(self.unlock_button)
        lay.addLayout(row)

        box = QtWidgets.QGroupBox("Motion")
        fl = QtWidgets.QFormLayout(box)
        self.plane_combo = QtWidgets.QComboBox()
        self.plane_combo.addItems(list(PLANES))
        self.plane_combo.setToolTip("The picked vertex follows the mouse in this plane / "
                                    "along this axis (through the vertex)")
        self.plane_combo.currentIndexChanged.connect(
            lambda i: setattr(self, "plane_mode", PLANES[int(i)]))
        fl.addRow("Drag in", self.plane_combo)
        self.radius_spin = QtWidgets.QDoubleSpinBox()
        self.radius_spin.setRange(0.0, 20.0)
        self.radius_spin.setSingleStep(0.5)
        self.radius_spin.setDecimals(2)
        self.radius_spin.setSuffix(" edges")
        self.radius_spin.setToolTip("Weighted neighbourhood: vertices within this radius "
                                    "(in mean edge lengths) move along with a smooth fall-off")
        fl.addRow("Neighbourhood", self.radius_spin)
        lay.addWidget(box)

        cbox = QtWidgets.QGroupBox("Constraints")
        cl = QtWidgets.QVBoxLayout(cbox)
        self.checks = {}
        for prop, text, tip in (
                ("Developability", "Developable", "Sector angles sum to 360° at every "
                 "interior vertex"),
                ("FlatFoldability", "Flat-foldable", "Kawasaki's condition at every interior "
                 "vertex"),
                ("Planarity", "Planar panels", "Panels with 4+ vertices stay planar")):
            cb = QtWidgets.QCheckBox(text)
            cb.setToolTip(tip)
            cb.setChecked(bool(getattr(obj, prop)))
            cb.toggled.connect(lambda on, p=prop: self.set_constraint(p, on))
            cl.addWidget(cb)
            self.checks[prop] = cb
        lay.addWidget(cbox)

        rbox = QtWidgets.QGroupBox("Solver")
        rl = QtWidgets.QFormLayout(rbox)
        self.residual_label = QtWidgets.QLabel("-")
        self.rank_label = QtWidgets.QLabel("-")
        self.rank_label.setWordWrap(True)
        self.newton_label = QtWidgets.QLabel("-")
        self.time_label = QtWidgets.QLabel("-")
        self.time_label.setWordWrap(True)      # (a long read-out must not widen the dock)
        self.time_label.setToolTip("The constrained step (projection and Newton corrector) "
                                   "and the whole handling of the mouse move: the step and "
                                   "the overlay update")
        self.message_label = QtWidgets.QLabel("")
        self.message_label.setWordWrap(True)
        rl.addRow("Residual", self.residual_label)
        rl.addRow("Rank / DOF", self.rank_label)
        rl.addRow("Newton iterations", self.newton_label)
        rl.addRow("Step time", self.time_label)
        rl.addRow(self.message_label)
        lay.addWidget(rbox)
        lay.addStretch(1)

    def _update_readout(self, state, res=None):
        # the step's own residual is the state's (a rejected step reports the unchanged
        # state's): no second evaluation of every constraint row per mouse move
        r = float(res.residual) if res is not None else float(state.max_residual())
        ok = r <= self.session.residual_threshold
        self.residual_label.setText(
            f"{r:.1e} {'✓' if ok else f'(> {self.session.residual_threshold:.0e})'}")
        rank = getattr(res, "rank", None) if res is not None else None
        if rank is None and res is None:
            rank = self.obj.Rank if self.obj.Rank >= 0 else None
        if rank is not None:
            self.rank_label.setText(f"{rank} / {state.n_vars} → {state.n_vars - rank} DOF")
            self.rank_label.setToolTip(f"Rank {rank} of the constraint Jacobian C with "
                                       f"{state.n_vars} variables (3V + foldlines): "
                                       f"{state.n_vars - rank} degrees of freedom of the design")
        if res is not None:
            self.newton_label.setText(f"{res.newton_iterations}")
            move = self.last_move_seconds
            self.time_label.setText(f"{1e3 * res.time:.1f} ms" + (
                f" (whole move {1e3 * move:.1f} ms)" if move is not None else ""))
            if res.success and self.session.limited:
                self.message_label.setText(
                    f"<span style='color:#b60'>Step limited to "
                    f"{self.session.max_step_rel:g} mean edge lengths: the vertex catches up "
                    f"with the cursor over the next moves.</span>")
            elif res.success:
                self.message_label.setText("")
            else:
                self.message_label.setText(f"<span style='color:#b00'>Step rejected: "
                                           f"{res.message}</span>")
        self.selection_label.setText(self._selection_text())

    def _selection_text(self):
        """The selection line, e.g. "Selected vertex 12 · 0 locked": the selected vertices by
        number, the locked ones as a count (their numbers are the FixedVertices property)."""
        sel = self.selection
        if not sel:
            what = "Selected: none"
        else:
            what = ("Selected vertex " if len(sel) == 1 else "Selected vertices ") + \
                ", ".join(str(v) for v in sel)
        n = len(self.session.fixed)
        return f"{what} · {n} locked"

    def _clear_step_readout(self):
        """The last step's figures belong to that step: after Undo/Redo or an outside change
        the panel shows the document, so the step rows read "-"."""
        self.newton_label.setText("-")
        self.time_label.setText("-")

    def _show(self, X, state=None, clock=None):
        """Show the shape X; with ``state`` (a drag in progress) also its reciprocal figure
        (every move up to :data:`LIVE_RECIPROCAL_PANELS` panels, else at most every
        :data:`RECIPROCAL_REDRAW_SECONDS`), without it the document's figure."""
        self.overlay.set_points(X)
        self.overlay.set_selection(self.selection, self.session.fixed)
        if clock is not None:
            clock.lap("surface")
        if self.overlay.figure_coords is None or self._rec_placement is None:
            return
        s, off = self._rec_placement
        if state is None:  # what the document holds
            P = np.array([(v.x, v.y, v.z) for v in self.obj.ReciprocalSegments])
            self.overlay.set_figure(s * P + off)
            self.overlay.set_figure_stale(False)
            self._figure_time = None
        elif self._live_rec or self._figure_time is None or \
                time.perf_counter() - self._figure_time >= RECIPROCAL_REDRAW_SECONDS:
            fig = self.session.reciprocal(state)
            self.overlay.set_figure_nodes(s * fig.nodes + off, fig.surface.foldline_panels)
            self.overlay.set_figure_stale(False)
            self._figure_time = time.perf_counter()
        else:
            self.overlay.set_figure_stale(True)
        if clock is not None:
            clock.lap("reciprocal")

    # --------------------------------------------------------------- options
    def set_locked(self, vertices, locked):
        vs = set(self.session.fixed)
        vs = (vs | set(vertices)) if locked else (vs - set(vertices))
        new = sorted(int(v) for v in vs)
        if new == sorted(self.obj.FixedVertices):
            return
        title = "Lock vertices" if locked else "Unlock vertices"
        self._writing = True
        try:
            with transaction(self.doc, title):
                self.obj.FixedVertices = new
        finally:
            self._writing = False
        self.committed.append(title)
        self.session.fixed = new
        self._show(do.vertices_array(self.obj))
        self._update_readout(self.session.make_state())

    def set_constraint(self, prop, on):
        if bool(getattr(self.obj, prop)) == bool(on):
            return
        title = f"{'Enable' if on else 'Disable'} {prop}"
        self._writing = True
        try:
            with transaction(self.doc, title):
                setattr(self.obj, prop, bool(on))
        finally:
            self._writing = False
        self.committed.append(title)
        st = self.session.make_state()
        self._update_readout(st)
        if not self.session.satisfied(st):
            name, where, val = st.worst_row()
            self.message_label.setText(
                f"<span style='color:#b60'>The current shape violates {name} ({where}: "
                f"{val:.2g}); the next drag projects onto it, or run Solve.</span>")

    # ------------------------------------------------------------ interaction
    def _current_X(self):
        return (self.session.state.X if self.session.active
                else do.vertices_array(self.obj))

    def press(self, x, y, shift=False, ctrl=False):
        """Mouse press at Coin pixel (x, y); True if it picked a vertex (drag started)."""
        self.last_press = (x, y)
        try:
            if self.session.active:  # a press while a drag runs: that drag ends first
                self._commit()
            X = self._current_X()
            v = co.nearest_vertex(self.view, X, x, y, pick_radius())
            if v is None:
                if not shift and self.selection:
                    self.selection = []
                    self._show(X)
                    self._update_readout(self.session.make_state())
                return False
            if shift:
                if v in self.selection:
                    self.selection.remove(v)
                else:
                    self.selection.append(v)
                self._show(X)
                self._update_readout(self.session.make_state())
                if v not in self.selection:
                    return True
            elif v not in self.selection:
                self.selection = [v]
            picked = [v] + [u for u in self.selection if u != v]
            if v in self.session.fixed:
                self.message_label.setText(f"Vertex {v} is locked: unlock it to drag it.")
                self._show(X)
                return True
            self.session.radius = float(self.radius_spin.value()) * self._ref_length()
            self.session.begin(picked)
            self._grab = self._plane_point(x, y, self.session.state.X[v], reference=None)
            self._anchor = self.session.state.X[v].copy()
            self._show(self.session.state.X)
            self._update_readout(self.session.state)
            return True
        except Exception as exc:
            self._error("press", exc)
            return False

    def _ref_length(self):
        return do.ref_length(self.obj) or self.session.make_state().ref_length

    def _plane_point(self, x, y, p, reference):
        o, d = co.view_ray(self.view, x, y)
        mode = self.plane_mode
        if mode in _AXES:
            q = co.ray_line(o, d, p, _AXES[mode])
        else:
            n = _NORMALS.get(mode, -d)
            q = co.ray_plane(o, d, p, n)
        return q

    def target_for(self, x, y):
        """The 3D target of the primary vertex for the mouse at Coin pixel (x, y)."""
        if self._anchor is None or self._grab is None:
            return None
        q = self._plane_point(x, y, self._anchor, None)
        if q is None:
            return None
        return self._anchor + (q - self._grab)

    def drag(self, x, y):
        """Mouse moved during a drag (called with the latest position only)."""
        if not self.session.active:
            return None
        try:
            clock = _Clock()
            self.last_move_seconds = None
            t = self.target_for(x, y)
            clock.lap("target")
            if t is None:
                return None
            res = self.session.step(t)
            clock.lap("step")
            if res is None:
                return None
            if res.success:
                self._show(res.state.X, res.state, clock)
            # the whole handling of this move: target, constrained step, overlay update
            self.last_move_seconds = clock.total()[0]
            self._update_readout(self.session.state, res)
            clock.lap("readout")
            self.move_log.append(clock.phases())
            self._follow(x, y, res)
            return res
        except Exception as exc:
            self._error("drag", exc)
            return None

    def _follow(self, x, y, res):
        """After a step cut to the largest step: go on towards the same cursor position
        from the event loop (a newer mouse position replaces it), while the steps make
        progress."""
        pos, n = self._catch_up
        n = n + 1 if pos == (x, y) else 0
        self._catch_up = ((x, y), n)
        if not (res.success and self.session.limited) or n >= CATCH_UP_STEPS:
            return
        v = self.session.picked[0]
        moved = float(np.linalg.norm(res.displacement[v]))
        if moved >= CATCH_UP_PROGRESS * self.session.max_step_rel * res.state.ref_length:
            self.interaction.repeat(x, y)

    @property
    def catching_up(self):
        """True while a repeated step towards the cursor is queued."""
        return self.session.active and self.interaction.repeat_pending

    def move_medians(self, skip=1):
        """{phase: (median wall ms, median CPU ms)} over the logged moves after the first
        ``skip`` (a drag's first move factorises K); a phase a move skipped counts 0."""
        log = list(self.move_log)[skip:]
        out = {}
        for name in MOVE_PHASES + ("move",):
            w = [m.get(name, (0.0, 0.0)) for m in log]
            if w:
                a = 1e3 * np.array(w)
                out[name] = (float(np.median(a[:, 0])), float(np.median(a[:, 1])))
        return out

    def release(self, x=None, y=None):
        """Mouse released: commit the drag (deferred out of the Coin callback)."""
        co.defer(self._commit)

    def _commit(self):
        if not self.session.active or self._closed:  # (a release deferred past OK/Cancel)
            return
        self._writing = True
        try:
            if self.session.commit():
                self.committed.append("Drag vertices")
            X = do.vertices_array(self.obj)
            self._show(X)
            self._update_readout(self.session.make_state())
        except Exception as exc:
            self.session.cancel()
            self._error("commit", exc)
        finally:
            self._writing = False

    # ------------------------------------------------ the document changed
    def document_changed(self, what="change"):
        """The design changed outside the panel (Undo, Redo, the property editor): cancel a
        drag in progress and show the document again."""
        self._refresh_pending = False
        if self._closed:
            return
        was = self.session.active
        if was:
            self.session.cancel()
            self.interaction.dragging = False
        try:
            n = len(self.obj.Vertices)
        except Exception:  # the design was deleted
            return
        self.selection = [v for v in self.selection if v < n]
        self.session.fixed = list(self.obj.FixedVertices)
        for prop, cb in self.checks.items():
            cb.blockSignals(True)
            cb.setChecked(bool(getattr(self.obj, prop)))
            cb.blockSignals(False)
        X = do.vertices_array(self.obj)
        self._show(X)
        self._clear_step_readout()
        try:
            self._update_readout(self.session.make_state())
        except OrigamiError as exc:
            self.message_label.setText(str(exc))
            return
        words = {"undo": "Undo", "redo": "Redo"}.get(what, "The design changed")
        self.message_label.setText(f"{words}: the panel shows the document again"
                                   + (" (the drag in progress was cancelled)." if was
                                      else "."))

    def _object_changed(self, prop):
        if self._writing or self._closed or self._refresh_pending:
            return
        if prop in ("Vertices", "FixedVertices", "Weights", "Developability",
                    "FlatFoldability", "Planarity"):
            self._refresh_pending = True
            co.defer(self.document_changed, "change" if not self.doc.Transacting
                     else "undo")

    def escape(self):
        """Esc: cancel a running drag (True if there was one); otherwise clear the vertex
        selection. The key is always consumed, so Esc never cancels the whole panel (and
        its committed drags) by accident: that is the Cancel button."""
        if not self.session.active:
            if self.selection:
                self.selection = []
                self._show(do.vertices_array(self.obj))
                self._update_readout(self.session.make_state())
            return False
        self.session.cancel()
        self._show(do.vertices_array(self.obj))
        self.message_label.setText("Drag cancelled: the shape before it is back.")
        self._update_readout(self.session.make_state())
        return True

    def _error(self, where, exc):
        if isinstance(exc, OrigamiError):
            FreeCAD.Console.PrintError(f"Origami drag: {exc}\n")
            self.message_label.setText(str(exc))
        else:
            FreeCAD.Console.PrintError(f"Origami drag ({where}): unexpected error\n"
                                       + traceback.format_exc())
            self.message_label.setText(f"unexpected error: {exc}")

    # -------------------------------------------------------------- task API
    def getStandardButtons(self):
        _, _, QtWidgets = _qt()
        return QtWidgets.QDialogButtonBox.Ok | QtWidgets.QDialogButtonBox.Cancel

    def clicked(self, button):
        _, _, QtWidgets = _qt()
        b = getattr(button, "value", button)
        apply_ = QtWidgets.QDialogButtonBox.Apply
        if b == getattr(apply_, "value", apply_):
            pass

    def accept(self):
        if self.session.active:
            self.session.cancel()
        self._cleanup()
        self._close()
        return True

    def reject(self):
        if self.session.active:
            self.session.cancel()
        # undo what was committed since the panel opened (what Undo already took back is
        # not undone twice); the observer recomputes what the undo leaves touched
        self._writing = True
        try:
            while int(self.doc.UndoCount) > self._undo0:
                self.doc.undo()
        finally:
            self._writing = False
        self.committed = []
        self._cleanup()
        self._close()
        return True

    def _close(self):
        gdoc = FreeCADGui.getDocument(self.doc.Name)
        if gdoc is not None and gdoc.getInEdit() is not None:
            gdoc.resetEdit()  # unsetEdit closes the dialog
        if FreeCADGui.Control.activeDialog():
            FreeCADGui.Control.closeDialog()

    def _cleanup(self):
        global ACTIVE
        if self._closed:
            return
        self._closed = True
        self.interaction.close()
        try:
            FreeCAD.removeDocumentObserver(self._observer)
        except Exception:
            pass
        self.overlay.hide()
        if hasattr(self._vp, "set_live"):
            self._vp.set_live(False)
        if self._gate is not None:
            try:
                FreeCADGui.Selection.removeSelectionGate()
            except Exception:
                pass
            self._gate = None
        if ACTIVE is self:
            ACTIVE = None


class _Clock:
    """Wall (``perf_counter``) and CPU time of this thread (``thread_time``: what the move
    costs, whatever else the machine runs) of the phases of one mouse move."""

    def __init__(self):
        self._w0 = self._w = time.perf_counter()
        self._c0 = self._c = time.thread_time()
        self._phases = {}

    def lap(self, name):
        w, c = time.perf_counter(), time.thread_time()
        self._phases[name] = (w - self._w, c - self._c)
        self._w, self._c = w, c

    def total(self):
        return self._w - self._w0, self._c - self._c0

    def phases(self):
        out = dict(self._phases)
        out["move"] = self.total()
        return out


class _NoSelection:
    """Selection gate of the open panel: nothing in the 3D view or the tree gets selected."""

    def allow(self, doc, obj, sub):
        return False


class _ObjectObserver:
    """Forwards changes of the panel's design to the panel (deferred, coalesced)."""

    def __init__(self, panel):
        self.panel = panel

    def slotChangedObject(self, obj, prop):
        p = self.panel
        try:
            same = obj.Name == p.obj.Name and obj.Document.Name == p.doc.Name
        except Exception:  # deleted meanwhile
            return
        if same:
            p._object_changed(prop)


def pick_radius():
    """The pick radius in pixels (preference ``PickRadius``, else :data:`PICK_RADIUS_PX`)."""
    from . import preferences
    return preferences.get_float("PickRadius", PICK_RADIUS_PX)


def check_can_open(obj):
    """Raise a clear :class:`OrigamiError` if the drag panel cannot open on ``obj``."""
    if not do.is_design_object(obj):
        raise OrigamiError(f"'{obj.Label}' is not an Origami design")
    if FreeCADGui.Control.activeDialog() and not (ACTIVE is not None and ACTIVE.obj is obj):
        raise OrigamiError("another task dialog is open: close it first")
    if not len(obj.Weights):
        raise OrigamiError(f"'{obj.Label}' is not solved yet: run Solve first")


def show_panel(obj):
    """Create the panel and show it (the view provider's ``setEdit`` calls this)."""
    global ACTIVE
    if ACTIVE is not None and ACTIVE.obj is obj and not ACTIVE._closed:
        return ACTIVE
    check_can_open(obj)
    panel = DragTaskPanel(obj)
    FreeCADGui.Control.showDialog(panel)
    ACTIVE = panel
    return panel


def open_drag_panel(obj):
    """Open the drag task panel on design ``obj`` as FreeCAD's edit mode of the design
    (``setEdit``); return it."""
    check_can_open(obj)
    if ACTIVE is not None and ACTIVE.obj is obj and not ACTIVE._closed:
        return ACTIVE
    gdoc = FreeCADGui.getDocument(obj.Document.Name)
    gdoc.setEdit(obj.Name, 0)
    if ACTIVE is None or ACTIVE.obj is not obj:
        raise OrigamiError(f"the drag panel did not open on '{obj.Label}' (see the report "
                           f"view)")
    return ACTIVE
