"""AIS decoding: NMEA (pyais) with a dirty stream, and MAVLink AIS_VESSEL fields."""

import math

import pytest
from pyais import encode_dict

from companion.geo import GeoOrigin
from companion.sensors.ais import AisNmeaDecoder, from_ais_vessel

ORIGIN = GeoOrigin(63.44, 10.40)
VDM = {"talker_id": "AI", "sentence_type": "VDM"}


def _pos(mmsi, north, east, second, mtype=1, speed_kn=9.7, course=45.0):
    lat, lon, _ = ORIGIN.to_geodetic(north, east, 0.0)
    return encode_dict({"type": mtype, "mmsi": mmsi, "lat": lat, "lon": lon, "speed": speed_kn,
                        "course": course, "heading": 44, "second": second}, **VDM)


def _corrupt(line):
    body, cs = line.rsplit("*", 1)
    return body + "*" + ("00" if cs != "00" else "01")


def test_dirty_stream_decodes_what_is_valid_and_reports_the_rest():
    dec = AisNmeaDecoder(ORIGIN)
    static = encode_dict({"type": 5, "mmsi": 257000001, "shipname": "FERRY", "to_bow": 20, "to_stern": 10,
                          "to_port": 4, "to_starboard": 4}, **VDM, seq_id=3)
    assert len(static) == 2  # multi-fragment
    b_static_a = encode_dict({"type": 24, "mmsi": 257000002, "partno": 0, "shipname": "RIB"}, **VDM)
    b_static_b = encode_dict({"type": 24, "mmsi": 257000002, "partno": 1, "to_bow": 3, "to_stern": 3,
                              "to_port": 1, "to_starboard": 1}, **VDM)
    stream = [
        (0.0, static[0]),
        (0.1, _pos(257000001, 100.0, 200.0, second=10)[0]),  # interleaved between fragments
        (0.2, static[1]),
        (1.0, _corrupt(_pos(257000001, 110.0, 210.0, second=11)[0])),  # checksum error
        (1.5, "!AIVDM,1,1,,A,garbage"),  # malformed
        (2.0, encode_dict({"type": 4, "mmsi": 2570000}, **VDM)[0]),  # base station: unused type
        (3.0, _pos(257000001, 130.0, 230.0, second=13)[0]),
        (3.1, _pos(257000001, 130.0, 230.0, second=13)[0]),  # duplicate (second receiver)
        (4.0, _pos(257000001, 120.0, 220.0, second=12)[0]),  # out of order (older second)
        (5.0, b_static_a[0]),
        (5.1, b_static_b[0]),
        (6.0, _pos(257000002, -50.0, 40.0, second=6, mtype=18, speed_kn=5.0, course=90.0)[0]),
        (7.0, "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"),  # not AIS at all
        (8.0, static[0]),  # a first fragment whose second part never comes
        (20.0, ""),
    ]
    reports = []
    for t, line in stream:
        reports += dec.feed(line, t)
    assert [(r.mmsi, r.time_s) for r in reports] == [(257000001, 0.1), (257000001, 3.0), (257000002, 6.0)]
    first = reports[0]
    assert first.north_m == pytest.approx(100.0, abs=1.0) and first.east_m == pytest.approx(200.0, abs=1.0)
    assert first.sog_mps == pytest.approx(9.7 * 1852 / 3600, abs=0.01)
    assert first.cog_rad == pytest.approx(math.radians(45.0), abs=1e-3)
    assert first.ais_class == "A"
    # static type 5 (two fragments) completed after the first position report; merged into the later one
    assert reports[1].length_m == 30.0 and reports[1].width_m == 8.0 and reports[1].name == "FERRY"
    rib = reports[2]
    assert rib.ais_class == "B" and rib.msg_type == 18 and rib.length_m == 6.0 and rib.name == "RIB"
    assert rib.cog_rad == pytest.approx(math.pi / 2, abs=1e-3)
    s = dec.stats
    assert s["checksum"] == 1 and s["duplicate"] == 1 and s["out_of_order"] == 1
    assert s["unknown_type"] == 1 and dec.unknown_types[4] == 1
    assert s["malformed"] == 2  # garbage and the GGA sentence
    assert s["fragment_timeout"] == 1
    assert {i.kind for i in dec.issues} >= {"checksum", "duplicate", "out_of_order", "unknown_type", "malformed"}


def test_class_b_type_19_and_own_ship_vdo():
    dec = AisNmeaDecoder(ORIGIN)
    lat, lon, _ = ORIGIN.to_geodetic(10.0, 20.0, 0.0)
    lines = encode_dict({"type": 19, "mmsi": 257000009, "lat": lat, "lon": lon, "speed": 3.0, "course": 180.0,
                         "heading": 511, "shipname": "SAIL", "to_bow": 5, "to_stern": 4, "to_port": 1,
                         "to_starboard": 2}, **VDM)
    reports = [r for i, line in enumerate(lines) for r in dec.feed(line, float(i))]
    assert len(reports) == 1
    r = reports[0]
    assert r.ais_class == "B" and r.length_m == 9.0 and r.width_m == 3.0 and r.heading_rad is None
    own = encode_dict({"type": 1, "mmsi": 257999999, "lat": lat, "lon": lon, "speed": 1.0, "course": 0.0},
                      talker_id="AI", sentence_type="VDO")
    assert dec.feed(own[0], 5.0) == []
    assert dec.own_ship is not None and dec.own_ship.mmsi == 257999999


def test_ais_vessel_fields_from_dict_and_pymavlink():
    from pymavlink.dialects.v20 import common as mavlink

    lat, lon, _ = ORIGIN.to_geodetic(300.0, -100.0, 0.0)
    fields = {"MMSI": 257000005, "lat": int(lat * 1e7), "lon": int(lon * 1e7), "COG": 27000, "heading": 27100,
              "velocity": 500, "turn_rate": 0, "navigational_status": 0, "type": 60, "dimension_bow": 10,
              "dimension_stern": 5, "dimension_port": 2, "dimension_starboard": 3, "callsign": b"LA1",
              "name": b"BOAT", "tslc": 2, "flags": 2 | 4 | 64}
    mav = mavlink.MAVLink(None)
    msg = mavlink.MAVLink_ais_vessel_message(**fields)
    for source in (fields, msg):
        r = from_ais_vessel(source, 10.0, ORIGIN)
        assert r.mmsi == 257000005 and r.time_s == 8.0
        assert r.north_m == pytest.approx(300.0, abs=0.5) and r.east_m == pytest.approx(-100.0, abs=0.5)
        assert r.sog_mps == 5.0 and r.cog_rad == pytest.approx(-math.pi / 2)
        assert r.length_m == 15.0 and r.width_m == 5.0 and r.name == "BOAT"
    assert mav is not None
    no_vel = dict(fields, flags=0)
    assert from_ais_vessel(no_vel, 10.0, ORIGIN).sog_mps is None
    with pytest.raises(ValueError, match="position not available"):
        from_ais_vessel(dict(fields, lat=2**31 - 1), 10.0, ORIGIN)


def test_nmea_over_udp_from_the_emitter_to_the_decoder():
    import time

    from companion.sensors.readers import UdpLineReader
    from sitl.ais_emitter import AisEmitter, AisEmitterConfig, UdpNmeaSender
    from sitl.traffic import Traffic, load_vessels

    reader = UdpLineReader(0, host="127.0.0.1")
    sender = UdpNmeaSender("127.0.0.1", reader.sock.getsockname()[1])
    traffic = Traffic(load_vessels([{"name": "b", "mmsi": 257000004, "ais_class": "B", "north_m": 50,
                                     "east_m": 60, "course_deg": 30, "speed_mps": 3}]))
    emitter = AisEmitter(ORIGIN, AisEmitterConfig(drop_probability=0.0), seed=3)
    assert emitter.step(1.0, traffic.advance_to(1.0)) == []  # in flight (latency 0.1-0.8 s)
    sent = sender.send(emitter.step(2.0, traffic.advance_to(2.0)))
    assert sent == 3  # type 18 + type 24 parts A and B
    dec = AisNmeaDecoder(ORIGIN)
    reports, deadline = [], time.monotonic() + 10.0
    received = 0
    while received < sent and time.monotonic() < deadline:
        for rx, line in reader.poll(timeout_s=0.5):
            received += 1
            reports += dec.feed(line, rx)
    sender.close()
    reader.close()
    assert received == sent
    assert [r.mmsi for r in reports] == [257000004]
    # position of the transmit time (1 s): 50 m + 3 m/s * cos(30 deg) * 1 s
    assert reports[0].north_m == pytest.approx(52.6, abs=1.0) and reports[0].ais_class == "B"
