"""The warm start's clear check and the turned tail (companion/planning/mid_level/guess.py, planner.homotopy)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from companion.colregs.geometry import Situation
from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.mid_level import MidLevelPlanner, load_mid_level_config
from companion.planning.mid_level.guess import ellipse_h, turned_tail
from companion.planning.mid_level.nlp import MOVING_PARAMS, STATIC_PARAMS

CFG = dataclasses.replace(load_mid_level_config(), max_moving=2, slot_buckets=(2,), max_static=2)
INV_A, INV_B = 1 / CFG.moving_semi_major_m, 1 / CFG.moving_semi_minor_m


def _straight(n: int, step_s: float, speed: float = 10.0):
    eta = np.vstack([speed * step_s * np.arange(n + 1), np.zeros(n + 1), np.zeros(n + 1)])
    return eta, np.vstack([np.full(n, speed), np.zeros(n)])


def _mover_touching(eta, node: int, step_s: float, inside_h: float) -> np.ndarray:
    """A still vessel heading north whose ellipse has node ``node`` of ``eta`` on its minor axis, h = inside_h."""
    rho = math.exp(-inside_h / 2)  # h = -log(rho^2) (eq. 4, epsilon aside)
    o = np.zeros(MOVING_PARAMS)
    o[:] = (eta[0, node], eta[1, node] - rho * CFG.moving_semi_minor_m, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    return o


@pytest.fixture(scope="module")
def planner():
    return MidLevelPlanner(CFG, envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml")))


def test_a_shifted_plan_touching_an_ellipse_counts_as_clear(planner):
    """A solved plan lies up to ~1e-8 inside the ellipses it touches (IPOPT relaxes its bounds): with nothing
    changed it is clear (one homotopy step), while a guess 1e-3 inside runs the whole homotopy."""
    nlp = planner.nlp_for(1, 0)
    n = CFG.n_steps
    eta, xr = _straight(n, CFG.step_s)
    labels = {1: Situation.SF}
    planner._last_labels = dict(labels)
    for inside, steps in ((1e-8, 1), (1e-3, len(CFG.homotopy))):
        mov = np.zeros((nlp.m_max, MOVING_PARAMS))
        mov[:, 4] = 1.0
        mov[0] = _mover_touching(eta, 20, CFG.step_s, inside)
        h = ellipse_h(eta[0], eta[1], mov, np.zeros((0, STATIC_PARAMS)), CFG.step_s, INV_A, INV_B,
                      CFG.ellipse_epsilon)
        assert 0 < h.max() < 2 * inside
        x = nlp.join({"eta": eta, "xr": xr, "omega": np.zeros((2, n)), "mu": np.zeros((2, n)),
                      "xi": np.zeros((nlp.m_max, n))})
        assert len(planner.homotopy(nlp, x, mov, labels, shifted=True)) == steps
        # strictly outside (the check before homotopy_clear_h): the touching plan ran all five steps
        strict = MidLevelPlanner(dataclasses.replace(CFG, homotopy_clear_h=0.0), planner.envelope)
        strict._last_labels = dict(labels)
        assert len(strict.homotopy(nlp, x, mov, labels, shifted=True)) == len(CFG.homotopy)


def test_a_tail_into_an_ellipse_is_turned_clear_from_a_few_steps_before():
    n, h = CFG.n_steps, CFG.step_s
    eta, xr = _straight(n, h)
    mov = np.zeros((1, MOVING_PARAMS))
    mov[0] = (eta[0, 30], 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0)  # still, across the path at node 30
    none = np.zeros((0, STATIC_PARAMS))
    assert ellipse_h(eta[0], eta[1], mov, none, h, INV_A, INV_B, CFG.ellipse_epsilon).max() > 0
    eta2, xr2 = turned_tail(eta, xr, mov, none, h, INV_A, INV_B, CFG.ellipse_epsilon, 0.1, 1e-6, from_step=14)
    assert ellipse_h(eta2[0], eta2[1], mov, none, h, INV_A, INV_B, CFG.ellipse_epsilon).max() <= 1e-6
    first = int(np.argmax(ellipse_h(eta[0], eta[1], mov, none, h, INV_A, INV_B, CFG.ellipse_epsilon)[0] > 0)) + 1
    k0 = first - 3
    assert np.allclose(eta2[:, :k0 + 1], eta[:, :k0 + 1]) and np.allclose(xr2[:, :k0], xr[:, :k0])
    step = np.hypot(np.diff(eta2[0]), np.diff(eta2[1]))
    assert np.allclose(step, 10.0 * h)  # speeds kept, only the course turned
    course = np.arctan2(np.diff(eta2[1]), np.diff(eta2[0]))
    assert abs(course[-1]) >= math.radians(15) - 1e-9 and math.isclose(eta2[2, -1], course[-1], abs_tol=1e-9)
    # a violation before from_step is left to the homotopy
    assert turned_tail(eta, xr, mov, none, h, INV_A, INV_B, CFG.ellipse_epsilon, 0.1, 1e-6, from_step=first + 1) \
        is None
