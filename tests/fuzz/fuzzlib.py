"""Seeded mutation fuzzing of the readers and writers (FOLD, OBJ, SVG).

The seeds are the small real files of ../shared/data/external (FOLD from the FOLD
specification, SVG from Origami Simulator) and OBJ files written from them. Each case mutates
one seed with a random operator — bytes (flip, delete, duplicate, truncate, insert a hostile
token), structure (a JSON node of a FOLD file replaced by NaN, ∞, a huge or negative number, a
string, null, a deep nest; an SVG attribute replaced, elements wrapped in hundreds of groups;
an OBJ line deleted, repeated or with a token replaced) — and then checks:

* reading it either gives a Surface or raises an :class:`~freecad_origami.errors.OrigamiError`
  subclass; anything else escaping is a failure;
* for every Surface read: writing it as FOLD and as OBJ succeeds, and reading those back gives
  the same surface (vertices, panels, assignment, fold angles).

:func:`run` returns a report; the tests assert it has no failures.
"""
from __future__ import annotations

import json
import os
import random
import signal
import sys
import tempfile
import traceback
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from freecad_origami import io
from freecad_origami.errors import OrigamiError

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))
EXTERNAL = SHARED / "data" / "external"

#: the seeds (small files, so that thousands of cases take minutes)
SEED_FILES = ("fold-spec/box.fold", "fold-spec/diagonal-cp.fold", "fold-spec/diagonal-folded.fold",
              "fold-spec/simple.fold", "fold-spec/squaretwist.fold",
              "origami-simulator/cubeunwrapping.svg", "origami-simulator/mapfold.svg",
              "origami-simulator/simpleVertex.svg", "origami-simulator/singlesquaretwist.svg")
#: a case taking longer than this (seconds) is reported as a hang (a guard, not a benchmark)
HANG_SECONDS = 60

HOSTILE = ["NaN", "-Infinity", "Infinity", "1e309", "-1", "-0", "0", "1e-320", "99999999999",
           "null", "true", "[]", "{}", "[[]]", '""', '"x"', ",", ":", "[", "]", "{", "}",
           "\x00", "\xff", "é", "<g>", "</g>", "<!--", "-->", "&amp;", "&#0;", "<svg>", "</svg>",
           'transform="scale(1e300)"', 'transform="matrix(0 0 0 0 0 0)"', 'stroke="#f00"',
           'd="M 0 0 L 1e308 1e308"', "f 1 1 2", "f 0 1 2", "v nan 0 0", "v 1e309 0 0",
           "#e 1 2 1 180", "f -1 -2 -3", "1/2/3", "//"]
JSON_VALUES = [float("nan"), float("inf"), -float("inf"), -1, 0, 1, 2 ** 63, -2 ** 63, 1e308,
               1.5, "x", "", None, True, False, [], {}, [[]], [0, 0], [0, 1, 2], [0, 0, 1],
               [1e308, 1e308], "M", "v", {"frame_parent": 0, "frame_inherit": True}]
SVG_ATTRS = {"points": ["", "0", "0,0 1e308,1e308", "nan,1 2,3", "1 2 3", "0,0 0,0 0,0"],
             "d": ["", "M", "M 0 0", "M 0 0 L nan 1", "M 0 0 Q 1 1", "Z", "M 0 0 A 1 1 0 2 0 1 1",
                   "M 1e308 0 L -1e308 0", "m 0 0 l 1 1 z m 5 5"],
             "transform": ["", "scale(0)", "scale(1e300)", "rotate(nan)", "matrix(1 2)",
                           "translate(1e308)", "skewX(90)", "scale(-1 1)"],
             "stroke": ["", "none", "#zzz", "rgb(1,2)", "red", "url(#a)", "currentColor"],
             "x1": ["", "nan", "1e309", "-5", "5%"], "y2": ["", "1e400", "x"],
             "stroke-opacity": ["", "2", "-1", "nan"], "opacity": ["x", "0.5"],
             "width": ["-1", "0", "nan"], "style": ["display:none", "stroke:#0000ff", ";;"]}


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def seeds(tmp):
    """{name: bytes} of the seed files, plus OBJ files written from the FOLD seeds."""
    out = {}
    for rel in SEED_FILES:
        p = EXTERNAL / rel
        out[p.name] = p.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for rel in SEED_FILES[:5] + SEED_FILES[6:8]:
            s = io.read(EXTERNAL / rel)
            q = Path(tmp) / (Path(rel).stem + ".obj")
            io.write(s, q)
            out[q.name] = q.read_bytes()
    return out


# ---------------------------------------------------------------------- mutators
def mutate_bytes(data, rng):
    b = bytearray(data)
    op = rng.randrange(6)
    n = len(b)
    i = rng.randrange(max(n, 1))
    if op == 0 and n:                      # flip bytes
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(n)] = rng.randrange(256)
    elif op == 1 and n:                    # delete a span
        del b[i:i + rng.randint(1, 64)]
    elif op == 2 and n:                    # duplicate a span
        j = i + rng.randint(1, 200)
        b[j:j] = b[i:j]
    elif op == 3:                          # truncate
        del b[i:]
    else:                                  # insert hostile tokens
        for _ in range(rng.randint(1, 4)):
            k = rng.randrange(len(b) + 1)
            b[k:k] = rng.choice(HOSTILE).encode("utf-8")
    return bytes(b)


def _paths(x, prefix=()):
    yield prefix
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(x, list):
        for k, v in enumerate(x[:50]):
            yield from _paths(v, prefix + (k,))


def _deep(depth):
    x = 0
    for _ in range(depth):
        x = [x]
    return x


def mutate_fold(data, rng):
    d = json.loads(data)
    paths = list(_paths(d))
    for _ in range(rng.randint(1, 3)):
        path = rng.choice(paths[1:]) if len(paths) > 1 else ()
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1] if path else None
        op = rng.randrange(6)
        try:
            if op == 0:
                parent[key] = rng.choice(JSON_VALUES)
            elif op == 1:
                del parent[key]
            elif op == 2 and isinstance(parent, list):
                parent.insert(key, parent[key])
            elif op == 3 and isinstance(parent, list) and len(parent) > 1:
                j = rng.randrange(len(parent))
                parent[key], parent[j] = parent[j], parent[key]
            elif op == 4:
                d[rng.choice(["custom:x", "file_frames", "frame_parent", "frame_inherit",
                              "faces_vertices", "edges_foldAngle", "frame_unit"])] = \
                    rng.choice(JSON_VALUES + [_deep(rng.choice([5, 99, 150, 600]))])
            else:
                v = parent[key]
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    parent[key] = v * rng.choice([-1, 10, 1e-12, 1e12, 0]) + rng.choice([0, 1])
        except (KeyError, IndexError, TypeError):
            pass
        paths = list(_paths(d))
    return json.dumps(d).encode("utf-8")


def mutate_svg(data, rng):
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(10_000)          # ElementTree serialises recursively
    try:
        return _mutate_svg(data, rng)
    finally:
        sys.setrecursionlimit(limit)


def _mutate_svg(data, rng):
    root = ET.fromstring(data)
    els = list(root.iter())
    for _ in range(rng.randint(1, 3)):
        el = rng.choice(els)
        op = rng.randrange(5)
        if op == 0:
            name = rng.choice(list(SVG_ATTRS))
            el.set(name, rng.choice(SVG_ATTRS[name]))
        elif op == 1 and len(el):
            el.remove(rng.choice(list(el)))
        elif op == 2 and len(el):
            child = rng.choice(list(el))
            el.append(ET.fromstring(ET.tostring(child)))
        elif op == 3 and len(el):            # wrap a child in many nested groups
            child = rng.choice(list(el))
            idx = list(el).index(child)
            el.remove(child)
            top = g = ET.Element("g", {"transform": "translate(0.5,0)"})
            for _ in range(rng.choice([1, 10, 300, 1200])):
                h = ET.SubElement(g, "g")
                g = h
            g.append(child)
            el.insert(idx, top)
        else:
            for a in list(el.attrib):
                v = el.attrib[a]
                nums = [t for t in v.replace(",", " ").split()
                        if t.replace(".", "").replace("-", "").isdigit()]
                if nums:
                    t = rng.choice(nums)
                    el.set(a, v.replace(t, rng.choice(["1e308", "-1e308", "nan", "0", t + "0"]), 1))
                    break
        els = list(root.iter())
    return ET.tostring(root)


def mutate_obj(data, rng):
    lines = data.decode("utf-8").splitlines()
    for _ in range(rng.randint(1, 3)):
        if not lines:
            break
        i = rng.randrange(len(lines))
        op = rng.randrange(4)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(rng.randrange(len(lines) + 1), lines[i])
        elif op == 2:
            tok = lines[i].split()
            if len(tok) > 1:
                tok[rng.randrange(1, len(tok))] = rng.choice(
                    ["0", "-1", "nan", "inf", "1e309", "x", "1/1", "99999", "2", "-0", ""])
                lines[i] = " ".join(tok)
        else:
            lines.insert(i, rng.choice(HOSTILE))
    return ("\n".join(lines) + "\n").encode("utf-8")


def mutate(name, data, rng):
    """One mutated file from a seed: structure-aware half the time, bytes otherwise."""
    if rng.random() < 0.5:
        return mutate_bytes(data, rng)
    ext = os.path.splitext(name)[1]
    try:
        if ext == ".fold":
            return mutate_fold(data, rng)
        if ext == ".svg":
            return mutate_svg(data, rng)
        return mutate_obj(data, rng)
    except (ValueError, ET.ParseError, UnicodeDecodeError):
        return mutate_bytes(data, rng)


# ---------------------------------------------------------------------- checks
def same_surface(a, b, obj=False, geometry_only=False):
    """None when Surfaces ``a`` and ``b`` agree, else what differs. ``obj``: ``b`` went
    through OBJ, whose ``#e`` lines write an unknown angle as 0 — read back as unknown on
    folds (M, V, U) and as 0 on the others (B, F, C, J): OBJ cannot tell 0° from unknown,
    so NaN and 0 are the same there."""
    if a.n_vertices != b.n_vertices or a.n_panels != b.n_panels:
        return f"counts {a.n_vertices}/{a.n_panels} vs {b.n_vertices}/{b.n_panels}"
    if not np.array_equal(a.vertices, b.vertices):
        return f"vertices differ by {np.abs(a.vertices - b.vertices).max():.3g}"
    if any(not np.array_equal(p, q) for p, q in zip(a.panels, b.panels)):
        return "panels differ"
    if geometry_only:
        return None
    if not np.array_equal(a.assignment, b.assignment):
        return "assignment differs"
    fa, fb = a.fold_angle, b.fold_angle
    if obj:
        fa = np.where(np.isnan(fa), 0.0, fa)
        fb = np.where(np.isnan(fb), 0.0, fb)
    if not np.array_equal(np.isnan(fa), np.isnan(fb)) or \
            not np.allclose(fa[~np.isnan(fa)], fb[~np.isnan(fb)], rtol=0, atol=1e-9):
        return "fold angles differ"
    return None


def check_case(path, tmp):
    """'error' (an OrigamiError, as documented), 'valid' (read and round trip agree), or
    raises AssertionError describing the broken promise."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = io.read(path)
    except OrigamiError:
        return "error"
    # The writers give every edge the letter and angle its geometry means (a folded state) or
    # its target (a flat pattern), so the first write may correct what the input said; the
    # vertices and panels must survive it, and from then on the round trip is exact.
    for ext in (".fold", ".obj"):
        out = os.path.join(tmp, "roundtrip" + ext)

        def trip(surface, what):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    io.write(surface, out)
                    return io.read(out)
            except OrigamiError as exc:
                raise AssertionError(f"read it, but the {what} {ext} round trip failed: "
                                     f"{exc}") from None
        once = trip(s, "first")
        diff = same_surface(s, once, obj=ext == ".obj", geometry_only=True)
        if diff:
            raise AssertionError(f"{ext} round trip changed the surface: {diff}")
        twice = trip(once, "second")
        diff = same_surface(once, twice, obj=ext == ".obj")
        if diff:
            raise AssertionError(f"{ext} round trip is not stable after one write: {diff}")
    return "valid"


def run(n_cases, seed=20261221, keep_failures=None):
    """Run ``n_cases`` mutated files; returns a dict with the counts and the failures
    (each: case number, seed file, what broke); ``keep_failures``: a folder to copy the
    failing files to."""
    rng = random.Random(seed)
    counts = {"cases": 0, "valid": 0, "error": 0}
    failures = []
    old = signal.signal(signal.SIGALRM, _alarm)
    with tempfile.TemporaryDirectory(prefix="origami-fuzz-") as tmp:
        base = seeds(tmp)
        names = sorted(base)
        try:
            for k in range(n_cases):
                name = names[k % len(names)]
                data = mutate(name, base[name], rng)
                path = os.path.join(tmp, f"case{os.path.splitext(name)[1]}")
                with open(path, "wb") as fh:
                    fh.write(data)
                signal.alarm(HANG_SECONDS)
                try:
                    counts[check_case(path, tmp)] += 1
                except _Hang:
                    failures.append((k, name, f"no answer within {HANG_SECONDS} s"))
                except AssertionError as exc:
                    failures.append((k, name, str(exc)))
                except Exception as exc:       # noqa: BLE001 - the point of the fuzz test
                    tb = traceback.extract_tb(exc.__traceback__)[-1]
                    failures.append((k, name, f"{type(exc).__name__}: {str(exc)[:200]} "
                                              f"at {os.path.basename(tb.filename)}:{tb.lineno}"))
                finally:
                    signal.alarm(0)
                if failures and keep_failures and failures[-1][0] == k:
                    os.makedirs(keep_failures, exist_ok=True)
                    with open(os.path.join(keep_failures, f"{k}-{name}"), "wb") as fh:
                        fh.write(data)
                counts["cases"] += 1
        finally:
            signal.signal(signal.SIGALRM, old)
    counts["failures"] = failures
    return counts
