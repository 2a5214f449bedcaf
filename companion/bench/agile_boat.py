"""A boat the companion has never seen: identify it over MAVLink, then sail a square with each model.

    python -m companion.bench.agile_boat --out out/agile [--speedup 5] [--side 400]

Long (about half an hour wall at speed-up 5), so not in ``companion bench``; its figures are in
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


def _operator(gcs: GroundStation, points_ne, speed_mps: float | None, ready_text: str) -> tuple[float, float]:
    """Upload the mission (points around the boat's position), wait for the companion to have it, arm,
    MANUAL. Returns home (lat, lon)."""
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
    return home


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
    companion_cfg = out / "identify-companion.yaml"
    companion_cfg.write_text("link:\n  max_yaw_rate_rps: 8.0\n")
    try:
        time.sleep(3.0)
        ident = _start([sys.executable, "-m", "companion.cli", "identify", "--mavlink", f"tcp:127.0.0.1:{comp_port}",
                        "--grid", "quick", "--i-am-on-open-water", "--out", str(model), "--save-log",
                        str(out / "identify.npz"), "--engage-timeout", "600"]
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
         max_sim_s: float, accept_m: float) -> dict:
    """Sail the square with ``vessel``; a corner counts as reached within ``accept_m`` (the acceptance radius
    ``companion run`` gives a waypoint without its own: link.default_acceptance_radius_m)."""
    gcs_port, comp_port = free_local_port(), free_local_port()
    extra = ("link:\n  max_yaw_rate_rps: 8.0\nautonomy:\n  clock: autopilot\n"
             f"  log_path: {out / f'{name}-autonomy.jsonl'}\n")
    user = _user_config(out, f"sail-{name}", gcs_port, comp_port, extra)
    env = dict(env0, COMPANION_CONFIG=str(user))
    sim = _start([sys.executable, "-m", "companion.cli", "sitl", "--speedup", str(speedup)], env, out / f"{name}-sitl.log")
    run = None
    square = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    track: list[tuple[float, float, float]] = []
    texts: list[str] = []
    try:
        time.sleep(3.0)
        run = _start([sys.executable, "-m", "companion.cli", "-v", "run", "--connect", f"tcp:127.0.0.1:{comp_port}",
                      "--vessel", str(vessel)], env, out / f"{name}-run.log")
        gcs = _ground_station(gcs_port)
        gcs.wait(time.monotonic, lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1, 300.0, "autopilot")
        lat0, lon0 = _operator(gcs, square, speed_mps, "CMP: mission")
        import pymap3d

        t_engaged = None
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
            if t_engaged is not None and (_all_reached(track, square, accept_m)
                                          or any("mission complete" in t for t in texts)):
                break
            time.sleep(0.02)
        gcs.close()
    finally:
        if run is not None:
            stop_process(run)
        stop_process(sim)
    closest = [min((math.hypot(n - wn, e - we) for _, n, e in track), default=math.inf) for wn, we in square]
    order_ok = _all_reached(track, square, accept_m)
    res = {"vessel": str(vessel), "closest_m": [round(c, 1) for c in closest], "acceptance_radius_m": accept_m,
           "all_reached_in_order": order_ok,
           "simulated_s": round(track[-1][0] - track[0][0], 1) if track else 0.0,
           "companion_texts": texts[-12:]}
    print(f"{name}: closest approach per waypoint {res['closest_m']} m; all reached in order: {order_ok}", flush=True)
    return res


def _all_reached(track, square, radius_m: float) -> bool:
    k = 0
    for _, n, e in track:
        if k < len(square) and math.hypot(n - square[k][0], e - square[k][1]) < radius_m:
            k += 1
    return k == len(square)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out/agile"))
    p.add_argument("--speedup", type=float, default=3.0)
    p.add_argument("--side", type=float, default=400.0, help="square side, m")
    p.add_argument("--speed", type=float, default=5.0, help="mission speed, m/s")
    p.add_argument("--max-sim", type=float, default=900.0, help="simulated seconds per sailing run")
    p.add_argument("--model", type=Path, default=None, help="skip the identification, sail with this model")
    p.add_argument("--resume", type=Path, default=None, help="resume the identification from this log")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env0 = {k: v for k, v in os.environ.items() if k != "COMPANION_CONFIG"}
    wall0 = time.monotonic()
    model = args.model or identify(args.out, args.speedup, env0, args.resume)
    results = {"identify_wall_s": round(time.monotonic() - wall0, 1), "model": str(model)}
    accept_m = load_link_config().default_acceptance_radius_m
    for name, vessel in (("default", CONFIG_DIR / "vessels" / "sitl_boat.yaml"), ("fitted", model)):
        results[name] = sail(args.out, name, vessel, args.speedup, args.side, args.speed, env0, args.max_sim,
                             accept_m)
    (args.out / "results.json").write_text(json.dumps(results, indent=2))
    print(json.dumps({k: v for k, v in results.items() if k in ("identify_wall_s",)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
