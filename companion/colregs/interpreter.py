"""COLREGs interpreter over many tracks (Paper I Sec. 4.2): a state machine per track.

Pure: values in, values out; time comes with the inputs. Typical use::

    interp = ColregsInterpreter(load_colregs_config())
    update = interp.update(own_state, tracks)       # every scan / mid-level run
    update.situations[track_id].label               # Situation.GW, ...
    update.situations[track_id].duty                # Duty.GIVE_WAY, ...
    update.give_way_ids(), update.stand_on_ids()    # whom own ship keeps clear of / stands on for
    for event in update.events: send_statustext(event.message)

Each track is predicted (constant velocity) to the own-ship time before the
CPA figures (eqs. 9-11) and the geometric situation (Rules 13-15,
companion.colregs.geometry) are computed, vectorised over all tracks
(companion.colregs.situation.evaluate); then each track's machine takes one step.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from companion.colregs.config import ColregsConfig
from companion.colregs.geometry import BEARING_SECTORS, COURSE_SECTORS, Duty, Situation
from companion.colregs.situation import OwnKinematics, evaluate
from companion.colregs.state_machine import SituationMachine, Thresholds
from companion.state import Track

#: STATUSTEXT carries 50 characters.
MAX_MESSAGE_CHARS = 50

#: Operator words for the labels (OT is split by speed into OVERTAKING / OVERTAKEN).
LABEL_WORDS = {
    Situation.SF: "SAFE", Situation.HO: "HEAD-ON", Situation.GW: "GIVE-WAY",
    Situation.SO: "STAND-ON", Situation.EM: "EMERGENCY",
}


#: Own ship's duty for each label but OT (whose duty depends on who overtakes whom).
LABEL_DUTY = {
    Situation.SF: Duty.NONE, Situation.HO: Duty.HEAD_ON, Situation.GW: Duty.GIVE_WAY,
    Situation.SO: Duty.STAND_ON, Situation.EM: Duty.EMERGENCY,
}

__all__ = ["ColregsInterpreter", "ColregsUpdate", "MidLevelSets", "OwnKinematics", "SituationChange",
           "TrackSituation", "format_message", "label_word"]


def duty_of(label: Situation, overtaking: bool | None) -> Duty:
    """Own ship's duty for a label: OT gives way when own ship overtakes (Rule 13(a)), else stands on
    (Rule 17(a)(i))."""
    if label is Situation.OT:
        return Duty.GIVE_WAY if overtaking else Duty.STAND_ON
    return LABEL_DUTY[label]


@dataclass(frozen=True)
class TrackSituation:
    """The label of one track and the numbers behind it, at ``time_s``.

    ``overtaking`` (only for OT): True if own ship is the overtaking vessel
    (it came up from more than 22.5 deg abaft the target's beam, Rule 13(b)),
    False if own ship is being overtaken; decided when OT is entered and kept
    until the state is left (Rule 13(d)). ``duty``: own ship's obligation
    (GIVE_WAY for GW and for OT when overtaking, STAND_ON for SO and for OT
    when overtaken, HEAD_ON, EMERGENCY, NONE for SF). Angles in radians, + to
    starboard: the target's bearing relative to own course, its course
    relative to own course, and the aspect (own ship's bearing relative to
    the target's course). ``t_crit_s`` is inf when the target never comes
    within d_crit; ``t_cpa_s`` is inf for zero relative velocity.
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
    duty: Duty = Duty.NONE
    aspect_rad: float = math.nan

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
        """Track ids currently labelled ``label`` (e.g. the O_HO set of Paper I eq. 23)."""
        return [tid for tid, s in self.situations.items() if s.label is label]

    def by_duty(self, duty: Duty) -> list[int]:
        """Track ids towards which own ship currently has ``duty``."""
        return [tid for tid, s in self.situations.items() if s.duty is duty]

    def give_way_ids(self) -> list[int]:
        """Vessels own ship must keep out of the way of: GW (Rule 15) and the vessel it overtakes (Rule 13)."""
        return self.by_duty(Duty.GIVE_WAY)

    def stand_on_ids(self) -> list[int]:
        """Vessels own ship stands on for (Rule 17(a)(i)): SO and a vessel overtaking own ship."""
        return self.by_duty(Duty.STAND_ON)

    def mid_level_sets(self) -> MidLevelSets:
        """The obstacle sets of Paper I eqs. 23 and 31 in one call (see :class:`MidLevelSets`)."""
        sets: dict[Situation, list[int]] = {s: [] for s in Situation}
        stand_on = set(self.stand_on_ids())
        for tid, s in self.situations.items():
            sets[s.label].append(tid)
        return MidLevelSets(
            head_on=tuple(sets[Situation.HO]), give_way=tuple(sets[Situation.GW]),
            stand_on=tuple(sorted(stand_on)), emergency=tuple(sets[Situation.EM]),
            overtaking=tuple(t for t in sets[Situation.OT] if t not in stand_on),
            constrained=tuple(t for t in self.situations if t not in stand_on and t not in sets[Situation.EM]),
        )


@dataclass(frozen=True)
class MidLevelSets:
    """Paper I eq. 23's obstacle sets and eq. 31's constrained obstacles, with being overtaken as stand-on.

    ``head_on`` O_HO (V_HO, eq. 24), ``give_way`` O_GW (V_GW, eq. 26: pass astern; crossing vessels
    only), ``stand_on`` O_SO (V_SO, eq. 27: SO and vessels overtaking own ship, Rules 13 + 17),
    ``emergency`` O_EM (eq. 28), ``overtaking`` the vessels own ship overtakes (no potential in the
    paper, Rule 13 names no side: only the ellipse constraint), ``constrained`` every track given
    an ellipse constraint (eq. 31: all but stand-on and emergency).
    """

    head_on: tuple[int, ...]
    give_way: tuple[int, ...]
    stand_on: tuple[int, ...]
    emergency: tuple[int, ...]
    overtaking: tuple[int, ...]
    constrained: tuple[int, ...]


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
        self._overtaking: dict[int, bool] = {}  # OT role latched at entry (Rule 13(d))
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
            self._overtaking.pop(tid, None)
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
        geo = evaluate(own, tracks, self.config)
        out: dict[int, TrackSituation] = {}
        for i, tr in enumerate(tracks):
            machine = self._machines.get(tr.track_id)
            if machine is None:
                machine = self._machines[tr.track_id] = SituationMachine(self._thresholds, t_now)
            previous = machine.state
            d_cpa, t_cpa, t_crit = float(geo.d_cpa_m[i]), float(geo.t_cpa_s[i]), float(geo.t_crit_s[i])
            geometric = Situation(int(geo.situation[i]))
            # Rule 13(d): own ship overtaking keeps the duty "until she is finally past and clear"
            hold = (previous is Situation.OT and self._overtaking.get(tr.track_id) is True
                    and float(geo.range_m[i]) < self.config.ot_clear_range_m)
            changed = machine.step(t_now, geometric, d_cpa, t_cpa, t_crit, hold=hold)
            label = machine.state
            if label is not Situation.OT:
                self._overtaking.pop(tr.track_id, None)
            elif changed is not None:
                self._overtaking[tr.track_id] = bool(geo.overtakes[i])
            overtaking = self._overtaking.get(tr.track_id) if label is Situation.OT else None
            s = TrackSituation(
                track_id=tr.track_id, mmsi=tr.mmsi, time_s=t_now, label=label, geometric=geometric,
                overtaking=overtaking, range_m=float(geo.range_m[i]), d_cpa_m=d_cpa, t_cpa_s=t_cpa,
                t_crit_s=t_crit, bearing_rad=float(geo.bearing_rad[i]),
                relative_course_rad=float(geo.relative_course_rad[i]),
                bearing_sector=BEARING_SECTORS[geo.bearing_sector[i]],
                course_sector=COURSE_SECTORS[geo.course_sector[i]], since_s=machine.since_s,
                duty=duty_of(label, overtaking), aspect_rad=float(geo.aspect_rad[i]),
            )
            out[tr.track_id] = s
            if changed is not None:
                ident = tr.mmsi if tr.mmsi is not None else tr.track_id
                events.append(SituationChange(tr.track_id, t_now, previous, label, format_message(ident, s), s))
        return out


def _check_finite(what: str, values: tuple[float, ...]) -> None:
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError(f"{what}: non-finite kinematics {values}")
