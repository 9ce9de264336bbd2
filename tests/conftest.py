"""Fixtures shared by the tests of files and the command line."""

import os
import stat
import threading

import pytest


@pytest.fixture
def no_replace_of_special_files(monkeypatch):
    """os.replace refuses any target that exists and is not a regular file,
    so that a regression fails the test instead of replacing a device."""
    replace = os.replace

    def guarded(src, dst, **kwargs):
        if os.path.lexists(dst) and not stat.S_ISREG(os.stat(dst).st_mode):
            raise AssertionError(f"os.replace onto {dst}, not a regular file")
        return replace(src, dst, **kwargs)

    monkeypatch.setattr(os, "replace", guarded)


@pytest.fixture
def fifo_reader(tmp_path):
    """A FIFO in `tmp_path` with a thread reading it: ``(path, read)``,
    where ``read()`` waits for the end of file and returns the bytes."""
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()),
                              daemon=True)
    reader.start()

    def read():
        reader.join(timeout=30)
        assert not reader.is_alive(), "the reader got no end of file"
        return received[0]

    return fifo, read
