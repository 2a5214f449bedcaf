"""The real-time driver of the autonomy core: the command source of ``companion run``.

:class:`companion.core.AutonomyCore` holds the layers and their wiring; this module connects it to the
world of ``companion run``::

    AIS_VESSEL on the autopilot link --+
    NMEA AIVDM over UDP (optional) ----+--> core.ingest_ais / ingest_radar     (the link's messages, UDP readers)
    radar plots over UDP (optional) ---+
    GLOBAL_POSITION_INT ----------------> core.observe_own
    the link's missions ----------------> core.set_mission
    core tasks on the app's threaded scheduler (sensors, tracks, short-term on its worker thread)
    CompanionApp controller tick -------> core.command -> throttle, rudder (or GUIDED set-points)
    core status texts ------------------> STATUSTEXT to the ground station + the JSON-lines decision log
    core tracks (1 Hz) -----------------> TrackPublisher -> ADSB_VEHICLE / AIS_VESSEL broadcast to the GCS

``layer`` values: 0 disengaged (set by the app), 1 placeholder follower, 2 controller on the mission leg
(no short-term plan), 3 BC-MPC, 4 DW, 5 mission complete (holding zero throttle).

Time: every time in here is on the app's clock. :class:`AutopilotClock` makes that the autopilot's
``time_boot_ms`` (so a SITL run at a speed-up is followed by the whole pipeline); the default is the
monotonic wall clock.
"""

from __future__ import annotations

import base64
import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from companion.config import CONFIG_DIR, ConfigError, load
from companion.core import (  # noqa: F401  (re-exported: the autonomy API of companion run)
    LAYER_BCMPC,
    LAYER_DONE,
    LAYER_DW,
    LAYER_LEG,
    LAYER_PLACEHOLDER,
    PIPELINES,
    AutonomyConfig,
    AutonomyCore,
    ShortTermOutcome,
    load_autonomy_config,
    mission_trajectory,
)
from companion.link import reporting
from companion.link.settings import FollowerConfig
from companion.state import Mission, Track, VesselState
from companion.tracking.publish import TrackPublisher, encode

log = logging.getLogger(__name__)


class AutopilotClock:
    """Seconds on the autopilot's clock (``time_boot_ms``), monotonic, advancing with wall time between messages.

    ``observe(msg)`` takes every autopilot message; between two of them the clock advances at the wall
    rate (never faster than a SITL at a speed-up >= 1), so link-loss timeouts still fire when the
    autopilot falls silent. An autopilot reboot (time_boot_ms backwards) keeps the clock monotonic."""

    def __init__(self, wall: Callable[[], float] = time.monotonic):
        self.wall = wall
        self._lock = threading.Lock()
        self._offset_s = 0.0
        self._ap_s: float | None = None
        self._base_s = 0.0
        self._base_wall = wall()
        self._last = 0.0

    def observe(self, msg) -> None:
        boot = getattr(msg, "time_boot_ms", None)
        if boot is None:
            return
        with self._lock:
            t = boot / 1000.0
            if self._ap_s is not None and t < self._ap_s - 2.0:  # reboot: continue from where we are
                self._offset_s = self._last - t
            self._ap_s = t
            cand = t + self._offset_s
            if cand >= self._base_s:
                self._base_s, self._base_wall = cand, self.wall()

    def __call__(self) -> float:
        with self._lock:
            now = max(self._last, self._base_s + (self.wall() - self._base_wall))
            self._last = now
            return now


class _AppSink:
    """Core output in real time: status texts as STATUSTEXT to the ground station, everything into the
    JSON-lines decision log (``autonomy.log_path``, rotated per section ``logs``) and the Python log. Every
    record carries ``t`` (the app's clock) and ``wall`` (the tlog's clock): ``companion replay`` lines the
    two recordings up with it."""

    def __init__(self, path: Path | None, wall_clock: Callable[[], float] = time.time, logs_cfg=None):
        self._log = None
        if path is not None:
            from companion.logs import JsonLinesLog, LogsConfig

            cfg = logs_cfg or LogsConfig()
            self._log = JsonLinesLog(path, cfg.decision_log_max_bytes, cfg.decision_log_backup_count)
        self.recording = self._log is not None
        self.reporter = None
        self.wall_clock = wall_clock

    def status(self, severity: int, text: str, time_s: float) -> None:
        if self.reporter is not None:
            self.reporter.status(severity, text)
        self.record("status", time_s, {"severity": severity, "text": text})

    def record(self, kind: str, time_s: float, fields: dict) -> None:
        if kind in ("warning", "error"):
            (log.warning if kind == "warning" else log.error)("%s", fields.get("text", fields))
        out = self._log
        if out is None:
            return
        out.write({"kind": kind, "t": round(time_s, 6), "wall": round(self.wall_clock(), 6), **fields})

    def close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None
            self.recording = False


class AutonomyPipeline:
    """The CompanionApp command source over an :class:`AutonomyCore`. ``attach(app)`` wires it in."""

    def __init__(self, cfg: AutonomyConfig, follower_cfg: FollowerConfig, output: str = "direct",
                 config_dir: Path = CONFIG_DIR):
        self.cfg = cfg
        self.output = output
        self.sink = _AppSink(None)
        self.core = AutonomyCore(cfg, follower_cfg, output=output, config_dir=config_dir, sink=self.sink)
        self.core.track_listeners.append(self._on_tracks)
        self.publisher: TrackPublisher | None = None  # made when the NED origin is known
        self._own_receiver_heard_s = self.core.intake.own_receiver_heard_s  # MMSI -> last report from our NMEA input
        self.sensor_cfg = None
        if cfg.sensor_inputs:
            from companion.sensors.readers import SensorInputConfig

            self.sensor_cfg = load(config_dir / cfg.sensors_file, SensorInputConfig, section="inputs")
        self.app = None
        self.clock: Callable[[], float] = time.monotonic
        self._misses_seen = 0
        self._position_arrived = False  # a GLOBAL_POSITION_INT in the link's current batch
        self._fence = None  # the autopilot's latest valid geofence (state.Fence)
        self._chart_origin = None  # the NED origin the chart was built for
        self._chart_path = None
        if cfg.chart_file:
            self._chart_path = Path(cfg.chart_file) if Path(cfg.chart_file).is_absolute() else config_dir / cfg.chart_file
            if not self._chart_path.is_file():
                raise ConfigError(f"autonomy.chart_file: {self._chart_path} is not a file")

    # the core's parts the tests and the app read
    @property
    def layer(self) -> float:
        return self.core.layer

    @property
    def counts(self) -> dict:
        return self.core.counts

    @property
    def tracker(self):
        return self.core.tracker

    @property
    def short_term(self):
        return self.core.short_term

    @property
    def follower(self):
        """Mission progress (the link session reports ``follower.index`` to the ground station)."""
        return self.core.follower

    # -- wiring ---------------------------------------------------------------------------------------

    def attach(self, app) -> None:
        """Observe the link's messages, add the input reader and the core's tasks, listen for missions."""
        self.app = app
        self.clock = app.clock
        self.sink.reporter = app.session.reporter
        link = app.session.link
        original_poll = link.poll

        def observed_poll(*args, **kwargs):
            msgs, events = original_poll(*args, **kwargs)
            heartbeat = False
            for m in msgs:
                self._observe(m)
                heartbeat |= m.get_type() == "HEARTBEAT"
            if heartbeat and hasattr(self.clock, "observe") and link.last_autopilot_heartbeat_s is not None:
                # the link stamped it before this batch moved the autopilot clock on
                link.last_autopilot_heartbeat_s = max(link.last_autopilot_heartbeat_s, self.clock())
            return msgs, events

        link.poll = observed_poll  # the session has no message hook; see docs/demo.md
        session_poll = app.session.poll

        def observed_session_poll() -> None:
            """The session's poll, then the own-ship state of the batch it has just handled."""
            self._position_arrived = False
            session_poll()
            if self._position_arrived:
                self._observe_own_state()

        app.session.poll = observed_session_poll  # the app's link task and controller look it up at call time
        app.session.mission_listeners.append(self._on_mission)
        app.session.fence_listeners.append(self._on_fence)
        sch = app.scheduler
        sch.add("inputs", 0.05, self._inputs_task, offset_s=0.01)
        sch.add("supervision", 1.0, self._supervision_task, offset_s=0.02)
        for name in ("short_term", "mid_level", "high_level"):  # run and handover times, for companion replay
            setattr(self.core, f"on_{name}", self._recording_handover(name, getattr(self.core, f"on_{name}")))
            setattr(self.core, f"{name}_task", self._recording_run(name, getattr(self.core, f"{name}_task")))
        for name, period in (("sensors", 0.05), ("tracks", self.core.cfg.tracks_period_s), ("short_term", None),
                             ("mid_level", None), ("high_level", None)):
            setattr(self.core, f"{name}_task", self._recording_release(name, period, getattr(self.core,
                                                                                          f"{name}_task")))
        schedule_t = self.clock()
        self.core.schedule(sch)
        if self.sensor_cfg is not None:
            from companion.sensors.readers import UdpDatagramReader, UdpLineReader

            intake = self.core.intake
            sc, n = self.sensor_cfg, intake.cfg.max_datagrams_per_tick
            if sc.ais_udp_port:
                intake.readers.append(("ais", _RecordedReader("ais", UdpLineReader(
                    sc.ais_udp_port, sc.bind_host, clock=self.clock, allowed_sources=sc.allowed_sources,
                    max_datagrams=n), self)))
            if sc.radar_udp_port:
                intake.readers.append(("radar", _RecordedReader("radar", UdpDatagramReader(
                    sc.radar_udp_port, sc.bind_host, clock=self.clock, allowed_sources=sc.allowed_sources,
                    max_datagrams=n), self)))
            log.info("sensor inputs: %s on %s, from %s", ", ".join(f"{k} UDP" for k, _ in intake.readers)
                     or "none", sc.bind_host, ", ".join(sc.allowed_sources))
        if self.cfg.log_path:
            from companion.logs import load_logs_config

            path = Path(self.cfg.log_path.replace("{time}", time.strftime("%Y%m%d-%H%M%S", time.gmtime())))
            wall = app.tlog.wall_clock if getattr(app, "tlog", None) is not None else time.time
            self.sink = _AppSink(path, wall, load_logs_config())
            self.sink.reporter = app.session.reporter
            self.core.sink = self.sink
        self._serve_tunings(app.session.param_server)
        self.sink.record("start", self.clock(), {"pipeline": self.cfg.pipeline, "period_s": self.core.period_s,
                                                 "control_period_s": self.core.control_period_s,
                                                 "schedule_t": schedule_t, "layers": self.cfg.layers,
                                                 "output": self.output,
                                                 "log_reference_every": self.cfg.log_reference_every,
                                                 "threaded": bool(app.scheduler.threaded),
                                                 "clock": "autopilot" if hasattr(self.clock, "observe") else "app"})

    def _serve_tunings(self, server) -> None:
        """The core's whitelisted tunings on component 191 (link/params.py), the persisted ones applied."""
        from companion.control.config import ControlConfig
        from companion.link.params import field_value, replaced
        from companion.planning.bcmpc import BcmpcConfig
        from companion.planning.mid_level.config import MidLevelConfig

        core = self.core
        for section, cls in (("autonomy", AutonomyConfig), ("bcmpc", BcmpcConfig), ("control", ControlConfig),
                             ("mid_level", MidLevelConfig)):
            if core.tunable_config(section) is None:
                continue
            server.register(section, cls,
                            lambda field, v, s=section: core.tune(s, replaced(core.tunable_config(s), field, v)),
                            lambda field, s=section: field_value(core.tunable_config(s), field))
        server.load_overlay()

    # -- inputs (loop thread) -------------------------------------------------------------------------

    def _observe(self, msg) -> None:
        kind = msg.get_type()
        clock = getattr(self.clock, "observe", None)
        if clock is not None:
            clock(msg)
        if kind == "AIS_VESSEL":
            self.core.ingest_ais_vessel(msg, self.clock())  # bounded queue, decoded in the core's sensors task
        elif kind == "GLOBAL_POSITION_INT":
            self._position_arrived = True  # sampled once the session's telemetry has taken it

    def _observe_own_state(self) -> None:
        """The own-ship state after a batch with a GLOBAL_POSITION_INT, into the core (its pose history and the
        layers' start state): sampled after the session's telemetry handled the batch, so it is that fix."""
        sample = self.app.session.telemetry.sample(self.clock())
        if sample.state is not None:
            self.core.observe_own(sample.state)

    def _inputs_task(self, now: float) -> None:
        """The link's engagement and NED origin into the core (the core's sensors task reads the UDP inputs)."""
        session = self.app.session
        if self.core.engaged and not session.supervisor.engaged:
            self.sink.record("disengaged", now, {})
            self.core.disengaged()
        self.core.origin = session.telemetry.origin
        if self.core.origin is not None and self.core.origin is not self._chart_origin:
            self._rebuild_chart(now)
        session.mission_veto = self.core.mission_veto  # a refused mission (e.g. a waypoint on land): no engaging

    def _recording_handover(self, name: str, deliver: Callable):
        """``deliver`` (a core ``on_<layer>`` result handler) that first records when the result was handed over
        (on the loop thread: in real time later than its release by the worker's compute time)."""

        def handover(out) -> None:
            if out is not None and self.sink.recording and getattr(out, "idle", None) is None:
                self.sink.record("handover", self.clock(), {"task": name, "release": out.time_s})
            deliver(out)

        return handover

    def _recording_run(self, name: str, task: Callable):
        """A slow core task that records when it actually ran (its inputs are those of that instant, a few ms
        after its release in real time; on its worker thread, hence the start's clock and wall taken first)."""

        def run(release: float):
            t, wall = self.clock(), self.sink.wall_clock()
            out = task(release)
            if out is not None and getattr(out, "idle", None) is None and self.sink.recording:
                self.sink.record("run", t, {"task": name, "release": release, "wall": round(wall, 6)})
            return out

        return run

    def _recording_release(self, name: str, period_s: float | None, task: Callable):
        """A core task that records a ``release`` when the scheduler did not release it one period after the
        previous release (a late start re-anchors the release at the late instant; a busy slow task skips one):
        under load that changes what the task saw, and ``companion replay`` releases it alike."""
        last: list[float | None] = [None]

        def run(release: float):
            prev, last[0] = last[0], release
            period = period_s if period_s is not None else self._slow_period(name)
            if (prev is None or abs(release - prev - period) > 1e-6) and self.sink.recording:
                self.sink.record("release", self.clock(), {"task": name, "release": release, "after": prev})
            return task(release)

        return run

    def _slow_period(self, name: str) -> float:
        core = self.core
        if name == "short_term":
            return core.period_s
        if name == "mid_level":  # polled at the tracks period with mid_level.yaml replan_on_label
            return core.mid_poll_s or core.mid.config.period_s
        return 1.0  # the high level's on-demand polling period (core.schedule)

    def _on_mission(self, parsed) -> None:
        now = self.clock()
        self.sink.record("mission", now, {"digest": parsed.digest, "waypoints": len(parsed.mission.waypoints)})
        self.core.set_mission(parsed.mission, now)

    def _on_fence(self, fence) -> None:
        self._fence = fence
        if self.core.origin is not None:
            self._rebuild_chart(self.clock())

    def _rebuild_chart(self, now: float) -> None:
        """The one chart: the GeoJSON file and the autopilot's geofence, in the current NED origin. Its inputs
        (the file's text as read, the fence) go to the decision log as a ``chart`` record (companion replay)."""
        from companion.chart import ChartError
        from companion.chart_inputs import build_chart, chart_record

        origin = self._chart_origin = self.core.origin
        file = str(self._chart_path) if self._chart_path is not None else None
        try:
            text = self._chart_path.read_text() if self._chart_path is not None else None
        except OSError as exc:
            self.sink.status(reporting.ERROR, f"chart not usable: {file}: cannot read: {exc.strerror}"[:150], now)
            return
        if self.sink.recording:
            self.sink.record("chart", now, chart_record(file, text, self._fence, origin))
        try:
            chart = build_chart(file, text, self._fence, origin)
        except (ChartError, ValueError) as exc:
            self.sink.status(reporting.ERROR, f"chart not usable: {exc}"[:150], now)
            return
        self.core.set_chart(chart, now)
        if chart is not None:
            self.sink.status(reporting.INFO, f"chart: {len(chart.obstacles)} obstacles"
                                             f"{' and a water boundary' if chart.water is not None else ''}", now)

    def _supervision_task(self, now: float) -> None:
        """1 Hz: each layer's health into the decision log; short-term results dropped past their deadline are
        reported (the scheduler counts them)."""
        if self.sink.recording:
            self.sink.record("health", now, {"layers": [dataclasses.asdict(h) for h in self.core.health(now)]})
        st = self.app.scheduler.stats().get(self.core.task_name)
        if st is not None and st.misses > self._misses_seen:
            self.sink.status(reporting.WARNING, f"short-term {self.cfg.pipeline}: {st.misses - self._misses_seen} "
                                                f"result(s) missed the deadline and were dropped", now)
            self._misses_seen = st.misses

    def _on_tracks(self, tracks: tuple[Track, ...], update, now: float) -> None:
        if self.sink.recording:
            self.sink.record("tracks", now, {"tracks": [
                {"id": t.track_id, "mmsi": t.mmsi, "n": round(t.north_m, 1), "e": round(t.east_m, 1),
                 "vn": round(t.v_north_mps, 2), "ve": round(t.v_east_mps, 2), "src": t.source,
                 "label": self.core.colregs.label(t.track_id).name} for t in tracks]})
        self._publish(tracks, now)

    def _publish(self, tracks: tuple[Track, ...], now: float) -> None:
        """Confirmed tracks to the ground station through TrackPublisher (rate-limited per track), broadcast
        from the companion identity (the SITL/ArduPilot forward broadcasts to the GCS port); no AIS_VESSEL
        echo of the autopilot's own AIS (:func:`autopilot_ais_echo`)."""
        origin = self.app.session.telemetry.origin if self.app is not None else None
        if not self.cfg.publish_tracks or origin is None:
            return
        if self.publisher is None or self.publisher.origin is not origin:
            self.publisher = TrackPublisher(origin, self.cfg.publish)
        window_s = self.core.tracking_cfg.fusion.ais_timeout_s
        for mmsi in [m for m, t in self._own_receiver_heard_s.items() if now - t > window_s]:
            del self._own_receiver_heard_s[mmsi]
        echoes = {t.mmsi for t in tracks if autopilot_ais_echo(t, self._own_receiver_heard_s, now, window_s)}
        mav = self.app.session.link.mav
        counts = self.core.counts
        for name, fields in self.publisher.due(tracks, now):
            if name == "AIS_VESSEL" and fields["MMSI"] in echoes:
                counts["ais_echo_withheld"] += 1
                continue
            mav.send(encode(mav, name, fields))
            counts[f"published_{name.lower()}"] += 1

    # -- the command source of CompanionApp -----------------------------------------------------------

    def on_engage(self, state: VesselState) -> None:
        self.core.on_engage(state, self.clock())

    def __call__(self, state: VesselState, mission: Mission):
        return self.core.command(state, mission, self.clock())

    def report(self) -> dict[str, float]:
        """NAMED_VALUE_FLOATs (1 Hz while engaged): U_d (m/s), chi_d (deg), wp; ``layer`` is sent by the app."""
        return self.core.report()

    def disengaged(self) -> None:
        self.core.disengaged()

    def close(self) -> None:
        """Write the scheduler statistics and counters to the log; close the sensor sockets."""
        self.core.intake.close()
        if self.app is not None and self.sink.recording:
            stats = {name: {"count": s.count, "mean_ms": s.mean_ms, "p99_ms": s.p99_ms, "max_ms": s.max_ms,
                            "misses": s.misses, "errors": s.errors, "late_starts": s.late_starts,
                            "period_s": s.period_s} for name, s in self.app.scheduler.stats().items()}
            cmd_ms = np.asarray(self.core.command_s) * 1e3
            command = ({"count": int(cmd_ms.size), "mean_ms": float(cmd_ms.mean()),
                        "p99_ms": float(np.percentile(cmd_ms, 99)), "max_ms": float(cmd_ms.max())}
                       if cmd_ms.size else None)
            self.sink.record("stats", self.clock(), {"tasks": stats, "command": command, "counts": self.core.counts,
                                                     "sensors": dict(self.core.intake.counts),
                                                     "labels": list(self.core.labels_seen)})
        self.sink.close()


class _RecordedReader:
    """A UDP sensor reader whose datagrams also go into the decision log (``udp`` records: radar plots and NMEA
    lines are no MAVLink, so the tlog does not have them; ``companion replay`` feeds them back)."""

    def __init__(self, kind: str, reader, pipeline: AutonomyPipeline):
        self.kind, self.reader, self.pipeline = kind, reader, pipeline

    def poll(self, timeout_s: float = 0.0):
        got = self.reader.poll(timeout_s)
        sink = self.pipeline.sink
        if got and sink.recording:
            for rx, data in got:
                payload = ({"b64": base64.b64encode(data).decode()} if isinstance(data, bytes | bytearray)
                           else {"text": data})
                sink.record("udp", rx, {"src": self.kind, **payload})
        return got

    def take_rejected(self):
        return self.reader.take_rejected()

    def close(self) -> None:
        self.reader.close()

    def __getattr__(self, name: str):
        if name == "reader":  # not set yet (copy, pickle): no recursion
            raise AttributeError(name)
        return getattr(self.reader, name)  # the reader's socket, counters ...: as without the recording


def autopilot_ais_echo(track: Track, own_receiver_heard_s: Mapping[int, float], time_s: float,
                       window_s: float) -> bool:
    """True if re-sending ``track`` as AIS_VESSEL would echo the autopilot's own AIS_VESSEL stream.

    That is an AIS-only track (no radar in it) none of whose reports in the last ``window_s`` came from
    the companion's own NMEA receiver (``own_receiver_heard_s``: MMSI -> last report time): its only
    source is the autopilot, whose AIS_VESSEL the ground station already shows. Radar-only, fused and
    own-receiver AIS tracks are not echoes."""
    if track.source != "ais" or track.mmsi is None:
        return False
    heard_s = own_receiver_heard_s.get(track.mmsi)
    return heard_s is None or time_s - heard_s > window_s


def build_source(autonomy: AutonomyConfig, follower_cfg: FollowerConfig, output: str):
    """The command source ``companion run`` uses: the placeholder follower or the pipeline."""
    if autonomy.pipeline == "follower":
        from companion.run_cli import PlaceholderGuidance

        return PlaceholderGuidance(follower_cfg, output)
    return AutonomyPipeline(autonomy, follower_cfg, output)
