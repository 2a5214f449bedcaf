"""Radar track management: a parallel bank of PDAFs (Paper D Sec. 3) with
M-of-N initiation, confirmation, deletion and stable track ids.

Per scan, for every track:
  1. gate all plots against the track predicted to each plot's own time (the
     antenna sweeps, so plots of one scan are seen at different times);
  2. predict the filter to the mean time of the validated plots (or to the
     scan time if none) and do the PDAF update (pdaf.py);
  3. keep the posterior in a window of the last N_s scans for retrodiction.
Plots inside no track's gate start new tentative tracks (one-plot start,
zero velocity with a wide velocity prior). A tentative track with M gated
scans within its first N is confirmed and gets the next public id; one that
can no longer reach M is dropped. A confirmed track is deleted after
``delete_after_misses`` scans in a row without a gated plot, or when its
position std exceeds ``max_position_std_m``. Two confirmed tracks that
coincide in position and velocity are merged (the older id survives).
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from companion.tracking.config import TrackingConfig
from companion.tracking.measurements import RadarScan
from companion.tracking.ncv_kf import H, NcvFilter
from companion.tracking.pdaf import gate_threshold, pdaf_update
from companion.tracking.retrodiction import retrodict

TENTATIVE = "tentative"
CONFIRMED = "confirmed"


@dataclass
class RadarTrack:
    """Mutable bookkeeping of one radar track (internal to the tracker)."""

    key: int
    filter: NcvFilter
    created_s: float
    status: str = TENTATIVE
    track_id: int | None = None
    scans: int = 1
    hits: int = 1
    misses: int = 0
    last_hit_s: float = 0.0
    window: deque = field(default_factory=deque)  # (t, x, P) posteriors, newest last

    def remember(self, maxlen: int) -> None:
        self.window.append((self.filter.time_s, self.filter.x.copy(), self.filter.P.copy()))
        while len(self.window) > maxlen:
            self.window.popleft()


@dataclass(frozen=True)
class ScanStats:
    """What one scan did (for logs and benchmarks)."""

    plots: int
    gated_plots: int
    new_tentative: int
    confirmed: int
    deleted: int


class TrackManager:
    """The radar track bank. Pure: the caller supplies scans in time order."""

    def __init__(self, config: TrackingConfig | None = None):
        self.config = config or TrackingConfig()
        self.tracks: dict[int, RadarTrack] = {}
        self._keys = itertools.count(1)
        self._ids = itertools.count(1)
        self.last_scan_s: float | None = None
        self.deleted_ids: list[int] = []

    def next_public_id(self) -> int:
        """Public ids are shared with AIS-only targets (fusion.py), so they come from here."""
        return next(self._ids)

    def update(self, scan: RadarScan) -> ScanStats:
        """Process one scan (plots in NED, motion-compensated)."""
        if self.last_scan_s is not None and scan.time_s < self.last_scan_s:
            raise ValueError(f"radar scan at {scan.time_s} s is older than the last one ({self.last_scan_s} s)")
        self.last_scan_s = scan.time_s
        cfg = self.config
        pd_cfg = cfg.pdaf
        gamma = gate_threshold(pd_cfg.gate_probability)
        plots, times = scan.plots_ne, scan.plot_times_s
        used = np.zeros(len(plots), dtype=bool)
        confirmed = deleted = 0
        for track in list(self.tracks.values()):
            kf = track.filter
            t_ref = max(scan.time_s, kf.time_s)
            x_ref, p_ref = kf.predicted(t_ref)
            s = H @ p_ref @ H.T + kf.R
            if len(plots):
                dt = (times - t_ref)[:, None]
                pred = np.array([x_ref[0], x_ref[2]]) + dt * np.array([x_ref[1], x_ref[3]])
                nu = plots - pred
                d2 = np.einsum("ij,jk,ik->i", nu, np.linalg.inv(s), nu)
                in_gate = np.flatnonzero(d2 <= gamma)
            else:
                in_gate = np.zeros(0, dtype=int)
            t_update = max(float(times[in_gate].mean()), kf.time_s) if in_gate.size else t_ref
            kf.predict_to(t_update)
            result = pdaf_update(kf.x, kf.P, H, kf.R, plots[in_gate], pd_cfg.detection_probability,
                                 pd_cfg.gate_probability, pd_cfg.clutter_density_per_m2)
            kf.set_posterior(result.x, result.p)
            hit = result.validated.size > 0
            used[in_gate[result.validated]] = True
            track.scans += 1
            if hit:
                track.hits += 1
                track.misses = 0
                track.last_hit_s = t_update
            else:
                track.misses += 1
            track.remember(cfg.retrodiction.window_scans)
            confirmed += self._confirm_or_delete(track)
            if track.key not in self.tracks:
                deleted += 1
        deleted += self._merge_duplicates()
        new = 0
        for i in np.flatnonzero(~used):
            self._start(float(times[i]), plots[i])
            new += 1
        return ScanStats(len(plots), int(used.sum()), new, confirmed, deleted)

    def _start(self, time_s: float, plot: np.ndarray) -> None:
        cfg = self.config
        kf = NcvFilter.from_position(time_s, float(plot[0]), float(plot[1]), cfg.manager.init_speed_std_mps,
                                     cfg.ncv.process_noise_std_mps2, cfg.ncv.measurement_noise_std_m)
        track = RadarTrack(next(self._keys), kf, created_s=time_s, last_hit_s=time_s)
        track.remember(cfg.retrodiction.window_scans)
        self.tracks[track.key] = track

    def _confirm_or_delete(self, track: RadarTrack) -> int:
        m = self.config.manager
        if track.status == TENTATIVE:
            if np.hypot(track.filter.x[1], track.filter.x[3]) > m.max_speed_mps:
                del self.tracks[track.key]
                return 0
            if track.hits >= m.confirm_m and track.scans <= m.confirm_n:
                track.status = CONFIRMED
                track.track_id = self.next_public_id()
                return 1
            if track.scans - track.hits > m.confirm_n - m.confirm_m or track.scans >= m.confirm_n:
                del self.tracks[track.key]
            return 0
        pos_std = float(np.sqrt(max(track.filter.P[0, 0], track.filter.P[2, 2])))
        if track.misses >= m.delete_after_misses or pos_std > m.max_position_std_m:
            self._delete(track)
        return 0

    def _delete(self, track: RadarTrack) -> None:
        del self.tracks[track.key]
        if track.track_id is not None:
            self.deleted_ids.append(track.track_id)

    def _merge_duplicates(self) -> int:
        m = self.config.manager
        confirmed = sorted((t for t in self.tracks.values() if t.status == CONFIRMED), key=lambda t: t.track_id)
        removed = 0
        for i, older in enumerate(confirmed):
            if older.key not in self.tracks:
                continue
            for younger in confirmed[i + 1:]:
                if younger.key not in self.tracks:
                    continue
                a, b = older.filter.x, younger.filter.x
                if (np.hypot(a[0] - b[0], a[2] - b[2]) < m.duplicate_distance_m
                        and np.hypot(a[1] - b[1], a[3] - b[3]) < m.duplicate_speed_mps):
                    self._delete(younger)
                    removed += 1
        return removed

    def confirmed(self) -> list[RadarTrack]:
        return sorted((t for t in self.tracks.values() if t.status == CONFIRMED), key=lambda t: t.track_id)

    def output_state(self, track: RadarTrack, time_s: float, retrodiction: bool) -> tuple[np.ndarray, np.ndarray]:
        """The state handed to COLAV at ``time_s``: the PDAF posterior, or its
        retrodiction over the window (eqs. 5-9), predicted with constant velocity."""
        if retrodiction and len(track.window) >= 2:
            times, states, covs = zip(*track.window, strict=True)
            r = retrodict(times, states, covs)
            x, p, t0 = r.x, r.p, r.time_s
        else:
            x, p, t0 = track.filter.x, track.filter.P, track.filter.time_s
        if time_s == t0:
            return x.copy(), p.copy()
        tmp = NcvFilter(t0, x, p, self.config.ncv.process_noise_std_mps2, self.config.ncv.measurement_noise_std_m)
        return tmp.predicted(time_s)
