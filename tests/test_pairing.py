"""Particle pairing (sphframe/pairing.py), the measure of the improved method's pairs next to the walls
(docs/stability.md): the count against a brute-force count, per frame of a run's file."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sphframe.pairing import close_pair_indices, close_pairs, pair_wall_distance, pairing_series


def test_close_pairs_counts_what_a_brute_force_count_does() -> None:
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 1, 2000), rng.uniform(0, 0.5, 2000)
    x[:50] = x[50:100] + 1e-3  # 50 planted near-coincident pairs (and whatever the draw adds)
    y[:50] = y[50:100]
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    for r in (2e-3, 1e-2, 3e-2):
        assert close_pairs(x, y, r) == int((np.triu(d < r, k=1)).sum())
    assert close_pairs(x, y, 2e-3) >= 50
    for r in (2e-3, 1e-2):
        found = {tuple(sorted(p)) for p in close_pair_indices(x, y, r).tolist()}
        i, j = np.nonzero(np.triu(d < r, k=1))
        assert found == set(zip(i.tolist(), j.tolist()))


def two_frame_lattice() -> xr.Dataset:
    """Two frames of a lattice (dx = 0.01 m) of fluid and wall particles: in the second, two fluid
    particles are 0.03 dx apart and a wall particle sits 0.01 dx from a fluid one (walls do not count)."""
    gx, gy = np.meshgrid(np.arange(10) * 0.01, np.arange(5) * 0.01)
    x0, y0 = gx.ravel(), gy.ravel()
    kind = np.zeros(len(x0), dtype=np.int64)
    kind[-5:] = 1
    x1, y1 = x0.copy(), y0.copy()
    x1[1], y1[1] = x1[0] + 3e-4, y1[0]
    x1[-1], y1[-1] = x1[-6] + 1e-4, y1[-6]
    ds = xr.Dataset({"x": (("time", "particle"), np.stack([x0, x1])), "y": (("time", "particle"), np.stack([y0, y1])),
                     "kind": (("particle",), kind)}, coords={"time": [0.0, 0.1]}, attrs={"derived_dx": 0.01})
    return ds


def test_pairing_series_counts_fluid_pairs_per_frame_in_units_of_dx() -> None:
    ds = two_frame_lattice()
    assert pairing_series(ds, 0.05).values.tolist() == [0, 1]
    assert pairing_series(ds, 0.02).values.tolist() == [0, 0]


def test_pair_wall_distance_is_the_distance_of_each_member_to_the_nearest_wall_particle() -> None:
    """The pair of the lattice's second frame, particles 0 (0, 0) and 1 (0.0003, 0); the nearest wall
    particle of both is the one moved next to the fluid particle at (0.04, 0.04), now at (0.0401, 0.04)
    (the wall row's others are at x >= 0.05); the first frame has no pair."""
    ds = two_frame_lattice()
    got = np.sort(pair_wall_distance(ds, 1, 0.05))
    want = np.sort([np.hypot(0.0401 - 0.0, 0.04), np.hypot(0.0401 - 0.0003, 0.04)]) / 0.01
    assert got == pytest.approx(want, rel=1e-12)
    assert len(pair_wall_distance(ds, 0, 0.05)) == 0
