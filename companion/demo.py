"""``companion demo``: the bundled SITL + the companion process on the default encounter, with a report.

1. The SITL runs in this process (a thread at ``--speedup`` x real time) with the scenario's own-ship
   start and traffic (``sitl/scenario_traffic.py``; AIS reaches the autopilot link as AIS_VESSEL).
2. This process is the ground station (sysid 255 on the GCS port): it uploads the scenario's mission
   leg with the MAVLink mission protocol, arms and selects MANUAL, as an operator does.
3. ``companion run`` (a separate process, ``clock: autopilot`` so it follows the SITL's time at the
   speed-up) drives the boat with tracker + COLREGs + BC-MPC + FF-FB-C on the companion port.
4. When the leg is done or the scenario's duration is over, the operator selects HOLD, the companion
   is stopped (SIGTERM), and the report is written from the SITL's truth log and the companion's
   JSON-lines log (``companion/scenario/report.py`` through a RunLog adapter): metrics JSON and PNG.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import yaml

from companion.config import CONFIG_DIR, ConfigError, read_yaml
from sitl.mavlink_endpoints import free_local_port, stop_process

DEFAULT_SCENARIO = CONFIG_DIR / "scenarios" / "demo-harbour.yaml"
#: Wall-clock limit for the companion to start, plan the mission and engage: the full stack imports casadi and
#: plans the mission (high level) first; on a loaded 2-core machine that took over a minute.
ENGAGE_TIMEOUT_WALL_S = 240.0
#: SIGTERM -> SIGKILL grace: the companion releases the outputs at once, then waits for a running slow task (a
#: high-level or mid-level solve: tens of seconds on the loaded machine) before it exits.
STOP_GRACE_WALL_S = 60.0
#: The encounters are scored from when the own ship is under way: at this fraction of the mission speed, or at
#: the latest this long (SITL time) after engaging (the boat slows while the companion starts up).
UNDERWAY_FRACTION = 0.9
UNDERWAY_MAX_S = 120.0


def add_arguments(parser) -> None:
    parser.add_argument("--out", default="out/demo", help="report folder (default: %(default)s)")
    parser.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario YAML (default: %(default)s)")
    parser.add_argument("--speedup", type=float, default=3.0,
                        help="SITL speed-up; the companion follows the autopilot's clock (default: %(default)s)")
    parser.add_argument("--pipeline", choices=("bcmpc", "dw"), default="bcmpc", help="short-term layer")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--mid-level-budget", type=float, default=10.0, metavar="S",
                        help="the mid level's wall-clock budget per solve; its period is 60 s of SITL time, 60/K s "
                             "wall at speed-up K (default: %(default)s; config/mid_level.yaml has 2 s)")
    parser.add_argument("--free-ports", action="store_true",
                        help="use free TCP ports instead of the SITL's 5760 (GCS) / 5762 (companion)")


class GroundStation:
    """The operator's ground station: sysid 255, compid 190, on the SITL's GCS port (real TCP)."""

    def __init__(self, port: int):
        from companion.link.connection import mavutil

        self.mavutil = mavutil
        self.conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
        self.texts: list[tuple[float, str]] = []
        self.last_hb = 0.0
        self.autopilot_seen = False
        self.pending: list = []

    def pump(self, sim_time_s: float) -> list:
        """Read everything; heartbeat 1 Hz (wall); STATUSTEXT collected with the SITL time."""
        if time.monotonic() - self.last_hb > 1.0:
            self.conn.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
            self.last_hb = time.monotonic()
        out = []
        while (m := self.conn.recv_msg()) is not None:
            kind = m.get_type()
            if kind == "HEARTBEAT" and m.get_srcSystem() == 1:
                self.autopilot_seen = True
            elif kind == "STATUSTEXT":
                self.texts.append((sim_time_s, m.text))
            out.append(m)
        return out

    def wait(self, sim_clock, cond, timeout_s: float, what: str, alive=None):
        """Pump until ``cond(message)``; RuntimeError after ``timeout_s`` (wall) or when ``alive()`` is False."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for m in self.pump(sim_clock()):
                if cond(m):
                    return m
            if alive is not None and not alive():
                raise RuntimeError(f"ground station: the companion exited while waiting for {what}")
            time.sleep(0.01)
        raise RuntimeError(f"ground station: timed out after {timeout_s:.0f} s waiting for {what}")

    def upload_mission(self, sim_clock, items: list[tuple], timeout_s: float = 30.0) -> None:
        """MAVLink mission protocol: MISSION_COUNT, answer each MISSION_REQUEST(_INT), MISSION_ACK.
        ``items``: (frame, command, p1, p2, p3, p4, lat_e7, lon_e7, alt), home first (seq 0)."""
        mav = self.conn.mav
        mav.mission_count_send(1, 1, len(items), 0)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for m in self.pump(sim_clock()):
                kind = m.get_type()
                if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and m.get_srcSystem() == 1:
                    f, cmd, p1, p2, p3, p4, x, y, z = items[m.seq]
                    mav.mission_item_int_send(1, 1, m.seq, f, cmd, 0, 1, p1, p2, p3, p4, x, y, z, 0)
                elif kind == "MISSION_ACK" and m.get_srcSystem() == 1:
                    if m.type != 0:
                        raise RuntimeError(f"mission upload refused (MAV_MISSION_RESULT {m.type})")
                    return
            time.sleep(0.005)
        raise RuntimeError("mission upload timed out")

    def command(self, cmd: int, *params: float) -> None:
        self.conn.mav.command_long_send(1, 1, cmd, 0, *(list(params) + [0.0] * (7 - len(params))))

    def arm(self) -> None:
        self.command(400, 1.0)

    def set_mode(self, name: str) -> None:
        number = {v: k for k, v in self.mavutil.mode_mapping_rover.items()}[name]
        self.command(176, 1.0, float(number))

    def close(self) -> None:
        self.conn.close()


def mission_items(origin, scenario) -> list[tuple]:
    """The scenario's desired trajectory as a ground station's mission: home, DO_CHANGE_SPEED, waypoints."""
    lat0, lon0 = origin.lat_deg, origin.lon_deg
    items = [(0, 16, 0.0, 0.0, 0.0, 0.0, int(round(lat0 * 1e7)), int(round(lon0 * 1e7)), 0.0)]
    tr = scenario.own_ship.trajectory
    items.append((2, 178, 1.0, tr.speed_mps, -1.0, 0.0, 0, 0, 0.0))  # DO_CHANGE_SPEED (ground speed)
    for n, e in tr.waypoints[1:]:
        lat, lon, _ = origin.to_geodetic(n, e, 0.0)
        items.append((3, 16, 0.0, 0.0, 0.0, 0.0, int(round(float(lat) * 1e7)), int(round(float(lon) * 1e7)), 0.0))
    return items


def scenario_chart_file(scenario, out: Path) -> Path | None:
    """The chart ``companion run`` loads (``autonomy.chart_file``): the scenario's GeoJSON file; a scenario
    with polygons only gets them written as GeoJSON (land) around its origin, so the companion sees the same
    chart as the simulated world."""
    from companion.geo import GeoOrigin
    from companion.scenario.runner import AIS_ORIGIN, scenario_chart

    ch = scenario.chart
    if not ch.polygons and ch.geojson is None:
        return None
    if not ch.polygons:
        path = Path(ch.geojson)
        return path if path.is_absolute() or not scenario.source_path else Path(scenario.source_path).parent / path
    origin = GeoOrigin(*scenario.origin_deg) if scenario.origin_deg else AIS_ORIGIN
    chart = scenario_chart(scenario, origin)
    features = []
    for ob in chart.obstacles:
        ring = []
        for n, e in ob.polygon.exterior.coords:
            lat, lon, _ = origin.to_geodetic(n, e, 0.0)
            ring.append([float(lon), float(lat)])
        features.append({"type": "Feature", "properties": {"name": ob.name, "kind": ob.kind},
                         "geometry": {"type": "Polygon", "coordinates": [ring]}})
    path = out / "chart.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}) + "\n")
    return path


#: The link's freshness limits, on the autopilot's clock: scaled by the speed-up in the demo (below).
CLOCK_SCALED_LINK_KEYS = ("stale_position_s", "stale_attitude_s", "stale_heartbeat_s", "link_timeout_s")


def _companion_config(out: Path, port: int, pipeline: str, scenario=None, speedup: float = 1.0,
                      mid_budget_s: float | None = None) -> Path:
    """config/companion.yaml with the demo's link, pipeline, autopilot clock and log path; and the scenario's
    layers, chart and ocean current (what the operator would configure for that sea area).

    The companion follows the autopilot's clock, so at a speed-up K its freshness limits (position 1 s,
    attitude 0.5 s, ...) would leave it 1/K of the wall time a boat's link has to read a message; they are
    scaled by K so that the wall-clock tolerance stays what it is at 1x (a loaded machine stalls the process
    for a few hundred ms). ``mid_budget_s``: the mid level's solve budget (wall clock)."""
    data = read_yaml(CONFIG_DIR / "companion.yaml")
    data["link"]["connect"] = f"tcp:127.0.0.1:{port}"
    for key in CLOCK_SCALED_LINK_KEYS:
        data["link"][key] = float(data["link"][key]) * max(speedup, 1.0)
    data.setdefault("autonomy", {})
    data["autonomy"].update(pipeline=pipeline, clock="autopilot", log_path=str(out / "autonomy.jsonl"))
    if scenario is not None:
        chart = scenario_chart_file(scenario, out)
        data["autonomy"].update(layers=scenario.layers, default_speed_mps=scenario.own_ship.trajectory.speed_mps,
                                current_speed_mps=scenario.current.speed_mps,
                                current_direction_deg=scenario.current.direction_deg,
                                short_term_chart_margin_m=scenario.chart.padding_m,
                                chart_cell_m=scenario.chart.cell_m)
        if chart is not None:
            data["autonomy"]["chart_file"] = str(Path(chart).resolve())
    if mid_budget_s is not None:  # the mid level's wall-clock budget per solve (config/mid_level.yaml: 2 s)
        mid = read_yaml(CONFIG_DIR / "mid_level.yaml")
        mid["mid_level"].setdefault("solver", {})["timeout_s"] = float(mid_budget_s)
        mid_path = out / "mid_level.yaml"
        mid_path.write_text("# written by companion demo\n" + yaml.safe_dump(mid, sort_keys=False))
        data["autonomy"]["mid_level_file"] = str(mid_path.resolve())
    path = out / "companion.yaml"
    path.write_text("# written by companion demo\n" + yaml.safe_dump(data, sort_keys=False))
    return path


def read_autonomy_log(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a line cut by a kill
    return out


def run_log_from(scenario, pipeline: str, truth, records: list[dict], engage_time_s: float | None, wall_s: float):
    """Adapter: the SITL truth log + the companion's JSON-lines log -> companion.scenario.runner.RunLog."""
    from companion.planning.guidance import DesiredTrajectory
    from companion.scenario.runner import PlanRecord, RunLog
    from companion.state import Track

    t = truth.times_s
    refs = [r for r in records if r["kind"] == "ref"]
    ref = np.zeros((t.size, 3))
    if refs:
        rt = np.array([r["t"] for r in refs])
        for j, key in enumerate(("U_d", "chi_d", "r_d")):
            vals = np.array([r[key] for r in refs], dtype=float)
            if key == "chi_d":
                vals = np.unwrap(vals)
            ref[:, j] = np.interp(t, rt, vals, left=np.nan, right=np.nan)
        ref[:, 1] = (ref[:, 1] + np.pi) % (2 * np.pi) - np.pi
        ref = np.nan_to_num(ref, nan=0.0)
    tr = scenario.own_ship.trajectory
    traj = DesiredTrajectory.from_waypoints(tr.waypoints, tr.speed_mps, engage_time_s or 0.0)
    track_recs = [r for r in records if r["kind"] == "tracks"]
    track_times = np.array([r["t"] for r in track_recs]) if track_recs else np.zeros(0)
    plans = []
    for r in records:
        if r["kind"] != "plan":
            continue
        tracks = ()
        if track_times.size:
            k = int(np.clip(np.searchsorted(track_times, r["plan_t"], side="right") - 1, 0, track_times.size - 1))
            tracks = tuple(Track(x["id"], track_recs[k]["t"], x["n"], x["e"], x["vn"], x["ve"], mmsi=x["mmsi"],
                                 source=x["src"]) for x in track_recs[k]["tracks"])
        plans.append(PlanRecord(r["plan_t"], tracks, np.asarray(r["north"]), np.asarray(r["east"]),
                                r["all_in_collision"], r["switched"], r["compute_ms"] / 1e3))
    log = RunLog(scenario, pipeline, t, truth.own, truth.traffic, ref, traj, plans,
                 chart_polygons=_chart_polygons(scenario))
    log.wall_s = wall_s
    return log


def speed_reference_summary(records: list[dict]) -> dict:
    """The speed reference the controller followed and what bounded it, from the companion's ``ref`` and ``plan``
    records: its maximum U_d and when, how many plans each rule of the BC-MPC's speed cap decided, the plans
    whose top speed reference was above the cap in force (time, U_max, cap, rule), and the Rule 17 stand-on
    phase changes (time, track, phase, reason)."""
    refs = [r for r in records if r["kind"] == "ref"]
    plans = [r for r in records if r["kind"] == "plan"]
    top = max(refs, key=lambda r: r["U_d"]) if refs else None
    rules = dict(Counter(p["rule"] for p in plans if "rule" in p))
    return {"max_U_d_mps": top["U_d"] if top else None, "max_U_d_at_s": round(top["t"], 1) if top else None,
            "plan_rules": rules,
            "plans_above_cap": [[round(p["t"], 1), p["U_max"], p["cap"], p["rule"]] for p in plans
                                if "cap" in p and p["U_max"] > p["cap"] + 1e-3],
            "stand_on_phases": [[round(r["t"], 1), r["track"], r["phase"], r["reason"]] for r in records
                                if r["kind"] == "stand_on"]}


def autopilot_timeouts(params: dict, speedup: float) -> dict[str, float]:
    """The autopilot's throttle-failsafe timeout FS_TIMEOUT (simulated seconds) scaled by the speed-up, like
    the companion's freshness limits (:func:`_companion_config`): the same wall-clock tolerance as at 1x.
    RC_OVERRIDE_TIME stays (the companion rightly warns above 3 s), so a stalled companion is still noticed
    ("Radio Failsafe") before the autopilot holds."""
    from sitl.params import DEFAULTS

    return {"FS_TIMEOUT": float(params.get("FS_TIMEOUT", DEFAULTS["FS_TIMEOUT"])) * max(speedup, 1.0)}


def _wait_for_line(path: Path, text: str, timeout_s: float, proc) -> bool:
    """Wait (wall clock) until ``text`` appears in the file ``path``; False on timeout or if ``proc`` exits."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        if path.exists() and text in path.read_text(errors="replace"):
            return True
        time.sleep(0.2)
    return False


def progress_line(t_s: float, duration_s: float, own, vessels, texts: list[tuple[float, str]]) -> str:
    """One progress line: scenario time, own speed, the nearest vessel and the operator's last COLREGs message."""
    line = f"demo: t={t_s:5.0f}/{duration_s:.0f} s, {own.sog_mps:4.1f} m/s"
    if vessels:
        near = min(vessels, key=lambda v: math.hypot(v.north_m - own.north_m, v.east_m - own.east_m))
        line += f", nearest {near.name} {math.hypot(near.north_m - own.north_m, near.east_m - own.east_m):5.0f} m"
    last = next((text[5:] for _, text in reversed(texts) if text.startswith("CMP: COLREGS")), None)
    return line + (f", {last}" if last else "")


def _chart_polygons(scenario) -> tuple:
    """The scenario's chart (polygons and GeoJSON) as [(north, east), ...] lists, for the report."""
    from companion.geo import GeoOrigin
    from companion.scenario.runner import AIS_ORIGIN, scenario_chart

    origin = GeoOrigin(*scenario.origin_deg) if scenario.origin_deg else AIS_ORIGIN
    chart = scenario_chart(scenario, origin)
    return tuple(chart.occupancy_polygons()) if chart is not None else ()


def main(args) -> int:
    from companion.scenario.encounter_window import score_from_entry
    from companion.scenario.format import load_scenario
    from companion.scenario.report import metrics, plot
    from companion.scenario.scoring import FROM_SCENARIO, load_scoring_config
    from sitl.config import load_sitl_config
    from sitl.mavlink_endpoints import EndpointError
    from sitl.scenario_traffic import simulator_for_scenario

    if args.speedup <= 0:
        raise ConfigError(f"--speedup must be > 0, got {args.speedup}")
    wall0 = time.monotonic()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("autonomy.jsonl", "companion.tlog", "companion.log"):
        (out / stale).unlink(missing_ok=True)
    sc = load_scenario(args.scenario)
    duration = args.duration or sc.duration_s
    cfg = load_sitl_config()
    if args.free_ports:
        cfg = dataclasses.replace(cfg, endpoints=dataclasses.replace(
            cfg.endpoints, gcs_tcp_port=free_local_port(), companion_tcp_port=free_local_port(), udp_out_port=0))
    cfg = dataclasses.replace(cfg, params={**cfg.params, **autopilot_timeouts(cfg.params, args.speedup)})
    try:
        sim, traffic = simulator_for_scenario(cfg, sc, start_s=None)  # the traffic starts at engagement
    except EndpointError as exc:
        print(f"companion demo: {exc} (another SITL running? try --free-ports)", file=sys.stderr)
        return 1
    ports = sim.ports
    print(f"demo: scenario {sc.name} ({len(sc.traffic)} vessels, {duration:.0f} s simulated), SITL x{args.speedup:g}, "
          f"GCS port {ports['gcs']}, companion port {ports['companion']}, pipeline {args.pipeline}", flush=True)
    companion_cfg = _companion_config(out, ports["companion"], args.pipeline, sc, args.speedup,
                                      args.mid_level_budget)
    log_file = (out / "companion.log").open("w")
    proc = subprocess.Popen([sys.executable, "-m", "companion.cli", "-v", "run", "--config", str(companion_cfg),
                             "--tlog", str(out / "companion.tlog")], stdout=log_file, stderr=subprocess.STDOUT,
                            env=dict(os.environ))
    # the simulated clock starts once the companion is up (its imports take a minute on a loaded machine), so
    # the boat does not drift off its start pose and speed while the companion starts
    up = _wait_for_line(out / "companion.log", "companion: connecting", ENGAGE_TIMEOUT_WALL_S, proc)
    sim.start(args.speedup)
    gcs = GroundStation(ports["gcs"])
    clock = lambda: sim.time_s  # noqa: E731
    engage_t = underway_t = None
    end_reason = "duration"
    failure = None if up else "the companion did not start (see its log)"
    try:
        if failure is not None:
            raise RuntimeError(failure)
        gcs.wait(clock, lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1, 20.0, "the autopilot")
        gcs.upload_mission(clock, mission_items(sim.origin, sc))
        print(f"demo: mission uploaded by the ground station at t={sim.time_s:.1f} s", flush=True)
        gcs.wait(clock, lambda m: m.get_type() == "STATUSTEXT" and "CMP: ready" in m.text, ENGAGE_TIMEOUT_WALL_S,
                 "the companion to have the mission and be ready",  # ready: the disarmed state held 2 s
                 alive=lambda: proc.poll() is None)
        gcs.arm()
        gcs.wait(clock, lambda m: m.get_type() == "COMMAND_ACK" and m.command == 400, 10.0, "the arming ack")
        gcs.set_mode("MANUAL")
        gcs.wait(clock, lambda m: m.get_type() == "STATUSTEXT" and "CMP: engaged" in m.text, ENGAGE_TIMEOUT_WALL_S,
                 "the companion to engage", alive=lambda: proc.poll() is None)
        engage_t = sim.time_s
        traffic.begin(engage_t)  # scenario time 0: the encounter as in the file, whatever the start-up took
        print(f"demo: armed, MANUAL, companion engaged at t={engage_t:.1f} s; scenario traffic starts now",
              flush=True)
        next_print = 0.0
        tty = sys.stdout.isatty()
        end_t = engage_t + duration
        u_mission = sc.own_ship.trajectory.speed_mps
        while sim.time_s < end_t:
            if underway_t is None and (sim.boat.truth.sog_mps >= UNDERWAY_FRACTION * u_mission
                                       or sim.time_s - engage_t >= UNDERWAY_MAX_S):
                underway_t = sim.time_s
            for m in gcs.pump(sim.time_s):
                if m.get_type() == "STATUSTEXT" and "mission complete" in m.text:
                    end_reason = "mission leg done"
            if end_reason != "duration":
                break
            if proc.poll() is not None:
                end_reason = f"companion exited with {proc.returncode}"
                break
            if any("disengaged" in text for _, text in gcs.texts):
                end_reason = "companion disengaged"
                break
            if time.monotonic() >= next_print:
                line = progress_line(sim.time_s - engage_t, duration, sim.boat.truth, traffic.traffic.truths,
                                     gcs.texts)
                if tty:
                    print(f"\r{line:<110.110}", end="", flush=True)
                    next_print = time.monotonic() + 2.0
                else:
                    print(line, flush=True)
                    next_print = time.monotonic() + 30.0
            time.sleep(0.02)
        print(f"{chr(13) if tty else ''}demo: t={sim.time_s:6.1f} s, stopping ({end_reason})", flush=True)
        gcs.set_mode("HOLD")
        gcs.pump(sim.time_s)
    except RuntimeError as exc:  # the start-up failed: clean up, say why, no report
        failure = str(exc)
    finally:
        stop_process(proc, timeout_s=STOP_GRACE_WALL_S)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            gcs.pump(sim.time_s)
            time.sleep(0.02)
        sim.stop()
        traffic.close()
        gcs.close()
        log_file.close()
    wall_s = time.monotonic() - wall0
    if failure is not None:
        print(f"companion demo: {failure}; the companion's output is in {out}/companion.log", file=sys.stderr)
        return 1
    records = read_autonomy_log(out / "autonomy.jsonl")
    truth = traffic.truth_log()
    log = run_log_from(sc, args.pipeline, truth, records, engage_t, wall_s)
    m = metrics(log)
    # each encounter scored from where it begins (Paper I eq. 12), not from the run's first seconds
    score, starts = score_from_entry(log.times_s, log.own, log.traffic, load_scoring_config(),
                                     names=[v.name for v in sc.traffic],
                                     encounters=[FROM_SCENARIO.get(x) for x in sc.situations],
                                     earliest_s=underway_t)  # no route_ne: the log has the mission's straight
    # leg, not the high-level plan round the islands the companion sailed; each window's own start is the nominal
    m["colregs_score_whole_run"] = m["colregs_score"]
    m["colregs_score"] = score.to_dict()
    t_first = float(log.times_s[0]) if log.times_s.size else 0.0
    m["colregs_score_from_s"] = {v.name: round(t0 - t_first, 1) for v, t0 in zip(sc.traffic, starts, strict=True)}
    m["underway_at_s"] = None if underway_t is None or engage_t is None else round(underway_t - engage_t, 1)
    stats = next((r for r in reversed(records) if r["kind"] == "stats"), None)
    labels = [{"t": round(t, 1), "text": text[5:]} for t, text in gcs.texts if text.startswith("CMP: COLREGS")]
    m.update({
        "source": "companion run over MAVLink against the bundled SITL (companion demo)",
        "end_reason": end_reason, "engaged_at_s": engage_t, "speedup": args.speedup,
        "companion_exit_code": proc.returncode,
        "colregs_labels_seen": labels,
        "colregs_labels_set": sorted({x["text"].split()[2] for x in labels if len(x["text"].split()) > 2}),
        "operator_messages": [f"{t:.1f} {text}" for t, text in gcs.texts if text.startswith("CMP:")],
        "scheduler_stats_ms": stats["tasks"] if stats else None,
        "pipeline_counts": stats["counts"] if stats else None,
        "ais_vessel_sent_by_sitl": traffic.sent["ais_vessel"],
        "speed_reference": speed_reference_summary(records),
    })
    if stats:
        st = stats["tasks"].get(f"shortterm_{args.pipeline}", {})
        m["compute_ms"].update({"short_term_p99": st.get("p99_ms"), "short_term_deadline_misses": st.get("misses"),
                                "controller_task_mean": stats["tasks"]["controller"]["mean_ms"],
                                "controller_task_p99": stats["tasks"]["controller"]["p99_ms"],
                                "tracks_colregs_task_mean": stats["tasks"]["tracks"]["mean_ms"],
                                "controller_pipeline": stats.get("command")})
    (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    plot(log, out / "demo.png")
    print(f"demo: report in {out}/metrics.json and {out}/demo.png (companion log {out}/companion.log, "
          f"tlog {out}/companion.tlog, pipeline log {out}/autonomy.jsonl)")
    for v in m["vessels"]:
        print(f"  {v['name']:<10} ({v['situation']}): min distance {v['min_distance_m']:.1f} m at t="
              f"{v['time_of_cpa_s']:.0f} s, {v['pass_side']}, rule 13-15 compliant: {v['rule_13_15_compliant']}")
    print(f"  collision: {'YES' if m['collision'] else 'no'}; COLREGs labels: {', '.join(m['colregs_labels_set'])}; "
          f"plan switches {m['plan_switches']}; short-term mean {m['compute_ms']['short_term_mean'] or math.nan:.1f} "
          f"ms; wall time {wall_s:.0f} s")
    sp = m["speed_reference"]
    if sp["max_U_d_mps"] is not None:
        print(f"  speed reference: max U_d {sp['max_U_d_mps']:.2f} m/s at t={sp['max_U_d_at_s']:.0f} s; plans by rule "
              f"{', '.join(f'{k} {v}' for k, v in sorted(sp['plan_rules'].items())) or 'none'}; "
              f"{len(sp['plans_above_cap'])} above the cap in force")
    score = m["colregs_score"]
    for e in score["encounters"]:
        worst = min(e["rules"], key=lambda r: r["score"])
        print(f"  COLREGs score {e['name']:<10} from t={m['colregs_score_from_s'][e['name']]:.0f} s "
              f"({e['encounter']}, rule {e['rule']}): {e['score']:.2f}"
              f"{' SERIOUS' if e['serious'] else ''}; lowest rule {worst['rule']} {worst['score']:.2f} "
              f"{'; '.join(worst['reasons'])}")
    failures = verdict(m, engage_t, end_reason)
    m["verdict"] = failures or ["ok"]
    (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    print(f"  verdict: {'; '.join(failures) if failures else 'ok'} (exit status {1 if failures else 0})")
    return 1 if failures else 0


def verdict(m: dict, engage_t: float | None, end_reason: str) -> list[str]:
    """Why the demo failed (empty: it passed): never engaged, a collision, a COLREGs score flagged serious
    (companion/scenario/scoring.py), or a run cut short (companion exited or disengaged)."""
    out = []
    if engage_t is None:
        out.append("never engaged")
    if m["collision"]:
        out.append("collision")
    serious = [e["name"] for e in m["colregs_score"]["encounters"] if e["serious"]]
    if serious:
        out.append(f"serious COLREGs violation ({', '.join(serious)})")
    if end_reason not in ("duration", "mission leg done"):
        out.append(end_reason)
    return out
