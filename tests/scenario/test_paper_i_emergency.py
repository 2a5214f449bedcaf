"""Paper I scenario 3 (Sec. 6.4, Fig. 11-12) through the core with the full stack, lock-step: the mid level's
state machine, run at its 60 s instants as in the paper (line 4267), labels O1 give-way and O2 emergency
straight from safe; the mid level leaves O2 out of its NLP (eq. 31) and the BC-MPC, not the mid level, turns
to starboard and passes her astern ("left to the BC-MPC algorithm", line 4373).

One 600 s run (the EM state has ended by then), about 15 s of CPU.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.scenario.format import load_scenario, with_overrides
from companion.scenario.report import metrics
from companion.scenario.runner import run

pytestmark = pytest.mark.slow

O1, O2 = 1, 2  # the truth tracks' ids, in the file's order


def _squeeze(seq):
    return [x for i, x in enumerate(seq) if i == 0 or seq[i - 1] != x]


@pytest.fixture(scope="module")
def scn3():
    sc = with_overrides(load_scenario(CONFIG_DIR / "scenarios" / "paper-i-scn3.yaml"), layers="full")
    sc = dataclasses.replace(sc, duration_s=600.0)
    log = run(sc, progress=False)
    return log, metrics(log)


def test_mid_level_labels_give_way_then_emergency_straight_from_safe(scn3):
    log, _ = scn3
    runs = {round(m.time_s): m.result for m in log.mid}
    assert all(r.ok for r in runs.values())
    # no GW / HO label from the 1 Hz interpreter the plan lacked (replan_on_label): Paper I's 60 s cadence
    assert sorted(runs) == list(range(0, 601, 60))
    o1 = [runs[t].roles[O1].label.name for t in sorted(runs)]
    o2 = [runs[t].roles[O2].label.name for t in sorted(runs)]
    assert _squeeze(o1) == ["SF", "GW", "SF"], o1  # Fig. 11B: O1 give-way, handled by the mid level
    assert _squeeze(o2) == ["SF", "EM", "SF"], o2  # O2: SF before her turn (425 s), EM at the next run
    assert runs[420].roles[O2].label.name == "SF" and runs[480].roles[O2].label.name == "EM"  # the 480 s mark
    for t, r in runs.items():  # EM: disregarded by the mid level (no ellipse constraint), eq. 31
        assert r.roles[O2].constrained == (r.roles[O2].label.name != "EM"), t


def test_the_short_term_layer_handles_the_emergency(scn3):
    log, m = scn3
    t = log.times_s
    o2 = m["vessels"][1]
    assert not m["collision"] and not o2["entered_bcmpc_collision_region"]
    assert o2["passed_astern"] and o2["min_distance_m"] > 60.0  # paper 106.6 m, astern
    # the mid level's plan made at 480 s (O2 in EM) keeps the route's course: it does not avoid her ...
    plan = next(r for r in (mm.result for mm in log.mid) if round(r.time_s) == 480)
    window = np.arange(480.0, 510.0, 1.0)
    route_course = math.degrees(float(np.median(plan.trajectory.course(window))))
    assert abs(route_course - 60.0) < 5.0, route_course  # the route: 60 deg
    # ... and followed, it would have passed inside her collision region (D0 reaches 75 m astern, Paper F eq. 33)
    pn, pe, _, _ = plan.trajectory.sample(t[(t >= 480) & (t <= 540)])
    tr = log.traffic[1][(t >= 480) & (t <= 540)]
    followed = np.hypot(pn - tr[:, 0], pe - tr[:, 1]).min()
    assert followed < 75.0 and o2["min_distance_m"] > followed + 20.0, followed
    # the BC-MPC turned own ship to starboard, away from her, before the CPA
    cpa = o2["time_of_cpa_s"]
    course = np.degrees(log.own[(t >= 470) & (t <= cpa), 2])
    assert course.max() - route_course > 20.0


def test_the_operator_interpreter_sees_no_situation_before_the_turns(scn3):
    """The core's 1 Hz interpreter (operator, short-term layer): both vessels SF until they turn (170 s, 425 s),
    as the paper's text has it; it then sees the turns half-way (own ship still abaft their beam: OT)."""
    _, m = scn3
    first = {}
    for e in m["colregs_labels"]:
        first.setdefault(e["track"], e["t"])
    assert first[O1] > 170.0 and first[O2] > 425.0, m["colregs_labels"]
