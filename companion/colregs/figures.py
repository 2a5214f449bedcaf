"""Figures for docs/colregs.md: a Paper I scenario-2-like encounter, trajectories and label timelines
(compare Paper I Fig. 9). ``python -m companion.colregs.figures [out_dir]`` writes the PNGs.
"""

from __future__ import annotations

import sys
from pathlib import Path

from companion.colregs import ColregsInterpreter, Situation
from companion.colregs.encounters import Mover, on_collision_course, run_encounter

COLOURS = {Situation.SF: "0.8", Situation.OT: "tab:purple", Situation.HO: "tab:orange",
           Situation.GW: "tab:red", Situation.SO: "tab:green", Situation.EM: "black"}


def scenario2() -> tuple[Mover, list[Mover], list[str]]:
    """Own ship 10 m/s north; a stand-on crossing, an overtaken vessel, then head-on + give-way + stand-on."""
    own = Mover(0.0, 0.0, 0.0, 10.0)
    targets = [on_collision_course(own, 90, 8, 300.0), on_collision_course(own, 0, 3, 700.0, 200.0),
               on_collision_course(own, 180, 9, 1300.0), on_collision_course(own, -90, 8, 1330.0),
               on_collision_course(own, 90, 9, 1360.0)]
    names = ["1 crossing from port", "2 slower, ahead", "3 head-on", "4 crossing from starboard",
             "5 crossing from port"]
    return own, targets, names


def plot_scenario2(out_dir: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    own, targets, names = scenario2()
    period = 2.4
    updates = run_encounter(ColregsInterpreter(), own, targets, duration_s=1700.0, period_s=period)
    fig, (ax_xy, ax_t) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [1, 1.4]})
    times = [u.time_s for u in updates]
    own_ne = [own.at(t)[:2] for t in times]
    ax_xy.plot([e for _, e in own_ne], [n for n, _ in own_ne], "b-", lw=2, label="own ship")
    for i, m in enumerate(targets):
        ne = [m.at(t)[:2] for t in times]
        labels = [u.situations[i + 1].label for u in updates]
        ax_xy.plot([e for _, e in ne], [n for n, _ in ne], "-", color="0.6", lw=0.8)
        ax_xy.scatter([e for _, e in ne], [n for n, _ in ne], s=4, c=[COLOURS[lab] for lab in labels])
        for t, lab in zip(times, labels, strict=True):
            ax_t.barh(i, period, left=t, color=COLOURS[lab], height=0.6, linewidth=0)
    ax_xy.set_xlabel("east [m]")
    ax_xy.set_ylabel("north [m]")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_title("tracks coloured by the interpreter's label")
    ax_t.set_yticks(range(len(targets)), names)
    ax_t.invert_yaxis()
    ax_t.set_xlabel("time [s]")
    ax_t.set_title("label per target (radar scan 2.4 s)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in COLOURS.values()]
    ax_t.legend(handles, [s.name for s in COLOURS], ncol=6, loc="lower center", bbox_to_anchor=(0.5, -0.3))
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "scenario2_labels.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(plot_scenario2(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures/colregs")))
