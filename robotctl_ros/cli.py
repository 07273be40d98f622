"""``robotctl``: run scenarios offline or over ROS, and write their metrics.

    robotctl simulate SCENARIO [--duration S] [--out DIR]   offline, no ROS
    robotctl run SCENARIO [--duration S] [--out DIR]        plant + controller nodes, lockstep
    robotctl params [KIND ...]                              parameter tables of plants/laws
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from robotctl_ros.analysis.metrics import compute_metrics
from robotctl_ros.params import ParameterError, describe
from robotctl_ros.scenario import load_scenario


def _progress(done: int, total: int) -> None:
    """Progress on stderr: a live line on a terminal, a line per quarter otherwise."""
    pct = 100 * done // total
    if sys.stderr.isatty():
        print(f"\r  {done}/{total} samples ({pct} %)", end="\n" if done >= total else "",
              file=sys.stderr, flush=True)
    elif pct % 25 == 0:
        print(f"  {done}/{total} samples ({pct} %)", file=sys.stderr, flush=True)


def _summary(metrics: dict) -> str:
    pj, c, w = metrics["per_joint"], metrics["control"], metrics["window"]

    def row(name, values, fmt="{:.4g}", none="-"):
        return f"  {name:<30}" + "".join(
            f"{none if v is None else fmt.format(v):>12}" for v in values)

    lines = [f"  {'':<30}" + "".join(f"{j:>12}" for j in metrics["joints"]),
             row("rms_error", pj["rms_error"]), row("max_abs_error", pj["max_abs_error"]),
             row("final_abs_error", pj["final_abs_error"]),
             row("reach_time_s", pj["reach_time_s"], "{:.3f}", "never"),
             row(f"max_abs_error (t >= {w['start_s']} s)", w["max_abs_error"]),
             row("control.max_abs", c["max_abs"]),
             row("control.total_variation", c["total_variation"]),
             row("total_variation_per_s (window)", w["total_variation_per_s"])]
    return "\n".join(lines)


def _run(args, ros: bool) -> int:
    scenario = load_scenario(args.scenario)
    t0 = time.perf_counter()
    if ros:
        from robotctl_ros.nodes.inprocess import run_lockstep
        record = run_lockstep(scenario, args.duration, progress=_progress)
    else:
        from robotctl_ros.runner import simulate
        record = simulate(scenario, args.duration, progress=_progress)
    wall = time.perf_counter() - t0
    metrics = compute_metrics(record, scenario.run.reach_band, scenario.run.window_start_s)
    metrics["scenario"] = str(args.scenario)
    metrics["mode"] = "ros_lockstep" if ros else "offline"
    metrics["law"] = scenario.controller().law.kind
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    print(f"{metrics['mode']} run of {args.scenario} ({metrics['law']}): "
          f"{metrics['duration_s']:.3f} s simulated in {wall:.2f} s wall "
          f"(real-time factor {metrics['duration_s'] / wall:.1f})")
    print(_summary(metrics))
    print(f"metrics written to {out / 'metrics.json'}")
    return 0


def _fmt(value) -> str:
    if isinstance(value, tuple):
        value = [round(v, 6) if isinstance(v, float) else v for v in value]
    return "required" if repr(value) == "required" else f"`{value}`"


def _params(args) -> int:
    from plant_sim.plants import PLANTS
    from robotctl_ros.control import LAWS
    from robotctl_ros.reference import REFERENCES
    regs = {"plant": PLANTS, "law": LAWS, "reference": REFERENCES}
    for section, reg in regs.items():
        for kind in reg.names():
            if args.kinds and kind not in args.kinds:
                continue
            print(f"\n### `{section}.kind: {kind}`\n\n| parameter | default | checks | "
                  "description |\n| --- | --- | --- | --- |")
            for info in describe(reg.get(kind).Params, f"{section}."):
                print(f"| `{info.name}` | {_fmt(info.default)} | {info.constraints} | "
                      f"{info.description} |")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="robotctl", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in (("simulate", "run a scenario offline (no ROS)"),
                       ("run", "run a scenario over ROS topics, nodes in-process, lockstep")):
        p = sub.add_parser(name, help=text)
        p.add_argument("scenario", help="scenario params file (config/*.yaml)")
        p.add_argument("--duration", type=float, default=None,
                       help="simulated seconds (default: robotctl.duration_s of the scenario)")
        p.add_argument("--out", default="runs/latest", help="output directory (metrics.json)")
    p = sub.add_parser("params", help="print the parameter tables of plants, laws, references")
    p.add_argument("kinds", nargs="*", help="only these kinds")
    args = parser.parse_args(argv)
    try:
        if args.command == "params":
            return _params(args)
        if args.duration is not None and not args.duration > 0:
            raise ParameterError("--duration", f"must be > 0, got {args.duration}")
        return _run(args, ros=args.command == "run")
    except ParameterError as err:
        print(f"robotctl: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
