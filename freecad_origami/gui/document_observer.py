"""What the workbench does after Undo and Redo (Ctrl+Z / Ctrl+Shift+Z, Edit → Undo, the panel's
Cancel).

FreeCAD's undo writes the saved property values back one by one and leaves every object it
touched marked "Touched" (it never recomputes). For the Origami objects that would leave the
tree showing them as needing a recompute although their properties are the committed ones.
After an undo or a redo this observer, from the Qt event loop once the undo is over,

* recomputes the Origami objects that the undo left touched (outside any transaction: the
  redo list is kept), so the tree, the 3D view and the object agree again (an object left
  invalid by a refused input becomes valid again when the undo restores a good value);
* tells the open drag panel (:mod:`.drag_taskpanel`) so its overlay and read-out show the
  document again.

Installed once by :func:`install` (called when the commands are registered).
"""
from __future__ import annotations

import FreeCAD

_OBSERVER = None


def _is_origami(obj):
    return str(getattr(getattr(obj, "Proxy", None), "Type", "") or "").startswith("Origami")


def refresh_after_undo(doc):
    """Recompute the Origami objects of ``doc`` that are touched or invalid; return them."""
    try:
        if doc is None or doc.Name not in FreeCAD.listDocuments():
            return []
        todo = [o for o in doc.Objects if _is_origami(o)
                and ("Touched" in o.State or "Invalid" in o.State)]
    except Exception:  # the document was closed meanwhile
        return []
    if todo:
        doc.recompute(todo)
    return todo


class _Observer:
    def __init__(self):
        self.pending = set()

    def _after(self, doc, what):
        from PySide import QtCore
        name = doc.Name
        if name in self.pending:
            return
        self.pending.add(name)

        def run():
            self.pending.discard(name)
            d = FreeCAD.listDocuments().get(name)
            if d is None:
                return
            refresh_after_undo(d)
            from . import drag_taskpanel
            panel = drag_taskpanel.ACTIVE
            if panel is not None and panel.doc is d:
                panel.document_changed(what)

        QtCore.QTimer.singleShot(0, run)

    def slotUndoDocument(self, doc):
        self._after(doc, "undo")

    def slotRedoDocument(self, doc):
        self._after(doc, "redo")


def install():
    """Install the observer (idempotent)."""
    global _OBSERVER
    if _OBSERVER is None:
        _OBSERVER = _Observer()
        FreeCAD.addDocumentObserver(_OBSERVER)
    return _OBSERVER
