"""SB10YD's time right after a fit (cold) and right after itself (warm),
with the environment's BLAS threads and with one.

Until session 17 of issue 22, ``methods.paired_times`` timed each round's
references in turn right after the previous round's fit: the first of them
(SB10YD with the environment's BLAS threads, ``x_sb10yd``) ran with cold
caches and the second (one BLAS thread, ``x_sb10yd_1t``) right after the
first.  The two columns of ``run.py`` then differed by about 1.4x whatever
the threads.  This script shows it on four rows: per round a fit, then
SB10YD timed at once (cold), then SB10YD timed again (warm), each with
both thread settings in turn; medians over `--repeats` rounds.

Usage::

    python benchmarks/warm_reference.py
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import contextlib
import time
import warnings

import numpy as np

import gfs_control as gfs

from cases import make_cases
from methods import one_blas_thread, sb10yd_fit

ROWS = (("von-karman-u", 4), ("iso8608-C", 2), ("kaimal", 4),
        ("pm-0.2-3", 2))


def _timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args(argv)
    cases = {c.name: c for c in make_cases(quick=True)}
    one = one_blas_thread()
    threads = {"environment": contextlib.nullcontext,
               "one thread": one or contextlib.nullcontext}
    warnings.simplefilter("ignore")
    print("| fit | fit (ms) | SB10YD threads | cold (ms) | warm (ms) "
          "| cold / warm | fit / cold | fit / warm |")
    print("|---|---|---|---|---|---|---|---|")
    for name, order in ROWS:
        c = cases[name]
        fit = lambda: gfs.fit_spectrum(c.omega, c.S, order=order)  # noqa: E731
        ref = lambda: sb10yd_fit(c.omega, c.S, order)  # noqa: E731
        fit(), ref()
        tf, cold, warm = [], {k: [] for k in threads}, {k: [] for k in threads}
        for _ in range(args.repeats):
            for k, ctx in threads.items():
                tf.append(_timed(fit))
                with ctx():
                    cold[k].append(_timed(ref))
                    warm[k].append(_timed(ref))
        t = float(np.median(tf))
        for k in threads:
            c_, w_ = float(np.median(cold[k])), float(np.median(warm[k]))
            print(f"| {name} r={order} | {1e3 * t:.1f} | {k} | {1e3 * c_:.3f} "
                  f"| {1e3 * w_:.3f} | {c_ / w_:.2f} | {t / c_:.0f} "
                  f"| {t / w_:.0f} |")


if __name__ == "__main__":
    main()
