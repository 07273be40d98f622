"""``robotctl warm``: the shipped scenarios' kernels compiled into the kernel cache before their
first run (``scripts/dev.sh`` sets up with it), so that the first ``robotctl simulate`` or
``run`` of each loads compiled code instead of compiling it (5-25 s a scenario here).

Per scenario, in a pool of worker processes (one per core by default): two samples per sample,
as the nodes and ``robotctl run`` step it (the plant's, law's, reference's and observer's
kernels), and two samples of the compiled closed loop ``robotctl simulate`` runs (where the
scenario has one). Done once per kernel version: a marker in the cache directory
(:func:`robotctl_ros.kernels.cache_dir`, named by the scenarios' contents) makes the next
call return at once; a scenario whose plant needs an extra that is not installed is skipped,
said so.

:func:`in_background` starts ``robotctl warm --loop SCENARIO`` (the compiled closed loop
alone) as a detached low-priority process: what ``robotctl simulate`` does when a scenario's
loop is not in the cache yet (an edited law), stepping that run per sample meanwhile.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from robotctl_ros.params import ParameterError

#: per scenario: (name, seconds, what was compiled or why it was skipped)
Result = tuple[str, float, str]


def warm_one(path: str) -> Result:
    """Compile the scenario file ``path``'s kernels (into the kernel cache)."""
    from robotctl_ros.compiled import unsupported
    from robotctl_ros.runner import simulate
    from robotctl_ros.scenario import load_scenario
    t0 = time.perf_counter()
    name = Path(path).stem
    try:
        scenario = load_scenario(path)
        sim, _ = scenario.plant()
        two = 2 * sim.period_s
        simulate(scenario, two, per_sample=True)
        why = unsupported(scenario)
        if why is None:
            simulate(scenario, two)
        what = "per-sample kernels" + (f" (no compiled loop: {why})" if why else
                                       " and the compiled loop")
    except (ImportError, ParameterError) as err:   # (an optional plant engine not installed)
        what = f"skipped: {str(err).splitlines()[0]}"
    return name, time.perf_counter() - t0, what


def warm_loop(path: str) -> Result:
    """Compile the scenario file ``path``'s closed loop (what ``robotctl simulate`` runs),
    and the kernels its interpreted per-sample run calls (what the next edit's run calls
    meanwhile); then release the background lock of :func:`in_background`."""
    from robotctl_ros.compiled import CompiledLoop
    from robotctl_ros.kernels.bind import interpreting
    from robotctl_ros.runner import simulate
    from robotctl_ros.scenario import load_scenario
    t0 = time.perf_counter()
    lock = _lock(Path(path))     # (named now: the file may be edited while this compiles)
    try:
        scenario = load_scenario(path)
        loop = CompiledLoop(scenario)
        loop.run_rows(2)
        with interpreting():
            simulate(scenario, 2 * loop.sim_params.period_s, per_sample=True)
    finally:
        lock.unlink(missing_ok=True)
    return Path(path).stem, time.perf_counter() - t0, "the compiled loop"


def _lock(path: Path) -> Path:
    """The file holding the pid of the background compile of this scenario file's loop."""
    from robotctl_ros.kernels import cache_dir
    key = hashlib.sha256(str(path.resolve()).encode() + path.read_bytes()).hexdigest()[:16]
    return cache_dir() / f"compiling-{key}.pid"


def in_background(path: Path) -> str:
    """Start compiling the scenario file ``path``'s closed loop in a detached process at the
    lowest priority (unless one is at it already); what was done, in words."""
    lock = _lock(path)
    try:
        pid = int(lock.read_text())
        os.kill(pid, 0)
        return f"compiling it in the background already (pid {pid})"
    except (OSError, ValueError):
        pass
    lock.parent.mkdir(parents=True, exist_ok=True)
    log = lock.with_suffix(".log")
    with open(log, "w") as out:
        proc = subprocess.Popen(
            ["nice", "-n", "19", sys.executable, "-m", "robotctl_ros.cli", "warm", "--loop",
             str(path)], stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
            start_new_session=True)
    lock.write_text(str(proc.pid))
    return f"compiling it in the background for the next run (pid {proc.pid}, log {log})"


def marker(paths: list[Path]) -> Path:
    """The file that says these scenarios are compiled for this kernel version."""
    from robotctl_ros.kernels import cache_dir, source_hash
    h = hashlib.sha256(source_hash().encode())
    for p in sorted(paths):
        h.update(p.name.encode() + p.read_bytes())
    return cache_dir() / f"warm-{h.hexdigest()[:16]}"


def warm(paths: list[Path], jobs: int | None = None, say=print) -> list[Result]:
    """Compile the kernels of the scenario files ``paths`` in ``jobs`` processes (default:
    one per core); nothing to do if done already for this kernel version."""
    done = marker(paths)
    if done.exists():
        say(f"robotctl warm: {len(paths)} scenarios already compiled ({done.parent})")
        return []
    jobs = jobs or os.cpu_count() or 1
    t0 = time.perf_counter()
    results = []
    say(f"robotctl warm: compiling the kernels of {len(paths)} scenarios on {jobs} cores "
        f"into {done.parent} (once per kernel version)")
    # (spawned, not forked: a fork of a process whose DDS or numba threads run can crash)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        for name, seconds, what in pool.map(warm_one, [str(p) for p in paths]):
            say(f"  {name}: {what} ({seconds:.1f} s)")
            results.append((name, seconds, what))
    done.parent.mkdir(parents=True, exist_ok=True)
    done.write_text("".join(f"{n}\t{s:.1f}\t{w}\n" for n, s, w in results))
    say(f"robotctl warm: done in {time.perf_counter() - t0:.1f} s")
    return results
