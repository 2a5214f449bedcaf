"""The pymavlink connection to the autopilot.

* URLs: ``udpin:``, ``udpout:``, ``tcp:`` or a serial device (pymavlink ``mavlink_connection``), MAVLink 2
  forced process-wide before the dialect is loaded (reference sec. 6.3).
* Two source identities on the one link: the companion (vehicle sysid, compid 191, HEARTBEAT 1 Hz as
  ONBOARD_CONTROLLER / autopilot INVALID) and the GCS identity (SYSID_MYGCS, compid 191) used only for
  RC overrides, which ArduPilot accepts from the GCS sysid alone (reference sec. 1.1).
* The autopilot is recognised by its HEARTBEAT (vehicle sysid, autopilot compid, autopilot != INVALID).
  Link loss = no such HEARTBEAT for ``link_timeout_s`` or the transport closing; the transport is then
  reopened every ``reconnect_delay_s``. A reboot is seen as SYSTEM_TIME.time_boot_ms going backwards.
* SET_MESSAGE_INTERVAL for the message set of reference sec. 2.2 on every (re)connect.
* Every frame, both directions, goes to the tlog at this boundary (reference sec. 6.5).
* MAVLink 2 signing (``signing_key_file``): one signing state shared by the parser and both identities,
  so everything sent is signed and unsigned input (except RADIO_STATUS/RADIO) is refused and counted
  (``companion.link.signing``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

os.environ["MAVLINK20"] = "1"  # before pymavlink loads its dialect (reference sec. 6.3)

from pymavlink import mavutil  # noqa: E402

from companion.link import signing  # noqa: E402
from companion.link.settings import LinkConfig  # noqa: E402
from companion.link.tlog import TlogWriter  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # pymavlink was imported before us without MAVLINK20
    mavutil.set_dialect("ardupilotmega")

mavlink = mavutil.mavlink
log = logging.getLogger(__name__)

MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_REQUEST_MESSAGE = 512
_BOOT_BACKWARDS_TOLERANCE_MS = 2000


class LinkDown(ConnectionError):
    """The transport closed (TCP EOF/reset, serial gone)."""


@dataclass(frozen=True)
class LinkEvent:
    """``kind``: connected, lost, rebooted, bad_frame; ``detail`` for the log."""

    kind: str
    detail: str = ""


def message_id(name: str) -> int:
    """MAVLink message id of a message name (e.g. 'ATTITUDE' -> 30)."""
    try:
        return getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    except AttributeError:
        raise ValueError(f"unknown MAVLink message {name!r}") from None


class _Wire:
    """File-like object the MAVLink identities write to: the transport plus the tlog."""

    def __init__(self, owner: MavlinkLink):
        self.owner = owner

    def write(self, buf) -> None:
        self.owner._write(buf)


class MavlinkLink:
    """One autopilot link. Call :meth:`poll` often (it returns the autopilot's messages and link events)."""

    def __init__(self, cfg: LinkConfig, clock: Callable[[], float] = time.monotonic,
                 tlog: TlogWriter | None = None):
        self.cfg = cfg
        self.clock = clock
        self.tlog = tlog
        self.conn = None
        self._wire = _Wire(self)
        self.mav = mavlink.MAVLink(self._wire, srcSystem=cfg.vehicle_sysid, srcComponent=cfg.companion_compid)
        self.signing = None
        if cfg.signing_key_file:
            key = signing.load_key(cfg.signing_key_file, "link.signing_key_file")
            self.signing = signing.make_state(key, cfg.signing_link_id)
            self.mav.signing = self.signing
        self.unsigned_rejected = 0
        self._last_unsigned_log = -math.inf
        self.gcs_mav = None
        if cfg.gcs_sysid is not None:
            self.set_gcs_sysid(cfg.gcs_sysid)
        self.connected = False
        self.last_autopilot_heartbeat_s: float | None = None
        self.autopilot_heartbeat = None
        self._last_hb_sent = -math.inf
        self._next_open_s = -math.inf
        self._last_boot_ms: int | None = None
        self.boot_ms = 0
        self.bad_frames = 0
        self.connects = 0
        self.last_gcs_command_s: float | None = None  # a mode/arm command from the GCS sysid seen on this link
        #: called with every message not from the autopilot (e.g. a GCS's parameter requests to us)
        self.on_other: Callable[[object], None] | None = None
        self._last_bad_log = -math.inf

    # -- identities -----------------------------------------------------------------------------------

    def set_gcs_sysid(self, sysid: int) -> None:
        if not 1 <= sysid <= 255:
            raise ValueError(f"GCS sysid {sysid} not in 1..255")
        self.gcs_mav = mavlink.MAVLink(self._wire, srcSystem=sysid, srcComponent=self.cfg.companion_compid)
        if self.signing is not None:
            self.gcs_mav.signing = self.signing

    # -- transport ------------------------------------------------------------------------------------

    @property
    def is_open(self) -> bool:
        return self.conn is not None

    def open(self) -> bool:
        """Open the transport; False (logged) if it cannot be opened yet (e.g. TCP refused)."""
        url = self.cfg.connect
        try:
            conn = mavutil.mavlink_connection(url, baud=self.cfg.baud, source_system=self.cfg.vehicle_sysid,
                                              source_component=self.cfg.companion_compid, robust_parsing=True,
                                              autoreconnect=False, retries=0)
        except (OSError, ConnectionError) as exc:
            log.warning("cannot open %s: %s", url, exc)
            return False
        conn.mav.robust_parsing = True
        if self.signing is not None:
            conn.mav.signing = self.signing
        if isinstance(conn, mavutil.mavtcp):
            conn.handle_eof = self._raise_down("EOF on TCP")  # instead of pymavlink's print-and-retry
            conn.handle_disconnect = self._raise_down("TCP connection reset")
        self.conn = conn
        log.info("opened %s", url)
        return True

    @staticmethod
    def _raise_down(why: str):
        def handler():
            raise LinkDown(why)
        return handler

    def close(self) -> None:
        if self.conn is not None:
            with contextlib.suppress(OSError):
                self.conn.close()
            self.conn = None

    def _write(self, buf) -> None:
        if self.conn is None:
            return  # nothing goes out, nothing is recorded
        try:
            self.conn.write(buf)
        except (OSError, LinkDown) as exc:
            self._transport_down(f"send failed: {exc}")
            return
        if self.tlog is not None:
            self.tlog.write(buf)

    def _transport_down(self, why: str) -> None:
        if self.conn is None:
            return
        log.warning("transport to the autopilot closed: %s", why)
        self.close()
        self._next_open_s = self.clock() + self.cfg.reconnect_delay_s

    # -- the per-tick work ----------------------------------------------------------------------------

    def poll(self, max_messages: int = 500) -> tuple[list, list[LinkEvent]]:
        """Reopen if needed, send the heartbeat when due, read what arrived. Returns (autopilot msgs, events)."""
        now = self.clock()
        events: list[LinkEvent] = []
        if self.conn is None and now >= self._next_open_s and not self.open():
            self._next_open_s = now + self.cfg.reconnect_delay_s
        if now - self._last_hb_sent >= 1.0 / self.cfg.heartbeat_rate_hz:
            self.send_heartbeat()
            self._last_hb_sent = now
        msgs = []
        for _ in range(max_messages):
            if self.conn is None:
                break
            try:
                m = self.conn.recv_msg()
            except (OSError, LinkDown) as exc:
                self._transport_down(str(exc))
                break
            except Exception as exc:  # pymavlink decode errors not covered by robust parsing
                self._bad_frame(events, f"{type(exc).__name__}: {exc}")
                continue
            if m is None:
                break
            if m.get_type() == "BAD_DATA":
                reason = getattr(m, "reason", "bad data")
                if self.signing is not None and reason == signing.REJECT_REASON:
                    self._unsigned(events)
                else:
                    self._bad_frame(events, reason)
                continue
            if self.tlog is not None:
                self.tlog.write(m.get_msgbuf())
            if m.get_srcSystem() != self.cfg.vehicle_sysid or m.get_srcComponent() != self.cfg.autopilot_compid:
                self._note_gcs_command(m)
                if self.on_other is not None:
                    self.on_other(m)
                continue
            if m.get_type() == "HEARTBEAT":
                if m.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
                    continue
                self.autopilot_heartbeat = m
                self.last_autopilot_heartbeat_s = self.clock()
                if not self.connected:
                    self.connected = True
                    self.connects += 1
                    events.append(LinkEvent("connected", f"autopilot {m.get_srcSystem()}/{m.get_srcComponent()} "
                                                         f"type {m.type} autopilot {m.autopilot}"))
                    self.request_streams()
            boot = getattr(m, "time_boot_ms", None)
            if boot is not None and m.get_type() == "SYSTEM_TIME":
                self._check_boot(int(boot), events)
            msgs.append(m)
        now = self.clock()
        if self.connected and (self.last_autopilot_heartbeat_s is None
                               or now - self.last_autopilot_heartbeat_s > self.cfg.link_timeout_s):
            self.connected = False
            age = math.inf if self.last_autopilot_heartbeat_s is None else now - self.last_autopilot_heartbeat_s
            events.append(LinkEvent("lost", f"no autopilot HEARTBEAT for {age:.1f} s"))
        elif self.connected and self.conn is None:
            self.connected = False
            events.append(LinkEvent("lost", "transport closed"))
        return msgs, events

    def _note_gcs_command(self, m) -> None:
        """Only where the link carries the GCS's traffic (a router's sniffer port): its mode/arm commands."""
        if self.gcs_mav is None or m.get_srcSystem() != self.gcs_mav.srcSystem:
            return
        kind = m.get_type()
        if kind == "SET_MODE" or (kind in ("COMMAND_LONG", "COMMAND_INT")
                                  and m.command in (mavlink.MAV_CMD_DO_SET_MODE,
                                                    mavlink.MAV_CMD_COMPONENT_ARM_DISARM)):
            self.last_gcs_command_s = self.clock()

    def _check_boot(self, boot_ms: int, events: list[LinkEvent]) -> None:
        if self._last_boot_ms is not None and boot_ms + _BOOT_BACKWARDS_TOLERANCE_MS < self._last_boot_ms:
            events.append(LinkEvent("rebooted", f"time_boot_ms went back from {self._last_boot_ms} to {boot_ms}"))
            self._last_boot_ms = boot_ms
        else:
            self._last_boot_ms = boot_ms if self._last_boot_ms is None else max(self._last_boot_ms, boot_ms)
        self.boot_ms = boot_ms

    def _bad_frame(self, events: list[LinkEvent], reason: str) -> None:
        self.bad_frames += 1
        events.append(LinkEvent("bad_frame", reason))
        now = self.clock()
        if now - self._last_bad_log > 1.0:
            log.warning("malformed MAVLink frame dropped (%d so far): %s", self.bad_frames, reason)
            self._last_bad_log = now

    def _unsigned(self, events: list[LinkEvent]) -> None:
        self.unsigned_rejected += 1
        events.append(LinkEvent("unsigned", f"{self.unsigned_rejected} so far"))
        now = self.clock()
        if now - self._last_unsigned_log > 10.0:
            log.warning("unsigned or badly signed MAVLink message refused (signing on; %d so far)",
                        self.unsigned_rejected)
            self._last_unsigned_log = now

    # -- sends ----------------------------------------------------------------------------------------

    def send_heartbeat(self) -> None:
        self.mav.heartbeat_send(mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                mavlink.MAV_STATE_ACTIVE)

    def command_long(self, command: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(self.cfg.vehicle_sysid, self.cfg.autopilot_compid, command, 0, *p)

    def request_streams(self) -> None:
        """SET_MESSAGE_INTERVAL for every message of the configured set (reference sec. 2.2)."""
        for name, rate in self.cfg.stream_rates_hz.items():
            self.command_long(MAV_CMD_SET_MESSAGE_INTERVAL, message_id(name), 1e6 / rate)
        self.command_long(MAV_CMD_REQUEST_MESSAGE, message_id("HOME_POSITION"))
        log.info("requested %d message intervals", len(self.cfg.stream_rates_hz))


class ParamFetcher:
    """Read named parameters with PARAM_REQUEST_READ, retrying the missing ones (non-blocking).

    ``groups`` are tuples of alternative names (e.g. ("SYSID_MYGCS", "MAV_GCS_SYSID")); the fetch is
    done when every group has one value, or when the retries are used up (``missing`` lists the rest).
    """

    def __init__(self, mav, target_system: int, target_component: int, groups: list[tuple[str, ...]],
                 timeout_s: float = 1.0, retries: int = 3):
        self.mav = mav
        self.target_system = target_system
        self.target_component = target_component
        self.groups = [tuple(g) for g in groups]
        self.timeout_s = timeout_s
        self.retries = retries
        self.values: dict[str, float] = {}
        self.done = False
        self.missing: list[tuple[str, ...]] = []
        self._tries = 0
        self._deadline = -math.inf
        self.started = False

    def _pending(self) -> list[tuple[str, ...]]:
        return [g for g in self.groups if not any(n in self.values for n in g)]

    def start(self, now: float) -> None:
        self.started = True
        self.done = False
        self._tries = 0
        self._send(now)

    def _send(self, now: float) -> None:
        for group in self._pending():
            for name in group:
                self.mav.param_request_read_send(self.target_system, self.target_component, name.encode(), -1)
        self._deadline = now + self.timeout_s

    def handle(self, msg, now: float) -> None:
        if msg.get_type() != "PARAM_VALUE":
            return
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
        name = name.rstrip("\x00")
        if any(name in g for g in self.groups):
            self.values[name] = float(msg.param_value)
            if self.started and not self._pending():
                self.done = True
                self.missing = []

    def tick(self, now: float) -> None:
        if not self.started or self.done or now < self._deadline:
            return
        if self._tries >= self.retries:
            self.done = True
            self.missing = self._pending()
            return
        self._tries += 1
        self._send(now)

    def first(self, *names: str) -> float | None:
        for n in names:
            if n in self.values:
                return self.values[n]
        return None
