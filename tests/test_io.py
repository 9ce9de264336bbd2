"""Filters to and from JSON, spectrum tables (issue 4, item 6)."""

import json
import os
import socket
import stat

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
    improper = ct.tf([[[1, 0]], [[1]]], [[[1]], [[1, 1]]])   # 2 x 1, s in (0, 0)
    with pytest.raises(ValueError, match="fit_or_G must be proper"):
        gfs.save_filter(tmp_path / "x.json", improper)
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
    # one unit system: the columns as they stand (cycles=True is the fit's)
    with pytest.raises(TypeError, match="cycles"):
        gfs.read_spectrum(path, cycles=True)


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


# ------------------------------------------------------- issue 10, item 9
def test_read_spectrum_keeps_first_row_after_byte_order_mark(tmp_path):
    # Excel's "CSV UTF-8" writes a BOM; read as plain UTF-8 it glued onto the
    # first number, which then looked like a header and was dropped
    path = tmp_path / "S.csv"
    path.write_bytes("0.1,2.0\n0.2,1.0\n".encode("utf-8-sig"))
    w, s = gfs.read_spectrum(path)
    np.testing.assert_array_equal(w, [0.1, 0.2])
    np.testing.assert_array_equal(s, [2.0, 1.0])
    path.write_bytes("n,S\n0.1,2.0\n".encode("utf-8-sig"))   # BOM + header
    np.testing.assert_array_equal(gfs.read_spectrum(path)[1], [2.0])


@pytest.mark.parametrize("text, match", [
    ("0.1, 1e-3x\n0.2, 1e-4\n", r"S\.csv:1: expected two numbers, got '1e-3x'"),
    ("0.1, 1e-3\n0.2, l.5e-4\n", r"S\.csv:2: expected two numbers, got 'l\.5e-4'"),
    ("# c\n\nn 2\n1 2\n", r"S\.csv:3: expected two numbers, got 'n'"),
])
def test_read_spectrum_typo_in_first_row_is_an_error(tmp_path, text, match):
    path = tmp_path / "S.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        gfs.read_spectrum(path)


@pytest.mark.parametrize("reader", [gfs.read_spectrum, gfs.load_filter])
def test_non_utf8_file_names_the_file(tmp_path, reader):
    path = tmp_path / "latin.csv"
    path.write_bytes("n,S [m\xb3]\n0.1,1\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin\.csv: not a UTF-8 text file"):
        reader(path)


def test_failed_save_keeps_the_existing_file(tmp_path):
    path = tmp_path / "G.json"
    gfs.save_filter(path, ct.tf([0.3], [1, 0.3]))
    before = path.read_bytes()
    with pytest.raises(TypeError, match="JSON serializable"):
        gfs.save_filter(path, ct.tf([1], [1, 2]), bad=object())
    with pytest.raises(ValueError, match="Out of range float values"):
        gfs.save_filter(path, ct.tf([1], [1, 2]), bad=float("nan"))
    with pytest.raises(ValueError, match="fit_or_G must have finite coefficients"):
        gfs.save_filter(path, ct.tf([np.nan], [1, 2]))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["G.json"]   # no temp left


def test_failed_write_keeps_the_existing_file(tmp_path, monkeypatch):
    path = tmp_path / "G.json"
    gfs.save_filter(path, ct.tf([0.3], [1, 0.3]))
    before = path.read_bytes()

    def full(*args):   # the disk fills up while the new file is written
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("gfs_control.filter_io.os.fsync", full)
    with pytest.raises(OSError, match="No space left") as err:
        gfs.save_filter(path, ct.tf([1], [1, 2]))
    assert err.value.filename == str(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["G.json"]


def test_save_replaces_and_keeps_the_mode(tmp_path):
    path = tmp_path / "G.json"
    gfs.save_filter(path, ct.tf([0.3], [1, 0.3]))
    path.chmod(0o640)
    gfs.save_filter(path, ct.tf([1], [1, 2]))
    assert gfs.load_filter(path).den[0][0].tolist() == [1.0, 2.0]
    assert path.stat().st_mode & 0o777 == 0o640


@pytest.mark.parametrize("text, match", [
    ('{"num": [1' + "0" * 400 + '], "den": [1, 1]}',
     r"'num' must be a non-empty list of finite"),
    ('{"num": [1], "den": [1, 1], "dt": 1' + "0" * 400 + "}", r"'dt' must be 0"),
    ('{"num": [1], "den": [1, 1], "meta": ' + "[" * 100000 + "]" * 100000 + "}",
     r"nested too deeply"),
    # beyond Python's int-string limit (4300 digits) where it has one
    ('{"num": [1' + "0" * 5000 + '], "den": [1, 1]}',
     r"(not a filter file|'num' must be a non-empty list)"),
    ('{"num": [1e400], "den": [1, 1]}', r"'num' must be a non-empty list of finite"),
    ('{"num": [1e308], "den": [1e-308, 1]}',
     r"the filter has coefficients out of double"),
])
def test_load_rejects_huge_numbers_and_deep_nesting(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"bad\.json: .*" + match.removeprefix(
            r"bad\.json: ")):
        gfs.load_filter(path)


# ------------------------------------------------------ issue 21, item 1
W_MV = np.logspace(-2, 2, 60)
G_MV = ct.ss(ct.tf([[[1.0], [0.0]], [[0.0], [2.0]]], [[[1, 1], [1]], [[1], [1, 3]]]))


@pytest.fixture(scope="module")
def matrix_fit():
    Phi = gfs.algorithm.matrix_filter_spectrum(G_MV, W_MV)
    return gfs.fit_spectrum(W_MV, Phi, order=2, inputs=["e1", "e2"],
                            outputs=["left", "right"], name="tracks")


def test_fifo_is_written_into_and_stays_a_fifo(tmp_path, fifo_reader,
                                               no_replace_of_special_files):
    fifo, read = fifo_reader
    written = gfs.save_filter(fifo, ct.tf([1], [1, 1], name="G"))
    received = read()
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert json.loads(received.decode("utf-8")) == written
    assert written["num"] == [1.0] and written["name"] == "G"
    assert [p.name for p in tmp_path.iterdir()] == [fifo.name]  # no temp file


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_device_full_raises_and_stays_a_device(no_replace_of_special_files):
    before = os.stat("/dev/full")
    with pytest.raises(OSError, match="No space left on device") as err:
        gfs.save_filter("/dev/full", ct.tf([1], [1, 1]))
    assert err.value.filename == "/dev/full"
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_symlink_stays_a_link_and_its_target_is_replaced(tmp_path):
    target, link = tmp_path / "real.json", tmp_path / "link.json"
    target.write_text("old")
    link.symlink_to(target.name)
    gfs.save_filter(link, ct.tf([2], [1, 3]))
    assert link.is_symlink() and os.readlink(link) == "real.json"
    assert target.is_file() and not target.is_symlink()
    assert gfs.load_filter(target).den[0][0].tolist() == [1.0, 3.0]
    # a dangling link: its target is created, the link kept
    dangling = tmp_path / "new-link.json"
    dangling.symlink_to("created.json")
    gfs.save_filter(dangling, ct.tf([2], [1, 3]))
    assert dangling.is_symlink() and (tmp_path / "created.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "created.json", "link.json", "new-link.json", "real.json"]


def test_socket_and_directory_are_refused(tmp_path):
    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(path))
        with pytest.raises(ValueError, match=r"path must be a regular file, "
                           r"a character device or a FIFO, got path='.*s\.sock'"
                           r", which is a socket"):
            gfs.save_filter(path, ct.tf([1], [1, 1]))
        assert stat.S_ISSOCK(os.stat(path).st_mode)
    with pytest.raises(IsADirectoryError) as err:
        gfs.save_filter(tmp_path, ct.tf([1], [1, 1]))
    assert err.value.filename == str(tmp_path) and tmp_path.is_dir()


def test_matrix_fit_saves_and_loads_whole(tmp_path, matrix_fit):
    fit = matrix_fit
    path = tmp_path / "G.json"
    data = gfs.save_filter(path, fit)
    assert data["form"] == "ss" and "num" not in data
    G = gfs.load_filter(path)
    assert isinstance(G, ct.StateSpace) and G.isctime(strict=True)
    assert (G.ninputs, G.noutputs, G.nstates) == (2, 2, fit.G_ss.nstates)
    for m in "ABCD":   # floats are written in full: exact
        np.testing.assert_array_equal(getattr(G, m), getattr(fit.G_ss, m))
    a = G.frequency_response(W_MV).complex
    b = fit.G_ss.frequency_response(W_MV).complex
    assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))
    assert G.name == "tracks" and G.input_labels == ["e1", "e2"]
    assert G.output_labels == ["left", "right"]
    assert G.state_labels == fit.G_ss.state_labels
    _, info = gfs.load_filter(path, return_info=True)
    assert info.noise_intensity == fit.noise_intensity == np.pi
    assert info.order == fit.order and info.lam == fit.lam
    assert info.fit["max_abs_error_db"] == pytest.approx(
        np.nanmax(np.abs(fit.error_db())))


def test_names_and_conventions_round_trip(tmp_path):
    fit = gfs.fit_spectrum(W, S, order=1, cycles=True, onesided=False,
                           inputs="w", outputs="z", name="road")
    path = tmp_path / "G.json"
    gfs.save_filter(path, fit, source="test")
    G, info = gfs.load_filter(path, return_info=True)
    assert (G.name, G.input_labels, G.output_labels) == ("road", ["w"], ["z"])
    assert info.noise_intensity == fit.noise_intensity == 1.0
    assert (info.cycles, info.onesided) == (True, False)
    assert (info.omega_min, info.omega_max) == (fit.omega.min(), fit.omega.max())
    assert info.version == 2 and info.meta == {"source": "test"}
    # a plain system: its names, no conventions; generic names are not kept
    gfs.save_filter(path, ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]], name="P",
                                inputs="u1", outputs="y1"))
    G, info = gfs.load_filter(path, return_info=True)
    assert (G.name, G.input_labels, G.output_labels) == ("P", ["u1"], ["y1"])
    assert info.noise_intensity is None and info.cycles is None
    assert gfs.save_filter(path, ct.tf([1], [1, 1]))["name"] is None


def test_mimo_system_round_trips(tmp_path):
    sys = ct.rss(states=3, outputs=["a", "b"], inputs="u", name="plant")
    gfs.save_filter(tmp_path / "G.json", sys)
    G = gfs.load_filter(tmp_path / "G.json")
    assert isinstance(G, ct.StateSpace) and G.output_labels == ["a", "b"]
    for m in "ABCD":
        np.testing.assert_array_equal(getattr(G, m), getattr(sys, m))


def test_version_1_files_still_load(tmp_path):
    # what the previous version wrote for ct.tf([0.3], [1, 0.3])
    path = tmp_path / "v1.json"
    path.write_text(json.dumps({
        "format": "gfs_control.filter", "version": 1, "lam": None, "order": 1,
        "num": [0.3], "den": [1.0, 0.3], "zeros": [], "poles": [[-0.3, 0.0]],
        "gain": 0.0, "dt": 0, "meta": {"source": "old"}}))
    G, info = gfs.load_filter(path, return_info=True)
    assert isinstance(G, ct.TransferFunction)
    np.testing.assert_array_equal(G.den[0][0], [1.0, 0.3])
    assert info.version == 1 and info.noise_intensity is None
    assert info.meta == {"source": "old"}


@pytest.mark.parametrize("fields, match", [
    ({"format": "other.thing"}, r"expected format 'gfs_control.filter', got "
                                r"format 'other.thing'"),
    ({"format": None}, r"expected format 'gfs_control.filter', got format None"),
    ({"version": 3}, r"format version 3, newer than this gfs_control reads "
                     r"\(versions 1 to 2\)"),
    ({"version": "2"}, r"'version' must be an integer from 1 to 2, got '2'"),
    ({"version": 0}, r"'version' must be an integer from 1 to 2, got 0"),
    ({"form": "zpk"}, r"'form' must be 'tf' or 'ss', got 'zpk'"),
    ({"inputs": ["a", "b"]}, r"'inputs' must be a list of 1 of strings"),
    ({"name": "a.b"}, r"invalid system name 'a\.b'"),
    ({"noise_intensity": -1}, r"'noise_intensity' must be a number or null"),
    ({"form": "ss", "states": ["x"], "inputs": ["u"], "outputs": ["y"],
      "A": [[-1]], "B": [[1]], "C": [[1, 2]], "D": [[0]]},
     r"'C' must be a 1 x 1 matrix .*1 states, 1 inputs and 1 outputs"),
])
def test_load_refuses_other_formats_and_newer_versions(tmp_path, fields, match):
    data = gfs.save_filter(tmp_path / "good.json", ct.tf([1], [1, 1]))
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**data, **fields}))
    with pytest.raises(ValueError, match=r"bad\.json: .*" + match):
        gfs.load_filter(path, return_info=True)
