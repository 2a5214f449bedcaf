"""The controller's one-state model path gives exactly (bit for bit) the vectorised model's numbers."""

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.control.core import ModelTerms
from companion.model.vessel_model import load_vessel_model


@pytest.mark.parametrize("name", ["sitl_boat", "provisional"])
def test_scalar_terms_equal_vectorised_bit_for_bit(name):
    model = load_vessel_model(CONFIG_DIR / "vessels" / f"{name}.yaml")
    d = model.params.domain
    rng = np.random.default_rng(5)
    us = np.concatenate([rng.uniform(d.u_min_mps, d.u_max_mps, 300), [d.u_min_mps, d.u_max_mps, 0.0]])
    rs = np.concatenate([rng.uniform(-d.r_max_rps, d.r_max_rps, 300), [-d.r_max_rps, d.r_max_rps, 0.0]])
    for u, r in zip(us.tolist(), rs.tolist(), strict=True):
        x = np.array([u, r])
        assert model.damping_at(u, r) == tuple(model.damping(x).tolist())
        assert model.inertia_at(u, r) == tuple(model.inertia(x).tolist())


def test_model_terms_clamp_into_the_valid_domain():
    model = load_vessel_model(CONFIG_DIR / "vessels" / "sitl_boat.yaml")
    d = model.params.domain
    terms = ModelTerms(model)
    assert terms.inertia(d.u_max_mps + 5.0, -1.0) == tuple(model.inertia([d.u_max_mps, -d.r_max_rps]).tolist())
    assert terms.damping(-3.0, 2.0) == tuple(model.damping([d.u_min_mps, d.r_max_rps]).tolist())
