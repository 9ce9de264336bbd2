"""Random rational spectra: this tree against a git revision, fit by fit.

Spectra that no case of ``cases.py`` was tuned on: 40 filters ``G0`` with 1 to
6 poles and up to as many zeros, each root a real one or, half the time, a
complex pair of damping 0.01-1, all between 10^-1.5 and 10^1.5 rad/s;
``S = |G0(j omega)|^2`` on ``np.logspace(-2, 2, 100)``. Each is fitted with the
defaults at its true order and at ``order=None``, by this tree and by the
revision (``ab.import_revision``), and the largest dB errors over the samples
(and the orders) are compared: the same within max(0.01 dB, 10 %), better or
worse. A change that no benchmark row shows can show here (d784d55 reverted
``relocate="auto"`` because of one such spectrum).

Usage::

    python benchmarks/random_rational.py --base d08b39e [--seed 12345] [--count 40]
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import tempfile
import time
import warnings

import numpy as np
import control as ct

import gfs_control as gfs

from ab import import_revision


def random_filter(rng):
    """A stable, minimum-phase G0 with 1-6 poles (see the module text)."""
    n = int(rng.integers(1, 7))
    m = int(rng.integers(0, n + 1))

    def roots(q):
        out = []
        while len(out) < q:
            if q - len(out) >= 2 and rng.random() < 0.5:
                wn, z = 10 ** rng.uniform(-1.5, 1.5), 10 ** rng.uniform(-2, 0)
                wd = wn * np.sqrt(max(1 - z * z, 0.0))
                out += [complex(-z * wn, wd), complex(-z * wn, -wd)]
            else:
                out.append(-10 ** rng.uniform(-1.5, 1.5))
        return np.array(out)

    p, z = roots(n), roots(m)
    num = np.real(np.poly(z)) if m else np.array([1.0])
    return ct.tf(num, np.real(np.poly(p))), n


def compare(base, seed=12345, count=40):
    """Rows ``(k, n, order, base error, base order, error, order, verdict)``
    and the CPU time of each package."""
    rng = np.random.default_rng(seed)
    w = np.logspace(-2, 2, 100)
    rows, cpu = [], [0.0, 0.0]
    for k in range(count):
        G0, n = random_filter(rng)
        S = gfs.filter_spectrum(G0, w)
        for order in (n, None):
            got = []
            for i, module in enumerate((base, gfs)):
                t0 = time.process_time()
                try:
                    fit = module.fit_spectrum(w, S, order=order)
                    got.append((fit.score.max_db, fit.order))
                except (ValueError, np.linalg.LinAlgError) as err:
                    got.append((np.inf, type(err).__name__))
                cpu[i] += time.process_time() - t0
            (a, na), (b, nb) = got
            tol = max(0.01, 0.1 * a)
            verdict = ("worse" if b > a + tol or (order is None and nb != na)
                       else "better" if b < a - tol else "same")
            rows.append((k, n, order, a, na, b, nb, verdict))
    return rows, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", required=True, help="git revision to compare with")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--count", type=int, default=40)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    base = import_revision(args.base, tempfile.mkdtemp())
    rows, cpu = compare(base, args.seed, args.count)
    counts = {v: sum(r[-1] == v for r in rows) for v in ("same", "better", "worse")}
    for r in rows:
        if r[-1] != "same":
            k, n, order, a, na, b, nb, verdict = r
            print(f"{verdict:6s} spectrum {k} (n={n}) order={order}: "
                  f"{args.base} {a:.4g} dB (order {na}), this tree {b:.4g} dB "
                  f"(order {nb})")
    print(f"{len(rows)} fits, seed {args.seed}: {counts['same']} the same within "
          f"max(0.01 dB, 10 %), {counts['better']} better, {counts['worse']} "
          f"worse; CPU {args.base} {cpu[0]:.1f} s, this tree {cpu[1]:.1f} s")


if __name__ == "__main__":
    main()
