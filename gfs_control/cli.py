"""Command line: ``python -m gfs_control`` fits the road example of Section V."""

import argparse

import numpy as np

from .basis import fir
from .fit import fit_spectrum

__all__ = ["main"]


def _road_example():
    # Section V of Akcay & Turkay: split power law, N = 63, 0.01-10 cycles/m
    kappa, n0, d1, d2 = 0.76e-5, 0.15708, 1.6, 1.1
    n = np.logspace(-2, 1, 63)
    S = np.where(n < n0, kappa * (n / n0) ** (-2 * d1),
                 kappa * (n / n0) ** (-2 * d2))
    return 2 * np.pi * n, S


def main(argv=None):
    """Run the command line; returns the exit status.

    Examples
    --------
    >>> from gfs_control.cli import main
    >>> main(["--order", "2"])  # doctest: +ELLIPSIS
    Road spectrum ...
    0
    """
    p = argparse.ArgumentParser(prog="python -m gfs_control",
                                description=__doc__)
    p.add_argument("--order", type=int, default=8)
    args = p.parse_args(argv)
    w, S = _road_example()
    # the paper's recipe: lam = 0.2, FIR M = 126, 256-point DFT
    fit = fit_spectrum(w, S, order=args.order, lam=0.2, basis=fir(126),
                       method="dft")
    print(f"Road spectrum (Section V), {len(w)} samples: {fit!r}")
    print(fit.G)
    return 0
