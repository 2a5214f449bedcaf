"""The campaign file: what to generate, which seeds, which stack configurations to compare.

A campaign is the product of its cases (generated or read scenario files), its variations (radar noise,
current), its seeds and its configurations; each (scenario file, configuration, seed) is one run, keyed by a
stable hash of the three (``run_key``) so a store can tell a finished run whatever the executor. See
docs/campaigns.md for the keys.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from companion.config import ConfigError, from_mapping, param, read_yaml
from companion.core import LAYER_SETS
from companion.scenario.format import LAYERS, SENSOR_MODES

GENERATOR_KINDS = ("single", "encounters", "multi", "trafficgen", "folder")


@dataclass(frozen=True)
class Configuration:
    """One stack configuration: the overrides of ``companion scenario run`` (--layer, --layers, --sensors,
    --bcmpc-config)."""

    name: str
    layer: str = param("bcmpc", choices=LAYERS, doc="the short-term layer: BC-MPC or DW")
    layers: str = param("short", choices=LAYER_SETS, doc="short (short-term only) or mid/high/full (hybrid)")
    sensors: str | None = param(None, choices=(None, *SENSOR_MODES), doc="default: the scenario's")
    bcmpc_config: str | None = param(None, doc="a YAML with a bcmpc section (tuning A vs B), relative to "
                                               "the campaign file")

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "layer": self.layer, "layers": self.layers, "sensors": self.sensors,
                "bcmpc_config": self.bcmpc_config}


@dataclass(frozen=True)
class Manoeuvre:
    """A scripted manoeuvre of the (first) target: a course change at a time."""

    time_s: float = param(min=0.0)
    course_change_deg: float = param(0.0, min=-180.0, max=180.0, doc="+ to starboard")
    speed_change_mps: float = param(0.0, min=-20.0, max=20.0)


@dataclass(frozen=True)
class Encounters:
    """Defaults of the generated single-target geometry (Eriksen's short encounters: targets 2-3 km away)."""

    own_speed_mps: float = param(5.0, min=0.5, max=20.0)
    range_m: float = param(2000.0, min=200.0, max=20000.0, doc="initial range (shortened to max_time_to_cpa_s)")
    max_time_to_cpa_s: float = param(240.0, min=5.0, doc="slow encounters start closer")
    after_cpa_s: float = param(60.0, min=0.0, doc="simulated time after the planned CPA")
    target_length_m: float = param(20.0, min=1.0)
    target_width_m: float = param(5.0, min=0.5)
    speed_limits_mps: tuple[float, float] = param((1.0, 12.0), doc="collision-course speeds outside: skipped")
    min_range_m: float = param(0.0, min=0.0, doc="geometries starting closer (a slow closing speed x the "
                                                 "max_time_to_cpa_s cap) are skipped; 0 = none")


@dataclass(frozen=True)
class Generator:
    """One source of cases; which keys apply depends on ``kind`` (docs/campaigns.md)."""

    kind: str = param(choices=GENERATOR_KINDS)
    # single: the full grid; encounters: per COLREGs type, ``count`` draws from its sector
    bearing_deg: tuple[float, ...] = param((), doc="relative bearing of the target at t=0, + starboard")
    course_deg: tuple[float, ...] = param((), doc="target course relative to own course")
    speed_mps: tuple[float, ...] = param((3.0,), doc="target speed where the geometry leaves it free")
    cpa_offset_m: tuple[float, ...] = param((0.0,), doc="signed CPA offset: + target passes on our starboard")
    manoeuvres: tuple[Manoeuvre | None, ...] = param((None,), doc="target manoeuvres swept (null = none)")
    types: tuple[str, ...] = param(("head-on", "crossing-give-way", "crossing-stand-on", "overtaking",
                                    "overtaken"))
    count: int = param(10, min=1, max=100000, doc="encounters: draws per type; multi: scenarios")
    targets: tuple[int, ...] = param((2, 3), doc="multi: number of targets per scenario (drawn)")
    seed: int = param(1, min=0, doc="the generator's own draws (not the run seed)")
    # trafficgen
    situations: tuple[tuple[str, ...], ...] = param((), doc="trafficgen: encounter words per situation")
    own_speed_kn: float = param(10.0, min=1.0, max=40.0)
    vector_time_min: float = param(4.0, min=1.0, max=60.0)
    settings: str | None = param(None, doc="trafficgen encounter settings JSON (default: trafficgen's own)")
    duration_s: float | None = param(None, min=10.0, doc="trafficgen/folder: override the simulated time")
    # folder
    path: str | None = param(None, doc="folder of scenario YAML / maritime-schema JSON, relative to the file")
    glob: str = param("*.yaml")


@dataclass(frozen=True)
class Variations:
    """Swept over every case (each value gives its own scenario file)."""

    radar_noise_m: tuple[float | None, ...] = param((None,), doc="radar position std (m); null: the scenario's")
    current: tuple[tuple[float, float] | None, ...] = param((None,), doc="[speed_mps, direction_deg]")


@dataclass(frozen=True)
class Seeds:
    first: int = param(1, min=0)
    count: int = param(1, min=1, max=100000)


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    configurations: tuple[Configuration, ...]
    generators: tuple[Generator, ...]
    description: str = param("")
    sensors: str = param("radar-raw", choices=SENSOR_MODES, doc="sensors of generated scenarios")
    encounter: Encounters = param(default_factory=Encounters)
    variations: Variations = param(default_factory=Variations)
    seeds: Seeds = param(default_factory=Seeds)
    worst: int = param(10, min=0, doc="worst cases listed in the report")
    source_path: str = param("")

    @property
    def base_dir(self) -> Path:
        return Path(self.source_path).parent if self.source_path else Path(".")

    def seed_list(self) -> list[int]:
        return list(range(self.seeds.first, self.seeds.first + self.seeds.count))


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file (errors name the file and the key)."""
    path = Path(path)
    data = read_yaml(path)
    if "source_path" in data:
        raise ConfigError(f"{path}: 'source_path' is derived, do not set it")
    spec = from_mapping(CampaignSpec, {**data, "source_path": str(path)}, source=str(path))
    names = [c.name for c in spec.configurations]
    if not names:
        raise ConfigError(f"{path}: 'configurations': at least one is needed")
    if len(set(names)) != len(names):
        raise ConfigError(f"{path}: 'configurations': names repeat: {names}")
    if not spec.generators:
        raise ConfigError(f"{path}: 'generators': at least one is needed")
    for i, g in enumerate(spec.generators):
        if g.kind == "folder" and not g.path:
            raise ConfigError(f"{path}: 'generators[{i}].path': a folder generator needs a path")
        if g.kind == "trafficgen" and not g.situations:
            raise ConfigError(f"{path}: 'generators[{i}].situations': trafficgen needs encounter lists")
        if g.kind == "single" and not (g.bearing_deg and g.course_deg):
            raise ConfigError(f"{path}: 'generators[{i}]': single needs bearing_deg and course_deg lists")
    return spec


def run_key(scenario_text: str, config: Configuration, seed: int, bcmpc_text: str = "") -> str:
    """Stable identity of one run: sha256 of the scenario file's content, the configuration (and the content of
    its tuning file) and the seed; the configuration's name is not part of it."""
    ident = {k: v for k, v in config.to_dict().items() if k not in ("name", "bcmpc_config")}
    blob = json.dumps({"scenario": scenario_text, "config": ident, "bcmpc": bcmpc_text, "seed": int(seed)},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]
