"""``companion identify``: run the Paper B step experiments, fit the model, write the vessel file.

    companion identify --sitl --out config/vessels/sitl_boat.yaml --plots docs/figures/identification

Default vessel: the bundled SITL boat in-process, in lock-step. ``--mavlink URL``
runs the same experiment on a MAVLink vessel through companion.link's direct output
(RC override in MANUAL, engaged by the operator; docs/identification.md)::

    companion identify --mavlink tcp:127.0.0.1:5762 --grid quick --i-am-on-open-water --out boat.yaml
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from companion.config import CONFIG_DIR, ConfigError, from_mapping, load, to_mapping
from companion.identification import plots
from companion.identification.experiment import (
    ExperimentLog,
    SegmentRecord,
    SitlVessel,
    Step,
    area_statement,
    build_schedule,
    run_experiment,
)
from companion.identification.pipeline import (
    IdentificationConfig,
    compare_characterisation,
    fit_model,
    holdout_validation,
    run_and_fit,
    validate_both,
    validation_summary,
    vessel_document,
)
from companion.identification.validation import input_sequence, record_run
from companion.model.steady_state import envelope_of
from companion.model.vessel_model import ActuatorLimits

DEFAULT_CONFIG = CONFIG_DIR / "identification.yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sitl", action="store_true", default=True,
                        help="identify the bundled SITL boat in lock-step (default)")
    parser.add_argument("--mavlink", metavar="URL",
                        help="identify a vessel over MAVLink via companion.link's direct output (RC override "
                             "in MANUAL; the operator arms and selects MANUAL)")
    parser.add_argument("--i-am-on-open-water", action="store_true",
                        help="with --mavlink: confirm the boat is on open water with a clear area (else asked)")
    parser.add_argument("--link-config", type=Path, default=CONFIG_DIR / "companion.yaml",
                        help="with --mavlink: companion YAML whose 'link' section is used (connect = URL)")
    parser.add_argument("--engage-timeout", type=float, default=600.0,
                        help="with --mavlink: seconds to wait for the operator to arm and select MANUAL")
    parser.add_argument("--clock", choices=("autopilot", "wall"), default="autopilot",
                        help="with --mavlink: the experiment's clock: the autopilot's time_boot_ms (default; "
                             "follows a SITL at any speed-up) or wall time x --time-scale")
    parser.add_argument("--time-scale", type=float, default=1.0,
                        help="with --mavlink --clock wall against `companion sitl --speedup K`: K")
    parser.add_argument("--resume", type=Path, default=None,
                        help="with --mavlink: an experiment log (.npz) of an earlier run on this boat: run only the "
                             "steps it has not completed, fit both together")
    parser.add_argument("--tlog", default=None, help="with --mavlink: record the link as a .tlog")
    parser.add_argument("--compare-sitl", action="store_true",
                        help="with --mavlink to the bundled SITL, or --from-log of a log of it: also run the "
                             "lock-step validation run and the characterisation check of --sitl")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="identification config YAML")
    parser.add_argument("--rudder-rate", type=float, default=None, metavar="PER_S",
                        help="the boat's rudder rate limit for the vessel file (vessel data, not identified): servo "
                             "rate / full deflection, per s (default 1.0; --sitl: from the SITL boat)")
    parser.add_argument("--throttle-rate", type=float, default=None, metavar="PER_S",
                        help="the boat's throttle rate limit for the vessel file: 1 / its lag, per s (default 0.5; "
                             "--sitl: from the SITL boat)")
    parser.add_argument("--boat-config", type=Path, default=None, help="SITL boat YAML (default config/sitl_boat.yaml)")
    parser.add_argument("--out", type=Path, default=None,
                        help="vessel file to write (default config/vessels/sitl_boat.yaml; required with --mavlink)")
    parser.add_argument("--plots", type=Path, default=None, help="folder for the figures")
    parser.add_argument("--grid", choices=("quick", "full"), default="full",
                        help="full: the config's grid; quick: rudders 0, 0.5, 1 and throttles 0.3, 0.6")
    parser.add_argument("--quick", action="store_true", help="= --grid quick")
    parser.add_argument("--save-log", type=Path, default=None, help="save the experiment log (.npz) for re-fitting")
    parser.add_argument("--from-log", type=Path, default=None,
                        help="fit a saved experiment log instead of running the experiment; validated on "
                             "held-out steps of the log itself (validation.holdout_every)")


def _merge(base: Any, over: Any) -> Any:
    if isinstance(base, dict) and isinstance(over, dict):
        return {k: _merge(base.get(k), v) if k in base else v for k, v in over.items()} | \
            {k: v for k, v in base.items() if k not in over}
    return over


def _boat_config(base, overrides: dict[str, Any], where: str):
    from sitl.boat import BoatConfig

    return from_mapping(BoatConfig, _merge(to_mapping(base), overrides), source=where)


def main(args: argparse.Namespace) -> int:
    cfg = load(args.config, IdentificationConfig)  # a missing or wrong file is a ConfigError, never the defaults
    if args.quick or args.grid == "quick":
        cfg = dataclasses.replace(cfg, experiment=dataclasses.replace(
            cfg.experiment, throttle_staircase_rudders=(0.0, 0.5, 1.0), rudder_staircase_throttles=(0.3, 0.6)))
    if args.mavlink and args.from_log:
        raise ConfigError("--mavlink and --from-log exclude each other")
    if args.out is None:
        if args.mavlink:  # never overwrite the default SITL vessel file with another boat's model
            raise ConfigError("--mavlink needs --out FILE for the vessel file")
        args.out = CONFIG_DIR / "vessels" / "sitl_boat.yaml"
    sitl_plant = not args.mavlink or args.compare_sitl
    boat_cfg = val_cfg = None
    if sitl_plant:
        from sitl.boat import load_boat_config

        boat_base = load_boat_config(args.boat_config)
        boat_cfg = _boat_config(boat_base, cfg.sitl.boat, str(args.config))
        val_cfg = _boat_config(boat_base, cfg.sitl.validation_boat, str(args.config))
        act = boat_cfg.actuators
        # actuator rate limits are vessel data, not identified: the servo limit, and 1/lag for the throttle
        cfg = dataclasses.replace(cfg, actuators=ActuatorLimits(
            throttle_rate_per_s=round(1.0 / act.throttle_time_constant_s, 4),
            rudder_rate_per_s=round(act.max_rudder_rate_dps / act.max_rudder_deg, 4)))

    for name in ("rudder_rate", "throttle_rate"):
        v = getattr(args, name)
        if v is not None:
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"--{name.replace('_', '-')} must be a positive number of full ranges per s, got {v}")
            cfg = dataclasses.replace(cfg, actuators=dataclasses.replace(cfg.actuators, **{f"{name}_per_s": v}))

    t0 = time.perf_counter()
    if args.mavlink:
        source = {"plant": f"MAVLink vessel at {args.mavlink} (companion.link direct output, RC override)",
                  "config": str(args.config)}
        earlier = load_log(args.resume) if args.resume else None
        log = _mavlink_experiment(args, cfg, earlier)
        if log is None:
            return 2
        if earlier is not None:
            log = merge_logs(earlier, log)
            source["resumed_from"] = str(args.resume)
        save_to = args.save_log or (args.out.with_suffix(".partial.npz") if log.aborted else None)
        if save_to and log.time_s:
            save_log(log, save_to)
            print(f"saved the experiment log to {save_to}" + (f" (resume with --resume {save_to})"
                                                              if log.aborted else ""))
        if log.aborted:
            print(f"companion identify: experiment ABORTED after {len(log.segments)} segments: {log.aborted}")
            print("  " + completed_summary(log, cfg))
            source["partial"] = f"experiment aborted: {log.aborted}"
        ident = _fit_or_explain(log, cfg, source)
        if ident is None:
            return 3
    else:
        from sitl.boat import Boat

        source = {"plant": f"bundled SITL boat ({args.boat_config or 'config/sitl_boat.yaml'}), lock-step, "
                           f"seed {cfg.sitl.seed}", "config": str(args.config)}
        if args.from_log:
            log = load_log(args.from_log)
            source["log"] = str(args.from_log)
            if log.aborted:
                print(f"the log is of an aborted experiment ({log.aborted}); " + completed_summary(log, cfg))
            ident = _fit_or_explain(log, cfg, source)
            if ident is None:
                return 3
        else:
            vessel = SitlVessel(Boat(boat_cfg, rng=np.random.default_rng(cfg.sitl.seed)),
                                cfg.experiment.sample_period_s)
            try:
                log, ident = run_and_fit(vessel, cfg, source=source)
            except RuntimeError as exc:  # the experiment stopped (speed limit, could not turn back)
                print(f"companion identify: {exc}; nothing fitted", file=sys.stderr)
                return 3
        if args.save_log:
            save_log(log, args.save_log)
            print(f"saved the experiment log to {args.save_log}")
    t_fit = time.perf_counter() - t0
    ex = ident.extraction
    print(f"experiment: {len(log.segments)} segments, {log.time_s[-1] - log.time_s[0]:.0f} s of vessel time; "
          f"{'experiment and ' if not args.from_log else ''}identification {t_fit:.1f} s wall")
    print("extraction:", ", ".join(f"{k}={v}" for k, v in ex.summary().items()))
    for rej in ex.rejections:
        print(f"  rejected segment {rej.segment}: {rej.reason}: {rej.detail}")

    checks: dict[str, Any] = {}
    run = res_model = res_lin = char = None
    if args.from_log or args.mavlink:
        checks["holdout_validation"] = _validate_on_log(log, cfg)
    if sitl_plant and (not args.from_log or args.compare_sitl):
        run, res_model, res_lin, val = _validate_on_sitl(ident, cfg, val_cfg)
        char, char_summary = _characterisation(ident, cfg, boat_cfg)
        checks = {"validation": val | {"sea_state": val_cfg.environment.sea_state,
                                       "duration_s": cfg.validation.duration_s, "seed": cfg.validation.seed},
                  "characterisation": char_summary}
    doc = vessel_document(ident, cfg, log, checks)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plant = "the bundled SITL boat" if not args.mavlink else f"the MAVLink vessel at {args.mavlink}"
    header = (f"# PRODUCED by `companion identify` (companion/identification) from {plant}; do not edit.\n"
              "# Regenerate: make vessel. Section 'vessel' is read by companion.model.load_vessel_model;\n"
              "# 'identification' records the experiment, the fit and its checks (docs/identification.md).\n")
    args.out.write_text(header + yaml.safe_dump(_plain(doc), sort_keys=False, width=120))
    print(f"wrote {args.out}")
    if args.plots:
        _plots(args.plots, ident, log, run, res_model, res_lin, char)
    return 0


def _mavlink_experiment(args: argparse.Namespace, cfg: IdentificationConfig,
                        earlier: ExperimentLog | None = None) -> ExperimentLog | None:
    """The experiment on a live MAVLink vessel (only the steps ``earlier`` has not completed); None if the
    operator did not confirm open water."""
    from companion.identification.mavlink_vessel import LinkSessionVessel
    from companion.link.settings import load_link_config

    link_cfg = dataclasses.replace(load_link_config(args.link_config), connect=args.mavlink)
    if link_cfg.output != "direct":
        raise ConfigError(f"{args.link_config}: link.output is {link_cfg.output!r}; the identification needs the "
                          "direct output path (RC override in MANUAL)")
    ex = cfg.experiment
    schedule = build_schedule(ex)
    indices = list(range(len(schedule)))
    if earlier is not None:
        n_all = len(schedule)
        schedule, indices = remaining_schedule(schedule, earlier)
        print(f"resuming {args.resume}: {n_all - len(schedule)} of {n_all} steps completed there")
        if not schedule:
            print("  nothing left to run")
    print(f"companion identify over MAVLink ({args.mavlink}): {len(schedule)} steps, throttle up to "
          f"{ex.throttle_max:g} and full positive rudder, for hours at a time.\n"
          f"  {area_statement(ex, schedule)}\n"
          f"  safety: within {ex.area_radius_m:g} m of the start point (turns back), stops above "
          f"{ex.max_speed_mps:g} m/s, stops on any disengage (HOLD or any mode change, disarm, stale telemetry, "
          "link loss); completed steps are kept (resume with --resume).")
    if not args.i_am_on_open_water:
        if not sys.stdin.isatty():
            print("companion identify: --mavlink needs --i-am-on-open-water (the boat will run staircases of "
                  "throttle and rudder by itself); refusing", file=sys.stderr)
            return None
        answer = input("Is the boat on open water, with the area clear and a safety operator at the ground "
                       "station? Type 'yes': ")
        if answer.strip().lower() != "yes":
            print("companion identify: not confirmed; nothing sent", file=sys.stderr)
            return None
    scale = args.time_scale
    if not scale > 0:
        raise ConfigError(f"--time-scale must be > 0, got {scale}")
    if not schedule:
        return ExperimentLog()
    if args.clock == "autopilot":  # the autopilot's time_boot_ms: a SITL at any speed-up, no --time-scale
        clock = _continuous_autopilot_clock()

        def wait(delay_s: float) -> None:
            time.sleep(min(delay_s, 0.005))
    else:
        wall0 = time.monotonic()

        def clock() -> float:  # the companion's clock; K x wall time against a SITL run at --speedup K
            return wall0 + scale * (time.monotonic() - wall0)

        def wait(delay_s: float) -> None:
            time.sleep(min(delay_s, 0.02) / scale)

    vessel = LinkSessionVessel.create(link_cfg, clock, wait, tlog_path=args.tlog)
    if args.clock == "autopilot":
        link = vessel.app.session.link
        original_poll = link.poll

        def observed_poll(*a, **kw):
            msgs, events = original_poll(*a, **kw)
            for m in msgs:
                clock.observe(m)
            return msgs, events

        link.poll = observed_poll
    try:
        return remap_steps(run_mavlink_experiment(vessel, cfg, args.engage_timeout, schedule), indices)
    finally:
        vessel.close()


def _continuous_autopilot_clock():
    """The autopilot's clock (time_boot_ms) continuing from where the wall clock was at the first message:
    its rate, not its origin, so the first message does not jump the link's clock forward (which read as
    "no HEARTBEAT for 200 s": a link loss that made the operator re-select MANUAL)."""
    from companion.autonomy import AutopilotClock

    class Continuous(AutopilotClock):
        def observe(self, msg) -> None:
            boot = getattr(msg, "time_boot_ms", None)
            if boot is not None and self._ap_s is None:
                now = self()
                with self._lock:
                    self._offset_s = now - boot / 1000.0
            super().observe(msg)

    return Continuous()


def run_mavlink_experiment(vessel, cfg: IdentificationConfig, engage_timeout_s: float,
                           schedule: tuple[Step, ...] | None = None, say=print) -> ExperimentLog:
    """Wait for the operator's engagement (arm + MANUAL), run the schedule, end with zero throttle, report.
    ``vessel`` is a :class:`~companion.identification.mavlink_vessel.LinkSessionVessel`. Aborts
    (``log.aborted``) on a disengage, the speed limit, telemetry loss or no engagement in time."""
    from companion.identification.mavlink_vessel import NotEngaged

    say("waiting for the operator: upload a mission (any waypoint: it gives the link its NED origin), "
        "arm, then select MANUAL")
    try:
        vessel.wait_for_engagement(engage_timeout_s, say)
    except NotEngaged as exc:
        log = ExperimentLog(aborted=str(exc))
        say(f"experiment not started: {exc}")
        return log
    log = run_experiment(vessel, cfg.experiment, schedule, progress=say)
    vessel.finish()  # zero throttle while still engaged (speed limit, end); nothing once disengaged
    if not log.aborted:
        say(f"experiment complete: {len(log.segments)} segments; zero throttle, releasing the channels")
    else:
        last = log.segments[-1] if log.segments else None
        where = (f" in segment {last.index} (throttle {last.throttle:g}, rudder {last.rudder:g}, "
                 f"status {last.status})") if last else ""
        say(f"experiment ABORTED{where}: {log.aborted}; no further commands, channels released")
    return log


def remaining_schedule(schedule: tuple[Step, ...], earlier: ExperimentLog) -> tuple[tuple[Step, ...], list[int]]:
    """The steps ``earlier`` has not completed, and their indices in ``schedule``."""
    done = completed_steps(earlier)
    indices = [i for i in range(len(schedule)) if i not in done]
    return tuple(schedule[i] for i in indices), indices


def remap_steps(log: ExperimentLog, indices: list[int]) -> ExperimentLog:
    """Step indices of a run of a sub-schedule back to the full schedule's (so a resumed log resumes again)."""
    for rec in log.segments:
        if 0 <= rec.step_index < len(indices):
            rec.step_index = indices[rec.step_index]
    return log


def completed_steps(log: ExperimentLog) -> set[int]:
    """Schedule indices of the steps that ended settled (or as a complete rest): kept and not run again."""
    return {rec.step_index for rec in log.segments if rec.kind != "resettle" and rec.status in ("ok", "rest")}


def completed_summary(log: ExperimentLog, cfg: IdentificationConfig) -> str:
    """What a (partial) log has and what it lacks, per staircase."""
    schedule = build_schedule(cfg.experiment)
    done = completed_steps(log)
    parts = []
    for k in sorted({st.staircase for st in schedule}):
        idx = [i for i, st in enumerate(schedule) if st.staircase == k]
        first = schedule[idx[0]]
        name = (f"rudder staircase at throttle {first.throttle:g}" if first.kind == "rudder"
                else f"throttle staircase at rudder {first.rudder:g}")
        n = sum(i in done for i in idx)
        parts.append(f"{name}: {n}/{len(idx)}")
    return f"completed steps kept: {len(done)}/{len(schedule)} ({'; '.join(parts)})"


def merge_logs(first: ExperimentLog, second: ExperimentLog) -> ExperimentLog:
    """``second`` (a resumed run) appended to ``first``: segment numbers of the second shifted past the first's;
    the aborted reason is the second's."""
    off = len(first.segments)
    # the second run's clock restarts: its times are shifted to begin 1 s after the first run's end
    dt = (first.time_s[-1] + 1.0 - second.time_s[0]) if first.time_s and second.time_s else 0.0
    out = ExperimentLog(**{k: list(getattr(first, k)) for k in _LOG_ARRAYS}, aborted=second.aborted)
    for k in _LOG_ARRAYS:
        vals = getattr(second, k)
        if k == "segment":
            vals = [v + off if v >= 0 else v for v in vals]
        elif k == "time_s":
            vals = [v + dt for v in vals]
        getattr(out, k).extend(vals)
    out.segments = list(first.segments) + [
        dataclasses.replace(r, index=r.index + off, t_start_s=r.t_start_s + dt, t_end_s=r.t_end_s + dt,
                            settled_at_s=None if r.settled_at_s is None else r.settled_at_s + dt)
        for r in second.segments]
    return out


def _fit_or_explain(log: ExperimentLog, cfg: IdentificationConfig, source: dict[str, str]):
    """fit_model, or None after saying clearly what the log lacks (a partial log that stops before the rudder
    staircases has no yaw inertia steps)."""
    try:
        return fit_model(log, cfg, source)
    except ValueError as exc:
        print(f"companion identify: cannot fit this log: {exc}.\n  {completed_summary(log, cfg)}\n"
              "  run the missing steps with --mavlink ... --resume LOG and fit the merged log", file=sys.stderr)
        return None


def _validate_on_log(log: ExperimentLog, cfg: IdentificationConfig) -> dict[str, Any]:
    """Held-out segments of the recorded log (the boat that was recorded): printed, and for the vessel file."""
    try:
        val = holdout_validation(log, cfg)
    except ValueError as exc:
        print(f"held-out validation on the log not possible: {exc}")
        return {"not_done": str(exc)}
    print(f"held-out validation on the recorded log ({val['method']}: {val['held_out_segments']} segments, "
          f"{val['held_out_samples']} samples; fitted on the other {val['fit_segments']}): NRMS U "
          f"{val['nrms_u']:.4f}, r {val['nrms_r']:.4f}; linear first-order: U {val['linear_nrms_u']:.4f}, "
          f"r {val['linear_nrms_r']:.4f}")
    return val


def _validate_on_sitl(ident, cfg: IdentificationConfig, val_cfg):
    """Held-out validation run on a fresh in-process SITL boat: new input sequence, validation sea, other seed."""
    from sitl.boat import Boat

    vboat = SitlVessel(Boat(val_cfg, rng=np.random.default_rng(cfg.sitl.validation_seed)),
                       cfg.experiment.sample_period_s)
    run = record_run(vboat, input_sequence(cfg.validation), cfg.validation.duration_s)
    res_model, res_lin = validate_both(ident, run, cfg.validation)
    val = validation_summary(res_model, res_lin)
    print(f"validation ({val_cfg.environment.sea_state} sea, {cfg.validation.duration_s:.0f} s): "
          f"NRMS U {val['nrms_u']:.4f}, r {val['nrms_r']:.4f}; linear first-order: U {val['linear_nrms_u']:.4f}, "
          f"r {val['linear_nrms_r']:.4f}  (x{val['improvement_u']:.2f} / x{val['improvement_r']:.2f} better)")
    print(f"  settled parts only (>= 15 s after an input change): NRMS U {val['settled_nrms_u']:.4f}, "
          f"r {val['settled_nrms_r']:.4f}; linear: U {val['settled_linear_nrms_u']:.4f}, "
          f"r {val['settled_linear_nrms_r']:.4f}")
    if "truth_nrms_u" in val:
        print(f"  against the noise-free SITL state: NRMS U {val['truth_nrms_u']:.4f}, r {val['truth_nrms_r']:.4f}; "
              f"linear: U {val['truth_linear_nrms_u']:.4f}, r {val['truth_linear_nrms_r']:.4f}")
    return run, res_model, res_lin, val


def _characterisation(ident, cfg: IdentificationConfig, boat_cfg):
    """The SITL's own characterisation (calm, exact steady states) vs the model's sigma(x) = tau."""
    from sitl.characterize import steady_state

    cc = cfg.characterisation
    taus, plant = [], []
    for thr in cc.throttles:
        for rud in cc.rudders:
            st = steady_state(boat_cfg, thr, rud)
            taus.append((thr, rud))
            plant.append((st.speed_mps, st.yaw_rate_rps))
    char = compare_characterisation(ident.model, np.array(taus), np.array(plant), cc)
    dom = char.in_domain
    err = np.abs(char.model_x - char.plant_x)
    fast = dom & (char.plant_x[:, 0] >= cfg.extraction.low_speed_mps)
    char_summary = {
        "points": int(len(taus)), "in_domain": int(dom.sum()), "within_tolerance": int((char.within & dom).sum()),
        f"in_domain_above_{cfg.extraction.low_speed_mps:g}_mps": int(fast.sum()),
        f"within_tolerance_above_{cfg.extraction.low_speed_mps:g}_mps": int((char.within & fast).sum()),
        "tolerance": f"|dU| <= {cc.tol_u_mps} m/s + {cc.tol_u_rel:.0%} U, |dr| <= {cc.tol_r_rps} rad/s",
        "max_abs_du_mps": float(np.nanmax(err[dom, 0])), "max_abs_dr_rps": float(np.nanmax(err[dom, 1])),
        "rms_du_mps": float(np.sqrt(np.nanmean(err[dom, 0] ** 2))),
        "rms_dr_rps": float(np.sqrt(np.nanmean(err[dom, 1] ** 2))),
        "model_without_steady_state": int((dom & np.isnan(char.model_x[:, 0])).sum()),
        "table": [f"tau=({t[0]:g}, {t[1]:g}): SITL U={p[0]:.2f} r={p[1]:.4f} | model U={m[0]:.2f} r={m[1]:.4f}"
                  for t, p, m in zip(taus, plant, char.model_x, strict=True)],
    }
    print(f"steady states vs SITL characterisation: {char_summary['within_tolerance']}/{char_summary['in_domain']} "
          f"in-domain points within {char_summary['tolerance']}; max |dU| {char_summary['max_abs_du_mps']:.3f} m/s, "
          f"max |dr| {char_summary['max_abs_dr_rps']:.4f} rad/s")
    for (thr, rud), p, m, ok in zip(taus, plant, char.model_x, char.within, strict=True):
        if not ok:
            print(f"  outside tolerance: tau=({thr}, {rud}): SITL U={p[0]:.2f} r={p[1]:.4f}, model U={m[0]:.2f} "
                  f"r={m[1]:.4f}")
    return char, char_summary


def _plots(d: Path, ident, log: ExperimentLog, run, res_model, res_lin, char) -> None:
    ex = ident.extraction
    env = envelope_of(ident.model)
    written = [
        plots.plot_damping(ident.model, ident.d_sigma, d / "damping.png"),
        plots.plot_inertia(ident.model, ident.d_mu, ident.d_mr, d / "inertia.png"),
        plots.plot_envelope(ident.model, ident.steady_x, env, d / "envelope.png",
                            char.plant_x if char is not None else None, char.model_x if char is not None else None),
        plots.plot_cv(ident.fits, d / "cv.png"),
    ]
    if run is not None:
        written.append(plots.plot_validation(run, res_model, res_lin, d / "validation.png"))
    arr = log.arrays()
    for ch, unit in (("U", "m/s"), ("r", "rad/s")):
        pts = [p for p in ex.inertia if p.channel == ch]
        if pts:
            p = pts[len(pts) // 2]
            sel = (arr["segment"] == p.segment) & (arr["time_s"] <= p.t_end_s)
            k = 0 if ch == "U" else 1
            x_before = p.x[k] - p.dx / 2  # p.x is the mid-point of the two steady states
            dy = arr["sog_mps" if k == 0 else "yaw_rate_rps"][sel] - x_before
            written.append(plots.plot_step_fit(arr["time_s"][sel], dy, p, d / f"step_fit_{ch}.png", unit))
    print("figures:", ", ".join(str(p) for p in written))


def _plain(obj: Any) -> Any:
    """YAML-safe plain values (numpy scalars to float/int)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


_LOG_ARRAYS = ("time_s", "north_m", "east_m", "sog_mps", "heading_rad", "yaw_rate_rps", "throttle", "rudder",
               "segment")


def save_log(log: ExperimentLog, path: Path) -> None:
    """The experiment log as .npz: the time series and the segment records (JSON)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    segments = json.dumps([dataclasses.asdict(s) for s in log.segments])
    np.savez_compressed(path, **log.arrays(), segments=np.array(segments), aborted=np.array(log.aborted))


def load_log(path: Path) -> ExperimentLog:
    """Inverse of :func:`save_log`."""
    try:
        data = np.load(path)
        log = ExperimentLog(**{k: data[k].tolist() for k in _LOG_ARRAYS}, aborted=str(data["aborted"]))
        log.segments = [SegmentRecord(**d) for d in json.loads(str(data["segments"]))]
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"{path}: not an experiment log saved by companion identify: {exc}") from exc
    return log
