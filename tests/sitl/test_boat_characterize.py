"""The characterisation command: table, turn rates and step-response plots (issue 2 "Must show")."""

import math

import pytest

from companion.config import ConfigError
from sitl.boat import BoatConfig
from sitl.characterize import TABLE_RUDDERS, TABLE_THROTTLES, boat_config_from, characterize, main


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("char")
    return characterize(None, out), out


def test_report_has_top_speed_turns_and_table(report):
    rep, out = report
    assert 17.0 <= rep.top_speed_mps <= 18.0
    assert [round(s.speed_mps, 6) for _, _, s in rep.turns] == [5.0, 10.0, 15.0]
    assert all(0.1 <= s.yaw_rate_rps <= 0.3 for _, _, s in rep.turns)
    assert len(rep.table) == len(TABLE_THROTTLES) * len(TABLE_RUDDERS)
    # more throttle -> faster; more rudder -> slower but turning harder (at 0.5 throttle)
    straight = [s.speed_mps for s in rep.table if s.rudder == 0.0]
    assert straight == sorted(straight)
    half = [s for s in rep.table if s.throttle == 0.5]
    assert [s.yaw_rate_rps for s in half] == sorted(s.yaw_rate_rps for s in half)
    assert [s.speed_mps for s in half] == sorted((s.speed_mps for s in half), reverse=True)
    text = (out / "report.md").read_text()
    assert f"{rep.top_speed_mps:.2f} m/s" in text and "| 1.0 |" in text


def test_step_responses_are_plotted_and_physical(report):
    rep, out = report
    assert [f.name for f in rep.figures] == ["throttle-step.png", "rudder-step.png", "resistance-and-velocity-space.png"]
    for f in rep.figures:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f.stat().st_size > 10_000
    thr, rud = rep.steps
    assert thr.sog_mps[0] == pytest.approx(5.0, abs=0.01) and thr.sog_mps[-1] > 11.0
    k = thr.time_s < thr.step_time_s + 0.2  # control delay: nothing happens yet
    assert thr.sog_mps[k].max() - thr.sog_mps[k].min() < 1e-6
    assert rud.yaw_rate_rps[-1] > 0.2 and math.degrees(rud.sideslip_rad[-1]) < -1.0
    assert rud.sog_mps[-1] < rud.sog_mps[0] - 0.5  # speed loss in the turn


def test_main_as_called_by_companion_sitl_prints_and_writes(capsys, tmp_path):
    assert main(out=tmp_path / "c", config=None) == 0  # companion sitl --characterize --out DIR
    printed = capsys.readouterr().out
    assert "Top speed" in printed and "rudder 0.25" in printed and "rudder-step.png" in printed
    assert (tmp_path / "c" / "report.md").read_text().count("|") > 100


def test_boat_config_comes_from_a_boat_or_a_sitl_yaml(tmp_path):
    boat = tmp_path / "boat.yaml"
    boat.write_text("boat:\n  hull:\n    bollard_thrust_n: 9000.0\n")
    assert boat_config_from(boat).hull.bollard_thrust_n == 9000.0
    sitl = tmp_path / "sitl.yaml"
    sitl.write_text(f"sitl:\n  boat_config_file: {boat}\n")
    assert boat_config_from(sitl).hull.bollard_thrust_n == 9000.0
    sitl.write_text("sitl:\n  boat_config_file: ''\n")
    assert boat_config_from(sitl) == BoatConfig()
    other = tmp_path / "other.yaml"
    other.write_text("radar: {}\n")
    with pytest.raises(ConfigError, match="no 'boat' section"):
        boat_config_from(other)
