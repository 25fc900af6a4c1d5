"""What the tests of the example plugin distributions share: the CLI in-process, and running
a distribution's own test suite as its author would."""

from __future__ import annotations

import io
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from importlib import metadata
from pathlib import Path

import pytest

from sphlab.cli import main


def cli(*argv) -> tuple[int, str, str]:
    """``sphlab ARGV`` in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def assert_own_tests_pass(example: Path, timeout: float = 600) -> None:
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "tests"], capture_output=True, text=True, cwd=example, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert " passed" in proc.stdout


def installed(distribution: str):
    """(the distribution or None, a pytest mark that skips the module when it is missing)."""
    try:
        dist = metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        dist = None
    where = distribution.replace("sphlab-", "examples/sphlab-")
    return dist, pytest.mark.skipif(dist is None, reason=f"{distribution} is not installed "
                                    f"(pip install -e {where})")
