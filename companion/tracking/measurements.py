"""Measurement values the tracker consumes: motion-compensated radar scans in
the local NED frame and decoded AIS reports (produced by companion.sensors)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RadarScan:
    """One radar revolution's plots, already in the local NED frame.

    ``plots_ne`` is (n, 2) [north_m, east_m]; ``plot_times_s`` the time each
    plot was seen (the antenna sweeps, so plots of one scan differ by up to
    T_r); ``time_s`` the scan's reference time (end of the revolution).
    """

    time_s: float
    plots_ne: np.ndarray
    plot_times_s: np.ndarray

    def __post_init__(self):
        plots = np.asarray(self.plots_ne, dtype=float).reshape(-1, 2)
        times = np.asarray(self.plot_times_s, dtype=float).reshape(-1)
        if len(times) != len(plots):
            raise ValueError(f"{len(plots)} plots but {len(times)} plot times")
        if not (np.all(np.isfinite(plots)) and np.all(np.isfinite(times))):
            raise ValueError("radar scan contains non-finite values")
        object.__setattr__(self, "plots_ne", plots)
        object.__setattr__(self, "plot_times_s", times)

    @classmethod
    def at_one_time(cls, time_s: float, plots_ne) -> RadarScan:
        """A scan whose plots all carry the same time stamp."""
        plots = np.asarray(plots_ne, dtype=float).reshape(-1, 2)
        return cls(time_s, plots, np.full(len(plots), float(time_s)))


@dataclass(frozen=True)
class AisReport:
    """One decoded AIS position report (optionally with static data merged in).

    Position in the local NED frame; ``sog_mps``/``cog_rad``/``heading_rad``
    are None when the report says "not available". ``ais_class`` is "A" or "B".
    """

    mmsi: int
    time_s: float
    north_m: float
    east_m: float
    sog_mps: float | None
    cog_rad: float | None
    heading_rad: float | None = None
    length_m: float | None = None
    width_m: float | None = None
    ais_class: str = "A"
    name: str = ""
    msg_type: int = 1
    lat_deg: float | None = None
    lon_deg: float | None = None
    nav_status: int | None = None
    rx_time_s: float | None = None

    @property
    def velocity_ne(self) -> tuple[float, float] | None:
        """(v_north, v_east) from SOG/COG, or None if either is not available."""
        if self.sog_mps is None or self.cog_rad is None:
            return None
        return self.sog_mps * float(np.cos(self.cog_rad)), self.sog_mps * float(np.sin(self.cog_rad))
