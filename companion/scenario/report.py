"""Scenario metrics (JSON) and figures like the papers' trajectory plots."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from companion.geo import wrap_pi
from companion.planning.bcmpc import BcmpcConfig
from companion.planning.dynamic_window import DwConfig
from companion.planning.ship_domain import ShipDomain, body_frame, colregs_penalty, region_size_at_bearing
from companion.scenario.runner import RunLog

#: |r_d| above which the reference counts as turning (for course reversals), rad/s (~0.6 deg/s).
TURN_THRESHOLD_RPS = 0.01


def course_reversals(yaw_rate_rps: np.ndarray, threshold: float = TURN_THRESHOLD_RPS) -> int:
    """Number of changes of turn direction: sign changes between consecutive turning
    phases (|r| > threshold) of a yaw-rate trace."""
    signs = np.sign(yaw_rate_rps[np.abs(yaw_rate_rps) > threshold])
    return int(np.count_nonzero(np.diff(signs))) if signs.size else 0


def distance_to_polygons(points_ne: np.ndarray, polygons) -> np.ndarray:
    """Distance (m) from each point (T, 2) to the nearest chart polygon; 0 inside one."""
    from matplotlib.path import Path as MplPath

    best = np.full(points_ne.shape[0], np.inf)
    for poly in polygons:
        p = np.asarray(poly, dtype=float)
        a, b = p, np.roll(p, -1, axis=0)
        ab = b - a
        ap = points_ne[:, None, :] - a[None]
        u = np.clip(np.sum(ap * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
        d = np.linalg.norm(ap - u[..., None] * ab, axis=-1).min(axis=1)
        d[MplPath(p).contains_points(points_ne)] = 0.0
        best = np.minimum(best, d)
    return best


def metrics(log: RunLog) -> dict:
    """The run's metrics: collision, min distance / CPA per vessel, COLREGs side,
    path deviation, plan switches, course reversals, compute times."""
    sc = log.scenario
    own = log.own
    dom = BcmpcConfig().domain
    dw = DwConfig()
    vessels = []
    collision = False
    for i, spec in enumerate(sc.traffic):
        tr = log.traffic[i]
        dn, de = own[:, 0] - tr[:, 0], own[:, 1] - tr[:, 1]
        d = np.hypot(dn, de)
        k = int(np.argmin(d))
        x, y = body_frame(dn, de, tr[:, 2])
        _, inside = colregs_penalty(x, y, dom)
        # side: target relative bearing from the own ship at CPA; own position in the target frame
        rel_brg = float(np.degrees(wrap_pi(math.atan2(-de[k], -dn[k]) - own[k, 2])))
        situation = sc.situations[i] if i < len(sc.situations) else "none"
        hull = 0.5 * (sc.own_ship.length_m + spec.length_m)
        hit = bool(d.min() < hull)
        collision |= hit
        entered = bool(inside.any())
        side = "port-to-port" if rel_brg < 0 else "starboard-to-starboard"
        astern = bool(x[k] < 0)
        if situation == "head-on":
            ok: bool | None = rel_brg < 0 and not entered
        elif situation == "crossing-starboard":
            ok = astern and not entered
        elif situation == "overtaking":  # either side is allowed (rule 13); Paper F prefers the port side
            ok = not entered
        else:
            ok = None
        vessels.append({
            "name": spec.name, "situation": situation, "min_distance_m": float(d.min()),
            "time_of_cpa_s": float(log.times_s[k]), "cpa_m": float(d[k]),
            "target_bearing_at_cpa_deg": rel_brg, "pass_side": side, "passed_astern": astern,
            "own_on_target_side": "starboard" if y[k] > 0 else "port",
            "entered_bcmpc_collision_region": entered,
            "entered_dw_collision_region": bool((d < dw.collision_radius_m).any()),
            "collision": hit, "rule_13_15_compliant": ok,
        })
    pn, pe, _, _ = log.trajectory.sample(log.times_s)
    chi = log.trajectory.course(log.times_s)
    cross = -(own[:, 0] - pn) * np.sin(chi) + (own[:, 1] - pe) * np.cos(chi)
    plans = log.plans
    comp = np.array([p.compute_s for p in plans]) * 1e3
    out = {
        "scenario": sc.name, "layer": log.layer, "sensors": sc.sensors.mode, "seed": sc.seed,
        "duration_s": float(log.times_s[-1]), "collision": collision, "vessels": vessels,
        "min_distance_m": min((v["min_distance_m"] for v in vessels), default=None),
        "static_min_distance_m": (float(distance_to_polygons(own[:, :2], _chart_polygons(log)).min())
                                  if _chart_polygons(log) else None),
        "path_deviation": {"max_cross_track_m": float(np.max(np.abs(cross))),
                           "mean_abs_cross_track_m": float(np.mean(np.abs(cross))),
                           "final_distance_to_trajectory_point_m": float(np.hypot(own[-1, 0] - pn[-1],
                                                                                  own[-1, 1] - pe[-1]))},
        "plan_iterations": len(plans),
        "plan_switches": int(sum(p.switched for p in plans)),
        "course_reversals": course_reversals(log.reference[:, 2]),
        "all_candidates_in_collision_iterations": int(sum(p.all_in_collision for p in plans)),
        "compute_ms": {
            "short_term_mean": float(comp.mean()) if comp.size else None,
            "short_term_max": float(comp.max()) if comp.size else None,
            "controller_mean": float(np.mean(log.controller_s) * 1e3) if log.controller_s else None,
            "tracker_mean": float(np.mean(log.tracker_s) * 1e3) if log.tracker_s else None,
            **{f"{name}_task_mean": st.mean_ms for name, st in log.task_stats.items() if not name.startswith("short")},
            **{f"{name}_task_max": st.max_ms for name, st in log.task_stats.items() if not name.startswith("short")},
        },
        "colregs_labels": [{"t": round(x["t"], 1), "track": x["track"], "label": x["label"]} for x in log.labels],
        "operator_messages": len(log.statuses),
        "mission_refused": log.mission_refused,
        "tracks": run_tracks(log),
        "colregs_score": colregs_score(log).to_dict(),
        "track_course_error_deg": ({"std": float(np.std(log.track_course_errors_deg)),
                                    "p95_abs": float(np.percentile(np.abs(log.track_course_errors_deg), 95))}
                                   if log.track_course_errors_deg else None),
        "wall_s": log.wall_s,
    }
    return out


def _chart_polygons(log: RunLog):
    """The run's chart polygons (the demo's RunLog has only the scenario's)."""
    return log.chart_polygons or log.scenario.chart.polygons


def colregs_score(log: RunLog):
    """The run's COLREGs protocol score per encounter and rule (companion/scenario/scoring.py); each target's
    encounter is the scenario's ``colregs`` word where the author gave one, else the geometry at the start."""
    from companion.scenario.scoring import FROM_SCENARIO, load_scoring_config, score_run

    sc = log.scenario
    return score_run(log.times_s, log.own, log.traffic, load_scoring_config(), names=[v.name for v in sc.traffic],
                     encounters=[FROM_SCENARIO.get(s) for s in sc.situations], route_ne=route_points(log))


def route_points(log: RunLog) -> np.ndarray:
    """(P, 2) north/east of own ship's route: the run's nominal trajectory (the high-level plan or the
    mission legs), against which the score measures course changes."""
    return np.column_stack([np.asarray(log.trajectory.north_m, dtype=float),
                            np.asarray(log.trajectory.east_m, dtype=float)])


def run_tracks(log: RunLog, every_s: float = 1.0) -> dict:
    """The run's trajectories at ``every_s`` (own ship and each target: t, north, east, course deg, speed)
    and each target's COLREGs label at the interpreter's instants: a run can be analysed without re-running."""
    step = max(1, int(round(every_s / (log.times_s[1] - log.times_s[0])))) if len(log.times_s) > 1 else 1
    k = np.arange(0, len(log.times_s), step)

    def rows(a):
        return [[round(float(log.times_s[j]), 2), round(float(a[j, 0]), 2), round(float(a[j, 1]), 2),
                 round(float(np.degrees(a[j, 2])), 2), round(float(a[j, 3]), 3)] for j in k]

    labels = np.asarray(log.vessel_labels, dtype=object).reshape(len(log.label_times_s), len(log.scenario.traffic))
    route = route_points(log)
    return {"columns": ["t_s", "north_m", "east_m", "course_deg", "speed_mps"], "own": rows(log.own),
            "route_ne": [[round(float(n), 2), round(float(e), 2)] for n, e in route],
            "traffic": {spec.name: {"samples": rows(log.traffic[i]),
                                    "labels": {"t_s": [round(t, 2) for t in log.label_times_s],
                                               "label": [str(x) for x in labels[:, i]]}}
                        for i, spec in enumerate(log.scenario.traffic)}}


def write_metrics(log: RunLog, path: Path) -> dict:
    m = metrics(log)
    path.write_text(json.dumps(m, indent=2) + "\n")
    return m


def _domain_outline(domain: ShipDomain, k: int, n: int = 121):
    beta = np.linspace(-np.pi, np.pi, n)
    d = region_size_at_bearing(beta, domain.a_m[k], domain.b_m[k], domain.b_m[k] + domain.d_colregs_m)
    return d * np.cos(beta), d * np.sin(beta)  # body frame x (ahead), y (starboard)


LABEL_COLOURS = {"SF": "0.85", "OT": "tab:purple", "HO": "tab:orange", "GW": "tab:red", "SO": "tab:green",
                 "EM": "black", "-": "white"}
TRAFFIC_COLOURS = ["tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan"]


def encounter_window(log: RunLog, range_m: float = 600.0, margin_m: float = 100.0):
    """(east_min, east_max, north_min, north_max) of the part of the run where a target is within
    ``range_m``: the figure zooms there (a 100 m manoeuvre is invisible on a 13 km track). None: no target."""
    if not len(log.traffic):
        return None
    d = np.min([np.hypot(log.own[:, 0] - tr[:, 0], log.own[:, 1] - tr[:, 1]) for tr in log.traffic], axis=0)
    near = d <= max(range_m, float(d.min()) + 1.0)
    pts = np.concatenate([log.own[near, :2]] + [tr[near, :2] for tr in log.traffic])
    n0, e0 = pts.min(axis=0) - margin_m
    n1, e1 = pts.max(axis=0) + margin_m
    half = 0.5 * max(n1 - n0, e1 - e0)
    cn, ce = 0.5 * (n0 + n1), 0.5 * (e0 + e1)
    return ce - half, ce + half, cn - half, cn + half


def _draw_scene(ax, log: RunLog, marks, mark_every_s: float, tree: bool, domains_at_marks: bool = True) -> None:
    """Chart, desired and sailed trajectories, targets with their ship domains, time marks, chosen plans."""
    from matplotlib.patches import Polygon

    sc = log.scenario
    for poly in _chart_polygons(log):
        p = np.asarray(poly)
        ax.add_patch(Polygon(p[:, ::-1], closed=True, fc="#f3d36b", ec="#a08020", zorder=1))
        if sc.chart.padding_m > 0:
            from matplotlib.path import Path as MPath
            from scipy.spatial import ConvexHull

            ring = MPath(p[:, ::-1])
            th = np.linspace(0, 2 * np.pi, 24)
            pad = np.concatenate([v + sc.chart.padding_m * np.column_stack([np.cos(th), np.sin(th)])
                                  for v in ring.vertices])
            hull = ConvexHull(pad)
            ax.plot(*pad[np.append(hull.vertices, hull.vertices[0])].T, color="darkgreen", lw=0.8)
    pn, pe, _, _ = log.trajectory.sample(log.times_s)
    ax.plot(pe, pn, "--", color="orange", lw=1, label="desired trajectory")
    ax.plot(log.own[:, 1], log.own[:, 0], color="tab:blue", lw=2, label=f"own ship ({log.layer})")
    dom = BcmpcConfig().domain
    plan_times = np.array([p.time_s for p in log.plans])
    for i, spec in enumerate(sc.traffic):
        tr = log.traffic[i]
        c = TRAFFIC_COLOURS[i % len(TRAFFIC_COLOURS)]
        ax.plot(tr[:, 1], tr[:, 0], color=c, lw=1.5, label=spec.name)
        ax.plot(tr[0, 1], tr[0, 0], "o", mfc="none", color=c)
        d = np.hypot(log.own[:, 0] - tr[:, 0], log.own[:, 1] - tr[:, 1])
        kmin = int(np.argmin(d))
        for k in (list(marks) if domains_at_marks else []) + [kmin]:
            for lvl, ls in ((0, "-"), (1, ":")):
                x, y = _domain_outline(dom, lvl)
                ch = tr[k, 2]
                ax.plot(tr[k, 1] + x * np.sin(ch) + y * np.cos(ch), tr[k, 0] + x * np.cos(ch) - y * np.sin(ch), ls,
                        color=c, lw=0.6, alpha=0.8 if k == kmin else 0.35)
    for k in marks:
        t = log.times_s[k]
        ax.plot(log.own[k, 1], log.own[k, 0], "k*", ms=5)
        ax.annotate(f"{t / 60:.0f}" if mark_every_s >= 60 else f"{t:.0f}", (log.own[k, 1], log.own[k, 0]), fontsize=7,
                    xytext=(3, 3), textcoords="offset points")
        for i in range(len(sc.traffic)):
            ax.plot(log.traffic[i, k, 1], log.traffic[i, k, 0], "k*", ms=4)
        if plan_times.size:
            j = int(np.argmin(np.abs(plan_times - t)))
            p = log.plans[j]
            ax.plot(p.chosen_east, p.chosen_north, color="tab:green", lw=0.8, alpha=0.8)
    # the whole candidate tree once, at the stored plan nearest 60 s before the closest approach
    stored = [p for p in log.plans if p.candidates_north is not None]
    if tree and stored and sc.traffic:
        d_all = np.min([np.hypot(log.own[:, 0] - tr[:, 0], log.own[:, 1] - tr[:, 1]) for tr in log.traffic], axis=0)
        t_c = log.times_s[int(np.argmin(d_all))] - 60.0
        p = min(stored, key=lambda q: abs(q.time_s - t_c))
        ax.plot(p.candidates_east.T, p.candidates_north.T, color="0.55", lw=0.3, alpha=0.5)
        ax.plot(p.chosen_east, p.chosen_north, color="tab:green", lw=1.5, label=f"chosen at {p.time_s:.0f} s")
    ax.plot(log.own[0, 1], log.own[0, 0], "o", mfc="none", color="tab:blue")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.grid(alpha=0.3)


def plot(log: RunLog, path: Path, mark_every_s: float = 60.0) -> None:
    """The run's figure, like Paper I Figs. 7-8: (A) the whole run with time marks, ship domains, chosen
    plans and the chart; (B) zoomed on the encounters, marks every 20 s; (C) the distance to each target
    with its COLREGs label over time (Fig. 7B); (D) own speed and course against their references (Fig. 8)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sc = log.scenario
    fig, axes = plt.subplots(2, 2, figsize=(14, 11))
    (ax, axz), (ax2, ax3) = axes
    dt = log.times_s[1] - log.times_s[0]
    step = max(1, int(round(mark_every_s / dt)))
    _draw_scene(ax, log, range(0, len(log.times_s), step), mark_every_s, tree=True)
    pts = [log.own[:, :2]] + [tr[:, :2] for tr in log.traffic] + [np.asarray(q) for q in sc.chart.polygons]
    allp = np.concatenate(pts)
    pad = 250.0
    ax.set_xlim(allp[:, 1].min() - pad, allp[:, 1].max() + pad)
    ax.set_ylim(allp[:, 0].min() - pad, allp[:, 0].max() + pad)
    ax.set_title(f"(A) {sc.name}: {log.layer}, sensors {sc.sensors.mode}\n(marks every {mark_every_s:.0f} s, in min)")
    ax.legend(fontsize=7, loc="best")
    win = encounter_window(log)
    if win is not None:
        zoom_every_s = 20.0
        _draw_scene(axz, log, range(0, len(log.times_s), max(1, int(round(zoom_every_s / dt)))), zoom_every_s,
                    tree=False, domains_at_marks=False)
        axz.set_xlim(win[0], win[1])
        axz.set_ylim(win[2], win[3])
        axz.set_title("(B) the encounters: targets within 600 m\n(marks every 20 s, in s; ship domains at the CPA)")
    else:
        axz.set_axis_off()
    dom = BcmpcConfig().domain
    for i, spec in enumerate(sc.traffic):
        tr = log.traffic[i]
        c = TRAFFIC_COLOURS[i % len(TRAFFIC_COLOURS)]
        ax2.plot(log.times_s, np.hypot(log.own[:, 0] - tr[:, 0], log.own[:, 1] - tr[:, 1]), color=c, label=spec.name)
    ymax = 1500.0
    if log.label_times_s and len(sc.traffic):
        lt = np.asarray(log.label_times_s)
        edges = np.append(lt, lt[-1] + (lt[-1] - lt[-2] if len(lt) > 1 else 1.0))
        band = 0.05 * ymax
        for i in range(len(sc.traffic)):
            labels = [row[i] for row in log.vessel_labels]
            y0 = ymax + band * (0.3 + 1.2 * i)
            for j, lab in enumerate(labels):
                ax2.fill_between([edges[j], edges[j + 1]], y0, y0 + band, color=LABEL_COLOURS.get(lab, "0.5"), lw=0)
            ax2.annotate(sc.traffic[i].name, (edges[-1], y0 + 0.5 * band), fontsize=6, va="center", ha="right")
        from matplotlib.patches import Patch

        handles = [Patch(color=col, label=name) for name, col in LABEL_COLOURS.items() if name not in ("-",)]
        ax2.add_artist(ax2.legend(handles=handles, fontsize=6, loc="lower right", ncol=3, title="COLREGs label"))
        ymax += band * (0.5 + 1.2 * len(sc.traffic))
    ax2.axhline(dom.b_m[0], color="r", lw=0.6, ls="--", label="b0 (collision, astern/port)")
    ax2.axhline(dom.a_m[1], color="y", lw=0.6, ls="--", label="a1 (safety, ahead)")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("distance [m]")
    ax2.set_ylim(0, ymax)
    ax2.legend(fontsize=7, loc="center left")
    ax2.set_title("(C) distance to each target; its COLREGs label over time")
    ax2.grid(alpha=0.3)
    ax3.plot(log.times_s, log.own[:, 3], color="tab:blue", label="U (speed over ground)")
    ax3.plot(log.times_s, log.reference[:, 0], "--", color="tab:blue", lw=0.8, label="U_d")
    ax3.set_ylabel("speed [m/s]")
    ax3.set_xlabel("time [s]")
    axc = ax3.twinx()
    axc.plot(log.times_s, np.degrees(log.own[:, 2]), color="tab:red", label="course")
    axc.plot(log.times_s, np.degrees(log.reference[:, 1]), "--", color="tab:red", lw=0.8, label="course_d")
    axc.set_ylabel("course [deg]")
    lines = ax3.get_lines() + axc.get_lines()
    ax3.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="lower left")
    ax3.set_title("(D) own speed and course with their references")
    ax3.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
