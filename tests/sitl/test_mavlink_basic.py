"""Heartbeat, arming, modes, commands, parameters, streams, routing and robustness over real TCP sockets."""

from __future__ import annotations

import socket

import pytest
from mavlink_client import Client, make_sim
from pymavlink import mavutil

from sitl.mavlink_endpoints import free_local_port
from sitl.params import SPECS

M = mavutil.mavlink


def test_heartbeat_identifies_an_ardupilot_boat(sim, gcs):
    hb, _ = gcs.wait(sim, lambda m: m.get_type() == "HEARTBEAT", 2.0)
    assert hb is not None
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
    assert hb.type == M.MAV_TYPE_SURFACE_BOAT and hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.custom_mode == 4 and hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # HOLD
    assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    # 1 Hz: about 10 heartbeats in 10 s of simulated time
    n = len(gcs.of_type(gcs.pump(sim, 10.0), "HEARTBEAT"))
    assert 9 <= n <= 11
    assert mavutil.mode_string_v10(hb) == "HOLD"


def test_arm_and_modes_by_command_long_and_set_mode(sim, gcs):
    gcs.arm(sim)
    hb, _ = gcs.wait(sim, lambda m: m.get_type() == "HEARTBEAT" and m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 2)
    assert hb is not None
    for mode in (0, 15, 5, 11, 4):  # MANUAL, GUIDED, LOITER, RTL, HOLD via DO_SET_MODE
        gcs.set_mode(sim, mode)
        hb, _ = gcs.wait(sim, lambda m, mode=mode: m.get_type() == "HEARTBEAT" and m.custom_mode == mode, 2)
        assert hb is not None, mode
    gcs.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0)  # SET_MODE message
    ack, _ = gcs.wait(sim, lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAVLINK_MSG_ID_SET_MODE, 2)
    assert ack.result == M.MAV_RESULT_ACCEPTED and sim.autopilot.mode == 0
    # ACRO (1) is a Rover mode this emulation does not offer; AUTO without a mission is refused
    assert gcs.command(sim, M.MAV_CMD_DO_SET_MODE, 1, 1).result == M.MAV_RESULT_FAILED
    assert gcs.command(sim, M.MAV_CMD_DO_SET_MODE, 1, 10).result == M.MAV_RESULT_FAILED
    assert sim.autopilot.mode == 0
    ack = gcs.command(sim, M.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED and not sim.autopilot.armed
    assert (ack.target_system, ack.target_component) == (255, 190)


def test_unknown_command_is_unsupported(sim, gcs):
    ack = gcs.command(sim, M.MAV_CMD_DO_SET_SERVO, 3, 1900)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED
    ack = gcs.command(sim, 31337)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED


def test_parameter_protocol(sim, gcs):
    gcs.mav.param_request_list_send(1, 1)
    got = gcs.of_type(gcs.pump(sim, 1.0), "PARAM_VALUE")
    assert len(got) == len(SPECS) and {m.param_count for m in got} == {len(SPECS)}
    assert sorted(m.param_index for m in got) == list(range(len(SPECS)))
    values = {m.param_id: m.param_value for m in got}
    assert values["FRAME_CLASS"] == 2 and values["SYSID_MYGCS"] == 255 and values["SYSID_THISMAV"] == 1
    for name in ("WP_SPEED", "CRUISE_SPEED", "CRUISE_THROTTLE", "FS_ACTION", "FS_TIMEOUT", "FS_THR_ENABLE",
                 "FS_GCS_ENABLE", "RC_OVERRIDE_TIME", "RC1_MIN", "RC1_MAX", "RC1_TRIM", "RC1_DZ", "RC3_MIN",
                 "RC3_MAX", "RC3_TRIM", "RC3_DZ", "RCMAP_ROLL", "RCMAP_THROTTLE", "WP_RADIUS"):
        assert name in values
    int_types = {M.MAV_PARAM_TYPE_INT8, M.MAV_PARAM_TYPE_INT16, M.MAV_PARAM_TYPE_INT32}
    assert next(m for m in got if m.param_id == "FRAME_CLASS").param_type in int_types
    # set: PARAM_VALUE echo with the stored value; read back by name and by index
    gcs.mav.param_set_send(1, 1, b"WP_SPEED", 7.5, M.MAV_PARAM_TYPE_REAL32)
    pv, _ = gcs.wait(sim, lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "WP_SPEED", 1)
    assert pv.param_value == pytest.approx(7.5) and sim.params["WP_SPEED"] == pytest.approx(7.5)
    gcs.mav.param_set_send(1, 1, b"FS_ACTION", 6.2, M.MAV_PARAM_TYPE_INT8)  # integer param: rounded
    pv, _ = gcs.wait(sim, lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "FS_ACTION", 1)
    assert pv.param_value == 6
    gcs.mav.param_request_read_send(1, 1, b"", SPECS_INDEX("RC3_DZ"))
    pv, _ = gcs.wait(sim, lambda m: m.get_type() == "PARAM_VALUE", 1)
    assert pv.param_id == "RC3_DZ" and pv.param_value == 30
    gcs.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32)  # ignored, as ArduPilot
    assert not gcs.of_type(gcs.pump(sim, 0.5), "PARAM_VALUE")


def SPECS_INDEX(name: str) -> int:  # noqa: N802 - reads like a constant lookup
    return list(SPECS).index(name)


def test_request_message_and_message_interval(sim, gcs):
    ack = gcs.command(sim, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    av = gcs.last("AUTOPILOT_VERSION")
    for cap in ("MISSION_INT", "PARAM_FLOAT", "SET_POSITION_TARGET_LOCAL_NED", "MAVLINK2", "COMMAND_INT"):
        assert av.capabilities & getattr(M, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap
    assert gcs.command(sim, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION).result == 0
    home = gcs.last("HOME_POSITION")
    assert home.latitude == round(63.4389e7) and home.longitude == round(10.3944e7)
    # ATTITUDE default 10 Hz -> 25 Hz; GLOBAL_POSITION_INT off
    assert gcs.command(sim, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 40000).result == 0
    assert gcs.command(sim, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, -1).result == 0
    got = gcs.pump(sim, 4.0)
    assert 95 <= len(gcs.of_type(got, "ATTITUDE")) <= 105
    assert not gcs.of_type(got, "GLOBAL_POSITION_INT")
    for kind in ("GPS_RAW_INT", "VFR_HUD", "LOCAL_POSITION_NED", "SERVO_OUTPUT_RAW", "RC_CHANNELS", "SYS_STATUS",
                 "MISSION_CURRENT", "SYSTEM_TIME", "HEARTBEAT"):
        assert gcs.of_type(got, kind), kind
    # interval 0 = back to the default rate
    assert gcs.command(sim, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 0).result == 0
    assert 35 <= len(gcs.of_type(gcs.pump(sim, 4.0), "ATTITUDE")) <= 45
    # unknown message id
    assert gcs.command(sim, M.MAV_CMD_SET_MESSAGE_INTERVAL, 60000, 1000).result == M.MAV_RESULT_FAILED


def test_rates_are_per_link(free_tcp_port):
    sim = make_sim(free_tcp_port, companion_port=0)
    try:
        a, b = Client(sim.ports["gcs"]), Client(sim.ports["gcs"], sysid=1, compid=191)
        sim.step(0.2)
        assert a.command(sim, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1).result == 0
        b.drain()
        a.drain()
        sim.step(2.0)
        assert not a.of_type(a.drain(), "ATTITUDE") and len(b.of_type(b.drain(), "ATTITUDE")) >= 15
    finally:
        sim.stop()


def test_routing_between_gcs_and_companion_links(free_tcp_port):
    comp_port = free_local_port()
    sim = make_sim(free_tcp_port, companion_port=comp_port)
    try:
        gcs, comp = Client(sim.ports["gcs"]), Client(sim.ports["companion"], sysid=1, compid=191)
        comp.mav.heartbeat_send(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        gcs.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        sim.step(0.2)
        # broadcast from the companion reaches the GCS, unchanged source ids
        comp.mav.statustext_send(M.MAV_SEVERITY_INFO, b"companion says hi")
        st, _ = gcs.wait(sim, lambda m: m.get_type() == "STATUSTEXT" and m.text == "companion says hi", 1)
        assert st is not None and (st.get_srcSystem(), st.get_srcComponent()) == (1, 191)
        hb = [m for m in gcs.received if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 191]
        assert hb, "companion heartbeat forwarded to the GCS"
        # targeted at the companion (1/191): routed to its link only, and not processed by the autopilot
        gcs.mav.command_long_send(1, 191, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        got, _ = comp.wait(sim, lambda m: m.get_type() == "COMMAND_LONG", 1)
        assert got is not None and got.target_component == 191 and not sim.autopilot.armed
        # the autopilot's answer to the GCS (targeted 255/190) does not reach the companion
        comp.drain()
        gcs.mav.param_request_read_send(1, 1, b"WP_SPEED", -1)
        gcs.arm(sim)
        assert not comp.of_type(comp.pump(sim, 0.5), "COMMAND_ACK")
        assert not comp.of_type(comp.received, "PARAM_VALUE")
    finally:
        sim.stop()


def test_malformed_frames_are_counted_not_fatal(sim, gcs):
    raw = socket.create_connection(("127.0.0.1", sim.ports["gcs"]))
    try:
        hb = M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
        good = hb.pack(M.MAVLink(None, 255, 190))
        bad_crc = bytearray(good)
        bad_crc[-1] ^= 0xFF
        raw.sendall(b"\xfd\x09\x00\x00garbage\xfe\x05" + bytes(bad_crc) + bytes(range(256)) + good)
        sim.step(0.5)
        assert sim.bad_frames >= 1
        gcs.arm(sim)  # still serving
        assert sim.autopilot.armed
    finally:
        raw.close()


def test_udp_out_to_a_ground_station_and_back(free_tcp_port):
    """QGC-style: the simulator sends to 127.0.0.1:PORT; the GCS answers from its socket and gets replies."""
    from sitl.config import EndpointsConfig, SitlConfig
    from sitl.simulator import Simulator

    sim = Simulator(SitlConfig(endpoints=EndpointsConfig(gcs_tcp_port=0, companion_tcp_port=0,
                                                         udp_out_port=free_tcp_port)))
    qgc = mavutil.mavlink_connection(f"udpin:127.0.0.1:{free_tcp_port}", source_system=255, source_component=190)
    try:
        assert sim.ports == {}
        hb = None
        for _ in range(30):
            sim.step(0.1)
            hb = qgc.recv_match(type="HEARTBEAT", blocking=False) or hb
        assert hb is not None and hb.type == M.MAV_TYPE_SURFACE_BOAT
        qgc.mav.param_request_read_send(1, 1, b"FRAME_CLASS", -1)
        pv = None
        for _ in range(20):
            sim.step(0.1)
            pv = qgc.recv_match(type="PARAM_VALUE", blocking=False) or pv
        assert pv is not None and pv.param_id == "FRAME_CLASS" and pv.param_value == 2
    finally:
        qgc.close()
        sim.stop()


def test_emitter_plugin_messages_reach_every_link(sim, gcs):
    sent = []

    def ais(time_s, truth):
        if int(time_s * 50) % 50:  # once per simulated second
            return []
        sent.append(time_s)
        return [M.MAVLink_ais_vessel_message(257000001, 634400000, 103950000, 9000, 9000, 500, 0, 0, 70, 50, 10,
                                             5, 5, b"LA1234", b"TEST VESSEL", 0, 4 | 2)]

    sim.add_emitter(ais)
    got = gcs.of_type(gcs.pump(sim, 3.0), "AIS_VESSEL")
    assert len(got) == len(sent) >= 2
    assert got[0].MMSI == 257000001 and got[0].name == "TEST VESSEL"
    assert (got[0].get_srcSystem(), got[0].get_srcComponent()) == (1, 1)


def test_config_errors_name_the_key(tmp_path, free_tcp_port):
    from companion.config import ConfigError
    from sitl.config import load_sitl_config
    from sitl.mavlink_endpoints import EndpointError

    cfg = tmp_path / "sitl.yaml"
    cfg.write_text("sitl:\n  rates_hz: {ATTITUDE: 10, ATTITUDE_QUATERNION: 5}\n")
    with pytest.raises(ConfigError, match="ATTITUDE_QUATERNION"):
        load_sitl_config(cfg)
    cfg.write_text("sitl:\n  params: {WP_SPEEED: 3}\n")
    with pytest.raises(ConfigError, match="WP_SPEEED"):
        load_sitl_config(cfg)
    assert load_sitl_config().endpoints.gcs_tcp_port == 5760  # the shipped file loads
    first = make_sim(free_tcp_port)
    try:
        with pytest.raises(EndpointError, match=f"{free_tcp_port}.*gcs_tcp_port"):
            make_sim(free_tcp_port)
    finally:
        first.stop()


def test_step_carries_the_remainder(sim):
    for _ in range(10):
        sim.step(0.013)
    assert sim.time_s == pytest.approx(0.12) and sim.loops == 6
