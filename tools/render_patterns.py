"""Draw the parametric pattern kinds: docs/images/patterns.png and docs/images/pattern_resch.png.

    python tools/render_patterns.py [OUT_DIR]        (default: docs/images)

``patterns.png``: every kind of ``core/patterns.py`` as a pair of panels, its crease pattern
drawn flat from above (mountains red, valleys blue) and its folded state from one oblique view
shared by all kinds. The flat crease pattern is the kind's own ``fold=0`` sheet where it has
one; for the closed tubes it is their net (``fabrication/nets.py``: the panels laid out flat,
the cut edges becoming boundary); the eggbox is not developable, so it is seen from above.
``pattern_resch.png``: the Resch triangle tessellation as a hexagonal patch of two rings of
stars, flat and folded to a mean valley angle of 120° (every star at once).
Every folded state is the pattern generator's own (the rigid-folding simulation or the
Resch continuation); nothing here computes geometry.
"""
import sys
from pathlib import Path

import numpy as np

from freecad_origami.core.patterns import PATTERNS, make_pattern
from freecad_origami.core.surface import Surface
from freecad_origami.fabrication.nets import net
from freecad_origami.io.render import TOP_VIEW, render_sheet

#: one oblique view for every folded state (elevation, azimuth in degrees)
FOLDED_VIEW = (35.0, -50.0)
#: the fold state of each kind's folded panel (its own parameters)
FOLDED = {
    "miura": dict(fold=0.55),
    "generalized-miura": dict(fold=60.0),
    "eggbox": {},
    "kresling": {},
    "yoshimura": {},
    "prismatic-tube": {},
    "square-twist": None,           # no rigid folding along its letters: shown flat only
    "waterbomb": dict(fold=120.0),
    "resch-triangle": dict(rings=1, fold=90.0),
}
#: pattern_resch.png: the fold state (mean valley angle, degrees) and a view from higher up
RESCH_FOLD = 120.0
RESCH_VIEW = (45.0, -80.0)
#: the flat sheet of each kind that has one
FLAT = {"miura": dict(fold=0.0), "generalized-miura": dict(fold=0.0),
        "square-twist": {}, "waterbomb": dict(fold=0.0),
        "resch-triangle": dict(rings=1, fold=0.0)}


def net_surface(surface):
    """The net of ``surface`` as a flat Surface (coincident corners of the laid-out panels
    merged; the net's fold letters on its inner edges, its cuts on the boundary)."""
    nt = net(surface, tree="longest")
    pts, index, panels = [], {}, []
    digits = 9

    def vid(p):
        key = tuple(np.round(p / surface.scale, digits))
        if key not in index:
            index[key] = len(pts)
            pts.append(p)
        return index[key]

    for poly in nt.polygons:
        panels.append([vid(np.asarray(p, float)) for p in poly])
    letter = {}
    for seg, kind in zip(nt.segments, nt.kinds):
        letter[frozenset((vid(seg[0]), vid(seg[1])))] = str(kind)
    X = np.column_stack([np.array(pts), np.zeros(len(pts))])
    flat = Surface(X, panels, name=f"{surface.name} net", validate=False)  # islands
    marks = ["B" if flat.is_boundary_edge[e] else letter.get(frozenset(map(int, uv)), "F")
             for e, uv in enumerate(flat.edges)]
    return flat.with_edge_data(assignment=np.array(marks, dtype="<U1"))


def kind_panels(kind):
    """The two panels of one kind: (surface or None, title, view)."""
    title = kind                    # the short name: six panels to a row
    folded = None if FOLDED[kind] is None else make_pattern(kind, **FOLDED[kind])
    if kind in FLAT:
        left = (make_pattern(kind, **FLAT[kind]), f"{title}: crease pattern", TOP_VIEW)
    elif kind == "eggbox":
        left = (folded, f"{title}: from above (not developable)", TOP_VIEW)
    else:
        left = (net_surface(folded), f"{title}: net", TOP_VIEW)
    if folded is None:
        right = (None, f"{title}: no rigid folding\nalong its letters (bends)", None)
    else:
        right = (folded, f"{title}: folded", FOLDED_VIEW)
    return [left, right]


def main(out="docs/images"):
    out = Path(out)
    items = []
    for kind in PATTERNS:
        items += kind_panels(kind)
        print(kind, "done", flush=True)
    render_sheet(items, out / "patterns.png", columns=6, size=(3.0, 2.7),
                 title="The pattern kinds: crease pattern (from above) and folded state")
    flat = make_pattern("resch-triangle", rings=2, fold=0.0)
    folded = make_pattern("resch-triangle", rings=2, fold=RESCH_FOLD)
    render_sheet([(flat, "flat crease pattern", TOP_VIEW),
                  (folded, f"folded: mean valley angle {RESCH_FOLD:g}°", RESCH_VIEW)],
                 out / "pattern_resch.png", columns=2, size=(5.0, 4.6),
                 title="Resch triangle tessellation, hexagon of 2 rings (19 stars)")
    print("wrote", out / "patterns.png", out / "pattern_resch.png")


if __name__ == "__main__":
    main(*sys.argv[1:])
