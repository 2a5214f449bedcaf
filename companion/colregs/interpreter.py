"""COLREGs interpreter over many tracks (Paper I Sec. 4.2): a state machine per track.

Pure: values in, values out; time comes with the inputs. Typical use::

    interp = ColregsInterpreter(load_colregs_config())
    update = interp.update(own_state, tracks)       # every scan / mid-level run
    update.situations[track_id].label               # Situation.GW, ...
    for event in update.events: send_statustext(event.message)

Each track is predicted (constant velocity) to the own-ship time before the
CPA figures (eqs. 9-11) and the geometric situation (Fig. 5) are computed,
vectorised over all tracks; then each track's machine takes one step.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from companion.colregs.config import ColregsConfig
from companion.colregs.cpa import cpa
from companion.colregs.geometry import (
    BEARING_SECTORS,
    COURSE_SECTORS,
    Situation,
    classify,
    relative_bearing,
    relative_course,
)
from companion.colregs.state_machine import SituationMachine, Thresholds
from companion.state import Track

#: STATUSTEXT carries 50 characters.
MAX_MESSAGE_CHARS = 50

#: Operator words for the labels (OT is split by speed into OVERTAKING / OVERTAKEN).
LABEL_WORDS = {
    Situation.SF: "SAFE", Situation.HO: "HEAD-ON", Situation.GW: "GIVE-WAY",
    Situation.SO: "STAND-ON", Situation.EM: "EMERGENCY",
}


class OwnKinematics(Protocol):
    """What the interpreter reads of own ship (companion.state.VesselState has it)."""

    time_s: float
    north_m: float
    east_m: float
    sog_mps: float
    cog_rad: float


@dataclass(frozen=True)
class TrackSituation:
    """The label of one track and the numbers behind it, at ``time_s``.

    ``overtaking`` (only for OT): True if own ship is the faster, overtaking
    vessel, False if own ship is being overtaken. Angles in radians: the
    target's bearing relative to own course, its course relative to own course.
    ``t_crit_s`` is inf when the target never comes within d_crit;
    ``t_cpa_s`` is inf for zero relative velocity.
    """

    track_id: int
    mmsi: int | None
    time_s: float
    label: Situation
    geometric: Situation
    overtaking: bool | None
    range_m: float
    d_cpa_m: float
    t_cpa_s: float
    t_crit_s: float
    bearing_rad: float
    relative_course_rad: float
    bearing_sector: str
    course_sector: str
    since_s: float

    @property
    def time_in_state_s(self) -> float:
        return self.time_s - self.since_s

    @property
    def name(self) -> str:
        """The operator's word for the label, e.g. GIVE-WAY, OVERTAKING, OVERTAKEN."""
        return label_word(self.label, self.overtaking)


@dataclass(frozen=True)
class SituationChange:
    """A label change of one track: ``message`` is the operator text (<= 50 chars).

    ``lost`` marks a track that left the picture while not SF (reported as SAFE)."""

    track_id: int
    time_s: float
    previous: Situation
    label: Situation
    message: str
    situation: TrackSituation | None
    lost: bool = False


@dataclass(frozen=True)
class ColregsUpdate:
    """One evaluation: every current track's situation, and the label changes it caused."""

    time_s: float
    situations: dict[int, TrackSituation]
    events: tuple[SituationChange, ...]

    def by_label(self, label: Situation) -> list[int]:
        """Track ids currently labelled ``label`` (e.g. the O_GW set of Paper I eq. 23)."""
        return [tid for tid, s in self.situations.items() if s.label is label]


def label_word(label: Situation, overtaking: bool | None = None) -> str:
    if label is Situation.OT:
        return "OVERTAKEN" if overtaking is False else "OVERTAKING"
    return LABEL_WORDS[label]


def format_message(ident: int, s: TrackSituation) -> str:
    """``COLREGS 257012345 GIVE-WAY (d_CPA 310 m in 160 s)``, at most 50 characters."""
    head = f"COLREGS {ident} {s.name}"
    if s.label is Situation.SF:
        tail = f"(range {s.range_m:.0f} m)"
    elif s.label is Situation.EM:
        tail = f"(d_crit in {s.t_crit_s:.0f} s)"
    else:
        tail = f"(d_CPA {s.d_cpa_m:.0f} m in {s.t_cpa_s:.0f} s)"
    text = f"{head} {tail}"
    return text if len(text) <= MAX_MESSAGE_CHARS else head[:MAX_MESSAGE_CHARS]


class ColregsInterpreter:
    """A :class:`SituationMachine` per track id; :meth:`update` evaluates all tracks at own-ship time."""

    def __init__(self, config: ColregsConfig | None = None) -> None:
        self.config = config or ColregsConfig()
        self._thresholds = Thresholds.from_config(self.config)
        self._theta = self.config.theta_rad()
        self._machines: dict[int, SituationMachine] = {}
        self._last: dict[int, TrackSituation] = {}
        self._time_s = -math.inf

    @property
    def situations(self) -> dict[int, TrackSituation]:
        """The latest situation of every track (as of the last update)."""
        return dict(self._last)

    def label(self, track_id: int) -> Situation:
        """Current label of ``track_id`` (SF for an unknown track)."""
        m = self._machines.get(track_id)
        return m.state if m is not None else Situation.SF

    def update(self, own: OwnKinematics, tracks: Iterable[Track]) -> ColregsUpdate:
        """Evaluate ``tracks`` against ``own``; tracks absent from ``tracks`` are dropped.

        Raises ValueError (and changes nothing) on non-finite input, duplicate
        track ids or time running backwards.
        """
        tracks = list(tracks)
        t_now = float(own.time_s)
        _check_finite("own ship", (own.time_s, own.north_m, own.east_m, own.sog_mps, own.cog_rad))
        if t_now < self._time_s:
            raise ValueError(f"time ran backwards: {t_now} s after {self._time_s} s")
        ids = [tr.track_id for tr in tracks]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ValueError(f"duplicate track ids {dup}")
        for tr in tracks:
            _check_finite(f"track {tr.track_id}", (tr.time_s, tr.north_m, tr.east_m, tr.v_north_mps, tr.v_east_mps))

        events: list[SituationChange] = []
        for tid in sorted(set(self._machines) - set(ids)):
            machine = self._machines.pop(tid)
            last = self._last.pop(tid, None)
            if machine.state is not Situation.SF:
                ident = last.mmsi if last is not None and last.mmsi is not None else tid
                events.append(SituationChange(tid, t_now, machine.state, Situation.SF,
                                              f"COLREGS {ident} SAFE (track lost)", None, lost=True))
        self._time_s = t_now
        situations: dict[int, TrackSituation] = {}
        if tracks:
            situations = self._evaluate(own, tracks, t_now, events)
        self._last = situations
        return ColregsUpdate(t_now, situations, tuple(events))

    def _evaluate(self, own: OwnKinematics, tracks: list[Track], t_now: float,
                  events: list[SituationChange]) -> dict[int, TrackSituation]:
        cfg = self.config
        arr = np.array([(tr.north_m + tr.v_north_mps * (t_now - tr.time_s),
                         tr.east_m + tr.v_east_mps * (t_now - tr.time_s),
                         tr.v_north_mps, tr.v_east_mps) for tr in tracks])
        # Bearings and courses are relative to own course over ground; a (nearly) stopped own ship has no
        # meaningful course, so its heading is used instead when it has one.
        chi = float(own.cog_rad)
        if own.sog_mps < cfg.min_target_speed_mps and math.isfinite(getattr(own, "heading_rad", math.nan)):
            chi = float(own.heading_rad)
        v_n, v_e = own.sog_mps * math.cos(chi), own.sog_mps * math.sin(chi)
        dp_n, dp_e = arr[:, 0] - own.north_m, arr[:, 1] - own.east_m
        speed = np.hypot(arr[:, 2], arr[:, 3])
        res = cpa(dp_n, dp_e, arr[:, 2] - v_n, arr[:, 3] - v_e, d_crit_m=cfg.d_crit_m,
                  epsilon=cfg.cpa_epsilon_m2ps2, min_relative_speed_mps=cfg.min_relative_speed_mps)
        # A (nearly) stopped target has no course: take own course, so it counts as being overtaken.
        target_course = np.where(speed < cfg.min_target_speed_mps, chi, np.arctan2(arr[:, 3], arr[:, 2]))
        beta = relative_bearing(chi, dp_n, dp_e)
        alpha = relative_course(chi, target_course)
        geo, b_sec, c_sec = classify(beta, alpha, res.t_cpa_s, self._theta)

        out: dict[int, TrackSituation] = {}
        for i, tr in enumerate(tracks):
            machine = self._machines.get(tr.track_id)
            if machine is None:
                machine = self._machines[tr.track_id] = SituationMachine(self._thresholds, t_now)
            previous = machine.state
            d_cpa, t_cpa, t_crit = float(res.d_cpa_m[i]), float(res.t_cpa_s[i]), float(res.t_crit_s[i])
            geometric = Situation(int(geo[i]))
            changed = machine.step(t_now, geometric, d_cpa, t_cpa, t_crit)
            label = machine.state
            s = TrackSituation(
                track_id=tr.track_id, mmsi=tr.mmsi, time_s=t_now, label=label, geometric=geometric,
                overtaking=bool(own.sog_mps > speed[i]) if label is Situation.OT else None,
                range_m=float(res.range_m[i]), d_cpa_m=d_cpa, t_cpa_s=t_cpa, t_crit_s=t_crit,
                bearing_rad=float(beta[i]), relative_course_rad=float(alpha[i]),
                bearing_sector=BEARING_SECTORS[b_sec[i]], course_sector=COURSE_SECTORS[c_sec[i]],
                since_s=machine.since_s,
            )
            out[tr.track_id] = s
            if changed is not None:
                ident = tr.mmsi if tr.mmsi is not None else tr.track_id
                events.append(SituationChange(tr.track_id, t_now, previous, label, format_message(ident, s), s))
        return out


def _check_finite(what: str, values: tuple[float, ...]) -> None:
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError(f"{what}: non-finite kinematics {values}")
