"""Thread policy of the numerical code: how many BLAS/LAPACK threads each phase may use.

OpenBLAS starts as many threads as the machine has cores and lets them spin while they wait
for work. That pays for one large dense factorisation on an idle machine, and costs dearly
everywhere else: the sparse phases (SuperLU, the triangular solves, the Python-level
assembly) call BLAS on tiny blocks, and with one other busy process on a 2-core machine (a
FreeCAD GUI, a second job) the spinning threads fight it for the cores — a whole ``analyze``
of a 2,704-vertex crease pattern took 9–12 s with the default threads and 2.3–2.5 s with one.

The policy, applied by the solvers themselves (so it holds inside FreeCAD and for library
users, not only for the command line):

* :func:`apply_default` — called once when the linear-algebra module
  (:mod:`freecad_origami.core.sparse_spd`) is first imported: one thread from then on;
  :func:`cover_new_libraries` extends it to a library loaded later (CHOLMOD through cvxopt:
  the PyPI wheel's own serial OpenBLAS, and the OpenMP runtime Debian's CHOLMOD links, whose
  two threads would otherwise spin beside the sparse factorisation);
* :func:`single` — sparse phases and small dense solves: one thread;
* :func:`dense` — one large dense LAPACK call (order ≥ :data:`DENSE_PARALLEL_MIN`): the cores
  that are idle now (cores minus the 1-minute load average, at least one).

Both are context managers that restore the previous limits on exit and nest. They use
``threadpoolctl`` when it is installed (pip package, Debian ``python3-threadpoolctl``) and do
nothing otherwise; an explicit ``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS`` in the environment
is the user's choice and is left alone (:func:`policy_active`). ``ORIGAMI_THREADS=inherit``
switches the policy off.
"""
from __future__ import annotations

import contextlib
import os

__all__ = ["single", "dense", "limit", "idle_cores", "policy_active", "apply_default",
           "cover_new_libraries", "DENSE_PARALLEL_MIN"]

#: below this order a dense factorisation or SVD runs in one thread (measured on the 2-core
#: machine: a 300 × 300 solve took 0.3–0.6 s with two threads beside a busy process, 6 ms with
#: one; a 2,000 × 2,000 Cholesky gains ≈ 1.7× from a second idle core)
DENSE_PARALLEL_MIN = 1500

_ENV_KEYS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
             "BLIS_NUM_THREADS")

_controller = None   # threadpoolctl.ThreadpoolController, made on first use
_unavailable = False
_current = None      # the limit in force inside our own context managers (None: untouched)


def policy_active():
    """Whether the package sets thread limits: threadpoolctl importable, no explicit thread
    count in the environment, and ``ORIGAMI_THREADS`` not ``inherit``."""
    if os.environ.get("ORIGAMI_THREADS", "").strip().lower() == "inherit":
        return False
    if any(os.environ.get(k) for k in _ENV_KEYS):
        return False
    return _get_controller() is not None


def _get_controller():
    global _controller, _unavailable
    if _controller is None and not _unavailable:
        try:
            import threadpoolctl
            _controller = threadpoolctl.ThreadpoolController()
        except Exception:        # missing, or too old (< 3.0): the policy is a no-op
            _unavailable = True
    return _controller


def idle_cores():
    """Cores this process may use minus the 1-minute load average (at least 1)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    try:
        busy = os.getloadavg()[0]
    except OSError:
        busy = 0.0
    return max(1, min(n, int(n - busy + 0.5)))


def limit(n):
    """BLAS threads limited to ``n`` inside the block (nothing when the policy is off, or when
    an enclosing block already set the same limit: then a plain ``nullcontext``, so that the
    drag step's per-call cost stays nil)."""
    n = max(1, int(n))
    if _current == n or not policy_active():
        return contextlib.nullcontext()
    return _limited(n)


@contextlib.contextmanager
def _limited(n):
    global _current
    ctl = _get_controller()
    prev = _current
    try:
        handle = ctl.limit(limits=n, user_api="blas")
    except Exception:            # pragma: no cover - a library that refuses: leave it alone
        yield
        return
    _current = n
    try:
        yield
    finally:
        _current = prev
        handle.restore_original_limits()


def single():
    """One BLAS thread: sparse phases, small dense solves (see the module docstring)."""
    return limit(1)


def dense(order):
    """Threads for one dense LAPACK call on a matrix of this order: the idle cores from
    :data:`DENSE_PARALLEL_MIN` on, one thread below."""
    return limit(idle_cores() if int(order) >= DENSE_PARALLEL_MIN else 1)


def apply_default():
    """Set the process-wide default of the policy: one BLAS thread (see the module docstring).

    Called once by :mod:`freecad_origami.core.sparse_spd` after it has loaded SciPy's LAPACK,
    so that every BLAS library of the process (numpy's and SciPy's may be two) is seen.
    Returns whether a limit was set."""
    global _current
    if _current is not None or not policy_active():
        return False
    try:
        _get_controller().limit(limits=1, user_api="blas")
    except Exception:            # pragma: no cover
        return False
    _current = 1
    return True


def cover_new_libraries():
    """Extend the default (one thread) to the BLAS and OpenMP thread pools of libraries loaded
    after :func:`apply_default` (a threadpoolctl controller sees only the libraries loaded
    when it was made). A no-op when the policy is off or the default was not applied. The
    context managers keep acting on the libraries of the first controller: numpy's and SciPy's
    BLAS, the ones the large dense calls use. Returns whether a limit was set."""
    if _current is None or not policy_active():
        return False
    try:
        import threadpoolctl
        ctl = threadpoolctl.ThreadpoolController()
        ctl.select(user_api="blas").limit(limits=1)
        ctl.select(user_api="openmp").limit(limits=1)
    except Exception:            # pragma: no cover - a library that refuses: leave it alone
        return False
    return True
