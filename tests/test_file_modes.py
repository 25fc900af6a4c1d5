"""Files sphlab writes take their mode from the umask, as open() would, not mkstemp's 0600."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from sphlab.files import file_mode, write_once
from sphlab.output import atomic_write, write_snapshots


@pytest.fixture
def umask():
    old = os.umask(0o022)
    yield lambda m: os.umask(m)
    os.umask(old)


def _mode(path):
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077])
def test_atomic_write_mode_follows_the_umask(tmp_path, umask, mask):
    umask(mask)
    atomic_write(tmp_path / "results.csv", "a,b\n1,2\n")
    # what a plain open() makes under the same umask is the independent reference
    (tmp_path / "plain.csv").write_text("x")
    assert _mode(tmp_path / "results.csv") == _mode(tmp_path / "plain.csv") == 0o666 & ~mask


def test_snapshot_files_follow_the_umask(tmp_path, umask):
    umask(0o022)
    n = 5
    arrays = {k: np.arange(n, dtype=float) for k in ("x", "y", "vx", "vy", "m", "rho")}
    arrays["kind"] = np.zeros(n, np.int8)
    write_snapshots(tmp_path, [(1.0, arrays)])
    files = sorted(tmp_path.iterdir())
    assert [f.name for f in files] == ["snap_0000.npz", "snap_0000.vtu", "snapshots.pvd"]
    assert {_mode(f) for f in files} == {0o644}


def test_write_once_never_replaces_a_file(tmp_path, monkeypatch):
    """The second writer of a specialised copy leaves the first (its inode and time stamp,
    which numba's cache index reads), also where hard links are refused; no temporary stays."""
    path = tmp_path / "passes_x.py"
    write_once(path, "a = 1\n")
    first = os.stat(path)
    assert oct(first.st_mode & 0o777) == oct(file_mode())
    write_once(path, "a = 2\n")  # exists: nothing written
    monkeypatch.setattr(os.path, "exists", lambda p: False)  # lost the race after the check
    write_once(path, "a = 3\n")
    monkeypatch.undo()
    again = os.stat(path)
    assert (again.st_ino, again.st_mtime_ns) == (first.st_ino, first.st_mtime_ns)
    assert path.read_text() == "a = 1\n"

    def no_links(src, dst):
        raise PermissionError("hard links not supported")

    monkeypatch.setattr(os, "link", no_links)
    other = tmp_path / "passes_y.py"
    write_once(other, "b = 1\n")
    assert other.read_text() == "b = 1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["passes_x.py", "passes_y.py"]
