"""Parametric pattern kinds: typed parameters, one builder each, and what each can do.

A *pattern kind* is a generator of :mod:`freecad_origami.core.examples` with named, typed,
range-checked parameters (rows, columns, angles in degrees, lengths, fold state) and a
:class:`Claim`: flat-foldable? rigid-foldable, with how many degrees of freedom? or foldable
only with bending? The claims are statements about the surfaces built with the default
parameters and any other valid ones; the tests check each of them with the independent
bar-and-joint analysis (:mod:`freecad_origami.core.rigidity`) and with folding simulations
(:mod:`freecad_origami.core.folding`), never with the generators' own formulas.

``make_pattern(kind, **parameters)`` builds the surface and records the kind, the parameter
values and the claim in ``surface.metadata["pattern"]`` (and, for FOLD files, under the
``freecad_origami:pattern`` key of ``metadata["fold"]``). ``parse_parameters`` turns the
command line's strings into typed values with one clear error per bad value.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import InvalidSurfaceError
from .examples import patterns as _quads
from .examples import resch as _resch
from .examples import tessellations as _tess

__all__ = ["Param", "Claim", "PatternKind", "PATTERNS", "pattern_names", "pattern_kind",
           "parse_parameters", "make_pattern", "pattern_info", "claim_verdict", "FOLD_KEY"]

#: key of the pattern record in a FOLD file's top level
FOLD_KEY = "freecad_origami:pattern"


@dataclass(frozen=True)
class Param:
    """One typed parameter: ``kind`` "int", "float" or "floats" (a list; "" = default);
    values must lie in [lo, hi] (``open_lo``/``open_hi`` exclude the end)."""
    name: str
    kind: str
    default: object
    doc: str
    lo: float = -math.inf
    hi: float = math.inf
    open_lo: bool = False
    open_hi: bool = False

    def _range(self):
        lo = "(" if self.open_lo else "["
        hi = ")" if self.open_hi else "]"
        return f"{lo}{self.lo:g}, {self.hi:g}{hi}"

    def check(self, value):
        """The value converted to the parameter's type; InvalidSurfaceError naming it."""
        if self.kind == "floats":
            if value is None or (isinstance(value, str) and not value.strip()):
                return ()
            if isinstance(value, str):
                items = [v for v in value.replace(",", " ").split()]
            else:
                try:
                    items = list(value)
                except TypeError:
                    raise InvalidSurfaceError(f"parameter {self.name}: expected a list of "
                                              f"numbers, got {value!r}") from None
            return tuple(self._one(v) for v in items)
        return self._one(value)

    def _one(self, value):
        if isinstance(value, bool):
            raise InvalidSurfaceError(f"parameter {self.name}: expected a number, got {value!r}")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise InvalidSurfaceError(f"parameter {self.name}: expected "
                                      f"{'an integer' if self.kind == 'int' else 'a number'}, "
                                      f"got {value!r}") from None
        if not math.isfinite(v):
            raise InvalidSurfaceError(f"parameter {self.name}: must be finite, got {value!r}")
        if self.kind == "int":
            if v != int(v):
                raise InvalidSurfaceError(f"parameter {self.name}: expected an integer, "
                                          f"got {value!r}")
            v = int(v)
        bad_lo = v <= self.lo if self.open_lo else v < self.lo
        bad_hi = v >= self.hi if self.open_hi else v > self.hi
        if bad_lo or bad_hi:
            raise InvalidSurfaceError(f"parameter {self.name}: {value!r} is outside "
                                      f"{self._range()}")
        return v

    def describe(self):
        rng = "" if (self.lo, self.hi) == (-math.inf, math.inf) else f" in {self._range()}"
        return f"{self.name} ({self.kind}{rng}, default {self.default!r}): {self.doc}"


@dataclass(frozen=True)
class Claim:
    """What a pattern can do. ``dof``: the degrees of freedom of its rigid folding motion
    (first-order flexes at a generic folded state) when exact, else None with ``min_dof``."""
    flat_foldable: bool
    rigid_foldable: bool
    bending_only: bool
    dof: int | None = None
    min_dof: int = 0
    note: str = ""

    def to_dict(self):
        return asdict(self)

    def sentence(self):
        parts = ["flat-foldable" if self.flat_foldable else "not flat-foldable"]
        if self.rigid_foldable:
            dof = f"{self.dof} DOF" if self.dof is not None else f"at least {self.min_dof} DOF"
            parts.append(f"rigid-foldable ({dof})")
        elif self.bending_only:
            parts.append("foldable only with bending")
        else:
            parts.append("not rigid-foldable")
        return ", ".join(parts) + (f" — {self.note}" if self.note else "")


@dataclass(frozen=True)
class PatternKind:
    name: str
    title: str
    params: tuple
    builder: object = field(repr=False)
    claim_of: object = field(repr=False)

    def param(self, name):
        for p in self.params:
            if p.name == name:
                return p
        raise InvalidSurfaceError(f"pattern {self.name}: unknown parameter {name!r}; valid: "
                                  f"{', '.join(p.name for p in self.params)}")

    def defaults(self):
        return {p.name: p.default for p in self.params}

    def values(self, parameters):
        """Defaults updated by ``parameters``, each checked and typed."""
        out = {}
        given = dict(parameters)
        for name in given:
            self.param(name)
        for p in self.params:
            out[p.name] = p.check(given.get(p.name, p.default))
        return out

    def claim(self, values=None):
        return self.claim_of(self.values(values or {}))


# ------------------------------------------------------------------------ builders
def _miura(v):
    gamma = math.radians(v["angle"])
    return _quads.miura(v["columns"], v["rows"], a=v["a"], b=v["b"], gamma=gamma,
                        H=v["fold"] * v["a"] * math.sin(gamma), name="miura")


def _generalized_miura(v):
    nx, ny = v["columns"], v["rows"]
    angles = v["angles"] or tuple(np.linspace(v["angle_start"], v["angle_end"], nx + 1))
    widths = v["widths"] or (v["width"],) * nx
    heights = v["heights"] or (v["height"],) * ny
    for key, vals, want in (("angles", angles, nx + 1), ("widths", widths, nx),
                            ("heights", heights, ny)):
        if len(vals) != want:
            raise InvalidSurfaceError(f"parameter {key}: {want} values needed for "
                                      f"{nx} columns × {ny} rows, got {len(vals)}")
    if any(not 0.0 < a < 180.0 for a in angles):
        raise InvalidSurfaceError("parameter angles: every angle must lie in (0, 180) degrees")
    if any(w <= 0 for w in widths) or any(h <= 0 for h in heights):
        raise InvalidSurfaceError("parameters widths/heights: every length must be positive")
    flat = _quads.generalized_miura(nx, ny, widths=widths, heights=heights,
                                    angles=np.radians(angles), name="generalized-miura")
    return _folded(flat, v["fold"], "generalized-miura")


def _folded(surface, degrees, kind, guide=None):
    """``surface`` (flat) folded rigidly until its driving crease reaches ``degrees`` (its
    sign is the assignment's: the motion follows the letters); 0 leaves it flat. ``guide``:
    fold rates per edge that choose the branch off flat (default: the letters' signs)."""
    if degrees == 0:
        return surface
    import warnings

    from .folding import simulate_folding
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_folding(surface, to_degrees=float(degrees), frames=1,
                               branch="assignment" if guide is None else guide)
    reached = abs(float(res.fold_angles[-1][res.driver])) if res.fold_angles else 0.0
    if len(res.frames) < 2 or abs(reached - abs(degrees)) > _FOLD_MISS_DEGREES:
        raise InvalidSurfaceError(f"parameter fold: {kind} does not fold rigidly to {degrees:g}° "
                                  f"(the motion stops at {reached:.1f}°: {res.stopped_because})")
    out = surface.with_vertices(res.frames[-1])
    out.metadata.update(surface.metadata)
    return out


def _eggbox(v):
    return _quads.eggbox(v["columns"], v["rows"], a=v["a"], b=v["b"], hx=v["hx"], hy=v["hy"])


def _kresling(v):
    twist = math.pi / v["sides"] if v["twist"] == 0 else math.radians(v["twist"])
    if not twist < 2 * math.pi / v["sides"]:
        raise InvalidSurfaceError(f"parameter twist: {v['twist']!r}° must be below "
                                  f"360/sides = {360 / v['sides']:g}°")
    return _tess.kresling_tube(v["sides"], v["levels"], twist=twist, radius=v["radius"],
                               height=v["height"])


def _yoshimura(v):
    return _tess.yoshimura_tube(v["sides"], v["levels"], radius=v["radius"], height=v["height"])


def _prismatic(v):
    return _tess.prismatic_tube(v["cells"], a=v["a"], b=v["b"], gamma=math.radians(v["angle"]),
                                fold=v["fold"])


def _square_twist(v):
    return _tess.square_twist(side=v["side"], twist=math.radians(v["twist"]), size=v["size"])


def _waterbomb(v):
    return _folded(_tess.waterbomb(v["columns"], v["rows"]), v["fold"], "waterbomb")


def _resch_builder(v):
    flat = _resch.resch_triangle(v["columns"], v["rows"], a=v["a"], rings=v["rings"])
    return _resch.fold_resch(flat, v["fold"])


def _resch_claim(v):
    flat = _resch.resch_triangle(v["columns"], v["rows"], a=v["a"], rings=v["rings"])
    n_boundary = len(np.unique(flat.edges[flat.is_boundary_edge]))
    return Claim(False, True, False, dof=n_boundary - 3, note=(
        "developable and Kawasaki at every vertex, but no interior vertex keeps Maekawa "
        "(lattice points 5 M + 1 V, star centres 3 + 3), so it does not fold flat with "
        "every crease at ±180°; triangulated: boundary vertices − 3 DOF; folded with every "
        "star at once (the fold parameter) it keeps most letters, the creases at the sheet's "
        "edge swinging freely"))


_ROWS = Param("rows", "int", 4, "rows of panels", lo=1, hi=200)
_COLS = Param("columns", "int", 4, "columns of panels", lo=1, hi=200)
#: lengths are checked against this bound (a typo guard, far above any sheet)
_MAX_LENGTH = 1e6
#: a rigid folding asked for by a fold parameter must reach it to within this (degrees)
_FOLD_MISS_DEGREES = 0.5
_FOLD_DEGREES = dict(lo=0, hi=179, open_hi=False)
_POS = dict(lo=0.0, open_lo=True, hi=_MAX_LENGTH)
_TUBE_NOTE = ("the closed tube is infinitesimally rigid: its twist or axial collapse "
              "needs the panels to bend")

PATTERNS = {k.name: k for k in [
    PatternKind("miura", "Miura-ori", (
        _ROWS, _COLS,
        Param("a", "float", 1.0, "length of the straight-crease side of a panel", **_POS),
        Param("b", "float", 1.0, "length of the zigzag side of a panel", **_POS),
        Param("angle", "float", 60.0, "acute panel angle γ (degrees)", lo=0, hi=90,
              open_lo=True, open_hi=True),
        Param("fold", "float", 0.0, "fold state: height H = fold·a·sin γ (0 flat, 1 flat-folded)",
              lo=0, hi=1, open_hi=True)),
        _miura, lambda v: Claim(True, True, False, dof=1)),
    PatternKind("generalized-miura", "generalised Miura-ori", (
        _ROWS, Param("columns", "int", 6, "columns of panels", lo=1, hi=200),
        Param("angle_start", "float", 55.0, "zigzag angle of the first column line (degrees)",
              lo=0, hi=180, open_lo=True, open_hi=True),
        Param("angle_end", "float", 75.0, "zigzag angle of the last column line (degrees)",
              lo=0, hi=180, open_lo=True, open_hi=True),
        Param("angles", "floats", (), "one zigzag angle per column line (degrees, columns+1 "
              "values; overrides angle_start/angle_end)"),
        Param("width", "float", 1.0, "column width", **_POS),
        Param("widths", "floats", (), "one width per column (overrides width)"),
        Param("height", "float", 1.0, "row height", **_POS),
        Param("heights", "floats", (), "one height per row (overrides height)"),
        Param("fold", "float", 0.0, "fold state: the driving crease's fold angle (degrees, "
              "0 flat), reached by the rigid-folding simulation", **_FOLD_DEGREES)),
        _generalized_miura, lambda v: Claim(True, True, False, dof=1)),
    PatternKind("eggbox", "eggbox", (
        _ROWS, _COLS,
        Param("a", "float", 1.0, "panel length along x", **_POS),
        Param("b", "float", 1.0, "panel length along y", **_POS),
        Param("hx", "float", 0.4, "height step along x (fold state)", **_POS),
        Param("hy", "float", 0.4, "height step along y (fold state)", **_POS)),
        _eggbox, lambda v: Claim(False, True, False, dof=1,
                                 note="opposite sector angles are equal, not supplementary: "
                                      "not developable, so there is no flat crease pattern")),
    PatternKind("kresling", "Kresling tube (closed ends)", (
        Param("sides", "int", 6, "polygon sides", lo=3, hi=100),
        Param("levels", "int", 2, "stacked rings of triangles", lo=2, hi=100),
        Param("twist", "float", 0.0, "rotation per level (degrees, 0 = 180/sides)",
              lo=0, hi=180, open_hi=True),
        Param("radius", "float", 1.0, "ring radius", **_POS),
        Param("height", "float", 0.8, "height per level (fold state)", **_POS)),
        _kresling, lambda v: Claim(True, False, True, dof=0, note=_TUBE_NOTE)),
    PatternKind("yoshimura", "Yoshimura tube (closed ends)", (
        Param("sides", "int", 6, "polygon sides", lo=3, hi=100),
        Param("levels", "int", 2, "stacked rings of triangles", lo=2, hi=100),
        Param("radius", "float", 1.0, "ring radius", **_POS),
        Param("height", "float", 0.6, "height per level (fold state)", **_POS)),
        _yoshimura, lambda v: Claim(True, False, True, dof=0, note=_TUBE_NOTE)),
    PatternKind("prismatic-tube", "closed prismatic tube (two Miura strips)", (
        Param("cells", "int", 4, "panels along the tube", lo=1, hi=200),
        Param("a", "float", 1.0, "straight-crease side of a panel", **_POS),
        Param("b", "float", 1.0, "zigzag side of a panel", **_POS),
        Param("angle", "float", 60.0, "acute panel angle (degrees)", lo=0, hi=90,
              open_lo=True, open_hi=True),
        Param("fold", "float", 0.5, "fold state (0 flat on itself, 1 folded flat)", lo=0, hi=1,
              open_lo=True, open_hi=True)),
        _prismatic, lambda v: Claim(
            False, True, False, dof=1,
            note="each strip is a flat-foldable Miura-ori, but at the shared zigzag lines the "
                 "two strips' corners add up to 4γ or 4(180° − γ), not 360°: the tube is not "
                 "one developable sheet; it folds flat in both directions (fold → 0 and → 1)")),
    PatternKind("square-twist", "square twist", (
        Param("side", "float", 1.0, "side of the central square", **_POS),
        Param("twist", "float", 20.0, "pleat angle (degrees)", lo=0, hi=45, open_lo=True,
              open_hi=True),
        Param("size", "float", 3.0, "sheet side / square side", lo=1, hi=_MAX_LENGTH, open_lo=True)),
        _square_twist, lambda v: Claim(
            True, False, True,
            note="with its twist assignment (square sides all M) no rigid motion leaves the "
                 "flat state; the rigid motions that exist fold some creases against their "
                 "letters")),
    PatternKind("waterbomb", "waterbomb tessellation", (
        Param("rows", "int", 3, "rows of waterbomb bases", lo=1, hi=100),
        Param("columns", "int", 3, "bases per row", lo=1, hi=100),
        Param("fold", "float", 0.0, "fold state: the driving crease's fold angle (degrees, "
              "0 flat), reached by the rigid-folding simulation", **_FOLD_DEGREES)),
        _waterbomb, lambda v: Claim(True, True, False, min_dof=v["rows"] * v["columns"],
                                    note="triangulated: many degrees of freedom; the rigid "
                                         "motion from flat keeps most, not all, letters "
                                         "near the jagged edge")),
    PatternKind("resch-triangle", "Resch triangle tessellation", (
        Param("rows", "int", 3, "stars per column", lo=1, hi=100),
        Param("columns", "int", 3, "columns of stars", lo=1, hi=100),
        Param("a", "float", 1.0, "side of a tile (a star's side is 2a)", **_POS),
        Param("rings", "int", 0, "0: a block of columns × rows stars; r ≥ 1: a hexagonal "
              "patch of r rings of stars about one (3r² + 3r + 1 stars; rows and columns "
              "unused)", lo=0, hi=30),
        Param("fold", "float", 60.0, "fold state: the mean fold angle of the valleys off the "
              "sheet's edge (degrees, 0 flat), reached by a rigid folding of every star at once",
              **_FOLD_DEGREES)),
        _resch_builder, _resch_claim),
]}


def pattern_names():
    """The pattern kinds, in a stable order."""
    return list(PATTERNS)


def pattern_kind(name):
    try:
        return PATTERNS[name] if name in PATTERNS else PATTERNS[name.replace("_", "-")]
    except (KeyError, TypeError, AttributeError):
        raise InvalidSurfaceError(f"unknown pattern kind {name!r}; valid kinds: "
                                  f"{', '.join(PATTERNS)}") from None


def parse_parameters(kind, pairs):
    """``[("rows", "5"), ...]`` (strings from the command line) → checked, typed values."""
    k = pattern_kind(kind)
    return k.values({name.replace("-", "_"): value for name, value in pairs})


def make_pattern(kind, **parameters):
    """Build the pattern ``kind`` with ``parameters`` (defaults for the others).

    Returns a :class:`~freecad_origami.core.surface.Surface` whose ``metadata["pattern"]``
    holds ``kind``, ``parameters`` (all, typed) and ``claim`` (:meth:`Claim.to_dict`).
    Raises InvalidSurfaceError naming the first bad parameter.
    """
    k = pattern_kind(kind)
    values = k.values(parameters)
    surface = k.builder(values)
    record = {"kind": k.name, "parameters": {n: list(v) if isinstance(v, tuple) else v
                                             for n, v in values.items()},
              "claim": k.claim_of(values).to_dict()}
    surface.metadata["pattern"] = record
    surface.metadata.setdefault("fold", {})[FOLD_KEY] = record
    return surface


def pattern_info(surface):
    """The pattern record of a surface built by :func:`make_pattern` (also after a FOLD
    round trip), or None."""
    md = getattr(surface, "metadata", {}) or {}
    rec = md.get("pattern") or (md.get("fold") or {}).get(FOLD_KEY)
    return rec if isinstance(rec, dict) else None


def claim_verdict(record, classification, dof, flat=False):
    """Does a pattern's claim (``record`` from :func:`pattern_info`) agree with the verdict of
    the independent analysis (``classification`` of :data:`~.analysis.CLASSIFICATIONS`, its
    ``dof``; ``flat``: the analysed state is flat)?

    Returns ``(agrees, sentence)``. A rigid-foldable claim needs a "finite" verdict with the
    claimed DOF (exactly, or at least ``min_dof``); a claim of no rigid motion needs "rigid"
    or "infinitesimal". ``agrees`` is None when the analysis cannot decide: an
    "undetermined" verdict, or a flat pattern claimed not rigid-foldable (that claim is about
    its letters, which the analysis does not read: the rigid motions it may find fold some
    creases against them)."""
    claim = Claim(**{k: v for k, v in (record.get("claim") or {}).items()
                     if k in Claim.__dataclass_fields__})
    text = f"{record.get('kind', '?')}: {claim.sentence()}"
    if classification == "undetermined":
        return None, text
    if claim.rigid_foldable:
        enough = (int(dof) == claim.dof) if claim.dof is not None else int(dof) >= claim.min_dof
        return classification == "finite" and enough, text
    if flat:
        return None, text
    return classification in ("rigid", "infinitesimal"), text
