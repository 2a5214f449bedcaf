"""Rescoring a run from its metrics JSON: the stored 1 s tracks give back the score of the arrays."""

from __future__ import annotations

import json

import numpy as np
import pytest

from companion.colregs.encounters import Mover, Turn, on_collision_course
from companion.scenario.rescore import rescore, rescore_file, tracks_from_metrics
from companion.scenario.scoring import Encounter, ScoringConfig, score_run

T = np.arange(0.0, 601.0, 1.0)
OWN = Mover(0.0, 0.0, 0.0, 10.0, turns=(Turn(60.0, 60.0),))
PORT = on_collision_course(Mover(0.0, 0.0, 0.0, 10.0), 90.0, 10.0, 300.0)
STBD = on_collision_course(Mover(0.0, 0.0, 0.0, 10.0), 270.0, 10.0, 320.0)


def _rows(m: Mover) -> list[list[float]]:
    return [[t, *np.round(m.at(t)[:2], 2), round(float(np.degrees(m.at(t)[2])), 2), m.speed_mps] for t in T]


def _metrics(names=("port", "stbd"), movers=(PORT, STBD)) -> dict:
    return {"tracks": {"columns": ["t_s", "north_m", "east_m", "course_deg", "speed_mps"], "own": _rows(OWN),
                       "traffic": {n: {"samples": _rows(mv)} for n, mv in zip(names, movers, strict=True)}},
            "colregs_score": {"encounters": [{"name": "port", "encounter": "crossing-stand-on", "score": 0.0,
                                              "rule": "17", "serious": False}]}}


def test_the_stored_tracks_give_the_score_of_the_arrays(tmp_path):
    m = _metrics()
    t, own, traffic, names = tracks_from_metrics(m)
    assert names == ["port", "stbd"] and traffic.shape == (2, len(T), 4)
    direct = score_run(T, own, traffic, ScoringConfig(), names=names,
                       encounters=[Encounter.STAND_ON, None])
    again = rescore(m, ScoringConfig())
    assert [e.score for e in again.encounters] == [e.score for e in direct.encounters]
    # the give-way duty towards "stbd" releases the stand-on duty towards "port": no Rule 17(a)(i) fault
    assert again.encounters[0].by_rule("17").penalties["course_kept"] == 0.0
    p = tmp_path / "run.json"
    p.write_text(json.dumps(m))
    old, new = rescore_file(p, ScoringConfig(), write=True)
    assert old["encounters"][0]["score"] == 0.0 and new["encounters"][0]["score"] == pytest.approx(1.0)
    assert json.loads(p.read_text())["colregs_score"] == new


def test_a_file_without_tracks_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="no 'tracks'"):
        rescore({"colregs_score": {}}, ScoringConfig())
    m = _metrics()
    m["tracks"]["traffic"]["stbd"]["samples"] = m["tracks"]["traffic"]["stbd"]["samples"][:-1]
    with pytest.raises(ValueError, match="'stbd' is not sampled"):
        rescore(m, ScoringConfig())
