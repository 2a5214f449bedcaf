"""The autonomy core in lock-step: the same wiring as ``companion run`` (labels to the operator, a failed or
stale short-term layer falls back to the mission leg and says so, mission end holds zero throttle)."""

import numpy as np

from companion.core import LAYER_BCMPC, LAYER_DONE, LAYER_LEG, HighLevelOutcome
from companion.link import reporting
from companion.planning.guidance import DesiredTrajectory
from companion.scenario.format import scenario_from_mapping
from companion.scenario.report import metrics
from companion.scenario.runner import run
from tests.scenario.test_scenario import HEAD_ON as SHORT_HEAD_ON

HEAD_ON = dict(SHORT_HEAD_ON, name="head-on-core", duration_s=150)


def _layers(core, out: list):
    """Record the core's layer at every controller tick."""
    command = core.command

    def observed(state, mission, now):
        cmd = command(state, mission, now)
        out.append((now, core.layer))
        return cmd

    core.command = observed


def test_colregs_labels_reach_the_operator_and_the_report():
    log = run(scenario_from_mapping(HEAD_ON), progress=False)
    texts = [text for _t, _sev, text in log.statuses]
    assert any("HEAD-ON" in t for t in texts), texts
    assert [x["label"] for x in log.labels][:1] == ["HO"]
    assert metrics(log)["colregs_labels"][0]["label"] == "HO"


def test_short_term_failure_falls_back_to_the_leg_and_is_reported_once():
    layers: list = []

    def broken_after_60_s(core):
        _layers(core, layers)
        step = core.short_term.step

        def step_or_fail(state, tracks, traj, t):
            if t >= 60.0:
                raise RuntimeError("injected planner fault")
            return step(state, tracks, traj, t)

        core.short_term.step = step_or_fail

    log = run(scenario_from_mapping(HEAD_ON), progress=False, prepare=broken_after_60_s)
    failures = [(t, s, x) for t, s, x in log.statuses if "failed" in x]
    assert len(failures) == 1 and failures[0][1] == reporting.ERROR and "injected planner fault" in failures[0][2]
    assert failures[0][0] == 60.0
    # the last plan (55 s) is followed until it is plan_max_age_periods (3) periods old, then the leg
    assert {layer for t, layer in layers if 20.0 <= t < 70.0} == {LAYER_BCMPC}
    assert {layer for t, layer in layers if t > 71.0} == {LAYER_LEG}
    assert any("following the mission leg" in x for _t, _s, x in log.statuses)


def test_mission_end_holds_zero_throttle():
    short = dict(HEAD_ON, duration_s=120, traffic=[],
                 own_ship=dict(HEAD_ON["own_ship"], trajectory={"waypoints": [[0, 0], [400, 0]], "speed_mps": 5}))
    layers: list = []
    log = run(scenario_from_mapping(short), progress=False, prepare=lambda core: _layers(core, layers))
    done = [t for t, layer in layers if layer == LAYER_DONE]
    assert done and 60.0 < done[0] < 100.0  # 400 m at 5 m/s, plus the acceptance radius
    assert any("mission complete" in x for _t, _s, x in log.statuses)
    k = int(round(done[0] / 0.1))
    assert (log.reference[k + 1:-1, 0] == 0.0).all()  # zero speed reference from then on
    assert log.own[-1, 3] < 0.5 * log.own[k, 3]  # and the boat coasts down


ISLAND = [[700, -150], [700, 150], [900, 150], [900, -150]]


def test_a_waypoint_on_land_refuses_the_mission_and_the_boat_never_engages():
    on_land = dict(HEAD_ON, duration_s=20, traffic=[], chart={"polygons": [ISLAND]},
                   own_ship=dict(HEAD_ON["own_ship"], trajectory={"waypoints": [[0, 0], [800, 0], [2000, 0]],
                                                                   "speed_mps": 5}))
    log = run(scenario_from_mapping(on_land), progress=False)
    assert log.mission_refused is not None and "waypoint 2 (N 800 m, E 0 m)" in log.mission_refused, log.mission_refused
    assert any("mission refused" in x for _t, _s, x in log.statuses)
    assert not log.plans and (log.reference == 0.0).all()  # nothing planned, nothing followed


def test_full_layers_plan_round_an_island_the_legs_cross():
    """layers full: the high-level plan (A* + energy OCP) is made at engagement and the BC-MPC follows it
    round the island; the straight leg would cross it."""
    sc = dict(HEAD_ON, duration_s=330, traffic=[], layers="full", chart={"polygons": [ISLAND], "padding_m": 100},
              own_ship=dict(HEAD_ON["own_ship"], trajectory={"waypoints": [[0, 0], [1600, 0]], "speed_mps": 5}))
    log = run(scenario_from_mapping(sc), progress=False)
    high = [x for _t, _s, x in log.statuses if x.startswith("high level")]
    assert high and "plan" in high[0], log.statuses
    m = metrics(log)
    traj_e = abs(np.asarray(log.trajectory.east_m)).max()
    assert traj_e > 150.0 + 100.0  # the nominal trajectory leaves the island and its margin aside
    assert m["static_min_distance_m"] > 50.0, m["static_min_distance_m"]  # the boat never near the island
    assert log.own[-1, 0] > 1400.0  # and it got past it towards the goal


class _RouteToPort:
    """A high-level plan stand-in: a route bending 45 deg to port of the leg (what the demo's plan round an
    island did when it arrived late), time-stamped from its release."""

    status, usable = "optimal", True

    def __init__(self, release_s: float):
        self.release_s = release_s

    def summary(self) -> str:
        return "plan ready (test route)"

    def trajectory_at(self, start_time_s: float):
        pts = [(300.0, 0.0), (700.0, -400.0), (3000.0, -400.0)]
        return DesiredTrajectory.from_waypoints(pts, 5.0, start_time_s)


CROSSING_PORT_IGNORES = dict(
    HEAD_ON, name="crossing-port-late-plan", duration_s=300,
    traffic=[{"name": "O1", "colregs": "crossing-port", "behaviour": "ignore", "north_m": 750, "east_m": -600,
              "course_deg": 90, "speed_mps": 4, "length_m": 15}])


def test_a_plan_arriving_while_standing_on_is_held_until_the_stand_on_is_over():
    """Rule 17(a)(i)/(c): a high-level plan that arrives (late) while the own ship stands on for a vessel
    crossing from port must not turn her to port; it is adopted, joined where the boat is, once that is over."""
    seen: dict = {}

    def inject_plan_at_60_s(core):
        update = core.colregs.update

        def update_then_plan(own, tracks):
            out = update(own, tracks)
            if own.time_s >= 60.0 and "so" not in seen:
                seen["so"] = out.stand_on_ids()
                core.on_high_level(HighLevelOutcome(60.0, core._plan_version, _RouteToPort(60.0), None, 50.0))
            return out

        core.colregs.update = update_then_plan

    log = run(scenario_from_mapping(CROSSING_PORT_IGNORES), progress=False, prepare=inject_plan_at_60_s)
    texts = [(t, x) for t, _s, x in log.statuses if x.startswith("high level")]
    assert seen["so"], "the own ship should stand on for O1 when the plan arrives"
    held = [t for t, x in texts if "plan held" in x]
    adopted = [t for t, x in texts if "held plan adopted" in x]
    assert held == [60.0] and adopted and adopted[0] > 100.0, texts
    during = (log.times_s >= 60.0) & (log.times_s < adopted[0])
    # the route is 45 deg to port (at 5 m/s it is 280 m west by 100 s): not followed while standing on
    assert log.own[during, 1].min() > -100.0, log.own[during, 1].min()
    assert metrics(log)["min_distance_m"] > 50.0
    # then the plan is followed (it lies 400 m to port): the boat heads to port from where it was at adoption
    # (how far to starboard the stand-on's Rule 17 action took it depends on the short-term layer)
    k = int(np.searchsorted(log.times_s, adopted[0]))
    assert log.own[-1, 1] < log.own[k, 1] - 150.0, (log.own[k, 1], log.own[-1, 1])


def test_plan_records_say_the_short_term_layer_followed_the_mission_leg():
    """On the mission legs (layers short) every plan record names the nominal as what was followed, with its
    speed: the leg re-timed abeam the boat is still the nominal (a record saying "mid level" here misleads)."""
    plans = []

    def prepare(core):
        record = core.sink.record

        def keep(kind, t, fields):
            if kind == "plan":
                plans.append(fields)
            record(kind, t, fields)

        core.sink.record = keep
        core.sink.recording = True  # the lock-step sink keeps no decision log by default

    run(scenario_from_mapping(dict(HEAD_ON, duration_s=40)), prepare=prepare)
    assert plans and all(p["follows"] == "nominal" for p in plans), [p.get("follows") for p in plans]
    assert all(abs(p["U_follow"] - HEAD_ON["own_ship"]["trajectory"]["speed_mps"]) < 0.01 for p in plans)
