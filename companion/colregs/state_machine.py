"""The per-obstacle COLREGs state machine (Paper I Sec. 4.2.1; transitions per DESIGN.md).

States SF, OT, HO, GW, SO, EM. From SF the machine enters

- EM when the geometric situation is GW or HO and the EM entry criterion
  holds (t_crit < t_crit_enter and t_CPA > 0, eq. 12); EM is checked first,
  it is the more urgent label;
- otherwise X in {OT, HO, GW, SO} when the geometric situation is X and X's
  entry criterion holds (d_CPA < d_enter and t_CPA in [t_lo, t_hi], eq. 12).

A non-SF state stays until its exit criterion (eq. 13) holds, then returns to
SF; at most one transition per evaluation, so any other state is entered at
the earliest on the next evaluation. The exit thresholds differ from the entry
ones (hysteresis). Our addition (the paper is silent): the exit criterion must
have held at every evaluation over ``exit_confirm_s`` before the machine
leaves the state, so one noisy estimate does not end a situation (0: the
paper's machine exactly). With ``hysteresis=False`` exit is the plain, immediate
negation of entry, which is only there to measure what the hysteresis buys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.colregs.config import CRITERIA_STATES, ColregsConfig, StateCriteria
from companion.colregs.geometry import Situation


@dataclass(frozen=True)
class Thresholds:
    """Everything the machines need, resolved once from a :class:`ColregsConfig`."""

    criteria: dict[Situation, StateCriteria]
    t_crit_em_enter_s: float
    t_crit_em_exit_s: float
    exit_confirm_s: float = 0.0

    @classmethod
    def from_config(cls, config: ColregsConfig) -> Thresholds:
        crit = {Situation[name]: config.criteria(name) for name in CRITERIA_STATES}
        em_exit, confirm = config.t_crit_em_exit_s, config.exit_confirm_s
        if not config.hysteresis:
            crit = {s: StateCriteria(c.d_cpa_enter_m, c.d_cpa_enter_m, c.t_cpa_enter_s, c.t_cpa_enter_s)
                    for s, c in crit.items()}
            em_exit, confirm = config.t_crit_em_enter_s, 0.0
        return cls(criteria=crit, t_crit_em_enter_s=config.t_crit_em_enter_s, t_crit_em_exit_s=em_exit,
                   exit_confirm_s=confirm)


def entry_criterion(c: StateCriteria, d_cpa_m: float, t_cpa_s: float) -> bool:
    """Paper I eq. 12 for SO/OT/GW/HO."""
    return d_cpa_m < c.d_cpa_enter_m and c.t_cpa_enter_s[0] <= t_cpa_s <= c.t_cpa_enter_s[1]


def exit_criterion(c: StateCriteria, d_cpa_m: float, t_cpa_s: float) -> bool:
    """Paper I eq. 13 for SO/OT/GW/HO."""
    return d_cpa_m >= c.d_cpa_exit_m or not c.t_cpa_exit_s[0] <= t_cpa_s <= c.t_cpa_exit_s[1]


def em_entry_criterion(th: Thresholds, t_crit_s: float, t_cpa_s: float) -> bool:
    """Paper I eq. 12 for EM."""
    return t_crit_s < th.t_crit_em_enter_s and t_cpa_s > 0.0


def em_exit_criterion(th: Thresholds, t_crit_s: float, t_cpa_s: float) -> bool:
    """Paper I eq. 13 for EM."""
    return t_crit_s >= th.t_crit_em_exit_s or t_cpa_s <= 0.0


class SituationMachine:
    """One obstacle's machine. ``step`` returns the new state if it changed, else None."""

    __slots__ = ("thresholds", "state", "since_s", "exiting_since_s")

    def __init__(self, thresholds: Thresholds, time_s: float = -math.inf) -> None:
        self.thresholds = thresholds
        self.state = Situation.SF
        self.since_s = time_s
        self.exiting_since_s: float | None = None  # first evaluation of the current run of exit criteria

    def step(self, time_s: float, geometric: Situation, d_cpa_m: float, t_cpa_s: float,
             t_crit_s: float, hold: bool = False) -> Situation | None:
        """``hold``: the state may not be left at this evaluation whatever the exit criterion says (the
        interpreter's Rule 13(d): an overtaking vessel not yet finally past and clear)."""
        th = self.thresholds
        state = self.state
        if state is Situation.SF:
            new = self._entered(geometric, d_cpa_m, t_cpa_s, t_crit_s)
        else:
            if state is Situation.EM:
                leaving = em_exit_criterion(th, t_crit_s, t_cpa_s)
            else:
                leaving = exit_criterion(th.criteria[state], d_cpa_m, t_cpa_s) and not hold
            if not leaving:
                self.exiting_since_s = None
                return None
            if self.exiting_since_s is None:
                self.exiting_since_s = time_s
            if time_s - self.exiting_since_s < th.exit_confirm_s:
                return None
            new = Situation.SF
        if new is None:
            return None
        self.state = new
        self.since_s = time_s
        self.exiting_since_s = None
        return new

    def _entered(self, geometric: Situation, d_cpa_m: float, t_cpa_s: float, t_crit_s: float) -> Situation | None:
        th = self.thresholds
        if geometric in (Situation.GW, Situation.HO) and em_entry_criterion(th, t_crit_s, t_cpa_s):
            return Situation.EM
        if geometric is Situation.SF:
            return None
        return geometric if entry_criterion(th.criteria[geometric], d_cpa_m, t_cpa_s) else None
