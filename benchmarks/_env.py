"""BLAS threads of a benchmark run: as the user has them, unless asked.

Import this before numpy.  The benchmarks measure the package in the
environment users have: no thread variable is set here (``fit_spectrum``
itself limits BLAS to one thread while it runs, see ``gfs_control._blas``;
SB10YD and the other references run with whatever the environment gives).
``BENCH_BLAS_THREADS=1`` (or any count) pins OpenBLAS/OpenMP/MKL to that
many threads for the whole run, as every run before issue 13 did; a thread
variable set by the caller is left alone.  :func:`describe` says what was in
force, for the tables.
"""

import os

_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

if os.environ.get("BENCH_BLAS_THREADS"):
    for _var in _VARS:
        os.environ.setdefault(_var, os.environ["BENCH_BLAS_THREADS"])


def describe():
    """The thread setting of this run, e.g. ``'BLAS threads 2 (no thread
    variable set)'``: the BLAS libraries' own count (threadpoolctl) and the
    variables that were set."""
    set_vars = [f"{v}={os.environ[v]}" for v in _VARS if v in os.environ]
    try:
        from threadpoolctl import threadpool_info

        counts = sorted({lib["num_threads"] for lib in threadpool_info()
                         if lib["user_api"] == "blas"})
        n = "/".join(str(c) for c in counts) or "?"
    except ImportError:
        n = "?"
    return (f"BLAS threads {n} outside fits ("
            + (", ".join(set_vars) if set_vars else "no thread variable set")
            + ")")

