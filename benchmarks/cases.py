"""Benchmark cases: spectrum samples with a known true spectrum.

Each case is a :class:`Case` with the data to fit (``omega``, ``S``), the true
spectrum at the same frequencies (``S_true``; equal to ``S`` for noise-free
cases) against which every model is scored, and whether it is a road case
(then the road-specific reference models apply).

Road spectra follow Section V of Akcay & Turkay: spatial frequency n in
cycles/m, ``omega = 2 pi n`` in rad/m, and ``|G(j 2 pi n)|^2`` fits the
one-sided displacement PSD in m^2/(cycle/m).
"""

import numpy as np
import scipy.signal as sig
import control as ct

import gfs_control as gfs

from gfs_control.road import (dodds_robson, fft_profile, iso8608_psd,
                              road_example, split_power_law)

__all__ = ["Case", "make_cases", "welch_road_case"]


class Case:
    """Spectrum samples and the true spectrum they come from.

    Attributes
    ----------
    name : str
    omega : ndarray
        Angular frequencies of the samples (rad/unit).
    S : ndarray
        Data to fit (noisy for estimated spectra).
    S_true : ndarray
        True spectrum at `omega`, used for scoring.
    road : bool
        True for the road spectra (Section V reference models apply).
    G0 : control.TransferFunction or None
        Known spectral factor, when there is one.
    """

    def __init__(self, name, omega, S, S_true=None, *, road=False, G0=None,
                 description=""):
        self.name = name
        self.omega = np.asarray(omega, dtype=float)
        self.S = np.asarray(S, dtype=float)
        self.S_true = self.S if S_true is None else np.asarray(S_true, float)
        self.road = road
        self.G0 = G0
        self.description = description

    @property
    def noisy(self):
        return self.S_true is not self.S

    def __repr__(self):
        return f"Case({self.name!r}, N={self.omega.size})"


def _analytic(name, G0, omega, description):
    return Case(name, omega, gfs.filter_spectrum(G0, omega), G0=G0,
                description=description)


def welch_road_case(seed=0, length=4000.0, dx=0.05, nperseg=4096,
                    psd=None, name="road-welch"):
    """Welch estimate of a simulated road profile (scipy's defaults: Hann).

    Scored against the true spectrum `psd` (default the paper's split power
    law) at the Welch frequencies in 0.01-10 cycles/m (linearly spaced,
    about 2000 bins, roughly +-1 dB of estimation noise from ~40
    half-overlapping segments; the first bins are biased upwards by window
    leakage, +2.3 dB at the first on average for the split power law).
    """
    rng = np.random.default_rng(seed)
    true = split_power_law if psd is None else psd
    z = fft_profile(true, int(round(length / dx)), dx, rng)
    n, P = sig.welch(z, fs=1.0 / dx, nperseg=nperseg)
    keep = (n >= 0.01) & (n <= 10.0)
    n, P = n[keep], P[keep]
    return Case(name, 2 * np.pi * n, P, true(n), road=True,
                description=f"Welch PSD of a simulated {length:g} m profile "
                            f"(dx={dx} m, nperseg={nperseg}), N={n.size}")


def make_cases(quick=False):
    """The benchmark cases, in table order."""
    w = np.logspace(-2, 2, 100)
    s = ct.tf("s")
    cases = [
        _analytic("biproper", (s + 0.2) * (s + 10) / ((s + 1) * (s + 2)), w,
                  "G0=(s+0.2)(s+10)/((s+1)(s+2)), N=100 log 0.01-100 rad/s"),
        _analytic("strictly-proper", 1 / ((s + 0.1) * (s + 1)), w,
                  "G0=1/((s+0.1)(s+1)), N=100"),
        _analytic("resonance", (s + 3) / (s**2 + 0.06 * s + 1), w,
                  "G0=(s+3)/(s^2+0.06s+1), zeta=0.03, N=100"),
    ]
    omega, S = road_example()
    cases.append(Case("road-split", omega, S, road=True,
                      description="paper's split power law, N=63, "
                                  "0.01-10 cycles/m"))
    n = np.logspace(-2, 1, 100)
    for cls in ("A", "C"):
        cases.append(Case(f"iso8608-{cls}", 2 * np.pi * n,
                          iso8608_psd(n, cls),
                          description=f"ISO 8608 class {cls} mean, N=100"))
    n0 = 1 / (2 * np.pi)
    for w1, w2 in ((3.0, 2.0), (2.5, 1.5)):
        cases.append(Case(f"dodds-robson-{w1:g}-{w2:g}", 2 * np.pi * n,
                          dodds_robson(n, c=1e-6, n0=n0, w1=w1, w2=w2),
                          description=f"Dodds-Robson w1={w1:g}, w2={w2:g}, "
                                      "n0=1/(2 pi), N=100 log 0.01-10 c/m"))
    cases.append(welch_road_case())
    cases.append(welch_road_case(
        psd=lambda n: iso8608_psd(n, "C"), name="iso8608-C-welch"))
    # A resonance (zeta = 0.05, half-power width 10 bins) in a noisy
    # estimate: chi-square scatter of 16 averages on a DFT grid.
    G_n = (s + 3) / (s**2 + 0.1 * s + 1)
    w_n = 0.01 * np.arange(3, 1000)
    S_n = gfs.filter_spectrum(G_n, w_n)
    rng = np.random.default_rng(0)
    cases.append(Case("resonance-noisy", w_n,
                      S_n * rng.chisquare(32, w_n.size) / 32, S_n,
                      description="|(s+3)/(s^2+0.1s+1)|^2 x chi2_32/32 on a "
                                  "DFT grid 0.03-10 rad/s, N=997"))
    # Resonance on a white noise floor 50 dB below the peak.
    Gr = 1 / (s**2 + 0.1 * s + 1)
    wr = np.logspace(-2, 2, 200)
    Sr = gfs.filter_spectrum(Gr, wr) + 1e-3
    cases.append(Case("resonance+floor", wr, Sr,
                      description="|1/(s^2+0.1s+1)|^2 + 1e-3, N=200"))
    return cases
