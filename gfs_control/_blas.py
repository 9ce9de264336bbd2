"""One BLAS thread inside a fit, restored when the last fit ends.

The problems of a fit are small dense ones (a few hundred unknowns at most),
for which a multithreaded BLAS costs more in synchronization than it gains:
with two OpenBLAS threads the paper recipe at order 8 took 40 ms against
14 ms single-threaded on the benchmark machine.  scikit-learn limits its
BLAS the same way, with ``threadpoolctl``.

The BLAS thread count is process-wide state.  :func:`single_blas_thread`
only ever lowers it, and only the last of any number of overlapping fits
(nested, or in threads of a ``ThreadPoolExecutor``) restores the values
found by the first, so no fit leaves it changed and no fit restores it
under another one still running.  While a fit runs, BLAS calls of other
threads in the process are single-threaded too.
"""

import threading
from contextlib import contextmanager

__all__ = []

_lock = threading.Lock()
_state = {"depth": 0, "limiter": None, "controller": None}


def _controller():
    # built once (it scans the loaded libraries, ~20 ms); the BLAS of
    # numpy, scipy and slycot are loaded by the time a fit runs
    if _state["controller"] is None:
        from threadpoolctl import ThreadpoolController

        _state["controller"] = ThreadpoolController()
    return _state["controller"]


@contextmanager
def single_blas_thread():
    """Context manager: BLAS limited to one thread while any fit runs.

    Examples
    --------
    >>> from gfs_control._blas import single_blas_thread
    >>> from threadpoolctl import threadpool_info
    >>> before = [lib["num_threads"] for lib in threadpool_info()]
    >>> with single_blas_thread():
    ...     inside = {lib["num_threads"] for lib in threadpool_info()
    ...               if lib["user_api"] == "blas"}
    >>> inside <= {1}, [lib["num_threads"] for lib in threadpool_info()] == before
    (True, True)
    """
    with _lock:
        if _state["depth"] == 0:
            _state["limiter"] = _controller().limit(limits=1, user_api="blas")
        _state["depth"] += 1
    try:
        yield
    finally:
        with _lock:
            _state["depth"] -= 1
            if _state["depth"] == 0:
                limiter, _state["limiter"] = _state["limiter"], None
                limiter.restore_original_limits()
