"""Simulated traffic vessels defined in scenario data (pure stepping).

Each vessel sails with constant velocity, along a waypoint route, and/or
performs scripted manoeuvres at given times ("turn to course X at t",
"change speed to U at t"). Course changes happen at a limited turn rate
and speed changes at a limited acceleration, so manoeuvres look like a
ship's. ``behaviour`` says how a vessel treats the own ship:

- ``straight`` / ``route`` (the default, by whether a route is given): scripted, blind to the own ship;
- ``reactive``: a COLREGs-compliant vessel of its own (sitl.reactive): it reads the encounter from its
  side, gives way to starboard when the rules say so (Rules 14-16), stands on otherwise (Rule 17),
  and resumes its route after the pass;
- ``ignore``: a vessel that ignores its give-way duty (sails its scripted course whatever the rules
  say): named so that a scenario says what it tests.

``dangerous_turn`` makes a sudden turn at a time or when the range to the own ship falls below a
threshold; the vessel then holds that course (no route, no reaction). Vessels that need the own
ship (reactive, range-triggered turns) need ``Traffic.advance_to(t, own=OwnShip(...))``.
Scenario YAML example::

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
      - name: coaster
        behaviour: reactive            # gives way by the rules, stands on otherwise
        reactive: {trigger_range_m: 1500, min_turn_deg: 40}
        north_m: 1000
        east_m: 1500
        course_deg: 270
        speed_mps: 5
      - name: rogue
        behaviour: ignore
        north_m: 2000
        east_m: 300
        course_deg: 180
        dangerous_turn: {range_m: 600, turn_deg: -60, turn_rate_dps: 15}
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config import from_mapping, param
from companion.geo import wrap_pi
from sitl.reactive import (
    OwnShip,
    ReactiveSpec,
    at_risk,
    encounter_from_vessel,
    give_way_course,
    gives_way,
    may_resume,
)

BEHAVIOURS = ("straight", "route", "reactive", "ignore")


@dataclass(frozen=True)
class Manoeuvre:
    """From ``time_s`` on, steer to ``course_deg`` and/or sail at ``speed_mps``."""

    time_s: float = param(min=0.0)
    course_deg: float | None = param(None, min=-360.0, max=360.0)
    speed_mps: float | None = param(None, min=0.0, max=40.0)


@dataclass(frozen=True)
class DangerousTurn:
    """A sudden turn at ``time_s`` or when the range to the own ship first falls below ``range_m``: to
    ``course_deg``, or by ``turn_deg`` (+ starboard), at ``turn_rate_dps`` (default: the vessel's)."""

    time_s: float | None = param(None, min=0.0)
    range_m: float | None = param(None, min=0.0)
    course_deg: float | None = param(None, min=-360.0, max=360.0)
    turn_deg: float | None = param(None, min=-180.0, max=180.0)
    turn_rate_dps: float | None = param(None, min=0.1, max=60.0)
    speed_mps: float | None = param(None, min=0.0, max=40.0)

    def __post_init__(self):
        if (self.time_s is None) == (self.range_m is None):
            raise ValueError("dangerous_turn: give exactly one trigger, time_s or range_m")
        if (self.course_deg is None) == (self.turn_deg is None):
            raise ValueError("dangerous_turn: give exactly one of course_deg (absolute) or turn_deg (relative)")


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
    behaviour: str | None = param(None, choices=(None, *BEHAVIOURS),
                                  doc="straight | route | reactive | ignore (default: route if a route is given)")
    reactive: ReactiveSpec = param(default_factory=ReactiveSpec, doc="tuning of behaviour: reactive")
    dangerous_turn: DangerousTurn | None = param(None)

    def __post_init__(self):
        if self.behaviour is None:
            object.__setattr__(self, "behaviour", "route" if self.route else "straight")
        if self.behaviour == "route" and not self.route:
            raise ValueError(f"vessel '{self.name}': behaviour route needs a route")
        if self.behaviour == "straight" and self.route:
            raise ValueError(f"vessel '{self.name}': behaviour straight with a route (say route, reactive or ignore)")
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

    behaviour: str = "straight"
    state: str = "cruise"  # cruise | give-way (reactive, avoiding) | turned (after a dangerous turn)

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
    """One vessel's stepping: scripted course/speed commands, its route, its behaviour towards the own ship."""

    def __init__(self, spec: VesselSpec, time_s: float = 0.0):
        self.spec = spec
        self.truth = VesselTruth(time_s, spec.name, spec.mmsi, spec.ais_class, spec.north_m, spec.east_m,
                                 wrap_pi(math.radians(spec.course_deg)), spec.speed_mps, spec.length_m,
                                 spec.width_m, ais_on=spec.ais_class != "none", behaviour=spec.behaviour)
        self._course_cmd = self.truth.course_rad  # the scripted / route course (resumed after giving way)
        self._speed_cmd = spec.speed_mps
        self._next_manoeuvre = 0
        self._next_wp = 0
        self._avoid_course: float | None = None  # reactive: the give-way course while avoiding
        self._turned = False  # after the dangerous turn: hold its course
        self._turn_rate_dps = spec.max_turn_rate_dps
        self._next_look_s = time_s
        self._duty = None  # reactive: the encounter as read when the risk of collision began

    @property
    def needs_own_ship(self) -> bool:
        t = self.spec.dangerous_turn
        return self.spec.behaviour == "reactive" or (t is not None and t.range_m is not None)

    def _dangerous_turn(self, x: VesselTruth, own: OwnShip | None) -> None:
        t = self.spec.dangerous_turn
        if t is None or self._turned:
            return
        if t.time_s is not None:
            due = x.time_s >= t.time_s - 1e-9
        else:
            due = own is not None and math.hypot(own.north_m - x.north_m, own.east_m - x.east_m) < t.range_m
        if not due:
            return
        self._turned, self._avoid_course = True, None
        self._course_cmd = (wrap_pi(math.radians(t.course_deg)) if t.course_deg is not None
                            else wrap_pi(x.course_rad + math.radians(t.turn_deg)))
        if t.speed_mps is not None:
            self._speed_cmd = t.speed_mps
        if t.turn_rate_dps is not None:
            self._turn_rate_dps = t.turn_rate_dps

    def _react(self, x: VesselTruth, own: OwnShip) -> None:
        """Rules 14-17 from this vessel's side (sitl.reactive), looked at every decision period."""
        r = self.spec.reactive
        if x.time_s < self._next_look_s - 1e-9:
            return
        while self._next_look_s <= x.time_s + 1e-9:
            self._next_look_s += r.decision_period_s
        if self._avoid_course is not None:
            if may_resume(x.north_m, x.east_m, x.course_rad, self._course_cmd, x.speed_mps, own, r):
                self._avoid_course = None
            return
        if not at_risk(x.north_m, x.east_m, x.course_rad, x.speed_mps, own, r):
            self._duty = None  # no risk of collision (any more): the next encounter is read afresh
            return
        if self._duty is None:  # read once per encounter, then kept (Rule 13(d), Rule 17(a)(i))
            enc = encounter_from_vessel(x.time_s, x.north_m, x.east_m, x.course_rad, x.speed_mps, own)
            self._duty = enc
        if gives_way(self._duty):
            self._avoid_course = give_way_course(x.north_m, x.east_m, x.course_rad, x.speed_mps, own,
                                                 self._duty.situation, r)
            self._duty = None

    def step(self, dt_s: float, own: OwnShip | None = None) -> VesselTruth:
        """Advance ``dt_s``; ``own`` is the own ship at the step's start (needed by ``needs_own_ship``)."""
        s, x = self.spec, self.truth
        t = x.time_s + dt_s
        if not self._turned:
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
        self._dangerous_turn(x, own)
        if s.behaviour == "reactive" and not self._turned and own is not None:
            self._react(x, own)
        course_cmd = self._avoid_course if self._avoid_course is not None else self._course_cmd
        err = wrap_pi(course_cmd - x.course_rad)
        max_turn = math.radians(self._turn_rate_dps) * dt_s
        course = wrap_pi(x.course_rad + max(-max_turn, min(max_turn, err)))
        dv = self._speed_cmd - x.speed_mps
        max_dv = s.max_accel_mps2 * dt_s
        speed = x.speed_mps + max(-max_dv, min(max_dv, dv))
        # integrate with the mean velocity over the step (exact for constant velocity)
        c_mid = x.course_rad + 0.5 * wrap_pi(course - x.course_rad)
        u_mid = 0.5 * (speed + x.speed_mps)
        ais_on = s.ais_class != "none" and (s.ais_off_after_s is None or t < s.ais_off_after_s)
        state = "turned" if self._turned else "give-way" if self._avoid_course is not None else "cruise"
        # built field by field (dataclasses.replace re-reads the class's fields on every call: 2x slower)
        self.truth = VesselTruth(t, x.name, x.mmsi, x.ais_class, x.north_m + u_mid * math.cos(c_mid) * dt_s,
                                 x.east_m + u_mid * math.sin(c_mid) * dt_s, course, speed, x.length_m, x.width_m,
                                 ais_on, x.behaviour, state)
        return self.truth


class Traffic:
    """All traffic vessels, stepped together with a fixed internal step."""

    def __init__(self, specs, time_s: float = 0.0, step_s: float = 0.1):
        self.vessels = [TrafficVessel(s, time_s) for s in specs]
        self.time_s = time_s
        self.step_s = step_s
        self._needs_own = any(v.needs_own_ship for v in self.vessels)

    def advance_to(self, time_s: float, own: OwnShip | tuple[float, float, float, float] | None = None
                   ) -> tuple[VesselTruth, ...]:
        """Step every vessel up to ``time_s`` (idempotent for a time already reached).

        ``own`` = (north_m, east_m, course_rad, speed_mps) of the own ship at ``time_s``; between the
        previous call and ``time_s`` it is dead-reckoned back from there, so the vessels' decisions do
        not depend on how often this is called. Required when a vessel reacts to the own ship.
        """
        if own is None and self._needs_own and self.time_s < time_s - 1e-9:
            names = [v.spec.name for v in self.vessels if v.needs_own_ship]
            raise ValueError(f"traffic vessels {names} react to the own ship: advance_to needs own=")
        if own is not None:
            own = OwnShip(*(float(v) for v in own))
            if not all(math.isfinite(v) for v in own):
                raise ValueError(f"own ship state is not finite: {own}")
        while self.time_s < time_s - 1e-9:
            dt = min(self.step_s, time_s - self.time_s)
            here = None
            if own is not None:  # the own ship at this step's start, dead-reckoned back from time_s
                back = time_s - self.time_s
                here = own._replace(north_m=own.north_m - own.speed_mps * math.cos(own.course_rad) * back,
                                    east_m=own.east_m - own.speed_mps * math.sin(own.course_rad) * back)
            for v in self.vessels:
                v.step(dt, here)
            self.time_s += dt
        return self.truths

    @property
    def truths(self) -> tuple[VesselTruth, ...]:
        return tuple(v.truth for v in self.vessels)
