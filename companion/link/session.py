"""One companion <-> autopilot session: everything of the link wired together.

:class:`LinkSession` owns the connection, telemetry, parameter reads, mission
download and change detection, the supervisor and the output path. The
scheduled loop calls :meth:`poll` (link task, ~50 Hz) and :meth:`control_tick`
(controller task, 10 Hz) with a *command source*: a callable that turns a
fresh VesselState and the current Mission into an ActuatorCommand (direct)
or a GuidedSetpoint (guided). The session sends it only when the supervisor
says the companion is engaged, and releases the output the moment it is not.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from companion.link import params, reporting
from companion.link.actuators import (
    DEFAULT_DIRECT_MAPPING,
    DirectMapping,
    DirectOutput,
    GuidedOutput,
    GuidedSetpoint,
    check_command,
    mapping_from_params,
)
from companion.link.advice import REPEAT_S as ADVICE_REPEAT_S
from companion.link.advice import advice
from companion.link.connection import MavlinkLink, ParamFetcher
from companion.link.fence import FenceError, parse_fence
from companion.link.mission import (
    MAV_MISSION_TYPE_FENCE,
    MissionDownloader,
    MissionError,
    ParsedMission,
    PlanSync,
    mission_hash,
    parse_mission,
)
from companion.link.settings import LinkConfig
from companion.link.supervisor import FAILSAFE_PARAMS, Supervisor, SupervisorInputs, check_failsafe_params
from companion.link.telemetry import PlausibilityBounds, StateSample, Telemetry, plausibility_bounds
from companion.link.tlog import TlogWriter
from companion.state import ActuatorCommand, Fence, Mission, VesselState

log = logging.getLogger(__name__)

Command = ActuatorCommand | GuidedSetpoint
CommandSource = Callable[[VesselState, Mission], Command]

_SYSID_GCS_NAMES = ("SYSID_MYGCS", "MAV_GCS_SYSID")
_MISSION_RETRY_S = 2.0
#: a disengage releases the output on this many consecutive ticks (a lost frame must not keep the boat going)
RELEASE_REPEATS = 3
MAV_CMD_DO_SET_MISSION_CURRENT = 224
_ROVER_TYPES = (10, 11)  # MAV_TYPE_GROUND_ROVER, MAV_TYPE_SURFACE_BOAT (Rover mode numbers apply)


def _bounds_from_vessel(cfg: LinkConfig) -> PlausibilityBounds:
    """The state plausibility bounds from the vessel model's valid domain (config ``link.vessel_file``)."""
    u_max = r_max = None
    if cfg.max_sog_mps is None or cfg.max_yaw_rate_rps is None:
        from companion.config import ConfigError
        from companion.model.vessel_model import load_vessel_model
        try:
            dom = load_vessel_model(cfg.vessel_path()).params.domain
            u_max, r_max = dom.u_max_mps, dom.r_max_rps
        except (OSError, ConfigError, ValueError) as exc:
            log.warning("vessel model %s unusable (%s): fixed plausibility bounds", cfg.vessel_file, exc)
    b = plausibility_bounds(cfg, u_max, r_max)
    log.info("state plausibility: SOG <= %.1f m/s, |r| <= %.2f rad/s", b.max_sog_mps, b.max_yaw_rate_rps)
    return b


def far_from_mission(state: VesselState, mission: Mission, limit_m: float) -> str | None:
    """Why the boat is implausibly placed (further than ``limit_m`` from home and every waypoint), or None."""
    points = [(mission.home_north_m, mission.home_east_m)] + [(w.north_m, w.east_m) for w in mission.waypoints]
    d = min(math.hypot(state.north_m - n, state.east_m - e) for n, e in points)
    if d > limit_m:
        return f"position {d / 1000:.1f} km from home and every waypoint (beyond {limit_m / 1000:g} km)"
    return None


@dataclass(frozen=True)
class TickResult:
    """What one controller tick did: the command sent (None = nothing sent) and the supervisor phase."""

    sent: Command | None
    engaged: bool
    reason: str


class LinkSession:
    """The companion's side of the autopilot link. See the module docstring."""

    def __init__(self, cfg: LinkConfig, clock: Callable[[], float], tlog: TlogWriter | None = None):
        self.cfg = cfg
        self.clock = clock
        self.link = MavlinkLink(cfg, clock=clock, tlog=tlog)
        self.telemetry = Telemetry(cfg, bounds=_bounds_from_vessel(cfg))
        self.supervisor = Supervisor(cfg.engage_mode, cfg.engage_confirm_s, cfg.flap_window_s, cfg.flap_max_changes)
        self.reporter = reporting.Reporter(self.link.mav, boot_ms=lambda: self.link.boot_ms)
        self.params: ParamFetcher | None = None
        self.rc_params: ParamFetcher | None = None
        self.mapping: DirectMapping | None = None
        self.output: DirectOutput | GuidedOutput | None = None
        self.output_problem: str | None = "autopilot parameters not read yet"
        self.failsafe_problems: tuple[str, ...] = ()
        self.downloader = MissionDownloader(self.link.mav, cfg.vehicle_sysid, cfg.autopilot_compid,
                                            cfg.mission_request_timeout_s, cfg.mission_retries,
                                            window=cfg.mission_request_window)
        self.mission_sync = PlanSync(self.downloader, _MISSION_RETRY_S)
        self.mission: ParsedMission | None = None
        self.mission_problem: str | None = "no mission downloaded yet"
        #: why the command source refuses the mission (e.g. a waypoint on land); None: it accepts it
        self.mission_veto: str | None = None
        self.mission_listeners: list[Callable[[ParsedMission], None]] = []
        self.fence_downloader = MissionDownloader(self.link.mav, cfg.vehicle_sysid, cfg.autopilot_compid,
                                                  cfg.mission_request_timeout_s, cfg.mission_retries,
                                                  window=cfg.mission_request_window,
                                                  mission_type=MAV_MISSION_TYPE_FENCE)
        self.fence_sync = PlanSync(self.fence_downloader, _MISSION_RETRY_S)
        #: the latest valid geofence (None until one is downloaded; an empty Fence = none on the autopilot)
        self.fence: Fence | None = None
        self.fence_problem: str | None = "no fence downloaded yet"
        self.fence_listeners: list[Callable[[Fence], None]] = []
        self._output_built = False
        self._was_armed = False
        self._last_mode = ""
        self.fault: str | None = None
        self.vehicle_problem: str | None = None
        self.last_sample: StateSample | None = None
        self.commands_sent = 0
        self._releases_due = 0
        self.events: deque[tuple[float, str, str]] = deque(maxlen=1000)  # recent link events, bounded
        self._statustext_limit = reporting.RepeatLimiter(cfg.log_repeat_period_s)
        self._ready_said = False
        self._progress_digest: str | None = None
        self._progress_index = 0
        self._advised: dict[str, float] = {}  # operator hint key -> when last sent (link/advice.py)
        self._unsigned_told_s = -math.inf
        self._last_disengage = "not engaged before"
        #: the companion's own tunings on its component (link/params.py); pipelines register their sections
        self.param_server = params.ParamServer(
            self.link.mav, self.reporter, params.read_whitelist(params.config_path(cfg.params_whitelist_file)),
            params.state_path(cfg.params_overlay_file) if cfg.params_overlay_file else None,
            cfg.vehicle_sysid, cfg.companion_compid, cfg.params_whitelist_file)
        self.link.on_other = self.param_server.handle

    # -- link task ------------------------------------------------------------------------------------

    def poll(self) -> None:
        """Read and dispatch everything that arrived; run the protocol state machines."""
        msgs, events = self.link.poll()
        now = self.clock()
        for ev in events:
            self._event(ev.kind, ev.detail, now)
        for m in msgs:
            self.telemetry.handle(m, now)
            self.downloader.handle(m, now)
            self.fence_downloader.handle(m, now)
            for fetcher in (self.params, self.rc_params):
                if fetcher is not None:
                    fetcher.handle(m, now)
            if m.get_type() == "COMMAND_ACK" and m.result != 0:
                # SET_MESSAGE_INTERVAL for a message the autopilot does not have is refused: not a problem
                (log.info if m.command == 511 else log.warning)("autopilot refused command %d (result %d)",
                                                                 m.command, m.result)
            elif m.get_type() == "STATUSTEXT":
                text = m.text if isinstance(m.text, str) else m.text.decode(errors="replace")
                ok, suffix = self._statustext_limit.admit(text, now)
                if ok:
                    level = logging.WARNING if m.severity <= reporting.WARNING else logging.INFO
                    log.log(level, "autopilot: %s%s", text.rstrip("\x00"), suffix)
                self._advise(text, now)
        self._tick_params(now)
        self._tick_mission(now)

    def _advise(self, text: str, now: float) -> None:
        """Turn an autopilot text that shows a set-up problem into a hint to the operator (link/advice.py)."""
        hint = advice(text, self.cfg)
        if hint is None:
            return
        key, message = hint
        if now - self._advised.get(key, -math.inf) >= ADVICE_REPEAT_S:
            self._advised[key] = now
            self.reporter.status(reporting.WARNING, message)

    def _event(self, kind: str, detail: str, now: float) -> None:
        if kind == "bad_frame":
            return  # logged (rate-limited) by the link
        if kind == "unsigned":
            if now - self._unsigned_told_s >= 10.0:  # the operator is told, at most every 10 s
                self._unsigned_told_s = now
                self.reporter.status(reporting.WARNING, f"refused unsigned MAVLink: {detail}")
            return
        self.events.append((now, kind, detail))
        if kind == "connected":
            log.info("autopilot connected: %s", detail)
            hb = self.link.autopilot_heartbeat
            if hb is not None and hb.type not in _ROVER_TYPES:
                self.vehicle_problem = f"autopilot is MAV_TYPE {hb.type}, not a Rover/boat: no command"
                self.reporter.status(reporting.CRITICAL, self.vehicle_problem)
            else:
                self.vehicle_problem = None
            self._start_params(now)
            self.request_mission()
            if self.link.connects > 1:  # what was said while the link was down never arrived: say it again
                self.reporter.status(reporting.WARNING, f"link back, not engaged (disengaged: "
                                                        f"{self._last_disengage}); select {self.cfg.engage_mode} "
                                                        f"again to engage")
        elif kind == "lost":
            log.warning("autopilot link lost: %s", detail)
            self.telemetry.clear()
        elif kind == "rebooted":
            self.reporter.status(reporting.CRITICAL, f"autopilot rebooted ({detail})")
            self.fault = "autopilot rebooted"
            self.telemetry.clear()
            self.link.request_streams()
            self._start_params(now)
            self.request_mission()

    # -- parameters -----------------------------------------------------------------------------------

    def _start_params(self, now: float) -> None:
        groups = [_SYSID_GCS_NAMES, ("RCMAP_ROLL",), ("RCMAP_THROTTLE",)] + [(n,) for n in FAILSAFE_PARAMS]
        self.params = ParamFetcher(self.link.mav, self.cfg.vehicle_sysid, self.cfg.autopilot_compid, groups,
                                   self.cfg.param_timeout_s, self.cfg.param_retries)
        self.params.start(now)
        self.rc_params = None
        self.output = None
        self._output_built = False
        self.output_problem = "autopilot parameters not read yet"

    def _tick_params(self, now: float) -> None:
        p = self.params
        if p is None:
            return
        p.tick(now)
        if p.done and self.rc_params is None:
            self._params_read(now)
        if self.rc_params is not None:
            self.rc_params.tick(now)
            if self.rc_params.done and not self._output_built:
                self._output_built = True
                self._build_output()

    def _params_read(self, now: float) -> None:
        p = self.params
        check = check_failsafe_params(p.values, self.cfg.output)
        self.failsafe_problems = check.problems
        for problem in check.problems:
            self.reporter.status(reporting.CRITICAL, f"FAILSAFE RISK: {problem}")
        if check.ok:
            log.info("failsafe parameters protect the boat: %s", check.summary)
        gcs = self.cfg.gcs_sysid if self.cfg.gcs_sysid is not None else p.first(*_SYSID_GCS_NAMES)
        autopilot_gcs = p.first(*_SYSID_GCS_NAMES)
        if self.cfg.output == "direct" and gcs is not None and autopilot_gcs is not None and gcs != autopilot_gcs:
            self.reporter.status(reporting.CRITICAL, f"overrides sent as sysid {gcs:g} will be ignored: the "
                                                     f"autopilot's GCS sysid is {autopilot_gcs:g}")
        if gcs is None:
            self.output_problem = "GCS sysid unknown (SYSID_MYGCS/MAV_GCS_SYSID not read and not configured)"
        else:
            self.link.set_gcs_sysid(int(gcs))
        steer_ch = int(p.first("RCMAP_ROLL") or DEFAULT_DIRECT_MAPPING.steering.channel)
        thr_ch = int(p.first("RCMAP_THROTTLE") or DEFAULT_DIRECT_MAPPING.throttle.channel)
        if "RCMAP_ROLL" not in p.values or "RCMAP_THROTTLE" not in p.values:
            log.warning("RCMAP_ROLL/RCMAP_THROTTLE not read; using channels %d/%d", steer_ch, thr_ch)
        groups = [(f"RC{ch}_{k}",) for ch in (steer_ch, thr_ch) for k in ("MIN", "MAX", "TRIM", "DZ", "REVERSED")]
        self.rc_params = ParamFetcher(self.link.mav, self.cfg.vehicle_sysid, self.cfg.autopilot_compid, groups,
                                      self.cfg.param_timeout_s, self.cfg.param_retries)
        self.rc_params.start(now)
        self._channels = (steer_ch, thr_ch)

    def _build_output(self) -> None:
        steer_ch, thr_ch = self._channels
        try:
            self.mapping = DirectMapping(mapping_from_params(steer_ch, self.rc_params.values),
                                         mapping_from_params(thr_ch, self.rc_params.values))
        except ValueError as exc:
            self.output_problem = f"RC calibration unusable: {exc}"
            self.reporter.status(reporting.ERROR, self.output_problem)
            return
        # SERVO_OUTPUT_RAW feedback: servo n = RC channel n, same range, no dead zone on outputs
        self.telemetry.feedback_mapping = DirectMapping(dataclasses.replace(self.mapping.steering, dz_us=0),
                                                        dataclasses.replace(self.mapping.throttle, dz_us=0))
        if self.cfg.output == "direct":
            if self.link.gcs_mav is None:
                return  # output_problem already says why
            self.output = DirectOutput(self.link.gcs_mav, self.mapping, self.cfg.vehicle_sysid,
                                       self.cfg.autopilot_compid, self.cfg.direct_message)
        else:
            self.output = GuidedOutput(self.link.mav, self.cfg.vehicle_sysid, self.cfg.autopilot_compid,
                                       boot_ms=lambda: self.link.boot_ms)
        self.output_problem = None
        log.info("output %s ready: steering RC%d %s, throttle RC%d %s, as sysid %d", self.cfg.output, steer_ch,
                 self.mapping.steering, thr_ch, self.mapping.throttle,
                 (self.link.gcs_mav or self.link.mav).srcSystem)

    # -- mission --------------------------------------------------------------------------------------

    def request_mission(self) -> None:
        """Ask for a re-download and hash of the mission and the fence at the next link tick (also done on
        arming and engaging)."""
        self.mission_sync.request()
        self.fence_sync.request()

    def _tick_mission(self, now: float) -> None:
        t = self.telemetry
        selected = t.armed and t.mode == self.cfg.engage_mode
        if t.armed and not self._was_armed:
            self.request_mission()  # on arming
        if selected and self._last_mode != self.cfg.engage_mode:
            self.request_mission()  # on the operator selecting the engage mode
        self._was_armed, self._last_mode = t.armed, t.mode
        # while the operator's selection stands the plans are re-verified often: nothing the autopilot sends
        # tells a companion that a mission of the same size replaced the old one (reference sec. 3.2)
        period = (self.cfg.mission_verify_period_s if selected or self.supervisor.engaged
                  else self.cfg.mission_poll_period_s)
        sync = self.mission_sync
        was_denied = sync.upload_seen_s
        items = sync.tick(now, self.link.connected, period, t.mission_total)
        if items is not None:
            self._mission_downloaded(items, now)
        elif sync.failed and sync.last_end_s == now:
            if self.downloader.denied:
                if was_denied is None:
                    log.info("mission upload in progress on the autopilot: the download waits for it")
            else:
                outdated = t.mission_total is not None and t.mission_total != sync.downloaded_total
                if self.mission is None or outdated:
                    self.mission_problem = f"mission download failed: {self.downloader.error}"
        fence_items = self.fence_sync.tick(now, self.link.connected, period, None, home_item=False)
        if fence_items is not None:
            self._fence_downloaded(fence_items)

    def _mission_downloaded(self, items, now: float) -> None:
        took = self.downloader.finished_s - self.downloader.started_s
        verdict = self.mission_sync.classify(mission_hash(items))
        if verdict == "same":
            return  # keep the object the layers already hold (a re-download must not restart the mission)
        if verdict == "candidate":
            if self.mission is not None:
                log.info("the mission on the autopilot changed (%d items, downloaded in %.2f s): confirming",
                         len(items), took)
            return
        try:
            parsed = parse_mission(items, max_radius_m=self.cfg.max_mission_radius_m,
                                   max_speed_mps=self.cfg.max_mission_speed_mps,
                                   default_acceptance_m=self.cfg.default_acceptance_radius_m,
                                   origin=self.telemetry.origin)
        except MissionError as exc:
            changed = self.mission_problem != f"mission rejected: {exc}"
            self.mission_problem = f"mission rejected: {exc}"
            self.mission = None
            if changed:
                self.reporter.status(reporting.ERROR, self.mission_problem)
            return
        if self.telemetry.origin is None:
            self.telemetry.origin = parsed.origin
            log.info("local NED origin = mission home %.7f, %.7f", parsed.origin.lat_deg, parsed.origin.lon_deg)
        if not parsed.mission.waypoints:
            self.mission_problem = "mission has no waypoints"
        else:
            self.mission_problem = None
        self.mission = parsed
        log.info("mission %s: %d waypoints, downloaded in %.2f s (twice: confirmed)", parsed.digest[:12],
                 len(parsed.mission.waypoints), took)
        if self.mission_problem is None:
            self.reporter.status(reporting.INFO, f"mission {parsed.digest[:8]} with "
                                                 f"{len(parsed.mission.waypoints)} waypoints")
        for listener in self.mission_listeners:
            listener(parsed)

    def _fence_downloaded(self, items) -> None:
        verdict = self.fence_sync.classify(mission_hash(items, skip_home=False))
        if verdict != "confirmed":
            return
        try:
            fence = parse_fence(items)
        except FenceError as exc:
            self.fence_problem = f"fence rejected: {exc}"
            self.reporter.status(reporting.ERROR, self.fence_problem)
            return  # self.fence stays the latest valid one
        self.fence, self.fence_problem = fence, None
        log.info("fence: %d polygons, %d circles", len(fence.polygons), len(fence.circles))
        if not fence.empty:
            self.reporter.status(reporting.INFO, f"fence with {len(fence.polygons)} polygons, "
                                                 f"{len(fence.circles)} circles")
        for listener in self.fence_listeners:
            listener(fence)

    # -- controller task ------------------------------------------------------------------------------

    def sample(self) -> StateSample:
        self.last_sample = self.telemetry.sample(self.clock())
        return self.last_sample

    def control_tick(self, source: CommandSource) -> TickResult:
        """One controller step: supervise, and if engaged compute and send the command."""
        sample = self.sample()
        t = self.telemetry
        if sample.ok and self.mission is not None:
            far = far_from_mission(sample.state, self.mission.mission, self.cfg.max_distance_from_mission_m)
            if far is not None:
                sample = self.last_sample = dataclasses.replace(sample, state=None, reason=far)
        mission_reason = self.mission_problem if self.mission_problem is not None else self.mission_veto
        if mission_reason is None and self.mission_sync.verifying and not self.supervisor.engaged:
            mission_reason = "verifying the mission (download in progress)"
        fault = self.fault or self.vehicle_problem or self.output_problem
        now = self.clock()
        gcs_age = None
        if self.cfg.engage_requires_gcs_command:
            seen = self.link.last_gcs_command_s
            gcs_age = math.inf if seen is None else now - seen
        inputs = SupervisorInputs(self.link.connected, t.armed, t.mode, sample.reason, mission_reason, fault, now,
                                  gcs_age)
        tr = self.supervisor.update(inputs)
        if tr is not None:
            self._report_transition(tr.kind, tr.reason)
        ready = (not self.supervisor.engaged and self.supervisor.idle_confirmed and self.supervisor.latched is None
                 and mission_reason is None and fault is None and sample.ok)
        if ready and not self._ready_said:
            # the operator's cue: from now on arming in (or selecting) the engage mode, held 2 s, engages
            self.reporter.status(reporting.NOTICE, f"ready: arm and select {self.cfg.engage_mode} to engage")
        self._ready_said = ready or (self._ready_said and not self.supervisor.engaged
                                     and self.supervisor.idle_confirmed)
        if not self.supervisor.engaged:
            if tr is not None and tr.kind == "disengage":
                self._releases_due = RELEASE_REPEATS
            if self._releases_due > 0:
                self._releases_due -= 1
                self._release()
            elif self.cfg.idle_output == "neutral" and isinstance(self.output, DirectOutput) and self.link.connected:
                self.output.send(ActuatorCommand(0.0, 0.0))  # RC "sticks centred": zero throttle, rudder amidships
            if self.fault and not (t.armed and t.mode == self.cfg.engage_mode):
                self.fault = None  # the operator took over: the fault is acknowledged
            return TickResult(None, False, self.supervisor.last_reason)
        try:
            cmd = source(sample.state, self.mission.mission)
            self._send(cmd, sample.state)
            self._report_progress(getattr(getattr(source, "follower", None), "index", None))
        except Exception as exc:
            self.fault = f"{type(exc).__name__}: {exc}"
            tr = self.supervisor.update(dataclasses.replace(inputs, fault=self.fault))
            if tr is not None:
                self._report_transition(tr.kind, tr.reason)
            self._releases_due = RELEASE_REPEATS - 1
            self._release()
            return TickResult(None, False, self.supervisor.last_reason)
        return TickResult(cmd, True, self.supervisor.last_reason)

    def _report_progress(self, index: int | None) -> None:
        """Mission progress to the ground station as ArduPilot's AUTO reports its own: MISSION_ITEM_REACHED
        (from the companion's component) for each waypoint passed, and MAV_CMD_DO_SET_MISSION_CURRENT to the
        autopilot so that its MISSION_CURRENT stream (what ground stations show as the active waypoint, and
        where AUTO resumes) follows the companion; STATUSTEXT when the mission is complete."""
        pm = self.mission
        if index is None or pm is None or not pm.waypoint_seqs:
            return
        if self._progress_digest != pm.digest:
            self._progress_digest, self._progress_index = pm.digest, 0
        n = len(pm.waypoint_seqs)
        index = min(index, n)
        if index <= self._progress_index:
            return
        for k in range(self._progress_index, index):
            self.link.mav.mission_item_reached_send(pm.waypoint_seqs[k])
            log.info("waypoint %d (seq %d) passed", k + 1, pm.waypoint_seqs[k])
        self._progress_index = index
        self.link.command_long(MAV_CMD_DO_SET_MISSION_CURRENT, float(pm.waypoint_seqs[min(index, n - 1)]))
        if index >= n:
            self.reporter.status(reporting.INFO, f"mission complete: {n} waypoints passed")

    def _send(self, cmd: Command, state: VesselState) -> None:
        if isinstance(cmd, ActuatorCommand):
            reason = check_command(cmd)
            if reason:
                raise ValueError(reason)
            if not isinstance(self.output, DirectOutput):
                raise TypeError("an ActuatorCommand needs the direct output path")
            self.output.send(cmd)
        elif isinstance(cmd, GuidedSetpoint):
            if not isinstance(self.output, GuidedOutput):
                raise TypeError("a GuidedSetpoint needs the guided output path")
            self.output.send(cmd, state.heading_rad)
        else:
            raise TypeError(f"command source returned {type(cmd).__name__}")
        self.commands_sent += 1

    def _release(self) -> None:
        if self.output is None or not self.link.connected:
            return
        if self.cfg.idle_output == "neutral" and isinstance(self.output, DirectOutput):
            self.output.send(ActuatorCommand(0.0, 0.0))
        else:
            self.output.release()

    def _report_transition(self, kind: str, reason: str) -> None:
        if kind == "engage":
            self.reporter.status(reporting.NOTICE, f"engaged: {reason}")
            self.mission_sync.request()  # re-verify the mission on engage
        elif kind == "disengage":
            self._last_disengage = reason
            self.reporter.status(reporting.WARNING, f"disengaged: {reason}")
        elif kind == "latched":
            self.reporter.status(reporting.WARNING, reason)
        else:
            self.reporter.status(reporting.INFO, f"waiting: {reason}")

    def shutdown(self) -> None:
        """Release the output (a few times, in case of loss) and close the link."""
        if self.output is not None and self.link.is_open:
            for _ in range(3):
                self.output.release()
        if self.link.is_open:
            self.reporter.status(reporting.NOTICE, "companion stopping, output released")
        self.link.close()
