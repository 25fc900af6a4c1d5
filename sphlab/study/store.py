"""The results store: one directory per run, named by a hash of what decides its result.

    DIR/study.json          the study as run: its spec and its points (case, swept values, run id)
    DIR/runs/<id>/          a finished run (sphlab.output's run directory); <id> is the first 16
                            hex digits of sha256(resolved config, sphlab version)
    DIR/runs/.<id>.tmp-*    a run being written: renamed to runs/<id> only when complete
    DIR/results.csv         one row per point, rebuilt from the run directories
    DIR/.lock               held while a study runs in DIR

A directory belongs to the study named in its study.json: another study (another name) is
refused there unless forced, so that two studies' tables never mix (see Store.claim).

A run is complete if and only if runs/<id>/metrics.json exists (it is written last, and the
directory only gets its name once everything is in it), so an interrupted run is never taken
for a finished one, and a finished one is never run again.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from .. import __version__
from ..errors import UserError
from ..output import atomic_write
from .layout import TMP_MARK


def run_id(config: dict, version: str = __version__) -> str:
    """sha256 of the resolved config and the sphlab version, as canonical JSON: 16 hex digits."""
    blob = json.dumps({"config": config, "sphlab": version}, sort_keys=True,
                      separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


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
        """Only one study at a time in a directory: two would run the same runs twice."""
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:  # a file in the way, no permission: the user's to fix
            raise UserError(f"{self.root}: cannot use as a results directory: "
                            f"{exc.strerror}") from None
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise UserError(f"{self.root}: another study is running in this directory") from None
            yield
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
        """Remove half-written runs of an earlier, interrupted study (call with the lock held)."""
        n = 0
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
