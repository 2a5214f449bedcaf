"""The mid-level planner: one call = one mid-level run of Paper I (Sec. 4.4-4.5, 6.1).

:class:`MidLevelPlanner.plan` takes values (own pose, tracks with their COLREGs labels, static
ellipses, the nominal trajectory, the current, the time) and returns a :class:`MidLevelResult`:
the modified trajectory for the short-term layer (Paper I Fig. 1) and a status. It never raises
on bad luck: a bad input, a start inside an ellipse, a solver failure or a timeout each give a
result with that status, a reason, and the trajectory to follow meanwhile (the previous plan, or
the nominal trajectory when there is none), so the BC-MPC keeps the boat safe.

Per call: relative trajectory tracking (t_b, Paper G eqs. 12-13, or eqs. 14-15); the NLP warm
started from the previous solution shifted in time (or from the reference, Paper C eq. 20); the
homotopy K_xi = [0.1, 1, 10, 100, inf], each step warm started from the last (Sec. 4.5), the steps
before the last capped at ``solver.max_iter_step`` iterations; only the last step when no moving
obstacle is constrained (the slack then changes nothing) or, with ``warm_homotopy``, when the
shifted previous plan is clear of every moving ellipse (within ``homotopy_clear_h``) and no obstacle's
label changed (optionally with a violating tail turned clear first: ``guess_tail_from_step``). Rule 8
(a planned course change is none or at least ``min_course_change_deg``) is decided before the
last homotopy step, on the iterate it starts from (the shifted previous plan, or the K_xi = 100
solution; ``rule8.decide``), and enters that step as bounds on the per-step course change, so a
call is one homotopy sequence; only when Rule 8 applies (a vessel to keep clear of, closing) and
the solution fails the check of the decision does a re-solve follow (the older check-and-re-solve,
rarely needed now).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from companion.colregs.geometry import Situation
from companion.geo import wrap_pi
from companion.model.steady_state import SteadyStateEnvelope
from companion.planning.ellipse import EllipticObstacle, h_o
from companion.planning.guidance import DesiredTrajectory
from companion.planning.mid_level import guess, terms
from companion.planning.mid_level.config import MidLevelConfig
from companion.planning.mid_level.nlp import MOVING_PARAMS, STATIC_PARAMS, MidLevelNlp, NlpInput
from companion.planning.mid_level.reference import path_reference, relative_reference, time_offset
from companion.planning.mid_level.roles import ObstacleRole, roles_from_labels
from companion.planning.mid_level.rule8 import (
    MANOEUVRE_STEP_RAD,
    Rule8Decision,
    anchored_bounds,
    commanded_anchor,
    course_before_manoeuvre,
    decide,
    rotated_path,
)
from companion.state import Track, VesselState

#: Re-solves allowed for Rule 8 per call.
RULE8_SOLVES = 3

OK = "ok"
SOFT = "soft"  # no plan clear of every moving ellipse: the last homotopy step with slack (Sec. 4.5) is followed
STATUSES = (OK, SOFT, "bad-input", "infeasible-start", "solver-failed", "timeout")


@dataclass(frozen=True)
class MidLevelPlan:
    """A solved plan: nodes at ``times_s`` (N_p + 1), pose, relative velocity, SOG and course."""

    times_s: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    heading_rad: np.ndarray
    u_r_mps: np.ndarray  # (N_p,)
    r_rps: np.ndarray  # (N_p,)
    sog_mps: np.ndarray
    course_rad: np.ndarray  # unwrapped
    parts: dict = field(repr=False)  # eta, xr, omega, mu of the solution (the shifted warm start)
    costs: dict = field(default_factory=dict)  # position / control / colregs terms of the objective
    reference_ne: np.ndarray | None = None  # (N_p, 2) the relative desired positions p_bar_d,1..N_p

    def trajectory(self) -> DesiredTrajectory:
        return DesiredTrajectory(tuple(self.times_s), tuple(self.north_m), tuple(self.east_m))

    def course_changes_deg(self) -> list[float]:
        """Net course change of each manoeuvre (runs of same-sign steps above 0.5 deg), degrees."""
        return [math.degrees(c) for c in manoeuvres(np.diff(self.course_rad))]


@dataclass(frozen=True)
class MidLevelResult:
    """One mid-level run. ``trajectory`` is what the short-term layer follows until the next run."""

    time_s: float
    status: str
    reason: str
    trajectory: DesiredTrajectory
    plan: MidLevelPlan | None
    fallback: str | None  # None (new plan), "previous plan" or "nominal trajectory"
    t_b_s: float = math.nan
    iterations: tuple[int, ...] = ()
    step_status: tuple[str, ...] = ()
    solve_s: float = 0.0
    roles: Mapping[int, ObstacleRole] = field(default_factory=dict)
    rule8_adjusted: bool = False
    rule8_ok: bool = True
    homotopy_steps: int = 0  # homotopy steps solved (5; fewer when a step needed no slack; 1 when skipped: homotopy)
    stand_on: str = ""  # Rule 17(a)(i) hold: "" none, "held to N s" (course and speed fixed that long), or dropped

    @property
    def ok(self) -> bool:
        return self.status == OK


def manoeuvres(dchi: np.ndarray) -> list[float]:
    """Group per-step course changes into manoeuvres (maximal runs of same-sign |dchi| > 0.5 deg);
    returns each run's net change (rad)."""
    out, run, sign = [], 0.0, 0
    for d in np.asarray(dchi, dtype=float):
        s = 0 if abs(d) <= MANOEUVRE_STEP_RAD else int(np.sign(d))
        if s != 0 and s == sign:
            run += d
            continue
        if sign != 0:
            out.append(run)
        run, sign = (d, s) if s != 0 else (0.0, 0)
    if sign != 0:
        out.append(run)
    return out


class MidLevelPlanner:
    """Holds the NLP (built once) and the previous solution (for the shifted warm start and fallback)."""

    def __init__(self, config: MidLevelConfig, envelope: SteadyStateEnvelope):
        self.config = config
        self.envelope = envelope
        self._nlps: dict[int, MidLevelNlp] = {}
        self.previous: MidLevelResult | None = None  # last result with a plan
        self._last_plan: MidLevelPlan | None = None
        self._last_labels: dict | None = None  # labels of the slotted tracks of the last plan
        self._scales: dict[int, float] = {}  # track id -> ellipse scale < 1 while own ship started inside it
        self._anchor: float | None = None  # course held since the last apparent change (rule8.commanded_anchor)
        self._before: float | None = None  # course before the previous plan's manoeuvre under way at t0
        self._held: tuple[float, float] | None = None  # heading and u_r held since a stand-on duty began
        self._port_anchor: float | None = None  # course no plan turns to port of (Rules 14(a), 17(c))

    def reset(self) -> None:
        self.previous = None
        self._last_plan = None
        self._last_labels = None
        self._scales = {}
        self._anchor = None
        self._before = None
        self._held = None
        self._port_anchor = None

    def nlp_for(self, n_obstacles: int, n_static: int | None = None) -> MidLevelNlp:
        """The NLP with the smallest slot buckets holding ``n_obstacles`` moving and ``n_static``
        static obstacles (default: all static slots); each size built once, on first use."""
        cfg = self.config

        def bucket(n, buckets, top):
            sizes = sorted({min(b, top) for b in buckets} | {top})
            return next(b for b in sizes if b >= min(n, top))

        size = (bucket(n_obstacles, cfg.slot_buckets, cfg.max_moving),
                bucket(cfg.max_static if n_static is None else n_static, cfg.static_buckets, cfg.max_static))
        if size not in self._nlps:
            self._nlps[size] = MidLevelNlp(cfg, self.envelope, moving_slots=size[0], static_slots=size[1])
        return self._nlps[size]

    # ------------------------------------------------------------------ helpers
    def fallback(self, t0: float, status: str, reason: str, nominal: DesiredTrajectory, **kw) -> MidLevelResult:
        """The result of a run that made no new plan: the previous plan, else the nominal trajectory."""
        if self._last_plan is not None:
            return MidLevelResult(t0, status, reason, self._last_plan.trajectory(), None, "previous plan", **kw)
        return MidLevelResult(t0, status, reason, nominal, None, "nominal trajectory", **kw)

    def _reference(self, nominal: DesiredTrajectory, t0: float, north: float, east: float):
        cfg = self.config
        times = t0 + cfg.step_s * np.arange(1, cfg.n_steps + 1)
        t_b = time_offset(nominal, t0, north, east)
        if cfg.reference == "path":
            pts = np.column_stack([nominal.north_m, nominal.east_m])
            spd = np.hypot(*np.diff(pts, axis=0).T) / np.diff(nominal.times_s)
            return path_reference(pts, spd, t0, times, north, east), t_b
        return relative_reference(nominal, times, t_b), t_b

    def _slots(self, t0: float, own: VesselState, tracks: Sequence[Track], roles: Mapping[int, ObstacleRole]):
        cfg = self.config
        mov = np.zeros((cfg.max_moving, MOVING_PARAMS))
        mov[:, 4] = 1.0
        used = []
        # nearest first when there are more tracks than slots
        order = sorted(tracks, key=lambda tr: math.hypot(tr.north_m - own.north_m, tr.east_m - own.east_m))
        n_so = n_em = 0
        for tr in order:
            role = roles.get(tr.track_id)
            if role is None:
                continue
            n_so += role.amplify == "SO"
            n_em += role.amplify == "EM"
            if not (role.constrained or role.potential):
                continue
            if len(used) >= cfg.max_moving:
                continue
            j = len(used)
            dt = t0 - tr.time_s
            n0, e0 = tr.north_m + tr.v_north_mps * dt, tr.east_m + tr.v_east_mps * dt
            spd = math.hypot(tr.v_north_mps, tr.v_east_mps)
            chi = math.atan2(tr.v_east_mps, tr.v_north_mps) if spd > 0.1 else 0.0
            mov[j] = (n0, e0, tr.v_north_mps, tr.v_east_mps, math.cos(chi), math.sin(chi),
                      float(role.constrained), float(role.potential == "HO"), float(role.potential == "GW"))
            used.append(tr.track_id)
        gain = 1.0 + cfg.k_so * n_so + cfg.k_em * n_em
        return mov, used, gain

    def _shrink_inside(self, own: VesselState, mov: np.ndarray, used: list, roles: Mapping[int, ObstacleRole]):
        """Own ship inside the ellipse (eq. 31) of an obstacle that has a constraint and no potential (SF, OT,
        constrained SO): shrink that ellipse uniformly (its cos/sin parameters divided by the scale, which
        scales both normalised axes of eq. 4) so own ship is ``inside_shrink`` outside it. The scale only
        shrinks again when own ship is inside the shrunk ellipse, and grows back towards 1 as she moves out."""
        cfg = self.config
        scales = {}
        for j, tid in enumerate(used):
            o = mov[j]
            if not o[6] or roles[tid].potential is not None:
                continue
            dn, de = own.north_m - o[0], own.east_m - o[1]
            rho = math.hypot((dn * o[4] + de * o[5]) / cfg.moving_semi_major_m,
                             (-dn * o[5] + de * o[4]) / cfg.moving_semi_minor_m)
            prev = self._scales.get(tid, 1.0)
            s = rho / cfg.inside_shrink if rho < prev else max(prev, min(1.0, rho / cfg.inside_shrink))
            if s < 1.0:
                s = max(s, 1e-3)
                mov[j, 4:6] = o[4:6] / s
                scales[tid] = s
        self._scales = scales
        return scales

    def static_margins(self, own: VesselState, ellipses: Sequence[EllipticObstacle]) -> list[float]:
        """The margin of each static ellipse: ``static_margin_m``, or (with ``inside_shrink`` > 0, as the high
        level does for a start within the margin) the largest one that leaves own ship ``inside_shrink``
        outside it, when she is within the full margin but outside the ellipse itself (a BC-MPC manoeuvre or a
        quay took her there: Paper I would keep its previous plan until she is out). Own ship inside the
        ellipse itself keeps the full margin: an infeasible start."""
        cfg = self.config
        full, f2 = cfg.static_margin_m, cfg.inside_shrink ** 2
        out = []
        for e in ellipses:
            c, s = math.cos(e.orientation_rad), math.sin(e.orientation_rad)
            dn, de = own.north_m - e.north_m, own.east_m - e.east_m
            along, across = dn * c + de * s, -dn * s + de * c

            def q(m, along=along, across=across, e=e):  # normalised radius squared with margin m (eq. 4)
                return (along / (e.semi_major_m + m)) ** 2 + (across / (e.semi_minor_m + m)) ** 2

            if cfg.inside_shrink <= 0.0 or q(full) >= f2 or q(0.0) <= 1.0:
                out.append(full)
                continue
            target, lo, hi = min(f2, q(0.0)), 0.0, full
            for _ in range(40):  # q decreases with m: the largest m with q(m) >= target
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if q(mid) >= target else (lo, mid)
            out.append(lo)
        return out

    def _static(self, ellipses: Sequence[EllipticObstacle], margins: Sequence[float]):
        cfg = self.config
        sta = np.zeros((cfg.max_static, STATIC_PARAMS))
        sta[:, 2:5] = 1.0
        padded = [e.padded(m) for e, m in zip(ellipses, margins, strict=True)]
        for j, e in enumerate(padded[:cfg.max_static]):
            sta[j] = (e.north_m, e.east_m, 1 / e.semi_major_m, 1 / e.semi_minor_m, math.cos(e.orientation_rad),
                      math.sin(e.orientation_rad), 1.0)
        return sta, padded

    @staticmethod
    def _outside(points: np.ndarray, ellipses: Sequence[EllipticObstacle], factor: float = 1.05) -> np.ndarray:
        """``points`` (K, 2) with those inside an ellipse moved out along the ray from its centre
        (a cold guess through a static obstacle otherwise costs IPOPT hundreds of iterations)."""
        pts = points.copy()
        for e in ellipses:
            c, s = math.cos(e.orientation_rad), math.sin(e.orientation_rad)
            dn, de = pts[:, 0] - e.north_m, pts[:, 1] - e.east_m
            q = ((dn * c + de * s) / e.semi_major_m) ** 2 + ((-dn * s + de * c) / e.semi_minor_m) ** 2
            inside = q < factor ** 2
            scale = factor / np.sqrt(np.maximum(q[inside], 1e-6))
            pts[inside, 0] = e.north_m + dn[inside] * scale
            pts[inside, 1] = e.east_m + de[inside] * scale
        return pts

    def _shifted_available(self, t0: float) -> bool:
        plan, cfg = self._last_plan, self.config
        return plan is not None and 0 <= t0 - plan.times_s[0] < cfg.horizon_s - cfg.step_s

    def homotopy(self, nlp: MidLevelNlp, x0: np.ndarray, moving: np.ndarray, labels: dict,
                 shifted: bool) -> tuple[float, ...]:
        """The K_xi steps of this run (Sec. 4.5): all of them, or only the last one when no moving
        obstacle is constrained (xi is then 0 for every K_xi > 0: the steps solve the same problem),
        or, with ``warm_homotopy``, when the guess is the shifted previous plan, it is outside every
        constrained moving ellipse at every step (h of eq. 4 at most ``homotopy_clear_h``: a plan touching an
        ellipse is ~1e-8 inside it) and the slotted tracks and their labels are those
        of the previous plan (our choice: the slack is there to move a guess through an obstacle
        after the situation changed, which did not happen)."""
        cfg = self.config
        steps = cfg.homotopy
        constrained = moving[:, 6] > 0.5
        if not constrained.any():
            return steps[-1:]
        if not (cfg.warm_homotopy and shifted and labels == self._last_labels):
            return steps
        eta = nlp.split(x0)["eta"]
        h = guess.ellipse_h(eta[0], eta[1], moving, np.zeros((0, STATIC_PARAMS)), cfg.step_s,
                            1 / cfg.moving_semi_major_m, 1 / cfg.moving_semi_minor_m, cfg.ellipse_epsilon)
        # clear within homotopy_clear_h: a plan that touches an ellipse is up to ~1e-8 inside it (IPOPT relaxes
        # its bounds), and a strict h <= 0 ran the whole homotopy for it
        return steps if np.any(h > cfg.homotopy_clear_h) else steps[-1:]

    def _clear_tail(self, nlp: MidLevelNlp, x: np.ndarray, moving: np.ndarray, static: np.ndarray, labels: dict,
                    shifted: bool) -> np.ndarray:
        """The shifted previous plan with its tail turned clear of the ellipses it runs into (guess.turned_tail),
        when nothing else changed (the slotted tracks and labels of the previous plan) and the first node inside
        an ellipse is at or after ``guess_tail_from_step``; else ``x`` unchanged."""
        cfg = self.config
        if not (cfg.guess_tail_from_step > 0 and cfg.warm_homotopy and shifted and labels == self._last_labels):
            return x
        parts = nlp.split(x)
        out = guess.turned_tail(parts["eta"], parts["xr"], moving, static, cfg.step_s, 1 / cfg.moving_semi_major_m,
                                1 / cfg.moving_semi_minor_m, cfg.ellipse_epsilon, self.envelope.r_max_rps,
                                cfg.homotopy_clear_h, cfg.guess_tail_from_step)
        if out is None:
            return x
        parts["eta"], parts["xr"] = out
        return nlp.join(parts)

    def _guess(self, nlp: MidLevelNlp, t0: float, eta0: np.ndarray, p_ref: np.ndarray, current,
               static: Sequence[EllipticObstacle] = ()) -> np.ndarray:
        """The previous solution shifted to t0 (the tail held), or the reference (Paper C eq. 20)."""
        cfg = self.config
        n, h = cfg.n_steps, cfg.step_s
        plan = self._last_plan
        if self._shifted_available(t0):
            s = int(round((t0 - plan.times_s[0]) / h))
            parts = dict(plan.parts)
            parts["xi"] = np.zeros((nlp.m_max, n))
            out = {}
            for name, arr in parts.items():
                if arr.size == 0:
                    out[name] = arr
                    continue
                shifted = np.concatenate([arr[:, s:], np.repeat(arr[:, -1:], s, axis=1)], axis=1)
                out[name] = shifted
            eta = out["eta"]
            if s > 0:  # extrapolate the tail along the last step
                d = parts["eta"][:, -1] - parts["eta"][:, -2]
                for i in range(s):
                    eta[:, n + 1 - s + i] = parts["eta"][:, -1] + (i + 1) * d
            eta[:, 0] = eta0
            return nlp.join(out)
        pts = np.vstack([eta0[:2], self._outside(p_ref, static)])
        d = np.diff(pts, axis=0)
        psi = np.unwrap(np.concatenate([[eta0[2]], np.arctan2(d[:, 1], d[:, 0])]))
        psi[1:] = psi[1:] + 2 * np.pi * np.round((eta0[2] - psi[1]) / (2 * np.pi))
        vg = d / h - np.asarray(current)
        u_r = np.clip(np.hypot(vg[:, 0], vg[:, 1]), self.envelope.u_min(0.0), self.envelope.u_max(0.0))
        eta = np.vstack([pts.T, psi])
        xr = np.vstack([u_r, np.zeros(n)])
        return nlp.join({"eta": eta, "xr": xr, "omega": np.zeros((2, n)), "mu": (pts[1:] - p_ref).T,
                         "xi": np.zeros((nlp.m_max, n))})

    # ------------------------------------------------------------------ the call
    def plan(self, own: VesselState, tracks: Sequence[Track], labels: Mapping[int, Situation],
             nominal: DesiredTrajectory, static: Sequence[EllipticObstacle] = (),
             current_ned_mps=(0.0, 0.0), time_s: float | None = None,
             stand_on_until_s: float | None = None, no_port_until_s: float | None = None) -> MidLevelResult:
        """One mid-level run at ``time_s`` (default: own.time_s). See the module docstring.
        ``stand_on_until_s`` (roles.stand_on_until): own ship stands on until then; with ``stand_on_hold`` the
        plan keeps the course and speed of the duty's start up to it (:meth:`_hold_bounds`);
        ``no_port_until_s`` (roles.no_port_turn_until): with ``no_port_turn`` the plan does not turn to port of
        the course of the restriction's start before then (:meth:`_port_bounds`)."""
        t0 = float(own.time_s if time_s is None else time_s)
        if no_port_until_s is None or not self.config.no_port_turn:
            self._port_anchor, no_port_until_s = None, None
        if stand_on_until_s is None or not self.config.stand_on_hold:
            self._held = None
            return self._plan(own, tracks, labels, nominal, static, current_ned_mps, t0, None, no_port_until_s)
        res = self._plan(own, tracks, labels, nominal, static, current_ned_mps, t0, stand_on_until_s,
                         no_port_until_s)
        if res.status not in ("solver-failed", SOFT):
            return res
        # the held course and speed cannot be kept (a static obstacle ahead): plan freely this run, and say so
        free = self._plan(own, tracks, labels, nominal, static, current_ned_mps, t0, None, no_port_until_s)
        return dataclasses.replace(free, stand_on=f"hold dropped ({res.status}: {res.reason})"[:120])

    def speed_cap(self, nominal: DesiredTrajectory, t0: float, current_ned_mps=(0.0, 0.0)) -> float:
        """The highest speed through the water u_r a plan may ask for: ``max_speed_factor`` x the fastest one
        the nominal trajectory needs over the horizon (its ground velocity less the current, eq. 17b), as the
        BC-MPC caps its speed reference (bcmpc.nominal_speed), so the layer below can follow the plan."""
        if self.config.max_speed_factor <= 0:
            return math.inf
        ts = np.asarray(nominal.times_s)
        dt = np.diff(ts)
        u_r = np.hypot(np.diff(nominal.north_m) / dt - current_ned_mps[0], np.diff(nominal.east_m) / dt
                       - current_ned_mps[1])
        on = (ts[1:] >= t0) & (ts[:-1] <= t0 + self.config.horizon_s)
        return self.config.max_speed_factor * float(u_r[on].max() if on.any() else u_r[-1])

    def _plan_covering(self, t0: float) -> MidLevelPlan | None:
        """The previous plan if it spans ``t0`` (what the boat is following now), else None."""
        plan = self._last_plan
        return plan if plan is not None and plan.times_s[0] <= t0 <= plan.times_s[-1] else None

    def _hold_bounds(self, t0: float, until_s: float, psi0: float, own: VesselState, current) -> np.ndarray:
        """Rule 17(a)(i) as bounds on x_r (2, N_p; NaN = free): u_r and heading of the duty's start (the
        previous plan's at the first held run, what the boat was following; else measured), heading rate 0,
        up to the node at or after ``until_s``; the first step turns back onto the held heading."""
        n, h = self.config.n_steps, self.config.step_s
        if self._held is None:
            plan = self._plan_covering(t0)
            if plan is not None:
                k = min(int((t0 - plan.times_s[0]) // h), n - 1)
                self._held = (float(np.interp(t0, plan.times_s, plan.heading_rad)), float(plan.u_r_mps[k]))
            else:
                vn = own.sog_mps * math.cos(own.cog_rad) - float(current[0])
                ve = own.sog_mps * math.sin(own.cog_rad) - float(current[1])
                self._held = (psi0, math.hypot(vn, ve))
        psi_held, u_held = self._held
        env = self.envelope
        u_held = float(np.clip(u_held, env.u_min(0.0), env.u_max(0.0)))
        k_end = n if not math.isfinite(until_s) else int(np.clip(math.ceil((until_s - t0) / h - 1e-9), 1, n))
        fixed = np.full((2, n), np.nan)
        fixed[0, :k_end] = u_held
        fixed[1, :k_end] = 0.0
        fixed[1, 0] = float(np.clip(wrap_pi(psi_held - psi0) / h, 0.5 * env.r_min_rps, 0.5 * env.r_max_rps))
        return fixed

    def _port_bounds(self, t0: float, until_s: float, chi0: float) -> np.ndarray:
        """Rules 14(a) / 17(c) as lower bounds on the course at nodes 1..N_p (unwrapped near ``chi0``; -inf =
        free): ``no_port_tolerance_deg`` to port of the course at the restriction's start (the previous plan's
        at its first run, what the boat was following; else measured), up to ``until_s``."""
        n, h = self.config.n_steps, self.config.step_s
        if self._port_anchor is None:
            plan = self._plan_covering(t0)
            self._port_anchor = chi0 if plan is None else float(np.interp(t0, plan.times_s, plan.course_rad))
        anchor = chi0 + float(wrap_pi(self._port_anchor - chi0))
        times = t0 + h * np.arange(1, n + 1)
        return np.where(times <= until_s, anchor - math.radians(self.config.no_port_tolerance_deg), -math.inf)

    def _plan(self, own: VesselState, tracks: Sequence[Track], labels: Mapping[int, Situation],
              nominal: DesiredTrajectory, static: Sequence[EllipticObstacle], current_ned_mps, t0: float,
              stand_on_until_s: float | None, no_port_until_s: float | None = None) -> MidLevelResult:
        cfg = self.config
        roles = roles_from_labels(labels)
        vals = (t0, own.north_m, own.east_m, own.sog_mps, own.cog_rad, *np.asarray(current_ned_mps, dtype=float))
        heading = own.heading_rad if math.isfinite(own.heading_rad) else own.cog_rad
        if not all(math.isfinite(float(v)) for v in (*vals, heading)) or any(
                not all(math.isfinite(v) for v in (tr.time_s, tr.north_m, tr.east_m, tr.v_north_mps,
                                                   tr.v_east_mps)) for tr in tracks):
            return self.fallback(t0, "bad-input", "non-finite own-ship, current or track values", nominal,
                                  roles=roles)
        # unwrap the heading near the previous plan
        psi0 = float(wrap_pi(heading))
        if self._last_plan is not None:
            ref_psi = float(np.interp(t0, self._last_plan.times_s, self._last_plan.heading_rad))
            psi0 += 2 * math.pi * round((ref_psi - psi0) / (2 * math.pi))
        chi0 = psi0 + float(wrap_pi(own.cog_rad - heading))
        eta0 = np.array([own.north_m, own.east_m, psi0])
        self._update_anchor(t0)
        p_ref, t_b = self._reference(nominal, t0, own.north_m, own.east_m)
        mov, used, gain = self._slots(t0, own, tracks, roles)
        nlp = self.nlp_for(len(used), len(static))
        mov = mov[:nlp.m_max]
        margins = self.static_margins(own, static)
        sta, padded = self._static(static, margins)
        sta = sta[:nlp.d_max]
        if cfg.inside_shrink > 0.0:
            self._shrink_inside(own, mov, used, roles)
        # start inside an ellipse: the NLP has no feasible point (Paper I Sec. 6.1)
        for i, e in enumerate(padded):
            if h_o(own.north_m, own.east_m, e, epsilon=cfg.ellipse_epsilon) > 0:
                return self.fallback(t0, "infeasible-start", f"own ship inside static obstacle {i} "
                                      f"(with the {margins[i]:.0f} m margin)", nominal, roles=roles, t_b_s=t_b)
        for j, tid in enumerate(used):
            o = mov[j]
            if o[6] and terms.h_ellipse(own.north_m, own.east_m, o[0], o[1], 1 / cfg.moving_semi_major_m,
                                        1 / cfg.moving_semi_minor_m, o[4], o[5], cfg.ellipse_epsilon) > 0:
                return self.fallback(t0, "infeasible-start", f"own ship inside the ellipse of track {tid}", nominal,
                                      roles=roles, t_b_s=t_b)
        inp = NlpInput(eta0, float(own.sog_mps), chi0, np.asarray(current_ned_mps, dtype=float), p_ref, mov, sta,
                       gain)
        hold = None if stand_on_until_s is None else self._hold_bounds(t0, stand_on_until_s, psi0, own,
                                                                         current_ned_mps)
        u_r_max = self.speed_cap(nominal, t0, current_ned_mps)
        if hold is not None:  # the speed held may be above it (she was faster than the route): it stays feasible
            u_r_max = max(u_r_max, float(np.nanmax(hold[0])))
        shifted = self._shifted_available(t0)
        x = self._guess(nlp, t0, eta0, p_ref, current_ned_mps, padded)
        labels_used = {tid: roles[tid].label for tid in used}
        x = self._clear_tail(nlp, x, mov, sta, labels_used, shifted)
        steps = self.homotopy(nlp, x, mov, labels_used, shifted)
        lam_x = lam_g = None
        iters, stats = [], []
        total = 0.0
        sol = None
        movers = [(roles[tr.track_id].label, tr.north_m + tr.v_north_mps * (t0 - tr.time_s),
                   tr.east_m + tr.v_east_mps * (t0 - tr.time_s), tr.v_north_mps, tr.v_east_mps)
                  for tr in tracks if tr.track_id in roles]
        decision = Rule8Decision(False)
        solved, unbounded = 0, False  # homotopy steps solved; the last one solved again without the Rule-8 bounds
        soft = None  # the last solved step with slack (finite K_xi): the plan when K_xi = inf has none
        i = 0
        while i < len(steps):
            k_xi, last = steps[i], i == len(steps) - 1
            capped = not last and cfg.solver.max_iter_step < cfg.solver.max_iter
            if last and hold is None:  # the Rule-8 decision, on the iterate the last step starts from (rule8.decide)
                decision = self._decide_rule8(nlp, x, inp, movers)
            sol = nlp.solve(inp, k_xi, x, lam_x, lam_g, max_iter=cfg.solver.max_iter_step if capped else None,
                            dchi_bounds=decision.bounds if last else None, xr_fixed=hold)
            iters.append(sol.iterations)
            stats.append(sol.status)
            total += sol.solve_s
            solved += 1
            if last and not sol.success and decision.bounds is not None and total <= cfg.solver.timeout_s:
                # the decided course changes may be infeasible (a change held that was needed to keep clear)
                sol = nlp.solve(inp, k_xi, x, lam_x, lam_g)
                iters.append(sol.iterations)
                stats.append(sol.status)
                total += sol.solve_s
                unbounded = True
            if np.all(np.isfinite(sol.x)):  # a diverged intermediate iterate does not replace the guess
                x, lam_x, lam_g = sol.x, sol.lam_x, sol.lam_g
            if not last and sol.success:
                soft = (sol, k_xi)
            if total > cfg.solver.timeout_s or sol.status == "Maximum_WallTime_Exceeded":
                return self.fallback(t0, "timeout", f"over the {cfg.solver.timeout_s:.3f} s budget after "
                                      f"{len(iters)} homotopy steps ({total:.3f} s)", nominal, roles=roles,
                                      t_b_s=t_b, iterations=tuple(iters), step_status=tuple(stats), solve_s=total)
            # a step that needed no slack: xi = 0 stays optimal for every larger K_xi (eq. 29 linear in xi >= 0),
            # so the steps up to the last (K_xi = inf, and the Rule-8 bounds) would solve the same problem again
            i = len(steps) - 1 if not last and sol.success and self._slack_free(nlp, sol.x) else i + 1
        assert sol is not None
        if not sol.success and soft is not None and cfg.soft_plan:
            return self._soft_result(nlp, t0, inp, soft, sol.status, used, t_b, roles, tuple(iters), tuple(stats),
                                     total, solved, labels_used)
        if not sol.success:
            return self.fallback(t0, "solver-failed", f"IPOPT: {sol.status}", nominal, roles=roles, t_b_s=t_b,
                                  iterations=tuple(iters), step_status=tuple(stats), solve_s=total)
        plan = self._make_plan(nlp, t0, sol.x, inp)

        def bounded_again(**extra):  # K_xi = inf once more from the solution, the bounds in force and ``extra``
            nonlocal total
            again = nlp.solve(inp, math.inf, sol.x, dchi_bounds=None if unbounded else decision.bounds,
                              xr_fixed=hold, u_r_max_mps=u_r_max, **extra)
            iters.append(again.iterations)
            stats.append(again.status)
            total += again.solve_s
            return again

        if float(np.max(plan.u_r_mps)) > u_r_max + 1e-6:  # faster than the BC-MPC would follow: again, capped
            # (a re-solve only then: the bound in every solve cost IPOPT iterations on the common path)
            sol2 = bounded_again()
            if sol2.success:
                sol, plan = sol2, self._make_plan(nlp, t0, sol2.x, inp)
        port = None if no_port_until_s is None else self._port_bounds(t0, no_port_until_s, chi0)
        if port is not None and bool(np.any(plan.course_rad[1:] < port - 1e-6)):
            # a turn to port before the head-on vessel is passed / of a stand-on vessel on the port side (the
            # return to the route): again with the course bounded (only then, as the speed cap)
            sol2 = bounded_again(chi_min=port)
            if sol2.success:
                sol, plan = sol2, self._make_plan(nlp, t0, sol2.x, inp)
            else:
                port = None  # "if the circumstances of the case admit" (17(c)): the unbounded plan stands
        adjusted = decision.bounds is not None and not unbounded
        rule8_ok = True
        if cfg.min_course_change_deg > 0 and hold is None:  # standing on: no avoiding manoeuvre to check
            # the check of the decision: the solution may close on a vessel the iterate did not, or leave the
            # decided bounds' manoeuvres short; then (rarely) the re-solves of the check
            if not decision.applies:
                decision = self._decide_rule8(nlp, sol.x, inp, movers)
            anchor, hold_first = decision.anchor_rad, decision.hold_first
            bounds = self._rule8_bounds(plan, anchor=anchor, hold_first=hold_first) if decision.applies else None
            round_up = False
            for _ in range(RULE8_SOLVES):
                if bounds is None:
                    break
                sol2 = nlp.solve(inp, math.inf, sol.x, dchi_bounds=bounds, u_r_max_mps=u_r_max, chi_min=port)
                iters.append(sol2.iterations)
                stats.append(sol2.status)
                total += sol2.solve_s
                if not sol2.success:
                    if round_up:
                        break
                    # holding a small change may be infeasible (it was needed to keep clear): retry without holds
                    round_up = True
                    bounds = self._rule8_bounds(plan, round_up=True)
                    continue
                plan, adjusted, sol = self._make_plan(nlp, t0, sol2.x, inp), True, sol2
                new = self._rule8_bounds(plan, anchor=None if round_up else anchor, hold_first=hold_first)
                if new is not None:  # keep the bounds already set, add the new ones
                    new = (np.maximum(bounds[0], new[0]), np.minimum(bounds[1], new[1]))
                    new = (np.minimum(new[0], new[1]), new[1])
                bounds = new
            if decision.applies:
                rule8_ok = self._rule8_bounds(plan, anchor=None if round_up else anchor,
                                              hold_first=hold_first) is None
        if total > cfg.solver.timeout_s:
            return self.fallback(t0, "timeout", f"over the {cfg.solver.timeout_s:.3f} s budget ({total:.3f} s)",
                                  nominal, roles=roles, t_b_s=t_b, iterations=tuple(iters),
                                  step_status=tuple(stats), solve_s=total)
        self._last_plan = plan
        self._last_labels = labels_used
        res = MidLevelResult(t0, OK, "", plan.trajectory(), plan, None, t_b, tuple(iters), tuple(stats), total,
                             roles, adjusted, rule8_ok, solved,
                             "" if hold is None else f"held to {min(stand_on_until_s - t0, 1e9):.0f} s")
        self.previous = res
        return res

    def _soft_result(self, nlp: MidLevelNlp, t0: float, inp: NlpInput, soft, why: str, used: list, t_b: float,
                     roles, iters: tuple, stats: tuple, total: float, solved: int, labels_used: dict) -> MidLevelResult:
        """K_xi = inf has no solution (no path clear of every moving ellipse, eq. 31): the last homotopy step
        that solved, whose slack xi (eq. 32) is the least violation its K_xi buys, is the plan. It was made for
        this situation, unlike the previous plan, and the BC-MPC keeps the boat out of collision (Paper I:
        the short-term layer's job at close range). Reported as status ``soft``, with the worst slack."""
        sol, k_xi = soft
        plan = self._make_plan(nlp, t0, sol.x, inp)
        xi = nlp.split(sol.x)["xi"]
        worst = int(np.argmax(xi.max(axis=1))) if xi.size else 0
        tid = used[worst] if worst < len(used) else None
        reason = (f"no plan clear of every vessel's ellipse (K_xi = inf: IPOPT {why}); the K_xi = {k_xi:g} plan, "
                  f"slack up to {float(xi.max()) if xi.size else 0.0:.2f} on track {tid}")
        self._last_plan, self._last_labels = plan, labels_used
        res = MidLevelResult(t0, SOFT, reason, plan.trajectory(), plan, None, t_b, iters, stats, total, roles,
                             False, True, solved)
        self.previous = res
        return res

    def _slack_free(self, nlp: MidLevelNlp, x: np.ndarray) -> bool:
        """Every homotopy slack xi of ``x`` at most ``homotopy_exit_xi`` (never with the option at 0)."""
        tol = self.config.homotopy_exit_xi
        xi = nlp.split(x)["xi"]
        return tol > 0.0 and (xi.size == 0 or float(np.max(xi)) <= tol)

    def _make_plan(self, nlp: MidLevelNlp, t0: float, x: np.ndarray, inp: NlpInput) -> MidLevelPlan:
        cfg = self.config
        parts = nlp.split(x)
        ev = nlp.evaluate(x, inp)
        eta = parts["eta"]
        times = t0 + cfg.step_s * np.arange(cfg.n_steps + 1)
        return MidLevelPlan(times, eta[0].copy(), eta[1].copy(), eta[2].copy(), parts["xr"][0].copy(),
                            parts["xr"][1].copy(), ev["sog"], ev["course"],
                            {k: v.copy() for k, v in parts.items() if k != "xi"},
                            {k: v for k, v in ev.items() if k.startswith("cost")}, inp.p_ref.copy())

    def _update_anchor(self, t0: float) -> None:
        """Carry the held course across plans: the previous plan's course at ``t0``, moved only by a change
        of at least ``no_change_deg`` (rule8.commanded_anchor); none without a previous plan covering t0."""
        plan = self._plan_covering(t0)
        commanded = None if plan is None else float(np.interp(t0, plan.times_s, plan.course_rad))
        self._anchor = commanded_anchor(self._anchor, commanded, self.config.no_change_deg)
        self._before = None
        if commanded is not None:
            executed = int(round((t0 - plan.times_s[0]) / self.config.step_s))
            self._before = course_before_manoeuvre(plan.course_rad, executed, self.config.step_s,
                                                   self.config.no_change_deg)

    def _decide_rule8(self, nlp: MidLevelNlp, x: np.ndarray, inp: NlpInput, movers) -> Rule8Decision:
        """Rule 8 for this run (rule8.decide) on the course profile and positions of the iterate ``x``;
        ``movers``: (label, north, east at t0, v_north, v_east) of every labelled track, straight lines."""
        cfg = self.config
        course = np.asarray(nlp.evaluate(x, inp)["course"], dtype=float)
        eta = nlp.split(x)["eta"]
        t = cfg.step_s * np.arange(cfg.n_steps + 1)
        ranges = [np.hypot(eta[0] - (n + vn * t), eta[1] - (e + ve * t)) for _, n, e, vn, ve in movers]

        def h_all(north, east):  # every constrained ellipse at the nodes 1..N_p (<= 0 outside)
            out = [terms.h_ellipse(north[1:], east[1:], o[0] + o[2] * t[1:], o[1] + o[3] * t[1:],
                                   1 / cfg.moving_semi_major_m, 1 / cfg.moving_semi_minor_m, o[4], o[5],
                                   cfg.ellipse_epsilon) for o in inp.moving if o[6] > 0.5]
            out += [terms.h_ellipse(north[1:], east[1:], o[0], o[1], o[2], o[3], o[4], o[5], cfg.ellipse_epsilon)
                    for o in inp.static if o[6] > 0.5]
            return np.concatenate(out) if out else np.zeros(0)

        h0 = np.maximum(h_all(eta[0], eta[1]), 0.0)

        def clear(new_course):  # the iterate sailed with another course profile stays as clear as it was
            return bool(np.all(h_all(*rotated_path(eta[0], eta[1], course, new_course)) <= h0 + 1e-6))

        return decide(course, [m[0] for m in movers], self._anchor, self._before, cfg.step_s,
                      cfg.min_course_change_deg, cfg.no_change_deg, cfg.rule8_restore_deg, cfg.rule8_margin_deg,
                      ranges, clear, cfg.rule8_window_steps)

    def _rule8_bounds(self, plan: MidLevelPlan, round_up: bool = False, anchor: float | None = None,
                      hold_first: bool = True):
        """Bounds on the per-step course change that make every manoeuvre of ``plan`` none or readily
        apparent, checked from ``anchor`` (rule8.anchored_bounds); None when every manoeuvre is fine."""
        cfg = self.config
        return anchored_bounds(plan.course_rad, anchor, hold_first, cfg.step_s, cfg.min_course_change_deg,
                               cfg.no_change_deg, round_up, cfg.rule8_margin_deg, window=cfg.rule8_window_steps)
