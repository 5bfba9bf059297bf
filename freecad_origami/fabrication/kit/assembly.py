"""Assembly steps of a kit: which part joins which, in an order that grows the model from
one panel, named by the labels the parts carry (each panel's id in its middle, the id of
the joining panel along each side, :mod:`.labels`).

* A net (sheet materials): its parts fold along their scored creases; then every edge the
  net cut (the edges outside its spanning tree, :mod:`..nets`, and the hinges cut to split
  a part too large for the sheet, :mod:`.split`) is joined once — by its glue tab (on the
  tab's panel, glued under the other panel) or, without one, by tape. Order: each panel's
  rank is its place in the net's tree walk (islands in order, each panel after its
  parent); a join is made once both its panels are placed, so the steps are sorted on the
  larger rank of their two panels (then the edge), and a join closes the model around the
  panels placed so far.
* A developable piece in one part: fold it; nothing to join.
* Separate panels (stiff materials): every crease is a hinge. Panels are laid in a
  breadth-first walk from panel 0 over the creases, each hinged to the panel it was
  reached from; the creases outside that tree follow (sorted the same way). The face the
  hinge goes on is each part's ``hinge_face``; a sandwich material (two copies of each
  panel) lays the first copies on the fabric and glues the second copies on top.

Every step is a dict: ``step`` (from 1), ``action`` ("fold", "glue", "tape", "hinge",
"laminate"), ``panels`` [a, b] (a carries the tab, or is the one placed), ``edge`` [u, v]
(surface vertex ids) and ``text``.
"""
from __future__ import annotations

from collections import deque

__all__ = ["sheet_steps", "panel_steps"]


def _edge_key(surface, e):
    u, v = (int(x) for x in surface.edges[e])
    return (min(u, v), max(u, v))


def _finish(steps):
    for i, s in enumerate(steps):
        s["step"] = i + 1
    return steps


def sheet_steps(surface, net, split_hinges, adj, double_sided):
    """The steps of a sheet-material kit: ``net`` (:class:`..nets.Net`, None for one
    developable piece), the kit's :class:`.split.SplitHinge` list, ``adj`` {(u, v):
    [panels]}."""
    fold = ("fold every crease: valleys towards the front (the face scored in the first "
            "pass), mountains away from it" if double_sided else
            "fold every crease along its score or perforation")
    steps = [{"action": "fold", "panels": [], "edge": [], "text": fold}]
    if net is None:
        return _finish(steps)
    order = [int(f) for isl in net.islands for f in isl]
    rank = {f: i for i, f in enumerate(order)}
    joined = {int(net.parent_edge[f]) for f in range(surface.n_panels) if net.parent[f] >= 0}
    joined |= {int(e) for e in (net.rejoined if net.rejoined is not None else [])}
    tab_of = {int(net.segment_edge[t.segment]): int(t.panel) for t in net.tabs}
    edge_of = {_edge_key(surface, e): e for e in range(len(surface.edges))}
    joins = {}                                   # edge → its tab's panel, or −1: tape
    for key, fs in adj.items():
        e = edge_of[key]
        if len(fs) == 2 and e not in joined:
            joins[e] = tab_of.get(e, -1)
    for h in split_hinges:                       # a tree hinge the split cut
        joins[int(h.edge)] = int(h.tab_panel) if h.join == "tab" else -1
    rows = []
    for e, tab in joins.items():
        key = _edge_key(surface, e)
        f, g = adj[key]
        a, b = (tab, g if tab == f else f) if tab >= 0 else (f, g)
        rows.append((max(rank[f], rank[g]), key, a, b, tab >= 0))
    rows.sort()
    for _r, key, a, b, glued in rows:
        if glued:
            text = (f"glue the tab of panel {a} (its side labelled {b}) under panel {b}'s "
                    f"side labelled {a}")
        else:
            text = f"tape panel {a}'s side labelled {b} to panel {b}'s side labelled {a}"
        steps.append({"action": "glue" if glued else "tape", "panels": [a, b],
                      "edge": list(key), "text": text})
    return _finish(steps)


def panel_steps(surface, parts, material, adj):
    """The steps of a separate-panel kit (``parts`` one per panel or two with copies)."""
    creases = {}
    for key, fs in adj.items():
        if len(fs) == 2:
            creases[key] = (int(fs[0]), int(fs[1]))
    nbrs = {}
    for key, (f, g) in creases.items():
        nbrs.setdefault(f, []).append((g, key))
        nbrs.setdefault(g, []).append((f, key))
    face = {}
    for p in parts:
        face.setdefault(p.panels[0], p.hinge_face)
    rank, tree = {}, []
    for start in range(surface.n_panels):         # every component, from its lowest panel
        if start in rank:
            continue
        rank[start] = len(rank)
        todo = deque([start])
        while todo:
            f = todo.popleft()
            for g, key in sorted(nbrs.get(f, [])):
                if g not in rank:
                    rank[g] = len(rank)
                    tree.append((f, g, key))
                    todo.append(g)
    in_tree = {key for _f, _g, key in tree}
    rest = sorted((max(rank[f], rank[g]), key, f, g) for key, (f, g) in creases.items()
                  if key not in in_tree)
    sandwich = material.panel_rule == "tapered"
    steps = []
    if sandwich:
        steps.append({"action": "laminate", "panels": [], "edge": [],
                      "text": "lay the first copies on the fabric, labels down, as on the "
                              "sheets, a hinge gap apart"})
    for f, g, key in tree + [(f, g, key) for _r, key, f, g in rest]:
        if sandwich:
            where = "the fabric between the copies"
        elif face.get(f) == face.get(g):
            where = f"hinge on the {face.get(f)} face of both"
        else:
            where = f"hinge on the {face.get(f)} face of {f} and the {face.get(g)} face of {g}"
        steps.append({"action": "hinge", "panels": [g, f], "edge": list(key),
                      "text": f"hinge panel {g}'s side labelled {f} to panel {f}'s side "
                              f"labelled {g} (crease {key[0]}–{key[1]}): {where}"})
    if sandwich:
        steps.append({"action": "laminate", "panels": [], "edge": [],
                      "text": "glue the second copy of every panel on top of its first copy, "
                              "labels up, the fabric between"})
    return _finish(steps)

