"""Hostile sensor input over real UDP sockets (issue 17 items 5, 6, 7, 9, 11): floods cost bounded work per
tick and bounded memory with the nearest targets kept, future radar time stamps are rejected instead of
buffered, one MMSI from two places gives two tracks and one report, repeated problems are reported
rate-limited with counts, and only allowed senders are heard."""

from __future__ import annotations

import dataclasses
import logging
import math
import socket

import numpy as np
import pytest
from pyais import encode_dict

from companion.config import CONFIG_DIR, ConfigError, load
from companion.geo import GeoOrigin
from companion.sensors.intake import IntakeConfig, SensorIntake
from companion.sensors.radar import Pose, PoseHistory, RadarPlot, encode_plots
from companion.sensors.readers import SensorInputConfig, UdpDatagramReader, UdpLineReader
from companion.tracking.tracker import Tracker

ORIGIN = GeoOrigin(63.44, 10.40)
VDM = {"talker_id": "AI", "sentence_type": "VDM"}


class Clock:
    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


def _line(mmsi: int, north: float, east: float, second: int = 0) -> str:
    lat, lon = _geodetic(north, east)
    return encode_dict({"type": 1, "mmsi": mmsi, "lat": lat, "lon": lon, "speed": 4.0, "course": 90.0,
                        "second": second % 60}, **VDM)[0]


def _geodetic(north: float, east: float) -> tuple[float, float]:
    """Spherical approximation (fast enough for 10 000 lines; the decoder converts back exactly)."""
    r = 6371000.0
    lat = ORIGIN.lat_deg + math.degrees(north / r)
    return lat, ORIGIN.lon_deg + math.degrees(east / (r * math.cos(math.radians(ORIGIN.lat_deg))))


def no_time_passes() -> float:
    """Work-budget timer of a machine infinitely fast: only the count bounds limit a tick."""
    return 0.0


def _sender(host: str = "127.0.0.1") -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((host, 0))
    return s


def _rig(clock: Clock, intake_cfg: IntakeConfig | None = None, allowed=("127.0.0.0/8",), timer=no_time_passes):
    poses = PoseHistory()
    poses.add(Pose(clock.t - 1.0, 0.0, 0.0, 0.0))
    sent: list[tuple[int, str]] = []
    intake = SensorIntake(intake_cfg or load(CONFIG_DIR / "sensors.yaml", IntakeConfig, section="intake"),
                          Tracker(), poses, status=lambda sev, text: sent.append((sev, text)), timer=timer)
    ais = UdpLineReader(0, "127.0.0.1", clock=clock, allowed_sources=allowed,
                        max_datagrams=intake.cfg.max_datagrams_per_tick)
    radar = UdpDatagramReader(0, "127.0.0.1", clock=clock, allowed_sources=allowed,
                              max_datagrams=intake.cfg.max_datagrams_per_tick)
    intake.readers += [("ais", ais), ("radar", radar)]
    return intake, poses, sent, ais.sock.getsockname(), radar.sock.getsockname()


def test_ten_thousand_ais_targets_cost_bounded_work_per_tick_and_the_near_vessels_stay_tracked():
    clock = Clock()
    intake, poses, sent, ais_addr, _ = _rig(clock)
    cfg = intake.cfg
    rng = np.random.default_rng(1)
    far = rng.uniform(5000.0, 40000.0, 2000) * np.exp(1j * rng.uniform(0, 2 * np.pi, 2000))
    flood = [_line(211000000 + i, z.real, z.imag) for i, z in enumerate(far)] * 5  # 10 000 lines
    near = {257000001 + k: (300.0 + 100.0 * k, 50.0 * k) for k in range(5)}
    tx = _sender()
    per_tick, sizes = [], []
    try:
        for tick in range(200):  # 10 s of 50 ms sensors ticks; the flood: 1000 AIS lines per second
            clock.t += 0.05
            poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
            batch = flood[tick * 50:tick * 50 + 50]
            if tick % 40 == 0:  # the real vessels report every 2 s
                batch = batch + [_line(m, n, e, tick // 20) for m, (n, e) in near.items()]
            for k in range(0, len(batch), 25):  # 25 NMEA lines per datagram, as receivers send them
                tx.sendto("\r\n".join(batch[k:k + 25]).encode(), ais_addr)
            done = intake.drain(clock.t, ORIGIN)
            per_tick.append(done.get("ais", 0))
            sizes.append((len(intake.nmea_queue), len(intake.tracker.ais)))
    finally:
        tx.close()
        intake.close()
    assert max(per_tick) <= cfg.max_ais_per_tick  # bounded work per tick
    assert max(q for q, _ in sizes) <= cfg.nmea_queue_max  # bounded queue
    cap = intake.tracker.config.limits.max_ais_targets
    assert max(n for _, n in sizes) <= cap * 1.25 + 1  # bounded target store
    tracks = intake.tracker.tracks(clock.t)
    assert len(tracks) == cap
    assert set(near) <= {t.mmsi for t in tracks}  # the nearest are kept
    kept_far = np.array([math.hypot(t.north_m, t.east_m) for t in tracks if t.mmsi not in near])
    assert intake.tracker.ais_stats.evicted > 0 and kept_far.max() < np.percentile(np.abs(far), 40)
    assert intake.counts["ais_nmea"] == 10000 + 25 - intake.decoder.stats["duplicate"]
    assert len(sent) <= 3  # no STATUSTEXT per target


def test_a_tick_stops_taking_work_when_its_time_budget_is_spent():
    clock = Clock()
    ticks = iter(range(10**9))
    intake, poses, sent, ais_addr, _ = _rig(clock, timer=lambda: next(ticks) * 1e-3)  # 1 ms per timer read
    tx = _sender()
    try:
        for k in range(0, 300, 25):
            tx.sendto("\n".join(_line(240000000 + i, 6000.0, 0.0) for i in range(k, k + 25)).encode(), ais_addr)
        clock.t += 0.05
        done = intake.drain(clock.t, ORIGIN)
    finally:
        tx.close()
        intake.close()
    # 10 ms budget, the timer read at the start and after every 16 entries: 1 ms each, so 16 * 10 entries
    assert done["ais"] == 16 * 10 < intake.cfg.max_ais_per_tick
    assert len(intake.nmea_queue) == 300 - done["ais"]  # the rest waits for the next tick


def _flood_with_small_queue(clock, n_lines):
    cfg = dataclasses.replace(IntakeConfig(), nmea_queue_max=100, max_ais_per_tick=20, report_interval_s=10.0)
    intake, poses, sent, ais_addr, _ = _rig(clock, cfg)
    tx = _sender()
    lines = [_line(230000000 + i, 6000.0 + i, 0.0) for i in range(n_lines)]
    try:
        for k in range(0, n_lines, 20):
            tx.sendto("\n".join(lines[k:k + 20]).encode(), ais_addr)
        for _ in range(30):  # 3 s of ticks
            clock.t += 0.1
            intake.drain(clock.t, ORIGIN)
    finally:
        tx.close()
        intake.close()
    return intake, sent


def test_a_full_queue_drops_the_oldest_counts_it_and_reports_it_once_per_interval():
    clock = Clock()
    intake, sent = _flood_with_small_queue(clock, 400)
    assert intake.nmea_queue.dropped == 400 - 100  # all read in the first tick into a queue of 100
    assert intake.counts["nmea_dropped"] == intake.nmea_queue.dropped
    assert intake.counts["ais_nmea"] == 100
    seen = {r.mmsi for r in intake.tracker.ais.values()}
    assert seen == {230000000 + i for i in range(300, 400)}  # the newest survive, the oldest went
    drops = [text for _, text in sent if "dropped (queue full)" in text]
    assert drops == ["sensors: 300 NMEA AIS lines dropped (queue full)"]


def test_radar_scans_stamped_in_the_future_are_rejected_not_buffered_and_later_scans_still_track():
    clock = Clock(1000.0)
    intake, poses, sent, _, radar_addr = _rig(clock)
    tx = _sender()
    queue_sizes = []
    try:
        for k in range(300):  # 12 s: future-stamped scans at 25 per second
            clock.t += 0.04
            poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
            t_future = clock.t + 3600.0
            tx.sendto(encode_plots(t_future, [RadarPlot(t_future, 500.0 + k, 0.3)] * 50), radar_addr)
            intake.drain(clock.t, ORIGIN)
            queue_sizes.append(len(intake.radar_queue))
        for k in range(12):  # then honest scans of one vessel, 2.4 s apart
            t = clock.t + 2.4
            while clock.t < t:
                clock.t += 0.05
                poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
                intake.drain(clock.t, ORIGIN)
            tx.sendto(encode_plots(clock.t, [RadarPlot(clock.t - 0.1, 800.0 + 2.4 * k, 0.0)]), radar_addr)
        for _ in range(3):
            clock.t += 0.05
            poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
            intake.drain(clock.t, ORIGIN)
    finally:
        tx.close()
        intake.close()
    assert max(queue_sizes) <= 1  # nothing waits: rejected on arrival
    assert intake.counts["radar_rejected_time"] == 300
    assert intake.counts["radar_scans"] == 12
    tracks = intake.tracker.tracks(clock.t)
    assert len(tracks) == 1 and tracks[0].north_m == pytest.approx(800.0 + 2.4 * 11, abs=15.0)
    rejected = [text for _, text in sent if "time stamp implausible" in text]
    assert 2 <= len(rejected) <= 3 and "in the future" in rejected[0]  # 12 s, one report per 10 s


def test_a_scan_without_its_pose_waits_boundedly_then_is_dropped():
    clock = Clock(50.0)
    cfg = dataclasses.replace(IntakeConfig(), radar_queue_max=4)
    intake, poses, sent, _, radar_addr = _rig(clock, cfg)
    tx = _sender()
    try:
        for _ in range(10):  # the pose stream has stopped: plots newer than the newest pose
            clock.t += 0.5
            tx.sendto(encode_plots(clock.t, [RadarPlot(clock.t, 300.0, 0.0)]), radar_addr)
            intake.drain(clock.t, ORIGIN)
            assert len(intake.radar_queue) <= 4
    finally:
        tx.close()
        intake.close()
    assert intake.counts["radar_no_pose"] + intake.counts["radar_dropped"] >= 6
    assert intake.counts["radar_scans"] == 0


def test_malformed_radar_datagrams_give_one_warning_per_interval_with_the_count(caplog):
    clock = Clock()
    cfg = load(CONFIG_DIR / "sensors.yaml", IntakeConfig, section="intake")
    intake = SensorIntake(cfg, Tracker(), PoseHistory(), timer=lambda: 0.0)  # no status sink: the log only;
    # a work budget that never runs out: what is counted must not depend on the machine's load
    reader = UdpDatagramReader(0, "127.0.0.1", clock=clock)
    intake.readers.append(("radar", reader))
    tx = _sender()
    caplog.set_level(logging.WARNING, logger="companion.sensors.intake")
    try:
        for _ in range(600):  # 60 s at 10 Hz, 10 bad datagrams per tick (the 35 000 lines a minute of issue 17)
            for _ in range(10):
                tx.sendto(b'{"type": "radar_plots", "version": 1, "scan_time_s": "x"}', reader.sock.getsockname())
            clock.t += 0.1
            intake.drain(clock.t, ORIGIN)
    finally:
        tx.close()
        intake.close()
    lines = [r.getMessage() for r in caplog.records if "radar datagrams rejected" in r.getMessage()]
    assert 6 <= len(lines) <= 7  # first at once, then one per 10 s
    assert lines[0].startswith("sensors: 10 radar datagrams rejected: ")  # the first tick's, with the reason
    counted = sum(int(x.split()[1]) for x in lines)
    assert counted + intake._unreported["radar_rejected_format"] == intake.counts["radar_rejected_format"]
    # every datagram accounted for: rejected, or dropped from the bounded queue if a tick ran out of budget
    assert intake.counts["radar_rejected_format"] + intake.radar_queue.dropped + len(intake.radar_queue) == 6000


def test_one_mmsi_from_two_places_over_udp_gives_two_tracks_and_a_rate_limited_report():
    clock = Clock()
    intake, poses, sent, ais_addr, _ = _rig(clock)
    tx = _sender()
    try:
        for k in range(40):  # 20 s: the 330 m vessel and the 2.3 km one both transmit MMSI 257999999
            clock.t += 0.5
            poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
            n, e = (330.0 + 2.0 * k, 0.0) if k % 2 else (2330.0, 500.0 + 2.0 * k)
            tx.sendto(_line(257999999, n, e, second=k).encode(), ais_addr)
            intake.drain(clock.t, ORIGIN)
    finally:
        tx.close()
        intake.close()
    tracks = intake.tracker.tracks(clock.t)
    assert sorted(round(t.north_m, -2) for t in tracks) == [400.0, 2300.0]
    assert {t.mmsi for t in tracks} == {257999999}
    conflict = [text for _, text in sent if "MMSI 257999999" in text]
    assert 2 <= len(conflict) <= 3 and "kept as separate tracks" in conflict[0]  # 20 s, one per 10 s
    assert intake.tracker.ais_stats.mmsi_conflicts == 1
    assert intake.decoder.stats["out_of_order"] == 0  # the two transmitters' seconds do not reject each other


def test_udp_inputs_bind_loopback_and_hear_only_allowed_senders():
    assert SensorInputConfig().bind_host == "127.0.0.1"
    shipped = load(CONFIG_DIR / "sensors.yaml", SensorInputConfig, section="inputs")
    assert shipped.bind_host == "127.0.0.1" and shipped.allowed_sources == ("127.0.0.0/8",)
    clock = Clock()
    intake, poses, sent, ais_addr, _ = _rig(clock, allowed=("127.0.0.2/32",))
    assert ais_addr[0] == "127.0.0.1"
    good, bad = _sender("127.0.0.2"), _sender("127.0.0.1")
    try:
        for k in range(50):
            good.sendto(_line(257000100, 400.0, 0.0, second=k).encode(), ais_addr)
            bad.sendto(_line(257000666, 100.0, 0.0, second=k).encode(), ais_addr)
            clock.t += 0.2
            poses.add(Pose(clock.t, 0.0, 0.0, 0.0))
            intake.drain(clock.t, ORIGIN)
    finally:
        good.close()
        bad.close()
        intake.close()
    assert {t.mmsi for t in intake.tracker.tracks(clock.t)} == {257000100}
    assert intake.counts["sender_rejected"] == 50
    reports = [text for _, text in sent if "senders not allowed" in text]
    assert reports and "127.0.0.1" in reports[0] and len(reports) <= 2  # 10 s: at once, then after 10 s


@pytest.mark.parametrize("inputs, key", [({"allowed_sources": ["10.0.0.0/33"]}, "inputs"),
                                         ({"bind_host": "localhost:1"}, "inputs")])
def test_bad_addresses_in_the_sensor_inputs_are_config_errors(tmp_path, inputs, key):
    import yaml

    path = tmp_path / "sensors.yaml"
    path.write_text(yaml.safe_dump({"inputs": inputs}))
    with pytest.raises(ConfigError, match=f"{path}.*'{key}[.']"):
        load(path, SensorInputConfig, section="inputs")
