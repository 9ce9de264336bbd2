"""The working tree's package against a git revision of it, in one process.

Timings taken in separate processes move with the machine's load: in
session 7 the same eight fits of the same code took from 6.6 to 8.6 s of CPU
time in four runs, each the fastest of 2 to 4 repeats (``benchmarks/README.md``),
more than most speed changes make.
This script imports both packages into
the same process (the revision's copy under another name: the package uses
relative imports only), times every benchmark fit alternately with each, and
prints the ratio of the medians per fit and overall, with whether the two
filters are bitwise the same (same poles, zeros and gain).

Usage::

    python benchmarks/ab.py --base HEAD~3                  # defaults
    python benchmarks/ab.py --base main --refine False --repeats 4
    python benchmarks/ab.py --base v0.1 --cases road-split,kaimal --orders 4 8

The ratio is ``new / base`` (below 1: the working tree is faster).
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import ast
import importlib
import subprocess
import sys
import tarfile
import tempfile
import time
import warnings
from io import BytesIO
from pathlib import Path

import numpy as np

import gfs_control as gfs

from cases import make_cases

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def import_revision(rev, where):
    """The package as it is at git revision `rev`, imported as
    ``gfs_base`` from a copy in the directory `where`."""
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "gfs_control"],
                         check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(tar)) as tf:
        tf.extractall(where, filter="data")
    pkg = Path(where) / "gfs_control"
    absolute = [p.name for p in pkg.glob("*.py") if _imports_by_name(p)]
    if absolute:
        raise SystemExit(f"{rev}: {', '.join(absolute)} import gfs_control by "
                         "name; the copy cannot be imported beside it")
    pkg.rename(Path(where) / "gfs_base")
    sys.path.insert(0, str(where))
    return importlib.import_module("gfs_base")


def _imports_by_name(path):
    """True if the module at `path` imports gfs_control by its name (not
    in a docstring: an import statement)."""
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module or ""] if isinstance(node, ast.ImportFrom)
                 and node.level == 0 else [])
        if any(n == "gfs_control" or n.startswith("gfs_control.")
               for n in names):
            return True
    return False


def same_filter(a, b):
    """True if two fits returned bitwise the same filter."""
    ra, rb = a._roots, b._roots
    return bool(np.array_equal(np.sort_complex(ra.poles), np.sort_complex(rb.poles))
                and np.array_equal(np.sort_complex(ra.zeros),
                                   np.sort_complex(rb.zeros))
                and ra.gain == rb.gain)


def compare(base, new, cases, orders, repeats, kwargs):
    """Rows ``(case, order, base s, new s, new/base, same)``: each fit timed
    `repeats` times with each package, alternating which goes first."""
    rows = []
    with warnings.catch_warnings():   # first calls (imports, caches) untimed
        warnings.simplefilter("ignore")
        for mod in (base, new):
            mod.fit_spectrum(cases[0].omega, cases[0].S, order=orders[0],
                             **kwargs)
    for c in cases:
        for order in orders:
            times = {base: [], new: []}
            fits = {}
            for i in range(repeats):
                for mod in ((base, new) if i % 2 == 0 else (new, base)):
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        t = time.perf_counter()
                        fits[mod] = mod.fit_spectrum(c.omega, c.S, order=order,
                                                     **kwargs)
                        times[mod].append(time.perf_counter() - t)
            tb, tn = np.median(times[base]), np.median(times[new])
            rows.append((c.name, order, tb, tn, tn / tb,
                         same_filter(fits[base], fits[new])))
            print(f"{c.name:22s} r={order}  base {1e3 * tb:8.1f} ms  new "
                  f"{1e3 * tn:8.1f} ms  new/base {tn / tb:.3f}"
                  + ("" if rows[-1][5] else "  (different filter)"),
                  flush=True)
    return rows


def summary(rows, rev, kwargs):
    r = np.array([row[4] for row in rows])
    tb = sum(row[2] for row in rows)
    tn = sum(row[3] for row in rows)
    same = sum(row[5] for row in rows)
    opts = ", ".join(f"{k}={v!r}" for k, v in kwargs.items()) or "defaults"
    return (f"{len(rows)} fits ({opts}), working tree / {rev}: median "
            f"{np.median(r):.3f} (quartiles {np.percentile(r, 25):.3f}-"
            f"{np.percentile(r, 75):.3f}), sum {tb:.1f} s -> {tn:.1f} s "
            f"({tn / tb:.3f}); bitwise the same filter in {same} of {len(rows)}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="git revision to compare with")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--orders", type=int, nargs="+", default=[2, 4, 8])
    ap.add_argument("--cases", default=None,
                    help="comma-separated case names (default: all)")
    ap.add_argument("--refine", default=None,
                    help="fit_spectrum(refine=...): False, lsq or minimax")
    args = ap.parse_args(argv)
    kwargs = {}
    if args.refine is not None:
        kwargs["refine"] = False if args.refine == "False" else args.refine
    cases = make_cases(quick=True)
    if args.cases:
        names = args.cases.split(",")
        unknown = sorted(set(names) - {c.name for c in cases})
        if unknown:
            raise SystemExit(f"unknown cases: {', '.join(unknown)}")
        cases = [c for c in cases if c.name in names]
    with tempfile.TemporaryDirectory() as tmp:
        base = import_revision(args.base, tmp)
        rows = compare(base, gfs, cases, args.orders, args.repeats, kwargs)
    print(summary(rows, args.base, kwargs))


if __name__ == "__main__":
    main()
