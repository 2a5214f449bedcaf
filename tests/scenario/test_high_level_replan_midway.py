"""A high-level re-plan under way (a chart update mid-mission) plans from the boat through the waypoints still
to sail, not the whole mission: handed the passed ones, the plan led back through them."""

from __future__ import annotations

import dataclasses

import numpy as np

from companion.config import CONFIG_DIR
from companion.scenario import runner
from companion.scenario.format import load_scenario


def test_a_chart_update_after_the_first_corner_replans_the_remaining_leg_only():
    sc = load_scenario(CONFIG_DIR / "scenarios" / "paper-c-midlevel.yaml")  # (0,0) -> (2500,0) -> (2500,4500)
    sc = dataclasses.replace(sc, duration_s=420.0, layers="full")
    missions, replan_at = [], 330.0

    def prepare(core):
        plan, truth = core.plan_mission, core.truth_tracks

        def recording(mission, *args, **kw):
            missions.append([(w.north_m, w.east_m) for w in mission.waypoints])
            return plan(mission, *args, **kw)

        def tracks(now):
            if now >= replan_at and len(missions) == 1:  # the chart again, as a new upload would bring it
                core.set_chart(core.chart, now, short_term_margin_m=sc.chart.padding_m, cell_m=sc.chart.cell_m,
                               mid_ellipses=core.static_ellipses)
            return truth(now)

        core.plan_mission, core.truth_tracks = recording, tracks

    log = runner.run(sc, prepare=prepare)
    assert len(missions) == 2
    assert missions[0][0] == (0.0, 0.0) and missions[1] == [(2500.0, 4500.0)]  # only the leg still to sail
    after = log.own[log.times_s >= replan_at + 10.0]
    assert np.all(np.diff(after[:, 1]) > -0.5)  # east-bound on the second leg: no turn back to the first corner
    assert after[-1, 1] > after[0, 1] + 500.0
