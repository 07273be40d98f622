"""Compiled numerical kernels: numba ``@njit`` functions on flat float64 arrays.

Conventions (every kernel of this package follows them):

- parameters are packed once into a flat float64 vector ``p`` by the Python class that owns
  them (``pack()``); states, inputs and outputs are flat float64 vectors;
- a kernel writes its results into preallocated output arrays and allocates nothing;
- ``cache=True`` and ``fastmath`` off: the same operations in the same order wherever a kernel is
  called from (per sample by a node, inside the fused offline loop, inside the batched loop),
  so all call paths give bit-identical numbers.

The compiled code is cached on disk, once per machine, in :func:`cache_dir`:
``$ROBOTCTL_KERNEL_CACHE`` if set, else ``$XDG_CACHE_HOME/robotctl_ros/kernels`` (default
``~/.cache/robotctl_ros/kernels``), in a subdirectory named by a hash of this package's kernel
sources, numba's and Python's versions. A change to any kernel file therefore starts a fresh
cache (numba alone checks only the file that holds a function, not the kernels it calls).
Inside it a kernel's entries are found by its file's place in the package (and a template's
bound copies by the digest of what was bound, :mod:`robotctl_ros.kernels.bind`), not by where
the package is installed: an editable install, a wheel and
a colcon install of the same sources (whose ``site-packages`` may not be writable) share one
cache, so a kernel compiled by any of them is compiled for all (numba's own locator would key
each install's copy by its absolute path, and compile everything again for each).
"""
from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

import numba
import numpy as np
from numba.core import caching

_SOURCES = Path(__file__).resolve().parent


def _source_hash() -> str:
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(_SOURCES.rglob("*.py")):
        h.update(path.relative_to(_SOURCES).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels of this version live."""
    env = os.environ.get("ROBOTCTL_KERNEL_CACHE")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "robotctl_ros" / "kernels"
    return base / _source_hash()


def as_f64(a) -> np.ndarray:
    """A kernel argument: contiguous float64 (no copy where it already is)."""
    return np.ascontiguousarray(a, dtype=float)


@functools.cache
def _content_hash(path: str, mtime_ns: int, size: int) -> str:
    """The file's sha256, read once per version of it (numba asks per function, at each load
    and save)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class PackageCacheLocator(caching._CacheLocator):
    """numba's cache locator for this package's kernels and their templates' bound copies:
    their entries live in ``CACHE_DIR/<folder in the package>``, stamped by the file's
    content."""

    def __init__(self, py_func, py_file: str, folder: str):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        #: a template's bound copy (:mod:`robotctl_ros.kernels.bind`): the digest of what was
        #: bound, so each combination has its own entries beside the template's
        self._binding = getattr(py_func, "__robotctl_binding__", "")
        self._cache_path = str(CACHE_DIR / folder)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        st = os.stat(self._py_file)
        return _content_hash(self._py_file, st.st_mtime_ns, st.st_size)

    def get_disambiguator(self) -> str:
        return f"{self._lineno}-{self._binding}" if self._binding else str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if path.is_relative_to(_SOURCES):
            folder = Path("kernels", path.parent.relative_to(_SOURCES)).as_posix()
        else:
            return None          # someone else's function: numba's own locators
        self = cls(py_func, py_file, folder)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


CACHE_DIR = cache_dir()
# numba picks a function's cache location when it is decorated: set before any kernel module
# is imported (these are all imported through this package)
numba.config.CACHE_DIR = str(CACHE_DIR)
# (numba 0.59 names the class _CacheImpl, later versions CacheImpl; where neither is found
# numba's own locators stay in charge: a cache per install path)
_IMPL = getattr(caching, "CacheImpl", getattr(caching, "_CacheImpl", None))
if _IMPL is not None:
    _IMPL._locator_classes.insert(0, PackageCacheLocator)
