"""The spray density floor (plugins/corrections.py ``spray``): a fluid particle with fewer than
``neighbours_min`` fluid neighbours inside its kernel support keeps rho >= rho0 (p >= 0) after each step.

References used here:
- the lattice count: with h = 1.2 dx the support 2h = 2.4 dx holds the lattice points i^2 + j^2 < 5.76
  (in dx), 20 of them around an interior point and 12 in the half disc under a point of a flat free
  surface (exact counting);
- a drop in air is at the air's pressure, p = 0, rho = rho0 (the zero-pressure free-surface condition;
  negative pressure clamped to zero, Koschier et al. 2019, the state equation), which the floor
  restores, while water with neighbours keeps its tension.
The solver's own generated force pass counts the neighbours, on the still tank at dx = 10 mm.
"""
from __future__ import annotations

import numpy as np

from conftest import run_force_pass
from sphframe.simulation import Simulation


def still_tank(config, *overrides: str) -> Simulation:
    return Simulation.build(config("scene=still_tank", "correction=[spray]", "scene.probes=[]", "scene.gauges=[]",
                                   "run.dx=0.01", *overrides))


def test_fluid_neighbours_are_counted_inside_the_support(config) -> None:
    """20 fluid neighbours inside the water, 12 on the flat free surface, away from the walls (the walls'
    particles are not counted)."""
    sim = still_tank(config)
    run_force_pass(sim)
    f, dx = sim.state.fields, sim.derived.dx
    assert sim.derived.h == 1.2 * dx
    fluid = f["kind"] == 0
    x, y, n = f["x"][fluid], f["y"][fluid], f["spray_neighbours"][fluid]
    clear = (x > x.min() + 3 * dx) & (x < x.max() - 3 * dx)
    top = y > y.max() - 0.1 * dx
    inside = clear & (y < y.max() - 2.5 * dx) & (y > y.min() + 2.5 * dx)
    assert np.all(n[clear & top] == 12)
    assert np.all(n[inside] == 20)


def test_a_drop_thrown_off_the_water_is_put_back_to_rho0(config) -> None:
    """Two fluid particles lifted 5 dx above the water, 0.1 dx apart and expanded to 0.7 rho0 (the pair of
    the long runs' density-band stops, docs/stability.md) are spray: after the step both densities
    of the Verlet scheme are rho0. A particle in the water at 0.7 rho0 keeps its density (the water's
    tension is left alone), and a compressed drop keeps its compression."""
    sim = still_tank(config)
    f, d = sim.state.fields, sim.derived
    fluid = np.flatnonzero(f["kind"] == 0)
    top = fluid[np.argsort(f["y"][fluid])[-2:]]  # two surface particles, lifted as a drop
    f["y"][top] += 5 * d.dx
    f["x"][top[1]] = f["x"][top[0]] + 0.1 * d.dx
    f["y"][top[1]] = f["y"][top[0]]
    lone = fluid[np.argsort(f["y"][fluid])[-3]]  # a third surface particle, lifted alone and compressed
    f["y"][lone] += 8 * d.dx
    inner = fluid[np.argsort(np.hypot(f["x"][fluid] - f["x"][fluid].mean(), f["y"][fluid] - 0.1))[0]]
    for field in ("rho", "rho_old"):
        f[field][top] = 0.7 * d.rho0
        f[field][inner] = 0.7 * d.rho0
        f[field][lone] = 1.1 * d.rho0
    pids = f["pid"][top].copy(), f["pid"][inner], f["pid"][lone]
    run_force_pass(sim)  # sorts the particles into their cells
    top, inner, lone = (np.flatnonzero(np.isin(f["pid"], p)) for p in pids)
    assert f["spray_neighbours"][top].tolist() == [1.0, 1.0]
    sim.graph.get("spray_step").run()
    assert np.all(f["rho"][top] == d.rho0) and np.all(f["rho_old"][top] == d.rho0)
    assert f["rho"][inner] == 0.7 * d.rho0 and f["rho_old"][inner] == 0.7 * d.rho0
    assert f["spray_neighbours"][lone] == 0 and f["rho"][lone] == 1.1 * d.rho0


def test_the_floor_is_a_stage_after_the_integrator_only_when_selected(config) -> None:
    """The floor runs after the integrator (and after the shift, when both are selected); its count is one
    more term of the fused force pass. Without it there is neither."""
    sim = Simulation.build(config("scene=still_tank", "correction=[shifting,spray]", "scene.probes=[]"))
    names = [s.name for s in sim.graph.stages]
    assert names.index("integrate") < names.index("shifting_step") < names.index("spray_step")
    assert sim.graph.get("spray_step").writes == ("rho", "rho_old")
    assert "spray_fluid_neighbours" in [t.name for t in sim.graph.get("forces").terms]
    plain = Simulation.build(config("scene=still_tank", "scene.probes=[]"))
    assert "spray_step" not in [s.name for s in plain.graph.stages]
    assert "spray_fluid_neighbours" not in [t.name for t in plain.graph.get("forces").terms]
