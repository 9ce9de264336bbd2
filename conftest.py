"""Doctest namespace: ``np``, ``ct`` and ``gfs`` are available in every example."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _doctest_namespace(doctest_namespace):
    import control as ct
    import gfs_control as gfs

    doctest_namespace.update(np=np, ct=ct, gfs=gfs)
