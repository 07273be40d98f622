"""A sweep and a tune on a Dask cluster of three "hosts": the scheduler and two workers each in
its own network namespace, joined by veth links to a bridge on a private subnet made for the
test (as separate machines are: nothing between them on loopback), this process the client
through the bridge. The table and the tuned candidate are the local ones. Needs root and
iproute2 (skipped otherwise)."""
from __future__ import annotations

import os
import secrets
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import CONFIG, REPO
from robotctl_ros.scenario import load_scenario
from robotctl_ros.sweep.engine import run_sweep
from robotctl_ros.sweep.plan import Plan, parse_vary
from robotctl_ros.tune.commands import setup_of, tune

pytestmark = pytest.mark.compile_heavy
DASK = Path(sys.executable).with_name("dask")


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=30)


class Hosts:
    """Three namespaces on 10.<a>.<b>.0/24 behind a bridge: the scheduler at .1, workers at .2
    and .3, the bridge (this process) at .254."""

    def __init__(self):
        tag = secrets.token_hex(3)
        self.ns = [f"rc{tag}{h}" for h in "swv"]
        self.bridge = f"rcbr{tag}"
        net = f"10.{100 + secrets.randbelow(150)}.{20 + secrets.randbelow(200)}"
        self.ip = [f"{net}.{i}" for i in (1, 2, 3)]
        self.procs: list[subprocess.Popen] = []
        _ip("link", "add", self.bridge, "type", "bridge")
        _ip("addr", "add", f"{net}.254/24", "dev", self.bridge)
        _ip("link", "set", self.bridge, "up")
        for i, (ns, addr) in enumerate(zip(self.ns, self.ip, strict=True)):
            outer, inner = f"{self.bridge}o{i}", f"{self.bridge}i{i}"
            _ip("netns", "add", ns)
            _ip("link", "add", outer, "type", "veth", "peer", "name", inner)
            _ip("link", "set", inner, "netns", ns)
            _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", inner)
            _ip("-n", ns, "link", "set", inner, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
            _ip("link", "set", outer, "master", self.bridge)
            _ip("link", "set", outer, "up")
        self.address = f"tcp://{self.ip[0]}:8786"

    def start(self) -> None:
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        self._run(self.ns[0], [str(DASK), "scheduler", "--host", self.ip[0], "--port", "8786",
                               "--no-dashboard"], env)
        for ns, addr in zip(self.ns[1:], self.ip[1:], strict=True):
            self._run(ns, [str(DASK), "worker", self.address, "--host", addr, "--nthreads",
                           "1", "--no-dashboard", "--no-nanny"], env)

    def _run(self, ns: str, cmd: list[str], env: dict) -> None:
        self.procs.append(subprocess.Popen(["ip", "netns", "exec", ns, *cmd], env=env,
                                           stdout=subprocess.DEVNULL,
                                           stderr=subprocess.DEVNULL))

    def close(self) -> None:
        for p in self.procs:
            p.terminate()
        deadline = time.monotonic() + 10
        for p in self.procs:
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
        for ns in self.ns:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True, timeout=30)


@pytest.fixture
def client():
    if os.geteuid() != 0 or shutil.which("ip") is None or not DASK.exists():
        pytest.skip("needs root, iproute2 and dask's command line (network namespaces)")
    from distributed import Client
    hosts = Hosts()
    try:
        hosts.start()
        with Client(hosts.address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
            hosts_of = {w["host"] for w in c.scheduler_info()["workers"].values()}
            assert hosts_of == set(hosts.ip[1:]), hosts_of     # (the workers' own addresses)
            yield c
    finally:
        hosts.close()


def test_a_sweep_and_a_tune_across_hosts_match_the_local_ones(tmp_path, client):
    scenario = load_scenario(CONFIG / "scara_smc.yaml")
    plan = Plan(scenario, (parse_vary("plant_sim.plant.model.m=scale(0.8,1.2)"),), 16, 7)
    local = run_sweep(plan, tmp_path / "local", 1.0)
    remote = run_sweep(plan, tmp_path / "remote", 1.0, scheduler=client)
    assert remote.equals(local)
    setup = setup_of(scenario, ["law.lam[*]=0.5:30:log", "law.k[*]=5:200:log"],
                     ["window.rms_error:max"], list(plan.varies), 4, "worst", 3.5, 0.05, 0)
    here = tune(setup, tmp_path / "tune_local", trials=16, batch=8, held_out=2)
    there = tune(setup, tmp_path / "tune_remote", trials=16, batch=8, held_out=2,
                 scheduler=client)
    assert there.values == here.values and there.tuned == here.tuned
