"""The control-oriented 2DOF vessel model of Paper B (eq. 4) and what derives from it."""

from companion.model.vessel_model import VesselModel, VesselModelParams, load_vessel_model

__all__ = ["VesselModel", "VesselModelParams", "load_vessel_model"]
