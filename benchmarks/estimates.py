"""Measured spectra (issue 23): simulated Welch estimates with a KNOWN truth.

Every case simulates a record x (``fs``, ``n`` samples), takes its Welch
estimate (``scipy.signal.welch``: Hann, 50 % overlap, constant detrend,
one-sided density per Hz, the DC bin dropped) and fits it with

* ``new``: the working tree's ``gfs.fit_signal(x, fs, nperseg=L, order=r)``
  (when the package has it; else ``gfs.fit_spectrum(f, P, cycles=True,
  onesided=True, leakage='hann', order=r)``, with ``dof=`` Welch's
  equivalent degrees of freedom if ``fit_spectrum`` takes it);
* ``c248204`` (``--base``): the package at that git revision,
  ``gfs_base.fit_spectrum(f, P, cycles=True, order=r)`` on the same
  estimate (:func:`ab.import_revision`);
* ``sb10yd``: SLICOT SB10YD on ``omega = 2 pi f`` and the same per-Hz
  estimate (:func:`methods.sb10yd_fit`),

at ``order=None`` (the package only) and r = 2, 4, 8 (the working tree
may return a lower order than r asked; the tables give the orders
returned).  The estimate is scipy's with its Nyquist bin doubled (scipy
leaves it at half the one-sided density; ``fit_signal`` doubles it, so the
baseline and SB10YD get it doubled too).  Units: with
``cycles=True`` the package's filter satisfies ``|G(j 2 pi f)|^2 ~ P(f)``
(P per Hz), and SB10YD fitted on ``(2 pi f, P)`` satisfies the same, so
every filter is scored as ``gfs.filter_spectrum(G, 2 pi f)`` against the
true one-sided density per Hz ``S_true(f)``: max and RMS |dB| on a fine
grid over the estimate's band (8 points a bin) and at the bins, and the
variance ratio ``int |G|^2 df / int S_true df`` over the band.

The family: the 11 cases of the research study
(``/work/shared/research/estimates``), a Kaimal wind record (1 h), a
JONSWAP sea state over a noise floor (30 min) and a first-order
(Lorentzian) long record; each over ``--seeds`` seeds.  AR cases have no
true continuous-time order (None).  One real record: Mauna Loa weekly CO2
(``data/co2_weekly.csv``, see ``data/README.md``), scored against its own
estimate on the continuous part (the bins within 2 bins of the annual line
and its first harmonics left out), with whether a FitWarning, a note or
``fit.lines`` of the package names the annual frequency.

Usage::

    python benchmarks/estimates.py                       # 5 seeds, all cases
    python benchmarks/estimates.py --seeds 2 --cases ar2-sun-short co2
    python benchmarks/estimates.py --base none --out /tmp/est

Prints a markdown table per case and a summary beside the issue's targets;
writes ``estimates.csv`` and ``estimates.md`` to ``--out`` (default
``benchmarks/results/``).  Two worker processes, one BLAS thread each
(``--jobs``); every fit is timed (CPU and wall) inside its worker.
"""

import os

try:                                   # one BLAS thread per worker
    import threadpoolctl as _tpc
except ImportError:                    # no threadpoolctl: before numpy
    _tpc = None
    for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_v, "1")

import argparse
import csv
import importlib
import inspect
import re
import sys
import tempfile
import time
import warnings
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import scipy.signal as sig

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import gfs_control as gfs  # noqa: E402

from methods import sb10yd_fit  # noqa: E402

TWO_PI = 2 * np.pi
ORDERS = (2, 4, 8)
BASE = "c248204"
#: the issue's targets for order=None over the family
TARGETS = dict(order_found=0.90, max_ratio=0.5, ln_var=0.1, t_median=1.0,
               t_worst=5.0)
COLUMNS = ["case", "seed", "method", "r", "order", "true_order", "order_ok",
           "N", "nseg", "nu", "max_db", "rms_db", "max_db_bins",
           "rms_db_bins", "var_ratio", "ln_var", "cpu_s", "wall_s",
           "fitwarning", "annual", "error", "api", "texts"]


# ------------------------------------------------------------------ truths
def ar_truth(a, sigma, fs):
    """One-sided per-Hz spectrum of the AR process ``a(z) x = sigma e``."""
    a = np.asarray(a, float)

    def S(f):
        z = np.exp(-1j * TWO_PI * np.asarray(f, float) / fs)
        return 2 * sigma**2 / fs / np.abs(np.polyval(a[::-1], z)) ** 2
    return S


def tf_truth(num, den, q=1.0):
    """One-sided per-Hz spectrum 2 q |G(j 2 pi f)|^2 of G driven by white
    noise of two-sided intensity q."""
    def S(f):
        s = 1j * TWO_PI * np.asarray(f, float)
        return 2 * q * np.abs(np.polyval(num, s) / np.polyval(den, s)) ** 2
    return S


def _poly(*ps):
    out = np.array([1.0])
    for p in ps:
        out = np.polymul(out, p)
    return out


def _ar2(rho, fc):
    """AR(2) with poles rho e^{+-j 2 pi fc} (fc in cycles/sample)."""
    return np.array([1.0, -2 * rho * np.cos(TWO_PI * fc), rho * rho])


AR_SUN = np.array([1.0, -1.34, 0.65])
AR_SHARP = _ar2(0.95, 0.1)


def two_mode():
    w1, z1, w2, z2 = TWO_PI * 5.0, 0.01, TWO_PI * 12.0, 0.03
    d1, d2 = [1, 2 * z1 * w1, w1**2], [1, 2 * z2 * w2, w2**2]
    num = np.polyadd(np.polymul([w1**2], d2), np.polymul([0.5 * w2**2], d1))
    return tf_truth(num, _poly(d1, d2))


def newcomer():
    wn, z = TWO_PI * 2.0, 0.1
    return tf_truth([wn**2], _poly([1, 2 * z * wn, wn**2],
                                   [1 / (TWO_PI * 5), 1]))


def lorentz():
    """First order, corner 1 Hz."""
    return tf_truth([1.0], [1 / TWO_PI, 1.0])


def road():
    n0, n1, c = 0.05, 3.0, 1e-6

    def S(n):
        n = np.asarray(n, float)
        return c / (n * n + n0 * n0) / (1 + (n / n1) ** 2)
    return S


def von_karman():
    T = 1.0

    def S(f):
        f = np.asarray(f, float)
        return 4 * T / (1 + (1.339 * TWO_PI * f * T) ** 2) ** (5 / 6)
    return S


def drift_resonance():
    f0, fr, z = 0.05, 10.0, 0.05
    wr = TWO_PI * fr
    Sr = tf_truth([wr**2], [1, 2 * z * wr, wr**2], q=1e-3)

    def S(f):
        f = np.asarray(f, float)
        return 1e-3 / (f * f + f0 * f0) + Sr(f)
    return S


def kaimal():
    """IEC 61400-1 Kaimal u at 12 m/s, 90 m hub, class A (sigma 2.34 m/s,
    L 340 m): flat below V/(6 L) = 6 mHz, f^-5/3 above."""
    sigma, L = gfs.wind.kaimal_parameters(12.0, z_hub=90.0, I_ref=0.16)

    def S(f):
        return gfs.wind.kaimal(np.asarray(f, float), sigma=sigma, L=L, V=12.0,
                               cycles=True)
    return S


def jonswap_noise():
    """JONSWAP Hs 2 m, Tp 8 s, gamma 3.3, over a white measurement floor
    30 dB below its peak."""
    Hs, Tp = 2.0, 8.0
    fp = 1.0 / Tp
    peak = float(gfs.waves.jonswap(np.array([fp]), Hs=Hs, Tp=Tp, cycles=True)[0])

    def S(f):
        f = np.asarray(f, float)
        out = np.full(f.shape, 1e-3 * peak)
        cut = f > 0.3 * fp        # below: < 1e-60 of the peak
        out[cut] += gfs.waves.jonswap(f[cut], Hs=Hs, Tp=Tp, cycles=True)
        return out
    return S


# name: (kind, truth, fs, samples, nperseg, true order, note)
CASES = {
    "ar2-sun-short": ("ar", AR_SUN, 1.0, 309, 128, None, "Yule sunspot AR(2), 309 values"),
    "ar2-sun-long": ("ar", AR_SUN, 1.0, 4096, 256, None, "sunspot AR(2), 4096 values"),
    "ar2-sharp-short": ("ar", AR_SHARP, 1.0, 512, 128, None, "AR(2) poles 0.95 e^{+-j 0.2 pi}, 512 values"),
    "ar2-sharp-long": ("ar", AR_SHARP, 1.0, 8192, 512, None, "same, 8192 values"),
    "twomode-short": ("syn", two_mode, 100.0, 6000, 1024, 4, "modes 5 Hz z=0.01 + 12 Hz z=0.03, 60 s"),
    "twomode-long": ("syn", two_mode, 100.0, 60000, 4096, 4, "same, 600 s"),
    "road-16avg": ("syn", road, 20.0, 17408, 2048, 2, "c/(n^2+n0^2)/(1+(n/n1)^2), 870 m at 5 cm"),
    "vonkarman": ("syn", von_karman, 20.0, 12000, 2048, None, "von Karman u, L/V = 1 s, 600 s at 20 Hz"),
    "newcomer-4096": ("syn", newcomer, 50.0, 100000, 4096, 3, "2 Hz z=0.1 x 5 Hz low-pass, 2000 s"),
    "newcomer-1024": ("syn", newcomer, 50.0, 100000, 1024, 3, "same, nperseg 1024"),
    "drift+res": ("syn", drift_resonance, 100.0, 100000, 4096, 3, "1/(f^2+f0^2) + 10 Hz resonance z=0.05, 1000 s"),
    "kaimal-1h": ("syn", kaimal, 10.0, 36000, 4096, None, "IEC Kaimal u, 12 m/s, 1 h at 10 Hz"),
    "jonswap-noise": ("syn", jonswap_noise, 2.0, 3600, 256, None, "JONSWAP Hs 2 m Tp 8 s + floor -30 dB, 30 min at 2 Hz"),
    "lorentz-long": ("syn", lorentz, 100.0, 100000, 2048, 1, "first order, corner 1 Hz, 1000 s"),
}
CO2 = "co2"
CO2_FILE = HERE / "data" / "co2_weekly.csv"
CO2_FS = 365.25 / 7          # samples per year (weekly)
CO2_NPERSEG = 512            # 9.8 years, 7 segments
#: harmonics k/yr left out: the estimate's lines stand 28, 20, 5 and 3 dB
#: above the continuum at k = 1..4, none visibly beyond
CO2_HARMONICS = 4
CO2_GUARD = 2                # bins either side of a line


# --------------------------------------------------------------- records
def synth(S_true, fs, n, rng):
    """Circulant synthesis on M >= 8 n points of a stationary Gaussian
    record whose two-sided spectrum on [-fs/2, fs/2] is S_true(|f|) / 2."""
    M = 1 << int(np.ceil(np.log2(8 * n)))
    k = np.arange(M)
    fk = np.minimum(k, M - k) * fs / M
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s1 = S_true(fk)
    s1 = np.where(np.isfinite(s1), s1, 0.0)
    s1[0] = 0.0
    amp = np.sqrt(s1 * fs / M)
    Z = (rng.standard_normal(M) + 1j * rng.standard_normal(M)) / np.sqrt(2)
    return np.fft.fft(amp * Z).real[:n]


def welch_dof(nperseg, nseg):
    """Welch's equivalent degrees of freedom (Hann, 50 % overlap)."""
    w = sig.get_window("hann", nperseg)
    D = nperseg // 2
    rho = [np.dot(w[j * D:], w[:nperseg - j * D]) / np.dot(w, w)
           for j in range(1, 3)] + [0.0] * max(0, nseg)
    var = 1.0 + 2 * sum((1 - j / nseg) * rho[j - 1] ** 2
                        for j in range(1, nseg))
    return 2.0 * nseg / var


def welch(x, fs, L):
    """The estimate every method fits: bins 1..L/2 (Hz), one-sided per-Hz
    density, Welch's dof per bin (half at Nyquist).

    scipy's one-sided density doubles bins 1..L/2-1 but not the Nyquist
    bin of an even `nperseg`: its mean there is half the one-sided density
    (measured: 0.50 over 300 seeds).  It is doubled here, as
    ``gfs.fit_signal`` does, so that every method fits the same samples.
    """
    f, P = sig.welch(x, fs=fs, nperseg=L)
    nseg = (x.size - L) // (L // 2) + 1
    nu = np.full(f.size, welch_dof(L, nseg))
    if L % 2 == 0:
        nu[-1] *= 0.5
        P[-1] *= 2.0
    return f[1:], P[1:], nu[1:], nseg


def load_co2():
    """Weekly CO2 with its gaps interpolated linearly, a quadratic trend
    removed (time in years)."""
    d = np.genfromtxt(CO2_FILE, delimiter=",", comments="#", skip_header=3)
    y = d[:, 1]
    t = np.arange(y.size) / CO2_FS
    ok = np.isfinite(y)
    y = np.interp(t, t[ok], y[ok])
    return y - np.polyval(np.polyfit(t, y, 2), t), int((~ok).sum())


def make(name, seed):
    if name == CO2:
        x, gaps = load_co2()
        fs, L = CO2_FS, CO2_NPERSEG
        S_true, order = None, None
        note = f"Mauna Loa weekly CO2 1958-2001, {gaps} gaps interpolated, quadratic trend removed"
    else:
        kind, spec, fs, n, L, order, note = CASES[name]
        rng = np.random.default_rng(1000 * seed + sum(map(ord, name)))
        if kind == "ar":
            S_true = ar_truth(spec, 1.0, fs)
            x = sig.lfilter([1.0], spec, rng.standard_normal(n + 1000))[1000:]
        else:
            S_true = spec()
            x = synth(S_true, fs, n, rng)
    f, P, nu, nseg = welch(x, fs, L)
    return dict(name=name, seed=seed, x=x, fs=fs, L=L, f=f, P=P, nu=nu,
                nseg=nseg, S_true=S_true, true_order=order, note=note)


# ------------------------------------------------------------------ fits
_BASE = None                  # the revision's package in a worker


def _init_worker(base_dir):
    global _BASE
    if _tpc is not None:
        _tpc.threadpool_limits(1)
    if base_dir:
        if base_dir not in sys.path:
            sys.path.insert(0, base_dir)
        _BASE = importlib.import_module("gfs_base")
    # first calls (imports, caches) untimed
    x = np.random.default_rng(0).standard_normal(2048)
    f, P, nu, _ = welch(x, 1.0, 128)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit_new(dict(x=x, fs=1.0, L=128, f=f, P=P, nu=nu), 2)
        if _BASE is not None:
            _BASE.fit_spectrum(f, P, cycles=True, order=2)


def fit_new(d, r):
    """The working tree's fit of the record's estimate; ``(fit, api)``."""
    if hasattr(gfs, "fit_signal"):
        return gfs.fit_signal(d["x"], d["fs"], nperseg=d["L"], order=r), "fit_signal"
    kw = dict(cycles=True, onesided=True, leakage="hann", order=r)
    api = "fit_spectrum"
    if "dof" in inspect.signature(gfs.fit_spectrum).parameters:
        kw["dof"] = d["nu"]
        api += "+dof"
    return gfs.fit_spectrum(d["f"], d["P"], **kw), api


def _timed(fn):
    """``(value, cpu s, wall s, FitWarning texts, error)``."""
    texts, err, out = [], "", None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            out = fn()
        except Exception as exc:     # a failed fit is a row
            err = f"{type(exc).__name__}: {str(exc).splitlines()[0][:80] if str(exc) else ''}"
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    for w in caught:
        if w.category.__name__ == "FitWarning":
            texts.append(str(w.message))
    return out, cpu, wall, texts, err


def scores(G, d):
    """Scores of filter G against the truth (simulations) or against the
    estimate on its continuous part (CO2)."""
    f = d["f"]
    Sb = np.asarray(gfs.filter_spectrum(G, TWO_PI * f), float)
    if d["S_true"] is None:
        keep = continuous_bins(d)
        e = 10 * np.log10(Sb[keep] / d["P"][keep])
        out = dict(max_db=np.max(np.abs(e)), rms_db=np.sqrt(np.mean(e * e)))
        out.update(max_db_bins=out["max_db"], rms_db_bins=out["rms_db"])
        return {k: float(v) for k, v in out.items()}
    ff = np.linspace(f[0], f[-1], 8 * (f.size - 1) + 1)
    Sf = np.asarray(gfs.filter_spectrum(G, TWO_PI * ff), float)
    Tb, Tf = d["S_true"](f), d["S_true"](ff)
    eb, ef = 10 * np.log10(Sb / Tb), 10 * np.log10(Sf / Tf)
    vr = np.trapezoid(Sf, ff) / np.trapezoid(Tf, ff)
    return dict(max_db=float(np.max(np.abs(ef))),
                rms_db=float(np.sqrt(np.mean(ef * ef))),
                max_db_bins=float(np.max(np.abs(eb))),
                rms_db_bins=float(np.sqrt(np.mean(eb * eb))),
                var_ratio=float(vr), ln_var=float(abs(np.log(vr))))


def continuous_bins(d):
    """CO2 bins farther than CO2_GUARD bins from k cycles/yr, k <= CO2_HARMONICS."""
    df = d["fs"] / d["L"]
    lines = np.arange(1, CO2_HARMONICS + 1)
    dist = np.min(np.abs(d["f"][:, None] - lines[None, :]), axis=1)
    return dist > CO2_GUARD * df + 1e-9


_X = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"
#: a number, or a list of them, followed by a frequency unit
_FREQ_UNIT = re.compile(
    rf"(?P<nums>(?:{_X}[\s,;]*(?:and\s+)?)+)\]?\s*"
    r"(?P<unit>rad/unit|rad per unit|rad/s|rad/yr|cycles/unit|cycles per unit"
    r"|cycles/yr|/yr|Hz)")
#: "ω = x" or "f = x" without a unit
_FREQ_EQ = re.compile(rf"(?P<unit>ω|omega|f)\s*=\s*(?P<nums>{_X})(?!\s*(?:rad|cycles|Hz|/))")


def _near_annual(v, rad, df):
    """v (rad/yr if rad, else cycles/yr) within 2 bins of 1 cycle/yr."""
    c = v / TWO_PI if rad else v
    return abs(c - 1.0) <= 2 * df


def annual_mention(texts, df, lines=None):
    """Where the package names a frequency within 2 bins of 1 cycle/yr:
    an entry of ``fit.lines`` (either unit) or a number with a frequency
    unit (rad/unit = rad/yr here) in a warning or note; '' if nowhere."""
    if lines is not None:
        try:
            vals = np.atleast_1d(np.asarray(lines, float)).ravel()
        except (TypeError, ValueError):
            vals = np.array([])
        for v in vals:
            if _near_annual(v, False, df) or _near_annual(v, True, df):
                return f"fit.lines {v:.4g}"
    for t in texts:
        for rx in (_FREQ_UNIT, _FREQ_EQ):
            for m in rx.finditer(t):
                rad = m.group("unit").startswith(("rad", "ω", "omega"))
                for x in re.findall(_X, m.group("nums")):
                    if _near_annual(abs(float(x)), rad, df):
                        lo = max(0, m.start() - 60)
                        return t[lo:m.end() + 10].replace("\n", " ")
    return ""


def _fit_texts(fit, warned):
    texts = list(warned) + [str(n) for n in getattr(fit, "notes", None) or []]
    lines = getattr(fit, "lines", None)
    if lines is not None and not callable(lines):
        texts.append("lines: " + repr(lines))
    return texts


def one(task):
    """All fits of one (case, seed): a list of CSV rows."""
    name, seed = task
    d = make(name, seed)
    f, P = d["f"], d["P"]
    common = dict(case=name, seed=seed, true_order=d["true_order"],
                  N=int(f.size), nseg=int(d["nseg"]), nu=float(d["nu"][0]))
    rows = []

    def add(method, r, fn, api=""):
        out, cpu, wall, texts, err = _timed(fn)
        row = dict(common, method=method, r="auto" if r is None else r,
                   cpu_s=cpu, wall_s=wall, fitwarning=bool(texts), error=err,
                   api=api)
        if out is not None:
            if method == "sb10yd":
                G, order = out, out.nstates
            else:
                (fit, row["api"]) = out if method == "new" else (out, api)
                G, order = fit.G, int(fit.order)
                alltexts = _fit_texts(fit, texts)
                if name == CO2:
                    row["annual"] = annual_mention(alltexts, d["fs"] / d["L"],
                                                   getattr(fit, "lines", None))
                    row["texts"] = " | ".join(alltexts)[:2000]
                if method == "new" and not (
                        np.allclose(fit.omega, TWO_PI * f, rtol=1e-9)
                        and np.allclose(fit.S, P, rtol=1e-9)):
                    row["error"] = "fit.omega, fit.S != 2 pi f, P of the estimate"
            row["order"] = int(order)
            if d["true_order"] is not None:
                row["order_ok"] = int(order) == d["true_order"]
            try:
                row.update(scores(G, d))
                if method == "new" and d["S_true"] is not None:
                    # the 95 % noise band of |G|^2 against the truth
                    lo, hi = fit.spectrum_band(TWO_PI * f, level=0.95)
                    T = d["S_true"](f)
                    row["coverage"] = float(np.mean((lo <= T) & (T <= hi)))
            except Exception as exc:
                row["error"] = (row["error"] + f" score: {exc}")[:200]
        rows.append(row)

    for r in (None,) + ORDERS:
        add("new", r, lambda: fit_new(d, r))
    if _BASE is not None:
        for r in (None,) + ORDERS:
            add(BASE, r, lambda: _BASE.fit_spectrum(f, P, cycles=True, order=r),
                "fit_spectrum")
    for r in ORDERS:
        add("sb10yd", r, lambda: sb10yd_fit(TWO_PI * f, P, r), "sb10yd")
    return rows


# ---------------------------------------------------------------- tables
def _sel(rows, case=None, method=None, r=None):
    return [q for q in rows if (case is None or q["case"] == case)
            and (method is None or q["method"] == method)
            and (r is None or q["r"] == r)]


def _arr(rows, key):
    return np.array([q[key] for q in rows if q.get(key) not in (None, "")],
                    float)


def _f(a, fmt="{:.2f}", how="mean"):
    if a.size == 0:
        return "–"
    return fmt.format(getattr(np, how)(a))


def case_table(rows, name, base):
    rs = _sel(rows, case=name)
    q0 = rs[0]
    seeds = sorted({q["seed"] for q in rs})
    desc = CASES[name][6] if name in CASES else make_note_co2()
    out = [f"### {name}: {desc}", "",
           f"N = {q0['N']} bins, {q0['nseg']} segments, ν = {q0['nu']:.1f}, "
           f"true order {q0['true_order'] if q0['true_order'] is not None else '–'}, "
           f"{len(seeds)} seed(s)" + (
               "; scored against the estimate on its continuous part "
               f"(±{CO2_GUARD} bins of k/yr, k ≤ {CO2_HARMONICS}, left out)"
               if name == CO2 else ""), ""]
    meths = ["new"] + ([base] if base else [])
    out += ["| order=None | mean max dB | worst max dB | mean RMS dB | "
            "mean \\|ln var\\| | true order k/n | orders | median CPU s | "
            "worst CPU s | FitWarning | errors |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in meths:
        a = _sel(rs, case=name, method=m, r="auto")
        mx = _arr(a, "max_db")
        ok = [q["order_ok"] for q in a if q.get("order_ok") not in (None, "")]
        found = f"{sum(ok)}/{len(ok)}" if q0["true_order"] is not None else "–"
        orders = ",".join(str(q.get("order", "x")) for q in
                          sorted(a, key=lambda q: q["seed"]))
        t = _arr(a, "cpu_s")
        out.append(
            f"| {m} | {_f(mx)} | {_f(mx, how='max')} | {_f(_arr(a, 'rms_db'))} | "
            f"{_f(_arr(a, 'ln_var'), '{:.3f}')} | {found} | {orders} | "
            f"{_f(t, '{:.2f}', 'median')} | {_f(t, '{:.2f}', 'max')} | "
            f"{sum(bool(q['fitwarning']) for q in a)}/{len(a)} | "
            f"{sum(bool(q['error']) for q in a)} |")
    out += ["", "| r | method | mean max dB | worst max dB | mean RMS dB | "
            "mean \\|ln var\\| | orders | new > SB10YD |",
            "|---|---|---|---|---|---|---|---|"]
    for r in ORDERS:
        s = _arr(_sel(rs, method="sb10yd", r=r), "max_db")
        for m in meths + ["sb10yd"]:
            a = sorted(_sel(rs, method=m, r=r), key=lambda q: q["seed"])
            mx = _arr(a, "max_db")
            orders = ",".join(str(q.get("order", "x")) for q in a)
            flag = ("**yes**" if m == "new" and mx.size and s.size
                    and mx.mean() > s.mean() else "")
            out.append(f"| {r} | {m} | {_f(mx)} | {_f(mx, how='max')} | "
                       f"{_f(_arr(a, 'rms_db'))} | "
                       f"{_f(_arr(a, 'ln_var'), '{:.3f}')} | {orders} | {flag} |")
    if name == CO2:
        out += ["", "Annual frequency named (FitWarning, notes, fit.lines):", ""]
        for m in meths:
            for q in _sel(rs, method=m):
                if q.get("order") in (None, ""):
                    continue
                r = q["r"]
                out.append(f"- {m} r={r}: " + (f"yes: “…{q['annual']}…”"
                                               if q.get("annual") else "no")
                           + (" (FitWarning)" if q["fitwarning"] else ""))
    return "\n".join(out)


def make_note_co2():
    return "Mauna Loa weekly CO2, 1958-2001 (real record, no truth)"


def _s(a, how="mean"):
    """A statistic of `a`, nan if it is empty."""
    return float(getattr(np, how)(a)) if a.size else float("nan")


def summary(rows, base, wall_total):
    sim = [q for q in rows if q["case"] != CO2]
    out = ["## Summary (simulated cases, order=None unless stated)", ""]
    if not sim:
        return "\n".join(out + ["(no simulated case run)"])
    auto = {m: _sel(sim, method=m, r="auto") for m in ("new", base) if m}
    known = [q for q in auto["new"] if q["true_order"] is not None]
    found = np.mean([bool(q.get("order_ok")) for q in known]) if known else np.nan
    mx_new = _arr(auto["new"], "max_db")
    lnv = _arr(auto["new"], "ln_var")
    t_cpu, t_wall = _arr(auto["new"], "cpu_s"), _arr(auto["new"], "wall_s")
    big = [q for q in auto["new"] if q["N"] <= 2049]
    t_big = _arr(big, "cpu_s")
    lines = [("true order found (new)", f"{found:.0%} ({sum(bool(q.get('order_ok')) for q in known)}/{len(known)})",
              f"≥ {TARGETS['order_found']:.0%}", found >= TARGETS["order_found"])]
    if base:
        mx_b = _arr(auto[base], "max_db")
        kb = [q for q in auto[base] if q["true_order"] is not None]
        fb = np.mean([bool(q.get("order_ok")) for q in kb]) if kb else np.nan
        ratio = _s(mx_new, 'mean') / _s(mx_b, 'mean')
        lines.append((f"true order found ({base})", f"{fb:.0%} ({sum(bool(q.get('order_ok')) for q in kb)}/{len(kb)})", "", None))
        lines.append((f"mean max dB new / {base}",
                      f"{_s(mx_new, 'mean'):.2f} / {_s(mx_b, 'mean'):.2f} = {ratio:.3f}×",
                      f"≤ {TARGETS['max_ratio']}×", ratio <= TARGETS["max_ratio"]))
    else:
        lines.append(("mean max dB (new)", f"{_s(mx_new, 'mean'):.2f}", "", None))
    lines.append(("worst max dB (new)", f"{_s(mx_new, 'max'):.2f}", "", None))
    lines.append(("mean \\|ln var ratio\\| (new)", f"{_s(lnv, 'mean'):.3f}",
                  f"≤ {TARGETS['ln_var']}", _s(lnv, 'mean') <= TARGETS["ln_var"]))
    if base:
        lines.append((f"mean \\|ln var ratio\\| ({base})",
                      f"{_s(_arr(auto[base], 'ln_var')):.3f}", "", None))
    lines.append(("median time (new, CPU s)", f"{_s(t_cpu, 'median'):.2f} (wall {_s(t_wall, 'median'):.2f})",
                  f"≤ {TARGETS['t_median']} s", _s(t_cpu, 'median') <= TARGETS["t_median"]))
    lines.append(("worst time, N ≤ 2049 (new, CPU s)",
                  f"{_s(t_big, 'max'):.2f} (wall {_s(_arr(big, 'wall_s'), 'max'):.2f})",
                  f"≤ {TARGETS['t_worst']} s", _s(t_big, 'max') <= TARGETS["t_worst"]))
    if base:
        tb = _arr(auto[base], "cpu_s")
        lines.append((f"median / worst time ({base}, CPU s)",
                      f"{_s(tb, 'median'):.2f} / {_s(tb, 'max'):.2f}", "", None))
    cov = _arr([q for q in known if "coverage" in q], "coverage")
    if cov.size:
        lines.append(("95 % band's coverage of the truth, rational cases "
                      "(new, mean)", f"{_s(cov, 'mean'):.3f} "
                      f"(min {_s(cov, 'min'):.2f})", "0.9-1.0",
                      0.9 <= _s(cov, 'mean') <= 1.0))
    worse, total = [], 0
    for c in dict.fromkeys(q["case"] for q in sim):
        for r in ORDERS:
            n = _arr(_sel(rows, case=c, method="new", r=r), "max_db")
            s = _arr(_sel(rows, case=c, method="sb10yd", r=r), "max_db")
            if n.size and s.size:
                total += 1
                if n.mean() > s.mean():
                    worse.append(f"{c} r={r}")
    lines.append(("(case, r) with new mean max dB > SB10YD's",
                  f"{len(worse)}/{total}" + (f": {', '.join(worse)}" if worse else ""),
                  "0", not worse))
    errs = sum(bool(q["error"]) for q in rows)
    lines.append(("failed fits / rows", f"{errs}/{len(rows)}", "", None))
    out += ["| measure | value | target | met |", "|---|---|---|---|"]
    for a, b, c, ok in lines:
        out.append(f"| {a} | {b} | {c} | {'' if ok is None else ('yes' if ok else '**no**')} |")
    apis = sorted({q["api"] for q in rows if q["method"] == "new" and q["api"]})
    out += ["", f"new = {', '.join(apis)}; times are per fit inside the "
            f"worker; the whole run took {wall_total:.0f} s wall."]
    return "\n".join(out)


# ------------------------------------------------------------------ main
def run(seeds=5, cases=None, out=None, base=BASE, jobs=2):
    """Run the family; returns (rows, markdown text)."""
    names = list(cases or list(CASES) + [CO2])
    unknown = set(names) - set(CASES) - {CO2}
    if unknown:
        raise SystemExit(f"unknown cases {sorted(unknown)}; choose from "
                         f"{list(CASES) + [CO2]}")
    base = None if (base or "none").lower() == "none" else base
    tasks = [(n, s) for n in names for s in (range(1) if n == CO2 else range(seeds))]
    # longest first (record length x order-8 fits), for the two workers
    cost = {n: CASES[n][3] + 50 * CASES[n][4] if n in CASES else 0 for n in names}
    tasks.sort(key=lambda t: -cost[t[0]])
    t0 = time.perf_counter()
    tmp = tempfile.TemporaryDirectory()
    base_dir = ""
    if base:
        from ab import import_revision
        import_revision(base, tmp.name)
        base_dir = tmp.name
    rows = []
    ctx = get_context("spawn")
    with ctx.Pool(jobs, initializer=_init_worker, initargs=(base_dir,)) as pool:
        for i, res in enumerate(pool.imap_unordered(one, tasks), 1):
            rows += res
            print(f"  [{i}/{len(tasks)}] {res[0]['case']} seed {res[0]['seed']} "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr,
                  flush=True)
    wall_total = time.perf_counter() - t0
    tmp.cleanup()
    order = {n: i for i, n in enumerate(names)}
    meth = {"new": 0, base: 1, "sb10yd": 2}
    rows.sort(key=lambda q: (order[q["case"]], q["seed"], meth[q["method"]],
                             -1 if q["r"] == "auto" else q["r"]))
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "estimates.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            for q in rows:
                w.writerow({c: q.get(c, "") for c in COLUMNS})
    md = [f"# Welch estimates with a known truth (issue 23)", "",
          f"`python benchmarks/estimates.py --seeds {seeds} --cases "
          f"{' '.join(names)} --base {base or 'none'}`", ""]
    md += [case_table(rows, n, base) + "\n" for n in names]
    md.append(summary(rows, base, wall_total))
    text = "\n".join(md)
    if out is not None:
        (out / "estimates.md").write_text(text + "\n")
    return rows, text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--cases", nargs="*", default=None,
                    help=f"case names (default all): {', '.join(list(CASES) + [CO2])}")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    ap.add_argument("--base", default=BASE, metavar="REV|none",
                    help=f"git revision of the baseline (default {BASE})")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    args = ap.parse_args(argv)
    rows, text = run(args.seeds, args.cases, args.out, args.base, args.jobs)
    print(text)
    print(f"\nwrote {args.out}/estimates.csv, estimates.md")


if __name__ == "__main__":
    main()
