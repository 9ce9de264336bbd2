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
- 3-point wind: a Davenport-like matrix built here (the package's wind
  spectra are another module's): Kaimal-shaped autos
  ``S(f) = 4 L/U / (1 + 6 f L/U)^(5/3)`` (L = 100 m, U = 10 m/s, the Kaimal
  form as in IEC 61400-1), points 0, 10, 25 m apart on a line, coherence
  ``exp(-c f d / U)`` with c = 7 (Davenport's decay), over 0.005-2 Hz.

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
    return 2 * np.pi * n, gfs.road.two_track_spectrum(
        n, gfs.road.split_power_law, coherence)


def davenport_like(points=(0.0, 10.0, 25.0), U=10.0, L=100.0, c=7.0):
    f = np.logspace(np.log10(0.005), np.log10(2.0), 120)
    S = 4 * L / U / (1 + 6 * f * L / U) ** (5 / 3)
    x = np.asarray(points)
    d = np.abs(x[:, None] - x[None, :])
    coh = np.exp(-c * f[:, None, None] * d[None] / U)   # coherency, real
    return 2 * np.pi * f, S[:, None, None] * coh


CASES = {
    "two-track isotropic": (lambda: two_track(
        lambda n: gfs.road.isotropic_coherence(n, 1.5, 2.2)), 10),
    "two-track rational": (lambda: two_track(
        lambda n: gfs.road.rational_coherence(n, 0.2)), 10),
    "wind 3-point Davenport-like": (davenport_like, 12),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(_env.describe())
    print("| case | order asked | McMillan degree | max autos dB | "
          "max coherence err | max rel. Frobenius | stable & min. phase | "
          "time (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (make, order) in CASES.items():
        w, Phi = make()
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            fit = gfs.fit_matrix_spectrum(w, Phi, order=order)
            times.append(time.perf_counter() - t0)
        G = fit.G_ss
        ok = bool(np.all(np.linalg.eigvals(G.A).real < 0)
                  and np.all(_transmission_zeros(G).real < 0))
        print(f"| {name} | {order} | {G.nstates} | "
              f"{np.nanmax(np.abs(fit.error_db())):.3f} | "
              f"{np.max(fit.coherence_error()):.4f} | "
              f"{fit.relative_error():.3g} | {ok} | {np.median(times):.2f} |")


if __name__ == "__main__":
    main()
