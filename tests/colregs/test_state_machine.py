"""The per-track machine: entry (eq. 12), exit (eq. 13), hysteresis, EM rules, SF in between."""

import math

import pytest

from companion.colregs import ColregsConfig, Situation
from companion.colregs.state_machine import SituationMachine, Thresholds

S = Situation
INF = math.inf


def machine(**cfg):
    cfg.setdefault("exit_confirm_s", 0.0)
    return SituationMachine(Thresholds.from_config(ColregsConfig(**cfg)))


def test_entry_needs_geometry_and_criterion():
    m = machine()
    assert m.step(0, S.GW, 950.0, 100.0, INF) is None      # d_CPA not < 900
    assert m.step(1, S.GW, 500.0, 280.0, INF) is None      # t_CPA beyond 270
    assert m.step(2, S.SF, 100.0, 100.0, INF) is None      # geometry says safe
    assert m.step(3, S.GW, 899.0, 270.0, INF) is S.GW      # both hold (window is closed)
    assert m.state is S.GW and m.since_s == 3


@pytest.mark.parametrize("d,t,stays", [
    (1999.0, 100.0, True), (2000.0, 100.0, False),          # d_CPA exit at 2000 m
    (500.0, 290.0, True), (500.0, 290.1, False),            # t_CPA exit window [-20, 290]
    (500.0, -20.0, True), (500.0, -20.1, False),
])
def test_exit_thresholds_of_table_2(d, t, stays):
    m = machine()
    m.step(0, S.HO, 100.0, 100.0, INF)
    assert (m.step(1, S.HO, d, t, INF) is None) is stays


def test_without_hysteresis_exit_is_negated_entry():
    m = machine(hysteresis=False)
    m.step(0, S.HO, 100.0, 100.0, INF)
    assert m.step(1, S.HO, 900.0, 100.0, INF) is S.SF


def test_non_sf_state_returns_to_sf_before_another():
    m = machine()
    m.step(0, S.GW, 100.0, 100.0, INF)
    # geometry changes to HO while GW holds: stays GW (no direct GW -> HO)
    assert m.step(1, S.HO, 100.0, 100.0, INF) is None and m.state is S.GW
    # exit to SF, and only on the next evaluation into HO
    assert m.step(2, S.HO, 100.0, 300.0, INF) is S.SF
    assert m.step(3, S.HO, 100.0, 100.0, INF) is S.HO


def test_em_only_from_geometric_gw_or_ho():
    for geo in (S.OT, S.SO):
        m = machine()
        assert m.step(0, geo, 50.0, 10.0, 5.0) is geo      # EM criterion holds, but not geometric GW/HO
    for geo in (S.GW, S.HO):
        m = machine()
        assert m.step(0, geo, 50.0, 10.0, 5.0) is S.EM
    m = machine()
    m.step(0, S.GW, 50.0, 100.0, 30.0)                      # GW first (t_crit 30 s >= 20 s)
    assert m.step(1, S.GW, 50.0, 50.0, 5.0) is None and m.state is S.GW  # no GW -> EM


def test_em_entry_needs_positive_tcpa_and_exit_hysteresis():
    m = machine()
    assert m.step(0, S.HO, 50.0, 0.0, 0.0) is S.HO          # t_CPA = 0 is not > 0: regular HO entry
    m = machine()
    assert m.step(0, S.HO, 50.0, 5.0, 19.9) is S.EM
    assert m.step(1, S.HO, 50.0, 5.0, 24.9) is None         # t_crit between 20 and 25: stays EM
    assert m.step(2, S.HO, 50.0, 5.0, 25.0) is S.SF         # t_crit >= 25: exit
    m = machine()
    m.step(0, S.GW, 50.0, 5.0, 0.0)
    assert m.step(1, S.GW, 50.0, 0.0, 0.0) is S.SF          # t_CPA <= 0: passed


def test_exit_confirmation_delays_exit_until_it_held_long_enough():
    m = machine(exit_confirm_s=10.0)
    m.step(0, S.GW, 100.0, 100.0, INF)
    assert m.step(2.4, S.GW, 100.0, 300.0, INF) is None     # exit holds once ...
    assert m.step(4.8, S.GW, 100.0, 200.0, INF) is None     # ... then not: the run restarts
    for t in (7.2, 9.6, 12.0, 14.4, 16.8):                  # held from 7.2 s: 9.6 s < 10 s so far
        assert m.step(t, S.GW, 100.0, 300.0, INF) is None
    assert m.step(19.2, S.GW, 100.0, 300.0, INF) is S.SF    # held over 12 s >= 10 s
    assert m.since_s == 19.2


def test_per_state_override_applies_only_to_that_state():
    from companion.colregs import StateOverride

    m_ot = machine(per_state={"OT": StateOverride(d_cpa_enter_m=200.0)})
    assert m_ot.step(0, S.OT, 300.0, 100.0, INF) is None
    m_gw = machine(per_state={"OT": StateOverride(d_cpa_enter_m=200.0)})
    assert m_gw.step(0, S.GW, 300.0, 100.0, INF) is S.GW


def test_config_rejects_exit_inside_entry():
    with pytest.raises(ValueError, match="hysteresis"):
        ColregsConfig(d_cpa_exit_m=800.0)
    with pytest.raises(ValueError, match="theta"):
        ColregsConfig(theta_1_deg=95.0)
    with pytest.raises(ValueError, match="per_state"):
        ColregsConfig(per_state={"EM": {}})
