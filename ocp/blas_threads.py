"""One BLAS thread: ocp's parallelism is CasADi's per-point thread map.

CasADi's IPOPT links CasADi's own OpenBLAS, which starts a thread per core.
MUMPS's fronts on the conversion's KKT systems are too small for threaded
BLAS to pay, and between calls those threads spin, taking both cores from
the derivative blocks CasADi maps over two threads.  Measured on the weak
kick (right leg at 30 %, 44 points): Hessian evaluations 58 → 37 ms, the
solve 3.9 → 2.5 s, and the iteration count no longer depends on how the
threads happened to sum (23 against 18).  NumPy's OpenBLAS (the closing
forces' and BFGS's small least squares) is pinned the same way, which only
an environment variable set before NumPy loads can do.

Nothing here imports NumPy, so programs can call :func:`pin_before_numpy`
first.
"""
from __future__ import annotations

import ctypes
import glob
import os

_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
_pinned = False


def pin_before_numpy() -> None:
    """For programs (CLI, demo, bench): one thread for every OpenBLAS loaded
    from now on, unless the user's environment says otherwise."""
    for name in _ENV:
        os.environ.setdefault(name, "1")


def _casadi_openblas():
    import casadi
    for path in sorted(glob.glob(os.path.join(os.path.dirname(casadi.__file__), "libcasadi-tp-openblas*"))):
        try:
            lib = ctypes.CDLL(path)
            lib.openblas_set_num_threads, lib.openblas_get_num_threads
        except (OSError, AttributeError):
            continue
        return lib
    return None


def pin_casadi_blas() -> bool:
    """One thread for CasADi's bundled OpenBLAS, at run time (it may already
    be loaded).  True when it is pinned; left alone when the user's
    environment asks for threads or the CasADi build has no bundled OpenBLAS."""
    global _pinned
    if not _pinned and os.environ.get("OPENBLAS_NUM_THREADS", "1") == "1":
        lib = _casadi_openblas()
        if lib is not None:
            lib.openblas_set_num_threads(1)
            _pinned = True
    return _pinned


def casadi_blas_threads() -> int | None:
    """Threads CasADi's OpenBLAS uses now (None when it is not bundled)."""
    lib = _casadi_openblas()
    return None if lib is None else int(lib.openblas_get_num_threads())
