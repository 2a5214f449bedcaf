"""Import traffic situations in DNV's open maritime-schema format into the scenario format.

Two versions of the format are read, each validated by DNV's own pydantic models (not hand-written):

- schema 0.2.x, what DNV's encounter generator ``trafficgen`` writes today (``schemaVersion`` key;
  positions ``{lat, lon}``, leg speeds ``leg.sog``): ``trafficgen.types.TrafficSituation``;
- schema 0.0.x, the ``maritime-schema`` package (no ``schemaVersion``; positions ``{latitude,
  longitude}``, UUID ship ids): ``maritime_schema.types.caga.TrafficSituation``.

Units in the files: degrees, knots. The own ship's start position is the origin of the local NED frame
(companion.geo.GeoOrigin, pymap3d). Result: the mapping :func:`companion.scenario.format.
scenario_from_mapping` accepts::

    own_ship: {north_m: 0, east_m: 0, course_deg, speed_mps, trajectory: {waypoints: [[n, e], ...], speed_mps}}
    traffic:  [{name, mmsi, ais_class, north_m, east_m, course_deg, speed_mps, length_m, width_m,
                route, manoeuvres, colregs}, ...]

Choices where the format is silent or does not fit ours (docs/maritime-schema.md):

- Speed of a leg: ``waypoints[i].leg.sog`` (0.2.x) or ``waypoints[i].data.sog.value`` (0.0.x) is read
  as the speed of the leg *arriving* at waypoint i (RTZ's convention), falling back to the first
  waypoint's and then to ``initial.sog``. Target leg speed changes become scripted speed manoeuvres at
  the times the vessel reaches the waypoints; the own ship's trajectory has one speed (the first leg's).
- Course: ``initial.cog`` if given, else the bearing of the first leg (trafficgen drops ``initial.cog``).
- The own ship is our boat: its static data (length, name) from the file are not used.
- Targets with an MMSI get AIS class A; without, no transponder. An MMSI that repeats (trafficgen gives
  every target drawn from the same static record its MMSI) is replaced by a free one, with a note.
- ``colregs`` comes from a target's ``encounterType`` key where the file gives one (our extension: both
  schemas ignore it). The generator's words map to the scenario's: head-on -> head-on,
  crossing-give-way -> crossing-starboard, crossing-stand-on -> crossing-port, overtaking-give-way ->
  overtaking; overtaking-stand-on (being overtaken) and no-risk -> none (the scenario format has no
  word for being overtaken; the scorer classifies it from the geometry).
- Duration: the time the own ship needs for its route, unless given.

Run ``python -m companion.scenario.maritime_schema show FILE`` to print the imported scenario as YAML.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from typing import Any

from companion.config import ConfigError
from companion.geo import GeoOrigin
from companion.scenario.format import Scenario, scenario_from_mapping

KNOT_MPS = 1852.0 / 3600.0
MAX_DURATION_S = 36000.0

#: the generator's encounter words (both schema versions, normalised) -> the scenario format's ``colregs``
ENCOUNTER_TO_COLREGS = {
    "head-on": "head-on",
    "crossing-give-way": "crossing-starboard",
    "crossing-stand-on": "crossing-port",
    "overtaking-give-way": "overtaking",
    "overtaking-stand-on": "none",
    "norisk": "none",
}


class _Ship:
    """A ship of either schema version, reduced to what the import needs (degrees, knots)."""

    def __init__(self, where: str, positions: list[tuple[float, float]], leg_sog: list[float | None],
                 sog: float | None, cog: float | None, name: str | None, mmsi: int | None,
                 length: float | None, width: float | None, encounter: str | None):
        self.where, self.positions, self.leg_sog = where, positions, leg_sog
        self.sog, self.cog, self.name, self.mmsi = sog, cog, name, mmsi
        self.length, self.width, self.encounter = length, width, encounter


def _require_models(version: str):
    try:
        if version == "0.2":
            from trafficgen.types import TrafficSituation
        else:
            from maritime_schema.types.caga import TrafficSituation
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ConfigError(f"reading maritime-schema {version}.x files needs the 'campaign' extra "
                          f"(pip install '.[campaign]'): {exc}") from exc
    return TrafficSituation


def _loc(loc: tuple) -> str:
    """pydantic's error location as a dotted key; union member names (capitalised) are dropped."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part[:1].isupper():
            continue
        else:
            out += f".{part}" if out else str(part)
    return out


def _validate(data: dict, source: str):
    """Parse ``data`` with DNV's model for its schema version; (version, model)."""
    from pydantic import ValidationError

    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a traffic situation must be a JSON object, got {type(data).__name__}")
    raw_version = data.get("schemaVersion", data.get("schema_version"))
    if raw_version is None:
        version = "0.0"
    elif isinstance(raw_version, str) and raw_version.startswith("0.2"):
        version = "0.2"
    else:
        raise ConfigError(f"{source}: 'schemaVersion': {raw_version!r} is not supported (0.2.x, or none for 0.0.x)")
    if "ownShip" not in data and "own_ship" not in data:
        raise ConfigError(f"{source}: 'ownShip': required value missing")
    model = _require_models(version)
    try:
        return version, model.model_validate(data)
    except AssertionError as exc:  # trafficgen's models assert while deriving missing waypoints
        raise ConfigError(f"{source}: a ship without waypoints needs initial position, sog and cog") from exc
    except ValidationError as exc:
        errs = exc.errors()
        seen, parts = set(), []
        for e in errs:
            key = _loc(tuple(e["loc"]))
            if key in seen:
                continue
            seen.add(key)
            if e["type"] == "assertion_error":  # trafficgen's models assert while deriving missing waypoints
                parts.append(f"'{key}': a ship without waypoints needs initial position, sog and cog")
                continue
            got = repr(e.get("input"))
            parts.append(f"'{key}': {e['msg']} (got {got if len(got) <= 60 else got[:57] + '...'})")
        raise ConfigError(f"{source}: " + "; ".join(parts[:3]) + (" ..." if len(parts) > 3 else "")) from exc


def _encounter_word(raw: Any, source: str, where: str) -> str | None:
    if raw is None:
        return None
    word = re.sub(r"[\s_]+", "-", str(raw).strip().lower())
    if word.replace("-", "") in ("norisk", "noriskcollision"):
        word = "norisk"
    if word not in ENCOUNTER_TO_COLREGS:
        raise ConfigError(f"{source}: '{where}.encounterType': {raw!r} is not one of "
                          "head-on, crossing-give-way, crossing-stand-on, overtaking-give-way, "
                          "overtaking-stand-on, no-risk")
    return word


def _ships(version: str, ts, data: dict, source: str) -> tuple[_Ship, list[_Ship]]:
    raw_targets = data.get("targetShips", data.get("target_ships")) or []

    def reduce(ship, where: str, raw: dict) -> _Ship:
        init = ship.initial
        static = ship.static
        wps = ship.waypoints or []
        if version == "0.2":
            pos = [(w.position.lat, w.position.lon) for w in wps]
            legs = [w.leg.sog if w.leg is not None else None for w in wps]
            p0 = (init.position.lat, init.position.lon) if init is not None and init.position is not None else None
            dims = static.dimensions if static is not None else None
            length, width = (dims.length, dims.width) if dims is not None else (None, None)
        else:
            pos = [(w.position.latitude, w.position.longitude) for w in wps]
            legs = []
            for w in wps:
                sog = getattr(w.data, "sog", None) if w.data is not None else None
                legs.append(sog.get("value") if isinstance(sog, dict) else getattr(sog, "value", None))
            p0 = ((init.position.latitude, init.position.longitude)
                  if init is not None and init.position is not None else None)
            length, width = (static.length, static.width) if static is not None else (None, None)
        for i, (lat, lon) in enumerate(pos):
            if lat is None or lon is None:
                raise ConfigError(f"{source}: '{where}.waypoints[{i}].position': latitude and longitude required")
        if not pos and p0 is not None and None not in p0:
            pos = [p0]
        elif p0 is not None and None not in p0 and pos and _far(p0, pos[0]):
            pos = [p0, *pos]
            legs = [None, *legs]
        if not pos:
            raise ConfigError(f"{source}: '{where}': no position (neither initial.position nor waypoints)")
        return _Ship(where, pos, legs, init.sog if init is not None else None,
                     init.cog if init is not None else None,
                     static.name if static is not None else None, static.mmsi if static is not None else None,
                     length, width,
                     _encounter_word(raw.get("encounterType", raw.get("encounter_type")), source, where))

    own_raw = data.get("ownShip", data.get("own_ship")) or {}
    own = reduce(ts.own_ship, "ownShip", own_raw if isinstance(own_raw, dict) else {})
    targets = []
    for i, ship in enumerate(ts.target_ships or []):
        raw = raw_targets[i] if i < len(raw_targets) and isinstance(raw_targets[i], dict) else {}
        targets.append(reduce(ship, f"targetShips[{i}]", raw))
    return own, targets


def _far(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """More than ~1 m apart (the initial position is then a waypoint of its own)."""
    return abs(a[0] - b[0]) > 1e-5 or abs(a[1] - b[1]) > 1e-5


def _leg_speeds_kn(ship: _Ship, source: str) -> list[float]:
    """Speed (knots) of each leg i -> i+1 (at least one entry, for the start)."""
    n = len(ship.positions)
    out: list[float] = []
    for i in range(max(n - 1, 1)):
        candidates = [ship.leg_sog[i + 1] if i + 1 < len(ship.leg_sog) else None,
                      ship.leg_sog[i] if i < len(ship.leg_sog) else None,
                      out[-1] if out else None, ship.sog]
        v = next((c for c in candidates if c is not None), None)
        if v is None:
            raise ConfigError(f"{source}: '{ship.where}': no speed (initial.sog or a leg sog) given")
        if not 0.0 <= v < 100.0:
            raise ConfigError(f"{source}: '{ship.where}': speed {v} kn out of range")
        out.append(float(v))
    return out


def _ned(origin: GeoOrigin, ship: _Ship) -> list[tuple[float, float]]:
    out = []
    for lat, lon in ship.positions:
        n, e, _ = origin.to_ned(lat, lon)
        out.append((round(float(n), 2), round(float(e), 2)))
    return out


def _course_deg(ship: _Ship, ned: list[tuple[float, float]], source: str) -> float:
    if ship.cog is not None:
        return float(ship.cog)
    if len(ned) >= 2:
        (n0, e0), (n1, e1) = ned[0], ned[1]
        if math.hypot(n1 - n0, e1 - e0) > 0.0:
            return round(math.degrees(math.atan2(e1 - e0, n1 - n0)) % 360.0, 4)
    raise ConfigError(f"{source}: '{ship.where}': no course (initial.cog or two waypoints) given")


def _dedup(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for p in points:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > 1.0:
            out.append(p)
    return out


def situation_to_mapping(data: dict, *, source: str = "<situation>", duration_s: float | None = None) -> dict:
    """A maritime-schema traffic situation (parsed JSON) -> a scenario mapping (see the module docstring).

    Raises ConfigError naming ``source`` and the field for anything invalid or missing.
    """
    version, ts = _validate(data, source)
    own, targets = _ships(version, ts, data, source)
    origin = GeoOrigin(*own.positions[0])
    own_ned = _dedup(_ned(origin, own))
    own_speeds = [s * KNOT_MPS for s in _leg_speeds_kn(own, source)]
    own_course = _course_deg(own, own_ned, source)
    if len(own_ned) < 2:  # a start and a course only: sail on for an hour
        u = max(own_speeds[0], 0.1)
        c = math.radians(own_course)
        own_ned.append((round(u * 3600.0 * math.cos(c), 2), round(u * 3600.0 * math.sin(c), 2)))
    own_ned[0] = (0.0, 0.0)
    u_own = own_speeds[0]
    if duration_s is None:
        route_m = sum(math.dist(a, b) for a, b in zip(own_ned, own_ned[1:], strict=False))
        duration_s = min(route_m / max(u_own, 0.1), MAX_DURATION_S)
    notes = [f"imported from maritime-schema {version}.x ({source}); NED origin "
             f"{origin.lat_deg:.6f}, {origin.lon_deg:.6f}"]
    if len({round(s, 3) for s in own_speeds}) > 1:
        notes.append(f"own-ship leg speeds {[round(s, 2) for s in own_speeds]} m/s: the first is used")

    traffic = []
    used_mmsi: set[int] = set()
    for i, tg in enumerate(targets):
        ned = _ned(origin, tg)
        speeds = [s * KNOT_MPS for s in _leg_speeds_kn(tg, source)]
        item: dict[str, Any] = {
            "name": tg.name or f"target_{i + 1}",
            "north_m": ned[0][0], "east_m": ned[0][1],
            "course_deg": round(_course_deg(tg, ned, source), 4),
            "speed_mps": round(speeds[0], 4),
        }
        if tg.mmsi is not None:
            mmsi = int(tg.mmsi)
            if mmsi in used_mmsi:  # trafficgen copies one static record to several targets
                fresh = next(m for m in range(257_000_001, 258_000_000) if m not in used_mmsi)
                notes.append(f"{item['name']}: MMSI {mmsi} repeats, given {fresh}")
                mmsi = fresh
            used_mmsi.add(mmsi)
            item.update(mmsi=mmsi, ais_class="A")
        if tg.length is not None:
            item["length_m"] = float(tg.length)
        if tg.width is not None:
            item["width_m"] = float(tg.width)
        route = _dedup(ned)
        if len(route) >= 2:
            item["route"] = [list(p) for p in route[1:]]
            manoeuvres, t = [], 0.0
            for k in range(1, len(route) - 1):
                t += math.dist(route[k - 1], route[k]) / max(speeds[min(k - 1, len(speeds) - 1)], 0.01)
                u_next = speeds[min(k, len(speeds) - 1)]
                if abs(u_next - speeds[min(k - 1, len(speeds) - 1)]) > 1e-6:
                    manoeuvres.append({"time_s": round(t, 1), "speed_mps": round(u_next, 4)})
            if manoeuvres:
                item["manoeuvres"] = manoeuvres
        if tg.encounter is not None:
            item["colregs"] = ENCOUNTER_TO_COLREGS[tg.encounter]
        traffic.append(item)

    title = getattr(ts, "title", None) or Path(source).stem or "situation"
    description = getattr(ts, "description", None) or ""
    return {
        "name": str(title),
        "description": "; ".join([description, *notes] if description else notes),
        "duration_s": round(float(duration_s), 1),
        "own_ship": {
            "north_m": 0.0, "east_m": 0.0, "course_deg": round(own_course, 4), "speed_mps": round(u_own, 4),
            "trajectory": {"waypoints": [list(p) for p in own_ned], "speed_mps": round(max(u_own, 0.1), 4)},
        },
        "traffic": traffic,
    }


def encounter_types(data: dict) -> list[str | None]:
    """The generator's encounter word per target (normalised), None where the file gives none."""
    raw = data.get("targetShips", data.get("target_ships")) or []
    return [_encounter_word(t.get("encounterType", t.get("encounter_type")), "<situation>", f"targetShips[{i}]")
            if isinstance(t, dict) else None for i, t in enumerate(raw)]


def scorer_encounters(data: dict) -> list:
    """The generator's encounter per target as companion.scenario.scoring.Encounter (None where not given),
    for ``score_run(..., encounters=...)``: unlike the scenario's ``colregs`` words it keeps being overtaken."""
    from companion.scenario.scoring import Encounter

    table = {"head-on": Encounter.HEAD_ON, "crossing-give-way": Encounter.GIVE_WAY,
             "crossing-stand-on": Encounter.STAND_ON, "overtaking-give-way": Encounter.OVERTAKING,
             "overtaking-stand-on": Encounter.OVERTAKEN, "norisk": Encounter.NONE}
    return [None if w is None else table[w] for w in encounter_types(data)]


def load_situation(path: str | Path, *, duration_s: float | None = None) -> Scenario:
    """Read a maritime-schema JSON file and build the Scenario (errors name the file and the field)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: invalid JSON: {exc}") from exc
    mapping = situation_to_mapping(data, source=str(path), duration_s=duration_s)
    return scenario_from_mapping(mapping, str(path))


def generate_situations(out_dir: str | Path, encounters: list[list[str]], *, seed: int = 1,
                        lat_lon: tuple[float, float] = (63.44, 10.40), own_speed_kn: float = 19.4,
                        vector_time_min: float = 10.0, settings: str | Path | None = None) -> list[Path]:
    """Generate one situation per entry of ``encounters`` (a list of encounter words per situation) with
    DNV's trafficgen, write them to ``out_dir`` and add each target's ``encounterType``. ``settings``: a
    trafficgen encounter-settings JSON (default: trafficgen's own). Needs the 'campaign' extra; trafficgen
    draws from Python's ``random``, seeded here."""
    import importlib.resources
    import random

    from trafficgen.read_files import convert_keys_to_snake_case
    from trafficgen.ship_traffic_generator import generate_traffic_situations
    from trafficgen.types import Dimensions, ShipStatic, SituationInput
    from trafficgen.write_traffic_situation_to_file import write_traffic_situations_to_json_file

    random.seed(seed)
    out_dir = Path(out_dir)
    own = ShipStatic(id=1, name="own ship", dimensions=Dimensions(length=8.45, width=2.5), sog_max=36.0)
    targets = [ShipStatic(id=2, name="target", mmsi=257_100_001, dimensions=Dimensions(length=30.0, width=8.0),
                          sog_min=3.0, sog_max=20.0)]
    inputs = []
    for k, words in enumerate(encounters):
        raw = {"title": f"trafficgen-{k + 1:02d}-{'-'.join(words)}", "description": ", ".join(words),
               "ownShip": {"initial": {"position": {"lat": lat_lon[0], "lon": lat_lon[1]}, "sog": own_speed_kn,
                                       "cog": 0.0, "heading": 0.0}},
               "encounters": [{"desiredEncounterType": w, "vectorTime": vector_time_min} for w in words]}
        inputs.append(SituationInput(**convert_keys_to_snake_case(raw)))
    if settings is None:
        settings = Path(str(importlib.resources.files("trafficgen") / "settings" / "encounter_settings.json"))
    situations = generate_traffic_situations(inputs, own, targets, Path(settings))
    tmp = out_dir / ".trafficgen"
    write_traffic_situations_to_json_file(situations, tmp)
    paths = []
    for words, written in zip(encounters, sorted(tmp.glob("*.json")), strict=True):
        data = json.loads(written.read_text())
        for tgt in data.get("targetShips", []):
            n = int(str(tgt["static"]["name"]).rsplit("_", 1)[-1])  # trafficgen names them target_ship_<encounter no.>
            tgt["encounterType"] = words[n - 1]
        path = out_dir / f"{data['title']}.json"
        path.write_text(json.dumps(data, indent=2) + "\n")
        written.unlink()
        paths.append(path)
    tmp.rmdir()
    return paths


def main(argv: list[str] | None = None) -> int:
    """``show FILE``: the imported scenario as YAML; ``generate DIR``: the bundled trafficgen examples."""
    import argparse

    import yaml

    p = argparse.ArgumentParser(prog="python -m companion.scenario.maritime_schema")
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("show", help="print the scenario mapping of a maritime-schema file")
    s.add_argument("file")
    g = sub.add_parser("generate", help="generate example situations with trafficgen")
    g.add_argument("out_dir")
    g.add_argument("--seed", type=int, default=2)
    args = p.parse_args(argv)
    try:
        if args.cmd == "show":
            data = json.loads(Path(args.file).read_text(encoding="utf-8"))
            mapping = situation_to_mapping(data, source=args.file)
            scenario_from_mapping(mapping, args.file)  # validate
            print(yaml.safe_dump(mapping, sort_keys=False), end="")
        else:
            for path in generate_situations(args.out_dir, BUNDLED_ENCOUNTERS, seed=args.seed):
                print(path)
    except (ConfigError, json.JSONDecodeError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


#: the encounter sets of config/scenarios/maritime-schema/ (``generate``: seed 2, own ship 19.4 kn = 10 m/s;
#: with seed 1 trafficgen finds no crossing-stand-on target within its five tries)
BUNDLED_ENCOUNTERS = [["head-on"], ["crossing-give-way"], ["crossing-stand-on"], ["overtaking-give-way"],
                      ["overtaking-stand-on", "crossing-give-way", "head-on"]]

__all__ = ["BUNDLED_ENCOUNTERS", "ENCOUNTER_TO_COLREGS", "encounter_types", "generate_situations", "load_situation",
           "scorer_encounters", "situation_to_mapping"]

if __name__ == "__main__":
    sys.exit(main())
