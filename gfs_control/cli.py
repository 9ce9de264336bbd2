"""Command line: shaping filters from power spectrum samples.

``python -m gfs_control`` (or ``gfs-control``) with no command fits the road
spectrum of Akcay & Turkay's Section V; ``python -m gfs_control fit FILE``
fits a table of frequency and spectrum samples.  Both print the filter
(zeros, poles, gain), the error over the band and the Hankel singular values,
and can write the filter as JSON (:func:`save_filter`) and a PNG figure.

``--json OUT`` writes as :func:`save_filter` does: a regular file is
replaced only once the new one is complete, a character device or FIFO
(``/dev/stdout``, a named pipe) is written into, a socket is refused.

Exit status: 0 on success, 1 if the fit fails (for example
:class:`NotPositiveRealError`), 2 for bad arguments (``--order 0``,
``--lam nan``), an unreadable or malformed input file, or an output that
cannot be written (``--json /dev/full``: no space left on the device).
"Wrote OUT" is printed only once OUT is written.  Errors are one line on
stderr, and so is each warning of the fit (a :class:`FitWarning`).
"""

import argparse
import os
import sys
import warnings

import numpy as np

from .families import road
from .pipeline.bilinear import _check_lam
from .exceptions import NotPositiveRealError
from .filter_io import read_spectrum, save_filter
from .fitting import _radians, fit_spectrum, paper_recipe
from .pipeline.samples import prepare_samples
from .pipeline.stages import check_lam, check_options

__all__ = ["main"]

_PROG = "python -m gfs_control"


def _fit(f, S, *, order, lam, cycles, fallback=False):
    """The fit the command runs; returns (fit, note or None)."""
    try:
        return fit_spectrum(f, S, order=order, lam=lam, cycles=cycles), None
    except NotPositiveRealError as e:
        if not fallback:
            raise
        note = (f"package defaults failed ({_one_line(e)}); used the paper's "
                "Section V recipe (gfs.paper_recipe())")
        return fit_spectrum(f, S, order=order, cycles=cycles,
                            **paper_recipe()), note


def _one_line(e):
    return " ".join(str(e).split())


def _fmt_roots(roots):
    """Roots, one conjugate pair per entry, sorted by magnitude."""
    roots = np.asarray(roots, dtype=complex)
    out = []
    for r in sorted(roots, key=lambda r: (abs(r), r.imag)):
        if r.imag < 0 and np.any(np.isclose(roots, r.conjugate())):
            continue  # printed with its partner
        if r.imag > 0:
            out.append(f"{r.real:.6g} ± {r.imag:.6g}j")
        else:
            out.append(f"{r.real:.6g}")
    return out


def _report(fit, title, unit, note=None):
    G = fit.G
    print(title)
    print(f"  {len(fit.omega)} samples, omega = {fit.omega.min():.4g} .. "
          f"{fit.omega.max():.4g} rad/{unit}")
    print(f"Filter G(s), order {fit.order}, lam = {fit.lam:.6g}, "
          f"method {fit.method!r}, basis {fit.basis!r}")
    num = np.trim_zeros(np.asarray(G.num[0][0], float), "f")
    den = np.trim_zeros(np.asarray(G.den[0][0], float), "f")
    print(f"  gain: {num[0] / den[0]:.6g}")
    print(f"  driven by white noise of intensity {fit.noise_intensity:.6g} "
          f"(S per {'cycle' if fit.cycles else 'rad'}/{unit}, "
          f"{'one' if fit.onesided else 'two'}-sided)")
    for name, roots in (("zeros", G.zeros()), ("poles", G.poles())):
        print(f"  {name}:")
        for r in _fmt_roots(roots):
            print(f"    {r}")
    err = fit.error_db()
    err = err[np.isfinite(err)]
    print("Error 10 log10(|G(j omega)|^2 / S) over the band: "
          f"max |e| = {np.max(np.abs(err)):.3g} dB, "
          f"RMS = {np.sqrt(np.mean(err**2)):.3g} dB")
    for name, sv in (("Hankel singular values of the summand", fit.hsv),
                     ("Stochastic singular values of the factor",
                      getattr(fit, "ssv", None))):
        if sv is not None:
            sv = np.asarray(sv)
            shown = " ".join(f"{h:.3g}" for h in sv[:12])
            more = f" ... ({sv.size} in all)" if sv.size > 12 else ""
            print(f"{name}: {shown}{more}")
    for n in ([note] if note else []) + list(fit.notes):
        print(f"Note: {n}")


def _save_plot(fit, path, title):
    from matplotlib.figure import Figure

    from .plotting import plot_fit

    fig = Figure(figsize=(6.4, 5.6), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    plot_fit(fit, ax=axs)   # against cycles/unit for a fit made in them
    axs[0].set_title(title, fontsize="medium")
    fig.savefig(os.fspath(path), format="png", dpi=100)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2, as argparse's own)."""

    def error(self, message):
        self.exit(2, f"{_PROG}: error: {message} (see '{self.prog} "
                     "--help')\n")


def _order(text):
    """--order N: a positive integer."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(
            f"must be a positive integer, got {text!r}")
    return n


def _lam(text):
    """--lam L: what fit_spectrum accepts for lam (bilinear._check_lam)."""
    try:
        return _check_lam(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be a finite positive number, got {text!r}") from None


def _parser():
    p = _Parser(
        prog=_PROG,
        description="Fit a stable, minimum-phase shaping filter G(s) with "
                    "|G(j omega)|^2 ~ S(omega) to power spectrum samples "
                    "(Akcay & Turkay's generalized Fourier series).",
        epilog="With no command, runs 'road' (for example 'python -m "
               "gfs_control --plot out.png'). Options of each command: "
               "'python -m gfs_control road --help', '... fit --help'. Exit "
               "status: 0 success, 1 fit failed, 2 bad arguments, input "
               "file or output.")
    sub = p.add_subparsers(dest="command", metavar="{road,fit}")

    def outputs(q):
        q.add_argument("--lam", type=_lam, default=None, metavar="L",
                       help="scaling of the bilinear map (default: the "
                            "package's)")
        q.add_argument("--json", metavar="OUT",
                       help="write the filter as JSON (gfs.load_filter reads "
                            "it); a regular file is replaced once complete, "
                            "a device or FIFO written into")
        q.add_argument("--plot", metavar="PNG",
                       help="write data, fit and error in dB as a PNG figure")

    road_p = sub.add_parser(
        "road", help="fit the road spectrum of the paper's Section V "
                     "(default)",
        description="Fit the split power law road spectrum of Akcay & "
                    "Turkay, Section V (63 samples, 0.01-10 cycles/m).")
    road_p.add_argument("--order", type=_order, default=8, metavar="N",
                        help="filter order (default 8)")
    outputs(road_p)

    fit_p = sub.add_parser(
        "fit", help="fit a table of frequency and spectrum samples",
        description="Fit a two-column table (CSV or white space) of "
                    "frequency and spectrum samples; '#' comments and one "
                    "header line allowed.")
    fit_p.add_argument("file", metavar="FILE", help="input table")
    fit_p.add_argument("--order", type=_order, default=None, metavar="N",
                       help="filter order (default: the package's automatic "
                            "choice)")
    fit_p.add_argument("--cycles", action="store_true",
                       help="first column in cycles per unit (Hz, "
                            "cycles/m) and S per cycle per unit, fitted as "
                            "|G(j 2 pi n)|^2 = S(n), instead of rad per unit")
    outputs(fit_p)
    return p


def main(argv=None):
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 1 if the fit fails, 2 for bad arguments or input.

    Examples
    --------
    >>> from gfs_control.cli import main
    >>> main(["road", "--order", "2"])  # doctest: +ELLIPSIS
    Road spectrum ...
    0
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h",
                                                                "--help")):
        argv.insert(0, "road")
    try:
        args = _parser().parse_args(argv)
    except SystemExit as e:  # argparse: --help (0) or a usage error (2)
        return e.code if isinstance(e.code, int) else 2

    # --cycles: the table's first column in cycles per unit and S per cycle
    # per unit, fitted as such (fit.noise_intensity 1/2); the road example
    # comes in the paper's units, cycles/m and m^2/(cycle/m)
    cycles = args.command == "road" or args.cycles
    try:
        if args.command == "fit":
            f, S = read_spectrum(args.file)
            title = plot_title = f"Spectrum from {args.file}"
            unit = "unit"
        else:
            f, S = road.road_example(cycles=True)
            plot_title = "Road spectrum (Akcay & Turkay, Section V)"
            title = (f"{plot_title}: split power law, kappa = 0.76e-5, "
                     "n0 = 0.15708 cycles/m")
            unit = "m"
    except OSError as e:
        return _error(f"cannot read {args.file}: {e.strerror or e}", 2)
    except ValueError as e:  # malformed table, including bad UTF-8
        return _error(_one_line(e), 2)

    try:  # --lam against the band of these samples is a bad argument;
        # bad samples are a failed fit (1)
        samples = prepare_samples(_radians(f, cycles), S)
    except ValueError:
        samples = None
    if samples is not None and args.lam is not None:
        try:
            check_lam(check_options(lam=args.lam).lam, samples)
        except ValueError as e:
            return _error(_one_line(e), 2)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            fit, note = _fit(f, S, order=args.order, lam=args.lam,
                             cycles=cycles, fallback=args.command == "road")
    except ValueError as e:  # includes NotPositiveRealError
        return _error(f"fit failed: {_one_line(e)}", 1)

    _report(fit, title, unit, note)
    for w in caught:  # one line each, not Python's two-line format
        print(f"{_PROG}: warning: {w.category.__name__}: "
              f"{_one_line(w.message)}", file=sys.stderr)
    try:
        if args.json:
            save_filter(args.json, fit, command=args.command,
                        source=getattr(args, "file", "road example"))
            print(f"Wrote {args.json}")
        if args.plot:
            _save_plot(fit, args.plot, title=plot_title)
            print(f"Wrote {args.plot}")
    except OSError as e:   # e.g. ENOSPC on /dev/full
        return _error(f"cannot write {e.filename}: {e.strerror or e}", 2)
    except ValueError as e:   # an output save_filter refuses (a socket)
        return _error(f"cannot write: {_one_line(e)}", 2)
    return 0


def _error(message, status):
    print(f"{_PROG}: error: {message}", file=sys.stderr)
    return status
