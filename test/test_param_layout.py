"""Packed parameters declared once (robotctl_ros.kernels.layout): the layout's own contract, and
for every shipped scenario, that each field its law, plant, nominal and true model, reference,
observer and safety layer pack is one its kernels read: perturbing that field alone (through the
layout, nothing else) moves what the kernels compute. A kernel reading a field at another
field's offset, or a field packed that nobody reads, fails here."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import scenarios
from robotctl_ros.control.limits import CommandLimits, pack
from robotctl_ros.kernels.layout import ParamField, ParamLayout
from robotctl_ros.kernels.safety import (
    SAFETY,
    approach,
    limit_command,
    safety_parts,
    state_beyond_limits,
)
from robotctl_ros.scenario import load_scenario

CONFIG = Path(__file__).resolve().parents[1] / "config"
SCENARIOS = scenarios(lambda p: p.name)

def _always(view) -> bool:
    return True


#: fields the probes below cannot move, why, and when (a test of the owning layout's values):
#: everything else must move
UNREACHED = {
    ("rbfnn_fuzzy_smc", "M"): ("a count the sizes of α, σ, θ fix (packed so the kernel needs no "
                               "division): changed alone, the kernel would read past them",
                               _always),
    ("mamdani", "hw2"): ("a one-input system has no second input's triangles",
                         lambda v: v["c2"].size == 0),
    ("absmc", "kb2"): ("read by the barrier form only", lambda v: v["form"][0] == 0.0),
    ("absmc", "cancel_coupling"): ("read by the barrier form only, and off in the scenarios",
                                   _always),
    ("ismc", "adaptive"): ("ISMC packs no tuners: set, the flag would make the kernel read "
                           "past them", lambda v: v["adaptive"][0] == 0.0),
    ("ismc", "Phi"): ("read by ISMC's sat(s/Φ) only", lambda v: v["adaptive"][0] != 0.0),
    ("ismc", "kp"): ("fixed K_p: ISMC only", lambda v: v["adaptive"][0] != 0.0),
    ("ismc", "ki"): ("fixed K_i: ISMC only", lambda v: v["adaptive"][0] != 0.0),
    **{("ismc", f): ("the tuners: AFISMC only", lambda v: v["adaptive"][0] == 0.0)
       for f in ("kp_offset", "kp_scale", "ki_offset", "ki_scale", "kp_tuner", "ki_tuner",
                 "ks_tuner")},
    **{(arm, f): ("the friction's time term is off (F_t sin(ω_f t) with F_t or ω_f zero)",
                  lambda v: not (v["F_t"].any() and v["omega_f"][0]))
       for arm in ("scara_plant", "planar3_plant") for f in ("F_t", "omega_f")},
    **{(arm, "omega_d"): ("the disturbance is off (D = 0)", lambda v: not v["D"].any())
       for arm in ("scara_plant", "planar3_plant")},
    ("joint_via_points", "times"): ("a spline that holds one posture (the trajectory "
                                    "reference before any trajectory): its times change "
                                    "nothing", lambda v: not v["coefficients"].any()),
    ("puma_pmdc_plant", "x_e"): ("the wall acts in contact only; the probe is in free space",
                                 _always),
    ("puma_pmdc_plant", "k_e"): ("the wall acts in contact only; the probe is in free space",
                                 _always),
    **{("puma560_model", f): ("the task-space laws read the nominal kinematics only",
                              _always) for f in ("m", "r_c", "inertia", "g")},
    ("fs_impedance", "harmonics"): ("a count that sizes the law state (its layout checks it)",
                                    _always),
    ("ismc", "work_at"): ("where the nominal model's scratch starts: the planar arm's "
                          "inverse dynamics use none", _always),
    ("fs_impedance", "k_q"): ("the effort form's joint damping", lambda v: v["effort"][0] == 0),
    ("fs_impedance", "effort"): ("the effort form adds ĝ (none without inverse dynamics: "
                                 "the PUMA's kinematics) and k_q q̇ (k_q = 0)",
                                 lambda v: v["effort"][0] == 0 and v["k_q"][0] == 0),
    ("urdf_plant", "n"): ("the joint count the per-joint fields are found by: changed alone, "
                          "the kernels would read past them", _always),
    **{("urdf_plant", f): ("the end stops act beyond the URDF's limits only; the probe is "
                           "inside them (test_urdf_arm.py checks them)", _always)
       for f in ("k_stop", "c_stop", "lower", "upper")},
    **{("urdf_plant", f): ("the plane acts in contact only; the probe is in free space "
                           "(test_urdf_arm.py checks it)", _always)
       for f in ("contact", "plane_point", "plane_normal", "k_e", "c_e")},
    ("flexible_impedance", "G"): ("the lqr τ2's gain: lqr only", lambda v: v["tau2"][0] != 2),
    ("flexible_impedance", "K_d_inv"): ("the lqr τ2's: lqr only", lambda v: v["tau2"][0] != 2),
    ("flexible_impedance", "tau2"): ("τ2 acts on the link rows: none in the rigid baseline",
                                     lambda v: v["flexible"][0] == 0.0),
    ("flexible_impedance", "det_min"): ("a threshold; the probes are far from singular",
                                        _always),
    ("flexible_impedance", "K_v"): ("the scalar τ2's: scalar only", lambda v: v["tau2"][0] != 1),
    ("flexible_impedance", "epsilon"): ("the scalar τ2's", lambda v: v["tau2"][0] != 1),
    **{("flexible_impedance", f): ("the link rows: the flexible law only",
                                   lambda v: v["flexible"][0] == 0.0)
       for f in ("Lambda2", "K_ee_inv")},
}
#: a nested model's fields a law cannot move, by the law's values
UNREACHED_NESTED = {
    **{("flexible_impedance", "two_link_flexible_model", f): (
        "the rigid baseline sees no modes", lambda v: v["flexible"][0] == 0.0)
       for f in ("phi1", "phi2")},
    **{("flexible_impedance", "two_link_flexible_model", f): (
        "the tips' mode shapes: the plant's deflection outputs only", _always)
       for f in ("phi1_l1", "phi2_l2")}}


# -- the layout itself ---------------------------------------------------------------------------
LAYOUT = ParamLayout("example", ParamField("k", "joint", "gain"),
                     ParamField("c", "any", "centres"), ParamField("a", 1, "slope"))


def test_a_packed_vector_carries_the_offsets_of_its_fields():
    p = LAYOUT.pack(2, k=[1.0, 2.0], a=3.0, c=[4.0, 5.0, 6.0])
    assert p[:4].tolist() == [4, 6, 9, 10]           # the header: where each field starts, the end
    view = LAYOUT.view(p)
    assert view["k"].tolist() == [1, 2] and view["a"].tolist() == [3] and \
        view["c"].tolist() == [4, 5, 6]
    view["a"][0] = 9.0                                # a view: writes p
    assert p[9] == 9.0
    assert LAYOUT.at.k == 0 and LAYOUT.at.a == 2 and LAYOUT.header == 4


def test_a_per_joint_layout_has_offsets_linear_in_the_joints_and_no_header():
    joint = ParamLayout("joint", ParamField("s", 1, ""), ParamField("k", "joint", ""),
                        ParamField("m", 2, ""), ParamField("g", "joint", ""))
    assert joint.per_joint_form and joint.header == 0
    assert joint.base == (0, 1, 1, 3) and joint.per_joint == (0, 0, 1, 1)
    p = joint.pack(3, s=9, k=[1, 2, 3], m=[4, 5], g=[6, 7, 8])
    assert p.tolist() == [9, 1, 2, 3, 4, 5, 6, 7, 8]
    assert joint.view(p)["g"].tolist() == [6, 7, 8]   # (n found from the size)
    with pytest.raises(ValueError, match="joint: not a packed vector of this layout"):
        joint.view(np.zeros(4))
    tail = ParamLayout("tail", ParamField("k", "joint", ""), ParamField("t", "any", ""))
    p = tail.pack(2, k=[1, 2], t=[3, 4, 5])
    assert tail.per_joint_form and tail.view(p, 2)["t"].tolist() == [3, 4, 5]
    with pytest.raises(TypeError, match="tail: its last field 't' has any size"):
        tail.view(p)


def test_a_fixed_layout_has_constant_offsets_and_no_header():
    fixed = ParamLayout("fixed", ParamField("a", 2, ""), ParamField("b", 1, ""))
    assert fixed.fixed and fixed.offsets == (0, 2) and fixed.size == 3
    assert fixed.pack(a=[1, 2], b=3).tolist() == [1, 2, 3]
    with pytest.raises(ValueError, match="fixed: 3 packed values expected"):
        fixed.view(np.zeros(4))


@pytest.mark.parametrize("values, message", [
    (dict(k=[1.0], a=1.0, c=[]), "field 'k' needs 2 values, got 1"),
    (dict(k=[1.0, 2.0], a=[1.0, 2.0], c=[]), "field 'a' needs 1 values, got 2"),
    (dict(k=[1.0, 2.0], c=[]), r"fields not given: \['a'\]"),
    (dict(k=[1.0, 2.0], a=1.0, c=[], d=1.0), r"not fields: \['d'\]"),
])
def test_packing_names_the_field_that_does_not_fit(values, message):
    with pytest.raises((ValueError, TypeError), match=message):
        LAYOUT.pack(2, **values)


def test_a_vector_of_another_layout_is_refused():
    with pytest.raises(ValueError, match="example: the header"):
        LAYOUT.view(np.arange(12.0))
    with pytest.raises(ValueError, match="its header alone has 4 entries"):
        LAYOUT.view(np.zeros(2))


def test_fields_are_named_once():
    with pytest.raises(TypeError, match=r"named twice: \['a'\]"):
        ParamLayout("x", ParamField("a", 1, ""), ParamField("a", 2, ""))
    with pytest.raises(TypeError, match="size must be"):
        ParamField("a", -1, "")


# -- every shipped layout against its kernels ---------------------------------------------------
#: fields holding indices into another field: perturbed only by rolling them (in range)
INDICES = {("mamdani", "rules"), ("mamdani", "first"), ("mamdani", "last")}


def perturbations(owner: ParamLayout, name: str, values: np.ndarray):
    """Other values of a field: changed by 10 % (and 1e-3, for zeros); a 0/1 flag flipped;
    indices rolled."""
    v = np.asarray(values, dtype=float)
    if (owner.name, name) in INDICES:
        yield np.roll(v, 1)
        return
    yield v * 1.1 + 1e-3
    if np.all(np.isin(v, (0.0, 1.0))):
        yield 1.0 - v


def fields(layout: ParamLayout, p: np.ndarray, n: int, path: str = ""):
    """(label, owning layout, field name, its view in p) for every field, the fields of a
    nested packed vector (a model, a tuner) in its place, labelled ``field.sub``."""
    for f in layout.fields:
        view = layout.view(p, n)[f.name]
        if f.nested is not None and view.size:
            yield from fields(f.nested, view, n, f"{path}{f.name}.")
        else:
            yield f"{path}{f.name}", layout, f.name, view


def check_every_field_moves(layout, p, n, outputs):
    """Perturb each field of p (alone, in a copy; a nested vector's fields, never its header)
    and require ``outputs(p)`` to change for one of its :func:`perturbations` (each stays in
    the range the kernels index safely: a wrong index would write out of bounds)."""
    base = outputs(p)
    assert np.isfinite(base).any()
    unmoved = []
    for label, owner, name, view in fields(layout, p, n):
        if not view.size:                # (an empty field: nothing to read)
            continue
        owner_view = owner.view(_owner_vector(layout, p, n, label), n)
        why = UNREACHED.get((owner.name, name))
        if why is not None and why[1](owner_view):
            continue
        why = UNREACHED_NESTED.get((layout.name, owner.name, name))
        if why is not None and why[1](layout.view(p, n)):
            continue
        for other in perturbations(owner, name, view):
            q = p.copy()
            next(v for lab, _, _, v in fields(layout, q, n) if lab == label)[:] = other
            try:
                with np.errstate(all="ignore"):
                    moved = outputs(q)
            except ArithmeticError:      # (a zero divisor: read, and it mattered)
                break
            if not np.array_equal(base, moved, equal_nan=True):
                break
        else:
            unmoved.append(label)
    assert not unmoved, f"{layout.name}: the kernels read nothing of {unmoved}"


def _owner_vector(layout: ParamLayout, p: np.ndarray, n: int, label: str) -> np.ndarray:
    """The packed vector of the layout that owns the field ``label`` (p, or a nested one)."""
    for part in label.split(".")[:-1]:
        nested = next(f.nested for f in layout.fields if f.name == part)
        p, layout = layout.view(p, n)[part], nested
    return p


def pattern(n: int, scale: float) -> np.ndarray:
    return scale * np.array([(-1) ** i * (1 + 0.3 * i) for i in range(n)])


@pytest.fixture(scope="module", params=SCENARIOS)
def scenario(request):
    return load_scenario(CONFIG / request.param)


def test_the_law_reads_every_field_it_packs(scenario):
    loop = scenario.controller()
    law, ref = loop.law, loop.reference
    if law.param_layout is None:
        pytest.skip(f"law '{law.kind}' has no kernel")
    n, m = law.n, ref.size
    t = 0.37 if m == n else 0.0      # (a task-space law's probe starts where the plant does)
    desired = ref.sample(t)
    near_rate = np.zeros(n)
    if ref.relative:                         # offsets from the first posture
        near = np.zeros(n)
    elif m == n:                             # a joint-space law: near the reference
        near, near_rate = desired.q, desired.dq
    else:                                    # a task-space law: near the plant's start
        near = np.array(scenario.plant()[1].initial_state()[:n])
    effort, wrench = pattern(n, 0.3), 1e-3 * np.array([1.0, -0.5, 0.2, 0.1, 0.05, -0.02])

    def outputs(p):
        out = []
        for k in range(8):      # a few samples near, then far (saturating): what acts through
            if k % 4 == 0:      # z acts too
                z = np.array(law.initial_state(), dtype=float)
                scale = 1e-4 if k == 0 else 0.3
                q, dq = near + pattern(n, scale), near_rate + pattern(n, 2 * scale)
            z_next, u = np.full(law.state_size, np.nan), np.full(n, np.nan)
            signals = np.full(len(law.signal_labels), np.nan)
            status = law.step_kernel(t + 1e-3 * k, z, q, dq, effort * (1 + 0.1 * k), wrench,
                                     desired.q, desired.dq, desired.ddq, p,
                                     np.zeros(max(law.work_size, 1)), z_next, u, signals)
            out += [[status], u, z_next, signals]
            z = z_next
        return np.concatenate([np.asarray(o, dtype=float) for o in out])

    check_every_field_moves(law.param_layout, law.pack().copy(), n, outputs)


def test_the_plant_reads_every_field_it_packs(scenario):
    _, plant = scenario.plant()
    if plant.param_layout is None:
        pytest.skip(f"plant '{plant.kind}' has no kernel")
    x = np.array(plant.initial_state(), dtype=float)
    x = x + pattern(x.size, 0.01)
    u_small = pattern(plant.n, 2.0 if plant.input_kind == "voltage" else 0.5)
    n_out = len(plant.output_labels)

    def outputs(p):
        out = []
        for t, u in ((t, u) for t in np.linspace(0.0, scenario.run.duration_s, 41)
                     for u in (u_small, 1e3 * u_small)):     # (a large one: saturation)
            w = np.zeros(max(plant.work_size, 1))
            d = np.empty(x.size)
            plant.derivative_kernel(t, x, u, p, w, d)
            out.append(d)
            if plant.sensors_kernel is not None:
                q, dq, e, wr = (np.empty(plant.n), np.empty(plant.n), np.empty(plant.n),
                                np.empty(6))
                plant.sensors_kernel(t, x, u, p, w, q, dq, e, wr)
                out += [q, dq, e, wr]
            if plant.outputs_kernel is not None and n_out:
                o = np.empty(n_out)
                plant.outputs_kernel(t, x, p, w, o)
                out.append(o)
        return np.concatenate(out)

    check_every_field_moves(plant.param_layout, plant.pack().copy(), plant.n, outputs)


def test_the_reference_reads_every_field_it_packs(scenario):
    ref = scenario.controller().reference
    if not ref.param_layout.fields:
        assert ref.pack().size == 0
        return

    def outputs(p):
        out = []
        for t in np.linspace(0.0, scenario.run.duration_s, 23):
            qd, dqd, ddqd = np.empty(ref.size), np.empty(ref.size), np.empty(ref.size)
            ref.sample_kernel(t, p, qd, dqd, ddqd)
            out += [qd, dqd, ddqd]
        return np.concatenate(out)

    check_every_field_moves(ref.param_layout, ref.pack().copy(), ref.size, outputs)


def test_the_observer_reads_every_field_it_packs():
    scenario = load_scenario(CONFIG / "flexible_pd_observer.yaml")
    observer = scenario.observer()
    n = observer.n
    x1_0, x1 = pattern(n, 0.01), pattern(n, 0.012)

    def outputs(p):
        x_hat = np.array(observer.params.x_hat0, dtype=float) + pattern(2 * n, 0.001)
        observer.advance_kernel(1e-3, x1_0, x1, 0.4, p, x_hat, np.zeros((8, 2 * n)))
        return x_hat

    check_every_field_moves(observer.param_layout, observer.pack().copy(), n, outputs)


def test_the_safety_layer_reads_every_field_it_packs():
    n = 3
    pc = pack(CommandLimits((5.0, 5.0, 5.0), (100.0, 100.0, 100.0), (-1.0, -1.0, -1.0),
                            (1.0, 1.0, 1.0), 0.0, (2.0, 2.0, 2.0)), n, 0.5, True)

    def outputs(p):
        out = []
        zero = np.zeros(n)
        for q, dq in ((zero, zero), (np.array([0.0, -1.05, 0.0]), zero),     # just beyond one
                      (np.array([0.0, 0.0, 1.05]), zero), (zero, np.array([0.0, 0.0, 2.1]))):
            out.append([state_beyond_limits(q, dq, p)])
        qd, dqd, ddqd = pattern(n, 0.3), pattern(n, 0.1), pattern(n, 0.05)
        approach(0.2, p, pattern(n, 0.1), qd, dqd, ddqd)
        u = pattern(n, 5.05)
        out += [qd, dqd, ddqd]
        for u_prev in (pattern(n, 1.0), pattern(n, 4.99)):    # the rate acts, then the effort
            u = pattern(n, 5.05)
            out += [[limit_command(u, u_prev, p, 1e-3)], u]
        out.append(np.array(safety_parts(p, n), dtype=float))
        return np.concatenate([np.asarray(o, dtype=float) for o in out])

    check_every_field_moves(SAFETY, pc.copy(), n, outputs)
