"""The measure interface of ``run.py`` and the helpers every measure shares.

A measure is ``setup(surface, load, impl) → ctx`` (not timed) and ``run(ctx) → seconds`` of
the measured call; ``info(ctx)`` adds what the record says about the result. ``impl`` is the
implementation name of the worker: ``sparse`` (the library's default), ``dense`` (the
library's own ``linear_solver="dense"`` option) or ``pinv`` (``drag_measures.pinv_solver``).
"""
from __future__ import annotations


def _linear_solver(impl):
    """The library's ``linear_solver`` for a benchmark implementation name."""
    return "dense" if impl == "dense" else "auto"


def _accepts(fn, name):
    import inspect
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _rng(seed=0):
    import numpy as np
    return np.random.default_rng(seed)


def _design(surface, load):
    from freecad_origami.core.design import DesignState
    kw = {"flat": "auto"} if load.startswith("miura-flat") else {}
    return DesignState(surface, **kw)


class Measure:
    """setup(surface, load) → ctx; run(ctx) → seconds of the measured call."""
    dense_ok = True

    def setup(self, surface, load, impl):
        return {"surface": surface, "load": load}

    def run(self, ctx):  # pragma: no cover - abstract
        raise NotImplementedError

    def info(self, ctx):
        return {}


def _solved(surface, load):
    from freecad_origami.core.solver import initial_solution
    r = initial_solution(_design(surface, load))
    if not r.success:
        raise RuntimeError(f"initial solution failed: {r.message}")
    return r.state

