"""The topology properties every surface-carrying Origami object shares, read and written once.

An ``OrigamiSurface``, an ``OrigamiDesign`` and an ``OrigamiFoldState`` store a surface as

* ``Vertices`` (PropertyVectorList),
* ``PanelSizes`` / ``PanelIndices`` (PropertyIntegerList): the panels in compressed rows —
  panel ``f`` is ``PanelIndices[o_f : o_f + PanelSizes[f]]`` with ``o_f = sum(PanelSizes[:f])``,
* ``EdgeVertices`` (PropertyIntegerList): the edges as consecutive vertex pairs,
* ``Assignment`` (PropertyString): one FOLD letter per edge of ``EdgeVertices``.

:func:`write_topology` writes them, :func:`panels_of` reads the panels back with a clear
error naming the property, :func:`read_topology` reads all three for display (lenient: what
does not fit gives empty lists), :func:`is_surface_like` / :func:`surface_of` answer "the
surface of any origami object" (the object's proxy reads it, through its ``surface`` method,
when it has one; any other object with these properties through :func:`read_surface`). This
module imports no object module, so every one of them may import it.
"""
from __future__ import annotations

import numpy as np

from ..errors import InvalidSurfaceError
from ..core.surface import Surface, ASSIGNMENTS

#: the properties that make an object a surface source
SOURCE_PROPERTIES = ("Vertices", "PanelSizes", "PanelIndices", "EdgeVertices", "Assignment")


def topology_values(surface):
    """The topology properties of ``surface``: {name: value} (without ``Vertices``)."""
    return {"PanelSizes": [int(s) for s in surface.panel_sizes],
            "PanelIndices": [int(i) for p in surface.panels for i in p],
            "EdgeVertices": [int(i) for i in np.asarray(surface.edges).ravel()],
            "Assignment": "".join(str(a) for a in surface.assignment)}


def write_topology(obj, surface):
    """Write the panels, edges and assignment of ``surface`` into ``obj`` (not the vertices)."""
    for name, value in topology_values(surface).items():
        setattr(obj, name, value)


def panels_of(obj, where, n_vertices=None):
    """The panels stored in ``obj`` (a list of index arrays), checked: raises
    :class:`InvalidSurfaceError` starting with ``where`` and naming the property at fault."""
    sizes = np.asarray(list(obj.PanelSizes), dtype=np.int64)
    idx = np.asarray(list(obj.PanelIndices), dtype=np.int64)
    if len(sizes) == 0:
        raise InvalidSurfaceError(f"{where}: PanelSizes is empty (no panels)")
    small = np.flatnonzero(sizes < 3)
    if len(small):
        f = int(small[0])
        raise InvalidSurfaceError(
            f"{where}: PanelSizes[{f}] = {int(sizes[f])} (a panel needs at least 3 vertices)")
    if int(sizes.sum()) != len(idx):
        raise InvalidSurfaceError(
            f"{where}: PanelSizes add up to {int(sizes.sum())} but PanelIndices has "
            f"{len(idx)} entries")
    nv = len(obj.Vertices) if n_vertices is None else int(n_vertices)
    bad = np.flatnonzero((idx < 0) | (idx >= nv))
    if len(bad):
        k = int(bad[0])
        f = int(np.searchsorted(np.cumsum(sizes), k, side="right"))
        raise InvalidSurfaceError(
            f"{where}: PanelIndices[{k}] = {int(idx[k])} (panel {f}) is out of range: "
            f"there are {nv} Vertices")
    return np.split(idx, np.cumsum(sizes)[:-1])


def panels_surface(obj, where, validate=True):
    """The Surface of ``obj``'s vertices and panels only (no edge data), errors starting
    with ``where``."""
    X = np.array([(v.x, v.y, v.z) for v in obj.Vertices], dtype=float).reshape(-1, 3)
    panels = panels_of(obj, where, n_vertices=len(X))
    try:
        return Surface(X, panels, validate=validate, orient=validate, name=obj.Label)
    except InvalidSurfaceError as exc:
        raise InvalidSurfaceError(f"{where}: {exc}") from None


def _edge_keys(edges, n):
    return edges[:, 0].astype(np.int64) * max(n, 1) + edges[:, 1]


def read_surface(obj, where):
    """The validated Surface stored in ``obj``'s properties (those of the module docstring
    plus the optional ``FoldAngles`` and ``SourceFile``).

    Raises :class:`InvalidSurfaceError` starting with ``where`` and naming the property
    when the data is inconsistent (wrong lengths, indices out of range, unknown letters,
    edges that are not edges of the panels, or an invalid surface).
    """
    base = panels_surface(obj, where)
    E = len(base.edges)
    ev = np.asarray(list(obj.EdgeVertices), dtype=np.int64)
    letters = obj.Assignment or ""
    angles = np.asarray(list(getattr(obj, "FoldAngles", [])), dtype=float)
    if len(ev) % 2:
        raise InvalidSurfaceError(f"{where}: EdgeVertices has an odd number of entries ({len(ev)})")
    stored = ev.reshape(-1, 2)
    ns = len(stored)
    if letters and len(letters) != ns:
        raise InvalidSurfaceError(
            f"{where}: Assignment has {len(letters)} letters but EdgeVertices lists {ns} edges")
    if len(angles) and len(angles) != ns:
        raise InvalidSurfaceError(
            f"{where}: FoldAngles has {len(angles)} values but EdgeVertices lists {ns} edges")
    out = np.flatnonzero(np.isfinite(angles) & (np.abs(angles) > 180.0))
    if len(out):
        i = int(out[0])
        raise InvalidSurfaceError(
            f"{where}: FoldAngles[{i}] must be in [-180°, 180°], got {angles[i]:g}°")
    bad = [i for i, c in enumerate(letters) if c not in ASSIGNMENTS]
    if bad:
        raise InvalidSurfaceError(
            f"{where}: Assignment letter {bad[0]} is {letters[bad[0]]!r} "
            f"(expected one of {', '.join(ASSIGNMENTS)})")
    assignment = np.where(base.is_boundary_edge, "B", "U").astype("<U1")
    fold = np.full(E, np.nan)
    if ns:
        lo, hi = np.minimum(stored[:, 0], stored[:, 1]), np.maximum(stored[:, 0], stored[:, 1])
        n = base.n_vertices
        keys = _edge_keys(base.edges, n)
        skeys = lo * max(n, 1) + hi
        pos = np.searchsorted(keys, skeys)
        pos_c = np.minimum(pos, max(E - 1, 0))
        missing = np.flatnonzero((pos >= E) | (keys[pos_c] != skeys))
        if len(missing):
            i = int(missing[0])
            raise InvalidSurfaceError(
                f"{where}: EdgeVertices pair {i} ({int(stored[i, 0])}, {int(stored[i, 1])}) "
                f"is not an edge of the panels")
        u, first, counts = np.unique(skeys, return_index=True, return_counts=True)
        if (counts > 1).any():
            i = int(np.flatnonzero(skeys == u[counts > 1][0])[1])
            raise InvalidSurfaceError(
                f"{where}: EdgeVertices pair {i} ({int(stored[i, 0])}, {int(stored[i, 1])}) "
                f"is listed twice")
        if letters:
            assignment[pos_c] = np.array(list(letters), dtype="<U1")
        if len(angles):
            fold[pos_c] = angles
    try:
        surface = base.with_edge_data(assignment=assignment, fold_angle=fold)
    except InvalidSurfaceError as exc:
        raise InvalidSurfaceError(f"{where}: {exc}") from None
    if getattr(obj, "SourceFile", ""):
        surface.metadata["source_file"] = obj.SourceFile
    return surface


def read_topology(obj, n_vertices=None):
    """``(faces, pairs, letters)`` of ``obj`` for display: faces as index lists, edges as
    ``(u, v)`` pairs, one letter per pair ("U" for all when the letters do not fit). When the
    data is inconsistent (sizes against indices, an index outside ``n_vertices``, an odd
    ``EdgeVertices``) all three are empty: the object's recompute says what is wrong."""
    sizes = list(getattr(obj, "PanelSizes", []))
    idx = list(getattr(obj, "PanelIndices", []))
    ev = list(getattr(obj, "EdgeVertices", []))
    letters = getattr(obj, "Assignment", "") or ""
    n = len(obj.Vertices) if n_vertices is None else int(n_vertices)
    if (sum(sizes) != len(idx) or len(ev) % 2 or any(s < 0 for s in sizes)
            or not all(0 <= i < n for i in idx) or not all(0 <= i < n for i in ev)):
        return [], [], ""
    faces, k = [], 0
    for s in sizes:
        faces.append(idx[k:k + s])
        k += s
    pairs = [(ev[2 * e], ev[2 * e + 1]) for e in range(len(ev) // 2)]
    if len(letters) != len(pairs):
        letters = "U" * len(pairs)
    return faces, pairs, letters


def is_surface_like(obj):
    """True for an object carrying the surface properties (OrigamiSurface, OrigamiDesign,
    OrigamiFoldState)."""
    if obj is None:
        return False
    try:
        props = set(obj.PropertiesList)
    except Exception:
        return False
    return all(p in props for p in SOURCE_PROPERTIES)


class SourceView:
    """The surface properties of an object, plus the optional ones ``surface_from_object``
    reads (``FoldAngles``, ``SourceFile``) as empty when the object lacks them."""

    def __init__(self, obj):
        props = set(obj.PropertiesList)
        self.Label = obj.Label
        for p in SOURCE_PROPERTIES:
            setattr(self, p, getattr(obj, p))
        self.FoldAngles = list(obj.FoldAngles) if "FoldAngles" in props else []
        self.SourceFile = obj.SourceFile if "SourceFile" in props else ""


def surface_of(source):
    """The validated :class:`~freecad_origami.core.surface.Surface` of a surface-like object
    (in its own coordinates, without its Placement), read by the object's proxy."""
    name = getattr(source, "Label", type(source).__name__)
    if not is_surface_like(source):
        raise InvalidSurfaceError(
            f"'{name}' is not an origami surface (it lacks one of the properties "
            f"{', '.join(SOURCE_PROPERTIES)})")
    read = getattr(getattr(source, "Proxy", None), "surface", None)
    if read is not None:  # an Origami object reads itself (a design: its own checks)
        return read(source)
    props = set(source.PropertiesList)
    view = source if {"SourceFile", "FoldAngles"} <= props else SourceView(source)
    return read_surface(view, f"'{name}'")
