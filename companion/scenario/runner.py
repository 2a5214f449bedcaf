"""The lock-step driver of the autonomy core: in-process, deterministic scenario runs.

One run drives :class:`companion.core.AutonomyCore` (the code that sails in ``companion run``) on
simulation time: the SITL boat (``sitl.boat.Boat``), scripted traffic (``sitl.traffic``) and the sensors
(truth, AIS reports or the radar emitter ``sitl.radar_emitter``) feed it; the core's tasks run on a
:class:`~companion.loop.Scheduler` with ``threaded=False`` whose clock is the simulation time, so the slow
layers are computed synchronously at their release times; its command drives the boat. Nothing waits on a
clock; the same scenario and seed give the same run.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from companion.chart import Chart, load_geojson_chart
from companion.config import CONFIG_DIR
from companion.core import LOCKSTEP_OFFSETS, AutonomyConfig, AutonomyCore, ShortTermOutcome
from companion.geo import GeoOrigin, wrap_pi
from companion.link.settings import load_follower_config
from companion.loop import Scheduler, TaskStats
from companion.planning.guidance import DesiredTrajectory
from companion.planning.high_level.cache import PlanCache
from companion.scenario.format import Scenario
from companion.state import ActuatorCommand, Mission, Track, VesselState, Waypoint
from sitl.ais_emitter import AisEmitter
from sitl.boat import Boat, load_boat_config
from sitl.config import HomeConfig
from sitl.radar_emitter import PoseTrail, RadarEmitter
from sitl.traffic import Traffic


@dataclass
class PlanRecord:
    """One short-term iteration: what it saw and what it chose."""

    time_s: float
    tracks: tuple[Track, ...]
    chosen_north: np.ndarray
    chosen_east: np.ndarray
    all_in_collision: bool
    switched: bool
    compute_s: float
    candidates_north: np.ndarray | None = None
    candidates_east: np.ndarray | None = None


@dataclass
class MidRecord:
    """One mid-level run: its result (status, plan, roles with the labels) and its compute time."""

    time_s: float
    result: object  # companion.planning.mid_level.MidLevelResult
    compute_s: float
    vessel_of_track: dict = field(default_factory=dict)  # track id -> index of the scenario vessel it is (nearest)


@dataclass
class RunLog:
    """Everything a run produced, sampled at the controller period."""

    scenario: Scenario
    layer: str
    times_s: np.ndarray
    own: np.ndarray  # (T, 4) north, east, course, speed (truth)
    traffic: np.ndarray  # (V, T, 4) north, east, course, speed (truth)
    reference: np.ndarray  # (T, 3) U_d, chi_d, r_d
    trajectory: DesiredTrajectory
    plans: list[PlanRecord] = field(default_factory=list)
    controller_s: list[float] = field(default_factory=list)
    tracker_s: list[float] = field(default_factory=list)
    track_course_errors_deg: list[float] = field(default_factory=list)
    task_stats: dict[str, TaskStats] = field(default_factory=dict)
    statuses: list[tuple[float, int, str]] = field(default_factory=list)  # (time, severity, text) to the operator
    labels: list[dict] = field(default_factory=list)  # COLREGs label changes (time, track, label)
    label_times_s: list[float] = field(default_factory=list)  # the interpreter's instants ...
    vessel_labels: list[list[str]] = field(default_factory=list)  # ... and per traffic vessel its track's label
    mission_refused: str | None = None  # the reason the core refused the mission (the boat never engaged)
    chart_polygons: tuple = ()  # the run's chart (scenario polygons and GeoJSON) as [(north, east), ...] lists
    mid: list[MidRecord] = field(default_factory=list)
    wall_s: float = 0.0


def _own_state(boat: Boat) -> VesselState:
    s = boat.sense()
    tr = boat.truth
    return VesselState(s.time_s, s.north_m, s.east_m, s.sog_mps, s.cog_rad, s.heading_rad, s.yaw_rate_rps,
                       throttle_feedback=tr.throttle, rudder_feedback=tr.rudder)


def _truth_tracks(truths, time_s: float) -> tuple[Track, ...]:
    return tuple(Track(i + 1, time_s, v.north_m, v.east_m, v.v_north_mps, v.v_east_mps, v.length_m, v.width_m,
                       v.mmsi, "truth") for i, v in enumerate(truths))


#: Lock-step mid-level solve budget: a wall-clock budget is a real-time matter; in lock step the solve is
#: synchronous at its release time, and a loaded machine must not change a run.
LOCKSTEP_SOLVE_BUDGET_S = 600.0

#: The geodetic origin of lock-step runs (the SITL's default home): AIS positions go through WGS-84 and back.
AIS_ORIGIN = GeoOrigin(HomeConfig().lat_deg, HomeConfig().lon_deg)


class _RunSink:
    """Core output in lock-step: status texts kept for the report, no decision-log records."""

    recording = False

    def __init__(self, statuses: list):
        self.statuses = statuses

    def status(self, severity: int, text: str, time_s: float) -> None:
        self.statuses.append((time_s, severity, text))

    def record(self, kind: str, time_s: float, fields: dict) -> None:
        pass


def scenario_chart(sc: Scenario, origin: GeoOrigin = AIS_ORIGIN) -> Chart | None:
    """The scenario's chart: its polygons, and its GeoJSON file (relative to the scenario) around ``origin``."""
    chart = Chart.from_polygons_ne(sc.chart.polygons) if sc.chart.polygons else None
    if sc.chart.geojson:
        path = Path(sc.chart.geojson)
        if not path.is_absolute() and sc.source_path:
            path = Path(sc.source_path).parent / path
        extra = load_geojson_chart(path, origin)
        chart = extra if chart is None else chart.merged(extra)
    return chart


def scenario_mid_ellipses(sc: Scenario, origin: GeoOrigin = AIS_ORIGIN) -> tuple:
    """The mid level's static obstacles: the scenario's own ellipses (Paper I eq. 4), and ellipses covering its
    other polygons and its GeoJSON chart."""
    plain = sc.chart.polygons[:len(sc.chart.polygons) - len(sc.chart.ellipses)]  # format.py appends the ellipses
    rest = scenario_chart(dataclasses.replace(sc, chart=dataclasses.replace(sc.chart, polygons=plain)), origin)
    return sc.chart.elliptic_obstacles() + (rest.ellipses(0.0) if rest is not None else ())


def scenario_mission(sc: Scenario) -> Mission:
    """The scenario's desired trajectory as the operator's mission: its waypoints at its speed."""
    tr = sc.own_ship.trajectory
    return Mission(tuple(Waypoint(float(n), float(e), tr.speed_mps) for n, e in tr.waypoints))


def run(sc: Scenario, *, keep_candidates_every: int = 0, progress: bool | None = None,
        config_dir: Path = CONFIG_DIR, bcmpc_file: Path | None = None,
        prepare: Callable[[AutonomyCore], None] | None = None, plan_cache: PlanCache | None = None) -> RunLog:
    """Run ``sc`` to its end through the autonomy core. ``keep_candidates_every`` > 0 stores all
    candidate trajectories of every n-th plan (for figures); ``prepare(core)`` runs once before the
    first step (fault injection, instrumentation); ``plan_cache``: high-level plans shared between runs
    with the same mission, chart and start (campaigns)."""
    base = load_boat_config(config_dir / "sitl_boat.yaml")
    env = dataclasses.replace(base.environment, sea_state=sc.sea_state, current_speed_mps=sc.current.speed_mps,
                              current_direction_deg=sc.current.direction_deg)
    boat_cfg = dataclasses.replace(base, environment=env)
    o = sc.own_ship
    boat = Boat(boat_cfg, rng=np.random.default_rng(sc.seed), north_m=o.north_m, east_m=o.east_m,
                heading_rad=math.radians(o.course_deg), speed_mps=o.speed_mps)
    statuses: list[tuple[float, int, str]] = []
    cfg = AutonomyConfig(pipeline=sc.layer, default_speed_mps=o.trajectory.speed_mps, publish_tracks=False,
                         layers=sc.layers, current_speed_mps=sc.current.speed_mps,
                         current_direction_deg=sc.current.direction_deg)
    core = AutonomyCore(cfg, load_follower_config(config_dir / "companion.yaml"), config_dir=config_dir,
                        sink=_RunSink(statuses), bcmpc_file=bcmpc_file,
                        work_timer=lambda: 0.0,  # no wall-time budget in lock-step: deterministic runs
                        mid_level_timeout_s=LOCKSTEP_SOLVE_BUDGET_S)
    if plan_cache is not None:
        core.plan_mission = plan_cache.plan
    origin = GeoOrigin(*sc.origin_deg) if sc.origin_deg else AIS_ORIGIN
    core.origin = origin
    chart = scenario_chart(sc, origin)
    if chart is not None:
        core.set_chart(chart, 0.0, short_term_margin_m=sc.chart.padding_m, cell_m=sc.chart.cell_m,
                       mid_ellipses=scenario_mid_ellipses(sc, origin) if core.mid is not None else None)
    dt = core.control_period_s
    traffic = Traffic(sc.traffic, step_s=dt)
    mode = sc.sensors.mode
    truths = traffic.advance_to(0.0)
    if mode == "truth":
        core.truth_tracks = lambda now: _truth_tracks(truths, now)
    else:
        core.retrodiction = mode == "radar"
    emitter = RadarEmitter(sc.sensors.radar, seed=sc.seed + 7919) if mode in ("radar", "radar-raw") else None
    trail = PoseTrail()
    scan_period = sc.sensors.radar.scan_period_s
    scan_start: tuple[float, tuple] | None = None  # the revolution under way: start time, targets then
    next_scan = 0.0
    ais = AisEmitter(origin, sc.sensors.ais, seed=sc.seed + 101) if mode == "ais" else None
    clock_s = 0.0
    sch = Scheduler(clock=lambda: clock_s, sleep=lambda _s: None, threaded=False)
    core.schedule(sch, LOCKSTEP_OFFSETS)
    mission = scenario_mission(sc)
    n_steps = int(round(sc.duration_s / dt))
    times = np.arange(n_steps + 1) * dt
    own_log = np.zeros((n_steps + 1, 4))
    tr_log = np.zeros((len(sc.traffic), n_steps + 1, 4))
    ref_log = np.zeros((n_steps + 1, 3))
    first = _own_state(boat)
    core.observe_own(first)
    core.set_mission(mission, 0.0)
    refused = core.mission_veto  # the link never engages on a refused mission: nor does the lock-step driver
    if refused is None:
        core.on_engage(first, 0.0)
    log = RunLog(sc, sc.layer, times, own_log, tr_log, ref_log,
                 core.trajectory or DesiredTrajectory.from_waypoints(o.trajectory.waypoints, o.trajectory.speed_mps),
                 statuses=statuses, labels=core.labels_seen, mission_refused=refused,
                 chart_polygons=tuple(chart.occupancy_polygons()) if chart is not None else ())

    def on_plan(out: ShortTermOutcome, tracks: tuple[Track, ...]) -> None:
        res = out.result
        cn, ce = res.chosen_north_east
        keep = keep_candidates_every > 0 and len(log.plans) % keep_candidates_every == 0
        switched = bool(getattr(res, "switched_course", False) or getattr(res, "switched_speed", False))
        log.plans.append(PlanRecord(out.time_s, tuple(tracks), cn.copy(), ce.copy(), res.all_in_collision,
                                    switched, out.compute_s, res.north_m[res.valid] if keep else None,
                                    res.east_m[res.valid] if keep else None))
        if mode != "truth":
            _course_errors(tracks, truths, log.track_course_errors_deg)

    def on_tracks(tracks: tuple[Track, ...], update, now: float) -> None:
        log.label_times_s.append(now)
        log.vessel_labels.append([_label_of_vessel(v, tracks, update) for v in truths])

    core.plan_listeners.append(on_plan)
    core.track_listeners.append(on_tracks)
    core.mid_listeners.append(lambda out: out.step is not None and log.mid.append(
        MidRecord(out.time_s, out.step.result, out.compute_s, _vessel_of_track(truths, core.tracks))))
    if prepare is not None:
        prepare(core)
    show = sys.stderr.isatty() if progress is None else progress
    wall0 = time.perf_counter()
    for k in range(n_steps + 1):
        t = k * dt
        clock_s = t
        truth = boat.truth
        truths = traffic.advance_to(t, own=(truth.north_m, truth.east_m, truth.cog_rad, truth.sog_mps))
        own_log[k] = (truth.north_m, truth.east_m, truth.cog_rad, truth.sog_mps)
        for i, v in enumerate(truths):
            tr_log[i, k] = (v.north_m, v.east_m, v.course_rad, v.speed_mps)
        state = _own_state(boat) if k else first
        core.observe_own(state)
        # -- sensors -> the core's tracker
        if emitter is not None:
            trail.add(t, truth.north_m, truth.east_m, truth.heading_rad)
            if t >= next_scan - 1e-9:
                if scan_start is not None:  # the revolution just completed, from the poses really sailed
                    core.ingest_radar(t, emitter.scan(scan_start[0], trail, scan_start[1]), t)
                    trail.forget_before(scan_start[0])
                scan_start = (t, truths)
                next_scan += scan_period
        if ais is not None:  # AIS_VESSEL as the autopilot forwards it to companion run
            for tx in ais.step(t, truths):
                if tx.ais_vessel is not None:
                    core.ingest_ais_vessel(tx.ais_vessel, t)
        # -- the core's tasks due now (tracker output, COLREGs, the short-term layer inline)
        sch.step()
        nominal = core.nominal if core.nominal is not None else core.trajectory
        if k == 0 and nominal is not None and not (core.follows_active_leg and len(mission.waypoints) > 2):
            # (following leg by leg, the core's trajectory is the first leg only: the scenario's path is scored)
            # the nominal, not the trajectory: with the mid level that is already its first plan (6 min long)
            log.trajectory = nominal  # with the high level: its plan, made at the first release
        if k == n_steps:
            ref = core.last_reference
            if ref is not None:
                ref_log[k] = (ref.speed_mps, ref.course_rad, ref.course_rate_rps)
            break
        # -- controller -> boat
        c0 = time.perf_counter()
        cmd = core.command(state, mission, t) if refused is None else ActuatorCommand(0.0, 0.0)
        log.controller_s.append(time.perf_counter() - c0)
        ref = core.last_reference
        if ref is not None:
            ref_log[k] = (ref.speed_mps, ref.course_rad, ref.course_rate_rps)
        boat.command(cmd.throttle, cmd.rudder)
        boat.step(dt)
        if show and k % 200 == 0:
            frac = k / n_steps
            bar = "#" * int(30 * frac)
            print(f"\r{sc.name} [{bar:<30}] {100 * frac:5.1f}%  t={t:6.0f} s", end="", file=sys.stderr, flush=True)
    if show:
        print(f"\r{sc.name} [{'#' * 30}] 100.0%  done in {time.perf_counter() - wall0:.1f} s", file=sys.stderr)
    log.wall_s = time.perf_counter() - wall0
    log.task_stats = sch.stats()
    return log


def _vessel_of_track(vessels, tracks: tuple[Track, ...], gate_m: float = 100.0) -> dict[int, int]:
    """Track id -> index of the vessel nearest it (within ``gate_m``): which vessel a sensed track is."""
    out = {}
    for trk in tracks:
        d = [math.hypot(v.north_m - trk.north_m, v.east_m - trk.east_m) for v in vessels]
        if d and min(d) <= gate_m:
            out[trk.track_id] = int(np.argmin(d))
    return out


def _label_of_vessel(vessel, tracks: tuple[Track, ...], update, gate_m: float = 100.0) -> str:
    """The COLREGs label of the track that is ``vessel`` (the nearest within ``gate_m``), "-" if untracked."""
    best, best_d = None, gate_m
    for trk in tracks:
        d = math.hypot(vessel.north_m - trk.north_m, vessel.east_m - trk.east_m)
        if d <= best_d:
            best, best_d = trk, d
    if best is None or best.track_id not in update.situations:
        return "-"
    return update.situations[best.track_id].label.name


def _course_errors(tracks, truths, out: list[float]) -> None:
    """Course error (deg) of each track against the nearest true vessel (within 100 m)."""
    for trk in tracks:
        if trk.speed_mps < 0.5:
            continue
        best = min(truths, key=lambda v: math.hypot(v.north_m - trk.north_m, v.east_m - trk.east_m), default=None)
        if best is None or math.hypot(best.north_m - trk.north_m, best.east_m - trk.east_m) > 100.0:
            continue
        out.append(math.degrees(wrap_pi(trk.course_rad - best.course_rad)))
