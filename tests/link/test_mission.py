"""Mission parsing, hashing and the download state machine (real pymavlink frames, no sockets)."""

import math

import pytest

from companion.geo import GeoOrigin
from companion.link.mission import (
    DownloadStatus,
    MissionDownloader,
    MissionError,
    RawMissionItem,
    mission_hash,
    parse_mission,
)
from tests.link.wire import Capture, from_source, identity, mavlink

HOME = (63.4389, 10.3944)
ORIGIN = GeoOrigin(*HOME)


def item(seq, command=16, n=0.0, e=0.0, p1=0.0, p2=0.0, frame=3, lat=None, lon=None):
    if lat is None:
        lat, lon, _ = ORIGIN.to_geodetic(n, e, 0.0)
    return RawMissionItem(seq, frame, command, p1, p2, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)


def home():
    return item(0, frame=0, lat=HOME[0], lon=HOME[1])


def test_parse_waypoints_speeds_and_final_loiter():
    items = [home(), item(1, 178, p2=7.0), item(2, n=100.0, e=50.0, p2=15.0), item(3, n=200.0, e=0.0),
             item(4, 178, p2=-1.0), item(5, n=300.0, e=-20.0), item(6, 17, n=300.0, e=-20.0)]
    pm = parse_mission(items, default_acceptance_m=10.0)
    wps = pm.mission.waypoints
    assert len(wps) == 4 and pm.mission.loiter_at_end and pm.total == 6
    assert wps[0].north_m == pytest.approx(100.0, abs=0.05) and wps[0].east_m == pytest.approx(50.0, abs=0.05)
    assert wps[0].acceptance_radius_m == 15.0 and wps[1].acceptance_radius_m == 10.0
    assert [w.speed_mps for w in wps] == [7.0, 7.0, 7.0, 7.0]  # -1 = no change
    assert pm.origin == GeoOrigin(HOME[0], HOME[1], 0.0)


def test_rtl_at_end_returns_home_and_origin_is_kept():
    other = GeoOrigin(HOME[0] - 0.001, HOME[1])  # a session origin 111 m south of home
    pm = parse_mission([home(), item(1, n=100.0), item(2, 20)], origin=other)
    assert pm.mission.loiter_at_end
    assert pm.mission.waypoints[-1].north_m == pytest.approx(pm.mission.home_north_m)
    assert pm.mission.home_north_m == pytest.approx(111.2, abs=0.5)
    assert pm.mission.waypoints[0].north_m == pytest.approx(211.2, abs=0.5)


@pytest.mark.parametrize("items, match", [
    ([home(), item(1, n=10.0), item(2, 31337)], "item 2: unknown or unsupported mission command 31337"),
    ([home(), item(1, 183)], "item 1: unknown or unsupported mission command 183"),  # DO_SET_SERVO
    ([home(), item(1, lat=95.0, lon=10.0)], r"item 1 \(NAV_WAYPOINT\): impossible coordinates lat=95"),
    ([home(), item(1, lat=63.0, lon=-200.0)], "impossible coordinates"),
    ([home(), item(1, lat=0.0, lon=0.0)], "0,0"),
    ([home(), item(1, lat=64.5, lon=10.3944)], "km from home"),
    ([home(), item(1, n=10.0, frame=1)], "not a global"),
    ([home(), item(1, 178, p2=80.0)], "speed 80 m/s above"),
    ([home(), item(1, 17), item(2, n=5.0)], "after the final loiter"),
    ([item(0, frame=0, lat=0.0, lon=0.0)], r"item 0 \(home\)"),
    ([], "empty mission"),
])
def test_bad_missions_are_rejected_with_the_item_and_reason(items, match):
    with pytest.raises(MissionError, match=match):
        parse_mission(items)


def test_hash_ignores_home_but_sees_every_item_field():
    a = [home(), item(1, n=100.0), item(2, n=200.0)]
    moved_home = [item(0, frame=0, lat=HOME[0] + 0.01, lon=HOME[1])] + a[1:]
    assert mission_hash(a) == mission_hash(moved_home)
    assert mission_hash(a) != mission_hash([home(), item(1, n=100.0), item(2, n=200.5)])
    assert mission_hash(a) != mission_hash([home(), item(1, n=100.0, p2=3.0), item(2, n=200.0)])


def _mission_item_int(it: RawMissionItem, target=(1, 191)):
    return mavlink.MAVLink_mission_item_int_message(target[0], target[1], it.seq, it.frame, it.command, 0, 1,
                                                    it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)


def test_downloader_requests_every_item_retries_and_acks():
    sink = Capture()
    d = MissionDownloader(identity(1, 191, sink), 1, 1, timeout_s=1.0, retries=2)
    items = [home(), item(1, n=100.0), item(2, n=200.0)]
    d.start(0.0)
    [req] = sink.messages()
    assert req.get_type() == "MISSION_REQUEST_LIST" and req.target_system == 1 and req.target_component == 1
    d.tick(1.1)  # lost: retried
    assert [m.get_type() for m in sink.messages()] == ["MISSION_REQUEST_LIST"]
    d.handle(from_source(mavlink.MAVLink_mission_count_message(1, 191, 3, 0)), 1.2)
    [r0] = sink.messages()
    assert r0.get_type() == "MISSION_REQUEST_INT" and r0.seq == 0
    d.handle(from_source(_mission_item_int(items[1])), 1.3)  # out of order: ignored, request stands
    assert sink.messages() == [] and d.busy
    d.handle(from_source(_mission_item_int(items[0]), sysid=255, compid=190), 1.3)  # not the autopilot: ignored
    assert sink.messages() == []
    for i, it in enumerate(items):
        d.handle(from_source(_mission_item_int(it)), 1.4 + i * 0.1)
    sent = sink.messages()
    assert [m.get_type() for m in sent] == ["MISSION_REQUEST_INT", "MISSION_REQUEST_INT", "MISSION_ACK"]
    assert sent[-1].type == 0
    assert d.status is DownloadStatus.DONE and d.items == items


def test_downloader_gives_up_with_a_reason():
    sink = Capture()
    d = MissionDownloader(identity(1, 191, sink), 1, 1, timeout_s=0.5, retries=2)
    d.start(0.0)
    d.handle(from_source(mavlink.MAVLink_mission_count_message(1, 191, 2, 0)), 0.1)
    for t in (0.7, 1.3, 1.9):
        d.tick(t)
    assert d.status is DownloadStatus.FAILED and "MISSION_ITEM_INT 0 after 3 requests" in d.error
    assert len([m for m in sink.messages() if m.get_type() == "MISSION_REQUEST_INT"]) == 3


def test_downloader_denied_by_autopilot():
    d = MissionDownloader(identity(1, 191), 1, 1)
    d.start(0.0)
    d.handle(from_source(mavlink.MAVLink_mission_ack_message(1, 191, 3, 0)), 0.1)  # MAV_MISSION_DENIED
    assert d.status is DownloadStatus.FAILED and "type 3" in d.error
    assert math.isfinite(d.finished_s)
