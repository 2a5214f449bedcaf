"""``companion scenario run|suite|campaign``: lock-step scenario runs and reports.

    companion scenario run FILE [--out DIR] [--seed N] [--layer bcmpc|dw] [--layers short|mid|high|full]
                               [--sensors truth|ais|radar|radar-raw]
    companion scenario suite FILE... [--out DIR] [--seed N] [--layer ...] [--sensors ...]   # one results table
    companion scenario campaign FILE [--seeds 50] [--layers bcmpc dw] [--sensors radar-raw] [--out DIR]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from companion.core import LAYER_SETS
from companion.scenario.format import SENSOR_MODES, load_scenario, with_overrides


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="scenario_cmd", metavar="ACTION", required=True)
    r = sub.add_parser("run", help="run one scenario and write metrics.json and a figure")
    r.add_argument("file", help="scenario YAML, or the name of a shipped one (e.g. demo, paper-f-exp1-head-on)")
    r.add_argument("--out", default="out/scenario", help="output folder")
    r.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    r.add_argument("--seed", type=int, default=None)
    r.add_argument("--layer", choices=("bcmpc", "dw"), default=None, help="the short-term layer")
    r.add_argument("--sensors", choices=SENSOR_MODES, default=None)
    r.add_argument("--layers", choices=LAYER_SETS, default=None,
                   help="which layers run above the short-term layer: short (none, the legs), mid, high, full")
    r.add_argument("--no-plot", action="store_true")
    r.add_argument("--bcmpc-config", default=None, help="YAML with a bcmpc section instead of config/bcmpc.yaml")
    s = sub.add_parser("suite", help="run several scenarios; write a results table (results.md)")
    s.add_argument("files", nargs="+")
    s.add_argument("--out", default="out/scenario-suite")
    s.add_argument("--seed", type=int, default=None)
    s.add_argument("--layer", choices=("bcmpc", "dw"), default=None)
    s.add_argument("--sensors", choices=SENSOR_MODES, default=None)
    s.add_argument("--layers", choices=LAYER_SETS, default=None)
    s.add_argument("--no-plot", action="store_true")
    rs = sub.add_parser("rescore", help="score runs again from their metrics JSON's tracks (no re-run)")
    rs.add_argument("files", nargs="+", help="metrics JSON files written by scenario run / suite")
    rs.add_argument("--scoring", default=None, help="YAML with a scoring section instead of config/scoring.yaml")
    rs.add_argument("--write", action="store_true", help="store the new colregs_score in each file")
    c = sub.add_parser("campaign", help="multi-seed runs of one scenario per layer (robustness study)")
    c.add_argument("file")
    c.add_argument("--seeds", type=int, default=50, help="number of seeds (1..N)")
    c.add_argument("--first-seed", type=int, default=1)
    c.add_argument("--layers", nargs="+", choices=("bcmpc", "dw"), default=["bcmpc", "dw"])
    c.add_argument("--sensors", choices=SENSOR_MODES, default=None)
    c.add_argument("--out", default="out/scenario-campaign")
    c.add_argument("--bcmpc-config", default=None, help="YAML with a bcmpc section instead of config/bcmpc.yaml")


def main(args) -> int:
    return {"run": _run, "suite": _suite, "campaign": _campaign, "rescore": _rescore}[args.scenario_cmd](args)


def _rescore(args) -> int:
    from companion.scenario.rescore import rescore_file, summary
    from companion.scenario.scoring import load_scoring_config

    cfg = load_scoring_config(args.scoring)
    bad = 0
    for f in args.files:
        try:
            old, new = rescore_file(Path(f), cfg, write=args.write)
        except (OSError, ValueError) as exc:
            print(f"{f}: cannot rescore: {exc}")
            bad += 1
            continue
        print(summary(f, old, new))
    return 1 if bad else 0


def run_one(sc, out: Path, plot: bool = True, stem: str | None = None, bcmpc_file: Path | None = None) -> dict:
    from companion.scenario.report import plot as plot_run
    from companion.scenario.report import write_metrics
    from companion.scenario.runner import run

    out.mkdir(parents=True, exist_ok=True)
    stem = stem or f"{sc.name}-{sc.layer}-{sc.layers}-{sc.sensors.mode}-s{sc.seed}"
    from companion.scenario.mid_level_report import encounter_metrics, plot_mid

    log = run(sc, keep_candidates_every=12 if plot else 0, bcmpc_file=bcmpc_file)
    m = write_metrics(log, out / f"{stem}.json")
    m["encounter"] = encounter_metrics(log)
    (out / f"{stem}.json").write_text(json.dumps(m, indent=2) + "\n")
    if plot:
        plot_run(log, out / f"{stem}.png")
        if log.mid:
            plot_mid(log, out / f"{stem}-mid.png")
    return m


def _summary_line(m: dict) -> str:
    vs = ", ".join(f"{v['name']} {v['min_distance_m']:.1f} m ({v['pass_side']}, on its {v['own_on_target_side']} "
                   f"side{', astern' if v['passed_astern'] else ''})" for v in m["vessels"])
    if m["static_min_distance_m"] is not None:
        vs += f"; static obstacles {m['static_min_distance_m']:.1f} m"
    score = m.get("colregs_score")
    sc_text = (f", COLREGs score {score['min_score']:.2f}{' SERIOUS' if score['serious'] else ''}"
               if score and score["encounters"] else "")
    return (f"{m['scenario']} [{m['layer']}, {m['sensors']}, seed {m['seed']}]: collision={m['collision']}; {vs}; "
            f"switches={m['plan_switches']}, reversals={m['course_reversals']}, "
            f"BC/DW mean {m['compute_ms']['short_term_mean']:.1f} ms{sc_text}")


def scenario_path(name: str) -> Path:
    """``name`` as given, or else the shipped scenario of that name (config/scenarios, also in a wheel)."""
    from companion.config import CONFIG_DIR

    p = Path(name)
    if p.exists():
        return p
    for cand in (CONFIG_DIR / "scenarios" / name, CONFIG_DIR / "scenarios" / f"{name}.yaml"):
        if cand.is_file():
            return cand
    return p  # load_scenario names the missing file


def _run(args) -> int:
    from dataclasses import replace

    from companion.config import ConfigError

    sc = with_overrides(load_scenario(scenario_path(args.file)), seed=args.seed, layer=args.layer,
                        sensors=args.sensors, layers=args.layers)
    if args.duration is not None:
        if not args.duration > 0:
            raise ConfigError(f"--duration must be > 0 s, got {args.duration}")
        sc = replace(sc, duration_s=args.duration)
    m = run_one(sc, Path(args.out), plot=not args.no_plot,
                bcmpc_file=Path(args.bcmpc_config) if args.bcmpc_config else None)
    print(_summary_line(m))
    return 0


def _compliance(m: dict) -> str:
    flags = [v["rule_13_15_compliant"] for v in m["vessels"] if v["rule_13_15_compliant"] is not None]
    if not flags:
        return "N/A"
    return "Yes" if all(flags) else "No"


def _suite(args) -> int:
    out = Path(args.out)
    rows = ["| scenario | sensors | rule 13-15 compliance (paper) | min distance per vessel [m] (paper) | "
            "collision | plan switches | course reversals | mean / max BC-MPC ms | first manoeuvre: lead before "
            "CPA [s], size [deg] | ahead of a give-way vessel | mid-level runs (failed), mean / max ms |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    passes, leads, sizes, ahead = [], [], [], 0
    for f in args.files:
        sc = with_overrides(load_scenario(f), seed=args.seed, layer=args.layer, sensors=args.sensors,
                        layers=args.layers)
        m = run_one(sc, out, plot=not args.no_plot, stem=Path(f).stem + f"-{sc.layer}-{sc.layers}")
        print(_summary_line(m))
        ref = sc.paper
        dists = "; ".join(f"{v['name']} {v['min_distance_m']:.1f} [{v['own_on_target_side'][0]}]"
                          + (f" ({ref.min_distance_m[v['name']]:.1f})" if v["name"] in ref.min_distance_m else "")
                          for v in m["vessels"])
        if m["static_min_distance_m"] is not None:
            dists += f"; static {m['static_min_distance_m']:.1f}" + (
                f" ({ref.min_distance_m['static']:.1f})" if "static" in ref.min_distance_m else "")
        comp = _compliance(m) + (f" ({ref.compliance})" if ref.compliance else "")
        enc = m["encounter"]
        passes += enc["closest_m"]
        leads.append(enc["lead_s"])
        sizes.append(enc["first_manoeuvre_deg"])
        ahead += bool(enc["passed_ahead_of_give_way"])
        mid_ms = enc["mid_compute_ms"]
        mid = (f"{enc['mid_runs']} ({enc['mid_failures']}), {np.mean(mid_ms):.0f} / {np.max(mid_ms):.0f}"
               if mid_ms else "-")
        rows.append(f"| {Path(f).stem} | {m['sensors']} | {comp} | {dists} | {m['collision']} | {m['plan_switches']} "
                    f"| {m['course_reversals']} | {m['compute_ms']['short_term_mean']:.1f} / "
                    f"{m['compute_ms']['short_term_max']:.1f} | {enc['lead_s']:.0f}, {enc['first_manoeuvre_deg']:.0f} "
                    f"| {', '.join(enc['passed_ahead_of_give_way']) or 'none'} | {mid} |")
    if passes:
        rows += ["", f"Closest passes over {len(passes)} vessels: median {np.median(passes):.0f} m, min "
                 f"{np.min(passes):.0f} m, {sum(p < 100 for p in passes)} under 100 m. First manoeuvre: lead "
                 f"before the first CPA median {np.nanmedian(leads):.0f} s (min {np.nanmin(leads):.0f} s), size "
                 f"median {np.median(sizes):.0f} deg (min {np.min(sizes):.0f} deg). Runs passing ahead of a vessel "
                 f"we must keep clear of: {ahead}."]
    (out / "results.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))
    return 0


def _campaign(args) -> int:
    base = load_scenario(args.file)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = {}
    from companion.scenario.report import metrics
    from companion.scenario.runner import run

    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    for layer in args.layers:
        runs[layer] = []
        for i, seed in enumerate(seeds):
            sc = with_overrides(base, seed=seed, layer=layer, sensors=args.sensors)
            m = metrics(run(sc, progress=False, bcmpc_file=Path(args.bcmpc_config) if args.bcmpc_config else None))
            runs[layer].append(m)
            if sys.stderr.isatty():
                print(f"\r{layer}: {i + 1}/{len(seeds)}", end="", file=sys.stderr, flush=True)
        if sys.stderr.isatty():
            print(file=sys.stderr)
    summary = {layer: summarize(ms) for layer, ms in runs.items()}
    (out / "campaign.json").write_text(json.dumps({"scenario": base.name, "seeds": seeds, "summary": summary,
                                                   "runs": runs}, indent=1) + "\n")
    lines = [f"# Campaign: {base.name}, sensors {args.sensors or base.sensors.mode}, {len(seeds)} seeds", "",
             "| layer | collisions | entered BC-MPC collision region | entered DW collision circle | "
             "min distance median [m] (min) | port-to-port | plan switches median (max) | "
             "course reversals median (max) | track course error std [deg] | mean ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for layer, s in summary.items():
        lines.append(f"| {layer} | {s['collisions']} | {s['entered_bcmpc_collision_region']} | "
                     f"{s['entered_dw_collision_region']} | {s['min_distance_median_m']:.1f} "
                     f"({s['min_distance_min_m']:.1f}) | {s['port_to_port']} | {s['plan_switches_median']:.0f} "
                     f"({s['plan_switches_max']}) | {s['course_reversals_median']:.0f} ({s['course_reversals_max']}) | "
                     f"{s['track_course_error_std_deg']:.1f} | {s['compute_ms_mean']:.1f} |")
    (out / "campaign.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def summarize(ms: list[dict]) -> dict:
    """Aggregate campaign metrics (first traffic vessel for the per-vessel figures)."""
    n = len(ms)
    v0 = [m["vessels"][0] for m in ms]
    dmin = np.array([v["min_distance_m"] for v in v0])
    sw = np.array([m["plan_switches"] for m in ms])
    rv = np.array([m["course_reversals"] for m in ms])
    errs = [m["track_course_error_deg"]["std"] for m in ms if m["track_course_error_deg"]]
    return {
        "runs": n,
        "collisions": f"{sum(m['collision'] for m in ms)}/{n}",
        "entered_bcmpc_collision_region": f"{sum(v['entered_bcmpc_collision_region'] for v in v0)}/{n}",
        "entered_dw_collision_region": f"{sum(v['entered_dw_collision_region'] for v in v0)}/{n}",
        "port_to_port": f"{sum(v['pass_side'] == 'port-to-port' for v in v0)}/{n}",
        "min_distance_median_m": float(np.median(dmin)), "min_distance_min_m": float(dmin.min()),
        "plan_switches_median": float(np.median(sw)), "plan_switches_max": int(sw.max()),
        "course_reversals_median": float(np.median(rv)), "course_reversals_max": int(rv.max()),
        "track_course_error_std_deg": float(np.mean(errs)) if errs else float("nan"),
        "compute_ms_mean": float(np.mean([m["compute_ms"]["short_term_mean"] for m in ms])),
    }
