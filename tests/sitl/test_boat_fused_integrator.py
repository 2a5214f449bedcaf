"""The fused RK4 loop of the SITL boat is the reference step, bit for bit (issue 15: faster, same results)."""

import dataclasses

import numpy as np
import pytest

from sitl.boat import Boat, load_boat_config


def _twin_boats(sea_state: str, reverse: bool):
    base = load_boat_config()
    env = dataclasses.replace(base.environment, sea_state=sea_state, current_speed_mps=1.2,
                              current_direction_deg=70.0)
    cfg = dataclasses.replace(base, environment=env,
                              actuators=dataclasses.replace(base.actuators, allow_reverse=reverse))
    return [Boat(cfg, rng=np.random.default_rng(3), heading_rad=3.0, speed_mps=6.0) for _ in range(2)]


@pytest.mark.parametrize(("sea_state", "reverse"), [("calm", False), ("slight", True)])
def test_fused_substeps_equal_the_reference_substep_bit_for_bit(sea_state, reverse):
    fast, ref = _twin_boats(sea_state, reverse)
    rng = np.random.default_rng(11)
    # hard-over steering (hits the stops and the rate limit), reverse gear, turns through +-pi
    for thr, steer in rng.uniform([-1.0, -1.0], [1.0, 1.0], (120, 2)).tolist():
        for b in (fast, ref):
            b.command(thr, 1.0 if steer > 0.6 else steer)
        fast.step(0.1)
        for _ in range(10):
            ref._substep(ref._h)
        assert fast._x == ref._x
    assert fast.truth == ref.truth
