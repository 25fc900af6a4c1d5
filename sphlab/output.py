"""The run directory: resolved config, metrics, CSVs, snapshots, figures.

Every file is written to a temporary name and renamed into place, and metrics.json comes last:
a directory without metrics.json is an interrupted run, never a finished one.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import yaml


def atomic_write(path: Path, data: str | bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return _json_safe(v.item())
    return v


def profiles_frame(samples, coord: str) -> pd.DataFrame:
    rows = [pd.DataFrame({"t": t, coord: c, "u": u}) for t, c, u in samples]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=["t", coord, "u"])


def write_vtk(path: Path, arrays: dict) -> None:
    """Legacy-VTK polydata of the particles (ParaView opens it), binary big-endian."""
    n = arrays["x"].size
    pts = np.zeros((n, 3), ">f4")
    pts[:, 0], pts[:, 1] = arrays["x"], arrays["y"]
    parts = [f"# vtk DataFile Version 3.0\nsphlab particles\nBINARY\nDATASET POLYDATA\n"
             f"POINTS {n} float\n".encode(), pts.tobytes(), f"\nVERTICES {n} {2 * n}\n".encode()]
    cells = np.empty((n, 2), ">i4")
    cells[:, 0], cells[:, 1] = 1, np.arange(n)
    parts += [cells.tobytes(), f"\nPOINT_DATA {n}\n".encode()]
    vel = np.zeros((n, 3), ">f4")
    vel[:, 0], vel[:, 1] = arrays["vx"], arrays["vy"]
    parts += [b"VECTORS velocity float\n", vel.tobytes(), b"\n"]
    for name in ("rho", "kind", "theta"):
        parts += [f"SCALARS {name} float 1\nLOOKUP_TABLE default\n".encode(),
                  arrays[name].astype(">f4").tobytes(), b"\n"]
    atomic_write(path, b"".join(parts))


def write_run(out_dir, cfg: dict, res, figures: bool = True) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stale = out / "metrics.json"
    if stale.exists():  # a rerun into the same directory must not look finished half-way
        stale.unlink()
    atomic_write(out / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))
    from .registry import registry
    scene_cls = registry("scene").get(cfg["scene"]["name"])
    coord = scene_cls.profile_coord
    prof = profiles_frame(res.samples, coord)
    atomic_write(out / "profiles.csv", prof.to_csv(index=False))
    atomic_write(out / "timeseries.csv", pd.DataFrame(res.timeseries).to_csv(index=False))
    for k, (t, arrays) in enumerate(res.snapshots):
        buf = _npz_bytes(t=t, **arrays)
        atomic_write(out / "snapshots" / f"snap_{k:04d}.npz", buf)
        write_vtk(out / "snapshots" / f"snap_{k:04d}.vtk", arrays)
    if res.traceback:
        atomic_write(out / "traceback.txt", res.traceback)
    if figures and res.samples:
        try:
            from .figures import profile_evolution
            profile_evolution(out / "figures" / "profile_evolution.png", res.samples, cfg,
                              res.metrics, coord)
        except Exception as exc:  # a figure is never worth a lost result
            res.metrics.setdefault("warnings", []).append(f"figure: {type(exc).__name__}: {exc}")
    metrics = {k: _json_safe(v) for k, v in res.metrics.items()}
    atomic_write(out / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True))


def _npz_bytes(**arrays) -> bytes:
    import io
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def read_metrics(run_dir) -> dict | None:
    path = Path(run_dir) / "metrics.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())
