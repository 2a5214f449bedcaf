"""Scripted kinematic encounters for testing and measuring the interpreter.

A :class:`Mover` sails at constant speed with scheduled constant-rate turns
(exact circular arcs), so own ship and targets can be placed, run forward in
lock-step and fed to :class:`~companion.colregs.interpreter.ColregsInterpreter`
without any simulator. Optional radar-like noise on the target tracks
(position sigma, uniform course error) for the hysteresis measurements.
Pure: the caller passes the random generator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from companion.colregs.config import ColregsConfig
from companion.colregs.interpreter import ColregsInterpreter, ColregsUpdate
from companion.geo import wrap_pi
from companion.state import Track, VesselState


@dataclass(frozen=True)
class Turn:
    """Turn at ``rate_dps`` (deg/s, + starboard) from ``start_s`` until the course has changed by ``by_deg``."""

    start_s: float
    by_deg: float
    rate_dps: float = 3.0


@dataclass(frozen=True)
class Mover:
    """A vessel at (north_m, east_m) at t = 0, course ``course_deg``, speed ``speed_mps``, scripted turns."""

    north_m: float
    east_m: float
    course_deg: float
    speed_mps: float
    turns: tuple[Turn, ...] = field(default_factory=tuple)

    def at(self, t_s: float) -> tuple[float, float, float]:
        """(north_m, east_m, course_rad) at time ``t_s`` >= 0."""
        n, e, chi, t = self.north_m, self.east_m, math.radians(self.course_deg), 0.0
        u = self.speed_mps
        for turn in sorted(self.turns, key=lambda x: x.start_s):
            if t_s <= turn.start_s:
                break
            n, e = n + u * (turn.start_s - t) * math.cos(chi), e + u * (turn.start_s - t) * math.sin(chi)
            t = turn.start_s
            rate = math.copysign(math.radians(abs(turn.rate_dps)), turn.by_deg)
            dur = min(abs(turn.by_deg / turn.rate_dps), t_s - t)
            if abs(rate) > 0.0 and dur > 0.0:
                chi1 = chi + rate * dur
                radius = u / rate
                n, e = n + radius * (math.sin(chi1) - math.sin(chi)), e - radius * (math.cos(chi1) - math.cos(chi))
                chi = chi1
            t += dur
        n, e = n + u * (t_s - t) * math.cos(chi), e + u * (t_s - t) * math.sin(chi)
        return n, e, wrap_pi(chi)

    def own_state(self, t_s: float) -> VesselState:
        n, e, chi = self.at(t_s)
        return VesselState(time_s=t_s, north_m=n, east_m=e, sog_mps=self.speed_mps, cog_rad=chi,
                           heading_rad=chi, yaw_rate_rps=0.0)

    def track(self, track_id: int, t_s: float, mmsi: int | None = None) -> Track:
        n, e, chi = self.at(t_s)
        return Track(track_id=track_id, time_s=t_s, north_m=n, east_m=e,
                     v_north_mps=self.speed_mps * math.cos(chi), v_east_mps=self.speed_mps * math.sin(chi),
                     mmsi=mmsi)


@dataclass(frozen=True)
class RadarNoise:
    """Track noise like Paper F's radar tracks: course error uniform in +-course_deg, position sigma.

    ``with_covariance``: the tracks carry the covariance a consistent tracker would report for that
    noise (position sigma^2; velocity isotropic with sigma U * course_deg / sqrt(3), the uniform
    error's standard deviation), so the interpreter's Rule 14(c) course doubt is exercised.
    """

    course_deg: float = 20.0
    position_sigma_m: float = 6.86
    with_covariance: bool = False

    def apply(self, tr: Track, rng: np.random.Generator) -> Track:
        dchi = math.radians(rng.uniform(-self.course_deg, self.course_deg))
        c, s = math.cos(dchi), math.sin(dchi)
        vn, ve = c * tr.v_north_mps - s * tr.v_east_mps, s * tr.v_north_mps + c * tr.v_east_mps
        dn, de = rng.normal(0.0, self.position_sigma_m, 2)
        cov = None
        if self.with_covariance:
            cov = track_covariance(self.position_sigma_m, tr.speed_mps * math.radians(self.course_deg) / math.sqrt(3.0))
        return Track(track_id=tr.track_id, time_s=tr.time_s, north_m=tr.north_m + dn, east_m=tr.east_m + de,
                     v_north_mps=vn, v_east_mps=ve, mmsi=tr.mmsi, source="radar", covariance=cov)


def track_covariance(position_sigma_m: float, velocity_sigma_mps: float) -> tuple[tuple[float, ...], ...]:
    """A diagonal [n, e, v_n, v_e] covariance (companion.state.Track.covariance)."""
    p, v = position_sigma_m ** 2, velocity_sigma_mps ** 2
    return ((p, 0.0, 0.0, 0.0), (0.0, p, 0.0, 0.0), (0.0, 0.0, v, 0.0), (0.0, 0.0, 0.0, v))


def run_encounter(interp: ColregsInterpreter, own: Mover, targets: Sequence[Mover], *, duration_s: float,
                  period_s: float = 2.4, noise: RadarNoise | None = None,
                  rng: np.random.Generator | None = None) -> list[ColregsUpdate]:
    """Feed the interpreter every ``period_s`` from t = 0 to ``duration_s``; the updates in order."""
    if noise is not None and rng is None:
        raise ValueError("noise needs an rng")
    updates = []
    for k in range(int(duration_s / period_s) + 1):
        t = k * period_s
        tracks = [m.track(i + 1, t) for i, m in enumerate(targets)]
        if noise is not None:
            tracks = [noise.apply(tr, rng) for tr in tracks]
        updates.append(interp.update(own.own_state(t), tracks))
    return updates


def label_sequence(updates: Sequence[ColregsUpdate], track_id: int = 1) -> list[str]:
    """The distinct consecutive labels of one track (e.g. ['SF', 'GW', 'SF'])."""
    seq: list[str] = []
    for u in updates:
        s = u.situations.get(track_id)
        if s is not None and (not seq or seq[-1] != s.label.name):
            seq.append(s.label.name)
    return seq


def count_flips(updates: Sequence[ColregsUpdate], track_id: int = 1) -> int:
    """Number of label changes of one track."""
    return max(len(label_sequence(updates, track_id)) - 1, 0)


def on_collision_course(own: Mover, course_deg: float, speed_mps: float, t_meet_s: float,
                        miss_m: float = 0.0) -> Mover:
    """A target at ``course_deg``/``speed_mps`` that would pass own ship (sailing straight) at ``t_meet_s``
    with miss distance ``miss_m`` (sign: side of the relative track, left positive)."""
    n_o, e_o, chi_o = own.at(t_meet_s)
    chi = math.radians(course_deg)
    vn, ve = speed_mps * math.cos(chi), speed_mps * math.sin(chi)
    dvn, dve = vn - own.speed_mps * math.cos(chi_o), ve - own.speed_mps * math.sin(chi_o)
    rel = math.hypot(dvn, dve)
    off_n, off_e = (-dve / rel * miss_m, dvn / rel * miss_m) if rel > 0.0 else (0.0, 0.0)
    return Mover(n_o + off_n - vn * t_meet_s, e_o + off_e - ve * t_meet_s, course_deg, speed_mps)


#: (course_deg, speed_mps) of the target in :func:`flip_statistics`' encounters; own ship 10 m/s north.
FLIP_ENCOUNTERS = {"head-on": (180.0, 10.0), "crossing": (-90.0, 10.0), "overtaking": (0.0, 4.0)}


def flip_statistics(kind: str, seeds: Sequence[int], config: ColregsConfig, *, noise: RadarNoise | None = None,
                    period_s: float = 2.4) -> list[int]:
    """Label changes per noisy encounter of ``kind`` (a key of FLIP_ENCOUNTERS), one per seed.

    The target meets own ship at t = 400 s with a miss distance drawn per seed in [0, 1200] m, so
    some encounters sit near the d_CPA entry threshold (900 m). Each scan the track gets
    ``noise`` (default: course uniform in +-20 deg, position sigma 6.86 m). A clean encounter
    has 2 changes (SF -> X -> SF) or 0 (stays SF).
    """
    noise = noise or RadarNoise()
    course, speed = FLIP_ENCOUNTERS[kind]
    own = Mover(0.0, 0.0, 0.0, 10.0)
    flips = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        target = on_collision_course(own, course, speed, 400.0, float(rng.uniform(0.0, 1200.0)))
        updates = run_encounter(ColregsInterpreter(config), own, [target], duration_s=800.0, period_s=period_s,
                                noise=noise, rng=rng)
        flips.append(count_flips(updates))
    return flips


@dataclass(frozen=True)
class LabelOnset:
    """When the label of one encounter first appears: the state machine's (eq. 12 entry) and the pure
    function's (first scan giving the machine's label with a risk of collision). Times in seconds before
    the CPA, nan when it never appears; ``pure_steady``: the pure label did not change from its onset
    to the machine's entry."""

    situation: str
    pure_before_cpa_s: float
    pure_range_m: float
    pure_steady: bool
    machine_before_cpa_s: float
    machine_range_m: float


def label_onset(own: Mover, target: Mover, *, t_meet_s: float, detect_range_m: float = 10_000.0,
                period_s: float = 2.4, config: ColregsConfig | None = None) -> LabelOnset:
    """Run an encounter from t = 0 to the CPA time ``t_meet_s``, the target tracked only within
    ``detect_range_m``, and time the first appearance of its label (see :class:`LabelOnset`)."""
    from companion.colregs.situation import classify_encounter

    config = config or ColregsConfig()
    interp = ColregsInterpreter(config)
    rows = []
    for k in range(int(t_meet_s / period_s) + 1):
        t = k * period_s
        tr, o = target.track(1, t), own.own_state(t)
        if math.hypot(tr.north_m - o.north_m, tr.east_m - o.east_m) > detect_range_m:
            continue
        e = classify_encounter(o, tr, config)
        label = interp.update(o, [tr]).situations[1].label.name
        rows.append((t, e.range_m, e.situation.name if e.risk_of_collision else "SF", label))
    entry = next((i for i, row in enumerate(rows) if row[3] != "SF"), None)
    if entry is None:
        return LabelOnset("SF", math.nan, math.nan, False, math.nan, math.nan)
    final = rows[entry][3]
    first = next((i for i, row in enumerate(rows) if row[2] == final), None)
    if first is None:
        return LabelOnset(final, math.nan, math.nan, False, t_meet_s - rows[entry][0], rows[entry][1])
    steady = all(row[2] == final for row in rows[first:entry + 1])
    return LabelOnset(final, t_meet_s - rows[first][0], rows[first][1], steady,
                      t_meet_s - rows[entry][0], rows[entry][1])
