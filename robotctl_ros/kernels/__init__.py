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
cache (numba alone checks only the timestamp of the file that holds a function, not of the
kernels it calls), and an editable install, a wheel or a colcon install (whose ``site-packages``
may not be writable) all cache in the same user directory.
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

import numba
import numpy as np

_SOURCES = Path(__file__).resolve().parent


def _source_hash() -> str:
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(_SOURCES.rglob("*.py")):
        h.update(path.relative_to(_SOURCES).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where compiled kernels and the generated closed loops of this version live."""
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


CACHE_DIR = cache_dir()
# numba picks a function's cache location when it is decorated: set before any kernel module
# is imported (these are all imported through this package)
numba.config.CACHE_DIR = str(CACHE_DIR)
