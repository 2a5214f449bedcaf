"""A high-level plan the boat cannot rejoin on her side of an island is planned again from where she is: the
mid level's relative tracking (time_offset, the nearest point of the plan) would otherwise follow a reference
across the island, and its plans crawl (the demo: 2.3-3 m/s for 500 s west of Storholmen)."""

from __future__ import annotations

from types import SimpleNamespace

from companion.chart import Chart
from companion.core import AutonomyCore
from companion.planning.guidance import DesiredTrajectory
from companion.planning.handover import rejoin_blocked

#: an island 400 m square, centred 1 km north; the plan passes east of it
ISLAND = Chart.from_polygons_ne([[(800.0, -200.0), (800.0, 200.0), (1200.0, 200.0), (1200.0, -200.0)]])
EAST_OF_IT = DesiredTrajectory.from_waypoints([(0.0, 0.0), (600.0, 400.0), (1400.0, 400.0), (2000.0, 0.0)], 6.0)


def test_rejoin_is_blocked_only_from_the_far_side_of_the_island():
    land = ISLAND.blocked(0.0)
    assert rejoin_blocked(EAST_OF_IT, 1000.0, -400.0, land)  # west of the island: the plan is across it
    assert not rejoin_blocked(EAST_OF_IT, 1000.0, 600.0, land)  # east of the plan: open water between
    assert not rejoin_blocked(EAST_OF_IT, 300.0, -300.0, land)  # south-west, before the island: clear
    assert not rejoin_blocked(EAST_OF_IT, 1000.0, -400.0, Chart().blocked(0.0))  # no chart


def _core(north, east, held=None):
    said = []
    core = SimpleNamespace(_own=SimpleNamespace(north_m=north, east_m=east), _high_plan=object(),
                           _nominal=EAST_OF_IT, chart=ISLAND, _land=None, _plan_version=3, _high_done=3, _high_held=held,
                           _status=lambda sev, text, now: said.append(text))
    return core, said


def test_the_core_replans_once_from_the_far_side_and_tells_the_operator():
    core, said = _core(1000.0, -400.0)
    AutonomyCore._replan_if_cut_off(core, 120.0)
    assert core._plan_version == 4 and said == ["high level: re-planning from here, the plan is across land"]
    AutonomyCore._replan_if_cut_off(core, 180.0)  # the re-plan is pending: no second one
    assert core._plan_version == 4 and len(said) == 1


def test_no_replan_on_the_plan_s_side_or_while_standing_on():
    core, said = _core(1000.0, 600.0)
    AutonomyCore._replan_if_cut_off(core, 120.0)
    assert core._plan_version == 3 and not said
    core, said = _core(1000.0, -400.0, held="standing on for 1 (Rule 17)")  # Rule 17(a)(i): no route change
    AutonomyCore._replan_if_cut_off(core, 120.0)
    assert core._plan_version == 3 and not said
