"""Bad systems and arguments fail fast with a ValueError naming them (issue 10).

Items 7 and 8.  A TransferFunction with a NaN coefficient used to hang inside
slycot (python-control's conversion to state space never returned), so every
system-valued public argument is tried with non-finite and out-of-range
coefficients in a subprocess with a timeout: a hang fails its case and
leaves CI running.  The calls share one worker process (the imports cost
seconds, a call microseconds); a hung worker is killed and replaced.
"""

import json
import os
import queue
import subprocess
import sys
import threading

import numpy as np
import pytest
import control as ct

import gfs_control as gfs

# ------------------------------------------------------------ the worker
_WORKER = r"""
import json, os, sys, tempfile, time
import numpy as np, control as ct, gfs_control as gfs

def bad(kind, dt):
    disc = dt is True
    den = [1.0, -0.5] if disc else [1.0, 1.0]
    a = 0.5 if disc else -1.0
    return {
        "tf-nan": lambda: ct.tf([np.nan], den, dt),
        "tf-inf": lambda: ct.tf([np.inf], den, dt),
        "tf-nan-den": lambda: ct.tf([1.0], [1.0, np.nan], dt),
        "tf-nan-2": lambda: ct.tf([np.nan], [1.0, 1.0, 1.0], dt),
        "ss-nan": lambda: ct.ss([[a]], [[np.nan]], [[1.0]], [[0.0]], dt),
        "ss-inf": lambda: ct.ss([[-np.inf if not disc else np.inf]], [[1.0]],
                                [[1.0]], [[0.0]], dt),
        # finite, but overflows when python-control normalizes it (hung too)
        "tf-overflow": lambda: ct.tf([1e308], [1e-308, 1.0], dt),
    }[kind]()

w = np.logspace(-2, 2, 30)
S = 1 / (1 + w**2)
G_OK = ct.tf([0.01], [1, 0.3])
tmp = os.path.join(tempfile.mkdtemp(), "G.json")
print("ready", flush=True)
for line in sys.stdin:
    case = json.loads(line)
    ns = dict(np=np, ct=ct, gfs=gfs, w=w, S=S, G_OK=G_OK, tmp=tmp,
              X=bad(case["kind"], True if case["discrete"] else 0))
    t0 = time.perf_counter()
    try:
        eval(case["call"], ns)
        out = {"error": None, "message": "returned"}
    except Exception as e:
        out = {"error": type(e).__name__, "message": str(e),
               "value_error": isinstance(e, ValueError)}
    out["seconds"] = time.perf_counter() - t0
    print(json.dumps(out), flush=True)
"""

HANG_TIMEOUT = 20.0   # s: a call this long has hung (the checks take ~1 ms)


class _Worker:
    def __init__(self):
        self.proc = None
        self.results = {}

    def _start(self):
        env = dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
        # -W error: a warning before the ValueError is a failure too
        self.proc = subprocess.Popen(
            [sys.executable, "-W", "error", "-c", _WORKER], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        self.lines = queue.Queue()
        out = self.proc.stdout
        self.reader = threading.Thread(
            target=lambda: [self.lines.put(x) for x in out], daemon=True)
        self.reader.start()
        assert self.lines.get(timeout=300).strip() == "ready"

    def stop(self):
        if self.proc is not None:
            self.proc.kill()   # only the worker this test started
            self.proc.wait()
            try:
                self.proc.stdin.close()
            except OSError:
                pass
            self.reader.join()   # it stops at the end of the killed pipe
            self.proc.stdout.close()
            self.proc = None

    def run(self, call, kind, discrete):
        key = (call, kind, discrete)
        if key not in self.results:
            if self.proc is None:
                self._start()
            self.proc.stdin.write(json.dumps(
                dict(call=call, kind=kind, discrete=discrete)) + "\n")
            self.proc.stdin.flush()
            try:
                self.results[key] = json.loads(
                    self.lines.get(timeout=HANG_TIMEOUT))
            except queue.Empty:
                self.stop()   # hung: the next case gets a fresh worker
                self.results[key] = {"error": "hang", "message": "",
                                     "seconds": HANG_TIMEOUT}
        return self.results[key]


@pytest.fixture(scope="module")
def worker():
    w = _Worker()
    yield w
    w.stop()


# --------------------------------- every system-valued public argument
# (call with the bad system X, argument name, X discrete?)
SYSTEM_ARGUMENTS = [
    ("gfs.algorithm.ss_response(X, [1j])", "sys", False),
    ("gfs.algorithm.evaluator(X)", "sys", False),
    ("gfs.algorithm.as_statespace(X)", "sys", False),
    ("gfs.filter_spectrum(X, [1.0])", "G", False),
    ("gfs.algorithm.summand_spectrum(X, [0.0])", "H", True),
    ("gfs.algorithm.c2d_bilinear(X, 1.0)", "sys", False),
    ("gfs.algorithm.d2c_bilinear(X, 1.0)", "sysd", True),
    ("gfs.algorithm.spectral_factor(X)", "H", True),
    ("gfs.algorithm.gramians(X)", "sys", True),
    ("gfs.algorithm.hankel_singular_values(X)", "sys", True),
    ("gfs.algorithm.balanced_truncation(X, 1)", "sys", True),
    ("gfs.algorithm.stochastic_singular_values(X)", "G", False),
    ("gfs.algorithm.stochastic_truncation(X, 1)", "G", False),
    ("gfs.algorithm.level_crossings(X)", "H", True),
    ("gfs.algorithm.spectrum_minimum(X)", "H", True),
    ("gfs.algorithm.is_positive_real(X)", "H", True),
    ("gfs.algorithm.lift_summand(X, 0.1)", "H", True),
    ("gfs.algorithm.check_prior(X)", "prior", False),
    ("gfs.fit_spectrum(w, S, prior=X)", "prior", False),
    ("gfs.shaping_filter(w, S, prior=X)", "prior", False),
    ("gfs.bode_filter(X)", "G", False),
    ("gfs.save_filter(tmp, X)", "fit_or_G", False),
    ("gfs.road.spatial_to_temporal_filter(X, 10.0)", "G", False),
    ("gfs.vehicles.stationary_covariance(X)", "sys", False),
    ("gfs.discretize_noise(X, 0.1)", "sys", False),
    ("gfs.vehicles.white_noise_response(X, [0.0, 1.0])", "sys", False),
    ("gfs.simulate_profile(X, 10.0, 0.1)", "G", False),
    ("gfs.ride_study(X, 10.0)", "G_road", False),
    ("gfs.ride_study(X, 10.0).rms", "G_road", False),
    ("gfs.ride_study(G_OK, 10.0, car=X)", "car", False),
]

# Lead-owned modules that call as_statespace(x) without the argument's name:
# the check runs (no hang), but the message says "sys".

KINDS = ["tf-nan", "tf-inf", "tf-nan-den", "tf-nan-2", "ss-nan", "ss-inf",
         "tf-overflow"]


def _expected(kind):
    return ("has coefficients out of double-precision range"
            if kind == "tf-overflow" else "must have finite coefficients")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("call, name, discrete", SYSTEM_ARGUMENTS,
                         ids=[c for c, _, _ in SYSTEM_ARGUMENTS])
def test_non_finite_system_fails_fast(worker, call, name, discrete, kind):
    res = worker.run(call, kind, discrete)
    what = f"{call} with {kind}"
    assert res["error"] != "hang", f"{what} did not return in {HANG_TIMEOUT} s"
    assert res.get("value_error"), f"{what}: {res['error']}: {res['message']}"
    assert _expected(kind) in res["message"], res["message"]
    assert res["seconds"] < 1.0, res


@pytest.mark.parametrize("kind", ["tf-nan", "ss-inf", "tf-overflow"])
@pytest.mark.parametrize("call, name, discrete", SYSTEM_ARGUMENTS,
                         ids=[c for c, _, _ in SYSTEM_ARGUMENTS])
def test_non_finite_system_message_names_the_argument(worker, call, name, discrete,
                                                      kind):
    res = worker.run(call, kind, discrete)
    assert res["message"].startswith(f"{name} {_expected(kind).split()[0]}"), res


def test_worker_catches_a_hang(worker):
    # the harness itself: a call that never returns fails as a hang
    # (shortened timeout; the worker is replaced for the next case)
    global HANG_TIMEOUT
    saved, HANG_TIMEOUT = HANG_TIMEOUT, 2.0
    try:
        res = worker.run("__import__('time').sleep(60)", "tf-nan", False)
    finally:
        HANG_TIMEOUT = saved
    assert res["error"] == "hang"
    assert worker.run("gfs.algorithm.evaluator(X)", "tf-inf", False)["value_error"]


# ------------------------------------------------ in-process regressions
NAN = ct.tf([np.nan], [1, 1])
W_GRID = np.logspace(-2, 2, 30)
S_GRID = 1 / (1 + W_GRID**2)


def test_issue_reproducers_raise():
    # each hung (or returned zeros) before issue 10; the NaN is reported
    with pytest.raises(ValueError, match="prior must have finite coefficients"):
        gfs.fit_spectrum(W_GRID, S_GRID, prior=ct.tf([np.inf], [1, 1]))
    with pytest.raises(ValueError, match="G_road must have finite coefficients, "
                                         "found nan in the numerator"):
        gfs.ride_study(ct.tf([np.nan], [1, 1, 1]), 10.0)


def test_check_happens_before_conversion(monkeypatch):
    # the raw coefficients are checked: python-control is never asked
    def never(*args, **kwargs):
        raise AssertionError("ct.ss called on a non-finite system")
    monkeypatch.setattr(ct, "ss", never)
    with pytest.raises(ValueError, match="G must have finite coefficients"):
        gfs.filter_spectrum(NAN, [1.0])


@pytest.mark.parametrize("W, match", [
    (ct.tf([1.0, 1.0], [1.0]), r"prior must be proper \(numerator degree <= "
                                r"denominator degree\), found degrees 1 > 0"),
    (ct.tf([1.0, 0, 1.0], [1.0, 2.0]), r"prior must be proper .* 2 > 1"),
    (ct.tf([2.0], [1.0]), r"prior must have at least one pole .* static gain 2"),
    (ct.ss([], [], [], [[0.5]]), r"prior must have at least one pole .* 0\.5"),
    (ct.tf([0.0], [1.0, 1.0]), r"prior must not be zero"),
    (ct.ss([[-1.0]], [[0.0]], [[1.0]], [[0.0]]), r"prior must not be zero"),
    (ct.tf([np.inf], [1.0, 1.0]), r"prior must have finite coefficients, found inf"),
    (ct.tf([1.0], [1.0, -np.inf]), r"prior must have finite coefficients"),
    (ct.tf([1.0], [1.0, 1.0], True), r"prior must be a continuous-time system"),
    (ct.tf([1.0], [1.0, -1.0]), r"prior must be stable"),
    (ct.tf([1.0, -1.0], [1.0, 1.0]), r"prior must be minimum phase"),
    ("chi", r"prior must be a control.TransferFunction or control.StateSpace, got str"),
    (0.3, r"prior must be a control.TransferFunction .* got float"),
])
def test_bad_priors(W, match):
    with pytest.raises(ValueError, match=match):
        gfs.algorithm.check_prior(W)
    if not isinstance(W, str):   # fit_spectrum reads strings as options
        with pytest.raises(ValueError, match=match):
            gfs.fit_spectrum(W_GRID, S_GRID, prior=W)


def test_good_prior_passes():
    W = gfs.algorithm.check_prior(gfs.road.convergence_factor())
    assert isinstance(W, ct.StateSpace) and W.nstates == 1
    np.testing.assert_allclose(W.poles(), [-0.3])


@pytest.mark.parametrize("call, match", [
    (lambda: gfs.algorithm.ss_response(5, [1j]), r"sys must be a control.TransferFunction"),
    (lambda: gfs.filter_spectrum("G", [1.0]), r"G must be a control.TransferFunction"),
    (lambda: gfs.filter_spectrum(ct.rss(2, 2, 1), [1.0]), r"G must be SISO"),
    (lambda: gfs.algorithm.as_statespace(ct.tf([1, 2, 3], [1, 1]), "W"), r"W must be proper"),
    (lambda: gfs.bode_filter(ct.tf([1], [1, 1]), omega=[0.0, 1.0]),
     r"omega must be a non-empty 1-D array of finite positive"),
    (lambda: gfs.bode_filter(ct.tf([1], [1, 1]), data=([0.0, np.inf], [1, 1])),
     r"data must hold a finite positive frequency"),
    (lambda: gfs.road.spatial_to_temporal_filter(ct.tf([1], [1, 1e10]), 1e300),
     r"v=1e\+300 m/s is out of range for G"),
    (lambda: gfs.road.spatial_to_temporal_filter(5, 10.0),
     r"G must be a control.TransferFunction"),
])
def test_other_system_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()
