"""Test-session isolation for DDS and shared fixtures.

Every test session, and every pytest-xdist worker of one, gets its own ROS_DOMAIN_ID and
discovery limited to localhost, set before any rclpy context exists, so parallel sessions and
workers on one machine never see each other's topics.
"""
from __future__ import annotations

import os
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config"
#: plant kinds that need an optional extra, and the module it installs
EXTRAS = {"mujoco": "mujoco"}


def scenarios(form=lambda p: p):
    """Every config/*.yaml as pytest params (``form(path)`` each), a scenario whose plant
    needs an optional extra that is not installed skipped (the oldest-versions environment has
    no MuJoCo wheel)."""
    import importlib.util

    import yaml
    out = []
    for path in sorted(CONFIG.glob("*.yaml")):
        kind = yaml.safe_load(path.read_text()).get("plant_sim", {}).get(
            "ros__parameters", {}).get("plant", {}).get("kind")
        module = EXTRAS.get(kind)
        missing = module is not None and importlib.util.find_spec(module) is None
        out.append(pytest.param(form(path), id=path.stem, marks=pytest.mark.skipif(
            missing, reason=f"plant '{kind}' needs the extra [{kind}]")))
    return out
sys.path.insert(0, str(REPO))


def dds_domain() -> int:
    """A DDS domain of this test process's own within 50 from ROBOTCTL_TEST_DOMAIN_BASE (1; two
    sessions side by side, as `dev.sh test` runs the oldest-versions subset, use disjoint
    ranges): the session's slot from its pid, or for pytest-xdist workers from the run's id
    that they share, then one domain per worker within the slot."""
    base = int(os.environ.get("ROBOTCTL_TEST_DOMAIN_BASE", "1"))
    worker = os.environ.get("PYTEST_XDIST_WORKER")           # gw0, gw1, ...
    if not worker:
        return base + os.getpid() % 50
    count = int(os.environ["PYTEST_XDIST_WORKER_COUNT"])
    slots = max(1, 50 // count)
    slot = zlib.crc32(os.environ["PYTEST_XDIST_TESTRUNUID"].encode()) % slots
    return base + (slot * count + int(worker[2:])) % 50


os.environ["ROS_DOMAIN_ID"] = str(dds_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# `robotctl simulate` waits for a compiled loop not in the cache rather than stepping per
# sample while a detached process compiles it (test_inner_loop.py tests that, on its own)
os.environ["ROBOTCTL_BACKGROUND_COMPILE"] = "0"


def pytest_collection_modifyitems(items):
    """The claims (the papers' full-length scenarios) and the wall-clock tests are slow as well,
    so that `-m "not slow"`, the quick inner loop, leaves them out; the tests the
    oldest-versions environment runs are marked ``oldest`` (the rule: test/oldest.py)."""
    from oldest import select
    for item in items:
        if item.get_closest_marker("claims") or item.get_closest_marker("wallclock"):
            item.add_marker(pytest.mark.slow)
    for item in select(items):
        item.add_marker(pytest.mark.oldest)


@pytest.fixture
def scenario_file():
    """Path of a config/ scenario by stem."""
    return lambda name: CONFIG / f"{name}.yaml"


@pytest.fixture
def write_yaml(tmp_path):
    """Write YAML text to a temporary params file and return its path."""
    def write(text: str, name: str = "scenario.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


#: the arrays of a RunRecord two loops must agree on bit for bit
RECORD_FIELDS = ("t", "q", "dq", "u", "qd", "dqd", "signals", "outputs", "dq_est")


def assert_records_equal(a, b):
    for field in RECORD_FIELDS:
        x, y = getattr(a, field), getattr(b, field)
        if x is None or y is None:
            assert x is None and y is None, field
            continue
        assert x.shape == y.shape, field
        assert np.array_equal(x, y), f"{field}: max |Δ| {np.abs(x - y).max()}"
    assert a.joint_names == b.joint_names and a.signal_labels == b.signal_labels
    assert a.command_names == b.command_names


def unchecked(scenario, values: dict):
    """The scenario with ``values`` (``node.dotted.key``) set but not validated across nodes:
    for tests of what a run does with values the joint validation refuses up front (a gain
    that throws the plant out of range at once), as nodes started by hand would meet them."""
    from robotctl_ros.scenario import Scenario
    nodes = {node: dict(flat) for node, flat in scenario.nodes.items()}
    for key, value in values.items():
        node, _, rest = key.partition(".")
        nodes[node][rest] = value
    return Scenario(scenario.path, nodes, scenario.run)
