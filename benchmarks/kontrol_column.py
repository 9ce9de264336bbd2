"""Optional column: kontrol's ``spectrum_fit`` on issue 11's families.

kontrol (the KAGRA control package) is not a dependency; it fits an
amplitude spectrum by global then local optimization and takes seconds to a
minute per fit.  Run it from a scratch environment that has kontrol,
gfs_control and slycot::

    python3 -m venv /tmp/kvenv
    /tmp/kvenv/bin/pip install kontrol==1.1.0 slycot threadpoolctl
    /tmp/kvenv/bin/pip install --no-deps -e .
    /tmp/kvenv/bin/python benchmarks/kontrol_column.py [--orders 2 4 8]

kontrol takes frequencies in Hz and the amplitude ``sqrt(S)``; its
transfer function is in rad/s, so ``|H(j omega)|^2`` is scored against S
as every other method is (:func:`methods.score`, max |dB| where the case is
scored).  The numbers of zeros: ``order - r`` with r the relative degree
:func:`gfs.algorithm.relative_degree` reads (kontrol's ``clean`` step only with
zeros, as its documentation asks for all-pole fits).  gfs (defaults) and
SB10YD are fitted in the same run.  Prints a Markdown table.
"""

import argparse
import time
import warnings

import numpy as np

import gfs_control as gfs

from cases import family_cases
from methods import sb10yd_fit, score


def kontrol_fit(omega, S, order):
    import kontrol.curvefit as cf

    r = gfs.algorithm.relative_degree(omega, S)[0]
    nzero = max(order - r, 0)
    return cf.spectrum_fit(omega / (2 * np.pi), np.sqrt(S), nzero, order,
                           clean=nzero > 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="+", default=[2, 4, 8])
    ap.add_argument("--cases", nargs="*", default=None)
    args = ap.parse_args()
    rows = []
    for c in family_cases():
        if args.cases and c.name not in args.cases:
            continue
        for r in args.orders:
            out = [c.name, r]
            for name, fn in (("gfs", lambda: gfs.fit_spectrum(
                                 c.omega, c.S, order=r).G),
                             ("sb10yd", lambda: sb10yd_fit(c.omega, c.S, r)),
                             ("kontrol", lambda: kontrol_fit(c.omega, c.S,
                                                             r))):
                t = time.perf_counter()
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        G = fn()
                    sc = score(G, c.omega, c.S_true, c.mask)
                    mark = "" if sc["stable"] and sc["minphase"] else "*"
                    out.append(f"{sc['max_db']:.2f}{mark}")
                except Exception as exc:   # a failure is a result here
                    out.append(f"fail ({type(exc).__name__})")
                out.append(f"{time.perf_counter() - t:.2f}")
            rows.append(out)
            print(" | ".join(map(str, out)), flush=True)
    print()
    print("| case | order | gfs dB | gfs s | SB10YD dB | SB10YD s | kontrol dB "
          "| kontrol s |")
    print("|---|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(map(str, row)) + " |")
    print("\n`*`: not stable or not minimum phase.")


if __name__ == "__main__":     # kontrol's optimizer needs it
    main()
