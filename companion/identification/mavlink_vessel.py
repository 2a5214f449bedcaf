"""The identification experiment on a MAVLink vessel, through the link layer's direct output.

The experiment (Paper B Sec. 3.2) becomes the command source of a
:class:`companion.run_cli.CompanionApp`: the staircase input is sent as RC
overrides (the ``direct`` output path, as the GCS sysid) on the app's 10 Hz
controller tick, and the VesselState the link builds from the telemetry is the
recorded sample. All of the link's engage rules stay in force (docs/link.md):
the operator arms and selects MANUAL, the link needs fresh telemetry and a
valid mission on board (it gives the NED origin), and any of them failing
releases the output at once. On top of that the experiment never resumes: the
first disengage after the engagement raises :class:`Disengaged`, which the
runner turns into an abort (throttle 0, reason in ``log.aborted``); the source
then only ever returns zero throttle, and :meth:`LinkSessionVessel.close`
releases the channels and closes the link.

Time and I/O are at the edge: the app runs on an injected clock, and
``wait(delay_s)`` lets time pass between scheduler steps (``time.sleep`` live,
a simulator step in lock-step tests).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from companion.identification.experiment import Disengaged, ExperimentAborted, Sample
from companion.link.session import TickResult
from companion.link.settings import LinkConfig
from companion.state import ActuatorCommand, Mission, VesselState


class NotEngaged(ExperimentAborted):
    """The operator did not engage the companion (arm + MANUAL) in time."""

    status = "not_engaged"


class ExperimentSource:
    """The command source handed to the app: the experiment's current input, only ever read while engaged."""

    def __init__(self):
        self.command = ActuatorCommand(0.0, 0.0)
        self.stopped = False
        self.calls = 0
        self.version = 0  # of the command; ``sent_version``: the version last handed to the link
        self.sent_version = 0

    def set(self, throttle: float, rudder: float) -> None:
        if not self.stopped:
            self.command = ActuatorCommand(throttle, rudder)
            self.version += 1

    def stop(self) -> None:
        """From now on: zero throttle, rudder amidships, whatever the experiment asks."""
        self.stopped = True
        self.command = ActuatorCommand(0.0, 0.0)

    def __call__(self, state: VesselState, mission: Mission) -> ActuatorCommand:
        self.calls += 1
        self.sent_version = self.version
        return self.command

    def report(self) -> dict[str, float]:
        """NAMED_VALUE_FLOATs for the ground station (1 Hz while engaged)."""
        return {"id_thr": self.command.throttle, "id_rud": self.command.rudder}


class LinkSessionVessel:
    """A :class:`~companion.identification.experiment.Vessel` over MAVLink: one sample per controller tick.

    A new command goes out on the next tick, after the sample the runner last saw: ``command_sent_s`` (the
    runner's step time) says when, so eq. 6 fits do not see a dead time of one tick.

    ``app`` is a CompanionApp whose command source is an :class:`ExperimentSource`, ``wait(delay_s)`` lets
    up to ``delay_s`` of the app's clock pass (it may let less pass; it is called again).
    """

    def __init__(self, app, wait: Callable[[float], None]):
        if not isinstance(app.source, ExperimentSource):
            raise TypeError("the app's command source must be an ExperimentSource")
        if app.cfg.output != "direct" or app.cfg.engage_mode != "MANUAL":
            raise ValueError("the identification drives throttle and rudder directly: it needs link.output "
                             f"'direct' in MANUAL, not {app.cfg.output!r} in {app.cfg.engage_mode}")
        self.app = app
        self.source: ExperimentSource = app.source
        self.wait = wait
        self.engaged = False
        self.disengage_reason = ""
        self.command_sent_s = -math.inf  # the app's clock when the latest command went out (the step time)
        self._seen_version = 0
        self._last_time_s = -math.inf

    @classmethod
    def create(cls, cfg: LinkConfig, clock: Callable[[], float], wait: Callable[[float], None],
               tlog_path=None) -> LinkSessionVessel:
        from companion.run_cli import CompanionApp  # the app is an edge: sockets, scheduler

        return cls(CompanionApp(cfg, ExperimentSource(), tlog_path=tlog_path, clock=clock), wait)

    # -- the app's loop ---------------------------------------------------------------------------------

    def tick(self) -> TickResult:
        """Run the app's scheduler until its controller has ticked once more; that tick's result."""
        before = self.app.last_tick
        while True:
            delay = self.app.scheduler.step()
            if self.app.last_tick is not before:
                return self.app.last_tick
            self.wait(delay)

    def wait_for_engagement(self, timeout_s: float, say: Callable[[str], None] = print) -> None:
        """Tick until the operator has engaged the companion by the link's rules; ``say`` every new reason
        why not yet. Raises :class:`NotEngaged` after ``timeout_s`` of the app's clock."""
        t0 = self.app.clock()
        last = ""
        while True:
            tick = self.tick()
            if tick.engaged:
                self.engaged = True
                say(f"engaged ({tick.reason}): the experiment starts")
                return
            if tick.reason != last:
                last = tick.reason
                say(f"waiting: {tick.reason}")
            if self.app.clock() - t0 > timeout_s:
                self.source.stop()
                raise NotEngaged(f"not engaged within {timeout_s:g} s: {tick.reason}")

    # -- Vessel ---------------------------------------------------------------------------------------

    def command(self, throttle: float, rudder: float) -> None:
        self.source.set(throttle, rudder)

    def next_sample(self) -> Sample | None:
        """The state of the next controller tick. None if no new position arrived since the last one (or
        not engaged yet); :class:`Disengaged` once the companion has been engaged and no longer is."""
        tick = self.tick()
        if self.source.sent_version != self._seen_version:
            self._seen_version = self.source.sent_version
            self.command_sent_s = self.app.clock()
        if not tick.engaged:
            if self.engaged:
                self.source.stop()
                self.disengage_reason = tick.reason
                raise Disengaged(f"disengaged: {tick.reason}")
            return None
        self.engaged = True
        st = self.app.session.last_sample.state
        if st.time_s <= self._last_time_s:
            return None  # the same position message as the last tick
        self._last_time_s = st.time_s
        return Sample(st.time_s, st.north_m, st.east_m, st.sog_mps, st.heading_rad, st.yaw_rate_rps)

    def finish(self, hold_s: float = 1.0) -> None:
        """End of the experiment: zero throttle and rudder amidships for ``hold_s`` (while still engaged),
        then nothing but zero from the source."""
        self.source.stop()
        t0 = self.app.clock()
        while self.app.clock() - t0 < hold_s:
            if not self.tick().engaged:
                break

    def close(self) -> None:
        """Release the RC channels and close the link (the operator has the boat again)."""
        self.source.stop()
        self.app.shutdown()
