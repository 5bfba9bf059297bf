"""View provider of ``OrigamiReciprocalFigure``: Part's own display of the line compound,
drawn in a dark green with thicker lines. Stateless (``dumps`` returns None)."""
from __future__ import annotations

from .surface_viewprovider import _icon


class ViewProviderOrigamiReciprocal:
    def __init__(self, vobj):
        vobj.Proxy = self
        try:
            vobj.LineColor = (0.10, 0.50, 0.20)
            vobj.LineWidth = 2.0
            vobj.PointColor = (0.10, 0.50, 0.20)
        except Exception:
            pass

    def attach(self, vobj):
        self.ViewObject = vobj

    def getIcon(self):
        return _icon("Origami_ReciprocalFigure.svg")

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def attach_view_provider(vobj):
    ViewProviderOrigamiReciprocal(vobj)
    return vobj.Proxy
