"""Run a scenario with every node in its own process, as ``ros2 run`` starts them (no ``ros2``
CLI or launch system needed): ``robotctl run SCENARIO --mode realtime``.

Each node is its console-script entry point run by this Python with ``--ros-args --params-file``
(the scenario's parameters, overrides included, written to ``params.yaml`` in the run
directory) and the controller's remap. Order: recorder, observer, controller, then the plant,
which waits until the command topic has a publisher and ``joint_states`` its readers
(``wait_for_subscribers``) and exits after ``duration_s``; then the controller and observer get
SIGINT, and the recorder last, so it closes a complete bag. Each process's output is kept in
``logs/<node>.log``; a node that exits non-zero or must be killed is an error naming it.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

from robotctl_ros.bag.handoff import MessageRing
from robotctl_ros.errors import RobotctlError
from robotctl_ros.scenario import CONTROLLER_NODE, PLANT_NODE, Scenario

#: the mode that runs the in-process control loop (its node, its telemetry process, the
#: recorder) instead of one process per node
INPROCESS = "realtime-inprocess"


class ProcessRunError(RobotctlError, RuntimeError):
    """A node process crashed, hung or did not finish in time."""


class RunInterrupted(RobotctlError, RuntimeError):
    """SIGINT or SIGTERM reached the launcher; the nodes were stopped."""


def _interrupt(signum, _frame) -> None:
    raise RunInterrupted(signal.Signals(signum).name)


PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)   # (not loaded after fork)


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the launching process dies (even by SIGKILL);
    the node's handler then shuts it down cleanly (the recorder closes its bag)."""
    _LIBC.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def command(executable: str) -> list[str]:
    """The argv that runs console script ``executable`` of this package with this Python."""
    found = [ep for ep in entry_points(group="console_scripts") if ep.name == executable
             and ep.module.split(".")[0] in ("robotctl_ros", "plant_sim")]
    if not found:
        raise ProcessRunError(f"no console script '{executable}' installed (pip install -e . "
                              f"or a colcon build)")
    ep = found[0]
    return [sys.executable, "-c",
            f"import sys; from {ep.module} import {ep.attr}; sys.exit({ep.attr}())"]


@dataclass
class NodeProcess:
    name: str
    proc: subprocess.Popen
    log: Path

    def stop(self, timeout_s: float = 15.0) -> int:
        """SIGINT, wait; SIGKILL (an error) if it does not exit."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                raise ProcessRunError(f"{self.name} did not exit within {timeout_s} s of "
                                      f"SIGINT; killed (see {self.log})") from None
        return self.proc.returncode


def run_processes(scenario: Scenario, out: Path, duration_s: float | None = None,
                  mode: str = "realtime", record: bool = True,
                  timeout_s: float | None = None,
                  live_port: int | None = None) -> dict[str, int]:
    """Run ``scenario`` for ``duration_s`` with one process per node; the bag (if ``record``)
    goes to ``out/bag``. ``mode``: ``realtime`` (plant and controller over topics, their
    telemetry handed to the recorder through shared-memory rings) or ``realtime-inprocess``
    (the law inside the simulated arm's loop, the ``control_loop`` node, telemetry recorded).
    Returns each node's exit code (all 0, else ProcessRunError)."""
    sim, _ = scenario.plant()
    duration = scenario.samples(duration_s) * sim.period_s
    out.mkdir(parents=True, exist_ok=True)
    params = scenario.write_params_file(out / "params.yaml")
    (out / "logs").mkdir(parents=True, exist_ok=True)
    base = ["--ros-args", "--params-file", str(params.resolve())]
    if mode == INPROCESS or (mode == "realtime" and not sim.telemetry.sim_clock):
        base += ["-p", "use_sim_time:=false"]     # wall-clock stamps, no /clock
    rings = telemetry_rings() if record and mode == "realtime" else {}
    try:
        plan = _plan(scenario, out, params, duration, mode, record, rings, live_port)
        limit = timeout_s if timeout_s is not None else 60.0 + 3.0 * duration
        return _run(plan, base, out, duration, limit)
    finally:
        for ring in rings.values():
            ring.release()


def _plan(scenario: Scenario, out: Path, params: Path, duration: float, mode: str,
          record: bool, rings: dict, live_port: int | None) -> list[tuple[str, list[str]]]:
    """(executable, its extra arguments) of every node, in starting order: the recorder
    first, the node that runs the loop (and ends the run) last."""
    topics = scenario.topics("inprocess" if mode == INPROCESS else mode)
    plan = []
    if record:
        frames = ["-p", f"recorder:scenario:={params.resolve()}"] if rings else []
        plan.append(("recorder", ["-p", f"recorder:output:={(out / 'bag').resolve()}",
                                  "-p", f"recorder:topics:={topics!r}",
                                  "-p", f"recorder:rings:={[r.name for r in rings.values()]!r}",
                                  *frames]))
    if live_port is not None:
        plan.append(("live_view", ["-p", f"live_view:port:={live_port}",
                                   "-p", f"live_view:topics:={topics!r}"]))
    if mode == INPROCESS:
        return plan + [("control_loop", [
            "-p", f"control_loop:scenario:={params.resolve()}",
            "-p", f"control_loop:duration_s:={duration!r}",
            "-p", f"control_loop:wait_for_subscribers:={int(record)}"])]
    observer = scenario.observer() is not None
    # (the controller or the observer reads joint_states or the ground truth; the recorder
    # reads joint_states from the plant's ring, where it has one)
    readers = int(record and not rings) + 1
    if observer:
        plan.append(("flexible_observer", []))
    ring_args = {node: ["-p", f"{node}:{key}:={rings[node].name}"] if node in rings else []
                 for node, key in ((CONTROLLER_NODE, "telemetry_ring"),
                                   (PLANT_NODE, "telemetry.ring"))}
    for node, args in _priorities(scenario).items():
        ring_args[node] += args
    plan.append((scenario.controller().law.kind,
                 scenario.controller_remaps() + ring_args[CONTROLLER_NODE]))
    return plan + [("plant_sim", ["-p", f"plant_sim:mode:={mode}",
                                  "-p", f"plant_sim:duration_s:={duration!r}",
                                  "-p", "plant_sim:autostart:=true",
                                  "-p", f"plant_sim:wait_for_subscribers:={readers}",
                                  "-p", "plant_sim:wait_for_first_command:=true",
                                  *ring_args[PLANT_NODE]])]


def _run(plan: list[tuple[str, list[str]]], base: list[str], out: Path, duration: float,
         limit: float) -> dict[str, int]:
    """Start the plan's nodes, wait for the last to finish (at most ``limit`` s), stop the
    others in reverse order: each one's exit code (all 0, else ProcessRunError)."""
    logs = out / "logs"
    nodes: list[NodeProcess] = []
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for name, extra in plan:
            log = logs / f"{name}.log"
            # own process group: a terminal's Ctrl-C reaches only this process, which stops the
            # nodes in order; parent-death signal: they stop if this process is killed
            proc = subprocess.Popen(command(name) + base + extra, stdout=log.open("w"),
                                    stderr=subprocess.STDOUT, process_group=0,
                                    preexec_fn=_die_with_parent)
            nodes.append(NodeProcess(name, proc, log))
        codes = _wait(nodes, duration, limit)
    except RunInterrupted:
        for node in reversed(nodes):         # the plant first, the recorder last: its bag
            node.stop()                      # closes with what was recorded
        raise RunInterrupted(f"interrupted; the nodes were stopped, the bag "
                             f"{out / 'bag'} holds the run up to the interruption") from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for node in nodes:
            if node.proc.poll() is None:
                node.proc.kill()
                node.proc.wait()
    bad = {name: code for name, code in codes.items() if code != 0}
    if bad:
        said = [f"{n.name}: {line}" for n in nodes if n.name in bad
                for line in _last_error(n.log)]
        raise ProcessRunError(f"node processes failed: {bad} (logs in {logs})"
                              + "".join(f"; {line}" for line in said))
    return codes


def _wait(nodes: list[NodeProcess], duration: float, limit: float) -> dict[str, int]:
    """The last node's end (at most ``limit`` s), then the others stopped in reverse order
    (controller, observer, the recorder last): their exit codes."""
    plant = nodes[-1]
    try:
        plant.proc.wait(limit)
    except subprocess.TimeoutExpired:
        raise ProcessRunError(f"{plant.name} did not finish {duration} s within {limit} s "
                              f"(see {plant.log})") from None
    time.sleep(0.5)                      # the last samples reach the recorder
    codes = {plant.name: plant.proc.returncode}
    for node in reversed(nodes[:-1]):
        codes[node.name] = node.stop()
    return codes


#: the SCHED_FIFO priorities ``--mode realtime`` asks for where a scenario sets none: the plant
#: (the deadline loop) above the controller (a refusal, without the privilege, is logged and
#: not fatal: docs/realtime.md)
PRIORITIES = {PLANT_NODE: 80, CONTROLLER_NODE: 70}


def _priorities(scenario: Scenario) -> dict[str, list[str]]:
    """``-p <node>:realtime.priority:=P`` for the nodes whose scenario sets no priority."""
    sim = scenario.plant()[0]
    set_ = {PLANT_NODE: sim.realtime.priority,
            CONTROLLER_NODE: scenario.controller().params.realtime.priority}
    return {node: ["-p", f"{node}:realtime.priority:={p}"] if not set_[node] else []
            for node, p in PRIORITIES.items()}


def telemetry_rings() -> dict[str, MessageRing]:
    """The shared-memory rings the plant and the controller hand their telemetry to the
    recorder through (:mod:`robotctl_ros.bag.handoff`), made here so that they outlive the
    nodes; unlinked at the run's end."""
    tag = f"robotctl-{os.getpid()}-{time.monotonic_ns() % 10**9}"
    return {node: MessageRing.create(f"{tag}-{node}") for node in (PLANT_NODE, CONTROLLER_NODE)}


def _last_error(log: Path) -> list[str]:
    """The last ``[ERROR]`` line a node logged (what stopped it), without the log prefix."""
    lines = [ln for ln in log.read_text(errors="replace").splitlines() if "[ERROR]" in ln]
    return [lines[-1].split("]: ", 1)[-1]] if lines else []
