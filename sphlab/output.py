"""The run directory: resolved config, metrics, CSVs, snapshots, figures.

Every file is written to a temporary name and renamed into place, and metrics.json comes last:
a directory without metrics.json is an interrupted run, never a finished one.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from .files import atomic_path, atomic_write


def _json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return _json_safe(v.item())
    return v


def profiles_frame(samples, coord: str, value: str = "u") -> pd.DataFrame:
    rows = [pd.DataFrame({"t": t, coord: c, value: u}) for t, c, u in samples]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=["t", coord, value])


# Particle fields that ParaView should see as one vector (z = 0) or one 2x2 tensor (row-major)
VECTORS = {"velocity": ("vx", "vy"), "normal": ("nx", "ny")}
TENSORS = {"kernel_tensor": ("g00", "g01", "g10", "g11")}


def vtu_fields(arrays: dict) -> dict:
    """Point data of a snapshot: float64 throughout, integer flags (kind, noslip) as int32."""
    out, used = {}, {"x", "y"}
    for name, parts in (VECTORS | TENSORS).items():
        if all(p in arrays for p in parts):
            cols = [arrays[p] for p in parts] + ([np.zeros_like(arrays["x"])] if len(parts) == 2
                                                 else [])
            out[name] = np.column_stack(cols).astype(np.float64)
            used.update(parts)
    for name, a in arrays.items():
        if name not in used:
            a = np.asarray(a)
            out[name] = a.astype(np.int32 if a.dtype.kind in "iub" else np.float64)
    return out


def write_vtu(path: Path, arrays: dict) -> None:
    """One snapshot as VTU (meshio's writer): a vertex cell per particle."""
    import meshio

    n = arrays["x"].size
    points = np.column_stack([arrays["x"], arrays["y"], np.zeros(n)]).astype(np.float64)
    mesh = meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data=vtu_fields(arrays))
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection: each file at its simulation time (ParaView shows these times)."""
    from xml.etree import ElementTree as ET

    root = ET.Element("VTKFile", type="Collection", version="0.1")
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), part="0", file=name)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_snapshots(folder: Path, snapshots) -> None:
    entries = []
    for k, (t, arrays) in enumerate(snapshots):
        atomic_write(folder / f"snap_{k:04d}.npz", _npz_bytes(t=t, **arrays))
        write_vtu(folder / f"snap_{k:04d}.vtu", arrays)
        entries.append((t, f"snap_{k:04d}.vtu"))
    if entries:
        atomic_write(folder / "snapshots.pvd", pvd_text(entries))


def provenance() -> dict:
    """What made a run: sphlab, the command line, Python, numba and the platform."""
    import platform
    import shlex
    import sys

    import numba

    from . import __version__

    argv = list(sys.argv)
    if argv and Path(argv[0]).name == "sphlab":
        argv[0] = "sphlab"
    elif not argv or argv[0] in ("-c", "-m", ""):  # python -c / -m: name the interpreter
        argv = [Path(sys.executable).name, *(argv or [])]
    return {"sphlab_version": __version__, "command": shlex.join(argv),
            "python_version": platform.python_version(), "numba_version": numba.__version__,
            "platform": platform.platform()}


def _config_yaml(cfg: dict, prov: dict) -> str:
    # comments, so that the file still loads as the very config that was run
    head = "".join(f"# {k}: {v}\n" for k, v in prov.items())
    return head + yaml.safe_dump(cfg, sort_keys=False)


def write_run(out_dir, cfg: dict, res, figures: bool = True) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stale = out / "metrics.json"
    if stale.exists():  # a rerun into the same directory must not look finished half-way
        stale.unlink()
    prov = provenance()
    res.metrics.update(prov)
    atomic_write(out / "config.yaml", _config_yaml(cfg, prov))
    from .registry import registry
    scene_cls = registry("scene").get(cfg["scene"]["name"])
    coord = scene_cls.profile_coord
    prof = profiles_frame(res.samples, coord)
    atomic_write(out / "profiles.csv", prof.to_csv(index=False))
    for name, (along, samples) in res.extra.items():
        atomic_write(out / f"profiles_{name}.csv",
                     profiles_frame(samples, along, name).to_csv(index=False))
    atomic_write(out / "timeseries.csv", pd.DataFrame(res.timeseries).to_csv(index=False))
    write_snapshots(out / "snapshots", res.snapshots)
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
