"""``robotctl``: run scenarios offline or over ROS, record them, report and compare them.

    robotctl simulate SCENARIO [--duration S] [--out DIR]   offline, no ROS
    robotctl run SCENARIO [--mode MODE] [--duration S]      the nodes, recorded; MODE lockstep
                 [--out DIR]                             (one process), realtime (one process
                                                          each, topics) or realtime-inprocess
                                                          (the law in the arm's loop)
    robotctl report RUN_OR_BAG                              metrics.json, report.md, figures
    robotctl compare RUN_A RUN_B ... [--out DIR]            overlays and metric tables
    robotctl figures PAPER [--out DIR] [--ros]              run a paper's scenarios, compare
    robotctl sweep SCENARIO --vary KEY=DIST ... [--n N]     robustness study: many offline runs
                 [--seed S] [--duration S] [--out DIR]     with sampled parameters, a Parquet
                 [--scheduler tcp://HOST:8786]             table, sweep.md, the worst runs' bags
    robotctl bag recover BAG [--out NEW]                    rebuild a bag after a SIGKILL
    robotctl send-trajectory [FILE] [--joints J ... --point  a JointTrajectory to a running
                 T:Q1,Q2,...] [--controller /controller]  controller (trajectory reference)
    robotctl excite SCENARIO --out S                        an excitation trajectory scenario
    robotctl identify BAG --urdf F --root R --tip T         base parameters and friction from
                 --out DIR [--held-out BAG]                 a bag: an identified URDF, a report
    robotctl tune SCENARIO --vary K=LO:HI ... --objective E  gains by an optimiser, robust over
                 [--robust-vary KEY=DIST] [--scheduler A]   the plant's variants
    robotctl params [KIND ...]                              parameter tables of plants/laws
    robotctl warm [SCENARIO ...] [--jobs N]                 compile the shipped scenarios'
                                                          kernels ahead of their first run
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from robotctl_ros.analysis.report import write_comparison, write_report
from robotctl_ros.bag.recover import recover
from robotctl_ros.errors import RobotctlError, UsageError
from robotctl_ros.launch import RunInterrupted
from robotctl_ros.params import ParameterError
from robotctl_ros.rundir import INPROCESS, MODES, record_run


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
    # a column as wide as the longest name (a URDF's shoulder_pan_joint), at least 12
    width = max(12, *(len(j) + 1 for j in (*metrics["joints"], *metrics["commands"])))

    def row(name, values, fmt="{:.4g}", none="-"):
        return f"  {name:<30}" + "".join(
            f"{none if v is None else fmt.format(v):>{width}}" for v in values)

    lines = [f"  {'':<30}" + "".join(f"{j:>{width}}" for j in metrics["joints"]),
             row("rms_error", pj["rms_error"]), row("max_abs_error", pj["max_abs_error"]),
             row("final_abs_error", pj["final_abs_error"]),
             row("reach_time_s", pj["reach_time_s"], "{:.3f}", "never"),
             row(f"max_abs_error (t >= {w['start_s']} s)", w["max_abs_error"]),
             f"  {'':<30}" + "".join(f"{j:>{width}}" for j in metrics["commands"]),
             row("control.max_abs", c["max_abs"]),
             row("control.total_variation", c["total_variation"]),
             row("total_variation_per_s (window)", w["total_variation_per_s"])]
    return "\n".join(lines)


def _default_out(scenario: str) -> Path:
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{Path(scenario).stem}-{stamp}"


def _run(args, ros: bool) -> int:
    out = Path(args.out) if args.out else _default_out(args.scenario)
    _run_one(Path(args.scenario), out, args.duration, ros, getattr(args, "mode", "lockstep"),
             getattr(args, "live", None))
    return 0


def _run_one(path: Path, out: Path, duration: float | None, ros: bool,
             mode: str = "lockstep", live: int | None = None) -> None:
    """One recorded run into the run directory ``out``, with its report; what compiles said
    on stderr as it compiles."""
    from robotctl_ros.kernels.compiling import saying
    with saying(lambda text: print(text, file=sys.stderr, flush=True)):
        metrics, report, wall = record_run(path, out, duration, mode if ros else "offline",
                                           live, _progress)
    mode = MODES[mode if ros else "offline"]
    print(f"{mode} run of {path} ({metrics['law']}): {metrics['duration_s']:.3f} s "
          f"simulated in {wall:.2f} s wall (real-time factor {metrics['duration_s'] / wall:.1f})")
    print(_summary(metrics))
    print(f"run directory {out}: bag/, scenario.yaml, metrics.json, {report.name}, figures")


def _figures(args) -> int:
    from robotctl_ros.papers import paper_scenarios
    title, paths = paper_scenarios(args.paper, Path(args.config) if args.config else None)
    out = Path(args.out) if args.out else Path("runs") / f"figures-{args.paper}"
    print(f"{args.paper}: {title}")
    for path in paths:
        _run_one(path, out / path.stem, args.duration, args.ros)
    report = write_comparison([out / p.stem for p in paths], out)
    print(f"wrote {report}, {out / 'compare.json'} and the comparison figures")
    if not args.no_robustness:
        from robotctl_ros.sweep.robustness import robustness
        md = robustness(args.paper, paths[0].parent, out / "robustness", args.duration)
        print(f"wrote {md} and {md.parent / 'robustness.png'} (the laws over a model error)")
    return 0


def _sweep(args) -> int:
    from robotctl_ros.scenario import load_scenario
    from robotctl_ros.sweep.engine import Progress, run_sweep
    from robotctl_ros.sweep.plan import Plan, parse_vary
    from robotctl_ros.sweep.report import summary, write_sweep_report
    if not args.vary:
        raise ParameterError("--vary", "give at least one KEY=DIST (e.g. "
                             "plant_sim.plant.model.m=scale(0.8,1.2))")
    plan = Plan(load_scenario(args.scenario), tuple(parse_vary(v) for v in args.vary), args.n,
                args.seed)
    out = Path(args.out) if args.out else _default_out(Path(args.scenario).stem + "-sweep")
    where = (f"Dask scheduler {args.scheduler}" if args.scheduler else
             f"locally on {os.cpu_count()} cores")
    print(f"sweep of {args.scenario}: {plan.runs} runs, {where}, into {out}", file=sys.stderr)
    t0 = time.perf_counter()
    table = run_sweep(plan, out, args.duration, args.scheduler, args.chunk, args.run_timeout,
                      progress=Progress(plan.runs))
    wall = time.perf_counter() - t0
    report = write_sweep_report(out, table, plan, args.duration, wall, where, args.worst)
    s = summary(table)
    print(f"{s['runs']} runs ({s['failed']} failed) in {wall:.1f} s: {out / 'results.parquet'}, "
          f"{report}")
    return 0


def _report(args) -> int:
    report = write_report(args.path, progress=_progress)
    metrics = json.loads((report.parent / "metrics.json").read_text())
    print(_summary(metrics))
    print(f"wrote {report.parent / 'metrics.json'}, {report} and figures")
    return 0


def _compare(args) -> int:
    out = Path(args.out) if args.out else Path("runs") / "compare"
    report = write_comparison(args.runs, out)
    print(f"wrote {report}, {out / 'compare.json'} and figures")
    return 0


def _recover(args) -> int:
    path, counts, stopped, damaged = recover(args.bag, args.out)
    for chunk in damaged:
        print(f"left out: {chunk}", file=sys.stderr)
    print(f"recovered {sum(counts.values())} messages into {path} (scan stopped at: {stopped}"
          f"{f'; {len(damaged)} damaged chunks left out' if damaged else ''})")
    for topic, count in counts.items():
        print(f"  {topic}: {count}")
    return 0


def _params(args) -> int:
    from robotctl_ros.paramdoc import reference
    print(reference(args.kinds), end="")
    return 0


def _send_trajectory(args) -> int:
    from dataclasses import replace

    from robotctl_ros.nodes.send_trajectory import send, targets
    from robotctl_ros.paramfile import resolve_path
    from robotctl_ros.reference.joint_trajectory import load
    if (args.file is None) == (not args.point):
        raise UsageError("send-trajectory: give a FILE, or --joints and --point (not both)")
    if args.file is not None:
        msg = load(resolve_path(args.file, "FILE"))
    elif not args.joints:
        raise UsageError("send-trajectory: --point needs --joints (the joints it moves)")
    else:
        msg = targets(args.joints, args.point)
    if args.stamp is not None:
        if not 0 <= args.stamp < 1e9:
            raise UsageError(f"--stamp: {args.stamp} s: a time >= 0 (0: start on arrival)")
        msg = replace(msg, stamp_ns=round(args.stamp * 1e9))
    topic = send(msg, args.controller, args.timeout)
    print(f"sent {len(msg.time_from_start)} points of {list(msg.joint_names)} to {topic}")
    return 0


def _excite(args) -> int:
    from robotctl_ros.identify.commands import excite
    from robotctl_ros.scenario import load_scenario
    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"--out {out}: exists (give --force to replace it)")
    cond = excite(load_scenario(args.scenario), out, args.period, args.periods,
                  args.harmonics, args.max_acceleration, args.iterations)
    print(f"excitation written to {out}: {args.periods} periods of {args.period:g} s, "
          f"{args.harmonics} harmonics; condition number of the base regressor {cond:.4g}")
    return 0


def _identify(args) -> int:
    from robotctl_ros.identify.commands import identify
    from robotctl_ros.scenario import load_scenario
    out = Path(args.out)
    if (out / "identified.urdf").exists() and not args.force:
        raise UsageError(f"--out {out}: holds an identification already (give --force to "
                         f"replace it)")
    scenario = load_scenario(args.scenario) if args.scenario else None
    result = identify(Path(args.bag), args.urdf, args.root, args.tip, out, args.cutoff_hz,
                      args.min_speed, Path(args.held_out) if args.held_out else None,
                      scenario=scenario)
    fit = result.fit
    print(f"identified {result.base.size} base parameters from {result.samples.t.size} "
          f"samples (torque from {result.samples.source}); condition number {fit.cond:.4g}")
    print(f"  {out}/identified.urdf, nominal.yaml{', scenario.yaml' if scenario else ''}, "
          f"identification.md")
    return 0


def _tune(args) -> int:
    from robotctl_ros.scenario import load_scenario
    from robotctl_ros.sweep.plan import parse_vary
    from robotctl_ros.tune.commands import improvement, setup_of, tune
    scenario = load_scenario(args.scenario)
    setup = setup_of(scenario, args.vary, args.objective,
                     [parse_vary(v) for v in args.robust_vary], args.variants,
                     args.robust_stat, args.duration, args.max_limited_share, args.seed)
    out = Path(args.out) if args.out else _default_out(args.scenario).with_name(
        f"{Path(args.scenario).stem}-tune")

    def progress(done, total, study):
        best = [t.values[0] for t in study.trials if t.state.name == "COMPLETE"]
        print(f"  {done}/{total} candidates, best {min(best) if best else float('nan'):.6g}",
              file=sys.stderr, flush=True)
    start = time.monotonic()
    result = tune(setup, out, args.trials, args.batch, args.sampler, args.scheduler,
                  args.held_out, progress)
    print(f"tuned in {time.monotonic() - start:.1f} s: {out}/tuned.yaml {result.values}; "
          f"held out, shipped {result.shipped} vs tuned {result.tuned} "
          f"({improvement(result):.3g}x); report {out}/tune.md")
    return 0


def _warm(args) -> int:
    from robotctl_ros.papers import config_dir
    from robotctl_ros.warm import warm
    paths = [Path(p) for p in args.scenarios] or sorted(config_dir().glob("*.yaml"))
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise ParameterError("scenario", f"no such file: {', '.join(missing)}")
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError("--jobs", f"must be >= 1, got {args.jobs}")
    if args.loop:
        from robotctl_ros.kernels.compiling import saying
        from robotctl_ros.warm import warm_loop
        with saying(print):
            for path in paths:
                name, seconds, what = warm_loop(str(path))
                print(f"{name}: {what} ({seconds:.1f} s)")
        return 0
    warm(paths, args.jobs)
    return 0


def _add_run_commands(sub) -> None:
    """``simulate`` and ``run``."""
    for name, text in (("simulate", "run a scenario offline (no ROS), recorded to a bag"),
                       ("run", "run a scenario over ROS topics, nodes in-process, lockstep, "
                        "recorded by the recorder node")):
        p = sub.add_parser(name, help=text)
        p.add_argument("scenario", help="scenario params file (config/*.yaml)")
        p.add_argument("--duration", type=float, default=None,
                       help="simulated seconds (default: robotctl.duration_s of the scenario)")
        p.add_argument("--out", default=None,
                       help="run directory (default: runs/<scenario>-<UTC time>)")
        if name == "run":
            p.add_argument("--mode", choices=("lockstep", "realtime", INPROCESS),
                           default="lockstep",
                           help="lockstep: deterministic, nodes in one process (default); "
                           "realtime: wall clock, each node in its own process; "
                           f"{INPROCESS}: the law inside the simulated arm's deadline loop "
                           "(the control_loop node), telemetry recorded")
            p.add_argument("--live", nargs="?", type=int, const=8765, default=None,
                           metavar="PORT", help="serve the run live to Foxglove on "
                           "ws://127.0.0.1:PORT (default port 8765)")


def _add_sweep_command(sub) -> None:
    p = sub.add_parser("sweep", help="robustness study: many offline runs with sampled "
                       "parameters (Monte Carlo, grids), locally or on a Dask cluster")
    p.add_argument("scenario", help="scenario params file (config/*.yaml)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=DIST",
                   help="a dotted scenario key (optionally [i]) and uniform(a,b), normal(mu,s),"
                   " scale(a,b), randint(a,b) or grid(a,b,k); repeatable")
    p.add_argument("--n", type=int, default=100, help="runs per grid point (default 100)")
    p.add_argument("--seed", type=int, default=0, help="sweep seed (default 0)")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    p.add_argument("--out", default=None, help="sweep directory (default: "
                   "runs/<scenario>-sweep-<UTC time>); an interrupted sweep resumes there")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a Dask scheduler (tcp://HOST:8786); default: this machine")
    p.add_argument("--chunk", type=int, default=None, help="runs per task (default 32 "
                   "compiled, 2 otherwise)")
    p.add_argument("--run-timeout", type=float, default=None, metavar="S",
                   help="wall-time limit of one run (runs without a compiled loop)")
    p.add_argument("--worst", type=int, default=3, help="worst runs re-run with their bag")


def _add_analysis_commands(sub) -> None:
    """``report``, ``compare`` and ``figures``."""
    p = sub.add_parser("report", help="metrics.json, report.md and figures of a run or bag")
    p.add_argument("path", help="run directory or bag directory")
    p = sub.add_parser("compare", help="overlay runs and tabulate their metrics")
    p.add_argument("runs", nargs="+", help="run or bag directories")
    p.add_argument("--out", default=None, help="output directory (default: runs/compare)")
    p = sub.add_parser("figures", help="run a paper's scenarios and write its comparison")
    p.add_argument("paper", help="scara | planar | flexible | puma | two_link")
    p.add_argument("--out", default=None, help="output directory (default: "
                   "runs/figures-<paper>); one run directory per scenario inside")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    p.add_argument("--ros", action="store_true", help="run over ROS in lockstep (default: "
                   "offline)")
    p.add_argument("--config", default=None, help="scenario directory (default: installed "
                   "share/robotctl_ros/config, else the source tree's config/)")
    p.add_argument("--no-robustness", action="store_true", help="skip the robustness sweep "
                   "(the laws over a grid of one model error, robustness/)")


def _add_tune_command(sub) -> None:
    p = sub.add_parser("tune", help="gains found by an optimiser (optuna), robust over the "
                       "plant's variants, locally or on a Dask cluster")
    p.add_argument("scenario", help="scenario params file")
    p.add_argument("--vary", nargs="+", action="extend", default=[],
                   metavar="KEY=LOW:HIGH[:log]", help="controller keys tuned: law.kp=10:500:log "
                   "(every joint alike), law.kp[*]=... (one per joint), law.kd[2]=...")
    p.add_argument("--objective", action="append", default=[], metavar="EXPR",
                   help="[w*]METRIC[:max|sum|mean] + ... of metrics.json's keys, e.g. "
                   "window.rms_error:max + 1e-3*control.total_variation:sum; twice: a Pareto "
                   "front")
    p.add_argument("--robust-vary", action="append", default=[], metavar="KEY=DIST",
                   help="the plant's variants, as robotctl sweep --vary")
    p.add_argument("--variants", type=int, default=8, help="variants per candidate")
    p.add_argument("--robust-stat", default="worst", help="worst or qNN over the variants")
    p.add_argument("--max-limited-share", type=float, default=0.05, help="a candidate whose "
                   "command the limits change in more of the samples fails (default 0.05)")
    p.add_argument("--trials", type=int, default=100, help="candidates (default 100)")
    p.add_argument("--batch", type=int, default=8, help="candidates asked and run at once")
    p.add_argument("--sampler", choices=("tpe", "cmaes", "nsga2"), default="tpe")
    p.add_argument("--held-out", type=int, default=16, help="variants the study never saw, "
                   "shipped against tuned")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler "
                   "(tcp://HOST:8786); default: this machine")
    p.add_argument("--out", default=None, help="study directory (resumed if it holds one)")


def _add_identification_commands(sub) -> None:
    """``excite`` and ``identify``."""
    p = sub.add_parser("excite", help="design an excitation trajectory for a scenario's arm "
                       "(its nominal URDF): a ready scenario tracking it")
    p.add_argument("scenario", help="a scenario with a nominal.kind urdf (its plant, law "
                   "and limits kept)")
    p.add_argument("--out", required=True, help="the scenario written")
    p.add_argument("--period", type=float, default=10.0, help="period [s] (default 10)")
    p.add_argument("--periods", type=int, default=2, help="periods run (default 2)")
    p.add_argument("--harmonics", type=int, default=5, help="L per joint (default 5)")
    p.add_argument("--max-acceleration", type=float, default=6.0, metavar="RAD_S2",
                   help="|q̈| bound per joint (default 6)")
    p.add_argument("--iterations", type=int, default=150, help="optimiser iterations")
    p.add_argument("--force", action="store_true", help="replace --out")
    p = sub.add_parser("identify", help="base parameters and friction of a URDF arm from a "
                       "bag: an identified URDF, a nominal section, a report")
    p.add_argument("bag", help="a bag with joint_states (position; effort, or commands)")
    p.add_argument("--urdf", required=True, help="the arm's URDF (path or package://)")
    p.add_argument("--root", required=True, help="the chain's root link")
    p.add_argument("--tip", required=True, help="the chain's tip link")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--held-out", default=None, metavar="BAG", help="a second run to check "
                   "the prediction on")
    p.add_argument("--scenario", default=None, help="also write this scenario with the "
                   "identified nominal model")
    p.add_argument("--cutoff-hz", type=float, default=10.0, help="low-pass cutoff of "
                   "positions, regressor and torques (default 10 Hz)")
    p.add_argument("--min-speed", type=float, default=0.05, metavar="RAD_S", help="rows of "
                   "a joint slower than this are left out (Coulomb friction near rest)")
    p.add_argument("--force", action="store_true", help="replace an identification in --out")


def _add_tool_commands(sub) -> None:
    """``bag recover``, ``send-trajectory``, ``params`` and ``warm``."""
    p = sub.add_parser("bag", help="bag utilities")
    bag_sub = p.add_subparsers(dest="bag_command", required=True)
    r = bag_sub.add_parser("recover", help="rebuild a bag whose recorder was killed")
    r.add_argument("bag", help="the bag directory")
    r.add_argument("--out", default=None, help="new bag (default: <bag>.recovered)")
    p = sub.add_parser("send-trajectory", help="send a trajectory_msgs/JointTrajectory to a "
                       "running controller (reference kind trajectory)")
    p.add_argument("file", nargs="?", default=None, help="a trajectory file (YAML or CSV, "
                   "docs/trajectories.md; package://robotctl_ros/... or a path)")
    p.add_argument("--joints", nargs="+", default=[], help="the joints --point moves")
    p.add_argument("--point", action="append", default=[], metavar="T:Q1,Q2,...",
                   help="a target: seconds from the start, one position per joint; repeatable")
    p.add_argument("--controller", default="/controller", help="the controller node "
                   "(default /controller: the topic /controller/joint_trajectory)")
    p.add_argument("--stamp", type=float, default=None, metavar="S", help="header.stamp [s]"
                   " (default: the file's, 0 = start on arrival)")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S", help="wait this long "
                   "for the controller and its acknowledgement (default 10)")
    _add_identification_commands(sub)
    _add_tune_command(sub)
    p = sub.add_parser("params", help="print the parameter reference (docs/parameters.md)")
    p.add_argument("kinds", nargs="*", help="only these kinds")
    p = sub.add_parser("warm", help="compile scenarios' kernels into the kernel cache ahead of "
                       "their first run (once per kernel version)")
    p.add_argument("scenarios", nargs="*", help="scenario files (default: every shipped one)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: one "
                   "per core)")
    p.add_argument("--loop", action="store_true", help="only the compiled closed loop "
                   "(robotctl simulate's), in this process, always (what simulate starts in "
                   "the background when a scenario's loop is not compiled yet)")


def parser() -> argparse.ArgumentParser:
    """robotctl's command line."""
    out = argparse.ArgumentParser(prog="robotctl", description=__doc__.split("\n")[0])
    sub = out.add_subparsers(dest="command", required=True)
    for add in (_add_run_commands, _add_sweep_command, _add_analysis_commands,
                _add_tool_commands):
        add(sub)
    return out


#: the commands that are not a run, by name
TOOLS = {"params": _params, "warm": _warm, "report": _report, "compare": _compare,
         "bag": _recover, "sweep": _sweep, "send-trajectory": _send_trajectory,
         "excite": _excite, "identify": _identify, "tune": _tune}


def _dispatch(args) -> int:
    if args.command in TOOLS:
        return TOOLS[args.command](args)
    if args.duration is not None and not args.duration > 0:
        raise ParameterError("--duration", f"must be > 0, got {args.duration}")
    if args.command == "figures":
        return _figures(args)
    return _run(args, ros=args.command == "run")


def main(argv=None) -> int:
    """robotctl: exit status 0 done, 1 the run failed, 2 what was given is wrong, 130
    interrupted."""
    args = parser().parse_args(argv)
    try:
        return _dispatch(args)
    except UsageError as err:                           # what was given (a key, a bag)
        print(f"robotctl: error: {err}", file=sys.stderr)
        return 2
    except (RunInterrupted, KeyboardInterrupt) as err:
        print(f"robotctl: interrupted: {err or 'SIGINT'}; the run is incomplete (its "
              f"directory, where one was made, says so in run.json)", file=sys.stderr)
        return 130
    except (RobotctlError, OSError) as err:             # the run failed
        print(f"robotctl: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
