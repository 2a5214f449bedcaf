"""Campaign cases: single-target encounters swept over relative bearing and course, draws per COLREGs type,
multi-target combinations, DNV trafficgen situations and folders of scenario files.

The geometry is pure (:func:`encounter_geometry`); :func:`generate_cases` turns a campaign into scenario
mappings, each later written as a real scenario file. Own ship starts at the origin sailing north.

The single-target construction is the constant-bearing collision course: a target at relative bearing beta
whose course is alpha relative to own course closes on a non-manoeuvring own ship (speed U_o) at constant
bearing iff its speed is U_t = U_o sin(beta) / sin(beta - alpha) (the relative velocity points along the line
of sight); for collinear geometries (beta, alpha in {0, 180} deg) any speed works and the swept speed is used.
A CPA offset d moves the target's start by d across the relative track, so the straight-line CPA
(Paper I eqs. 9-10) is d at the planned time.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from companion.campaign.spec import CampaignSpec, Encounters, Generator, Manoeuvre
from companion.colregs import Duty, Situation, classify_encounter
from companion.config import ConfigError, read_yaml
from companion.state import Track, VesselState

#: the COLREGs encounter types a case is labelled with (own ship's role)
ENCOUNTER_TYPES = ("head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken", "safe")

#: encounter type -> the scenario's ``colregs`` word (the format has no word for being overtaken)
COLREGS_WORD = {"head-on": "head-on", "crossing-give-way": "crossing-starboard", "crossing-stand-on": "crossing-port",
                "overtaking": "overtaking", "overtaken": "none", "safe": "none"}

#: ``encounters`` draws: (bearing range, relative course range, speed range used when collinear) in deg, m/s
SECTORS: dict[str, tuple[tuple[float, float], tuple[float, float], tuple[float, float]]] = {
    "head-on": ((-5.0, 5.0), (175.0, 185.0), (2.0, 6.0)),
    "crossing-give-way": ((15.0, 100.0), (200.0, 290.0), (2.0, 6.0)),
    "crossing-stand-on": ((-100.0, -15.0), (70.0, 160.0), (2.0, 6.0)),
    "overtaking": ((-8.0, 8.0), (-10.0, 10.0), (1.0, 2.5)),
    "overtaken": ((172.0, 188.0), (-10.0, 10.0), (8.0, 11.0)),
}


@dataclass(frozen=True)
class TargetGeometry:
    """One target at t=0 (own ship at the origin, course 0, speed U_o) and what it was built from."""

    north_m: float
    east_m: float
    course_deg: float  # absolute = relative to own course
    speed_mps: float
    bearing_deg: float  # the swept (nominal) relative bearing
    initial_bearing_deg: float  # the actual one (differs when the CPA offset is not 0)
    relative_course_deg: float
    cpa_offset_m: float
    time_to_cpa_s: float
    encounter: str  # ENCOUNTER_TYPES by companion.colregs.classify_encounter at t=0


def collision_course_speed(bearing_deg: float, course_deg: float, own_speed_mps: float,
                           free_speed_mps: float) -> float | None:
    """Target speed for a constant-bearing approach, U_t = U_o sin(beta)/sin(beta - alpha); None if there is
    none (opening, or collinear geometry where the free speed does not close)."""
    b, a = math.radians(bearing_deg), math.radians(course_deg)
    den = math.sin(b - a)
    if abs(den) > 1e-9:
        u = own_speed_mps * math.sin(b) / den
    elif abs(math.sin(b)) < 1e-9:
        u = free_speed_mps
    else:
        return None
    if u <= 0.0:
        return None
    p = np.array([math.cos(b), math.sin(b)])
    v_rel = u * np.array([math.cos(a), math.sin(a)]) - np.array([own_speed_mps, 0.0])
    return u if float(p @ v_rel) < -1e-6 else None


def label(own_speed_mps: float, north_m: float, east_m: float, course_deg: float, speed_mps: float) -> str:
    """The encounter type of a target at t=0 by companion.colregs.classify_encounter (Rules 13-15)."""
    own = VesselState(0.0, 0.0, 0.0, own_speed_mps, 0.0, 0.0, 0.0)
    c = math.radians(course_deg)
    enc = classify_encounter(own, Track(1, 0.0, north_m, east_m, speed_mps * math.cos(c), speed_mps * math.sin(c)))
    return encounter_word(enc.situation, enc.duty, enc.overtaking)


def encounter_word(situation: Situation, duty: Duty, overtaking: bool | None) -> str:
    if situation is Situation.HO:
        return "head-on"
    if situation is Situation.OT:
        return "overtaking" if overtaking else "overtaken"
    if situation is Situation.GW:
        return "crossing-give-way"
    if situation is Situation.SO:
        return "crossing-stand-on"
    return "safe"


def encounter_geometry(bearing_deg: float, course_deg: float, *, free_speed_mps: float, cpa_offset_m: float,
                       enc: Encounters) -> TargetGeometry | None:
    """The target for one swept point, or None when no collision course within ``enc.speed_limits_mps``."""
    u_o = enc.own_speed_mps
    u = collision_course_speed(bearing_deg, course_deg, u_o, free_speed_mps)
    if u is None or not enc.speed_limits_mps[0] <= u <= enc.speed_limits_mps[1]:
        return None
    a = math.radians(course_deg)
    v_rel = np.array([u * math.cos(a) - u_o, u * math.sin(a)])
    speed_rel = float(np.hypot(*v_rel))
    n = np.array([-v_rel[1], v_rel[0]]) / speed_rel  # across the relative track ...
    if n[1] < -1e-9 or (abs(n[1]) <= 1e-9 and n[0] < 0):
        n = -n  # ... towards our starboard side (or ahead when the relative motion is athwartships)
    d = float(cpa_offset_m)
    if abs(d) >= enc.range_m:
        return None
    t_cpa = min(math.sqrt(enc.range_m ** 2 - d ** 2) / speed_rel, enc.max_time_to_cpa_s)
    p0 = d * n - v_rel * t_cpa
    if float(np.hypot(*p0)) < enc.min_range_m:
        return None  # a slow closing speed under the t_CPA cap starts it in contact (overtaken-g1-0029: 18.6 m)
    north, east = float(p0[0]) + 0.0, float(p0[1]) + 0.0  # no -0.0 in the files
    return TargetGeometry(north, east, course_deg % 360.0, u, bearing_deg,
                          math.degrees(math.atan2(east, north)), course_deg, d, t_cpa,
                          label(u_o, north, east, course_deg, u))


@dataclass
class Case:
    """One scenario of the campaign (before the variations): its mapping and what it was generated from."""

    case_id: str
    mapping: dict[str, Any]
    params: dict[str, Any] = field(default_factory=dict)


def _target_item(name: str, g: TargetGeometry, enc: Encounters, manoeuvre: Manoeuvre | None) -> dict[str, Any]:
    item: dict[str, Any] = {"name": name, "colregs": COLREGS_WORD[g.encounter], "north_m": round(g.north_m, 3),
                            "east_m": round(g.east_m, 3), "course_deg": round(g.course_deg, 4),
                            "speed_mps": round(g.speed_mps, 4), "length_m": enc.target_length_m,
                            "width_m": enc.target_width_m}
    if manoeuvre is not None:
        m: dict[str, Any] = {"time_s": manoeuvre.time_s}
        if manoeuvre.course_change_deg:
            m["course_deg"] = round((g.course_deg + manoeuvre.course_change_deg) % 360.0, 4)
        if manoeuvre.speed_change_mps:
            m["speed_mps"] = round(max(g.speed_mps + manoeuvre.speed_change_mps, 0.0), 4)
        item["manoeuvres"] = [m]
    return item


def _mapping(case_id: str, description: str, targets: list[dict[str, Any]], t_cpa_s: float,
             spec: CampaignSpec) -> dict[str, Any]:
    enc = spec.encounter
    duration = round(t_cpa_s + enc.after_cpa_s, 1)
    u = enc.own_speed_mps
    return {
        "name": case_id, "description": description, "duration_s": duration, "seed": 1,
        "own_ship": {"north_m": 0.0, "east_m": 0.0, "course_deg": 0.0, "speed_mps": u,
                     "trajectory": {"waypoints": [[0.0, 0.0], [round(u * (duration + 300.0), 1), 0.0]],
                                    "speed_mps": u}},
        "traffic": targets,
        "sensors": {"mode": spec.sensors},
    }


def _geometry_params(g: TargetGeometry) -> dict[str, Any]:
    return {"encounter": g.encounter, "bearing_deg": g.bearing_deg, "initial_bearing_deg": round(g.initial_bearing_deg, 3),
            "relative_course_deg": g.relative_course_deg, "target_speed_mps": round(g.speed_mps, 4),
            "cpa_offset_m": g.cpa_offset_m, "time_to_cpa_s": round(g.time_to_cpa_s, 2)}


def single_cases(gen: Generator, spec: CampaignSpec, index: int) -> tuple[list[Case], int]:
    """The full grid bearing x course x speed x offset x manoeuvre; returns (cases, skipped infeasible)."""
    cases, skipped = [], 0
    for b, c, u, d, m in itertools.product(gen.bearing_deg, gen.course_deg, gen.speed_mps, gen.cpa_offset_m,
                                           gen.manoeuvres):
        g = encounter_geometry(b, c, free_speed_mps=u, cpa_offset_m=d, enc=spec.encounter)
        if g is None:
            skipped += 1
            continue
        tag = f"g{index}-b{b:+04.0f}-c{c % 360:03.0f}-u{u:g}-d{d:+g}" + (
            f"-m{m.time_s:g}s{m.course_change_deg:+g}" if m else "")
        cid = f"{g.encounter}-{tag}"
        cases.append(Case(cid, _mapping(cid, f"single target {g.encounter}", [_target_item("T1", g, spec.encounter, m)],
                                        g.time_to_cpa_s, spec),
                          {"generator": f"{index}:single", "targets": 1, **_geometry_params(g),
                           "manoeuvre": None if m is None else [m.time_s, m.course_change_deg, m.speed_change_mps]}))
    return cases, skipped


def draw_target(kind: str, rng: np.random.Generator, gen: Generator, enc: Encounters,
                max_tries: int = 200) -> TargetGeometry:
    """A random target of COLREGs type ``kind`` from its sector whose label (classify_encounter) is ``kind``."""
    if kind not in SECTORS:
        raise ConfigError(f"encounter type {kind!r} is not one of {list(SECTORS)}")
    (b0, b1), (c0, c1), (u0, u1) = SECTORS[kind]
    for _ in range(max_tries):
        collinear = kind in ("overtaking", "overtaken", "head-on") and rng.random() < 0.3
        b = 0.0 if collinear and kind != "overtaken" else 180.0 if collinear else float(rng.uniform(b0, b1))
        c = (180.0 if kind == "head-on" else 0.0) if collinear else float(rng.uniform(c0, c1))
        g = encounter_geometry(round(b, 2), round(c, 2), free_speed_mps=round(float(rng.uniform(u0, u1)), 2),
                               cpa_offset_m=float(rng.choice(np.asarray(gen.cpa_offset_m, dtype=float))), enc=enc)
        if g is not None and g.encounter == kind:
            return g
    raise ConfigError(f"no {kind} geometry found in {max_tries} draws within speeds {enc.speed_limits_mps}")


def encounter_cases(gen: Generator, spec: CampaignSpec, index: int) -> list[Case]:
    rng = np.random.default_rng(gen.seed)
    cases = []
    for kind in gen.types:
        for k in range(gen.count):
            g = draw_target(kind, rng, gen, spec.encounter)
            m = gen.manoeuvres[int(rng.integers(len(gen.manoeuvres)))]
            cid = f"{kind}-g{index}-{k + 1:04d}"
            cases.append(Case(cid, _mapping(cid, f"single target {kind} (draw {k + 1})",
                                            [_target_item("T1", g, spec.encounter, m)], g.time_to_cpa_s, spec),
                              {"generator": f"{index}:encounters", "targets": 1, **_geometry_params(g),
                               "manoeuvre": None if m is None else [m.time_s, m.course_change_deg,
                                                                    m.speed_change_mps]}))
    return cases


def multi_cases(gen: Generator, spec: CampaignSpec, index: int) -> list[Case]:
    """``count`` scenarios of 2-3 targets of drawn types, each on a collision course meeting us within the
    last 30 % of the time window (so they interact)."""
    rng = np.random.default_rng(gen.seed)
    enc = spec.encounter
    cases = []
    for k in range(gen.count):
        n_t = int(rng.choice(np.asarray(gen.targets)))
        kinds = [str(gen.types[int(rng.integers(len(gen.types)))]) for _ in range(n_t)]
        targets, geos = [], []
        for j, kind in enumerate(kinds):
            scale = float(rng.uniform(0.7, 1.0))
            e_j = Encounters(enc.own_speed_mps, enc.range_m * scale, enc.max_time_to_cpa_s * scale, enc.after_cpa_s,
                             enc.target_length_m, enc.target_width_m, enc.speed_limits_mps, enc.min_range_m)
            g = draw_target(kind, rng, gen, e_j)
            geos.append(g)
            targets.append(_target_item(f"T{j + 1}", g, enc, None))
        cid = f"multi{n_t}-g{index}-{k + 1:04d}-{'-'.join(g.encounter for g in geos)}"
        t_end = max(g.time_to_cpa_s for g in geos)
        cases.append(Case(cid, _mapping(cid, f"{n_t} targets: {', '.join(kinds)}", targets, t_end, spec),
                          {"generator": f"{index}:multi", "targets": n_t, "encounter": "multi",
                           "encounters": [g.encounter for g in geos]}))
    return cases


def _file_mapping(path: Path, duration_s: float | None) -> dict[str, Any]:
    """A scenario YAML or a maritime-schema JSON file as a scenario mapping (a chart's GeoJSON made absolute)."""
    if path.suffix.lower() == ".json":
        import json

        from companion.scenario.maritime_schema import situation_to_mapping

        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: cannot read: {exc}") from exc
        # the file name only: the scenario text (and so the run key) must not depend on where the store is
        return situation_to_mapping(data, source=path.name, duration_s=duration_s)
    m = dict(read_yaml(path))
    chart = m.get("chart")
    if isinstance(chart, dict) and chart.get("geojson") and not Path(chart["geojson"]).is_absolute():
        m["chart"] = {**chart, "geojson": str((path.parent / chart["geojson"]).resolve())}
    if duration_s is not None:
        m["duration_s"] = duration_s
    return m


def folder_cases(gen: Generator, spec: CampaignSpec, index: int, folder: Path | None = None,
                 sensors: str | None = None) -> list[Case]:
    folder = folder or (spec.base_dir / str(gen.path))
    if not folder.is_dir():
        raise ConfigError(f"{spec.source_path}: generators[{index}].path: {folder} is not a folder")
    files = sorted(folder.glob(gen.glob))
    if not files:
        raise ConfigError(f"{spec.source_path}: generators[{index}]: no {gen.glob} in {folder}")
    cases = []
    for f in files:
        m = _file_mapping(f, gen.duration_s)
        if sensors is not None:
            m["sensors"] = {**(m.get("sensors") or {}), "mode": sensors}
        cid = f"{f.stem}-g{index}"
        m["name"] = cid
        cases.append(Case(cid, m, {"generator": f"{index}:{gen.kind}", "source": str(f),
                                   "targets": len(m.get("traffic") or []), "encounter": "file"}))
    return cases


def trafficgen_cases(gen: Generator, spec: CampaignSpec, index: int, work_dir: Path) -> list[Case]:
    """DNV trafficgen with its encounter settings (its own by default) -> maritime-schema files in
    ``work_dir`` -> cases (needs the 'campaign' extra)."""
    from companion.scenario.maritime_schema import generate_situations

    out = work_dir / f"trafficgen-g{index}"
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.json"):
        old.unlink()
    settings = spec.base_dir / gen.settings if gen.settings else None
    generate_situations(out, [list(s) for s in gen.situations], seed=gen.seed, own_speed_kn=gen.own_speed_kn,
                        vector_time_min=gen.vector_time_min, settings=settings)
    dur = gen.duration_s or gen.vector_time_min * 60.0 + spec.encounter.after_cpa_s
    g2 = Generator(kind="trafficgen", path=str(out), glob="*.json", duration_s=dur)
    return folder_cases(g2, spec, index, folder=out, sensors=spec.sensors)


def generate_cases(spec: CampaignSpec, work_dir: Path) -> tuple[list[Case], dict[str, int]]:
    """All cases of the campaign (before variations) and the count of skipped (infeasible) grid points."""
    cases: list[Case] = []
    skipped: dict[str, int] = {}
    for i, gen in enumerate(spec.generators):
        if gen.kind == "single":
            cs, s = single_cases(gen, spec, i)
            skipped[f"{i}:single"] = s
        elif gen.kind == "encounters":
            cs = encounter_cases(gen, spec, i)
        elif gen.kind == "multi":
            cs = multi_cases(gen, spec, i)
        elif gen.kind == "trafficgen":
            cs = trafficgen_cases(gen, spec, i, work_dir)
        else:
            cs = folder_cases(gen, spec, i)
        cases += cs
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        dup = next(x for x in ids if ids.count(x) > 1)
        raise ConfigError(f"{spec.source_path}: case {dup!r} is generated twice (repeated sweep values?)")
    return cases, skipped


def apply_variation(case: Case, radar_noise_m: float | None, current: tuple[float, float] | None) -> Case:
    """The case with one variation (radar position noise, ocean current) written into its scenario."""
    if radar_noise_m is None and current is None:
        return case
    m = dict(case.mapping)
    suffix = ""
    params = dict(case.params)
    if radar_noise_m is not None:
        sensors = dict(m.get("sensors") or {})
        sensors["radar"] = {**(sensors.get("radar") or {}), "position_std_m": float(radar_noise_m),
                            "range_std_m": float(radar_noise_m)}
        m["sensors"] = sensors
        suffix += f"-rn{radar_noise_m:g}"
        params["radar_noise_m"] = float(radar_noise_m)
    if current is not None:
        m["current"] = {"speed_mps": float(current[0]), "direction_deg": float(current[1])}
        suffix += f"-cur{current[0]:g}@{current[1]:g}"
        params["current"] = [float(current[0]), float(current[1])]
    cid = case.case_id + suffix
    m["name"] = cid
    return Case(cid, m, params)


__all__ = ["COLREGS_WORD", "Case", "ENCOUNTER_TYPES", "SECTORS", "TargetGeometry", "apply_variation",
           "collision_course_speed", "draw_target", "encounter_geometry", "generate_cases", "label"]
