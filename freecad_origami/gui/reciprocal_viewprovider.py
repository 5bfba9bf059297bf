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


def attach_view_provider(vobj):
    ViewProviderOrigamiReciprocal(vobj)
    return vobj.Proxy
