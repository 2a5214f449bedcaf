"""AIS input: NMEA 0183 !AIVDM/!AIVDO decoded with pyais, and MAVLink
AIS_VESSEL (id 301) message fields, both to typed AisReport values in the
local NED frame (companion.geo.GeoOrigin). Pure: the caller passes each
line (or message) with its receive time; sockets live in readers.py.

NMEA decoding (AisNmeaDecoder.feed):
* class A position 1/2/3, static 5; class B position 18, extended 19, static 24 (A and B parts);
* multi-fragment messages are reassembled per (sequence id, channel);
  incomplete groups time out and are counted;
* checksum errors, malformed sentences, unknown/unused message types,
  duplicates (same payload within ``duplicate_window_s``, e.g. two channels)
  and out-of-order reports (the report's UTC second is earlier than the
  previous one of that MMSI) are counted in ``stats`` and kept in ``issues``;
  nothing of it is fatal and the valid rest is decoded;
* VDO (own ship) reports are not traffic: kept in ``own_ship`` only.
The report time is the receive time (AIS latency, typically < 1 s, is not
corrected; the UTC second field only orders reports).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass

from pyais.exceptions import AISBaseException
from pyais.messages import NMEAMessage

from companion.geo import GeoOrigin
from companion.tracking.measurements import AisReport

KNOT_MPS = 1852.0 / 3600.0
POSITION_TYPES = {1: "A", 2: "A", 3: "A", 18: "B", 19: "B"}
STATIC_TYPES = {5: "A", 24: "B", 19: "B"}
SUPPORTED_TYPES = set(POSITION_TYPES) | set(STATIC_TYPES)

# AIS_VESSEL flags (common.xml AIS_FLAGS)
FLAG_VALID_COG = 2
FLAG_VALID_VELOCITY = 4
FLAG_VALID_DIMENSIONS = 64
INT32_MAX = 2**31 - 1
UINT16_MAX = 2**16 - 1


@dataclass(frozen=True)
class AisIssue:
    """Something in the stream that was not decoded into a report, and why."""

    kind: str  # checksum | malformed | unknown_type | fragment_timeout | duplicate | out_of_order | no_position
    rx_time_s: float
    detail: str


@dataclass
class _Static:
    ais_class: str
    name: str = ""
    length_m: float | None = None
    width_m: float | None = None


class AisNmeaDecoder:
    """Stateful NMEA AIS decoder (fragments, static data, ordering)."""

    def __init__(self, origin: GeoOrigin, duplicate_window_s: float = 5.0, fragment_timeout_s: float = 5.0,
                 max_issues: int = 200):
        self.origin = origin
        self.duplicate_window_s = duplicate_window_s
        self.fragment_timeout_s = fragment_timeout_s
        self.stats: Counter[str] = Counter()
        self.unknown_types: Counter[int] = Counter()
        self.issues: deque[AisIssue] = deque(maxlen=max_issues)
        self.own_ship: AisReport | None = None
        self._fragments: dict[tuple, tuple[float, dict[int, NMEAMessage]]] = {}
        self._recent_payloads: dict[str, float] = {}
        self._last_second: dict[int, tuple[float, int]] = {}
        self._static: dict[int, _Static] = {}

    def _issue(self, kind: str, rx_time_s: float, detail: str) -> None:
        self.stats[kind] += 1
        self.issues.append(AisIssue(kind, rx_time_s, detail))

    def feed(self, line: str | bytes, rx_time_s: float) -> list[AisReport]:
        """One NMEA line received at ``rx_time_s``; returns the traffic reports it completes."""
        raw = line.encode() if isinstance(line, str) else bytes(line)
        raw = raw.strip()
        self.expire(rx_time_s)
        if not raw:
            return []
        self.stats["sentences"] += 1
        try:
            msg = NMEAMessage(raw)
        except AISBaseException as exc:
            self._issue("malformed", rx_time_s, f"{raw[:60]!r}: {exc}")
            return []
        if not msg.is_valid:
            self._issue("checksum", rx_time_s, f"{raw[:60]!r}")
            return []
        if msg.frag_cnt > 1:
            msg = self._collect(msg, rx_time_s)
            if msg is None:
                return []
        return self._decode(msg, rx_time_s)

    def _collect(self, frag: NMEAMessage, rx_time_s: float) -> NMEAMessage | None:
        key = (frag.seq_id, frag.channel, frag.frag_cnt, frag.talker, frag.type)
        started, parts = self._fragments.get(key, (rx_time_s, {}))
        if frag.frag_num == 1 and parts:
            self._issue("fragment_timeout", rx_time_s, f"incomplete group {key} replaced")
            started, parts = rx_time_s, {}
        parts[frag.frag_num] = frag
        if len(parts) < frag.frag_cnt:
            self._fragments[key] = (started, parts)
            return None
        self._fragments.pop(key, None)
        try:
            return NMEAMessage.assemble_from_iterable([parts[i] for i in range(1, frag.frag_cnt + 1)])
        except (AISBaseException, KeyError) as exc:
            self._issue("malformed", rx_time_s, f"fragments {key}: {exc}")
            return None

    def expire(self, now: float) -> None:
        """Drop fragment groups and duplicate memory older than their windows (also done by feed)."""
        for key in [k for k, (t, _) in self._fragments.items() if now - t > self.fragment_timeout_s]:
            del self._fragments[key]
            self._issue("fragment_timeout", now, f"incomplete group {key}")
        for p in [p for p, t in self._recent_payloads.items() if now - t > self.duplicate_window_s]:
            del self._recent_payloads[p]

    def _decode(self, msg: NMEAMessage, rx_time_s: float) -> list[AisReport]:
        payload = msg.payload.decode(errors="replace") if isinstance(msg.payload, bytes) else str(msg.payload)
        own = msg.type == "VDO"
        if payload in self._recent_payloads:
            self._issue("duplicate", rx_time_s, f"payload {payload[:30]} repeated")
            return []
        self._recent_payloads[payload] = rx_time_s
        try:
            decoded = msg.decode()
        except AISBaseException as exc:
            self._issue("malformed", rx_time_s, f"payload {payload[:30]}: {exc}")
            return []
        except (ValueError, IndexError) as exc:  # pyais on truncated bit strings
            self._issue("malformed", rx_time_s, f"payload {payload[:30]}: {exc!r}")
            return []
        mtype = int(decoded.msg_type)
        if mtype not in SUPPORTED_TYPES:
            self.unknown_types[mtype] += 1
            self._issue("unknown_type", rx_time_s, f"message type {mtype} from MMSI {decoded.mmsi}")
            return []
        fields = decoded.asdict()
        mmsi = int(fields["mmsi"])
        if mtype in STATIC_TYPES:
            self._update_static(mmsi, mtype, fields)
        if mtype not in POSITION_TYPES:
            self.stats["static"] += 1
            return []
        report = self._position_report(mmsi, mtype, fields, rx_time_s)
        if report is None:
            return []
        if own:
            self.own_ship = report
            self.stats["own_ship"] += 1
            return []
        self.stats["reports"] += 1
        return [report]

    def _update_static(self, mmsi: int, mtype: int, f: dict) -> None:
        st = self._static.setdefault(mmsi, _Static(STATIC_TYPES[mtype]))
        st.ais_class = STATIC_TYPES[mtype]
        if f.get("shipname"):
            st.name = str(f["shipname"]).strip()
        if "to_bow" in f:
            length = (f.get("to_bow") or 0) + (f.get("to_stern") or 0)
            width = (f.get("to_port") or 0) + (f.get("to_starboard") or 0)
            st.length_m = float(length) if length > 0 else st.length_m
            st.width_m = float(width) if width > 0 else st.width_m

    def _position_report(self, mmsi: int, mtype: int, f: dict, rx_time_s: float) -> AisReport | None:
        lat, lon = f.get("lat"), f.get("lon")
        if lat is None or lon is None or abs(lat) > 90.0 or abs(lon) > 180.0:
            self._issue("no_position", rx_time_s, f"MMSI {mmsi}: position not available")
            return None
        second = f.get("second")
        if isinstance(second, int) and 0 <= second < 60:
            last = self._last_second.get(mmsi)
            if last is not None and rx_time_s - last[0] < 30.0:
                delta = (second - last[1] + 30) % 60 - 30
                if delta < 0:
                    self._issue("out_of_order", rx_time_s, f"MMSI {mmsi}: second {second} after {last[1]}")
                    return None
            self._last_second[mmsi] = (rx_time_s, second)
        sog = f.get("speed")
        sog_mps = None if sog is None or sog >= 102.3 else float(sog) * KNOT_MPS
        cog = f.get("course")
        cog_rad = None if cog is None or cog >= 360.0 else _wrap(math.radians(float(cog)))
        hdg = f.get("heading")
        hdg_rad = None if hdg is None or hdg >= 360 else _wrap(math.radians(float(hdg)))
        st = self._static.get(mmsi, _Static(POSITION_TYPES[mtype]))
        n, e, _ = self.origin.to_ned(float(lat), float(lon), 0.0)
        status = f.get("status")
        return AisReport(mmsi=mmsi, time_s=rx_time_s, north_m=float(n), east_m=float(e), sog_mps=sog_mps,
                         cog_rad=cog_rad, heading_rad=hdg_rad, length_m=st.length_m, width_m=st.width_m,
                         ais_class=POSITION_TYPES[mtype], name=st.name, msg_type=mtype, lat_deg=float(lat),
                         lon_deg=float(lon), nav_status=None if status is None else int(status),
                         rx_time_s=rx_time_s)


def from_ais_vessel(msg, rx_time_s: float, origin: GeoOrigin) -> AisReport:
    """An AIS_VESSEL (301) message (pymavlink object or dict of its fields) -> AisReport.

    The report time is rx_time_s - tslc. Raises ValueError for an invalid position.
    """
    def get(name, default=None):
        if isinstance(msg, dict):
            return msg.get(name, default)
        return getattr(msg, name, default)

    lat, lon = get("lat"), get("lon")
    if lat is None or lon is None or lat == INT32_MAX or lon == INT32_MAX:
        raise ValueError(f"AIS_VESSEL from MMSI {get('MMSI')}: position not available")
    lat_deg, lon_deg = lat * 1e-7, lon * 1e-7
    if abs(lat_deg) > 90.0 or abs(lon_deg) > 180.0:
        raise ValueError(f"AIS_VESSEL from MMSI {get('MMSI')}: position out of range ({lat_deg}, {lon_deg})")
    flags = int(get("flags", 0) or 0)
    vel, cog, hdg = get("velocity"), get("COG"), get("heading")
    sog_mps = vel / 100.0 if flags & FLAG_VALID_VELOCITY and vel is not None and vel != UINT16_MAX else None
    cog_rad = _wrap(math.radians(cog / 100.0)) if flags & FLAG_VALID_COG and cog not in (None, UINT16_MAX) else None
    hdg_rad = _wrap(math.radians(hdg / 100.0)) if hdg is not None and hdg < 36000 else None
    length = width = None
    if flags & FLAG_VALID_DIMENSIONS:
        length = float((get("dimension_bow", 0) or 0) + (get("dimension_stern", 0) or 0)) or None
        width = float((get("dimension_port", 0) or 0) + (get("dimension_starboard", 0) or 0)) or None
    name = get("name", "") or ""
    if isinstance(name, bytes):
        name = name.decode(errors="replace")
    n, e, _ = origin.to_ned(lat_deg, lon_deg, 0.0)
    tslc = float(get("tslc", 0) or 0)
    return AisReport(mmsi=int(get("MMSI")), time_s=rx_time_s - tslc, north_m=float(n), east_m=float(e),
                     sog_mps=sog_mps, cog_rad=cog_rad, heading_rad=hdg_rad, length_m=length, width_m=width,
                     ais_class="A", name=name.strip("\x00 "), msg_type=301, lat_deg=lat_deg, lon_deg=lon_deg,
                     nav_status=get("navigational_status"), rx_time_s=rx_time_s)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
