"""The speed targets of issue 22 that `run.py` and `batch.py` do not time.

Each is measured in this process against a git revision of the package
imported beside it (``ab.import_revision``), the two run alternately:

- ``recipe``: the paper's recipe, ``fit_spectrum(*road_example(), order=8,
  **paper_recipe())``, against ``--recipe-base`` (default 56405f0), both
  with one BLAS thread for the whole comparison (threadpoolctl): a fit of
  this tree pins one thread itself, and a revision that does not would be
  timed with the other thread's spin-wait in this process's CPU time;
- ``newcomer``: ``order=None`` on a Welch estimate of a third-order process
  (``1 / ((s + 1)(s^2 + 0.4 s + 4))``, fs = 50 Hz, 1200 s, ``nperseg=1024``,
  ``cycles=True``; the 43 s case of the issue), against the fit at the order
  it returns: the ratio of the two times;
- ``lorentzian``: 100 exact spectra ``1/(w^2 + a^2) + 1e-4`` (a log-spaced
  0.1-10, ``np.linspace(0, 50, 512)[1:]``, ``order=None``): seconds of CPU
  per 1000 fits, and the largest error;
- ``minimax``: ``refine='minimax'`` on the quick benchmark cases at orders
  2, 4 and 8 against ``--base`` (default c248204): how many errors against
  the truth are better, within or worse than max(0.05 dB, 10 %) of the
  base's.

Usage::

    python benchmarks/targets22.py                 # all four
    python benchmarks/targets22.py recipe minimax  # some of them

Times are ``time.process_time`` (CPU time of the process), min and median.
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import contextlib
import sys
import tempfile
import time
import warnings

import numpy as np
import scipy.signal as sig

import gfs_control as gfs

from ab import import_revision
from cases import make_cases
from estimates import synth, tf_truth
from methods import one_blas_thread, score


def _revision(rev):
    """The package at `rev` (``ab.import_revision``), imported afresh:
    a second revision would otherwise be the first one's cached module."""
    for name in [m for m in sys.modules
                 if m == "gfs_base" or m.startswith("gfs_base.")]:
        del sys.modules[name]
    return import_revision(rev, tempfile.mkdtemp())


def _cpu(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def recipe(base, repeats=15):
    """Paper recipe at order 8: (min, median) ms of this tree and `base`."""
    w, S = gfs.road.road_example()
    new = lambda: gfs.fit_spectrum(w, S, order=8, **gfs.paper_recipe())
    old = lambda: base.fit_spectrum(w, S, order=8, **base.paper_recipe())
    ta, tb = [], []
    ctx = one_blas_thread()
    with ctx() if ctx is not None else contextlib.nullcontext():
        new(), old()
        for _ in range(repeats):
            ta.append(_cpu(new)[0])
            tb.append(_cpu(old)[0])
    return [1e3 * min(ta), 1e3 * np.median(ta)], [1e3 * min(tb),
                                                  1e3 * np.median(tb)]


def newcomer(seed=0, repeats=3):
    """`order=None` and the fit at its order: (order, t_none, t_fixed) s."""
    fs, T = 50.0, 1200.0
    S_true = tf_truth([1.0], np.polymul([1.0, 1.0], [1.0, 0.4, 4.0]))
    x = synth(S_true, fs, int(fs * T), np.random.default_rng(seed))
    f, P = sig.welch(x, fs=fs, nperseg=1024)
    t_none, t_fix = [], []
    for _ in range(repeats):
        dt, fit = _cpu(lambda: gfs.fit_spectrum(f, P, cycles=True))
        t_none.append(dt)
        t_fix.append(_cpu(lambda: gfs.fit_spectrum(
            f, P, cycles=True, order=fit.order))[0])
    return fit.order, min(t_none), min(t_fix)


def lorentzian(n_fits=100):
    """s of CPU per 1000 exact Lorentzian fits, and the largest error."""
    w = np.linspace(0, 50, 512)[1:]
    t, worst = 0.0, 0.0
    for a in np.logspace(-1, 1, n_fits):
        dt, fit = _cpu(lambda: gfs.fit_spectrum(w, 1 / (w**2 + a**2) + 1e-4))
        t += dt
        worst = max(worst, fit.score.max_db)
    return 1000.0 * t / n_fits, worst


def minimax(base, orders=(2, 4, 8)):
    """refine='minimax' against `base`: the numbers of better and of
    within rows, the worse rows and the rows either revision refuses."""
    better = within = 0
    worse, failed = [], []
    for case in make_cases(quick=True):
        mask = getattr(case, "mask", None)
        for r in orders:
            try:
                e = [score(m.fit_spectrum(case.omega, case.S, order=r,
                                          refine="minimax").G_ss,
                           case.omega, case.S_true, mask)["max_db"]
                     for m in (gfs, base)]
            except ValueError as err:    # the base refuses some cases
                failed.append(f"{case.name} r={r}: {str(err)[:60]}")
                continue
            tol = max(0.05, 0.1 * e[1])
            if e[0] < e[1] - tol:
                better += 1
            elif e[0] <= e[1] + tol:
                within += 1
            else:
                worse.append(f"{case.name} r={r} {e[1]:.3f} -> {e[0]:.3f}")
    return better, within, worse, failed


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("which", nargs="*",
                    default=["recipe", "newcomer", "lorentzian", "minimax"])
    ap.add_argument("--base", default="c248204")
    ap.add_argument("--recipe-base", default="56405f0")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    lines = ["| target | measured |", "|---|---|"]
    if "recipe" in args.which:
        base = _revision(args.recipe_base)
        a, b = recipe(base)
        lines.append(f"| paper recipe, order 8, one BLAS thread (min / median) "
                     f"| this tree {a[0]:.1f} / {a[1]:.1f} ms, "
                     f"{args.recipe_base} {b[0]:.1f} / {b[1]:.1f} ms "
                     f"({a[1] / b[1]:.1f}x) |")
    if "newcomer" in args.which:
        n, t0, t1 = newcomer()
        lines.append(f"| Welch estimate of a 3rd-order process, order=None | "
                     f"order {n}, {t0:.2f} s, {t0 / t1:.2f}x the fit at "
                     f"order={n} ({t1:.2f} s) |")
    if "lorentzian" in args.which:
        per, worst = lorentzian()
        lines.append(f"| exact Lorentzians, order=None | {per:.1f} s per 1000, "
                     f"largest error {worst:.2g} dB |")
    if "minimax" in args.which:
        base = _revision(args.base)
        b, w, worse, failed = minimax(base)
        lines.append(f"| refine='minimax' against {args.base} (72 fits) | "
                     f"{b} better, {w} within max(0.05 dB, 10 %), "
                     f"{len(worse)} worse" + (": " + "; ".join(worse)
                                              if worse else "")
                     + (f"; not compared ({len(failed)}): "
                        + "; ".join(failed) if failed else "") + " |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
