"""The tracker the COLAV layers use: radar PDAF bank + AIS fusion -> Tracks.

Usage (pure; the caller owns the clock)::

    tracker = Tracker(load_tracking_config())
    tracker.update_radar(scan)        # RadarScan in NED (companion.sensors.radar makes them)
    tracker.update_ais(report)        # AisReport (companion.sensors.ais makes them)
    tracks = tracker.tracks(t)        # tuple[Track, ...] predicted to t
    tracker.tracks(t, retrodiction=False)   # raw PDAF states instead of Paper D eqs. 5-9

Track.source is "radar", "ais" or "fused"; Track.mmsi is set once the
vessel was associated with AIS (and kept when its AIS goes silent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from companion.state import Track
from companion.tracking.config import TrackingConfig
from companion.tracking.fusion import KEEP_FACTOR, AisTarget, assign, association_cost, fuse
from companion.tracking.manager import CONFIRMED, RadarTrack, ScanStats, TrackManager
from companion.tracking.measurements import AisReport, RadarScan
from companion.tracking.ncv_kf import TO_TRACK_ORDER


@dataclass(frozen=True)
class AisIngestStats:
    accepted: int = 0
    out_of_order: int = 0


class Tracker:
    """Radar + AIS multi-target tracker (Paper D PDAF, retrodiction, fusion)."""

    def __init__(self, config: TrackingConfig | None = None):
        self.config = config or TrackingConfig()
        self.manager = TrackManager(self.config)
        self.ais: dict[int, AisTarget] = {}
        self._radar_vessel_id: dict[int, int] = {}  # radar key -> public vessel id (after a merge with AIS)
        self._radar_mmsi: dict[int, int] = {}  # radar key -> MMSI remembered after association
        self._radar_dims: dict[int, tuple] = {}  # radar key -> (length, width) from AIS static data
        self._ais_accepted = 0
        self._ais_out_of_order = 0
        self.time_s: float | None = None

    # ---- inputs -------------------------------------------------------------------------------
    def update_radar(self, scan: RadarScan) -> ScanStats:
        """One motion-compensated radar scan (time order)."""
        stats = self.manager.update(scan)
        self._advance(scan.time_s)
        live = set(self.manager.tracks)
        for mapping in (self._radar_vessel_id, self._radar_mmsi, self._radar_dims):
            for key in [k for k in mapping if k not in live]:
                del mapping[key]
        for target in self.ais.values():
            if target.radar_key is not None and target.radar_key not in live:
                target.radar_key = None
        self._associate(scan.time_s)
        return stats

    def update_ais(self, report: AisReport) -> bool:
        """One AIS report; returns False (and counts it) if older than the last one of that MMSI."""
        target = self.ais.get(report.mmsi)
        if target is not None and report.time_s < target.report.time_s:
            self._ais_out_of_order += 1
            return False
        if target is None:
            self.ais[report.mmsi] = AisTarget(report.mmsi, report, first_s=report.time_s)
        else:
            target.report = _merge_static(report, target.report)
        self._ais_accepted += 1
        self._advance(report.time_s)
        self._associate(report.time_s)
        return True

    @property
    def ais_stats(self) -> AisIngestStats:
        return AisIngestStats(self._ais_accepted, self._ais_out_of_order)

    def _advance(self, time_s: float) -> None:
        self.time_s = time_s if self.time_s is None else max(self.time_s, time_s)
        timeout = self.config.fusion.ais_timeout_s
        for mmsi in [m for m, t in self.ais.items() if self.time_s - t.report.time_s > timeout]:
            del self.ais[mmsi]

    # ---- association ----------------------------------------------------------------------------
    def _associate(self, time_s: float) -> None:
        cfg = self.config.fusion
        q = self.config.ncv.process_noise_std_mps2
        radar = self.manager.confirmed()
        fresh = [a for a in self.ais.values() if time_s - a.report.time_s <= cfg.ais_fresh_s]
        fresh_mmsi = {a.mmsi for a in fresh}
        for a in self.ais.values():
            if a.mmsi not in fresh_mmsi:
                a.radar_key = None
        if not radar or not fresh:
            for a in fresh:
                a.radar_key = None
            return
        xr = [self.manager.output_state(t, time_s, retrodiction=False)[0] for t in radar]
        xa = [a.state(time_s, cfg, q)[0] for a in fresh]
        keys = [t.key for t in radar]
        cost = np.full((len(fresh), len(radar)), np.inf)
        for i, a in enumerate(fresh):
            has_v = a.report.velocity_ne is not None
            for j in range(len(radar)):
                factor = KEEP_FACTOR if a.radar_key == keys[j] else 1.0
                c = association_cost(xr[j], xa[i], cfg, factor, has_v)
                # an existing pair is preferred over a new one of similar quality
                cost[i, j] = c - 1.0 if (a.radar_key == keys[j] and np.isfinite(c)) else c
        for a in fresh:
            a.radar_key = None
        for i, j in assign(cost):
            self._pair(fresh[i], radar[j])

    def _pair(self, target: AisTarget, track: RadarTrack) -> None:
        target.radar_key = track.key
        self._radar_mmsi[track.key] = target.mmsi
        radar_id = self._radar_vessel_id.get(track.key, track.track_id)
        vessel_id = radar_id if target.vessel_id is None else min(radar_id, target.vessel_id)
        for key, other in self.manager.tracks.items():
            if key != track.key and self._radar_vessel_id.get(key, other.track_id) == vessel_id:
                vessel_id = radar_id  # that id is carried by another live radar track
            if key != track.key and self._radar_mmsi.get(key) == target.mmsi:
                del self._radar_mmsi[key]  # the MMSI moved to this radar track
        target.vessel_id = vessel_id
        self._radar_vessel_id[track.key] = vessel_id
        if target.report.length_m is not None:
            self._radar_dims[track.key] = (target.report.length_m, target.report.width_m)
        for other in self.ais.values():  # the MMSI moved to this radar track
            if other is not target and other.radar_key == track.key:
                other.radar_key = None

    # ---- output ---------------------------------------------------------------------------------
    def tracks(self, time_s: float, retrodiction: bool | None = None, include_tentative: bool = False
               ) -> tuple[Track, ...]:
        """All targets predicted to ``time_s`` (constant velocity).

        ``retrodiction`` None uses the config switch (Paper D: on for COLAV).
        """
        retro = self.config.retrodiction.enabled if retrodiction is None else retrodiction
        cfg = self.config.fusion
        q = self.config.ncv.process_noise_std_mps2
        by_key = {a.radar_key: a for a in self.ais.values() if a.radar_key is not None}
        out: list[Track] = []
        for track in self.manager.tracks.values():
            if track.status != CONFIRMED and not include_tentative:
                continue
            x, p = self.manager.output_state(track, time_s, retro)
            source, (length, width) = "radar", self._radar_dims.get(track.key, (None, None))
            ais = by_key.get(track.key)
            if ais is not None:
                xa, pa = ais.state(time_s, cfg, q)
                x, p = fuse(x, p, xa, pa)
                source, length, width = "fused", ais.report.length_m, ais.report.width_m
            vessel_id = self._radar_vessel_id.get(track.key, track.track_id)
            out.append(_make_track(vessel_id if vessel_id is not None else -track.key, time_s, x, p,
                                   self._radar_mmsi.get(track.key), source, track.status,
                                   time_s - track.created_s, length, width))
        remembered = {mmsi: key for key, mmsi in self._radar_mmsi.items()}
        for ais in self.ais.values():
            if ais.radar_key is not None:
                continue
            key = remembered.get(ais.mmsi)
            if key is not None:
                xa = ais.state(time_s, cfg, q)[0]
                xr = self.manager.output_state(self.manager.tracks[key], time_s, retro)[0]
                if (time_s - ais.report.time_s > cfg.ais_fresh_s
                        or math.hypot(xa[0] - xr[0], xa[2] - xr[2]) < 2.0 * cfg.gate_position_m):
                    continue  # the radar track carries this vessel (its id and MMSI)
                # fresh AIS far from the radar track that had its MMSI: the MMSI goes with the AIS
                del self._radar_mmsi[key]
                if ais.vessel_id == self._radar_vessel_id.get(key):
                    ais.vessel_id = None
            if ais.vessel_id is None:
                ais.vessel_id = self.manager.next_public_id()
            x, p = ais.state(time_s, cfg, q)
            out.append(_make_track(ais.vessel_id, time_s, x, p, ais.mmsi, "ais", CONFIRMED,
                                   time_s - ais.first_s, ais.report.length_m, ais.report.width_m))
        return tuple(sorted(out, key=lambda t: t.track_id))


def _merge_static(new: AisReport, old: AisReport) -> AisReport:
    """Keep dimensions/name from earlier static reports when a position report lacks them."""
    from dataclasses import replace

    return replace(new, length_m=new.length_m if new.length_m is not None else old.length_m,
                   width_m=new.width_m if new.width_m is not None else old.width_m,
                   name=new.name or old.name)


def _make_track(track_id, time_s, x, p, mmsi, source, status, age_s, length_m, width_m) -> Track:
    """Build the immutable Track (state reordered from [pN, vN, pE, vE] to [N, E, vN, vE])."""
    cov = p[TO_TRACK_ORDER][:, TO_TRACK_ORDER]
    kwargs = {}
    if length_m is not None:
        kwargs["length_m"] = float(length_m)
    if width_m is not None:
        kwargs["width_m"] = float(width_m)
    return Track(track_id=int(track_id), time_s=float(time_s), north_m=float(x[0]), east_m=float(x[2]),
                 v_north_mps=float(x[1]), v_east_mps=float(x[3]), mmsi=mmsi, source=source, status=status,
                 age_s=float(age_s), covariance=tuple(map(tuple, cov.tolist())), **kwargs)
