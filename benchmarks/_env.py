"""Pin BLAS/OpenMP to one thread unless the caller chose otherwise.

Import this before numpy.  The fits are dominated by small dense problems
(M <= a few hundred); on a shared 2-core machine a multithreaded OpenBLAS
makes them 3-10x slower and the timings erratic (measured: the N=63, FIR
M=30 fit takes 5.8 ms single-threaded and 75 ms median with the default
threads).  Set OPENBLAS_NUM_THREADS (or OMP_NUM_THREADS) yourself to
benchmark another configuration; the value used is printed with the results.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

THREADS = os.environ["OPENBLAS_NUM_THREADS"]
