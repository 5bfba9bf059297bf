"""Files of a design (:class:`freecad_origami.core.recipes.Design`): the one place that decides
what a designed surface's FOLD file holds, used by the command line and the demo.

The FOLD file holds the designed surface (3D coordinates, panels, assignments), the weights w and
fold-angle rates w·ℓ per edge (``edges_origami:weight``, ``edges_origami:foldAngleRate``), the
design's measurements (``file_origami:design``) and the reciprocal figure as a frame titled
"reciprocal figure" (``frame_classes: ["graph"]``).
"""
from __future__ import annotations

from . import fold as fold_io


def write_design(design, path, *, reciprocal=None, tensegrity=None):
    """Write ``design`` as FOLD to ``path``; optionally the reciprocal figure as OBJ lines and
    the tensegrity reading (``.csv`` or JSON). Returns the design's summary (with the
    reciprocal figure's relative closure error)."""
    from ..core.reciprocal import reciprocal_figure
    fig = reciprocal_figure(design.state)
    summary = design.summary()
    summary["reciprocal_closure_error"] = fig.relative_closure_error
    extra = design.fold_extra()
    extra["file_origami:design"] = summary
    data = fold_io.write_fold(design.surface, None, extra=extra)
    data["file_frames"] = list(data.get("file_frames", [])) + [
        dict(fig.fold_frame(), frame_parent=0, frame_inherit=False)]
    fold_io.write_fold_data(data, path)
    if reciprocal:
        fig.write_obj(reciprocal)
    if tensegrity:
        from ..core.tensegrity import tensegrity as reading
        t = reading(design.surface, design.weights)
        if str(tensegrity).lower().endswith(".csv"):
            t.write_csv(tensegrity)
        else:
            t.write_json(tensegrity)
    return summary
