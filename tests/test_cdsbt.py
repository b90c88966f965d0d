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


def repulsion_along_the_floor(config, profile: str, d_over_dx: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Repulsive acceleration (a_x, a_y) of the still tank's first fluid row, moved to d_over_dx dx above
    the floor's wall line and spread over one spacing of the repulsive particles (phases 0 ... 1 dx);
    also the expected a_y from the profile's formula: K chi f(gamma) / d for the normal profile
    (normal_repulsive_term), the sum of k c0^2 chi f(gamma) y_ij / r^2 over the repulsive particles for
    the radial one (repulsive_term; the particles are at rest, so K = k c0^2)."""
    from sphframe.codegen import build_pass
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=still_tank", "method=improved", f"boundary.profile={profile}",
                                  "scene.probes=[]"))
    f, d = sim.state.fields, sim.derived
    fluid = f["kind"] == 0
    width = sim.plugins["geometry"].p["width"]
    row = np.flatnonzero(fluid & (f["y"] < f["y"][fluid].min() + 0.1 * d.dx)
                         & (f["x"] > 3 * d.dx) & (f["x"] < width - 4 * d.dx))
    wall_line = f["y"][row].min() - 0.5 * d.dx
    x0 = np.floor(f["x"][row].min() / d.dx) * d.dx
    f["x"][row] = x0 + d.dx * np.arange(len(row)) / len(row)  # the floor's repulsive particles sit at x = k dx
    f["y"][row] = wall_line + d_over_dx * d.dx
    sim.graph.get("neighbour_search").run()
    f = sim.state.fields  # re-read: the search sorts the particles by cell
    moved = np.flatnonzero(np.isclose(f["y"], wall_line + d_over_dx * d.dx, rtol=0, atol=1e-12) & (f["kind"] == 0))
    for name in ("ax", "ay"):
        f[name][:] = 0.0
    bnd, kernel = sim.plugins["boundary"], sim.plugins["kernel"]
    npass = build_pass("test_repulsion", bnd.terms(d.c0, d.dx, d.h), kernel.w_func, kernel.dwdr_func, False, 0)
    npass.bind(f, sim.grid, d.h, kernel.sigma(d.h, 2), d.support**2)()
    k = bnd.p["coefficient"] * d.c0**2
    if profile == "normal":
        dd = max(d_over_dx, 0.1) * d.dx
        assert dd / (0.75 * d.h) <= 2 / 3  # f(gamma) = 2/3 there
        expected = k * (1 - dd / (bnd.p["normal_cutoff"] * d.dx)) * (2 / 3) / dd
    else:  # F = k c0^2 chi f(gamma) x_ij / r^2 summed over the repulsive particles, straight from the formula
        rep = f["kind"] == 2
        xij = f["x"][moved, None] - f["x"][None, rep]
        yij = f["y"][moved, None] - f["y"][None, rep]
        r = np.hypot(xij, yij)
        gam = r / (0.75 * d.h)
        fg = np.where(gam <= 2 / 3, 2 / 3, np.where(gam <= 1, 2 * gam - 1.5 * gam**2, 0.5 * (2 - gam) ** 2))
        chi = np.clip(1 - r / (bnd.p["cutoff"] * d.dx), 0, None)
        expected = (k * chi * fg * yij / r**2).sum(axis=1)
    return f["ax"][moved], f["ay"][moved], expected


def test_normal_profile_repulsion_is_the_same_all_along_a_wall(config) -> None:
    """boundary.profile=normal (tangential weights of Monaghan & Kos 1999): a particle at a given distance
    from a straight wall feels the same normal force wherever it is along the wall, K chi f / d; the
    paper's radial profile, at 0.3 dx, falls to 0.16 of its largest value half-way between two
    repulsive particles, the weakest path through the wall (cdsbt docstring)."""
    ax, ay, expected = repulsion_along_the_floor(config, "normal", 0.3)
    assert len(ay) >= 20
    np.testing.assert_allclose(ay, expected, rtol=1e-9)
    np.testing.assert_allclose(ax, 0.0, atol=1e-9 * expected)
    _, ay, expected = repulsion_along_the_floor(config, "radial", 0.3)
    np.testing.assert_allclose(ay, expected, rtol=1e-9)
    assert ay.min() < 0.2 * ay.max()  # 0.16 here, half-way between two repulsive particles


def test_normal_profile_pushes_a_particle_past_the_wall_line_back(config) -> None:
    """A fluid particle 0.2 dx beyond the wall line: the normal profile pushes it back into the tank
    with the force at d = dx/10; the radial one, along x_ij, pushes it further out."""
    _, ay, expected = repulsion_along_the_floor(config, "normal", -0.2)
    np.testing.assert_allclose(ay, expected, rtol=1e-9)
    _, ay, expected = repulsion_along_the_floor(config, "radial", -0.2)
    np.testing.assert_allclose(ay, expected, rtol=1e-9)
    assert (ay < 0).all()


def impulsive_gain(config, tmp_path, c0_factor: int, clamp: bool) -> tuple[float, float]:
    """Case 1 (improved, dx = 10 mm) rolled about an axis 2.5 m from the tank, unramped, for 1.8 ms with
    the energy check loosened: (largest K_rel - K_rel(0) - W over the frames, the start's stores
    E_el(0) + E_wall(0)), J/m."""
    from conftest import run_silently

    out = tmp_path / f"c0x{c0_factor}_clamp_{clamp}"
    run_silently(config("scene=case1", "method=improved", "run.dx=0.01", "excitation.axis_x=2.5", "run.t_end=0.0018",
                        "run.output_dt=0.0001", f"eos.c0_factor={c0_factor}", f"boundary.clamp={str(clamp).lower()}",
                        "run.guard_energy_tolerance=1"), out)
    with xr.open_dataset(out / "sim.nc") as ds:
        gain = ds.energy_kinetic.values - ds.energy_kinetic.values[0] - ds.energy_work.values
        return float(gain.max()), float(ds.attrs["energy_elastic_initial"] + ds.attrs["energy_wall_initial"])


def test_the_clamp_is_what_gains_energy_in_an_impulsive_start(config, tmp_path) -> None:
    """The fluid gains at most the energy its start stores, K_rel - K_rel(0) - W <= E_el(0) + E_wall(0)
    (sphframe/energy.py), unless a term outside that balance feeds it. In the impulsive off-axis roll
    (the floor falls away at 0.87 m/s) the non-attractive clamp is that term: the falling floor stretches
    the bottom rows into tension, and on an opening fluid-dummy pair the clamp has the dummy push the
    leaving particle off as hard as its tension pulls, so the stretch is never paid for (session 51: of
    the 1.94 J/m the dummies' force put in over 1.8 ms at c0_factor 10, 1.90 came from clamped pairs).
    Measured: with the clamp 1.23 J/m against stores of 0.31 (c0_factor 10) and 8.1 against 3.1
    (c0_factor 40); without it 0.11 and 0.07. (A clamp on closing pairs only also removed the gain, but
    stopped the low fill's improved hard case at 0.66 rho0: docs/stability.md.)"""
    for c0_factor in (10, 40):
        clamped, stores = impulsive_gain(config, tmp_path, c0_factor, clamp=True)
        free, _ = impulsive_gain(config, tmp_path, c0_factor, clamp=False)
        assert clamped > 2 * stores, (c0_factor, clamped, stores)
        assert free < stores, (c0_factor, free, stores)
