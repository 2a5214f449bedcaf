"""The autonomy core: every layer's wiring written once, for the boat and for the simulator.

One core (DESIGN.md "One autonomy core, two drivers") is given the time and the inputs that arrived and
returns the command; two drivers run it:

- the real-time driver (:mod:`companion.autonomy`, behind ``companion run``): MAVLink and UDP inputs, the
  threaded :class:`~companion.loop.Scheduler` with the slow layers on worker threads, STATUSTEXT out;
- the lock-step driver (:mod:`companion.scenario.runner`, behind ``companion scenario``): the SITL boat,
  traffic and sensor emitters in-process, the same scheduler with ``threaded=False`` on simulation time,
  so the slow layers are computed synchronously at their release times.

Data flow and rates (Paper I Fig. 1; each layer's rate, deadline, handover and fallback is here)::

    own-ship states, AIS reports, radar scans --> Tracker (radar scans motion-compensated, "sensors" task)
    "tracks" task (tracks_period_s) --> tracks --> COLREGs interpreter --> label events (status)
    mission --> desired trajectory p_d(t) along its legs
    "shortterm_<bcmpc|dw>" slow task (its period_s) --> MotionPlan, handed over when on time
    command(state, mission, now): FF-FB-C follows plan.reference(t); with no plan, a failed or a stale one
                                  (older than plan_max_age_periods), or below min_plan_speed_mps, it follows
                                  the active mission leg directly and says so (layer LEG)

The core reads no clock and opens no socket: time comes with every call, output goes through the
:class:`CoreSink` the driver gives it (status texts for the operator, decision-log records).
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Protocol

import numpy as np

from companion.chart import Chart, waypoint_problem
from companion.colregs.config import load_colregs_config
from companion.colregs.geometry import Duty, Situation
from companion.colregs.interpreter import ColregsInterpreter, ColregsUpdate
from companion.config import CONFIG_DIR, load, param
from companion.control import Setpoint, VesselController, load_control_config
from companion.geo import GeoOrigin
from companion.link import reporting
from companion.link.actuators import GuidedSetpoint
from companion.link.follower import WaypointFollower
from companion.link.settings import FollowerConfig
from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.guidance import DesiredTrajectory
from companion.planning.handover import hold_reason, join_at_nearest, rejoin_blocked
from companion.planning.high_level.config import load_high_level_config
from companion.planning.high_level.plan import plan_mission
from companion.planning.mid_level import MidLevelLayer, load_mid_level_config
from companion.planning.occupancy import OccupancyGrid, build_grid
from companion.planning.ship_domain import ShipDomain
from companion.planning.short_term import make_layer
from companion.planning.stand_on import FREE, StandOnConfig, StandOnGate
from companion.sensors.intake import IntakeConfig, SensorIntake
from companion.sensors.radar import Pose, PoseHistory
from companion.state import ActuatorCommand, Mission, MotionReference, Track, VesselState
from companion.tracking.config import load_tracking_config
from companion.tracking.publish import PublishConfig
from companion.tracking.tracker import Tracker

LAYER_PLACEHOLDER, LAYER_LEG, LAYER_BCMPC, LAYER_DW, LAYER_DONE = 1.0, 2.0, 3.0, 4.0, 5.0
PIPELINES = ("bcmpc", "dw", "follower")
#: which layers run above the short-term layer (Paper I Fig. 1): the papers' single-layer experiments or all
LAYER_SETS = ("short", "mid", "high", "full")


@dataclass(frozen=True)
class AutonomyConfig:
    """Section ``autonomy`` of config/companion.yaml: which command source runs and how the layers are wired."""

    pipeline: str = param("bcmpc", choices=PIPELINES,
                          doc="bcmpc / dw: tracker + COLREGs + short-term layer + FF-FB-C; follower: the "
                              "link's placeholder LOS follower")
    clock: str = param("monotonic", choices=("monotonic", "autopilot"),
                       doc="the loop's clock: monotonic wall time, or the autopilot's time_boot_ms (follows a "
                           "SITL running at a speed-up)")
    tracks_period_s: float = param(1.0, min=0.1, max=10.0,
                                   doc="tracker output + COLREGs interpreter period (AIS/radar arrive in between)")
    plan_max_age_periods: float = param(3.0, min=1.0, max=20.0,
                                        doc="a plan older than this many short-term periods is not followed")
    min_plan_speed_mps: float = param(1.0, min=0.0, max=10.0,
                                      doc="below this own speed the short-term layer is not run (its plans from "
                                          "near rest are erratic); the controller follows the leg, reported")
    default_speed_mps: float = param(5.0, min=0.1, max=30.0, doc="desired speed of legs without DO_CHANGE_SPEED")
    sensor_inputs: bool = param(False, doc="also read NMEA AIS and radar plots over UDP (ports from sensors_file)")
    sensors_file: str = param("sensors.yaml", doc="SensorInputConfig (section inputs), relative to config/")
    publish_tracks: bool = param(True, doc="re-publish confirmed tracks to the ground station (AIS_VESSEL, "
                                           "ADSB_VEHICLE) from the companion identity; docs/tracking.md")
    publish: PublishConfig = param(default_factory=PublishConfig)
    log_path: str | None = param(None, doc="JSON-lines log of plans, references, labels and task stats")
    log_reference_every: int = param(1, min=1, max=1000, doc="log the reference every n-th controller tick")
    layers: str = param("short", choices=LAYER_SETS,
                        doc="above the short-term layer: short (nothing, the mission legs), mid (the mid-level MPC on "
                            "the legs), high (the high-level energy-optimised plan), full (high -> mid -> short)")
    mid_level_file: str = param("mid_level.yaml", doc="MidLevelConfig, relative to config/")
    chart_file: str | None = param(None, doc="GeoJSON chart (land, shoals, exclusion zones), relative to config/ or "
                                             "absolute; the autopilot's geofence is added to it")
    high_level_file: str = param("high_level.yaml", doc="HighLevelConfig, relative to config/")
    short_term_chart_margin_m: float = param(100.0, min=0.0, doc="static-obstacle margin of the BC-MPC grid "
                                                                 "(Paper I Sec. 6.1: 100 m)")
    chart_cell_m: float = param(10.0, min=1.0, max=100.0, doc="BC-MPC occupancy grid cell")
    current_speed_mps: float = param(0.0, min=0.0, max=5.0, doc="ocean current for the high level (operator's "
                                                                 "estimate; lock-step: the scenario's)")
    current_direction_deg: float = param(0.0, min=-360.0, max=360.0, doc="direction the current flows towards")
    mission_legs: str = param("active", choices=("active", "all"),
                              doc="the mission trajectory of the short-term layer (layers: short): active = the leg "
                                  "to the active waypoint, continued straight past it and rebuilt from the boat "
                                  "when it is passed (the boat sails through every waypoint); all = every "
                                  "remaining leg (corners cut by the boat's lag behind the path particle)")


def load_autonomy_config(path=CONFIG_DIR / "companion.yaml") -> AutonomyConfig:
    return load(path, AutonomyConfig, section="autonomy")


class CoreSink(Protocol):
    """Where the core's output for people goes: the driver decides (STATUSTEXT + log, or a list).
    ``recording`` False: the core does not build decision-log records at all (the hot path stays lean)."""

    recording: bool

    def status(self, severity: int, text: str, time_s: float) -> None: ...

    def record(self, kind: str, time_s: float, fields: dict) -> None: ...


class NullSink:
    """A sink that keeps nothing (tests, benchmarks)."""

    recording = False

    def status(self, severity: int, text: str, time_s: float) -> None:
        pass

    def record(self, kind: str, time_s: float, fields: dict) -> None:
        pass


@dataclass(frozen=True)
class ShortTermOutcome:
    """What one short-term release produced (never raises into the scheduler)."""

    time_s: float
    plan: object | None  # MotionPlan / DwPlan
    result: object | None
    error: str | None
    compute_s: float
    idle: str | None = None  # why it did not plan (not engaged, no mission): not a failure
    followed: object | None = None  # the DesiredTrajectory it planned on (the nominal, or a mid-level plan)


@dataclass(frozen=True)
class HighLevelOutcome:
    """What one high-level release produced: a plan for mission/chart version ``version``, or an error."""

    time_s: float
    version: int
    plan: object | None  # HighLevelPlan
    error: str | None
    compute_s: float


@dataclass(frozen=True)
class MidLevelOutcome:
    """What one mid-level release produced (its planner reports failures in the result, never raises)."""

    time_s: float
    step: object | None  # MidLevelStep
    error: str | None
    compute_s: float
    nominal: object | None = None  # the DesiredTrajectory it planned on (a late result on an old one is dropped)


@dataclass(frozen=True)
class TaskOffsets:
    """First release of each core task after ``schedule``: staggered in real time so the tasks of one
    instant do not pile onto one loop iteration; all zero in lock-step (simulation instants are exact)."""

    sensors_s: float = 0.015
    tracks_s: float = 0.02
    short_term_s: float = 0.03
    high_level_s: float = 0.025
    mid_level_s: float = 0.028


LOCKSTEP_OFFSETS = TaskOffsets(0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LayerHealth:
    """One layer's health at ``time_s``: when it last ran, how long it took, how old its result in use is,
    and what the boat follows instead when that result is not used (None: the layer's own result)."""

    layer: str
    last_run_s: float | None
    duration_ms: float | None
    result_age_s: float | None
    fallback: str | None


def mission_trajectory(mission: Mission, start_ne: tuple[float, float], start_time_s: float, from_index: int,
                       default_speed_mps: float, legs: int | None = None) -> DesiredTrajectory:
    """The mission's remaining legs as p_d(t): straight lines from ``start_ne`` through the waypoints
    from ``from_index`` on (only ``legs`` of them if given), each leg sailed at its waypoint's speed
    (DO_CHANGE_SPEED) or the default."""
    pts = [start_ne]
    speeds = []
    for wp in mission.waypoints[from_index:]:
        if legs is not None and len(speeds) >= legs:
            break
        gap = math.hypot(wp.north_m - pts[-1][0], wp.east_m - pts[-1][1])
        if gap < 1e-3 or (len(pts) == 1 and gap <= wp.acceptance_radius_m):
            # a waypoint where the boat is (e.g. the start), or one it has reached, is no leg: a leg of
            # 0.8 m to the start waypoint, continued past it, sent the BC-MPC 33 deg off course at engage
            continue
        pts.append((wp.north_m, wp.east_m))
        speeds.append(wp.speed_mps if wp.speed_mps else default_speed_mps)
    if len(pts) < 2:
        raise ValueError("no mission leg left to follow")
    p = np.asarray(pts, dtype=float)
    seg = np.hypot(*np.diff(p, axis=0).T)
    t = start_time_s + np.concatenate([[0.0], np.cumsum(seg / np.asarray(speeds))])
    return DesiredTrajectory(tuple(t), tuple(p[:, 0]), tuple(p[:, 1]))


def plan_speed_fields(res, nominal: DesiredTrajectory | None, followed: DesiredTrajectory | None = None) -> dict:
    """The plan record's speed fields: the chosen plan's top speed reference over its horizon (U_max), the
    BC-MPC's speed cap in force and the nominal speed it came from, which rule decided (normal, cap_exception,
    all_in_collision), the Rule 17(c) / 14(a) filters applied or waived, where the nominal trajectory ends
    (a plan past it runs on its extension), and the speed of the trajectory it planned on at the plan time
    (U_follow) and whether that was the nominal or a mid-level plan (follows)."""
    out = {"U_max": round(float(np.max(res.plan.arrays(res.times_s)[0])), 3)} if hasattr(res.plan, "arrays") else {}
    if hasattr(res, "speed_cap_mps"):
        out.update(cap=round(float(res.speed_cap_mps), 3), U_nom=round(float(res.nominal_speed_mps), 3),
                   rule=res.decided_by, filters=list(res.course_filters))
    if nominal is not None:
        out["nominal_end_t"] = round(float(nominal.times_s[-1]), 1)
    if followed is not None and res.times_s is not None and len(res.times_s):
        _, _, vn, ve = followed.sample(float(res.times_s[0]))
        out["U_follow"] = round(float(np.hypot(vn, ve)), 3)
        out["follows"] = "nominal" if followed is nominal else "mid level"
    return out


def at_time(state: VesselState, t_s: float) -> VesselState:
    """The own-ship state dead-reckoned (constant course and speed) to ``t_s``."""
    dt = t_s - state.time_s
    if abs(dt) < 1e-6:
        return state
    return replace(state, time_s=t_s, north_m=state.north_m + state.sog_mps * math.cos(state.cog_rad) * dt,
                   east_m=state.east_m + state.sog_mps * math.sin(state.cog_rad) * dt)


class AutonomyCore:
    """Tracker -> COLREGs interpreter -> short-term layer -> FF-FB-C, with the layers' scheduling and fallbacks.

    Driver contract (all calls on the loop thread, except the slow tasks the scheduler may put on workers):
    ``schedule(scheduler)`` once; then feed ``observe_own``, ``ingest_ais_vessel``, ``ingest_radar`` (or the
    intake's NMEA/UDP readers) as inputs
    arrive, ``set_mission`` on a new mission, ``on_engage``/``disengaged`` on the link's transitions, and
    call ``command(state, mission, now)`` at the controller rate while engaged.
    """

    def __init__(self, cfg: AutonomyConfig, follower_cfg: FollowerConfig, *, output: str = "direct",
                 config_dir: Path = CONFIG_DIR, sink: CoreSink | None = None, grid: OccupancyGrid | None = None,
                 bcmpc_file: Path | None = None, tracker: Tracker | None = None,
                 work_timer: Callable[[], float] = time.perf_counter, mid_level_timeout_s: float | None = None):
        if cfg.pipeline not in ("bcmpc", "dw"):
            raise ValueError(f"the autonomy core runs bcmpc or dw, not {cfg.pipeline!r}")
        self.cfg = cfg
        self.output = output
        self.sink: CoreSink = sink or NullSink()
        control_cfg = load_control_config(config_dir / "control.yaml")
        self.model = load_vessel_model(control_cfg.vessel_path())
        self.controller = VesselController(self.model, control_cfg)
        self.control_period_s = control_cfg.period_s
        self.accel_mps2 = control_cfg.reference_filter.speed_accel_max_mps2
        self.short_term = make_layer(self.model, cfg.pipeline, grid, config_dir, bcmpc_file)
        self.period_s = float(self.short_term.config.period_s)
        self.tracking_cfg = load_tracking_config(config_dir / "tracking.yaml")
        self.tracker = tracker if tracker is not None else Tracker(self.tracking_cfg)
        self.colregs = ColregsInterpreter(load_colregs_config(config_dir / "colregs.yaml"))
        self.follower = WaypointFollower(follower_cfg)
        self.poses = PoseHistory(max_age_s=30.0)
        # bounded sensor input -> tracker (companion/sensors/intake.py; section intake of the sensors file). Its
        # per-tick work budget is wall time (``work_timer``); lock-step gives a timer that never runs out.
        self.intake = SensorIntake(load(config_dir / cfg.sensors_file, IntakeConfig, section="intake"),
                                   self.tracker, self.poses, status=self._intake_status, timer=work_timer)
        self.origin: GeoOrigin | None = None  # the NED origin (the mission's home), set by the driver
        self._sensors_now = 0.0
        self._label_texts_s: deque[float] = deque()  # when label texts went to the operator (budget window)
        self._labels_untold = 0
        self._labels_summed_s = -math.inf
        self.track_listeners: list[Callable[[tuple[Track, ...], ColregsUpdate, float], None]] = []
        self.plan_listeners: list[Callable[[ShortTermOutcome, tuple[Track, ...]], None]] = []
        self.truth_tracks: Callable[[float], tuple[Track, ...]] | None = None  # lock-step "truth" sensors
        self.retrodiction: bool | None = None  # None: the tracker config's choice
        self.task_name = f"shortterm_{cfg.pipeline}"
        self.high_cfg = load_high_level_config(config_dir / cfg.high_level_file)
        self.current_ne = (cfg.current_speed_mps * math.cos(math.radians(cfg.current_direction_deg)),
                           cfg.current_speed_mps * math.sin(math.radians(cfg.current_direction_deg)))
        self.chart: Chart | None = None
        self.mission_veto: str | None = None  # why the mission is refused (a waypoint on land): never engage on it
        self._plan_version = 0  # bumped on every new mission / chart / engagement: the high level re-plans
        self._high_done = -1
        self._high_plan = None  # HighLevelPlan of the current version
        self._high_time_s = 0.0
        self._high_held: str | None = None  # why a new high-level plan waits (stand-on), None: adopted
        self._port_stand_on_course: float | None = None  # Rule 17(c): no port turn from it (None: free)
        self._port_so_ids: set = set()  # tracks stood on for that crossed from port (Rule 17(c))
        # Rule 17(a)(i) / (a)(ii) / (b) for the short-term layer (companion/planning/stand_on.py)
        domain = getattr(self.short_term.config, "domain", None) or ShipDomain()
        self.stand_on = StandOnGate(load(config_dir / "colregs.yaml", StandOnConfig, section="stand_on"), domain)
        self._stand_on_held: frozenset = frozenset()  # the tracks the short-term layer plans without (HOLD)
        self._head_on_course: float | None = None  # Rule 14(a): no port turn from it before the HO vessel passes
        self.mid = None
        if cfg.layers in ("mid", "full"):  # its own interpreter, evaluated at the mid level's instants (Paper I)
            mid_cfg = load_mid_level_config(config_dir / cfg.mid_level_file)
            if mid_level_timeout_s is not None:  # lock-step: no wall-clock budget, deterministic runs
                mid_cfg = replace(mid_cfg, solver=replace(mid_cfg.solver, timeout_s=mid_level_timeout_s))
            self.mid = MidLevelLayer(mid_cfg, envelope_of(self.model), load_colregs_config(config_dir / "colregs.yaml"))
        self.static_ellipses: tuple = ()  # the chart as ellipses for the mid level (it adds its own margin)
        self._nominal: DesiredTrajectory | None = None  # the high-level plan or the legs: the mid level's input
        self._mid_failure: str | None = None
        self._land = None  # the chart's blocked area (shapely), made when first needed (_replan_if_cut_off)
        # label-triggered mid-level runs (mid_level.yaml replan_on_label): when the next run is due, the last one
        self._mid_due_s, self._mid_last_s = -math.inf, -math.inf
        self.mid_poll_s: float | None = None  # the mid-level task's release period (core.schedule)
        self.mid_listeners: list[Callable[[MidLevelOutcome], None]] = []
        self._mission: Mission | None = None
        self._trajectory: DesiredTrajectory | None = None
        self._engaged_since: float | None = None
        self._cstate = None
        self._last_tick_s: float | None = None
        self._plan = None
        self._plan_time_s = -math.inf
        self._plan_tracks: tuple[Track, ...] = ()
        self._mode = "none"
        self._last_ref: MotionReference | None = None
        self._last_speed_d = 0.0
        self._last_course_d = 0.0
        self._own: VesselState | None = None
        self._tracks: tuple[Track, ...] = ()
        self._last_error: str | None = None
        self._last_release_s: float | None = None
        self._last_compute_s: float | None = None
        self._ticks = 0
        self._lock = threading.Lock()
        self.counts = {"ais_vessel": 0, "ais_nmea": 0, "radar_scans": 0, "ais_before_origin": 0,
                       "plans": 0, "plan_failures": 0, "plan_switches": 0, "all_in_collision": 0,
                       "published_ais_vessel": 0, "published_adsb_vehicle": 0, "ais_echo_withheld": 0}
        self.labels_seen: deque[dict] = deque(maxlen=1000)
        self.command_s: deque[float] = deque(maxlen=20000)  # the core's part of each controller tick
        self.plan_mission = plan_mission  # the high level's planner (lock-step campaigns: a PlanCache's plan)

    # -- scheduling -----------------------------------------------------------------------------------

    def schedule(self, scheduler, offsets: TaskOffsets = TaskOffsets()) -> None:
        """Add the core's tasks to ``scheduler`` (threaded in real time, inline in lock-step)."""
        scheduler.add("sensors", 0.05, self.sensors_task, offset_s=offsets.sensors_s)
        scheduler.add("tracks", self.cfg.tracks_period_s, self.tracks_task, offset_s=offsets.tracks_s)
        if self.cfg.layers in ("high", "full"):  # before the layers below: in lock-step a plan at t is used at t
            scheduler.add("highlevel", 1.0, self.high_level_task, slow=True, on_demand=True,
                          deadline_s=self.high_cfg.max_cpu_time_s * 4 + 30.0, on_result=self.on_high_level,
                          offset_s=offsets.high_level_s)
        if self.mid is not None:  # replan_on_label: polled at the interpreter's period, run when due (mid_level_task)
            mc = self.mid.config
            polled = mc.replan_on_label != "fixed"
            poll = self.mid_poll_s = min(self.cfg.tracks_period_s, mc.period_s) if polled else mc.period_s
            scheduler.add("midlevel", poll, self.mid_level_task, slow=True, deadline_s=mc.period_s,
                          on_demand=polled, on_result=self.on_mid_level, offset_s=offsets.mid_level_s)
        scheduler.add(self.task_name, self.period_s, self.short_term_task, slow=True,
                      on_result=self.on_short_term, offset_s=offsets.short_term_s)

    @property
    def layer(self) -> float:
        return {"plan": LAYER_BCMPC if self.cfg.pipeline == "bcmpc" else LAYER_DW, "leg": LAYER_LEG,
                "done": LAYER_DONE}.get(self._mode, LAYER_LEG)

    @property
    def engaged(self) -> bool:
        return self._engaged_since is not None

    @property
    def own(self) -> VesselState | None:
        return self._own

    @property
    def tracks(self) -> tuple[Track, ...]:
        return self._tracks

    @property
    def trajectory(self) -> DesiredTrajectory | None:
        return self._trajectory

    @property
    def nominal(self) -> DesiredTrajectory | None:
        """The nominal trajectory (the high-level plan or the mission legs): the mid level's input, which
        ``trajectory`` is until the mid level's first plan replaces it."""
        return self._nominal

    def _status(self, severity: int, text: str, now: float) -> None:
        self.sink.status(severity, text, now)

    # -- inputs (loop thread) -------------------------------------------------------------------------

    def observe_own(self, state: VesselState) -> None:
        """A new own-ship state (the pose history compensates radar scans; the layers plan from it)."""
        if self.poses.newest_time_s is None or state.time_s > self.poses.newest_time_s:
            self.poses.add(Pose(state.time_s, state.north_m, state.east_m, state.heading_rad))
            self._own = state

    def ingest_ais_vessel(self, msg, rx_time_s: float) -> None:
        """An AIS_VESSEL (pymavlink message or its fields): queued, decoded in ``sensors_task``."""
        self.intake.push_ais_vessel(msg, rx_time_s)

    def ingest_radar(self, scan_time_s: float, plots: list, rx_time_s: float) -> None:
        """A decoded radar scan (plots in the sensor frame); motion-compensated in ``sensors_task``."""
        self.intake.push_radar((scan_time_s, plots), rx_time_s)

    def set_mission(self, mission: Mission, now: float) -> None:
        self._mission = mission
        self._plan_version += 1
        self._high_plan = None
        self._validate_mission(now)
        self.follower.reset(mission, self._own)
        if self._engaged_since is not None and self._own is not None:
            self._rebuild_trajectory(self._own, now)
            self._status(reporting.INFO, "new mission: short-term layer re-planned along it", now)

    def set_chart(self, chart: Chart | None, now: float, short_term_margin_m: float | None = None,
                  cell_m: float | None = None, mid_ellipses: tuple | None = None) -> None:
        """The chart (GeoJSON and/or geofence): the BC-MPC grid (``short_term_margin_m`` and ``cell_m``, default
        the config's), mission validation, the high level, and the mid level as ellipses covering it
        (``mid_ellipses`` instead, e.g. a scenario's own Paper I ellipses)."""
        self.chart = chart if chart is not None and not chart.empty else None
        self._land = None  # its blocked area for handover.rejoin_blocked, made when first needed
        if mid_ellipses is not None:
            self.static_ellipses = tuple(mid_ellipses)
        else:
            self.static_ellipses = self.chart.ellipses(0.0) if self.chart is not None and self.mid else ()
        grid = None
        if self.chart is not None:
            margin = self.cfg.short_term_chart_margin_m if short_term_margin_m is None else short_term_margin_m
            grid = build_grid(self.chart.occupancy_polygons(), margin, cell_m or self.cfg.chart_cell_m)
        if hasattr(self.short_term, "grid"):
            self.short_term.grid = grid
        self._plan_version += 1
        self._high_plan = None
        self._validate_mission(now)

    def _validate_mission(self, now: float) -> None:
        """A waypoint on land or in an exclusion zone refuses the mission (the link never engages on it)."""
        why = None
        if self._mission is not None and self.chart is not None:
            why = waypoint_problem(self._mission, self.chart)
        veto = f"mission refused: {why}" if why else None
        if veto != self.mission_veto and veto is not None:
            self._status(reporting.ERROR, veto[:150], now)
        self.mission_veto = veto

    # -- high level (worker thread in real time, inline in lock-step) ---------------------------------------

    def high_level_task(self, release: float) -> HighLevelOutcome | None:
        """Plan the mission (layers ``full``) once per mission/chart/engagement version, from the own ship when
        engaged (else from the mission's home), through the waypoints not yet reached."""
        version, mission, chart = self._plan_version, self._mission, self.chart
        if mission is None or self.mission_veto is not None or version == self._high_done:
            return None
        own = at_time(self._own, release) if self.engaged and self._own is not None else None
        done = self.follower.index if own is not None and self.follower.mission is mission else 0
        if 0 < done < len(mission.waypoints):  # a re-plan under way (chart change, re-engagement): from the boat
            mission = replace(mission, waypoints=mission.waypoints[done:])  # through the legs still to sail
        t0 = time.perf_counter()
        try:
            plan = self.plan_mission(mission, chart if chart is not None else Chart(()), self.model, self.high_cfg,
                                     start=own, current_ne=self.current_ne)
        except Exception as exc:  # reported on the loop thread; the short-term layer follows the legs
            return HighLevelOutcome(release, version, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
        return HighLevelOutcome(release, version, plan, None, time.perf_counter() - t0)

    def on_high_level(self, out: HighLevelOutcome | None) -> None:
        if out is None:
            return
        self._high_done = max(self._high_done, out.version)
        if out.version != self._plan_version:
            return  # planned for a mission, chart or engagement that has changed since
        now = out.time_s
        if out.error is not None:
            self._status(reporting.ERROR, f"high level failed: {out.error}; following the mission legs"[:150], now)
            return
        plan = out.plan
        if plan.status == "refused":
            self.mission_veto = f"mission refused: {plan.reason}"
            self._status(reporting.ERROR, self.mission_veto[:150], now)
            return
        self._high_plan, self._high_time_s = plan, out.time_s
        self._status(reporting.INFO if plan.status == "optimal" else reporting.WARNING,
                     f"high level: {plan.summary()} in {out.compute_s:.1f} s"[:150], now)
        if self.engaged and self._own is not None:
            arrived = max(now, self._own.time_s)
            self._high_held = hold_reason(s.track_id for s in self.colregs.situations.values()
                                          if s.duty is Duty.STAND_ON)
            if self._high_held is not None:  # Rule 17(a)(i): no route change while standing on
                self._status(reporting.NOTICE, f"high level: plan held, {self._high_held}"[:150], arrived)
            else:
                self._rebuild_trajectory(self._own, arrived)

    # -- mid level (worker thread in real time, inline in lock-step) ---------------------------------------

    def mid_level_task(self, release: float) -> MidLevelOutcome | None:
        """Paper I: the interpreter and the mid-level NLP at the same instant, every 60 s, on the nominal
        trajectory (the high-level plan or the legs); its plan is what the short-term layer follows."""
        nominal, own, tracks = self._nominal, self._own, self._tracks
        if not self.engaged or nominal is None or own is None or self._mode == "done":
            return None
        if self.mid.config.replan_on_label != "fixed":  # polled: run every period_s, or earlier when a label asks (tracks_task)
            if release < self._mid_due_s - 1e-9:
                return None
            self._mid_due_s, self._mid_last_s = release + self.mid.config.period_s, release
        t0 = time.perf_counter()
        try:
            step = self.mid.step(at_time(own, release), tracks, nominal, self.static_ellipses, self.current_ne,
                                 release)
        except Exception as exc:  # reported on the loop thread; the short-term layer follows the nominal
            return MidLevelOutcome(release, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0,
                                   nominal)
        return MidLevelOutcome(release, step, None, time.perf_counter() - t0, nominal)

    def on_mid_level(self, out: MidLevelOutcome | None) -> None:
        if out is None or not self.engaged or out.time_s < (self._engaged_since or 0.0):
            return
        now = out.time_s
        if self._mid_result_stale(out):
            self._status(reporting.NOTICE, "mid level: result on a replaced route dropped; re-planning", now)
            if self.mid is not None:
                self.mid.next_run_s = -math.inf
            return
        self._replan_if_cut_off(now)
        if out.error is not None:
            failure = f"mid level failed: {out.error}"
        else:
            res = out.step.result
            failure = None if res.ok else f"mid level {res.status}: {res.reason}; {res.fallback or 'its plan followed'}"
            self._trajectory = res.trajectory  # a new plan, the previous one, or the nominal trajectory
        if failure != self._mid_failure:  # each new failure once, and the recovery
            if failure is not None:
                self._status(reporting.WARNING, failure[:150], now)
            elif self._mid_failure is not None:
                self._status(reporting.NOTICE, "mid level planning again", now)
            self._mid_failure = failure
        for listener in self.mid_listeners:
            listener(out)

    def _replan_if_cut_off(self, now: float) -> None:
        """A high-level plan the boat can no longer rejoin on her side of an island (handover.rejoin_blocked)
        is planned again from where she is, through the waypoints still to sail (at most one pending)."""
        own, plan = self._own, self._high_plan
        if (own is None or plan is None or self._nominal is None or self.chart is None
                or self._plan_version != self._high_done or self._high_held is not None):
            return
        if self._land is None:  # the chart's land, once per chart (set_chart clears it)
            self._land = self.chart.blocked(0.0)
        if rejoin_blocked(self._nominal, own.north_m, own.east_m, self._land):
            self._plan_version += 1  # the high-level task plans again from the boat (high_level_task)
            self._status(reporting.NOTICE, "high level: re-planning from here, the plan is across land", now)

    def _mid_result_stale(self, out: MidLevelOutcome) -> bool:
        """A late mid-level result planned on a nominal trajectory that has been replaced since (a high-level
        plan or a new mission arrived during the solve): its plan, or its fallback, is for the old route."""
        return out.nominal is not None and out.nominal is not self._nominal

    # -- sensors and tracks ---------------------------------------------------------------------------

    def sensors_task(self, now: float) -> None:
        """Queued AIS and radar input into the tracker, bounded work per tick (radar scans once the own-ship
        poses cover their plot times: motion compensation)."""
        self._sensors_now = now
        self.intake.drain(now, self.origin)
        for key in ("ais_vessel", "ais_nmea", "radar_scans", "ais_before_origin"):
            self.counts[key] = self.intake.counts[key]

    def _intake_status(self, severity: int, text: str) -> None:
        self._status(severity, text, self._sensors_now)

    def tracks_task(self, now: float) -> None:
        """Tracker output for the layers and the COLREGs labels (label changes -> status)."""
        own = self._own
        if own is None:
            return
        if self.truth_tracks is not None:
            tracks = self.truth_tracks(now)
        elif self.retrodiction is None:
            tracks = self.tracker.tracks(now)
        else:
            tracks = self.tracker.tracks(now, retrodiction=self.retrodiction)
        self._tracks = tracks
        update = self.colregs.update(at_time(own, now), tracks)
        self._mid_replan_on_label(update, now)
        # label and stand-on phase texts to the operator: a budget per report interval, give-way / emergency
        # first, the rest counted and summed up once per interval (a flood of targets must not flood the GCS)
        window = self.intake.cfg.report_interval_s
        while self._label_texts_s and self._label_texts_s[0] <= now - window:
            self._label_texts_s.popleft()
        self._rule17_port(update, own)
        phase_texts = self._rule17_phases(update, at_time(own, now), tracks, now)
        self._rule14_port(update, own, now)
        if self._high_held is not None and not update.stand_on_ids() and self.engaged:
            self._high_held = None  # the stand-on is over: the held plan becomes the nominal, joined where we are
            self._status(reporting.NOTICE, "high level: held plan adopted (stand-on over)", now)
            self._rebuild_trajectory(at_time(own, now), now)
        events = sorted(update.events, key=lambda ev: ev.label.name not in ("GW", "EM"))
        for ev in events:
            self._colregs_status(reporting.WARNING if ev.label.name in ("GW", "EM") else reporting.NOTICE,
                                 ev.message, now)
            self.labels_seen.append({"t": now, "track": ev.track_id, "label": ev.label.name, "message": ev.message})
        for severity, text in phase_texts:  # after the labels: a give-way or emergency text goes first
            self._colregs_status(severity, text, now)
        if self._labels_untold and now - self._labels_summed_s >= window:
            self._status(reporting.NOTICE, f"and {self._labels_untold} more COLREGs label changes", now)
            self._labels_untold, self._labels_summed_s = 0, now
        for listener in self.track_listeners:
            listener(tracks, update, now)

    def _mid_replan_on_label(self, update: ColregsUpdate, now: float) -> None:
        """mid_level.yaml replan_on_label: a GW or HO label the mid level's last plan did not have (new-track: for a
        track it did not know) brings its next run forward to now (at least replan_min_interval_s after the last
        run), instead of waiting up to period_s (Paper I: 60 s) while the BC-MPC acts alone."""
        mid = self.mid
        if mid is None or not self.engaged:
            return
        reason = mid.label_news(update)
        if reason is None:
            return
        at = max(now, self._mid_last_s + mid.config.replan_min_interval_s)
        if at < self._mid_due_s - 1e-9:
            self._mid_due_s = at
            self._status(reporting.INFO, f"mid level: re-plan at {at:.0f} s, {reason}"[:150], now)

    def _rule17_phases(self, update: ColregsUpdate, own: VesselState, tracks, now: float) -> list[tuple[int, str]]:
        """Rule 17(a)(i): the short-term layer plans without a vessel own ship stands on for until (a)(ii) or (b)
        lets or makes her act (companion/planning/stand_on.py). Returns the operator's text of each phase change
        (severity, text), told within the COLREGs text budget."""
        texts = []
        for ch in self.stand_on.update(update.situations, own, tracks):
            text = (f"track {ch.track_id}: stand-on, {ch.reason}" if ch.phase != FREE
                    else f"track {ch.track_id}: free to act, {ch.reason}")
            texts.append((reporting.WARNING if ch.phase == FREE else reporting.NOTICE, text[:150]))
            if self.sink.recording:
                self.sink.record("stand_on", now, {"track": ch.track_id, "phase": ch.phase, "reason": ch.reason})
        self._stand_on_held = frozenset(self.stand_on.held())
        return texts

    def _colregs_status(self, severity: int, text: str, now: float) -> None:
        """A COLREGs text (label change, stand-on phase) within the per-interval budget, else counted for the
        interval's summary line."""
        if len(self._label_texts_s) < self.intake.cfg.max_label_status_per_interval:
            self._status(severity, text, now)
            self._label_texts_s.append(now)
        else:
            self._labels_untold += 1

    def _rule17_port(self, update: ColregsUpdate, own: VesselState) -> None:
        """Rule 17(c) for the short-term layer: while the own ship stands on (SO) for a vessel crossing
        from her port side she must not turn to port; the course she stood on with is the reference.
        A vessel is "on her port side" as the crossing began: the duty lasts while the SO label does, also
        once the give-way vessel has crossed the bow (a port turn then would head for her track astern)."""
        so = {k: s for k, s in update.situations.items() if s.label is Situation.SO}
        self._port_so_ids = {k for k, s in so.items() if k in self._port_so_ids or s.bearing_rad < 0.0}
        if not self._port_so_ids:
            self._port_stand_on_course = None
        elif self._port_stand_on_course is None:
            self._port_stand_on_course = own.cog_rad
        if hasattr(self.short_term, "no_port_turn_from"):
            self.short_term.no_port_turn_from = self._port_stand_on_course

    def _rule14_port(self, update: ColregsUpdate, own: VesselState, now: float) -> None:
        """Rule 14(a) for the short-term layer: while a vessel is labelled HO the own ship does not turn to port
        of the course she held as the head-on began before that vessel is passed, i.e. until the CPA plus the
        exit window of the HO state (Paper I Table 2: t_CPA -20 s), so the return to the path after the
        starboard alteration waits for the pass."""
        after_s = -self.colregs.config.criteria("HO").t_cpa_exit_s[0]
        t_pass = [s.t_cpa_s for s in update.situations.values()
                  if s.label is Situation.HO and math.isfinite(s.t_cpa_s)]
        if not t_pass:
            self._head_on_course = None
        elif self._head_on_course is None:  # the course held: the reference followed (smooth), else the COG
            ref = self.last_reference
            self._head_on_course = ref.course_rad if ref is not None else own.cog_rad
        if hasattr(self.short_term, "no_port_turn_head_on"):
            self.short_term.no_port_turn_head_on = None if not t_pass else \
                (self._head_on_course, now + max(t_pass) + after_s)

    # -- mission legs -----------------------------------------------------------------------------------

    @property
    def follows_active_leg(self) -> bool:
        """The short-term layer follows the mission leg by leg (mission_legs: active). With a mid or high level
        above it, the mission's remaining legs go to that level as before (Papers C, G, I plan the corners)."""
        return self.cfg.mission_legs == "active" and self.cfg.layers == "short"

    def _rebuild_trajectory(self, state: VesselState, now: float, keep_plan: bool = False) -> None:
        """The layers' trajectory from the boat's position; ``keep_plan``: the plan being followed stays (a
        passed waypoint with ``mission_legs: active``: the next leg, without a gap in the plans)."""
        if keep_plan and self._high_plan is not None and self._high_plan.usable:
            return  # the high level's plan is the trajectory, not the mission legs
        if self._high_plan is not None and self._high_plan.usable:
            plan = self._high_plan.trajectory_at(self._high_time_s)
            if plan is not None and now > self._high_time_s:  # a late plan: join it where the boat is
                plan = join_at_nearest(plan, state.north_m, state.east_m, now,
                                       t_max_s=now + (now - self._high_time_s))
            self._trajectory = self._nominal = plan
            self._high_held = None
            self._plan = None
            self._plan_time_s = -math.inf
            self.short_term.reset()
            if self.mid is not None:
                self.mid.next_run_s = -math.inf  # re-plan on the new nominal at the next release
            return
        m = self._mission
        if self.follows_active_leg and self.follower.mission is m:
            self.follower.advance_to(state)  # a waypoint the boat is at (the start) is passed: no one leg back to it
        idx = max(self.follower.index, 0)
        if idx < len(m.waypoints):
            # lead-in: the path particle waits while the boat accelerates to the leg speed at the reference
            # filter's acceleration, so p_d(t) does not run away from a boat engaged at low speed
            wp = m.waypoints[idx]
            u_leg = wp.speed_mps if wp.speed_mps else self.cfg.default_speed_mps
            now += max(0.0, u_leg - state.sog_mps) / (2.0 * self.accel_mps2)
        try:
            self._trajectory = mission_trajectory(m, (state.north_m, state.east_m), now, idx,
                                                  self.cfg.default_speed_mps,
                                                  legs=1 if self.follows_active_leg else None)
        except ValueError:
            self._trajectory = None
        self._nominal = self._trajectory
        if keep_plan:
            if self.mid is not None:
                self.mid.next_run_s = -math.inf  # re-plan on the new leg at the next release
            return
        self._plan = None
        self._plan_time_s = -math.inf
        self.short_term.reset()

    # -- short-term layer (worker thread in real time, inline in lock-step) -----------------------------

    def short_term_task(self, release: float) -> ShortTermOutcome:
        traj, own, engaged = self._trajectory, self._own, self._engaged_since is not None
        held = self._stand_on_held  # Rule 17(a)(i): planned without the vessels own ship stands on for
        tracks = tuple(tr for tr in self._tracks if tr.track_id not in held) if held else self._tracks
        if not engaged or traj is None or own is None or self._mode == "done":
            why = "not engaged" if not engaged else "no mission leg" if traj is None else \
                "no own-ship state" if own is None else "mission complete"
            return ShortTermOutcome(release, None, None, None, 0.0, idle=why)
        if own.sog_mps < self.cfg.min_plan_speed_mps:
            return ShortTermOutcome(release, None, None, None, 0.0,
                                    idle=f"own speed {own.sog_mps:.1f} m/s below {self.cfg.min_plan_speed_mps:g} m/s")
        t0 = time.perf_counter()
        try:
            self.short_term.previous = self._plan  # continue from the plan the controller follows
            if hasattr(self.short_term, "speed_reference_of"):  # the speed cap from the route, not a catch-up
                self.short_term.speed_reference_of = self._nominal
            own_t, followed = at_time(own, release), traj
            if self.follows_active_leg and traj is self._nominal:  # a mission leg is a path, not a schedule:
                traj = join_at_nearest(traj, own_t.north_m, own_t.east_m, release)  # p_d(release) abeam the boat
            res = self.short_term.step(own_t, tracks, traj, release)
        except Exception as exc:  # reported on the loop thread; the controller follows the leg
            return ShortTermOutcome(release, None, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
        self._plan_tracks = tracks
        return ShortTermOutcome(release, res.plan, res, None, time.perf_counter() - t0, followed=followed)

    def on_short_term(self, out: ShortTermOutcome) -> None:
        if out.idle is not None:
            return
        now = out.time_s
        self._last_release_s, self._last_compute_s = out.time_s, out.compute_s
        if out.error is not None:
            self.counts["plan_failures"] += 1
            if out.error != self._last_error:  # the operator hears of each new failure, not every period
                self._status(reporting.ERROR, f"short-term {self.cfg.pipeline} failed: {out.error}"[:200], now)
            else:
                self.sink.record("error", now, {"text": f"short-term {self.cfg.pipeline} failed again: "
                                                        f"{out.error}"})
            self._last_error = out.error
            return
        if self._last_error is not None:
            self._status(reporting.NOTICE, f"short-term {self.cfg.pipeline} planning again", now)
            self._last_error = None
        if self._engaged_since is None or out.time_s < self._engaged_since:
            return  # planned for an engagement that has ended
        res = out.result
        self._plan, self._plan_time_s = out.plan, out.time_s
        switched = bool(getattr(res, "switched_course", False) or getattr(res, "switched_speed", False))
        self.counts["plans"] += 1
        self.counts["plan_switches"] += int(switched)
        self.counts["all_in_collision"] += int(res.all_in_collision)
        if res.all_in_collision:
            self._status(reporting.WARNING, "short-term: every candidate in a collision region, least bad", now)
        cn, ce = res.chosen_north_east
        step = max(1, len(cn) // 40)
        if self.sink.recording:
            self.sink.record("plan", now, {
                "plan_t": out.time_s, "compute_ms": round(out.compute_s * 1e3, 3), "switched": switched,
                "all_in_collision": bool(res.all_in_collision), "tracks": len(self._plan_tracks),
                **plan_speed_fields(res, self._nominal, out.followed),
                "north": [round(float(v), 1) for v in cn[::step]], "east": [round(float(v), 1) for v in ce[::step]]})
        for listener in self.plan_listeners:
            listener(out, self._plan_tracks)

    # -- controller (loop thread, only while engaged) ------------------------------------------------

    def on_engage(self, state: VesselState, now: float) -> None:
        """A new engagement (idempotent: the first controller tick may already have started it)."""
        if self._engaged_since is not None and self._cstate is not None:
            return
        self._engaged_since = now
        self._cstate = self.controller.initial_state(state)
        self._last_tick_s = None
        if self.cfg.layers in ("high", "full"):  # the nominal trajectory starts where the boat is
            self._plan_version += 1
            self._high_plan = None
            self._high_held = None
        if self._mission is not None:
            self.follower.restart_leg(state)
            self._rebuild_trajectory(state, now)
        self._mode = "none"

    def command(self, state: VesselState, mission: Mission, now: float):
        """The controller tick: FF-FB-C on the plan, or on the mission leg (fallback), or zero at the end."""
        t0 = time.perf_counter()
        try:
            return self._command(state, mission, now)
        finally:
            self.command_s.append(time.perf_counter() - t0)

    def _command(self, state: VesselState, mission: Mission, now: float):
        if mission is not self._mission:  # a listener missed (cannot happen) or the first tick
            self._mission = mission
            self.follower.reset(mission, state)
            self._rebuild_trajectory(state, now)
        if self._cstate is None:
            self.on_engage(state, now)
        dt = self.control_period_s if self._last_tick_s is None else min(max(now - self._last_tick_s, 0.01), 0.5)
        self._last_tick_s = now
        index = self.follower.index
        leg = self.follower.update(state)  # active waypoint, acceptance, LOS course on the leg
        if leg.active_index != index and not leg.done and self.follows_active_leg:
            self._rebuild_trajectory(state, now, keep_plan=True)  # the next leg starts where the boat is
        if leg.done:
            self._set_mode("done", "mission complete: zero throttle", now)
            self._cstate = self.controller.initial_state(state)
            self._last_speed_d, self._last_course_d = 0.0, leg.course_d_rad
            self._last_ref = MotionReference(0.0, course_rad=leg.course_d_rad)
            self._log_ref(now, None, leg.active_index)
            return GuidedSetpoint(0.0, yaw_rate_rps=0.0) if self.output == "guided" else ActuatorCommand(0.0, 0.0)
        fresh = self._plan is not None and now - self._plan_time_s <= self.cfg.plan_max_age_periods * self.period_s
        if fresh:
            self._set_mode("plan", f"short-term {self.cfg.pipeline} plan followed", now)
            ref = self._plan.reference(now)
            out = self.controller.step_reference(self._cstate, state, ref, dt)
        else:
            why = "no plan yet" if self._plan is None else f"plan {now - self._plan_time_s:.0f} s old"
            if state.sog_mps < self.cfg.min_plan_speed_mps:
                why = f"own speed below {self.cfg.min_plan_speed_mps:g} m/s"
            self._set_mode("leg", f"short-term {self.cfg.pipeline} unavailable ({why}): following the mission leg",
                           now)
            out = self.controller.step_setpoint(self._cstate, state, Setpoint(leg.speed_d_mps,
                                                                               course_rad=leg.course_d_rad), dt)
        self._cstate = out.state
        self._last_ref = out.reference
        self._last_speed_d, self._last_course_d = out.reference.speed_mps, out.reference.course_rad
        self._log_ref(now, out, leg.active_index)
        if self.output == "guided":
            return GuidedSetpoint(out.reference.speed_mps, yaw_rate_rps=out.reference.course_rate_rps)
        return out.command

    @property
    def last_reference(self) -> MotionReference | None:
        """The reference the controller followed at its last tick."""
        return self._last_ref

    def _set_mode(self, mode: str, text: str, now: float) -> None:
        if mode != self._mode:
            self._mode = mode
            self._status(reporting.WARNING if mode == "leg" else reporting.NOTICE, text, now)

    def _log_ref(self, now: float, out, wp: int) -> None:
        self._ticks += 1
        if not self.sink.recording or self._ticks % self.cfg.log_reference_every:
            return
        if out is None:
            self.sink.record("ref", now, {"mode": self._mode, "U_d": 0.0, "chi_d": self._last_course_d, "r_d": 0.0,
                                          "wp": wp, "thr": 0.0, "rud": 0.0})
            return
        r = out.reference
        self.sink.record("ref", now, {"mode": self._mode, "U_d": round(r.speed_mps, 3),
                                      "chi_d": round(r.course_rad, 4), "r_d": round(r.course_rate_rps, 5),
                                      "wp": wp, "thr": round(out.command.throttle, 4),
                                      "rud": round(out.command.rudder, 4)})

    # -- live tuning (the parameter protocol on component 191, companion/link/params.py; loop thread) ------

    def tunable_config(self, section: str):
        """The config in force of ``section`` (autonomy, bcmpc, control, mid_level); None: no such part here."""
        if section == "autonomy":
            return self.cfg
        if section == "bcmpc":
            return self.short_term.config if self.cfg.pipeline == "bcmpc" else None
        if section == "control":
            return self.controller.config
        if section == "mid_level":
            return self.mid.config if self.mid is not None else None
        return None

    def tune(self, section: str, cfg) -> None:
        """Put ``cfg``, a changed config of ``section``, into force: the controller from its next tick (its
        filter and integrator state kept), the layers from their next run, the autonomy settings from the
        next leg."""
        if self.tunable_config(section) is None:
            raise ValueError(f"no {section} part in this pipeline")
        if section == "autonomy":
            self.cfg = cfg
        elif section == "bcmpc":
            self.short_term.config = cfg
        elif section == "control":
            self.controller = VesselController(self.model, cfg)
        else:
            self.mid.config = cfg

    def health(self, now: float) -> tuple[LayerHealth, ...]:
        """Each layer's health (the log and the ground station get it at 1 Hz)."""
        age = now - self._plan_time_s if self._plan is not None else None
        fallback = {"plan": None, "leg": "mission leg", "done": "mission complete"}.get(self._mode, "not engaged")
        return (LayerHealth(self.task_name.removeprefix("shortterm_"), self._last_release_s,
                            None if self._last_compute_s is None else self._last_compute_s * 1e3, age, fallback),)

    def report(self) -> dict[str, float]:
        """NAMED_VALUE_FLOATs (1 Hz while engaged): U_d (m/s), chi_d (deg), wp; the short-term layer's
        plan age ``st_age`` (s, -1 without a plan) and last compute time ``st_ms``."""
        now = self._last_tick_s if self._last_tick_s is not None else self._plan_time_s
        st = self.health(now)[0]
        return {"U_d": self._last_speed_d, "chi_d": math.degrees(self._last_course_d),
                "wp": float(self.follower.index),
                "st_age": -1.0 if st.result_age_s is None else st.result_age_s,
                "st_ms": -1.0 if st.duration_ms is None else st.duration_ms}

    def disengaged(self) -> None:
        self._engaged_since = None
        self._cstate = None
        self._plan = None
        self._mode = "none"
