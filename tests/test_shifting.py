"""Particle shifting (plugins/corrections.py ``shifting``; Xu, Stansby & Laurence 2009; Lind et al. 2012,
J. Comput. Phys. 231:1499; Skillen et al. 2013): dr_i = - A h |v_i| dt grad C_i after each step.

References used here:
- the particle-position divergence div r = - sum_j V_j x_ij . grad_i W_ij approximates div x = 2 in 2D
  inside the water, and drops where the free surface cuts the support (Lind et al. 2012, section 3.3);
- grad C, the SPH gradient of a constant, vanishes on a full, even support (the lattice, by symmetry);
- Fick's law, which the shift discretises (dC/dt = D lap C): it takes the particles down their
  concentration gradient, so a disturbed lattice becomes more even.
The solver's own generated force pass computes grad C and div r, on the still tank (walls of dummy
particles take part in the sums).
"""
from __future__ import annotations

import numpy as np

from conftest import run_force_pass
from sphframe.simulation import Simulation

SHIFTS = 200


def still_tank(config, jitter: float, *overrides: str) -> Simulation:
    """The still tank at dx = 10 mm with shifting, fluid positions jittered by up to ``jitter`` dx."""
    sim = Simulation.build(config("scene=still_tank", "correction=[shifting]", "scene.probes=[]", "scene.gauges=[]",
                                  "run.dx=0.01", *overrides))
    f, d = sim.state.fields, sim.derived
    fluid = f["kind"] == 0
    rng = np.random.default_rng(3)
    f["x"][fluid] += jitter * d.dx * rng.uniform(-1, 1, fluid.sum())
    f["y"][fluid] += jitter * d.dx * rng.uniform(-1, 1, fluid.sum())
    return sim


def rows(sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks over the fluid (in the current order) of the surface row, the next two and the rest,
    from the lattice positions the particles started from."""
    f = sim.state.fields
    y0 = f["y_ref"][f["kind"] == 0]
    top = y0.max()
    dx = sim.derived.dx
    surface = y0 > top - 0.1 * dx
    band = ~surface & (y0 > top - 2.1 * dx)
    return surface, band, ~surface & ~band


def nearest_distance(sim: Simulation) -> np.ndarray:
    """Distance of each fluid particle to its nearest fluid neighbour, in dx."""
    f = sim.state.fields
    fluid = f["kind"] == 0
    xy = np.c_[f["x"][fluid], f["y"][fluid]]
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d2, np.inf)
    return np.sqrt(d2.min(axis=1)) / sim.derived.dx


def test_divergence_of_position_marks_the_free_surface(config) -> None:
    """div r is 2 inside (1.97 on the lattice with h = 1.2 dx, the walls' dummies included), 1.92 on
    the second row and 1.28-1.49 on the surface row (measured); with positions jittered by up to 0.3 dx
    the interior stays at 1.52 or more. The default threshold 1.5 (``surface_divr``) parts the two, and
    grad C vanishes on the even lattice."""
    lattice = still_tank(config, 0.0)
    run_force_pass(lattice)
    f = lattice.state.fields
    fluid = f["kind"] == 0
    surface, band, inside = rows(lattice)
    divr = f["shift_divr"][fluid]
    threshold = lattice.corrections["shifting"].p["surface_divr"]
    assert threshold == 1.5
    assert np.abs(divr[inside] - 2.0).max() < 0.035
    assert divr[surface].max() < threshold < divr[band].min()
    h = lattice.derived.h
    assert np.hypot(f["shift_gx"], f["shift_gy"])[fluid][inside].max() * h < 1e-3

    jittered = still_tank(config, 0.3)
    run_force_pass(jittered)
    inside = rows(jittered)[2]
    assert jittered.state.fields["shift_divr"][jittered.state.fields["kind"] == 0][inside].min() > threshold


def shift_repeatedly(sim: Simulation, speed: float, shifts: int) -> None:
    """Apply the shift ``shifts`` times at a fixed |v| and dt = 0.2 h / c0, without moving the water
    otherwise (the integrator is not called)."""
    f, d = sim.state.fields, sim.derived
    shift = sim.corrections["shifting"].after_integrate(d.dx, d.h, d.rho0)
    for _ in range(shifts):
        f["u"][:] = np.where(f["kind"] == 0, speed, 0.0)
        f["v"][:] = 0.0
        run_force_pass(sim)
        shift(f, 0.2 * d.h / d.c0)


def test_shifting_evens_out_a_jittered_lattice(config) -> None:
    """Fick's law: 200 shifts at |v| = 1 m/s take the spread (standard deviation) of the nearest-neighbour
    distance inside the water from 0.100 dx to 0.056 dx, and its minimum from 0.61 to 0.59-0.70 dx
    (measured). Asserted: the spread falls by a third. The surface row and the two rows under it are
    never shifted: they keep their positions to the last bit."""
    sim = still_tank(config, 0.2)
    f = sim.state.fields
    before = nearest_distance(sim)
    inside = rows(sim)[2]
    pid = f["pid"][f["kind"] == 0].copy()
    x_top = {}
    surface, band, _ = rows(sim)
    for p, x, y in zip(pid[surface | band], f["x"][f["kind"] == 0][surface | band], f["y"][f["kind"] == 0][surface | band]):
        x_top[p] = (x, y)
    shift_repeatedly(sim, 1.0, SHIFTS)
    after = nearest_distance(sim)
    inside_after = rows(sim)[2]
    assert after[inside_after].std() < 2 / 3 * before[inside].std()
    fluid = f["kind"] == 0
    now = {p: (x, y) for p, x, y in zip(f["pid"][fluid], f["x"][fluid], f["y"][fluid])}
    assert all(now[p] == xy for p, xy in x_top.items())


def test_water_at_rest_is_not_shifted(config) -> None:
    """dr = - A h |v| dt grad C is zero at |v| = 0, even on a disturbed lattice."""
    sim = still_tank(config, 0.2)
    shift_repeatedly(sim, 0.0, 1)
    x, y = sim.state.by_pid("x"), sim.state.by_pid("y")
    shift_repeatedly(sim, 0.0, 3)
    assert np.array_equal(sim.state.by_pid("x"), x) and np.array_equal(sim.state.by_pid("y"), y)


def test_shifting_is_a_stage_after_the_integrator_only_when_selected(config) -> None:
    """The shift runs right after the integrator; its gradient is one more term of the fused force pass."""
    sim = Simulation.build(config("scene=still_tank", "correction=[shifting]", "scene.probes=[]"))
    names = [s.name for s in sim.graph.stages]
    assert names[names.index("integrate") + 1] == "shifting_step"
    assert "shifting_gradient" in [t.name for t in sim.graph.get("forces").terms]
    plain = Simulation.build(config("scene=still_tank", "scene.probes=[]"))
    assert "shifting_step" not in [s.name for s in plain.graph.stages]
    assert "shifting_gradient" not in [t.name for t in plain.graph.get("forces").terms]
