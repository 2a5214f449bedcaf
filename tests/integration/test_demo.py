"""`companion demo` end to end, shortened: SITL thread, ground-station mission upload over the MAVLink mission
protocol, arm + MANUAL, a real `companion run` process on the autopilot clock with the harbour chart, current and
layers from the scenario, the report files; and the exit verdict."""

from __future__ import annotations

import argparse
import json

import yaml

from companion import demo


def test_demo_runs_the_harbour_approach_in_the_companion_process_and_writes_the_report(tmp_path, capsys):
    # the harbour approach, first 40 s (the ignoring vessel O1 is labelled: her t_CPA is ~230 s from the start),
    # with the layers above the BC-MPC off: the high-level plan takes a minute of wall time on the loaded machine
    # and a companion stopped in the middle of it waits for the solve (the measured full-stack run: docs/demo.md)
    data = yaml.safe_load(demo.DEFAULT_SCENARIO.read_text())
    data["layers"] = "short"
    data["chart"]["geojson"] = str((demo.DEFAULT_SCENARIO.parent / data["chart"]["geojson"]).resolve())
    scenario = tmp_path / "harbour-short.yaml"
    scenario.write_text(yaml.safe_dump(data))
    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    args = parser.parse_args(["--out", str(tmp_path / "out"), "--scenario", str(scenario), "--duration", "40",
                              "--speedup", "2", "--free-ports"])
    tmp_path = tmp_path / "out"
    rc = demo.main(args)
    out = capsys.readouterr().out
    log = (tmp_path / "companion.log").read_text()
    assert rc == 0, out + log
    cfg = yaml.safe_load((tmp_path / "companion.yaml").read_text())["autonomy"]
    assert cfg["layers"] == "short" and cfg["chart_file"].endswith("config/charts/harbour.geojson")
    assert cfg["current_speed_mps"] == 0.7 and cfg["current_direction_deg"] == 135
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    assert m["engaged_at_s"] is not None and m["end_reason"] == "duration" and m["companion_exit_code"] == 0
    msgs = " | ".join(m["operator_messages"])
    assert "chart: 5 obstacles" in msgs, msgs  # the GeoJSON chart reached the companion (BC-MPC grid)
    assert "CMP: engaged" in msgs, msgs
    assert any("STAND-ON" in x["text"] for x in m["colregs_labels_seen"]), msgs  # O1, over MAVLink AIS
    assert len(m["vessels"]) == 5 and not m["collision"] and m["verdict"] == ["ok"]
    assert m["static_min_distance_m"] > 100.0
    sp = m["speed_reference"]  # every plan says what bounded its speed; none above the cap in force
    assert sum(sp["plan_rules"].values()) == m["plan_iterations"] > 0 and sp["plans_above_cap"] == []
    assert sp["max_U_d_mps"] <= 1.25 * 6.0 + 1e-6
    assert "verdict: ok (exit status 0)" in out and "nearest O2-overtaken" in out


def _metrics(collision=False, serious=()):
    return {"collision": collision,
            "colregs_score": {"encounters": [{"name": n, "serious": n in serious} for n in ("O1", "O2")]}}


def test_the_exit_verdict_fails_on_a_collision_a_serious_flag_or_a_cut_run():
    assert demo.verdict(_metrics(), 12.0, "mission leg done") == []
    assert demo.verdict(_metrics(collision=True), 12.0, "duration") == ["collision"]
    assert demo.verdict(_metrics(serious=("O2",)), 12.0, "duration") == ["serious COLREGs violation (O2)"]
    assert demo.verdict(_metrics(), None, "companion disengaged") == ["never engaged", "companion disengaged"]
