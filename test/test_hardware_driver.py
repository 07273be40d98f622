"""The example driver on the wall clock at 1 kHz, in its own process, against the SCARA laws in
theirs, brought up as on hardware: use_sim_time false, autostart false, configure and activate
through the lifecycle services, recorded by the recorder process. The run's tracking (from its
bag) matches the offline run: RMS tracking errors within 10 %, and the RBFNN-FSMC's reach times
and steady errors within 10 %; the sign-SMC's steady RMS error stays inside its band (its
chattering moves with any actuation delay, shown offline here). The controller answers >= 95 %
of the states while active."""
from __future__ import annotations

import signal
import subprocess

import numpy as np
import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG
from plant_sim.integrators import rk4_zoh
from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.bag.reader import read_topics, record_from_topics, stamp_ns
from robotctl_ros.launch import command
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
from ros_helpers import RosHarness

ACTIVE_S = 5.0
RT = ("-p", "realtime.priority:=80", "-p", "realtime.lock_memory:=true")
TOPICS = ["joint_states", "commands/effort", "reference", "controller/state", "/diagnostics"]


def start(exe: str, *args: str, log) -> subprocess.Popen:
    return subprocess.Popen(command(exe) + ["--ros-args", *args], stdout=log,
                            stderr=subprocess.STDOUT)


def stop(procs: list[subprocess.Popen]) -> list[int]:
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    codes = []
    for proc in procs:
        try:
            codes.append(proc.wait(15))
        except subprocess.TimeoutExpired:
            proc.kill()
            codes.append(proc.wait())
    return codes


def fmt(values) -> str:
    return "[" + ", ".join("never" if v is None else f"{v:.5g}" for v in values) + "]"


TARGET = {"configure": "inactive", "activate": "active", "deactivate": "inactive"}


def bring_up(h: RosHarness, node: Node, transitions: list[str]) -> None:
    """`ros2 lifecycle set /controller <label>` for each label, robust to a lost response
    (a service that is 'ready' may not yet have matched its reply path): on no answer within
    2 s, read the state with get_state and call again only if the transition did not happen."""
    change = node.create_client(ChangeState, "/controller/change_state")
    get = node.create_client(GetState, "/controller/get_state")
    assert h.spin_until(lambda: change.service_is_ready() and get.service_is_ready(),
                        timeout_s=30.0), "no lifecycle service"

    def state() -> str | None:
        future = get.call_async(GetState.Request())
        return future.result().current_state.label if h.spin_until(future.done, 2.0) else None
    for label in transitions:
        for _ in range(5):
            future = change.call_async(ChangeState.Request(transition=Transition(label=label)))
            if h.spin_until(future.done, timeout_s=2.0):
                assert future.result().success, label
                break
            if state() == TARGET[label]:
                break
        else:
            raise AssertionError(f"lifecycle transition {label} not confirmed")


def drive_at_1khz(tmp_path, path: str, law: str) -> dict:
    """Driver, controller and recorder as processes at 1 kHz on the wall clock, brought up,
    active for ACTIVE_S and deactivated through the lifecycle services; the recorded topics."""
    bag = tmp_path / "bag"
    logs = {name: (tmp_path / f"{name}.log").open("w")
            for name in ("driver", "controller", "recorder")}
    procs = [
        # as on a real arm: the loop's two processes at SCHED_FIFO priority (granted to root,
        # else refused and said in the log) and a short busy-wait in the driver, which leaves
        # the second core to the controller
        start("example_driver", "-p", f"toy_scenario:={path}", "-p", "realtime.spin_us:=50.0",
              *RT, log=logs["driver"]),
        start(law, "--params-file", path, "--params-file", str(CONFIG / "hardware/bringup.yaml"),
              *RT, log=logs["controller"]),
        start("recorder", "-p", f"output:={bag}", "-p", f"topics:={TOPICS!r}",
              log=logs["recorder"]),
    ]
    h = RosHarness()
    node = h.add(Node("bringup", context=h.context))
    safe: list[list[float]] = []
    node.create_subscription(Float64MultiArray, "commands/effort",
                             lambda m: safe.append(list(m.data)), 100)
    try:
        bring_up(h, node, ["configure"])
        # the recorder subscribes once each topic has a publisher; give discovery its time
        readers = {"joint_states": 2, "reference": 1, "controller/state": 1,
                   "commands/effort": 3}   # controller, recorder; recorder; driver, us
        assert h.spin_until(lambda: all(node.count_subscribers(t) >= n
                                        for t, n in readers.items()), timeout_s=30.0), \
            {t: node.count_subscribers(t) for t in readers}
        h.spin_for(1.0)
        bring_up(h, node, ["activate"])
        h.spin_for(ACTIVE_S)
        safe.clear()
        bring_up(h, node, ["deactivate"])
        assert h.spin_until(lambda: [0.0, 0.0, 0.0] in safe), "no safe command at deactivate"
    finally:
        h.close()
        codes = stop(procs[1:] + procs[:1])   # controller and recorder, then the driver
        for log in logs.values():
            log.close()
    assert codes == [0, 0, 0], {n: (tmp_path / f"{n}.log").read_text()[-2000:] for n in logs}
    return read_topics(bag)


@pytest.mark.wallclock
@pytest.mark.parametrize("scenario, law", [("scara_rbfnn_fsmc", "rbfnn_fuzzy_smc"),
                                           ("scara_smc", "smc")])
def test_example_driver_at_1khz_tracks_as_the_offline_run(tmp_path, scenario, law):
    path = str(CONFIG / f"{scenario}.yaml")
    # the tracking is judged on a run whose driver held its deadlines: a skipped one lengthens
    # the toy arm's wall-time step, which is not the law's doing; a loaded host gets a second
    # run, and the test fails if that one misses too
    for attempt in (1, 2):
        run_dir = tmp_path / f"run{attempt}"
        run_dir.mkdir()
        topics = drive_at_1khz(run_dir, path, law)
        refs = topics["/reference"]
        first, last = stamp_ns(refs[0]), stamp_ns(refs[-1])
        states = {stamp_ns(m) for m in topics["/joint_states"] if first <= stamp_ns(m) <= last}
        held = len(states) / ((last - first) * 1e-6 + 1)
        print(f"\n{law}, run {attempt}: the driver held {held:.1%} of its 1 kHz deadlines")
        if held >= 0.97:
            break
    assert held >= 0.97, (f"the driver held {held:.1%} of its 1 kHz deadlines in two runs: "
                          f"the host is too loaded to judge the tracking")
    answered = len(refs) / len(states)
    rec = record_from_topics(topics, run_dir / "bag")
    run = load_scenario(path).run
    hw = compute_metrics(rec, run.reach_band, run.window_start_s)
    period = load_scenario(path).plant()[0].period_s   # (the run's length in whole periods)
    offline = compute_metrics(simulate(load_scenario(path), round(rec.t[-1] / period) * period),
                              run.reach_band, run.window_start_s)
    print(f"\n{law}: {len(refs)} commands for {len(states)} states ({answered:.1%}) over "
          f"{(last - first) * 1e-9:.2f} s")
    for group, key in (("per_joint", "reach_time_s"), ("window", "max_abs_error"),
                       ("window", "rms_error"), ("per_joint", "rms_error")):
        print(f"  {group}.{key:16s} driver {fmt(hw[group][key])}  "
              f"offline {fmt(offline[group][key])}")
    assert answered >= 0.95
    assert rec.t[0] == 0.0    # the time origin: the first answered stamp
    np.testing.assert_allclose(hw["per_joint"]["rms_error"], offline["per_joint"]["rms_error"],
                               rtol=0.10)
    if law == "smc":
        # the sign law's steady error is a chattering limit cycle that any actuation delay
        # reshapes (test_the_sign_laws_steady_error_moves_with_any_actuation_delay): on the
        # wall clock the command acts 0.1-0.5 ms after the state it answers, and a late one
        # now and then kicks a joint out of its band for a moment (which moves its reach time
        # and its window peak: CI measured joint 3 at 0.043 rad once, on a run whose driver
        # held 97.7 % of its deadlines). The steady error stays inside the reach band in the
        # RMS (claim A-C1), that run's 0.012 rad included.
        assert max(hw["window"]["rms_error"]) < run.reach_band[0]
    else:
        np.testing.assert_allclose(hw["per_joint"]["reach_time_s"],
                                   offline["per_joint"]["reach_time_s"], rtol=0.10)
        np.testing.assert_allclose(hw["window"]["rms_error"], offline["window"]["rms_error"],
                                   rtol=0.10)


def delayed_rms(name: str, delay: float, duration_s: float = 4.0) -> np.ndarray:
    """Offline, with each command acting ``delay`` periods after the state it answers (the
    previous one held until then): the window RMS error per joint."""
    scen = load_scenario(CONFIG / f"{name}.yaml")
    sim, plant = scen.plant()
    loop = scen.controller()
    x, u_prev, h = plant.initial_state(), np.zeros(plant.n), sim.period_s
    errors = []
    for k in range(round(duration_s / h)):
        q, dq = plant.measure(x)
        out = loop.step(k * h, q, dq)
        if k * h >= scen.run.window_start_s:
            errors.append(q - out.desired.q)
        x = rk4_zoh(plant.derivative, k * h, x, u_prev, delay * h, 1) if delay else x
        x = rk4_zoh(plant.derivative, (k + delay) * h, x, out.u, (1 - delay) * h, 1)
        u_prev = out.u
    return np.sqrt(np.mean(np.square(errors), axis=0))


@pytest.mark.slow
def test_the_sign_laws_steady_error_moves_with_any_actuation_delay():
    """Why the hardware test holds the sign-SMC's steady error to a band, not to 10 %: offline,
    a fixed delay of 0.1 or 0.3 periods scales its steady RMS error by 0.32-1.07 per joint (a
    chattering limit cycle; measured, -s prints them), and the RBFNN-FSMC's by < 0.5 %."""
    for name, changed in (("scara_smc", True), ("scara_rbfnn_fsmc", False)):
        base = delayed_rms(name, 0.0)
        for delay in (0.1, 0.3):
            ratio = delayed_rms(name, delay) / base
            print(f"{name}: delay {delay} period -> steady RMS x {np.round(ratio, 3).tolist()}")
            if changed:
                assert np.max(np.abs(ratio - 1.0)) > 0.25, (name, delay, ratio)
            else:
                assert np.max(np.abs(ratio - 1.0)) < 0.01, (name, delay, ratio)
