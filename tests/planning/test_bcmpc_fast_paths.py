"""Issue 15: the BC-MPC's fast paths change no bit. Eight iterations of a head-on + crossing encounter next to an
island, with the fast paths (integrands and penalties once per shared tree prefix, the previous plan sampled once,
the model's powers and terms evaluated once) and on the reference forms, give the same trees, costs and plans."""

import dataclasses

import numpy as np

import companion.model.vessel_model as vm
import companion.planning.bcmpc as bcmpc
from companion.config import CONFIG_DIR
from companion.geo import wrap_pi
from companion.model.vessel_model import POLY_EXPONENTS, load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc
from companion.planning.guidance import DesiredTrajectory
from companion.planning.motion_primitives import TAU_MAX, TAU_MIN, AccelerationLimits
from companion.planning.occupancy import build_grid
from companion.state import Track, VesselState

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
TRAJ = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0)
GRID = build_grid([[(300.0, -420.0), (700.0, -420.0), (700.0, -260.0), (300.0, -260.0)]], padding_m=150.0,
                  bounds_ne=(-500.0, 2000.0, -1200.0, 1200.0))


def _encounter():
    """(results, the previous plans' U_d, chi_d at each iteration's start) over 40 s."""
    planner = BranchingCourseMpc(BcmpcConfig(), MODEL, GRID)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    tracks = [(1, 700.0, 0.0, -2.5, 0.0), (2, 450.0, 420.0, 0.0, -3.0)]  # head-on, crossing from starboard
    out, starts = [], []
    for i in range(8):
        t = 5.0 * i
        prev = planner.previous
        res = planner.step(own, [Track(k, t, n + vn * t, e + ve * t, vn, ve) for k, n, e, vn, ve in tracks],
                           TRAJ, t)
        if prev is not None:
            starts.append((float(prev.arrays([t])[0][0]), float(wrap_pi(prev.arrays([t])[2][0])),
                           res.plan.speed0_mps[0], res.plan.course0_rad[0]))
        out.append(res)
        j = res.chosen
        own = VesselState(t + 5.0, float(res.north_m[j, 5]), float(res.east_m[j, 5]), 5.0,
                          float(wrap_pi(np.arctan2(res.east_m[j, 6] - res.east_m[j, 5],
                                                   res.north_m[j, 6] - res.north_m[j, 5]))), 0.0, 0.0)
    return out, starts


def _bits(res) -> tuple:
    arrays = (res.times_s, res.north_m, res.east_m, res.valid, res.cost)
    return (tuple(np.ascontiguousarray(a).tobytes() for a in arrays), res.chosen, res.all_in_collision,
            res.switched_speed, res.switched_course, sorted(res.cost_terms.items()), res.plan)


def test_bcmpc_fast_paths_give_the_reference_plans_bit_for_bit(monkeypatch):
    fast, fast_starts = _encounter()
    # the plan starts where the previous one was at that time, read from the once-sampled arrays
    assert all(u == u0 and chi == chi0 for u, chi, u0, chi0 in fast_starts)

    build, objective = BranchingCourseMpc.build_tree, BranchingCourseMpc.objective

    def reference_build(self, *args):  # no shared prefixes known: every trajectory evaluated on its own
        return dataclasses.replace(build(self, *args), shared_rows=None)

    def reference_objective(self, tree, tracks, traj, previous, previous_arrays=None):
        return objective(self, tree, tracks, traj, previous)  # samples the previous plan itself

    def reference_poly(u, r):
        u, r = np.asarray(u, dtype=float), np.asarray(r, dtype=float)
        return np.stack([u**i * r**j for i, j in POLY_EXPONENTS], axis=-1)

    def reference_limits(model, speed_mps, yaw_rate_rps, tau0, ramp_s):
        x0 = np.stack(np.broadcast_arrays(np.asarray(speed_mps, float), np.asarray(yaw_rate_rps, float)), axis=-1)
        act = model.params.actuators
        rate = np.array([act.throttle_rate_per_s, act.rudder_rate_per_s])
        tau0 = np.clip(np.asarray(tau0, dtype=float), TAU_MIN, TAU_MAX)
        hi = model.acceleration(x0, np.clip(tau0 + ramp_s * rate, TAU_MIN, TAU_MAX))
        lo = model.acceleration(x0, np.clip(tau0 - ramp_s * rate, TAU_MIN, TAU_MAX))
        return AccelerationLimits(np.minimum(lo[..., 0], hi[..., 0]), np.maximum(lo[..., 0], hi[..., 0]),
                                  np.minimum(lo[..., 1], hi[..., 1]), np.maximum(lo[..., 1], hi[..., 1]))

    monkeypatch.setattr(BranchingCourseMpc, "build_tree", reference_build)
    monkeypatch.setattr(BranchingCourseMpc, "objective", reference_objective)
    monkeypatch.setattr(vm, "poly_regressor", reference_poly)
    monkeypatch.setattr(bcmpc, "acceleration_limits", reference_limits)
    reference, ref_starts = _encounter()

    assert [_bits(r) for r in fast] == [_bits(r) for r in reference]
    assert fast_starts == ref_starts
    # the encounter exercised every fast path: moving and static obstacle costs, switches between plans
    assert max(r.cost_terms["avoid_moving"] for r in fast) > 0
    assert max(GRID.lookup(r.north_m, r.east_m).max() for r in fast) > 0  # candidates in the island's padding
    assert len({r.plan for r in fast}) > 1


def test_in_place_position_integration_is_the_concatenated_form_bit_for_bit():
    from companion.planning.prediction import integrate_positions

    rng = np.random.default_rng(15)
    speed, course = rng.uniform(0, 8, (4, 3, 2, 31)), rng.uniform(-np.pi, np.pi, (4, 3, 2, 31))
    north0, east0 = rng.uniform(-1e3, 1e3, (4, 3, 2)), rng.uniform(-1e3, 1e3, (4, 3, 2))
    vn, ve = speed * np.cos(course), speed * np.sin(course)
    dn = np.concatenate([np.zeros(vn.shape[:-1] + (1,)), np.cumsum(0.5 * (vn[..., 1:] + vn[..., :-1]), -1)], -1)
    de = np.concatenate([np.zeros(ve.shape[:-1] + (1,)), np.cumsum(0.5 * (ve[..., 1:] + ve[..., :-1]), -1)], -1)
    north, east = integrate_positions(north0, east0, speed, course, 0.5)
    assert north.tobytes() == (north0[..., None] + 0.5 * dn).tobytes()
    assert east.tobytes() == (east0[..., None] + 0.5 * de).tobytes()
    assert np.ptp(north) > 10  # the boats moved
