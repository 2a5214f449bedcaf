"""The mid level as a layer: the COLREGs interpreter and the planner evaluated at the same instant,
every ``period_s`` (Paper I Sec. 6.1: every 60 s, six 10 s steps of each plan executed).

Pure: the caller passes the time; :meth:`MidLevelLayer.due` says when the next run is.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from companion.colregs.config import ColregsConfig
from companion.colregs.geometry import Situation
from companion.colregs.interpreter import ColregsInterpreter, ColregsUpdate
from companion.model.steady_state import SteadyStateEnvelope
from companion.planning.ellipse import EllipticObstacle
from companion.planning.guidance import DesiredTrajectory
from companion.planning.mid_level.config import MidLevelConfig
from companion.planning.mid_level.planner import MidLevelPlanner, MidLevelResult
from companion.planning.mid_level.roles import labels_of, no_port_turn_until, stand_on_until
from companion.state import Track, VesselState


@dataclasses.dataclass(frozen=True)
class MidLevelStep:
    """One run: the planner's result and the interpreter's update it used."""

    result: MidLevelResult
    colregs: ColregsUpdate | None


class MidLevelLayer:
    def __init__(self, config: MidLevelConfig, envelope: SteadyStateEnvelope,
                 colregs: ColregsConfig | None = None):
        self.config = config
        self.planner = MidLevelPlanner(config, envelope)
        self.interpreter = ColregsInterpreter(colregs)
        self.next_run_s = -math.inf
        self.last: MidLevelStep | None = None

    def due(self, time_s: float) -> bool:
        return time_s >= self.next_run_s - 1e-9

    def label_news(self, update: ColregsUpdate) -> str | None:
        """:func:`label_news` against this layer's last run, as ``config.replan_on_label`` asks (None if fixed)."""
        mode = self.config.replan_on_label
        if mode == "fixed":
            return None
        return label_news(update, self.last.colregs if self.last is not None else None, new_tracks_only=mode == "new-track")

    def trajectory(self, nominal: DesiredTrajectory) -> DesiredTrajectory:
        """What the short-term layer follows now: the last run's trajectory, or the nominal one."""
        return self.last.result.trajectory if self.last is not None else nominal

    def step(self, own: VesselState, tracks: Sequence[Track], nominal: DesiredTrajectory,
             static: Sequence[EllipticObstacle] = (), current_ned_mps=(0.0, 0.0),
             time_s: float | None = None) -> MidLevelStep:
        t = float(own.time_s if time_s is None else time_s)
        self.next_run_s = t + self.config.period_s
        try:
            update = self.interpreter.update(dataclasses.replace(own, time_s=t), tracks)
        except ValueError as exc:  # non-finite or inconsistent tracks: no new labels, no new plan
            res = self.planner.fallback(t, "bad-input", f"COLREGs interpreter: {exc}", nominal)
            self.last = MidLevelStep(res, None)
            return self.last
        after_s = -self.interpreter.config.criteria("HO").t_cpa_exit_s[0]
        res = self.planner.plan(own, tracks, labels_of(update), nominal, static, current_ned_mps, t,
                                stand_on_until(update.situations, t),
                                no_port_turn_until(update.situations, t, after_s))
        self.last = MidLevelStep(res, update)
        return self.last


def label_news(update: ColregsUpdate, planned: ColregsUpdate | None, new_tracks_only: bool = False) -> str | None:
    """Why a plan made with the labels ``planned`` is out of date, or None: ``update`` (another interpreter's,
    e.g. the core's 1 Hz one) gives a track GW or HO, a label that asks own ship to manoeuvre now (V_GW / V_HO,
    Paper I eqs. 24, 26), which the plan did not have (its label for the track differed, or it had no track;
    ``new_tracks_only``: only the latter, a vessel detected since the plan).
    Not OT: an overtaking develops slowly ("a smaller danger", Paper I Sec. 4.2.2), and a vessel ahead turning
    across the bow is OT for the 1 Hz interpreter half-way through her turn (docs/colregs.md); re-planning then
    would make the mid level's machine latch OT too, where at the 60 s instant the paper's machine gives GW or
    EM (Paper I scenario 3)."""
    before = planned.situations if planned is not None else {}
    for ev in update.events:
        s = ev.situation
        if s is None or s.label not in (Situation.GW, Situation.HO):
            continue
        prev = before.get(ev.track_id)
        if prev is None or (not new_tracks_only and prev.label is not s.label):
            return f"track {ev.track_id} {s.name}"
    return None
