"""The interface every control law implements.

A law is a pure discrete-time system ``step(t, state, measured, desired) -> (state, u, signals)``:
its state is explicit data passed in and returned, it reads no clock, topic or global, so the
offline runner, the lockstep ROS run and a replay give the same numbers.
"""
from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import numpy as np

from robotctl_ros.control.state import StateLayout
from robotctl_ros.errors import RobotctlError
from robotctl_ros.kernels import as_f64
from robotctl_ros.kernels.layout import ParamLayout
from robotctl_ros.models import Model
from robotctl_ros.params import ParameterError, require_sizes
from robotctl_ros.reference import Desired
from robotctl_ros.registry import Registry


class ControlLawError(RobotctlError, ValueError):
    """The law cannot produce a command for this sample (e.g. a barrier Lyapunov function's
    constraint is violated, where the law is undefined); the message says why."""


class Measured(NamedTuple):
    """Measured joint positions [rad or m] and velocities [rad/s or m/s], each (n,); the
    ``effort`` of joint_states (torques, or armature currents [A] of a motor-driven plant) and
    the external ``wrench`` (fx, fy, fz, tx, ty, tz) [N, N·m], for the laws that read them."""

    q: np.ndarray
    dq: np.ndarray
    effort: np.ndarray | None = None
    wrench: np.ndarray | None = None


#: the inputs a law may read besides the joint positions and velocities
EXTRA_INPUTS = frozenset({"effort", "wrench"})


class ControlLaw:
    """Base of the control laws: one sample u_k = law(t_k, z_k, q_k, q̇_k, desired_k).

    A law is one file (docs/extending.md), declared under its ``kind`` in the entry-point
    group ``robotctl_ros.laws``.

    Parameters
    ----------
    params : Params
        The law's validated parameters (``law.*`` of the controller node).
    joint_names : tuple of str
        The joints it commands, in command order (n of them).
    period_s : float
        The sample period T_s [s].
    section : str
        The parameters' section, for errors (``law``).
    model : Model or None
        The nominal model (``nominal.*``), where ``model_type`` asks for one.

    Attributes
    ----------
    Params : type
        The parameter schema (a frozen dataclass of ``spec`` fields).
    output : {"effort", "voltage"}
        What it commands [N·m or N, V].
    signal_names, scalar_signal_names : tuple of str
        Its internal signals: per joint (published as ``<name>.<joint>`` on
        ``controller/state``), and not per joint (``<name>``).
    reads : frozenset of str
        Inputs besides q and q̇: ``effort``, ``wrench``.
    model_type : type or None
        The nominal model it needs.
    state_layout : StateLayout
        The law state z, typed.
    step_kernel, param_layout, work_size
        Its compiled step, the layout of the packed parameters (:meth:`pack`) and the
        scratch's size, where it has a kernel.

    Methods
    -------
    step(t, state, measured, desired)
        One sample without a kernel: (next state, u, signals).
    initial_state()
        z_0.
    check_start(q0, desired)
        Refuse a start the law is undefined at.

    Examples
    --------
    A law without a kernel (the worked example's PID, docs/extending.md)::

        class Pid(ControlLaw):
            Params = PidParams
            signal_names = ("e", "integral")
            state_layout = StateLayout(StateField("integral", "joint", "∫e dt [rad·s]"))

            def step(self, t, state, measured, desired):
                ...
                return integral, u, np.concatenate([e, integral])
    """

    Params: ClassVar[type]
    kind: ClassVar[str]
    signal_names: ClassVar[tuple[str, ...]] = ()
    #: what the law commands (``effort`` or ``voltage``), and its scalar signals' names: the
    #: class's value, or the instance's where the parameters decide (set in ``__init__``)
    output: str = "effort"
    scalar_signal_names: tuple[str, ...] = ()

    #: the model the law needs as its nominal model (the controller's ``nominal`` section):
    #: None, :class:`~robotctl_ros.models.Model` for any, or the one arm's model it reads
    model_type: ClassVar[type[Model] | None] = None
    #: what the law reads besides q and q̇ (:data:`EXTRA_INPUTS`): ``effort`` (joint_states'
    #: effort: torques, or a motor-driven plant's armature currents [A]), ``wrench`` (the
    #: external force and torque, from a force sensor); checked against the plant (or the
    #: hardware) when a scenario loads, and only those topics are subscribed
    reads: ClassVar[frozenset[str]] = frozenset()
    #: compiled ``step(t, z, q, dq, effort, wrench, qd, dqd, ddqd, p, work, z_next, u,
    #: signals)``, or None: the class's, or the instance's where it is bound to the law's
    #: nominal model (set in ``__init__``)
    step_kernel = None
    #: the law state z, typed (:class:`StateLayout`): its named blocks in the kernel's order;
    #: per-joint sizes resolved for the law's joints (laws whose sizes depend on their
    #: parameters set it in ``__init__``)
    state_layout: StateLayout = StateLayout()
    #: entries of the kernel's scratch array
    work_size: int = 0
    #: the fields of the kernel's packed parameters (:meth:`pack`), declared once beside the
    #: kernel (:class:`~robotctl_ros.kernels.layout.ParamLayout`)
    param_layout: ClassVar[ParamLayout | None] = None

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        unknown = set(cls.reads) - EXTRA_INPUTS
        if unknown:
            raise TypeError(f"{cls.__qualname__}.reads: {sorted(unknown)} are not inputs a "
                            f"law can read (choose from {sorted(EXTRA_INPUTS)})")

    def __init__(self, params, joint_names: tuple[str, ...], period_s: float,
                 section: str = "law", model=None):
        self.params = params
        self.joint_names = tuple(joint_names)
        self.n = len(joint_names)
        self.Ts = period_s
        need = self.model_type
        if need is not None and not isinstance(model, need):
            which = f"'{need.kind}'" if "kind" in vars(need) else "any"
            raise ParameterError("nominal.kind", f"law '{self.kind}' needs a nominal model "
                                 f"(nominal.kind: {which})" if model is None else
                                 f"law '{self.kind}' needs the {which} nominal model, got "
                                 f"'{model.kind}'")
        self.model = model
        chain = model.joint_names if model is not None else None
        if chain is not None and tuple(chain) != self.joint_names:
            raise ParameterError("joint_names", f"the nominal '{model.kind}' model's joints are "
                                 f"{list(chain)}, in this order; the controller's must be the "
                                 f"same (got {list(self.joint_names)})")
        self.state_layout = type(self).state_layout.resolved(self.n)
        require_sizes(params, {"joint": self.n, "coordinate": self.n}, section)

    @property
    def state_size(self) -> int:
        """Entries of the law state z (the layout's, computed when it was made)."""
        return self.state_layout.size

    def state_view(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """The law state ``z`` by its fields' names (views)."""
        return self.state_layout.view(np.asarray(z))

    @property
    def signal_labels(self) -> tuple[str, ...]:
        """Labels of the flat signal vector returned by :meth:`step`, joint-major per name."""
        return tuple(f"{s}.{j}" for s in self.signal_names for j in self.joint_names) + \
            self.scalar_signal_names

    def pack(self) -> np.ndarray:
        """The packed parameters ``p`` of ``step_kernel`` (laid out by ``param_layout``;
        packed once, in ``__init__``)."""
        return self._packed

    def initial_state(self) -> Any:
        """z(0): zeros, unless the law says otherwise."""
        return self.state_layout.pack()

    def make_work(self) -> np.ndarray:
        """The kernel's scratch for one run (``work_size`` entries): the law's per-run data
        beside its parameters, which never change once built (the model/data split:
        :class:`~robotctl_ros.control.loop.ControlLoop` makes one per run and passes it to
        :meth:`step`)."""
        return np.zeros(self.work_size)

    def warm_up(self, desired: Desired) -> None:
        """Load (or compile) the kernel now rather than at the first sample: one call on a zero
        state, its result dropped (a law undefined there is no error)."""
        z = np.zeros(self.n)
        self.step_kernel(0.0, np.array(self.initial_state(), dtype=float), z, z, z, np.zeros(6),
                         as_f64(desired.q), as_f64(desired.dq), as_f64(desired.ddq), self.pack(),
                         self.make_work(), np.empty(self.state_size), np.empty(self.n),
                         np.empty(len(self.signal_labels)))

    def check_start(self, q0: np.ndarray, desired: Desired) -> None:
        """Refuse a start the law is undefined at (a ParameterError naming the parameter), given
        the measured q(0) (n,) and the reference's first sample; by default any start is fine."""

    def compiled_unsupported(self) -> str | None:
        """Why this configured law cannot run in the compiled loop (its kernel alone does not
        make the whole sample), or None."""
        return None

    def safe_command(self) -> np.ndarray:
        """What a controller sends once when it stops commanding (deactivation): zero effort
        or zero voltage, (n,)."""
        return np.zeros(self.n)

    def step(self, t: float, state: Any, measured: Measured, desired: Desired,
             work: np.ndarray | None = None) -> tuple[Any, np.ndarray, np.ndarray]:
        """(next state, u (n,), signals (len(signal_labels),)) for the sample at time t [s]
        (the kernel's, where the law has one, writing its intermediates to ``work``, the run's
        :meth:`make_work`; a fresh one if not given). A law without a kernel overrides it
        (``work`` is then not passed)."""
        z_next = np.empty(self.state_size)
        u = np.empty(self.n)
        signals = np.empty(len(self.signal_labels))
        effort = measured.effort if measured.effort is not None else np.zeros(self.n)
        wrench = measured.wrench if measured.wrench is not None else np.zeros(6)
        status = self.step_kernel(float(t), state, as_f64(measured.q), as_f64(measured.dq),
                                  as_f64(effort), as_f64(wrench), as_f64(desired.q),
                                  as_f64(desired.dq), as_f64(desired.ddq), self.pack(),
                                  self.make_work() if work is None else work, z_next, u,
                                  signals)
        if status:
            raise ControlLawError(self.failure(status, measured, desired))
        return z_next, u, signals

    def failure(self, status: int, measured: Measured, desired: Desired) -> str:
        """Why the kernel refused this sample (its non-zero status)."""
        return f"law '{self.kind}' is undefined at this sample (status {status})"


LAWS: Registry[ControlLaw] = Registry("control law", "laws", ControlLaw)
