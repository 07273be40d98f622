"""Test-session isolation for DDS and shared fixtures.

Every test session gets its own ROS_DOMAIN_ID (from the pid) and discovery limited to
localhost, set before any rclpy context exists, so parallel sessions on one machine never see
each other's topics.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config"
sys.path.insert(0, str(REPO))

# (two sessions side by side, as `dev.sh test` runs the oldest-versions subset, use disjoint
# ranges: 1-50 by default, ROBOTCTL_TEST_DOMAIN_BASE for the other)
os.environ["ROS_DOMAIN_ID"] = str(int(os.environ.get("ROBOTCTL_TEST_DOMAIN_BASE", "1"))
                                  + os.getpid() % 50)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)


def pytest_collection_modifyitems(items):
    """The claims run the papers' full-length scenarios: slow as well, so that `-m "not slow"`,
    the quick inner loop, leaves them out."""
    for item in items:
        if item.get_closest_marker("claims"):
            item.add_marker(pytest.mark.slow)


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
