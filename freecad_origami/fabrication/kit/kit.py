"""A laser-cut kit of a surface: parts nested on sheets, creases scored or perforated on
the face they fold towards, hinge gaps for stiff materials, labels and a cut list.

:func:`make_kit` turns a surface into a :class:`Kit`:

* sheet materials that fold (``crease`` "score" or "perforate"): the surface is unfolded
  in one piece when it is a developable disk, else into a net (``fabrication.nets``, glue
  tabs by default); each island of the net is one part. Valleys are scored on the front
  (the face the panel normals point to, which a valley folds towards: the outside of a
  closed polyhedron), mountains on the back. With ``material.double_sided`` the back pass
  is its own file, mirrored (x → W − x) so that the sheet, flipped left to right about its
  vertical centre line, receives it where the front pass put the parts; three registration
  holes symmetric under that flip (two bottom corners, top middle) are cut in the front
  pass and marked on the back pass, so pins through them line the flipped sheet up.
* stiff materials (``crease`` "separate": plywood, MDF, acrylic): every panel is a part,
  its sides pulled back from each crease by the material's hinge gap for the largest fold
  the crease reaches (see :mod:`.materials`), nothing to score; one pass.

Cut outlines are offset by kerf/2 away from the material, so the parts come out at their
nominal size. All lengths are millimetres: the surface's model units times ``scale``
(``fit_sheet=True`` chooses the scale that makes the largest part fill the usable sheet).
Every part carries its panels' ids and, along each hinge or glue edge, the id of the panel
joining it there (:mod:`.labels`).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import FoldRangeError, InvalidSurfaceError, KitScaleError, OrigamiError
from ...results import Result
from ... import tolerances as tol
from .assembly import panel_steps, sheet_steps
from .labels import panel_labels
from .materials import Material, get_material
from .nesting import (fits_sheet, nest, offset_edges, perimeter, polygon_area, transform)
from .perforation import crease_pieces
from .split import tape_marks

__all__ = ["Kit", "KitPart", "KitSheet", "Crease", "make_kit", "parse_sheet",
           "BORDER", "HOLE_RADIUS"]

#: border kept free at the sheet's edges (mm); the registration holes sit in it
BORDER = 8.0
#: registration hole radius (mm), centred BORDER/2 from the sheet's edges
HOLE_RADIUS = 1.5
#: border of a single-sided kit (no holes)
BORDER_SINGLE = 5.0
#: fold assumed for a crease whose target is unknown (a flat-foldable pattern folds flat)
DEFAULT_RHO = 180.0
#: fit to the sheet: refinements, and how far below the sheet the largest part may stay
FIT_ITERATIONS = 4
FIT_SLACK = 0.01
#: labels keep this far (mm) inside their panel's sides
LABEL_PAD = 0.5
#: largest sheet side accepted (mm)
MAX_SHEET = 10000.0


def parse_sheet(text):
    """``"600x400"`` → (600.0, 400.0); raises OrigamiError naming the problem."""
    if isinstance(text, (tuple, list)):
        parts = list(text)
    else:
        parts = str(text).lower().replace("×", "x").split("x")
    try:
        w, h = (float(p) for p in parts)
    except (TypeError, ValueError):
        raise OrigamiError(f"sheet size {text!r}: expected WIDTHxHEIGHT in mm, e.g. "
                           f"600x400") \
            from None
    for v in (w, h):
        if not (math.isfinite(v) and 0 < v <= MAX_SHEET):
            raise OrigamiError(f"sheet size {text!r}: each side must be a number in (0, "
                               f"{MAX_SHEET:g}] mm")
    return w, h


@dataclass
class Crease:
    """A crease of a part on its sheet (mm, front view): ``segment`` (2, 2), its letter
    (``kind`` M/V/U), the fold it is made for (``rho`` degrees), the face it is scored on
    (``side`` "front"/"back") and the scored or cut ``pieces``."""
    segment: np.ndarray
    kind: str
    rho: float
    side: str
    pieces: list


@dataclass
class KitPart:
    index: int
    name: str
    panels: list
    #: nominal outline loops on the sheet (outer counter-clockwise, then holes clockwise)
    loops: list
    #: the loops the laser follows (offset by kerf/2 away from the material)
    cut_loops: list
    creases: list
    labels: list
    panel_polygons: dict
    sheet: int = -1
    #: for separate panels: the face the hinge tape/fabric goes on ("front"/"back")
    hinge_face: str = ""
    #: for separate panels: the gap (mm) of each side of the panel, in corner order
    gaps: list = field(default_factory=list)
    missed_labels: list = field(default_factory=list)
    #: hinges cut to split an island too large for the sheet (:class:`.split.SplitHinge`)
    split_hinges: list = field(default_factory=list)
    #: engraved marks ((4, 2) polylines) where tape joins a split hinge with no glue tab
    tape_marks: list = field(default_factory=list)
    #: which copy of its panels this part is (0, or 1 for a material cut twice)
    copy: int = 0

    @property
    def area(self):
        return float(sum(polygon_area(L) for L in self.loops))

    @property
    def cut_length(self):
        return float(sum(perimeter(L) for L in self.cut_loops))

    def score_length(self, side=None):
        return float(sum(np.hypot(*(p[1] - p[0])) for c in self.creases
                         if side is None or c.side == side for p in c.pieces))


@dataclass
class KitSheet:
    index: int
    width: float
    height: float
    parts: list
    #: registration holes (x, y, r) in front coordinates (empty for one pass)
    holes: list = field(default_factory=list)

    def mirror(self, P):
        """Front coordinates → back-pass coordinates (the sheet flipped left to right)."""
        Q = np.array(P, float, copy=True)
        Q[..., 0] = self.width - Q[..., 0]
        return Q


@dataclass
class Kit(Result):
    material: Material = None
    sheet_size: tuple = (0.0, 0.0)
    scale: float = 1.0
    mode: str = ""
    parts: list = field(default_factory=list)
    sheets: list = field(default_factory=list)
    name: str = ""
    #: the file names written (:func:`freecad_origami.io.kit.write_kit` fills it), and the
    #: sheet files of an earlier, bigger kit in that folder that it removed
    files: list = field(default_factory=list)
    removed: list = field(default_factory=list)
    #: the assembly steps (:mod:`.assembly`), in order
    assembly: list = field(default_factory=list)

    @property
    def double_sided(self):
        return bool(self.material.double_sided and self.material.crease != "separate")

    @property
    def n_copies(self):
        """Copies of each panel the material needs (a sandwich: two); every copy is its own
        part, nested on the sheets, so the lengths below count each once."""
        return 2 if self.material.panel_rule == "tapered" else 1

    @property
    def utilisation(self):
        """Part area over sheet area, all sheets."""
        w, h = self.sheet_size
        return float(sum(p.area for p in self.parts) / (len(self.sheets) * w * h)) \
            if self.sheets else 0.0

    @property
    def cut_length(self):
        holes = sum(2 * math.pi * r for s in self.sheets for (_x, _y, r) in s.holes)
        return float(sum(p.cut_length for p in self.parts) + holes)

    def score_length(self, side=None):
        return float(sum(p.score_length(side) for p in self.parts))

    @property
    def n_pierces(self):
        n = sum(len(p.cut_loops) + sum(len(c.pieces) for c in p.creases) for p in self.parts)
        n += sum(len(s.holes) for s in self.sheets)
        return int(n)

    @property
    def engrave_length(self):
        """Engraving path (mm): the labels' strokes (:mod:`.stroke_font`) and the tape
        marks."""
        marks = sum(perimeter(M, closed=False) for p in self.parts for M in p.tape_marks)
        return float(sum(lab.stroke_length for p in self.parts
                         for lab in p.labels) + marks)

    @property
    def cut_time(self):
        """Estimated laser time in seconds (cut, score, engrave at the material's speeds,
        plus a pierce time per piece started)."""
        m = self.material
        return (self.cut_length / m.cut_speed + self.score_length() / m.score_speed
                + self.engrave_length / m.engrave_speed + self.n_pierces * m.pierce_time)

    def summary(self):
        return {"name": self.name, "material": self.material.name, "mode": self.mode,
                "sheet_mm": list(self.sheet_size), "sheets": len(self.sheets),
                "parts": len(self.parts), "copies_per_part": self.n_copies,
                "panels": sum(len(p.panels) for p in self.parts if p.copy == 0),
                "double_sided": self.double_sided, "scale": self.scale,
                "utilisation": self.utilisation, "cut_length_mm": self.cut_length,
                "score_length_mm": self.score_length(),
                "score_front_mm": self.score_length("front"),
                "score_back_mm": self.score_length("back"),
                "labels": sum(len(p.labels) for p in self.parts),
                "engrave_length_mm": self.engrave_length, "cut_time_s": self.cut_time,
                "assembly_steps": len(self.assembly)}

    def to_dict(self):
        d = super().to_dict()
        d.pop("parts", None)
        d.pop("sheets", None)
        d["material"] = self.material.name
        d.update(self.summary())
        return d


# ------------------------------------------------------------------ parts of a sheet
def _neighbours(surface):
    """{(u, v) undirected: [panels]} of every edge."""
    out = {}
    for f, p in enumerate(surface.panels):
        p = [int(v) for v in p]
        for a, b in zip(p, p[1:] + p[:1]):
            out.setdefault((min(a, b), max(a, b)), []).append(f)
    return out


def _side_neighbours(surface, f, adj):
    p = [int(v) for v in surface.panels[f]]
    out = []
    for a, b in zip(p, p[1:] + p[:1]):
        others = [g for g in adj[(min(a, b), max(a, b))] if g != f]
        out.append(others[0] if others else -1)
    return out


def _flat_parts(surface, use_net, tabs, fits=None, room=None, *, mm_per_unit=1.0):
    """(drawing, panel polygons, panel→part, outline→part, segment→part, n_parts, mode,
    split hinges, the net or None). With ``fits`` (a model-unit outline → fits the sheet), a developable
    piece too large for the sheet becomes a net (unless ``use_net`` is False) and a net's
    islands too large are split along hinges (:mod:`.split`; ``room`` the usable sheet's
    long and short sides in model units)."""
    from ..unfold import NotDevelopableError, unfold
    if use_net is None or not use_net:
        try:
            cp = unfold(surface)
        except NotDevelopableError:
            if use_net is False:
                raise
            cp = None
        if cp is not None:
            dr = cp.drawing()
            if fits is None or use_net is False or fits(dr.outlines[0]):
                polys = [cp.points2d[p] for p in cp.panels]
                return (dr, polys, np.zeros(surface.n_panels, int),
                        np.zeros(len(dr.outlines), int), np.zeros(len(dr.segments), int), 1,
                        "unfold", [], None)
    from ..nets import net
    n = net(surface, tabs=tabs)
    if n.overlaps:
        raise InvalidSurfaceError(f"the net of {surface.name or 'the surface'} overlaps "
                                  f"itself ({len(n.overlaps)} pairs): no kit")
    dr = n.drawing()
    S = len(n.segments)
    seg_part = np.full(len(dr.segments), -1, int)
    if fits is not None and not all(fits(L) for L in n.outlines if polygon_area(L) > 0):
        from .split import split_islands
        sp = split_islands(surface, n, fits, room, mm_per_unit=mm_per_unit)
        seg_part[:S] = sp.segment_piece
        dr = _with_tabs(dr, sp)
        return (dr, list(n.polygons), np.asarray(sp.panel_piece, int),
                np.asarray(sp.outline_piece, int), np.concatenate(
                    [seg_part, np.full(len(dr.segments) - len(seg_part), -1, int)]),
                sp.n_pieces, "net", sp.hinges, n)
    seg_part[:S] = n.panel_island[n.segment_panel]
    return (dr, list(n.polygons), np.asarray(n.panel_island, int),
            np.asarray(n.outline_island, int), seg_part, n.n_islands, "net", [], n)


def _with_tabs(dr, sp):
    """The drawing with the split's outlines (its cut hinges' tab outlines added as T)."""
    from ..unfold import LineDrawing
    extra = [[T[a], T[b]] for T in sp.tabs for a, b in ((1, 2), (2, 3), (3, 0))]
    segs = np.concatenate([dr.segments, np.asarray(extra, float).reshape(-1, 2, 2)])
    kinds = np.concatenate([dr.kinds, np.full(len(extra), "T", dtype="<U1")])
    ang = np.concatenate([dr.fold_angle, np.full(len(extra), np.nan)])
    on = np.concatenate([dr.on_outline, np.ones(len(extra), bool)])
    return LineDrawing(segs, kinds, ang, outlines=[L.copy() for L in sp.outlines],
                       on_outline=on)


def _fold_of(kind, angle, rho):
    if rho is not None:
        return float(rho)
    if np.isfinite(angle) and abs(angle) > 0:
        return abs(float(angle))
    return DEFAULT_RHO


def _sheet_parts(surface, m, k, use_net, tabs, rho, usable=None):
    fits = room = None
    if usable is not None:
        def fits(L):
            Q = np.asarray(L, float) * k
            if m.kerf > 0:
                Q = offset_edges(Q, -0.5 * m.kerf)
            return fits_sheet(Q, *usable)
        room = (max(usable) / k, min(usable) / k)
    dr, polys, p_part, o_part, s_part, n_parts, mode, hinges, net_ = _flat_parts(
        surface, use_net, tabs, fits, room, mm_per_unit=k)
    adj = _neighbours(surface)
    parts = []
    for i in range(n_parts):
        loops = [dr.outlines[j] * k for j in np.flatnonzero(o_part == i)]
        loops.sort(key=lambda L: -polygon_area(L))
        panels = [int(f) for f in np.flatnonzero(p_part == i)]
        creases = []
        for s in np.flatnonzero(s_part == i):
            kind = str(dr.kinds[s])
            if kind not in ("M", "V", "U") or dr.on_outline[s]:
                continue
            creases.append(Crease(dr.segments[s] * k, kind,
                                  _fold_of(kind, dr.fold_angle[s], rho),
                                  "back" if (kind == "M" and m.double_sided) else "front",
                                  []))
        mine = [h for h in hinges if h.panels[0] in panels or h.panels[1] in panels]
        parts.append(KitPart(i, f"{'I' if mode == 'net' else 'S'}{i}", panels, loops, [],
                             creases, [], {f: polys[f] * k for f in panels},
                             split_hinges=mine))
    return parts, mode, adj, net_


def _panel_parts(surface, m, k, rho, frames):
    """One part per panel, its sides pulled back by the hinge gaps."""
    from ..thick import fold_ranges
    from ..unfold import panel_frames
    frames_ = None if frames is None else list(frames)
    ranges = np.degrees(fold_ranges(surface, frames_))          # (E_in, 2) valley, mountain
    fl = surface.foldlines
    E = surface.edges
    rng = {int(e): ranges[i] for i, e in enumerate(fl)}
    letters = np.asarray(surface.assignment).astype(str)
    if rho is not None:
        for e, r in rng.items():
            v = r[0] > r[1] or (r[0] == r[1] and letters[e] == "V")
            rng[e] = np.array([abs(rho), 0.0]) if v else np.array([0.0, abs(rho)])
    F = surface.n_panels
    adj = _neighbours(surface)
    eidx = {(int(a), int(b)): i for i, (a, b) in enumerate(E)}
    local = panel_frames(surface)
    # which side of each panel its material is on: +1 the normal side, -1 the other
    sigma = np.ones(F)
    if m.panel_rule == "offset":
        net_ = np.zeros(F)
        for e, (a, b) in rng.items():
            fs = adj[tuple(E[e])]
            L = surface.edge_lengths[e]
            for f in fs:
                net_[f] += (a - b) * L
        sigma = np.where(net_ > 0, -1.0, 1.0)

    def gaps_for(sig):
        out = []
        total = 0.0
        for f in range(F):
            p = [int(v) for v in surface.panels[f]]
            d = []
            for a, b in zip(p, p[1:] + p[:1]):
                key = (min(a, b), max(a, b))
                e = eidx[key]
                others = [g for g in adj[key] if g != f]
                if not others or e not in rng:
                    d.append(0.0)
                    continue
                g = others[0]
                gap = 0.0
                for direction, r in ((1.0, rng[e][0]), (-1.0, rng[e][1])):
                    if r <= 0:
                        continue
                    where = f"panel {f}, crease {key[0]}–{key[1]}"
                    gap = max(gap, m.hinge_gap(r, sig[f] == direction, sig[g] == direction,
                                               where=where))
                d.append(gap)
                total += gap * surface.edge_lengths[e]
            out.append(d)
        return out, total

    if m.panel_rule == "face":
        best = None
        for s0 in (1.0, -1.0):
            try:
                res = gaps_for(np.full(F, s0))
            except FoldRangeError:
                continue
            if best is None or res[1] < best[1][1]:
                best = (s0, res)
        if best is None:
            gaps_for(np.full(F, 1.0))          # raises the error of the normal side
        sigma = np.full(F, best[0])
        gaps = best[1][0]
    else:
        gaps = gaps_for(sigma)[0]
    parts = []
    for f in range(F):
        P = local[f] * k
        Q = offset_edges(P, gaps[f])
        a0 = polygon_area(P)
        ok = polygon_area(Q) > tol.KIT_FIT_ABS * abs(a0) and all(
            float(np.dot(np.roll(Q, -1, axis=0)[i] - Q[i], np.roll(P, -1, axis=0)[i] - P[i])) > 0
            for i in range(len(P))) if len(Q) == len(P) else polygon_area(Q) > 0
        if not ok:
            problem = (f"panel {f}: hinge gaps of up to {max(gaps[f]):.3g} mm per side leave "
                       f"nothing of it ({m.label}, {m.thickness:g} mm)")
            raise FoldRangeError(f"{problem}: fold less far or make the panels larger",
                                 max_fold_degrees=None, problem=problem)
        face = "" if m.panel_rule == "tapered" else ("back" if sigma[f] > 0 else "front")
        parts.append(KitPart(f, f"P{f}", [f], [Q], [], [], [], {f: Q}, hinge_face=face,
                             gaps=list(map(float, gaps[f]))))
    return parts, "panels", adj, None


def _clean(L):
    """A cut loop without consecutive points closer than the laser resolves."""
    keep = [L[0]]
    for q in L[1:]:
        if math.hypot(*(q - keep[-1])) > tol.KIT_RESOLUTION:
            keep.append(q)
    while len(keep) > 3 and math.hypot(*(keep[-1] - keep[0])) <= tol.KIT_RESOLUTION:
        keep.pop()
    return np.asarray(keep)


def _part_size(parts, kerf):
    """Per part: (long, short) side of the min-area box of its outer loop as cut."""
    from .nesting import min_area_angle
    out = []
    for p in parts:
        L = offset_edges(p.loops[0], -0.5 * kerf) if kerf > 0 else p.loops[0]
        Q = transform(L, min_area_angle(L), (0, 0))
        out.append(sorted(np.ptp(Q, axis=0))[::-1])
    return out


def _copies(parts, n):
    """Each part ``n`` times (names P3a, P3b, …), indexed in order."""
    if n == 1:
        return parts
    out = []
    for p in parts:
        base = p.name
        for c in range(n):
            q = p if c == 0 else copy.deepcopy(p)
            q.name, q.copy, q.index = f"{base}{'abcdefgh'[c]}", c, len(out)
            out.append(q)
    return out


def _tab_height(T):
    """Height of a glue tab ((4, 2): base end, base start, top corners) over its base."""
    a, b, c = T[1], T[0], T[2]
    d = b - a
    return abs(float(d[0] * (c - a)[1] - d[1] * (c - a)[0])) / max(float(np.hypot(*d)),
                                                                     tol.KIT_LENGTH_ABS)


def _low_tabs(net_, m, k):
    """A warning when glue tabs of the net are lower than the material's ``min_feature``
    at ``k`` mm per model unit (a net lowers a tab that has no room; such a joint is better
    taped), else None."""
    if net_ is None or not net_.tabs or m.crease == "separate":
        return None
    low = sorted((_tab_height(t.polygon) * k, t.panel) for t in net_.tabs)
    bad = [(h, f) for h, f in low if h < m.min_feature]
    if not bad:
        return None
    return (f"{len(bad)} glue tab(s) lower than the {m.min_feature:g} mm minimum feature of "
            f"{m.name} (the lowest {bad[0][0]:.2g} mm, on panel {bad[0][1]}): tape those joints "
            f"or make the kit larger")


def _check_min_side(surface, m, k, fitted, sheet, border):
    """Refuse (:class:`KitScaleError`) a folding material's kit at ``k`` mm per model unit
    whose shortest panel side is below :meth:`Material.min_side`; ``fitted``: the scale was
    chosen to fill the usable sheet, so a proportionally larger sheet is the remedy."""
    if m.crease == "separate" or not len(surface.edge_lengths):
        return
    e = int(np.argmin(surface.edge_lengths))
    short = float(surface.edge_lengths[e]) * k
    need = m.min_side()
    u, v = (int(x) for x in surface.edges[e])
    term = (f"the larger of minimum feature {m.min_feature:g} and perforation cut "
            f"{m.perforation(0.0)[0]:g} mm" if m.crease == "perforate" else
            f"minimum feature {m.min_feature:g} mm")
    problem = (f"the shortest panel side (edge {u}–{v}) would be {short:.3g} mm, below the "
               f"{need:.3g} mm {m.name} can cut and fold (2 × corner clearance "
               f"{m.clearance(0.0):g} + {term}; kerf {m.kerf:g} mm)")
    factor = need / short
    if factor <= 1.0:
        return
    min_sheet = None
    hint = f"a scale {factor:.3g}× larger (at least {k * factor:.4g} mm per model unit)"
    if fitted:
        W, H = sheet
        min_sheet = (math.ceil((W - 2 * border) * factor + 2 * border),
                     math.ceil((H - 2 * border) * factor + 2 * border))
        hint = f"a sheet of about {min_sheet[0]} × {min_sheet[1]} mm or more, or " + hint
    raise KitScaleError(f"{problem}: {hint} makes it buildable", problem=problem,
                        factor=factor, min_scale=k * factor, min_sheet=min_sheet)


# ------------------------------------------------------------------------ make_kit
def make_kit(surface, material="cardstock", sheet=(600.0, 400.0), *, scale=1.0,
             fit_sheet=False, net=None, tabs=True, rho=None, frames=None,
             materials_file=None, name=None):
    """A :class:`Kit` of ``surface`` in ``material`` on sheets ``sheet`` = (W, H) mm.

    Parameters
    ----------
    scale : float
        Millimetres per model unit.
    fit_sheet : bool
        Ignore ``scale`` and choose the one that makes the largest part fill the usable
        sheet (its border and the part spacing left free).
    net : bool or None
        Sheet materials: True a net, False one piece (the surface must develop), None one
        piece when it develops, else a net.
    tabs : bool
        Glue tabs on a net's cut edges.
    rho : float, optional
        The fold (degrees) every crease is made for; default: each crease's target fold
        angle, else its current dihedral (else 180°); for separate panels the fold range
        over ``frames`` (a motion) when given.
    """
    m = get_material(material, materials_file)
    W, H = parse_sheet(sheet)
    if rho is not None and not (math.isfinite(rho) and 0 < abs(rho) <= 180):
        raise OrigamiError(f"rho must be in (0, 180] degrees, got {rho}")
    if not (math.isfinite(scale) and scale > 0):
        raise OrigamiError(f"scale must be a positive number, got {scale}")
    double = m.double_sided and m.crease != "separate"
    border = BORDER if double else BORDER_SINGLE
    Wu, Hu = W - 2 * border, H - 2 * border
    if not (Wu > 0 and Hu > 0):
        raise OrigamiError(f"sheet {W:g} × {H:g} mm leaves no room inside its {border:g} mm "
                           f"border")

    if not fit_sheet:
        _check_min_side(surface, m, float(scale), False, (W, H), border)

    def build(k, usable=(Wu, Hu)):
        if m.crease == "separate":
            return _panel_parts(surface, m, k, rho, frames)
        return _sheet_parts(surface, m, k, net, tabs, rho, usable)

    if fit_sheet:
        if m.crease == "separate":      # the panels without gaps (which do not scale)
            from ..unfold import panel_frames
            parts = [KitPart(f, "", [f], [P], [], [], [], {})
                     for f, P in enumerate(panel_frames(surface))]
        else:
            parts = build(1.0, None)[0]
        room_l, room_s = max(Wu, Hu), min(Wu, Hu)
        over = max(max(L / room_l, s / room_s) for L, s in _part_size(parts, 0.0))
        scale = 1.0 / over
        # refine with the kerf (and, for separate panels, the fixed hinge gaps) at that size
        # (unsplit: the scale is chosen so the largest part fits whole)
        for _ in range(FIT_ITERATIONS):
            parts, mode, adj, net_ = build(scale, None)
            over = max(max(L / room_l, s / room_s) for L, s in _part_size(parts, m.kerf))
            if 1.0 - FIT_SLACK <= over <= 1.0:
                break
            scale /= over * (1 + tol.KIT_FIT_ABS)
        if over > 1.0:
            scale /= over * (1 + tol.KIT_FIT_ABS)
            parts, mode, adj, net_ = build(scale)
        _check_min_side(surface, m, float(scale), True, (W, H), border)
    else:
        parts, mode, adj, net_ = build(float(scale))
    parts = _copies(parts, 2 if m.panel_rule == "tapered" else 1)

    def nested(parts):
        # kerf: the laser's path runs kerf/2 outside the material
        for p in parts:
            p.cut_loops = [_clean(offset_edges(L, -0.5 * m.kerf)) if m.kerf > 0 else L.copy()
                           for L in p.loops]
        # nesting on the cut loops (the kerf included), with the material's spacing
        return nest([p.cut_loops[0] for p in parts], W, H, margin=border, spacing=m.spacing,
                    names=[p.name for p in parts])
    places, n_sheets = nested(parts)
    if any(p.split_hinges for p in parts):
        # pieces just under a sheet each fill one sheet badly: also split to half and
        # quarter sheets (two or four pieces a sheet) and keep the fewest sheets
        sp = m.spacing
        for target in (((Wu - sp) / 2, Hu), ((Wu - sp) / 2, (Hu - sp) / 2)):
            try:
                alt = build(float(scale), target)
            except OrigamiError:            # a panel larger than that target
                continue
            alt_places, alt_n = nested(alt[0])
            if alt_n < n_sheets:
                (parts, mode, adj, net_), places, n_sheets = alt, alt_places, alt_n
    warnings = [w for w in [_low_tabs(net_, m, float(scale))] if w]
    cut = [h for p in parts for h in p.split_hinges]
    if cut:
        uniq = {h.edge: h for h in cut}.values()
        n_tab = sum(1 for h in uniq if h.join == "tab")
        warnings.append(f"the net is larger than the {W:g} × {H:g} mm sheet: split along "
                        f"{len(uniq)} hinge(s) into {len(parts)} part(s); {n_tab} of them get a "
                        f"glue tab, {len(uniq) - n_tab} are to be taped (labels name the panel "
                        f"that joins each side)")
    sheets = [KitSheet(i, W, H, []) for i in range(n_sheets)]
    for p, pl in zip(parts, places):
        def move(P, pl=pl):
            return transform(P, pl.angle, pl.offset)
        p.sheet = pl.sheet
        sheets[pl.sheet].parts.append(p.index)
        p.loops = [move(L) for L in p.loops]
        p.cut_loops = [move(L) for L in p.cut_loops]
        p.panel_polygons = {f: move(P) for f, P in p.panel_polygons.items()}
        for c in p.creases:
            c.segment = move(c.segment)
            c.pieces = crease_pieces(c.segment[0], c.segment[1], c.rho, m)
    # labels
    for p in parts:
        for f, P in p.panel_polygons.items():
            labs, missed = panel_labels(P, f, _side_neighbours(surface, f, adj), m.label_height,
                                        pad=LABEL_PAD,
                                        part=p.index)
            p.labels.extend(labs)
            p.missed_labels.extend(missed)
        for h in p.split_hinges:
            if h.join != "tape":
                continue
            u, v = (int(x) for x in surface.edges[h.edge])
            for f in h.panels:
                if f in p.panel_polygons:
                    ids = [int(w) for w in surface.panels[f]]
                    P = p.panel_polygons[f]
                    p.tape_marks.extend(tape_marks(P, P[ids.index(u)], P[ids.index(v)]))
        if p.missed_labels:
            warnings.append(f"part {p.name}: {len(p.missed_labels)} label(s) too small to "
                            f"engrave (e.g. {p.missed_labels[0]})")
    if double:
        r = HOLE_RADIUS
        for s in sheets:
            s.holes = [(border / 2, border / 2, r), (W - border / 2, border / 2, r),
                       (W / 2, H - border / 2, r)]
    if m.crease == "separate":
        steps = panel_steps(surface, parts, m, adj)
    else:
        steps = sheet_steps(surface, net_, cut, adj, double)
    kit = Kit(success=True, message=f"{len(parts)} part(s) on {n_sheets} sheet(s) of "
              f"{W:g} × {H:g} mm", warnings=warnings, material=m, sheet_size=(W, H),
              scale=float(scale), mode=mode, parts=parts, sheets=sheets,
              name=name or getattr(surface, "name", "") or "kit", assembly=steps)
    return kit
