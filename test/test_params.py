"""Schema validation and params-file parsing: every bad input names its dotted key."""
from __future__ import annotations

import pytest

from conftest import CONFIG
from plant_sim.simulator import parse_plant_node
from robotctl_ros.control.loop import parse_controller_node
from robotctl_ros.paramfile import load_params_file
from robotctl_ros.params import ParameterError, describe
from robotctl_ros.scenario import load_scenario

FILES = {name: load_params_file(CONFIG / f"{name}.yaml")
         for name in ("scara_rbfnn_fsmc", "scara_smc")}
GOOD_LAW = {k: v for k, v in FILES["scara_rbfnn_fsmc"]["controller"].items()
            if k != "use_sim_time"}
GOOD_SMC = {k: v for k, v in FILES["scara_smc"]["controller"].items() if k != "use_sim_time"}
GOOD_PLANT = {k: v for k, v in FILES["scara_rbfnn_fsmc"]["plant_sim"].items()
              if k != "use_sim_time"}
AFISMC = {k: v for k, v in load_params_file(CONFIG / "planar_afismc.yaml")["controller"].items()
          if k != "use_sim_time"}


@pytest.mark.parametrize("overrides, key, problem", [
    ({"law.kp_rules": [0, 1, 2]}, r"controller\.law\.kp_rules", r"needs 25 entries .*5×5"),
    ({"law.ki_rules": [9] * 25}, r"controller\.law\.ki_rules", "entries index"),
    ({"law.ks_rules": []}, r"controller\.law\.ks_rules", "at least 1 values"),
    ({"law.ks_rules": [0, 1, 2]}, r"controller\.law\.ks_rules", r"7 entries \(one per s set\)"),
    ({"law.ks_centres": [0.01, 0.0, -0.01, 0.02, 0.03, 0.04, 0.05]},
     r"controller\.law\.ks_centres", "increase strictly"),
    ({"law.ks_bar": [2.0, -1.0, 2.0]}, r"controller\.law\.ks_bar\[1\]", ">= 0"),
    ({"law.ks_bar": [2.0, 2.0]}, r"controller\.law\.ks_bar", "expected 3 values"),
    ({"law.gain_input_half_width": 0.0}, r"gain_input_half_width", "> 0"),
    ({"law.kind": "ismc", "law.kp": [20.0] * 3, "law.ki": [-1.0, 1.0, 1.0],
      "law.ks": [2.0] * 3, "law.phi": 0.01}, r"controller\.law\.ki\[0\]", "> 0"),
    ({"reference.elbow": 0}, r"controller\.reference\.elbow", r"must be \+1 or -1"),
    ({"nominal.kind": "scara"}, r"controller\.nominal\.(m|l|g)", "required"),
])
def test_afismc_params_rejected(overrides, key, problem):
    flat = {k: v for k, v in AFISMC.items() if not (
        overrides.get("law.kind") == "ismc" and k.startswith("law."))}
    with pytest.raises(ParameterError, match=f"{key}.*{problem}"):
        parse_controller_node({**flat, **overrides})


def test_model_based_law_needs_a_nominal_model():
    flat = {k: v for k, v in AFISMC.items() if not k.startswith("nominal.")}
    with pytest.raises(ParameterError, match=r"controller\.nominal\.kind.*'afismc' needs a "
                                             r"nominal model"):
        parse_controller_node(flat)


@pytest.mark.parametrize("overrides, key, problem", [
    ({"law.lam": [2.5, 3.0]}, r"controller\.law\.lam", "expected 3 values"),
    ({"law.lam": [2.5, float("nan"), 1.0]}, r"controller\.law\.lam\[1\]", "finite"),
    ({"law.lam": [2.5, float("inf"), 1.0]}, r"controller\.law\.lam\[1\]", "finite"),
    ({"law.lam": [2.5, -1.0, 1.0]}, r"controller\.law\.lam\[1\]", "> 0"),
    ({"law.eta": "fast"}, r"controller\.law\.eta", "expected a number"),
    ({"law.eta": True}, r"controller\.law\.eta", "expected a number"),
    ({"law.eta": -1.0}, r"controller\.law\.eta", ">= 0"),
    ({"law.k_max": [60.0, 40.0]}, r"controller\.law\.k_max", "expected 3 values"),
    ({"law.rules": [3, 2, 1]}, r"controller\.law\.rules", r"7 entries \(one per input set\)"),
    ({"law.rules": [9, 2, 1, 0, 1, 2, 3]}, r"controller\.law\.rules", "index output_levels"),
    ({"law.rbf_spreads": [0.1, 0.2]}, r"controller\.law\.rbf_spreads", "one spread per"),
    ({"law.rbf_spreads": [0.1, 0.0, 0.2, 0.3, 0.4]}, r"rbf_spreads\[1\]", "> 0"),
    ({"law.lamda": [1.0, 1.0, 1.0]}, r"controller\.law\.lamda", "unknown parameter"),
    ({"law.kind": "pid"}, r"controller\.law\.kind", "unknown control law 'pid'"),
    ({"law.kind": "smc"}, r"controller\.law\.k'", "required"),
    ({"reference.omega": [1.0]}, r"controller\.reference\.omega", "expected 3 values"),
    ({"period_s": 0.0}, r"controller\.period_s", ">= 1e-06"),
    ({"joint_names": "joint1"}, r"controller\.joint_names", "expected a list"),
])
def test_controller_params_rejected(overrides, key, problem):
    with pytest.raises(ParameterError, match=f"{key}.*{problem}"):
        parse_controller_node({**GOOD_LAW, **overrides})


def test_controller_law_kind_must_match_executable():
    with pytest.raises(ParameterError, match=r"law\.kind.*runs 'smc'.*'rbfnn_fuzzy_smc'"):
        parse_controller_node(GOOD_LAW, law_kind="smc")
    no_kind = {k: v for k, v in GOOD_SMC.items() if k != "law.kind"}
    assert parse_controller_node(no_kind, law_kind="smc").law.kind == "smc"


@pytest.mark.parametrize("key", ["law.eta", "law.rules", "reference.omega", "joint_names"])
def test_paper_values_are_required(key):
    """Values a paper gives or the reconstruction proposes have no default in code."""
    with pytest.raises(ParameterError, match=rf"controller\.{key}'?: required"):
        parse_controller_node({k: v for k, v in GOOD_LAW.items() if k != key})


@pytest.mark.parametrize("overrides, key, problem", [
    ({"plant.model.m": [1.0, 0.0, 1.0]}, r"plant_sim\.plant\.model\.m\[1\]", "> 0"),
    ({"plant.model.l": [1.0]}, r"plant_sim\.plant\.model\.l", "expected 2 values"),
    ({"plant.q0": [0.0, 0.0]}, r"plant_sim\.plant\.q0", "expected 3 values"),
    ({"plant.friction.viscous": [1.0, float("nan"), 1.0]}, r"viscous\[1\]", "finite"),
    ({"substeps": 0}, r"plant_sim\.substeps", ">= 1"),
    ({"substeps": 1.5}, r"plant_sim\.substeps", "expected an integer"),
    ({"mode": "fast"}, r"plant_sim\.mode", "one of"),
    ({"period_s": 1.0000005e-3}, r"plant_sim\.period_s", "whole number of nanoseconds"),
    ({"plant.kind": "puma"}, r"plant_sim\.plant\.kind", "unknown plant 'puma'"),
    ({"plant.model.g": None}, r"plant_sim\.plant\.model\.g", "expected a number"),
    ({"plant.mass": 1.0}, r"plant_sim\.plant\.mass", "unknown parameter"),
])
def test_plant_params_rejected(overrides, key, problem):
    with pytest.raises(ParameterError, match=f"{key}.*{problem}"):
        parse_plant_node({**GOOD_PLANT, **overrides})


def test_plant_kind_required():
    with pytest.raises(ParameterError, match=r"plant_sim\.plant\.kind.*missing"):
        parse_plant_node({})


def test_integer_accepted_for_float():
    loop = parse_controller_node({**GOOD_LAW, "law.eta": 10})
    assert loop.law.params.eta == 10.0 and isinstance(loop.law.params.eta, float)


@pytest.mark.parametrize("text, problem", [
    ("plant_sim: [1, 2", "not valid YAML"),
    ("- a\n- b\n", "must map node names"),
    ("plant_sim:\n  parameters: {a: 1}\n", r"plant_sim.*exactly one key, 'ros__parameters'"),
    ("plant_sim:\n  ros__parameters: 3\n", r"plant_sim\.ros__parameters.*mapping"),
    ("plant_sim:\n  ros__parameters:\n    plant:\n      q0: [1, 2.0, 3]\n",
     r"plant\.q0.*mixes integers and floats"),
    ("plant_sim:\n  ros__parameters:\n    plant:\n      q0: [[1.0], [2.0]]\n",
     r"plant\.q0.*1-D"),
    ("plant_sim:\n  ros__parameters:\n    period_s:\n", r"period_s.*has no value"),
])
def test_malformed_params_file(write_yaml, text, problem):
    with pytest.raises(ParameterError, match=problem):
        load_params_file(write_yaml(text))


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="no such params file"):
        load_params_file(tmp_path / "nope.yaml")


def test_wildcard_applies_to_every_node(write_yaml):
    nodes = load_params_file(write_yaml(
        "/**:\n  ros__parameters:\n    use_sim_time: true\n"
        "/plant_sim:\n  ros__parameters:\n    substeps: 2\n"
        "controller:\n  ros__parameters:\n    law:\n      kind: smc\n"))
    assert nodes == {"plant_sim": {"use_sim_time": True, "substeps": 2},
                     "controller": {"use_sim_time": True, "law.kind": "smc"}}


@pytest.mark.parametrize("edit, problem", [
    (("controller:\n  ros__parameters:\n    period_s: 0.001",
      "controller:\n  ros__parameters:\n    period_s: 0.002"), r"controller\.period_s.*differs"),
    (("joint_names: [joint1, joint2, joint3]\n    reference",
      "joint_names: [joint1, joint2, wrist]\n    reference"), r"controller\.joint_names.*wrist"),
    (("robotctl:\n  ros__parameters:", "robotctl:\n  ros__parameters:\n    speed: 1.0"),
     r"robotctl\.speed.*unknown"),
    (("robotctl:", "estimator:\n  ros__parameters: {a: 1}\nrobotctl:"),
     r"estimator.*unknown node section"),
    (("reach_band: [0.02]", "reach_band: [0.02, 0.02]"), r"robotctl\.reach_band.*give 1 or 3"),
])
def test_scenario_cross_checks(scenario_file, write_yaml, edit, problem):
    text = scenario_file("scara_rbfnn_fsmc").read_text()
    assert edit[0] in text
    with pytest.raises(ParameterError, match=problem):
        load_scenario(write_yaml(text.replace(edit[0], edit[1])))


def test_describe_lists_units_and_defaults():
    from robotctl_ros.control.rbfnn_fuzzy_smc import RbfnnFuzzySmcParams
    infos = {i.name: i for i in describe(RbfnnFuzzySmcParams, "law.")}
    assert repr(infos["law.lam"].default) == "required"
    assert "[1/s]" in infos["law.lam"].description
    assert infos["law.lam"].constraints == "> 0, >= 1 values"
    loop = parse_controller_node(GOOD_LAW)
    values = {i.name: i.default for i in describe(loop.law.params, "law.")}
    assert values["law.lam"] == (2.5, 3.0, 14.0)



@pytest.mark.parametrize("scenario, old, new", [
    ("flexible_pd", "kv", "kd"),
    ("puma_fs_impedance", "k_p", "kp"), ("puma_fs_impedance", "k_d", "kd"),
    ("puma_fs_impedance", "M_r", "M_d"), ("puma_fs_impedance", "B_r", "D_d"),
    ("puma_fs_impedance", "K_r", "K_d"),
    ("puma_voltage_impedance", "B_r", "D_d"), ("puma_voltage_impedance", "K_r", "K_d"),
    ("two_link_rigid_impedance", "K_p", "kp"), ("two_link_flexible_impedance", "K_p", "kp"),
])
def test_an_earlier_key_is_refused_naming_its_new_one(scenario, old, new):
    """One name per concept (docs/parameters.md, symbols and keys): a scenario written for
    the earlier key gets one line naming the key to set instead."""
    flat = load_params_file(CONFIG / f"{scenario}.yaml")["controller"]
    flat = {k: v for k, v in flat.items() if k != "use_sim_time"}
    flat[f"law.{old}"] = flat.pop(f"law.{new}")
    with pytest.raises(ParameterError, match=rf"controller\.law\.{old}': renamed: set "
                                             rf"law\.{new} instead") as err:
        parse_controller_node(flat)
    assert "\n" not in str(err.value)


def test_the_symbols_table_names_every_renamed_key_and_only_schema_keys():
    from robotctl_ros.control import LAWS
    from robotctl_ros.paramdoc import symbols
    rows = [r for r in symbols() if r.startswith("| `")]
    keys = {(r.split("|")[1].strip(" `"), r.split("|")[2].strip(" `")) for r in rows}
    for kind in LAWS.names():
        params = LAWS.get(kind).Params
        names = {i.name for i in describe(params, "law.")}
        assert {k for law, k in keys if law == kind} <= names, kind
        for old, new in getattr(params, "RENAMED", {}).items():
            assert (kind, f"law.{new}") in keys and old not in {n[4:] for n in names}, kind
    # the PD gains are kp / kd in every law that has them
    gains = {k for _, k in keys if k in ("law.kp", "law.kd", "law.kv", "law.k_p", "law.K_p")}
    assert gains == {"law.kp", "law.kd"}


def test_a_yaml_alias_bomb_is_refused_at_once_in_one_line(tmp_path):
    """A "billion laughs" params file: refused at its first alias, before any expansion."""
    import time
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 10)]
    path = tmp_path / "bomb.yaml"
    path.write_text("controller:\n  ros__parameters:\n" + "".join(
        f"    {line}\n" for line in lines))
    start = time.monotonic()
    with pytest.raises(ParameterError, match=r"line 4: the alias \*a0 is refused") as err:
        load_params_file(path)
    assert time.monotonic() - start < 1.0 and "\n" not in str(err.value)
