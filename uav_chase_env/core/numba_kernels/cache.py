"""Keep Numba's on-disk cache of the kernels in step with the sources they are compiled from.

Numba stamps a cached function with a hash of its *own* file only. The kernels in
:mod:`.sim` inline functions of :mod:`.ops`, :mod:`.logarithm`, :mod:`.trig`, :mod:`.rng`,
:mod:`.sensing` and :mod:`.routes`, compile (:mod:`.columns`) the column functions of
``core`` (step, chaser, reward, observation, scenarios, routes, rng, sensing), and
freeze constants of ``core.rng`` and ``core.sim`` into their code; after an edit of one of
those (or a ``git pull`` into an editable install that changes one), a kernel cached from an
unchanged file would run the old code: wrong results, or a crash when a signature changed.

So, before the first kernel is compiled or loaded, :func:`ensure_fresh` hashes all of those
sources together and compares the hash with the one stored beside the cache; if they differ,
it deletes the cached kernels of those modules (``<module>.*.nbi`` / ``.nbc``, nothing else)
and stores the new hash. Numba then compiles afresh, once. A fresh install has no cache, so
this only ever matters for a working copy.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

_KERNELS = Path(os.path.abspath(__file__)).parent  # abspath, as Numba's locators use
_CORE = _KERNELS.parent
STAMP_NAME = "uav_chase_env_kernels.sha256"
_done = False


def sources() -> list[Path]:
    """Every file the kernels are compiled from or read constants of."""
    return sorted(_KERNELS.glob("*.py")) + sorted(_CORE.glob("*.py"))


def digest(files: Iterable[Path]) -> str:
    """One hash of the files' names and contents."""
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def purge_if_changed(files: list[Path], cache_dirs: Iterable[Path]) -> list[Path]:
    """In each existing ``cache_dirs`` entry whose stamp differs from ``digest(files)``, delete
    the Numba cache files of the modules named by ``files`` and write the new stamp.

    Returns the deleted files. A directory that cannot be written is left alone (Numba does
    not cache there either).
    """
    want = digest(files)
    modules = {f.stem for f in files}
    deleted = []
    for d in cache_dirs:
        stamp = d / STAMP_NAME
        try:
            if not d.is_dir():  # nothing cached there yet: stamp it for what Numba will write
                d.mkdir(parents=True, exist_ok=True)
                stamp.write_text(want)
                continue
            if stamp.is_file() and stamp.read_text() == want:
                continue
            for entry in d.iterdir():
                if entry.suffix in (".nbi", ".nbc") and entry.name.split(".", 1)[0] in modules:
                    entry.unlink(missing_ok=True)
                    deleted.append(entry)
            stamp.write_text(want)
        except OSError:
            continue
    return deleted


def cache_dirs(source_dirs: Iterable[Path]) -> list[Path]:
    """Where Numba may cache functions of files in ``source_dirs``: ``NUMBA_CACHE_DIR``, the
    ``__pycache__`` beside the sources, and the user-wide cache directory (Numba's locators,
    in the order it tries them; the sub-path is the one ``numba.core.caching`` builds)."""
    out = []
    user_dir = os.environ.get("NUMBA_CACHE_DIR", "")
    try:
        from numba.misc.appdirs import AppDirs

        user_wide = AppDirs(appname="numba", appauthor=False).user_cache_dir
    except ImportError:  # pragma: no cover - numba without its vendored appdirs
        user_wide = ""
    for src in source_dirs:
        sub = f"{src.name}_{hashlib.sha1(str(src).encode()).hexdigest()}"
        out.append(src / "__pycache__")
        out += [Path(root) / sub for root in (user_dir, user_wide) if root]
    return out


def ensure_fresh() -> None:
    """:func:`purge_if_changed` for the kernels' sources and cache directories, once per
    process (called by the kernel modules on import, before any kernel is compiled)."""
    global _done
    if not _done:
        _done = True
        purge_if_changed(sources(), cache_dirs([_KERNELS, _CORE]))
