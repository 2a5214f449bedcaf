"""The typed ``link`` section of ``config/companion.yaml`` (loaded via companion.config)."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as _mavlink

from companion.config import CONFIG_DIR, load, param

_MESSAGE_NAMES = [n[len("MAVLINK_MSG_ID_"):] for n in dir(_mavlink) if n.startswith("MAVLINK_MSG_ID_")]

DEFAULT_CONFIG = CONFIG_DIR / "companion.yaml"

_NET_SCHEMES = ("tcp", "tcpin", "udp", "udpin", "udpout", "udpbcast")


def connect_url_problem(url: str) -> str | None:
    """Why ``url`` is not a usable pymavlink connection string (None if it is): ``SCHEME:HOST:PORT`` with a
    network scheme and a port in 1..65535, or a serial device path (``/dev/...``, ``COMn``)."""
    if not isinstance(url, str) or not url.strip():
        return "empty connection URL"
    if url.startswith("/dev/") or url.upper().startswith("COM") and url[3:].isdigit():
        return None
    scheme, sep, rest = url.partition(":")
    if not sep or scheme not in _NET_SCHEMES:
        return (f"{url!r}: expected {'/'.join(_NET_SCHEMES)}:HOST:PORT or a serial device (/dev/..., COMn)")
    host, sep, port = rest.rpartition(":")
    if not sep or not host:
        return f"{url!r}: expected {scheme}:HOST:PORT (host and port both given)"
    if not port.isdigit():
        return f"{url!r}: port {port!r} is not a number"
    if not 1 <= int(port) <= 65535:
        return f"{url!r}: port {port} is outside 1..65535"
    return None


@dataclass(frozen=True)
class LinkConfig:
    """How the companion talks to the autopilot and when it may command it."""

    connect: str = param("tcp:127.0.0.1:5762", doc="pymavlink URL: udpin:, udpout:, tcp:, or a serial device")
    baud: int = param(921600, min=1200, max=12_000_000, doc="serial baud rate")
    vehicle_sysid: int = param(1, min=1, max=255, doc="the autopilot's sysid; also the companion's own")
    autopilot_compid: int = param(1, min=1, max=255, doc="the autopilot's component id")
    companion_compid: int = param(191, min=1, max=255, doc="MAV_COMP_ID_ONBOARD_COMPUTER")
    gcs_sysid: int | None = param(None, min=1, max=255,
                                  doc="sysid for RC overrides; None = read SYSID_MYGCS/MAV_GCS_SYSID")
    engage_mode: str = param("MANUAL", choices=("MANUAL", "GUIDED"), doc="Rover mode the companion commands in")
    output: str = param("direct", choices=("direct", "guided"), doc="output path")
    direct_message: str = param("rc_override", choices=("rc_override", "manual_control"),
                                doc="message of the direct path")
    idle_output: str = param("release", choices=("release", "neutral"),
                             doc="direct path while not engaged: release the channels (boats with an RC receiver) "
                                 "or hold them neutral (receiver-less boats: keeps MANUAL selectable)")
    engage_confirm_s: float = param(2.0, min=0.0, max=30.0,
                                    doc="the operator's selection (and the other mode / disarm before it) must hold "
                                        "this long: one forged HEARTBEAT cannot engage")
    flap_window_s: float = param(30.0, min=1.0, max=600.0, doc="window for counting short-lived selection changes")
    flap_max_changes: int = param(6, min=2, max=100,
                                  doc="more selection changes within the window, each after a state held less than "
                                      "engage_confirm_s, latch the companion off until the operator disarms")
    engage_requires_gcs_command: bool = param(False, doc="also require a mode/arm command seen from the GCS sysid "
                                                         "(only if the link carries the GCS's traffic, e.g. a "
                                                         "router; ArduPilot does not forward it to the companion)")
    controller_rate_hz: float = param(10.0, min=1.0, max=50.0, doc="command rate")
    heartbeat_rate_hz: float = param(1.0, min=0.2, max=10.0)
    link_timeout_s: float = param(3.0, min=0.5, max=60.0, doc="no autopilot HEARTBEAT for this long = link lost")
    reconnect_delay_s: float = param(1.0, min=0.1, max=30.0)
    stale_position_s: float = param(1.0, min=0.1, max=10.0, doc="DESIGN.md: no position for > 1 s = stale")
    stale_attitude_s: float = param(0.5, min=0.05, max=10.0)
    stale_heartbeat_s: float = param(3.0, min=0.5, max=30.0)
    max_sog_mps: float | None = param(None, min=1.0, max=100.0,
                                      doc="SOG above this is rejected as implausible; None = from the vessel model")
    max_yaw_rate_rps: float | None = param(None, min=0.05, max=20.0,
                                           doc="|r| above this is rejected as implausible; None = from the vessel model")
    vessel_file: str = param("vessels/sitl_boat.yaml",
                             doc="vessel model whose valid domain gives the plausibility bounds (relative to config/)")
    sog_margin_factor: float = param(1.5, min=1.0, max=10.0, doc="max SOG = factor x the model's u_max + margin")
    sog_margin_mps: float = param(3.0, min=0.0, max=50.0, doc="... + this (ocean current, GNSS noise)")
    yaw_rate_margin_factor: float = param(3.0, min=1.0, max=20.0,
                                          doc="max |r| = factor x the model's steady-state r_max + margin (transients)")
    yaw_rate_margin_rps: float = param(0.3, min=0.0, max=10.0)
    position_jump_margin_m: float = param(20.0, min=1.0, max=10_000.0,
                                          doc="a position further than max SOG x dt + this from the last one is a jump")
    max_heading_course_deg: float = param(60.0, min=10.0, max=180.0,
                                          doc="compass check: heading and course over ground at speed disagree by "
                                              "more than this (sideslip and current crab stay well below)")
    heading_check_min_sog_mps: float = param(4.0, min=0.5, max=30.0, doc="compass check only above this SOG")
    heading_course_persist_s: float = param(0.5, min=0.0, max=30.0,
                                            doc="the disagreement must last this long: then the state is unusable")
    implausible_window_s: float = param(5.0, min=0.5, max=120.0,
                                        doc="window for counting rejected implausible samples")
    max_implausible_samples: int = param(2, min=0, max=100,
                                         doc="more implausible samples of one kind in the window make the state "
                                             "unusable (one is dropped and the last good one used until stale)")
    max_distance_from_mission_m: float = param(60_000.0, min=100.0, max=1e7,
                                               doc="a boat further than this from home and every waypoint is "
                                                   "implausibly placed: no command")
    max_mission_radius_m: float = param(50_000.0, min=100.0, max=1e7,
                                        doc="waypoints further from home are rejected")
    max_mission_speed_mps: float = param(25.0, min=0.5, max=100.0, doc="DO_CHANGE_SPEED above this is rejected")
    default_acceptance_radius_m: float = param(10.0, min=0.5, max=1000.0)
    mission_poll_period_s: float = param(15.0, min=1.0, max=3600.0, doc="periodic mission re-download and hash")
    mission_verify_period_s: float = param(2.0, min=0.5, max=60.0,
                                           doc="re-download and hash period while armed in the engage mode: "
                                               "bounds how late a same-size replacement is seen")
    mission_request_window: int = param(16, min=1, max=64, doc="mission item requests outstanding at once")
    mission_request_timeout_s: float = param(1.5, min=0.1, max=10.0, doc="mission protocol per-request timeout")
    mission_retries: int = param(5, min=0, max=50)
    param_timeout_s: float = param(0.5, min=0.1, max=10.0)
    param_retries: int = param(3, min=0, max=50)
    log_repeat_period_s: float = param(60.0, min=1.0, max=3600.0,
                                       doc="an autopilot STATUSTEXT repeated within this is logged once, with a count")
    signing_key_file: str | None = param(None, doc="MAVLink 2 signing key (64 hex digits, mode 0600); None = "
                                                    "signing off. On: everything sent is signed, unsigned "
                                                    "messages except RADIO_STATUS/RADIO are ignored")
    signing_link_id: int = param(1, min=0, max=255, doc="link id in the signatures the companion sends")
    params_whitelist_file: str = param("params.yaml", doc="the tunables a ground station may set on component "
                                                          "191 (companion.link.params), relative to config/")
    params_overlay_file: str | None = param("tuned-params.yaml",
                                            doc="where set values persist (YAML, loaded at start), relative to "
                                                "$STATE_DIRECTORY or the working directory; null = not persisted")
    stream_rates_hz: dict[str, float] = param(
        {"ATTITUDE": 20.0, "GLOBAL_POSITION_INT": 10.0, "LOCAL_POSITION_NED": 10.0, "GPS_RAW_INT": 5.0,
         "VFR_HUD": 5.0, "SERVO_OUTPUT_RAW": 10.0, "RC_CHANNELS": 5.0, "NAV_CONTROLLER_OUTPUT": 2.0,
         "SYS_STATUS": 2.0, "MISSION_CURRENT": 1.0, "EKF_STATUS_REPORT": 1.0, "BATTERY_STATUS": 1.0,
         "HOME_POSITION": 1.0, "SYSTEM_TIME": 1.0},
        doc="SET_MESSAGE_INTERVAL requests on every (re)connect (reference sec. 2.2)")

    def vessel_path(self) -> Path:
        p = Path(self.vessel_file)
        return p if p.is_absolute() else CONFIG_DIR / p

    def __post_init__(self):
        problem = connect_url_problem(self.connect)
        if problem:
            raise ValueError(f"connect: {problem}")
        for name, rate in self.stream_rates_hz.items():
            if not hasattr(_mavlink, f"MAVLINK_MSG_ID_{name}"):
                hint = difflib.get_close_matches(str(name), _MESSAGE_NAMES, n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise ValueError(f"stream_rates_hz.{name}: not a MAVLink message name{extra}")
            if not 0.0 < rate <= 100.0:
                raise ValueError(f"stream_rates_hz.{name}: {rate} Hz is outside (0, 100]")
        if self.output == "guided" and self.engage_mode != "GUIDED":
            raise ValueError("output 'guided' needs engage_mode GUIDED")
        if self.output == "direct" and self.engage_mode != "MANUAL":
            raise ValueError("output 'direct' needs engage_mode MANUAL (RC override is pass-through only there)")


@dataclass(frozen=True)
class FollowerConfig:
    """The placeholder waypoint follower (until the control/planning layers land)."""

    cruise_speed_mps: float = param(5.0, min=0.1, max=30.0, doc="speed when the mission sets none")
    lookahead_m: float = param(40.0, min=1.0, max=1000.0, doc="LOS lookahead distance")
    speed_gain_per_mps: float = param(0.08, min=0.0, max=10.0, doc="throttle per m/s of speed error")
    throttle_per_mps: float = param(0.055, min=0.0, max=1.0, doc="feed-forward throttle per m/s")
    course_gain_per_rad: float = param(1.2, min=0.0, max=20.0, doc="rudder per rad of course error")


def load_link_config(path=DEFAULT_CONFIG) -> LinkConfig:
    return load(path, LinkConfig, section="link")


def load_follower_config(path=DEFAULT_CONFIG) -> FollowerConfig:
    return load(path, FollowerConfig, section="follower")
