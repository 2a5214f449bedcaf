"""The controller as the companion loop uses it: reference filters + one law.

Two ways in, one way out:

* :meth:`VesselController.step_setpoint` -- a (possibly discontinuous)
  :class:`Setpoint` (U_sp with chi_sp or r_sp) goes through the reference
  filters (Paper B eqs. 23-24, Paper E 3rd-order course filter);
* :meth:`VesselController.step_reference` -- a ready
  :class:`~companion.state.MotionReference` (U_d, U_dot_d, chi_d, chi_dot_d,
  chi_ddot_d) from the short-term layers is used as it is; the filter states
  follow it so a later switch to setpoints is bumpless.

Pure: all memory is in the explicit :class:`ControllerState`; ``dt_s`` is passed in.
"""

from __future__ import annotations

from dataclasses import dataclass

from companion.control.config import ControlConfig
from companion.control.core import ControlStep, IntegratorState
from companion.control.reference_filters import (
    CourseFilterState,
    SecondOrderState,
    SpeedFilterBank,
)
from companion.control.speed_course import COURSE_LAWS, SpeedCourseController
from companion.control.speed_yaw_rate import RateReference, SpeedYawRateController
from companion.model.vessel_model import VesselModel
from companion.state import ActuatorCommand, MotionReference, VesselState


@dataclass(frozen=True)
class Setpoint:
    """U_sp with exactly one of chi_sp or r_sp (r_sp only for the yaw-rate laws)."""

    speed_mps: float
    course_rad: float | None = None
    yaw_rate_rps: float | None = None

    def __post_init__(self):
        if (self.course_rad is None) == (self.yaw_rate_rps is None):
            raise ValueError("a Setpoint needs exactly one of course_rad or yaw_rate_rps")


@dataclass(frozen=True)
class ControllerState:
    """Everything the controller remembers between steps."""

    integrator: IntegratorState
    speed: SecondOrderState
    yaw_rate: SecondOrderState
    course: CourseFilterState


@dataclass(frozen=True)
class ControllerOutput:
    """The command, the reference it tracked, the next state, and the law's terms (for logs)."""

    command: ActuatorCommand
    reference: MotionReference
    state: ControllerState
    step: ControlStep


class VesselController:
    """Speed/course (FF-FB-C, FB-C) or speed/yaw-rate (FB, FF, FF-FB, FBL) control of the 2DOF model."""

    def __init__(self, model: VesselModel, config: ControlConfig | None = None, law: str | None = None,
                 sea_state: str | None = None):
        self.config = config or ControlConfig()
        self.law = law or self.config.law
        sea = sea_state or self.config.sea_state
        self.filters = SpeedFilterBank.from_config(self.config.reference_filter)
        self.is_course_law = self.law in COURSE_LAWS
        if self.is_course_law:
            self._course = SpeedCourseController(model, self.law, self.config.speed_course, self.config.saturation)
        else:
            gains = self.config.speed_yaw_rate.for_law(self.law, sea)
            self._rate = SpeedYawRateController(model, self.law, gains, self.config.saturation)

    def initial_state(self, vessel: VesselState) -> ControllerState:
        """Filters start at the vessel's present U, r, chi with zero derivatives; integrators at zero."""
        return ControllerState(IntegratorState(), SecondOrderState(vessel.sog_mps),
                               SecondOrderState(vessel.yaw_rate_rps), CourseFilterState(vessel.cog_rad))

    def step_setpoint(self, state: ControllerState, vessel: VesselState, setpoint: Setpoint,
                      dt_s: float) -> ControllerOutput:
        """Filter the setpoint, then run the law on the filtered reference."""
        f = self.filters
        speed = f.speed.step(state.speed, setpoint.speed_mps, dt_s)
        if setpoint.course_rad is not None:
            course = f.course.step(state.course, setpoint.course_rad, dt_s)
            yaw = SecondOrderState(course.rate_rps, course.accel_rps2)
        else:
            if self.is_course_law:
                raise ValueError(f"law {self.law} needs a course setpoint, got a yaw-rate setpoint")
            yaw = f.yaw_rate.step(state.yaw_rate, setpoint.yaw_rate_rps, dt_s)
            course = CourseFilterState(vessel.cog_rad, yaw.value, yaw.rate)
        ref = MotionReference(speed.value, speed.rate, course.course_rad, yaw.value, yaw.rate)
        return self._run(ControllerState(state.integrator, speed, yaw, course), vessel, ref, dt_s)

    def step_reference(self, state: ControllerState, vessel: VesselState, ref: MotionReference,
                       dt_s: float) -> ControllerOutput:
        """Run the law on a ready trajectory (r_d = chi_dot_d, r_dot_d = chi_ddot_d for yaw-rate laws)."""
        nxt = ControllerState(state.integrator, SecondOrderState(ref.speed_mps, ref.accel_mps2),
                              SecondOrderState(ref.course_rate_rps, ref.course_accel_rps2),
                              CourseFilterState(ref.course_rad, ref.course_rate_rps, ref.course_accel_rps2))
        return self._run(nxt, vessel, ref, dt_s)

    def _run(self, state: ControllerState, vessel: VesselState, ref: MotionReference, dt_s: float) -> ControllerOutput:
        if self.is_course_law:
            step = self._course.step(state.integrator, vessel.sog_mps, vessel.yaw_rate_rps, vessel.cog_rad, ref, dt_s)
        else:
            rref = RateReference(ref.speed_mps, ref.accel_mps2, ref.course_rate_rps, ref.course_accel_rps2)
            step = self._rate.step(state.integrator, vessel.sog_mps, vessel.yaw_rate_rps, rref, dt_s)
        new_state = ControllerState(step.integrator, state.speed, state.yaw_rate, state.course)
        return ControllerOutput(step.command, ref, new_state, step)
