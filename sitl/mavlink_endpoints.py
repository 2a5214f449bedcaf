"""MAVLink links of the simulator: TCP servers (GCS 5760, companion 5762) and UDP out (QGC 14550).

Non-blocking sockets polled from the simulator thread (one code path for
lock-step and real time). Each link has its own pymavlink ``MAVLink`` object
(parser, outgoing sequence numbers), its learned (sysid, compid) set and its
message intervals. Routing follows ArduPilot's MAVLink_routing.cpp: a message
without target (or target system 0) is processed and forwarded to every other
link; a targeted message is forwarded only to links where the target was seen;
RADIO/RADIO_STATUS are never forwarded. Forwarded frames are the received
bytes, unchanged. Malformed frames are counted, never fatal.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import selectors
import signal
import socket
import subprocess

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.config import EndpointsConfig


def free_local_port(kind: int = socket.SOCK_STREAM) -> int:
    """A port on 127.0.0.1 that was free a moment ago (TCP by default, ``socket.SOCK_DGRAM`` for UDP)."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop_process(proc: subprocess.Popen, timeout_s: float = 30.0) -> int:
    """Stop a child process as systemd would: SIGTERM, wait up to ``timeout_s``, then SIGKILL. Returns its
    exit code (a process that already ended is only reaped)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.wait()

log = logging.getLogger(__name__)

_NEVER_FORWARD = {"RADIO", "RADIO_STATUS"}
MAX_OUT_BUFFER = 4 * 1024 * 1024  # bytes queued per TCP client before new data is dropped


class EndpointError(OSError):
    """An endpoint could not be opened (the message names host, port and config key)."""


def message_target(msg) -> tuple[int, int]:
    """(target_system, target_component) of a message; (0, 0) when it has none (broadcast)."""
    ts = getattr(msg, "target_system", None)
    if ts is None:
        ts = getattr(msg, "target", 0) if msg.get_type() == "MANUAL_CONTROL" else 0
    return int(ts), int(getattr(msg, "target_component", 0) or 0)


class Link:
    """One peer connection (a TCP client or the UDP-out destination)."""

    def __init__(self, name: str, sock: socket.socket, sysid: int, compid: int, udp_peer=None):
        self.name = name
        self.sock = sock
        self.udp_peer = udp_peer
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.out = bytearray()
        self.systems: set[tuple[int, int]] = set()
        self.intervals_s: dict[int, float] = {}
        self.next_due_s: dict[int, float] = {}
        self.closed = False
        self.muted = False  # fault injection: a dead radio / a booting autopilot sends nothing
        self.bad_frames = 0
        self.unsigned_rejected = 0  # refused by MAVLink 2 signing (not counted as bad frames)
        self.received = 0
        self.dropped_bytes = 0

    def __repr__(self) -> str:
        return f"Link({self.name})"

    @property
    def endpoint(self) -> str:
        """The endpoint this link belongs to: gcs, companion or udp."""
        return self.name.split(":", 1)[0]

    def has_target(self, sysid: int, compid: int) -> bool:
        return any(s == sysid and (compid == 0 or c == compid) for s, c in self.systems)

    def send(self, msg) -> None:
        """Pack ``msg`` with this link's sequence numbers and queue it."""
        self.send_bytes(msg.pack(self.mav))

    def send_bytes(self, data: bytes) -> None:
        if self.closed or self.muted:
            return
        if self.udp_peer is not None:
            try:
                self.sock.sendto(data, self.udp_peer)
            except OSError:
                self.dropped_bytes += len(data)  # nobody listening: UDP drops, as a radio would
            return
        if len(self.out) > MAX_OUT_BUFFER:
            self.dropped_bytes += len(data)
            return
        self.out += data

    def flush(self) -> None:
        if self.closed or not self.out or self.udp_peer is not None:
            return
        try:
            n = self.sock.send(self.out)
            del self.out[:n]
        except BlockingIOError:
            pass
        except OSError:
            self.closed = True

    def feed(self, data: bytes) -> list:
        """Parse received bytes; returns the good messages, counts the bad ones."""
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception:  # pymavlink raises on some malformed frames even when robust
            self.bad_frames += 1
            return []
        good = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                if getattr(m, "reason", "") == "Invalid signature":
                    self.unsigned_rejected += 1  # ArduPilot drops these silently
                else:
                    self.bad_frames += 1
            else:
                good.append(m)
        self.received += len(good)
        return good


class Endpoints:
    """The listening sockets and the links; ``poll()`` returns received (link, message) pairs."""

    def __init__(self, config: EndpointsConfig, sysid: int, compid: int):
        self.config = config
        self.sysid, self.compid = sysid, compid
        self.selector = selectors.DefaultSelector()
        self.links: list[Link] = []
        self.servers: dict[str, socket.socket] = {}
        self.ports: dict[str, int] = {}
        self._udp: Link | None = None

    def open(self) -> None:
        c = self.config
        for name, port in (("gcs", c.gcs_tcp_port), ("companion", c.companion_tcp_port)):
            if port == 0:
                continue
            srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                srv.bind((c.bind_host, port))
            except OSError as exc:
                srv.close()
                self.close()
                raise EndpointError(f"{name} endpoint: cannot listen on TCP {c.bind_host}:{port}: "
                                    f"{exc.strerror} (another simulator running? set endpoints.{name}_tcp_port)"
                                    ) from exc
            srv.listen(8)
            srv.setblocking(False)
            self.servers[name] = srv
            self.ports[name] = srv.getsockname()[1]
            self.selector.register(srv, selectors.EVENT_READ, ("server", name))
        if c.udp_out_port:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("0.0.0.0", 0))
            sock.setblocking(False)
            link = Link(f"udp:{c.udp_out_host}:{c.udp_out_port}", sock, self.sysid, self.compid,
                        udp_peer=(c.udp_out_host, c.udp_out_port))
            self._udp = link
            self.links.append(link)
            self.selector.register(sock, selectors.EVENT_READ, ("link", link))

    def close(self) -> None:
        for link in self.links:
            self._drop(link)
        for srv in self.servers.values():
            self.selector.unregister(srv)
            srv.close()
        self.servers.clear()
        self.links.clear()
        self.selector.close()

    def _drop(self, link: Link) -> None:
        link.closed = True
        with contextlib.suppress(KeyError, ValueError):
            self.selector.unregister(link.sock)
        link.sock.close()

    def poll(self, timeout_s: float = 0.0) -> list[tuple[Link, object]]:
        """Accept new clients, read and parse what arrived; never blocks longer than ``timeout_s``."""
        received = []
        for key, _ in self.selector.select(timeout_s):
            kind, obj = key.data
            if kind == "server":
                self._accept(obj)
                continue
            link: Link = obj
            try:
                data = link.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError as exc:
                if link.udp_peer is not None:  # ICMP port unreachable etc.: keep the UDP link
                    if exc.errno not in (errno.ECONNREFUSED,):
                        log.debug("udp recv error %s", exc)
                    continue
                data = b""
            if not data:
                if link.udp_peer is None:
                    log.info("link %s closed", link.name)
                    self._drop(link)
                continue
            received.extend((link, m) for m in link.feed(data))
        if any(link.closed for link in self.links):
            for link in [lk for lk in self.links if lk.closed]:
                self._drop(link)
            self.links = [lk for lk in self.links if not lk.closed]
        return received

    def _accept(self, name: str) -> None:
        srv = self.servers[name]
        while True:
            try:
                conn, addr = srv.accept()
            except (BlockingIOError, InterruptedError):
                return
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            link = Link(f"{name}:{addr[0]}:{addr[1]}", conn, self.sysid, self.compid)
            self.links.append(link)
            self.selector.register(conn, selectors.EVENT_READ, ("link", link))
            log.info("link %s connected", link.name)
            self.on_new_link(link)

    def on_new_link(self, link: Link) -> None:
        """Hook (set by the simulator) to initialise a new link's streams."""

    def flush(self) -> None:
        for link in self.links:
            link.flush()

    def route(self, src: Link, msg) -> bool:
        """Learn the sender on ``src``, forward as ArduPilot does; True if the message is for us."""
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if sender != (self.sysid, self.compid):
            src.systems.add(sender)
        ts, tc = message_target(msg)
        for_us = ts == 0 or (ts == self.sysid and tc in (0, self.compid))
        if msg.get_type() in _NEVER_FORWARD:
            return for_us
        if ts == 0:
            targets = [lk for lk in self.links if lk is not src]
        elif ts == self.sysid and tc == self.compid:
            targets = []
        else:
            targets = [lk for lk in self.links if lk is not src and lk.has_target(ts, tc)]
        if targets:
            raw = bytes(msg.get_msgbuf())
            for lk in targets:
                lk.send_bytes(raw)
        return for_us
