"""BLAS thread control shared by the many small solves (``scattered``, ``approximate``, ``fairing``)."""

import contextlib
import threading

__all__ = ["blas_single_thread"]

_blas_limit = {"lock": threading.Lock(), "depth": 0, "controller": None, "limiter": None}


def _threadpool_controller():
    """threadpoolctl's controller, or False without it (imported on first use)."""
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return False
    return ThreadpoolController()


@contextlib.contextmanager
def blas_single_thread():
    """Run BLAS/LAPACK single-threaded inside the block (many small calls).

    Multi-threaded OpenBLAS on small matrices costs more than it gains, and on a
    loaded machine each parallel region can wait a whole scheduler tick: the local
    fits of PartitionOfUnityTPS ran ~10x slower that way.  Dense factorisations above
    8,000 sites run in it too (threaded dpotrf crashed at 16,000).  Uses threadpoolctl (a
    dependency; without it, e.g. on a bare system Python, BLAS is left alone and
    ThinPlateSpline's size limit is the guard).  Nested and concurrent use is fine: the
    limit is lifted when the last block ends.
    """
    with _blas_limit["lock"]:
        if _blas_limit["controller"] is None:
            _blas_limit["controller"] = _threadpool_controller()
        control = _blas_limit["controller"]
        if control and _blas_limit["depth"] == 0:
            _blas_limit["limiter"] = control.limit(limits=1, user_api="blas")
        _blas_limit["depth"] += 1
    try:
        yield
    finally:
        with _blas_limit["lock"]:
            _blas_limit["depth"] -= 1
            if control and _blas_limit["depth"] == 0:
                _blas_limit["limiter"].restore_original_limits()
