"""``companion replay TLOG``: re-run the autonomy offline on a recorded ``companion run`` and show where its
decisions differ from the recorded ones -- how an incident is investigated.

Inputs of the replay, both written by ``companion run``:

- the tlog (``--tlog``, rotated files in order): every inbound frame -- telemetry, AIS_VESSEL, the mission
  download -- with its reception time (UNIX s);
- the decision log (``autonomy.log_path``): the recorded decisions (``ref`` = each controller tick with its
  throttle/rudder, ``plan`` = each short-term plan, ``tracks`` = tracks and COLREGs labels), the UDP sensor
  datagrams (``udp``: radar plots, NMEA), when each slow layer's result was handed over (``handover``), the
  mission and disengagement instants; every record has ``t`` (the app's clock) and ``wall`` (the tlog's).

The same :class:`~companion.core.AutonomyCore` is driven by a non-threaded :class:`~companion.loop.Scheduler`
on the recorded clock: inbound frames in wall-time order (mapped to the app's clock through the records'
(wall, t) pairs), a controller tick at each recorded ``ref`` time, the core's tasks at their release times.
What is not deterministic in real time and how the replay deals with it:

- a slow layer runs on a worker thread, so its result reaches the controller some ms after its release;
  ``handover="recorded"`` (default) hands each result over at its recorded handover instant, ``"release"``
  at the release (the lock-step semantics: the differences then show what the threading changed);
- the layer's worker reads its inputs a few ms after its release, and the app clock of a frame is
  interpolated, so a state can be dead-reckoned over a slightly different interval: the commands are
  compared with a tolerance (default 0.02 of full throttle / full rudder; the log rounds them to 1e-4).
"""

from __future__ import annotations

import base64
import dataclasses
import json
import logging
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

HANDOVERS = ("recorded", "release")
_DEFERRED = object()  # a task's result when it runs later, at its recorded instant
_SENSORS_PERIOD_S = 0.05  # the core's sensors task period (core.schedule)


class ReplayError(ValueError):
    """The recording cannot be replayed (missing or inconsistent files); the message says why."""


@dataclass(frozen=True)
class Tolerance:
    """How far a replayed decision may be from the recorded one before it counts as a divergence."""

    command: float = 0.02  # |d throttle|, |d rudder| (both normalised to [0,1] / [-1,1])
    plan_m: float = 5.0  # largest distance between the recorded and the replayed chosen trajectory
    track_m: float = 1.0  # largest distance between a recorded and the replayed track (the log rounds to 0.1 m)


@dataclass(frozen=True)
class Divergence:
    time_s: float
    kind: str  # command | mode | label | track | plan | state
    detail: str


@dataclass
class Recording:
    """What one ``companion run`` session left: inbound frames (wall s, message) and its decision records."""

    frames: list[tuple[float, object]]
    records: list[dict]

    @property
    def start(self) -> dict:
        return self.records[0]


@dataclass
class ReplayReport:
    handover: str
    tolerance: Tolerance
    ticks: int = 0
    ticks_compared: int = 0
    max_d_throttle: float = 0.0
    max_d_rudder: float = 0.0
    ticks_beyond: int = 0
    mode_mismatches: int = 0
    tracks_compared: int = 0
    label_mismatches: int = 0
    track_mismatches: int = 0  # a track recorded and not replayed or the other way round (a divergence)
    max_track_m: float = 0.0
    tracks_beyond: int = 0  # updates with a track farther than the tolerance (a note: a track is no decision)
    notes: list[Divergence] = field(default_factory=list)
    labels_recorded: list[str] = field(default_factory=list)
    labels_replayed: list[str] = field(default_factory=list)
    plans_recorded: int = 0
    plans_replayed: int = 0
    plans_compared: int = 0
    plan_mismatches: int = 0
    max_plan_m: float = 0.0
    switches_recorded: int = 0
    switches_replayed: int = 0
    charts_applied: int = 0  # the recorded chart inputs (GeoJSON content, geofence) rebuilt and applied
    chart_obstacles: int = 0  # obstacles of the last chart applied
    divergences: list[Divergence] = field(default_factory=list)
    divergence_count: int = 0

    @property
    def ok(self) -> bool:
        return self.divergence_count == 0

    @property
    def first(self) -> Divergence | None:
        return self.divergences[0] if self.divergences else None

    def add(self, d: Divergence) -> None:
        self.divergence_count += 1
        if len(self.divergences) < 200:
            self.divergences.append(d)

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["ok"] = self.ok
        out["first_divergence"] = dataclasses.asdict(self.first) if self.first else None
        return out

    def summary(self) -> str:
        lines = [
            f"replay ({self.handover} handover): {self.ticks_compared}/{self.ticks} controller ticks compared, "
            f"max |d throttle| {self.max_d_throttle:.4f}, max |d rudder| {self.max_d_rudder:.4f} "
            f"(tolerance {self.tolerance.command:g}); {self.ticks_beyond} beyond, {self.mode_mismatches} mode "
            f"differences",
            f"  tracks: {self.tracks_compared} updates compared, {self.track_mismatches} with other tracks; "
            f"positions max {self.max_track_m:.2f} m off, {self.tracks_beyond} beyond {self.tolerance.track_m:g} m; "
            f"COLREGs labels: "
            f"{self.label_mismatches} differ; recorded {', '.join(self.labels_recorded) or 'none'}; replayed "
            f"{', '.join(self.labels_replayed) or 'none'}",
            f"  short-term plans: {self.plans_recorded} recorded, {self.plans_replayed} replayed, "
            f"{self.plans_compared} compared, {self.plan_mismatches} differ (max {self.max_plan_m:.1f} m, tolerance "
            f"{self.tolerance.plan_m:g} m); plan switches recorded {self.switches_recorded}, replayed "
            f"{self.switches_replayed}",
            f"  chart: {self.charts_applied} recorded chart inputs applied"
            + (f" (last: {self.chart_obstacles} obstacles)" if self.charts_applied else ""),
        ]
        for n in self.notes[:3]:
            lines.append(f"  note: t={n.time_s:.3f} s: {n.detail} (an input of the decisions, not a decision)")
        if self.first is None:
            lines.append("  the replay reproduces the recorded decisions")
        else:
            f = self.first
            lines.append(f"  DIVERGED: {self.divergence_count} differences; first at t={f.time_s:.3f} s ({f.kind}): "
                         f"{f.detail}")
        return "\n".join(lines)


# -- reading ------------------------------------------------------------------------------------------------


def _expand(paths, what: str) -> list[Path]:
    from companion.link.tlog import session_paths

    out: list[Path] = []
    for p in paths:
        p = Path(p)
        found = session_paths(p)
        if not found:
            raise ReplayError(f"{what} {p}: no such file")
        out.extend(x for x in found if x not in out)
    return out


def load_recording(tlog_paths, log_paths, vehicle_sysid: int = 1, autopilot_compid: int = 1) -> Recording:
    """The last session of the decision log(s) and the autopilot's frames of the tlog(s) during it."""
    from companion.link.tlog import read_frames
    from companion.logs import read_json_lines

    records = read_json_lines(_expand(log_paths, "decision log"))
    starts = [i for i, r in enumerate(records) if r.get("kind") == "start"]
    if not starts:
        raise ReplayError("the decision log has no 'start' record (was it written by companion run?)")
    records = records[starts[-1]:]
    if any("wall" not in r for r in records):
        raise ReplayError("the decision log has no 'wall' times (written by an older companion): cannot line it "
                          "up with the tlog")
    start = records[0]
    if start.get("log_reference_every", 1) != 1:
        raise ReplayError("the recording logged every n-th controller tick (autonomy.log_reference_every > 1); "
                          "a replay needs every tick")
    w0, w1 = start["wall"], records[-1]["wall"]
    frames = []
    for path in _expand(tlog_paths, "tlog"):
        for wall, m in read_frames(path):
            if w0 <= wall <= w1 + 1.0 and m.get_srcSystem() == vehicle_sysid and \
                    m.get_srcComponent() == autopilot_compid:
                frames.append((wall, m))
    if not frames:
        raise ReplayError(f"no autopilot frames in the tlog during the recorded session (wall {w0:.3f}..{w1:.3f})")
    frames.sort(key=lambda f: f[0])
    return Recording(frames, records)


# -- the replay -----------------------------------------------------------------------------------------------


class _CaptureSink:
    """The replayed core's output, kept for the comparison."""

    recording = True

    def __init__(self):
        self.last_ref: dict | None = None
        self.plans: list[dict] = []

    def status(self, severity: int, text: str, time_s: float) -> None:
        pass

    def record(self, kind: str, time_s: float, fields: dict) -> None:
        if kind == "ref":
            self.last_ref = {"t": time_s, **fields}
        elif kind == "plan":
            self.plans.append(fields)


class _ReplayReader:
    """The recorded UDP datagrams of one source as the intake's reader: a drain released at R read those that
    arrived in [R, R + sensors period) (the real reader stamps a datagram when the drain reads it)."""

    def __init__(self, items: list[tuple[float, object]]):
        self.items = sorted(items, key=lambda x: x[0])
        self.release = -math.inf
        self._k = 0

    def poll(self, timeout_s: float = 0.0):
        out = []
        end = self.release + _SENSORS_PERIOD_S - 1e-9
        while self._k < len(self.items) and self.items[self._k][0] < end:
            out.append(self.items[self._k])
            self._k += 1
        return out

    def take_rejected(self):
        from collections import Counter

        return Counter()

    def close(self) -> None:
        pass


def _feedback_mapping(telemetry, params: dict[str, float]) -> None:
    """SERVO_OUTPUT_RAW feedback mapping from the RC parameters, as the session builds it (session._build_output)
    once RCMAP_* and RCn_MIN/MAX/TRIM of both channels are known."""
    from companion.link.actuators import DEFAULT_DIRECT_MAPPING, DirectMapping, mapping_from_params

    steer = int(params.get("RCMAP_ROLL", DEFAULT_DIRECT_MAPPING.steering.channel))
    thr = int(params.get("RCMAP_THROTTLE", DEFAULT_DIRECT_MAPPING.throttle.channel))
    if "RCMAP_ROLL" not in params or "RCMAP_THROTTLE" not in params:
        return
    try:
        s, t = mapping_from_params(steer, params), mapping_from_params(thr, params)
    except ValueError:
        return
    if any(f"RC{ch}_{k}" not in params for ch in (steer, thr) for k in ("DZ", "REVERSED")):
        return
    telemetry.feedback_mapping = DirectMapping(dataclasses.replace(s, dz_us=0), dataclasses.replace(t, dz_us=0))


def _frame_times(rec: Recording, walls: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The app's clock when it took each frame. ``clock: autopilot``: the app's AutopilotClock run again on the
    frames' time_boot_ms and reception (wall) times -- it jumps to the autopilot's time at the first frame and
    advances at the wall rate between frames, which interpolating the records' (wall, t) pairs would smear --
    kept between the clocks of the records just before and just after the frame. Otherwise: interpolated."""
    fw = np.array([w for w, _ in rec.frames])
    interp = np.interp(fw, walls, times)
    if rec.start.get("clock") != "autopilot":
        return interp
    from companion.autonomy import AutopilotClock

    now = [fw[0]]
    clock = AutopilotClock(wall=lambda: now[0])
    out = np.empty(fw.size)
    for i, (wall, m) in enumerate(rec.frames):
        now[0] = wall
        clock.observe(m)
        out[i] = clock()
    before = np.searchsorted(walls, fw, side="right") - 1
    after = np.searchsorted(walls, fw, side="left")
    lo = np.where(before >= 0, times[np.clip(before, 0, walls.size - 1)], -np.inf)
    hi = np.where(after < walls.size, times[np.clip(after, 0, walls.size - 1)], np.inf)
    return np.clip(out, lo, hi)


def _plan_distance(a: dict, b: dict) -> float:
    an, ae, bn, be = (np.asarray(x, dtype=float) for x in (a["north"], a["east"], b["north"], b["east"]))
    if an.size != bn.size or an.size == 0:
        return math.inf
    return float(np.max(np.hypot(an - bn, ae - be)))


def replay(rec: Recording, autonomy, follower_cfg, link_cfg, *, config_dir=None,
           handover: str = "recorded", tolerance: Tolerance = Tolerance()) -> ReplayReport:
    """Re-run ``rec`` through a fresh AutonomyCore on the recorded clock; compare with the recorded decisions."""
    from companion.chart import ChartError
    from companion.chart_inputs import chart_of_record
    from companion.config import CONFIG_DIR
    from companion.core import AutonomyCore
    from companion.link.mission import MissionError, RawMissionItem, parse_mission
    from companion.link.session import _bounds_from_vessel
    from companion.link.telemetry import Telemetry
    from companion.loop import Scheduler

    if handover not in HANDOVERS:
        raise ValueError(f"handover must be one of {HANDOVERS}, got {handover!r}")
    start = rec.start
    autonomy = dataclasses.replace(autonomy, pipeline=start.get("pipeline", autonomy.pipeline),
                                   layers=start.get("layers", autonomy.layers), log_reference_every=1)
    sink = _CaptureSink()
    core = AutonomyCore(autonomy, follower_cfg, output=start.get("output", "direct"),
                        config_dir=config_dir or CONFIG_DIR, sink=sink, work_timer=lambda: 0.0)
    telemetry = Telemetry(link_cfg, bounds=_bounds_from_vessel(link_cfg))
    report = ReplayReport(handover, tolerance)

    # the app's clock for every wall time: the records' (wall, t) pairs, interpolated
    pairs = sorted((r["wall"], r["t"]) for r in rec.records if r.get("kind") != "udp")
    walls = np.array([p[0] for p in pairs])
    times = np.maximum.accumulate(np.array([p[1] for p in pairs]))

    frame_t = _frame_times(rec, walls, times)

    # UDP sensor datagrams go through the intake's reader interface, as they were read
    by_src: dict[str, list] = {"ais": [], "radar": []}
    for r in rec.records:
        if r.get("kind") == "udp" and r.get("src") in by_src:
            data = base64.b64decode(r["b64"]) if "b64" in r else r["text"]
            by_src[r["src"]].append((r["t"], data))
    readers = {k: _ReplayReader(v) for k, v in by_src.items() if v}
    core.intake.readers.extend(readers.items())

    clock = {"t": float(start.get("schedule_t", start["t"]))}
    sch = Scheduler(clock=lambda: clock["t"], threaded=False)
    waiting: dict[tuple[str, float], object] = {}

    def holding(name: str, deliver):
        def on_result(out):
            if out is None or getattr(out, "idle", None) is not None or handover == "release":
                deliver(out)
            else:
                waiting[(name, round(out.time_s, 6))] = (deliver, out)
        return on_result

    # tasks run when they ran in the recording: slow ones at their "run" record, tracks at its record
    recorded_runs = {(r["task"], round(float(r["release"]), 6)) for r in rec.records if r.get("kind") == "run"}
    recorded_runs |= {("tracks", round(float(r["t"]), 6)) for r in rec.records if r.get("kind") == "tracks"}
    pending: dict[tuple[str, float], object] = {}
    results: dict[str, object] = {}

    def deferred(name: str, fn):
        def task(release: float):
            key = (name, round(release, 6))
            if key in recorded_runs:
                pending[key] = fn
                return _DEFERRED
            return fn(release)
        return task

    for name in ("short_term", "mid_level", "high_level"):
        results[name] = holding(name, getattr(core, f"on_{name}"))
        setattr(core, f"on_{name}", (lambda h: lambda out: None if out is _DEFERRED else h(out))(results[name]))
        setattr(core, f"{name}_task", deferred(name, getattr(core, f"{name}_task")))
    core.tracks_task = deferred("tracks", core.tracks_task)
    parsed_holder: dict = {"parsed": None}

    def inputs_task(now: float) -> None:
        core.origin = telemetry.origin

    sensors = core.sensors_task

    def sensors_task(now: float) -> None:
        for reader in readers.values():
            reader.release = now
        sensors(now)

    core.sensors_task = sensors_task

    # releases the real scheduler moved (a late start re-anchors, a busy slow task skips one): released alike
    moved: dict[str, list[tuple[float | None, float]]] = {}
    for r in rec.records:
        if r.get("kind") == "release":
            moved.setdefault(r["task"], []).append((r.get("after"), float(r["release"])))
    scheduled = {"sensors": "sensors", "tracks": "tracks", "short_term": core.task_name, "mid_level": "midlevel",
                 "high_level": "highlevel"}

    def released_as_recorded(name: str, fn):
        todo = sorted(moved.get(name, ()), key=lambda x: x[1])

        def task(release: float):
            while todo and todo[0][1] < release - 1e-6:
                todo.pop(0)
            if todo:
                after, at = todo[0]
                if abs(at - release) <= 1e-6:
                    todo.pop(0)
                elif (after is None or after < release - 1e-6) and release < at:
                    sch._tasks[scheduled[name]].next_due = at  # this release did not happen; the next one is at
                    return _DEFERRED
            return fn(release)

        return task

    for name in scheduled:
        setattr(core, f"{name}_task", released_as_recorded(name, getattr(core, f"{name}_task")))
    sch.add("inputs", 0.05, inputs_task, offset_s=0.01)
    core.schedule(sch)
    next_due = [clock["t"]]

    # a moved release is a step the real scheduler made late (stalled): until its record, whose place in the
    # recording is where that step was, the replay's scheduler does not step past it (nothing ran meanwhile)
    unseen = sorted(float(r["release"]) for r in rec.records if r.get("kind") == "release")

    def advance(t_event: float, gate: float | None = None) -> None:
        if gate is not None and unseen:
            k = int(np.searchsorted(unseen, gate - 1e-6))
            if k < len(unseen) and abs(unseen[k] - gate) <= 1e-6:
                unseen.pop(k)
        if unseen:
            t_event = min(t_event, unseen[0])
        while next_due[0] < t_event - 1e-9:
            clock["t"] = next_due[0]
            next_due[0] = clock["t"] + sch.step()

    replay_tracks: dict[float, dict] = {}

    def on_tracks(tracks, update, now):
        replay_tracks[round(now, 6)] = {t.track_id: (core.colregs.label(t.track_id).name, t.north_m, t.east_m)
                                        for t in tracks}

    core.track_listeners.append(on_tracks)

    # mission items of the downloads (to the companion's component), latest value of each seq
    params: dict[str, float] = {}  # the autopilot's RC calibration, as the session reads it
    mission_items: dict[int, RawMissionItem] = {}
    mission_count = [None]

    # the events in wall order: frames (poll batches) and the records that drive or check the replay
    events: list[tuple[float, int, int, str, object]] = []
    for i, (wall, m) in enumerate(rec.frames):
        events.append((wall, 0, i, "frame", (m, frame_t[i])))
    for i, r in enumerate(rec.records):
        kind = r.get("kind")
        if kind in ("ref", "handover", "mission", "disengaged", "run", "tracks", "release", "chart"):
            events.append((r["wall"], 1, i, kind, r))
    events.sort(key=lambda e: (e[0], e[1], e[2]))

    recorded_tracks = {round(r["t"], 6): r for r in rec.records if r.get("kind") == "tracks"}
    prev_mode = None
    batch: list = []
    batch_wall = [None]

    def flush_batch() -> None:
        """One poll, as the pipeline sees it: AIS_VESSEL into the core's queue, the session's telemetry takes every
        frame, then -- if the batch had a GLOBAL_POSITION_INT -- the own-ship state of that fix into the core."""
        if not batch:
            return
        now = batch[-1][1]
        advance(now)
        clock["t"] = max(clock["t"], now)
        for m, t_m in batch:
            if m.get_type() == "AIS_VESSEL":  # stamped with the clock right after that frame, as the pipeline does
                core.ingest_ais_vessel(m, t_m)
        for m, _ in batch:
            telemetry.handle(m, now)
            kind = m.get_type()
            if kind == "PARAM_VALUE" and telemetry.feedback_mapping is None:
                params[m.param_id.rstrip("\x00") if isinstance(m.param_id, str) else m.param_id] = float(m.param_value)
                _feedback_mapping(telemetry, params)
            if kind in ("MISSION_COUNT", "MISSION_ITEM_INT") and getattr(m, "mission_type", 0) == 0 and \
                    getattr(m, "target_component", None) == link_cfg.companion_compid:
                if kind == "MISSION_COUNT":
                    mission_count[0] = int(m.count)
                else:
                    mission_items[int(m.seq)] = RawMissionItem.from_msg(m)
        if any(m.get_type() == "GLOBAL_POSITION_INT" for m, _ in batch):
            sample = telemetry.sample(now)
            if sample.state is not None:
                core.observe_own(sample.state)
        batch.clear()

    for wall, _, _, kind, obj in events:
        if kind == "frame":
            if batch and wall - batch_wall[0] > 0.002:
                flush_batch()
            batch.append(obj)
            batch_wall[0] = wall
            continue
        flush_batch()
        r = obj
        t = float(r["t"])
        if kind == "release":  # a moved release: the scheduler released the task here, before what follows
            t = float(r["release"])
        # a record at a release: release it first
        advance(t + 1e-6 if kind in ("tracks", "release") else t, gate=t if kind == "release" else None)
        clock["t"] = max(clock["t"], t)
        if kind == "release":
            continue
        if kind in ("run", "tracks"):
            name = r["task"] if kind == "run" else "tracks"
            release = float(r["release"]) if kind == "run" else t
            fn = pending.pop((name, round(release, 6)), None)
            if fn is not None:
                out = fn(release)
                if name != "tracks":
                    results[name](out)
        elif kind == "handover":
            key = (r["task"], round(float(r["release"]), 6))
            if key in waiting:
                deliver, out = waiting.pop(key)
                deliver(out)
        elif kind == "disengaged":
            core.disengaged()
        elif kind == "chart":  # the chart as companion run built it: the file's recorded text, the geofence
            try:
                chart = chart_of_record(r, telemetry.origin)
            except (ChartError, ValueError) as exc:  # the recorded run could not use it either: no chart change
                report.notes.append(Divergence(t, "chart", f"recorded chart inputs not usable: {exc}"))
                continue
            core.set_chart(chart, t)
            report.charts_applied += 1
            report.chart_obstacles = len(chart.obstacles) if chart is not None else 0
        elif kind == "mission":
            n = mission_count[0]
            if n is None or any(k not in mission_items for k in range(n)):
                report.add(Divergence(t, "state", "the mission the companion took is not in the tlog"))
                continue
            items = [mission_items[k] for k in range(n)]
            try:
                parsed = parse_mission(items, max_radius_m=link_cfg.max_mission_radius_m,
                                       max_speed_mps=link_cfg.max_mission_speed_mps,
                                       default_acceptance_m=link_cfg.default_acceptance_radius_m,
                                       origin=telemetry.origin)
            except MissionError as exc:
                report.add(Divergence(t, "state", f"the recorded mission does not parse: {exc}"))
                continue
            if telemetry.origin is None:
                telemetry.origin = parsed.origin
            if parsed.digest != r.get("digest", parsed.digest):
                report.add(Divergence(t, "state", f"mission {parsed.digest[:8]} in the tlog, the companion "
                                                  f"took {r['digest'][:8]}"))
            parsed_holder["parsed"] = parsed
            core.set_mission(parsed.mission, t)
        elif kind == "ref":
            report.ticks += 1
            sample = telemetry.sample(t)
            parsed = parsed_holder["parsed"]
            if sample.state is None or parsed is None:
                report.add(Divergence(t, "state", f"no command in the replay: "
                                                  f"{sample.reason if sample.state is None else 'no mission'}"))
                continue
            sink.last_ref = None
            core.command(sample.state, parsed.mission, t)
            got = sink.last_ref
            if got is None:
                continue
            report.ticks_compared += 1
            d_thr, d_rud = abs(got["thr"] - r["thr"]), abs(got["rud"] - r["rud"])
            report.max_d_throttle = max(report.max_d_throttle, d_thr)
            report.max_d_rudder = max(report.max_d_rudder, d_rud)
            if d_thr > tolerance.command or d_rud > tolerance.command:
                report.ticks_beyond += 1
                report.add(Divergence(t, "command", f"throttle {got['thr']:.4f} vs recorded {r['thr']:.4f}, rudder "
                                                    f"{got['rud']:.4f} vs recorded {r['rud']:.4f}"))
            if got["mode"] != r["mode"]:
                report.mode_mismatches += 1
                if got["mode"] != prev_mode:
                    report.add(Divergence(t, "mode", f"following {got['mode']}, recorded {r['mode']}"))
            prev_mode = got["mode"]
    flush_batch()

    # the tracks (which, where) and their COLREGs labels per tracks update, and the short-term plans
    seen_rec, seen_rep = set(), set()
    for t, r in recorded_tracks.items():
        want = {x["id"]: x for x in r["tracks"]}
        seen_rec.update(x["label"] for x in want.values())
        got = replay_tracks.get(t)
        if got is None:
            continue
        seen_rep.update(x[0] for x in got.values())
        report.tracks_compared += 1
        if set(got) != set(want):
            report.track_mismatches += 1
            report.add(Divergence(t, "track", f"tracks {sorted(set(want) - set(got))} recorded but not replayed, "
                                              f"{sorted(set(got) - set(want))} replayed but not recorded"))
        common = sorted(set(got) & set(want))
        dist, worst = max(((math.hypot(got[k][1] - want[k]["n"], got[k][2] - want[k]["e"]), k) for k in common),
                          default=(0.0, None))
        report.max_track_m = max(report.max_track_m, dist)
        if dist > tolerance.track_m:
            report.tracks_beyond += 1
            g, w = got[worst], want[worst]
            report.notes.append(Divergence(t, "track", f"track {worst} at north {g[1]:.1f} m, east {g[2]:.1f} m, recorded at "
                                              f"{w['n']:.1f}, {w['e']:.1f} ({dist:.1f} m)"))
        labels = {k: got[k][0] for k in common}
        if labels != {k: want[k]["label"] for k in common}:
            report.label_mismatches += 1
            report.add(Divergence(t, "label", f"labels {labels} vs recorded "
                                              f"{ {k: want[k]['label'] for k in common} }"))
    report.labels_recorded, report.labels_replayed = sorted(seen_rec), sorted(seen_rep)
    rec_plans = [r for r in rec.records if r.get("kind") == "plan"]
    report.plans_recorded, report.plans_replayed = len(rec_plans), len(sink.plans)
    report.switches_recorded = sum(bool(p["switched"]) for p in rec_plans)
    report.switches_replayed = sum(bool(p["switched"]) for p in sink.plans)
    replayed = {round(p["plan_t"], 6): p for p in sink.plans}
    for p in rec_plans:
        q = replayed.get(round(p["plan_t"], 6))
        if q is None:
            report.plan_mismatches += 1
            report.add(Divergence(p["plan_t"], "plan", "a recorded plan has no replayed counterpart"))
            continue
        report.plans_compared += 1
        dist = _plan_distance(p, q)
        report.max_plan_m = max(report.max_plan_m, dist)
        if dist > tolerance.plan_m or bool(p["switched"]) != bool(q["switched"]):
            report.plan_mismatches += 1
            report.add(Divergence(p["plan_t"], "plan", f"chosen trajectory {dist:.1f} m from the recorded one, "
                                                       f"switch {q['switched']} vs recorded {p['switched']}"))
    for t in set(replayed) - {round(p["plan_t"], 6) for p in rec_plans}:
        report.plan_mismatches += 1
        report.add(Divergence(t, "plan", "the replay made a plan the recording does not have"))
    report.divergences.sort(key=lambda d: d.time_s)
    return report


# -- the command ------------------------------------------------------------------------------------------------


def add_arguments(parser) -> None:
    parser.add_argument("tlog", nargs="+", help="the tlog(s) of companion run --tlog (its rotated files are "
                                                "read too, oldest first)")
    parser.add_argument("--log", action="append", default=None,
                        help="the decision log (autonomy.log_path; default: autonomy.jsonl beside the tlog)")
    parser.add_argument("--config", default=None,
                        help="the user config of the recorded run (default: companion.yaml beside the tlog if "
                             "there is one, as companion demo writes it; else as companion run)")
    parser.add_argument("--handover", choices=HANDOVERS, default="recorded",
                        help="slow layers' results handed over when recorded (default) or at their release")
    parser.add_argument("--tolerance", type=float, default=Tolerance.command,
                        help="largest |d throttle| / |d rudder| that is no divergence (default: %(default)s)")
    parser.add_argument("--plan-tolerance-m", type=float, default=Tolerance.plan_m,
                        help="largest distance between chosen trajectories (default: %(default)s m)")
    parser.add_argument("--track-tolerance-m", type=float, default=Tolerance.track_m,
                        help="largest distance between a recorded and a replayed track (default: %(default)s m)")
    parser.add_argument("--report", help="write the comparison as JSON here")


def main(args) -> int:
    from companion.config import ConfigError
    from companion.link.settings import load_follower_config, load_link_config
    from companion.run_cli import activate_config

    tlog0 = Path(args.tlog[0])
    logs = args.log or [str(tlog0.with_name("autonomy.jsonl"))]
    if args.config is None and (tlog0.parent / "companion.yaml").is_file():
        args.config = str(tlog0.parent / "companion.yaml")
    if not (args.tolerance >= 0 and args.plan_tolerance_m >= 0 and args.track_tolerance_m >= 0):
        raise ConfigError("--tolerance, --plan-tolerance-m and --track-tolerance-m must be >= 0")
    args.vessel = None
    activate_config(args)
    from companion.core import load_autonomy_config

    link_cfg = load_link_config()
    autonomy = load_autonomy_config()
    try:
        rec = load_recording(args.tlog, logs, link_cfg.vehicle_sysid, link_cfg.autopilot_compid)
        if autonomy.chart_file and not any(r.get("kind") == "chart" for r in rec.records):
            print(f"companion replay: warning: the configuration has a chart ({autonomy.chart_file}) but the "
                  f"recording has no chart record (a companion older than the chart records, or no NED origin "
                  f"yet): the replay runs without a chart; decisions near charted obstacles may differ",
                  file=sys.stderr)
        report = replay(rec, autonomy, load_follower_config(), link_cfg, handover=args.handover,
                        tolerance=Tolerance(args.tolerance, args.plan_tolerance_m,
                                                            args.track_tolerance_m))
    except ReplayError as exc:
        print(f"companion replay: {exc}", file=sys.stderr)
        return 2
    print(f"replay of {', '.join(args.tlog)} with {', '.join(logs)}: {len(rec.frames)} autopilot frames, "
          f"{len(rec.records)} records")
    print(report.summary())
    if args.report:
        Path(args.report).write_text(json.dumps(report.to_dict(), indent=2) + "\n")
        print(f"report: {args.report}")
    return 0 if report.ok else 1
