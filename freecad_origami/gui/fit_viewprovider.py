"""View provider of ``OrigamiFit``: the surface view provider (panels and creases coloured by
assignment) reused as it is — the fit carries the same ``Vertices`` / ``PanelSizes`` /
``PanelIndices`` / ``EdgeVertices`` / ``Assignment`` properties for the fitted surface. The
design sits under the fit in the tree; the target face's object stays where it is (it is
part of the user's model). Stateless (``dumps`` returns None)."""
from __future__ import annotations

from .surface_viewprovider import ViewProviderOrigamiSurface


class ViewProviderOrigamiFit(ViewProviderOrigamiSurface):
    ICON = "Origami_FitToFace.svg"

    def claimChildren(self):
        design = getattr(getattr(self, "Object", None), "Design", None)
        return [design] if design is not None else []


def attach_view_provider(vobj):
    ViewProviderOrigamiFit(vobj)
    return vobj.Proxy
