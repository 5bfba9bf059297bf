"""The one place that defines numerical tolerances, grouped in named domains.

All tolerances are relative to the model's size (docs/method.md §13): a length tolerance is
``rel * scale`` where ``scale`` is the mean edge length (or the bounding-box diagonal when
there are no edges, :func:`model_scale`), an area tolerance is ``rel * scale**2``; angles
are in radians; solver residuals are already dimensionless.

Domains (each constant says, beside it, which decision it makes and why that value):

* SCALE — the machine epsilon and the model scale every relative tolerance multiplies;
* GEOMETRY — when a panel counts as planar, degenerate, an angle sum as satisfied;
* IMPORT — when two points of a file or drawing are the same point;
* SOLVER — when a constraint residual counts as satisfied;
* RANK — where a singular value counts as zero;
* further domains (FABRICATION, …) are appended below, one block per topic, each headed
  ``# ---- <DOMAIN> (<where it came from>)``.

Every name here is importable from the module (``from freecad_origami.tolerances import
RANK_REL``); the domain is the block a name sits in, documented in docs/method.md §13.
"""
import numpy as np

# ---- SCALE ---------------------------------------------------------------------------------
#: machine epsilon of a double (2.2e-16): the floor of every relative precision
EPS = np.finfo(float).eps


def model_scale(vertices, edges=None):
    """A characteristic length of the model: the mean edge length, else the bbox diagonal."""
    X = np.asarray(vertices, dtype=float)
    if edges is not None and len(edges):
        d = X[edges[:, 0]] - X[edges[:, 1]]
        s = float(np.mean(np.sqrt(np.einsum("ij,ij->i", d, d))))
        if s > 0:
            return s
    if len(X) == 0:
        return 1.0
    s = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    return s if s > 0 else 1.0


# ---- GEOMETRY ------------------------------------------------------------------------------
#: a panel is planar when its vertices lie within this times the model scale of one plane.
#: Files carry 6–7 significant digits (a planar panel read back deviates by ~1e-7 of the
#: scale); any bend a user can see is orders of magnitude larger.
PLANARITY_REL = 1e-6
#: a panel whose area is below this times scale**2 is degenerate (collapsed to a segment or
#: a point): the area of a real panel is O(1)·scale**2, rounding leaves ~1e-16, so the cut
#: only catches panels whose area is zero up to accumulated rounding.
DEGENERATE_AREA_REL = 1e-12
#: angle tolerance (radians) for Kawasaki / developability sums on imported data: sector
#: angles computed from 6–7-digit coordinates are off by ~1e-7 each, a sum of a few by less
#: than 1e-6.
ANGLE_ABS = 1e-6

# ---- IMPORT --------------------------------------------------------------------------------
#: vertices closer than this times the drawing size are merged on import (crease patterns,
#: meshes): a point written twice by a program that rounds to 6–7 digits lands within ~1e-7
#: of itself, while distinct vertices of a real pattern are ≥ 1e-3 of its size apart.
#: (Drawing programs round coarser: io/svg.py derives its own, larger SVG_MERGE_REL from it.)
MERGE_REL = 1e-6

# ---- SOLVER --------------------------------------------------------------------------------
#: a design constraint is satisfied when its dimensionless residual (rows divided by the
#: reference length and fold rate, core/constraints.py) is at most this. The Newton
#: corrector reaches ~1e-15; 1e-10 leaves room for the conditioning of large models and is
#: still far below anything visible or measurable on a built model.
RESIDUAL_REL = 1e-10

# ---- RANK ----------------------------------------------------------------------------------
#: rank decisions on computed (double-precision) data: singular values below this times the
#: largest are treated as zero. The rounding noise of an SVD of a well-scaled matrix is
#: ~1e-13 of its largest value and a genuine non-zero singular value of a design is O(1e-3)
#: or more; 1e-9 sits between with decades to spare. Data read from files use a cut derived
#: from their precision instead (core/analysis.py data_precision, docs/method.md §13).
RANK_REL = 1e-9

# ---- IMPORT / APP / GUI (gui-structure)
#: mesh import: triangles whose unit normals differ by less than this angle (radians) are
#: candidates for one panel (tighter than ANGLE_ABS would need: a mesh of a curved surface
#: must keep its facets, a flat face triangulated by FreeCAD has normals equal to rounding)
COPLANAR_ANGLE = 1e-6
#: mesh import: ... and their planes' offsets differ by less than this × the model size
COPLANAR_PLANE_REL = 1e-7
#: shape import: a face is planar when the cosines between its sampled normals are within
#: this of 1 (a plane's normals agree to rounding; the gentlest B-spline bulge is far above)
PLANE_NORMAL_COS = 1e-9
#: a 3D-view ray is parallel to a drag plane when |direction · unit normal| is below this, and
#: to a drag axis when 1 − (direction · axis)² is (both unit vectors: rounding-level values)
RAY_PARALLEL = 1e-12
RAY_AXIS_PARALLEL = 1e-10
#: fold states: an angle (degrees) below this is shown as 0 (never "-0.0°" at 6 digits)
ANGLE_SHOWN_ZERO_DEG = 5e-7
#: fold states: a FoldAngle within this × max(1, |range ends|) of the simulated range is in
#: it (the range ends are stored through the property editor's decimal round trip)
FOLD_RANGE_REL = 1e-7
#: fold states: driver angles (degrees) closer than this are one frame of the motion, and a
#: clamped angle further than FOLD_CLAMP_DEG from the asked one is reported as moved
MOTION_ANGLE_STEP_DEG = 1e-12
FOLD_CLAMP_DEG = 1e-9
#: fold states: the Newton correction between two frames aims at this × the model size
#: (a hundredth of the solver's target: the shown state is at least as exact as a design)
FOLD_STATE_RESIDUAL_REL = 1e-2 * RESIDUAL_REL
#: the fold panel: a motion starting further than this (degrees) from flat is not flat
FLAT_START_DEG = 1e-6
#: a reciprocal-figure segment shorter than this × the figure's size is drawn as a point
#: (a foldline with zero fold rate)
POINT_SEGMENT_REL = 1e-12
#: two FreeCAD placements are the same when their matrices agree to this (absolute)
PLACEMENT_ABS = 1e-12

# ---- ANALYSIS / KINEMATICS (core-split)
# The hinge kinematics (core/kinematics), the classifier (core/analysis) and the folding
# simulator (core/folding). Every value below is the one these modules used as a bare
# literal before; the comment says which decision it is.

#: guard of a division by a norm, a trace or a singular value that may be exactly zero
TINY = 1e-300
#: numerical rank: the clearest singular-value gap is looked for within this factor either
#: side of the cut (three decades) ...
RANK_GAP_SEARCH = 1e3
#: ... and moves the rank when it is this many times clearer than the gap at the cut
RANK_GAP_PREFER = 10.0
#: rank tolerance from the data's precision: RANK_PER_PRECISION × precision, clipped to
#: [RANK_TOL_MIN, RANK_TOL_MAX] (1e-10 for computed data, ~1e-6 for 6-digit files; above
#: 1e-4 a drawing is too coarse for a rank decision to mean anything)
RANK_PER_PRECISION = 30.0
RANK_TOL_MIN = 1e-10
RANK_TOL_MAX = 1e-4
#: a no-clear-gap warning is given when the gap ratio at the rank cut is below this
RANK_GAP_CLEAR = 100.0
#: data_precision: a coordinate has d significant digits when its mantissa at d digits is
#: within this of an integer
DIGIT_MATCH = 1e-3
#: second-order residual (of the dimensionless forms) accepted as zero: at least
#: SECOND_ORDER_MIN, and SECOND_ORDER_PER_PRECISION × the data's precision (the forms are
#: quadratic in directions known to the precision; a factor 100 keeps rounding out)
SECOND_ORDER_MIN = 1e-9
SECOND_ORDER_PER_PRECISION = 100.0
#: a vertex is locally flat when the smallest singular value of its fan's directions is
#: below this times the largest (also the floor of the rank tolerance used for it and for
#: the rank of a hole's twists)
FLAT_VERTEX_REL = 1e-9
#: the sparse first-order backend: relative accuracy of the σ_max estimate (it only scales
#: the cut) and the shift just below zero, relative to σ_max², of the shift-invert solve
EIGSH_SMAX_TOL = 1e-4
SHIFT_BELOW_ZERO = 1e-10
#: second-order search (Levenberg–Marquardt on the sphere): converged when every |q| is
#: below CONE_CONVERGED; damping starts at CONE_DAMPING_START and stays within
#: [CONE_DAMPING_MIN, CONE_DAMPING_MAX] × s_max (never inverting the singular directions)
CONE_CONVERGED = 1e-13
CONE_DAMPING_START = 1e-3
CONE_DAMPING_MIN = 1e-8
CONE_DAMPING_MAX = 1e8
#: the batched (vertex by vertex) search: damping relative to the mean curvature
LOCAL_CONE_DAMPING_MIN = 1e-10
LOCAL_CONE_DAMPING_MAX = 1e12
#: two unit solutions c, c' are the same branch when |c·c'| > 1 − SAME_DIRECTION
SAME_DIRECTION = 1e-6
#: the local dimension of the second-order cone: singular values of the forms' Jacobian
#: above max(CONE_RANK_MIN, 0.1 × accepted residual) count
CONE_RANK_MIN = 1e-6
#: a rate below this times the largest has no sign (sign agreement, driver choice)
BRANCH_ZERO_RATE = 1e-9
#: floating-point operations one second-order search may spend (a deterministic budget)
CONE_FLOPS = 2e9
#: a length below this times the model's size is zero: a degenerate foldline (times the mean
#: edge, not classified) or panel side (times the bounding-box diagonal, refused)
ZERO_LENGTH_REL = 1e-9
#: panels are planar when off their plane by less than PLANARITY_PER_PRECISION × precision
#: of the mean edge, and never stricter than PLANARITY_MIN
PLANARITY_MIN = 1e-7
PLANARITY_PER_PRECISION = 10.0
#: second-order verdicts within this factor of the accepted residual are marginal
MARGINAL_FACTOR = 1e3
#: continuation of a regular state: rank tolerance of the rigid-panel Jacobian, and the
#: corrector's target max(CONTINUATION_RESIDUAL_MIN, 10 × precision) × scale
CONTINUATION_RANK_REL = 1e-8
CONTINUATION_RESIDUAL_MIN = 1e-11
#: default continuation step: √(STEP_PER_PRECISION × precision) rad, at least 1°, so the
#: O(h²) residual of a shaky structure stays far above the target
STEP_PER_PRECISION = 1e4
#: a first-order mode that changes no fold angle by more than this (rad per unit) is void
RATE_VANISHES = 1e-12
#: regularisations relative to the mean diagonal of JᵀJ: the bordered corrector step, and
#: the shift of the block inverse iteration that refreshes the modes
CORRECTOR_DAMPING = 1e-14
INVERSE_ITERATION_SHIFT = 1e-12
#: singular continuation: strict corrector target (× scale); the looser retry targets
#: 10 × max(precision, LOOSE_RESIDUAL_MIN) × scale and folds far enough that a shaky state's
#: Θ² residual would exceed that LOOSE_MARGIN-fold. Above LOOSE_PRECISION_MAX a looser
#: success decides nothing (a rounded generic grid folds within such targets too): it is
#: reported beside the strict verdict, not as 'finite'
STRICT_RESIDUAL = 1e-12
LOOSE_RESIDUAL_MIN = 1e-10
LOOSE_MARGIN = 100.0
LOOSE_PRECISION_MAX = 1e-5
#: Surface orientation: a signed total area below −ORIENTATION_REL × its size means the
#: panels are listed clockwise
ORIENTATION_REL = 1e-12
#: snapping a drawing flat-foldable: vertices with a Kawasaki error below SNAP_KAWASAKI_MAX
#: (rad) were meant flat-foldable; they are snapped to SNAP_KAWASAKI_TOL, and a result
#: within SNAP_ACCEPT_FACTOR × that is accepted; the drawing must lie in a plane z = const
#: to SNAP_FLAT_REL × scale
SNAP_KAWASAKI_MAX = 1e-3
SNAP_KAWASAKI_TOL = 1e-13
SNAP_ACCEPT_FACTOR = 1e3
SNAP_FLAT_REL = 1e-12
#: the bar-and-joint cross-check (core/rigidity.py; independent of the hinge kinematics, so
#: its decisions are its own): rigid-body motions kept above BJ_TRIVIAL_REL × max(s₀, 1); the
#: shift-invert shift −BJ_SHIFT × the Gershgorin bound (1e-8 until issue 16: 1e-11 separates
#: the null space from the next singular values far better, 10,000-vertex Miura 33 shift-invert
#: solves instead of 74 for the same values); small singular values searched up to
#: at least BJ_SEARCH_FLOOR × σ_max; the stress-energy test's zero BJ_STRESS_REL and its BFGS
#: gradient tolerance BJ_BFGS_GTOL
BJ_TRIVIAL_REL = 1e-10
BJ_SHIFT = 1e-11
BJ_SEARCH_FLOOR = 1e-6
BJ_STRESS_REL = 1e-8
BJ_BFGS_GTOL = 1e-14
#: folding simulator: a panel whose vertices are collinear to PANEL_COLLINEAR_REL (cross
#: product over squared length) is degenerate; the least-squares corrector's Levenberg
#: damping FOLD_LS_DAMPING (× mean diagonal); a start state off the panel constraints by more
#: than START_VIOLATION_REL × scale is warned about
PANEL_COLLINEAR_REL = 1e-14
FOLD_LS_DAMPING = 1e-12
START_VIOLATION_REL = 1e-6
#: angles in radians: a frame target is reached within ANGLE_REACHED; a step is not halved
#: below MIN_STEP_RAD; a fold grows when it increases by more than ANGLE_GROWS; it is at the
#: flat-folded limit within FLAT_LIMIT_SLACK
ANGLE_REACHED = 1e-15
MIN_STEP_RAD = 1e-6
ANGLE_GROWS = 1e-12
FLAT_LIMIT_SLACK = 1e-9
#: bifurcation check along a folding motion: modes of the rigid-panel Jacobian are singular
#: values below NULLITY_REL × σ_max
NULLITY_REL = 1e-6
#: panels touching within TOUCH_REL × scale are not crossing
TOUCH_REL = 1e-7
#: a fold angle (degrees) of magnitude at most this is flat ('F', written as 0) in a FOLD frame
FOLD_ANGLE_ZERO_DEG = 1e-7
#: data_precision: coordinates with more significant decimal digits than this, most of them
#: exactly representable in single precision, are taken as float32 data
FLOAT32_DIGITS = 7
#: the sparse first-order backend searches singular values up to this times the cut: at
#: least one value above it shows the gap (a wider search, 1000×, cost minutes once coarse
#: data moved the cut up to where the non-zero singular values begin)
SPARSE_SEARCH_ABOVE_CUT = 10.0

# ---- SOLVER (solver-perf)
# Decisions of core/solver.py, core/constraints.py and core/design.py. All values are
# dimensionless: the solver works in normalised variables and residuals (Tachi, Eq. 11
# rows divided by a reference fold rate, lengths by the mean edge).

#: (TINY, the floor of divisions and ratios, is defined above under ANALYSIS / KINEMATICS)
#: truncation threshold of the drag projection's pseudo-inverse: singular values of C below
#: this times its largest row norm are treated as zero (ε of K = C Cᵀ + ε² I). Between
#: machine precision (1e-16) and the residual target (1e-10) with room on both sides: the
#: redundant constraints of a solved state are singular to O(residual)
DRAG_RANK_REL = 1e-7
#: a LDLᵀ pivot above this times ε² cannot belong to a null direction of C, so the rank needs
#: no eigenvalue computation (a null direction y gives a pivot ≈ ε²/y_k² ≥ ε²)
PIVOT_CLEAR_REL = 1e6
#: an eigenvalue σ² + ε² of K above this times ε² counts in the rank (σ > 10 ε)
RANK_CUT_REL = 100.0
#: relative accuracy of the Lanczos eigenvalues used for the rank
LANCZOS_TOL = 1e-8
#: LM stops when U (a sum of squares of dimensionless residuals) is below this:
#: residuals ~1e-12, two orders under RESIDUAL_REL
LM_U_TOL = 1e-24
#: LM counts a relative decrease of U below this as "no progress" (3 in a row stop it)
LM_STALL_REL = 1e-13
#: the same for the intermediate closeness stages, which need not converge
LM_STAGE_STALL_REL = 1e-6
#: initial, smallest and largest LM damping λ
LM_LAMBDA0 = 1e-4
LM_LAMBDA_MIN = 1e-12
LM_LAMBDA_MAX = 1e12
#: LM scaling diag(JᵀJ) floored at this times its largest entry (keeps the damping regular
#: on columns the rows barely touch)
LM_DIAG_FLOOR_REL = 1e-10
#: Newton diverges when the residual exceeds this times the first one
NEWTON_BLOWUP = 1e3
#: the final Gauss–Newton polish of the initial solution runs only from residuals below this
#: (beyond it the LM result is not near a solution and the polish could wander)
POLISH_MAX_RESIDUAL = 1e-3
#: |w| below this times α everywhere: the solution is w = 0, no first-order mode
TRIVIAL_W_REL = 1e-6
#: a singular value of the centred vertices below this times the largest: the shape is
#: collapsed onto a line / plane
COLLAPSE_REL = 1e-6
#: a panel area below this times the squared mean edge: the panel collapsed
COLLAPSED_AREA_REL = 1e-8
#: first-order weight modes: singular values below this times the largest are zero
WEIGHT_MODE_REL = 1e-8
#: a rotation matrix entry this close to ±1 is treated as exactly ±1 (frame construction)
ROTATION_UNIT_ABS = 1e-12
#: Eq. 12 margin check: s_e w_e ≥ α (1 − this)
MARGIN_SLACK_REL = 1e-9
#: step 2 of the initial solution: the closeness weight μ starts here, is multiplied by the
#: decay per stage and set to 0 once below the minimum (Tachi §3, with the scale fixed)
CLOSENESS_START = 1e-2
CLOSENESS_DECAY = 1e-2
CLOSENESS_MIN = 1e-10
#: a drag step that makes an edge shorter than this times the mean edge is rejected
DRAG_MIN_EDGE_REL = 0.01

# ---- KIT (kit)
#: laser-kit geometry, in millimetres: lengths at or below this are zero (a kit's sheets are
#: 100–1000 mm and a laser resolves ~0.01 mm, so 1e-9 mm is rounding, never a feature)
KIT_LENGTH_ABS = 1e-9
#: a part placed on a sheet may touch the sheet's usable border within this (mm): rounding of
#: the rotation, far below any kerf
KIT_FIT_ABS = 1e-6
#: consecutive points of a laser path closer than this (mm) are one point: a laser spot is
#: ~0.1 mm wide, and readers that merge close points (Origami Simulator: 3 user units) would
#: otherwise report them
KIT_RESOLUTION = 0.05

# ---- EXAMPLES AND PATTERNS (patterns)
#: the example generators build their geometry exactly (to rounding): two quantities of a
#: construction that agree to this (relative, or radians for angles) are the same
EXACT_REL = 1e-9
#: snub dodecahedron generating point: Newton stops at this residual (unit sphere, so
#: absolute), accepts below NEWTON_ACCEPT_ABS, with central differences of step FD_STEP
NEWTON_STOP_ABS = 1e-15
NEWTON_ACCEPT_ABS = 1e-13
FD_STEP = 1e-7
#: a ray meets a row's circle only at a positive distance above this (unit-sized patterns)
RAY_HIT_MIN = 1e-12
#: triangulated_disk drops Delaunay slivers of less area than this (unit ring spacing)
SLIVER_AREA = 1e-3

# ---- FABRICATION AND FILES (io-export)
# Fabrication reads coordinates from files that carry 6-7 significant digits (FOLD, SVG), and
# cuts sheets to about 0.01 mm: its checks are looser than the solver's, never tighter.

#: a panel corner within this angle (radians) of 180 degrees is straight (files carry 6-7
#: digits): thick panels drop it when both sides get the same trims, 2D polygon tests treat
#: it as convex unless asked not to (fabrication.polygon)
STRAIGHT_CORNER_RAD = 1e-6
#: area slack of the point-in-triangle test of ear clipping and of a zero-area piece, times
#: the squared diagonal of the polygon (rounding of 2D coordinates, not a geometric decision)
POLYGON_AREA_REL = 1e-12
#: unfolding and nets: largest panel out-of-plane deviation accepted, times the model scale.
#: Looser than PLANARITY_REL (1e-6, the solver's and the analysis's decision): a panel read
#: from a file with 6-7 digits, or folded by the simulator, deviates by ~1e-6..1e-5, and
#: 1e-4 is 0.01 mm on a 100 mm sheet, below what a cutter resolves
FABRICATION_PLANAR_REL = 1e-4
#: unfolding: a pattern whose closure error (relative to the model scale) exceeds this is not
#: developable (the same reasoning: a developable file shows closure errors of ~1e-5)
FABRICATION_CLOSURE_REL = 1e-4
#: unfolding: largest |2 pi - angle sum| (radians) of a developable interior vertex read from
#: a file (defects of ~1e-6 rad from the rounding of the coordinates)
FABRICATION_DEFECT_ABS = 1e-4
#: not a tolerance: keeps a division by a norm, a length or a count finite when it is zero
DIVISION_GUARD = 1e-300
#: fabrication and file geometry: points, segments and planes closer than this times the size
#: of the model, the drawing or the solid are the same (duplicate segments of a DXF, touching
#: convex pieces of a net, the vertices of a thick-panel solid on its face planes). Far below
#: what a cutter resolves, far above the rounding of the constructions (~1e-15 relative)
COINCIDENT_REL = 1e-9
#: the relative rounding of a few double-precision operations on quantities of size 1: a
#: zero determinant of unit normals, a side of zero length, a flat coordinate, a straight turn
ROUNDOFF_REL = 1e-12
#: DXF kerf offsets: a miter whose two side normals sum to less than this (the outline turns
#: back on itself) is infinitely long and is cut off at the miter limit
NEAR_PARALLEL_ABS = 1e-15
#: a fold angle read from a file may pass ±180 degrees by this much (rounding in the file);
#: an angle within it of ±180 degrees is "folded flat"
FOLD_ANGLE_SLACK_DEG = 1e-6
#: ``check``: default tolerances for the meaning of a file: a letter against its dihedral
#: (degrees) and a panel's planarity (times the mean edge; files carry ~6 digits)
CHECK_ANGLE_DEG = 1e-3
CHECK_PLANARITY_REL = 1e-5
#: STEP (cadquery/OpenCASCADE): attempts to sew one solid, (vertex merge distance, sewing
#: tolerance), both relative to the solid's own size (its bounding-box diagonal), never the
#: model's. A tapered panel beside a steep bevel can have an edge of 1e-8..1e-6 of its size,
#: which OpenCASCADE's faces lose; the first attempt giving one closed valid shell is kept
STEP_SEW_ATTEMPTS = ((0.0, 1e-7), (0.0, 1e-5), (1e-6, 1e-7))
#: STEP: how far the CAD kernel's volume of a solid may differ from the polyhedron's,
#: relative (plus the volume swept by moving every face by the sewing tolerance)
STEP_VOLUME_REL = 1e-6
#: FOLD/OBJ writers: a 3D edge whose |dihedral| (radians) is below this is flat (letter F,
#: angle 0); the geometry of a computed state is exact to ~1e-12, a file's to ~1e-6, so an
#: edge folded by a visible amount is never called flat
FLAT_EDGE_RAD = 1e-9
#: SVG import: end points closer than this times the drawing's diagonal are one vertex.
#: Larger than MERGE_REL because drawing programs round coordinates to 3 decimals
#: (Illustrator, Inkscape) and accumulate relative path commands, so end points meant to
#: coincide differ by a few 1e-3 user units in real files (gaps of ~2e-5 of their size)
SVG_MERGE_REL = 1e-4

# ---- ANALYSIS SPEED (tess-speed)
# The folding evidence of the analysis (core/analysis/continuation.py).

#: a motion's displacement from the start grows in proportion to the fold: the last frame's
#: is 2 × the middle one's within this relative slack
JUMP_SLACK = 0.25
#: a folding simulation whose displacement from the start grew by less than this (relative)
#: while the fold doubled has stalled after a jump off its branch, and is stopped there:
#: BoxPleatTessellation's branches stall at 1.00004 and end at 1.00004 (a jump either way),
#: while a motion near flat-folded layers (box.fold) grows only 1.21× from frame 1 to 2 and
#: still 2.4× from the middle to the end, so the stricter proportionality is not asked early
JUMP_STALL = 0.05

# ---- FITTING (fitcore)
# Fitting a design to a target surface (core/fitting.py, core/targets.py, io/target.py).

#: a target triangle whose doubled area is below this times the target's size² is a sliver
#: of the tessellation (a seam or a pole) and is dropped; its normal means nothing
TARGET_SLIVER_REL = 1e-14
#: mesh targets: most sample points of the closest-point search tree (the spacing doubles
#: until they fit), and their spacing, at most this fraction of the target's size (a search
#: near the surface then visits a few dozen samples per point: 13 ms for 100 points on a
#: 1,300-triangle saddle whose ruled tessellation has slivers across the whole patch)
TARGET_MAX_SAMPLES = 400_000
TARGET_SAMPLE_SPACING_REL = 0.01
#: FreeCAD fit targets: the tessellation's chord error relative to the face's bounding-box
#: diagonal, and (STEP/BREP targets) the angular deflection (radians); 1e-4 of the face is
#: 20× below the 0.2 % the acceptance's fits are asked to reach at the finest
TARGET_TESSELLATION_REL = 1e-4
TARGET_TESSELLATION_ANGLE = 0.05
#: saddle closest points: Newton iterations on the two foot-point equations (quadratic
#: convergence from the point's own (x, y); 3–4 are enough near the patch) and the step,
#: relative to the patch size, below which it stops
SADDLE_NEWTON_ITERATIONS = 30
SADDLE_FOOT_REL = 1e-13
#: fit: stop when the largest vertex distance is this fraction of the target's size (the
#: acceptance of issue #17 asks for 2 %; the fit goes on to a tenth of that: beyond, a
#: 10 × 10 Miura on a saddle creeps, 0.27 % after 12 steps, 0.09 % after 400)
FIT_DISTANCE_REL = 2e-3
#: fit: budget in CPU seconds (time.process_time: user + system time of all the process'
#: threads, not wall-clock) and most drag steps (the acceptance asks for ≤ 10 s)
FIT_MAX_SECONDS = 10.0
FIT_MAX_ITERATIONS = 400
#: fit: the largest vertex motion asked for in one drag step, in mean edge lengths (the
#: Newton corrector of the drag step converges in 2–4 iterations up to about this)
FIT_MAX_STEP_REL = 0.2
#: fit: accepted steps without the RMS distance improving by FIT_STALL_REL (relative)
#: before the fit stops; the rigid alignment stops when its RMS improves by less than
#: FIT_STALL_REL × the target's size, or after FIT_ALIGN_ITERATIONS
FIT_PATIENCE = 5
FIT_STALL_REL = 1e-4
FIT_ALIGN_ITERATIONS = 50
#: fit: a rejected step halves the step fraction, an accepted one multiplies it by
#: FIT_GROW (up to 1); below FIT_MIN_FRACTION the fit gives up
FIT_GROW = 1.5
FIT_MIN_FRACTION = 1.0 / 64
#: fit: the fitted state's constraints are polished to this (dimensionless; round-off is
#: ~5e-15 on a 10 × 10 Miura): the folding simulation checks its motion at 1e-12 of the size
FIT_POLISH_RESIDUAL = 1e-13
#: fit: count the first-order modes (a dense SVD of ∂Eq. 11/∂W) up to this many vertices,
#: as the design recipes do
FIT_MODES_MAX_VERTICES = 3000

# ---- RIGIDITY SPEED (perf)
#: relative accuracy of the largest singular value of the rigidity matrix in its sparse
#: analysis: it only scales the rank cut (RANK_REL × σ_max), so 0.1 % moves the cut by 0.1 %
#: against gaps of 1e6 and more; a full-precision Lanczos run took 90 of the 100 s of the
#: 10,000-vertex Miura
BJ_SMAX_TOL = 1e-3
#: ARPACK's relative tolerance in the cross-check's shift-invert search (core/rigidity.py): the
#: null vectors converge far below it (they are amplified 1/|σ| times more than the rest) and
#: the singular values come from the Rayleigh–Ritz step, not from ARPACK; its default, machine
#: precision, spent hundreds of solves on clusters of equal singular values
BJ_LANCZOS_TOL = 1e-6

# ---- RESCH TRIANGLE (resch)
# The folding of the Resch triangle tessellation (core/examples/resch.py fold_resch).

#: the simulation leaves the flat state until its driver is folded this much (degrees); the
#: continuation in the mean valley angle takes over from there
RESCH_START_DEG = 1.0
#: largest step of the mean valley angle (degrees), halved when the corrector fails, down to
#: the smallest one before the motion is said to stop
RESCH_STEP_DEG = 3.0
RESCH_MIN_STEP_DEG = 0.05
#: Newton iterations of one corrector step (it contracts quadratically: 2–3 are used)
RESCH_NEWTON_ITERATIONS = 8
#: a crease within this many degrees of ±180° is folded flat: the motion ends there
RESCH_FLAT_FOLDED_DEG = 0.5

# ---- ANALYSIS SPEED, ROUND 2 (tess)
# Block inverse iteration for the sparse first order (core/kinematics/hinge.py).

#: block iterations before the Ritz values are compared (the first comparison is after
#: BLOCK_ITERATIONS_MIN − 1 and BLOCK_ITERATIONS_MIN solves), and the most tried before the
#: Lanczos search takes over. On BoxPleatTessellation the zero singular values are 1e-7 of
#: σ_max after one solve, 1e-14 after two, 2e-15 (rounding) after three
BLOCK_ITERATIONS_MIN = 2
BLOCK_ITERATIONS_MAX = 6
#: a Ritz value between the cut and the search limit has settled when it moved by at most
#: this (relative) in one iteration: the count at the cut cannot change any more
BLOCK_RITZ_STABLE = 1e-2
#: the block's Ritz values are counted from the eigenvalues of its k × k Gram matrix (cheap)
#: only when the cut is above this × σ_max: those resolve √eps · σ_max ≈ 1.5e-8 σ_max, so
#: three decades of margin; below it the SVD of C·Q counts
BLOCK_GRAM_CUT = 1e-5

# The folding corrector (core/folding.py).

#: a Newton step of the corrector that moved the vertices by at most this × the model scale
#: leaves the Jacobian nearly unchanged: the next iteration tries the factorisation of the
#: normal equations it has (a chord step) before factorising again
FOLD_CHORD_STEP_REL = 1e-4
#: a chord step is kept when it cut the residual at least this much (a Newton step near the
#: solution cuts it 10⁻⁴–10⁻⁵ on the real files); otherwise it is made again with a fresh
#: factorisation, so a stale factor never slows the corrector down or fails it
FOLD_CHORD_CONTRACTION = 1e-2
#: relative slack when comparing step sizes made by repeated halving (rounding only)
STEP_SIZE_SLACK = 1e-9

# The stress test of the sparse first order (core/kinematics/second_order.py).

#: the second-order closure vectors projected on the left null space of C keep the directions
#: of their singular values above this × the largest: below it is the rounding of the
#: projection (its least squares are accurate to ~1e-13 of the vectors' size), not a form
PROJECTED_FORM_DROP = 1e-10

# ---- KIT NESTING (nest2)
#: a part slid to contact stops this far (mm) short of it: the spacing stays exact (at or
#: above the material's spacing) whatever the rounding of the contact distance
KIT_SLIDE_SLACK = 1e-7
#: a round of sliding that moves the part less than this (mm) ends the sliding
KIT_SLIDE_MIN = 0.01

# ---- FIRST-ORDER MODE COUNT, DRAG PANEL (guidrag)
#: weight_nullity: up to this many foldlines the dense SVD (values only) is cheap (< 0.05 s)
NULLITY_SPARSE_MIN = 400
#: weight_nullity: the dense SVD's size limit (weight_modes' own dense_limit)
NULLITY_DENSE_MAX = 4000
#: weight_nullity: relative accuracy of the Lanczos estimate of s_max² (the cut moves by
#: half of it; a count needs s_max to a few digits, never to rounding)
NULLITY_LANCZOS_TOL = 1e-6
#: weight_nullity: shift σ of the Gram matrix's factor, times λ_max (AᵀA + σI is positive
#: definite for a singular A; the Rayleigh–Ritz step on A removes its effect on the values)
NULLITY_SHIFT_REL = 1e-10
#: weight_nullity: smallest Gram eigenpairs asked for first (doubled while all are below the cut)
NULLITY_FIRST_MODES = 6
#: weight_nullity: a wider null space than this is counted by the dense SVD
NULLITY_SPARSE_MAX_MODES = 200
#: weight_nullity: a Ritz value this factor either side of the cut is ambiguous: dense SVD
NULLITY_AMBIGUOUS = 100.0
#: the drag panel's steps (up to a quarter of a mean edge while the cursor runs ahead) need
#: 5–9 Newton iterations with the cached factor of K; the solver's default limit (4) would
#: refactorise K for nearly every one (1,024 V: 127 ms against 31 ms CPU per step)
DRAG_PANEL_CHORD_ITERATIONS = 10

# ---- DRAG (drag)
#: a drag displacement d0 (V, 3) is a weighted translation w vᵀ when it differs from that
#: product by at most this times |v|: rounding of the weights only (core/drag.py _DragPath)
DRAG_PATTERN_REL = 1e-12
#: the secant predictor of a drag path is used when the step direction is within ≈ 8° of the
#: previous step's (cosine ≥ 0.99); a choice, not tuned: the corrections are extrapolated
#: along the path's length only, so a turn starts the history again
DRAG_SECANT_COS = 0.99
#: a drag path's secant start with a residual under this times the step's tolerance is taken
#: without evaluating the plain (projected) start: one chord correction (≈ 10⁻²–10⁻³
#: contraction) brings it under the tolerance
DRAG_SECANT_GOOD = 100.0

# ---- GUI DRAG AT THE SCREEN'S RATE (guidrag)
#: Coin stores points as float32: a point read back from an SoMFVec3f equals the float64
#: one written to this relative precision (float32's 2⁻²⁴ ≈ 6e-8, with room)
COIN_FLOAT_REL = 1e-6

# ---- FIT TIME LIMIT (mendcore)
#: mesh targets: most (point, sample) or (point, triangle) pairs handled at once by
#: closest_points; 100 points near the centre of a 32,000-triangle sphere made 19 M pairs
#: in one go (3.2 CPU s and 300 MB per call); in chunks of this the memory stays ~100 MB
TARGET_PAIRS_CHUNK = 1_000_000

# ---- DRAG RESCALE (dragfix)
#: after the Eq. 12 rescaling of W has pushed a drag step's residual over its tolerance (the
#: homogeneous rows grow by the factor k, or k²), the chord corrector is run again to this
#: fraction of the tolerance: well under it, so that the second rescaling (a factor
#: 1 + O(residual)) cannot push it back over
DRAG_RESCALE_TARGET = 0.1

# ---- KIT NESTING ORDER (coordinator, session 6)
#: the nesting places parts largest first; areas (mm²) are compared rounded to this many
#: decimals, so a panel and its mirror image (equal areas up to rounding) keep the parts' own
#: order: a 4e-14 mm change of a folded Miura had swapped them and put 9 instead of 10 parts
#: on the first sheet
KIT_AREA_DIGITS = 6

# ---- COMMAND LINE (cliux)
#: ``fold --to A`` is refused when every fold angle of the start is within this many degrees
#: of A (a flat sheet with --to 0): a motion from A to A would be frames equal to the start.
#: Far above the rounding of a file's coordinates, far below any step a user asks for
FOLD_CLI_SAME_ANGLE_DEG = 1e-6

# ---- ANALYSIS TIME AND DETERMINISTIC BRANCHES (ancliff)
#: weight_nullity's check for a null direction the Lanczos search did not return: this many
#: random vectors, this many inverse-iteration steps with the shifted factor (each step
#: amplifies a missed null vector (λ/shift)-fold over the values above the cut)
NULLITY_CHECK_BLOCK = 4
NULLITY_CHECK_STEPS = 2
#: branch rates (max |rate| = 1) that agree to this (relative) are the same number for the
#: deterministic choices: the driver is the lowest-index foldline within it of the largest
#: |rate| (core/linalg.py largest_entry), and branches of equal sign agreement are ordered
#: on their rates rounded to it (core/kinematics/second_order.py branch_order), never on
#: residuals or signs that rounding decides. Far above round-off (1e-16 × the condition of
#: the cone's Jacobian), far below any difference of real branches
BRANCH_TIE_REL = 1e-6

# ---- DRAG CORRECTOR (dragpath)
#: the Anderson mixing of the drag corrector (core/drag.py _AndersonHistory) solves the
#: normal equations of a least-squares problem in the differences of the last residuals;
#: eigenvalues of their Gram matrix under this fraction of the largest are cut (singular
#: values of the differences under 1e-6 of the largest: nearly parallel differences, the
#: late iterations of a converged run, whose residuals differ by rounding)
DRAG_ANDERSON_RCOND = 1e-12

# ---- FRONT ENDS AND FILES (mends8)
#: Origami Simulator SVG: coordinates are written on a binary grid of 2^-N of the drawing's
#: extent so that the products of two coordinate differences, and their difference, are
#: exact in double precision (2N + 1 <= 53 significand bits). Its importer intersects every
#: pair of lines; two collinear creases that meet at a vertex, with 17-digit coordinates off
#: the line by round-off, gave a ratio of two round-off-sized numbers and a new vertex
#: inside one of them ("1 redundant vertices found"); exact, the two lines meet at their
#: shared end or are parallel. 2^-26 (1.5e-8) of the extent is finer than the float32 a
#: browser keeps of an SVG length
SVG_EXACT_GRID_BITS = 26

# ---- FOLDING BACK TO FLAT (foldflat)
#: a motion asked to fold its driver back to 0 lands on the flat state when every fold of
#: its last state is within this many degrees of 0: the driver's corrector holds only the
#: driver at 0, and near the flat state (where the branches of a pattern meet) the other
#: folds stop up to √(residual tolerance) or a step's O(h²) predictor error away (0.0145°
#: for a generalised Miura folded back from 120°). Far below any fold a motion keeps
FOLD_FLAT_END_DEG = 1.0

# ---- TARGET TESSELLATION AND FIT REPORT (fitfix)
#: STEP/BREP/FreeCAD targets are meshed scaled so that the whole target's bounding-box
#: diagonal is this long, then scaled back: OpenCASCADE's mesher is not scale invariant (its
#: own absolute tolerances): a sphere face asked for 1e-4 of its size gave 32,204 triangles at
#: radius 5, 290,570 (20 CPU s) at radius 0.1 and did not finish at radius 0.01
TARGET_MESH_SCALE = 100.0
#: STEP/BREP targets: the chord error asked of the tessellation relative to the WHOLE
#: target's bounding-box diagonal (one value for all the file's faces, so a tiny fillet face
#: is meshed coarsely instead of by its own size); the acceptance saddle gets 1,340 triangles
#: (1,292 before) and the fitted distances stay within 1e-3 of the target's size
TARGET_FILE_TESSELLATION_REL = 5e-4
#: (the FreeCAD fit meshes one face at TARGET_TESSELLATION_REL of its size, scaled the same
#: way, and raises a finer Tolerance to that: at 3e-5 a sphere face needs 201,556 triangles,
#: 12 CPU s, at 1e-5 it did not finish in 60 s)
#: most triangles of a target's tessellation: a file (or face) that needs more is refused
#: with one error naming the face (a fit's closest-point search on 32,000 triangles takes
#: ~0.1 CPU s per step)
TARGET_MAX_TRIANGLES = 200_000
#: fit report: warn when the fitted points' bounding-box diagonal is below this fraction of
#: the target's (the distances are then small relative to the target whatever the shape: the
#: design lies on a small part of it), and when the rigid alignment moved the design's
#: centroid by more than FIT_FAR_MOVE_REL × the design's own size
FIT_SMALL_COVER = 0.1
FIT_FAR_MOVE_REL = 10.0
