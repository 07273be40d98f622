"""Deadline-driven timing for realtime loops (pure: a monotonic clock in, lateness out).

A :class:`DeadlineLoop` keeps absolute deadlines t_k = t_0 + k·T on CLOCK_MONOTONIC, so there is
no drift from relative sleeps: a late tick does not delay the next deadline. Waiting sleeps (or
services I/O) until ``spin_ns`` before the deadline, then busy-waits on the clock, because a
sleeping thread wakes up late: on this 2-core VM ``time.sleep`` overshoots by
more than 200 µs in ~1.5 % of the calls (``bench_executors.py``). A tick whose deadline is
more than half a period past is a **deadline miss** (its command cannot arrive before the next
one; counted by :class:`robotctl_ros.loopstats.LoopStats` from the lateness); deadlines already
wholly past are **skipped** and counted, never caught up in a burst.

:func:`setup_realtime` asks the OS for SCHED_FIFO and locked memory and reports what it got.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from robotctl_ros.params import ParameterError, spec

MCL_CURRENT, MCL_FUTURE = 1, 2


@dataclass(frozen=True)
class RealtimeParams:
    priority: int = spec(0, "SCHED_FIFO priority requested at start (1-99; 0: normal "
                         "scheduling); refused requests are reported, not fatal", low=0, high=99)
    lock_memory: bool = spec(False, "mlockall(MCL_CURRENT | MCL_FUTURE) at start (no page faults "
                             "in the loop); a refusal is reported")
    spin_us: float = spec(500.0, "plant: busy-wait this long before each deadline instead of "
                          "sleeping or servicing I/O, at most half the period (0: sleep "
                          "until it)", unit="µs", low=0.0,
                          high=100000.0)
    max_consecutive_misses: int = spec(20, "overload: stop (safe command, run failed) after "
                                       "more than this many ticks in a row each more than "
                                       "half a period late; 0: never", low=0)
    max_miss_share: float = spec(0.05, "overload: stop when more than this share of the "
                                 "deadlines of the last miss_window ticks were missed (late "
                                 "ticks and skipped deadlines); 1: never", low=0.0, high=1.0)
    miss_window: int = spec(10000, "ticks the miss share is taken over (once that many have "
                            "run)", low=1, high=10_000_000)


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


class Settling:
    """Whether a condition has held for ``seconds`` without a break (monotonic clock): the
    readers of a loop's first sample matched long enough for their side of discovery."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self._since: float | None = None

    def update(self, holds: bool) -> bool:
        if not holds:
            self._since = None
            return False
        if self._since is None:
            self._since = time.monotonic()
        return time.monotonic() - self._since >= self.seconds


class DeadlineLoop:
    """Absolute deadlines every ``period_ns``; the first deadline is the first wait or tick."""

    def __init__(self, period_ns: int, spin_ns: int = 200_000,
                 clock: Callable[[], int] = time.monotonic_ns):
        """``spin_ns``: the busy-wait before each deadline, at most half the period (a longer
        one would leave no time to service I/O: a 10 kHz plant would never read a command)."""
        self.period_ns, self.clock = period_ns, clock
        self.spin_ns = min(spin_ns, period_ns // 2)
        self.next_ns: int | None = None
        self.skipped = 0

    def wait(self, service: Callable[[float], None] = time.sleep,
             settled: Callable[[], bool] = lambda: False) -> int:
        """Block until the next deadline, calling ``service(timeout_s)`` (sleep, or an
        executor's spin_once) while more than ``spin_ns`` remains and not ``settled()`` (the
        plant: this period's command has arrived), then sleeping (the core free for the other
        processes) until ``spin_ns`` before it, then busy-waiting; returns the lateness [ns].
        Stopping the service once settled keeps the executor's wake-up latency (an rclpy
        spin_once overshoots its timeout by hundreds of µs now and then) out of the deadline;
        a sleep overshoots by tens of µs, within the busy-wait."""
        clock = self.clock
        if self.next_ns is None:
            self.next_ns = clock()
        while True:
            remaining = self.next_ns - clock()
            if remaining <= self.spin_ns:
                break
            if settled():
                time.sleep((remaining - self.spin_ns) * 1e-9)
                break
            service((remaining - self.spin_ns) * 1e-9)
        # the last spin_ns: busy-wait on the clock alone (an rclpy spin_once(0) poll costs
        # ~90 µs here, too coarse; I/O arriving now is serviced right after the tick)
        while clock() < self.next_ns:
            pass
        return self.tick()

    def restart(self) -> None:
        """Anchor the deadlines anew: the next wait or tick is the next first deadline (after
        a loop's warm-up; skipped deadlines stay counted)."""
        self.next_ns = None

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


class OverloadGuard:
    """Sustained deadline misses of one loop (pure: lateness in, a verdict out)."""

    def __init__(self, loop: str, period_ns: int, p: RealtimeParams):
        self.loop, self.period_ns, self.p = loop, period_ns, p
        self.consecutive = 0
        self._missed = [0] * p.miss_window     # per tick: deadlines missed, of those seen
        self._seen = [0] * p.miss_window
        self._i = self._ticks = 0
        self.window_missed = self.window_seen = 0
        self.tripped = ""

    def update(self, lateness_ns: int) -> str:
        """Account one tick ``lateness_ns`` behind its deadline (each whole period of it is a
        skipped deadline); returns why the loop must stop, else ""."""
        late = lateness_ns > self.period_ns // 2
        skipped = lateness_ns // self.period_ns if lateness_ns >= self.period_ns else 0
        missed = skipped + (lateness_ns - skipped * self.period_ns > self.period_ns // 2)
        self.consecutive = self.consecutive + 1 if late else 0
        i = self._i
        self.window_missed += missed - self._missed[i]
        self.window_seen += 1 + skipped - self._seen[i]
        self._missed[i], self._seen[i] = missed, 1 + skipped
        self._i = (i + 1) % self.p.miss_window
        self._ticks += 1
        if self.tripped:
            return self.tripped
        p, ms = self.p, self.period_ns * 1e-6
        if p.max_consecutive_misses and self.consecutive > p.max_consecutive_misses:
            self.tripped = (f"{self.loop}: {self.consecutive} ticks in a row more than half a "
                            f"period late (> realtime.max_consecutive_misses = "
                            f"{p.max_consecutive_misses}; period {ms:g} ms, this tick "
                            f"{lateness_ns * 1e-6:.3f} ms late)")
        elif (self._ticks >= p.miss_window
              and self.window_missed > p.max_miss_share * self.window_seen):
            self.tripped = (f"{self.loop}: {self.window_missed} of the last "
                            f"{self.window_seen} deadlines missed "
                            f"({self.window_missed / self.window_seen:.1%} > "
                            f"realtime.max_miss_share = {p.max_miss_share:g}; period {ms:g} ms)")
        return self.tripped


def split_cpus(cpu: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(the loop's CPUs, the rest of this process's for its helpers), both empty for
    ``cpu`` = -1; a ParameterError on ``cpu`` where it is not one of them or none is left."""
    if cpu < 0:
        return (), ()
    available = sorted(os.sched_getaffinity(0))
    if cpu not in available or len(available) < 2:
        raise ParameterError("cpu", f"{cpu} is not one of this process's CPUs {available} "
                             f"(or there is no other for the telemetry); -1: no pinning")
    return (cpu,), tuple(c for c in available if c != cpu)
