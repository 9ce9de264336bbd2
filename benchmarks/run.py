"""Accuracy and speed of gfs_control against SLICOT SB10YD and the paper.

For each case x method x order: max and RMS error in dB and the sup-norm
absolute error of ``|G(j omega)|^2`` over the data band (against the true
spectrum for noisy cases), whether the filter is stable and minimum phase,
the median fit time and its ratio to SB10YD's time measured in the same
process, twice: ``x_sb10yd`` against SB10YD with the BLAS threads the
environment gives, ``x_sb10yd_1t`` against SB10YD with one BLAS thread (the
fair comparison: ``fit_spectrum`` pins one thread inside a fit).  The
method ``gfs@REV`` is the defaults of the package as it is at git revision
REV (``--engine-base``, imported beside the working tree's, see
:func:`ab.import_revision`), scored and timed like ``gfs``.  A second table
compares the package with the same fit assembled from plain python-control
pieces (:mod:`baseline`).

Usage::

    python benchmarks/run.py --quick            # < 2 minutes
    python benchmarks/run.py --out DIR          # full run, results in DIR
    python benchmarks/run.py --engine-base none # without the gfs@REV rows
    python benchmarks/run.py --engine-base HEAD~2

Writes ``results.csv``, ``results.md``, ``baseline.csv`` and ``summary.md``
(a compact table for the README) to ``--out`` (default
``benchmarks/results/``).
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import csv
import datetime
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import control as ct
import scipy
import slycot

import gfs_control as gfs

from ab import import_revision
from baseline import plain_composition
from cases import make_cases
from methods import (all_methods, engine_method, median_time, methods_for,
                     one_blas_thread, paired_times, plain_lstsq_kwargs, score,
                     sb10yd_fit)

ORDERS = (1, 2, 4, 8)
ENGINE_BASE = "c248204"  # the trust-region engine (gfs_control/_trf.py)
SLOW_S = 1.0
HERE = Path(__file__).resolve().parent
COLUMNS = ["case", "N", "method", "order", "states", "max_db", "rms_db",
           "sup_abs", "sup_rel", "stable", "minphase", "slow_pole", "time_ms",
           "x_sb10yd", "x_sb10yd_1t", "note"]


def _try(fn):
    """``(result, None)`` or ``(None, 'ErrorType: message')``."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fn(), None
    except gfs.NotPositiveRealError as exc:
        if getattr(exc, "min_value", None) is None:
            return None, "NotPositiveRealError"
        return None, (f"NotPositiveRealError: min S={exc.min_value:.3g} at "
                      f"theta={exc.theta:.4g}")
    except Exception as exc:  # a failed fit is a row, not a crash
        msg = str(exc).split("\n")[0]
        return None, f"{type(exc).__name__}: {msg[:60]}"


def _timed(fn, repeats, min_total):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return median_time(fn, repeats, min_total)


def _paired(fn, refs, repeats, min_total, within=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return paired_times(fn, refs, repeats, min_total, within)


def run_case(case, orders, repeats, min_total, extra=(), one_thread=None):
    """Rows of the main table for one case.

    Parameters
    ----------
    case : Case
        The spectrum (see :mod:`cases`).
    orders : tuple of int
        Orders fitted (with the case's ``extra_orders``).
    repeats, min_total
        Timed repeats per fit and the least time spent on them, as in
        :func:`methods.median_time`.
    extra : sequence of Method, optional
        Methods besides :func:`methods.all_methods`'s, such as
        :func:`methods.engine_method`.
    one_thread : callable, optional
        :func:`methods.one_blas_thread`'s factory: SB10YD is then timed a
        second time with one BLAS thread, and each timed row gets
        ``x_sb10yd_1t`` besides ``x_sb10yd``.

    Returns
    -------
    list of dict
        One row per method and order, keys of :data:`COLUMNS`.
    """
    rows, sb_time, sb_time_1t = [], {}, {}
    orders = tuple(sorted(set(orders) | set(getattr(case, "extra_orders", ()))))
    mask = getattr(case, "mask", None)
    sb_fit = {}
    for r in orders:  # SB10YD first: every ratio needs its time
        f = lambda r=r: sb10yd_fit(case.omega, case.S, r)  # noqa: E731
        if _try(f)[1] is None:
            sb_fit[r] = f
            if one_thread is None:
                sb_time[r] = _timed(f, repeats, min_total)
            else:  # the environment's threads and one thread, in turn
                sb_time[r], (sb_time_1t[r],) = _paired(
                    f, [f], repeats, min_total, [one_thread])
    # each fit is timed in turn with SB10YD as the environment gives it and,
    # with one_thread, with SB10YD on one BLAS thread
    refs = [None] if one_thread is None else [None, one_thread]
    for m in methods_for(case, extra):
        for r in (orders[:1] if m.fixed else orders):
            fit = lambda: m(case, r)  # noqa: E731
            t_first = time.perf_counter()
            G, err = _try(fit)
            t_first = time.perf_counter() - t_first
            row = dict(case=case.name, N=case.omega.size, method=m.name,
                       order="-" if m.fixed else r, note=err or "")
            if G is not None:
                row.update(score(G, case.omega, case.S_true, mask))
                if getattr(case, "scored", ""):
                    row["note"] = f"scored {case.scored}"
                if m.timed:
                    # A fit slower than SLOW_S is timed once (its first
                    # call): repeats would only cost minutes.  Otherwise
                    # it is timed alternately with SB10YD, and the ratio
                    # is that of the two medians.
                    t_ref, t_ref_1t = sb_time.get(r), sb_time_1t.get(r)
                    if m.name == "sb10yd" and r in sb_time:
                        t = sb_time[r]
                    elif t_first > SLOW_S:
                        t = t_first
                    elif r in sb_fit:
                        t, t_refs = _paired(fit, [sb_fit[r]] * len(refs),
                                            repeats, min_total, refs)
                        t_ref = t_refs[0]
                        t_ref_1t = t_refs[1] if len(t_refs) > 1 else None
                    else:
                        t = _timed(fit, repeats, min_total)
                    row["time_ms"] = 1e3 * t
                    if t_ref:
                        row["x_sb10yd"] = t / t_ref
                    if t_ref_1t:
                        row["x_sb10yd_1t"] = t / t_ref_1t
            rows.append(row)
    return rows


def run_baseline(case, repeats, order=2, M=30):
    """Package vs plain python-control composition, same fit (issue 5)."""
    lam = gfs.algorithm.default_lam(case.omega)
    basis = gfs.fir(M)
    kw = plain_lstsq_kwargs(lam, basis)
    pkg = lambda: gfs.fit_spectrum(case.omega, case.S, order=order,  # noqa
                                   **kw).G_ss
    plain = lambda: plain_composition(case.omega, case.S, order, lam,  # noqa
                                      basis)
    rows = []
    for name, fn in (("gfs.fit_spectrum", pkg), ("plain composition", plain)):
        G, err = _try(fn)
        row = dict(case=case.name, N=case.omega.size, method=name,
                   order=order, note=err or f"FIR M={M}, lstsq, lam={lam:.4g}")
        if G is not None:
            row.update(score(G, case.omega, case.S_true))
            row["time_ms"] = 1e3 * _timed(fn, repeats, 0.2)
        rows.append(row)
    if all("time_ms" in r for r in rows):
        rows[0]["x_plain"] = rows[0]["time_ms"] / rows[1]["time_ms"]
        rows[1]["x_plain"] = 1.0
        # Same fit: the two spectra must agree.
        w = case.omega
        a, b = (np.abs(ct.ss(fn()).frequency_response(w).complex.ravel())
                for fn in (pkg, plain))
        rows[0]["agree_db"] = float(np.max(np.abs(10 * np.log10(a**2 / b**2))))
    return rows


def _fmt(v, col):
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if col in ("max_db", "rms_db"):
        return f"{v:.3g}" if v < 100 else f"{v:.0f}"
    if col in ("sup_abs", "sup_rel", "agree_db", "slow_pole"):
        return f"{v:.2e}"
    if col in ("time_ms",):
        return f"{v:.3g}"
    if col in ("x_sb10yd", "x_sb10yd_1t", "x_plain"):
        return f"{v:.3g}x"
    return str(v)


def markdown(rows, columns):
    lines = ["| " + " | ".join(columns) + " |",
             "|" + "|".join("---" for _ in columns) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c), c) for c in columns)
                     + " |")
    return "\n".join(lines)


def text_table(rows, columns):
    cells = [[_fmt(r.get(c), c) for c in columns] for r in rows]
    width = [max(len(c), *(len(x[i]) for x in cells))
             for i, c in enumerate(columns)]
    out = ["  ".join(c.ljust(w) for c, w in zip(columns, width)),
           "  ".join("-" * w for w in width)]
    last = None
    for r, x in zip(rows, cells):
        if last is not None and r["case"] != last:
            out.append("")
        last = r["case"]
        out.append("  ".join(v.ljust(w) for v, w in zip(x, width)))
    return "\n".join(out)


def write_csv(path, rows, columns):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in columns})


def machine():
    cpu = platform.processor() or platform.machine()
    return (f"{platform.system()} {platform.machine()}, {cpu}, "
            f"{os.cpu_count()} CPUs, Python {platform.python_version()}, "
            f"numpy {np.__version__}, scipy {scipy.__version__}, "
            f"control {ct.__version__}, slycot {slycot.__version__}, "
            f"gfs_control {gfs.__version__}, "
            f"{_env.describe()}")


def summary(rows, base_rows, command, elapsed, targets=None, scored=None):
    """Compact Markdown for the README: gfs vs SB10YD at orders 2, 4, 8.

    `scored` maps case names to how they are scored when not over the whole
    band (shown beside the name).
    """
    scored = scored or {}
    get = {(r["case"], r["method"], r["order"]): r for r in rows}
    cases = list(dict.fromkeys(r["case"] for r in rows))
    orders = [o for o in (2, 4, 8) if any(r["order"] == o for r in rows)]

    def cell(case, method, o):
        r = get.get((case, method, o))
        if r is None:
            return ""
        if "max_db" not in r:
            return "fail"
        flag = "" if r["stable"] and r["minphase"] else "*"
        if r.get("slow_pole", 1.0) < 1e-2 and not flag:
            flag = "†"
        return f"{r['max_db']:.2f}{flag}"

    head = ["case"] + [f"{m} r={o}" for o in orders for m in ("gfs", "SB10YD")]
    lines = [
        "Max |error| in dB of |G(jw)|^2 over the data band (against the true "
        "spectrum for the noisy estimates; only where a case says \"scored "
        "...\"); `gfs` is "
        "`gfs.fit_spectrum(omega, S, order=r)` with its defaults, SB10YD is "
        "`slycot.sb10yd` on sqrt(S). `*`: not stable or not minimum phase; "
        "`†`: a pole below 1/100 of the lowest band frequency "
        "(near-integrator); `fail`: raised.", "",
        "| " + " | ".join(head) + " |",
        "|" + "|".join("---" for _ in head) + "|"]
    for c in cases:
        name = f"{c} (scored {scored[c]})" if scored.get(c) else c
        lines.append("| " + " | ".join(
            [name] + [cell(c, m, o) for o in orders for m in ("gfs", "sb10yd")])
            + " |")
    extra = [r for r in rows if r["method"] in ("gfs", "sb10yd")
             and r["order"] != "-" and r["order"] not in orders
             and r["order"] not in (1,)]
    if extra:
        lines += ["", "Other orders: " + "; ".join(
            f"{r['case']} {r['method']} r={r['order']} "
            + cell(r["case"], r["method"], r["order"]) for r in extra) + "."]
    failed = [r for r in rows if r["method"] in ("gfs", "sb10yd")
              and "max_db" not in r]
    if failed:
        lines += ["", "Failures: " + "; ".join(
            f"{r['case']} {r['method']} r={r['order']}: {r['note']}"
            for r in failed) + "."]

    def med(method):
        t = [r["time_ms"] for r in rows if r["method"] == method
             and "time_ms" in r]
        return f"{np.median(t):.3g} ms" if t else "n/a"

    engines = list(dict.fromkeys(r["method"] for r in rows
                                 if r["method"].startswith("gfs@")))
    sb_1t = [r["time_ms"] / r["x_sb10yd_1t"] for r in rows
             if r["method"] == "sb10yd" and "x_sb10yd_1t" in r]
    lines += ["", f"Median fit time over all cases and orders: gfs "
              f"{med('gfs')}, "
              + "".join(f"{e} {med(e)}, " for e in engines)
              + f"paper recipe {med('paper')}, SB10YD {med('sb10yd')}"
              + (f" ({np.median(sb_1t):.3g} ms with one BLAS thread)"
                 if sb_1t else "") + "."]
    lines += ratio_lines(rows)
    ref = [r for r in rows if r["case"] == "road-split"
           and r["method"] in ("eq35", "eq36", "iwn(33)") and "max_db" in r]
    if ref:
        lines.append("Road split power law, published models: " + ", ".join(
            f"{r['method']} {r['max_db']:.2f} dB" for r in ref) + ".")
    b = {r["method"]: r for r in base_rows}
    if "x_plain" in b.get("gfs.fit_spectrum", {}):
        p, q = b["gfs.fit_spectrum"], b["plain composition"]
        lines.append(
            f"Same fit ({p['case']}, N={p['N']}, FIR M=30, lstsq, order 2): "
            f"package {p['time_ms']:.3g} ms, plain python-control "
            f"composition {q['time_ms']:.3g} ms (speed-up "
            f"{q['time_ms'] / p['time_ms']:.2f}x).")
    lines += ["", f"{datetime.date.today().isoformat()}; {machine()}; "
              f"`{command}` ({elapsed:.0f} s)."]
    if targets:
        lines += ["", "Speed targets (`python benchmarks/scaling.py "
                  "--targets`):", "", targets.strip()]
    return "\n".join(lines) + "\n"


def ratio_lines(rows, orders=(2, 4, 8)):
    """Time against SB10YD (same process, interleaved) over all cases at
    `orders`: the median and the largest per-fit ratio, per method.

    The defaults of the working tree (``gfs``) and of the engines at other
    revisions (``gfs@REV`` rows) are given against SB10YD with the
    environment's BLAS threads (``x_sb10yd``) and with one BLAS thread
    (``x_sb10yd_1t``), when the rows have it; ``refine=False`` and the
    paper recipe against the first only.
    """
    engines = list(dict.fromkeys(r["method"] for r in rows
                                 if r["method"].startswith("gfs@")))
    both = ("x_sb10yd", "x_sb10yd_1t")
    which = ([("gfs", "defaults", both)]
             + [(e, f"defaults of {e}", both) for e in engines]
             + [("gfs-norefine", "refine=False", both[:1]),
                ("paper", "paper recipe", both[:1])])
    ref = {"x_sb10yd": "SB10YD's",
           "x_sb10yd_1t": "SB10YD's with one BLAS thread"}
    out = []
    for method, what, cols in which:
        for col in cols:
            x = [(r[col], r["case"], r["order"]) for r in rows
                 if r["method"] == method and r["order"] in orders
                 and col in r]
            if not x:
                continue
            top = max(x)
            out.append(f"Time / {ref[col]}, {what}, over {len(x)} fits at "
                       f"orders {', '.join(map(str, orders))}: median "
                       f"{np.median([v[0] for v in x]):.3g}x, max "
                       f"{top[0]:.3g}x ({top[1]} r={top[2]}).")
    return out


def engine_base(rev, where, case):
    """The method ``gfs@<rev>``: the package at git revision `rev`.

    Parameters
    ----------
    rev : str
        A git revision of this repository.
    where : str or Path
        A directory for that revision's copy (imported as ``gfs_base``, see
        :func:`ab.import_revision`); it must outlast the run.
    case : Case
        A case fitted once, untimed, so that the first timed fit does not
        pay the copy's imports and first-call costs.

    Returns
    -------
    Method
        See :func:`methods.engine_method`.
    """
    module = import_revision(rev, where)
    _try(lambda: module.fit_spectrum(case.omega, case.S, order=2))
    return engine_method(module, rev)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer repeats (finishes in under two minutes)")
    ap.add_argument("--out", type=Path, default=HERE / "results",
                    help="directory for the CSV/Markdown tables")
    ap.add_argument("--repeats", type=int, default=None,
                    help="timed repeats per fit (default 3 quick, 15 full)")
    ap.add_argument("--cases", nargs="*", default=None,
                    help="case names to run (default all)")
    ap.add_argument("--orders", nargs="*", type=int, default=list(ORDERS))
    ap.add_argument("--engine-base", default=ENGINE_BASE, metavar="REV",
                    help="also time and score the defaults of the package at "
                         "git revision REV, as method gfs@REV (default "
                         f"{ENGINE_BASE}, the trust-region engine; 'none' to "
                         "skip)")
    ap.add_argument("--estimates", action="store_true",
                    help="run the Welch-estimate family instead "
                         "(benchmarks/estimates.py, 5 seeds, 2 with "
                         "--quick) and print its tables")
    args = ap.parse_args(argv)
    if args.estimates:
        import estimates
        print(estimates.run(2 if args.quick else 5, args.cases, args.out,
                            args.engine_base)[1])
        return
    repeats = args.repeats or (3 if args.quick else 15)
    min_total = 0.02 if args.quick else 0.2
    t0 = time.perf_counter()

    cases = make_cases()
    if args.cases:
        unknown = set(args.cases) - {c.name for c in cases}
        if unknown:
            ap.error(f"unknown cases {sorted(unknown)}; choose from "
                     f"{[c.name for c in cases]}")
        cases = [c for c in cases if c.name in args.cases]
    one_thread = one_blas_thread()
    if one_thread is None:
        print("note: threadpoolctl is not installed; no column x_sb10yd_1t "
              "(SB10YD with one BLAS thread)", file=sys.stderr)
    tmp = tempfile.TemporaryDirectory()
    extra = []
    if args.engine_base.lower() != "none":
        try:
            extra.append(engine_base(args.engine_base, tmp.name, cases[0]))
        except subprocess.CalledProcessError as exc:
            ap.error(f"--engine-base {args.engine_base}: git archive failed: "
                     f"{exc.stderr.decode().strip()}")
    rows = []
    for case in cases:
        rows += run_case(case, tuple(args.orders), repeats, min_total, extra,
                         one_thread)
        print(f"  {case.name}: done ({time.perf_counter() - t0:.0f} s)",
              file=sys.stderr)
    road = next(c for c in make_cases() if c.name == "road-split")
    base_rows = run_baseline(road, repeats)
    elapsed = time.perf_counter() - t0

    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "results.csv", rows, COLUMNS)
    bcols = ["case", "N", "method", "order", "max_db", "stable", "minphase",
             "time_ms", "x_plain", "agree_db", "note"]
    write_csv(args.out / "baseline.csv", base_rows, bcols)
    md = [f"# gfs_control benchmark", "",
          f"`{' '.join(['python', 'benchmarks/run.py'] + (argv or sys.argv[1:]))}`"
          f" on {machine()}, {datetime.date.today().isoformat()}.", "",
          "Methods: " + "; ".join(f"`{m.name}`: {m.description}"
                                  for m in all_methods(extra)) + ".", "",
          "Cases: " + "; ".join(f"`{c.name}`: {c.description}"
                                for c in make_cases()) + ".", "",
          markdown(rows, COLUMNS), "", "## Plain composition baseline", "",
          markdown(base_rows, bcols), ""]
    (args.out / "results.md").write_text("\n".join(md))
    command = " ".join(["python benchmarks/run.py"] + (argv or sys.argv[1:]))
    tfile = args.out / "targets.md"
    targets = None
    if tfile.exists():  # from scaling.py: keep only its table
        targets = "\n".join(line for line in tfile.read_text().splitlines()
                            if line.startswith("|"))
    summ = summary(rows, base_rows, command, elapsed, targets,
                   scored={c.name: c.scored for c in cases if c.scored})
    (args.out / "summary.md").write_text(summ)

    print(text_table(rows, COLUMNS))
    print()
    print("Plain composition baseline (same fit):")
    print(text_table(base_rows, bcols))
    print()
    print(summ)
    print(f"wrote {args.out}/results.csv, results.md, baseline.csv, summary.md "
          f"({elapsed:.0f} s)")
    tmp.cleanup()


if __name__ == "__main__":
    main()
