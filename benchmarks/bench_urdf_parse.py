"""Loading a URDF grows linearly with its size, up to the bounds (2 MiB, 128 joints that are not
fixed), measured in one run.

    python benchmarks/bench_urdf_parse.py [--repeat 3]

Two families, each at growing sizes, best of ``--repeat`` (a fresh text each time: the chain
cache never hits): serial chains of n revolute joints (the whole file is the chain: the
checks, Pinocchio's parser and reduced model, the kernels' tables), and a 6-joint arm carrying
k fixed decoration links (the checks walk the whole file, the chain stays 6 joints). Printed:
bytes, ms, and µs per kB (flat for linear work), with the 1-minute load average before and
after.
"""
from __future__ import annotations

import argparse
import os
import time

from common import REPO  # noqa: F401 (puts the repo on sys.path)

from robotctl_ros.models.dh_urdf import DhLink, dh_urdf
from robotctl_ros.models.urdf import MAX_URDF_BYTES, MAX_URDF_JOINTS, UrdfModel, UrdfModelParams
from robotctl_ros.params import ParameterError

LINK = DhLink(0.1, 0.05, 0.3, 1.0, (0.05, 0.0, 0.0), (0.01, 0.0, 0.0, 0.01, 0.0, 0.015),
              -3.0, 3.0, 2.0, 50.0)


def chain(n: int) -> str:
    return dh_urdf("bench", [LINK] * n, "standard")


def decorated(k: int) -> str:
    """A 6-joint arm with k fixed, massive decoration links hung off its last link."""
    text = chain(6)
    extra = "".join(
        f'<link name="d{i}"><inertial><mass value="0.01"/><inertia ixx="1e-5" ixy="0" '
        f'ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link><joint name="dj{i}" '
        f'type="fixed"><parent link="link6"/><child link="d{i}"/><origin xyz="0 0 {i * 1e-4}"/>'
        f'</joint>' for i in range(k))
    return text.replace("</robot>", extra + "</robot>")


def load_ms(text: str, repeat: int) -> float:
    best = float("inf")
    for r in range(repeat):
        fresh = text.replace('<robot name="bench">', f'<robot name="bench{r}{time.time_ns()}">')
        t0 = time.perf_counter()
        UrdfModel(UrdfModelParams(robot_description=fresh, root_link="base_link",
                                  tip_link="tool0"))
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}; bound {MAX_URDF_BYTES} bytes")
    load_ms(chain(6), 1)                                  # (imports, first compile)
    for name, make, sizes in (("chain of n joints", chain, (6, 25, 64, 128, 400)),
                              ("6 joints + k fixed links", decorated,
                               (0, 1000, 4000, 8000))):
        print(f"\n{name}:\n| size | bytes | ms | µs per kB |\n| --- | --- | --- | --- |")
        for size in sizes:
            text = make(size)
            if len(text) > MAX_URDF_BYTES:
                print(f"| {size} | {len(text)} | (over the bound: refused) | |")
                continue
            try:
                ms = load_ms(text, args.repeat)
            except ParameterError:
                print(f"| {size} | {len(text)} | (over {MAX_URDF_JOINTS} joints: refused) | |")
                continue
            print(f"| {size} | {len(text)} | {ms:.1f} | {ms * 1e3 / (len(text) / 1e3):.1f} |")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
