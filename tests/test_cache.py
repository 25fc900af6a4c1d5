"""The compiled-code caches stay coherent with the source, and `sphlab cache --clear` empties them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sphlab import cache
from sphlab.cli import main


@pytest.fixture
def caches(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("SPHLAB_CACHE_DIR", str(tmp_path / "sphlab"))
    monkeypatch.delenv("SPHLAB_KEEP_CACHE", raising=False)
    # where numba would cache sphlab/neighbors.py's functions under NUMBA_CACHE_DIR
    d = tmp_path / "numba" / str(cache.PACKAGE).lstrip(os.sep) / "__pycache__"
    d.mkdir(parents=True)
    return d


def _plant(d: Path) -> list[Path]:
    files = [d / "neighbors._fill-137.py311.nbi", d / "neighbors._fill-137.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"compiled")
    return files


def test_an_edited_source_drops_the_compiled_modules(caches):
    files = _plant(caches)
    (cache.root()).mkdir(parents=True)
    cache.stamp_path().write_text("written-by-older-sources")
    assert cache.ensure_fresh() is True
    assert not any(f.exists() for f in files)
    assert cache.stamp_path().read_text() == cache.source_key()


def test_unchanged_sources_keep_the_compiled_modules(caches):
    cache.ensure_fresh()
    files = _plant(caches)
    assert cache.ensure_fresh() is False
    assert all(f.exists() for f in files)


def test_the_source_key_covers_every_module(tmp_path, monkeypatch):
    fake = tmp_path / "pkg"
    (fake / "sub").mkdir(parents=True)
    (fake / "a.py").write_text("x = 1\n")
    (fake / "sub" / "b.py").write_text("y = 2\n")
    monkeypatch.setattr(cache, "PACKAGE", fake)
    before = cache.source_key()
    (fake / "sub" / "b.py").write_text("y = 3\n")
    assert cache.source_key() != before


def test_cache_clear_removes_every_cached_file(caches, capsys):
    files = _plant(caches)
    spec = cache.root() / "specialized"
    spec.mkdir(parents=True)
    (spec / "passes_0123.py").write_text("# generated\n")
    assert main(["cache", "--clear"]) == 0
    out = capsys.readouterr().out
    assert "removed 3 cached files" in out
    assert not any(f.exists() for f in files) and not any(spec.iterdir())
    assert main(["cache"]) == 0
    assert "sphlab modules: 0 files" in capsys.readouterr().out


def test_a_cache_the_user_cannot_remove_does_not_stop_the_import(caches, monkeypatch):
    """A shared, read-only install: removing its stale cached functions fails with EACCES;
    sphlab still imports (numba does not load caches from a folder it cannot write)."""
    files = _plant(caches)

    def refuse(self, *a, **k):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(type(files[0]), "unlink", refuse)
    monkeypatch.setattr(cache, "source_key", lambda: "changed")
    assert cache.ensure_fresh() is True
    assert all(f.exists() for f in files)


def _read_only_copy(tmp_path: Path) -> Path:
    """sphlab's source in a folder nobody may write (a shared install), compiled caches left out."""
    import shutil

    site = tmp_path / "site"
    shutil.copytree(cache.PACKAGE, site / "sphlab",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for p in sorted(site.rglob("*"), reverse=True):
        p.chmod(0o555 if p.is_dir() else 0o444)
    site.chmod(0o555)
    return site


def test_an_install_and_home_that_cannot_be_written_fall_back_to_a_temporary_cache(tmp_path):
    """numba's "no locator available" would fail the import: the caches move, said in one line."""
    import subprocess
    import sys

    from tests.test_bounded_input import DROP_CAPABILITIES

    site = _read_only_copy(tmp_path)
    home = tmp_path / "home"
    home.mkdir(mode=0o555)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "SPHLAB_CACHE_DIR", "XDG_CACHE_HOME", "SPHLAB_KEEP_CACHE")}
    env.update(HOME=str(home), TMPDIR=str(scratch), PYTHONPATH=str(site), PYTHONDONTWRITEBYTECODE="1")
    code = ("import numpy as np, sphlab, sphlab.space as s; "
            "assert sphlab.__file__.startswith(%r), sphlab.__file__; "
            "print(s.min_image(np.float64(0.9), np.float64(1.0)))" % str(site))
    try:
        if DROP_CAPABILITIES:
            probe = subprocess.run([*DROP_CAPABILITIES, "mkdir", str(home / "x")], capture_output=True)
            if probe.returncode == 0:
                pytest.skip("root, and setpriv cannot drop its capabilities: modes would not apply")
        proc = subprocess.run([*DROP_CAPABILITIES, sys.executable, "-c", code], env=env, cwd=scratch,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        lines = proc.stderr.strip().splitlines()
        fallback = scratch / f"sphlab-{os.getuid()}"
        assert len(lines) == 1 and "cannot write" in lines[0] and str(fallback) in lines[0], lines
        assert float(proc.stdout) == pytest.approx(-0.1)
        assert any(fallback.rglob("*.nbi")), "numba cached nothing in the fallback"
    finally:
        for p in [site, *site.rglob("*"), home]:
            if p.is_dir():
                p.chmod(0o755)
