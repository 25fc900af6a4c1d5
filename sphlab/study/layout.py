"""Where things go in a results directory, and the checks that it can take them.

A study's directory (sphlab.study.store documents it) holds one run directory per run under
``runs/``; ``sphlab run --out DIR`` writes one run directory at DIR. A run directory is
sphlab.output's; every file in it is written to ``.<name>.<random>.tmp<suffix>``
(sphlab.output.is_temporary) and renamed into place, and a study's run is written to ``runs/.<id>.tmp-<host>-<pid>`` and renamed to
``runs/<id>`` when complete. Both kinds of temporary are what a killed process leaves behind,
and :func:`clean_temporaries` removes them at the next start.
"""

from __future__ import annotations

import os
import shutil
import socket
from pathlib import Path

from ..errors import UserError

TMP_MARK = ".tmp-"  # runs/.<id>.tmp-<host>-<pid>: a study's run being written
# A previous run's files that a new run in the same directory may not rewrite (sphlab run).
RUN_OUTPUTS = ("metrics.json", "traceback.txt", "snapshots/snap_[0-9]*.npz",
               "snapshots/snap_[0-9]*.vtu", "snapshots/snapshots.pvd",
               "snapshots/snap_[0-9]*.vtk",  # sphlab <= 0.3's snapshots
               "figures/profile_evolution.png")


def probe_writable(out: Path, flag: str = "--out") -> None:
    """UserError unless ``out`` (or, if it does not exist yet, the folder it would be made in)
    can be listed and written: proven by creating and removing a file, not by permission bits,
    which say nothing about a read-only mount, ACLs or a full quota. Writes nothing that stays."""
    out = Path(out)
    target = out
    while not target.exists():  # the nearest existing folder: mkdir will create the rest there
        if target.parent == target:
            break
        target = target.parent
    try:
        if target.exists() and not target.is_dir():
            what = "exists and is not a directory" if target == out else \
                f"cannot create the directory: {target} is not a directory"
            raise UserError(f"{flag} {out}: {what}")
        next(os.scandir(target), None)  # listable (a study and a rerun must see what is there)
        probe = target / f".sphlab-probe-{socket.gethostname()}-{os.getpid()}"
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            os.write(fd, b"probe")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        where = "" if target == out else f" (in {target})"
        raise UserError(f"{flag} {out}: cannot write there{where}: "
                        f"{exc.strerror or type(exc).__name__}") from None


def clean_temporaries(run_dir: Path) -> int:
    """Remove the ``.<name>.<random>.tmp<suffix>`` files a killed writer left in a run
    directory (atomic_path's temporaries: never a finished file); returns how many."""
    from ..files import is_temporary

    n = 0
    for folder in (run_dir, run_dir / "snapshots", run_dir / "figures"):
        try:
            entries = list(folder.iterdir())
        except OSError:
            continue
        for p in entries:
            if is_temporary(p.name) and p.is_file():
                p.unlink(missing_ok=True)
                n += 1
    return n


def temp_run_dir(final: Path) -> Path:
    """A fresh, empty directory next to ``final`` for this process to write a run into."""
    tmp = final.with_name(f".{final.name}{TMP_MARK}{socket.gethostname()}-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    return tmp


def temp_run_dirs(final: Path) -> list[Path]:
    """Every process's temporary directory for the run at ``final``."""
    return list(final.parent.glob(f".{final.name}{TMP_MARK}*"))
