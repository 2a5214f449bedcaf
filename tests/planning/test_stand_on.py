"""Rule 17 phases of the short-term layer (companion/planning/stand_on.py) on the real COLREGs interpreter."""

from __future__ import annotations

from companion.colregs.config import load_colregs_config
from companion.colregs.interpreter import ColregsInterpreter
from companion.planning.ship_domain import ShipDomain
from companion.planning.stand_on import FREE, HOLD, StandOnConfig, StandOnGate, enters_safety_region
from companion.state import Track, VesselState

U = 5.0


def _own(t: float) -> VesselState:
    """Own ship north at 5 m/s from the origin."""
    return VesselState(t, U * t, 0.0, U, 0.0, 0.0, 0.0)


def _from_port(t: float, track_id: int = 1) -> Track:
    """A vessel from the port side eastbound at 5 m/s, meeting own ship at N 900 m at t = 180 s (rule-17)."""
    return Track(track_id, t, 900.0, -900.0 + U * t, 0.0, U)


def _from_starboard(t: float, track_id: int = 2) -> Track:
    """A vessel from starboard westbound, meeting own ship at N 1000 m at t = 200 s: own ship gives way."""
    return Track(track_id, t, 1000.0, 1000.0 - U * t, 0.0, -U)


def _step(gate: StandOnGate, interp: ColregsInterpreter, t: float, tracks: list[Track]):
    up = interp.update(_own(t), tracks)
    return up, gate.update(up.situations, _own(t), tracks)


def _gate(**kw) -> StandOnGate:
    return StandOnGate(StandOnConfig(**kw), ShipDomain())


def test_holds_while_stand_on_then_frees_at_the_rule_17_point_and_stays_free():
    gate, interp = _gate(), ColregsInterpreter(load_colregs_config())
    held_until = None
    for t in range(0, 200):
        up, changes = _step(gate, interp, float(t), [_from_port(float(t))])
        s = up.situations[1]
        if t == 0:
            assert s.label.name == "SO" and gate.held() == {1} and changes[0].phase == HOLD
        if gate.phases.get(1) == FREE and held_until is None:
            held_until = t
            # Rule 17(a)(ii): no earlier than 60 s before the CPA (t = 180 s) or 450 m
            assert s.t_cpa_s <= 60.0 + 1e-6 or s.range_m <= 450.0
            assert "17(a)(ii)" in changes[0].reason
        if held_until is not None and 1 in up.situations and up.situations[1].label.name == "SO":
            assert gate.phases[1] == FREE and not gate.held()  # latched while the SO lasts
    assert held_until == 117  # range 445 m (t_CPA 63 s), 63 s before the CPA; before: course and speed
    # the held track is what the short-term layer does not see
    tr = _from_port(0.0)
    gate2, interp2 = _gate(), ColregsInterpreter(load_colregs_config())
    _step(gate2, interp2, 0.0, [tr])
    assert gate2.planned_tracks([tr]) == ()


def test_no_hold_beside_a_duty_to_give_way():
    """Give-way for one vessel and stand-on for another: the short-term layer keeps both in view."""
    gate, interp = _gate(), ColregsInterpreter(load_colregs_config())
    up, _ = _step(gate, interp, 10.0, [_from_port(10.0), _from_starboard(10.0)])
    assert up.situations[1].label.name == "SO" and up.situations[2].label.name == "GW"
    assert gate.phases[1] == FREE and not gate.held()


def test_disabled_is_papers_bcmpc():
    gate, interp = _gate(enabled=False), ColregsInterpreter(load_colregs_config())
    _step(gate, interp, 0.0, [_from_port(0.0)])
    assert not gate.held()


def test_rule_17b_prediction_of_the_safety_region():
    """Own ship on course and speed against the give-way vessel's D1 (150 m ahead of her, 75 m astern)."""
    dom = ShipDomain()
    own = _own(0.0)
    # crossing 100 m ahead of her bow in 15 s: inside D1 within 20 s, not within 5 s
    near = Track(1, 0.0, 75.0, -100.0 - 15.0 * U, 0.0, U)
    assert enters_safety_region(own, near, 20.0, dom) and not enters_safety_region(own, near, 5.0, dom)
    # far off: not within 20 s
    assert not enters_safety_region(own, _from_port(0.0), 20.0, dom)
    # astern of her at 80 m, same course: outside D1's 75 m behind her
    astern = Track(1, 0.0, 0.0, 80.0, U, 0.0)
    own_astern = VesselState(0.0, -80.0, 80.0, U, 0.0, 0.0, 0.0)
    assert not enters_safety_region(own_astern, astern, 20.0, dom)
