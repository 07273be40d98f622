"""Sweep throughput: the issue's study (1,000 runs × 10 s of the SCARA RBFNN-FSMC scenario, all
masses scaled by U(0.8, 1.2)) locally and on a Dask cluster of the same machine.

    python benchmarks/bench_sweep.py [--runs 1000] [--seconds 10] [--no-dask] [--base REV]

Prints the wall time of ``run_sweep`` (validation, compiled batches, metrics, Parquet parts and
the combined table; the kernel cache warm) locally, then on a ``distributed.LocalCluster`` with
one single-threaded worker process per core (the path a ``--scheduler`` takes), their ratio,
the peak resident memory of this process, and the machine load before and after. With
``--base REV`` (default ce5b020, the tree of 2026-12-22 whose sweep was the fast one) the same
local sweep runs right after in that revision (a git worktree in /tmp, this environment) and
the ratio is printed: the row that shows the next regression.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import REPO

from robotctl_ros.scenario import load_scenario
from robotctl_ros.sweep.engine import run_sweep
from robotctl_ros.sweep.plan import Plan, parse_vary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--base", default="ce5b020", help="an older revision to compare with "
                    "('' : none)")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    plan = Plan(load_scenario(REPO / "config" / "scara_rbfnn_fsmc.yaml"),
                (parse_vary("plant_sim.plant.model.m=scale(0.8,1.2)"),), args.runs, 0)
    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(Plan(plan.scenario, plan.varies, 2, 1), Path(tmp) / "warm", 0.1)  # (cache)
        t0 = time.perf_counter()
        local = run_sweep(plan, Path(tmp) / "local", args.seconds)
        t_local = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        samples = args.runs * plan.scenario.samples(args.seconds)
        print(f"local: {args.runs} runs x {args.seconds:g} s in {t_local:.2f} s "
              f"({samples / t_local / 1e6:.2f} M samples/s incl. metrics and table); peak RSS "
              f"{rss:.0f} MiB; {sum(e is not None for e in local.column('error').to_pylist())} "
              f"failed")
        if not args.no_dask:
            from distributed import Client, LocalCluster
            with LocalCluster(n_workers=os.cpu_count(), threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                run_sweep(Plan(plan.scenario, plan.varies, 2, 1), Path(tmp) / "warm-dask", 0.1,
                          scheduler=client)                       # (workers load the kernels)
                t0 = time.perf_counter()
                remote = run_sweep(plan, Path(tmp) / "dask", args.seconds, scheduler=client)
                t_dask = time.perf_counter() - t0
            print(f"dask LocalCluster ({os.cpu_count()} worker processes x 1 thread): "
                  f"{t_dask:.2f} s = {t_dask / t_local:.2f}x the local time; table equal to "
                  f"the local one: {remote.equals(local)}")
        if args.base:
            t_base = _base_local(args.base, args.runs, args.seconds)
            print(f"base {args.base}: {t_base:.2f} s; this tree / base = "
                  f"{t_local / t_base:.2f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def _base_local(rev: str, runs: int, seconds: float) -> float:
    """The local sweep's time in revision ``rev`` (its worktree made once in /tmp)."""
    tree = Path(tempfile.gettempdir()) / f"robotctl-base-{rev}"
    if not tree.exists():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), rev],
                       check=True, capture_output=True)
    out = subprocess.run([sys.executable, str(tree / "benchmarks" / "bench_sweep.py"),
                          "--runs", str(runs), "--seconds", str(seconds), "--no-dask",
                          *(["--base", ""] if _takes_base(tree) else [])],
                         cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
                         capture_output=True, text=True, check=True).stdout
    return float(re.search(r"local: .* in ([0-9.]+) s", out).group(1))


def _takes_base(tree: Path) -> bool:
    return "--base" in (tree / "benchmarks" / "bench_sweep.py").read_text()


if __name__ == "__main__":
    main()
