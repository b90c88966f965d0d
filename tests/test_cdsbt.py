"""Coupled dynamic solid boundary (Liu, Shao & Chang 2012) in violent flow: no fluid particle crosses a wall.

The Martin & Moyce column (a = 1 m, tank 4a x 3a, closed) with method=improved at dx = a/40 runs to
t = 1.35 s (T = t sqrt(2g/a) = 6): the surge hits the far wall at t ~ 0.9 s and the jet runs up it to
the lid at t ~ 0.97 s. Every frame (every 10 ms) must have every fluid particle inside the wall lines.
Measured before the dummy-pressure floor (boundary.clamp) existed: one particle reached 0.28 dx past
the lid, pulled in by a negative interpolated dummy pressure.
"""
from __future__ import annotations

import numpy as np
import xarray as xr


def test_no_fluid_particle_crosses_a_wall_in_impact_and_run_up(quiet_run, config) -> None:
    # the guard's default density band 0.3 holds: without the approach contact term
    # (boundary.approach_gain=0) a spray particle that the jet throws into the roof corner expands to
    # 0.70 rho0 and the guard stops this run at t = 1.05 s (measured in session 5; the test then widened
    # the band to 0.4)
    cfg = config("scene=dam_break", "method=improved", "run.dx=0.025", "run.t_end=1.35", "run.output_dt=0.01",
                 "scene.probes=[]")
    sim, out = quiet_run(cfg)
    ds = xr.open_dataset(f"{out}/sim.nc")
    fluid = ds.kind.values == 0
    x = ds.x.values[:, fluid]
    y = ds.y.values[:, fluid]
    assert ds.sizes["time"] >= 130 and np.isfinite(x).all() and np.isfinite(y).all()
    w, h = sim.plugins["geometry"].p["width"], sim.plugins["geometry"].p["height"]
    # the jet reached the far wall and ran up it
    assert x.max() > w - 2 * sim.derived.dx and y[:, x[-1] > 0.9 * w].max() > 0.5 * h
    assert x.min() > 0.0 and x.max() < w
    assert y.min() > 0.0 and y.max() < h
