"""What compiles, said as it compiles: a listener on numba's compile events
(``numba.core.event``) that names each function compiled at the top level (not the kernels it
compiles on the way), with what a template's copy was bound to, and how long it took."""
from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator

from numba.core import event

from robotctl_ros.kernels.bind import BINDING, BOUND_TO, short_name


def describe(dispatcher) -> str:
    """A compiled function in words: ``loop.run (law_step=sliding.smc_step, ...)`` for a
    template's bound copy, ``sliding.smc_step`` for a kernel."""
    name = short_name(dispatcher)
    tag = getattr(dispatcher.py_func, BINDING, "")
    return f"{name} ({BOUND_TO.get(tag, tag)})" if tag else name


class _Listener(event.Listener):
    """Says the top-level compiles: their start, and their end with the seconds taken and the
    number of kernels compiled inside them."""

    def __init__(self, say: Callable[[str], None]):
        self.say = say
        self.depth = 0
        self.inner = 0
        self.t0 = 0.0

    def on_start(self, ev) -> None:
        self.depth += 1
        if self.depth == 1:
            self.t0, self.inner = time.perf_counter(), 0
            self.say(f"compiling {describe(ev.data['dispatcher'])} ...")
        else:
            self.inner += 1

    def on_end(self, ev) -> None:
        self.depth -= 1
        if self.depth == 0:
            inner = f", with {self.inner} kernels it calls" if self.inner else ""
            self.say(f"  compiled in {time.perf_counter() - self.t0:.1f} s{inner}")


@contextlib.contextmanager
def saying(say: Callable[[str], None]) -> Iterator[None]:
    """Inside the block, every top-level compile is said through ``say``."""
    listener = _Listener(say)
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
