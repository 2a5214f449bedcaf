"""Vessel speed/course and speed/yaw-rate control (Papers B and E) and their metrics.

Entry point for the companion loop: :class:`VesselController` (see
``companion/control/controller.py`` and docs/control.md).
"""

from companion.control.config import ControlConfig, load_control_config
from companion.control.controller import ControllerOutput, ControllerState, Setpoint, VesselController
from companion.control.core import ControlStep, IntegratorState, Saturation
from companion.control.speed_course import CourseGains, SpeedCourseController
from companion.control.speed_yaw_rate import PIGains, RateReference, SpeedYawRateController

__all__ = [
    "ControlConfig", "ControlStep", "ControllerOutput", "ControllerState", "CourseGains", "IntegratorState",
    "PIGains", "RateReference", "Saturation", "Setpoint", "SpeedCourseController", "SpeedYawRateController",
    "VesselController", "load_control_config",
]
