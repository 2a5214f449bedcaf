"""Test helper: a pymavlink client over a real TCP socket to an in-process Simulator.

Lock-step use: the test owns the clock, ``pump(sim, seconds)`` steps the
simulator and collects everything the client received meanwhile.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from sitl.config import EndpointsConfig, SitlConfig  # noqa: E402
from sitl.simulator import Simulator  # noqa: E402


def make_sim(gcs_port: int, companion_port: int = 0, **overrides) -> Simulator:
    params = overrides.pop("params", {})
    cfg = SitlConfig(endpoints=EndpointsConfig(gcs_tcp_port=gcs_port, companion_tcp_port=companion_port,
                                               udp_out_port=0), params=params, **overrides)
    return Simulator(cfg)


class Client:
    """A MAVLink peer (default: the GCS, 255/190) connected to a simulator TCP port."""

    def __init__(self, port: int, sysid: int = 255, compid: int = 190):
        self.conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=sysid,
                                               source_component=compid, autoreconnect=False)
        self.mav = self.conn.mav
        self.received: list = []

    def close(self) -> None:
        self.conn.close()

    def drain(self) -> list:
        out = []
        while True:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                break
            if m.get_type() != "BAD_DATA":
                out.append(m)
        self.received.extend(out)
        return out

    def pump(self, sim: Simulator, seconds: float, step_s: float = 0.1) -> list:
        """Step the simulator ``seconds`` in ``step_s`` increments; return what arrived."""
        got = []
        n = max(1, round(seconds / step_s))
        for _ in range(n):
            sim.step(step_s)
            got += self.drain()
        return got

    def wait(self, sim: Simulator, predicate, timeout_s: float, step_s: float = 0.05):
        """Step until a received message satisfies ``predicate``; return it and the sim time, or (None, t)."""
        t_end = sim.time_s + timeout_s
        while sim.time_s < t_end:
            sim.step(step_s)
            for m in self.drain():
                if predicate(m):
                    return m, sim.time_s
        return None, sim.time_s

    def command(self, sim: Simulator, command: int, *params: float, timeout_s: float = 2.0):
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(1, 1, command, 0, *p)
        ack, _ = self.wait(sim, lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, timeout_s)
        return ack

    def arm(self, sim: Simulator) -> None:
        ack = self.command(sim, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED

    def set_mode(self, sim: Simulator, mode: int) -> None:
        ack = self.command(sim, mavutil.mavlink.MAV_CMD_DO_SET_MODE,
                           mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
        assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack

    def last(self, kind: str):
        for m in reversed(self.received):
            if m.get_type() == kind:
                return m
        return None

    def of_type(self, msgs: list, kind: str) -> list:
        return [m for m in msgs if m.get_type() == kind]
