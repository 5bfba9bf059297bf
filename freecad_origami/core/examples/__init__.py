"""Example surfaces, each built exactly from its definition (pure numpy).

Every generator returns a validated :class:`~freecad_origami.core.surface.Surface` with
``name`` and ``assignment`` set; geometry-derived assignments use the FOLD sign
convention of :attr:`Surface.fold_angles` (valley +, mountain −).

* :mod:`.polyhedra` — the snub dodecahedron (paper §4, Fig. 6) with its combinatorially
  flipped valleys, the tower of twisted rings (Fig. 7), open tubes.
* :mod:`.patterns` — Miura-ori (flat or folded) with its analytic fold angles, generalised
  Miura and discretised curved folding (developable and flat-foldable by construction, paper
  §5, Fig. 8a), the eggbox, small test meshes.
* :mod:`.tessellations` — the further pattern kinds of :mod:`freecad_origami.core.patterns`.
* :mod:`.resch` — Ron Resch's triangle tessellation (flat), its tiles and stars.

:data:`EXAMPLES` maps a name to a zero-argument callable; :func:`make_example` builds one.
"""
from __future__ import annotations

from ...errors import OrigamiError
from .patterns import (curved_pattern, eggbox, generalized_miura, miura, miura_fold_angles,
                       quad_grid, triangulated_disk)
from .polyhedra import (flip_assignments, icosahedral_rotations, snub_dodecahedron,
                        snub_dodecahedron_vertices, snub_twofold_edges, square_tube, tower,
                        tower_side_vertices, tube)

__all__ = [
    "snub_dodecahedron", "snub_dodecahedron_vertices", "snub_twofold_edges", "icosahedral_rotations",
    "flip_assignments", "tower", "tower_side_vertices", "tube", "square_tube",
    "miura", "miura_fold_angles", "generalized_miura", "curved_pattern", "eggbox",
    "triangulated_disk", "quad_grid", "EXAMPLES", "make_example", "example_names",
]

EXAMPLES = {
    "snub-dodecahedron": lambda: snub_dodecahedron(),
    "snub-dodecahedron-convex": lambda: snub_dodecahedron(flip=None,
                                                          name="snub-dodecahedron-convex"),
    "tower": lambda: tower(),
    "tube": lambda: tube(),
    "square-tube": lambda: square_tube(),
    "miura": lambda: miura(4, 4, H=0.0),
    "miura-folded": lambda: miura(4, 4, H=0.5, name="miura-folded"),
    "generalized-miura": lambda: generalized_miura(),
    "curved": lambda: curved_pattern(),
    "eggbox": lambda: eggbox(),
    "triangulated-disk": lambda: triangulated_disk(height=0.15),
    "quad-grid": lambda: quad_grid(),
}


def example_names():
    """Sorted names accepted by :func:`make_example`."""
    return sorted(EXAMPLES)


def make_example(name):
    """Build the example surface called ``name`` (see :data:`EXAMPLES`)."""
    try:
        factory = EXAMPLES[name]
    except (KeyError, TypeError):
        raise OrigamiError(f"unknown example {name!r}; valid names: "
                           f"{', '.join(example_names())}") from None
    return factory()
