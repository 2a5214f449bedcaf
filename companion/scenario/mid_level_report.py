"""Mid-level run reports: the Rule 8 / 13-17 encounter figures of issue 12 and figures like
Paper I Figs. 7-12 (trajectory with time marks, labels over time, speeds and courses)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from companion.geo import wrap_pi
from companion.scenario.runner import RunLog

#: Course deviation from the start course that counts as the start of the first manoeuvre (deg).
MANOEUVRE_START_DEG = 5.0
#: The size of the first manoeuvre: largest deviation within this window after its start (s).
MANOEUVRE_WINDOW_S = 120.0


def encounter_metrics(log: RunLog) -> dict:
    """First manoeuvre (start before the first CPA, size), closest passes, passes ahead of a vessel
    we must keep clear of (crossing from starboard: own ship crossing its track line ahead of it),
    head-on passes starboard to starboard."""
    own, t = log.own, log.times_s
    chi0 = own[0, 2]
    dev = np.degrees(np.abs(wrap_pi(own[:, 2] - chi0)))
    moved = np.nonzero(dev > MANOEUVRE_START_DEG)[0]
    d_all = [np.hypot(own[:, 0] - tr[:, 0], own[:, 1] - tr[:, 1]) for tr in log.traffic]
    t_cpa = [float(t[int(np.argmin(d))]) for d in d_all]
    first_cpa = min(t_cpa) if t_cpa else math.nan
    if moved.size:
        k0 = int(moved[0])
        win = (t >= t[k0]) & (t <= t[k0] + MANOEUVRE_WINDOW_S)
        size = float(dev[win].max())
        start = float(t[k0])
    else:
        start, size = math.nan, 0.0
    ahead, wrong_side = [], []
    for i, spec in enumerate(log.scenario.traffic):
        sit = log.scenario.situations[i] if i < len(log.scenario.situations) else "none"
        tr = log.traffic[i]
        dn, de = own[:, 0] - tr[:, 0], own[:, 1] - tr[:, 1]
        c, s = np.cos(tr[:, 2]), np.sin(tr[:, 2])
        x, y = c * dn + s * de, -s * dn + c * de
        near = np.hypot(x, y) < 3000.0
        cross = np.nonzero((np.diff(np.sign(y)) != 0) & near[1:])[0]
        if sit == "crossing-starboard" and np.any(x[cross] > 0):
            ahead.append(spec.name)
        if sit == "head-on":
            k = int(np.argmin(d_all[i]))
            if y[k] > 0:
                wrong_side.append(spec.name)
    return {
        "first_manoeuvre_s": start, "first_cpa_s": first_cpa, "lead_s": first_cpa - start,
        "first_manoeuvre_deg": size, "closest_m": [float(d.min()) for d in d_all],
        "passed_ahead_of_give_way": ahead, "head_on_starboard_to_starboard": wrong_side,
        "mid_runs": len(log.mid), "mid_failures": sum(1 for r in log.mid if r.result.status != "ok"),
        "mid_compute_ms": [1e3 * r.compute_s for r in log.mid],
        "mid_status": [f"{r.time_s:.0f} s: {r.result.status} {r.result.reason}".strip() for r in log.mid
                       if r.result.status != "ok"],
        "mid_rule8_not_met": sum(1 for r in log.mid if r.result.plan is not None and not r.result.rule8_ok),
    }


LABEL_COLORS = {"SF": "0.8", "OT": "tab:cyan", "HO": "tab:orange", "GW": "tab:red", "SO": "tab:green", "EM": "k"}


def plot_mid(log: RunLog, path: Path, marks_s=None) -> None:
    """Paper I Figs. 7-12 style: trajectory (own, targets, moving ellipses and static obstacles at the
    time marks, mid-level plans), labels per target over time, SOG and course over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, Polygon

    sc = log.scenario
    fig = plt.figure(figsize=(14, 8))
    gs = fig.add_gridspec(3, 2, width_ratios=[1.25, 1])
    ax = fig.add_subplot(gs[:, 0])
    axl, axu, axc = (fig.add_subplot(gs[i, 1]) for i in range(3))
    t = log.times_s
    marks_s = marks_s or list(np.linspace(0, t[-1], 4)[1:-1].round(-1))
    for poly in sc.chart.polygons:
        p = np.asarray(poly)
        ax.add_patch(Polygon(p[:, ::-1], closed=True, fc="#f3d36b", ec="#a08020", zorder=1))
    for n, e, a, b, d in sc.chart.ellipses:
        ax.add_patch(Ellipse((e, n), 2 * (a + 150), 2 * (b + 150), angle=90 - d, fill=False, ec="darkgreen", lw=0.8,
                             ls="--"))
    pn, pe, _, _ = log.trajectory.sample(t)
    ax.plot(pe, pn, "--", color="orange", lw=1, label="nominal trajectory")
    for r in log.mid:
        if r.result.plan is not None:
            ax.plot(r.result.plan.east_m, r.result.plan.north_m, color="tab:green", lw=0.5, alpha=0.5)
    ax.plot([], [], color="tab:green", lw=0.5, label="mid-level plans")
    ax.plot(log.own[:, 1], log.own[:, 0], color="tab:blue", lw=2, label=f"own ship ({log.layer})")
    colors = ["tab:red", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink"]
    for i, spec in enumerate(sc.traffic):
        tr = log.traffic[i]
        ax.plot(tr[:, 1], tr[:, 0], color=colors[i % 6], lw=1.3, label=spec.name)
        ax.plot(tr[0, 1], tr[0, 0], "o", mfc="none", color=colors[i % 6])
    for tm in marks_s:
        k = int(np.argmin(np.abs(t - tm)))
        ax.plot(log.own[k, 1], log.own[k, 0], "k*", ms=6)
        ax.annotate(f"{t[k]:.0f} s", (log.own[k, 1], log.own[k, 0]), fontsize=7, xytext=(4, 4),
                    textcoords="offset points")
        for i in range(len(sc.traffic)):
            tr = log.traffic[i, k]
            ax.add_patch(Ellipse((tr[1], tr[0]), 1200, 450, angle=90 - math.degrees(tr[2]), fill=False,
                                 ec=colors[i % 6], lw=0.6, alpha=0.7))
            ax.plot(tr[1], tr[0], "k*", ms=4)
    if sc.current.speed_mps > 0:
        c = math.radians(sc.current.direction_deg)
        ax.annotate("", xy=(0.12 + 0.06 * math.sin(c), 0.92 + 0.06 * math.cos(c)), xytext=(0.12, 0.92),
                    xycoords="axes fraction", arrowprops={"arrowstyle": "->", "lw": 2})
        ax.text(0.04, 0.84, f"current {sc.current.speed_mps:.1f} m/s", transform=ax.transAxes, fontsize=7)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_title(f"{sc.name}: {log.layer}")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    # labels over time (Paper I Figs. 7B, 9B, 11B)
    names = {i + 1: spec.name for i, spec in enumerate(sc.traffic)}
    for r in log.mid:
        for tid, role in r.result.roles.items():
            row = r.vessel_of_track.get(tid, tid - 1) + 1  # the vessel the track is (sensed tracks: other ids)
            axl.plot(r.time_s, row, "s", color=LABEL_COLORS[role.label.name], ms=6)
    for lab, col in LABEL_COLORS.items():
        axl.plot([], [], "s", color=col, label=lab)
    axl.set_yticks(list(names), [names[k] for k in names])
    axl.set_ylim(0.5, max(names, default=1) + 0.5)
    axl.legend(fontsize=6, ncol=6, loc="upper right")
    axl.set_ylabel("COLREGs label")
    axl.grid(alpha=0.3)
    # speeds and courses (Figs. 8, 10, 12)
    axu.plot(t, log.own[:, 3], color="tab:blue", label="SOG")
    axu.plot(t, log.reference[:, 0], color="tab:orange", lw=0.8, label="BC-MPC U_d")
    axc.plot(t, np.degrees(log.own[:, 2]), color="tab:blue", label="COG")
    axc.plot(t, np.degrees(log.reference[:, 1]), color="tab:orange", lw=0.8, label="BC-MPC chi_d")
    for r in log.mid:
        if r.result.plan is not None:
            p = r.result.plan
            sl = p.times_s <= r.time_s + 60.0
            axu.plot(p.times_s[sl], p.sog_mps[sl], color="tab:green", lw=1)
            axc.plot(p.times_s[sl], np.degrees(wrap_pi(p.course_rad[sl])), color="tab:green", lw=1)
    axu.plot([], [], color="tab:green", label="mid level (executed part)")
    axc.plot([], [], color="tab:green", label="mid level (executed part)")
    for a, yl in ((axu, "speed [m/s]"), (axc, "course [deg]")):
        a.set_ylabel(yl)
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
        for tm in marks_s:
            a.axvline(tm, color="k", lw=0.4, ls=":")
    axc.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
