"""What a MuJoCo model must be before it is stepped, and where MuJoCo's warnings go.

MuJoCo's compiler refuses much (a non-positive mass or inertia, an inertia breaking A + B >= C,
a zero axis, an inverted range), each said here in one line with the element it names. What it
compiles that no arm can have is refused after: a non-finite position, axis, range, mass,
inertia, gain or limit anywhere, a negative damping, armature, friction loss or stiffness.
MuJoCo's warnings (a NaN in the XML, a bad acceleration while stepping) go to the logger
``robotctl_ros.mujoco`` (the node's log), never to a ``MUJOCO_LOG.TXT`` in the working
directory; one while loading refuses the model, one while stepping stops the run.
"""
from __future__ import annotations

import logging
from collections import deque

import numpy as np

from robotctl_ros.params import ParameterError

LOG = logging.getLogger("robotctl_ros.mujoco")
#: MuJoCo's latest warnings, oldest first (for the one line that refuses or stops)
WARNINGS: deque[str] = deque(maxlen=20)

#: (MjModel array, the object kind it belongs to, whether it must also be >= 0)
_ARRAYS = (("body_pos", "BODY", False), ("body_quat", "BODY", False),
           ("body_ipos", "BODY", False), ("body_iquat", "BODY", False),
           ("body_mass", "BODY", True), ("body_inertia", "BODY", True),
           ("jnt_pos", "JOINT", False), ("jnt_axis", "JOINT", False),
           ("jnt_range", "JOINT", False), ("jnt_stiffness", "JOINT", True),
           ("dof_damping", "DOF", True), ("dof_armature", "DOF", True),
           ("dof_frictionloss", "DOF", True), ("geom_pos", "GEOM", False),
           ("geom_quat", "GEOM", False), ("geom_size", "GEOM", False),
           ("geom_friction", "GEOM", True), ("actuator_gear", "ACTUATOR", False),
           ("actuator_ctrlrange", "ACTUATOR", False),
           ("actuator_forcerange", "ACTUATOR", False))
#: the warnings a step raises when the state, its acceleration or the command is not a
#: number or huge (MuJoCo then resets the state or zeroes the command, and goes on)
_BAD = ("mjWARN_BADQACC", "mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADCTRL")


def _warned(text: str) -> None:
    line = " ".join(text.split())
    WARNINGS.append(line)
    LOG.warning("MuJoCo: %s", line)


def route_warnings(mj) -> None:
    """MuJoCo's warnings to :data:`LOG` (once per process)."""
    if mj.get_mju_user_warning() is None:
        mj.set_mju_user_warning(_warned)


def one_line(err: Exception) -> str:
    """MuJoCo's error, its element line included, as one line."""
    return "; ".join(part.strip() for part in str(err).strip().splitlines() if part.strip())


def check_loaded(warned_before: int, model_name: str) -> None:
    """Refuse a model whose loading made MuJoCo warn (a NaN in the XML)."""
    new = list(WARNINGS)[warned_before:] if warned_before < len(WARNINGS) else []
    if new:
        raise ParameterError("plant.model", f"'{model_name}': MuJoCo warns: {new[0]}")


def check_physics(mj, m, model_name: str) -> None:
    """Refuse a compiled model with a value no arm has, naming the element and the array."""
    if not (np.isfinite(m.opt.gravity).all() and np.isfinite(m.opt.timestep)):
        raise ParameterError("plant.model", f"'{model_name}': option gravity or timestep is "
                             f"not finite")
    for attr, kind, non_negative in _ARRAYS:
        values = np.asarray(getattr(m, attr))
        if not values.size:
            continue
        rows = values.reshape(values.shape[0], -1)
        bad = ~np.isfinite(rows).all(axis=1)
        if non_negative:
            bad |= (rows < 0).any(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise ParameterError("plant.model", f"'{model_name}': {_name(mj, m, kind, i)} "
                                 f"{attr} = {rows[i].tolist()}: not finite"
                                 + (" or negative" if non_negative else ""))


def _name(mj, m, kind: str, i: int) -> str:
    if kind == "DOF":
        kind, i = "JOINT", int(m.dof_jntid[i])
    name = mj.mj_id2name(m, getattr(mj.mjtObj, f"mjOBJ_{kind}"), i) or f"#{i}"
    return f"{kind.lower()} '{name}'"


def bad_warnings(mj) -> tuple[int, ...]:
    """The indices of :data:`_BAD` in ``MjData.warning`` (looked up once, by the plant)."""
    return tuple(int(getattr(mj.mjtWarning, name)) for name in _BAD)


def bad_count(data, bad: tuple[int, ...]) -> int:
    """How often the warnings ``bad`` have been raised on ``data``."""
    return sum(data.warning[i].number for i in bad)


def bad_step() -> str:
    """What MuJoCo said of a step it found bad (its state, acceleration or command not a
    number or huge: it then resets the state or zeroes the command and goes on)."""
    return WARNINGS[-1] if WARNINGS else "a bad step"
