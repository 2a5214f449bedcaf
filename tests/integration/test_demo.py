"""`companion demo` end to end, shortened: SITL thread, ground-station mission upload over the MAVLink mission
protocol, arm + MANUAL, a real `companion run` process on the autopilot clock, the report files."""

from __future__ import annotations

import argparse
import json

from companion import demo


def test_demo_runs_the_companion_process_and_writes_the_report(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    args = parser.parse_args(["--out", str(tmp_path), "--duration", "40", "--speedup", "4", "--free-ports"])
    rc = demo.main(args)
    out = capsys.readouterr().out
    log = (tmp_path / "companion.log").read_text()
    assert rc == 0, out + log
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert (tmp_path / "demo.png").stat().st_size > 10_000
    assert m["engaged_at_s"] is not None and m["end_reason"] == "duration" and m["companion_exit_code"] == 0
    msgs = " | ".join(m["operator_messages"])
    assert "CMP: mission" in msgs and "CMP: engaged" in msgs and "plan followed" in msgs, msgs
    assert any("HEAD-ON" in x["text"] for x in m["colregs_labels_seen"]), msgs  # the ferry, over MAVLink AIS
    assert m["pipeline_counts"]["ais_vessel"] >= 4 and m["pipeline_counts"]["plans"] >= 5
    assert m["scheduler_stats_ms"]["controller"]["count"] >= 250  # ~10 Hz on the autopilot's clock for 40 s
    assert not m["collision"] and len(m["vessels"]) == 2
    assert "min distance" in out and "collision: no" in out
