"""Design recipes: which constraints each kind of model needs, and the designed result.

The solver (:mod:`.solver`) is general; a recipe says how to set it up for a model:

* a closed polyhedron (``snub-dodecahedron``): Eq. 11 at every vertex, planar panels, scale
  fixed (docs/method.md §14.9);
* the ``tower`` (paper Fig. 7): the same, plus developability at its side vertices;
* an annulus (``tube``, ``square-tube``): Eq. 11 plus the hole closure (docs/method.md §3);
* a flat quadrivalent crease pattern (``miura``, ``curved``; paper §5): the flat second-order
  condition Eq. 10 with developability and flat-foldability at every interior vertex, kept flat.

:func:`design_surface` picks the recipe from the surface itself (closed / holes / flat) when no
preset is given, so ``design --from FILE`` works on any surface file with its assignments.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import OrigamiError, SolverError
from ..results import Result, jsonable
from .design import DesignState
from .solver import initial_solution, drag_step
from .surface import Surface
from .weight_nullity import weight_nullity


@dataclass(kw_only=True)
class Design(Result):
    """A designed surface: the input, the solved state and what was measured.

    ``success`` and ``message`` are the solve's (:class:`~.solver.SolveResult`); ``to_dict()``
    is :meth:`summary`."""
    name: str
    source: Surface
    state: DesignState
    result: object                      #: the :class:`~.solver.SolveResult`
    options: dict = field(default_factory=dict)
    first_order_modes: int = -1
    mode_gap: float = float("nan")

    def __post_init__(self):
        self.success = bool(self.result.success)
        self.message = str(getattr(self.result, "message", ""))
        self.warnings = list(getattr(self.result, "warnings", None) or self.warnings)

    def to_dict(self):
        return jsonable(self.summary())

    @property
    def surface(self):
        """The designed surface (new coordinates, the source's assignments)."""
        return self.state.current_surface()

    @property
    def weights(self):
        """(E_in,) w per foldline, in ``surface.foldlines`` order."""
        return np.asarray(self.state.W, dtype=float)

    @property
    def fold_rates(self):
        """(E_in,) first-order fold-angle rates Δρ_e = w_e ℓ_e (paper §3), unit-free."""
        s = self.surface
        return self.weights * s.edge_lengths[s.foldlines]

    def summary(self):
        """A JSON-ready dict of the design's measurements."""
        s = self.surface
        r = self.result
        L = s.edge_lengths
        return {
            "name": self.name,
            "success": self.success,
            "message": str(r.message),
            "U": float(r.U),
            "equilibrium_residual": float(self.state.equilibrium_residual()),
            "max_residual": float(self.state.max_residual()),
            "iterations": int(r.iterations),
            "steps": int(r.steps),
            "seconds": float(r.time),
            "first_order_modes": int(self.first_order_modes),
            "mode_gap": float(self.mode_gap),
            "max_planarity_error": float(s.planarity_error.max() / s.scale),
            "shortest_edge_rel": float(L.min() / L.mean()),
            "max_vertex_move_rel": float(np.abs(s.vertices - self.source.vertices).max()
                                         / self.source.scale),
            "vertices": int(s.n_vertices),
            "foldlines": int(len(s.foldlines)),
            "options": {k: v for k, v in self.options.items() if k != "fixed"},
        }


def recipe_options(surface, preset=None):
    """DesignState keyword options for ``surface`` (``preset`` = an example name, or None: auto)."""
    if preset == "tower":
        # the intermediate rings (paper Fig. 7; see generators.tower for why not every ring)
        from .generators import tower_side_vertices
        return {"developable": list(map(int, tower_side_vertices(surface)))}
    if preset in ("square-tube", "eggbox"):
        # square tube: its mechanism (square ↔ rhombus) folds two opposite hinges and
        # unfolds the other two. Eggbox (folded, not developable, not flat: Eq. 11, never
        # Eq. 10): along its motion tan(ρ1/2)·tan(ρ2/2) stays constant (docs/method.md §11.1), so
        # one crease family folds further while the other unfolds. Either way no single
        # mountain/valley sign fits every hinge, so the margin is |w| ≥ α
        return {"signs": np.full(len(surface.foldlines), np.nan)}
    if preset in ("miura", "curved", "generalized-miura") or \
            (preset is None and surface.kind != "closed" and surface.is_flat
             and len(surface.interior_vertices) > 0):
        return {"flat": True, "developable": "all", "flat_foldable": "all"}
    dev = surface.metadata.get("developable_vertices")
    if dev is not None and preset is None:
        return {"developable": list(map(int, dev))}
    return {}


def design_surface(surface, *, name=None, preset=None, options=None, **solve_kw):
    """Run the two-step initial solution (paper §3) on ``surface`` with the recipe's constraints.

    ``options`` override the recipe's DesignState options. Returns a :class:`Design`; raises
    :class:`~freecad_origami.errors.SolverError` when no flexible form was reached (the message says
    how far it got) — a stalled solve is never returned as a design.
    """
    opts = recipe_options(surface, preset)
    if options:
        opts.update(options)
    state = DesignState(surface, **opts)
    state = _free_sign_start(state)
    res = initial_solution(state, **solve_kw)
    d = Design(name=name or surface.name or "design", source=surface, state=res.state,
               result=res, options=opts)
    if not res.success:
        raise SolverError(f"design of {d.name!r} did not converge: {res.message} "
                          f"(U = {res.U:.3g} after {res.iterations} iterations)")
    if surface.n_vertices <= 3000:
        k, gap = weight_nullity(res.state)      # weight_modes' count, no dense SVD
        d.first_order_modes, d.mode_gap = int(k), float(gap)
        if k == 0:
            raise SolverError(f"design of {d.name!r}: no flexible form found (0 first-order "
                              f"modes at the solution, {res.message})")
    return d


def _free_sign_start(state, dense_limit=2000):
    """Where the margin leaves the sign of w free (|w| ≥ α), start W at the nearest first-order
    mode (the smallest right singular vector of ∂F/∂W at the given X), scaled to clear α:
    |w| ≥ α is not convex, and a start with the wrong sign pattern (all +1) can only reach it by
    deforming the shape. Returns the state unchanged when every sign is assigned."""
    margin = state.margin
    if margin.n_rows == 0 or not np.isnan(margin.signs).any():
        return state
    J = state.weight_jacobian()
    if J.shape[1] == 0 or J.shape[1] > dense_limit:
        return state
    A = J.toarray() if hasattr(J, "toarray") else np.asarray(J)
    v = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])[2][-1]
    free = margin.edges[np.isnan(margin.signs)]
    lo = np.abs(v[free]).min() if len(free) else 0.0
    if lo <= 1e-8 * np.abs(v).max():
        return state
    return state.with_W(v * (1.01 * margin.alpha / lo))


def design_example(name, **solve_kw):
    """Make example ``name`` (see :data:`generators.EXAMPLES`) and design it."""
    from .generators import EXAMPLES, make_example
    if name == "snub-dodecahedron-freeform":
        return freeform_variation(design_example("snub-dodecahedron", **solve_kw))
    if name not in EXAMPLES:
        raise OrigamiError(f"unknown example {name!r}; valid names: {', '.join(example_names())}")
    s = make_example(name)
    return design_surface(s, name=name, preset=name, **solve_kw)


def freeform_variation(design, *, steps=40, amplitude=0.02, seed=3):
    """A freeform variation reached by dragging (paper Fig. 6 right): pull a group of vertices
    repeatedly along a fixed direction with constrained drag steps (Eq. 13–16); every accepted step
    keeps Eq. 11 and panel planarity to the solver's tolerance. Returns a new :class:`Design`."""
    st = design.state
    rng = np.random.default_rng(seed)
    X0 = st.X
    centre = X0.mean(axis=0)
    # the vertices nearest to one random direction, pulled outwards and sideways
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    proj = (X0 - centre) @ axis
    pulled = np.argsort(proj)[-5:]
    side = np.cross(axis, [0.0, 0.0, 1.0])
    side = side / (np.linalg.norm(side) or 1.0)
    accepted = 0
    scale = design.surface.scale
    for k in range(steps):
        d = np.zeros_like(X0)
        d[pulled] = amplitude * scale * (axis + 0.5 * side)
        r = drag_step(st, d)
        if r.success:
            st = r.state
            accepted += 1
    if accepted == 0:
        raise SolverError("freeform variation: no drag step was accepted")
    res = design.result
    out = Design(name=design.name + "-freeform", source=design.source, state=st, result=res,
                 options=dict(design.options, drag_steps=accepted))
    if st.n_vertices <= 3000:
        k, gap = weight_nullity(st)
        out.first_order_modes, out.mode_gap = int(k), float(gap)
    return out


def example_names():
    """Names accepted by :func:`design_example`."""
    from .generators import example_names as names
    return sorted(set(names()) | {"snub-dodecahedron-freeform"})


__all__ = ["Design", "recipe_options", "design_surface", "design_example", "freeform_variation",
           "example_names", "OrigamiError"]
