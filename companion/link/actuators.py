"""Throttle and rudder out: PWM mapping and the two output paths (reference sec. 1).

``direct`` (default): RC_CHANNELS_OVERRIDE on RCMAP_ROLL / RCMAP_THROTTLE (or
MANUAL_CONTROL) in MANUAL, sent as the autopilot's GCS sysid (ArduPilot drops
overrides from any other sysid), with the PWM mapping of the autopilot's RC
parameters so that tau maps onto exactly what MANUAL passes to the motors.
``guided``: SET_POSITION_TARGET_LOCAL_NED in BODY_NED with forward speed and
yaw rate (mask 1511) or heading (mask 2535) in GUIDED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.geo import wrap_pi
from companion.state import ActuatorCommand

UINT16_MAX = 65535  # RC_CHANNELS_OVERRIDE: "ignore this channel"
INT16_MAX = 32767  # MANUAL_CONTROL: "axis unused / release"
MAV_FRAME_BODY_NED = 8
MASK_VEL_YAW_RATE = 1511  # 0x05E7: vx, vy, vz + yaw rate
MASK_VEL_YAW = 2535  # 0x09E7: vx, vy, vz + yaw


@dataclass(frozen=True)
class PwmMapping:
    """One RC input channel's calibration (RCn_MIN/MAX/TRIM/DZ).

    Inverse of ArduPilot's ``pwm_to_angle_dz_trim`` (RC_Channel.cpp): outside
    the dead zone the output is linear from trim +- dz to max / min.
    """

    channel: int
    min_us: int = 1000
    max_us: int = 2000
    trim_us: int = 1500
    dz_us: int = 30
    reversed: bool = False

    def __post_init__(self):
        if not 1 <= self.channel <= 18:
            raise ValueError(f"RC channel {self.channel} is not in 1..18")
        if not (800 <= self.min_us < self.trim_us < self.max_us <= 2200):
            raise ValueError(f"RC{self.channel}: need 800 <= MIN < TRIM < MAX <= 2200, got "
                             f"MIN={self.min_us} TRIM={self.trim_us} MAX={self.max_us}")
        if not 0 <= self.dz_us < min(self.max_us - self.trim_us, self.trim_us - self.min_us):
            raise ValueError(f"RC{self.channel}: DZ={self.dz_us} does not fit between MIN/TRIM/MAX")

    def to_pwm(self, value: float) -> int:
        """Normalised value in [-1, 1] -> PWM in us (0 -> trim)."""
        if not math.isfinite(value):
            raise ValueError(f"RC{self.channel}: non-finite command {value!r}")
        v = min(max(value, -1.0), 1.0)
        if self.reversed:
            v = -v
        if v > 0.0:
            pwm = self.trim_us + self.dz_us + v * (self.max_us - self.trim_us - self.dz_us)
        elif v < 0.0:
            pwm = self.trim_us - self.dz_us + v * (self.trim_us - self.dz_us - self.min_us)
        else:
            pwm = self.trim_us
        return int(round(pwm))

    def from_pwm(self, pwm_us: float) -> float:
        """PWM (e.g. SERVO_OUTPUT_RAW or RC_CHANNELS) -> normalised value, as ArduPilot reads it."""
        if pwm_us > self.trim_us + self.dz_us:
            v = (pwm_us - self.trim_us - self.dz_us) / (self.max_us - self.trim_us - self.dz_us)
        elif pwm_us < self.trim_us - self.dz_us:
            v = (pwm_us - self.trim_us + self.dz_us) / (self.trim_us - self.dz_us - self.min_us)
        else:
            v = 0.0
        v = min(max(v, -1.0), 1.0)
        return -v if self.reversed else v


def mapping_from_params(channel: int, params: dict[str, float]) -> PwmMapping:
    """Build the mapping of RC ``channel`` from autopilot parameters (RCn_MIN/MAX/TRIM/DZ/REVERSED)."""
    p = f"RC{channel}_"
    missing = [p + k for k in ("MIN", "MAX", "TRIM") if p + k not in params]
    if missing:
        raise ValueError(f"autopilot did not report {', '.join(missing)}")
    return PwmMapping(channel, int(params[p + "MIN"]), int(params[p + "MAX"]), int(params[p + "TRIM"]),
                      int(params.get(p + "DZ", 0)), bool(int(params.get(p + "REVERSED", 0))))


@dataclass(frozen=True)
class DirectMapping:
    """Steering and throttle channel mappings (RCMAP_ROLL, RCMAP_THROTTLE)."""

    steering: PwmMapping
    throttle: PwmMapping

    def __post_init__(self):
        if self.steering.channel == self.throttle.channel:
            raise ValueError(f"steering and throttle on the same RC channel {self.steering.channel}")

    def pwm(self, cmd: ActuatorCommand) -> tuple[int, int]:
        """(steering_us, throttle_us) for a command; forward-only throttle tau_m in [0, 1]."""
        c = cmd.clipped()
        return self.steering.to_pwm(c.rudder), self.throttle.to_pwm(c.throttle)

    def feedback(self, steering_us: float, throttle_us: float) -> ActuatorCommand:
        return ActuatorCommand(throttle=self.throttle.from_pwm(throttle_us), rudder=self.steering.from_pwm(steering_us))


DEFAULT_DIRECT_MAPPING = DirectMapping(PwmMapping(1), PwmMapping(3))

#: the autopilot parameters the direct path needs (besides RCn_* of the mapped channels)
RCMAP_PARAMS = ("RCMAP_ROLL", "RCMAP_THROTTLE")


def rc_param_names(steering_channel: int, throttle_channel: int) -> list[str]:
    return [f"RC{ch}_{k}" for ch in (steering_channel, throttle_channel) for k in ("MIN", "MAX", "TRIM", "DZ",
                                                                                    "REVERSED")]


def check_command(cmd: ActuatorCommand) -> str | None:
    """Reason why a command must not be sent, or None."""
    if not (math.isfinite(cmd.throttle) and math.isfinite(cmd.rudder)):
        return f"non-finite actuator command throttle={cmd.throttle!r} rudder={cmd.rudder!r}"
    return None


class DirectOutput:
    """RC_CHANNELS_OVERRIDE / MANUAL_CONTROL from the GCS identity (``gcs_mav``: a pymavlink MAVLink
    whose srcSystem is SYSID_MYGCS)."""

    def __init__(self, gcs_mav, mapping: DirectMapping, target_system: int, target_component: int = 1,
                 message: str = "rc_override"):
        if message not in ("rc_override", "manual_control"):
            raise ValueError(f"unknown direct message {message!r}")
        self.mav = gcs_mav
        self.mapping = mapping
        self.target_system = target_system
        self.target_component = target_component
        self.message = message
        self.last_pwm: tuple[int, int] | None = None

    def send(self, cmd: ActuatorCommand) -> None:
        reason = check_command(cmd)
        if reason:
            raise ValueError(reason)
        c = cmd.clipped()
        if self.message == "manual_control":
            # Rover: y -> steering channel, z -> throttle channel, -1000..1000 over RCn_MIN..MAX (0 = mid).
            y = int(round(c.rudder * 1000))
            z = int(round(c.throttle * 1000))
            self.mav.manual_control_send(self.target_system, INT16_MAX, y, z, INT16_MAX, 0)
            self.last_pwm = self.mapping.pwm(c)
            return
        steer_us, thr_us = self.mapping.pwm(c)
        self._override({self.mapping.steering.channel: steer_us, self.mapping.throttle.channel: thr_us})
        self.last_pwm = (steer_us, thr_us)

    def release(self) -> None:
        """Hand the channels back to the RC receiver (value 0 on channels 1-8, UINT16_MAX-1 on 9-18)."""
        if self.message == "manual_control":
            self.mav.manual_control_send(self.target_system, INT16_MAX, INT16_MAX, INT16_MAX, INT16_MAX, 0)
        else:
            self._override({ch: (0 if ch <= 8 else UINT16_MAX - 1)
                            for ch in (self.mapping.steering.channel, self.mapping.throttle.channel)})
        self.last_pwm = None

    def _override(self, values: dict[int, int]) -> None:
        chans = [UINT16_MAX if ch <= 8 else 0 for ch in range(1, 19)]  # 9-18: 0 = ignore
        for ch, v in values.items():
            chans[ch - 1] = v
        self.mav.rc_channels_override_send(self.target_system, self.target_component, *chans)


@dataclass(frozen=True)
class GuidedSetpoint:
    """Speed and either yaw rate or heading, for the GUIDED path."""

    speed_mps: float
    yaw_rate_rps: float | None = None
    heading_rad: float | None = None

    def __post_init__(self):
        if (self.yaw_rate_rps is None) == (self.heading_rad is None):
            raise ValueError("give exactly one of yaw_rate_rps, heading_rad")
        values = [self.speed_mps, self.yaw_rate_rps if self.yaw_rate_rps is not None else self.heading_rad]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"non-finite guided set-point {self}")


class GuidedOutput:
    """SET_POSITION_TARGET_LOCAL_NED (BODY_NED, velocity + yaw rate or heading) from the companion identity."""

    def __init__(self, mav, target_system: int, target_component: int = 1, boot_ms=lambda: 0):
        self.mav = mav
        self.target_system = target_system
        self.target_component = target_component
        self._boot_ms = boot_ms
        self.last: GuidedSetpoint | None = None

    def send(self, sp: GuidedSetpoint, current_heading_rad: float | None = None) -> None:
        """Send one set-point. In BODY_NED ArduPilot adds the vehicle's heading to ``yaw``, so an absolute
        heading needs ``current_heading_rad`` to be sent as the relative angle."""
        if sp.yaw_rate_rps is not None:
            mask, yaw, yaw_rate = MASK_VEL_YAW_RATE, 0.0, sp.yaw_rate_rps
        else:
            if current_heading_rad is None or not math.isfinite(current_heading_rad):
                raise ValueError("a heading set-point in BODY_NED needs the current heading")
            mask, yaw, yaw_rate = MASK_VEL_YAW, wrap_pi(sp.heading_rad - current_heading_rad), 0.0
        self.mav.set_position_target_local_ned_send(
            int(self._boot_ms()) & 0xFFFFFFFF, self.target_system, self.target_component, MAV_FRAME_BODY_NED, mask,
            0.0, 0.0, 0.0, sp.speed_mps, 0.0, 0.0, 0.0, 0.0, 0.0, yaw, yaw_rate)
        self.last = sp

    def release(self) -> None:
        """Stop: one zero-speed, zero-yaw-rate set-point; then silence (ArduPilot Loiters after 3 s)."""
        self.send(GuidedSetpoint(0.0, yaw_rate_rps=0.0))
        self.last = None
