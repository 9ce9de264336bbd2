"""Many spectra at once: :func:`fit_spectra`, serial or on any executor.

A survey (road segments, wind records, test runs) gives many spectra, often
on one frequency grid.  :func:`fit_spectra` fits each with
:func:`fit_spectrum`, in-process or on a ``concurrent.futures.Executor``:
a ``ProcessPoolExecutor``, or the ``client.get_executor()`` of a
``dask.distributed`` cluster (``pip install 'gfs_control[distributed]'``).
Results come back in input order, a failure in the place of its spectrum.
"""

import concurrent.futures as cf
import math
import sys
import traceback
import warnings

import numpy as np

from .exceptions import FitWarning
from .fitting import fit_spectrum
from .result import _dumps

__all__ = ["fit_spectra"]

_ERRORS = ("return", "raise")
# progress=None shows a bar (tqdm) for batches longer than this
_AUTO_PROGRESS = 100
# default chunks: about this many tasks per batch, whatever its length
_TASKS = 1000


def fit_spectra(omega, S_rows=None, *, executor=None, errors="return",
                progress=None, chunksize=None, **fit_kwargs):
    """Fit shaping filters to many spectra, serially or on an executor.

    Each spectrum is fitted by :func:`fit_spectrum` with the same options;
    the results come back as a list in input order.  Two forms:

    - ``fit_spectra(omega, S_rows)``: K spectra on one grid, `omega` of
      shape (N,) and `S_rows` of shape (K, N) (or a sequence of K arrays of
      N samples each);
    - ``fit_spectra(pairs)``: a sequence of K ``(omega, S)`` pairs, each on
      its own grid.

    Parameters
    ----------
    omega : array_like, shape (N,), or sequence of (omega, S) pairs
        The common frequency grid (as for :func:`fit_spectrum`), or, with
        ``S_rows=None``, the pairs.
    S_rows : array_like, shape (K, N), or sequence of K arrays, optional
        One spectrum per row, sampled at `omega`.  Rows of shape (N, p, p)
        (density matrices) are fitted by :func:`fit_matrix_spectrum`.
    executor : concurrent.futures.Executor, optional
        Where the fits run: a ``ProcessPoolExecutor``, or
        ``client.get_executor()`` of a ``dask.distributed.Client`` (so a
        batch runs on an existing cluster).  Default: serially, in this
        process.  The executor is used, not shut down.
    errors : {'return', 'raise'}
        What a spectrum that cannot be fitted gives: 'return' (default)
        the exception object in its place in the list, the other fits
        unaffected, and one :class:`FitWarning` for the batch that names
        the failed items; 'raise' raises the first failure that comes back
        (in input order when serial), after cancelling the fits not yet
        started, as an exception of the same type whose message starts
        with ``item i:`` (i its index in the batch), chained to the
        original.
    progress : bool, optional
        A progress bar (``tqdm``, on stderr).  Default (None): shown when
        tqdm is installed, the batch has more than 100 spectra, and stderr
        is a terminal or the code runs in a Jupyter kernel.  True forces it
        (ImportError without tqdm), False hides it.
    chunksize : int, optional
        Spectra per task sent to `executor`.  Default: ``ceil(K / 1000)``,
        so that a batch is at most about 1000 tasks and a short batch is one
        spectrum a task (the best load balance).  A task costs about 0.7 ms
        on a ``ProcessPoolExecutor`` and 5-15 ms on a dask cluster (measured
        on two cores): 100 000 road segments one a task would spend minutes
        on that, in tasks of 100 fits (seconds each) it is negligible.
        Ignored when serial.
    **fit_kwargs
        Options of :func:`fit_spectrum` (``order=``, ``lam=``, ``basis=``,
        ``cycles=``, ...), the same for every spectrum.

    Returns
    -------
    list of SpectrumFit
        In input order; with ``errors='return'``, a failed spectrum's
        exception object (usually a ``ValueError``) in its place.  On
        Python 3.11 and later the exception carries a note naming the
        item; from an executor, its ``__cause__`` holds the worker's
        traceback.  When a task is lost (its worker process died: a
        ``BrokenProcessPool``), each of its items gets an exception object
        of its own, of the same type, whose message starts with ``item i:``
        and whose ``__cause__`` is the executor's exception.

    Raises
    ------
    ValueError
        For malformed arguments (lengths that do not match, a bad `errors`
        value, an `executor` that is not an Executor, an option of
        :func:`fit_spectrum` out of range), before any fit runs; the
        message names the argument.
    TypeError
        For a keyword that :func:`fit_spectrum` does not take.
    Exception
        With ``errors='raise'``, the first failure, its message starting
        with ``item i:``.

    Warns
    -----
    FitWarning
        With ``errors='return'``, one warning when any spectrum could not
        be fitted: how many and which items (the first 20 indices).
    FitWarning
        One warning for the batch when any fit warned (a fit with
        ``order=None`` that missed `tol_db`), naming the items; each fit's
        warning messages are also in its ``fit.notes`` (a warning's text is
        added there when the notes do not state it already), whatever the
        executor.  Warnings of other categories are collected and reported
        the same way, one per category.

    See Also
    --------
    fit_spectrum, SpectrumFit

    Notes
    -----
    Each fit runs with warnings recorded (``warnings.catch_warnings``),
    in the worker, so that none is lost in a worker process's stderr; the
    summary is issued in the calling process when the batch is done, so
    ``warnings.simplefilter('error')`` makes it raise only then.  Recording
    warnings is process-global: on a ``ThreadPoolExecutor`` (which gives no
    speed-up here anyway) warnings of concurrent fits may be attributed to
    the wrong spectrum.

    The results are the fits that :func:`fit_spectrum` gives for each
    spectrum in a loop, whatever the executor: a fit depends on its data
    and options only.  Workers send fits back pickled; a
    :class:`SpectrumFit` pickles (its state-space systems are stored by
    their matrices and signal names).

    Fits are small dense problems: several worker processes, each with a
    multi-threaded BLAS, oversubscribe the cores.  ``dask.distributed``
    workers start with one BLAS thread by default; for a
    ``ProcessPoolExecutor`` set ``OPENBLAS_NUM_THREADS=1`` (or the
    variable of your BLAS) before numpy is imported.

    Examples
    --------
    Three first-order spectra on one grid, one of them not a spectrum:

    >>> import warnings
    >>> w = np.logspace(-1, 1, 30)
    >>> rows = [1 / (a**2 + w**2) for a in (0.5, 1.0, 2.0)]
    >>> rows[1] = np.full_like(w, np.nan)
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     fits = gfs.fit_spectra(w, rows, order=1)
    >>> [f.G.poles().real.round(3).tolist() for f in fits[::2]]
    [[-0.5], [-2.0]]
    >>> isinstance(fits[1], ValueError)
    True
    >>> print(caught[0].message)                # doctest: +ELLIPSIS
    1 of 3 spectra could not be fitted: items 1; their exceptions are in
    their places (item 1: ValueError: S must be finite...)

    Spectra on their own grids, as ``(omega, S)`` pairs, with
    ``errors='raise'``:

    >>> pairs = [(w, 1 / (1 + w**2)), (2 * w, 4 / (4 + (2 * w)**2))]
    >>> fits = gfs.fit_spectra(pairs, order=1, errors="raise")
    >>> [isinstance(f.G, ct.TransferFunction) for f in fits]
    [True, True]

    On two worker processes (the same filters as serially):

    >>> from concurrent.futures import ProcessPoolExecutor
    >>> rows = [1 / (a**2 + w**2) for a in (0.5, 1.0, 2.0)]
    >>> with ProcessPoolExecutor(2) as pool:
    ...     fits = gfs.fit_spectra(w, rows, executor=pool, order=1)
    >>> serial = gfs.fit_spectra(w, rows, order=1)
    >>> all(np.array_equal(f.G.den[0][0], g.G.den[0][0])
    ...     for f, g in zip(fits, serial))
    True

    On a dask cluster, ``client = dask.distributed.Client(...)``:

    >>> fits = gfs.fit_spectra(w, rows, executor=client.get_executor(),
    ...                        order=1)                  # doctest: +SKIP
    """
    grid, items = _items(omega, S_rows)
    errors = _check_errors(errors)
    _check_executor(executor)
    _check_fit_kwargs(fit_kwargs)
    chunksize = _check_chunksize(chunksize, len(items))
    bar = _progress_bar(progress, len(items))
    results, warned = [None] * len(items), []
    try:
        if executor is None:
            _serial(grid, items, fit_kwargs, errors, results, warned, bar)
        else:
            _parallel(executor, grid, items, fit_kwargs, errors, chunksize,
                      results, warned, bar)
    finally:
        if bar is not None:
            bar.close()
    if errors == "return":
        _report_failures(results)
    _report(warned, len(items))
    return results


# -- arguments ---------------------------------------------------------------

def _items(omega, S_rows):
    """``(grid, items)``: the common grid and the K rows, or None and the
    K ``(omega, S)`` pairs."""
    if S_rows is None:
        if isinstance(omega, np.ndarray) and omega.dtype != object:
            if omega.ndim == 1:
                raise ValueError(
                    "S_rows is missing: give fit_spectra(omega, S_rows) for "
                    "spectra on one grid omega, or fit_spectra(pairs) with a "
                    "list of (omega, S) pairs")
        try:
            pairs = list(omega)
        except TypeError:
            raise ValueError(
                "with S_rows=None, omega must be a sequence of (omega, S) "
                f"pairs, got {type(omega).__name__}") from None
        if pairs and not any(hasattr(p, "__len__") for p in pairs):
            raise ValueError(
                "S_rows is missing: omega is a list of numbers; give "
                "fit_spectra(omega, S_rows) for spectra on one grid")
        for i, pair in enumerate(pairs):
            if isinstance(pair, (str, bytes)) or not hasattr(pair, "__len__") \
                    or len(pair) != 2:
                raise ValueError(
                    "with S_rows=None, omega must be a sequence of (omega, S) "
                    f"pairs; omega[{i}] is not a pair, got "
                    f"{type(pair).__name__}{_shape(pair)}")
            if np.shape(pair[0])[:1] != np.shape(pair[1])[:1]:
                raise ValueError(
                    f"pair {i}: omega and S must have the same length, got "
                    f"omega[{i}][0] of shape {np.shape(pair[0])} and "
                    f"omega[{i}][1] of shape {np.shape(pair[1])}")
        return None, [tuple(p) for p in pairs]
    n = np.shape(omega)
    if len(n) != 1:
        raise ValueError(
            f"omega must be 1-D, shape (N,), got shape {n}; for spectra on "
            "their own grids pass a list of (omega, S) pairs and S_rows=None")
    if isinstance(S_rows, np.ndarray):
        if S_rows.ndim < 2:
            raise ValueError(
                f"S_rows must have shape (K, N), one spectrum per row, got "
                f"shape {S_rows.shape}; for one spectrum use fit_spectrum")
        rows = S_rows
    else:
        try:
            rows = list(S_rows)
        except TypeError:
            raise ValueError(
                "S_rows must be an array of shape (K, N) or a sequence of K "
                f"arrays, got {type(S_rows).__name__}") from None
    for i, row in enumerate(rows):
        shape = np.shape(row)
        if shape[:1] != n:
            raise ValueError(
                f"S_rows[{i}] must have {n[0]} samples, one per omega, got "
                f"shape {shape}")
    return omega, rows


def _shape(x):
    try:
        shape = np.shape(x) if not isinstance(x, (str, bytes)) else ()
    except ValueError:      # ragged
        return f" of length {len(x)}"
    return f" of shape {shape}" if shape else ""


def _check_errors(errors):
    if not (isinstance(errors, str) and errors in _ERRORS):
        raise ValueError(f"errors must be 'return' or 'raise', got {errors=!r}")
    return errors


def _check_executor(executor):
    if executor is None or isinstance(executor, cf.Executor):
        return
    hint = ("; for a dask Client pass client.get_executor()"
            if hasattr(executor, "get_executor") else "")
    raise ValueError(
        "executor must be a concurrent.futures.Executor or None, got "
        f"executor={type(executor).__name__}{hint}")


def _check_fit_kwargs(kwargs):
    """Names and values of the options, once for the whole batch (not K
    times over in the results)."""
    import inspect

    from .pipeline.stages import check_options

    params = inspect.signature(fit_spectrum).parameters
    for key in kwargs:
        if key in ("omega", "S") or key not in params:
            raise TypeError(
                f"fit_spectra got an unexpected keyword argument {key!r} "
                "(not an option of fit_spectrum)")
    checked = inspect.signature(check_options).parameters
    check_options(**{k: v for k, v in kwargs.items() if k in checked})


def _check_chunksize(chunksize, k):
    if chunksize is None:
        return max(1, math.ceil(k / _TASKS))
    if isinstance(chunksize, bool) or not isinstance(chunksize, (int, np.integer)) \
            or chunksize < 1:
        raise ValueError(
            f"chunksize must be a positive integer or None, got {chunksize=!r}")
    return int(chunksize)


def _progress_bar(progress, total):
    if progress is not None and not isinstance(progress, (bool, np.bool_)):
        raise ValueError(f"progress must be True, False or None, got {progress=!r}")
    if progress is not None and not progress:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        if progress:
            raise ImportError(
                "progress=True needs tqdm (pip install tqdm); progress=None "
                "shows a bar only when it is installed") from None
        return None
    if progress is None and not (total > _AUTO_PROGRESS and _interactive()):
        return None
    return tqdm(total=total, desc="fit_spectra", unit="fit", file=sys.stderr)


def _interactive():
    """stderr is a terminal, or this is a Jupyter kernel."""
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty is not None and isatty()) or "ipykernel" in sys.modules


# -- running -------------------------------------------------------------------

def _fit_one(omega, S, kwargs):
    """``(result, warnings, traceback text)`` for one spectrum; result is
    the fit or the exception.  Warnings are recorded, and their text added
    to the fit's notes when the notes do not say it already."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fit = fit_spectrum(omega, S, **kwargs)
        except Exception as err:   # noqa: BLE001 (returned in its place)
            return err, _warnings(caught), traceback.format_exc()
    ws = _warnings(caught)
    notes = getattr(fit, "notes", None)
    if isinstance(notes, list):
        for cat, msg in ws:
            if not any(msg in note for note in notes):
                notes.append(f"warning ({cat.__name__}): {msg}")
    return fit, ws, None


def _warnings(caught):
    return [(w.category, str(w.message)) for w in caught]


def _fit_chunk(grid, items, kwargs_blob):
    """Fits of a chunk, for a worker: a list of pickled outcomes (each on
    its own, so that one that does not pickle spoils only itself).  The
    options come pickled by :func:`_dumps`, as a basis or prior may hold a
    ``StateSpace``."""
    import pickle

    kwargs = pickle.loads(kwargs_blob)
    out = []
    for item in items:
        omega, S = (grid, item) if grid is not None else item
        outcome = _fit_one(omega, S, kwargs)
        try:
            out.append(_dumps(outcome))
        except Exception as err:   # noqa: BLE001
            res, ws, tb = outcome
            sub = RuntimeError(
                f"the result of this fit could not be sent back: "
                f"{type(res).__name__}: {res} (pickling failed: {err})")
            out.append(_dumps((sub, ws, tb)))
    return out


def _serial(grid, items, kwargs, errors, results, warned, bar):
    for i, item in enumerate(items):
        omega, S = (grid, item) if grid is not None else item
        res, ws, _ = _fit_one(omega, S, kwargs)
        _place(i, res, ws, None, errors, results, warned)
        if bar is not None:
            bar.update(1)


def _parallel(executor, grid, items, kwargs, errors, chunksize, results,
              warned, bar):
    import pickle

    futures, blob = {}, _dumps(kwargs)
    try:
        for start in range(0, len(items), chunksize):
            chunk = items[start:start + chunksize]
            fut = executor.submit(_fit_chunk, grid, chunk, blob)
            futures[fut] = (start, len(chunk))
        for fut in cf.as_completed(futures):
            start, n = futures[fut]
            try:
                outcomes = [pickle.loads(b) for b in fut.result()]
            except Exception as err:   # noqa: BLE001 (a lost task, not a fit)
                # the worker died or the task was lost: every item of it,
                # each with an exception object of its own
                outcomes = [(_named(err, start + j), [], None)
                            for j in range(n)]
            for j, (res, ws, tb) in enumerate(outcomes):
                _place(start + j, res, ws, tb, errors, results, warned)
            if bar is not None:
                bar.update(n)
    finally:
        for fut in futures:   # on 'raise', an interrupt, ...: stop the rest
            fut.cancel()


class _RemoteTraceback(Exception):
    """The traceback of a failure in a worker (as ``__cause__``)."""

    def __init__(self, tb):
        super().__init__(tb)
        self.tb = tb

    def __str__(self):
        return "\n" + self.tb.rstrip()


def _place(i, res, ws, tb, errors, results, warned):
    warned += [(i, cat, msg) for cat, msg in ws]
    if isinstance(res, BaseException):
        if tb is not None and res.__cause__ is None:
            res.__cause__ = _RemoteTraceback(tb)
        if errors == "raise":
            named = _named(res, i)
            if named is res:
                raise res
            raise named from res
        if hasattr(res, "add_note"):
            res.add_note(f"fit_spectra: item {i}")
    results[i] = res


def _named(err, i):
    """An exception like `err` (same type and attributes) whose message
    starts with ``item i:``, chained to `err`; `err` itself if it already
    does.  An exception that cannot be rebuilt so gives a RuntimeError."""
    prefix = f"item {i}: "
    if str(err).startswith(prefix):
        return err
    message = prefix + (str(err) or type(err).__name__)
    try:
        # not copy.copy: with tblib's reducer (installed by importing
        # dask.distributed) the copy shares err's __dict__, notes and all
        new = type(err).__new__(type(err))
        state = dict(err.__dict__)
        if "__notes__" in state:
            state["__notes__"] = list(state["__notes__"])
        new.__dict__.update(state)    # the attributes (min_value, ...)
        new.args = (message,)
        if str(new) != message:       # an exception with its own __str__
            raise TypeError
    except Exception:                 # noqa: BLE001
        new = RuntimeError(f"{prefix}{type(err).__name__}: {err}")
    new.__cause__, new.__traceback__ = err, None
    return new


def _report_failures(results):
    """One FitWarning for the spectra that could not be fitted."""
    failed = [i for i, r in enumerate(results) if isinstance(r, BaseException)]
    if not failed:
        return
    shown = ", ".join(map(str, failed[:20])) + (", ..." if len(failed) > 20
                                                 else "")
    first = results[failed[0]]
    warnings.warn(
        f"{len(failed)} of {len(results)} spectra could not be fitted: items "
        f"{shown}; their exceptions are in their places (item {failed[0]}: "
        f"{type(first).__name__}: {_first_line(first)})",
        FitWarning, stacklevel=3)


def _first_line(err):
    text = str(err).strip()
    return text.splitlines()[0] if text else ""


def _report(warned, k):
    """One warning per category for the whole batch."""
    by_cat = {}
    for i, cat, msg in warned:
        by_cat.setdefault(cat, []).append((i, msg))
    for cat, hits in by_cat.items():
        items = sorted({i for i, _ in hits})
        shown = ", ".join(map(str, items[:10])) + (", ..." if len(items) > 10 else "")
        i0, msg0 = min(hits, key=lambda h: h[0])
        warnings.warn(
            f"{len(items)} of {k} spectra warned ({cat.__name__}), items "
            f"{shown}; item {i0}: {msg0} (each fit's notes give its messages)",
            cat, stacklevel=3)
