"""Characterisation of the SITL boat: steady (U, r) over throttle x rudder, top speed,
full-rudder turn rates, and throttle-/rudder-step responses (issue 2, "Must show").

    PYTHONPATH=. python -m sitl.characterize [--config F] [--out DIR]
    companion sitl --characterize [--out DIR]       (wired by sitl.cli)

Steady states are solved from the plant equations (all derivatives zero, calm
water; the actuators are then at their commands) with a root finder and are
checked against lock-step simulation in the tests. Step responses are
simulated with the full Boat (delay, throttle lag, servo), calm, no noise.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, fsolve

from companion.config import ConfigError, read_yaml
from sitl.actuators import ActuatorModel
from sitl.boat import Boat, BoatConfig, load_boat_config, trim_throttle
from sitl.hull import HullModel

TABLE_THROTTLES = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
TABLE_RUDDERS = (0.0, 0.25, 0.5, 0.75, 1.0)
TURN_SPEEDS_MPS = (5.0, 10.0, 15.0)


@dataclass(frozen=True)
class SteadyState:
    """Steady motion for a constant (throttle, rudder) in calm water without current."""

    throttle: float
    rudder: float
    surge_mps: float
    sway_mps: float
    yaw_rate_rps: float

    @property
    def speed_mps(self) -> float:
        """U (speed through water = SOG without current)."""
        return math.hypot(self.surge_mps, self.sway_mps)

    @property
    def sideslip_rad(self) -> float:
        return math.atan2(self.sway_mps, self.surge_mps)

    @property
    def turn_radius_m(self) -> float:
        return self.speed_mps / abs(self.yaw_rate_rps) if self.yaw_rate_rps else math.inf


def steady_state(config: BoatConfig, throttle: float, rudder: float) -> SteadyState:
    """Solve u_dot = v_dot = r_dot = 0 for constant throttle in [0, 1] and rudder in [-1, 1]."""
    if not (0.0 <= throttle <= 1.0 and -1.0 <= rudder <= 1.0):
        raise ValueError(f"throttle must be in [0, 1] and rudder in [-1, 1], got {throttle}, {rudder}")
    hull, act = HullModel(config.hull), ActuatorModel(config.actuators)
    n, delta = act.rpm_frac(throttle), rudder * act.delta_max
    if n == 0.0:
        return SteadyState(throttle, rudder, 0.0, 0.0, 0.0)
    u0 = brentq(lambda u: hull.thrust_n(n, u) - hull.resistance_n(u), 0.0, hull.config.pitch_speed_mps)
    x0 = [u0, 0.0, 0.0]
    if delta != 0.0:  # continuation in the rudder angle from straight running
        for frac in np.linspace(0.2, 1.0, 5):
            x0, _, ier, msg = fsolve(lambda x, d=frac * delta: hull.accelerations(x[0], x[1], x[2], n, d),
                                     x0, full_output=True, xtol=1e-12)
            if ier != 1:
                raise RuntimeError(f"steady state not found for throttle={throttle}, rudder={rudder}: {msg}")
    res = hull.accelerations(x0[0], x0[1], x0[2], n, delta)
    if max(abs(a) for a in res) > 1e-8:
        raise RuntimeError(f"steady state residual {res} too large for throttle={throttle}, rudder={rudder}")
    return SteadyState(throttle, rudder, float(x0[0]), float(x0[1]), float(x0[2]))


def throttle_for_turn_speed(config: BoatConfig, speed_mps: float, rudder: float = 1.0) -> float:
    """Throttle whose steady turn with ``rudder`` has speed ``speed_mps``."""
    top = steady_state(config, 1.0, rudder).speed_mps
    if speed_mps > top:
        raise ValueError(f"{speed_mps} m/s is above the steady speed {top:.2f} m/s at full throttle, rudder {rudder}")
    return brentq(lambda t: steady_state(config, t, rudder).speed_mps - speed_mps, 1e-3, 1.0, xtol=1e-10)


@dataclass(frozen=True)
class StepResponse:
    """Time series of a step response (calm water, lock-step simulation)."""

    name: str
    time_s: np.ndarray
    sog_mps: np.ndarray
    yaw_rate_rps: np.ndarray
    throttle_cmd: np.ndarray
    throttle: np.ndarray
    rudder_cmd: np.ndarray
    rudder: np.ndarray
    sideslip_rad: np.ndarray
    step_time_s: float


def step_response(config: BoatConfig, name: str, before: tuple[float, float], after: tuple[float, float],
                  speed0_mps: float, duration_s: float = 40.0, step_time_s: float = 5.0,
                  sample_s: float = 0.05) -> StepResponse:
    """Hold ``before`` (throttle, steering) from a straight run at ``speed0_mps`` until it is
    steady, then step to ``after`` at ``step_time_s``; sample every ``sample_s``."""
    calm = dataclasses.replace(config, environment=dataclasses.replace(config.environment, sea_state="calm",
                                                                       current_speed_mps=0.0))
    boat = Boat(calm, np.random.default_rng(0), speed_mps=speed0_mps)
    boat.command(*before)
    boat.step(60.0)  # settle (e.g. into the steady turn of ``before``)
    t0 = boat.time_s
    rows = []
    cmd = before
    for i in range(round(duration_s / sample_s) + 1):
        t = i * sample_s
        if cmd is before and t >= step_time_s - 1e-9:
            cmd = after
            boat.command(*after)
        s = boat.truth
        rows.append((s.time_s - t0, s.sog_mps, s.yaw_rate_rps, cmd[0], s.throttle, cmd[1], s.rudder,
                     s.sideslip_rad))
        boat.step(sample_s)
    a = np.array(rows)
    return StepResponse(name, *(a[:, j] for j in range(8)), step_time_s=step_time_s)


@dataclass
class CharacterizationReport:
    """Everything ``characterize`` measured; ``to_markdown()`` renders the doc tables."""

    top_speed_mps: float
    table: list[SteadyState]
    turns: list[tuple[float, float, SteadyState]]  # (target speed, throttle, steady state)
    steps: list[StepResponse] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    def to_markdown(self) -> str:
        lines = [f"Top speed (throttle 1, rudder 0, calm): **{self.top_speed_mps:.2f} m/s**", "",
                 "Full-rudder steady turns:", "",
                 "| target U [m/s] | throttle | U [m/s] | r [rad/s] | r [deg/s] | sideslip [deg] | radius [m] |",
                 "|---|---|---|---|---|---|---|"]
        for target, thr, s in self.turns:
            lines.append(f"| {target:.0f} | {thr:.3f} | {s.speed_mps:.2f} | {s.yaw_rate_rps:.3f} | "
                         f"{math.degrees(s.yaw_rate_rps):.1f} | {math.degrees(s.sideslip_rad):.1f} | "
                         f"{s.turn_radius_m:.0f} |")
        lines += ["", "Steady state U [m/s] / r [rad/s] over throttle (rows) x rudder (columns); "
                  "negative rudder mirrors r:", "",
                  "| throttle | " + " | ".join(f"rudder {d:g}" for d in TABLE_RUDDERS) + " |",
                  "|---|" + "---|" * len(TABLE_RUDDERS)]
        by = {(s.throttle, s.rudder): s for s in self.table}
        for t in TABLE_THROTTLES:
            cells = [f"{by[t, d].speed_mps:.2f} / {by[t, d].yaw_rate_rps:.3f}" for d in TABLE_RUDDERS]
            lines.append(f"| {t:.1f} | " + " | ".join(cells) + " |")
        for st in self.steps:
            lines += ["", f"{st.name}: " + _step_summary(st)]
        return "\n".join(lines) + "\n"


def _step_summary(st: StepResponse) -> str:
    k = st.time_s >= st.step_time_s
    out = []
    for label, y, unit in (("SOG", st.sog_mps, "m/s"), ("r", st.yaw_rate_rps, "rad/s")):
        y0, y1 = y[~k][-1], y[-1]
        if abs(y1 - y0) < 1e-3:
            continue
        frac = (y[k] - y0) / (y1 - y0)
        t63 = st.time_s[k][np.argmax(frac >= 0.632)] - st.step_time_s
        out.append(f"{label} {y0:.3f} -> {y1:.3f} {unit}, 63 % after {t63:.2f} s")
    return "; ".join(out)


def characterize(config: BoatConfig | None = None, out_dir: str | Path | None = None) -> CharacterizationReport:
    """Compute the characterisation; with ``out_dir`` write report.md and the step-response PNGs."""
    config = config or load_boat_config()
    table = [steady_state(config, t, d) for t in TABLE_THROTTLES for d in TABLE_RUDDERS]
    top = steady_state(config, 1.0, 0.0).speed_mps
    turns = []
    for speed in TURN_SPEEDS_MPS:
        thr = throttle_for_turn_speed(config, speed)
        turns.append((speed, thr, steady_state(config, thr, 1.0)))
    hull, act = HullModel(config.hull), ActuatorModel(config.actuators)
    thr_lo, thr_hi = trim_throttle(hull, act, 5.0), trim_throttle(hull, act, 12.0)
    steps = [
        step_response(config, f"Throttle step {thr_lo:.2f} -> {thr_hi:.2f} (rudder 0)",
                      (thr_lo, 0.0), (thr_hi, 0.0), 5.0),
        step_response(config, "Rudder step 0 -> 1 at throttle 0.5", (0.5, 0.0), (0.5, 1.0),
                      steady_state(config, 0.5, 0.0).speed_mps),
    ]
    report = CharacterizationReport(top, table, turns, steps)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        report.figures = [_plot_step(st, out / name) for st, name in
                          zip(steps, ("throttle-step.png", "rudder-step.png"), strict=True)]
        report.figures.append(_plot_envelope(config, out / "resistance-and-velocity-space.png"))
        (out / "report.md").write_text("# SITL boat characterisation\n\n" + report.to_markdown())
    return report


def _plot_step(st: StepResponse, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax[0].plot(st.time_s, st.sog_mps)
    ax[0].set_ylabel("SOG U [m/s]")
    ax[1].plot(st.time_s, st.yaw_rate_rps)
    ax[1].set_ylabel("yaw rate r [rad/s]")
    ax[2].plot(st.time_s, st.throttle_cmd, "--", label="throttle command")
    ax[2].plot(st.time_s, st.throttle, label="throttle actual")
    ax[2].plot(st.time_s, st.rudder_cmd, "--", label="steering command")
    ax[2].plot(st.time_s, st.rudder, label="rudder actual")
    ax[2].set_ylabel("throttle, rudder [-]")
    ax[2].legend(fontsize=8, loc="best")
    ax[3].plot(st.time_s, np.degrees(st.sideslip_rad))
    ax[3].set_ylabel("sideslip beta [deg]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"SITL boat: {st.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _plot_envelope(config: BoatConfig, path: Path) -> Path:
    """Resistance/thrust vs speed with the Froude regions, and the steady (U, r) space (Paper B Fig. 3)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hull, act = HullModel(config.hull), ActuatorModel(config.actuators)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    u = np.linspace(0.0, 20.0, 300)
    ax[0].plot(u, [hull.resistance_n(x) / 1e3 for x in u], "k", label="resistance R(u)")
    for thr in (0.2, 0.4, 0.6, 0.8, 1.0):
        n = act.rpm_frac(thr)
        ax[0].plot(u, [hull.thrust_n(n, x) / 1e3 for x in u], lw=0.8, label=f"thrust, throttle {thr:g}")
    sqrt_gl = 1.0 / hull.inv_sqrt_gl
    for fn, name in ((0.4, "Fn 0.4"), (1.0, "Fn 1.0")):
        ax[0].axvline(fn * sqrt_gl, color="grey", ls=":")
        ax[0].text(fn * sqrt_gl, 0.3, name, rotation=90, fontsize=8)
    ax[0].set(xlabel="speed through water u [m/s]", ylabel="force [kN]", ylim=(0, 15),
              title="displacement | semi-displacement | planing")
    ax[0].legend(fontsize=7)
    throttles = np.linspace(0.05, 1.0, 12)
    rudders = np.linspace(0.0, 1.0, 6)
    grid = [[steady_state(config, t, d) for d in rudders] for t in throttles]
    for row in grid:
        ax[1].plot([s.speed_mps for s in row], [s.yaw_rate_rps for s in row], color="tab:orange", lw=0.8)
    for j in range(len(rudders)):
        ax[1].plot([g[j].speed_mps for g in grid], [g[j].yaw_rate_rps for g in grid], color="tab:blue", lw=0.8)
    ax[1].set(xlabel="U [m/s]", ylabel="r [rad/s]",
              title="steady states: fixed rudder (blue), fixed throttle (orange)")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def boat_config_from(path: str | Path | None) -> BoatConfig:
    """The boat config named by ``path``: a YAML with a ``boat`` section (config/sitl_boat.yaml),
    or a SITL config whose ``sitl.boat_config_file`` names one ('' = the default file)."""
    if path is None:
        return load_boat_config()
    data = read_yaml(path)
    if "boat" in data:
        return load_boat_config(path)
    sitl = data.get("sitl")
    if isinstance(sitl, dict) and "boat_config_file" in sitl:
        return load_boat_config(sitl["boat_config_file"] or None)
    raise ConfigError(f"{path}: no 'boat' section and no 'sitl.boat_config_file' to take the boat from")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help="boat YAML (section 'boat'), or SITL YAML naming one (default config/sitl_boat.yaml)")
    parser.add_argument("--out", type=Path, default=None, help="folder for report.md and the figures")


def main(argv: list[str] | None = None, *, out: str | Path | None = None,
         config: str | Path | None = None) -> int:
    """Print the characterisation (Markdown); write report.md and figures to ``--out``.

    Called either with command-line ``argv`` or, from ``companion sitl --characterize``, with
    ``out`` and ``config`` keywords (``argv`` is then ignored)."""
    if out is None and config is None:
        parser = argparse.ArgumentParser(prog="sitl.characterize", description=__doc__.splitlines()[0])
        add_arguments(parser)
        args = parser.parse_args(argv)
        out, config = args.out, args.config
    report = characterize(boat_config_from(config), out)
    print(report.to_markdown(), end="")
    for f in report.figures:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
