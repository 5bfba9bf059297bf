"""Helpers of the interop tier: where the consumers are, running them, reading what they return.

Nothing here imports freecad_origami: the tier judges our files by what other programs make of
them, and by geometry computed here from the files' own numbers.
"""
import hashlib
import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("ORIGAMI_SHARED", ROOT.parent / "shared"))
OS_TOOLS = SHARED / "tools" / "origami-simulator"
JS = Path(__file__).resolve().parent / "js"
CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")

# what the demo writes that the tests below name (more files are found and checked by globbing)
DEMO_SVG = ["fabrication/miura.svg", "fabrication/curved.svg", "fabrication/snub-dodecahedron-net.svg"]
DEMO_DXF = ["fabrication/miura-laser.dxf", "fabrication/miura-oripa.dxf", "fabrication/curved-laser.dxf",
            "fabrication/curved-oripa.dxf", "fabrication/snub-dodecahedron-net.dxf"]
DEMO_STEP = ["fabrication/miura-thick.step"]
# our own flat crease patterns designed flat-foldable (Eq. 10 with Kawasaki): frame 0 of these
FLAT_FOLDABLE = ["demo/designs/miura.fold", "demo/designs/curved.fold", "demo/motions/miura-motion.fold",
                 "demo/motions/curved-motion.fold", "export/miura.fold", "export/miura-motion.fold",
                 "export/curved.fold"]
LAYER_SOLVED = ["demo/designs/miura.fold", "demo/designs/curved.fold", "export/miura.fold"]
EXPORT_SVG = ["export/miura.svg", "export/curved.svg", "export/snub-net.svg"]
EXPORT_DXF = ["export/miura-laser.dxf", "export/miura-oripa.dxf", "export/curved-plain.dxf",
              "export/snub-net.dxf"]
EXPORT_STEP = ["export/miura-thick.step"]


def npm_modules():
    """node_modules of the npm cache scripts/setup.sh fills (keyed by the lock file's hash)."""
    lock = OS_TOOLS / "package-lock.json"
    if not lock.is_file():
        return None
    h = hashlib.sha256(lock.read_bytes()).hexdigest()[:16]
    root = Path(os.environ.get("ORIGAMI_NPM_CACHE", "/var/cache/freecad-origami"))
    d = root / f"npm-{h}"
    return d / "node_modules" if (d / ".installed").is_file() else None


def missing_consumers():
    """What is missing to run the consumers, as one sentence, or None."""
    problems = []
    if shutil.which("node") is None:
        problems.append("node is not on PATH")
    if not (OS_TOOLS / "os_import.cjs").is_file():
        problems.append(f"{OS_TOOLS}/os_import.cjs is missing (the shared tools)")
    mods = npm_modules()
    if mods is None:
        problems.append("the npm packages are not installed (run scripts/setup.sh)")
    else:
        for pkg in ("jsdom", "fold", "rabbit-ear", "three", "jquery", "underscore", "numeric"):
            if not (mods / pkg / "package.json").is_file():
                problems.append(f"npm package {pkg} is missing in {mods}")
    return "; ".join(problems) or None


def run_node(script, jobs, workdir, name, timeout=900):
    """node SCRIPT JOBS.json OUT.json with NODE_PATH at the npm cache; returns OUT's list."""
    workdir = Path(workdir)
    jobs_path = workdir / f"{name}-jobs.json"
    out_path = workdir / f"{name}-out.json"
    jobs_path.write_text(json.dumps(jobs))
    env = dict(os.environ, NODE_PATH=str(npm_modules()))
    p = subprocess.run(["node", str(script), str(jobs_path), str(out_path)], env=env,
                       capture_output=True, text=True, timeout=timeout)
    (workdir / f"{name}.log").write_text(p.stdout + p.stderr)
    assert p.returncode == 0, f"{script.name} exited {p.returncode}:\n{(p.stdout + p.stderr)[-3000:]}"
    out = json.loads(out_path.read_text())
    assert len(out) == len(jobs)
    return out


def fold_convert(src, dst):
    """fold-convert --flat-fold SRC -o DST (the FOLD library's own command)."""
    cmd = ["node", str(npm_modules() / "fold" / "bin" / "fold-convert.js"), "--flat-fold",
           str(src), "-o", str(dst)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


# --- FOLD files -----------------------------------------------------------------------------
def fold_frames(data):
    """Every frame of a FOLD object as a full dict (frame 0 = top level; frame_inherit resolved)."""
    top = {k: v for k, v in data.items() if k != "file_frames"}
    frames = data.get("file_frames") or []
    out = [top]

    def resolve(i, depth=0):
        f = frames[i]
        if not f.get("frame_inherit") or depth > 100:
            return dict(f)
        parent = f.get("frame_parent", 0) or 0
        base = top if parent == 0 else resolve(parent - 1, depth + 1)
        return {**base, **f}

    out.extend(resolve(i) for i in range(len(frames)))
    return out


def is_graph_frame(frame):
    return "graph" in (frame.get("frame_classes") or [])


def is_flat(frame):
    """In the xy plane (2D coordinates or z = 0): a crease pattern as the consumers read one."""
    xs = frame.get("vertices_coords") or []
    return all(len(p) == 2 or abs(p[2]) < 1e-9 for p in xs)


def is_planar(frame):
    """All vertices in one plane (any plane: Origami Simulator's own files lie in y = 0)."""
    X = coords3(frame)
    if len(X) < 4:
        return True
    s = np.linalg.svd(X - X.mean(0), compute_uv=False)
    return bool(s[2] <= 1e-9 * max(s[0], 1e-300))


def coords3(frame):
    xs = frame["vertices_coords"]
    return np.array([list(p) + [0.0] * (3 - len(p)) for p in xs], float)


def edges_faces(frame):
    """edge index -> the faces on its two sides (from faces_vertices; None where absent)."""
    where = {}
    for f, face in enumerate(frame.get("faces_vertices") or []):
        n = len(face)
        for i in range(n):
            a, b = face[i], face[(i + 1) % n]
            where.setdefault((a, b), []).append(f)
    out = []
    for a, b in frame["edges_vertices"]:
        out.append((where.get((a, b), [None])[0], where.get((b, a), [None])[0]))
    return out


def newell_normal(P):
    n = np.zeros(3)
    for i in range(len(P)):
        p, q = P[i], P[(i + 1) % len(P)]
        n += np.array([(p[1] - q[1]) * (p[2] + q[2]), (p[2] - q[2]) * (p[0] + q[0]),
                       (p[0] - q[0]) * (p[1] + q[1])])
    return n / np.linalg.norm(n)


def geometric_fold_angles(frame):
    """Signed dihedral of every edge between two faces, in FOLD's convention (valley +,
    mountain −, degrees); None for edges with fewer than two faces.

    The face f that runs a→b (counter-clockwise, FOLD's face order) and the face g that runs
    b→a: the angle is that between their normals, positive when g turns towards f's normal side
    (a valley seen from the side the normals point to). The sign is checked against Rabbit
    Ear's folding in test_fold_consumers.py, so it is not a convention of this file alone."""
    X = coords3(frame)
    faces = frame.get("faces_vertices") or []
    normals = [newell_normal(X[f]) for f in faces]
    out = []
    for (a, b), (f, g) in zip(frame["edges_vertices"], edges_faces(frame)):
        if f is None or g is None:
            out.append(None)
            continue
        n1, n2 = normals[f], normals[g]
        e = X[b] - X[a]
        e /= np.linalg.norm(e)
        ang = np.degrees(np.arctan2(np.dot(np.cross(n1, n2), e), np.dot(n1, n2)))
        out.append(-float(ang))
    return out


def kabsch_residual(A, B):
    """Largest distance between B and the rigid motion of A that fits it best (least squares)."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    ca, cb = A.mean(0), B.mean(0)
    H = (A - ca).T @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    D = np.diag([1.0, 1.0, d])
    R = Vt.T @ D @ U.T
    return float(np.max(np.linalg.norm((A - ca) @ R.T + cb - B, axis=1)))


# --- SVG files ------------------------------------------------------------------------------
SVG_COLOURS = {"000000": "B", "ff0000": "M", "0000ff": "V", "00ff00": "C", "ffff00": "F",
               "ff00ff": "U"}


def _colour(c):
    if c is None:
        return None
    c = c.strip().lower().lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    return SVG_COLOURS.get(c, "?" + c)


def _matrix(transform):
    """An SVG transform attribute (matrix/translate/scale) as a 3×3 matrix."""
    import re
    M = np.eye(3)
    for kind, args in re.findall(r"(matrix|translate|scale|rotate)\s*\(([^)]*)\)", transform or ""):
        v = [float(x) for x in re.split(r"[\s,]+", args.strip()) if x]
        if kind == "matrix":
            T = np.array([[v[0], v[2], v[4]], [v[1], v[3], v[5]], [0, 0, 1]])
        elif kind == "translate":
            T = np.array([[1, 0, v[0]], [0, 1, v[1] if len(v) > 1 else 0], [0, 0, 1]])
        elif kind == "scale":
            sy = v[1] if len(v) > 1 else v[0]
            T = np.diag([v[0], sy, 1.0])
        else:
            a = np.radians(v[0])
            cx, cy = (v[1], v[2]) if len(v) > 2 else (0.0, 0.0)
            c, s = np.cos(a), np.sin(a)
            T = np.array([[c, -s, cx - c * cx + s * cy], [s, c, cy - s * cx - c * cy], [0, 0, 1]])
        M = M @ T
    return M


def svg_segments(path):
    """The <line> elements of an SVG as (p, q, letter, opacity) in user units, transforms
    applied; other drawing elements are reported, not read (our writers draw only lines)."""
    tree = ET.parse(path)
    segs, others = [], []

    def walk(el, M, stroke):
        tag = el.tag.split("}")[-1]
        M = M @ _matrix(el.get("transform"))
        stroke = el.get("stroke", stroke)
        style = dict(kv.split(":", 1) for kv in (el.get("style") or "").split(";") if ":" in kv)
        stroke = style.get("stroke", stroke).strip() if "stroke" in style else stroke
        if tag == "line":
            p = M @ [float(el.get("x1", 0)), float(el.get("y1", 0)), 1]
            q = M @ [float(el.get("x2", 0)), float(el.get("y2", 0)), 1]
            op = float(style.get("opacity", el.get("opacity", 1))) * \
                float(style.get("stroke-opacity", el.get("stroke-opacity", 1)))
            segs.append((p[:2], q[:2], _colour(stroke), op))
        elif tag in ("path", "polyline", "polygon", "rect", "circle", "ellipse"):
            others.append(tag)
        for child in el:
            walk(child, M, stroke)

    walk(tree.getroot(), np.eye(3), None)
    return segs, others


def cluster_points(points, tol):
    """Index of each point in the list of distinct points (points closer than tol are one)."""
    P = np.asarray(points, float)
    key = np.round(P / tol).astype(np.int64)
    ids, distinct = [], []
    seen = {}
    for i, k in enumerate(map(tuple, key)):
        hit = None
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                j = seen.get((k[0] + dx, k[1] + dy))
                if j is not None and np.linalg.norm(distinct[j] - P[i]) <= tol:
                    hit = j
        if hit is None:
            hit = len(distinct)
            distinct.append(P[i])
            seen[k] = hit
        ids.append(hit)
    return ids, np.array(distinct)


def drawn_graph(path):
    """What an SVG crease pattern draws: distinct vertices, edges (i, j, letter, opacity)."""
    segs, others = svg_segments(path)
    pts = [s[0] for s in segs] + [s[1] for s in segs]
    P = np.asarray(pts, float)
    diag = float(np.linalg.norm(P.max(0) - P.min(0)))
    ids, V = cluster_points(P, 1e-9 * diag)
    n = len(segs)
    E = [(ids[i], ids[n + i], segs[i][2], segs[i][3]) for i in range(n)]
    return V, E, diag, others


def match_points(ours, theirs, tol):
    """For each of `theirs`, the index of the point of `ours` within tol (None if none)."""
    from scipy.spatial import cKDTree
    tree = cKDTree(np.asarray(ours, float))
    d, i = tree.query(np.asarray(theirs, float))
    return [int(j) if dd <= tol else None for dd, j in zip(d, i)]


def align_similar(ours, theirs, rel_tol=1e-4):
    """theirs[i] ≈ T(ours[j]) for a similarity T (rotation or reflection, scale, shift) found from
    centroids, RMS radii and principal axes; returns, for each of theirs, the index j of ours
    (None where no point is within rel_tol of the drawing's size), best of the 8 axis choices."""
    A = np.asarray(ours, float)[:, :2]
    B = np.asarray(theirs, float)[:, :2]
    ca, cb = A.mean(0), B.mean(0)
    A0, B0 = A - ca, B - cb
    k = np.sqrt((B0 ** 2).sum(1).mean() / (A0 ** 2).sum(1).mean())
    _, _, Va = np.linalg.svd(A0, full_matrices=False)
    _, _, Vb = np.linalg.svd(B0, full_matrices=False)
    tol = rel_tol * float(np.ptp(B, axis=0).max())
    best = None
    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            for swap in (False, True):
                Wa = Va[[1, 0]] if swap else Va
                R = Vb.T @ np.diag([sx, sy]) @ Wa       # maps ours' axes onto theirs'
                m = match_points(k * A0 @ R.T + cb, B, tol)
                if best is None or m.count(None) < best.count(None):
                    best = m
    return best


# --- tolerances -----------------------------------------------------------------------------
def sign_of(letter):
    return {"M": -1, "V": 1}.get(letter, 0)
