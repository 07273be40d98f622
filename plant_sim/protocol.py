"""The plant's side of the topic protocol, as small pure parts the plant node composes (the
example driver, a plant's side too, uses the watchdog; their tests exercise them without DDS):
the lockstep pairing of samples and commands, the realtime command count, the realtime
watchdog, the realtime command intake that composes them, the one-commander lock, the message
faults on ``joint_states`` and the pairing of a robot_markers frame with its sample's
reference. Times are integers in nanoseconds (monotonic) or floats in seconds, passed in by
the caller: nothing here reads a clock, a topic or the simulator.
"""
from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from plant_sim.faults import FaultInjector


class LockstepPairing:
    """At most one sample outstanding; the first valid command received while sample k is
    outstanding answers it; a command with nothing outstanding is refused and counted
    (``unsolicited``). Until its answer arrives a sample is re-sent every ``resend_ns`` with the
    same stamp (discovery races); the controller answers each stamp once."""

    def __init__(self, resend_ns: int):
        self.resend_ns = resend_ns
        self.outstanding = False
        self.unsolicited = 0
        self._sent_at_ns = 0

    def sent(self, now_ns: int) -> None:
        """Sample k (or its re-send) was published at ``now_ns``."""
        self.outstanding = True
        self._sent_at_ns = now_ns

    def answer(self) -> bool:
        """A valid command arrived: True if it answers the outstanding sample (which is then
        no longer outstanding), False if it is refused (counted)."""
        if not self.outstanding:
            self.unsolicited += 1
            return False
        self.outstanding = False
        return True

    def resend_due(self, now_ns: int) -> bool:
        return self.outstanding and now_ns - self._sent_at_ns > self.resend_ns


class CommandCount:
    """Realtime: each published state takes one command; commands beyond that are refused and
    counted (``flooded``: a second controller, or a flood). Commands carry no stamp, so this
    count is how a command is matched to its sample. At most ``outstanding`` states wait for
    their command: a controller answers only its newest state (it drops those queued behind
    it) and none while inactive, so older states are written off; otherwise the unanswered
    states of a deactivation would admit a burst of commands later, and the loop would wait
    for commands that never come."""

    #: states within the last :data:`FLOOD_WINDOW` published that drew a flood, beyond which
    #: the commands are taken to come from two senders (a second sender floods at about
    #: every state; a loop that stalled receives its controller's queued late answers in one
    #: burst, at one state)
    TWO_SENDERS = 10
    FLOOD_WINDOW = 100

    def __init__(self, outstanding: int = 2):
        self.outstanding = outstanding
        self.states_out = 0
        self.commands_in = 0
        self.flooded = 0
        self._floods: deque[int] = deque(maxlen=self.FLOOD_WINDOW)   # (at states_out)

    def state_published(self) -> None:
        self.states_out += 1
        self.commands_in = max(self.commands_in, self.states_out - self.outstanding)

    def accept(self) -> bool:
        """A valid command arrived: True if a published state awaits one, else refused."""
        if self.commands_in >= self.states_out:
            self.flooded += 1
            self._floods.append(self.states_out)
            return False
        self.commands_in += 1
        return True

    @property
    def two_senders(self) -> bool:
        """Floods at more than TWO_SENDERS of the last FLOOD_WINDOW states published."""
        recent = {k for k in self._floods if self.states_out - k < self.FLOOD_WINDOW}
        return len(recent) > self.TWO_SENDERS

    @property
    def answered(self) -> bool:
        """Every published state has had its command."""
        return self.commands_in >= self.states_out


class Watchdog:
    """Realtime: when no valid command has arrived for ``timeout_s`` [s, wall time], the plant
    applies ``safe`` ("zero": zero effort or voltage; "hold": the last valid command) until the
    next valid command releases it. Before the first command it never trips (the hold is 0)."""

    def __init__(self, timeout_s: float, safe: str = "zero"):
        self.timeout_s = timeout_s
        self.safe = safe
        self.tripped = False
        self.trips = 0
        self.last_command_at: float | None = None

    def command(self, now_s: float) -> bool:
        """A valid command arrived at ``now_s``; True if it releases a tripped watchdog."""
        self.last_command_at = now_s
        released, self.tripped = self.tripped, False
        return released

    def check(self, now_s: float) -> float | None:
        """The silence [s] if the watchdog trips now, else None."""
        if self.tripped or self.last_command_at is None:
            return None
        silent = now_s - self.last_command_at
        if silent <= self.timeout_s:
            return None
        self.tripped = True
        self.trips += 1
        return silent

    def safe_command(self, u_hold: np.ndarray) -> np.ndarray:
        """What to apply instead of ``u_hold``: zeros, or ``u_hold`` itself."""
        return np.zeros_like(u_hold) if self.safe == "zero" else u_hold


#: the node name the ROS graph gives an endpoint whose node it does not know (yet, or any more)
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


class CommanderLock:
    """One commander: the receiver locks onto the first publisher matched on its command topic
    (its GID). rclpy's message info carries no publisher GID, so a second publisher's messages
    cannot be refused one by one; instead:

    - a second publisher while the commander commands is a violation, said once naming it:
      the receiver applies its safe command and stops (a counter would go on applying the
      mixture);
    - one that appears while the commander is silent (it has sent nothing since it was locked,
      or for the receiver's command timeout: a killed controller, whose publisher the graph
      may show for many seconds more) takes over the lock, said once, even if its own first
      commands arrive before the graph gives its node's name;
    - several before any is locked (the graph still shows a destroyed node's publisher for a
      moment) are a violation only if they are still there ``grace_s`` later;
    - in realtime, a flood (more commands than published states, :class:`CommandCount`)
      that persists is what two senders make: a violation too (the plant node's check).

    The locked publisher gone from the graph, the lock is free again."""

    def __init__(self, grace_s: float = 0.5):
        self.grace_s = grace_s
        self.gid: bytes | None = None
        self.node = ""          # the commander's node name
        self.violation = ""     # the line said about a second sender (once)
        self.commanded = False  # a command arrived since the lock
        self._known: set[bytes] = set()
        self._retired: set[bytes] = set()     # silent commanders handed over from
        self._crowded_since: float | None = None
        self._first_seen: dict[bytes, bool] = {}  # gid -> the commander was silent then

    def command(self) -> None:
        """A valid command arrived (from the commander, as far as anyone can tell)."""
        self.commanded = True

    def update(self, publishers: list[tuple[str, bytes]], now_s: float, silent: bool = False
               ) -> tuple[str, str] | None:
        """The publishers (node name, GID) now matched on the command topic at ``now_s``
        [s, monotonic]; ``silent``: the commander has sent nothing for the receiver's command
        timeout. Returns ("stop", line) the first time a second publisher is taken for one,
        ("handover", line) when a newcomer takes over from a silent one, else None."""
        # whether the commander was silent when each endpoint first showed (its node's name
        # may come later, after its first commands)
        quiet = silent or not self.commanded
        self._first_seen = {gid: self._first_seen.get(gid, quiet) for _, gid in publishers}
        # an endpoint the graph shows without its node (one being created or destroyed) is
        # judged once its node is known, or gone
        publishers = [(name, gid) for name, gid in publishers if name != UNKNOWN_NODE]
        gids = {gid for _, gid in publishers}
        new = [(name, gid) for name, gid in publishers if gid not in self._known]
        self._known = gids
        self._retired &= gids
        publishers = [(name, gid) for name, gid in publishers if gid not in self._retired]
        if self.gid is not None and self.gid not in gids:
            self.gid, self.node = None, ""          # the commander left: free again
        if self.gid is None and len(publishers) == 1:
            self.node, self.gid = publishers[0]
            self.commanded = False
        others = [name for name, gid in publishers if gid != self.gid]
        if len(publishers) < 2 or self.gid is not None:
            self._crowded_since = None
        if self.violation or not others:
            return None
        if self.gid is None:                        # several, none locked yet
            if self._crowded_since is None:
                self._crowded_since = now_s
            if now_s - self._crowded_since < self.grace_s:
                return None
        elif len(new) == 1 and (quiet or self._first_seen[new[0][1]]):
            old = self.node
            self._retired.add(self.gid)             # presumed dead (its graph entry lingers)
            self.node, self.gid = new[0]
            self.commanded = False
            return "handover", (f"a new command publisher, node '{self.node}', while the "
                                f"commander '{old}' is silent: it is the commander now")
        commander = f"'{self.node}'" if self.gid is not None else "none locked yet"
        self.violation = (f"a second command publisher: node{'s' if len(others) > 1 else ''} "
                          f"{', '.join(repr(o) for o in sorted(others))} besides the commander "
                          f"({commander}); one controller may command the arm")
        return "stop", self.violation


class MessageFaults:
    """The message faults of the realtime plant, from the seeded fault generator, counted: a
    ``joint_states`` sample dropped or published ``delay_samples`` periods late, a command lost
    on its way to the actuator."""

    def __init__(self, faults: FaultInjector):
        self.faults = faults
        self.dropped = 0
        self.delayed = 0
        self.lost = 0
        self._late: deque[tuple[int, Any]] = deque()   # (due sample, message)

    def state(self) -> str | None:
        """The fault that hits this sample's state ("dropped", "delayed"), or None: publish."""
        if self.faults.drop_state():
            self.dropped += 1
            return "dropped"
        if self.faults.p.delay_samples:
            self.delayed += 1
            return "delayed"
        return None

    def hold(self, k: int, message: Any) -> None:
        """Sample k's delayed state, published once sample k + delay_samples is."""
        self._late.append((k + self.faults.p.delay_samples, message))

    def due(self, k: int) -> list[Any]:
        """The delayed states due by sample k, oldest first."""
        out = []
        while self._late and self._late[0][0] <= k:
            out.append(self._late.popleft()[1])
        return out

    @property
    def pending(self) -> int:
        """Delayed states not yet published."""
        return len(self._late)

    def lose_command(self) -> bool:
        """Whether this command is lost (counted)."""
        lost = self.faults.lose_command()
        self.lost += lost
        return lost


class RealtimeCommands:
    """Realtime: the command the plant holds and applies each tick, from the valid commands
    that arrive (one per published state, :class:`CommandCount`; a command lost on the way,
    :class:`MessageFaults`) and from the watchdog (:class:`Watchdog`: the safe command after a
    silence). Each event returns what to say, or None; the caller logs and stops the run."""

    def __init__(self, n: int, count: CommandCount, watchdog: Watchdog, faults: MessageFaults,
                 topic: str):
        self.count, self.watchdog, self.faults, self.topic = count, watchdog, faults, topic
        #: the command applied each tick [N·m, N or V] (0 before the first)
        self.u_hold = np.zeros(n)

    def receive(self, u: np.ndarray, now_s: float) -> tuple[str, str] | None:
        """A valid command ``u`` at ``now_s``: (verdict, line) or None (taken, nothing to say).
        Verdicts: "two_senders" (stop the run), "refused" (an error, throttled), "lost" (a
        fault, said once), "resumed" (it released the watchdog: taken, said)."""
        if not self.count.accept():
            if self.count.two_senders:
                return "two_senders", (f"{self.count.flooded} commands beyond one per "
                                       f"published state: two senders")
            return "refused", (f"{self.topic}: more commands than states published "
                               f"({self.count.flooded} refused so far): a second controller, "
                               f"or a flood; each state takes one command")
        if self.faults.lose_command():
            return "lost", "a command lost on its way to the actuator"
        self.u_hold = u
        if self.watchdog.command(now_s):
            return "resumed", f"{self.topic}: commands resumed; watchdog released"
        return None

    def check(self, now_s: float) -> str | None:
        """Before a tick: the watchdog's line if it trips now (the safe command then held)."""
        silent = self.watchdog.check(now_s)
        if silent is None:
            return None
        self.apply_safe()
        return (f"{self.topic}: no valid command for {silent:.3f} s > command_timeout_s = "
                f"{self.watchdog.timeout_s} s; applying the safe command "
                f"'{self.watchdog.safe}' {self.u_hold.tolist()}")

    def apply_safe(self) -> None:
        """Hold the safe command from now on (zero effort or voltage, or the last command)."""
        self.u_hold = self.watchdog.safe_command(self.u_hold)


class FramePairing:
    """A robot_markers frame waits for the reference of its own sample (so that every runner
    draws the same reference point, whatever order the messages arrive in): the arm's pose of
    a sample due a frame is held until the controller's reference with that sample's stamp
    arrives, and a frame whose reference never comes is drawn without it when the next one is
    due (or at the run's end)."""

    def __init__(self):
        self.sample = -1            # the sample of the frame held (if any)
        self._held: tuple[int, Any, Any] | None = None

    @property
    def pending(self) -> bool:
        return self._held is not None

    def due(self, k: int, stamp_ns: int, q, wrench) -> tuple[int, Any, Any] | None:
        """Sample ``k`` (stamped ``stamp_ns``) is due a frame of pose ``q`` and ``wrench``:
        held; the frame held before it, if its reference never came, is returned to draw."""
        previous, self._held, self.sample = self._held, (stamp_ns, q, wrench), k
        return previous

    def reference(self, stamp_ns: int) -> tuple[int, Any, Any] | None:
        """A reference stamped ``stamp_ns`` arrived: the held frame it completes, or None."""
        if self._held is None or self._held[0] != stamp_ns:
            return None
        return self.flush()

    def flush(self) -> tuple[int, Any, Any] | None:
        """The held frame, to draw without its reference (None if there is none)."""
        held, self._held = self._held, None
        return held
