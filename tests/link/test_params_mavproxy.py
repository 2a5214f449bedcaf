"""MAVProxy's ``param`` module against the companion's parameter protocol on component 191.

The real ground station (MAVProxy, started with ``--target-component=191``) on the bundled SITL's GCS port,
the SITL in real time routing to ``companion run``'s app (the BC-MPC pipeline) on its companion port: MAVProxy
fetches the companion's tunings, ``param set`` changes one in the running core and in the persistence overlay,
``param fetch`` reads it back, and an out-of-range ``param set`` is refused with the STATUSTEXT saying why.
"""

from __future__ import annotations

import dataclasses
import shutil
import threading
import time

import pytest
import yaml

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.settings import LinkConfig, load_follower_config
from companion.run_cli import CompanionApp
from tests.link.harness import make_sim
from tests.link.mavproxy_driver import MAVPROXY, MavProxy

pytestmark = pytest.mark.skipif(not MAVPROXY.exists() and shutil.which("mavproxy.py") is None,
                                reason="MAVProxy is not installed (test extra)")


def _within(timeout_s: float, cond) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.05)
    return False


def test_mavproxy_param_set_on_component_191_changes_reads_back_persists_and_is_refused_out_of_range(tmp_path):
    overlay = tmp_path / "tuned-params.yaml"
    sim = make_sim()
    link = dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{sim.ports['companion']}",
                               params_overlay_file=str(overlay))
    pipeline = AutonomyPipeline(AutonomyConfig(pipeline="bcmpc"), load_follower_config(), "direct")
    app = CompanionApp(link, pipeline, clock=lambda: sim.time_s)
    app.scheduler.threaded = False
    pipeline.attach(app)
    stop = threading.Event()

    def companion_loop():  # the app's scheduler at 50 Hz of wall time, on the SITL's real-time clock
        while not stop.is_set():
            app.scheduler.step()
            time.sleep(0.02)

    sim.start(speedup=1.0)  # MAVProxy's timers run on the wall clock
    loop = threading.Thread(target=companion_loop, daemon=True)
    loop.start()
    mp = MavProxy(sim.ports["gcs"], tmp_path, modules="param", target_component=191)
    core = pipeline.core
    try:
        # MAVProxy fetches the parameters of its target (1, 191): the companion's whitelist, not the autopilot's
        mp.expect(r"Received 7 parameters", 60)
        mp.send("param set CMP_KP_CHI 0.25")
        assert _within(20.0, lambda: core.controller.config.speed_course.kp_chi == pytest.approx(0.25))
        mp.send("param fetch CMP_KP_CHI")  # read back from the companion
        mp.expect(r"CMP_KP_CHI = 0\.25", 20)
        assert yaml.safe_load(overlay.read_text())["params"] == {"CMP_KP_CHI": pytest.approx(0.25)}
        # out of range: refused, the value in force is kept, the operator is told why
        mp.send("param set CMP_KP_CHI 7.5")
        mp.expect(r"param refused: CMP_KP_CHI=7\.5 outside 0\.\.2", 20)
        mp.send("param fetch CMP_KP_CHI")
        mp.expect(r"CMP_KP_CHI = 0\.25", 20)
        assert core.controller.config.speed_course.kp_chi == pytest.approx(0.25)
        assert yaml.safe_load(overlay.read_text())["params"] == {"CMP_KP_CHI": pytest.approx(0.25)}
    finally:
        mp.close(graceful=False)  # MAVProxy's own exit takes ~10 s here
        stop.set()
        loop.join(timeout=5)
        app.shutdown()
        sim.pause()
