"""The full-stack rows of docs/results.md: every bundled paper scenario through all three layers (issue 14).

    python -m companion.scenario.paper_full [--run] [--out DIR] [--only NAME ...]

``--run`` runs each ``config/scenarios/paper-*.yaml`` with ``--layers full``, seed 1 and the file's
sensors (Paper D with the BC-MPC instead of its DW), one after the other in this process, writing the
metrics JSON of ``companion scenario run`` to DIR (a run that is already there is kept). Without it, the
rows are made from the JSONs in DIR. Either way the Markdown rows of the results table go to stdout, in
the column order of docs/results.md "Our runs". Long: tens of minutes on a loaded 2-core machine, so it
is a script for the lead to re-run after merges, not a test.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from companion.config import CONFIG_DIR
from companion.scenario.format import PaperReference, load_scenario, with_overrides

HEADER = ("| scenario | layer / layers / sensors | closest pass (m), side | paper (m) | static (m) / paper | "
          "COLREGs score (rule) | labels | short-term ms mean/max | mid ms mean/max | high ms | wall s |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")
#: the scenarios whose paper layer is not the BC-MPC: the full stack runs the BC-MPC below the mid level
LAYER = {"paper-d-radar-head-on": "bcmpc"}


def scenario_files() -> list[Path]:
    return sorted((CONFIG_DIR / "scenarios").glob("paper-*.yaml"))


def stem_of(sc) -> str:
    """The JSON name ``companion scenario run`` gives the run."""
    return f"{sc.name}-{sc.layer}-{sc.layers}-{sc.sensors.mode}-s{sc.seed}"


def full_stack(path: Path, layers: str = "full"):
    """The scenario as the table runs it: seed 1; with the full stack Paper D's DW gives way to the BC-MPC,
    with ``layers`` short each file keeps its own short-term layer (the papers' single-layer runs)."""
    sc = load_scenario(path)
    return with_overrides(sc, seed=1, layers=layers, layer=LAYER.get(sc.name) if layers == "full" else None)


def _side(v: dict) -> str:
    side = {"port-to-port": "P", "starboard-to-starboard": "S"}.get(v["pass_side"], v["pass_side"])
    astern = " astern" if v["passed_astern"] else ""
    bad = " (13-15 ✗)" if v["rule_13_15_compliant"] is False else ""
    return f"{v['name']} {v['min_distance_m']:.0f} {side}{astern}{bad}"


def labels_seen(m: dict) -> str:
    """The interpreter's labels in order of first appearance, SF left out ('SF' when there is nothing else)."""
    out = []
    for e in m["colregs_labels"]:
        if e["label"] != "SF" and e["label"] not in out:
            out.append(e["label"])
    return "".join(out) or "SF"


def _ms(mean, mx) -> str:
    return "–/–" if mean is None else f"{mean:.0f}/{mx:.0f}"


def row(m: dict, paper: PaperReference, layers: str = "full") -> str:
    """One results-table row from a run's metrics JSON and the scenario's paper numbers."""
    vessels = ", ".join(_side(v) for v in m["vessels"]) or "–"
    ref = ", ".join(f"{k} {v:g}" for k, v in paper.min_distance_m.items() if k != "static") or "–"
    st = m["static_min_distance_m"]
    static = f"{st:.0f}" if st is not None else "–"
    static += " / " + (f"{paper.min_distance_m['static']:g}" if "static" in paper.min_distance_m else "–")
    score = m.get("colregs_score") or {}
    scores = ", ".join(f"{e['score']:.2f} ({e['rule']})" + (" **serious**" if e["serious"] else "")
                       for e in score.get("encounters", [])) or "–"
    c = m["compute_ms"]
    mid = m.get("encounter", {}).get("mid_compute_ms") or []
    mid_ms = _ms(float(np.mean(mid)), float(np.max(mid))) if mid else "–/–"
    high = c.get("highlevel_task_max")
    collision = " **collision**" if m["collision"] else ""
    return (f"| {m['scenario']} | {m['layer']} / {layers} / {m['sensors']} | {vessels}{collision} | {ref} | {static} | "
            f"{scores} | {labels_seen(m)} | {_ms(c['short_term_mean'], c['short_term_max'])} | {mid_ms} | "
            f"{'–' if high is None else f'{high:.0f}'} | {m['wall_s']:.0f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m companion.scenario.paper_full", description=__doc__.split("\n")[0])
    ap.add_argument("--run", action="store_true", help="run the scenarios that have no JSON in --out yet")
    ap.add_argument("--out", default="out/paper-full", help="folder of the metrics JSONs")
    ap.add_argument("--only", nargs="*", default=None, help="scenario names (default: all paper-*.yaml)")
    ap.add_argument("--layers", choices=("full", "short"), default="full",
                    help="full (the default) or short: the short-term layer alone, as the papers' experiments")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rows = [HEADER]
    runs = []
    for path in scenario_files():
        if args.only and path.stem not in args.only:
            continue
        sc = full_stack(path, args.layers)
        js = out / f"{stem_of(sc)}.json"
        if args.run and not js.exists():
            from companion.scenario.cli import run_one

            run_one(sc, out, plot=False)
        if js.exists():
            runs.append(json.loads(js.read_text()))
            rows.append(row(runs[-1], sc.paper, args.layers))
        else:
            rows.append(f"| {sc.name} | not run | | | | | | | | | |")
    rows += ["", summary(runs)]
    print("\n".join(rows))
    return 0


def summary(runs: list[dict]) -> str:
    """Collisions, entries into a target's BC-MPC collision region D0 and the closest pass over the runs."""
    vessels = [v for m in runs for v in m["vessels"]]
    closest = min((v["min_distance_m"] for v in vessels), default=float("nan"))
    return (f"{len(runs)} runs, {len(vessels)} vessels: {sum(m['collision'] for m in runs)} collisions, "
            f"{sum(v['entered_bcmpc_collision_region'] for v in vessels)} inside a target's BC-MPC D0, closest "
            f"pass {closest:.0f} m; {sum(bool(m.get('mission_refused')) for m in runs)} missions refused.")


if __name__ == "__main__":
    raise SystemExit(main())
