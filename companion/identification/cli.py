"""``companion identify``: run the Paper B step experiments, fit the model, write the vessel file.

    companion identify --sitl --out config/vessels/sitl_boat.yaml --plots docs/figures/identification

Default vessel: the bundled SITL boat in-process, in lock-step. ``--mavlink``
would drive a real boat through companion.link (see docs/identification.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from companion.config import CONFIG_DIR, ConfigError, from_mapping, load, to_mapping
from companion.identification import plots
from companion.identification.experiment import ExperimentLog, SegmentRecord, SitlVessel
from companion.identification.pipeline import (
    IdentificationConfig,
    compare_characterisation,
    fit_model,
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
    parser.add_argument("--mavlink", metavar="URL", help="identify a vessel over MAVLink via companion.link")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="identification config YAML")
    parser.add_argument("--boat-config", type=Path, default=None, help="SITL boat YAML (default config/sitl_boat.yaml)")
    parser.add_argument("--out", type=Path, default=CONFIG_DIR / "vessels" / "sitl_boat.yaml",
                        help="vessel file to write")
    parser.add_argument("--plots", type=Path, default=None, help="folder for the figures")
    parser.add_argument("--quick", action="store_true", help="reduced grid (rudders 0, 0.5, 1; throttles 0.3, 0.6)")
    parser.add_argument("--save-log", type=Path, default=None, help="save the experiment log (.npz) for re-fitting")
    parser.add_argument("--from-log", type=Path, default=None,
                        help="fit a saved experiment log instead of running the experiment")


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
    if args.quick:
        cfg = dataclasses.replace(cfg, experiment=dataclasses.replace(
            cfg.experiment, throttle_staircase_rudders=(0.0, 0.5, 1.0), rudder_staircase_throttles=(0.3, 0.6)))
    if args.mavlink:
        # LinkSessionVessel (experiment.py) runs the experiment as the command source of a
        # companion.link LinkSession; it is deliberately not wired here until it has been run against the
        # bundled SITL over MAVLink (an untested staircase on a real boat is a safety risk).
        print("companion identify: --mavlink is not enabled yet: LinkSessionVessel exists but has not been run "
              "over a live link (see docs/identification.md); use --sitl")
        return 2
    from sitl.boat import Boat, load_boat_config
    from sitl.characterize import steady_state

    boat_base = load_boat_config(args.boat_config)
    boat_cfg = _boat_config(boat_base, cfg.sitl.boat, str(args.config))
    val_cfg = _boat_config(boat_base, cfg.sitl.validation_boat, str(args.config))
    act = boat_cfg.actuators
    # actuator rate limits are vessel data, not identified: the servo limit, and 1/lag for the throttle
    cfg = dataclasses.replace(cfg, actuators=ActuatorLimits(
        throttle_rate_per_s=round(1.0 / act.throttle_time_constant_s, 4),
        rudder_rate_per_s=round(act.max_rudder_rate_dps / act.max_rudder_deg, 4)))

    t0 = time.perf_counter()
    source = {"plant": f"bundled SITL boat ({args.boat_config or 'config/sitl_boat.yaml'}), lock-step, "
                       f"seed {cfg.sitl.seed}", "config": str(args.config)}
    if args.from_log:
        log = load_log(args.from_log)
        source["log"] = str(args.from_log)
        ident = fit_model(log, cfg, source)
    else:
        vessel = SitlVessel(Boat(boat_cfg, rng=np.random.default_rng(cfg.sitl.seed)), cfg.experiment.sample_period_s)
        log, ident = run_and_fit(vessel, cfg, source=source)
    if args.save_log:
        save_log(log, args.save_log)
        print(f"saved the experiment log to {args.save_log}")
    t_fit = time.perf_counter() - t0
    ex = ident.extraction
    print(f"experiment: {len(log.segments)} segments, {log.time_s[-1] - log.time_s[0]:.0f} s simulated; "
          f"identification {t_fit:.1f} s wall")
    print("extraction:", ", ".join(f"{k}={v}" for k, v in ex.summary().items()))
    for rej in ex.rejections:
        print(f"  rejected segment {rej.segment}: {rej.reason}: {rej.detail}")

    # held-out validation run: new input sequence, validation sea state, other seed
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

    # the SITL's own characterisation (calm, exact steady states) vs the model's sigma(x) = tau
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

    doc = vessel_document(ident, cfg, log, {
        "validation": val | {"sea_state": val_cfg.environment.sea_state, "duration_s": cfg.validation.duration_s,
                             "seed": cfg.validation.seed},
        "characterisation": char_summary,
    })
    args.out.parent.mkdir(parents=True, exist_ok=True)
    header = ("# PRODUCED by `companion identify` (companion/identification) from the bundled SITL boat; do not edit.\n"
              "# Regenerate: make vessel. Section 'vessel' is read by companion.model.load_vessel_model;\n"
              "# 'identification' records the experiment, the fit and its checks (docs/identification.md).\n")
    args.out.write_text(header + yaml.safe_dump(_plain(doc), sort_keys=False, width=120))
    print(f"wrote {args.out}")

    if args.plots:
        d = args.plots
        env = envelope_of(ident.model)
        written = [
            plots.plot_damping(ident.model, ident.d_sigma, d / "damping.png"),
            plots.plot_inertia(ident.model, ident.d_mu, ident.d_mr, d / "inertia.png"),
            plots.plot_envelope(ident.model, ident.steady_x, env, d / "envelope.png", char.plant_x, char.model_x),
            plots.plot_validation(run, res_model, res_lin, d / "validation.png"),
            plots.plot_cv(ident.fits, d / "cv.png"),
        ]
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
    return 0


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
