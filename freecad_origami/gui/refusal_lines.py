"""The report-view lines of values the property editor refuses, one per edit.

FreeCAD's property editor (0.20.2 and 1.0) commits a typed quantity at every keystroke:
typing "500 mm" sets 5, 50, 500 (in the unit shown), then "500 m" and "500 mm", and the
object's check (:meth:`freecad_origami.app.feature.Feature.refuse_bad_value`) answers each
one. The app layer hands its refusal lines here (``feature.set_refusal_sink``): a line is
printed once no further value of that property has been committed for
:data:`QUIET_MS` — the refusal of the value the user ended with — and it is dropped when a
later keystroke gives a value the property accepts.
"""
from __future__ import annotations

from ..app import feature

#: milliseconds without a further commit of the same property before its refusal is
#: printed: longer than the pause between two keystrokes of someone typing a value, short
#: enough to read as the answer to Return
QUIET_MS = 400


class RefusalLines:
    """The pending refusal line of each property (``key``: document, object, property)."""

    def __init__(self):
        self.pending = {}
        self.timer = None

    def report(self, key, text):
        self.pending[key] = text
        self._restart()

    def accepted(self, key):
        self.pending.pop(key, None)

    def flush(self):
        """Print the pending lines (in the order their properties were first refused)."""
        pending, self.pending = self.pending, {}
        for text in pending.values():
            feature.print_refusal(text)

    def _restart(self):
        if self.timer is None:
            from .qt import qt
            QtCore = qt()[0]
            self.timer = QtCore.QTimer()
            self.timer.setSingleShot(True)
            self.timer.timeout.connect(self.flush)
        self.timer.start(QUIET_MS)


#: the GUI's one sink
LINES = RefusalLines()


def register():
    feature.set_refusal_sink(LINES)
