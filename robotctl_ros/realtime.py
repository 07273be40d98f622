"""Deadline-driven timing for realtime loops (pure: a monotonic clock in, lateness out).

A :class:`DeadlineLoop` keeps absolute deadlines t_k = t_0 + k·T on CLOCK_MONOTONIC, so there is
no drift from relative sleeps: a late tick does not delay the next deadline. Waiting sleeps (or
services I/O) until ``spin_ns`` before the deadline, then busy-waits to it, because a sleeping
thread wakes up tens to hundreds of µs late. A tick whose deadline is more than half a period
past is a **deadline miss** (its command cannot arrive before the next one; counted by
:class:`robotctl_ros.loopstats.LoopStats` from the lateness); deadlines already wholly past are
**skipped** and counted, never caught up in a burst.

:func:`setup_realtime` asks the OS for SCHED_FIFO and locked memory and reports what it got.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from robotctl_ros.params import spec

MCL_CURRENT, MCL_FUTURE = 1, 2


@dataclass(frozen=True)
class RealtimeParams:
    priority: int = spec(0, "SCHED_FIFO priority requested at start (1-99; 0: normal "
                         "scheduling); refused requests are reported, not fatal", low=0, high=99)
    lock_memory: bool = spec(False, "mlockall(MCL_CURRENT | MCL_FUTURE) at start (no page faults "
                             "in the loop); a refusal is reported")
    spin_us: float = spec(200.0, "plant: busy-wait this long before each deadline instead of "
                          "sleeping (0: sleep only)", unit="µs", low=0.0, high=100000.0)


def setup_realtime(p: RealtimeParams) -> list[str]:
    """Apply ``p`` to the calling process; one line per request saying what happened."""
    said = []
    if p.priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(p.priority))
            said.append(f"SCHED_FIFO priority {p.priority}: granted")
        except (PermissionError, OSError) as err:
            said.append(f"SCHED_FIFO priority {p.priority}: refused ({err.strerror or err}); "
                        f"running with normal scheduling (needs CAP_SYS_NICE or an rtprio limit)")
    if p.lock_memory:
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
            said.append("mlockall: memory locked")
        else:
            err = ctypes.get_errno()
            said.append(f"mlockall: refused ({os.strerror(err)}); memory not locked (needs "
                        f"CAP_IPC_LOCK or a memlock limit)")
    return said


class DeadlineLoop:
    """Absolute deadlines every ``period_ns``; the first deadline is the first wait or tick."""

    def __init__(self, period_ns: int, spin_ns: int = 200_000,
                 clock: Callable[[], int] = time.monotonic_ns):
        self.period_ns, self.spin_ns, self.clock = period_ns, spin_ns, clock
        self.next_ns: int | None = None
        self.skipped = 0

    def wait(self, service: Callable[[float], None] = time.sleep) -> int:
        """Block until the next deadline, calling ``service(timeout_s)`` (sleep, or an
        executor's spin_once) while more than ``spin_ns`` remains; returns the lateness [ns]."""
        clock = self.clock
        if self.next_ns is None:
            self.next_ns = clock()
        while True:
            remaining = self.next_ns - clock()
            if remaining <= self.spin_ns:
                break
            service((remaining - self.spin_ns) * 1e-9)
        while clock() < self.next_ns:
            pass
        return self.tick()

    def tick(self) -> int:
        """Account a tick happening now (a timer-driven loop calls this on each wake-up);
        returns its lateness [ns] and moves to the next deadline still ahead."""
        now = self.clock()
        if self.next_ns is None:
            self.next_ns = now
        late = now - self.next_ns
        passed = late // self.period_ns if late >= self.period_ns else 0
        self.skipped += passed
        self.next_ns += (passed + 1) * self.period_ns
        return late
