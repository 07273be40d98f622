"""Foundation benchmark: µs per control step, offline real-time factor, lockstep ROS rate.

    python benchmarks/bench_foundation.py [--seconds 10]

All figures come from one run on one machine, so compare them as ratios:
- plant: µs per Simulator.advance (one 1 ms sample, RK4 with the scenario's substeps);
- law: µs per ControlLoop.step (reference + law) on the states of a recorded run;
- offline: real-time factor of `simulate` (plant + law + arrays) at 1 kHz, and with the bag;
- lockstep: ROS samples/s of `run_lockstep` after discovery, and its ratio to a raw rclpy
  ping-pong (JointState out, Float64MultiArray back, same executor, same process) and to a
  raw rclpy replica that exchanges the lockstep run's full message set per sample;
- executors: ping-pong round trips/s with SingleThreadedExecutor and EventsExecutor.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from common import REPO, per_call_us  # (puts the repo on sys.path, isolates DDS)

from plant_sim.simulator import Simulator
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario

SCENARIOS = ("scara_rbfnn_fsmc", "scara_smc", "planar_ismc_perturbed", "planar_afismc_perturbed")


def bench_core(seconds: float) -> dict[str, float]:
    out = {}
    for name in SCENARIOS:
        scen = load_scenario(REPO / "config" / f"{name}.yaml")
        rec = simulate(scen, seconds)
        loop = scen.controller()
        out[f"law {loop.law.kind} [us/step]"] = per_call_us(
            loop.step, list(zip(rec.t, rec.q, rec.dq, strict=True)))
        if name == SCENARIOS[0]:
            sim_params, plant = scen.plant()
            sim = Simulator(plant, sim_params)
            out["plant scara advance [us/step]"] = per_call_us(sim.advance, [(u,) for u in rec.u])
        t0 = time.perf_counter()
        simulate(scen, seconds)
        out[f"offline RTF {name} [x real time]"] = seconds / (time.perf_counter() - t0)
        with tempfile.TemporaryDirectory() as tmp:
            bag = BagWriter(Path(tmp) / "bag")
            t0 = time.perf_counter()
            simulate(scen, seconds, bag=bag)
            bag.close()
            out[f"offline RTF {name}, writing the bag [x real time]"] = \
                seconds / (time.perf_counter() - t0)
    return out


def ping_pong(executor_factory, n: int) -> float:
    """Round trips/s of JointState -> Float64MultiArray between two nodes in one process."""
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    a = rclpy.create_node("ping", context=ctx)
    b = rclpy.create_node("pong", context=ctx)
    pa = a.create_publisher(JointState, "bench/state", 100)
    pb = b.create_publisher(Float64MultiArray, "bench/command", 100)
    count = [0]
    state = JointState(name=["joint1", "joint2", "joint3"], position=[0.0] * 3,
                       velocity=[0.0] * 3, effort=[0.0] * 3)

    def on_state(msg):
        pb.publish(Float64MultiArray(data=list(msg.position)))

    def on_command(_):
        count[0] += 1
        if count[0] < n:
            pa.publish(state)

    b.create_subscription(JointState, "bench/state", on_state, 100)
    a.create_subscription(Float64MultiArray, "bench/command", on_command, 100)
    ex = executor_factory(ctx)
    ex.add_node(a)
    ex.add_node(b)
    deadline = time.monotonic() + 20
    while (pa.get_subscription_count() == 0 or pb.get_subscription_count() == 0) and \
            time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.01)
    t0 = time.perf_counter()
    pa.publish(state)
    while count[0] < n and time.monotonic() < deadline + 60:
        ex.spin_once(timeout_sec=0.1)
    rate = count[0] / (time.perf_counter() - t0)
    ex.shutdown()
    a.destroy_node()
    b.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return rate


def lockstep_replica(executor_factory, n: int) -> float:
    """Samples/s of raw rclpy nodes exchanging exactly the lockstep run's messages per sample
    (plant: /clock, ground truth, wrench, joint_states; controller: /clock and joint_states in,
    command, reference and 13 labelled signals out; a recorder taking four of them), with no
    model, law, validation or conversion: the messaging floor of a lockstep sample."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    plant, ctrl, probe = (rclpy.create_node(f"replica_{x}", context=ctx)
                          for x in ("plant", "ctrl", "probe"))
    names = ["joint1", "joint2", "joint3"]
    js = JointState(name=names, position=[0.0] * 3, velocity=[0.0] * 3, effort=[0.0] * 3)
    sig = JointState(name=[f"s{i}" for i in range(13)], position=[0.0] * 13)
    p_clock = plant.create_publisher(Clock, "rb/clock", 100)
    p_truth = plant.create_publisher(JointState, "rb/truth", 100)
    p_wrench = plant.create_publisher(WrenchStamped, "rb/wrench", 100)
    p_state = plant.create_publisher(JointState, "rb/joint_states", 100)
    c_cmd = ctrl.create_publisher(Float64MultiArray, "rb/command", 100)
    c_ref = ctrl.create_publisher(JointState, "rb/reference", 100)
    c_sig = ctrl.create_publisher(JointState, "rb/signals", 100)
    count = [0]

    def publish_sample():
        p_clock.publish(Clock())
        p_truth.publish(js)
        p_wrench.publish(WrenchStamped())
        p_state.publish(js)

    def on_state(msg):
        c_cmd.publish(Float64MultiArray(data=list(msg.position)))
        c_ref.publish(js)
        c_sig.publish(sig)

    def on_command(_):
        count[0] += 1
        if count[0] < n:
            publish_sample()

    ctrl.create_subscription(Clock, "rb/clock", lambda m: None, 100)
    ctrl.create_subscription(JointState, "rb/joint_states", on_state, 100)
    plant.create_subscription(Float64MultiArray, "rb/command", on_command, 100)
    for topic, typ in (("rb/joint_states", JointState), ("rb/command", Float64MultiArray),
                       ("rb/reference", JointState), ("rb/signals", JointState)):
        probe.create_subscription(typ, topic, lambda m: None, 100)
    ex = executor_factory(ctx)
    for node in (plant, ctrl, probe):
        ex.add_node(node)
    deadline = time.monotonic() + 20
    while (p_state.get_subscription_count() < 2 or c_cmd.get_subscription_count() < 2) and \
            time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.01)
    t0 = time.perf_counter()
    publish_sample()
    while count[0] < n and time.monotonic() < deadline + 60:
        ex.spin_once(timeout_sec=0.1)
    rate = count[0] / (time.perf_counter() - t0)
    ex.shutdown()
    for node in (plant, ctrl, probe):
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return rate


def lockstep_rate(stem: str, seconds: float) -> float:
    """Samples/s of ``robotctl run``'s lockstep loop for config/<stem>.yaml, recorded, between
    its first and last progress marks (discovery and the bag's close left out)."""
    from robotctl_ros.nodes.inprocess import run_lockstep
    marks: list[tuple[float, int]] = []
    scen = load_scenario(REPO / "config" / f"{stem}.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        run_lockstep(scen, Path(tmp) / "bag", seconds,
                     progress=lambda k, n: marks.append((time.perf_counter(), k)))
    (t_a, k_a), (t_b, k_b) = marks[0], marks[-1]
    return (k_b - k_a) / (t_b - t_a)


def bench_ros(seconds: float) -> dict[str, float]:
    from rclpy.executors import SingleThreadedExecutor

    from robotctl_ros.nodes.spin import make_executor

    out = {}
    lockstep = lockstep_rate("scara_rbfnn_fsmc", seconds)
    puma = lockstep_rate("puma_fs_impedance", seconds / 10)
    n = max(2000, int(seconds * 1000))
    raw = ping_pong(make_executor, n)
    out["lockstep ROS [samples/s]"] = lockstep
    out["raw rclpy ping-pong, EventsExecutor [round trips/s]"] = raw
    out["lockstep / ping-pong [ratio]"] = lockstep / raw
    out["lockstep ROS, PUMA FS impedance at 10 kHz [samples/s]"] = puma
    out["PUMA lockstep / ping-pong [ratio]"] = puma / raw
    replica = lockstep_replica(make_executor, n)
    out["raw rclpy replica of the lockstep messages [samples/s]"] = replica
    out["lockstep / replica [ratio]"] = lockstep / replica
    out["raw rclpy ping-pong, SingleThreadedExecutor [round trips/s]"] = ping_pong(
        lambda ctx: SingleThreadedExecutor(context=ctx), n // 4)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    parser.add_argument("--no-ros", action="store_true", help="skip the ROS measurements")
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"{os.cpu_count()} CPUs, load average {load[0]:.2f} / {load[1]:.2f} at the start, "
          f"{time.strftime('%Y-%m-%d %H:%M')}")
    results = bench_core(args.seconds)
    if not args.no_ros:
        results.update(bench_ros(args.seconds))
    width = max(map(len, results))
    for key, value in results.items():
        print(f"{key:<{width}}  {value:12.2f}")


if __name__ == "__main__":
    main()
