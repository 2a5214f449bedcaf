"""Score each encounter of a long multi-vessel run from when it begins (pure numpy).

companion/scenario/scoring.py judges an encounter from the first sample of the arrays it is given: the
nominal course and speed are the own ship's over the first seconds, and every later course change counts
as a manoeuvre. In a run that meets several vessels one after the other along a planned route (Paper I
scenario 2, the demo's harbour approach) the first seconds are long before most encounters, and the
route's own bends (the high-level plan round an island) would count as turns for a vessel met ten minutes
later. Here each vessel's encounter starts where the COLREGs interpreter would enter its situation, Paper I
eq. 12: predicted d_CPA below ``d_cpa_m`` and 0 <= t_CPA <= ``t_cpa_s`` (straight lines from the true
states, eqs. 9-10), in the episode (entry to the exit of eq. 13) that holds the closest approach, and is
scored on the run from there on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from companion.colregs.cpa import distance_at, time_to_cpa
from companion.scenario.scoring import (
    Encounter,
    RunScore,
    ScoringConfig,
    classify_start,
    released_times,
    route_course,
    score_encounter,
)


def encounter_start(own: np.ndarray, target: np.ndarray, *, d_cpa_m: float = 900.0, t_cpa_s: float = 270.0,
                    d_exit_m: float = 2000.0, t_exit_s: tuple[float, float] = (-20.0, 290.0)) -> int:
    """Sample index at which the encounter with ``target`` (T, 4) against ``own`` (T, 4) (rows north, east,
    course, speed) begins: the entry (eq. 12: d_CPA < ``d_cpa_m``, 0 <= t_CPA <= ``t_cpa_s``) of the episode
    that holds the closest approach, an episode ending at the exit of eq. 13 (d_CPA >= ``d_exit_m`` or t_CPA
    outside ``t_exit_s``; the thresholds of config/colregs.yaml). An entry that exits again before the
    closest approach (a transient, e.g. while the own ship manoeuvres for another vessel) does not start it.
    0 if the criterion never holds (the whole run is the encounter)."""
    own, target = np.asarray(own, dtype=float), np.asarray(target, dtype=float)
    dn, de = target[:, 0] - own[:, 0], target[:, 1] - own[:, 1]
    dvn = target[:, 3] * np.cos(target[:, 2]) - own[:, 3] * np.cos(own[:, 2])
    dve = target[:, 3] * np.sin(target[:, 2]) - own[:, 3] * np.sin(own[:, 2])
    t = time_to_cpa(dn, de, dvn, dve)
    d = distance_at(dn, de, dvn, dve, t)
    entry = (d < d_cpa_m) & (t >= 0.0) & (t <= t_cpa_s)
    leave = (d >= d_exit_m) | (t < t_exit_s[0]) | (t > t_exit_s[1])
    k_cpa = int(np.argmin(np.hypot(dn, de)))
    start, inside, last = None, False, None
    for k in range(len(t)):  # the state machine of Paper I Fig. 4 reduced to in / out (eqs. 12-13)
        if not inside and entry[k]:
            inside, start = True, k
        elif inside and leave[k]:
            inside = False
        if start is not None and k <= k_cpa:
            last = start  # the episode under way (or last begun) at the closest approach
    return int(last) if last is not None else 0


def score_from_entry(t_s: np.ndarray, own: np.ndarray, traffic: np.ndarray, cfg: ScoringConfig, *,
                     names: Sequence[str], encounters: Sequence[Encounter | None],
                     d_cpa_m: float = 900.0, t_cpa_s: float = 270.0, earliest_s: float | None = None,
                     route_ne: np.ndarray | None = None) -> tuple[RunScore, list[float]]:
    """:func:`companion.scenario.scoring.score_run`, each target from its :func:`encounter_start` (not before
    ``earliest_s``: e.g. when the own ship is under way); the score and the start times (s). A stand-on
    encounter's duty ends where own ship must keep out of the way of another vessel (``released_times``).
    ``route_ne`` (P, 2): own ship's route; course changes are measured from it (``route_course``)."""
    k0 = 0 if earliest_s is None else int(np.searchsorted(t_s, earliest_s))
    ks = [min(encounter_start(own[k0:], traffic[i, k0:], d_cpa_m=d_cpa_m, t_cpa_s=t_cpa_s) + k0, len(t_s) - 2)
          for i in range(traffic.shape[0])]
    encs = [encounters[i] or classify_start(own[k], traffic[i, k]) for i, k in enumerate(ks)]
    released = released_times(t_s[k0:], own[k0:], traffic[:, k0:], encs, cfg)
    route = route_course(route_ne, own[:, :2]) if route_ne is not None else None
    out = [score_encounter(t_s[k:], own[k:], traffic[i, k:], cfg, encounter=encs[i], index=i, name=names[i],
                           released_s=released[i], route_course_rad=None if route is None else route[k:])
           for i, k in enumerate(ks)]
    starts = [float(t_s[k]) for k in ks]
    return RunScore(tuple(out)), starts
