"""The configs and studies installed with sphlab, usable by name: `sphlab run rayleigh`,
`sphlab study quick`, and copied out for editing with `sphlab copy`.

They live in sphlab/data/ (links to the repository's configs/ and studies/, real files in a
wheel), side by side as in the repository, so that a study's ``base: configs/x.yaml`` resolves.
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

from .errors import UserError

KINDS = ("configs", "studies")


def folder(kind: str) -> Path:
    return Path(str(resources.files("sphlab") / "data" / kind))


def names(kind: str) -> list[str]:
    return sorted(p.stem for p in folder(kind).glob("*.yaml"))


def resolve(arg: str, kind: str) -> str:
    """``arg`` itself when it is a file (a path always wins), else the shipped file of that name
    (with or without .yaml), else ``arg`` unchanged: its loader says it does not exist."""
    if Path(arg).is_file() or "/" in arg:
        return arg
    path = folder(kind) / f"{arg.removesuffix('.yaml')}.yaml"
    return str(path) if path.is_file() else arg


def copy_out(wanted: list[str], dest: Path, force: bool = False) -> list[Path]:
    """Copy shipped configs and studies (all, if ``wanted`` is empty) into dest/configs and
    dest/studies; a study brings the configs it is based on, so that it runs as it is."""
    import yaml

    from .study.spec import resolve_base

    files = {}
    for name in wanted or [n for k in KINDS for n in names(k)]:
        found = [k for k in KINDS if name.removesuffix(".yaml") in names(k)]
        if not found:
            raise UserError(f"{name}: no shipped config or study of that name (see "
                            f"'sphlab copy --list')")
        for kind in found:
            src = folder(kind) / f"{name.removesuffix('.yaml')}.yaml"
            files[src] = dest / kind / src.name
            if kind == "studies":
                files.update(_study_bases(src, dest, yaml, resolve_base))
    clash = [str(d) for d in files.values() if d.exists()]
    if clash and not force:
        raise UserError(f"{', '.join(clash)}: exists already; pass --force to overwrite")
    try:
        for src, dst in files.items():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
    except OSError as exc:
        raise UserError(f"--to {dest}: cannot write {exc.filename}: {exc.strerror}") from None
    return list(files.values())


def _study_bases(study: Path, dest: Path, yaml, resolve_base) -> dict:
    data = yaml.safe_load(study.read_text(encoding="utf-8")) or {}
    bases = [data.get("base")] + [c.get("base") for c in data.get("cases") or []]
    out = {}
    for base in bases:
        if isinstance(base, str):
            src = resolve_base(base, study)
            if src.is_file() and src.parent.name == "configs":
                out[src] = dest / "configs" / src.name
    return out
