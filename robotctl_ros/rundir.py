"""One recorded run into a run directory: ``bag/``, ``scenario.yaml``, ``run.json`` (how it was
made), ``metrics.json``, ``report.md`` and figures; what ``robotctl simulate``, ``run``,
``figures`` and the worst runs of a sweep produce."""
from __future__ import annotations

import json
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robotctl_ros.analysis.report import BAG, RUN_INFO, SCENARIO, write_report
from robotctl_ros.analysis.verdict import problems
from robotctl_ros.bag.writer import BagError, BagWriter
from robotctl_ros.launch import INPROCESS, run_processes
from robotctl_ros.params import ParameterError
from robotctl_ros.runner import RunFailed
from robotctl_ros.scenario import load_scenario

MODES = {"offline": "offline", "lockstep": "ros_lockstep", "realtime": "ros_realtime_processes",
         INPROCESS: "ros_realtime_inprocess"}


def record_run(path: Path, out: Path, duration: float | None, mode: str = "offline",
               live: int | None = None,
               progress: Callable[[int, int], None] | None = None) -> tuple[dict[str, Any],
                                                                            Path, float]:
    """Run the scenario file ``path`` (``mode``: offline, lockstep, realtime or
    realtime-inprocess) into ``out``; (metrics, report path, wall time [s]). Refuses to
    overwrite a bag. A run that failed (an error, or one of
    :func:`robotctl_ros.analysis.verdict.problems`) still leaves its run directory, with
    ``run.json`` and the report (where its bag can be read) saying why, and raises
    :class:`RunFailed` (or the error) with the first reason."""
    scenario = load_scenario(path)
    requested = scenario.samples(duration) * scenario.plant()[0].period_s  # (refuses a bad
    _check_out(out)                                                       # --duration first)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(path, out / SCENARIO)
    info = {"scenario": str(path), "mode": MODES[mode],
            "law": scenario.controller().law.kind, "requested_s": requested}
    t0 = time.perf_counter()
    try:
        how = _execute(scenario, out, out / BAG, duration, mode, live, progress)
        if how:
            info["loop"] = how
    except Exception as err:
        _failed(out, {**info, "wall_time_s": round(time.perf_counter() - t0, 3)}, [str(err)])
        raise
    wall = time.perf_counter() - t0
    info["wall_time_s"] = round(wall, 3)
    _write_info(out, {**info, "status": "ok"})
    try:
        report = write_report(out, f"{path.stem} ({MODES[mode]})")
    except BagError as err:          # (a run with nothing to analyse: no command was sent)
        _failed(out, info, [f"the record cannot be analysed: {err}"])
        raise RunFailed(f"{MODES[mode]} run of {path} failed: the record cannot be analysed: "
                        f"{err}") from None
    metrics = json.loads((out / "metrics.json").read_text())
    failures = problems(metrics, requested)
    if failures:
        _failed(out, info, failures)
        raise RunFailed(f"{MODES[mode]} run of {path} failed: {failures[0]}"
                        + (f" (and {len(failures) - 1} more: {out / RUN_INFO})"
                           if len(failures) > 1 else ""))
    return metrics, report, wall


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ParameterError("--out", f"{out} is a file, not a run directory")
    if (out / BAG).exists():
        raise ParameterError("--out", f"bag {out / BAG} already exists; refusing to overwrite "
                             f"it (choose another --out or remove it)")


def _write_info(out: Path, info: dict[str, Any]) -> None:
    (out / RUN_INFO).write_text(json.dumps(info, indent=2) + "\n")


def _failed(out: Path, info: dict[str, Any], failures: list[str]) -> None:
    """run.json marked failed with the reasons, and the report (from what was recorded, if
    its bag can be read) opening with them."""
    _write_info(out, {**info, "status": "failed", "error": failures[0],
                      "problems": failures})
    try:
        write_report(out, f"{Path(info['scenario']).stem} ({info['mode']})")
    except (BagError, ValueError, KeyError, IndexError, OSError):
        (out / "report.md").write_text(f"**Failed**: {failures[0]}\n\n(no record to report: "
                                       f"the bag could not be read)\n")


def _execute(scenario, out: Path, bag: Path, duration: float | None, mode: str,
             live: int | None, progress) -> str | None:
    """The run itself, in ``mode``; the bag written to ``bag``. Offline: how the loop ran
    (compiled, per sample and why), also said on stdout; the loop of a scenario not compiled
    yet is compiled in the background (:func:`robotctl_ros.warm.in_background`) unless
    ``ROBOTCTL_BACKGROUND_COMPILE=0``."""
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
        from robotctl_ros.warm import in_background
        how: list[str] = []

        def say(text: str) -> None:
            how.append(text)
            print(f"  {text}", flush=True)

        meanwhile = (None if os.environ.get("ROBOTCTL_BACKGROUND_COMPILE", "1") == "0" else
                     lambda: in_background(scenario.path))
        writer = BagWriter(bag)
        try:
            simulate(scenario, duration, progress=progress, bag=writer, meanwhile=meanwhile,
                     say=say)
        finally:
            writer.close()
        return how[0]
    return None
