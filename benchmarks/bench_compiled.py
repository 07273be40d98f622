"""The compiled core against the numpy release it replaced, measured in one run.

    python benchmarks/bench_compiled.py [--seconds 10] [--baseline REV] [--runs 1000]

For each scenario, µs per sample and real-time factor of ``simulate`` without and with the bag
(the bag write is most of ``robotctl simulate``'s wall time, ``run.json``), for:
- ``baseline``: the package at git revision REV (default ``5e8220a``, the last numpy release),
  exported with ``git archive`` and run from a subprocess in the same environment;
- ``per-sample``: this tree's per-sample loop (the Python classes calling the kernels, as the
  ROS nodes do);
- ``compiled``: this tree's compiled closed loop where the scenario has one, and the loop
  alone (``run_rows`` on packed inputs, best of 5) beside the baseline's where REV has a
  compiled loop too (``--baseline HEAD~1``: a refactoring's speed, as a ratio).
Then the cold compile cost of each compiled scenario (empty kernel cache) and the cached
start, and the batched SCARA runs (``--runs`` runs × ``--seconds``, one compiled call on all
cores) in samples/s. Every figure is the best of two runs in a fresh subprocess; the machine
load (1-minute load average) is printed before and after.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO

SCENARIOS = ("scara_rbfnn_fsmc", "scara_smc", "planar_ismc_perturbed",
             "planar_afismc_perturbed", "flexible_absmc_blf_observer", "puma_fs_impedance",
             "puma_voltage_impedance",
             "two_link_flexible_impedance")

TIMING = r'''
import json, os, sys, tempfile, time
from pathlib import Path
if os.environ.get("BENCH_BASELINE"):   # the exported revision, not this tree's editable install
    sys.meta_path[:] = [f for f in sys.meta_path
                        if not type(f).__module__.startswith("__editable__")]
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.runner import simulate
from robotctl_ros.scenario import load_scenario
path, seconds, per_sample = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
kw = {"per_sample": True} if per_sample else {}


def _timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t

s = load_scenario(path)
import robotctl_ros  # (the tree measured is the working directory)
assert robotctl_ros.__file__.startswith(str(Path.cwd())), robotctl_ros.__file__
t = time.perf_counter(); simulate(s, 0.01, **kw); first = time.perf_counter() - t
best_sim = best_bag = float("inf")
for _ in range(2):
    t = time.perf_counter(); simulate(s, seconds, **kw)
    best_sim = min(best_sim, time.perf_counter() - t)
    with tempfile.TemporaryDirectory() as tmp:
        bag = BagWriter(Path(tmp) / "bag")
        t = time.perf_counter(); simulate(s, seconds, bag=bag, **kw); bag.close()
        best_bag = min(best_bag, time.perf_counter() - t)
loop = float("nan")
try:                                  # (a baseline from before the compiled core has none)
    from robotctl_ros.compiled import CompiledLoop, unsupported
except ImportError:
    CompiledLoop = None
if not per_sample and CompiledLoop is not None:
    if unsupported(s) is None:        # the compiled loop alone, without building the scenario
        c = CompiledLoop(s)
        n = s.samples(seconds)
        packed = c.pack(n)
        loop = min(_timed(lambda: c.run_rows(n, packed)) for _ in range(5))
print(json.dumps({"first": first, "sim": best_sim, "bag": best_bag, "loop": loop}))
'''

BATCH = r'''
import json, sys, time
from robotctl_ros.compiled import CompiledLoop
from robotctl_ros.scenario import load_scenario, with_values
path, seconds, runs = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
s = load_scenario(path)
loop = CompiledLoop(s)
n = s.samples(seconds)
variants = [with_values(s, {"plant_sim.plant.model.m": [0.8 + 0.4 * r / runs] * 3})
            for r in range(runs)]
t = time.perf_counter(); packed = [loop.pack(n, v) for v in variants]
pack_s = time.perf_counter() - t
loop.run_batch(10, [loop.pack(10)] * 2)
best = float("inf")
for _ in range(2):
    chunk, t = 64, time.perf_counter()
    for a in range(0, runs, chunk):
        loop.run_batch(n, packed[a:a + chunk])
    best = min(best, time.perf_counter() - t)
print(json.dumps({"pack": pack_s, "batch": best, "samples": runs * n}))
'''


def run(code: str, args: list[str], pythonpath: str | None = None,
        cache: str | None = None) -> dict:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
        env["BENCH_BASELINE"] = "1"
    if cache:
        env["ROBOTCTL_KERNEL_CACHE"] = cache
    out = subprocess.run([sys.executable, "-c", code, *args], cwd=pythonpath or REPO, env=env,
                         capture_output=True, text=True, timeout=3600)
    if out.returncode:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--baseline", default="5e8220a")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--only", nargs="*", default=None, help="scenario stems")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    sys.path.insert(0, str(REPO))
    from robotctl_ros.compiled import unsupported
    from robotctl_ros.scenario import load_scenario
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "baseline"
        base.mkdir()
        archive = subprocess.run(["git", "archive", args.baseline], cwd=REPO, check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "x", "-C", str(base)], input=archive, check=True)
        print(f"baseline: {args.baseline}; {args.seconds:g} s per run, best of 2\n")
        print(f"{'scenario':<30} {'mode':<11} {'us/sample':>10} {'RTF':>8} {'with bag':>10} "
              f"{'RTF bag':>8} {'x baseline':>10} {'x bag':>7}")
        for name in args.only or SCENARIOS:
            path = str(REPO / "config" / f"{name}.yaml")
            scen = load_scenario(path)
            n = scen.samples(args.seconds)
            # (the baseline reads its own copy of the scenario: its keys may be earlier ones)
            own = base / "config" / f"{name}.yaml"
            rows = {"baseline": run(TIMING, [str(own) if own.is_file() else path,
                                             str(args.seconds), "0"], str(base)),
                    "per-sample": run(TIMING, [path, str(args.seconds), "1"])}
            if unsupported(scen) is None:
                rows["compiled"] = run(TIMING, [path, str(args.seconds), "0"])
            ref = rows["baseline"]
            for mode, r in rows.items():
                print(f"{name:<30} {mode:<11} {r['sim'] / n * 1e6:>10.2f} "
                      f"{args.seconds / r['sim']:>8.1f} {r['bag']:>9.3f}s "
                      f"{args.seconds / r['bag']:>8.1f} {ref['sim'] / r['sim']:>10.1f} "
                      f"{ref['bag'] / r['bag']:>7.1f}")
            if "compiled" in rows:
                loop, base_loop = rows["compiled"]["loop"], ref["loop"]
                print(f"{'':<30} the compiled loop alone: {loop / n * 1e6:.2f} us/sample, "
                      f"{args.seconds / loop:.0f}x real time" + (
                          f"; baseline's {base_loop / n * 1e6:.2f} us/sample: "
                          f"x{base_loop / loop:.2f}" if base_loop == base_loop else ""))
                with tempfile.TemporaryDirectory() as cache:
                    cold = run(TIMING, [path, "0.01", "0"], cache=cache)
                    warm = run(TIMING, [path, "0.01", "0"], cache=cache)
                print(f"{'':<30} compile: cold {cold['first']:.2f} s, cached start "
                      f"{warm['first']:.3f} s (first 10 ms run, incl. loading)")
        path = str(REPO / "config" / "scara_rbfnn_fsmc.yaml")
        b = run(BATCH, [path, str(args.seconds), str(args.runs)])
        print(f"\nbatched scara_rbfnn_fsmc: {args.runs} runs x {args.seconds:g} s (masses "
              f"0.8-1.2), chunks of 64 runs: {b['batch']:.2f} s, "
              f"{b['samples'] / b['batch'] / 1e6:.2f} M samples/s on {os.cpu_count()} cores "
              f"(+ {b['pack']:.2f} s building and packing the {args.runs} scenarios)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    time.sleep(0)
    main()
