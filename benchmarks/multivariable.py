"""Multivariable fits (issue 14): two-track road and 3-point wind.

One row per case: order asked and McMillan degree obtained, max |dB error|
of the auto-spectra, max error of the magnitude-squared coherence, max
relative Frobenius error, stable and minimum phase, and the median fit time
over `--repeat` runs.

Cases:

- two-track road: the paper's split power law (Section V constants) on
  both tracks, 63 log-spaced samples over 0.01-10 cycles/m, isotropic
  coherence (track 1.5 m, waviness 2.2; Kamash & Robson) and a rational
  coherence ``(1 + (n/0.2)^2)^-1``;
- 3-point wind: :func:`gfs_control.families.wind.davenport_csd` for points 0, 10
  and 25 m apart across a 10 m/s wind (Davenport decay 7), with the Kaimal
  auto-spectrum of IEC 61400-1 (:func:`gfs_control.families.wind.kaimal`,
  parameters from :func:`gfs_control.families.wind.kaimal_parameters`: hub height
  90 m, I_ref = 0.14, longitudinal component) or the von Karman
  longitudinal spectrum (:func:`gfs_control.families.wind.von_karman`, sigma 1.8
  m/s, L 340 m), 120 log-spaced samples over 0.005-2 Hz, per rad/s.

Every case is fitted by ``gfs.fit_spectrum`` (which dispatches the density
matrices to :func:`gfs_control.fit_matrix_spectrum`); ``--order auto``
lets it choose the McMillan degree.

``--speed`` (issue 24) prints instead, per 2 x 2 case and order (2 to 6 and
None), the CPU time of the 2 x 2 fit, the sum of the CPU times of the two
scalar fits of its auto-spectra ``Phi[:, i, i]`` at the same order (None:
each chooses its own), their ratio (target <= 5), and the 2 x 2 fit's
accuracy.  The three fits are timed in turn, `--repeat` times, in one
process (``time.process_time``; ``fit_spectrum`` runs with one BLAS
thread), and the medians are compared.  ``--base REV`` also times the
package as it is at git revision REV (imported beside the tree as
``gfs_base``, :func:`ab.import_revision`) in the same loop.  The 2 x 2
cases, 160 samples each:

- G1: ``[[2/(s+1.5), (0.5s+0.2)/(s+0.4)], [0, (s^2+0.8s+5)/(s^2+s+9)]]``,
  McMillan degree 3, ``Phi(inf)`` singular, omega = logspace(-2, 2, 160);
- first-order: the 2 x 2 with first-order entries of
  tests/test_multivariable.py (degree 4), same omega;
- two-track road: the isotropic case above on logspace(-2, 1, 160)
  cycles/m.

Usage::

    python benchmarks/multivariable.py [--repeat 3]
    PYTHONPATH=. python benchmarks/multivariable.py --speed [--repeat 3]
        [--base REV] [--cases G1 road] [--orders 2 3 None]

(From the repository root, ``PYTHONPATH=.`` makes the working tree's
package the one imported; the header prints which one it is.)
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import tempfile
import time
import warnings

import numpy as np
import control as ct

import gfs_control as gfs
from gfs_control.pipeline.response import _transmission_zeros


def two_track(coherence):
    n = np.logspace(-2, 1, 63)
    return n, gfs.road.two_track_spectrum(
        n, gfs.road.split_power_law, coherence), dict(cycles=True)


def wind(auto, points=(0.0, 10.0, 25.0), V=10.0, decay=7.0):
    w = 2 * np.pi * np.logspace(np.log10(0.005), np.log10(2.0), 120)
    if auto == "kaimal":
        sigma, L = gfs.wind.kaimal_parameters(V, z_hub=90.0, I_ref=0.14)

        def S(w):
            return gfs.wind.kaimal(w, sigma=sigma, L=L, V=V)
    else:
        def S(w):
            return gfs.wind.von_karman(w, sigma=1.8, L=340.0, V=V)
    return w, gfs.wind.davenport_csd(w, points, S, V=V, decay=decay), {}


CASES = {
    "two-track isotropic": (lambda: two_track(
        lambda n: gfs.road.isotropic_coherence(n, 1.5, 2.2)), 12),
    "two-track rational": (lambda: two_track(
        lambda n: gfs.road.rational_coherence(n, 0.2)), 12),
    "wind 3-point Davenport, Kaimal": (lambda: wind("kaimal"), 12),
    "wind 3-point Davenport, von Karman": (lambda: wind("von_karman"), 12),
}


W_SPEED = np.logspace(-2, 2, 160)


def g1_case():
    G1 = ct.tf([[[2.0], [0.5, 0.2]], [[0.0], [1, 0.8, 5]]],
               [[[1, 1.5], [1, 0.4]], [[1], [1, 1, 9]]])
    return (W_SPEED, gfs.algorithm.matrix_filter_spectrum(ct.ss(G1), W_SPEED),
            {})


def first_order_case():
    G0 = ct.tf([[[1, 2], [0.5]], [[0.3], [2, 1]]],
               [[[1, 1], [1, 3]], [[1, 0.5], [1, 4]]])
    return (W_SPEED, gfs.algorithm.matrix_filter_spectrum(ct.ss(G0), W_SPEED),
            {})


def road_case():
    n = np.logspace(-2, 1, 160)
    return n, gfs.road.two_track_spectrum(
        n, gfs.road.split_power_law,
        lambda n: gfs.road.isotropic_coherence(n, 1.5, 2.2)), dict(cycles=True)


SPEED_CASES = {"G1": g1_case, "first-order": first_order_case,
               "road": road_case}


def _cpu(f, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.process_time()
        out = f(*args, **kwargs)
        return out, time.process_time() - t


def speed(args):
    """The issue 24 table: 2 x 2 fit time / two scalar fits' time."""
    mods = {"new": gfs}
    tmp = None
    if args.base:
        import ab

        tmp = tempfile.TemporaryDirectory()
        mods["base"] = ab.import_revision(args.base, tmp.name)
    orders = [None if o == "None" else int(o) for o in args.orders]
    head = ("| case | order | states | 2x2 s | 2 scalar s | ratio | "
            "rel. Frobenius | max autos dB | max coherence err |")
    if args.base:
        head += f" {args.base} 2x2 s | {args.base} ratio | {args.base} states |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    # first calls (imports, caches) untimed
    w, Phi, kw = SPEED_CASES[args.cases[0]]()
    for mod in mods.values():
        _cpu(mod.fit_spectrum, w, Phi[:, 0, 0].real, order=2, **kw)
    for name in args.cases:
        w, Phi, kw = SPEED_CASES[name]()
        for order in orders:
            t = {key: [] for key in list(mods) + ["s0", "s1"]}
            fits = {}
            for _ in range(args.repeat):
                for key, mod in mods.items():
                    fits[key], dt = _cpu(mod.fit_spectrum, w, Phi,
                                         order=order, **kw)
                    t[key].append(dt)
                for i in range(2):
                    _, dt = _cpu(gfs.fit_spectrum, w, Phi[:, i, i].real,
                                 order=order, **kw)
                    t[f"s{i}"].append(dt)
            med = {key: float(np.median(v)) for key, v in t.items()}
            scalar = med["s0"] + med["s1"]
            f = fits["new"]
            row = (f"| {name} | {order} | {f.G_ss.nstates} | {med['new']:.2f} "
                   f"| {scalar:.2f} | {med['new'] / scalar:.1f} | "
                   f"{f.relative_error():.2g} | "
                   f"{np.nanmax(np.abs(f.error_db())):.2g} | "
                   f"{np.max(f.coherence_error()):.2g} |")
            if args.base:
                row += (f" {med['base']:.2f} | {med['base'] / scalar:.1f} | "
                        f"{fits['base'].G_ss.nstates} |")
            print(row, flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--order", default="fixed",
                    help="'fixed' (the order of each case) or 'auto'")
    ap.add_argument("--speed", action="store_true",
                    help="the issue 24 table: 2 x 2 / two scalar fits")
    ap.add_argument("--base", default=None,
                    help="with --speed: also time git revision BASE")
    ap.add_argument("--cases", nargs="+", default=list(SPEED_CASES),
                    choices=list(SPEED_CASES), help="with --speed")
    ap.add_argument("--orders", nargs="+",
                    default=["2", "3", "4", "5", "6", "None"],
                    help="with --speed")
    args = ap.parse_args()
    print(_env.describe() + f"; package {gfs.__file__}")
    if args.speed:
        return speed(args)
    print("| case | order asked | McMillan degree | max autos dB | "
          "max coherence err | max rel. Frobenius | stable & min. phase | "
          "time (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (make, order) in CASES.items():
        w, Phi, kw = make()
        order = None if args.order == "auto" else order
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            fit = gfs.fit_spectrum(w, Phi, order=order, **kw)
            times.append(time.perf_counter() - t0)
        G = fit.G_ss
        ok = bool(np.all(np.linalg.eigvals(G.A).real < 0)
                  and np.all(_transmission_zeros(G).real < 0))
        print(f"| {name} | {order or 'auto'} | {G.nstates} | "
              f"{np.nanmax(np.abs(fit.error_db())):.3f} | "
              f"{np.max(fit.coherence_error()):.4f} | "
              f"{fit.relative_error():.3g} | {ok} | {np.median(times):.2f} |")


if __name__ == "__main__":
    main()
