"""View provider of ``OrigamiFoldState``: the surface view provider (panels and creases
coloured by assignment) reused as it is — the fold state carries the same ``Vertices`` /
``PanelSizes`` / ``PanelIndices`` / ``EdgeVertices`` / ``Assignment`` properties for the
shown state. Stateless (``dumps`` returns None)."""
from __future__ import annotations

from .surface_viewprovider import ViewProviderOrigamiSurface


class ViewProviderOrigamiFoldState(ViewProviderOrigamiSurface):
    ICON = "Origami_FoldState.svg"

    def claimChildren(self):
        """The source sits under the fold state in the tree (like a PartDesign feature)."""
        src = getattr(getattr(self, "Object", None), "Source", None)
        return [src] if src is not None else []


def attach_view_provider(vobj):
    ViewProviderOrigamiFoldState(vobj)
    return vobj.Proxy
