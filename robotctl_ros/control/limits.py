"""The controller's limits (``limits.*``) and soft start (``approach_s``), around any law: what
a careful integrator of a real arm puts between a law and the actuators. The per-sample work is
:mod:`robotctl_ros.kernels.safety`; this module declares, validates and packs it, and words
what it finds."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotctl_ros.control.base import ControlLawError
from robotctl_ros.kernels.safety import SAFETY
from robotctl_ros.params import ParameterError, spec


class LimitExceeded(ControlLawError):
    """The measured state is beyond a soft position or velocity limit: the controller sends its
    safe command once and deactivates (offline, the run stops with this error)."""


@dataclass(frozen=True)
class CommandLimits:
    """Per joint, each empty (no limit) or one value per joint."""

    effort: tuple[float, ...] = spec((), "actuator limit |u_i| on the law's command, per joint "
                                     "(V for a law that commands voltage); empty: none",
                                     unit="N·m, N or V", low=0.0, strict_low=True)
    effort_rate: tuple[float, ...] = spec((), "slew limit |u_i(k) - u_i(k-1)| / period_s, per "
                                          "joint (from 0 at activation); empty: none",
                                          unit="N·m/s, N/s or V/s", low=0.0, strict_low=True)
    position_lower: tuple[float, ...] = spec((), "soft lower position limit per joint: a "
                                             "measured q below it (+ position_margin) sends "
                                             "the safe command and deactivates; empty: none",
                                             unit="rad or m")
    position_upper: tuple[float, ...] = spec((), "soft upper position limit per joint (- "
                                             "position_margin); empty: none", unit="rad or m")
    position_margin: float = spec(0.0, "how far inside position_lower/upper the controller "
                                  "already stops", unit="rad or m", low=0.0)
    velocity: tuple[float, ...] = spec((), "soft limit |q̇_i| per joint: beyond it the safe "
                                       "command and deactivation; empty: none",
                                       unit="rad/s or m/s", low=0.0, strict_low=True)

    def check_sizes(self, n: int, section: str) -> None:
        """Every given limit has n values, lower below upper (margin included)."""
        for name in ("effort", "effort_rate", "position_lower", "position_upper", "velocity"):
            values = getattr(self, name)
            if values and len(values) != n:
                raise ParameterError(f"{section}.{name}", f"expected {n} values (one per "
                                     f"joint) or none, got {len(values)}")
        if bool(self.position_lower) != bool(self.position_upper):
            missing = "upper" if self.position_lower else "lower"
            raise ParameterError(f"{section}.position_{missing}",
                                 "give both position_lower and position_upper, or neither")
        for i, (lo, hi) in enumerate(zip(self.position_lower, self.position_upper,
                                         strict=True)):
            if not lo + self.position_margin < hi - self.position_margin:
                raise ParameterError(f"{section}.position_lower[{i}]", f"{lo} with margin "
                                     f"{self.position_margin} is not below position_upper[{i}] "
                                     f"= {hi}")

    @property
    def limits_command(self) -> bool:
        return bool(self.effort or self.effort_rate)

    def summary(self) -> str:
        """One phrase for the log: which limits apply (or none)."""
        said = [f"{name} {list(getattr(self, name))}" for name in
                ("effort", "effort_rate", "position_lower", "position_upper", "velocity")
                if getattr(self, name)]
        return ", ".join(said) if said else "none (limits.* not set: commands are sent as the " \
            "law computes them)"


def pack(limits: CommandLimits, n: int, approach_s: float, relative: bool) -> np.ndarray:
    """The packed ``pc``: :data:`robotctl_ros.kernels.safety.SAFETY`."""
    def block(values, absent):
        return np.array(values, float) if values else np.full(n, absent)
    m = limits.position_margin
    return SAFETY.pack(n, effort=block(limits.effort, np.inf),
                       effort_rate=block(limits.effort_rate, np.inf),
                       lower=block(limits.position_lower, -np.inf) + m,
                       upper=block(limits.position_upper, np.inf) - m,
                       velocity=block(limits.velocity, np.inf), approach_s=approach_s,
                       relative=float(relative), limited_signal=float(limits.limits_command))


def beyond_message(code: int, q, dq, pc: np.ndarray, joint_names) -> str:
    """The one line that says which joint left which limit (``code`` from
    :func:`~robotctl_ros.kernels.safety.state_beyond_limits`)."""
    n = len(joint_names)
    i = (code - 1) % n
    pc = SAFETY.view(pc)
    if code <= n:
        lo, hi = pc["lower"][i], pc["upper"][i]
        return (f"limits.position: {joint_names[i]} measured at {q[i]:.6g} rad or m, outside "
                f"its soft limits [{lo:.6g}, {hi:.6g}] (margin included)")
    return (f"limits.velocity: {joint_names[i]} measured at {dq[i]:.6g} rad/s or m/s, beyond "
            f"its soft limit ±{pc['velocity'][i]:.6g}")
