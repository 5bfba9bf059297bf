"""Pictures of surfaces and motions, headless (matplotlib's Agg backend; Pillow for GIFs).

* :func:`render_surface` — a PNG of a surface in 3D with its creases coloured by letter
  (mountain red, valley blue, boundary dark, flat/unassigned grey), shaded panels, equal axis
  scales and a legend; with ``reciprocal=`` the reciprocal figure (Tachi, Theorem 1: one node
  per panel, one segment per foldline) is drawn beside it.
* :func:`render_file` — the same for a FOLD/OBJ/SVG file; a FOLD file's frame titled
  "reciprocal figure" (as the ``design`` command writes it) is drawn beside the surface.
* :func:`render_sheet` — several surfaces in one PNG, a grid of panels, each with its own
  title and view (the flat crease pattern seen from above beside the folded state, say).
* :func:`motion_gif` — an animated GIF of folding frames, every frame in the same box.

Outputs are written through :func:`~freecad_origami.io.atomic.atomic_path`, so a command's
pictures appear together with its other outputs or not at all.
"""
from __future__ import annotations

import io as _bytes_io

import numpy as np

from ..errors import FileFormatError, OrigamiError
from .atomic import atomic_path

__all__ = ["render_surface", "render_file", "render_sheet", "motion_gif", "reciprocal_of_file",
           "LETTER_STYLE", "TOP_VIEW"]

#: letter → (colour, line width, legend label)
LETTER_STYLE = {
    "M": ("#d62728", 1.6, "mountain"),
    "V": ("#1f5fbf", 1.6, "valley"),
    "B": ("#222222", 1.0, "boundary"),
    "F": ("#9a9a9a", 0.8, "flat"),
    "U": ("#9a9a9a", 0.8, "unassigned"),
    "C": ("#2ca02c", 1.2, "cut"),
    "J": ("#8c564b", 1.2, "join"),
}
#: panel colour (paper) and how much of it the lighting may darken
_PAPER = np.array([0.94, 0.91, 0.83])
_SHADE = 0.55
#: the view from straight above (+z), x to the right: a flat crease pattern as drawn
TOP_VIEW = (90.0, -90.0)
#: the light, in the camera's frame (towards the eye, up, right): from the upper left, so
#: that panels tilted towards or away from it differ in shade and the relief reads
_LIGHT = (0.75, 0.55, -0.4)
#: render_sheet draws creases thinner on sheets of more panels than this (by the square root
#: of the ratio, down to _THIN_MIN of their width)
_DENSE_PANELS = 60
_THIN_MIN = 0.5
#: fraction of the drawing's size added around it
_MARGIN = 0.04
_DPI = 100
#: a fit's target surface: a pale translucent blue, so the sheet stays the subject
_TARGET_FACE = (0.55, 0.70, 0.90, 0.22)
_TARGET_EDGE = (0.45, 0.60, 0.80, 0.35)
#: colours of the palette images (PNG with Pillow, GIF frames)
_COLOURS = 128


def _pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise OrigamiError("pictures need matplotlib: pip install 'freecad-origami[render]' "
                           "(or pip install matplotlib pillow)") from None
    return plt


class _Camera:
    """Orthographic view from elevation/azimuth (degrees, as matplotlib's 3D axes): screen
    coordinates and depth (larger = nearer the eye)."""

    def __init__(self, elev, azim):
        e, a = np.radians(elev), np.radians(azim)
        self.eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        self.right = np.array([-np.sin(a), np.cos(a), 0.0])
        self.up = np.cross(self.eye, self.right)
        light = _LIGHT[0] * self.eye + _LIGHT[1] * self.up + _LIGHT[2] * self.right
        self.light = light / np.linalg.norm(light)

    def project(self, X):
        X = np.asarray(X, float)
        return np.column_stack([X @ self.right, X @ self.up])

    def depth(self, X):
        return np.asarray(X, float) @ self.eye


def _default_view(surface):
    """From above at an angle for sheets, nearly from the side for tall shapes."""
    X = surface.vertices
    ext = X.max(axis=0) - X.min(axis=0)
    tall = ext[2] > 0.5 * max(ext[0], ext[1]) or surface.kind != "disk"
    return (20.0, -62.0) if tall else (40.0, -58.0)


def _limits(ax, P2, title):
    lo, hi = P2.min(axis=0), P2.max(axis=0)
    pad = _MARGIN * float((hi - lo).max() or 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")                    # one scale for both screen axes
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=11)


def _draw_surface(ax, surface, cam, X=None, line_scale=1.0):
    """Painter's algorithm: panels far to near, each followed by its own edges, so a crease
    is hidden exactly where a nearer panel covers it (``line_scale`` multiplies the crease
    widths). Returns the letters drawn."""
    from matplotlib.collections import LineCollection, PolyCollection
    X = surface.vertices if X is None else np.asarray(X, float)
    s = surface if X is surface.vertices else surface.with_vertices(X)
    P2 = cam.project(X)
    n = s.panel_normals
    lit = np.abs(n @ cam.light)               # both sides of the paper lit alike
    colours = np.clip(_PAPER[None, :] * (1.0 - _SHADE + _SHADE * lit[:, None]), 0, 1)
    depth = cam.depth(s.panel_centroids)
    letters = np.asarray(surface.assignment)
    style = [LETTER_STYLE.get(str(c), LETTER_STYLE["U"]) for c in letters]
    he_edge = s.halfedge_edge
    off = s.panel_offsets
    # panel k of the far-to-near order at z-order 2k, its edges at 2k + 1
    for k, f in enumerate(np.argsort(depth)):
        ax.add_collection(PolyCollection([P2[np.asarray(surface.panels[f])]],
                                         facecolors=[colours[f]], edgecolors="none",
                                         zorder=2 * k))
        es = he_edge[off[f]:off[f + 1]]
        ax.add_collection(LineCollection(P2[surface.edges[es]],
                                         colors=[style[e][0] for e in es],
                                         linewidths=[line_scale * style[e][1] for e in es],
                                         zorder=2 * k + 1, capstyle="round"))
    return [c for c in LETTER_STYLE if (letters == c).any()], P2


def _legend(fig, letters):
    from matplotlib.lines import Line2D
    seen, handles = set(), []
    for letter in letters:
        colour, width, label = LETTER_STYLE[letter]
        if label in seen:
            continue
        seen.add(label)
        handles.append(Line2D([0], [0], color=colour, lw=2.2, label=label))
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
                   fontsize=10)


def _draw_reciprocal(ax, nodes, edges, cam):
    from matplotlib.collections import LineCollection
    P2 = cam.project(nodes)
    if len(edges):
        ax.add_collection(LineCollection(P2[np.asarray(edges)], colors="#444444",
                                         linewidths=0.9))
    ax.scatter(P2[:, 0], P2[:, 1], s=7, c="#111111", zorder=3)
    return P2


def _image(fig):
    """The figure as a palette image (Pillow), or None without Pillow."""
    try:
        from PIL import Image
    except ImportError:
        return None
    buf = _bytes_io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    buf.seek(0)
    return Image.open(buf).convert("RGB").quantize(colors=_COLOURS)


def _save(fig, path):
    """Write the figure as PNG (a palette PNG, a third of the size, with Pillow)."""
    plt = _pyplot()
    try:
        img = _image(fig)
        with atomic_path(path) as tmp:
            if img is None:
                fig.savefig(tmp, format="png", dpi=_DPI)
            else:
                with open(tmp, "wb") as fh:
                    img.save(fh, format="PNG", optimize=True)
    finally:
        plt.close(fig)


def _draw_target(ax, target, cam):
    """The target surface of a fit, ``(vertices (n, 3), triangles (m, 3))``, drawn faintly
    beneath everything (the sheet covers it where it is in front). Returns its 2D points."""
    from matplotlib.collections import PolyCollection
    V, T = (np.asarray(a) for a in target)
    P2 = cam.project(np.asarray(V, float))
    ax.add_collection(PolyCollection(P2[np.asarray(T, int)], facecolors=_TARGET_FACE,
                                     edgecolors=_TARGET_EDGE, linewidths=0.3, zorder=-1))
    return P2


def render_surface(surface, path, *, reciprocal=None, title=None, view=None,
                   size=(7.0, 5.5), target=None):
    """Write a PNG of ``surface`` to ``path``.

    ``reciprocal``: ``(nodes (F, 3), edges (k, 2))`` of its reciprocal figure, drawn in a
    second panel. ``view``: ``(elevation, azimuth)`` in degrees (default: from above at an
    angle for sheets, from the side for tall shapes). ``size``: inches of the surface panel
    (the figure is twice as wide with a reciprocal figure). ``target``: ``(vertices,
    triangles)`` of a surface the design was fitted to, drawn faintly behind it.
    """
    plt = _pyplot()
    cam = _Camera(*(view or _default_view(surface)))
    cols = 2 if reciprocal is not None else 1
    fig = plt.figure(figsize=(size[0] * cols, size[1]))
    ax = fig.add_subplot(1, cols, 1)
    letters, P2 = _draw_surface(ax, surface, cam)
    if target is not None:
        P2 = np.vstack([P2, _draw_target(ax, target, cam)])
    _limits(ax, P2, title if title is not None else (surface.name or None))
    if reciprocal is not None:
        nodes, edges = reciprocal
        ax2 = fig.add_subplot(1, 2, 2)
        _limits(ax2, _draw_reciprocal(ax2, nodes, edges, cam), "reciprocal figure")
    _legend(fig, letters)
    fig.subplots_adjust(left=0.02, right=0.98, top=0.93, bottom=0.08, wspace=0.05)
    _save(fig, path)
    return path


def render_sheet(items, path, *, columns=2, title=None, size=(3.6, 3.2)):
    """Write a PNG of several surfaces to ``path``: ``items`` is a list of ``(surface,
    title, view)`` (view ``(elevation, azimuth)`` or None for the default; a None surface
    leaves its panel empty with its title written in the middle), drawn row by row,
    ``columns`` to a row, each panel ``size`` inches; ``title`` above them all; one legend
    for every letter drawn."""
    plt = _pyplot()
    items = list(items)
    if not items:
        raise OrigamiError("render_sheet: nothing to draw")
    rows = -(-len(items) // columns)
    fig = plt.figure(figsize=(size[0] * columns, size[1] * rows + (0.4 if title else 0.0)))
    seen = []
    for k, (surface, label, view) in enumerate(items):
        ax = fig.add_subplot(rows, columns, k + 1)
        if surface is None:
            ax.set_axis_off()
            ax.text(0.5, 0.5, label, ha="center", va="center", fontsize=9, color="#555555",
                    transform=ax.transAxes)
            continue
        cam = _Camera(*(view or _default_view(surface)))
        # thinner creases on a dense sheet, so that the shading of its panels shows
        thin = min(1.0, max(_THIN_MIN, float(np.sqrt(_DENSE_PANELS / surface.n_panels))))
        letters, P2 = _draw_surface(ax, surface, cam, line_scale=thin)
        _limits(ax, P2, label)
        ax.title.set_fontsize(9)
        seen += [c for c in letters if c not in seen]
    if title:
        fig.suptitle(title, fontsize=12)
    _legend(fig, seen)
    top = 1.0 - (0.5 if title else 0.15) / (size[1] * rows + (0.4 if title else 0.0))
    fig.subplots_adjust(left=0.01, right=0.99, top=top, bottom=0.35 / (size[1] * rows),
                        wspace=0.04, hspace=0.12)
    _save(fig, path)
    return path


def reciprocal_of_file(path):
    """``(nodes, edges)`` of the frame titled "reciprocal figure" of a FOLD file, or None."""
    from .fold import fold_frames
    if not str(path).lower().endswith(".fold"):
        return None
    for k, fr in enumerate(fold_frames(path)):
        if fr.get("frame_title") != "reciprocal figure":
            continue
        where = f"{path}: frame {k} (reciprocal figure)"
        try:
            nodes = np.asarray(fr.get("vertices_coords"), dtype=float)
            edges = np.asarray(fr.get("edges_vertices", []), dtype=np.int64).reshape(-1, 2)
        except (TypeError, ValueError):
            raise FileFormatError(f"{where}: vertices_coords / edges_vertices are not "
                                  "numbers") from None
        if nodes.ndim != 2 or nodes.shape[1] not in (2, 3) or not np.isfinite(nodes).all():
            raise FileFormatError(f"{where}: vertices_coords must be finite 2D or 3D points")
        if nodes.shape[1] == 2:
            nodes = np.column_stack([nodes, np.zeros(len(nodes))])
        if len(edges) and (edges.min() < 0 or edges.max() >= len(nodes)):
            raise FileFormatError(f"{where}: edges_vertices refer to missing vertices")
        return nodes, edges
    return None


def render_file(path, out, *, frame=None, title=None, view=None, target=None):
    """Render the surface of a FOLD/OBJ/SVG file (with its reciprocal figure when the FOLD
    file has one) to the PNG ``out``; ``target``: ``(vertices, triangles)`` drawn faintly
    behind it (:func:`render_surface`)."""
    from . import read
    surface = read(path, frame=frame)
    rec = reciprocal_of_file(path)
    return render_surface(surface, out, reciprocal=rec, title=title, view=view, target=target)


def motion_gif(surface, frames, path, *, title=None, view=None, seconds=3.0,
               size=(6.0, 4.8), angles=None):
    """Write an animated GIF of ``frames`` (vertex arrays of ``surface``'s topology) to
    ``path``: every frame in the box of all of them, played forth and back over ``seconds``.
    ``angles`` (one per frame, degrees) are printed in the corner."""
    plt = _pyplot()
    try:
        import PIL.Image  # noqa: F401  (the frames are Pillow images)
    except ImportError:
        raise OrigamiError("GIFs need Pillow: pip install 'freecad-origami[render]'") from None
    # each frame about its own centroid: the pinned panel would let the model drift
    frames = [np.asarray(X, float) - np.asarray(X, float).mean(axis=0) for X in frames]
    if not frames:
        raise OrigamiError("motion_gif: no frames")
    cam = _Camera(*(view or _default_view(surface.with_vertices(frames[-1]))))
    every = cam.project(np.vstack(frames))
    images = []
    for i, X in enumerate(frames):
        fig = plt.figure(figsize=size)
        ax = fig.add_subplot(1, 1, 1)
        letters, _ = _draw_surface(ax, surface, cam, X)
        _limits(ax, every, title if title is not None else surface.name)
        if angles is not None:
            fig.text(0.02, 0.95, f"driver {float(angles[i]):+.0f}°", fontsize=10)
        _legend(fig, letters)
        fig.subplots_adjust(left=0.02, right=0.98, top=0.92, bottom=0.08)
        images.append(_image(fig))
        plt.close(fig)
    seq = images + images[-2:0:-1] if len(images) > 2 else images
    ms = max(20, int(1000.0 * seconds / max(1, len(seq))))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            seq[0].save(fh, format="GIF", save_all=True, append_images=seq[1:], duration=ms,
                        loop=0, optimize=False)
    return path
