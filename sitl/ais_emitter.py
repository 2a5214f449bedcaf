"""Simulated AIS transponders of the traffic vessels (seeded, pure core).

Reporting intervals after ITU-R M.1371 (autonomous mode):
* class A position (type 1): 10 s at 0-14 kn, 6 s at 14-23 kn, 2 s above
  23 kn, 3 min when slower than 0.1 kn (anchored/moored is not modelled);
  a third of the interval while changing course (3.3 s / 2 s);
* class B "CS" position (type 18): 30 s above 2 kn, 3 min below;
* static data every 6 min: type 5 (class A), type 24 parts A and B (class B).
Each transmission is dropped with ``drop_probability`` and arrives after a
latency ~ U(latency_min_s, latency_max_s). Output: NMEA !AIVDM sentences
(pyais encoder) and/or AIS_VESSEL field dicts; ``mavlink_emitter`` builds
pymavlink messages for Simulator.add_emitter at the edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyais import encode_dict

from companion.config import param
from companion.geo import GeoOrigin

KNOT_MPS = 1852.0 / 3600.0
STATIC_INTERVAL_S = 360.0


@dataclass(frozen=True)
class AisEmitterConfig:
    drop_probability: float = param(0.05, min=0.0, max=1.0, doc="fraction of transmissions lost")
    latency_min_s: float = param(0.1, min=0.0, max=10.0)
    latency_max_s: float = param(0.8, min=0.0, max=30.0)
    turning_rate_dps: float = param(1.0, min=0.0, doc="course change rate counted as 'changing course'")


def report_interval_s(ais_class: str, speed_mps: float, turning: bool) -> float:
    """ITU-R M.1371 autonomous reporting interval."""
    kn = speed_mps / KNOT_MPS
    if ais_class == "B":
        return 30.0 if kn > 2.0 else 180.0
    if kn < 0.1:
        return 180.0
    if kn <= 14.0:
        return 10.0 / 3.0 if turning else 10.0
    if kn <= 23.0:
        return 2.0 if turning else 6.0
    return 2.0


@dataclass(frozen=True)
class AisTransmission:
    """One AIS message as received: receive time, who, NMEA lines and AIS_VESSEL fields."""

    rx_time_s: float
    tx_time_s: float
    mmsi: int
    msg_type: int
    nmea: tuple[str, ...]
    ais_vessel: dict | None  # AIS_VESSEL fields (position reports only)


class AisEmitter:
    """Decides which vessel transmits when; call ``step(time_s, truths)`` with increasing times."""

    def __init__(self, origin: GeoOrigin, config: AisEmitterConfig | None = None, seed: int = 0):
        self.origin = origin
        self.config = config or AisEmitterConfig()
        self.rng = np.random.default_rng(seed)
        self._next_pos: dict[int, float] = {}
        self._next_static: dict[int, float] = {}
        self._last_course: dict[int, tuple[float, float]] = {}
        self._in_flight: list[AisTransmission] = []
        self._seq = 0

    def step(self, time_s: float, truths) -> list[AisTransmission]:
        """Transmissions that ARRIVE by ``time_s`` (sorted by receive time)."""
        for v in truths:
            if v.mmsi is None or v.ais_class == "none" or not getattr(v, "ais_on", True):
                continue
            turning = self._turning(v, time_s)
            if time_s >= self._next_pos.get(v.mmsi, -math.inf):
                self._send(v, time_s, position=True)
                # stagger first reports so vessels do not transmit in lock-step
                jitter = self.rng.uniform(0.0, 1.0) if v.mmsi not in self._next_static else 0.0
                self._next_pos[v.mmsi] = time_s + report_interval_s(v.ais_class, v.speed_mps, turning) + jitter
            if time_s >= self._next_static.get(v.mmsi, -math.inf):
                self._send(v, time_s, position=False)
                self._next_static[v.mmsi] = time_s + STATIC_INTERVAL_S
        ready = sorted((m for m in self._in_flight if m.rx_time_s <= time_s), key=lambda m: m.rx_time_s)
        self._in_flight = [m for m in self._in_flight if m.rx_time_s > time_s]
        return ready

    def _turning(self, v, time_s: float) -> bool:
        last = self._last_course.get(v.mmsi)
        self._last_course[v.mmsi] = (time_s, v.course_rad)
        if last is None or time_s <= last[0]:
            return False
        rate = abs((v.course_rad - last[1] + math.pi) % (2 * math.pi) - math.pi) / (time_s - last[0])
        return math.degrees(rate) > self.config.turning_rate_dps

    def _send(self, v, time_s: float, position: bool) -> None:
        cfg = self.config
        for msg_type, data, fields in self._messages(v, position):
            if self.rng.random() < cfg.drop_probability:
                continue
            latency = self.rng.uniform(cfg.latency_min_s, max(cfg.latency_min_s, cfg.latency_max_s))
            self._seq = (self._seq + 1) % 10
            lines = tuple(encode_dict(data, talker_id="AI", sentence_type="VDM",
                                      radio_channel="A" if self._seq % 2 else "B", seq_id=self._seq))
            self._in_flight.append(AisTransmission(time_s + latency, time_s, v.mmsi, msg_type, lines, fields))

    def _messages(self, v, position: bool):
        lat, lon, _ = self.origin.to_geodetic(v.north_m, v.east_m, 0.0)
        cog_deg = math.degrees(v.course_rad) % 360.0
        sog_kn = v.speed_mps / KNOT_MPS
        bow = int(round(v.length_m / 2))
        port = int(round(v.width_m / 2))
        dims = {"to_bow": bow, "to_stern": int(round(v.length_m)) - bow, "to_port": port,
                "to_starboard": int(round(v.width_m)) - port}
        name = v.name.upper()[:20]
        if position:
            mtype = 1 if v.ais_class == "A" else 18
            data = {"type": mtype, "mmsi": v.mmsi, "lat": lat, "lon": lon, "speed": round(sog_kn, 1),
                    "course": round(cog_deg, 1), "heading": int(round(cog_deg)) % 360,
                    "second": int(v.time_s) % 60}
            fields = {"MMSI": v.mmsi, "lat": int(round(lat * 1e7)), "lon": int(round(lon * 1e7)),
                      "COG": int(round(cog_deg * 100)) % 36000, "heading": int(round(cog_deg * 100)) % 36000,
                      "velocity": int(round(v.speed_mps * 100)), "turn_rate": 0, "navigational_status": 0,
                      "type": 0, "dimension_bow": dims["to_bow"], "dimension_stern": dims["to_stern"],
                      "dimension_port": dims["to_port"], "dimension_starboard": dims["to_starboard"],
                      "callsign": "", "name": name, "tslc": 0, "flags": 2 | 4 | 64 | 4096}
            return [(mtype, data, fields)]
        if v.ais_class == "A":
            return [(5, {"type": 5, "mmsi": v.mmsi, "shipname": name, **dims}, None)]
        return [(24, {"type": 24, "mmsi": v.mmsi, "partno": 0, "shipname": name}, None),
                (24, {"type": 24, "mmsi": v.mmsi, "partno": 1, **dims}, None)]


def mavlink_emitter(traffic, emitter: AisEmitter, mav_factory=None):
    """A function ``fn(time_s, truth) -> list[pymavlink message]`` for Simulator.add_emitter:
    advances ``traffic`` to time_s and returns the AIS_VESSEL messages that arrive.
    ``truth`` (the own ship) is not needed. The pymavlink import happens here, at the edge."""
    from pymavlink.dialects.v20 import common as mavlink

    mav = mav_factory() if mav_factory is not None else mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    def emit(time_s: float, truth=None):
        out = []
        for tx in emitter.step(time_s, traffic.advance_to(time_s)):
            if tx.ais_vessel is None:
                continue
            f = dict(tx.ais_vessel)
            f["name"], f["callsign"] = f["name"].encode(), f["callsign"].encode()
            out.append(mav.ais_vessel_encode(**{k: f[k] for k in _AIS_VESSEL_ORDER}))
        return out

    return emit


_AIS_VESSEL_ORDER = ("MMSI", "lat", "lon", "COG", "heading", "velocity", "turn_rate", "navigational_status",
                     "type", "dimension_bow", "dimension_stern", "dimension_port", "dimension_starboard",
                     "callsign", "name", "tslc", "flags")


class UdpNmeaSender:
    """Edge: send the NMEA lines of transmissions as UDP datagrams (one line each)."""

    def __init__(self, host: str, port: int):
        import socket

        self.addr = (host, port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def send(self, transmissions) -> int:
        n = 0
        for tx in transmissions:
            for line in tx.nmea:
                self.sock.sendto((line + "\r\n").encode(), self.addr)
                n += 1
        return n

    def close(self) -> None:
        self.sock.close()
