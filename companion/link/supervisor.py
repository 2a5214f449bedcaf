"""Engage/disengage rules (pure logic: no clock, no I/O).

The operator arms the boat and selects the engage mode from the ground
station; the companion then commands it while, and only while, all of these
hold: link up, armed, in the engage mode, fresh and valid state, a valid
mission with at least one waypoint, no internal fault. Any of them failing
stops the output at once, with the reason reported.

Re-engagement needs a new operator action: after any disengage (and at
start-up) the companion waits until it has seen the autopilot disarmed or in
another mode, and then armed in the engage mode again. A (re)started
companion never takes over a boat that is already being driven in the
engage mode, and a boat that lost and regained its link does not surge off
by itself. While the operator's selection stands, missing conditions (no
mission yet, no GPS fix yet) only delay the engagement.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


@dataclass(frozen=True)
class SupervisorInputs:
    """What the supervisor needs to know at one instant."""

    link_up: bool
    armed: bool
    mode: str
    state_reason: str | None  # None = fresh, valid VesselState
    mission_reason: str | None  # None = valid mission with waypoints
    fault: str | None = None  # internal fault (controller exception, deadline miss, autopilot reboot...)


class Phase(Enum):
    WAIT_OPERATOR = "wait_operator"  # waiting for the operator to (re)select the engage mode
    WAIT_READY = "wait_ready"  # operator selected it; some condition missing
    ENGAGED = "engaged"


@dataclass(frozen=True)
class Transition:
    """A change worth telling the operator: ``kind`` is engage, disengage, waiting, or armed_for_engage."""

    kind: str
    reason: str


class Supervisor:
    """The engage/disengage state machine. Call :meth:`update` at every controller tick."""

    def __init__(self, engage_mode: str):
        self.engage_mode = engage_mode
        self.phase = Phase.WAIT_OPERATOR
        self._seen_idle = False
        self.last_reason = "waiting for the operator to arm and select " + engage_mode

    @property
    def engaged(self) -> bool:
        return self.phase is Phase.ENGAGED

    def update(self, x: SupervisorInputs) -> Transition | None:
        selected = x.link_up and x.armed and x.mode == self.engage_mode
        if x.link_up and not selected:
            self._seen_idle = True  # the operator is not (or no longer) asking for the companion
        blocker = self._blocker(x)
        if self.phase is Phase.ENGAGED:
            if blocker is None:
                return None
            self.phase = Phase.WAIT_OPERATOR
            self._seen_idle = x.link_up and not selected
            return self._say("disengage", blocker)
        if selected and self._seen_idle:
            if blocker is None:
                self.phase = Phase.ENGAGED
                self._seen_idle = False
                return self._say("engage", f"armed in {self.engage_mode}, state fresh, mission valid")
            if self.phase is not Phase.WAIT_READY:
                self.phase = Phase.WAIT_READY
                return self._say("waiting", blocker)
            self.last_reason = blocker
            return None
        if self.phase is Phase.WAIT_READY:
            self.phase = Phase.WAIT_OPERATOR
            return self._say("waiting", blocker or "operator selection withdrawn")
        if selected and self.last_reason != _NEEDS_RESELECT:
            return self._say("waiting", _NEEDS_RESELECT)
        return None

    def _blocker(self, x: SupervisorInputs) -> str | None:
        if not x.link_up:
            return "link to the autopilot lost"
        if not x.armed:
            return "disarmed"
        if x.mode != self.engage_mode:
            return f"mode changed to {x.mode or '?'}"
        if x.fault is not None:
            return f"internal fault: {x.fault}"
        if x.state_reason is not None:
            return f"state not usable: {x.state_reason}"
        if x.mission_reason is not None:
            return f"mission not usable: {x.mission_reason}"
        return None

    def _say(self, kind: str, reason: str) -> Transition:
        self.last_reason = reason
        return Transition(kind, reason)


_NEEDS_RESELECT = "already armed in the engage mode at start/after a stop: re-select the mode to engage"


# --- failsafe parameters (reference sec. 1.3) ---------------------------------------------------------

FAILSAFE_PARAMS = ("FS_THR_ENABLE", "RC_OVERRIDE_TIME", "FS_ACTION", "FS_TIMEOUT")
FS_ACTION_NAMES = {0: "None", 1: "RTL", 2: "Hold", 3: "SmartRTL or RTL", 4: "SmartRTL or Hold", 5: "Terminate",
                   6: "Loiter or Hold"}


@dataclass(frozen=True)
class FailsafeCheck:
    """Result of the start-up check: ``problems`` must be read by a human (logged as warnings)."""

    problems: tuple[str, ...]
    summary: str

    @property
    def ok(self) -> bool:
        return not self.problems


def check_failsafe_params(params: dict[str, float], output: str) -> FailsafeCheck:
    """Do the autopilot's failsafes stop the boat if the companion dies? (reference sec. 1.3)."""
    problems: list[str] = []
    missing = [n for n in ("FS_THR_ENABLE", "RC_OVERRIDE_TIME", "FS_ACTION") if n not in params]
    if missing:
        problems.append(f"could not read {', '.join(missing)}: failsafe protection unknown")
    thr = params.get("FS_THR_ENABLE")
    ovr = params.get("RC_OVERRIDE_TIME")
    act = params.get("FS_ACTION")
    if thr is not None and int(thr) == 0:
        problems.append("FS_THR_ENABLE=0: no throttle failsafe when the override stream stops")
    if ovr is not None:
        if ovr < 0:
            problems.append(f"RC_OVERRIDE_TIME={ovr:g}: overrides never expire, the last throttle persists")
        elif ovr == 0 and output == "direct":
            problems.append("RC_OVERRIDE_TIME=0: overrides are disabled, the direct path cannot command")
        elif ovr > 3.0:
            problems.append(f"RC_OVERRIDE_TIME={ovr:g} s: the last command stays for long; use about 1 s")
    if act is not None and int(act) in (0,):
        problems.append("FS_ACTION=0 (None): a failsafe does not change the mode")
    if thr is not None and ovr is not None and int(thr) == 0 and ovr < 0:
        problems.append("FS_THR_ENABLE=0 with RC_OVERRIDE_TIME=-1: the boat keeps going if the companion dies")
    summary = ", ".join(f"{n}={params[n]:g}" for n in FAILSAFE_PARAMS if n in params)
    if act is not None:
        summary += f" ({FS_ACTION_NAMES.get(int(act), '?')})"
    return FailsafeCheck(tuple(problems), summary)
