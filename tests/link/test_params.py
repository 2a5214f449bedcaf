"""The companion's tunings over the MAVLink parameter protocol on component 191 (companion/link/params.py).

The socket test is the real thing in lock-step: the bundled SITL, ``companion run``'s CompanionApp with the
autonomy pipeline on the SITL's companion port, and a pymavlink ground station on the GCS port whose
requests reach the companion through the SITL's routing, as they would through ArduPilot's.
"""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.config import ConfigError
from companion.link import params
from companion.link.connection import mavlink, mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.planning.bcmpc import BcmpcConfig
from companion.run_cli import CompanionApp
from tests.link.harness import make_sim

STEP_S = 0.02


# -- pure: the whitelist, the server against a recording MAVLink identity ------------------------------


class _Mav:
    def __init__(self):
        self.values: list[tuple[str, float, int, int, int]] = []
        self.texts: list[str] = []

    def param_value_send(self, pid, value, ptype, count, index):
        self.values.append((pid.decode(), value, ptype, count, index))

    def statustext_send(self, severity, text, msg_id=0, seq=0):
        if seq:
            self.texts[-1] += text.decode()  # a MAVLink2 chunk of the last text
        else:
            self.texts.append(text.decode())


def _server(tmp_path, overlay_text: str | None = None):
    overlay = tmp_path / "tuned.yaml"
    if overlay_text is not None:
        overlay.write_text(overlay_text)
    mav = _Mav()
    from companion.link.reporting import Reporter
    srv = params.ParamServer(mav, Reporter(mav), params.read_whitelist(params.config_path("params.yaml")),
                             overlay, 1, 191)
    box = {"cfg": BcmpcConfig()}

    def apply(field, v):
        box["cfg"] = params.replaced(box["cfg"], field, v)

    srv.register("bcmpc", BcmpcConfig, apply, lambda field: params.field_value(box["cfg"], field))
    return srv, mav, box, overlay


def _msg(kind: str, **kw):
    cls = {"PARAM_SET": mavlink.MAVLink_param_set_message, "PARAM_REQUEST_READ": mavlink.MAVLink_param_request_read_message,
           "PARAM_REQUEST_LIST": mavlink.MAVLink_param_request_list_message}[kind]
    return cls(**kw)


def _set(pid: str, value: float, comp: int = 191):
    return _msg("PARAM_SET", target_system=1, target_component=comp, param_id=pid.encode(), param_value=value,
                param_type=params.MAV_PARAM_TYPE_REAL32)


def test_whitelist_ranges_come_from_the_config_fields_and_may_only_narrow(tmp_path):
    wl = tmp_path / "wl.yaml"
    wl.write_text("params:\n  CMP_KP_CHI: {target: control.speed_course.kp_chi, min: -5, max: 50}\n")
    from companion.control.config import ControlConfig
    (pid, spec), = params.read_whitelist(wl).items()
    t = params.resolve(pid, spec, ControlConfig)
    assert (t.min, t.max) == (0.0, 10.0)  # the field's param(min=0, max=10): never widened
    wl.write_text("params:\n  CMP_A_VERY_LONG_NAME: {target: bcmpc.d_colregs_m}\n")
    with pytest.raises(ConfigError, match="1-16 characters"):
        params.read_whitelist(wl)
    with pytest.raises(ConfigError, match="finite range"):
        params.resolve("CMP_X", {"target": "bcmpc.d_colregs_m"}, BcmpcConfig)  # min 0, no max: must be given
    with pytest.raises(ConfigError, match="no field"):
        params.resolve("CMP_X", {"target": "bcmpc.nothing", "max": 1}, BcmpcConfig)


def test_set_applies_in_range_refuses_otherwise_and_persists_atomically(tmp_path):
    srv, mav, box, overlay = _server(tmp_path)
    srv.handle(_set("CMP_BC_SAFE_A", 180.0))
    assert box["cfg"].a_m == (50.0, 180.0, 250.0)
    assert mav.values[-1][:2] == ("CMP_BC_SAFE_A", 180.0)
    assert yaml.safe_load(overlay.read_text()) == {"params": {"CMP_BC_SAFE_A": 180.0}}
    # beyond the whitelist range, and inside it but against the config's own check (safety <= margin)
    srv.handle(_set("CMP_BC_SAFE_A", 5000.0))
    srv.handle(_set("CMP_BC_SAFE_A", 300.0))
    assert box["cfg"].a_m[1] == 180.0 and [v[1] for v in mav.values[-2:]] == [180.0, 180.0]
    assert "outside 20..1000" in mav.texts[-2] and "grow from collision to margin" in mav.texts[-1]
    srv.handle(_set("CMP_NOPE", 1.0))
    assert "not a companion tunable" in mav.texts[-1]
    n = len(mav.values)
    srv.handle(_set("CMP_BC_SAFE_A", 100.0, comp=1))  # the autopilot's: not ours
    assert len(mav.values) == n and box["cfg"].a_m[1] == 180.0
    assert not list(tmp_path.glob(".tuned.yaml.*"))  # no temporary file left behind


def test_a_bad_overlay_is_reported_kept_and_not_overwritten(tmp_path):
    srv, mav, box, overlay = _server(tmp_path, "params:\n  CMP_BC_SAFE_A: 9999\n  CMP_GONE: 3\n  CMP_BC_SAFE_B: 90\n")
    problems = srv.load_overlay()
    assert box["cfg"].b_m[1] == 90.0 and box["cfg"].a_m[1] == 150.0
    assert any("CMP_BC_SAFE_A=9999 outside" in p for p in problems) and any("CMP_GONE" in p for p in problems)
    assert any("kept, not applied" in t for t in mav.texts)
    overlay.write_text("params: [not, a, mapping]\n")
    before = overlay.read_text()
    srv.handle(_set("CMP_BC_SAFE_B", 80.0))
    assert box["cfg"].b_m[1] == 80.0  # in force for this run ...
    assert overlay.read_text() == before and "not saved" in mav.texts[-1]  # ... and the operator's file intact


# -- real sockets: the SITL, the companion app, a pymavlink GCS -----------------------------------------


class _Gcs:
    def __init__(self, port: int):
        self.conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
        self.conn.mav.heartbeat_send(6, 8, 0, 0, 4)
        self.values: list = []  # PARAM_VALUE from the companion's component
        self.texts: list[str] = []
        self.autopilot_values = 0

    def drain(self) -> None:
        while (m := self.conn.recv_msg()) is not None:
            if m.get_type() == "PARAM_VALUE":
                if m.get_srcComponent() == 191:
                    self.values.append(m)
                else:
                    self.autopilot_values += 1
            elif m.get_type() == "STATUSTEXT" and m.get_srcComponent() == 191:
                self.texts.append(m.text)


def _rig(tmp_path, port=None):
    sim = make_sim(gcs_port=port)
    link = dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{sim.ports['companion']}",
                               params_overlay_file=str(tmp_path / "tuned-params.yaml"))
    pipeline = AutonomyPipeline(AutonomyConfig(pipeline="bcmpc"), load_follower_config(), "direct")
    app = CompanionApp(link, pipeline, clock=lambda: sim.time_s)
    app.scheduler.threaded = False
    pipeline.attach(app)
    return sim, app, pipeline


def _run(sim, app, gcs, seconds: float, until=None) -> bool:
    for _ in range(int(round(seconds / STEP_S))):
        sim.step(STEP_S)
        app.scheduler.step()
        gcs.drain()
        if until is not None and until():
            return True
    return until is None


def test_gcs_lists_reads_and_sets_the_companion_tunings_live_and_they_persist(tmp_path, free_tcp_port):
    sim, app, pipeline = _rig(tmp_path, free_tcp_port)
    gcs = _Gcs(free_tcp_port)
    core = pipeline.core
    try:
        assert _run(sim, app, gcs, 10.0, until=lambda: app.session.link.connected)
        _run(sim, app, gcs, 1.0)  # the companion's heartbeat teaches the SITL's router where 1/191 is
        gcs.conn.mav.param_request_list_send(1, 191)
        n = len(app.session.param_server.tunables)
        assert n == 7  # no mid level in this pipeline: CMP_MID_PERIOD is not served
        assert _run(sim, app, gcs, 3.0, until=lambda: len(gcs.values) >= n)
        got = {m.param_id: m for m in gcs.values}
        assert sorted(m.param_index for m in gcs.values) == list(range(n)) and {m.param_count for m in gcs.values} == {n}
        assert got["CMP_BC_SAFE_A"].param_value == 150.0 and got["CMP_BC_SAFE_A"].param_type == 9
        assert got["CMP_LOG_REF_N"].param_type == 6 and got["CMP_LOG_REF_N"].param_value == 1.0
        # read by id and by index
        gcs.values.clear()
        gcs.conn.mav.param_request_read_send(1, 191, b"CMP_KP_CHI", -1)
        gcs.conn.mav.param_request_read_send(1, 191, b"", 0)
        assert _run(sim, app, gcs, 3.0, until=lambda: len(gcs.values) >= 2)
        assert gcs.values[0].param_id == "CMP_KP_CHI" and gcs.values[0].param_value == pytest.approx(0.15)
        assert gcs.values[1].param_id == "CMP_CRUISE_SPD" and gcs.values[1].param_index == 0
        # a set in range takes effect in the running core; one out of range is refused and said why
        gcs.values.clear()
        gcs.conn.mav.param_set_send(1, 191, b"CMP_BC_SAFE_A", 200.0, 9)
        gcs.conn.mav.param_set_send(1, 191, b"CMP_KP_CHI", 7.5, 9)
        assert _run(sim, app, gcs, 3.0, until=lambda: len(gcs.values) >= 2 and gcs.texts)
        assert [(m.param_id, round(m.param_value, 3)) for m in gcs.values] == [("CMP_BC_SAFE_A", 200.0),
                                                                              ("CMP_KP_CHI", 0.15)]
        assert core.short_term.config.a_m[1] == 200.0 and core.controller.config.speed_course.kp_chi == 0.15
        assert "param refused: CMP_KP_CHI=7.5 outside 0..2" in "".join(gcs.texts), gcs.texts
        # the same id sent to the autopilot's component is not ours
        gcs.conn.mav.param_set_send(1, 1, b"CMP_BC_SAFE_A", 120.0, 9)
        _run(sim, app, gcs, 1.0)
        assert core.short_term.config.a_m[1] == 200.0
        assert yaml.safe_load((tmp_path / "tuned-params.yaml").read_text())["params"] == {"CMP_BC_SAFE_A": 200.0}
    finally:
        app.shutdown()
        gcs.conn.close()
        sim.stop()
    # a restart loads the overlay: the tuning is in force before any GCS asks
    sim, app, pipeline = _rig(tmp_path)
    try:
        assert pipeline.core.short_term.config.a_m[1] == 200.0
        assert app.session.param_server.values["CMP_BC_SAFE_A"] == 200.0
    finally:
        app.shutdown()
        sim.stop()
