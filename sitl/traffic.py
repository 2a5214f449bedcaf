"""Simulated traffic vessels defined in scenario data (pure stepping).

Each vessel sails with constant velocity, along a waypoint route, and/or
performs scripted manoeuvres at given times ("turn to course X at t",
"change speed to U at t"). Course changes happen at a limited turn rate
and speed changes at a limited acceleration, so manoeuvres look like a
ship's. Scenario YAML example::

    traffic:
      - name: ferry
        mmsi: 257000001
        ais_class: A          # A, B or none
        north_m: 1500
        east_m: 0
        course_deg: 180
        speed_mps: 5
        length_m: 30
        width_m: 8
        manoeuvres:
          - {time_s: 120, course_deg: 270}
          - {time_s: 200, speed_mps: 2}
      - name: rib
        ais_class: none
        north_m: 0
        east_m: 800
        speed_mps: 8
        route: [[0, 0], [500, -500]]   # [north_m, east_m] waypoints
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from companion.config import from_mapping, param
from companion.geo import wrap_pi


@dataclass(frozen=True)
class Manoeuvre:
    """From ``time_s`` on, steer to ``course_deg`` and/or sail at ``speed_mps``."""

    time_s: float = param(min=0.0)
    course_deg: float | None = param(None, min=-360.0, max=360.0)
    speed_mps: float | None = param(None, min=0.0, max=40.0)


@dataclass(frozen=True)
class VesselSpec:
    """A traffic vessel as written in scenario data."""

    name: str = param("vessel")
    mmsi: int | None = param(None, min=0, max=999_999_999)
    ais_class: str = param("A", choices=("A", "B", "none"), doc="AIS transponder class, or none")
    north_m: float = param(0.0)
    east_m: float = param(0.0)
    course_deg: float = param(0.0, min=-360.0, max=360.0)
    speed_mps: float = param(5.0, min=0.0, max=40.0)
    length_m: float = param(10.0, min=0.5, max=500.0)
    width_m: float = param(3.0, min=0.3, max=80.0)
    max_turn_rate_dps: float = param(10.0, min=0.1, max=60.0, doc="turn rate while changing course")
    max_accel_mps2: float = param(0.5, min=0.01, max=10.0, doc="speed change rate")
    route: tuple[tuple[float, float], ...] = param((), doc="[north_m, east_m] waypoints, sailed in order")
    acceptance_radius_m: float = param(20.0, min=1.0)
    manoeuvres: tuple[Manoeuvre, ...] = param(())
    ais_off_after_s: float | None = param(None, min=0.0, doc="the transponder is switched off from this time")

    def __post_init__(self):
        if self.ais_class != "none" and self.mmsi is None:
            raise ValueError(f"vessel '{self.name}' has AIS class {self.ais_class} but no mmsi")
        times = [m.time_s for m in self.manoeuvres]
        if times != sorted(times):
            raise ValueError(f"vessel '{self.name}': manoeuvres must be in time order")


@dataclass(frozen=True)
class VesselTruth:
    """True state of a traffic vessel at ``time_s`` (NED, over ground)."""

    time_s: float
    name: str
    mmsi: int | None
    ais_class: str
    north_m: float
    east_m: float
    course_rad: float
    speed_mps: float
    length_m: float
    width_m: float
    ais_on: bool = True

    @property
    def v_north_mps(self) -> float:
        return self.speed_mps * math.cos(self.course_rad)

    @property
    def v_east_mps(self) -> float:
        return self.speed_mps * math.sin(self.course_rad)


def load_vessels(items, source: str = "<scenario>") -> tuple[VesselSpec, ...]:
    """Build VesselSpecs from scenario data (a list of mappings)."""
    if not isinstance(items, list | tuple):
        raise ValueError(f"{source}: traffic must be a list of vessels")
    return tuple(from_mapping(VesselSpec, item, source=source, key=f"traffic[{i}]") for i, item in enumerate(items))


class TrafficVessel:
    def __init__(self, spec: VesselSpec, time_s: float = 0.0):
        self.spec = spec
        self.truth = VesselTruth(time_s, spec.name, spec.mmsi, spec.ais_class, spec.north_m, spec.east_m,
                                 wrap_pi(math.radians(spec.course_deg)), spec.speed_mps, spec.length_m,
                                 spec.width_m, ais_on=spec.ais_class != "none")
        self._course_cmd = self.truth.course_rad
        self._speed_cmd = spec.speed_mps
        self._next_manoeuvre = 0
        self._next_wp = 0

    def step(self, dt_s: float) -> VesselTruth:
        s, x = self.spec, self.truth
        t = x.time_s + dt_s
        while self._next_manoeuvre < len(s.manoeuvres) and s.manoeuvres[self._next_manoeuvre].time_s <= x.time_s:
            m = s.manoeuvres[self._next_manoeuvre]
            if m.course_deg is not None:
                self._course_cmd = wrap_pi(math.radians(m.course_deg))
            if m.speed_mps is not None:
                self._speed_cmd = m.speed_mps
            self._next_manoeuvre += 1
        if self._next_wp < len(s.route):
            wn, we = s.route[self._next_wp]
            if math.hypot(wn - x.north_m, we - x.east_m) < s.acceptance_radius_m:
                self._next_wp += 1
            else:
                self._course_cmd = math.atan2(we - x.east_m, wn - x.north_m)
        err = wrap_pi(self._course_cmd - x.course_rad)
        max_turn = math.radians(s.max_turn_rate_dps) * dt_s
        course = wrap_pi(x.course_rad + max(-max_turn, min(max_turn, err)))
        dv = self._speed_cmd - x.speed_mps
        max_dv = s.max_accel_mps2 * dt_s
        speed = x.speed_mps + max(-max_dv, min(max_dv, dv))
        # integrate with the mean velocity over the step (exact for constant velocity)
        c_mid = x.course_rad + 0.5 * wrap_pi(course - x.course_rad)
        u_mid = 0.5 * (speed + x.speed_mps)
        ais_on = s.ais_class != "none" and (s.ais_off_after_s is None or t < s.ais_off_after_s)
        self.truth = replace(x, time_s=t, north_m=x.north_m + u_mid * math.cos(c_mid) * dt_s,
                             east_m=x.east_m + u_mid * math.sin(c_mid) * dt_s, course_rad=course,
                             speed_mps=speed, ais_on=ais_on)
        return self.truth


class Traffic:
    """All traffic vessels, stepped together with a fixed internal step."""

    def __init__(self, specs, time_s: float = 0.0, step_s: float = 0.1):
        self.vessels = [TrafficVessel(s, time_s) for s in specs]
        self.time_s = time_s
        self.step_s = step_s

    def advance_to(self, time_s: float) -> tuple[VesselTruth, ...]:
        """Step every vessel up to ``time_s`` (idempotent for a time already reached)."""
        while self.time_s < time_s - 1e-9:
            dt = min(self.step_s, time_s - self.time_s)
            for v in self.vessels:
                v.step(dt)
            self.time_s += dt
        return self.truths

    @property
    def truths(self) -> tuple[VesselTruth, ...]:
        return tuple(v.truth for v in self.vessels)
