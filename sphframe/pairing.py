"""Particle pairing: how many fluid particles sit (nearly) on top of another.

SPH kernels are flat at r = 0 (grad W -> 0), so two particles that come very close feel almost no
pressure force apart and stay together: the pairing instability (Swegle, Hicks & Attaway 1995,
J. Comput. Phys. 116:123; Dehnen & Aly 2012, MNRAS 425:1068). A pair closer than a fraction of dx
represents one fluid volume with two particles, and the resolution is lost there.
:func:`close_pairs` counts such pairs in a frame and :func:`close_pair_indices` lists them;
:func:`pairing_series` counts them in every frame of a run, and :func:`pair_wall_distance` says how far
from the walls they sit.
"""
from __future__ import annotations

import numpy as np
import xarray as xr
from numba import njit, prange


@njit(cache=True)
def _close_pairs_sweep(xs: np.ndarray, ys: np.ndarray, r: float, out: np.ndarray) -> int:
    """Pairs with distance < r among points sorted by x (a forward sweep along x): their number, and
    the first ``out.shape[0]`` of them (positions in the sorted order) written into ``out``."""
    n = xs.shape[0]
    r2 = r * r
    count = 0
    for i in range(n):
        for j in range(i + 1, n):
            sep_x = xs[j] - xs[i]
            if sep_x >= r:
                break
            sep_y = ys[j] - ys[i]
            if sep_x * sep_x + sep_y * sep_y < r2:
                if count < out.shape[0]:
                    out[count, 0] = i
                    out[count, 1] = j
                count += 1
    return count


def _sorted(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    order = np.argsort(x, kind="stable")
    return x[order], y[order], order


def close_pairs(x: np.ndarray, y: np.ndarray, r: float) -> int:
    """Number of particle pairs closer than ``r`` (same units as x, y)."""
    xs, ys, _ = _sorted(x, y)
    return int(_close_pairs_sweep(xs, ys, float(r), np.zeros((0, 2), dtype=np.int64)))


def close_pair_indices(x: np.ndarray, y: np.ndarray, r: float) -> np.ndarray:
    """The particle pairs closer than ``r``: an (n_pairs, 2) array of indices into ``x`` and ``y``."""
    xs, ys, order = _sorted(x, y)
    out = np.zeros((_close_pairs_sweep(xs, ys, float(r), np.zeros((0, 2), dtype=np.int64)), 2), dtype=np.int64)
    _close_pairs_sweep(xs, ys, float(r), out)
    return order[out]


@njit(cache=True, parallel=True)
def _nearest_distance(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
    """For each point p, the distance to the nearest point q (brute force)."""
    d = np.empty(px.shape[0])
    for k in prange(px.shape[0]):
        best = np.inf
        for m in range(qx.shape[0]):
            dd = (px[k] - qx[m]) ** 2 + (py[k] - qy[m]) ** 2
            if dd < best:
                best = dd
        d[k] = np.sqrt(best)
    return d


def pair_wall_distance(ds: xr.Dataset, frame: int, fraction: float = 0.05) -> np.ndarray:
    """In frame ``frame`` of ``ds`` (a sim.nc), for each member of the fluid pairs closer than
    ``fraction`` dx, the distance to the nearest wall particle (any wall kind), in units of dx."""
    kind = ds.kind.values
    fluid = kind == 0
    dx = float(ds.attrs["derived_dx"])
    x, y = ds.x.values[frame].astype(np.float64), ds.y.values[frame].astype(np.float64)
    fx, fy = x[fluid], y[fluid]
    members = close_pair_indices(fx, fy, fraction * dx).ravel()
    return _nearest_distance(fx[members], fy[members], x[~fluid], y[~fluid]) / dx


def pairing_series(ds: xr.Dataset, fraction: float = 0.05) -> xr.DataArray:
    """Per frame of ``ds`` (a sim.nc), the pairs of fluid particles closer than ``fraction`` dx."""
    fluid = ds.kind.values == 0
    dx = float(ds.attrs["derived_dx"])
    counts = [close_pairs(ds.x.values[k, fluid], ds.y.values[k, fluid], fraction * dx) for k in range(ds.sizes["time"])]
    return xr.DataArray(np.array(counts), dims=("time",), coords={"time": ds.time.values},
                        attrs={"long_name": f"fluid particle pairs closer than {fraction:g} dx", "units": "1"})
