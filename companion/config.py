"""YAML configuration loaded into typed, validated dataclasses.

Shared by the companion and the simulator. Every config section is a
(frozen) dataclass; fields are declared with :func:`param` to carry a range,
a unit and a one-line doc. :func:`load` reads a YAML file (optionally one
top-level section of it) and builds the dataclass, and any problem -- an
unknown key, a missing required value, a wrong type, a value out of range --
raises :class:`ConfigError` naming the file and the dotted key path, with a
"did you mean" hint for typos.

Example::

    @dataclass(frozen=True)
    class RadarConfig:
        scan_period_s: float = param(2.4, min=0.1, max=60.0, doc="antenna period")
        range_sigma_m: float = param(6.86, min=0.0)

    cfg = load("config/sensors.yaml", RadarConfig, section="radar")

Layers. The shipped defaults live in :data:`CONFIG_DIR` (the source tree's
``config/``; in an installed wheel the package data ``companion._defaults``).
A *user configuration* -- one YAML file, or a folder of them -- overrides any
section of any default file; it is found by :func:`find_user_config`
(``--config``, else ``$COMPANION_CONFIG``, else ``/etc/companion/``) and made
active with :func:`activate`. While active, :func:`load` of a shipped default
file merges the user's values into it, and an error in a user value names the
user's file. A user file's top-level keys are section names (``link``,
``control``, ``bcmpc``, ...; a name that is in two files is written
``<file stem>: {<section>: ...}``, e.g. ``identification: {sitl: ...}``).
Mappings merge key by key, everything else (lists, scalars) is replaced.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.resources
import math
import os
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


def _defaults_dir() -> Path:
    """The shipped defaults: ``config/`` next to the package in a source checkout (editable install),
    else the package data ``companion/_defaults`` of an installed wheel (setup.py maps config/ there)."""
    source_tree = Path(__file__).resolve().parent.parent / "config"
    if (source_tree / "companion.yaml").is_file():
        return source_tree
    return Path(str(importlib.resources.files("companion") / "_defaults"))


#: Folder of the default configuration files shipped with the project.
CONFIG_DIR = _defaults_dir()
#: Environment variable naming the user configuration (a file or a folder; empty = none).
USER_CONFIG_ENV = "COMPANION_CONFIG"
#: The system-wide user configuration folder (the service's).
SYSTEM_CONFIG_DIR = Path("/etc/companion")


class ConfigError(ValueError):
    """A configuration value is wrong; the message names file and key."""


def param(
    default: Any = dataclasses.MISSING,
    *,
    min: float | None = None,  # noqa: A002 - reads naturally at call sites
    max: float | None = None,  # noqa: A002
    choices: tuple[Any, ...] | None = None,
    doc: str = "",
    default_factory: Any = dataclasses.MISSING,
) -> Any:
    """A dataclass field with validation metadata (range, choices, doc)."""
    meta = {"min": min, "max": max, "choices": choices, "doc": doc}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    if isinstance(default, list | dict | set):
        value = default
        return dataclasses.field(default_factory=lambda: type(value)(value), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class _UniqueKeyLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """yaml.SafeLoader (libyaml's parser when PyYAML has it: the same documents, several times faster, and
    every scenario run reads the configuration) that refuses a key given twice in one mapping (PyYAML
    silently keeps the last)."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, Any] = {}
        for key_node, _value in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                continue  # the base class reports unhashable keys
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{key}' (first at line {seen[key].start_mark.line + 1})",
                    key_node.start_mark)
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping. Unreadable, not text, invalid YAML, a duplicate key, an empty file or a
    non-mapping top level is a ConfigError naming the file (an empty file is an error, not the defaults:
    a config that says nothing is more likely a mistake than a wish)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read config file: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start})") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text (UTF-8) file: byte 0x{raw[exc.start]:02x} at offset "
                          f"{exc.start}") from None
    if "\x00" in text:
        raise ConfigError(f"{path}: not a text file: NUL byte at offset {text.index(chr(0))}")
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML: {exc}") from None
    if data is None:
        raise ConfigError(f"{path}: empty config file (no section in it); give at least one section or "
                          f"do not pass the file")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def load(path: str | Path, cls: type[T], section: str | None = None, *, required: bool = False) -> T:
    """Load ``cls`` from YAML file ``path`` (or from its top-level ``section``).

    A missing section gives the defaults unless ``required``. A shipped default file gets the active
    user configuration merged in (see the module docstring); a top-level key that is no section of the
    shipped file of that name (``linkk:`` in a companion.yaml) is an error.
    """
    path = Path(path)
    data, sources = layered(path, section)
    where = ""
    if section is not None:
        if section not in data:
            if required:
                raise ConfigError(f"{path}: missing section '{section}'")
            data = {}
        else:
            data = data[section]
            where = section
        if data is None:
            data = {}
    return from_mapping(cls, data, source=sources, key=where)


# -- layers: shipped defaults + the user's configuration ----------------------------------------------


class Sources(str):
    """The file named in messages (a str), plus which file supplied each user-overridden key."""

    overrides: dict[str, str]

    def __new__(cls, base: str, overrides: Mapping[str, str] | None = None):
        obj = super().__new__(cls, base)
        obj.overrides = dict(overrides or {})
        return obj

    def for_key(self, key: str) -> str:
        """The file that supplied ``key`` (dotted path) or its nearest overridden parent."""
        k = key
        while k:
            if k in self.overrides:
                return self.overrides[k]
            k = re.sub(r"(\.[^.\[]*|\[\d+\])$", "", k) if re.search(r"[.\[]", k) else ""
        return str(self)


@dataclasses.dataclass(frozen=True)
class UserLayer:
    """One user configuration source, resolved: (default file stem, section) -> its values."""

    source: str
    sections: Mapping[tuple[str, str], Any]


_active: list[UserLayer] = []


def default_sections() -> dict[str, tuple[str, ...]]:
    """Shipped default files (stem -> their top-level sections), found by globbing CONFIG_DIR."""
    out = {}
    for f in sorted(CONFIG_DIR.glob("*.yaml")):
        out[f.stem] = tuple(read_yaml(f))
    return out


def find_user_config(explicit: str | Path | None = None) -> Path | None:
    """The user configuration: ``explicit`` (--config), else ``$COMPANION_CONFIG`` (set but empty: none),
    else the folder /etc/companion/ when it holds a *.yaml; None = shipped defaults only."""
    if explicit is not None:
        p = Path(explicit)
        if not p.exists():
            raise ConfigError(f"{p}: config file or folder does not exist")
        return p
    env = os.environ.get(USER_CONFIG_ENV)
    if env is not None:
        if not env.strip():
            return None
        p = Path(env)
        if not p.exists():
            raise ConfigError(f"{p}: config file or folder does not exist (from ${USER_CONFIG_ENV})")
        return p
    if SYSTEM_CONFIG_DIR.is_dir() and any(SYSTEM_CONFIG_DIR.glob("*.yaml")):
        return SYSTEM_CONFIG_DIR
    return None


def user_files(path: Path) -> list[Path]:
    """A user file, or the *.yaml files directly in a user folder (sorted; later ones win)."""
    if path.is_dir():
        files = sorted(path.glob("*.yaml"))
        if not files:
            raise ConfigError(f"{path}: config folder has no *.yaml file")
        return files
    return [path]


def resolve_user_file(path: str | Path, data: Mapping[str, Any] | None = None,
                      known: Mapping[str, tuple[str, ...]] | None = None) -> UserLayer:
    """Map a user file's top-level keys onto (default file, section); an unknown, ambiguous or
    misspelled section is a ConfigError naming the file and the key."""
    path = Path(path)
    data = read_yaml(path) if data is None else data
    known = default_sections() if known is None else known
    owners: dict[str, list[str]] = {}
    for stem, secs in known.items():
        for sec in secs:
            owners.setdefault(sec, []).append(stem)
    out: dict[tuple[str, str], Any] = {}

    def put(stem: str, sec: str, value: Any, key: str) -> None:
        if (stem, sec) in out:
            raise ConfigError(f"{path}: '{key}': section {stem}.{sec} given twice in this file")
        out[(stem, sec)] = _absolute_files(value, path.parent)

    for key, value in data.items():
        key = str(key)
        if path.stem in known and key in known[path.stem]:  # a file named like a default one: its sections
            put(path.stem, key, value, key)
        elif key in known.get(key, ()):  # the section of the file of that name (control.yaml: control)
            put(key, key, value, key)
        elif len(owners.get(key, ())) == 1:
            put(owners[key][0], key, value, key)
        elif key in owners:
            forms = ", ".join(f"'{stem}: {{{key}: ...}}'" for stem in owners[key])
            raise ConfigError(f"{path}: '{key}': section is in several default files; write {forms}")
        elif key in known:
            if not isinstance(value, Mapping):
                raise ConfigError(f"{path}: '{key}': expected a mapping of the sections of {key}.yaml")
            for sec, sub in value.items():
                if sec not in known[key]:
                    hint = difflib.get_close_matches(str(sec), list(known[key]), n=1)
                    extra = f" (did you mean '{hint[0]}'?)" if hint else ""
                    raise ConfigError(f"{path}: '{key}.{sec}': unknown section of {key}.yaml{extra}")
                put(key, str(sec), sub, f"{key}.{sec}")
        else:
            names = sorted(set(owners) | set(known))
            hint = difflib.get_close_matches(key, names, n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise ConfigError(f"{path}: '{key}': unknown section{extra}; sections: {', '.join(names)}")
    return UserLayer(str(path), out)


def _absolute_files(value: Any, base: Path) -> Any:
    """``*_file`` values that name a file next to the user's config become absolute paths to it
    (other relative ``*_file`` values keep meaning relative to the shipped config/)."""
    if not isinstance(value, Mapping):
        return value
    out = {}
    for k, v in value.items():
        if isinstance(v, str) and str(k).endswith("_file") and not Path(v).is_absolute() and (base / v).is_file():
            v = str((base / v).resolve())
        out[k] = _absolute_files(v, base)
    return out


def activate(user: str | Path | None = None, *, extra: Mapping[str, Any] | None = None,
             extra_source: str = "command line") -> list[UserLayer]:
    """Make the user configuration (a file or folder; None = none) and ``extra`` (section-keyed values
    from command-line options, applied last) active for every later :func:`load` of a default file.
    Everything is resolved (and section names checked) now; returns the active layers."""
    known = default_sections()
    layers = [resolve_user_file(f, known=known) for f in user_files(Path(user))] if user is not None else []
    if extra:
        layers.append(resolve_user_file(Path(extra_source), dict(extra), known))
    _active[:] = layers
    return list(layers)


def deactivate() -> None:
    """Back to the shipped defaults only."""
    _active.clear()


def active_layers() -> list[UserLayer]:
    return list(_active)


def layered(path: str | Path, section: str | None = None) -> tuple[dict[str, Any], Sources]:
    """The file's data with the active user layers merged in (when it is a shipped default file), and
    the Sources naming which file supplied each key. Checks the top-level sections of a file named like a
    shipped one."""
    path = Path(path)
    data = read_yaml(path)
    default_file = CONFIG_DIR / path.name
    in_subfolder = path.resolve().parent != CONFIG_DIR.resolve() and CONFIG_DIR.resolve() in path.resolve().parents
    if path.suffix == ".yaml" and default_file.is_file() and not in_subfolder:
        allowed = tuple(read_yaml(default_file)) if default_file != path else tuple(data)
        for key in data:
            if key not in allowed:
                hint = difflib.get_close_matches(str(key), list(allowed), n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise ConfigError(f"{path}: '{key}': unknown section{extra}; {path.name} has: "
                                  f"{', '.join(allowed)}")
    overrides: dict[str, str] = {}
    is_default = path.resolve() == default_file.resolve() if default_file.is_file() else False
    if is_default and _active:
        data = dict(data)
        for layer in _active:
            for (stem, sec), value in layer.sections.items():
                if stem != path.stem or (section is not None and sec != section):
                    continue
                data[sec] = _merge(data.get(sec), value, sec, layer.source, overrides)
    return data, Sources(str(path), overrides)


def _merge(base: Any, value: Any, key: str, source: str, overrides: dict[str, str]) -> Any:
    overrides[key] = source
    if isinstance(base, Mapping) and isinstance(value, Mapping):
        out = dict(base)
        for k, v in value.items():
            out[k] = _merge(base.get(k), v, _join(key, str(k)), source, overrides)
        return out
    if isinstance(value, Mapping):
        for k, v in value.items():
            _merge(None, v, _join(key, str(k)), source, overrides)
    return value


def from_mapping(cls: type[T], data: Any, *, source: str = "<config>", key: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, validating every field."""
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{_where(source, key)}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        name = unknown[0]
        hint = difflib.get_close_matches(str(name), list(fields), n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise ConfigError(f"{_where(source, _join(key, str(name)))}: unknown key{extra}")
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        path = _join(key, name)
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{_where(source, path)}: required value missing")
            continue
        value = _convert(hints[name], data[name], source, path)
        _check_range(f, value, source, path)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as exc:  # __post_init__ validation
        msg = str(exc)
        m = re.match(r"([A-Za-z_]\w*)((?:\.[^\s:]+)?): (.*)", msg, re.DOTALL)
        if m and m.group(1) in fields:  # "stream_rates_hz.FOO: ..." -> the full key path, its file
            raise ConfigError(f"{_where(source, _join(key, m.group(1) + m.group(2)))}: {m.group(3)}") from exc
        raise ConfigError(f"{_where(source, key or cls.__name__)}: {msg}") from exc


def to_mapping(obj: Any) -> Any:
    """The inverse of :func:`from_mapping`: plain dicts/lists for YAML dumping."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_mapping(v) for k, v in obj.items()}
    if hasattr(obj, "tolist"):  # numpy
        return obj.tolist()
    return obj


def _where(source: str, key: str) -> str:
    if isinstance(source, Sources):
        source = source.for_key(key)
    return f"{source}: '{key}'" if key else source


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _convert(tp: Any, value: Any, source: str, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, source, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"{_where(source, key)}: invalid value {value!r}")
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{_where(source, key)}: {value!r} is not one of {list(args)}")
        return value
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, value if value is not None else {}, source=source, key=key)
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{_where(source, key)}: expected a list, got {value!r}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{_where(source, key)}: expected {len(args)} values, got {len(value)}")
            items = [_convert(a, v, source, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True))]
        else:
            item_type = args[0] if args else Any
            items = [_convert(item_type, v, source, f"{key}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{_where(source, key)}: expected a mapping, got {value!r}")
        kt, vt = args if args else (Any, Any)
        return {_convert(kt, k, source, key): _convert(vt, v, source, f"{key}.{k}") for k, v in value.items()}
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{_where(source, key)}: expected true/false, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{_where(source, key)}: expected a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ConfigError(f"{_where(source, key)}: must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{_where(source, key)}: expected an integer, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{_where(source, key)}: expected a string, got {value!r}")
        return value
    if tp is Path:
        if not isinstance(value, str):
            raise ConfigError(f"{_where(source, key)}: expected a path string, got {value!r}")
        return Path(value)
    return value


def _check_range(f: dataclasses.Field, value: Any, source: str, key: str) -> None:
    meta = f.metadata
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{_where(source, key)}: {value!r} is not one of {list(choices)}")
    values = value if isinstance(value, tuple | list) else (value,)
    for v in values:
        if not isinstance(v, int | float) or isinstance(v, bool):
            continue
        lo, hi = meta.get("min"), meta.get("max")
        if lo is not None and v < lo:
            raise ConfigError(f"{_where(source, key)}: {v} is below the minimum {lo}")
        if hi is not None and v > hi:
            raise ConfigError(f"{_where(source, key)}: {v} is above the maximum {hi}")
