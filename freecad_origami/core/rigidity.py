"""Independent check of flexibility claims with a bar-and-joint model (docs/method.md §6).

Nothing here uses the solver or the hinge formulation (Eq. 11): a panel surface is turned
into a bar-and-joint framework whose panels are rigid bodies, and its rigidity matrix is
analysed directly. The notions are named as in rigidity theory:

* A *first-order flex* (infinitesimal motion) of a framework with joints p_i and bars ij is
  a velocity q with (p_i − p_j)·(q_i − q_j) = 0 for every bar, i.e. R q = 0 with R the
  rigidity matrix. *Trivial* flexes are restrictions of rigid-body motions (6 when the
  joints span a plane or 3D, 5 for a collinear set, 3 for a single joint).
* A *self-stress* is ω (one number per bar) with Σ_j ω_ij (p_i − p_j) = 0 at every joint,
  i.e. Rᵀω = 0.
* first-order modes = 3n − trivial − rank R, self-stresses = #bars − rank R.
* *Shaky is not flexible*: a first-order mode that pairs with a self-stress of non-zero
  stress energy Σ ω_ij |q_i − q_j|² does not extend to second order
  (:func:`stress_test_second_order`).

The panel model (:func:`bar_joint_framework`): bars on all panel edges; a triangle is rigid
as it is; a panel with k ≥ 4 vertices gets all its diagonals *and* one extra joint off its
plane (centroid + ``apex_fraction`` × mean edge × normal) joined to all its vertices. Bracing
with diagonals alone leaves out-of-plane flexes of coplanar joints (spurious mechanisms of
the surrogate); the apex removes them.

Numerics: rows of R are normalised to unit bar direction, so the singular values are
dimensionless. Frameworks with ≤ :data:`DENSE_MAX_COLUMNS` (900) columns use a dense SVD
(≈ 10 ms for the snub dodecahedron's 216; the cost grows as N³ — measured on a loaded
2-core machine: 1263 columns 3 s dense vs 0.5 s sparse, 2775 columns ~50 s vs 1.3 s, hence
a lower threshold than the ~3000 first planned);
larger ones use the sparse eigensolver ``eigsh`` on RᵀR in shift-invert mode (σ slightly
below 0), growing the number of requested eigenpairs until the cut is found, followed by
a Rayleigh–Ritz step (SVD of R V) that recovers the small singular values of R directly
instead of as square roots of tiny eigenvalues (:func:`_small_right_singular`). What makes the sparse path fast (issue 16; 10,000-vertex Miura 100 s → 3–4 s
on the loaded 2-core machine): σ_max, which only scales the cut, is a 0.1 % Lanczos
estimate; ARPACK runs at a loose tolerance (the null vectors converge far below it, the
values come from the Rayleigh–Ritz step); the factor of RᵀR − σI is ordered by nested
dissection of the joint graph (three columns per joint) rather than of the 3n-column pattern;
the framework is built per panel size with numpy, not per panel. The rank is cut where s < ``rank_tol``·s_max
(default :data:`~freecad_origami.tolerances.RANK_REL`); the report gives the singular values
around the cut and the gap ratio, so a claim is never only a count (docs/method.md §6, §14.3).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .. import tolerances as tol
from ..errors import OrigamiError
from ..results import Result, jsonable
from .sparse_spd import ND_MIN, nested_dissection, small_singular

__all__ = [
    "bar_joint_framework", "rigidity_matrix", "trivial_motions", "analyse_framework",
    "first_order_analysis", "stress_test_second_order", "RigidityReport", "SecondOrderReport",
    "DENSE_MAX_COLUMNS",
]

#: frameworks with at most this many columns (3 × joints) use a dense SVD
DENSE_MAX_COLUMNS = 900
#: the sparse search starts with (trivial motions + this many) singular pairs and doubles the
#: number until one lies past the cut: most surfaces have few flexes, and each pair asked for
#: costs shift-invert solves (10,000-vertex Miura: 33 solves for 10 pairs, 48 for 18)
SPARSE_EXTRA = 4
#: leaf size (joints) of the joint-graph nested dissection (:func:`_joint_ordering`)
JOINT_LEAF = 32
#: from this many columns on the sparse factor is ordered by :func:`_joint_ordering`; below,
#: SPDFactor's own choice (SuperLU's minimum degree is as good there)
JOINT_ORDERING_MIN = ND_MIN


# ------------------------------------------------------------------------ framework
def bar_joint_framework(surface, apex_fraction=0.5, brace="apex"):
    """Bar-and-joint framework of a panel surface with rigid panels.

    Parameters
    ----------
    surface : Surface
    apex_fraction : float
        The apex joint of a panel with k ≥ 4 vertices sits at centroid + apex_fraction ×
        (mean edge length of the surface) × unit normal.
    brace : "apex", "diagonals" or "none"
        ``"apex"`` (default): diagonals plus apex joint (rigid panels). ``"diagonals"``:
        diagonals only (coplanar joints keep out-of-plane flexes — for demonstration).
        ``"none"``: panel edges only.

    Returns
    -------
    points : (n, 3) array
        The surface's vertices followed by one apex joint per panel with ≥ 4 vertices.
    bars : (m, 2) int array
        Unique bars, i < j.
    n_original : int
        Number of surface vertices (the first rows of ``points``).
    """
    if brace not in ("apex", "diagonals", "none"):
        raise OrigamiError(f"bar_joint_framework: unknown brace {brace!r} "
                           "(use 'apex', 'diagonals' or 'none')")
    X = np.asarray(surface.vertices, dtype=float)
    n0 = len(X)
    bars = [np.asarray(surface.edges, dtype=np.int64).reshape(-1, 2)]
    apexes = np.zeros((0, 3))
    if brace != "none":
        h = float(apex_fraction) * float(surface.scale)
        panels = surface.panels
        sizes = np.fromiter((len(p) for p in panels), dtype=np.int64, count=len(panels))
        braced = np.flatnonzero(sizes >= 4)
        # apex joint of braced panel f: n0 + (its place among the braced panels)
        apex_of = np.full(len(panels), -1, dtype=np.int64)
        apex_of[braced] = n0 + np.arange(len(braced))
        for k in np.unique(sizes[braced]):      # one vectorised block per panel size
            fs = braced[sizes[braced] == k]
            V = np.array([panels[f] for f in fs], dtype=np.int64).reshape(len(fs), k)
            iu, ju = np.triu_indices(k, 2)
            keep = ~((iu == 0) & (ju == k - 1))  # (0, k-1) is a panel edge
            bars.append(np.stack([V[:, iu[keep]], V[:, ju[keep]]], axis=-1).reshape(-1, 2))
            if brace == "apex":
                bars.append(np.stack([V, np.repeat(apex_of[fs][:, None], k, axis=1)],
                                     axis=-1).reshape(-1, 2))
        if brace == "apex" and len(braced):
            apexes = (np.asarray(surface.panel_centroids)[braced]
                      + h * np.asarray(surface.panel_normals)[braced])
    B = np.vstack(bars)
    B = np.sort(B, axis=1)
    B = np.unique(B, axis=0)
    points = np.vstack([X, apexes])
    return points, B, n0


def rigidity_matrix(points, bars, normalize=False):
    """The rigidity matrix R (#bars × 3n, CSR): row b = bar (i, j) holds d = p_i − p_j in
    the columns of joint i and −d in those of joint j (divided by |d| if ``normalize``)."""
    P = np.asarray(points, dtype=float)
    B = np.asarray(bars, dtype=np.int64).reshape(-1, 2)
    n = len(P)
    d = P[B[:, 0]] - P[B[:, 1]]
    if normalize:
        L = np.linalg.norm(d, axis=1)
        if (L <= 0).any():
            b = int(np.flatnonzero(L <= 0)[0])
            raise OrigamiError(f"bar {b} {tuple(B[b])} has zero length")
        d = d / L[:, None]
    m = len(B)
    rows = np.repeat(np.arange(m), 6)
    cols = np.column_stack([3 * B[:, 0], 3 * B[:, 0] + 1, 3 * B[:, 0] + 2,
                            3 * B[:, 1], 3 * B[:, 1] + 1, 3 * B[:, 1] + 2]).ravel()
    data = np.column_stack([d, -d]).ravel()
    return sp.csr_matrix((data, (rows, cols)), shape=(m, 3 * n))


def trivial_motions(points):
    """Orthonormal basis (3n × t) of the rigid-body velocities of the joints: t = 6 when
    they span a plane or 3D, 5 when collinear, 3 for a single point."""
    P = np.asarray(points, dtype=float)
    n = len(P)
    c = P - P.mean(axis=0)
    T = np.zeros((3 * n, 6))
    for k in range(3):
        T[k::3, k] = 1.0
        w = np.zeros(3)
        w[k] = 1.0
        T[:, 3 + k] = np.cross(w, c).ravel()
    U, s, _ = np.linalg.svd(T, full_matrices=False)
    cut = max(s[0], 1.0) * tol.BJ_TRIVIAL_REL
    return U[:, s > cut]


# ---------------------------------------------------------------------------- report
@dataclass(kw_only=True)
class RigidityReport(Result):
    """Result of a first-order rigidity analysis of a bar-and-joint framework.

    Attributes
    ----------
    n_joints, n_bars, n_original : int
        Joints, bars, and how many joints are surface vertices (the first ones).
    rank : int
        Numerical rank of the (row-normalised) rigidity matrix.
    trivial : int
        Dimension of the rigid-body motions (6, 5 collinear, 3 single joint).
    first_order_modes : int
        3n − trivial − rank: non-trivial first-order flexes.
    self_stresses : int
        #bars − rank.
    singular_values : ndarray
        Up to ``n_singular`` (12) singular values, ascending, in a window around the cut,
        including the 3n − #bars structural zeros when the matrix is wide.
    cut_value, gap_ratio : float
        The threshold used, and s_first_kept / s_last_dropped (large = clear rank decision;
        ``inf`` when nothing was dropped or the dropped ones are exact zeros).
    modes : ndarray (first_order_modes, n_original, 3)
        Orthonormal basis of the non-trivial flexes (orthogonal to the trivial motions, over
        all joints), restricted to the surface vertices.
    modes_full : ndarray (first_order_modes, n_joints, 3)
        The same flexes on all joints (apex joints included).
    stresses : ndarray (self_stresses, n_bars) or None
        Orthonormal basis of the self-stresses of the row-normalised matrix, i.e. bar forces
        ω_ij·|p_i − p_j| (ω the force densities); None when not computed (sparse default).
    method : str
        "dense" or "sparse".
    seconds : float
        Wall time of the analysis.
    """
    n_joints: int
    n_bars: int
    n_original: int
    rank: int
    trivial: int
    first_order_modes: int
    self_stresses: int
    singular_values: np.ndarray
    cut_value: float
    gap_ratio: float
    modes: np.ndarray
    modes_full: np.ndarray
    stresses: np.ndarray | None
    method: str
    seconds: float
    points: np.ndarray = field(repr=False, default=None)
    bars: np.ndarray = field(repr=False, default=None)

    #: the bases and the framework stay out of the JSON (``summary()`` is the short form)
    _json_exclude = ("modes", "modes_full", "stresses", "points", "bars")

    @property
    def infinitesimally_rigid(self):
        """True if there is no non-trivial first-order flex."""
        return self.first_order_modes == 0

    def summary(self):
        """A short JSON-ready dict (through :func:`~freecad_origami.results.jsonable`)."""
        return jsonable({
            "joints": self.n_joints, "bars": self.n_bars, "rank": self.rank,
            "trivial": self.trivial, "first_order_modes": self.first_order_modes,
            "self_stresses": self.self_stresses,
            "smallest_singular_values": [float(x) for x in self.singular_values],
            "cut_value": float(self.cut_value), "gap_ratio": float(self.gap_ratio),
            "method": self.method, "seconds": float(self.seconds),
        })


def _gap(s_sorted_asc, n_zero):
    """Ratio between the smallest kept and the largest dropped singular value."""
    if n_zero == 0 or n_zero >= len(s_sorted_asc):
        return float("inf")
    lo = s_sorted_asc[n_zero - 1]
    hi = s_sorted_asc[n_zero]
    return float("inf") if lo <= 0 else float(hi / lo)


def _dense(R, cut_rel, want_stresses):
    A = R.toarray()
    m, N = A.shape
    # tall (m ≥ N): the thin SVD already holds the full right basis; the left null space
    # (self-stresses) is the complement of the leading left vectors (complete QR, cheaper
    # than a full U). Wide: the full SVD is small (m < N).
    U, s, Vt = np.linalg.svd(A, full_matrices=(m < N))
    smax = float(s[0]) if len(s) else 0.0
    cut = cut_rel * smax
    rank = int((s > cut).sum())
    null = Vt[rank:].T  # N × (N − rank)
    # ascending list of singular values padded with structural zeros for wide matrices
    s_all = np.concatenate([np.zeros(max(0, N - m)), np.sort(s)])
    stresses = None
    if want_stresses:
        if m < N or rank == 0:
            stresses = U[:, rank:].T.copy() if m < N else np.eye(m)
        else:
            Q, _ = np.linalg.qr(U[:, :rank], mode="complete")
            stresses = Q[:, rank:].T.copy()
    return rank, null, s_all, cut, stresses


def _joint_ordering(n_joints, bars):
    """Fill-reducing order of the 3n columns of RᵀR: nested dissection of the joint graph (the
    bars), each joint's three columns kept together. On the 10,000-vertex Miura (19,801
    joints) it takes about a sixth of the time of the same dissection of the 59,403-column
    pattern, which is what the cross-check spent most of its time on."""
    B = np.asarray(bars, dtype=np.int64).reshape(-1, 2)
    G = sp.coo_matrix((np.ones(2 * len(B)), (np.r_[B[:, 0], B[:, 1]], np.r_[B[:, 1], B[:, 0]])),
                      shape=(n_joints, n_joints)).tocsr()
    pj = nested_dissection(G, leaf=JOINT_LEAF)
    return (3 * pj[:, None] + np.arange(3)).ravel()


def _largest_singular(M):
    """Largest singular value of R from its Gram matrix M = RᵀR. It only scales the rank cut,
    so a Lanczos estimate to :data:`~freecad_origami.tolerances.BJ_SMAX_TOL` is enough (the
    full-precision one took 90 s of the 100 s the 10,000-vertex Miura took); the Gershgorin bound if ARPACK
    does not converge."""
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh
    v0 = np.random.default_rng(0).standard_normal(M.shape[0])
    try:
        lmax = float(eigsh(M, k=1, which="LA", tol=tol.BJ_SMAX_TOL, v0=v0,
                           return_eigenvectors=False)[0])
    except ArpackNoConvergence:  # pragma: no cover - not met on the test models
        lmax = float(abs(M).sum(axis=1).max())
    return np.sqrt(max(lmax, 0.0))


def _small_right_singular(A, k0, s_stop, perm=None):
    """Right singular pairs of the sparse A for all singular values below ``s_stop``
    (:func:`~freecad_origami.core.sparse_spd.small_singular`: shift-invert Lanczos on AᵀA,
    then the Rayleigh–Ritz SVD of A·Q; σ = −BJ_SHIFT × the Gershgorin bound of AᵀA, ``perm``
    the ordering of its factor). Returns (s ascending, V with matching columns).

    ARPACK is asked for :data:`~freecad_origami.tolerances.BJ_LANCZOS_TOL` only: the null
    vectors, amplified 1/|σ| times more than any other direction, converge long before, and
    the Rayleigh–Ritz step computes the values themselves; at full precision ARPACK spent
    hundreds of solves on the clusters of equal singular values of symmetric surfaces (the
    2,562-vertex sphere: 216 solves for k = 18 against 52 for k = 10 at the loose tolerance,
    the same null space to rounding and the same first kept value)."""
    M = A.T @ A
    scale = float(abs(M).sum(axis=1).max()) or 1.0
    return small_singular(A, k0=k0, s_stop=s_stop, sigma=-tol.BJ_SHIFT * scale, AtA=M,
                          perm=perm, tol=tol.BJ_LANCZOS_TOL)


def _sparse(R, cut_rel, want_stresses, k_hint, perm=None):
    m, N = R.shape
    smax = _largest_singular((R.T @ R).tocsr())
    cut = cut_rel * smax
    s_stop = max(100.0 * cut, tol.BJ_SEARCH_FLOOR * smax)
    s_small, V = _small_right_singular(R, k_hint, s_stop, perm)
    nullity = int((s_small <= cut).sum())
    if nullity == len(s_small):  # pragma: no cover - eigsh did not reach past the cut
        raise OrigamiError("sparse rigidity analysis: could not resolve the null space")
    rank = N - nullity
    null = V[:, :nullity]
    stresses = None
    if want_stresses and m - rank > 0:
        ss, Z = _small_right_singular(R.T.tocsr(), m - rank + 6, s_stop)
        stresses = Z[:, :m - rank].T.copy()
    elif want_stresses:
        stresses = np.zeros((0, m))
    return rank, null, s_small, cut, stresses


def analyse_framework(points, bars, n_original=None, *, rank_tol=None, method="auto",
                      stresses=None, n_singular=12):
    """First-order analysis of a bar-and-joint framework (see :class:`RigidityReport`).

    Parameters
    ----------
    rank_tol : float, optional
        Relative rank threshold: singular values ≤ rank_tol × s_max count as zero
        (default :data:`tolerances.RANK_REL`). Use a larger value (a millionth) for
        coordinates read from files with 6–7 digits (docs/method.md §14.3) and check ``gap_ratio``.
    method : "auto", "dense" or "sparse"
        "auto" uses dense for ≤ :data:`DENSE_MAX_COLUMNS` columns.
    stresses : bool, optional
        Compute a self-stress basis (default: True for dense, False for sparse).
    """
    t0 = time.perf_counter()
    P = np.asarray(points, dtype=float)
    B = np.asarray(bars, dtype=np.int64).reshape(-1, 2)
    n = len(P)
    n_original = n if n_original is None else int(n_original)
    N = 3 * n
    cut_rel = tol.RANK_REL if rank_tol is None else float(rank_tol)
    R = rigidity_matrix(P, B, normalize=True)
    if method == "auto":
        method = "dense" if N <= DENSE_MAX_COLUMNS else "sparse"
    if method not in ("dense", "sparse"):
        raise OrigamiError(f"analyse_framework: unknown method {method!r}")
    T = trivial_motions(P)
    t = T.shape[1]
    if len(B) == 0:
        rank, null, s_all, cut, S = 0, np.eye(N), np.zeros(N), 0.0, np.zeros((0, 0))
    elif method == "dense":
        rank, null, s_all, cut, S = _dense(R, cut_rel, True if stresses is None else stresses)
    else:
        perm = _joint_ordering(n, B) if N >= JOINT_ORDERING_MIN else None
        rank, null, s_all, cut, S = _sparse(R, cut_rel, bool(stresses), t + SPARSE_EXTRA, perm)
    nullity = N - rank
    n_modes = nullity - t
    if n_modes < 0:  # pragma: no cover - numerical inconsistency
        raise OrigamiError(f"rigidity analysis: null space ({nullity}) smaller than the "
                           f"trivial motions ({t}); rank_tol {cut_rel:g} is too large")
    # non-trivial flexes: the part of the null space orthogonal to the trivial motions
    if n_modes > 0:
        Nm = null - T @ (T.T @ null)
        U, sv, _ = np.linalg.svd(Nm, full_matrices=False)
        modes_full = U[:, :n_modes].T.reshape(n_modes, n, 3)
    else:
        modes_full = np.zeros((0, n, 3))
    n_zero = int((s_all <= cut).sum())
    lo = max(0, min(n_zero - n_singular // 2, len(s_all) - n_singular))
    shown = s_all[lo:lo + n_singular]
    return RigidityReport(
        n_joints=n, n_bars=len(B), n_original=n_original, rank=rank, trivial=t,
        first_order_modes=n_modes, self_stresses=len(B) - rank,
        singular_values=np.asarray(shown, dtype=float), cut_value=float(cut),
        gap_ratio=_gap(s_all, n_zero), modes=modes_full[:, :n_original, :].copy(),
        modes_full=modes_full, stresses=S, method=method,
        seconds=time.perf_counter() - t0, points=P, bars=B)


def first_order_analysis(surface, *, rank_tol=None, apex_fraction=0.5, brace="apex",
                         method="auto", stresses=None):
    """First-order rigidity of a panel surface through its bar-and-joint model.

    Builds :func:`bar_joint_framework` (rigid panels by default) and returns
    :func:`analyse_framework`'s :class:`RigidityReport`. A folding mechanism of the origami
    with rigid panels appears as ``first_order_modes ≥ 1``; e.g. the folded Miura-ori has
    exactly one, the convex snub dodecahedron none (Cauchy–Dehn).
    """
    points, bars, n0 = bar_joint_framework(surface, apex_fraction=apex_fraction, brace=brace)
    return analyse_framework(points, bars, n0, rank_tol=rank_tol, method=method,
                             stresses=stresses)


# ----------------------------------------------------------------------- second order
@dataclass(kw_only=True)
class SecondOrderReport(Result):
    """Second-order (stress) test of the first-order flexes (docs/method.md §6).

    Attributes
    ----------
    energies : ndarray (n_stresses, a, a)
        Q_k[a, b] = Σ_bars ω^k_ij (q^a_i − q^a_j)·(q^b_i − q^b_j): the stress-energy form of
        self-stress k (orthonormal basis) on the non-trivial flex space (basis modes a, b).
    residual : float
        min over unit flex coefficients c of sqrt(Σ_k (cᵀ Q_k c)²) / threshold-free scale:
        the smallest "obstruction" a first-order flex meets. A flex c extends to a
        second-order flex iff cᵀQ_k c = 0 for every stress k (Rq' = −R(q)q is solvable iff
        q's stress energy vanishes for all self-stresses), so residual ≈ 0 means some flex
        extends (finite flexibility is then *possible*, not proven), residual > threshold
        means none does: **second-order rigid** (shaky but not flexible).
    best_flex : ndarray (a,)
        The flex coefficients reaching ``residual`` (the most extendable direction).
    verdict : str
        "rigid" (no non-trivial flex), "second-order rigid", "prestress stable" (also
        second-order rigid: some stress form is definite on the flex space), or
        "second-order flexible" (some flex passes the test; use continuation to decide).
    threshold : float
        The zero threshold for energies, relative to the stresses' and flexes' magnitudes.
    """
    energies: np.ndarray
    residual: float
    best_flex: np.ndarray
    verdict: str
    threshold: float


def stress_test_second_order(report, rel=tol.BJ_STRESS_REL, restarts=24, seed=0):
    """Stress-energy test Σ ω_ij |q_i − q_j|² of the report's first-order flexes.

    For each flex direction c (unit coefficients on ``report.modes_full``) the energies
    e_k(c) = cᵀ Q_k c over the self-stress basis are computed; the flex extends to second
    order iff all vanish. The minimum of Σ_k e_k(c)² over the unit sphere is found
    exactly for one or two modes (closed form / dense scan + polish) and by BFGS from
    ``restarts`` seeded random starts otherwise (a local search: "second-order rigid" is then
    strong evidence, not a proof). Needs ``report.stresses`` (dense analysis or
    ``stresses=True``).
    """
    from scipy.optimize import minimize
    na = report.first_order_modes
    if na == 0:
        return SecondOrderReport(energies=np.zeros((0, 0, 0)), residual=0.0,
                                 best_flex=np.zeros(0), verdict="rigid", threshold=0.0)
    if report.stresses is None:
        raise OrigamiError("stress_test_second_order: the report has no self-stress basis "
                           "(analyse with stresses=True)")
    P, B = report.points, report.bars
    d = P[B[:, 0]] - P[B[:, 1]]
    L = np.linalg.norm(d, axis=1)
    W = report.stresses / L[None, :]  # stresses of the normalised matrix → force densities
    Q = report.modes_full  # (a, n, 3)
    dq = Q[:, B[:, 0], :] - Q[:, B[:, 1], :]  # (a, m, 3)
    G = np.einsum("amx,bmx->mab", dq, dq)  # per bar Gram of relative velocities
    E = np.einsum("km,mab->kab", W, G) if len(W) else np.zeros((0, na, na))
    mag = float(np.abs(W).max()) * float(np.einsum("amx,amx->m", dq, dq).max()) if len(W) else 0.0
    thr = rel * max(mag, tol.EPS)
    if len(E) == 0:
        return SecondOrderReport(energies=E, residual=0.0, best_flex=np.eye(na)[0],
                                 verdict="second-order flexible", threshold=thr)

    def f(c):
        c = c / np.linalg.norm(c)
        e = np.einsum("a,kab,b->k", c, E, c)
        return float(e @ e)

    def grad(c):
        nrm = np.linalg.norm(c)
        u = c / nrm
        e = np.einsum("a,kab,b->k", u, E, u)
        g = 4 * np.einsum("k,kab,b->a", e, E, u)
        return (g - (g @ u) * u) / nrm

    if na == 1:
        best = np.ones(1)
    else:
        starts = []
        if na == 2:
            t = np.linspace(0, np.pi, 721)
            vals = [f(np.array([np.cos(x), np.sin(x)])) for x in t]
            i = int(np.argmin(vals))
            starts.append(np.array([np.cos(t[i]), np.sin(t[i])]))
        rng = np.random.default_rng(seed)
        starts += list(np.eye(na)) + list(rng.normal(size=(restarts, na)))
        best, fbest = None, np.inf
        for c0 in starts:
            res = minimize(f, c0, jac=grad, method="BFGS", options={"gtol": tol.BJ_BFGS_GTOL})
            if res.fun < fbest:
                best, fbest = res.x / np.linalg.norm(res.x), res.fun
    residual = float(np.sqrt(f(best)))
    if residual <= thr:
        verdict = "second-order flexible"
    else:
        verdict = "second-order rigid"
        for C in list(E) + [E.sum(axis=0)]:
            ev = np.linalg.eigvalsh(0.5 * (C + C.T))
            if ev.min() > thr or ev.max() < -thr:
                verdict = "prestress stable"
                break
    return SecondOrderReport(energies=E, residual=residual, best_flex=best, verdict=verdict,
                             threshold=thr)
