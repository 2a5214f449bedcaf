"""The generated encounters' geometry against independent statements (no simulation)."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from companion.campaign.generators import SECTORS, collision_course_speed, draw_target, encounter_geometry
from companion.campaign.plan import plan
from companion.campaign.spec import Encounters, Generator, load_campaign
from companion.colregs import Duty, Situation, classify_encounter
from companion.config import ConfigError
from companion.state import Track, VesselState

ENC = Encounters(own_speed_mps=5.0, range_m=2000.0, max_time_to_cpa_s=300.0)


def _cpa(n, e, course_deg, speed, own_speed=5.0):
    """Straight-line CPA (time, distance) of a target against own ship sailing north from the origin."""
    c = math.radians(course_deg)
    p = np.array([n, e])
    v = np.array([speed * math.cos(c) - own_speed, speed * math.sin(c)])
    t = -float(p @ v) / float(v @ v)
    return t, float(np.linalg.norm(p + v * t))


def test_head_on_is_dead_ahead_on_a_reciprocal_course_and_meets_at_the_planned_time():
    g = encounter_geometry(0.0, 180.0, free_speed_mps=4.0, cpa_offset_m=0.0, enc=ENC)
    assert abs(g.initial_bearing_deg) < 1e-6 and g.course_deg == pytest.approx(180.0)
    assert g.north_m == pytest.approx(2000.0) and g.east_m == pytest.approx(0.0, abs=1e-9)
    t, d = _cpa(g.north_m, g.east_m, g.course_deg, g.speed_mps)
    assert d == pytest.approx(0.0, abs=1e-6) and t == pytest.approx(2000.0 / 9.0)
    assert g.encounter == "head-on"


@pytest.mark.parametrize("bearing, course", [(45.0, 270.0), (-60.0, 100.0), (120.0, 330.0), (10.0, 200.0)])
def test_the_collision_course_keeps_a_constant_bearing(bearing, course):
    u = collision_course_speed(bearing, course, 5.0, 3.0)
    b, c = math.radians(bearing), math.radians(course)
    p0 = 1500.0 * np.array([math.cos(b), math.sin(b)])
    rel = u * np.array([math.cos(c), math.sin(c)]) - np.array([5.0, 0.0])
    brg = [math.degrees(math.atan2(*(p0 + rel * t)[::-1])) for t in (0.0, 50.0, 100.0)]
    assert np.allclose(brg, bearing, atol=1e-6)  # constant bearing ...
    assert np.linalg.norm(p0 + rel * 100.0) < 1500.0  # ... and decreasing range


def test_an_opening_geometry_has_no_collision_course():
    assert collision_course_speed(0.0, 0.0, 5.0, 6.0) is None  # ahead, same course, faster: opening
    assert collision_course_speed(90.0, 90.0, 5.0, 3.0) is None  # abeam, sailing away


@pytest.mark.parametrize("offset", [-100.0, 60.0])
def test_the_cpa_offset_is_the_straight_line_cpa_on_the_named_side(offset):
    g = encounter_geometry(60.0, 270.0, free_speed_mps=3.0, cpa_offset_m=offset, enc=ENC)
    t, d = _cpa(g.north_m, g.east_m, g.course_deg, g.speed_mps)
    assert d == pytest.approx(abs(offset), abs=1e-6) and t == pytest.approx(g.time_to_cpa_s)
    c = math.radians(g.course_deg)
    east_at_cpa = g.east_m + g.speed_mps * math.sin(c) * t  # own ship is at east 0 then
    assert math.copysign(1.0, east_at_cpa) == math.copysign(1.0, offset)  # + passes on our starboard side


# the rule's own statement of each type, independent of the generator's sectors
def _rules_statement(kind, beta, alpha, u_t, u_o=5.0):
    beta, alpha = (beta + 180) % 360 - 180, (alpha + 180) % 360 - 180
    if kind == "head-on":  # nearly reciprocal, dead ahead (Rule 14)
        return abs(beta) < 10 and abs(abs(alpha) - 180) < 10
    if kind == "crossing-give-way":  # on our starboard side, forward of her beam (Rule 15)
        return 0 < beta < 112.5 and alpha < 0
    if kind == "crossing-stand-on":  # on our port side (Rule 17)
        return -112.5 < beta < 0 and alpha > 0
    if kind == "overtaking":  # she is ahead, same way, slower: we come up from more than 22.5 abaft her beam
        return abs(beta) < 22.5 and abs(alpha) < 67.5 and u_t < u_o
    if kind == "overtaken":  # she comes up from abaft our beam, faster
        return abs(beta) > 112.5 and abs(alpha) < 67.5 and u_t > u_o
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", list(SECTORS))
def test_every_drawn_case_is_labelled_its_type_by_the_rules_and_by_the_interpreter(kind):
    rng = np.random.default_rng(3)
    gen = Generator(kind="encounters", cpa_offset_m=(-80.0, 0.0, 80.0))
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    words = {"head-on": Situation.HO, "crossing-give-way": Situation.GW, "crossing-stand-on": Situation.SO,
             "overtaking": Situation.OT, "overtaken": Situation.OT}
    for _ in range(25):
        g = draw_target(kind, rng, gen, ENC)
        assert _rules_statement(kind, g.initial_bearing_deg, g.relative_course_deg, g.speed_mps), g
        c = math.radians(g.course_deg)
        enc = classify_encounter(own, Track(1, 0.0, g.north_m, g.east_m, g.speed_mps * math.cos(c),
                                            g.speed_mps * math.sin(c)))
        assert enc.situation is words[kind]
        if kind.startswith("overtak"):
            assert enc.overtaking is (kind == "overtaking")
            assert enc.duty is (Duty.GIVE_WAY if kind == "overtaking" else Duty.STAND_ON)


def test_the_written_scenario_files_carry_the_label_of_their_name(tmp_path):
    camp = tmp_path / "c.yaml"
    camp.write_text(yaml.safe_dump({
        "name": "geo", "configurations": [{"name": "a"}, {"name": "b", "layers": "mid"}],
        "seeds": {"first": 5, "count": 2},
        "generators": [{"kind": "single", "bearing_deg": [-60, 0, 60, 180], "course_deg": [0, 90, 180, 270],
                        "speed_mps": [2.0, 8.0]}],
        "variations": {"radar_noise_m": [5.0, 10.0]}}))
    tasks, skipped = plan(load_campaign(camp), tmp_path / "out")
    files = sorted({Path(t.scenario_file) for t in tasks})
    assert len(tasks) == len(files) * 2 * 2 and skipped["0:single"] > 0
    assert len({t.key for t in tasks}) == len(tasks)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    kinds = set()
    for f in files:
        sc = yaml.safe_load(f.read_text())
        t = sc["traffic"][0]
        c = math.radians(t["course_deg"])
        enc = classify_encounter(own, Track(1, 0.0, t["north_m"], t["east_m"], t["speed_mps"] * math.cos(c),
                                            t["speed_mps"] * math.sin(c)))
        name = {Situation.HO: "head-on", Situation.GW: "crossing-give-way", Situation.SO: "crossing-stand-on",
                Situation.OT: "overtaking" if enc.overtaking else "overtaken"}[enc.situation]
        assert sc["name"].startswith(name + "-"), (sc["name"], name)
        kinds.add(name)
        assert sc["sensors"]["radar"]["position_std_m"] in (5.0, 10.0)
    assert {"head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken"} <= kinds
    again, _ = plan(load_campaign(camp), tmp_path / "elsewhere")
    assert [t.key for t in again] == [t.key for t in tasks]  # keys do not depend on where the store is


def test_a_bad_campaign_file_names_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nconfigurations: [{name: a, layer: mpc}]\ngenerators: [{kind: folder, path: .}]\n")
    with pytest.raises(ConfigError, match=r"configurations\[0\]\.layer"):
        load_campaign(bad)
    bad.write_text("name: x\nconfigurations: [{name: a}]\ngenerators: [{kind: single, bearing: [0]}]\n")
    with pytest.raises(ConfigError, match="did you mean 'bearing_deg'"):
        load_campaign(bad)


def test_a_folder_of_maritime_schema_files_becomes_scenario_files_with_their_targets(tmp_path):
    import json

    from companion.config import CONFIG_DIR
    from companion.scenario.maritime_schema import ENCOUNTER_TO_COLREGS, encounter_types

    src = CONFIG_DIR / "scenarios" / "maritime-schema"
    camp = tmp_path / "c.yaml"
    camp.write_text(yaml.safe_dump({"name": "f", "configurations": [{"name": "a"}],
                                    "generators": [{"kind": "folder", "path": str(src), "glob": "*.json",
                                                    "duration_s": 120}]}))
    tasks, _ = plan(load_campaign(camp), tmp_path / "out")
    assert len(tasks) == len(list(src.glob("*.json"))) == 5
    for t in tasks:
        data = json.loads((src / f"{t.case_id.removesuffix('-g0')}.json").read_text())
        sc = yaml.safe_load(Path(t.scenario_file).read_text())
        assert sc["duration_s"] == 120
        assert [v["colregs"] for v in sc["traffic"]] == [ENCOUNTER_TO_COLREGS[w] for w in encounter_types(data)]


def test_a_slow_overtaker_under_the_t_cpa_cap_is_skipped_when_it_would_start_in_contact():
    """encounters-1000's one collision (overtaken-g1-0029): bearing 176.6 deg, course 359.93 deg closes at
    0.10 m/s, so the 186 s t_CPA cap starts her 18.6 m astern, inside the radar's 20 m minimum range (never
    tracked) and in contact with a 20 m hull. With ``min_range_m`` such draws are skipped."""
    enc = Encounters(own_speed_mps=5.0, range_m=1800.0, max_time_to_cpa_s=186.0)
    g = encounter_geometry(176.6, 359.93, free_speed_mps=9.0, cpa_offset_m=0.0, enc=enc)
    assert g is not None and math.hypot(g.north_m, g.east_m) < 20.0  # the default: the artifact is possible
    safe = Encounters(own_speed_mps=5.0, range_m=1800.0, max_time_to_cpa_s=186.0, min_range_m=250.0)
    assert encounter_geometry(176.6, 359.93, free_speed_mps=9.0, cpa_offset_m=0.0, enc=safe) is None
    rng = np.random.default_rng(3)
    for _ in range(50):  # every draw of the type then starts at least that far off
        g = draw_target("overtaken", rng, Generator(kind="encounters"), safe)
        assert math.hypot(g.north_m, g.east_m) >= 250.0
