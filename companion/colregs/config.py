"""Configuration of the COLREGs interpreter: Paper I Table 2 thresholds and Fig. 5 angles (the Rules 13-15
boundaries, companion.colregs.geometry).

Degrees, metres and seconds at this edge; :meth:`ColregsConfig.theta_rad` hands
the angles inward in radians. Load with
``companion.config.load(CONFIG_DIR / "colregs.yaml", ColregsConfig, section="colregs")``
or :func:`load_colregs_config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from companion.config import CONFIG_DIR, load, param

#: States with d_CPA / t_CPA entry and exit criteria (Paper I eqs. 12-13).
CRITERIA_STATES = ("SO", "OT", "GW", "HO")


@dataclass(frozen=True)
class StateOverride:
    """Per-state thresholds replacing the common ones (Paper I allows them, eqs. 12-13; None: common)."""

    d_cpa_enter_m: float | None = param(None, min=0.0, doc="d_CPA entry threshold for this state")
    d_cpa_exit_m: float | None = param(None, min=0.0, doc="d_CPA exit threshold for this state")
    t_cpa_enter_s: tuple[float, float] | None = param(None, doc="t_CPA entry window for this state")
    t_cpa_exit_s: tuple[float, float] | None = param(None, doc="t_CPA exit window for this state")


@dataclass(frozen=True)
class StateCriteria:
    """Resolved entry/exit thresholds of one state (eq. 12: d < d_enter and t in window; eq. 13 its negation
    with the exit thresholds)."""

    d_cpa_enter_m: float
    d_cpa_exit_m: float
    t_cpa_enter_s: tuple[float, float]
    t_cpa_exit_s: tuple[float, float]

    def __post_init__(self) -> None:
        lo_in, hi_in = self.t_cpa_enter_s
        lo_out, hi_out = self.t_cpa_exit_s
        if not lo_in <= hi_in or not lo_out <= hi_out:
            raise ValueError(f"t_CPA windows must be [low, high]: enter {self.t_cpa_enter_s}, exit {self.t_cpa_exit_s}")
        if self.d_cpa_exit_m < self.d_cpa_enter_m or lo_out > lo_in or hi_out < hi_in:
            raise ValueError(
                "exit thresholds must enclose the entry thresholds (hysteresis): "
                f"d_CPA enter {self.d_cpa_enter_m} / exit {self.d_cpa_exit_m}, "
                f"t_CPA enter {self.t_cpa_enter_s} / exit {self.t_cpa_exit_s}")


@dataclass(frozen=True)
class ColregsConfig:
    """Paper I Table 2 (state machine rows), Fig. 5 angles, and the choices the paper leaves open."""

    d_cpa_enter_m: float = param(900.0, min=0.0, doc="d_CPA entry criterion (Table 2)")
    d_cpa_exit_m: float = param(2000.0, min=0.0, doc="d_CPA exit criterion (Table 2)")
    t_cpa_enter_s: tuple[float, float] = param((0.0, 270.0), doc="t_CPA entry window [low, high] (Table 2)")
    t_cpa_exit_s: tuple[float, float] = param((-20.0, 290.0), doc="t_CPA exit window [low, high] (Table 2)")
    t_crit_em_enter_s: float = param(20.0, min=0.0, doc="EM entry: t_crit below this (Table 2)")
    t_crit_em_exit_s: float = param(25.0, min=0.0, doc="EM exit: t_crit at or above this (Table 2)")
    d_crit_m: float = param(225.0, min=0.0, doc="critical distance of eq. 11 (not in the paper: mid-level "
                            "ellipse semi-minor axis y_a of Table 2)")
    theta_1_deg: float = param(22.5, min=0.0, max=180.0, doc="Fig. 5 theta_1: head-on when the courses are "
                               "reciprocal within this (Rule 14; 6 = the court-decision reading)")
    theta_2_deg: float = param(90.0, min=0.0, max=180.0, doc="Fig. 5 theta_2, the beam: head-on needs each vessel "
                               "within this of the other's bow")
    theta_3_deg: float = param(112.5, min=0.0, max=180.0, doc="Fig. 5 theta_3: overtaking when more than this off "
                               "the overtaken vessel's bow (Rule 13(b): 22.5 abaft her beam)")
    cpa_epsilon_m2ps2: float = param(1e-6, min=0.0, doc="epsilon of eq. 9")
    min_relative_speed_mps: float = param(0.25, min=0.0, doc="relative speed below which t_CPA = inf (issue 14)")
    min_target_speed_mps: float = param(0.25, min=0.0, doc="below this a target's course is undefined and "
                                        "taken as own course (a stopped vessel is overtaken)")
    course_doubt_sigmas: float = param(2.0, min=0.0, doc="Rule 14(c) doubt: the head-on course test is widened by "
                                       "this many standard deviations of the track's course (from its velocity "
                                       "covariance; not in the paper: 0 = the paper's crisp test)")
    course_doubt_max_deg: float = param(45.0, min=0.0, max=90.0, doc="cap on that widening (deg): at most "
                                        "this much beyond theta_1 is read as head-on")
    exit_confirm_s: float = param(10.0, min=0.0, doc="exit criterion must hold this long before leaving a "
                                  "state (not in the paper: our anti-chattering choice; 0 = the paper's machine)")
    hysteresis: bool = param(True, doc="false: exit = not entry (for measuring chattering only)")
    ot_clear_range_m: float = param(600.0, min=0.0,
                                    doc="Rule 13(d): OT with own ship overtaking is not left closer than this "
                                        "(finally past and clear); 0 = the paper's exit criterion alone")
    per_state: dict[str, StateOverride] = param({}, doc="per-state overrides, keys SO/OT/GW/HO")

    def __post_init__(self) -> None:
        if not 0.0 < self.theta_1_deg < self.theta_2_deg < self.theta_3_deg < 180.0:
            raise ValueError(f"need 0 < theta_1 < theta_2 < theta_3 < 180 deg, got "
                             f"{self.theta_1_deg}, {self.theta_2_deg}, {self.theta_3_deg}")
        if self.theta_1_deg + self.theta_3_deg > 180.0:
            raise ValueError("theta_1 + theta_3 must not exceed 180 deg (course sectors would overlap)")
        if self.t_crit_em_exit_s < self.t_crit_em_enter_s:
            raise ValueError(f"t_crit EM exit ({self.t_crit_em_exit_s}) must be >= entry ({self.t_crit_em_enter_s})")
        unknown = sorted(set(self.per_state) - set(CRITERIA_STATES))
        if unknown:
            raise ValueError(f"per_state keys must be among {list(CRITERIA_STATES)}, got {unknown}")
        for name in CRITERIA_STATES:
            self.criteria(name)  # validates every resolved set

    def theta_rad(self) -> tuple[float, float, float]:
        """(theta_1, theta_2, theta_3) in radians."""
        return (math.radians(self.theta_1_deg), math.radians(self.theta_2_deg), math.radians(self.theta_3_deg))

    def criteria(self, state: str) -> StateCriteria:
        """The thresholds of ``state`` (SO/OT/GW/HO): the common ones (eqs. 14-15) unless overridden."""
        o = self.per_state.get(state, StateOverride())
        return StateCriteria(
            d_cpa_enter_m=self.d_cpa_enter_m if o.d_cpa_enter_m is None else o.d_cpa_enter_m,
            d_cpa_exit_m=self.d_cpa_exit_m if o.d_cpa_exit_m is None else o.d_cpa_exit_m,
            t_cpa_enter_s=self.t_cpa_enter_s if o.t_cpa_enter_s is None else o.t_cpa_enter_s,
            t_cpa_exit_s=self.t_cpa_exit_s if o.t_cpa_exit_s is None else o.t_cpa_exit_s,
        )


def load_colregs_config(path: str | Path | None = None) -> ColregsConfig:
    """Section ``colregs`` of ``path`` (default ``config/colregs.yaml``)."""
    return load(path or CONFIG_DIR / "colregs.yaml", ColregsConfig, section="colregs")
