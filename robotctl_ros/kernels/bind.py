"""Templates bound by name: a real function of a kernels module, compiled once per combination.

numba caches a compiled function that calls another by a global name, not one that receives
it as an argument. Where one piece of compiled code must work with any plant, law or reference
(the integrator, the closed loop, the nodes' per-sample steps), it is written once as a plain
function (a *template*, :func:`template`) that calls the varying kernels by the names of
*slots* (:func:`slot`: placeholders in its module, so ruff and a reader see them defined).
:func:`bind` copies a family of templates with those names bound to one combination's kernels
and compiles the copies (``njit(cache=True)``); numba caches each under the template's file and
a digest of what was bound (:class:`robotctl_ros.kernels.PackageCacheLocator`), so a
combination compiles once per machine. Where a bound kernel is a plain Python callable (a
user's law without a kernel, an engine's adapter) the family stays interpreted: the same
function, the same order of operations, run by Python.
"""
from __future__ import annotations

import contextlib
import hashlib
import threading
import types
from collections.abc import Callable, Iterable, Iterator, Mapping

import numpy as np
from numba import njit
from numba.core.registry import CPUDispatcher

#: the attribute a template carries: its njit options
OPTIONS = "__robotctl_njit__"
#: the attribute a bound copy carries: the digest of what was bound (the cache's key)
BINDING = "__robotctl_binding__"


def template(**options) -> Callable:
    """Mark a function as a template; ``options`` are its njit options besides
    ``cache=True`` (``nogil``, ``parallel``, ``inline``)."""
    def mark(fn):
        setattr(fn, OPTIONS, options)
        return fn
    return mark


def slot(name: str, signature: str) -> Callable:
    """A placeholder for the kernel a template calls as ``name``: raises if called unbound."""
    def unbound(*_args):
        raise NotImplementedError(f"'{name}{signature}' is a slot of a kernel template: call "
                                  f"the template's bound copy (robotctl_ros.kernels.bind)")
    unbound.__name__ = name
    unbound.__doc__ = f"slot {name}{signature}"
    return unbound


def identity(value) -> str:
    """What a bound value is, for the digest: a kernel by its module, name and own binding;
    a number or a string by its value."""
    fn = getattr(value, "py_func", value)
    if callable(fn):
        name = getattr(fn, "__qualname__", type(fn).__qualname__)
        return f"{fn.__module__}.{name}:{getattr(fn, BINDING, '')}"
    return repr(value)


def digest(kernels: Mapping[str, object]) -> str:
    """What a family was bound with, in 16 hex digits (its copies' cache key)."""
    text = ";".join(f"{name}={identity(v)}" for name, v in sorted(kernels.items()))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def compiled(value) -> bool:
    """Whether a bound value can be called from compiled code (a kernel, or a constant)."""
    return isinstance(value, CPUDispatcher | int | float | str) or value is None


def bind(templates: Iterable[Callable], kernels: Mapping[str, object],
         interpreted: bool | None = None) -> types.SimpleNamespace:
    """The templates with the slot names in ``kernels`` bound, each also seeing the others by
    name (a template calls another of the family): a namespace of their bound copies, by
    name. Compiled unless a bound value is a plain Python callable (or ``interpreted``)."""
    family = list(templates)
    if interpreted is None:
        interpreted = getattr(_MODE, "interpreted", False) or not all(
            compiled(v) for v in kernels.values())
    tag = digest(kernels)
    if tag not in BOUND_TO:
        BOUND_TO[tag] = ", ".join(f"{name}={short_name(v)}" for name, v in sorted(kernels.items())
                                  if callable(v))
    key = (tuple(id(fn) for fn in family), tag, interpreted)
    if not interpreted and key in _BOUND:      # (loaded once per process: a dispatcher
        return _BOUND[key]                     # loads its cached code at its first call)
    names = {fn.__name__ for fn in family}
    bound: dict[str, Callable] = {}
    pending = list(family)
    while pending:                    # callees first: a template's globals hold them bound
        ready = [fn for fn in pending
                 if not (set(fn.__code__.co_names) & names) - set(bound) - {fn.__name__}]
        if not ready:
            raise TypeError(f"templates {[f.__name__ for f in pending]} call each other in "
                            f"a cycle")
        for fn in ready:
            bound[fn.__name__] = _copy(fn, {**kernels, **bound}, tag, interpreted)
            pending.remove(fn)
    space = types.SimpleNamespace(**bound)
    if not interpreted:
        _BOUND[key] = space
    return space


#: what each binding digest bound, in words (``law_step=sliding.smc_step, ...``): how a
#: compiling family is named to a user (:mod:`robotctl_ros.kernels.compiling`)
BOUND_TO: dict[str, str] = {}


def short_name(value) -> str:
    """A kernel (or a bound copy, or a Python callable) as ``module.function``:
    ``sliding.smc_step``, ``loop.run``."""
    fn = getattr(value, "py_func", value)
    module = getattr(fn, "__module__", "") or ""
    name = getattr(fn, "__qualname__", type(fn).__qualname__).partition("__")[0]
    return f"{module.rpartition('.')[2]}.{name}"


#: this thread's default for the families bound in it (:func:`interpreting`)
_MODE = threading.local()


@contextlib.contextmanager
def interpreting() -> Iterator[None]:
    """The families bound in this thread inside the block run interpreted: the templates run
    by Python, calling the compiled kernels bound into them (what a run does while its
    families' compiled copies are not in the cache yet: the kernels compile in a fraction of
    the time the families take)."""
    before = getattr(_MODE, "interpreted", False)
    _MODE.interpreted = True
    try:
        yield
    finally:
        _MODE.interpreted = before


#: the compiled families bound in this process, by templates and digest
_BOUND: dict[tuple, types.SimpleNamespace] = {}


def _copy(fn: Callable, names: Mapping[str, object], tag: str, interpreted: bool) -> Callable:
    """``fn`` with ``names`` in its globals, compiled (cached under ``tag``) or not."""
    copy = types.FunctionType(fn.__code__, {**fn.__globals__, **names}, fn.__name__,
                              fn.__defaults__, fn.__closure__)
    # (its own qualified name: the compiled symbols are named by it, and two bindings of one
    # template loaded from the cache into one process must not resolve to each other's code)
    copy.__qualname__ = f"{fn.__qualname__}__{tag}"
    copy.__module__, copy.__doc__ = fn.__module__, fn.__doc__
    setattr(copy, BINDING, tag)
    if interpreted:
        return copy
    return njit(cache=True, **getattr(fn, OPTIONS, {}))(copy)


def entry(fn: Callable, *args) -> Callable:
    """``fn``'s compiled entry point for these arguments' types (compiled or loaded now), or
    ``fn`` itself where it is interpreted. A per-sample caller calls it instead of the
    dispatcher: numba types a tuple argument in Python on every dispatcher call (40 µs for
    the nodes' steps, against 5 µs for the whole step), the entry point unboxes it in C; its
    arguments must keep these types (dtypes, layouts, read-only flags)."""
    if not isinstance(fn, CPUDispatcher):
        return fn
    key = _signature(args)
    known = getattr(fn, ENTRIES, None)
    if known is None:
        known = {}
        setattr(fn, ENTRIES, known)
    if key is not None and key in known:
        return known[key]
    types_ = tuple(fn.typeof_pyval(a) for a in args)
    if types_ not in fn.overloads:
        fn.compile(types_)
    point = fn.overloads[types_].entry_point
    if key is not None:
        known[key] = point
    return point


def load(fn: Callable, *args) -> bool:
    """Whether ``fn`` has its compiled code for these arguments' types now: compiled in this
    process, or found in the kernel cache and loaded (never compiled here); True where ``fn``
    is interpreted."""
    if not isinstance(fn, CPUDispatcher):
        return True
    types_ = tuple(fn.typeof_pyval(a) for a in args)
    if types_ in fn.overloads:
        return True
    # (what the dispatcher's compile() does first; numba has no public "load only")
    result = fn._cache.load_overload(types_, fn.targetctx)
    if result is None:
        return False
    fn.add_overload(result)
    return True


#: the dispatcher's attribute holding its entry points by argument signature
#: (:func:`_signature`): numba's typing of nested tuples costs milliseconds per call, and each
#: new step of the same structure (a sweep's every variant) would pay it again
ENTRIES = "_robotctl_entries"


def _signature(value):
    """What numba's type of ``value`` depends on, cheaply (arrays: dtype, ndim, layout,
    flags; tuples: their entries'; scalars: their class), or None where it cannot say (then
    numba types it)."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        layout = "C" if flags.c_contiguous else "F" if flags.f_contiguous else "A"
        return ("a", value.dtype.str, value.ndim, layout, flags.writeable, flags.aligned)
    if isinstance(value, tuple):
        parts = tuple(_signature(v) for v in value)
        return None if None in parts else ("t", parts)
    if isinstance(value, (bool, int, float, np.generic)):
        return ("s", type(value))
    return None
