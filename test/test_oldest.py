"""The rule that picks what the oldest-versions environment runs (test/oldest.py,
docs/testing.md): the cover takes every plant kind and kernel module of the shipped
scenarios, and the selection keeps one per plant kind of each per-scenario test."""
from __future__ import annotations

from types import SimpleNamespace

import oldest

from conftest import CONFIG


def test_the_cover_takes_every_plant_kind_and_kernel_module():
    shipped = sorted(CONFIG.glob("*.yaml"))
    everything = set().union(*(oldest.features(p) for p in shipped))
    taken = set().union(*(oldest.features(CONFIG / f"{s}.yaml") for s in oldest.cover()))
    assert taken == everything
    assert {"plant kind urdf", "plant kind scara", "plant kind flexible_link",
            "robotctl_ros.kernels.chain", "robotctl_ros.kernels.sliding"} <= taken
    assert len(oldest.cover()) < len(shipped) / 2


def _item(module: str, name: str, params: dict | None = None, slow: bool = False):
    return SimpleNamespace(
        fspath=f"/x/{module}", originalname=name,
        callspec=SimpleNamespace(params=params) if params is not None else None,
        get_closest_marker=lambda marker: slow and marker == "slow")


def test_one_per_plant_kind_in_the_per_kind_modules_and_nothing_outside_the_api_ones():
    runs = [_item("test_lockstep_ros.py", "test_lockstep", {"name": stem})
            for stem in ("scara_smc", "scara_rbfnn_fsmc", "ur5e_pd_gravity",
                         "panda_computed_torque", "planar_ismc")]
    others = [_item("test_params.py", "test_a"), _item("test_params.py", "test_b", slow=True),
              _item("test_tune.py", "test_tuned", {"name": "scara_smc"}),
              _item("test_managed_nodes.py", "test_stamps", {"name": "scara_smc"}),
              _item("test_sweep.py", "test_cli")]
    picked = oldest.select(runs + others)
    names = {(i.originalname, (i.callspec.params["name"] if i.callspec else None))
             for i in picked}
    # the cover's SCARA (scara_rbfnn_fsmc), the URDF kind's first (no cover one given), planar
    assert names == {("test_lockstep", "scara_rbfnn_fsmc"), ("test_lockstep", "ur5e_pd_gravity"),
                     ("test_lockstep", "planar_ismc"), ("test_a", None)}
