"""Static obstacles as an occupancy grid with a decaying padding (Paper H Sec. 2.3, eq. 5).

O(p) = 100 inside a chart polygon, falling linearly to 0 at ``padding_m`` from it
(the paper's "decaying gradient"; the profile is not given, linear is the simplest).
Outside the grid O = 0: the grid must cover the area the vessel can reach in one
horizon, which :func:`build_grid` ensures by its margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as MplPath
from scipy.ndimage import distance_transform_edt


@dataclass(frozen=True)
class OccupancyGrid:
    """A regular NED grid of values in [0, 100]; cell (i, j) centre at
    (north0 + (i + 0.5) cell, east0 + (j + 0.5) cell)."""

    north0_m: float
    east0_m: float
    cell_m: float
    values: np.ndarray  # (n_north, n_east), float32

    def lookup(self, north_m, east_m):
        """O(p) at points (nearest cell), 0 outside the grid."""
        i = np.floor((np.asarray(north_m) - self.north0_m) / self.cell_m).astype(np.int64)
        j = np.floor((np.asarray(east_m) - self.east0_m) / self.cell_m).astype(np.int64)
        ni, nj = self.values.shape
        ok = (i >= 0) & (i < ni) & (j >= 0) & (j < nj)
        return np.where(ok, self.values[np.clip(i, 0, ni - 1), np.clip(j, 0, nj - 1)], 0.0)


def build_grid(polygons_ne, padding_m: float, cell_m: float = 5.0, margin_m: float = 1500.0,
               bounds_ne: tuple[float, float, float, float] | None = None) -> OccupancyGrid:
    """Rasterise chart polygons [[(north, east), ...], ...] with a linear padding.

    ``bounds_ne`` = (north_min, north_max, east_min, east_max); default: the polygons'
    bounding box grown by ``margin_m``.
    """
    if cell_m <= 0 or padding_m < 0:
        raise ValueError("cell size must be > 0 and padding >= 0")
    polys = [np.asarray(p, dtype=float) for p in polygons_ne]
    for p in polys:
        if p.ndim != 2 or p.shape[0] < 3 or p.shape[1] != 2:
            raise ValueError("each chart polygon needs >= 3 (north, east) vertices")
    if bounds_ne is None:
        if not polys:
            raise ValueError("no polygons and no bounds")
        allp = np.concatenate(polys)
        bounds_ne = (allp[:, 0].min() - margin_m, allp[:, 0].max() + margin_m,
                     allp[:, 1].min() - margin_m, allp[:, 1].max() + margin_m)
    n_min, n_max, e_min, e_max = bounds_ne
    ni = max(1, int(np.ceil((n_max - n_min) / cell_m)))
    nj = max(1, int(np.ceil((e_max - e_min) / cell_m)))
    cn = n_min + (np.arange(ni) + 0.5) * cell_m
    ce = e_min + (np.arange(nj) + 0.5) * cell_m
    gn, ge = np.meshgrid(cn, ce, indexing="ij")
    pts = np.column_stack([gn.ravel(), ge.ravel()])
    occupied = np.zeros(ni * nj, dtype=bool)
    for p in polys:
        occupied |= MplPath(p).contains_points(pts)
    occupied = occupied.reshape(ni, nj)
    if occupied.any():
        dist = distance_transform_edt(~occupied) * cell_m
        values = 100.0 * np.clip(1.0 - dist / padding_m, 0.0, 1.0) if padding_m > 0 else 100.0 * occupied
    else:
        values = np.zeros((ni, nj))
    return OccupancyGrid(float(n_min), float(e_min), float(cell_m), values.astype(np.float32))
