"""Where the slowest default fits spend their time, by the issue that
asked for each stage.

Issue 22 asks every default fit to take at most 200x SB10YD's time (with
one BLAS thread) and the paper's recipe to be no slower than at 56405f0.
The fits that miss it spend most of their time in stages that later
issues added.  This script times each fit (``time.process_time``, the
median of `--repeats`, one BLAS thread for the whole run) and the time
spent inside each stage, counted once (exclusively: a stage inside
another is not counted in the outer one):

- ``variance check``: ``selection.variance_check``, the check of issue 21
  (its warning names the order that would bring the variance within 20 %,
  found by fitting the orders above: :func:`gfs_control.pipeline.band.
  variance_check`);
- ``held level``: the fit of the samples held level below the band, made
  beside the free fit (issue 21, item 3: band limits decided on the
  returned filter), its variance check excepted;
- ``likelihood``: the search of an estimate by its likelihood
  (``LikelihoodSearch.run``, issue 23);
- ``positivity``: the enforcement of a summand that is not positive real
  (``enforce_positive_real``; the recipe's summand dips at 16.1 rad/m,
  which 56405f0 did not find).

The stages are timed by wrapping those functions for the run (nothing
else changes).  SB10YD (``methods.sb10yd_fit``) is timed on the same
samples, alternately and warm (after an untimed call, as in
``methods.paired_times``); the table gives the fit's ratio to it, and the
ratio without the stages of issues 21 and 23.

Usage::

    python benchmarks/stage_shares.py              # the default rows
    python benchmarks/stage_shares.py --repeats 9
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import contextlib
import time
import warnings

import numpy as np

import gfs_control as gfs
import gfs_control.evidence as evidence
import gfs_control.fitting as fitting
import gfs_control.pipeline.stages as stages
import gfs_control.selection as selection

from cases import make_cases
from methods import one_blas_thread, sb10yd_fit

#: (case, order, keyword arguments): the fits over 200x SB10YD in the
#: quick runs of session 17, two rows near the median, and the recipe.
ROWS = (("jonswap-0.2-3", 2, {}), ("pm-0.2-3", 2, {}),
        ("ar2-welch", 4, {}), ("ar2-welch", 8, {}),
        ("dodds-robson-2.5-1.5", 8, {}), ("road-welch", 4, {}),
        ("iso8608-C", 2, {}), ("paper recipe", 8, "recipe"))

STAGES = ("variance check", "held level", "likelihood", "positivity")


class _Clock:
    """Exclusive process time per label over nested wrapped calls."""

    def __init__(self):
        self.spent, self._stack = {}, []

    def wrap(self, owner, name, label):
        fn = getattr(owner, name)

        def timed(*args, **kwargs):
            lab = label(args, kwargs) if callable(label) else label
            if lab is None:
                return fn(*args, **kwargs)
            self._stack.append(0.0)
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.process_time() - t0
                inner = self._stack.pop()
                self.spent[lab] = self.spent.get(lab, 0.0) + dt - inner
                if self._stack:
                    self._stack[-1] += dt
        setattr(owner, name, timed)


def _instrument(clock):
    """Wrap the stages' functions where the pipeline calls them."""
    clock.wrap(selection, "variance_check", "variance check")
    clock.wrap(evidence.LikelihoodSearch, "run", "likelihood")
    # the second sample set: the samples held level below the band
    clock.wrap(fitting, "_fit_samples",
               lambda a, k: "held level" if k.get("free") is not None
               else None)
    clock.wrap(stages, "enforce_positive_real", "positivity")


def _median_times(fit, ref, repeats, clock):
    """Median process times of `fit` and `ref`, alternately, and the
    stages' median exclusive times per fit."""
    tf, tr, shares = [], [], {s: [] for s in STAGES}
    for _ in range(repeats):
        ref()       # untimed: timed warm, as methods.paired_times does
        t0 = time.process_time()
        ref()
        tr.append(time.process_time() - t0)
        clock.spent.clear()
        t0 = time.process_time()
        fit()
        tf.append(time.process_time() - t0)
        for s in STAGES:
            shares[s].append(clock.spent.get(s, 0.0))
    return (float(np.median(tf)), float(np.median(tr)),
            {s: float(np.median(v)) for s, v in shares.items()})


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    cases = {c.name: c for c in make_cases(quick=True)}
    clock = _Clock()
    _instrument(clock)
    warnings.simplefilter("ignore")
    ctx = one_blas_thread()
    print("| fit | ms | x SB10YD | " + " | ".join(f"{s} (ms)" for s in STAGES)
          + " | x SB10YD without the stages of issues 21 and 23 |")
    print("|---|---|---|" + "---|" * len(STAGES) + "---|")
    with ctx() if ctx is not None else contextlib.nullcontext():
        for name, order, kw in ROWS:
            if kw == "recipe":     # the paper's road, its Section V recipe
                w, S = gfs.road.road_example()
                kw = gfs.paper_recipe()
            else:
                w, S = cases[name].omega, cases[name].S
            label = f"{name} r={order}"
            fit = lambda: gfs.fit_spectrum(  # noqa: E731
                w, S, order=order, **kw)
            ref = lambda: sb10yd_fit(w, S, order)  # noqa: E731
            fit(), ref()
            t, t_ref, st = _median_times(fit, ref, args.repeats, clock)
            later = st["variance check"] + st["held level"] + st["likelihood"]
            print(f"| {label} | {1e3 * t:.1f} | {t / t_ref:.0f} | "
                  + " | ".join(f"{1e3 * st[s]:.1f}" for s in STAGES)
                  + f" | {(t - later) / t_ref:.0f} |")


if __name__ == "__main__":
    main()
