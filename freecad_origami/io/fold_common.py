"""The vocabulary shared by the FOLD reader (:mod:`.fold`) and writer (:mod:`.fold_write`):
key names, limits, the nesting guard and the digests that recognise an unchanged topology."""
from __future__ import annotations

import math

import numpy as np

from ..errors import FileFormatError
from .. import tolerances as tol

#: the one namespace prefix of this project's custom FOLD keys
PREFIX = "origami:"
#: FOLD ``frame_unit`` values
UNITS = ("unit", "in", "pt", "m", "cm", "mm", "um", "nm")
#: ``metadata`` key of the round-trip bookkeeping
LAYOUT_KEY = "fold_layout"
#: keys whose content the Surface holds
HELD_KEYS = frozenset({"vertices_coords", "faces_vertices", "edges_vertices",
                       "edges_assignment", "edges_foldAngle", "edges_foldAngles"})
#: derived topology keys: recomputed by the writer when the file had them
DERIVED_KEYS = ("vertices_vertices", "vertices_edges", "vertices_faces",
                "edges_faces", "faces_edges", "faces_faces")
_LINK_KEYS = ("frame_parent", "frame_inherit")
_STRING_LISTS = ("file_classes", "frame_classes", "frame_attributes")
#: largest |fold angle| accepted (degrees), a little slack for rounding
_MAX_ANGLE = 180.0 + tol.FOLD_ANGLE_SLACK_DEG
#: deepest nesting of arrays and objects read or written (a FOLD file needs 5 levels)
MAX_NESTING = 100


def _check_nesting(data, label):
    """FileFormatError naming the top-level key whose value nests arrays/objects deeper
    than :data:`MAX_NESTING` levels, or (outside the keys the Surface holds, which have
    their own checks) holds an infinite number, which no JSON writer can write back.
    Checked without recursion."""
    for key, value in data.items():
        todo = [(value, 2, key in HELD_KEYS)]
        while todo:
            x, depth, held = todo.pop()
            if isinstance(x, dict):
                if depth > MAX_NESTING:
                    break
                todo.extend((v, depth + 1, held or k in HELD_KEYS) for k, v in x.items())
            elif isinstance(x, (list, tuple)):
                if depth > MAX_NESTING:
                    break
                todo.extend((v, depth + 1, held) for v in x
                            if isinstance(v, (dict, list, tuple, float)))
            elif not held and isinstance(x, float) and math.isinf(x):
                raise FileFormatError(f"{label}: key {str(key)!r} holds a number that is not "
                                      f"finite ({x!r}); JSON cannot hold it")
        else:
            continue
        raise FileFormatError(f"{label}: key {str(key)!r} nests arrays or objects more than "
                              f"{MAX_NESTING} levels deep")


def _is_int(x):
    if isinstance(x, bool):
        return False
    if isinstance(x, int):
        return True
    return isinstance(x, float) and math.isfinite(x) and x.is_integer()


def _is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _digest(arrays):
    import hashlib
    h = hashlib.sha1()
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=np.int64)
        h.update(np.int64(len(a)).tobytes())
        h.update(a.tobytes())
    return h.hexdigest()


def _edge_digest(surface):
    return _digest([surface.edges.ravel()])


def _panel_digest(surface):
    return _digest(surface.panels)


def _edge_keys(pairs, n):
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    lo = np.minimum(pairs[:, 0], pairs[:, 1])
    hi = np.maximum(pairs[:, 0], pairs[:, 1])
    return lo * max(n, 1) + hi


def _match_edges(surface, pairs):
    """For each (u, v) pair the index in surface.edges, or −1."""
    n = surface.n_vertices
    if len(pairs) == 0:
        return np.zeros(0, dtype=np.int64)
    skeys = _edge_keys(surface.edges, n)
    keys = _edge_keys(pairs, n)
    i = np.searchsorted(skeys, keys)
    i = np.minimum(i, max(len(skeys) - 1, 0))
    found = (len(skeys) > 0) & (skeys[i] == keys)
    return np.where(found, i, -1).astype(np.int64)
