"""Radar input: motion compensation, the UDP plot format over a real socket, ARPA TTM."""

import math

import numpy as np
import pytest

from companion.sensors.radar import (
    Pose,
    PoseHistory,
    RadarFormatError,
    RadarPlot,
    compensate,
    decode_plots,
    encode_plots,
    parse_ttm,
)
from companion.sensors.readers import UdpDatagramReader
from sitl.radar_emitter import UdpPlotSender


def test_motion_compensation_uses_the_pose_at_each_plot_time():
    poses = PoseHistory()
    for t in np.arange(0.0, 2.41, 0.1):  # own ship north at 10 m/s, turning 10 deg/s
        poses.add(Pose(float(t), 10.0 * t, 0.0, math.radians(10.0 * t)))
    # a fixed object at (500, 100): what the radar sees from the moving, turning ship
    plots = []
    for t in (0.3, 1.7, 2.4):
        n, e, h = 10.0 * t, 0.0, math.radians(10.0 * t)
        rng = math.hypot(500.0 - n, 100.0 - e)
        plots.append(RadarPlot(t, rng, math.atan2(100.0 - e, 500.0 - n) - h))
    scan = compensate(plots, poses, 2.4)
    assert scan.plots_ne == pytest.approx(np.array([[500.0, 100.0]] * 3), abs=1e-6)
    assert list(scan.plot_times_s) == [0.3, 1.7, 2.4]
    with pytest.raises(ValueError, match="outside the pose history"):
        compensate([RadarPlot(3.0, 100.0, 0.0)], poses, 3.0)


def test_plot_datagram_roundtrip_over_udp_and_bad_input():
    reader = UdpDatagramReader(0, host="127.0.0.1")
    port = reader.sock.getsockname()[1]
    plots = [RadarPlot(1.25, 812.3, math.radians(37.25), 0.7), RadarPlot(2.0, 90.0, math.radians(-10.0))]
    sender = UdpPlotSender("127.0.0.1", port)  # the SITL side
    assert sender.send(2.4, plots) == len(encode_plots(2.4, plots))
    got = reader.poll(timeout_s=5.0)
    sender.close()
    reader.close()
    assert len(got) == 1
    scan_time, decoded = decode_plots(got[0][1])
    assert scan_time == 2.4
    assert decoded[0].range_m == 812.3 and decoded[0].intensity == 0.7
    assert decoded[0].bearing_rad == pytest.approx(math.radians(37.25), abs=1e-6)
    assert decoded[1].intensity is None
    for bad, why in ((b"not json", "not JSON"), (b'{"type": "other"}', "type"),
                     (b'{"type": "radar_plots", "version": 1, "scan_time_s": 1, "plots": [{"range_m": 1}]}',
                      "missing")):
        with pytest.raises(RadarFormatError, match=why):
            decode_plots(bad)


def test_ttm_relative_and_true_bearing():
    own = Pose(10.0, 100.0, 50.0, math.radians(90.0))
    t = parse_ttm("$RATTM,01,1.00,0.0,R,10.0,90.0,T,0.5,3.0,N,TGT1,T,,123456.00,A*4E", 10.0, own)
    # 1 nmi dead ahead of an east-heading ship
    assert t.north_m == pytest.approx(100.0, abs=1e-6) and t.east_m == pytest.approx(50.0 + 1852.0)
    assert t.speed_mps == pytest.approx(10 * 1852 / 3600) and t.course_rad == pytest.approx(math.pi / 2)
    assert t.status == "T" and t.number == 1
    with pytest.raises(RadarFormatError):
        parse_ttm("$RATTM,01,1.00,0.0,R,10.0,90.0,T,0.5,3.0,N,TGT1,T,,123456.00,A*00", 10.0, own)
