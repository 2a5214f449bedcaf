"""The Paper C / I mid-level scenario files: they load into the core's chart and ellipses, and the
interpreter, evaluated at the mid level's 60 s instants with the own ship on its nominal route and the
traffic as scripted, gives the paper's labels (Paper C Sec. V; Paper I Sec. 6.4, Fig. 11B)."""

import math

import numpy as np
import pytest

from companion.colregs.config import load_colregs_config
from companion.colregs.interpreter import ColregsInterpreter
from companion.config import CONFIG_DIR
from companion.scenario.format import load_scenario
from companion.scenario.runner import scenario_chart, scenario_mid_ellipses
from companion.state import Track, VesselState
from sitl.traffic import Traffic

SCN = CONFIG_DIR / "scenarios"


def labels_on_nominal(name: str) -> dict[str, list[str]]:
    """Per vessel its label at t = 0.028 + 60 k (the core's mid-level instants), own ship on its legs."""
    sc = load_scenario(SCN / name)
    wp = np.array(sc.own_ship.trajectory.waypoints, float)
    u = sc.own_ship.trajectory.speed_mps
    seg = np.hypot(*np.diff(wp, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    interp = ColregsInterpreter(load_colregs_config(CONFIG_DIR / "colregs.yaml"))
    traffic = Traffic(sc.traffic)
    out: dict[str, list[str]] = {v.name: [] for v in sc.traffic}
    for t in 0.028 + 60.0 * np.arange(int(sc.duration_s // 60) + 1):
        s = min(u * t, cum[-1])
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        d = wp[i + 1] - wp[i]
        p = wp[i] + (s - cum[i]) / seg[i] * d
        chi = math.atan2(d[1], d[0])
        truths = traffic.advance_to(t)
        tracks = [Track(k + 1, t, x.north_m, x.east_m, x.v_north_mps, x.v_east_mps, 15, 5)
                  for k, x in enumerate(truths)]
        up = interp.update(VesselState(t, p[0], p[1], u, chi, chi, 0.0), tracks)
        for k, v in enumerate(sc.traffic):
            out[v.name].append(up.situations[k + 1].label.name)
    return out


def squeeze(seq: list[str]) -> list[str]:
    return [x for i, x in enumerate(seq) if i == 0 or seq[i - 1] != x]


@pytest.mark.parametrize("name", ["paper-c-midlevel.yaml", "paper-g-hybrid.yaml", "paper-i-scn1.yaml",
                                  "paper-i-scn2.yaml", "paper-i-scn3.yaml"])
def test_ellipse_scenarios_reach_the_core_chart(name):
    sc = load_scenario(SCN / name)
    assert sc.chart.geojson is None and sc.chart.ellipses
    chart = scenario_chart(sc)
    assert chart is not None and len(sc.chart.polygons) >= len(sc.chart.ellipses)
    ells = scenario_mid_ellipses(sc)
    assert [round(e.north_m, 1) for e in ells] == [round(e[0], 1) for e in sc.chart.ellipses]


def test_paper_c_one_vessel_met_twice_stand_on_then_give_way():
    labels = labels_on_nominal("paper-c-midlevel.yaml")["M"]
    assert squeeze(labels) == ["SO", "SF", "GW", "SF"]
    assert labels[:2] == ["SO", "SO"] and labels[8] == "GW"  # at 0-60 s and at 480 s


def test_paper_i_scenario_3_give_way_then_emergency_from_safe():
    labels = labels_on_nominal("paper-i-scn3.yaml")
    assert squeeze(labels["O1"]) == ["SF", "GW", "SF"]
    assert squeeze(labels["O2"]) == ["SF", "EM", "SF"]  # never OT before its turn, EM straight from SF
    assert labels["O1"].index("GW") < labels["O2"].index("EM")


def test_paper_i_scenarios_1_and_2_labels():
    one = labels_on_nominal("paper-i-scn1.yaml")  # Fig. 7B: SO, then two GW (the second later), then HO
    assert [squeeze(one[k])[1] for k in ("O1", "O2", "O3", "O4")] == ["SF", "GW", "GW", "HO"]
    assert one["O1"][0] == "SO" and one["O2"].index("GW") < one["O3"].index("GW") < one["O4"].index("HO")
    two = labels_on_nominal("paper-i-scn2.yaml")  # Fig. 9B: SO, OT, then HO + GW + SO at the same instants
    assert two["O1"][0] == "SO" and "OT" in two["O2"]
    both = [k for k in range(len(two["O3"])) if (two["O3"][k], two["O4"][k], two["O5"][k]) == ("HO", "GW", "SO")]
    assert len(both) >= 2
