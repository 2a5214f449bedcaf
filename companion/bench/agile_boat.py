"""A boat the companion has never seen: identify it over MAVLink, then sail a square with each model.

    python -m companion.bench.agile_boat --out out/agile [--speedup 3] [--side 400] [--runs 3]

Long (about 40 minutes wall at speed-up 3), so not in ``companion bench``; its figures are in
docs/boat.md. Every part is a real process over real TCP, as on a boat:

1. ``companion sitl`` with the hull of config/sitl_boats/agile.yaml (turn rates ten times the bundled
   boat's), ``companion identify --mavlink`` on it (quick grid, the autopilot's clock), this script as the
   operator's ground station (uploads one waypoint, arms, selects MANUAL);
2. for the default vessel model and for the fitted one: a fresh SITL, ``companion run --vessel MODEL``,
   the ground station uploads a square mission, arms and selects MANUAL, and the boat's track (the
   autopilot's GLOBAL_POSITION_INT at the ground station) gives each waypoint's closest approach.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from companion.config import CONFIG_DIR
from companion.demo import GroundStation
from companion.link.settings import load_link_config
from sitl.mavlink_endpoints import free_local_port, stop_process

AGILE = "sitl_boats/agile.yaml"


def _user_config(out: Path, name: str, gcs: int, comp: int, extra: str = "") -> Path:
    f = out / f"{name}.yaml"
    f.write_text(f"sitl:\n  boat_config_file: {AGILE}\n  endpoints: {{gcs_tcp_port: {gcs}, companion_tcp_port: "
                 f"{comp}, udp_out_port: 0}}\n  params: {{RC_OVERRIDE_TIME: 1.0, FS_TIMEOUT: 5.0}}\n{extra}")
    return f


def _ground_station(port: int, timeout_s: float = 60.0) -> GroundStation:
    """The operator's ground station, once the SITL listens."""
    end = time.monotonic() + timeout_s
    while True:
        try:
            return GroundStation(port)
        except ConnectionRefusedError:
            if time.monotonic() > end:
                raise
            time.sleep(0.5)


def _start(cmd: list[str], env: dict, log: Path) -> subprocess.Popen:
    return subprocess.Popen(cmd, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


def _items(lat0: float, lon0: float, points_ne, speed_mps: float | None) -> list[tuple]:
    import pymap3d

    items = [(0, 16, 0.0, 0.0, 0.0, 0.0, int(round(lat0 * 1e7)), int(round(lon0 * 1e7)), 0.0)]
    if speed_mps:
        items.append((2, 178, 1.0, speed_mps, -1.0, 0.0, 0, 0, 0.0))
    for n, e in points_ne:
        lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, lat0, lon0, 0.0)
        items.append((3, 16, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0))
    return items


def _operator(gcs: GroundStation, points_ne, speed_mps: float | None, ready_text: str
              ) -> tuple[tuple[float, float], float | None]:
    """Upload the mission (points around the boat's position), wait for the companion to have it, arm,
    MANUAL; re-select the mode when the companion asks for it (it saw the selection before it was ready).
    Returns home (lat, lon) and the autopilot time of the engagement (None: not seen within 120 s)."""
    clock = time.monotonic
    hb = gcs.wait(clock, lambda m: m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1, 60.0,
                  "the autopilot's position")
    home = (hb.lat / 1e7, hb.lon / 1e7)
    gcs.upload_mission(clock, _items(*home, points_ne, speed_mps))
    gcs.wait(clock, lambda m: m.get_type() == "STATUSTEXT" and ready_text in m.text, 900.0,
             "the companion to download the mission")
    gcs.arm()
    gcs.wait(clock, lambda m: m.get_type() == "COMMAND_ACK" and m.command == 400, 10.0, "the arming ack")
    gcs.set_mode("MANUAL")
    t_boot, end, reselects = 0.0, time.monotonic() + 120.0, 0
    while time.monotonic() < end:
        for m in gcs.pump(0.0):
            if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1:
                t_boot = m.time_boot_ms / 1000.0
            elif m.get_type() == "STATUSTEXT" and m.get_srcComponent() == 191:
                if "engaged" in m.text and "disengaged" not in m.text:
                    return home, t_boot
                if "re-select" in m.text and reselects < 3:
                    reselects += 1
                    print(f"operator: the companion asks to re-select the mode ({m.text!r}): HOLD, then MANUAL",
                          flush=True)
                    gcs.set_mode("HOLD")
                    t_hold = time.monotonic()
                    while time.monotonic() - t_hold < 3.0:
                        gcs.pump(0.0)
                        time.sleep(0.05)
                    gcs.set_mode("MANUAL")
        time.sleep(0.02)
    return home, None


def identify(out: Path, speedup: float, env0: dict, resume: Path | None = None) -> Path:
    gcs_port, comp_port = free_local_port(), free_local_port()
    user = _user_config(out, "identify-sitl", gcs_port, comp_port)
    env = dict(env0, COMPANION_CONFIG=str(user))
    sim = _start([sys.executable, "-m", "companion.cli", "sitl", "--speedup", str(speedup)], env,
                 out / "identify-sitl.log")
    model = out / "agile_model.yaml"
    ident = None
    # the link's fixed 3 rad/s plausibility bound would reject this hull's telemetry (issue 16: bounds from
    # the vessel model are the link's part); raised for the trial
    # the actuator rate limits are vessel data the operator enters (not identified): the hull's servo rate over
    # its full deflection and 1 / its throttle lag, as `identify --sitl` takes them from the SITL config; without
    # them the vessel file says 1.0 /s rudder (the hull's servo does 0.67 /s) and the BC-MPC, planning turns the
    # rudder cannot make, missed the second corner by 40-45 m in lock-step
    from sitl.boat import load_boat_config

    act = load_boat_config(CONFIG_DIR / AGILE).actuators
    rates = ["--rudder-rate", f"{act.max_rudder_rate_dps / act.max_rudder_deg:.4f}",
             "--throttle-rate", f"{1.0 / act.throttle_time_constant_s:.4f}"]
    companion_cfg = out / "identify-companion.yaml"
    companion_cfg.write_text("link:\n  max_yaw_rate_rps: 8.0\n")
    try:
        time.sleep(3.0)
        ident = _start([sys.executable, "-m", "companion.cli", "identify", "--mavlink", f"tcp:127.0.0.1:{comp_port}",
                        "--grid", "quick", "--i-am-on-open-water", "--out", str(model), "--save-log",
                        str(out / "identify.npz"), "--engage-timeout", "600", *rates]
                       + (["--resume", str(resume)] if resume else []),
                       dict(env0, COMPANION_CONFIG=str(companion_cfg)), out / "identify.log")
        gcs = _ground_station(gcs_port)
        gcs.wait(time.monotonic, lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1, 300.0, "autopilot")
        _operator(gcs, [(200.0, 0.0)], None, "CMP: mission")
        t0 = time.monotonic()
        while ident.poll() is None:
            gcs.pump(0.0)
            time.sleep(0.05)
        print(f"identify over MAVLink: exit {ident.returncode} after {time.monotonic() - t0:.0f} s wall", flush=True)
        gcs.close()
    finally:
        if ident is not None:
            stop_process(ident)
        stop_process(sim)
    return model


def sail(out: Path, name: str, vessel: Path, speedup: float, side_m: float, speed_mps: float, env0: dict,
         max_sim_s: float, accept_m: float, lookahead_m: float = 100.0) -> dict:
    """Sail the square with ``vessel``; a corner counts as reached within ``accept_m`` (the acceptance radius
    ``companion run`` gives a waypoint without its own: link.default_acceptance_radius_m)."""
    gcs_port, comp_port = free_local_port(), free_local_port()
    extra = ("link:\n  max_yaw_rate_rps: 8.0\nautonomy:\n  clock: autopilot\n"
             f"  log_path: {out / f'{name}-autonomy.jsonl'}\nbcmpc:\n  lookahead_m: {lookahead_m}\n")
    user = _user_config(out, f"sail-{name}", gcs_port, comp_port, extra)
    env = dict(env0, COMPANION_CONFIG=str(user))
    sim = _start([sys.executable, "-m", "companion.cli", "sitl", "--speedup", str(speedup)], env, out / f"{name}-sitl.log")
    run = None
    square = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    track: list[tuple[float, float, float]] = []
    texts: list[str] = []
    # the companion completes the mission as the boat enters the last waypoint's acceptance radius; stopping the
    # record then measured that radius (9.1-10.3 m in every run), not the closest approach of the boat, which
    # sails on (zero throttle) for ``coast_s`` of autopilot time
    t_done, coast_s = None, 5.0
    try:
        time.sleep(3.0)
        run = _start([sys.executable, "-m", "companion.cli", "-v", "run", "--connect", f"tcp:127.0.0.1:{comp_port}",
                      "--vessel", str(vessel)], env, out / f"{name}-run.log")
        gcs = _ground_station(gcs_port)
        gcs.wait(time.monotonic, lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1, 300.0, "autopilot")
        (lat0, lon0), t_engaged = _operator(gcs, square, speed_mps, "CMP: ready")  # armed before the cue: no
        import pymap3d

        while True:
            for m in gcs.pump(0.0):
                if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1:
                    n, e, _ = pymap3d.geodetic2ned(m.lat / 1e7, m.lon / 1e7, 0.0, lat0, lon0, 0.0)
                    track.append((m.time_boot_ms / 1000.0, float(n), float(e)))
                elif m.get_type() == "STATUSTEXT" and m.get_srcComponent() == 191:
                    texts.append(m.text)
                    if "engaged" in m.text and "disengaged" not in m.text and t_engaged is None:
                        t_engaged = track[-1][0] if track else 0.0
            if run.poll() is not None or any("disengaged" in t for t in texts):
                break
            if t_engaged is not None and track and track[-1][0] - t_engaged > max_sim_s:
                break
            if t_done is None and t_engaged is not None and track and (
                    _all_reached(track, square, accept_m) or any("mission complete" in t for t in texts)):
                t_done = track[-1][0]
            if t_done is not None and track[-1][0] - t_done > coast_s:
                break  # the boat's track a little past the completion: the last waypoint's closest approach
            time.sleep(0.02)
        gcs.close()
    finally:
        if run is not None:
            stop_process(run)
        stop_process(sim)
    closest = closest_in_order(track, square)
    order_ok = all(c <= accept_m for c in closest)
    res = {"vessel": str(vessel), "closest_m": [round(c, 1) for c in closest], "acceptance_radius_m": accept_m,
           "all_reached_in_order": order_ok, "lookahead_m": lookahead_m,
           "simulated_s": round(track[-1][0] - track[0][0], 1) if track else 0.0,
           "disengaged": [t for t in texts if "disengaged" in t],
           "companion_texts": texts[-12:],
           "track": _thin(track)}
    res.update(track_metrics(res, side_m))
    print(f"{name}: closest approach per waypoint, in order {res['closest_m']} m; all within {accept_m:g} m: "
          f"{order_ok}; {res['simulated_s']} s simulated; off the legs max {res['path_deviation_max_m']} m, "
          f"RMS {res['path_deviation_rms_m']} m; course changing > 5 deg/s for {res['course_unsteady_s']} s"
          f"{'; ' + res['disengaged'][0] if res['disengaged'] else ''}", flush=True)
    return res


def closest_in_order(track, waypoints) -> list[float]:
    """Each waypoint's closest approach, in order: waypoint k's is looked for from the instant of the
    closest approach to waypoint k-1 on (inf when the track ends first)."""
    out, start = [], 0
    for wn, we in waypoints:
        d = [math.hypot(n - wn, e - we) for _, n, e in track[start:]]
        if not d:
            out.append(math.inf)
            continue
        i = min(range(len(d)), key=d.__getitem__)
        out.append(d[i])
        start += i
    return out


def path_deviation(track, polyline) -> tuple[float, float]:
    """(max, RMS) over the track of the distance to the mission's polyline (its legs as segments), m."""
    a = np.asarray(polyline[:-1], dtype=float)
    d = np.asarray(polyline[1:], dtype=float) - a
    q = np.asarray([(n, e) for _, n, e in track], dtype=float)
    if q.size == 0:
        return math.inf, math.inf
    u = np.clip(np.einsum("qsj,sj->qs", q[:, None, :] - a[None], d) / np.einsum("sj,sj->s", d, d), 0.0, 1.0)
    dist = np.hypot(*np.moveaxis(q[:, None, :] - (a[None] + u[..., None] * d[None]), -1, 0)).min(axis=1)
    return float(dist.max()), float(np.sqrt(np.mean(dist**2)))


def unsteady_s(track, rate_dps: float = 5.0) -> float:
    """Seconds of the track whose course over ground changes faster than ``rate_dps`` (a heading that
    oscillates: the bundled boat's model on the agile hull), from the track at about 1 s."""
    t = np.asarray([p[0] for p in track], dtype=float)
    if t.size < 3:
        return 0.0
    ne = np.asarray([(n, e) for _, n, e in track], dtype=float)
    course = np.unwrap(np.arctan2(np.diff(ne[:, 1]), np.diff(ne[:, 0])))
    rate = np.degrees(np.abs(np.diff(course))) / np.maximum(np.diff(t[1:]), 1e-6)
    return float(np.sum(np.diff(t[1:])[rate > rate_dps]))


def track_metrics(res: dict, side_m: float) -> dict:
    """The path-following numbers of one sailing run from its (thinned) track."""
    square = [(0.0, 0.0), (side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    dev_max, dev_rms = path_deviation(res["track"], square)
    return {"path_deviation_max_m": round(dev_max, 1), "path_deviation_rms_m": round(dev_rms, 1),
            "course_unsteady_s": round(unsteady_s(res["track"]), 1)}


def _thin(track, every_s: float = 1.0) -> list[tuple[float, float, float]]:
    """The track at about one sample per ``every_s`` (for the figure)."""
    out, t_next = [], -math.inf
    for t, n, e in track:
        if t >= t_next:
            out.append((round(t, 1), round(n, 1), round(e, 1)))
            t_next = t + every_s
    return out


def _all_reached(track, square, radius_m: float) -> bool:
    k = 0
    for _, n, e in track:
        if k < len(square) and math.hypot(n - square[k][0], e - square[k][1]) < radius_m:
            k += 1
    return k == len(square)


def figure(results: dict, path: Path, side_m: float) -> None:
    """The tracks of every sailing run, default model and fitted model side by side, with the square and the
    acceptance circles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    square = [(0.0, 0.0), (side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    titles = {"default": "default model (the bundled boat's)", "fitted": "model fitted over MAVLink"}
    titles.update(results.get("figure_titles", {}))
    names = [n for n in titles if any(k.startswith(n + "-") for k in results)]
    fig, axes = plt.subplots(1, len(names), figsize=(6 * len(names), 6), sharex=True, sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        title = titles[name]
        ax.plot([e for _, e in square], [n for n, _ in square], "k--", lw=0.8, label="mission")
        runs = sorted(k for k in results if k.startswith(name + "-"))
        for k in runs:
            r = results[k]
            ax.plot([e for _, _, e in r["track"]], [n for _, n, _ in r["track"]], lw=1.2,
                    label=f"run {k.split('-')[-1]}: " + " / ".join(f"{c:.0f}" for c in r["closest_m"]) + " m"
                    + (" (all within)" if r["all_reached_in_order"] else "")
                    + (f"; off the legs <= {r['path_deviation_max_m']:.0f} m" if "path_deviation_max_m" in r else ""))
        for n, e in square[1:]:
            radius = results[runs[0]]["acceptance_radius_m"] if runs else 10.0
            ax.add_patch(plt.Circle((e, n), radius, fill=False, color="r", lw=0.8))
        ax.set_title(title)
        ax.set_xlabel("east (m)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="center")
    axes[0][0].set_ylabel("north (m)")
    fig.suptitle("agile hull (10x turn rates), 400 m square at 5 m/s, companion run over real processes; "
                 "closest approach per waypoint in order, circles = acceptance radius", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/agile"))
    p.add_argument("--speedup", type=float, default=3.0)
    p.add_argument("--side", type=float, default=400.0, help="square side, m")
    p.add_argument("--speed", type=float, default=5.0, help="mission speed, m/s")
    p.add_argument("--max-sim", type=float, default=900.0, help="simulated seconds per sailing run")
    p.add_argument("--model", type=Path, default=None, help="skip the identification, sail with this model")
    p.add_argument("--resume", type=Path, default=None, help="resume the identification from this log")
    p.add_argument("--runs", type=int, default=3, help="sailing runs per vessel model")
    p.add_argument("--lookahead", type=float, default=100.0, help="BC-MPC LOS lookahead for the sailing runs, m")
    p.add_argument("--models", default="default,fitted", help="which models to sail (default,fitted)")
    p.add_argument("--figure-from", type=Path, default=None, help="only draw the figure of this results.json")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.figure_from is not None:  # also adds the path-following numbers to runs recorded without them
        results = json.loads(args.figure_from.read_text())
        for v in results.values():
            if isinstance(v, dict) and "track" in v and "path_deviation_max_m" not in v:
                v.update(track_metrics(v, args.side))
        (args.out / "results.json").write_text(json.dumps(results, indent=2))
        figure(results, args.out / "agile_square.png", args.side)
        return 0
    env0 = {k: v for k, v in os.environ.items() if k != "COMPANION_CONFIG"}
    wall0 = time.monotonic()
    model = args.model or identify(args.out, args.speedup, env0, args.resume)
    results = {"identify_wall_s": round(time.monotonic() - wall0, 1), "model": str(model)}
    accept_m = load_link_config().default_acceptance_radius_m
    vessels = {"default": CONFIG_DIR / "vessels" / "sitl_boat.yaml", "fitted": model}
    for k in range(1, args.runs + 1):  # interleaved, so a change of the machine's load hits both models
        for name in args.models.split(","):
            results[f"{name}-{k}"] = sail(args.out, f"{name}-{k}", vessels[name], args.speedup, args.side,
                                          args.speed, env0, args.max_sim, accept_m, args.lookahead)
            (args.out / "results.json").write_text(json.dumps(results, indent=2))
    (args.out / "results.json").write_text(json.dumps(results, indent=2))
    figure(results, args.out / "agile_square.png", args.side)
    print(json.dumps({k: v for k, v in results.items() if k in ("identify_wall_s",)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
