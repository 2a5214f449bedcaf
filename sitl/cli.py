"""``companion sitl``: run the bundled SITL boat that speaks MAVLink like ArduPilot Rover."""

from __future__ import annotations

import dataclasses
import importlib
import signal
import sys

from companion.config import ConfigError


def add_arguments(parser) -> None:
    parser.add_argument("--config", default=None, help="SITL config YAML (default config/sitl.yaml)")
    parser.add_argument("--speedup", type=float, default=1.0, help="simulated time / wall time (default 1)")
    parser.add_argument("--home", default=None, help="home as LAT,LON in degrees (default from the config)")
    parser.add_argument("--characterize", action="store_true",
                        help="print the boat's characterisation (top speed, turn rates, (U, r) table) and exit")
    parser.add_argument("--out", default=None, help="with --characterize: folder for the table and figures")
    parser.add_argument("--scenario", default=None,
                        help="scenario YAML: own-ship start from it, its traffic with AIS as AIS_VESSEL "
                             "(sitl/scenario_traffic.py)")
    parser.add_argument("--ais-udp", default=None, metavar="HOST:PORT", help="with --scenario: also NMEA AIS here")
    parser.add_argument("--radar-udp", default=None, metavar="HOST:PORT", help="with --scenario: radar plots here")


def _parse_home(text: str) -> tuple[float, float]:
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise ConfigError(f"--home: expected LAT,LON in degrees, got {text!r}") from exc
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise ConfigError(f"--home: {lat},{lon} is not a valid position")
    return lat, lon


def main(args) -> int:
    if args.characterize:
        try:
            characterize = importlib.import_module("sitl.characterize")
        except ModuleNotFoundError as exc:
            if exc.name == "sitl.characterize":
                print("companion sitl: --characterize needs sitl/characterize.py (the boat-physics part), "
                      "which is not in this build", file=sys.stderr)
                return 2
            raise
        return int(characterize.main([], out=args.out, config=args.config) or 0)

    from sitl.config import load_sitl_config
    from sitl.mavlink_endpoints import EndpointError
    from sitl.simulator import Simulator

    if args.speedup <= 0:
        raise ConfigError(f"--speedup must be > 0, got {args.speedup}")
    config = load_sitl_config(args.config)
    if args.home:
        lat, lon = _parse_home(args.home)
        config = dataclasses.replace(config, home=dataclasses.replace(config.home, lat_deg=lat, lon_deg=lon))
    try:
        if args.scenario:
            from companion.scenario.format import load_scenario
            from sitl.scenario_traffic import simulator_for_scenario

            sim, _traffic = simulator_for_scenario(config, load_scenario(args.scenario), ais_udp=args.ais_udp,
                                                   radar_udp=args.radar_udp)
            print(f"scenario {args.scenario}: {len(_traffic.scenario.traffic)} traffic vessels")
        else:
            sim = Simulator(config)
    except EndpointError as exc:
        print(f"companion sitl: {exc}", file=sys.stderr)
        return 1
    ports, ep = sim.ports, config.endpoints
    print(f"SITL boat (ArduPilot Rover, sysid {config.sysid}) at {config.home.lat_deg:.6f}, "
          f"{config.home.lon_deg:.6f}, speed-up x{args.speedup:g}")
    if "gcs" in ports:
        print(f"  ground station: mavproxy.py --master tcp:{ep.bind_host}:{ports['gcs']}")
    if "companion" in ports:
        print(f"  companion:      companion run --connect tcp:{ep.bind_host}:{ports['companion']}")
    if ep.udp_out_port:
        print(f"  QGroundControl: UDP {ep.udp_out_host}:{ep.udp_out_port} (autoconnect)")
    print("Ctrl-C to stop.", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: sim.request_stop())  # systemd / kill: stop cleanly
    try:
        sim.run_realtime(args.speedup)
    except KeyboardInterrupt:
        pass
    finally:
        sim.stop()
    return 0
