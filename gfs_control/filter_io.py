"""Files: shaping filters to and from JSON, spectrum samples from tables.

A filter file is a JSON object (``"format": "gfs_control.filter"``,
``"version": 2``).  A SISO filter is stored as a transfer function in
python-control's coefficient order (``num``, ``den``, highest power first, as
``ct.tf`` takes them), with the same filter as ``zeros``, ``poles`` and
``gain`` (``[re, im]`` pairs; ``G = gain * prod(s - z) / prod(s - p)``).  A
p x p filter (a :class:`MatrixSpectrumFit`) is stored whole in state space,
its ``A``, ``B``, ``C``, ``D`` and state names (``"form": "ss"``).  Every
file keeps the system's ``name``, ``inputs`` and ``outputs``, the sampling
time ``dt`` (0 for continuous time), and, for a fit, ``lam``, ``order``,
``noise_intensity``, the density convention (``cycles``, ``onesided``), the
data band ``omega_min``, ``omega_max`` (rad/unit, as ``fit.omega``) and a
summary of the fit; free-form ``meta`` goes with it.  Floats are written
with full precision, so the coefficients round-trip exactly.
:func:`read_spectrum` reads the two-column tables of frequency and spectrum
that the command line fits.
"""

import dataclasses
import errno
import json
import math
import os
import re
import secrets
import stat

import numpy as np
import control as ct

from .pipeline.response import _check_coefficients

__all__ = ["save_filter", "load_filter", "FilterInfo", "read_spectrum"]

_FORMAT = "gfs_control.filter"
_VERSION = 2     # 2: names, noise intensity, conventions, band, p x p filters
_GENERIC_NAME = re.compile(r"sys\[\d*\]$")   # python-control's default names


@dataclasses.dataclass(frozen=True)
class FilterInfo:
    """What a filter file says besides the system (``load_filter(path,
    return_info=True)``).

    Attributes
    ----------
    version : int
        Version of the file format (1: written before names and
        conventions were stored; those fields are then None).
    lam : float or None
        Scaling of the bilinear map of the fit (None: a plain system).
    order : int
        Order of the filter (of a fit: ``fit.order``).
    noise_intensity : float or None
        Intensity of the white noise that drives the filter to the fitted
        spectrum (:attr:`SpectrumFit.noise_intensity`).
    cycles, onesided : bool or None
        The density convention of the fitted data (:func:`fit_spectrum`).
    omega_min, omega_max : float or None
        The band of the data, rad per unit (as ``fit.omega``, also with
        ``cycles=True``).
    fit : dict or None
        Summary of the fit: ``method``, ``basis``, ``notes`` and the errors
        in dB (``max_abs_error_db``, ``rms_error_db``).
    meta : dict
        The extra fields given to :func:`save_filter`.

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "G.json")
    >>> w = np.logspace(-1, 1, 30)
    >>> fit = gfs.fit_spectrum(w, 1 / (1 + w**2), order=1, cycles=True)
    >>> _ = gfs.save_filter(path, fit, source="doc")
    >>> G, info = gfs.load_filter(path, return_info=True)
    >>> info.noise_intensity, info.cycles, info.meta
    (0.5, True, {'source': 'doc'})
    """

    version: int
    lam: float = None
    order: int = None
    noise_intensity: float = None
    cycles: bool = None
    onesided: bool = None
    omega_min: float = None
    omega_max: float = None
    fit: dict = None
    meta: dict = dataclasses.field(default_factory=dict)


def _pairs(roots):
    return [[float(r.real), float(r.imag)] for r in np.asarray(roots, complex)]


def _jsonable(x):
    # numpy scalars and arrays in meta
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"meta values must be JSON serializable, got "
                    f"{type(x).__name__}")


def save_filter(path, fit_or_G, **meta):
    """Write a shaping filter to a JSON file.

    Parameters
    ----------
    path : str or os.PathLike
        File to write.  A regular file is replaced only once the new one is
        complete (written beside it, then ``os.replace``): a failed save
        leaves an existing file as it was.  A symbolic link is followed (the
        link stays, its target is replaced).  A character device or a FIFO
        (``/dev/stdout``, a named pipe) is written into directly, as
        ``open(path, 'w')`` would; a FIFO waits for its reader.
    fit_or_G : SpectrumFit or control.TransferFunction or control.StateSpace
        A fit (its filter is saved with ``lam``, ``order``,
        ``noise_intensity``, ``cycles``, ``onesided``, the band of the data,
        the error summary and the notes) or a system.  A SISO filter is
        saved as a transfer function, a p x p one (a
        :class:`MatrixSpectrumFit`'s ``G_ss``, any MIMO system) in state
        space; both with their system, input and output names.
    **meta
        Extra JSON-serializable fields, stored under ``"meta"``.

    Returns
    -------
    data : dict
        What was written.

    Raises
    ------
    ValueError
        If `fit_or_G` is not a fit or system or has non-finite
        coefficients, or if `path` is a socket or a block device.
    TypeError
        If a `meta` value is not JSON serializable.
    OSError
        If the file cannot be written (the error names `path`), including
        a failed write into a device (``ENOSPC`` on ``/dev/full``).

    See Also
    --------
    load_filter

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "G.json")
    >>> G = ct.tf([1, 2], [1, 1], name="road", inputs="w", outputs="z")
    >>> data = gfs.save_filter(path, G, source="doc")
    >>> data["num"], data["den"], data["inputs"], data["meta"]
    ([1.0, 2.0], [1.0, 1.0], ['w'], {'source': 'doc'})
    >>> G = gfs.load_filter(path)
    >>> G.num[0][0], G.den[0][0], G.name
    (array([1., 2.]), array([1., 1.]), 'road')

    A p x p fit is saved whole and comes back as a ``StateSpace``:

    >>> w = np.logspace(-1, 1, 40)
    >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
    >>> fit = gfs.fit_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w),
    ...                        outputs=["left", "right"])
    >>> _ = gfs.save_filter(path, fit)
    >>> G = gfs.load_filter(path)
    >>> G.output_labels, G.nstates == fit.G_ss.nstates
    (['left', 'right'], True)
    """
    from .result import SpectrumFit

    out = {"format": _FORMAT, "version": _VERSION}
    if isinstance(fit_or_G, SpectrumFit):
        fit = fit_or_G
        siso = fit.G_ss.ninputs == 1 and fit.G_ss.noutputs == 1
        out.update(_system_fields(fit.G if siso else fit.G_ss))
        out.update(lam=float(fit.lam), order=int(fit.order),
                   noise_intensity=float(fit.noise_intensity),
                   cycles=bool(fit.cycles), onesided=bool(fit.onesided),
                   omega_min=float(np.min(fit.omega)),
                   omega_max=float(np.max(fit.omega)))
        out["fit"] = _fit_summary(fit)
    elif isinstance(fit_or_G, (ct.TransferFunction, ct.StateSpace)):
        # before python-control converts it; improper SISO filters may be
        # saved (as transfer functions), MIMO ones go to state space
        siso = fit_or_G.ninputs == 1 and fit_or_G.noutputs == 1
        _check_coefficients(fit_or_G, "fit_or_G", proper=not siso)
        out.update(_system_fields(fit_or_G))
        out.update(lam=None, noise_intensity=None, cycles=None, onesided=None,
                   omega_min=None, omega_max=None)
    else:
        raise ValueError(
            "fit_or_G must be a SpectrumFit, TransferFunction or StateSpace, "
            f"got {type(fit_or_G).__name__}")
    out["meta"] = meta
    # Serialize first: a bad meta value fails before any file is touched.
    text = json.dumps(out, indent=1, allow_nan=False, default=_jsonable) + "\n"
    _write_text(os.fspath(path), text)
    return out


def _system_fields(sys):
    """The file's fields of a system: names, then the SISO transfer function
    or the MIMO state space, and ``dt``."""
    name = None if _GENERIC_NAME.match(sys.name) else sys.name
    out = {"name": name, "inputs": list(sys.input_labels),
           "outputs": list(sys.output_labels)}
    if sys.ninputs == 1 and sys.noutputs == 1:
        G = ct.tf(sys)
        num = np.trim_zeros(np.atleast_1d(np.asarray(G.num[0][0], float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(G.den[0][0], float)), "f")
        if num.size == 0:
            num = np.zeros(1)
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise ValueError("fit_or_G has non-finite coefficients as a "
                             "transfer function")
        out.update(form="tf", num=num.tolist(), den=den.tolist(),
                   zeros=_pairs(np.roots(num)), poles=_pairs(np.roots(den)),
                   gain=float(num[0] / den[0]), order=den.size - 1)
    else:
        G = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
        out.update(form="ss", states=list(G.state_labels),
                   **{m: np.asarray(getattr(G, m), float).tolist()
                      for m in "ABCD"}, order=G.nstates)
    out["dt"] = 0 if G.dt in (0, None) else G.dt
    return out


def _fit_summary(fit):
    err = np.asarray(fit.error_db(), float)
    err = err[np.isfinite(err)]
    out = {"method": fit.method, "basis": repr(fit.basis),
           "notes": list(fit.notes)}
    if err.size:
        out.update(max_abs_error_db=float(np.max(np.abs(err))),
                   rms_error_db=float(np.sqrt(np.mean(err**2))))
    return out


def _write_text(path, text):
    """Write `text` to `path`: a regular (or new) file is replaced
    atomically, a character device or FIFO is written into, anything else
    is refused.  Symbolic links are followed."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None       # a new file (or a dangling link's new target)
    except OSError as e:
        raise OSError(e.errno, e.strerror, path) from None
    if mode is None or stat.S_ISREG(mode):
        _replace_file(path, text)
    elif stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        _write_into(path, text.encode("utf-8"))
    elif stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), path)
    else:
        kind = "a socket" if stat.S_ISSOCK(mode) else "a block device"
        raise ValueError(
            f"path must be a regular file, a character device or a FIFO, got "
            f"{path=!r}, which is {kind}")


def _write_into(path, data):
    """Write `data` into an existing device or FIFO (no temporary file: a
    device node must never be replaced)."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NOCTTY)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                if n <= 0:
                    raise OSError(errno.EIO, "the device took no data")
                view = view[n:]
        finally:
            os.close(fd)
    except OSError as e:
        raise OSError(e.errno, e.strerror, path) from None


def _replace_file(path, text):
    """Write `text` to a new file beside `path`, then move it onto `path`."""
    target = os.path.realpath(path)  # replace a symlink's target, not the link
    folder, base = os.path.split(target)
    tmp = os.path.join(folder, f".{base}.{secrets.token_hex(4)}.tmp")
    try:
        # O_EXCL: never clobber; mode 0o666 lets the umask apply as for open()
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as e:
        raise OSError(e.errno, e.strerror, path) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        try:
            os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))
        except FileNotFoundError:
            pass  # a new file keeps the umask's mode
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise OSError(e.errno, e.strerror, path) from e
        raise


def _finite_number(v):
    """A JSON number that is a finite double (huge integers are not)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond 1.8e308
        return False


def _coefficients(data, key, path):
    x = data.get(key)
    if not isinstance(x, list) or not x or not all(map(_finite_number, x)):
        raise ValueError(
            f"{path}: {key!r} must be a non-empty list of finite numbers "
            f"(coefficients, highest power first), got {_short(x)}")
    return np.asarray(x, dtype=float)


def _matrix(data, key, rows, cols, path):
    """A rows x cols matrix stored as a list of rows (numpy's tolist())."""
    x = data.get(key)
    if not (isinstance(x, list) and len(x) == rows and all(
            isinstance(r, list) and len(r) == cols
            and all(map(_finite_number, r)) for r in x)):
        raise ValueError(
            f"{path}: {key!r} must be a {rows} x {cols} matrix (a list of "
            f"{rows} rows of {cols} finite numbers, for the file's "
            f"{len(data['states'])} states, {len(data['inputs'])} inputs and "
            f"{len(data['outputs'])} outputs), got {_short(x)}")
    return np.array(x, dtype=float).reshape(rows, cols)


def _labels(data, key, path, n=None):
    """A list of signal names, or None when the file has none."""
    x = data.get(key)
    if x is None and n is not None:
        return None
    if not (isinstance(x, list) and all(isinstance(s, str) for s in x)
            and (n is None or len(x) == n)):
        size = "" if n is None else f" of {n}"
        raise ValueError(f"{path}: {key!r} must be a list{size} of strings "
                         f"(signal names), got {_short(x)}")
    return x


def _field(data, key, path, ok, expected):
    """An optional field (None when absent) that must pass `ok`."""
    x = data.get(key)
    if x is not None and not ok(x):
        raise ValueError(f"{path}: {key!r} must be {expected} or null, got "
                         f"{_short(x)}")
    return x


def _short(x, limit=80):
    """repr of a JSON value, cut to `limit` characters."""
    try:
        r = repr(x)
    except (RecursionError, ValueError):
        return f"a {type(x).__name__}"
    return r if len(r) <= limit else r[:limit] + "..."


def _read_text(path):
    """The text of a UTF-8 file (BOM allowed); other encodings: ValueError."""
    with open(path, "rb") as f:
        raw = f.read()
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(
            f"{path}: not a UTF-8 text file ({e}); save it as UTF-8 (in Excel: "
            "CSV UTF-8)") from None


def _read_json(path):
    text = _read_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not a JSON file ({e})") from None
    except RecursionError:
        raise ValueError(f"{path}: not a filter file (JSON nested too deeply)"
                         ) from None
    except ValueError as e:  # e.g. an integer of more than 4300 digits
        raise ValueError(f"{path}: not a filter file ({e})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object with 'num' and "
                         f"'den', got {type(data).__name__}")
    return data


def _check_version(data, path):
    """The file's format version; a foreign format or a newer version is
    refused.  A hand-written file may leave both out (version 1)."""
    fmt = data.get("format", _FORMAT)
    if fmt != _FORMAT:
        raise ValueError(
            f"{path}: expected format {_FORMAT!r}, got format {_short(fmt)}: "
            "not a filter file of gfs_control")
    version = data.get("version", 1)
    if isinstance(version, bool) or not isinstance(version, int) \
            or version < 1:
        raise ValueError(f"{path}: 'version' must be an integer from 1 to "
                         f"{_VERSION}, got {_short(version)}")
    if version > _VERSION:
        raise ValueError(
            f"{path}: the file has format version {version}, newer than this "
            f"gfs_control reads (versions 1 to {_VERSION}); upgrade "
            "gfs_control to read it")
    return version


def load_filter(path, *, return_info=False):
    """Read a filter written by :func:`save_filter`.

    Parameters
    ----------
    path : str or os.PathLike
    return_info : bool
        Also return what the file says besides the system.

    Returns
    -------
    G : control.TransferFunction or control.StateSpace
        A SISO filter as a transfer function (from the stored ``num`` and
        ``den``), a p x p filter as the state space that was saved; with
        the saved system, input and output names and ``dt``.
    info : FilterInfo
        Only with `return_info`: ``noise_intensity``, ``cycles``,
        ``onesided``, the band of the data, ``lam``, ``order``, the fit's
        summary and ``meta``.

    Raises
    ------
    OSError
        If the file cannot be read.
    ValueError
        If it is not such a JSON file (not UTF-8, not JSON, nested too
        deeply, a number beyond double precision, another ``format``, a
        ``version`` newer than this package writes, ...); the message names
        the file and the field.  Files of format version 1 (without names
        and conventions) are read, and so are hand-written files without
        ``format`` and ``version``.

    See Also
    --------
    save_filter, FilterInfo

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "G.json")
    >>> _ = gfs.save_filter(path, ct.tf([0.3], [1, 0.3]))
    >>> G = gfs.load_filter(path)
    >>> G.poles()
    array([-0.3+0.j])
    >>> G, info = gfs.load_filter(path, return_info=True)
    >>> info.version, info.order, info.noise_intensity
    (2, 1, None)
    """
    path = os.fspath(path)
    data = _read_json(path)
    version = _check_version(data, path)
    form = data.get("form", "tf")
    if form not in ("tf", "ss"):
        raise ValueError(f"{path}: 'form' must be 'tf' or 'ss', got "
                         f"{_short(form)}")
    dt = data.get("dt", 0)
    if dt is not True and (not _finite_number(dt) or dt < 0):
        raise ValueError(
            f"{path}: 'dt' must be 0 (continuous), a positive sampling time "
            f"or true, got {_short(dt)}")
    name = _field(data, "name", path, lambda x: isinstance(x, str), "a string")
    n_io = 1 if form == "tf" else None
    names = dict(name=name, inputs=_labels(data, "inputs", path, n_io),
                 outputs=_labels(data, "outputs", path, n_io))
    try:
        if form == "tf":
            num = _coefficients(data, "num", path)
            den = _coefficients(data, "den", path)
            if not np.any(den != 0):
                raise ValueError(f"{path}: 'den' must not be all zeros")
            G = ct.tf(num, den, dt, **names)
            _check_coefficients(G, f"{path}: the filter", proper=False)
        else:
            n = len(_labels(data, "states", path))
            m, p = len(names["inputs"]), len(names["outputs"])
            A, B, C, D = (_matrix(data, key, *shape, path) for key, shape in
                          zip("ABCD", ((n, n), (n, m), (p, n), (p, m))))
            G = ct.ss(A, B, C, D, dt, states=data["states"], **names)
    except ValueError as e:  # python-control's, e.g. a name with a '.'
        if str(e).startswith(path):
            raise
        raise ValueError(f"{path}: {e}") from None
    if not return_info:
        return G
    return G, _info(data, version, path)


def _info(data, version, path):
    def number(x):
        return _finite_number(x) and x >= 0

    def flag(x):
        return isinstance(x, bool)

    order = _field(data, "order", path, lambda x: isinstance(x, int)
                   and not flag(x) and x >= 0, "a non-negative integer")
    fit = _field(data, "fit", path, lambda x: isinstance(x, dict), "an object")
    meta = _field(data, "meta", path, lambda x: isinstance(x, dict),
                  "an object")
    return FilterInfo(
        version=version, lam=_field(data, "lam", path, number, "a number"),
        order=order,
        noise_intensity=_field(data, "noise_intensity", path, number,
                               "a number"),
        cycles=_field(data, "cycles", path, flag, "true, false"),
        onesided=_field(data, "onesided", path, flag, "true, false"),
        omega_min=_field(data, "omega_min", path, number, "a number"),
        omega_max=_field(data, "omega_max", path, number, "a number"),
        fit=fit, meta={} if meta is None else meta)


def _float_or_none(text):
    try:
        return float(text)
    except ValueError:
        return None


def read_spectrum(path):
    """Read two columns, frequency and spectrum, from a CSV or text table.

    Columns are separated by commas, semicolons or white space.  Blank
    lines and ``#`` comments are skipped.  The first line is a header if
    none of its fields is a number (``n [cycles/m], S [m^3]``); a line with
    a number and a non-number (a typo such as ``0.1, 1e-3x``) is an error.
    The file must be UTF-8; a byte-order mark (Excel's "CSV UTF-8") is
    allowed.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    frequency, S : ndarray
        The two columns as they stand, in file order: one unit system, the
        file's.  A first column in cycles per unit (Hz, cycles/m) with S
        per cycle per unit is fitted with ``fit_spectrum(f, S,
        cycles=True)``; one in rad per unit with S per rad per unit as it
        is.

    Raises
    ------
    OSError
        If the file cannot be read.
    ValueError
        If the file is not UTF-8 text, or a line does not hold two finite
        numbers; the message gives the file, the line number and the value.

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "S.csv")
    >>> with open(path, "w") as f:
    ...     _ = f.write("n,S  # cycles/m, m^3\\n0.5,2e-6\\n1,1e-6\\n")
    >>> n, S = gfs.read_spectrum(path)
    >>> n, S
    (array([0.5, 1. ]), array([2.e-06, 1.e-06]))
    >>> fit = gfs.fit_spectrum(n, S, cycles=True, order=1)
    """
    path = os.fspath(path)
    lines = _read_text(path).splitlines()
    rows, first = [], True
    for lineno, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        fields = text.replace(",", " ").replace(";", " ").split()
        values = [_float_or_none(x) for x in fields]
        is_first, first = first, False
        if is_first and all(v is None for v in values):
            continue  # a header: no field of it is a number
        bad = [x for x, v in zip(fields, values) if v is None]
        if bad:
            raise ValueError(
                f"{path}:{lineno}: expected two numbers, got {bad[0]!r} in "
                f"{text!r}")
        if len(values) != 2:
            raise ValueError(
                f"{path}:{lineno}: expected 2 columns (frequency, spectrum), "
                f"got {len(values)}: {text!r}")
        if not all(np.isfinite(values)):
            raise ValueError(
                f"{path}:{lineno}: values must be finite, got {text!r}")
        rows.append(values)
    if not rows:
        raise ValueError(f"{path}: no data rows (expected two columns: "
                          "frequency, spectrum)")
    data = np.array(rows)
    return data[:, 0], data[:, 1]
