"""Doctest namespace: ``np``, ``ct`` and ``gfs`` are available in every example.

Tests run with single-threaded BLAS (set before numpy loads, inherited by the
notebook kernels): the matrices here are small, and OpenBLAS threads on a
shared two-core machine cost more than they save (measured in benchmarks/).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _doctest_namespace(doctest_namespace):
    import control as ct
    import gfs_control as gfs

    doctest_namespace.update(np=np, ct=ct, gfs=gfs)
