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

from gfs_control.families.road import (dodds_robson, fft_profile, iso8608_psd,
                              road_example, split_power_law)

__all__ = [
    "FLOOR",
    "Case",
    "ar2_welch_case",
    "family_cases",
    "make_cases",
    "welch_road_case",
]

#: Scoring floor of the wave cases from 0.2 rad/s, relative to the peak.
FLOOR = 1e-4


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
    mask : ndarray of bool or None
        Samples the score is taken over (None: all).  Used where the error
        is reported only on part of the band (above a floor, at a peak).
    scored : str
        How the case is scored, for the tables ("" for the whole band).
    extra_orders : tuple of int
        Orders run for this case on top of the table's.
    """

    def __init__(self, name, omega, S, S_true=None, *, road=False, G0=None,
                 description="", mask=None, scored="", extra_orders=()):
        self.name = name
        self.omega = np.asarray(omega, dtype=float)
        self.S = np.asarray(S, dtype=float)
        self.S_true = self.S if S_true is None else np.asarray(S_true, float)
        self.road = road
        self.G0 = G0
        self.description = description
        self.mask = None if mask is None else np.asarray(mask, dtype=bool)
        self.scored = scored
        self.extra_orders = tuple(extra_orders)

    @property
    def noisy(self):
        return self.S_true is not self.S

    def __repr__(self):
        return f"Case({self.name!r}, N={self.omega.size})"


def _analytic(name, G0, omega, description, **kw):
    return Case(name, omega, gfs.filter_spectrum(G0, omega), G0=G0,
                description=description, **kw)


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
    # the paper's convention, |G(j 2 pi n)|^2 = S(n) with S per cycle/m, in
    # which the published filters (33), (35), (36) are scored
    n, S = road_example(cycles=True)
    cases.append(Case("road-split", 2 * np.pi * n, S, road=True,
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
    return cases + family_cases()


#: Yule's AR(2) model of Wolfer's sunspot numbers (Yule, Phil. Trans. R.
#: Soc. A 226, 1927): x_t = 1.34 x_{t-1} - 0.65 x_{t-2} + e_t, a
#: quasi-period of about 11 years.
AR2_PHI = (1.34, -0.65)


def ar2_welch_case(seed=0, n=309, nperseg=128, sigma_e=15.0,
                   name="ar2-welch"):
    """A sunspot-like noisy estimate: Welch PSD of a simulated AR(2) series.

    ``n = 309`` yearly values (the length of the yearly sunspot series
    1700-2008), Yule's coefficients :data:`AR2_PHI`, Welch with scipy's
    defaults (Hann, half overlap, constant detrend) and ``nperseg = 128``:
    3 segments, 64 bins from 1/128 to 1/2 cycles/year, about 6 degrees of
    freedom per bin.  Fitted at ``omega = 2 pi f`` (rad/year) as the
    one-sided density per cycle/year; the truth is
    ``2 sigma_e^2 / |1 - phi_1 e^{-j 2 pi f} - phi_2 e^{-j 4 pi f}|^2``.
    Scored at the bin nearest the true peak only.
    """
    rng = np.random.default_rng(seed)
    a = np.array([1.0, -AR2_PHI[0], -AR2_PHI[1]])
    burn = 500
    x = sig.lfilter([1.0], a, sigma_e * rng.standard_normal(n + burn))[burn:]
    f, P = sig.welch(x, fs=1.0, nperseg=nperseg)
    f, P = f[1:], P[1:]
    z = np.exp(-2j * np.pi * f)
    S_true = 2 * sigma_e**2 / np.abs(a[0] + a[1] * z + a[2] * z**2) ** 2
    f0 = np.arccos(AR2_PHI[0] * (AR2_PHI[1] - 1) / (4 * AR2_PHI[1])) / (2 * np.pi)
    mask = np.zeros(f.size, dtype=bool)
    mask[np.argmin(np.abs(f - f0))] = True
    return Case(name, 2 * np.pi * f, P, S_true, mask=mask,
                scored="at the peak bin",
                description=f"Welch PSD (nperseg={nperseg}) of {n} samples of "
                            "Yule's sunspot AR(2) x_t = 1.34 x_t-1 - 0.65 "
                            f"x_t-2 + e_t (seed {seed}), N={f.size}, scored "
                            f"against the truth at the peak bin "
                            f"f={f[mask][0]:.4f}/yr")


def _floor_mask(S_true, floor=FLOOR):
    return S_true > floor * np.max(S_true)


def family_cases():
    """Issue 11's families: wind and gust spectra, waves, zeros at the
    origin, a narrow resonance and a sunspot-like Welch estimate."""
    s = ct.tf("s")
    w_air = np.logspace(-3, 1, 100)
    gust = dict(sigma=1.0, L=762.0, V=100.0)  # MIL-F-8785C: L = 2500 ft
    cases = [
        Case("von-karman-u", w_air, gfs.wind.von_karman(w_air, **gust),
             description="MIL-F-8785C von Karman u, sigma=1 m/s, L=762 m, "
                         "V=100 m/s, N=100 log 1e-3-10 rad/s"),
        Case("von-karman-v", w_air,
             gfs.wind.von_karman(w_air, component="v", **gust),
             description="von Karman v, same parameters"),
    ]
    sig_k, L_k = gfs.wind.kaimal_parameters(12.0, z_hub=90.0, I_ref=0.16)
    cases.append(Case(
        "kaimal", w_air, gfs.wind.kaimal(w_air, sigma=sig_k, L=L_k, V=12.0),
        description="IEC 61400-1 Kaimal u, class A, V_hub=12 m/s, z_hub=90 m "
                    f"(sigma={sig_k:.3f} m/s, L={L_k:.1f} m), N=100 log "
                    "1e-3-10 rad/s"))
    dry = dict(sigma=1.0, L=533.4, V=100.0, component="w")  # L = 1750 ft
    cases.append(_analytic(
        "dryden-w", gfs.wind.dryden_filter(**dry), w_air,
        "MIL-F-8785C Dryden w, sigma=1 m/s, L=533.4 m, V=100 m/s (exactly "
        "rational, order 2), N=100 log 1e-3-10 rad/s"))
    sea = dict(Hs=4.0, Tp=8.0)
    w_sea = np.arange(40, 301) / 100
    w_low = np.arange(20, 301) / 100
    for name, fn in (("pm", gfs.waves.pierson_moskowitz),
                     ("jonswap", gfs.waves.jonswap)):
        label = "Pierson-Moskowitz" if name == "pm" else "JONSWAP gamma=3.3"
        cases.append(Case(f"{name}-0.4-3", w_sea, fn(w_sea, **sea),
                          description=f"DNV-RP-C205 {label}, Hs=4 m, Tp=8 s, "
                                      "w=np.arange(40, 301)/100, N=261"))
        S = fn(w_low, **sea)
        cases.append(Case(
            f"{name}-0.2-3", w_low, S, mask=_floor_mask(S),
            scored=f"where S > {FLOOR:g} x peak",
            description=f"{label}, Hs=4 m, Tp=8 s, w=np.arange(20, 301)/100, "
                        f"N=281 (S spans {-10 * np.log10(S.min() / S.max()):.0f}"
                        f" dB), scored where S > {FLOOR:g} x peak"))
    w = np.logspace(-2, 2, 100)
    cases += [
        _analytic("zero-s", s / (s**2 + 0.4 * s + 1), w,
                  "G0=s/(s^2+0.4s+1) (S(0)=0), N=100 log 0.01-100 rad/s"),
        _analytic("zero-s2", s**2 / (s + 1) ** 3, w,
                  "G0=s^2/(s+1)^3 (S ~ w^4 at 0), N=100 log 0.01-100 rad/s",
                  extra_orders=(3,)),
        _analytic("narrow-resonance", 1 / (s**2 + 0.02 * s + 1),
                  np.logspace(-1, 1, 301),
                  "G0=1/(s^2+0.02s+1), zeta=0.01 (half-power width 1.3 "
                  "samples), N=301 log 0.1-10 rad/s"),
        ar2_welch_case(),
    ]
    return cases
