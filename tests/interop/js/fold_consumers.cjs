"use strict";
// What the FOLD library (npm `fold` 0.12) and Rabbit Ear (npm `rabbit-ear` 0.9.32) make of FOLD files.
// Facts only: the assertions are in tests/interop/test_fold_consumers.py.
//
// Usage: node fold_consumers.cjs JOBS.json OUT.json   (NODE_PATH holding fold and rabbit-ear)
//   JOBS.json: [{"file": "x.fold", "layers": true, "fold_frames": true}, ...]
//     layers      run Rabbit Ear's layer solver on the flat-folded crease pattern (frame 0)
//     fold_frames fold frame 0 with each later frame's edges_foldAngle (Rabbit Ear) and return
//                 the coordinates, to compare with the frame's own
//   OUT.json: one result per job: {file, frames: [{...per frame}], error?}
const fs = require("fs");
const FOLD = require("fold");
const ear = require("rabbit-ear");

const clone = (x) => JSON.parse(JSON.stringify(x));

// frame k as a full FOLD object (frame 0 = the top level; frame_inherit resolved along frame_parent)
function frameOf(fold, k) {
  const top = Object.assign({}, fold);
  delete top.file_frames;
  if (k === 0) return clone(top);
  const frames = fold.file_frames || [];
  const chain = [];
  let f = frames[k - 1];
  for (let guard = 0; f && guard < 1000; guard += 1) {
    chain.unshift(f);
    if (!f.frame_inherit) { f = null; break; }
    const p = f.frame_parent == null ? 0 : f.frame_parent;
    f = p === 0 ? top : frames[p - 1];
    if (f === top) { chain.unshift(top); break; }
  }
  return clone(Object.assign({}, ...chain));
}

function diagonal(coords) {
  const dim = Math.max(...coords.map((c) => c.length));
  let d2 = 0;
  for (let i = 0; i < dim; i += 1) {
    const xs = coords.map((c) => c[i] || 0);
    d2 += (Math.max(...xs) - Math.min(...xs)) ** 2;
  }
  return Math.sqrt(d2);
}

const isFlat = (coords) => coords.every((c) => c.length === 2 || Math.abs(c[2] || 0) < 1e-9);

function frameFacts(g, job, k, top) {
  const r = { frame: k };
  r.vertices = FOLD.filter.numVertices(g);
  r.edges = FOLD.filter.numEdges(g);
  r.faces = FOLD.filter.numFaces(g);
  const coords = g.vertices_coords || [];
  r.flat = isFlat(coords);
  const diag = diagonal(coords);
  r.diagonal = diag;
  const eps = 1e-9 * diag;
  // FOLD library: duplicate edges, nearby vertices, loop edges, crossing edges of a flat frame
  {
    const c = clone(g);
    FOLD.filter.removeLoopEdges(c);
    r.fold_loop_edges = r.edges - c.edges_vertices.length;
    FOLD.filter.removeDuplicateEdges_vertices(c);
    r.fold_duplicate_edges = r.edges - r.fold_loop_edges - c.edges_vertices.length;
  }
  {
    const c = { vertices_coords: clone(coords), edges_vertices: clone(g.edges_vertices || []) };
    FOLD.filter.collapseNearbyVertices(c, 1e-6 * diag);
    r.fold_merged_vertices = r.vertices - c.vertices_coords.length;
  }
  if (r.flat && r.edges <= 3000) {
    const c = { vertices_coords: coords.map((p) => [p[0], p[1]]), edges_vertices: clone(g.edges_vertices) };
    FOLD.filter.subdivideCrossingEdges_vertices(c, eps);
    r.fold_crossing_new_vertices = c.vertices_coords.length - r.vertices;
  }
  // faces: orientation in a flat frame (FOLD: counter-clockwise), and the planar faces the FOLD
  // library rebuilds from the edge graph
  if (r.flat && g.faces_vertices) {
    const c2 = coords.map((p) => [p[0], p[1]]);
    r.faces_clockwise = g.faces_vertices.filter((f) => FOLD.geom.polygonOrientation(f.map((v) => c2[v])) < 0).length;
    try {
      const c = { vertices_coords: c2, edges_vertices: clone(g.edges_vertices) };
      FOLD.convert.edges_vertices_to_vertices_vertices_sorted(c);
      FOLD.convert.vertices_vertices_to_faces_vertices(c);
      // the rebuilt faces that are counter-clockwise (the outer face and hole boundaries are not)
      r.fold_rebuilt_faces = c.faces_vertices
        .filter((f) => FOLD.geom.polygonOrientation(f.map((v) => c2[v])) > 0)
        .map((f) => f.slice().sort((a, b) => a - b).join(" "));
    } catch (e) { r.fold_rebuild_error = e.message; }
  }
  // Rabbit Ear: structural validation
  {
    const c = clone(g);
    const v = ear.graph.validate(c, eps);
    r.ear_summary = v.summary;
    r.ear_isolated_vertices = v.vertices.isolated.length;
    r.ear_duplicate_vertices = v.vertices.duplicate.length;
    r.ear_circular_edges = v.edges.circular.length;
    r.ear_duplicate_edges = v.edges.duplicate.length;
    r.ear_references = v.vertices.references && v.edges.references && v.faces.references;
  }
  // Rabbit Ear: Kawasaki and Maekawa on a flat frame (the crease pattern)
  if (r.flat && g.faces_vertices && g.edges_assignment) {
    const c = clone(g);
    c.vertices_coords = c.vertices_coords.map((p) => [p[0], p[1]]);
    delete c.vertices_vertices; delete c.vertices_edges; delete c.faces_faces;
    ear.graph.populate(c);
    r.ear_kawasaki_bad = ear.singleVertex.validateKawasaki(c, 1e-6);
    r.ear_maekawa_bad = ear.singleVertex.validateMaekawa(c);
    if (job.layers && k === 0) {
      try {
        const folded = ear.graph.makeVerticesCoordsFlatFolded(c, 0);
        r.ear_flat_folded_coords = folded;
        const f = Object.assign({}, c, { vertices_coords: folded });
        delete f.edges_vector;
        const sol = ear.layer.solver(f);
        r.ear_layer_solved = sol != null;
        if (sol) {
          r.ear_layer_branches = sol.count();
          const layer = sol.facesLayer();
          r.ear_faces_layer = g.faces_vertices.map((_, i) => layer[i]);
        }
      } catch (e) { r.ear_layer_error = e.message; }
    }
  }
  // Rabbit Ear folds the crease pattern (frame 0) with this frame's fold angles
  if (job.fold_frames && k > 0 && top && isFlat(top.vertices_coords) && g.edges_foldAngle) {
    try {
      const c = clone(top);
      c.vertices_coords = c.vertices_coords.map((p) => [p[0], p[1]]);
      c.edges_foldAngle = g.edges_foldAngle.map((a) => (a == null ? 0 : a));
      c.edges_assignment = g.edges_assignment || c.edges_assignment;
      delete c.vertices_vertices; delete c.vertices_edges; delete c.faces_faces;
      ear.graph.populate(c);
      r.ear_folded_coords = ear.graph.makeVerticesCoordsFolded(c, 0);
    } catch (e) { r.ear_fold_error = e.message; }
  }
  return r;
}

const jobs = JSON.parse(fs.readFileSync(process.argv[2], "utf-8"));
const out = [];
for (const job of jobs) {
  const res = { file: job.file, frames: [] };
  try {
    const fold = JSON.parse(fs.readFileSync(job.file, "utf-8"));
    const n = 1 + (fold.file_frames || []).length;
    const top = frameOf(fold, 0);
    for (let k = 0; k < n; k += 1) res.frames.push(frameFacts(frameOf(fold, k), job, k, top));
  } catch (e) {
    res.error = `${e.message} ${String(e.stack || "").split("\n").slice(1, 3).join(" | ")}`;
  }
  out.push(res);
}
fs.writeFileSync(process.argv[3], JSON.stringify(out));
