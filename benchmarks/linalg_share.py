"""How much of a fit is dense linear algebra, against SB10YD's whole fit.

Every call the fit makes into LAPACK or SLICOT (``scipy.linalg``,
``numpy.linalg``, the Riccati solver's slycot routines, ``nnls``) is timed,
outer calls only.  The work inside these calls is
compiled already, so their sum is close to a floor for any implementation
of the same stages with the same iteration counts.  Only close: the timed
calls include their Python wrappers (argument checks, workspace queries),
which compiled code would not pay.  The refinement's Cholesky solves
(LAPACK ``dposv`` called directly, ``gfs_control.pipeline.polish._posv``, one per
Levenberg-Marquardt trial step) are printed separately.  SB10YD's median time over 5 calls at the same order is the
reference.

Usage::

    python benchmarks/linalg_share.py                  # refine=False
    python benchmarks/linalg_share.py --refine auto    # the defaults

The timing wrappers add a little to each call: the totals are a few per cent
above ``run.py``'s.
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import time
import warnings

import numpy as np
import scipy.linalg as sla

import gfs_control as gfs
import gfs_control.pipeline._riccati as riccati
import gfs_control.pipeline.coefficients as coefficients
import gfs_control.pipeline.polish as polish

from cases import make_cases
from methods import sb10yd_fit

_SCIPY = ("eigvals", "eig", "schur", "svd", "solve", "lstsq", "qz", "ordqz",
          "solve_continuous_lyapunov", "solve_discrete_lyapunov", "cholesky",
          "qr", "inv", "eigh", "eigvalsh", "solve_triangular",
          "solve_continuous_are", "solve_discrete_are", "matrix_balance",
          "hessenberg", "lu_factor", "lu_solve", "rsf2csf", "cho_factor",
          "cho_solve")
_NUMPY = ("eigvals", "eig", "svd", "solve", "lstsq", "inv", "eigh",
          "eigvalsh", "qr", "cholesky", "pinv", "matrix_rank", "det", "slogdet")


class Meter:
    """Time spent in the wrapped functions (outer calls only), and calls."""

    def __init__(self):
        self.seconds, self.calls, self._depth = 0.0, 0, 0
        self.by_name = {}

    def reset(self):
        self.seconds, self.calls, self.by_name = 0.0, 0, {}

    def wrap(self, module, name):
        fn = getattr(module, name)

        def timed(*args, **kwargs):
            if self._depth:
                return fn(*args, **kwargs)
            self._depth += 1
            self.calls += 1
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t
                self.seconds += dt
                self.by_name[name] = self.by_name.get(name, 0.0) + dt
                self._depth -= 1

        setattr(module, name, timed)


def install():
    """A Meter on every dense linear-algebra entry point the package uses."""
    m = Meter()
    for name in _SCIPY:
        if hasattr(sla, name):
            m.wrap(sla, name)
    for name in _NUMPY:
        m.wrap(np.linalg, name)
    m.wrap(riccati, "_slycot")
    m.wrap(coefficients, "nnls")
    m.wrap(polish, "_posv")
    return m


def measure(meter, cases, orders, kwargs, repeats=3):
    """Rows ``(case, order, total s, linear algebra s, calls, SB10YD s,
    refinement Cholesky s)``, the fastest of `repeats` fits."""
    rows = []
    for c in cases:
        for order in orders:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                gfs.fit_spectrum(c.omega, c.S, order=order, **kwargs)
                best = None
                for _ in range(repeats):
                    meter.reset()
                    t = time.perf_counter()
                    gfs.fit_spectrum(c.omega, c.S, order=order, **kwargs)
                    total = time.perf_counter() - t
                    if best is None or total < best[0]:
                        best = (total, meter.seconds, meter.calls,
                                meter.by_name.get("_posv", 0.0))
                ref = []
                for _ in range(5):
                    t = time.perf_counter()
                    sb10yd_fit(c.omega, c.S, order)
                    ref.append(time.perf_counter() - t)
            rows.append((c.name, order, *best[:3], float(np.median(ref)),
                         best[3]))
            r = rows[-1]
            print(f"{c.name:22s} r={order}  total {1e3 * r[2]:7.1f} ms, linear "
                  f"algebra {1e3 * r[3]:7.1f} ms ({r[4]:4d} calls); / SB10YD: "
                  f"total {r[2] / r[5]:6.1f}x, linear algebra {r[3] / r[5]:6.1f}x",
                  flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--refine", default="False",
                    help="fit_spectrum(refine=...): False (default), auto, "
                         "lsq or minimax")
    ap.add_argument("--orders", type=int, nargs="+", default=[2, 4, 8])
    args = ap.parse_args(argv)
    kwargs = {"refine": False if args.refine == "False" else args.refine}
    meter = install()
    rows = measure(meter, make_cases(quick=True), args.orders, kwargs)
    total = np.array([r[2] / r[5] for r in rows])
    linalg = np.array([r[3] / r[5] for r in rows])
    calls = np.array([r[4] for r in rows])
    svd = np.array([r[6] / r[3] if r[3] else 0.0 for r in rows])
    print(f"{len(rows)} fits (refine={kwargs['refine']!r}), median / SB10YD: "
          f"total {np.median(total):.1f}x, linear algebra alone "
          f"{np.median(linalg):.1f}x ({np.median(calls):.0f} calls); linear "
          f"algebra alone above 5x: {np.sum(linalg > 5)} fits, above 20x: "
          f"{np.sum(linalg > 20)}, above 100x: {np.sum(linalg > 100)}; the "
          f"refinement's Cholesky factorizations are a median {100 * np.median(svd):.0f} % "
          "of the linear algebra, and alone above 100x SB10YD in "
          f"{sum(r[6] / r[5] > 100 for r in rows)} fits")


if __name__ == "__main__":
    main()
