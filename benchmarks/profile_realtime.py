"""Where a realtime node's time goes: ``robotctl run SCENARIO --mode realtime`` (each node its own
process), with ``py-spy record`` attached to the plant's and the controller's process for a few
seconds in the middle of the run (sampling at 2 kHz, non-blocking: the node is not paused), the
tree of this checkout or another (``--tree DIR``: its package on PYTHONPATH).

    python benchmarks/profile_realtime.py [--scenario config/panda_computed_torque.yaml]
                                          [--seconds 12] [--tree /tmp/base] [--top 14]

Prints, per node, the share of the samples (wall time, busy-waiting included) in each of the
frames that make up a sample — the callback or tick, the compiled step, the publishes, the
message conversion, the deadline wait — and the largest inclusive frames. py-spy is in
requirements.txt; attaching needs ptrace rights (root, or ``kernel.yama.ptrace_scope = 0``).
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO  # (puts the repo on sys.path, isolates DDS)

#: frames a sample is made of: (label, function name, file name)
PARTS = [
    ("plant: the tick (DeadlineLoop's call)", "tick", "plant_realtime.py"),
    ("plant: its compiled step", "tick", "step.py"),
    ("controller: the state callback", "on_state", "answering.py"),
    ("controller: its compiled step", "answer", "step.py"),
    ("publish (rclpy Publisher.publish)", "publish", "publisher.py"),
    ("a message built in Python (rclpy conversion)", "deserialize_message", "serialization.py"),
    ("the deadline wait (sleep, busy-wait)", "wait", "realtime.py"),
    ("the executor waiting for work", "_wait_for_ready_callbacks", "executors.py"),
]

#: the executables of the nodes that are neither the plant nor the controller
OTHER_NODES = ("import recorder", "import flexible_observer", "import live_view")


def frames_of(line: str) -> tuple[list[tuple[str, str]], int]:
    """py-spy's raw line (``frame;frame;... count``): [(function, file)], count."""
    stack, _, count = line.rstrip().rpartition(" ")
    out = []
    for frame in stack.split(";"):
        name, _, where = frame.partition(" (")
        out.append((name.rsplit(".", 1)[-1], where.split(":")[0].rsplit("/", 1)[-1]))
    return out, int(count)


def shares(profile: Path) -> tuple[collections.Counter, int]:
    """Inclusive samples per (function, file), and the total."""
    inclusive, total = collections.Counter(), 0
    for line in profile.read_text().splitlines():
        if not line.strip():
            continue
        frames, count = frames_of(line)
        total += count
        for key in set(frames):
            inclusive[key] += count
    return inclusive, total


def node_pids(run: subprocess.Popen, names: tuple[str, ...], wait_s: float) -> dict[str, int]:
    """The pids of the run's node processes whose command line names one of ``names``."""
    deadline = time.monotonic() + wait_s
    found: dict[str, int] = {}
    while time.monotonic() < deadline and len(found) < len(names) and run.poll() is None:
        listing = subprocess.run(["ps", "-eo", "pid,ppid,args"], capture_output=True,
                                 text=True).stdout.splitlines()
        for row in listing[1:]:
            pid, ppid, args = row.split(None, 2)
            if int(ppid) != run.pid or "--ros-args" not in args:
                continue
            for name in names:
                if (name == "plant" and "plant_node import main" in args) or (
                        name == "controller" and "executables import" in args
                        and not any(other in args for other in OTHER_NODES)):
                    found.setdefault(name, int(pid))
        time.sleep(0.2)
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default=str(REPO / "config/panda_computed_torque.yaml"))
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--tree", default=str(REPO))
    parser.add_argument("--top", type=int, default=14)
    args = parser.parse_args()
    spy = Path(sys.executable).with_name("py-spy")
    out = Path(tempfile.mkdtemp(prefix="profile-"))
    env = {**os.environ, "PYTHONPATH": args.tree}
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    run = subprocess.Popen([sys.executable, "-m", "robotctl_ros.cli", "run", args.scenario,
                            "--mode", "realtime", "--duration", str(args.seconds), "--out",
                            str(out / "run")], env=env, cwd=args.tree,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pids = node_pids(run, ("plant", "controller"), 30.0)
    time.sleep(min(6.0, args.seconds / 2))        # (past the start: the loop running)
    record_s = max(1, int(args.seconds / 3))
    spies = {name: subprocess.Popen([str(spy), "record", "--pid", str(pid), "--duration",
                                     str(record_s), "--rate", "2000", "--nonblocking",
                                     "--format", "raw", "-o", str(out / f"{name}.txt")],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for name, pid in pids.items()}
    for p in spies.values():
        p.wait(timeout=record_s + 60)
    run.wait(timeout=args.seconds + 180)
    print(f"{Path(args.scenario).stem}, tree {args.tree}, {record_s} s of each node at 2 kHz; "
          f"load average before: {load}, after: "
          + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    for name in pids:
        inclusive, total = shares(out / f"{name}.txt")
        print(f"\n{name} ({total} samples)\n\n| frame | share of the wall time [%] |\n"
              "| --- | ---: |")
        for label, fn, file in PARTS:
            if inclusive[(fn, file)]:
                print(f"| {label} | {100 * inclusive[(fn, file)] / total:.1f} |")
        print(f"\nlargest inclusive frames of {name}:")
        for (fn, file), n in inclusive.most_common(args.top):
            print(f"  {100 * n / total:5.1f} %  {fn} ({file})")


if __name__ == "__main__":
    main()
