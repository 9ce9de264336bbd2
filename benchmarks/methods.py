"""Fitting methods compared by the benchmark, and how they are scored.

A method is a function ``fit(case, order) -> control.StateSpace`` (a
continuous-time shaping filter G with ``|G(j omega)|^2 ~ S``), or a fixed
reference model for the road cases.  Every model is scored with
python-control's own frequency response (``sys.frequency_response``), not
with the package's evaluator, so the package is not graded by itself.
"""

import contextlib
import inspect
import time

import numpy as np
import control as ct
import slycot

import gfs_control as gfs


__all__ = ["Method", "all_methods", "methods_for", "engine_method", "score",
           "median_time", "paired_time", "paired_times", "one_blas_thread",
           "sb10yd_fit", "paper_filter_35", "paper_filter_36",
           "integrated_white_noise_filter", "convergence_factor",
           "paper_kwargs", "plain_lstsq_kwargs", "supported"]


def convergence_factor(a=0.3):
    """chi(s) = a/(s + a), the paper's convergence factor (Section V)."""
    return gfs.road.convergence_factor(a)


# --- reference models of the paper (Section V), copied from the text ---

def _pair(re, im):
    return [complex(-re, im), complex(-re, -im)]


def paper_filter_35():
    """The published order-8 filter (35), times chi(s): 9 states."""
    zeros = [-0.0024, -0.5587] + _pair(0.0042, 0.0254) \
        + _pair(0.0032, 0.0516) + _pair(0.0980, 0.0491)
    poles = [-0.0023, -0.0214] + _pair(0.0041, 0.0263) \
        + _pair(0.0028, 0.0514) + _pair(0.0383, 0.0675)
    return ct.ss(convergence_factor(0.3) * ct.zpk(zeros, poles, 0.0084))


def paper_filter_36():
    """The published order-2 filter (36), times chi(s): 2 states."""
    return ct.ss(convergence_factor(0.3) * ct.zpk([-1.0860], [-0.0304], 0.0116))


def integrated_white_noise_filter(kappa=gfs.road.PAPER_KAPPA,
                                  n0=gfs.road.PAPER_N0):
    """G(s) = sqrt(kappa) 2 pi n0 / s: |G(j 2 pi n)|^2 = kappa (n0/n)^2 (33).

    An integrator: marginally stable, so it is scored as not stable.
    """
    return ct.ss(0.0, 1.0, np.sqrt(kappa) * 2 * np.pi * n0, 0.0)


# --- fitted models ---

def sb10yd_fit(omega, S, order):
    """SLICOT SB10YD: fit sqrt(S) with zero phase, stable and minimum phase.

    Continuous time (``discfl=0``), ``flag=1`` (poles and zeros in the open
    left half plane), default tolerance.  The order returned may be lower.
    """
    w = np.asarray(omega, dtype=float)
    mag = np.sqrt(np.asarray(S, dtype=float))
    n, A, B, C, D = slycot.sb10yd(0, 1, w.size, mag, np.zeros_like(mag), w,
                                  int(order), 0.0)
    if n == 0:
        return ct.ss([], [], [], D)
    return ct.ss(A[:n, :n], B[:n], C[:, :n], D)


class Method:
    """A named way to get a shaping filter for a case and an order.

    ``fit(case, order)`` returns a continuous-time StateSpace; ``fixed`` models
    ignore the order (their own order is reported); ``timed`` is False for
    published models that cost nothing to "fit".
    """

    def __init__(self, name, fit, *, fixed=False, timed=True, applies=None,
                 description=""):
        self.name, self._fit = name, fit
        self.fixed, self.timed = fixed, timed
        self.applies = applies or (lambda case: True)
        self.description = description

    def __call__(self, case, order):
        return self._fit(case, order)


def supported(**kw):
    """The options of `kw` that this version of ``fit_spectrum`` accepts."""
    opts = set(inspect.signature(gfs.fit_spectrum).parameters)
    return {k: v for k, v in kw.items() if k in opts}


def paper_kwargs():
    """The paper's Section V recipe, bare: no positivity fix (Step 4 as is)."""
    kw = (gfs.paper_recipe() if hasattr(gfs, "paper_recipe") else
          dict(lam=0.2, basis=gfs.fir(126), method="dft"))
    kw.update(supported(positivity="raise"))
    return kw


def plain_lstsq_kwargs(lam, basis):
    """Options that make ``fit_spectrum`` the plain Algorithm 3 with lstsq."""
    kw = dict(lam=lam, basis=basis, method="lstsq")
    kw.update(supported(weighting="absolute", prior=None, reduction="summand",
                        refine=False, positivity="raise"))
    return kw


def _gfs(**kw):
    return lambda case, order: gfs.fit_spectrum(case.omega, case.S,
                                                order=order, **kw).G_ss


def _paper_recipe(case, order):
    return gfs.fit_spectrum(case.omega, case.S, order=order,
                            **paper_kwargs()).G_ss


def _paper_recipe_chi(case, order):
    # What the paper publishes and plots: chi(s) times the fitted factor.
    return ct.ss(convergence_factor(0.3) * _paper_recipe(case, order))


def engine_method(module, rev):
    """The defaults of the package as it is at another git revision.

    Parameters
    ----------
    module : module
        That revision's package, imported beside the working tree's (for
        example by ``ab.import_revision(rev, where)``, as ``gfs_base``).
    rev : str
        The revision, for the method's name ``gfs@<rev>``.

    Returns
    -------
    Method
        ``module.fit_spectrum(case.omega, case.S, order=r)``, timed and
        scored like the ``gfs`` method.
    """
    def fit(case, order):
        return module.fit_spectrum(case.omega, case.S, order=order).G_ss

    return Method(f"gfs@{rev}", fit,
                  description=f"the defaults of the engine at {rev}: "
                              f"fit_spectrum(omega, S, order=r) of that "
                              f"revision's package")


def all_methods(extra=()):
    """Every method, in table order (options the package lacks are left out).

    Parameters
    ----------
    extra : sequence of Method, optional
        Methods listed right after ``gfs`` (such as :func:`engine_method`).
    """
    road = lambda case: case.road  # noqa: E731
    out = [
        Method("gfs", _gfs(), description="gfs.fit_spectrum(omega, S, order=r)"),
    ]
    out += list(extra)
    # What the default refinement costs and gains, when the option exists.
    if supported(refine=False):
        out += [Method("gfs-norefine", _gfs(refine=False),
                       description="fit_spectrum(..., refine=False)"),
                Method("gfs-minimax", _gfs(refine="minimax"),
                       description="fit_spectrum(..., refine='minimax')")]
    out += [
        Method("paper", _paper_recipe,
               description="fit_spectrum(**gfs.paper_recipe(), "
                           "positivity='raise'): Section V, lam=0.2, DFT, "
                           "FIR M=126, summand truncation"),
        Method("paper*chi", _paper_recipe_chi, applies=road,
               description="the paper recipe times chi(s)=0.3/(s+0.3), as "
                           "published"),
        Method("sb10yd", lambda c, r: sb10yd_fit(c.omega, c.S, r),
               description="slycot.sb10yd(discfl=0, flag=1) on sqrt(S)"),
        Method("iwn(33)", lambda c, r: integrated_white_noise_filter(),
               fixed=True, timed=False, applies=road,
               description="integrated white noise, eq. (33)"),
        Method("eq35", lambda c, r: paper_filter_35(), fixed=True,
               timed=False, applies=road,
               description="published filter (35), order 8 times chi"),
        Method("eq36", lambda c, r: paper_filter_36(), fixed=True,
               timed=False, applies=road,
               description="published filter (36), order 1 times chi"),
    ]
    return out


def methods_for(case, extra=()):
    """The methods of :func:`all_methods` (with `extra`) that apply to
    `case`."""
    return [m for m in all_methods(extra) if m.applies(case)]


# --- scoring ---

def is_stable(sys):
    p = ct.poles(sys)
    return bool(p.size == 0 or np.max(p.real) < 0)


def is_minimum_phase(sys):
    z = ct.zeros(sys)
    z = z[np.isfinite(z)]
    return bool(z.size == 0 or np.max(z.real) < 0)


def score(sys, omega, S_true, mask=None):
    """Errors of ``|G(j omega)|^2`` against the true spectrum over the band.

    Returns a dict: ``max_db``, ``rms_db`` (of ``10 log10(|G|^2/S)``),
    ``sup_abs`` (``max |(|G|^2 - S)|``), ``sup_rel`` (``sup_abs / max S``),
    ``stable``, ``minphase``, ``states``, and ``slow_pole``: the smallest
    pole modulus over the lowest band frequency (far below 1 is a
    near-integrator, stable only on paper).  With a boolean `mask` the
    errors are taken at ``omega[mask]`` only (``slow_pole`` still refers to
    the whole band).
    """
    sys = ct.ss(sys)
    omega = np.asarray(omega, dtype=float)
    S_true = np.asarray(S_true, dtype=float)
    p = ct.poles(sys)
    w_min = float(np.min(omega[omega > 0]))
    if mask is not None:
        omega, S_true = omega[mask], S_true[mask]
    fit = np.abs(sys.frequency_response(omega).complex
                 .ravel()) ** 2
    with np.errstate(divide="ignore"):
        e = 10.0 * np.log10(fit / S_true)
    sup = float(np.max(np.abs(fit - S_true)))
    return dict(slow_pole=float(np.min(np.abs(p))) / w_min if p.size
                else float("inf"),
                max_db=float(np.max(np.abs(e))),
                rms_db=float(np.sqrt(np.mean(e ** 2))),
                sup_abs=sup, sup_rel=sup / float(np.max(S_true)),
                stable=is_stable(sys), minphase=is_minimum_phase(sys),
                states=sys.nstates)


def median_time(fn, repeats, min_total=0.0):
    """Median wall time of ``fn()`` over `repeats` calls (at least one).

    With `min_total` > 0, keeps calling until that many seconds were spent
    (useful for sub-millisecond functions).
    """
    ts, spent = [], 0.0
    while len(ts) < max(1, repeats) or spent < min_total:
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
        spent += ts[-1]
        if len(ts) >= 10000:
            break
    return float(np.median(ts))


def paired_time(fn, ref, repeats, min_total=0.0):
    """Median wall times of ``fn()`` and ``ref()`` called alternately.

    Interleaving puts the same machine load on both (on a shared machine
    the load drifts within seconds), so ``t_fn / t_ref`` is a fair ratio.
    Returns ``(t_fn, t_ref)``; `repeats` and `min_total` as in
    :func:`median_time` (for the pair).
    """
    t_fn, (t_ref,) = paired_times(fn, [ref], repeats, min_total)
    return t_fn, t_ref


def paired_times(fn, refs, repeats, min_total=0.0, within=None):
    """Median wall times of ``fn()`` and of each reference, called in turn.

    Each round calls every function of `refs` in order, then `fn`, so all
    of them see the same machine load (see :func:`paired_time`).  Each
    reference is called once untimed right before its timed call, so that
    every reference is timed warm, as in a loop of its own calls: a
    sub-millisecond routine such as SB10YD run right after a fit of tens of
    milliseconds takes 1.3-1.7 times as long (cold caches), whatever its
    BLAS threads (``warm_reference.py``).  The references' order turns from
    one round to the next, so that none always comes first after the fit.
    `fn` is timed as it comes: a fit run right after SB10YD and one run
    right after itself took the same time to 1.2 %.

    Parameters
    ----------
    fn : callable
        The function timed against the references.
    refs : sequence of callable
        The references.
    repeats, min_total
        As in :func:`median_time`, for a whole round.
    within : sequence of callable or None, optional
        One per reference: None, or a function returning a context manager
        that the reference is called in (such as :func:`one_blas_thread`'s).
        It is entered before the clock starts and left after it stops, so
        the reference's time does not include it.

    Returns
    -------
    t_fn : float
        Median time of ``fn()``, in seconds.
    t_refs : list of float
        Median time of each reference, in the order of `refs`.
    """
    refs = list(refs)
    within = list(within) if within is not None else [None] * len(refs)
    if len(within) != len(refs):
        raise ValueError("within must have one entry per reference")
    tf, tr, spent = [], [[] for _ in refs], 0.0
    while len(tf) < max(1, repeats) or spent < min_total:
        turn = list(zip(refs, tr, within))
        k = len(tf) % max(len(turn), 1)
        for f, ts, ctx in turn[k:] + turn[:k]:
            with ctx() if ctx is not None else contextlib.nullcontext():
                f()     # untimed: the timed call runs warm
                t = time.perf_counter()
                f()
                ts.append(time.perf_counter() - t)
        t = time.perf_counter()
        fn()
        tf.append(time.perf_counter() - t)
        spent += tf[-1] + sum(ts[-1] for ts in tr)
        if len(tf) >= 10000:
            break
    return float(np.median(tf)), [float(np.median(ts)) for ts in tr]


def one_blas_thread():
    """A factory of context managers that limit BLAS to one thread.

    What ``fit_spectrum`` does inside a fit (``gfs_control._blas``): one
    ``threadpoolctl.ThreadpoolController``, built once (it scans the loaded
    libraries, about 2 ms each time ``threadpool_limits`` is called), and
    ``controller.limit(limits=1, user_api="blas")`` per call.

    Returns
    -------
    callable or None
        ``ctx()`` returns a context manager with one BLAS thread inside;
        None if threadpoolctl is not installed.
    """
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return None
    controller = ThreadpoolController()
    return lambda: controller.limit(limits=1, user_api="blas")
