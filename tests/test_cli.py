"""The command line (issue 4, item 6)."""

import json
import os
import re
import socket
import stat
import subprocess
import sys

import numpy as np
import pytest

import gfs_control as gfs
from gfs_control.cli import main

PNG = b"\x89PNG\r\n\x1a\n"

# Road-like split power law in cycles/m, the paper's Section V constants
KAPPA, N0, D1, D2 = 0.76e-5, 0.15708, 1.6, 1.1
N = np.logspace(-2, 1, 63)
S_ROAD = np.where(N < N0, KAPPA * (N / N0) ** (-2 * D1),
                  KAPPA * (N / N0) ** (-2 * D2))


def _one_line_error(err):
    """The error line of stderr; the fit's warnings (one line each) aside."""
    assert "Traceback" not in err
    lines = [x for x in err.strip().splitlines()
             if not x.startswith("python -m gfs_control: warning: ")]
    assert len(lines) == 1, err
    assert lines[0].startswith("python -m gfs_control: error: ")
    return lines[0]


@pytest.fixture
def road_csv(tmp_path):
    path = tmp_path / "road.csv"
    rows = "\n".join(f"{n:.17g},{s:.17g}" for n, s in zip(N, S_ROAD))
    path.write_text("# split power law, paper's constants\n"
                    "n [cycles/m],S [m^3]\n" + rows + "\n")
    return path


def test_road_csv_fits_order_8_within_3_db(road_csv, tmp_path, capsys):
    out = tmp_path / "G.json"
    png = tmp_path / "fit.png"
    rc = main(["fit", str(road_csv), "--cycles", "--order", "8",
               "--json", str(out), "--plot", str(png)])
    printed = capsys.readouterr()
    assert rc == 0, printed.err
    assert "zeros" in printed.out and "poles" in printed.out
    assert "Hankel singular values" in printed.out
    G = gfs.load_filter(out)
    assert len(G.poles()) == 8
    assert np.all(G.poles().real < 0), "unstable"
    assert np.all(G.zeros().real < 0), "not minimum phase"
    err = 10 * np.log10(gfs.filter_spectrum(G, 2 * np.pi * N) / S_ROAD)
    assert np.max(np.abs(err)) < 3.0, f"max |error| {np.max(np.abs(err)):.2f} dB"
    assert png.read_bytes()[:8] == PNG


def test_json_round_trips(tmp_path, capsys):
    # a fit that works today: a short, smooth band
    path = tmp_path / "s.txt"
    w = np.logspace(-1, 1, 30)
    np.savetxt(path, np.column_stack([w, (4 + w**2) / (1 + w**2)]),
               header="omega S")
    out = tmp_path / "G.json"
    assert main(["fit", str(path), "--order", "1", "--lam", "2",
                 "--json", str(out)]) == 0
    G = gfs.load_filter(out)
    fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1, lam=2.0)
    np.testing.assert_allclose(G.num[0][0], fit.G.num[0][0], rtol=1e-12)
    np.testing.assert_allclose(G.den[0][0], fit.G.den[0][0], rtol=1e-12)
    np.testing.assert_allclose(gfs.filter_spectrum(G, w),
                               gfs.filter_spectrum(fit.G, w), rtol=1e-12)
    data = json.loads(out.read_text())
    assert data["lam"] == 2.0 and data["order"] == 1
    assert "gain" in capsys.readouterr().out


def test_road_example_in_process(tmp_path, capsys):
    out = tmp_path / "road.json"
    assert main(["--order", "2", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Road spectrum" in text and "max |e|" in text and "RMS" in text
    assert len(gfs.load_filter(out).poles()) == 2


def test_module_writes_png(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "gfs_control", "--plot",
                           "out.png"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (tmp_path / "out.png").read_bytes()[:8] == PNG
    assert "poles" in proc.stdout


def test_help(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "fit" in text and "road" in text
    assert main(["fit", "--help"]) == 0
    assert "--cycles" in capsys.readouterr().out


@pytest.mark.parametrize("content, match", [
    (None, "cannot read"),                                   # missing
    (b"\xff\xfe\x00garbage\x00", "in.csv: not a UTF-8 text file"),  # not text
    (b"1,2,3\n4,5,6\n", "expected 2 columns"),               # column count
    (b"n,S\n0.1,abc\n", "expected two numbers"),             # non-numeric
    (b"# nothing\n", "no data rows"),
])
def test_bad_input_file_exit_2(tmp_path, capsys, content, match):
    path = tmp_path / "in.csv"
    if content is not None:
        path.write_bytes(content)
    assert main(["fit", str(path)]) == 2
    captured = capsys.readouterr()
    assert match in _one_line_error(captured.err)


def test_bad_file_in_subprocess(tmp_path):
    (tmp_path / "bad.csv").write_text("1 2 3\n")
    proc = subprocess.run([sys.executable, "-m", "gfs_control", "fit",
                           "bad.csv"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    assert "expected 2 columns" in _one_line_error(proc.stderr)


def test_fit_error_exit_1(tmp_path, capsys):
    path = tmp_path / "zero.csv"
    path.write_text("1 0\n2 0\n3 0\n")
    assert main(["fit", str(path)]) == 1
    assert "fit failed: S is zero everywhere" in _one_line_error(
        capsys.readouterr().err)


def test_unwritable_output_exit_2(tmp_path, capsys):
    assert main(["--order", "2", "--json",
                 str(tmp_path / "no" / "dir" / "G.json")]) == 2
    assert "cannot write" in _one_line_error(capsys.readouterr().err)


def test_usage_error_exit_2(capsys):
    assert main(["fit"]) == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("argv, match", [
    (["road", "--order", "0"], r"--order: must be a positive integer, got '0'"),
    (["road", "--order", "-3"], r"--order: must be a positive integer, got '-3'"),
    (["road", "--order", "2.5"], r"argument --order: must be a positive integer"),
    (["fit", "x.csv", "--order", "abc"], r"argument --order: must be a positive"),
    (["road", "--lam", "nan"], r"--lam: must be a finite positive number, got 'nan'"),
    (["road", "--lam", "inf"], r"argument --lam: must be a finite positive number"),
    (["road", "--lam", "-1"], r"argument --lam: must be a finite positive number"),
    (["fit", "x.csv", "--lam", "0"], r"argument --lam: must be a finite positive"),
    (["road", "--lam", "abc"], r"argument --lam: must be a finite positive number"),
    (["--bogus"], r"unrecognized arguments: --bogus"),
])
def test_bad_order_or_lam_exit_2_one_line(capsys, argv, match):
    # checked by argparse before any file is read or fit is run
    assert main(argv) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert re.search(match, line), line
    assert line.endswith("--help')")


def test_lam_far_from_the_band_exit_2(capsys):
    # valid as a number, but six decades beyond the road band
    assert main(["road", "--lam", "1e300"]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "lam must lie within 6 decades of the band" in line


def test_bom_and_non_utf8_files(tmp_path, capsys):
    # Excel's "CSV UTF-8" starts with a byte-order mark: the first row is data
    path = tmp_path / "bom.csv"
    path.write_bytes("0.1,1\n0.2,0.9\n0.5,0.6\n1,0.5\n2,0.2\n5,0.04\n"
                     .encode("utf-8-sig"))
    w, S = gfs.read_spectrum(path)
    assert w[0] == 0.1 and w.size == 6
    latin = tmp_path / "latin1.csv"
    latin.write_bytes("n [1/m],S [m\xb3]\n0.1,1\n".encode("latin-1"))
    assert main(["fit", str(latin)]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "latin1.csv: not a UTF-8 text file" in line


# ------------------------------------------------------ issue 21, item 1
@pytest.fixture
def small_table(tmp_path):
    path = tmp_path / "good.csv"
    w = np.logspace(-1, 1, 30)
    np.savetxt(path, np.column_stack([w, (4 + w**2) / (1 + w**2)]),
               delimiter=",")
    return path


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="only root could replace /dev/full")
def test_json_to_dev_full_exits_nonzero_and_keeps_the_device(
        small_table, capsys, no_replace_of_special_files):
    before = os.stat("/dev/full")
    rc = main(["fit", str(small_table), "--order", "1", "--json", "/dev/full"])
    printed = capsys.readouterr()
    assert rc == 2
    assert "Wrote" not in printed.out
    assert _one_line_error(printed.err) == (
        "python -m gfs_control: error: cannot write /dev/full: No space left "
        "on device")
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_json_into_a_fifo(small_table, capsys, fifo_reader,
                          no_replace_of_special_files):
    fifo, read = fifo_reader
    rc = main(["fit", str(small_table), "--order", "1", "--cycles",
               "--json", str(fifo)])
    received = [read().decode("utf-8")]
    assert rc == 0, capsys.readouterr().err
    assert f"Wrote {fifo}" in capsys.readouterr().out
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    data = json.loads(received[0])
    assert data["noise_intensity"] == 0.5 and data["cycles"] is True
    assert data["meta"] == {"command": "fit", "source": str(small_table)}


def test_json_to_a_socket_exits_2(small_table, tmp_path, capsys):
    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(path))
        rc = main(["fit", str(small_table), "--order", "1", "--json",
                   str(path)])
    printed = capsys.readouterr()
    assert rc == 2 and "Wrote" not in printed.out
    assert "which is a socket" in _one_line_error(printed.err)
