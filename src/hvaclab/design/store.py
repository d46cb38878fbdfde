"""
Designs kept on disk between commands: a rerun on the same plant reads its models back.

A design (an identified model, the study's identification) depends on the plant it was made on
(its fingerprint: house, unit, weather data, site and period, step), on its name and modes, and
on the code that made it. The store keeps each, pickled, under ``designs/`` of the cache folder
(:func:`hvaclab.plant.refrigerant.cache_dir`), keyed by all three: the plant's fingerprint hash,
the design's key, and a digest of every source file of the installed hvaclab with the versions
of the numerical libraries, Python's and the machine's architecture (:func:`code_digest`). Any
change to the code or to those libraries misses the store, so what it returns is what the design
would compute now, to the bit. A plugin's designs are not kept (its code is not in the digest).

The commands use it (``hvaclab benchmark``: :func:`using`); a Python session does not unless it
asks, so a script that changes the code it runs (a monkeypatch) always designs afresh. A file is
read only when it and its folder belong to this user and nobody else may write them (a pickle
runs code as it loads). Deleting the folder is always safe.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import platform
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator
from importlib import metadata
from pathlib import Path
from typing import Any, TypeVar

from hvaclab.io import file_mode
from hvaclab.plant.refrigerant import cache_dir

__all__ = [
    "code_digest", "enabled", "fetch", "fetch_or_make", "folder", "keep", "source_tree_digest",
    "using",
]  # fmt: skip

T = TypeVar("T")

#: Libraries whose numerics a design depends on (LAPACK through numpy and scipy, the
#: refrigerant properties, the compiled kernels, the sun's position and the solar gains).
LIBRARIES = ("numpy", "scipy", "pandas", "CoolProp", "numba", "pvlib")

#: Environment variables that change the numerics of the same code (numba's pure-Python
#: fallback differs from the compiled kernels in the last digits).
ENVIRONMENT = ("NUMBA_DISABLE_JIT",)

#: Values of ``HVACLAB_DESIGN_STORE`` that turn the default store off.
OFF = ("0", "false", "no", "off")

_ACTIVE: list[Path] = []  # the store's folder while one is in use (innermost last)


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """A digest of hvaclab's source files and the numerical libraries' versions."""
    return source_tree_digest(Path(__file__).resolve().parents[1])


def source_tree_digest(root: Path) -> str:
    """A digest of the ``.py`` files under ``root`` and of the :data:`LIBRARIES`' versions."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for name in LIBRARIES:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:  # pragma: no cover - all are dependencies
            version = "missing"
        digest.update(f"{name}={version}".encode())
    digest.update(f"python={sys.version} machine={platform.machine()}".encode())
    for name in ENVIRONMENT:
        digest.update(f"{name}={os.environ.get(name, '')}".encode())
    return digest.hexdigest()[:16]


def folder() -> Path:
    """Where the designs are kept: ``designs/`` of the cache folder."""
    return cache_dir() / "designs"


@contextlib.contextmanager
def using(path: Path | None = None) -> Iterator[Path]:
    """
    Keep and read designs on disk while the block runs.

    Parameters
    ----------
    path : path-like, optional
        The store's folder. Default: :func:`folder`, unless ``HVACLAB_DESIGN_STORE=0`` is set in
        the environment, which turns the default store off (every design made afresh; the test
        suite sets it, so that no test reads another's designs).
    """
    if path is None and os.environ.get("HVACLAB_DESIGN_STORE", "1").strip().lower() in OFF:
        yield Path(os.devnull)
        return
    place = Path(path) if path is not None else folder()
    _ACTIVE.append(place)
    try:
        yield place
    finally:
        _ACTIVE.pop()


def enabled() -> bool:
    """Whether a store is in use (:func:`using`)."""
    return bool(_ACTIVE)


def _path(kind: str, key: str, plant_hash: str) -> Path:
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in key)
    return _ACTIVE[-1] / f"{kind}-{safe}-{plant_hash}-{code_digest()}.pkl"


def fetch(kind: str, key: str, plant_hash: str) -> tuple[Any, Path] | None:
    """
    A kept design and its file, or None (no store in use, none kept, or one that cannot be read).

    Parameters
    ----------
    kind : str
        What it is (``"design"``, ``"identification"``).
    key : str
        Which one of that kind (a design's key, an identification's settings).
    plant_hash : str
        The fingerprint hash of the plant it was made on.
    """
    if not _ACTIVE:
        return None
    path = _path(kind, key, plant_hash)
    try:
        with path.open("rb") as handle:
            if not (_private(os.fstat(handle.fileno())) and _private(path.parent.stat())):
                return None  # another user could have written it: made afresh
            return pickle.load(handle), path
    except FileNotFoundError:
        return None
    except Exception:  # a file cut short or from another version: made afresh, kept again
        return None


def _private(status: os.stat_result) -> bool:
    """Whether a file or folder is this user's and nobody else may write it (POSIX)."""
    if not hasattr(os, "getuid"):  # pragma: no cover - not on POSIX: no owner to check
        return True
    return status.st_uid == os.getuid() and not status.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def keep(kind: str, key: str, plant_hash: str, value: Any) -> Path | None:
    """
    Keep a design (written beside its place and renamed: a reader never sees half a file).

    Returns the file, or None when no store is in use or it could not be written (a read-only
    cache folder costs the next run the design's time, nothing else).
    """
    if not _ACTIVE:
        return None
    path = _path(kind, key, plant_hash)
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as handle:
                pickle.dump(value, handle, protocol=pickle.HIGHEST_PROTOCOL)
            os.chmod(tmp, file_mode() & ~(stat.S_IWGRP | stat.S_IWOTH))
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except Exception:  # not kept (a read-only folder, a value that does not pickle): no error
        return None
    return path


def fetch_or_make(
    kind: str, key: str, plant_hash: str, make: Callable[[], T]
) -> tuple[T, Path | None]:
    """What :func:`fetch` finds, or ``make()`` kept by :func:`keep`; with the file it came from.

    The file is None for a value made now.
    """
    found = fetch(kind, key, plant_hash)
    if found is not None:
        return found
    value = make()
    keep(kind, key, plant_hash, value)
    return value, None
