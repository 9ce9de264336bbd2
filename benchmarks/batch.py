"""Batch throughput of ``gfs.fit_spectra``: serial, process pool, dask.

The batch is a survey of 40 road segments on one frequency grid: Welch
estimates (scipy's defaults, Hann) of simulated 1000 m profiles, dx = 0.05 m,
nperseg = 1024, N = 512 bins over 0.01-10 cycles/m, ISO 8608 classes A-H
times seeds 0-4.  Every spectrum is fitted with ``fit_spectrum``'s defaults
(``order=None``: the automatic order; ``--order`` fixes one), serially, on a
``ProcessPoolExecutor`` and on a dask ``LocalCluster`` (processes, one thread
per worker), both with `--workers` workers.  Fits per second are for the
batch alone: the pool and the cluster are started and warmed up first (their
start-up is a column of its own), as a survey on an existing cluster would
see it.  Each figure is the best and the median of `--repeat` runs; the ratio
is to the serial figure of the same process.  Every filter is checked to be
identical (numerator and denominator coefficients, exactly) to the serial
fit.

Usage::

    python benchmarks/batch.py [--spectra 40] [--workers 2] [--repeat 3]
                               [--order N] [--chunksize C] [--no-dask]

``throughput_table(...)`` gives the same table as Markdown, for
``benchmarks/run.py``.
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import concurrent.futures as cf
import platform
import statistics
import time

import numpy as np

import gfs_control as gfs
from gfs_control.road import iso8608_psd

from cases import welch_road_case

CLASSES = "ABCDEFGH"


def survey(n_spectra=40):
    """``(omega, S_rows, labels)``: `n_spectra` Welch road estimates on one
    grid, ISO 8608 classes A-H in turn, a new seed every eight."""
    rows, labels, omega = [], [], None
    for k in range(n_spectra):
        cls, seed = CLASSES[k % len(CLASSES)], k // len(CLASSES)
        case = welch_road_case(seed=seed, length=1000.0, nperseg=1024,
                               psd=lambda n, c=cls: iso8608_psd(n, c),
                               name=f"iso8608-{cls}-welch-{seed}")
        if omega is None:
            omega = case.omega
        assert np.array_equal(case.omega, omega)
        rows.append(case.S)
        labels.append(case.name)
    return omega, np.array(rows), labels


def _time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, times


def _identical(fits, ref):
    """Number of fits whose transfer function equals the serial one exactly."""
    same = 0
    for f, g in zip(fits, ref):
        if isinstance(f, Exception) or isinstance(g, Exception):
            same += type(f) is type(g) and str(f) == str(g)
            continue
        same += (np.array_equal(f.G.num[0][0], g.G.num[0][0])
                 and np.array_equal(f.G.den[0][0], g.G.den[0][0]))
    return same


def measure(n_spectra=40, workers=2, repeat=3, order=None, dask=True,
            chunksize=None):
    """Rows ``{'where', 'startup_s', 'best_s', 'median_s', 'fits_per_s',
    'ratio', 'identical', 'n'}`` for serial, the pool and (if installed)
    dask."""
    omega, S_rows, _ = survey(n_spectra)
    kw = dict(order=order, progress=False)
    ref, t_ser = _time(lambda: gfs.fit_spectra(omega, S_rows, **kw), repeat)
    rows = [_row("serial", 0.0, t_ser, t_ser, ref, ref)]
    kw["chunksize"] = chunksize

    t0 = time.perf_counter()
    with cf.ProcessPoolExecutor(workers) as pool:
        gfs.fit_spectra(omega, S_rows[:workers], executor=pool, **kw)  # warm
        start = time.perf_counter() - t0
        fits, t = _time(lambda: gfs.fit_spectra(omega, S_rows, executor=pool,
                                                **kw), repeat)
    rows.append(_row(f"ProcessPoolExecutor({workers})", start, t, t_ser,
                     fits, ref))

    if dask:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            rows.append(dict(where="dask LocalCluster: not installed "
                                   "(pip install '.[distributed]')"))
            return rows
        t0 = time.perf_counter()
        with LocalCluster(n_workers=workers, threads_per_worker=1,
                          processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            ex = client.get_executor()
            gfs.fit_spectra(omega, S_rows[:workers], executor=ex, **kw)
            start = time.perf_counter() - t0
            fits, t = _time(lambda: gfs.fit_spectra(omega, S_rows, executor=ex,
                                                    **kw), repeat)
        rows.append(_row(f"dask LocalCluster({workers} processes)", start, t,
                         t_ser, fits, ref))
    return rows


def _row(where, startup, times, t_serial, fits, ref):
    best = min(times)
    return dict(where=where, startup_s=startup, best_s=best,
                median_s=statistics.median(times), n=len(fits),
                fits_per_s=len(fits) / best, ratio=min(t_serial) / best,
                identical=_identical(fits, ref))


def format_table(rows, order=None):
    head = ("| where | start-up s | batch s (best / median) | fits/s | "
            "× serial | filters identical to serial |\n"
            "|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        if "best_s" not in r:
            lines.append(f"| {r['where']} | | | | | |")
            continue
        lines.append(
            f"| {r['where']} | {r['startup_s']:.2f} | {r['best_s']:.2f} / "
            f"{r['median_s']:.2f} | {r['fits_per_s']:.1f} | {r['ratio']:.2f} | "
            f"{r['identical']} of {r['n']} |")
    n = rows[0]["n"]
    what = "order=None (automatic)" if order is None else f"order={order}"
    return (f"{n} Welch road estimates (ISO 8608 A-H, N = 512), "
            f"`fit_spectra` defaults, {what}:\n\n" + head + "\n".join(lines)
            + "\n")


def throughput_table(n_spectra=40, workers=2, repeat=3, order=None, dask=True,
                     chunksize=None):
    """The throughput table as Markdown (see the module docstring)."""
    return format_table(measure(n_spectra, workers, repeat, order, dask,
                                chunksize), order)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spectra", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--order", type=int, default=None)
    ap.add_argument("--chunksize", type=int, default=None,
                    help="spectra per task (default: fit_spectra's)")
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args(argv)
    rows = measure(args.spectra, args.workers, args.repeat, args.order,
                   not args.no_dask, args.chunksize)
    print(format_table(rows, args.order))
    print(f"{platform.system()} {platform.machine()}, "
          f"{__import__('os').cpu_count()} CPUs, Python "
          f"{platform.python_version()}, numpy {np.__version__}, "
          f"OPENBLAS_NUM_THREADS={_env.THREADS}")
    ok = all(r.get("identical", r.get("n", 0)) == r.get("n", 0) for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
