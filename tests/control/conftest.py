"""A hand-checkable 2DOF model for the control tests: sigma_U = c0 + d_u U, sigma_r = d_r r,
constant inertias. Normalisation is identity so the betas are the coefficients."""

import pytest

from companion.model.vessel_model import (
    Normalisation,
    TermParams,
    ValidDomain,
    VesselModel,
    VesselModelParams,
)

C0, D_U, D_R, M_U, M_R = 0.02, 0.05, 2.0, 0.2, 3.0


def linear_model(c0=C0, d_u=D_U, d_r=D_R, m_u=M_U, m_r=M_R) -> VesselModel:
    norm = Normalisation((0.0, 0.0), (1.0, 1.0))

    def poly(**coef):
        beta = [0.0] * 15
        for k, v in coef.items():
            beta[{"one": 0, "u": 1, "r": 2}[k]] = v
        return beta

    return VesselModel(VesselModelParams(
        name="linear-test",
        sigma_u=TermParams(tuple(poly(one=c0, u=d_u)), norm),
        sigma_r=TermParams(tuple(poly(r=d_r)), norm),
        m_u=TermParams(tuple(poly(one=m_u) + [0.0]), norm),
        m_r=TermParams(tuple(poly(one=m_r) + [0.0]), norm),
        domain=ValidDomain(0.0, 30.0, 1.0),
    ))


@pytest.fixture
def model() -> VesselModel:
    return linear_model()
