"""The campaign report, from the store alone (no re-running): per configuration the collision rate with its
Wilson score interval, the closest-pass distribution, the COLREGs protocol score per rule (scoring.md), the
compute percentiles per layer; polar plots of the outcomes over relative bearing and course; the worst cases
with their scenario files, seeds and the command that reruns each alone.

The aggregation is pure (rows in, numbers out); ``write_report`` and ``verify_worst`` are the I/O.
"""

from __future__ import annotations

import json
import math
import shlex
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binomtest

from companion.campaign.store import Store

CONFIDENCE = 0.95
#: the encounter order of the tables
ENCOUNTER_ORDER = ("head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken", "safe", "multi",
                   "file")


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (scipy.stats.binomtest(...).proportion_ci)."""
    if n == 0:
        return (math.nan, math.nan)
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r["outcome"] is not None]


def by_config(rows: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        out[r["config"]].append(r)
    return dict(sorted(out.items()))


def severity_key(r: dict) -> tuple:
    """Worst first: a collision, then the closest pass, then the lowest COLREGs score."""
    o = r["outcome"]
    score = (o.get("colregs_score") or {}).get("min_score")
    return (not o["collision"], o["min_distance_m"] if o["min_distance_m"] is not None else math.inf,
            score if score is not None else 1.0, r["case_id"], r["seed"])


def summarize(rows: list[dict]) -> dict[str, Any]:
    """One configuration's outcome numbers (deterministic: identical whatever the executor)."""
    ok = _ok(rows)
    n = len(ok)
    k = sum(bool(r["outcome"]["collision"]) for r in ok)
    lo, hi = wilson_interval(k, n)
    dmin = np.array([r["outcome"]["min_distance_m"] for r in ok if r["outcome"]["min_distance_m"] is not None])
    scores = [r["outcome"]["colregs_score"] for r in ok if r["outcome"].get("colregs_score")]
    min_scores = np.array([s["min_score"] for s in scores if s.get("encounters")])
    entered = sum(any(v["entered_bcmpc_collision_region"] for v in r["outcome"]["vessels"]) for r in ok)
    q = (lambda p: float(np.percentile(dmin, p))) if dmin.size else (lambda p: math.nan)
    return {
        "runs": len(rows), "failed": len(rows) - n, "collisions": k, "collision_rate": k / n if n else math.nan,
        "ci_low": lo, "ci_high": hi,
        "closest_min_m": float(dmin.min()) if dmin.size else math.nan, "closest_p5_m": q(5), "closest_p25_m": q(25),
        "closest_median_m": q(50), "under_50_m": int((dmin < 50).sum()), "under_100_m": int((dmin < 100).sum()),
        "entered_collision_region": entered,
        "score_mean": float(min_scores.mean()) if min_scores.size else math.nan,
        "serious": sum(bool(s["serious"]) for s in scores),
        "all_in_collision_runs": sum(r["outcome"]["all_candidates_in_collision_iterations"] > 0 for r in ok),
    }


def rule_scores(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Per COLREGs rule: how many encounters were scored, the mean and 10th percentile score, serious ones."""
    per: dict[str, list[tuple[float, bool]]] = defaultdict(list)
    for r in _ok(rows):
        for enc in (r["outcome"].get("colregs_score") or {}).get("encounters", []):
            for rule in enc["rules"]:
                per[rule["rule"]].append((rule["score"], bool(rule["serious"])))
    out = {}
    for rule in sorted(per, key=lambda x: (int(x.split("/")[0]), x)):
        s = np.array([x[0] for x in per[rule]])
        out[rule] = {"n": len(s), "mean": float(s.mean()), "p10": float(np.percentile(s, 10)),
                     "serious": sum(x[1] for x in per[rule])}
    return out


def encounter_of(r: dict) -> str:
    return str(r["params"].get("encounter", "file"))


def compute_percentiles(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Per layer, percentiles of every iteration's compute time (ms) pooled over the runs; per run wall time."""
    pools: dict[str, list[float]] = {"short-term layer": [], "mid level": []}
    ctrl, wall, sim = [], [], []
    for r in rows:
        t = r["timing"]
        if not t:
            continue
        pools["short-term layer"] += t["short_term_ms"]
        pools["mid level"] += t["mid_level_ms"]
        if t.get("controller_ms"):
            ctrl.append(t["controller_ms"]["p95"])
        wall.append(t["wall_s"] * 1e3)
        sim.append(r["outcome"]["duration_s"] / t["wall_s"] if r["outcome"] and t["wall_s"] > 0 else math.nan)
    out = {}
    for name, xs in pools.items():
        if xs:
            a = np.asarray(xs)
            out[name] = {"n": len(a), "p50": float(np.percentile(a, 50)), "p90": float(np.percentile(a, 90)),
                         "p99": float(np.percentile(a, 99)), "max": float(a.max())}
    if ctrl:
        a = np.asarray(ctrl)
        out["controller (per-run p95)"] = {"n": len(a), "p50": float(np.median(a)), "p90": float(np.percentile(a, 90)),
                                           "p99": float(np.percentile(a, 99)), "max": float(a.max())}
    if wall:
        a = np.asarray(wall)
        out["whole run (wall)"] = {"n": len(a), "p50": float(np.median(a)), "p90": float(np.percentile(a, 90)),
                                   "p99": float(np.percentile(a, 99)), "max": float(a.max()),
                                   "speedup_median": float(np.nanmedian(sim))}
    return out


def rerun_command(r: dict, out: str = "out/rerun") -> str:
    """The command that reruns ``r`` alone and writes its metrics JSON."""
    c = r["config_json"]
    args = ["companion", "scenario", "run", r["scenario_file"], "--seed", str(r["seed"]), "--layer", c["layer"],
            "--layers", c["layers"]]
    if c.get("sensors"):
        args += ["--sensors", c["sensors"]]
    if c.get("bcmpc_config"):
        args += ["--bcmpc-config", c["bcmpc_config"]]
    return shlex.join(args + ["--out", out])


def _f(x: float, fmt: str = ".1f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def outcome_tables(rows: list[dict], worst: int = 10, root: Path | None = None) -> str:
    """The deterministic part of the report (markdown): outcomes per configuration and encounter type, scores
    per rule, the worst cases. Identical for identical stored outcomes."""
    groups = by_config(rows)
    lines = ["## Outcomes per configuration", "",
             f"Collision rate with the Wilson score {int(CONFIDENCE * 100)} % interval; closest pass = the smallest "
             "true distance to any target over the run.", "",
             "| configuration | runs (failed) | collisions | rate [95 % CI] | closest pass min / p5 / p25 / median [m] "
             "| < 50 m | < 100 m | inside the BC-MPC collision region | COLREGs score mean | serious |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for cfg, rs in groups.items():
        s = summarize(rs)
        lines.append(f"| {cfg} | {s['runs']} ({s['failed']}) | {s['collisions']} | {100 * s['collision_rate']:.2f} % "
                     f"[{100 * s['ci_low']:.2f}, {100 * s['ci_high']:.2f}] | {_f(s['closest_min_m'])} / "
                     f"{_f(s['closest_p5_m'])} / {_f(s['closest_p25_m'])} / {_f(s['closest_median_m'])} | "
                     f"{s['under_50_m']} | {s['under_100_m']} | {s['entered_collision_region']} | "
                     f"{_f(s['score_mean'], '.2f')} | {s['serious']} |")
    lines += ["", "## Per encounter type", "",
              "| configuration | encounter | runs | collisions | rate [95 % CI] | closest pass min / median [m] | "
              "COLREGs score mean | serious |", "|---|---|---|---|---|---|---|---|"]
    for cfg, rs in groups.items():
        kinds = defaultdict(list)
        for r in rs:
            kinds[encounter_of(r)].append(r)
        for kind in sorted(kinds, key=lambda x: (ENCOUNTER_ORDER.index(x) if x in ENCOUNTER_ORDER else 99, x)):
            s = summarize(kinds[kind])
            lines.append(f"| {cfg} | {kind} | {s['runs']} | {s['collisions']} | {100 * s['collision_rate']:.1f} % "
                         f"[{100 * s['ci_low']:.1f}, {100 * s['ci_high']:.1f}] | {_f(s['closest_min_m'])} / "
                         f"{_f(s['closest_median_m'])} | {_f(s['score_mean'], '.2f')} | {s['serious']} |")
    lines += ["", "## COLREGs protocol score per rule (docs/scoring.md)", "",
              "| configuration | rule | encounters scored | mean | p10 | serious |", "|---|---|---|---|---|---|"]
    for cfg, rs in groups.items():
        for rule, s in rule_scores(rs).items():
            lines.append(f"| {cfg} | {rule} | {s['n']} | {s['mean']:.2f} | {s['p10']:.2f} | {s['serious']} |")
    ok = sorted(_ok(rows), key=severity_key)[:worst]
    lines += ["", f"## The {len(ok)} worst runs", "",
              "Worst first (a collision, then the closest pass, then the lowest score). Each reruns alone with the "
              "command below and reproduces its numbers (`companion campaign verify STORE`).", "",
              "| # | case | configuration | seed | collision | closest pass [m] | COLREGs score | scenario file |",
              "|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(ok, 1):
        o = r["outcome"]
        sc = (o.get("colregs_score") or {}).get("min_score")
        lines.append(f"| {i} | {r['case_id']} | {r['config']} | {r['seed']} | {o['collision']} | "
                     f"{o['min_distance_m']:.2f} | {_f(sc, '.2f')} | `{_rel(r['scenario_file'], root)}` |")
    if ok:
        lines += ["", "```"] + [rerun_command({**r, "scenario_file": _rel(r["scenario_file"], root)}) for r in ok] + ["```"]
    failed = [r for r in rows if r["outcome"] is None]
    if failed:
        lines += ["", f"## {len(failed)} failed runs", ""]
        lines += [f"- {r['case_id']} [{r['config']}, seed {r['seed']}]: "
                  f"{(r['error'] or '').splitlines()[0] if r['error'] else '?'}" for r in failed]
    return "\n".join(lines) + "\n"


def _rel(path: str, root: Path | None) -> str:
    if root is None:
        return path
    try:
        return str(Path(path).resolve().relative_to(root.resolve()))
    except ValueError:
        return path


def compute_table(rows: list[dict]) -> str:
    lines = ["## Compute per layer (ms; loaded shared machine, not comparable between runs of the campaign)", "",
             "| configuration | layer | iterations | p50 | p90 | p99 | max |", "|---|---|---|---|---|---|---|"]
    for cfg, rs in by_config(rows).items():
        for layer, s in compute_percentiles(rs).items():
            lines.append(f"| {cfg} | {layer} | {s['n']} | {s['p50']:.1f} | {s['p90']:.1f} | {s['p99']:.1f} | "
                         f"{s['max']:.1f} |")
    return "\n".join(lines) + "\n"


def polar_plot(rows: list[dict], path: Path) -> Path | None:
    """Outcomes over the initial relative bearing (angle, 0 ahead, clockwise = starboard) and the target's
    relative course (radius, 0-360 deg from an inner ring) for the single-target runs, one row of panels per configuration:
    closest pass and COLREGs score; collisions as red crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = {c: [r for r in _ok(rs) if r["params"].get("targets") == 1 and "initial_bearing_deg" in r["params"]]
              for c, rs in by_config(rows).items()}
    groups = {c: rs for c, rs in groups.items() if rs}
    if not groups:
        return None
    fig, axes = plt.subplots(len(groups), 2, subplot_kw={"projection": "polar"}, figsize=(11, 5.2 * len(groups)),
                             squeeze=False)
    for row, (cfg, rs) in zip(axes, groups.items(), strict=True):
        th = np.radians([r["params"]["initial_bearing_deg"] for r in rs])
        rad = HOLE_DEG + np.array([r["params"]["relative_course_deg"] % 360.0 for r in rs])
        dmin = np.array([r["outcome"]["min_distance_m"] for r in rs])
        score = np.array([(r["outcome"].get("colregs_score") or {}).get("min_score", np.nan) for r in rs], float)
        hit = np.array([r["outcome"]["collision"] for r in rs])
        for ax, val, title, cmap, vmax in ((row[0], dmin, "closest pass [m]", "viridis", 300.0),
                                           (row[1], score, "COLREGs score (lowest rule)", "RdYlGn", 1.0)):
            ax.set_theta_zero_location("N")
            ax.set_theta_direction(-1)
            sc = ax.scatter(th, rad, c=np.clip(val, 0, vmax), cmap=cmap, vmin=0, vmax=vmax, s=18, alpha=0.85)
            if hit.any():
                ax.scatter(th[hit], rad[hit], marker="x", c="red", s=60, label="collision")
                ax.legend(loc="lower right", fontsize=8)
            ax.set_rlim(0, HOLE_DEG + 360)
            ax.set_rticks([HOLE_DEG + c for c in (0, 90, 180, 270)], labels=["0", "90", "180", "270"])
            ax.set_title(f"{cfg}: {title}\nangle = initial relative bearing, radius = relative course [deg]",
                         fontsize=9)
            fig.colorbar(sc, ax=ax, shrink=0.7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: the polar plots' radius is HOLE_DEG + relative course, so a same-course target keeps its bearing visible
HOLE_DEG = 60.0


def closest_pass_plot(rows: list[dict], path: Path) -> Path | None:
    """The closest-pass distribution per configuration (empirical CDF)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    drawn = False
    for cfg, rs in by_config(rows).items():
        d = np.sort([r["outcome"]["min_distance_m"] for r in _ok(rs) if r["outcome"]["min_distance_m"] is not None])
        if d.size:
            ax.step(d, np.arange(1, d.size + 1) / d.size, where="post", label=f"{cfg} ({d.size} runs)")
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.axvline(15.0, color="k", ls=":", lw=0.8)
    ax.set_xlabel("closest pass [m]")
    ax.set_ylabel("fraction of runs")
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(store_path: Path, out_dir: Path) -> Path:
    """campaign.md (+ figures, summary.json) in ``out_dir`` from the store alone."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with Store(store_path) as store:
        rows = store.rows()
        total, done = store.counts()
        name = store.meta("campaign", "?")
        worst = store.meta("worst", 10)
    polar = polar_plot(rows, out_dir / "polar.png")
    cdf = closest_pass_plot(rows, out_dir / "closest-pass.png")
    head = [f"# Campaign {name}", "", f"{done} of {total} runs in the store"
            + ("" if done == total else " (incomplete: `companion campaign run` again resumes it)") + ".", ""]
    figs = [f"![{p.stem}]({p.name})" for p in (polar, cdf) if p is not None]
    rows = _copy_worst(rows, worst, out_dir / "worst")
    md = "\n".join(head) + "\n" + outcome_tables(rows, worst, root=Path.cwd()) + "\n" + compute_table(rows)
    md += ("\n" + "\n\n".join(figs) + "\n") if figs else ""
    path = out_dir / "campaign.md"
    path.write_text(md)
    summary = {cfg: {**summarize(rs), "rules": rule_scores(rs), "compute": compute_percentiles(rs)}
               for cfg, rs in by_config(rows).items()}
    (out_dir / "summary.json").write_text(json.dumps({"campaign": name, "runs": total, "finished": done,
                                                      "configurations": summary}, indent=1) + "\n")
    return path


def _copy_worst(rows: list[dict], worst: int, folder: Path) -> list[dict]:
    """Copy the worst runs' scenario files beside the report (a report in docs/ keeps its cases rerunnable)
    and point those rows at the copies."""
    import shutil

    keys = {r["key"] for r in sorted(_ok(rows), key=severity_key)[:worst]}
    if not keys:
        return rows
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for r in rows:
        src = Path(r["scenario_file"])
        if r["key"] in keys and src.is_file():
            dst = folder / src.name
            if src.resolve() != dst.resolve():
                shutil.copyfile(src, dst)
            r = {**r, "scenario_file": str(dst)}
        out.append(r)
    return out


def compare(stored: dict, rerun: dict) -> bool:
    """A rerun reproduces a stored run: same collision, closest pass, per-vessel distances, COLREGs score and
    plan switches (exact: the lock-step runs are deterministic)."""
    def pick(m):
        return (m["collision"], m["min_distance_m"], [v["min_distance_m"] for v in m["vessels"]],
                (m.get("colregs_score") or {}).get("min_score"), m["plan_switches"])
    return pick(stored) == pick(rerun)


def verify_worst(store_path: Path, n: int, out_dir: Path) -> list[dict]:
    """Rerun the ``n`` worst runs one by one with the real ``companion scenario run`` command (a subprocess)
    and compare its metrics JSON with the stored outcome."""
    with Store(store_path) as store:
        rows = sorted(_ok(store.rows()), key=severity_key)[:n]
    results = []
    for i, r in enumerate(rows):
        out = out_dir / f"{i + 1:02d}-{r['case_id']}-s{r['seed']}"
        cmd = shlex.split(rerun_command(r, str(out)))
        subprocess.run([sys.executable, "-m", "companion.cli", *cmd[1:], "--no-plot"], check=True,
                       stdout=subprocess.DEVNULL)
        m = json.loads(next(out.glob("*.json")).read_text())
        results.append({"case_id": r["case_id"], "config": r["config"], "seed": r["seed"],
                        "same": compare(r["outcome"], m), "stored_min_m": r["outcome"]["min_distance_m"],
                        "rerun_min_m": m["min_distance_m"], "stored_collision": r["outcome"]["collision"],
                        "rerun_collision": m["collision"],
                        "stored_score": (r["outcome"].get("colregs_score") or {}).get("min_score"),
                        "rerun_score": (m.get("colregs_score") or {}).get("min_score")})
    return results
