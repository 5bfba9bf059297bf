"""Files of a design (:class:`freecad_origami.core.recipes.Design`) and of its readings (the
reciprocal figure as OBJ lines, the tensegrity members as JSON or CSV): the one place that decides
what a designed surface's FOLD file holds, used by the command line and the demo.

The FOLD file holds the designed surface (3D coordinates, panels, assignments), the weights w and
fold-angle rates w·ℓ per edge (``edges_origami:weight``, ``edges_origami:foldAngleRate``), the
design's measurements (``file_origami:design``) and the reciprocal figure as a frame titled
"reciprocal figure" (``frame_classes: ["graph"]``).
"""
from __future__ import annotations

import json

from . import fold as fold_io
from .atomic import atomic_write_text


def write_design(design, path, *, reciprocal=None, tensegrity=None, fit=None):
    """Write ``design`` as FOLD to ``path``; optionally the reciprocal figure as OBJ lines and
    the tensegrity reading (``.csv`` or JSON). Returns the design's summary (with the
    reciprocal figure's relative closure error, and ``fit``: the distances of a
    :class:`~freecad_origami.core.fitting.FitResult` when one is given)."""
    from ..core.reciprocal import reciprocal_figure
    fig = reciprocal_figure(design.state)
    summary = design.summary()
    summary["reciprocal_closure_error"] = fig.relative_closure_error
    if fit is not None:
        summary["fit"] = fit.to_dict()
    extra = design_fold_extra(design)
    extra["file_origami:design"] = summary
    data = fold_io.write_fold(design.surface, None, extra=extra)
    data["file_frames"] = list(data.get("file_frames", [])) + [
        dict(reciprocal_fold_frame(fig), frame_parent=0, frame_inherit=False)]
    fold_io.write_fold_data(data, path)
    if reciprocal:
        from .obj import write_reciprocal_obj
        write_reciprocal_obj(fig, reciprocal)
    if tensegrity:
        from ..core.tensegrity import tensegrity as reading
        t = reading(design.surface, design.weights)
        if str(tensegrity).lower().endswith(".csv"):
            write_tensegrity_csv(t, tensegrity)
        else:
            write_tensegrity_json(t, tensegrity)
    return summary


def design_fold_extra(design):
    """Per-edge FOLD arrays of a design (``origami:`` prefix, in ``edges`` order: the weight w
    and the fold-angle rate w·ℓ of each foldline, None on the border) and its measurements."""
    s = design.surface
    E = len(s.edges)
    w = [None] * E
    rate = [None] * E
    weights, rates = design.weights, design.fold_rates
    for k, e in enumerate(s.foldlines):
        w[e] = float(weights[k])
        rate[e] = float(rates[k])
    return {"edges_origami:weight": w, "edges_origami:foldAngleRate": rate,
            "file_origami:design": design.summary()}


def reciprocal_fold_frame(fig):
    """A reciprocal figure as a FOLD frame (frame_classes ["graph"]): its nodes, and one edge
    per foldline between the nodes of the foldline's two panels."""
    fp = fig.surface.foldline_panels
    return {
        "frame_title": "reciprocal figure",
        "frame_classes": ["graph"],
        "frame_attributes": ["3D"],
        "vertices_coords": fig.nodes.tolist(),
        "edges_vertices": fp.tolist(),
        "edges_assignment": ["U"] * len(fp),
        "origami:closureError": fig.closure_error,
    }


def write_tensegrity_json(reading, path):
    """Write a tensegrity reading (:class:`freecad_origami.core.tensegrity.Tensegrity`) as
    JSON (its ``to_dict()``: joints, members with kind, force and fold letter), atomically."""
    atomic_write_text(path, json.dumps(reading.to_dict(), indent=1))


def write_tensegrity_csv(reading, path):
    """Write a tensegrity reading as CSV, one row per member: ``member,u,v,kind,force,fold``
    (force N = w·ℓ, tension positive), atomically."""
    rows = ["member,u,v,kind,force,fold"]
    rows += [f"{i},{a},{b},{k},{N:.12g},{f}" for i, a, b, k, N, f in reading.member_rows()]
    atomic_write_text(path, "\n".join(rows) + "\n")
