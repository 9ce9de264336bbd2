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
see it.  The runs take turns (serial, pool, dask, serial, ...) `--repeat`
times; each time is the best and the median of its runs, fits per second are
from the best, and the ratio to serial is the median over the rounds of the
serial time over the time in the same round.  Every filter is checked to be
identical (numerator and denominator coefficients, exactly) to the serial
fit.

Usage::

    python benchmarks/batch.py [--spectra 40] [--workers 2] [--repeat 3]
                               [--order N] [--chunksize C] [--no-dask]
                               [--batch {road,kaimal}]
    python benchmarks/batch.py --batch kaimal --spectra 200 --order 4 --no-dask

``throughput_table(...)`` gives the same table as Markdown, for
``benchmarks/run.py``.
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import concurrent.futures as cf
import contextlib
import platform
import statistics
import time
import warnings

import numpy as np

import gfs_control as gfs
from gfs_control.families.road import iso8608_psd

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


def kaimal_batch(n_spectra=200):
    """``(omega, S_rows, labels)``: `n_spectra` Kaimal spectra of IEC
    61400-1 (:func:`gfs_control.families.wind.kaimal`) on one grid, N = 256 over
    0.01-10 rad/s: hub wind speeds 5-25 m/s and integral scales 100-400 m in
    turn (issue 22's batch)."""
    omega = np.logspace(-2, 1, 256)
    rng = np.random.default_rng(22)    # a local generator: no global seed
    V = rng.uniform(5.0, 25.0, n_spectra)
    L = rng.uniform(100.0, 400.0, n_spectra)
    rows = np.array([gfs.wind.kaimal(omega, sigma=1.0, L=l, V=v)
                     for v, l in zip(V, L)])
    return omega, rows, [f"kaimal-V{v:.1f}-L{l:.0f}" for v, l in zip(V, L)]


BATCHES = {"road": survey, "kaimal": kaimal_batch}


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
            chunksize=None, batch="road"):
    """Rows ``{'where', 'startup_s', 'best_s', 'median_s', 'fits_per_s',
    'ratio', 'identical', 'n'}`` for serial, the pool and (if installed)
    dask.  The runs take turns (serial, pool, dask, serial, ...), so that a
    machine that slows down slows all of them; `ratio` is the median over
    the rounds of serial time / time in the same round.  `batch` is 'road'
    (:func:`survey`) or 'kaimal' (:func:`kaimal_batch`)."""
    omega, S_rows, _ = BATCHES[batch](n_spectra)
    kw = dict(order=order, progress=False)
    par = dict(kw, chunksize=chunksize)
    with contextlib.ExitStack() as stack:
        where = {"serial": (None, 0.0)}
        t0 = time.perf_counter()
        pool = stack.enter_context(cf.ProcessPoolExecutor(workers))
        gfs.fit_spectra(omega, S_rows[:workers], executor=pool, **par)  # warm
        where[f"ProcessPoolExecutor({workers})"] = (pool, time.perf_counter() - t0)
        missing = None
        if dask:
            try:
                from dask.distributed import Client, LocalCluster
            except ImportError:
                missing = ("dask LocalCluster: not installed "
                           "(pip install '.[distributed]')")
            else:
                t0 = time.perf_counter()
                cluster = stack.enter_context(LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    dashboard_address=None))
                ex = stack.enter_context(Client(cluster)).get_executor()
                gfs.fit_spectra(omega, S_rows[:workers], executor=ex, **par)
                where[f"dask LocalCluster({workers} processes)"] = (
                    ex, time.perf_counter() - t0)
        times = {name: [] for name in where}
        fits = {}
        for _ in range(repeat):
            for name, (ex, _s) in where.items():
                t0 = time.perf_counter()
                fits[name] = gfs.fit_spectra(omega, S_rows, executor=ex,
                                             **(kw if ex is None else par))
                times[name].append(time.perf_counter() - t0)
    ref, t_ser = fits["serial"], times["serial"]
    rows = []
    for name, (_ex, startup) in where.items():
        t = times[name]
        best = min(t)
        rows.append(dict(
            where=name, startup_s=startup, best_s=best,
            median_s=statistics.median(t), n=len(fits[name]),
            fits_per_s=len(fits[name]) / best,
            ratio=statistics.median(s / x for s, x in zip(t_ser, t)),
            identical=_identical(fits[name], ref)))
    if missing:
        rows.append(dict(where=missing))
    return rows


def format_table(rows, order=None, batch="road"):
    head = ("| where | start-up s | batch s (best / median) | fits/s (best) | "
            "× serial (median of rounds) | filters identical to serial |\n"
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
    data = ("Welch road estimates (ISO 8608 A-H, N = 512)" if batch == "road"
            else "Kaimal spectra (IEC 61400-1, N = 256)")
    return (f"{n} {data}, `fit_spectra` defaults, {what}:\n\n" + head
            + "\n".join(lines) + "\n")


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
    ap.add_argument("--batch", choices=sorted(BATCHES), default="road",
                    help="the spectra: Welch road estimates (default) or "
                    "Kaimal spectra (use --spectra 200 --order 4)")
    args = ap.parse_args(argv)
    # Welch estimates are left free below their band, and each fit says so
    # in a FitWarning (kept in its notes); the table is about throughput
    warnings.filterwarnings("ignore", category=gfs.FitWarning)
    threads = _env.describe()   # before dask, whose nanny sets thread variables
    rows = measure(args.spectra, args.workers, args.repeat, args.order,
                   not args.no_dask, args.chunksize, args.batch)
    print(format_table(rows, args.order, args.batch))
    print(f"{platform.system()} {platform.machine()}, "
          f"{__import__('os').cpu_count()} CPUs, Python "
          f"{platform.python_version()}, numpy {np.__version__}, "
          f"{threads}")
    ok = all(r.get("identical", r.get("n", 0)) == r.get("n", 0) for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
