"""``companion run``: the companion process against an autopilot (the bundled SITL or a real boat).

Connects, waits for the autopilot, reads its parameters (GCS sysid, RC
calibration, failsafes), downloads the mission and, while the supervisor
allows it, drives the boat through the configured output path. Until the
control and planning layers land, the command source is a placeholder LOS
waypoint follower. systemd-friendly: SIGTERM shuts down cleanly, releasing
the channels; READY/WATCHDOG via sdnotify when NOTIFY_SOCKET is set.

Wiring real layers (the public API)::

    app = CompanionApp(link_cfg, command_source=my_controller)   # (VesselState, Mission) -> command
    app.scheduler.add("shortterm", 5.0, planner_step, slow=True, on_result=store)   # off the loop thread
    app.session.mission_listeners.append(on_new_mission)
    app.run()
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

from companion.config import SYSTEM_CONFIG_DIR, USER_CONFIG_ENV, ConfigError, activate, find_user_config
from companion.link.actuators import GuidedSetpoint
from companion.link.follower import FollowerOutput, WaypointFollower
from companion.link.session import CommandSource, LinkSession, TickResult
from companion.link.settings import (
    FollowerConfig,
    LinkConfig,
    connect_url_problem,
    load_follower_config,
    load_link_config,
)
from companion.link.tlog import Rotation, TlogWriter
from companion.loop import Scheduler
from companion.state import Mission, VesselState

log = logging.getLogger(__name__)

LINK_RATE_HZ = 50.0
LAYER_NONE, LAYER_PLACEHOLDER = 0.0, 1.0


class PlaceholderGuidance:
    """Command source until the real layers land: the LOS follower through the session's output path."""

    layer = LAYER_PLACEHOLDER

    def __init__(self, cfg: FollowerConfig, output: str):
        self.follower = WaypointFollower(cfg)
        self.output = output
        self.last: FollowerOutput | None = None
        self._mission: Mission | None = None

    def on_engage(self, state: VesselState) -> None:
        """Continue from where the boat is: the current leg restarts at its position."""
        if self._mission is not None:
            self.follower.restart_leg(state)

    def __call__(self, state: VesselState, mission: Mission):
        if mission is not self._mission:
            self._mission = mission
            self.follower.reset(mission, state)
        out = self.follower.update(state)
        self.last = out
        if self.output == "guided":
            return GuidedSetpoint(out.speed_d_mps, yaw_rate_rps=out.yaw_rate_d_rps)
        return out.command

    def report(self) -> dict[str, float]:
        if self.last is None:
            return {}
        return {"U_d": self.last.speed_d_mps, "chi_d": math.degrees(self.last.course_d_rad),
                "wp": float(self.last.active_index)}


class CompanionApp:
    """The scheduled companion: link task (50 Hz), controller (configured rate), housekeeping (1 Hz)."""

    def __init__(self, cfg: LinkConfig, command_source: CommandSource, *, tlog_path: str | Path | None = None,
                 clock: Callable[[], float] = time.monotonic, notifier=None, tlog_rotation: Rotation | None = None):
        self.cfg = cfg
        self.clock = clock
        self.tlog = TlogWriter(tlog_path, rotation=tlog_rotation or Rotation()) if tlog_path else None
        self.session = LinkSession(cfg, clock, self.tlog)
        self.source = command_source
        self.notifier = notifier
        self.scheduler = Scheduler(clock=clock, on_error=self._task_failed)
        self.scheduler.add("link", 1.0 / LINK_RATE_HZ, lambda now: self.session.poll())
        self.scheduler.add("controller", 1.0 / cfg.controller_rate_hz, self._controller, offset_s=0.005)
        self.scheduler.add("housekeeping", 1.0, self._housekeeping, offset_s=0.01)
        self.last_tick: TickResult | None = None
        self._ready_sent = False

    def _controller(self, now: float) -> TickResult:
        self.session.poll()  # freshest state for the command
        was_engaged = self.session.supervisor.engaged
        tick = self.session.control_tick(self.source)
        if tick.engaged and not was_engaged:
            hook = getattr(self.source, "on_engage", None)
            if hook is not None and self.session.last_sample and self.session.last_sample.state:
                hook(self.session.last_sample.state)
        self.last_tick = tick
        return tick

    def _housekeeping(self, now: float) -> None:
        s = self.session
        if s.link.connected:
            engaged = s.supervisor.engaged
            s.reporter.value("layer", getattr(self.source, "layer", 2.0) if engaged else LAYER_NONE)
            report = getattr(self.source, "report", None)
            if engaged and report is not None:
                for name, value in report().items():
                    s.reporter.value(name, value)
        if self.notifier is not None:
            if not self._ready_sent:  # the loop runs; STATUS says whether the autopilot is there
                self.notifier.notify("READY=1")
                self._ready_sent = True
            self.notifier.notify("WATCHDOG=1")
            status = "engaged" if s.supervisor.engaged else s.supervisor.last_reason
            self.notifier.notify(f"STATUS={status if s.link.connected else 'waiting for the autopilot'}")
        if self.tlog is not None:
            self.tlog.flush()

    def _task_failed(self, name: str, exc: BaseException) -> None:
        self.session.fault = f"task {name} failed: {type(exc).__name__}: {exc}"

    def run(self) -> None:
        self.scheduler.run()

    def stop(self, *_args) -> None:
        self.scheduler.stop()

    def shutdown(self) -> None:
        self.scheduler.shutdown()
        self.session.shutdown()
        if self.tlog is not None:
            self.tlog.close()


def add_arguments(parser) -> None:
    parser.add_argument("--connect", help="autopilot URL (default: link.connect of the config)")
    parser.add_argument("--config", default=None,
                        help="user config: a YAML file or a folder of them, overriding any section of the "
                             f"shipped defaults (default: ${USER_CONFIG_ENV}, else {SYSTEM_CONFIG_DIR}/)")
    parser.add_argument("--vessel", help="vessel model YAML (sets control.vessel_file)")
    parser.add_argument("--tlog", help="record both directions of the link as a .tlog here ('{time}' in the "
                                       "name becomes the UTC start time; rotated per config section logs)")
    parser.add_argument("--output", choices=("direct", "guided"), help="output path (default: from the config)")
    parser.add_argument("--gcs-sysid", type=int, help="send RC overrides as this sysid (default: SYSID_MYGCS)")
    parser.add_argument("--pipeline", choices=("bcmpc", "dw", "follower"),
                        help="command source (default: autonomy.pipeline of the config)")


def activate_config(args) -> None:
    """Make the user config (--config / $COMPANION_CONFIG / /etc/companion/) and --vessel active."""
    extra = {}
    if getattr(args, "vessel", None):
        vessel = Path(args.vessel)
        if not vessel.is_file():
            raise ConfigError(f"--vessel: {vessel}: no such file")
        extra["control"] = {"vessel_file": str(vessel.resolve())}
    activate(find_user_config(args.config), extra=extra, extra_source="--vessel")


def config_from_args(args) -> LinkConfig:
    cfg = load_link_config()
    changes = {}
    if args.connect:
        problem = connect_url_problem(args.connect)
        if problem:
            raise ConfigError(f"--connect {problem}")
        changes["connect"] = args.connect
    if args.output:
        changes["output"] = args.output
        changes["engage_mode"] = "GUIDED" if args.output == "guided" else "MANUAL"
    if args.gcs_sysid is not None:
        changes["gcs_sysid"] = args.gcs_sysid
    return dataclasses.replace(cfg, **changes) if changes else cfg


def _notifier():
    if not os.environ.get("NOTIFY_SOCKET"):
        return None
    import sdnotify

    notifier = sdnotify.SystemdNotifier()
    if notifier.socket is not None:  # a notify socket nobody reads must never block the controller
        notifier.socket.setblocking(False)
    return notifier


def main(args) -> int:
    from companion.autonomy import AutopilotClock, build_source, load_autonomy_config

    logging.getLogger("companion").setLevel(min(logging.getLogger().getEffectiveLevel(), logging.INFO))
    activate_config(args)
    cfg = config_from_args(args)
    autonomy = load_autonomy_config()  # section autonomy: pipeline bcmpc | dw | follower, clock
    if args.pipeline:
        autonomy = dataclasses.replace(autonomy, pipeline=args.pipeline)
    source = build_source(autonomy, load_follower_config(), cfg.output)
    tlog = args.tlog.replace("{time}", time.strftime("%Y%m%d-%H%M%S", time.gmtime())) if args.tlog else None
    clock = AutopilotClock() if autonomy.clock == "autopilot" else time.monotonic
    from companion.logs import load_logs_config

    app = CompanionApp(cfg, source, tlog_path=tlog, clock=clock, notifier=_notifier(),
                       tlog_rotation=load_logs_config().tlog_rotation())
    if hasattr(source, "attach"):
        source.attach(app)
    signal.signal(signal.SIGTERM, app.stop)
    signal.signal(signal.SIGINT, app.stop)
    log.info("companion: connecting to %s, output %s in %s, pipeline %s, clock %s", cfg.connect, cfg.output,
             cfg.engage_mode, autonomy.pipeline, autonomy.clock)
    try:
        app.scheduler.run(max_sleep_s=0.005 if autonomy.clock == "autopilot" else 0.02)
    finally:
        app.shutdown()
        if hasattr(source, "close"):
            source.close()
        log.info("companion stopped")
    return 0
