"""fatrop on the per-stage mid-level NLP (solver.name: fatrop) gives IPOPT's plan: same problem, same
optimum, through a sequence of solves whose bound pattern changes (slack on / fixed, Rule-8 bounds)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.mid_level import load_mid_level_config
from companion.planning.mid_level.nlp import MidLevelNlp, NlpInput
from tests.planning.mid_level_inputs import head_on_input

_BASE = load_mid_level_config()
# a short horizon keeps the build small; two moving slots, one empty (its slack fixed to 0)
CFG = dataclasses.replace(_BASE, n_steps=12, max_moving=2, slot_buckets=(2,), max_static=1, static_buckets=(1,),
                          solver=dataclasses.replace(_BASE.solver, timeout_s=600.0))


@pytest.fixture(scope="module")
def nlps():
    env = envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml"))
    fatrop = dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, name="fatrop"))
    return MidLevelNlp(CFG, env), MidLevelNlp(fatrop, env)


def _head_on(nlp: MidLevelNlp) -> tuple[NlpInput, np.ndarray]:
    return head_on_input(nlp, CFG.n_steps)


def test_fatrop_gives_ipopts_plan_through_changing_bounds(nlps):
    ipopt, fatrop = nlps
    inp, x0 = _head_on(ipopt)
    n = CFG.n_steps
    steps = [(1.0, None), (math.inf, None), (math.inf, (np.full(n, -0.1), np.full(n, 0.1))), (1.0, None)]
    xa = xb = x0
    for k_xi, dchi in steps:  # chained like the homotopy: each solve starts from the previous plan
        a = ipopt.solve(inp, k_xi, xa, dchi_bounds=dchi)
        b = fatrop.solve(inp, k_xi, xb, dchi_bounds=dchi)
        assert a.success and b.success, (a.status, b.status)
        pa, pb = ipopt.split(a.x)["eta"], fatrop.split(b.x)["eta"]
        assert np.max(np.hypot(*(pa[:2] - pb[:2]))) < 1.0  # metres over the horizon
        assert abs(a.cost - b.cost) <= 1e-4 * max(1.0, abs(a.cost))
        xa, xb = a.x, b.x
        if dchi is not None:  # the Rule-8 bounds hold in fatrop's plan
            assert np.all(np.abs(np.diff(fatrop.evaluate(b.x, inp)["course"])) <= 0.1 + 1e-6)
    # the plan leaves the line to starboard (east) for the head-on vessel
    assert pb[1, -1] > 10.0


def test_fatrop_refuses_a_per_step_iteration_cap():
    env = envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml"))
    capped = dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, name="fatrop", max_iter_step=40))
    with pytest.raises(ValueError, match="iteration cap"):
        MidLevelNlp(capped, env)
