"""``companion check-config [FILE]``: validate the effective configuration, print it with each value's source.

The effective configuration is the shipped defaults with the user configuration (FILE, else
``$COMPANION_CONFIG``, else ``/etc/companion/``) and ``--vessel`` merged in (companion/config.py).
Every known section is loaded into its typed dataclass (types, ranges, choices, cross-field rules),
the files it refers to are opened (the vessel model, the sensor inputs), and the autopilot URL or
serial device is checked. All problems are listed, not only the first; the exit status is 0 when there
is none, 2 otherwise. The service runs it as ExecStartPre, so a broken config stops the start with the
reason in the journal instead of a companion that never engages.
"""

from __future__ import annotations

import importlib
import os
import stat
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from companion.config import (
    CONFIG_DIR,
    ConfigError,
    Sources,
    active_layers,
    default_sections,
    layered,
    load,
    read_yaml,
    to_mapping,
)

#: (default file stem, section or None for the whole file, "module:Class") of every typed section.
SCHEMAS: tuple[tuple[str, str | None, str], ...] = (
    ("companion", "link", "companion.link.settings:LinkConfig"),
    ("companion", "follower", "companion.link.settings:FollowerConfig"),
    ("companion", "autonomy", "companion.autonomy:AutonomyConfig"),
    ("companion", "logs", "companion.logs:LogsConfig"),
    ("control", "control", "companion.control.config:ControlConfig"),
    ("bcmpc", "short_term", "companion.planning.short_term:ShortTermConfig"),
    ("bcmpc", "bcmpc", "companion.planning.bcmpc:BcmpcConfig"),
    ("dynamic_window", "dynamic_window", "companion.planning.dynamic_window:DwConfig"),
    ("colregs", "colregs", "companion.colregs.config:ColregsConfig"),
    ("colregs", "stand_on", "companion.planning.stand_on:StandOnConfig"),
    ("tracking", "tracking", "companion.tracking.config:TrackingConfig"),
    ("sensors", "inputs", "companion.sensors.readers:SensorInputConfig"),
    ("sensors", "radar_sim", "sitl.radar_emitter:RadarEmitterConfig"),
    ("sensors", "ais_sim", "sitl.ais_emitter:AisEmitterConfig"),
    ("sitl", "sitl", "sitl.config:SitlConfig"),
    ("sitl_boat", "boat", "sitl.boat:BoatConfig"),
    ("identification", None, "companion.identification.pipeline:IdentificationConfig"),
)

URL_SCHEMES = ("tcp", "tcpin", "udp", "udpin", "udpout", "udpbcast")


@dataclass(frozen=True)
class Entry:
    """One effective value and where it came from."""

    key: str
    value: Any
    source: str


@dataclass(frozen=True)
class Report:
    entries: tuple[Entry, ...]
    errors: tuple[str, ...]
    notes: tuple[str, ...]


def check_connect(url: str, baud: int | None = None) -> str | None:
    """Why the pymavlink ``url`` cannot work, or None: ``scheme:host:port`` with a port in 1..65535 for
    the network forms, an existing character device (readable and writable) for a serial port."""
    if not url or not url.strip():
        return "empty URL"
    scheme, sep, rest = url.partition(":")
    if sep and scheme in URL_SCHEMES:
        host, sep2, port = rest.rpartition(":")
        if not sep2 or not host:
            return f"{url!r}: expected {scheme}:HOST:PORT"
        if not port.isdigit() or not 1 <= int(port) <= 65535:
            return f"{url!r}: port {port!r} is not a number in 1..65535"
        return None
    if sep and not url.startswith(("/", ".")) and scheme.isalpha() and len(scheme) > 1:
        return f"{url!r}: unknown scheme {scheme!r} (one of {', '.join(URL_SCHEMES)}, or a serial device path)"
    device = Path(url.split(",")[0])
    if not device.exists():
        return f"{url!r}: serial device does not exist"
    if not stat.S_ISCHR(device.stat().st_mode):
        return f"{url!r}: not a character device"
    if not os.access(device, os.R_OK | os.W_OK):
        return f"{url!r}: no read/write permission for this user (group dialout?)"
    return None


def _class(spec: str):
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


def _flatten(value: Any, key: str, out: dict[str, Any]) -> None:
    if isinstance(value, dict) and value:
        for k, v in value.items():
            _flatten(v, f"{key}.{k}" if key else str(k), out)
    else:
        out[key] = value


def _source(key: str, sources: Sources, default_keys: set[str], cls_name: str) -> str:
    src = sources.for_key(key)
    if src != str(sources):
        return src
    k = key
    while k:
        if k in default_keys:
            return f"default {Path(sources).name}"
        k = k.rpartition(".")[0]
    return f"built-in default ({cls_name})"


def check(connect: str | None = None) -> Report:
    """Validate everything under the active layers (companion.config.activate) and explain the values."""
    entries: list[Entry] = []
    errors: list[str] = []
    notes: list[str] = []
    loaded: dict[tuple[str, str | None], Any] = {}
    known = default_sections()
    covered = set()
    for stem, section, spec in SCHEMAS:
        path = CONFIG_DIR / f"{stem}.yaml"
        if not path.is_file():
            continue
        covered.update((stem, s) for s in (known.get(stem, ()) if section is None else (section,)))
        try:
            cls = _class(spec)
            obj = load(path, cls, section=section)
        except ConfigError as exc:
            errors.append(str(exc))
            continue
        except ImportError as exc:
            notes.append(f"{stem}.yaml {section}: not checked ({exc})")
            continue
        loaded[(stem, section)] = obj
        data, sources = layered(path, section)
        default_keys: dict[str, Any] = {}
        _flatten(read_yaml(path) if section is None else {section: read_yaml(path).get(section, {})}, "",
                 default_keys)
        keys = set(default_keys)
        for k in list(keys):  # every prefix of a default key is in the default file too
            while "." in k:
                k = k.rpartition(".")[0]
                keys.add(k)
        values: dict[str, Any] = {}
        _flatten(to_mapping(obj), section or "", values)
        for key, value in values.items():
            entries.append(Entry(key if section else f"{stem}.{key}", value,
                                 _source(key, sources, keys, cls.__name__)))
    for stem, secs in known.items():
        for sec in secs:
            if (stem, sec) not in covered:
                notes.append(f"{stem}.yaml '{sec}': read by its layer, no schema registered in check-config "
                             "(YAML syntax and section names checked only)")
    for layer in active_layers():
        for (stem, sec) in layer.sections:
            if (stem, sec) not in covered:
                notes.append(f"{layer.source}: '{sec}' ({stem}.yaml) is not validated here")
    errors.extend(_referenced_files(loaded))
    link = loaded.get(("companion", "link"))
    url = connect or (link.connect if link is not None else None)
    if url is not None:
        problem = check_connect(url, getattr(link, "baud", None))
        if problem:
            errors.append(f"link.connect: {problem}")
    return Report(tuple(entries), tuple(errors), tuple(notes))


def _referenced_files(loaded: dict) -> list[str]:
    errors = []
    control = loaded.get(("control", "control"))
    if control is not None:
        from companion.model.vessel_model import load_vessel_model

        try:
            load_vessel_model(control.vessel_path())
        except ConfigError as exc:
            errors.append(f"control.vessel_file: {exc}")
        except (ValueError, KeyError, TypeError) as exc:
            errors.append(f"control.vessel_file: {control.vessel_path()}: not a vessel model: {exc}")
    autonomy = loaded.get(("companion", "autonomy"))
    if autonomy is not None and autonomy.sensor_inputs:
        from companion.sensors.readers import SensorInputConfig

        try:
            load(CONFIG_DIR / autonomy.sensors_file, SensorInputConfig, section="inputs")
        except ConfigError as exc:
            errors.append(f"autonomy.sensors_file: {exc}")
    if autonomy is not None and autonomy.log_path:
        folder = Path(autonomy.log_path).parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            errors.append(f"autonomy.log_path: folder {folder} does not exist or is not writable")
    return errors


def add_arguments(parser) -> None:
    parser.add_argument("file", nargs="?", default=None,
                        help="user config file or folder (default: $COMPANION_CONFIG, else /etc/companion/)")
    parser.add_argument("--vessel", help="vessel model YAML (as companion run --vessel)")
    parser.add_argument("--connect", help="also check this autopilot URL (as companion run --connect)")
    parser.add_argument("--tlog", help="as companion run --tlog: check that its folder is writable")
    parser.add_argument("-q", "--quiet", action="store_true", help="print only problems (for ExecStartPre)")


def main(args) -> int:
    from companion.run_cli import activate_config

    args.config = args.file
    try:
        activate_config(args)
    except ConfigError as exc:
        print(f"companion check-config: {exc}", file=sys.stderr)
        return 2
    report = check(args.connect)
    errors = list(report.errors)
    if args.tlog:
        folder = Path(args.tlog).parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            errors.append(f"--tlog: folder {folder} does not exist or is not writable")
    if not args.quiet:
        layers = active_layers()
        print(f"# shipped defaults: {CONFIG_DIR}")
        print("# user config: " + (", ".join(layer.source for layer in layers) if layers else "none"))
        width = max((len(e.key) for e in report.entries), default=0)
        for e in report.entries:
            print(f"{e.key:<{width}} = {e.value!r:<24} # {e.source}")
        for n in report.notes:
            print(f"# note: {n}")
    for err in errors:
        print(f"companion check-config: error: {err}", file=sys.stderr)
    if errors:
        print(f"companion check-config: {len(errors)} problem(s)", file=sys.stderr)
        return 2
    if not args.quiet:
        print("# configuration OK")
    return 0
