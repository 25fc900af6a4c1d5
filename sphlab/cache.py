"""The compiled-code caches: where they are, keeping them coherent with the source, clearing them.

numba's disk cache checks only the file of the function it compiled. A cached function that
inlines code from another module (the orientations inline the M4 shape, every pass inlines
``sphlab.space.min_image``) would go on running code compiled before that other module was
edited. So sphlab stamps its caches with a hash of all of its own source files: when the hash
changes (an edit, a new version, another numba), :func:`ensure_fresh` deletes the cached
functions of sphlab's modules before any of them is loaded, and they compile afresh. The
specialised loops (:mod:`sphlab.specialize`, in :func:`specialized_dir`) need no stamp: their
file names are hashes of the source of every package whose code they inline
(:func:`package_source_key`), the same hash this module stamps sphlab's caches with.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import tempfile
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
SUFFIXES = (".nbi", ".nbc")


def root() -> Path:
    """sphlab's own cache directory ($SPHLAB_CACHE_DIR, default ~/.cache/sphlab)."""
    return Path(os.environ.get("SPHLAB_CACHE_DIR") or Path.home() / ".cache" / "sphlab")


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (made if missing), tested as numba tests it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _numba_user_dir() -> Path:
    from numba.misc.appdirs import AppDirs

    return Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)


def fall_back_if_unwritable() -> str | None:
    """Point the caches at a temporary folder when their own places cannot be written.

    numba caches next to the source, else in the user's cache folder, and otherwise fails at
    import ("no locator available"); sphlab's own cache is in the home folder. A shared
    install, a service account without a home or a read-only container can write neither, so
    both go to ``$TMPDIR/sphlab-<uid>`` and this returns the one line that says so (None when
    nothing had to move). Runs at ``import sphlab``, before any compiled function is defined.
    """
    moved = []
    if not os.environ.get("NUMBA_CACHE_DIR") and not (
            _writable(PACKAGE / "__pycache__") or _writable(_numba_user_dir())):
        moved.append(("NUMBA_CACHE_DIR", "numba"))
    if not os.environ.get("SPHLAB_CACHE_DIR") and not _writable(root()):
        moved.append(("SPHLAB_CACHE_DIR", "sphlab"))
    if not moved:
        return None
    where = " and ".join("sphlab's package folder" if v == "NUMBA_CACHE_DIR" else str(root())
                         for v, _ in moved)
    fallback = Path(tempfile.gettempdir()) / f"sphlab-{os.getuid()}"
    for var, sub in moved:
        os.environ[var] = str(fallback / sub)  # subprocesses (study workers) inherit it
    if any(var == "NUMBA_CACHE_DIR" for var, _ in moved):
        from numba.core import config

        config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]  # numba read the variable at import
    return (f"sphlab: cannot write {where}: compiled code is cached in {fallback} "
            f"(set NUMBA_CACHE_DIR and SPHLAB_CACHE_DIR to choose)")


def stamp_path() -> Path:
    """The stamp of this checkout's caches (one per package directory, so that two checkouts
    on one machine do not clear each other's)."""
    where = hashlib.sha256(str(PACKAGE).encode()).hexdigest()[:12]
    return root() / f"source-{where}.key"


def specialized_dir() -> Path:
    """Where :mod:`sphlab.specialize` writes the specialised copies of loop templates."""
    return root() / "specialized"


def tree_key(where: Path) -> str:
    """A hash of every ``*.py`` file under a directory (or of one file), names included."""
    files = sorted(where.rglob("*.py")) if where.is_dir() else [where]
    base = where if where.is_dir() else where.parent
    h = hashlib.sha256()
    for path in files:
        h.update(str(path.relative_to(base)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=None)
def package_source_key(package: str) -> str:
    """:func:`tree_key` of an importable top-level package (or single module), once per
    process: the key under which code compiled from it may be reused."""
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return ""
    origin = Path(spec.origin).resolve()
    return tree_key(origin.parent if origin.name == "__init__.py" else origin)


def source_key() -> str:
    """A hash of every sphlab source file and of the numba version that compiles them."""
    from importlib.metadata import PackageNotFoundError, version

    h = hashlib.sha256()
    try:
        h.update(version("numba").encode())
    except PackageNotFoundError:  # pragma: no cover - numba is a dependency
        pass
    h.update(tree_key(PACKAGE).encode())
    return h.hexdigest()[:16]


def _numba_dirs(source_dir: Path) -> list[Path]:
    """Where numba keeps the cache of modules in ``source_dir`` (and its subpackages)."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:  # numba mirrors the source tree's absolute path under NUMBA_CACHE_DIR
        return [Path(user) / str(source_dir).lstrip(os.sep)]
    return [source_dir]


def module_cache_files() -> list[Path]:
    """The cached compiled functions of sphlab's own modules."""
    out = []
    for base in _numba_dirs(PACKAGE):
        if base.is_dir():
            out += [p for p in base.rglob("*") if p.suffix in SUFFIXES]
    return out


def specialized_files() -> list[Path]:
    """The specialised loops' sources and their compiled functions."""
    d = specialized_dir()
    files = [p for p in d.rglob("*") if p.is_file()] if d.is_dir() else []
    for base in _numba_dirs(d):  # with NUMBA_CACHE_DIR, their compiled code sits there
        if base != d and base.is_dir():
            files += [p for p in base.rglob("*") if p.suffix in SUFFIXES]
    return files


def _remove(files) -> int:
    n = 0
    for p in files:
        try:
            p.unlink()
            n += 1
        except FileNotFoundError:  # another process removed it first
            pass
        except PermissionError:
            # an install the user cannot write (a shared venv on a cluster): numba does not use
            # a cache in a folder it cannot write either, so a stale file there is never loaded
            pass
    return n


def clear() -> int:
    """Delete every compiled-code cache sphlab uses; returns the number of files removed."""
    n = _remove(module_cache_files()) + _remove(specialized_files())
    stamp_path().unlink(missing_ok=True)
    return n


def ensure_fresh() -> bool:
    """Clear sphlab's module caches if its source changed since they were written.

    Runs at ``import sphlab``, before any compiled function is loaded; returns True when it
    cleared. Concurrent processes may both clear: that only costs a recompilation.
    """
    if os.environ.get("SPHLAB_KEEP_CACHE"):
        return False
    stamp = stamp_path()
    key = source_key()
    try:
        if stamp.read_text() == key:
            return False
    except OSError:
        pass
    _remove(module_cache_files())
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=stamp.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(key)
        os.replace(tmp, stamp)
    except OSError:  # a read-only home: the caches stay coherent, only the stamp is lost
        pass
    return True


def describe() -> list[str]:
    """One line per cache: where it is, how many files, how many bytes."""
    lines = []
    for name, files in (("sphlab modules", module_cache_files()),
                        ("specialised loops", specialized_files())):
        size = sum(p.stat().st_size for p in files if p.exists())
        where = ", ".join(str(d) for d in _numba_dirs(PACKAGE)) if name == "sphlab modules" \
            else str(specialized_dir())
        lines.append(f"{name}: {len(files)} files, {size / 1e6:.1f} MB ({where})")
    return lines
