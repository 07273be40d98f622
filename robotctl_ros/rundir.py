"""One recorded run into a run directory: ``bag/``, ``scenario.yaml``, ``run.json`` (how it was
made), ``metrics.json``, ``report.md`` and figures; what ``robotctl simulate``, ``run``,
``figures`` and the worst runs of a sweep produce."""
from __future__ import annotations

import json
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robotctl_ros.analysis.report import BAG, RUN_INFO, SCENARIO, write_report
from robotctl_ros.bag.writer import BagWriter
from robotctl_ros.launch import INPROCESS, run_processes
from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import load_scenario

MODES = {"offline": "offline", "lockstep": "ros_lockstep", "realtime": "ros_realtime_processes",
         INPROCESS: "ros_realtime_inprocess"}


def record_run(path: Path, out: Path, duration: float | None, mode: str = "offline",
               live: int | None = None,
               progress: Callable[[int, int], None] | None = None) -> tuple[dict[str, Any],
                                                                            Path, float]:
    """Run the scenario file ``path`` (``mode``: offline, lockstep, realtime or
    realtime-inprocess) into ``out``;
    (metrics, report path, wall time [s]). Refuses to overwrite a bag."""
    scenario = load_scenario(path)
    scenario.samples(duration)               # refuse a bad --duration before anything runs
    if out.exists() and not out.is_dir():
        raise ParameterError("--out", f"{out} is a file, not a run directory")
    bag = out / BAG
    if bag.exists():
        raise ParameterError("--out", f"bag {bag} already exists; refusing to overwrite it "
                             f"(choose another --out or remove it)")
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(path, out / SCENARIO)
    t0 = time.perf_counter()
    try:
        _execute(scenario, out, bag, duration, mode, live, progress)
    except Exception as err:
        info = {"scenario": str(path), "mode": MODES[mode], "status": "failed",
                "error": str(err), "wall_time_s": round(time.perf_counter() - t0, 3)}
        (out / RUN_INFO).write_text(json.dumps(info, indent=2) + "\n")
        raise
    wall = time.perf_counter() - t0
    info = {"scenario": str(path), "mode": MODES[mode], "status": "ok",
            "law": scenario.controller().law.kind, "wall_time_s": round(wall, 3)}
    (out / RUN_INFO).write_text(json.dumps(info, indent=2) + "\n")
    report = write_report(out, f"{path.stem} ({MODES[mode]})")
    return json.loads((out / "metrics.json").read_text()), report, wall


def _execute(scenario, out: Path, bag: Path, duration: float | None, mode: str,
             live: int | None, progress) -> None:
    """The run itself, in ``mode``; the bag written to ``bag``."""
    if mode in ("realtime", INPROCESS):
        what = "one process per node" if mode == "realtime" else "the in-process control loop"
        print(f"{mode}: {what}, {duration or scenario.run.duration_s} s of wall time (logs in "
              f"{out / 'logs'})", file=sys.stderr)
        run_processes(scenario, out, duration, mode=mode, live_port=live)
    elif mode == "lockstep":
        from robotctl_ros.nodes.inprocess import run_lockstep
        run_lockstep(scenario, bag, duration, progress=progress, live_port=live)
    else:
        from robotctl_ros.runner import simulate
        writer = BagWriter(bag)
        try:
            simulate(scenario, duration, progress=progress, bag=writer)
        finally:
            writer.close()
