"""Files written whole or not at all, with the mode a plain open() would give them.

Every file sphlab writes goes to a temporary name next to it, ``.<name>.<random>.tmp<suffix>``,
and is renamed into place when complete: a reader never sees half a file, and what a killed
writer leaves behind is recognisable (:func:`is_temporary`) and removed at the next start
(sphlab.study.layout.clean_temporaries). The suffix is kept so that writers that go by the
extension (meshio, matplotlib) write the right format.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import threading
from pathlib import Path

TMP_NAME = re.compile(r"^\..+\.tmp(\.[A-Za-z0-9]+)?$")
_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    """The process's umask, read without changing it where Linux tells (/proc, kernel >= 4.7):
    setting it to read it would, for a moment, let another thread create files or folders
    with no mask at all."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    with _UMASK_LOCK:
        mask = os.umask(0)
        os.umask(mask)
    return mask


def file_mode() -> int:
    """What open() would give a new file: 0666 less the umask (mkstemp's 0600 would keep
    colleagues sharing a results directory from reading it)."""
    return 0o666 & ~_umask()


def is_temporary(name: str) -> bool:
    return bool(TMP_NAME.match(name))


@contextlib.contextmanager
def atomic_path(path: Path):
    """A temporary name next to ``path`` to write to; renamed into place (with the umask's
    mode) only if the block ends without an exception."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=f".tmp{path.suffix}")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write(path: Path, data: str | bytes) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)
        f.flush()
        os.fsync(f.fileno())


def write_once(path: Path, data: str | bytes) -> None:
    """Write ``path`` whole if it does not exist, and never replace it: a process that loses
    the race leaves the first copy (same name, same text) and its modification time as they
    were. numba keys a module's disk cache on its source file's time stamp, so a second
    writer's copy would make the first writer's compiled code stale."""
    path = Path(path)
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=f".tmp{path.suffix}")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, file_mode())
        try:
            os.link(tmp, path)  # fails if the name exists: no replace
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links: replace, if still absent
            if not path.exists():
                os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
