"""The companion's own tuning over the MAVLink parameter protocol, on its component (191).

A ground station reads and sets a whitelist of live tunings (``config/params.yaml``) addressed to
(vehicle sysid, 191): PARAM_REQUEST_LIST streams every one as PARAM_VALUE (param_count, param_index);
PARAM_REQUEST_READ answers by id or index; PARAM_SET applies a value that is whitelisted and inside the
range of its config field (``param(min, max)``, narrowed by the whitelist), answers PARAM_VALUE with the
value now in force (the old one on a refusal) and, on a refusal, a STATUSTEXT saying why. Requests to other
components (the autopilot's parameters are on compid 1) are not ours and are ignored; a list or read
request to every component (target 0) is answered too, a set must name 191.

A set value takes effect through the target's *applier* (e.g. the autonomy core: ``AutonomyCore.tune``)
and persists in a YAML overlay in the state directory (atomic write: a temporary file renamed over the
old), loaded and applied at start. An overlay entry that is unknown or out of range is reported and
kept in the file (nothing lost), not applied.

Protocol: https://mavlink.io/en/services/parameter.html (16-character ids, MAV_PARAM_TYPE_REAL32/INT32
values carried as float).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import re
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from companion.config import CONFIG_DIR, ConfigError, read_yaml
from companion.link import reporting

log = logging.getLogger(__name__)

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
PARAM_ID_LEN = 16
_ID_RE = re.compile(r"^[A-Z0-9_]{1,16}$")
_FIELD_RE = re.compile(r"^([a-z_]+)(?:\[(\d+)\])?$")

#: an applier: (dotted field path inside the section, new value) -> None; raises ValueError to refuse
Applier = Callable[[str, float], None]
#: the value in force of a dotted field path inside the section
Reader = Callable[[str], float]


def state_path(name: str) -> Path:
    """``name`` in the state directory: $STATE_DIRECTORY (systemd's StateDirectory=) or the working directory
    (an absolute ``name`` as it is)."""
    p = Path(name)
    return p if p.is_absolute() else Path(os.environ.get("STATE_DIRECTORY", ".")) / p


def config_path(name: str) -> Path:
    p = Path(name)
    return p if p.is_absolute() else CONFIG_DIR / p


@dataclass(frozen=True)
class Tunable:
    """One whitelisted parameter: its MAVLink id, the config field it tunes (``section.field.sub[i]``),
    its type, range and doc."""

    id: str
    section: str
    field: str
    integer: bool
    min: float
    max: float
    doc: str = ""

    @property
    def param_type(self) -> int:
        return MAV_PARAM_TYPE_INT32 if self.integer else MAV_PARAM_TYPE_REAL32

    def check(self, value: float) -> str | None:
        """Why ``value`` cannot be set (None: it can)."""
        if not math.isfinite(value):
            return f"{self.id}: {value} is not a number"
        if self.integer and value != round(value):
            return f"{self.id}: {value:g} is not an integer"
        if not self.min <= value <= self.max:
            return f"{self.id}={value:g} outside {self.min:g}..{self.max:g}"
        return None


def field_metadata(cls: type, path: str) -> tuple[Any, dict]:
    """(the default value, the ``param`` metadata) of dotted ``path`` (``a.b[1]``) in dataclass ``cls``."""
    obj: Any = cls()
    meta: dict = {}
    for part in path.split("."):
        m = _FIELD_RE.match(part)
        if m is None or not dataclasses.is_dataclass(obj):
            raise ConfigError(f"{cls.__name__}: no field {path!r}")
        fields = {f.name: f for f in dataclasses.fields(obj)}
        if m.group(1) not in fields:
            raise ConfigError(f"{cls.__name__}: no field {path!r}")
        meta = dict(fields[m.group(1)].metadata)
        obj = getattr(obj, m.group(1))
        if m.group(2) is not None:
            obj = obj[int(m.group(2))]
    return obj, meta


def replaced(obj: Any, path: str, value: Any) -> Any:
    """A copy of dataclass ``obj`` with dotted ``path`` (``a.b[1]``) set to ``value`` (__post_init__ re-runs)."""
    head, _, rest = path.partition(".")
    m = _FIELD_RE.match(head)
    if m is None:
        raise ValueError(f"bad field path {path!r}")
    name, index = m.group(1), m.group(2)
    cur = getattr(obj, name)
    if rest:
        new = replaced(cur[int(index)] if index is not None else cur, rest, value)
        if index is not None:
            new = tuple(new if i == int(index) else v for i, v in enumerate(cur))
    elif index is not None:
        new = tuple(value if i == int(index) else v for i, v in enumerate(cur))
    else:
        new = value
    return dataclasses.replace(obj, **{name: new})


def field_value(obj: Any, path: str) -> Any:
    """The value of dotted ``path`` (``a.b[1]``) in dataclass ``obj``."""
    for part in path.split("."):
        m = _FIELD_RE.match(part)
        if m is None:
            raise ValueError(f"bad field path {path!r}")
        obj = getattr(obj, m.group(1))
        if m.group(2) is not None:
            obj = obj[int(m.group(2))]
    return obj


def read_whitelist(path: Path) -> dict[str, dict]:
    """The whitelist file's ``params`` section: ``ID: {target: section.field, min:, max:, doc:}``."""
    data = read_yaml(path).get("params") or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: section params must be a mapping of parameter ids")
    for pid, spec in data.items():
        if not isinstance(pid, str) or not _ID_RE.match(pid):
            raise ConfigError(f"{path}: params.{pid}: ids are 1-16 characters A-Z, 0-9, _")
        if not isinstance(spec, dict) or not isinstance(spec.get("target"), str) or "." not in spec["target"]:
            raise ConfigError(f"{path}: params.{pid}: needs target: section.field")
    return data


def resolve(pid: str, spec: dict, cls: type, where: str = "") -> Tunable:
    """The tunable of whitelist entry ``pid``: its range is the config field's ``param(min, max)``, which
    the whitelist may narrow, never widen."""
    where = f"{where}params.{pid}"
    section, _, field = spec["target"].partition(".")
    default, meta = field_metadata(cls, field)
    if isinstance(default, bool) or not isinstance(default, int | float):
        raise ConfigError(f"{where}: {spec['target']} is not a number")
    lo, hi = meta.get("min"), meta.get("max")
    lo = spec.get("min", lo) if lo is None else max(lo, spec.get("min", lo))
    hi = spec.get("max", hi) if hi is None else min(hi, spec.get("max", hi))
    if lo is None or hi is None or not lo <= hi:
        raise ConfigError(f"{where}: needs a finite range min <= max (the field's is {meta.get('min')}.."
                          f"{meta.get('max')})")
    return Tunable(pid, section, field, isinstance(default, int), float(lo), float(hi),
                   str(spec.get("doc", meta.get("doc", ""))))


def read_overlay(path: Path) -> dict[str, Any]:
    """The overlay file's ``params`` mapping ({} if there is no file)."""
    if not path.is_file():
        return {}
    data = read_yaml(path)
    values = data.get("params") if isinstance(data, dict) else None
    if not isinstance(values, dict):
        raise ConfigError(f"{path}: needs a top-level 'params:' mapping of id: value")
    return dict(values)


def write_overlay(path: Path, values: dict[str, Any]) -> None:
    """Write the overlay atomically (temporary file in the same folder, fsync, rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = ("# Live tunings set over MAVLink (companion component 191); loaded at start. docs/link.md\n"
            + yaml.safe_dump({"params": values}, sort_keys=True))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _param_id(msg) -> str:
    pid = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
    return pid.split("\x00", 1)[0]


class ParamServer:
    """The parameter protocol on (sysid, compid). Feed it every non-autopilot message (:meth:`handle`);
    it answers through ``mav`` (the companion identity) and tells the operator through ``reporter``."""

    def __init__(self, mav, reporter: reporting.Reporter, whitelist: dict[str, dict], overlay: Path | None,
                 sysid: int, compid: int, whitelist_name: str = ""):
        self.mav = mav
        self.reporter = reporter
        self.overlay = overlay
        self.sysid, self.compid = sysid, compid
        self.tunables: tuple[Tunable, ...] = ()
        self._whitelist = whitelist
        self._where = f"{whitelist_name}: " if whitelist_name else ""
        self._all: list[Tunable] = []
        self._appliers: dict[str, Applier] = {}
        self.values: dict[str, float] = {}  # id -> value in force
        self.sets_applied = 0
        self.sets_refused = 0

    # -- wiring --------------------------------------------------------------------------------------

    def register(self, section: str, cls: type, applier: Applier, reader: Reader) -> None:
        """Serve the whitelist's tunables of ``section`` (config dataclass ``cls``) from now on: ``applier``
        makes a change take effect, ``reader`` gives the value in force. A bad whitelist entry is a
        ConfigError (at start)."""
        new = [resolve(pid, spec, cls, self._where) for pid, spec in self._whitelist.items()
               if spec["target"].partition(".")[0] == section]
        self._appliers[section] = applier
        for t in new:
            self.values[t.id] = float(reader(t.field))
        self._all = [t for t in self._all if t.section != section] + new
        order = list(self._whitelist)
        self.tunables = tuple(sorted(self._all, key=lambda t: order.index(t.id)))

    def load_overlay(self) -> list[str]:
        """Apply the persisted values of the served tunables; returns the problems (told to the operator)."""
        problems = []
        if self.overlay is None:
            return problems
        try:
            stored = read_overlay(self.overlay)
        except (OSError, ConfigError) as exc:
            problems.append(f"tuned parameters not loaded: {exc}")
            stored = {}
        by_id = {t.id: t for t in self._all}
        for pid, value in stored.items():
            t = by_id.get(pid)
            if t is None:
                if pid not in self._whitelist:
                    problems.append(f"{self.overlay}: {pid} is not a tunable parameter (kept, not applied)")
                continue  # else: whitelisted but not served by this pipeline
            why = t.check(float(value)) if isinstance(value, int | float) else f"{pid}: {value!r} is not a number"
            if why is None:
                why = self._apply(t, float(value))
            if why is not None:
                problems.append(f"{self.overlay}: {why} (kept, not applied)")
        for p in problems:
            self.reporter.status(reporting.WARNING, p)
        if stored:
            log.info("tuned parameters from %s: %s", self.overlay,
                     ", ".join(f"{k}={self.values[k]:g}" for k in stored if k in self.values))
        return problems

    # -- protocol ------------------------------------------------------------------------------------

    def handle(self, msg) -> None:
        kind = msg.get_type()
        if kind not in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            return
        if msg.target_system != self.sysid:
            return
        if msg.target_component != self.compid and (kind == "PARAM_SET" or msg.target_component != 0):
            return  # another component's (the autopilot's parameters are on compid 1)
        if kind == "PARAM_REQUEST_LIST":
            for i in range(len(self.tunables)):
                self._send(i)
        elif kind == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                if msg.param_index < len(self.tunables):
                    self._send(msg.param_index)
            else:
                i = self._index(_param_id(msg))
                if i is not None:
                    self._send(i)
        else:
            self._set(_param_id(msg), float(msg.param_value))

    def _index(self, pid: str) -> int | None:
        return next((i for i, t in enumerate(self.tunables) if t.id == pid), None)

    def _send(self, i: int) -> None:
        t = self.tunables[i]
        self.mav.param_value_send(t.id.encode(), float(self.values[t.id]), t.param_type, len(self.tunables), i)

    def _set(self, pid: str, value: float) -> None:
        i = self._index(pid)
        if i is None:
            self.sets_refused += 1
            self.reporter.status(reporting.WARNING, f"param {pid} refused: not a companion tunable")
            return
        t = self.tunables[i]
        why = t.check(value)
        if why is None and value != self.values[t.id]:
            old = self.values[t.id]
            why = self._apply(t, value)
            if why is None:
                log.info("param %s: %g -> %g", t.id, old, value)
                self._persist(t)
        if why is not None:
            self.sets_refused += 1
            self.reporter.status(reporting.WARNING, f"param refused: {why}")
        else:
            self.sets_applied += 1
        self._send(i)

    def _persist(self, t: Tunable) -> None:
        """Add the value in force to the overlay; an unreadable overlay is not overwritten (nothing lost)."""
        v = self.values[t.id]
        if self.overlay is None:
            return
        try:
            stored = read_overlay(self.overlay)
            stored[t.id] = int(v) if t.integer else float(f"{v:.7g}")  # the float32 on the wire, printed short
            write_overlay(self.overlay, stored)
        except (OSError, ConfigError) as exc:
            self.reporter.status(reporting.WARNING, f"{t.id} set for this run only, not saved: {exc}"[:200])

    def _apply(self, t: Tunable, value: float) -> str | None:
        v: float = int(round(value)) if t.integer else value
        try:
            self._appliers[t.section](t.field, v)
        except (ValueError, TypeError) as exc:
            return f"{t.id}={value:g}: {exc}"
        self.values[t.id] = float(v)
        return None
