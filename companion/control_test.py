"""``companion control-test``: the controller comparison of Papers B and E on the SITL boat.

Runs Paper B tests 1-3 (speed/yaw-rate laws FB, FF, FF-FB, FBL) and Paper E
tests 1-2 (speed/course laws FF-FB-C, FB-C) as setpoint profiles through the
reference filters, in lock-step with the bundled SITL boat (its realistic
control delay, calm and/or slight sea), prints tables shaped like Paper B
Table 4 and Paper E Table 2, a control-delay study of FBL vs FF-FB, and writes
time plots in the style of Paper B Figs. 13-17 / Paper E Figs. 5 and 7.

The papers give the test profiles only as figures; the profiles here follow
their descriptions (see docs/control.md). Every controller starts from its own
steady state on the first setpoint (a pre-roll that is not scored), with the
same disturbance realisation per sea state.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from companion.control.config import ControlConfig, load_control_config
from companion.control.controller import Setpoint, VesselController
from companion.control.metrics import Metrics, compute_metrics, normalise_table, normalised_error
from companion.control.speed_course import COURSE_LAWS
from companion.control.speed_yaw_rate import YAW_RATE_LAWS
from companion.geo import wrap_pi
from companion.model.vessel_model import VesselModel, load_vessel_model
from companion.state import VesselState
from sitl.boat import Boat, BoatConfig, load_boat_config

SEA_STATES = ("calm", "slight")


@dataclass(frozen=True)
class Profile:
    """A piecewise-constant setpoint profile: (start time s, U_sp m/s, r_sp rad/s or chi_sp deg)."""

    key: str
    title: str
    family: str  # "rate" (Paper B) or "course" (Paper E)
    segments: tuple[tuple[float, float, float], ...]
    duration_s: float

    def setpoint(self, t_s: float) -> Setpoint:
        seg = self.segments[0]
        for s in self.segments:
            if s[0] <= t_s:
                seg = s
        if self.family == "course":
            return Setpoint(seg[1], course_rad=math.radians(seg[2]))
        return Setpoint(seg[1], yaw_rate_rps=seg[2])

    @property
    def laws(self) -> tuple[str, ...]:
        return YAW_RATE_LAWS if self.family == "rate" else COURSE_LAWS


def _steps(dt: float, values: list[tuple[float, float]]) -> tuple[tuple[float, float, float], ...]:
    return tuple((i * dt, u, y) for i, (u, y) in enumerate(values))


PROFILES: dict[str, Profile] = {
    "B1": Profile("B1", "Paper B test 1: high-speed trajectory tracking with steady states", "rate",
                  _steps(25.0, [(5, 0), (10, 0), (10, 0.1), (14, 0.1), (14, 0), (14, -0.1), (10, -0.1), (10, 0),
                                (5, 0)]), 225.0),
    "B2": Profile("B2", "Paper B test 2: high-speed trajectory tracking without steady states", "rate",
                  _steps(8.0, [(8, 0.08), (12, -0.1), (7, 0.12), (14, -0.06), (10, 0.1), (15, -0.12), (9, 0.06),
                               (13, -0.1), (6, 0.12), (11, -0.08), (14, 0.1), (8, -0.12), (12, 0.06), (9, -0.1),
                               (15, 0.08), (10, -0.06), (7, 0.1), (12, -0.12), (10, 0.0)]), 152.0),
    "B3": Profile("B3", "Paper B test 3: lower-speed trajectory tracking with steady states", "rate",
                  _steps(25.0, [(4, 0), (4, 0.05), (4, 0.1), (6, 0.1), (6, 0), (6, -0.1), (4, -0.1), (4, -0.05),
                                (4, 0)]), 225.0),
    "E1": Profile("E1", "Paper E test 1: high-speed, constant SOG, steps and steady states in course", "course",
                  _steps(30.0, [(12, 0), (12, 45), (12, 45), (12, -45), (12, 0), (12, 90), (12, 90), (12, 0)]),
                  240.0),
    "E2": Profile("E2", "Paper E test 2: steps and steady states in both SOG and course", "course",
                  _steps(30.0, [(6, 0), (6, 60), (12, 60), (12, -30), (16, -30), (8, -30), (8, 90), (5, 90),
                                (5, 0)]), 270.0),
}


@dataclass
class RunLog:
    """Logged signals of one run at the controller period (truth for U, r, chi; commanded tau)."""

    law: str
    profile: str
    sea: str
    delay_s: float
    time_s: np.ndarray
    speed: np.ndarray
    speed_d: np.ndarray
    yaw_rate: np.ndarray
    yaw_rate_d: np.ndarray
    course: np.ndarray
    course_d: np.ndarray
    throttle: np.ndarray
    rudder: np.ndarray

    def metrics(self, cfg: ControlConfig, profile: Profile) -> Metrics:
        course = profile.family == "course"
        e = normalised_error(self.speed, self.speed_d, self.course if course else self.yaw_rate,
                             self.course_d if course else self.yaw_rate_d, course=course, cfg=cfg.metrics)
        return compute_metrics(self.time_s, e, self.throttle, self.rudder, self.speed,
                               power="tau_m" if course else "U|n|n")


def boat_config(base: BoatConfig, sea: str, delay_s: float | None = None,
                throttle_lag_s: float | None = None) -> BoatConfig:
    """The SITL boat with the sea state set and, if given, control delay / throttle lag overridden."""
    env = dataclasses.replace(base.environment, sea_state=sea)
    act = base.actuators
    if delay_s is not None:
        act = dataclasses.replace(act, control_delay_s=delay_s)
    if throttle_lag_s is not None:
        act = dataclasses.replace(act, throttle_time_constant_s=throttle_lag_s)
    return dataclasses.replace(base, environment=env, actuators=act)


def _vessel_state(boat: Boat) -> VesselState:
    s = boat.sense()
    return VesselState(s.time_s, s.north_m, s.east_m, s.sog_mps, s.cog_rad, s.heading_rad, s.yaw_rate_rps)


def run_profile(profile: Profile, law: str, sea: str, model: VesselModel, cfg: ControlConfig,
                base_boat: BoatConfig, *, delay_s: float | None = None, throttle_lag_s: float | None = None,
                seed: int = 1, preroll_s: float = 30.0, duration_s: float | None = None) -> RunLog:
    """One lock-step run of ``law`` on ``profile`` (pre-roll on the first setpoint is not logged)."""
    bcfg = boat_config(base_boat, sea, delay_s, throttle_lag_s)
    dt = cfg.period_s
    first = profile.setpoint(0.0)
    boat = Boat(bcfg, rng=np.random.default_rng(seed), speed_mps=first.speed_mps)
    ctrl = VesselController(model, cfg, law=law, sea_state=sea)
    state = ctrl.initial_state(_vessel_state(boat))
    t_end = profile.duration_s if duration_s is None else duration_s
    n_pre, n = int(round(preroll_s / dt)), int(round(t_end / dt))
    log = np.empty((n, 9))
    for k in range(-n_pre, n):
        vs = _vessel_state(boat)
        sp = profile.setpoint(max(k, 0) * dt)
        out = ctrl.step_setpoint(state, vs, sp, dt)
        state = out.state
        boat.command(out.command.throttle, out.command.rudder)
        if k >= 0:
            tr = boat.truth
            ref = out.reference
            log[k] = (k * dt, tr.sog_mps, ref.speed_mps, tr.yaw_rate_rps, ref.course_rate_rps, tr.cog_rad,
                      ref.course_rad, out.command.throttle, out.command.rudder)
        boat.step(dt)
    cols = log.T
    return RunLog(law, profile.key, sea, bcfg.actuators.control_delay_s, *cols)


# -- report -----------------------------------------------------------------------------------------


def _fmt(v: float) -> str:
    if v == 0 or 0.1 <= abs(v) < 1000:
        return f"{v:.3g}" if abs(v) < 100 else f"{v:.1f}"
    return f"{v:.2g}"


def table_paper_b(results: dict, profiles: list[str], seas: list[str]) -> str:
    """Paper B Table 4: metrics normalised per test so that the worst run of the test is 100."""
    names = ("IAE", "IADC", "IAE-ADC", "IAEW")
    lines = ["| Test | Controller | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
    for p in profiles:
        runs = {(law, sea): m for (pk, law, sea), m in results.items() if pk == p}
        if not runs:
            continue
        norm = normalise_table({f"{law}|{sea}": {k: m.as_dict()[k] for k in names} for (law, sea), m in runs.items()})
        for law in YAW_RATE_LAWS:
            cells = []
            for k in names:
                vals = [norm[f"{law}|{sea}"][k] for sea in seas if f"{law}|{sea}" in norm]
                cells.append(" / ".join(f"{v:.1f}" for v in vals))
            if any(cells):
                lines.append(f"| {p} {'/'.join(s[0].upper() for s in seas)} | {law} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table_paper_e(results: dict, profiles: list[str], seas: list[str]) -> str:
    """Paper E Table 2: absolute metrics per test, sea state and controller, plus the FB-C / FF-FB-C ratio."""
    names = ("IAE", "IADC", "IAE-ADC", "IAEW")
    lines = ["| Test | Sea | Controller | " + " | ".join(names) + " |", "|---|---|---|" + "---|" * len(names)]
    for p in profiles:
        for sea in seas:
            ms = {law: results.get((p, law, sea)) for law in COURSE_LAWS}
            if not all(ms.values()):
                continue
            for law in COURSE_LAWS:
                d = ms[law].as_dict()
                lines.append(f"| {p} | {sea} | {law} | " + " | ".join(_fmt(d[k]) for k in names) + " |")
            a, b = ms["FF-FB-C"].as_dict(), ms["FB-C"].as_dict()
            lines.append(f"| {p} | {sea} | ratio FB-C / FF-FB-C | " + " | ".join(
                f"{b[k] / a[k]:.2f}" if a[k] > 0 else "-" for k in names) + " |")
    return "\n".join(lines)


def plot_runs(runs: list[RunLog], profile: Profile, path: Path) -> None:
    """Time plot in the style of Paper B Figs. 13-17 / Paper E Figs. 5, 7."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    course = profile.family == "course"
    fig, ax = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    ref = runs[0]
    ax[0].plot(ref.time_s, ref.speed_d, "k--", lw=1.2, label="desired")
    if course:
        ax[1].plot(ref.time_s, np.degrees(np.unwrap(ref.course_d)), "k--", lw=1.2, label="desired")
    else:
        ax[1].plot(ref.time_s, ref.yaw_rate_d, "k--", lw=1.2, label="desired")
    for run in runs:
        ax[0].plot(run.time_s, run.speed, lw=0.9, label=run.law)
        if course:
            unwrapped = np.degrees(np.unwrap(run.course_d) + (run.course - run.course_d + np.pi) % (2 * np.pi) - np.pi)
            ax[1].plot(run.time_s, unwrapped, lw=0.9, label=run.law)
        else:
            ax[1].plot(run.time_s, run.yaw_rate, lw=0.9, label=run.law)
        ax[2].plot(run.time_s, run.throttle, lw=0.8, label=run.law)
        ax[3].plot(run.time_s, run.rudder, lw=0.8, label=run.law)
    ax[0].set_ylabel("SOG U [m/s]")
    ax[1].set_ylabel("course [deg]" if course else "ROT r [rad/s]")
    ax[2].set_ylabel("throttle tau_m")
    ax[3].set_ylabel("rudder tau_delta")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8, ncol=len(runs) + 1)
    fig.suptitle(f"{profile.title} - {ref.sea} sea, control delay {ref.delay_s:.2f} s", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


# -- CLI ----------------------------------------------------------------------------------------------


def add_arguments(parser) -> None:
    parser.add_argument("--sea", choices=("calm", "slight", "both"), default="both", help="sea state(s)")
    parser.add_argument("--controllers", nargs="+", metavar="LAW",
                        help=f"laws to run (default all: {' '.join(YAW_RATE_LAWS + COURSE_LAWS)})")
    parser.add_argument("--tests", nargs="+", choices=list(PROFILES), default=list(PROFILES), help="profiles")
    parser.add_argument("--out", default="out/control-test", help="folder for tables, JSON and plots")
    parser.add_argument("--config", default=None, help="control config (default config/control.yaml)")
    parser.add_argument("--vessel", default=None, help="vessel model file (default: the config's vessel_file)")
    parser.add_argument("--boat-config", default=None, help="SITL boat config (default config/sitl_boat.yaml)")
    parser.add_argument("--delay-s", type=float, default=None, help="override the SITL control delay")
    parser.add_argument("--delays", type=float, nargs="*", default=[0.0, 0.1, 0.2, 0.3, 0.5, 0.8],
                        help="delays of the FBL vs FF-FB delay study (empty: skip)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the sea-state forces and sensor noise")
    parser.add_argument("--no-plots", action="store_true", help="do not write plots")
    parser.add_argument("--duration-s", type=float, default=None, help="cut every profile short (smoke runs)")


def main(args) -> int:
    cfg = load_control_config(args.config) if args.config else load_control_config()
    vessel_path = Path(args.vessel) if args.vessel else cfg.vessel_path()
    model = load_vessel_model(vessel_path)
    base_boat = load_boat_config(args.boat_config)
    seas = list(SEA_STATES) if args.sea == "both" else [args.sea]
    laws = args.controllers or list(YAW_RATE_LAWS + COURSE_LAWS)
    unknown = sorted(set(laws) - set(YAW_RATE_LAWS + COURSE_LAWS))
    if unknown:
        print(f"unknown controller(s) {unknown}")
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    delay = base_boat.actuators.control_delay_s if args.delay_s is None else args.delay_s
    print(f"vessel model: {vessel_path}; SITL control delay {delay:.2f} s; seas {seas}; seed {args.seed}")
    results: dict[tuple[str, str, str], Metrics] = {}
    for key in args.tests:
        prof = PROFILES[key]
        for sea in seas:
            runs = []
            for law in (lw for lw in prof.laws if lw in laws):
                run = run_profile(prof, law, sea, model, cfg, base_boat, delay_s=args.delay_s, seed=args.seed,
                                  duration_s=args.duration_s)
                results[(key, law, sea)] = run.metrics(cfg, prof)
                runs.append(run)
            if runs and not args.no_plots:
                plot_runs(runs, prof, out / f"{key}_{sea}.png")
    b_tests = [k for k in args.tests if PROFILES[k].family == "rate"]
    e_tests = [k for k in args.tests if PROFILES[k].family == "course"]
    text = [f"# Controller comparison on the SITL boat\n\nvessel model `{vessel_path.name}`, control delay "
            f"{delay:.2f} s, controller period {cfg.period_s} s, seed {args.seed}\n"]
    if b_tests:
        text += ["## Paper B Table 4 (normalised per test, worst = 100; C / S = calm / slight)\n",
                 table_paper_b(results, b_tests, seas), ""]
    if e_tests:
        text += ["## Paper E Table 2 (absolute)\n", table_paper_e(results, e_tests, seas), ""]
    if args.delays and {"FBL", "FF-FB"} <= set(laws):
        text += ["## Control-delay study: Paper B test 1, slight sea (absolute metrics)\n",
                 delay_study(model, cfg, base_boat, args.delays, args.seed), ""]
    if args.delays and {"FBL", "FF-FB"} <= set(laws):
        text += ["## Same study with the 2DOF model itself as the plant (exact model, no bias, no noise)\n",
                 model_delay_study(model, cfg, args.delays), ""]
    report = "\n".join(text)
    print(report)
    (out / "tables.md").write_text(report + "\n")
    (out / "results.json").write_text(json.dumps(
        {f"{p}/{law}/{sea}": dataclasses.asdict(m) for (p, law, sea), m in results.items()}, indent=1))
    return 0


def delay_study(model: VesselModel, cfg: ControlConfig, base_boat: BoatConfig, delays: list[float],
                seed: int) -> str:
    """FBL vs FF-FB on Paper B test 1 (slight sea) as the control delay grows; first row with a
    near-ideal throttle (lag 0.05 s instead of the SITL's) and no delay."""
    prof = PROFILES["B1"]
    lag = base_boat.actuators.throttle_time_constant_s
    lines = ["| control delay [s] | throttle lag [s] | FF-FB IAE | FBL IAE | FBL / FF-FB IAE | FF-FB IADC | FBL IADC "
             "| FBL std(U - U_d) [m/s] |", "|---|---|---|---|---|---|---|---|"]
    cases = [(0.0, 0.05)] + [(d, None) for d in delays]
    for d, lag_override in cases:
        m, spread = {}, 0.0
        for law in ("FF-FB", "FBL"):
            run = run_profile(prof, law, "slight", model, cfg, base_boat, delay_s=d, throttle_lag_s=lag_override,
                              seed=seed)
            m[law] = run.metrics(cfg, prof)
            if law == "FBL":
                spread = float(np.std(run.speed - run.speed_d))
        lines.append(f"| {d:.2f} | {lag if lag_override is None else lag_override:.2f} | {m['FF-FB'].iae:.3g} | "
                     f"{m['FBL'].iae:.3g} | {m['FBL'].iae / m['FF-FB'].iae:.2f} | {m['FF-FB'].iadc:.3g} | "
                     f"{m['FBL'].iadc:.3g} | {spread:.2f} |")
    return "\n".join(lines)


def run_on_model(profile: Profile, law: str, model: VesselModel, cfg: ControlConfig, delay_s: float,
                 substep_s: float = 0.01, preroll_s: float = 30.0) -> RunLog:
    """``profile`` with the 2DOF model itself as the plant (Euler, ``substep_s``), commands delayed by ``delay_s``."""
    dt = cfg.period_s
    sub = int(round(dt / substep_s))
    first = profile.setpoint(0.0)
    x = np.array([first.speed_mps, 0.0])
    chi = 0.0
    ctrl = VesselController(model, cfg, law=law, sea_state="calm")
    state = ctrl.initial_state(VesselState(0.0, 0.0, 0.0, x[0], chi, chi, 0.0))
    queue = [np.array(model.damping(x)) * (1.0, 0.0)] * (int(round(delay_s / substep_s)) + 1)
    n_pre, n = int(round(preroll_s / dt)), int(round(profile.duration_s / dt))
    log = np.empty((n, 9))
    for k in range(-n_pre, n):
        vs = VesselState(k * dt, 0.0, 0.0, float(x[0]), chi, chi, float(x[1]))
        out = ctrl.step_setpoint(state, vs, profile.setpoint(max(k, 0) * dt), dt)
        state = out.state
        tau = np.array([out.command.throttle, out.command.rudder])
        if k >= 0:
            ref = out.reference
            log[k] = (k * dt, x[0], ref.speed_mps, x[1], ref.course_rate_rps, chi, ref.course_rad, tau[0], tau[1])
        for _ in range(sub):
            queue.append(tau)
            applied = queue.pop(0)
            x = model.clamp_to_domain(x + substep_s * model.acceleration(x, applied))
            chi = wrap_pi(chi + substep_s * x[1])
    return RunLog(law, profile.key, "model", delay_s, *log.T)


def model_delay_study(model: VesselModel, cfg: ControlConfig, delays: list[float]) -> str:
    """FBL vs FF-FB on Paper B test 1 with the exact 2DOF model as plant, as the delay grows."""
    prof = PROFILES["B1"]
    lines = ["| control delay [s] | FF-FB IAE | FBL IAE | FBL / FF-FB IAE | FBL std(U - U_d) [m/s] |",
             "|---|---|---|---|---|"]
    for d in delays:
        m = {law: run_on_model(prof, law, model, cfg, d) for law in ("FF-FB", "FBL")}
        met = {law: run.metrics(cfg, prof) for law, run in m.items()}
        spread = float(np.std(m["FBL"].speed - m["FBL"].speed_d))
        lines.append(f"| {d:.2f} | {met['FF-FB'].iae:.3g} | {met['FBL'].iae:.3g} | "
                     f"{met['FBL'].iae / met['FF-FB'].iae:.2f} | {spread:.2f} |")
    return "\n".join(lines)
