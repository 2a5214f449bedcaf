"""A scenario file's world in the MAVLink SITL: own-ship start, traffic, AIS and radar.

``simulator_for_scenario(sitl_cfg, scenario)`` builds a :class:`sitl.simulator.Simulator`
whose boat starts at the scenario's own-ship pose and speed (sea state and current
from the scenario) and attaches a :class:`ScenarioTraffic`: the traffic vessels step
with simulated time (one emitter call per autopilot loop); their AIS goes out as
AIS_VESSEL on every MAVLink link (what an autopilot with an AIS receiver forwards)
and/or as NMEA !AIVDM over UDP; radar plots of the scenario's radar go to a UDP port
in the documented JSON format (docs/tracking.md) with times on the simulated clock
(= the autopilot's time_boot_ms, which the companion's ``clock: autopilot`` follows).
A truth log (own ship and traffic, every ``record_period_s``) is kept for reports.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.ais_emitter import AisEmitter, AisEmitterConfig, UdpNmeaSender
from sitl.boat import Boat, load_boat_config
from sitl.config import SitlConfig
from sitl.radar_emitter import PoseTrail, RadarEmitter, RadarEmitterConfig, UdpPlotSender
from sitl.simulator import Simulator
from sitl.traffic import Traffic


@dataclass(frozen=True)
class TruthLog:
    """Sampled truth: times (T,), own (T, 4) north, east, course, speed; traffic (V, T, 4) likewise."""

    times_s: np.ndarray
    own: np.ndarray
    traffic: np.ndarray


def _shifted(turn, start_s: float):
    """A time-triggered dangerous turn on the simulated clock (scenario time 0 = ``start_s``)."""
    if turn is None or turn.time_s is None:
        return turn
    return dataclasses.replace(turn, time_s=turn.time_s + start_s)


def _endpoint(text: str | None) -> tuple[str, int] | None:
    if not text:
        return None
    host, _, port = text.rpartition(":")
    if not port.isdigit():
        raise ValueError(f"expected HOST:PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


class ScenarioTraffic:
    """Traffic, AIS and radar of a scenario, driven by the simulator loop (``Simulator.add_emitter``)."""

    def __init__(self, sim: Simulator, scenario, *, ais_mavlink: bool = True, ais_udp: str | None = None,
                 radar_udp: str | None = None, seed: int | None = None, record_period_s: float = 0.1,
                 ais_config: AisEmitterConfig | None = None, radar_config: RadarEmitterConfig | None = None,
                 start_s: float | None = 0.0):
        self.sim = sim
        self.scenario = scenario
        seed = scenario.seed if seed is None else seed
        self.traffic: Traffic | None = None
        self.start_s: float | None = None
        self._lock = threading.Lock()
        self._next_scan = self._next_record = math.inf
        self.ais = AisEmitter(sim.origin, ais_config, seed=seed + 101)
        self.ais_mavlink = ais_mavlink
        self.nmea = UdpNmeaSender(*_endpoint(ais_udp)) if ais_udp else None
        self.radar = None
        self.radar_out = None
        if radar_udp:
            self.radar = RadarEmitter(radar_config or scenario.sensors.radar, seed=seed + 7919)
            self.radar_out = UdpPlotSender(*_endpoint(radar_udp))
        self._pending_scan = None
        self._trail = PoseTrail()
        self._mav = mavlink.MAVLink(None, srcSystem=sim.config.sysid, srcComponent=sim.config.compid)
        self.record_period_s = record_period_s
        self._times: list[float] = []
        self._own: list[tuple[float, float, float, float]] = []
        self._tr: list[list[tuple[float, float, float, float]]] = []
        self.sent = {"ais_vessel": 0, "nmea_lines": 0, "radar_scans": 0}
        if start_s is not None:
            self.begin(start_s)
        sim.add_emitter(self._emit)

    def begin(self, start_s: float) -> None:
        """Scenario time 0 = simulated ``start_s``: the vessels appear at their initial positions then, and
        their manoeuvre / AIS switch-off / dangerous-turn times count from it (thread-safe: the next loop picks it up)."""
        specs = tuple(dataclasses.replace(
            v, manoeuvres=tuple(dataclasses.replace(m, time_s=m.time_s + start_s) for m in v.manoeuvres),
            ais_off_after_s=None if v.ais_off_after_s is None else v.ais_off_after_s + start_s,
            dangerous_turn=_shifted(v.dangerous_turn, start_s))
            for v in self.scenario.traffic)
        traffic = Traffic(specs, time_s=start_s, step_s=0.1)
        with self._lock:
            self._next_scan = self._next_record = start_s
            self.traffic, self.start_s = traffic, start_s

    def _emit(self, time_s: float, truth) -> list:
        with self._lock:
            traffic, start_s = self.traffic, self.start_s
        if traffic is None or time_s < start_s:
            return []
        truths = traffic.advance_to(time_s, own=(truth.north_m, truth.east_m, truth.cog_rad, truth.sog_mps))
        if time_s >= self._next_record - 1e-9:
            with self._lock:
                self._times.append(time_s)
                self._own.append((truth.north_m, truth.east_m, truth.cog_rad, truth.sog_mps))
                self._tr.append([(v.north_m, v.east_m, v.course_rad, v.speed_mps) for v in truths])
            self._next_record += self.record_period_s
        out = []
        txs = self.ais.step(time_s, truths)
        if self.nmea is not None and txs:
            self.sent["nmea_lines"] += self.nmea.send(txs)
        if self.ais_mavlink:
            for tx in txs:
                if tx.ais_vessel is None:
                    continue
                f = dict(tx.ais_vessel)
                f["name"], f["callsign"] = f["name"].encode(), f["callsign"].encode()
                out.append(self._mav.ais_vessel_encode(**f))
                self.sent["ais_vessel"] += 1
        if self.radar is not None:
            self._trail.add(time_s, truth.north_m, truth.east_m, truth.heading_rad)
        if self.radar is not None and time_s >= self._next_scan - 1e-9:
            if self._pending_scan is not None:  # the previous revolution is complete now: scan it from the
                start, targets = self._pending_scan  # poses the boat really sailed through it
                plots = self.radar.scan(start, self._trail, targets)
                storm = self.sim.faults.clutter(start, self.radar.config.scan_period_s,
                                                self.radar.config.max_range_m)  # fault injection
                if storm:
                    plots = sorted(plots + storm, key=lambda p: p.time_s)
                self.radar_out.send(time_s, plots)
                self._trail.forget_before(start)
                self.sent["radar_scans"] += 1
            self._pending_scan = (time_s, truths)
            self._next_scan += self.radar.config.scan_period_s
        return out

    def truth_log(self) -> TruthLog:
        with self._lock:
            n_v = len(self.scenario.traffic)
            tr = np.asarray(self._tr, dtype=float).reshape(len(self._times), n_v, 4)
            return TruthLog(np.asarray(self._times), np.asarray(self._own, dtype=float).reshape(-1, 4),
                            np.transpose(tr, (1, 0, 2)))

    def close(self) -> None:
        for s in (self.nmea, self.radar_out):
            if s is not None:
                s.close()


def simulator_for_scenario(config: SitlConfig, scenario, *, open_links: bool = True, **traffic_kw
                           ) -> tuple[Simulator, ScenarioTraffic]:
    """A Simulator with the scenario's own-ship start (home = the scenario's origin_deg, else the SITL config's
    home; the boat at the scenario's north/east/course/speed from it, sea state and current from the scenario)
    and its traffic."""
    o = scenario.own_ship
    home = dataclasses.replace(config.home, heading_deg=o.course_deg)
    if scenario.origin_deg is not None:  # a GeoJSON chart's scenario is placed by its origin: NED positions match
        home = dataclasses.replace(home, lat_deg=scenario.origin_deg[0], lon_deg=scenario.origin_deg[1])
    config = dataclasses.replace(config, home=home, seed=scenario.seed)
    base = load_boat_config(config.boat_config_file or None)
    env = dataclasses.replace(base.environment, sea_state=scenario.sea_state,
                              current_speed_mps=scenario.current.speed_mps,
                              current_direction_deg=scenario.current.direction_deg)
    boat = Boat(dataclasses.replace(base, environment=env), rng=np.random.default_rng(scenario.seed),
                north_m=o.north_m, east_m=o.east_m, heading_rad=math.radians(o.course_deg), speed_mps=o.speed_mps)
    sim = Simulator(config, boat, open_links=open_links)
    return sim, ScenarioTraffic(sim, scenario, **traffic_kw)
