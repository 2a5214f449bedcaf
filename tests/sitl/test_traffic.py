"""SITL traffic, AIS and radar emitters, and the track publisher."""

import math

import numpy as np
import pytest

from companion.config import ConfigError
from companion.geo import GeoOrigin
from companion.sensors.ais import AisNmeaDecoder
from companion.state import Track
from companion.tracking.publish import PSEUDO_MMSI_BASE, TrackPublisher
from sitl.ais_emitter import AisEmitter, AisEmitterConfig, mavlink_emitter, report_interval_s
from sitl.radar_emitter import OwnPose, RadarEmitter, RadarEmitterConfig
from sitl.traffic import Traffic, load_vessels

ORIGIN = GeoOrigin(63.44, 10.40)
SCENARIO = [
    {"name": "ferry", "mmsi": 257000001, "ais_class": "A", "north_m": 0, "east_m": 0, "course_deg": 0,
     "speed_mps": 5, "manoeuvres": [{"time_s": 20, "course_deg": 90}, {"time_s": 40, "speed_mps": 2}]},
    {"name": "rib", "ais_class": "none", "north_m": 0, "east_m": 0, "speed_mps": 8,
     "route": [[0, 400], [400, 400]]},
]


def test_constant_velocity_manoeuvres_and_route():
    traffic = Traffic(load_vessels(SCENARIO))
    ferry, rib = traffic.advance_to(20.0)
    assert ferry.north_m == pytest.approx(100.0, abs=1e-6) and ferry.east_m == pytest.approx(0.0, abs=1e-9)
    ferry, rib = traffic.advance_to(35.0)
    assert math.degrees(ferry.course_rad) == pytest.approx(90.0)  # 10 deg/s turn done in 9 s
    ferry, rib = traffic.advance_to(60.0)
    assert ferry.speed_mps == pytest.approx(2.0)  # 0.5 m/s^2 from 5 to 2 m/s in 6 s
    ferry, rib = traffic.advance_to(99.0)
    assert 300.0 < rib.north_m < 400.0 and rib.east_m == pytest.approx(400.0, abs=25.0)  # second leg, north
    assert abs(math.degrees(rib.course_rad)) < 15.0
    with pytest.raises(ConfigError, match="traffic\\[0\\].speed_mps"):
        load_vessels([{"name": "x", "ais_class": "none", "speed_mps": -1}])
    with pytest.raises(ConfigError, match="mmsi"):
        load_vessels([{"name": "x", "ais_class": "A"}])


def test_ais_report_intervals_and_emitter_through_the_decoder():
    assert report_interval_s("A", 5.0, False) == 10.0 and report_interval_s("A", 5.0, True) == pytest.approx(10 / 3)
    assert report_interval_s("A", 10.0, False) == 6.0 and report_interval_s("A", 13.0, False) == 2.0
    assert report_interval_s("B", 5.0, False) == 30.0 and report_interval_s("B", 0.5, False) == 180.0
    traffic = Traffic(load_vessels(SCENARIO[:1]))
    emitter = AisEmitter(ORIGIN, AisEmitterConfig(drop_probability=0.0), seed=1)
    decoder = AisNmeaDecoder(ORIGIN)
    reports = []
    for t in np.arange(0.0, 15.0, 0.1):
        truths = traffic.advance_to(float(t))
        for tx in emitter.step(float(t), truths):
            assert 0.1 <= tx.rx_time_s - tx.tx_time_s <= 0.8
            for line in tx.nmea:
                reports += decoder.feed(line, tx.rx_time_s)
    assert len(reports) == 2  # at ~0 s and ~10 s
    assert reports[1].north_m == pytest.approx(traffic.vessels[0].truth.north_m - 5.0 * (15.0 - reports[1].time_s),
                                               abs=6.0)
    assert reports[1].length_m == 10.0 and decoder.stats["static"] == 1


def test_mavlink_emitter_builds_ais_vessel_messages():
    traffic = Traffic(load_vessels(SCENARIO))
    fn = mavlink_emitter(traffic, AisEmitter(ORIGIN, AisEmitterConfig(drop_probability=0.0), seed=2))
    msgs = [m for t in np.arange(0.0, 12.0, 0.5) for m in fn(float(t), None)]
    assert [m.get_type() for m in msgs] == ["AIS_VESSEL", "AIS_VESSEL"]
    assert msgs[0].MMSI == 257000001 and msgs[0].velocity == 500


def test_radar_emitter_detection_probability_and_clutter_rate():
    cfg = RadarEmitterConfig(detection_probability=0.8, clutter_density_per_m2=2e-6)
    emitter = RadarEmitter(cfg, seed=5)
    traffic = Traffic(load_vessels([{"name": "t", "ais_class": "none", "north_m": 500, "east_m": 0,
                                     "speed_mps": 0}]))
    hits, clutter = 0, 0
    n = 300
    for k in range(n):
        plots = emitter.scan(k * 2.4, OwnPose(k * 2.4, 0.0, 0.0, 0.0), traffic.truths)
        near = [p for p in plots if abs(p.range_m - 500) < 30 and abs(p.bearing_rad) < 0.06]
        hits += len(near) >= 1
        clutter += len(plots) - len(near)
    assert hits / n == pytest.approx(0.8, abs=0.06)
    expected = 2e-6 * math.pi * (1500**2 - 20**2)
    assert clutter / n == pytest.approx(expected, rel=0.1)


def test_publisher_rate_limits_and_fills_fields():
    pub = TrackPublisher(ORIGIN)
    tracks = [Track(1, 0.0, 100.0, 0.0, 0.0, 5.0, source="radar"),
              Track(2, 0.0, 0.0, 100.0, 5.0, 0.0, mmsi=257000001, source="fused"),
              Track(3, 0.0, 0.0, 0.0, 0.0, 0.0, status="tentative")]
    first = pub.due(tracks, 0.0)
    assert [n for n, _ in first] == ["AIS_VESSEL", "ADSB_VEHICLE"] * 2
    ais = dict(first[0][1])
    assert ais["MMSI"] == PSEUDO_MMSI_BASE + 1 and ais["COG"] == 9000 and ais["velocity"] == 500
    assert first[2][1]["MMSI"] == 257000001 and first[3][1]["ICAO_address"] == 257000001
    assert pub.due(tracks, 1.0) == []  # within the 2 s period
    assert len(pub.due(tracks, 2.0)) == 4
    from pymavlink.dialects.v20 import common as mavlink

    from companion.tracking.publish import encode

    mav = mavlink.MAVLink(None)
    for name, fields in first:
        msg = encode(mav, name, fields)
        assert msg.get_type() == name
        assert len(msg.pack(mav)) > 20


def test_shadowing_polar_noise_and_shipped_config():
    from companion.config import CONFIG_DIR, load
    from companion.tracking.config import load_tracking_config

    cfg = load(CONFIG_DIR / "sensors.yaml", RadarEmitterConfig, section="radar_sim")
    assert cfg == RadarEmitterConfig()  # the shipped file states the defaults (Paper D r, T)
    assert load(CONFIG_DIR / "sensors.yaml", AisEmitterConfig, section="ais_sim") == AisEmitterConfig()
    from companion.sensors.readers import SensorInputConfig

    assert load(CONFIG_DIR / "sensors.yaml", SensorInputConfig, section="inputs") == SensorInputConfig()
    tcfg = load_tracking_config()
    assert (tcfg.ncv.process_noise_std_mps2, tcfg.ncv.measurement_noise_std_m, tcfg.ncv.scan_period_s,
            tcfg.retrodiction.window_scans) == (0.5, 6.86, 2.4, 5)
    specs = load_vessels([{"name": "big", "ais_class": "none", "north_m": 300, "east_m": 0, "speed_mps": 0,
                           "length_m": 60},
                          {"name": "hidden", "ais_class": "none", "north_m": 900, "east_m": 5, "speed_mps": 0}])
    shadow = RadarEmitter(RadarEmitterConfig(shadowing=True, detection_probability=1.0,
                                             clutter_density_per_m2=0.0, noise_model="polar"), seed=1)
    plots = shadow.scan(0.0, OwnPose(0.0, 0.0, 0.0, 0.0), Traffic(specs).truths)
    assert len(plots) == 1 and plots[0].range_m == pytest.approx(300.0, abs=30.0)
    clear = RadarEmitter(RadarEmitterConfig(detection_probability=1.0, clutter_density_per_m2=0.0), seed=1)
    assert len(clear.scan(0.0, OwnPose(0.0, 0.0, 0.0, 0.0), Traffic(specs).truths)) == 2


def test_ais_emitter_drops_and_is_seeded():
    specs = load_vessels([{"name": f"v{i}", "mmsi": 257000100 + i, "ais_class": "A", "north_m": 100 * i,
                           "speed_mps": 5} for i in range(5)])

    def transmissions(seed, drop):
        traffic = Traffic(specs)
        emitter = AisEmitter(ORIGIN, AisEmitterConfig(drop_probability=drop), seed=seed)
        return [(round(tx.rx_time_s, 6), tx.mmsi, tx.nmea) for t in np.arange(0.0, 300.0, 0.5)
                for tx in emitter.step(float(t), traffic.advance_to(float(t)))]

    full = transmissions(1, 0.0)
    half = transmissions(1, 0.5)
    assert len(full) == 5 * (30 + 1)  # one position report every 10 s plus one static (type 5) each
    assert len(half) == pytest.approx(len(full) / 2, rel=0.2)
    assert transmissions(2, 0.5) == transmissions(2, 0.5)  # same seed, same stream
