"""Scaling of gfs_control in N and M, and the speed targets of issue 5.

Each scaling point runs in a fresh subprocess so that its peak resident
memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is its own; Python
and numpy allocations are also traced with ``tracemalloc`` in a separate
(untimed) call.  Two times are recorded per point: the coefficient step
alone (``gfs.algorithm.lstsq_coefficients`` / ``gfs.algorithm.dft_coefficients``, the part that
depends on N) and the whole ``gfs.fit_spectrum`` to order 4.  The slope of
log time against log N (resp. log M) is fitted over the largest points.

Usage::

    python benchmarks/scaling.py --quick      # N up to 10^6, M up to 256
    python benchmarks/scaling.py              # M up to 1024
    python benchmarks/scaling.py --targets    # the speed targets only

Writes ``scaling.csv``, ``scaling.md`` and ``targets.md`` to ``--out``
(default ``benchmarks/results/``).
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import csv
import datetime
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import control as ct

import gfs_control as gfs

HERE = Path(__file__).resolve().parent
LAGUERRE_POLE = 0.5


def spectrum(N):
    """A positive biproper spectrum at N log-spaced frequencies, 0.01-100."""
    w = np.logspace(-2, 2, int(N))
    s = ct.tf("s")
    G0 = (s + 0.2) * (s + 10) / ((s + 1) * (s + 2))
    return w, gfs.filter_spectrum(G0, w)


def _basis(path, M):
    return gfs.fir(M) if path == "dft" else gfs.laguerre(LAGUERRE_POLE, M)


def _options(config, lam, basis, method):
    """'plain': Algorithm 3 as in the paper; 'default': the package defaults."""
    from methods import plain_lstsq_kwargs

    kw = dict(lam=lam, basis=basis, method=method)
    if config == "plain":
        kw = {**plain_lstsq_kwargs(lam, basis), "method": method}
    return kw


def _fit_call(path, N, M, config="plain", order=4):
    w, S = spectrum(N)
    basis = _basis(path, M)
    method = "dft" if path == "dft" else "lstsq"
    lam = gfs.algorithm.default_lam(w)
    theta = gfs.algorithm.omega_to_theta(w, lam)
    kw = _options(config, lam, basis, method)
    if path == "dft":
        coef = lambda: gfs.algorithm.dft_coefficients(theta, S, M)  # noqa: E731
    else:
        coef = lambda: gfs.algorithm.lstsq_coefficients(basis, theta, S)  # noqa: E731
    fit = lambda: gfs.fit_spectrum(w, S, order=order, **kw)  # noqa: E731
    return coef, fit


def _median(fn, budget):
    """Median time of fn(): at least 1 call, up to ~budget seconds."""
    ts = []
    while not ts or (sum(ts) < budget and len(ts) < 50):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def measure_point(path, N, M, config="plain"):
    """Run in the subprocess: times, peak RSS and traced peak of one point."""
    coef, fit = _fit_call(path, N, M, config)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    err = ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit()
    except Exception as exc:  # time the failing fit all the same
        err = type(exc).__name__
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    budget = 1.0 if N * M < 1e7 else 0.0
    t_coef = _median(coef, budget)

    def safe_fit():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fit()
        except Exception:
            pass

    t_fit = _median(safe_fit, budget)
    tracemalloc.start()
    safe_fit()
    traced = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return dict(path=path, config=config, N=N, M=M, t_coef_ms=1e3 * t_coef,
                t_fit_ms=1e3 * t_fit, rss_peak_mb=rss1 / 1024.0,
                rss_before_mb=rss0 / 1024.0, traced_peak_mb=traced / 2**20,
                note=err)


def run_point(path, N, M, config="plain"):
    """Measure one point in a fresh interpreter (its own peak RSS)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--point", path,
           str(N), str(M), config]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False,
                         env=os.environ.copy())
    if out.returncode:
        return dict(path=path, config=config, N=N, M=M, note="crashed: "
                    + out.stderr.strip().splitlines()[-1][:80])
    return json.loads(out.stdout.strip().splitlines()[-1])


def slope(rows, x, y, xmin):
    pts = [(r[x], r[y]) for r in rows if r[x] >= xmin and y in r]
    if len(pts) < 2:
        return float("nan")
    a = np.log(np.array(pts, dtype=float))
    return float(np.polyfit(a[:, 0], a[:, 1], 1)[0])


def scaling(quick, echo):
    Ns = [63, 256, 1024, 4096, 16384, 65536, 262144, 1000000]
    # Least squares needs N >= M + 1 = 65: its sweep starts at 128.
    Ms = [16, 32, 64, 128, 256] + ([] if quick else [512, 1024])
    plan = ([("lstsq", N, 64) for N in [128] + Ns[1:]]
            + [("dft", N, 126) for N in Ns]
            + [("lstsq", 4096, M) for M in Ms if M != 64])
    rows = []
    for path, N, M in plan:
        r = run_point(path, N, M)
        r["sweep"] = "M" if (N == 4096 and path == "lstsq" and M != 64) \
            else "N"
        rows.append(r)
        echo(f"  {path:5s} N={N:>7d} M={M:>4d}: coef "
             f"{r.get('t_coef_ms', float('nan')):9.3f} ms, fit "
             f"{r.get('t_fit_ms', float('nan')):9.2f} ms, peak RSS "
             f"{r.get('rss_peak_mb', float('nan')):7.1f} MB {r['note']}")
    n_rows = {p: [r for r in rows if r["path"] == p and
                  (r["sweep"] == "N" or r["M"] == 64)] for p in ("lstsq", "dft")}
    m_rows = [r for r in rows if r["path"] == "lstsq" and r["N"] == 4096]
    slopes = {
        "lstsq coef vs N (N>=16384)": slope(n_rows["lstsq"], "N", "t_coef_ms",
                                            16384),
        "lstsq fit vs N (N>=16384)": slope(n_rows["lstsq"], "N", "t_fit_ms",
                                           16384),
        "dft coef vs N (N>=16384)": slope(n_rows["dft"], "N", "t_coef_ms",
                                          16384),
        "dft fit vs N (N>=16384)": slope(n_rows["dft"], "N", "t_fit_ms",
                                         16384),
        "lstsq coef vs M (N=4096, M>=64)": slope(m_rows, "M", "t_coef_ms", 64),
        "lstsq fit vs M (N=4096, M>=64)": slope(m_rows, "M", "t_fit_ms", 64),
        "traced memory vs N (lstsq, N>=16384)": slope(
            n_rows["lstsq"], "N", "traced_peak_mb", 16384),
    }
    return rows, slopes


# --- speed targets -------------------------------------------------------

def _road():
    return gfs.road.road_example()


def target_paper(repeats=50):
    w, S = _road()
    from methods import paper_kwargs

    kw = paper_kwargs()
    fn = lambda: gfs.fit_spectrum(w, S, order=8, **kw)  # noqa: E731
    fn()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def target_plain(repeats=50):
    from baseline import plain_composition
    from methods import plain_lstsq_kwargs

    w, S = _road()
    lam, basis = gfs.algorithm.default_lam(w), gfs.fir(30)
    kw = plain_lstsq_kwargs(lam, basis)
    pkg = lambda: gfs.fit_spectrum(w, S, order=2, **kw)  # noqa: E731
    plain = lambda: plain_composition(w, S, 2, lam, basis)  # noqa: E731
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _median(pkg, 0.0 if repeats < 2 else 1.0), \
            _median(plain, 0.0 if repeats < 2 else 1.0)


def many_spectra(count=1000, N=512, seed=1):
    """`count` random positive spectra |G_i|^2 (biproper, order 2), N points."""
    rng = np.random.default_rng(seed)
    w = np.logspace(-2, 2, N)
    out = []
    for _ in range(count):
        z1, z2, p1, p2 = 10 ** rng.uniform(-1.3, 1.3, 4)
        num = np.abs((1j * w + z1) * (1j * w + z2)) ** 2
        den = np.abs((1j * w + p1) * (1j * w + p2)) ** 2
        out.append(num / den)
    return w, out


def target_many(count=1000, N=512):
    w, spectra = many_spectra(count, N)
    fails = 0
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for S in spectra:
            try:
                gfs.fit_spectrum(w, S)
            except gfs.NotPositiveRealError:
                fails += 1
    return time.perf_counter() - t, fails


def targets(echo):
    res = {}
    res["paper_ms"] = 1e3 * target_paper()
    echo(f"  paper recipe, order 8: {res['paper_ms']:.2f} ms median")
    pkg, plain = target_plain()
    res["pkg_ms"], res["plain_ms"] = 1e3 * pkg, 1e3 * plain
    echo(f"  N=63 FIR M=30 lstsq order 2: package {1e3 * pkg:.2f} ms, plain "
         f"composition {1e3 * plain:.2f} ms")
    for config in ("plain", "default"):
        big = run_point("lstsq", 1000000, 64, config)
        res[f"big_{config}"] = big
        echo(f"  N=1e6 Laguerre M=64 lstsq ({config} options): fit "
             f"{big.get('t_fit_ms', 0):.0f} ms (coefficients "
             f"{big.get('t_coef_ms', 0):.0f} ms), peak RSS "
             f"{big.get('rss_peak_mb', 0):.0f} MB {big['note']}")
    t, fails = target_many()
    res["many_s"], res["many_fails"] = t, fails
    echo(f"  1000 spectra N=512 defaults: {t:.2f} s ({fails} raised)")
    return res


def targets_markdown(res):
    speedup = res["plain_ms"] / res["pkg_ms"]

    def ok(b):
        return "met" if b else "**not met**"

    rows = [
        ("paper recipe end to end, order 8 (road N=63, lam=0.2, DFT, "
         "M=126)", "<= 5 ms", f"{res['paper_ms']:.2f} ms",
         ok(res["paper_ms"] <= 5)),
        ("package vs plain python-control composition (N=63, FIR M=30, "
         "lstsq, order 2)", ">= 4x faster",
         f"{res['pkg_ms']:.2f} ms vs {res['plain_ms']:.2f} ms = "
         f"{speedup:.2f}x", ok(speedup >= 4)),
    ]
    for config in ("plain", "default"):
        big = res[f"big_{config}"]
        t, rss = big.get("t_fit_ms", np.nan), big.get("rss_peak_mb", np.nan)
        rows += [
            (f"N=10^6, Laguerre M=64, lstsq, order 4, {config} options: "
             "time", "<= 2 s", f"{t / 1e3:.2f} s (coefficients "
             f"{big.get('t_coef_ms', np.nan) / 1e3:.2f} s) {big['note']}",
             ok(t <= 2000)),
            (f"same, peak RSS of the process", "<= 1 GB",
             f"{rss:.0f} MB (traced {big.get('traced_peak_mb', np.nan):.0f}"
             " MB)", ok(rss <= 1024)),
        ]
    rows.append(("1000 spectra of N=512 with the defaults", "<= 10 s",
                 f"{res['many_s']:.2f} s ({res['many_fails']} raised)",
                 ok(res["many_s"] <= 10)))
    lines = ["| target | goal | measured | |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="M sweep up to 256 only")
    ap.add_argument("--targets", action="store_true",
                    help="measure the speed targets only")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    ap.add_argument("--point", nargs=4, metavar=("PATH", "N", "M", "CONFIG"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.point:
        path, N, M, config = args.point
        print(json.dumps(measure_point(path, int(N), int(M), config)))
        return
    echo = lambda s: print(s, flush=True)  # noqa: E731
    args.out.mkdir(parents=True, exist_ok=True)
    stamp = (f"{datetime.date.today().isoformat()}, {os.cpu_count()} CPUs, "
             f"{_env.describe()}, `python "
             f"benchmarks/scaling.py {' '.join(argv or sys.argv[1:])}`")
    if not args.targets:
        echo("scaling (one subprocess per point):")
        rows, slopes = scaling(args.quick, echo)
        cols = ["sweep", "path", "config", "N", "M", "t_coef_ms", "t_fit_ms",
                "rss_peak_mb", "rss_before_mb", "traced_peak_mb", "note"]
        with open(args.out / "scaling.csv", "w", newline="") as fh:
            wr = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            wr.writeheader()
            wr.writerows(rows)
        md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in rows:
            md.append("| " + " | ".join(
                f"{r[c]:.4g}" if isinstance(r.get(c), float) else
                str(r.get(c, "")) for c in cols) + " |")
        md += ["", "Fitted slopes of log cost:", ""]
        md += [f"- {k}: {v:.2f}" for k, v in slopes.items()]
        (args.out / "scaling.md").write_text(
            f"# Scaling\n\n{stamp}\n\n" + "\n".join(md) + "\n")
        echo("slopes of log cost:")
        for k, v in slopes.items():
            echo(f"  {k}: {v:.2f}")
    echo("speed targets:")
    res = targets(echo)
    md = targets_markdown(res)
    (args.out / "targets.md").write_text(f"# Speed targets\n\n{stamp}\n\n"
                                         f"{md}\n")
    echo(md)


if __name__ == "__main__":
    main()
