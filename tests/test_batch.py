"""fit_spectra: batches serially and on executors (issue 13, item 2).

The results are the fits of ``fit_spectrum`` in a loop, in input order,
whatever the executor: the filters are compared coefficient by coefficient.
A spectrum that cannot be fitted gives its exception in its place; warnings
raised in workers end up in the fits' notes and in one summary warning.
The spectra are first-order, N = 30, order 1 (about 0.1 s a fit), so that
the process pool and the dask cluster are what the time goes on.
"""

import concurrent.futures as cf
import functools
import multiprocessing
import os
import pickle
import sys
import warnings

import numpy as np
import pytest

import control as ct
import gfs_control as gfs

W = np.logspace(-1, 1, 30)
POLES = (0.3, 0.5, 1.0, 2.0, 3.0)
ROWS = np.array([a / (a**2 + W**2) for a in POLES])
# a 10 dB step between two samples: order=None misses tol_db=1e-3 and warns
# (the case of test_trust.py)
W_STEP = np.logspace(-1, 1, 8)
S_STEP = np.r_[1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 10.0]


@pytest.fixture(scope="module")
def pool():
    with cf.ProcessPoolExecutor(2) as ex:
        yield ex


@pytest.fixture(scope="module")
def dask_executor():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, processes=True,
                                  threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client.get_executor()


@pytest.fixture(params=["serial", "process", "dask"])
def executor(request):
    if request.param == "serial":
        return None
    return request.getfixturevalue("pool" if request.param == "process"
                                   else "dask_executor")


def _same_filter(a, b):
    """Identical transfer functions (to 1e-12 relative, coefficient-wise)."""
    for x, y in ((a.G.num[0][0], b.G.num[0][0]), (a.G.den[0][0], b.G.den[0][0])):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=0)
    assert a.notes == b.notes


def test_same_filters_as_fit_spectrum_in_input_order(executor):
    serial = [gfs.fit_spectrum(W, row, order=1) for row in ROWS]
    fits = gfs.fit_spectra(W, ROWS, executor=executor, order=1)
    assert len(fits) == len(ROWS)
    for fit, ref, a in zip(fits, serial, POLES):
        assert isinstance(fit, gfs.SpectrumFit)
        _same_filter(fit, ref)
        np.testing.assert_allclose(fit.G.poles(), [-a], rtol=1e-6)


def test_failures_come_back_in_place(executor):
    rows = [ROWS[0], np.zeros_like(W), ROWS[2], np.full_like(W, np.nan), ROWS[4]]
    with pytest.warns(gfs.FitWarning, match="could not be fitted"):
        fits = gfs.fit_spectra(W, rows, executor=executor, order=1)
    assert [type(f).__name__ for f in fits] == [
        "SpectrumFit", "ValueError", "SpectrumFit", "ValueError", "SpectrumFit"]
    assert "zero everywhere" in str(fits[1])
    assert "must be finite" in str(fits[3])
    if sys.version_info >= (3, 11):
        assert "fit_spectra: item 3" in fits[3].__notes__
    if executor is not None:   # the worker's traceback travels as the cause
        assert "Traceback" in str(fits[1].__cause__)
    _same_filter(fits[2], gfs.fit_spectrum(W, ROWS[2], order=1))


def test_errors_raise_reraises_the_failure(executor):
    rows = [ROWS[0], np.full_like(W, np.nan), ROWS[2]]
    with pytest.raises(ValueError, match="must be finite"):
        gfs.fit_spectra(W, rows, executor=executor, order=1, errors="raise")


# ------------------------------------------------------ issue 21, item 2
def _failure_warnings(record):
    return [r for r in record if issubclass(r.category, gfs.FitWarning)
            and "could not be fitted" in str(r.message)]


def test_errors_return_warns_once_with_the_items(executor):
    pairs = [(W, ROWS[0]), (W, np.where(W > 1, np.nan, ROWS[1])), (W, ROWS[2]),
             (np.r_[-1.0, W[1:]], ROWS[3]), (W, ROWS[4])]   # NaN; omega < 0
    with pytest.warns(gfs.FitWarning) as record:
        fits = gfs.fit_spectra(pairs, executor=executor, order=1)
    [warning] = _failure_warnings(record)
    assert str(warning.message).startswith(
        "2 of 5 spectra could not be fitted: items 1, 3; their exceptions are "
        "in their places (item 1: ValueError: S must be finite")
    assert [isinstance(f, ValueError) for f in fits] == [False, True, False,
                                                         True, False]
    # no failure: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gfs.fit_spectra(W, ROWS[:2], executor=executor, order=1)


def test_errors_raise_names_the_item(executor):
    rows = [ROWS[0], ROWS[1], np.full_like(W, np.nan)]
    with pytest.raises(ValueError, match=r"^item 2: S must be finite") as err:
        gfs.fit_spectra(W, rows, executor=executor, order=1, errors="raise")
    assert type(err.value) is ValueError          # `except ValueError` works
    cause = err.value.__cause__                   # the fit's own exception
    assert type(cause) is ValueError and str(cause).startswith("S must be")


def test_errors_raise_keeps_the_type_and_attributes(monkeypatch):
    import gfs_control.batch as batch

    @functools.wraps(gfs.fit_spectrum)
    def not_pr(omega, S, **kwargs):
        if S[0] == ROWS[1][0]:
            raise gfs.NotPositiveRealError("not positive real", min_value=-1.0)
        return gfs.fit_spectrum(omega, S, **kwargs)

    monkeypatch.setattr(batch, "fit_spectrum", not_pr)
    with pytest.raises(gfs.NotPositiveRealError,
                       match=r"^item 1: not positive real$") as err:
        gfs.fit_spectra(W, ROWS[:3], order=1, errors="raise")
    assert err.value.min_value == -1.0


class _DyingPool(cf.ProcessPoolExecutor):
    """A process pool whose worker dies (os._exit) on its first task.  Its
    worker is started by a fork server, not forked from this process, which
    may be running a dask cluster's threads by then."""

    def __init__(self):
        super().__init__(1, mp_context=multiprocessing.get_context("forkserver"))

    def submit(self, fn, *args, **kwargs):
        return super().submit(os._exit, 1)


def test_a_dead_worker_gives_each_item_its_own_exception():
    with _DyingPool() as pool, pytest.warns(gfs.FitWarning) as record:
        fits = gfs.fit_spectra(W, ROWS, executor=pool, order=1, chunksize=2)
    assert all(isinstance(f, cf.process.BrokenProcessPool) for f in fits)
    for i, fit in enumerate(fits):
        assert str(fit).startswith(f"item {i}: "), str(fit)
        assert isinstance(fit.__cause__, cf.process.BrokenProcessPool)
        if sys.version_info >= (3, 11):
            assert fit.__notes__ == [f"fit_spectra: item {i}"]
    assert all(fits[i] is not fits[j] for i in range(5) for j in range(i))
    assert str(_failure_warnings(record)[0].message).startswith(
        "5 of 5 spectra could not be fitted: items 0, 1, 2, 3, 4;")
    with _DyingPool() as pool, \
            pytest.raises(cf.process.BrokenProcessPool, match=r"^item \d: "):
        gfs.fit_spectra(W, ROWS, executor=pool, order=1, errors="raise")


def test_pairs_on_their_own_grids(pool):
    pairs = [(W * k, row) for k, row in zip((1.0, 2.0, 0.5), ROWS)]
    for ex in (None, pool):
        fits = gfs.fit_spectra(pairs, executor=ex, order=1)
        for fit, (w, S) in zip(fits, pairs):
            _same_filter(fit, gfs.fit_spectrum(w, S, order=1))
            np.testing.assert_array_equal(fit.omega, w)


def test_chunks_keep_the_order(pool):
    fits = gfs.fit_spectra(W, ROWS, executor=pool, order=1, chunksize=2)
    for fit, a in zip(fits, POLES):
        np.testing.assert_allclose(fit.G.poles(), [-a], rtol=1e-6)


def test_options_holding_systems_travel(pool):
    basis = gfs.laguerre(0.5, 6)
    ref = gfs.fit_spectrum(W, ROWS[1], order=1, basis=basis)   # caches its ss
    prior = ct.ss(ct.tf([1.0], [1.0, 5.0]))
    fits = gfs.fit_spectra(W, ROWS[1:3], executor=pool, order=1, basis=basis)
    _same_filter(fits[0], ref)
    fits = gfs.fit_spectra(W, ROWS[1:3], executor=pool, order=1, prior=prior,
                           errors="raise")
    assert fits[0].G_ss.nstates == 2


def test_empty_batch():
    assert gfs.fit_spectra(W, np.empty((0, W.size))) == []
    assert gfs.fit_spectra([]) == []


def test_sequence_of_rows_and_options_passed_on():
    fits = gfs.fit_spectra(W, list(ROWS[:2]), order=1, cycles=True,
                           inputs="w", outputs="d", name="road")
    assert fits[0].noise_intensity == 0.5
    assert fits[1].G.input_labels == ["w"] and fits[1].G.name == "road"


@pytest.mark.parametrize("where", ["serial", "process"])
def test_worker_warnings_reach_notes_and_one_summary(where, pool):
    ex = None if where == "serial" else pool
    pairs = [(W, ROWS[0]), (W_STEP, S_STEP)]
    with pytest.warns(gfs.FitWarning, match=r"1 of 2 spectra warned "
                      r"\(FitWarning\), items 1; item 1: no order up to 3") as rec:
        fits = gfs.fit_spectra(pairs, executor=ex, tol_db=1e-3)
    assert len([r for r in rec if issubclass(r.category, gfs.FitWarning)]) == 1
    assert any("no order up to 3" in n for n in fits[1].notes)
    assert not any("no order up to" in n for n in fits[0].notes)


def test_other_warnings_are_noted_on_the_fit(monkeypatch):
    import gfs_control.batch as batch

    @functools.wraps(gfs.fit_spectrum)
    def noisy_fit(omega, S, **kwargs):
        warnings.warn("something numerical", RuntimeWarning)
        return gfs.fit_spectrum(omega, S, **kwargs)

    monkeypatch.setattr(batch, "fit_spectrum", noisy_fit)
    with pytest.warns(RuntimeWarning, match="2 of 2 spectra warned"):
        fits = gfs.fit_spectra(W, ROWS[:2], order=1)
    assert fits[0].notes[-1] == "warning (RuntimeWarning): something numerical"


class _LostTasks(cf.Executor):
    """An executor whose every task is lost (a worker that died)."""

    def submit(self, fn, *args, **kwargs):
        fut = cf.Future()
        fut.set_exception(cf.process.BrokenProcessPool("worker died"))
        return fut


def test_a_lost_task_fails_its_items_not_the_batch():
    with pytest.warns(gfs.FitWarning, match="5 of 5 spectra could not be"):
        fits = gfs.fit_spectra(W, ROWS, executor=_LostTasks(), order=1,
                               chunksize=2)
    assert len(fits) == len(ROWS)
    assert all(isinstance(f, cf.process.BrokenProcessPool) for f in fits)
    assert len({id(f) for f in fits}) == len(ROWS)
    assert [str(f) for f in fits] == [f"item {i}: worker died" for i in range(5)]
    with pytest.raises(cf.process.BrokenProcessPool):
        gfs.fit_spectra(W, ROWS, executor=_LostTasks(), order=1, errors="raise")


def test_fit_pickles():
    fit = gfs.fit_spectrum(W, ROWS[1], order=1, inputs="w", outputs="d",
                           name="road")
    fit.hsv, fit.Gd                                  # cached ones travel too
    back = pickle.loads(pickle.dumps(fit))
    assert isinstance(back, gfs.SpectrumFit)
    np.testing.assert_array_equal(back.G.num[0][0], fit.G.num[0][0])
    np.testing.assert_array_equal(back.G.den[0][0], fit.G.den[0][0])
    assert back.notes == fit.notes
    for name in ("G_ss", "H", "H_raw", "H_reduced", "Gd"):
        a, b = getattr(fit, name), getattr(back, name)
        assert isinstance(b, ct.StateSpace) and b.dt == a.dt
        for m in "ABCD":
            np.testing.assert_array_equal(getattr(b, m), getattr(a, m))
    assert back.G_ss.input_labels == ["w"] and back.G_ss.output_labels == ["d"]
    assert back.G_ss.name == fit.G_ss.name
    np.testing.assert_array_equal(back.spectrum(), fit.spectrum())
    np.testing.assert_array_equal(back.error_db(), fit.error_db())
    assert back.variance() == fit.variance()
    assert back.variance((0.1, 1.0)) == fit.variance((0.1, 1.0))
    np.testing.assert_array_equal(back.hsv, fit.hsv)
    assert back.basis.poles.tolist() == fit.basis.poles.tolist()
    assert repr(back) == repr(fit)
    # a fresh fit (nothing cached) too, and the restored one works in python-control
    fresh = pickle.loads(pickle.dumps(gfs.fit_spectrum(W, ROWS[0], order=1)))
    assert fresh.Gd.nstates == 1
    assert ct.feedback(back.G_ss, 1).nstates == 1


def test_matrix_fit_pickles():
    w = np.logspace(-1, 1, 40)
    G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
    fit = gfs.fit_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
    back = pickle.loads(pickle.dumps(fit))
    assert isinstance(back, gfs.MatrixSpectrumFit)
    for m in "ABCD":
        np.testing.assert_array_equal(getattr(back.G_ss, m),
                                      getattr(fit.G_ss, m))
    np.testing.assert_array_equal(back.spectrum(), fit.spectrum())
    assert repr(back) == repr(fit)


@pytest.mark.parametrize("args, kwargs, match", [
    ((W, ROWS[:, :-1]), {}, r"S_rows\[0\] must have 30 samples, one per omega, "
                             r"got shape \(29,\)"),
    ((W, [ROWS[0], ROWS[1][:5]]), {}, r"S_rows\[1\] must have 30 samples"),
    ((W, ROWS[0]), {}, r"S_rows must have shape \(K, N\)"),
    ((W,), {}, "S_rows is missing"),
    ((list(W),), {}, "S_rows is missing"),
    ((ROWS, ROWS), {}, r"omega must be 1-D, shape \(N,\)"),
    (([(W, ROWS[0]), W],), {}, r"omega\[1\] is not a pair"),
    (([(W, ROWS[0][:3])],), {}, r"pair 0: omega and S must have the same length"),
    ((W, ROWS), {"errors": "ignore"}, r"errors must be 'return' or 'raise', "
                                       r"got errors='ignore'"),
    ((W, ROWS), {"executor": object()}, "executor must be a "
                                         "concurrent.futures.Executor or None"),
    ((W, ROWS), {"chunksize": 0}, "chunksize must be a positive integer"),
    ((W, ROWS), {"progress": "yes"}, "progress must be True, False or None"),
    ((W, ROWS), {"order": -1}, "order"),
])
def test_bad_arguments_name_themselves(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gfs.fit_spectra(*args, **kwargs)


def test_a_dask_client_is_not_an_executor():
    class Client:                     # the shape of dask.distributed.Client
        def get_executor(self):
            pass

    with pytest.raises(ValueError, match=r"pass client.get_executor\(\)"):
        gfs.fit_spectra(W, ROWS, executor=Client())


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected keyword argument 'oder'"):
        gfs.fit_spectra(W, ROWS, oder=1)


def test_progress_bar(capsys):
    pytest.importorskip("tqdm")
    gfs.fit_spectra(W, ROWS[:2], order=1, progress=True)
    assert "fit_spectra" in capsys.readouterr().err
    gfs.fit_spectra(W, ROWS[:2], order=1)           # short batch: no bar
    gfs.fit_spectra(W, ROWS[:2], order=1, progress=False)
    assert capsys.readouterr().err == ""


def test_progress_true_without_tqdm(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)
    with pytest.raises(ImportError, match="progress=True needs tqdm"):
        gfs.fit_spectra(W, ROWS[:2], order=1, progress=True)
    assert len(gfs.fit_spectra(W, ROWS[:2], order=1)) == 2
