"""A test fixture shared by the core and app tiers (#14): the part of Origami Simulator's
BoxPleatPyramid around six panels whose thick solids at ρ_max 179° were left open.

Panels 841, 891, 893, 942, 943 and 944 of the file, scaled as ``export --fit 200`` scales
it, with every panel that shares a vertex with them: each of the six keeps all its creases,
their letters and target angles, so its thick solid has the same half-spaces as in the whole
file (bevels of 89.5° on 0.3 mm slabs), at 23 panels instead of 2,601.
"""
import os

import numpy as np

#: the file's panels whose solids were open, and the scale of `export --fit 200`
OPEN_PANELS = (841, 891, 893, 942, 943, 944)
FIT_200_SCALE = 141.421356


def external_file():
    """The path of BoxPleatPyramid.fold in the shared data ($ORIGAMI_SHARED or ../shared)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    shared = os.environ.get("ORIGAMI_SHARED") or os.path.join(os.path.dirname(root), "shared")
    return os.path.join(shared, "data", "external", "origami-simulator", "BoxPleatPyramid.fold")


def panels_around(surface, centre, rings=1):
    """(the part of ``surface`` made of the panels ``centre`` and those sharing a vertex
    with them, ``rings`` times; the index of each centre panel in it). Edge letters and
    target angles are kept; edges on the cut become borders (B)."""
    from freecad_origami.core.surface import Surface
    keep = {int(f) for f in centre}
    for _ in range(rings):
        verts = {int(v) for f in keep for v in surface.panels[f]}
        keep |= {f for f, p in enumerate(surface.panels) if verts & set(map(int, p))}
    keep = sorted(keep)
    used = sorted({int(v) for f in keep for v in surface.panels[f]})
    new = {v: i for i, v in enumerate(used)}
    letters, angles = {}, {}
    for e, (u, v) in enumerate(surface.edges):
        if int(u) in new and int(v) in new:
            key = frozenset((new[int(u)], new[int(v)]))
            letters[key] = str(surface.assignment[e])
            angles[key] = float(surface.fold_angle[e])
    sub = Surface(surface.vertices[used], [[new[int(v)] for v in surface.panels[f]]
                                           for f in keep], name="BoxPleatPyramid part")
    keys = [frozenset((int(u), int(v))) for u, v in sub.edges]
    a = ["B" if b else letters.get(k, "U") for k, b in zip(keys, sub.is_boundary_edge)]
    fa = [angles.get(k, np.nan) for k in keys]
    return sub.with_edge_data(assignment=a, fold_angle=fa), [keep.index(f) for f in centre]


def box_pleat_part():
    """(the 23-panel part, the indices of the six panels in it), or None without the
    shared data."""
    from freecad_origami import io
    path = external_file()
    if not os.path.exists(path):
        return None
    s = io.read(path)
    return panels_around(s.with_vertices(s.vertices * FIT_200_SCALE), OPEN_PANELS)
