"""Geodesy and angle conventions shared by the companion and the simulator.

Local frame: North-East-Down around a mission origin (DESIGN.md). WGS-84 <->
NED goes through pymap3d; angles are radians, clockwise from north, wrapped
to [-pi, pi).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d

_PI = np.pi
_TWO_PI = 2.0 * np.pi


def wrap_pi(angle):
    """Wrap an angle (scalar or array, rad) to [-pi, pi)."""
    if type(angle) is float:  # the common case first: the same float operations as below, without the checks
        return (angle + _PI) % _TWO_PI - _PI
    if isinstance(angle, np.ndarray):
        return (angle + np.pi) % (2.0 * np.pi) - np.pi
    return float((angle + np.pi) % (2.0 * np.pi) - np.pi)


@dataclass(frozen=True)
class GeoOrigin:
    """The origin of a local NED frame (degrees, metres above the ellipsoid)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def to_ned(self, lat_deg, lon_deg, alt_m=0.0):
        """WGS-84 -> (north_m, east_m, down_m) around this origin."""
        n, e, d = pymap3d.geodetic2ned(lat_deg, lon_deg, alt_m, self.lat_deg, self.lon_deg, self.alt_m)
        return n, e, d

    def to_geodetic(self, north_m, east_m, down_m=0.0):
        """(north_m, east_m, down_m) around this origin -> (lat_deg, lon_deg, alt_m)."""
        lat, lon, alt = pymap3d.ned2geodetic(north_m, east_m, down_m, self.lat_deg, self.lon_deg, self.alt_m)
        return lat, lon, alt
