"""The results store: one directory per run, named by a hash of what decides its result.

    DIR/study.json          the study as run: its spec and its points (case, swept values, run id)
    DIR/runs/<id>/          a finished run (sphlab.output's run directory); <id> is the first 16
                            hex digits of sha256(resolved config, sphlab version, and name,
                            version and source hash of sphlab and of each plugin's distribution)
    DIR/runs/.<id>.tmp-*    a run being written: renamed to runs/<id> only when complete
    DIR/runs/.stop-<token>  an interrupted dask study's stop flag: its tasks still on the workers
                            publish nothing (executors._stopped); removed after STOP_FLAG_DAYS
    DIR/results.csv         one row per point, rebuilt from the run directories
    DIR/.lock               record-locked while a study runs in DIR; holds the holder's host, pid

A directory belongs to the study named in its study.json: another study (another name) is
refused there unless forced, so that two studies' tables never mix (see Store.claim).

Temporary names and the checks that DIR can take the results are in sphlab.study.layout.

A run is complete if and only if runs/<id>/metrics.json exists (it is written last, and the
directory only gets its name once everything is in it), so an interrupted run is never taken
for a finished one, and a finished one is never run again, but for a run that failed because
its worker died (``retry`` in its metrics.json: see Store.to_retry).
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import socket
import time
from contextlib import contextmanager
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import pandas as pd

from .. import __version__
from ..cache import package_source_key
from ..errors import UserError
from ..output import atomic_write
from .layout import TMP_MARK, clean_temporaries


def run_id(config: dict, version: str = __version__, code: dict | None = None) -> str:
    """sha256 of the resolved config, the sphlab version and the code that computes the run
    (``code``: code_versions(config)), as canonical JSON: 16 hex digits."""
    code = code_versions(config) if code is None else code
    blob = json.dumps({"config": config, "sphlab": version, "code": code}, sort_keys=True,
                      separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def code_versions(config: dict) -> dict[str, str]:
    """Distribution -> "version source-hash" of sphlab, of every plugin the config names and of
    every installed diagnostic (each run records them all): a plugin whose code or version
    changed never reuses the runs of the old one."""
    from ..diagnostics.sampled import GROUP, diagnostics
    from ..registry import FAMILIES, registries

    regs = registries()
    out = {"sphlab": f"{__version__} {package_source_key('sphlab')}"}
    used = []
    for family in FAMILIES:
        section = config.get(family)
        name = section.get("name") if isinstance(section, dict) else None
        entry = regs[family].entries.get(name) if family in regs else None
        if entry is not None:
            used.append((FAMILIES[family], name, entry.cls))
    used += [(GROUP, d.name, type(d)) for d in diagnostics()]
    for group, name, cls in used:
        top = cls.__module__.partition(".")[0]
        dist = _distribution(group, name)
        # the tree hash that also keys the compiled loops; once per process, so that a study's
        # runs all see the code it started with
        out[dist[0] if dist else top] = f"{dist[1] if dist else '?'} {package_source_key(top)}"
    return out


@lru_cache(maxsize=None)
def _distribution(group: str, name: str) -> tuple[str, str] | None:
    for ep in metadata.entry_points(group=group):
        if ep.name == name and ep.dist is not None:
            return ep.dist.name, ep.dist.version
    return None


# An interrupted dask study leaves runs/.stop-<token>, which its tasks still running on the
# workers read before publishing (executors._stopped); kept this long, then removed.
STOP_FLAG_DAYS = 7


def _age(path: Path) -> float:
    try:
        return time.time() - path.stat().st_mtime
    except OSError:
        return 0.0


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def lookup(config: dict, key: str):
    """A dotted key's value in a resolved config; None where the config has no such key."""
    node = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


# The locks this process holds (POSIX record locks are per process: see Store.lock).
_HELD: set[str] = set()


class Store:
    def __init__(self, root):
        self.root = Path(root)
        self.runs = self.root / "runs"

    def run_dir(self, rid: str) -> Path:
        return self.runs / rid

    def is_complete(self, rid: str) -> bool:
        return (self.run_dir(rid) / "metrics.json").exists()

    def discard(self, rid: str) -> None:
        """Remove a published run (call with the lock held)."""
        shutil.rmtree(self.run_dir(rid), ignore_errors=True)

    def to_retry(self, rid: str) -> bool:
        """A published run that failed because its worker died (not because of its config or
        code): the study runs it again at its next start."""
        try:
            metrics = json.loads((self.run_dir(rid) / "metrics.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        return isinstance(metrics, dict) and metrics.get("retry") is True

    @contextmanager
    def lock(self):
        """Only one study at a time in a directory: two would run the same runs twice.

        A POSIX record lock on DIR/.lock (lockf), which an NFS client takes on the server (NLM,
        or NFSv4's own locks), so that a study on another host sharing DIR is excluded too; not
        flock, which some NFS mounts keep on the client, and which Linux emulates over NFS with
        a record lock of another owner, which would conflict with ours. Record locks do not
        exclude their own process: _HELD does. The file names the holder, for the message
        another study gets. docs/architecture.md, "The results directory's lock", says more.
        """
        key = str(self.root.absolute() / ".lock")
        if key in _HELD:  # never a second open: closing it would release our record lock
            raise UserError(f"{self.root}: another study is running in this directory "
                            f"(in this process)")
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:  # a file in the way, no permission: the user's to fix
            raise UserError(f"{self.root}: cannot use as a results directory: "
                            f"{exc.strerror}") from None
        try:
            try:
                fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise UserError(f"{self.root}: cannot lock {self.root / '.lock'} "
                                    f"({exc.strerror}): the filesystem takes no locks (an NFS "
                                    f"mount with 'nolock'?)") from None
                holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
                raise UserError(f"{self.root}: another study is running in this directory"
                                + (f" ({holder})" if holder else "")) from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{socket.gethostname()} pid {os.getpid()}\n".encode(), 0)
            _HELD.add(key)
            try:
                yield
            finally:
                _HELD.discard(key)
                os.ftruncate(fd, 0)
        finally:
            os.close(fd)

    def claim(self, name: str, force: bool = False) -> None:
        """UserError unless DIR is new, empty (but for .lock) or holds study ``name``'s results.

        Studies are told apart by name, not by their points or definition: resuming a study, or
        extending it with new cases or values, must reuse its directory and its finished runs.
        """
        if force or not self.root.is_dir():
            return
        hint = f"choose another directory, or pass --force to run study '{name}' there"
        path = self.root / "study.json"
        if path.is_file():
            try:
                other = json.loads(path.read_text(encoding="utf-8")).get("name")
            except (OSError, UnicodeDecodeError, ValueError, AttributeError):
                raise UserError(f"{self.root}: holds a study.json that cannot be read; {hint}") from None
            if other != name:
                raise UserError(f"{self.root}: holds the results of another study, {other!r} "
                                f"(its study.json); {hint}")
            return
        if (self.root / "config.yaml").exists() or (self.root / "metrics.json").exists():
            raise UserError(f"{self.root}: holds a single run's results (config.yaml), "
                            f"not a study's; {hint}")
        try:
            entries = [p.name for p in self.root.iterdir() if p.name != ".lock"]
        except OSError:  # unreadable: lock() says why
            return
        if entries:
            raise UserError(f"{self.root}: is not empty and holds no study (no study.json); {hint}")

    def clean_stale(self) -> int:
        """Remove half-written runs and files of an earlier, interrupted study (call with the
        lock held)."""
        n = clean_temporaries(self.root)
        if self.runs.exists():
            for p in self.runs.iterdir():
                if p.name.startswith(".") and TMP_MARK in p.name:
                    shutil.rmtree(p, ignore_errors=True)
                    n += 1
                elif p.name.startswith(".stop-") and _age(p) > STOP_FLAG_DAYS * 86400:
                    p.unlink(missing_ok=True)  # no task of that study can be running still
        return n

    # -- the study's manifest ------------------------------------------------------------------

    def write_manifest(self, manifest: dict) -> None:
        atomic_write(self.root / "study.json", json.dumps(manifest, indent=1, default=str))

    def read_manifest(self) -> dict:
        path = self.root / "study.json"
        if not path.exists():
            raise UserError(f"{self.root}: not a study directory (no study.json; run "
                            f"'sphlab study STUDY --out {self.root}' first)")
        return json.loads(path.read_text())

    # -- the table -----------------------------------------------------------------------------

    def results_frame(self, manifest: dict | None = None) -> pd.DataFrame:
        """One row per point of the study: swept keys, plugin names, metrics, status, timing."""
        manifest = manifest or self.read_manifest()
        swept = manifest["swept"]
        rows = [self._row(pt, swept) for pt in manifest["points"]]
        df = pd.DataFrame(rows)
        if df.empty:
            return df
        first = ["run_id", "case", "status", "reason"]
        swept_cols = [c for k in swept for c in df.columns if c == k or c.startswith(k + ".")]
        names = [c for c in df.columns if c.endswith(".name") and c not in swept_cols]
        order = list(dict.fromkeys(first + names + swept_cols))
        return df[order + [c for c in df.columns if c not in order]]

    def _row(self, pt: dict, swept: list[str]) -> dict:
        rid = pt["id"]
        row = {"run_id": rid, "case": pt["case"]}
        config = pt.get("config") or {}
        for family, section in config.items():
            if isinstance(section, dict) and "name" in section:
                row[f"{family}.name"] = section["name"]
        if lookup(config, "kernel.f") is not None:  # the f tables' axis, swept or set
            row["kernel.f"] = lookup(config, "kernel.f")
        for key in swept:
            value = lookup(config, key)
            if isinstance(value, dict):  # a whole section was swept: its leaves are columns
                row.update(_flat(value, key + "."))
            else:
                row[key] = value
        path = self.run_dir(rid) / "metrics.json"
        if not path.exists():
            row.update(status="missing", reason="not run yet, or interrupted")
            return row
        metrics = json.loads(path.read_text())
        row["status"] = metrics.pop("status", "unknown")
        row["reason"] = metrics.pop("status_reason", "")
        for k, v in metrics.items():
            row[k] = "; ".join(map(str, v)) if isinstance(v, list) else v
        return row

    def write_results(self, manifest: dict | None = None) -> pd.DataFrame:
        df = self.results_frame(manifest)
        atomic_write(self.root / "results.csv", df.to_csv(index=False))
        return df
