"""Files sphlab writes take their mode from the umask, as open() would, not mkstemp's 0600."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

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
