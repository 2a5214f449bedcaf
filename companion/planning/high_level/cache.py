"""Plans kept by their inputs: a campaign's runs of one mission, chart and start share one high-level plan.

Paper I Sec. 3's energy-optimised plan depends only on the mission, the chart, the vessel model, the
planner's configuration, the start state and the known current; its solve (A* guess and the CasADi/IPOPT
OCP) takes seconds. In lock-step, runs with the same inputs (the layers compared on one scenario and
seed, repeated campaign runs) get the plan that was made the first time, without solving again: the
same plan object, so the same result bit for bit, as long as the solve itself is deterministic (it is,
unless IPOPT stops at its CPU-time limit, ``max_cpu_time_s``). Off by default; not for real time.
"""

from __future__ import annotations

import hashlib
import pickle
from collections import OrderedDict

from companion.chart import Chart
from companion.model.vessel_model import VesselModel
from companion.planning.high_level.config import HighLevelConfig
from companion.planning.high_level.plan import HighLevelPlan, plan_mission
from companion.state import Mission, VesselState


def _chart_key(chart: Chart) -> tuple:
    return (tuple((o.name, o.kind, o.polygon.wkb) for o in chart.obstacles),
            None if chart.water is None else chart.water.wkb)


def plan_key(mission: Mission, chart: Chart, model: VesselModel, cfg: HighLevelConfig,
             start: VesselState | None, current_ne: tuple[float, float]) -> str:
    """A digest of everything :func:`plan_mission` reads (floats exactly, by pickling)."""
    blob = pickle.dumps((mission, _chart_key(chart), model.params, cfg, start,
                         (float(current_ne[0]), float(current_ne[1]))), protocol=5)
    return hashlib.sha256(blob).hexdigest()


class PlanCache:
    """:func:`plan_mission` with its results kept by :func:`plan_key` (least recently used dropped)."""

    def __init__(self, max_plans: int = 64):
        if max_plans < 1:
            raise ValueError(f"max_plans must be >= 1, got {max_plans}")
        self.max_plans = max_plans
        self._plans: OrderedDict[str, HighLevelPlan] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._plans)

    def plan(self, mission: Mission, chart: Chart, model: VesselModel, cfg: HighLevelConfig, *,
             start: VesselState | None = None, current_ne: tuple[float, float] = (0.0, 0.0)) -> HighLevelPlan:
        """The plan of these inputs: kept, or made now and kept."""
        key = plan_key(mission, chart, model, cfg, start, current_ne)
        if key in self._plans:
            self.hits += 1
            self._plans.move_to_end(key)
            return self._plans[key]
        self.misses += 1
        plan = plan_mission(mission, chart, model, cfg, start=start, current_ne=current_ne)
        self._plans[key] = plan
        while len(self._plans) > self.max_plans:
            self._plans.popitem(last=False)
        return plan
