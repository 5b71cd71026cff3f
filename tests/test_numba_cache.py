"""The kernels' disk cache is dropped when any of their sources changes (``numba_kernels.cache``)."""

import hashlib
import os
from pathlib import Path

import pytest

from uav_chase_env.core.numba_kernels import cache


def _tree(tmp_path: Path) -> tuple[list[Path], Path]:
    src = tmp_path / "pkg"
    pyc = src / "__pycache__"
    pyc.mkdir(parents=True)
    files = []
    for name in ("sim", "ops"):
        f = src / f"{name}.py"
        f.write_text(f"# {name}\n")
        files.append(f)
    return files, pyc


def _touch(pyc: Path, *names: str) -> None:
    for n in names:
        (pyc / n).write_bytes(b"x")


def test_purges_only_the_kernels_cache_files_and_only_when_a_source_changes(tmp_path):
    files, pyc = _tree(tmp_path)
    kept = ("sim.cpython-311.pyc", "other._f-3.py311.nbi", "notes.txt")
    _touch(pyc, "sim._step-10.py311.nbi", "sim._step-10.py311.1.nbc", "ops.clip-5.py311.nbi", *kept)
    deleted = cache.purge_if_changed(files, [pyc, tmp_path / "missing"])
    assert sorted(p.name for p in deleted) == ["ops.clip-5.py311.nbi", "sim._step-10.py311.1.nbc",
                                              "sim._step-10.py311.nbi"]
    assert sorted(p.name for p in pyc.iterdir()) == sorted([*kept, cache.STAMP_NAME])
    # Unchanged sources: a new cache entry is kept.
    _touch(pyc, "sim._step-10.py311.nbi")
    assert cache.purge_if_changed(files, [pyc]) == []
    assert (pyc / "sim._step-10.py311.nbi").exists()
    # An edit of a file the kernel calls (not the kernel's own file) drops it.
    files[1].write_text("# ops, edited\n")
    assert [p.name for p in cache.purge_if_changed(files, [pyc])] == ["sim._step-10.py311.nbi"]


def test_digest_sees_names_and_contents(tmp_path):
    files, _ = _tree(tmp_path)
    d0 = cache.digest(files)
    files[0].write_text("# sim\n\n")
    assert cache.digest(files) != d0
    assert cache.digest(files[::-1]) != cache.digest(files)


def test_cache_dirs_follow_numbas_locators(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    src = Path(os.path.abspath(cache.__file__)).parent
    dirs = cache.cache_dirs([src])
    assert dirs[0] == src / "__pycache__"
    assert dirs[1] == tmp_path / f"{src.name}_{hashlib.sha1(str(src).encode()).hexdigest()}"
    numba_caching = pytest.importorskip("numba.core.caching")
    # The sub-path is the one Numba's own locator computes for a file in that folder.
    assert dirs[1].name == numba_caching._CacheLocator.get_suitable_cache_subpath(str(src / "sim.py"))


def test_the_kernels_leave_a_stamp_beside_their_cache():
    pytest.importorskip("numba")
    from uav_chase_env.core.numba_kernels import sim  # noqa: F401  (imports run ensure_fresh)

    stamp = Path(os.path.abspath(cache.__file__)).parent / "__pycache__" / cache.STAMP_NAME
    if not os.access(stamp.parent, os.W_OK):
        pytest.skip("read-only install: Numba caches elsewhere")
    assert stamp.read_text() == cache.digest(cache.sources())
