"""Filters to and from JSON, spectrum tables (issue 4, item 6)."""

import json

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import assert_roots_close

W = np.logspace(-1, 1, 30)
S = (4 + W**2) / (1 + W**2)


def test_fit_round_trips(tmp_path):
    fit = gfs.fit_spectrum(W, S, order=1)
    path = tmp_path / "G.json"
    written = gfs.save_filter(path, fit, source="test", n=np.int64(3))
    data = json.loads(path.read_text())
    assert data == written
    assert data["lam"] == fit.lam and data["order"] == fit.order == 1
    assert data["meta"] == {"source": "test", "n": 3}
    assert data["fit"]["max_abs_error_db"] == pytest.approx(
        np.max(np.abs(fit.error_db())))
    G = gfs.load_filter(path)
    assert isinstance(G, ct.TransferFunction) and G.isctime(strict=True)
    np.testing.assert_array_equal(G.num[0][0], fit.G.num[0][0])
    np.testing.assert_array_equal(G.den[0][0], fit.G.den[0][0])
    assert_roots_close([complex(*z) for z in data["zeros"]], fit.G.zeros())
    assert_roots_close([complex(*p) for p in data["poles"]], fit.G.poles())
    np.testing.assert_allclose(
        data["gain"] * np.prod(1j - np.array([complex(*z) for z in data["zeros"]]))
        / np.prod(1j - np.array([complex(*p) for p in data["poles"]])),
        fit.G(1j), rtol=1e-10)


@pytest.mark.parametrize("sys", [ct.tf([0.3], [1, 0.3]),
                                 ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.5]]),
                                 ct.tf([1, 0.5], [1, -0.2], True)])
def test_systems_round_trip(tmp_path, sys):
    path = tmp_path / "G.json"
    data = gfs.save_filter(path, sys)
    assert data["lam"] is None and data["order"] == 1
    G = gfs.load_filter(path)
    assert G.dt == ct.tf(sys).dt
    np.testing.assert_allclose(G(0.3j), ct.tf(sys)(0.3j), rtol=1e-12)


def test_save_rejects(tmp_path):
    with pytest.raises(ValueError, match="fit_or_G must be"):
        gfs.save_filter(tmp_path / "x.json", [1, 2])
    with pytest.raises(ValueError, match="SISO"):
        gfs.save_filter(tmp_path / "x.json", ct.rss(2, 2, 1))
    with pytest.raises(TypeError, match="JSON serializable"):
        gfs.save_filter(tmp_path / "x.json", ct.tf(1, [1, 1]), bad=object())


@pytest.mark.parametrize("text, match", [
    ("not json", "not a JSON file"),
    ("[1, 2]", "expected a JSON object"),
    ('{"den": [1, 1]}', "'num' must be a non-empty list"),
    ('{"num": [1], "den": []}', "'den' must be a non-empty list"),
    ('{"num": [1], "den": ["a"]}', "'den' must be"),
    ('{"num": [1], "den": [0, 0]}', "'den' must not be all zeros"),
    ('{"num": [1], "den": [1, 1], "dt": -1}', "'dt' must be"),
])
def test_load_rejects_malformed(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        gfs.load_filter(path)


def test_load_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        gfs.load_filter(tmp_path / "nope.json")


def test_read_spectrum(tmp_path):
    path = tmp_path / "S.txt"
    path.write_text("# road\nfreq  psd\n\n0.1 2.0  # first\n0.2\t1.0\n"
                    "0.4, 0.5\n0.8;0.25\n")
    w, s = gfs.read_spectrum(path)
    np.testing.assert_allclose(w, [0.1, 0.2, 0.4, 0.8])
    np.testing.assert_allclose(s, [2.0, 1.0, 0.5, 0.25])
    w, _ = gfs.read_spectrum(path, cycles=True)
    np.testing.assert_allclose(w, 2 * np.pi * np.array([0.1, 0.2, 0.4, 0.8]))


@pytest.mark.parametrize("text, match", [
    ("", "no data rows"),
    ("a b\n", "no data rows"),
    ("1 2\nx y\n", r":2: expected two numbers"),
    ("h1 h2\nh3 h4\n", r":2: expected two numbers"),
    ("1 2 3\n", r":1: expected 2 columns .* got 3"),
    ("1\n", r":1: expected 2 columns .* got 1"),
    ("1 nan\n", r":1: values must be finite"),
])
def test_read_spectrum_rejects(tmp_path, text, match):
    path = tmp_path / "S.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        gfs.read_spectrum(path)
