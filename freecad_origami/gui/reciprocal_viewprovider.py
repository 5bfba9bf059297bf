"""View provider of ``OrigamiReciprocalFigure``: Part's own display of the line compound,
drawn in a dark green with thicker lines. Stateless (``dumps`` returns None)."""
from __future__ import annotations

from .coin_lines import ViewProvider


class ViewProviderOrigamiReciprocal(ViewProvider):
    ICON = "Origami_ReciprocalFigure.svg"

    def __init__(self, vobj):
        super().__init__(vobj)
        try:
            vobj.LineColor = (0.10, 0.50, 0.20)
            vobj.LineWidth = 2.0
            vobj.PointColor = (0.10, 0.50, 0.20)
        except Exception:
            pass


    def attach(self, vobj):
        super().attach(vobj)
        self._restyle_source()

    def updateData(self, obj, prop):
        if prop == "Source":
            self._restyle_source()

    def onChanged(self, vobj, prop):
        if prop == "Visibility":
            self._restyle_source()

    def onDelete(self, vobj, subelements):
        from PySide import QtCore
        src = getattr(vobj.Object, "Source", None)
        QtCore.QTimer.singleShot(0, lambda: _restyle(src))
        return True

    def _restyle_source(self):
        """The design draws its own figure only while no figure object shows it."""
        from PySide import QtCore
        try:
            src = self.Object.Source
        except Exception:
            return
        QtCore.QTimer.singleShot(0, lambda: _restyle(src))


def _restyle(design):
    try:
        vp = design.ViewObject.Proxy
        vp._restyle(design.ViewObject)
    except Exception:  # no design (deleted) or not ours
        pass


def attach_view_provider(vobj):
    ViewProviderOrigamiReciprocal(vobj)
    return vobj.Proxy
