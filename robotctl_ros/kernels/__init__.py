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
``~/.cache/robotctl_ros/kernels``), in a subdirectory named by numba's and Python's versions.
Each compiled function's entries are stamped by the content of the files its code depends on
(:func:`dependencies`: its own file, the kernel modules that file imports, and the files of
every kernel it calls, bound or imported, transitively): an edit recompiles the kernels of the
edited file and those that call them, nothing else (numba alone stamps a function by its own
file, and would load a caller of an edited kernel stale).
Inside it a kernel's entries are found by its file's place in the package (and a template's
bound copies by the digest of what was bound, :mod:`robotctl_ros.kernels.bind`), not by where
the package is installed: an editable install, a wheel and
a colcon install of the same sources (whose ``site-packages`` may not be writable) share one
cache, so a kernel compiled by any of them is compiled for all (numba's own locator would key
each install's copy by its absolute path, and compile everything again for each).
"""
from __future__ import annotations

import ast
import functools
import hashlib
import os
import sys
import types
from pathlib import Path

import numba
import numpy as np
from numba.core import caching
from numba.core.dispatcher import Dispatcher

_SOURCES = Path(__file__).resolve().parent


def source_hash() -> str:
    """This version of the kernel sources, numba and Python, in 16 hex digits (what a marker
    of work done "once per kernel version" is named by)."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(_SOURCES.rglob("*.py")):
        h.update(path.relative_to(_SOURCES).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels live (for this numba and Python)."""
    env = os.environ.get("ROBOTCTL_KERNEL_CACHE")
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "robotctl_ros" / "kernels"
    version = hashlib.sha256(f"{numba.__version__} {sys.version}".encode()).hexdigest()[:16]
    return base / version


def as_f64(a) -> np.ndarray:
    """A kernel argument: contiguous float64 (no copy where it already is)."""
    return np.ascontiguousarray(a, dtype=float)


@functools.cache
def _content_hash(path: str, mtime_ns: int, size: int) -> str:
    """The file's sha256, read once per version of it (numba asks per function, at each load
    and save)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _file_hash(path: str) -> str:
    st = os.stat(path)
    return _content_hash(path, st.st_mtime_ns, st.st_size)


@functools.cache
def _imported(path: str, digest: str) -> frozenset[str]:
    """The kernel modules' files ``path`` imports (``from robotctl_ros.kernels.x import ...``,
    ``from robotctl_ros.kernels import x``), for this version of it (``digest``)."""
    found = set()
    for node in ast.walk(ast.parse(Path(path).read_bytes())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(__name__):
            parts = node.module.split(".")[2:]
            found |= {_module_file(parts + [a.name]) or _module_file(parts) for a in node.names}
    return frozenset(f for f in found if f is not None)


def _module_file(parts: list[str]) -> str | None:
    path = _SOURCES.joinpath(*parts)
    for candidate in (path.with_suffix(".py"), path / "__init__.py"):
        if candidate.is_file():
            return str(candidate)
    return None


def _module_closure(path: str, into: set[str]) -> None:
    """``path`` and, for a file of this package, the kernel modules it imports, transitively."""
    if path in into:
        return
    into.add(path)
    if Path(path).is_relative_to(_SOURCES):
        for dep in _imported(path, _file_hash(path)):
            _module_closure(dep, into)


def _names(code) -> set[str]:
    """The global names ``code`` and its nested functions refer to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if hasattr(const, "co_names"):
            names |= _names(const)
    return names


def dependencies(py_func, into: set[str] | None = None,
                 seen: set[int] | None = None) -> set[str]:
    """The source files ``py_func``'s compiled code depends on: its file and the kernel modules
    it imports (:func:`_module_closure`), and, for each kernel it calls (a global name bound to
    a compiled function, or a module's attribute), that kernel's dependencies."""
    into = set() if into is None else into
    seen = set() if seen is None else seen
    if id(py_func) in seen:
        return into
    seen.add(id(py_func))
    _module_closure(py_func.__code__.co_filename, into)
    names = _names(py_func.__code__)
    for name in names:
        value = py_func.__globals__.get(name)
        if isinstance(value, types.ModuleType):
            callees = [getattr(value, n, None) for n in names]
        else:
            callees = [value]
        for callee in callees:
            if isinstance(callee, Dispatcher):
                dependencies(callee.py_func, into, seen)
    return into


def source_stamp(py_func) -> str:
    """The content of ``py_func``'s :func:`dependencies`, in one digest: its cache entries'
    stamp (an edit to any of those files makes them stale)."""
    h = hashlib.sha256()
    for path in sorted(dependencies(py_func)):
        # (a file of this package by its place in it: every install of it shares the stamp)
        name = (Path(path).relative_to(_SOURCES).as_posix()
                if Path(path).is_relative_to(_SOURCES) else path)
        h.update(f"{name}\0{_file_hash(path)}\0".encode())
    return h.hexdigest()


class PackageCacheLocator(caching._CacheLocator):
    """numba's cache locator for this package's kernels and their templates' bound copies:
    their entries live in ``CACHE_DIR/<folder in the package>``, stamped by the content of
    what they depend on (:func:`source_stamp`)."""

    def __init__(self, py_func, folder: str):
        self._py_func = py_func
        self._lineno = py_func.__code__.co_firstlineno
        #: a template's bound copy (:mod:`robotctl_ros.kernels.bind`): the digest of what was
        #: bound, so each combination has its own entries beside the template's
        self._binding = getattr(py_func, "__robotctl_binding__", "")
        self._cache_path = str(CACHE_DIR / folder)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        return source_stamp(self._py_func)

    def get_disambiguator(self) -> str:
        return f"{self._lineno}-{self._binding}" if self._binding else str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if path.is_relative_to(_SOURCES):
            folder = Path("kernels", path.parent.relative_to(_SOURCES)).as_posix()
        else:
            return None          # someone else's function: numba's own locators
        self = cls(py_func, folder)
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
