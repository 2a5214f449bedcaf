"""The scenario file format (documented in docs/scenarios.md).

A scenario is one YAML mapping with the sections below; every key is typed
and checked, an unknown key or a bad value is an error naming file and key::

    name: head-on                       # short label
    description: Paper F experiment 1   # free text
    duration_s: 500                     # simulated time
    seed: 1                             # physics, sea-state and sensor noise seed (--seed overrides)
    layer: bcmpc                        # bcmpc | dw: the short-term layer (--layer overrides)
    layers: short                       # short | mid | high | full: the layers above it (--layers overrides)
    sea_state: calm                     # calm | slight (SITL boat disturbance)
    current: {speed_mps: 0, direction_deg: 0}
    own_ship:
      north_m: 0                        # start pose and speed
      east_m: 0
      course_deg: 0
      speed_mps: 5
      trajectory:                       # desired trajectory for the short-term layer
        waypoints: [[0, 0], [4000, 0]]  # [north_m, east_m]
        speed_mps: 5
        start_time_s: 0
    chart:                              # static obstacles (BC-MPC occupancy grid, Paper H eq. 5)
      padding_m: 150
      cell_m: 5
      polygons: [[[n, e], [n, e], [n, e]], ...]
      ellipses: [[n, e, semi_major_m, semi_minor_m, axis_deg], ...]   # Paper I eq. 4 obstacles: the mid
                                        # level uses them as ellipses, the BC-MPC and reports as polygons
    traffic:                            # sitl.traffic.VesselSpec entries, plus `colregs`
      - name: OSD1
        colregs: head-on                # head-on | crossing-starboard | crossing-port | overtaking | none
        north_m: 1500
        east_m: 0
        course_deg: 180
        speed_mps: 2.5
        length_m: 12
        manoeuvres: [{time_s: 60, course_deg: 270}]
    sensors:
      mode: truth                       # truth | ais | radar | radar-raw (--sensors overrides)
      ais: {drop_probability: 0.05}     # sitl.ais_emitter.AisEmitterConfig keys (ITU-R M.1371 intervals)
      radar: {...}                      # sitl.radar_emitter.RadarEmitterConfig keys
    paper:                              # the paper's numbers for the results table (optional)
      source: Paper F Table 3, exp. 1.2
      min_distance_m: {OSD1: 100.8}
      compliance: "Yes"
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from companion.config import ConfigError, from_mapping, param, read_yaml
from companion.core import LAYER_SETS
from sitl.ais_emitter import AisEmitterConfig
from sitl.radar_emitter import RadarEmitterConfig
from sitl.traffic import VesselSpec, load_vessels

SITUATIONS = ("head-on", "crossing-starboard", "crossing-port", "overtaking", "none")
LAYERS = ("bcmpc", "dw")
SENSOR_MODES = ("truth", "ais", "radar", "radar-raw")


@dataclass(frozen=True)
class TrajectorySpec:
    waypoints: tuple[tuple[float, float], ...] = param(doc="[north_m, east_m] points of the desired trajectory")
    speed_mps: float = param(5.0, min=0.1, max=30.0)
    start_time_s: float = param(0.0, min=0.0)

    def __post_init__(self):
        if len(self.waypoints) < 2:
            raise ValueError("the desired trajectory needs >= 2 waypoints")
        for i in range(1, len(self.waypoints)):
            if self.waypoints[i] == self.waypoints[i - 1]:
                raise ValueError(f"waypoints[{i}] {list(self.waypoints[i])} repeats waypoints[{i - 1}]: "
                                 "consecutive waypoints must differ")


@dataclass(frozen=True)
class OwnShipSpec:
    trajectory: TrajectorySpec
    north_m: float = param(0.0)
    east_m: float = param(0.0)
    course_deg: float = param(0.0, min=-360.0, max=360.0)
    speed_mps: float = param(5.0, min=0.0, max=30.0)
    length_m: float = param(8.45, min=1.0, doc="Telemetron ASV")


@dataclass(frozen=True)
class ChartSpec:
    polygons: tuple[tuple[tuple[float, float], ...], ...] = param((), doc="static obstacles, [north_m, east_m] vertices")
    padding_m: float = param(150.0, min=0.0, doc="padding radius (Paper H: 150 m, 50 m in scenario 2)")
    cell_m: float = param(5.0, min=0.5, max=100.0)
    geojson: str | None = param(None, doc="a GeoJSON chart (companion/chart.py), relative to the scenario file; "
                                          "its obstacles join the polygons")
    ellipses: tuple[tuple[float, float, float, float, float], ...] = param(
        (), doc="elliptic obstacles [north_m, east_m, semi_major_m, semi_minor_m, axis_deg] (Paper I eq. 4)")

    def elliptic_obstacles(self):
        """The ``ellipses`` as companion.planning.ellipse.EllipticObstacle values."""
        import math

        from companion.planning.ellipse import EllipticObstacle

        return tuple(EllipticObstacle(n, e, a, b, math.radians(d)) for n, e, a, b, d in self.ellipses)


@dataclass(frozen=True)
class CurrentSpec:
    speed_mps: float = param(0.0, min=0.0, max=5.0)
    direction_deg: float = param(0.0, min=-360.0, max=360.0, doc="direction it flows towards")


@dataclass(frozen=True)
class SensorSpec:
    mode: str = param("truth", choices=SENSOR_MODES,
                      doc="truth; ais (the AIS emitter's AIS_VESSEL reports through the tracker, as companion "
                          "run sees them); radar (PDAF + retrodiction); radar-raw (PDAF without retrodiction)")
    ais: AisEmitterConfig = param(default_factory=AisEmitterConfig,
                                  doc="sitl.ais_emitter keys: drop probability, latency (ITU-R M.1371 intervals)")
    radar: RadarEmitterConfig = param(default_factory=RadarEmitterConfig)


@dataclass(frozen=True)
class PaperReference:
    source: str = param("")
    min_distance_m: dict[str, float] = param(default_factory=dict)
    compliance: str = param("")
    note: str = param("")


@dataclass(frozen=True)
class Scenario:
    name: str
    own_ship: OwnShipSpec
    description: str = param("")
    duration_s: float = param(600.0, min=1.0, max=36000.0)
    seed: int = param(1, min=0)
    layer: str = param("bcmpc", choices=("bcmpc", "dw"))
    origin_deg: tuple[float, float] | None = param(None, doc="[lat, lon] of the NED origin (GeoJSON charts, AIS); "
                                                            "default the SITL's home")
    layers: str = param("short", choices=LAYER_SETS, doc="short: the short-term layer on the mission legs; full: "
                                                         "the high-level plan feeds it (--layers overrides)")
    sea_state: str = param("calm", choices=("calm", "slight"))
    current: CurrentSpec = param(default_factory=CurrentSpec)
    chart: ChartSpec = param(default_factory=ChartSpec)
    sensors: SensorSpec = param(default_factory=SensorSpec)
    traffic: tuple[VesselSpec, ...] = param(())
    situations: tuple[str, ...] = param((), doc="COLREGs situation per traffic vessel (from `colregs` keys)")
    paper: PaperReference = param(default_factory=PaperReference)
    source_path: str = param("")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file: our YAML, or a DNV maritime-schema traffic situation (``.json``,
    e.g. the output of DNV's trafficgen), imported by companion.scenario.maritime_schema."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        from companion.scenario.maritime_schema import load_situation

        return load_situation(path)
    data = read_yaml(path)
    return scenario_from_mapping(data, str(path))


def scenario_from_mapping(data: dict, source: str = "<scenario>") -> Scenario:
    data = dict(data)
    items = data.pop("traffic", []) or []
    if not isinstance(items, list):
        raise ConfigError(f"{source}: 'traffic' must be a list")
    situations = []
    cleaned = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise ConfigError(f"{source}: 'traffic[{i}]' must be a mapping")
        item = dict(item)
        sit = item.pop("colregs", "none")
        if sit not in SITUATIONS:
            raise ConfigError(f"{source}: 'traffic[{i}].colregs': {sit!r} is not one of {list(SITUATIONS)}")
        situations.append(sit)
        item.setdefault("ais_class", "none")
        if item["ais_class"] != "none" and "mmsi" not in item:
            item["mmsi"] = 257_000_000 + i + 1
        cleaned.append(item)
    try:
        vessels = load_vessels(cleaned, source=source)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    for key in ("situations", "source_path"):
        if key in data:
            raise ConfigError(f"{source}: '{key}' is derived, do not set it")
    sc = from_mapping(Scenario, data, source=source)
    chart = sc.chart
    if chart.ellipses:  # the BC-MPC grid and the reports see the ellipses as polygons
        chart = dataclasses.replace(chart, polygons=chart.polygons + tuple(_ellipse_polygon(*e) for e in chart.ellipses))
    return Scenario(**{**{f: getattr(sc, f) for f in sc.__dataclass_fields__}, "chart": chart,
                       "traffic": vessels, "situations": tuple(situations), "source_path": source})


def _ellipse_polygon(n: float, e: float, a: float, b: float, axis_deg: float, points: int = 48):
    import math

    c, s = math.cos(math.radians(axis_deg)), math.sin(math.radians(axis_deg))
    out = []
    for i in range(points):
        th = 2 * math.pi * i / points
        x, y = a * math.cos(th), b * math.sin(th)
        out.append((n + c * x - s * y, e + s * x + c * y))
    return tuple(out)


def with_overrides(sc: Scenario, *, seed: int | None = None, layer: str | None = None,
                   sensors: str | None = None, layers: str | None = None) -> Scenario:
    """The scenario with command-line overrides applied."""
    from dataclasses import replace

    if layer is not None and layer not in LAYERS:
        raise ConfigError(f"--layer: {layer!r} is not one of {list(LAYERS)}")
    if sensors is not None and sensors not in SENSOR_MODES:
        raise ConfigError(f"--sensors: {sensors!r} is not one of {list(SENSOR_MODES)}")
    out = sc
    if seed is not None:
        out = replace(out, seed=seed)
    if layer is not None:
        out = replace(out, layer=layer)
    if layers is not None:
        if layers not in LAYER_SETS:
            raise ConfigError(f"--layers: {layers!r} is not one of {list(LAYER_SETS)}")
        out = replace(out, layers=layers)
    if sensors is not None:
        out = replace(out, sensors=replace(out.sensors, mode=sensors))
    return out


__all__ = ["Scenario", "load_scenario", "scenario_from_mapping", "with_overrides", "SITUATIONS", "SENSOR_MODES",
           "LAYERS"]
