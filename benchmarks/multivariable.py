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

Usage::

    python benchmarks/multivariable.py [--repeat 3]
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import argparse
import time

import numpy as np

import gfs_control as gfs
from gfs_control.multivariable import _transmission_zeros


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--order", default="fixed",
                    help="'fixed' (the order of each case) or 'auto'")
    args = ap.parse_args()
    print(_env.describe())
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
