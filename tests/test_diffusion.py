"""Density diffusion in the continuity equation (correction 'diffusion', plugins/diffusion.py).

References:
- the term is delta h c0 times Brookshaw's SPH Laplacian of the density (Molteni & Colagrossi 2009,
  Comput. Phys. Commun. 180:861; Brookshaw 1985, Proc. Astron. Soc. Aust. 6:207), so on a lattice it
  must reproduce delta h c0 lap(rho) = 4 b delta h c0 for rho = rho0 + b r^2;
- water at rest in equilibrium, dp/dz = - rho g with the Tait equation p = B ((rho/rho0)^gamma - 1),
  has the exact density rho/rho0 = (1 + (gamma - 1) g (d - z) / c0^2)^(1/(gamma - 1)) (integrate
  d rho/dz = - (g rho0 / c0^2) (rho/rho0)^(2 - gamma)); a hydrostatic form must diffuse nothing there,
  which is what the hydrostatic part of Fourtakas et al. 2019 (Comput. Fluids 190:346) is for;
- the pair sum is antisymmetric, so sum_i V_i D_i = 0;
- hydrostatics, p = rho0 g (d - y), for the still tank run.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import make_config, run_scene
from sphframe.simulation import Simulation

FORMS = ("tait", "fourtakas", "molteni")


def still_tank(*overrides: str) -> Simulation:
    """The still tank's simulation with ``overrides``, its particles sorted into cells (not stepped)."""
    sim = Simulation.build(make_config("scene=still_tank", *overrides))
    sim.graph.get("neighbour_search").run()
    return sim


def diffusion_rate(sim: Simulation, density) -> np.ndarray:
    """drho/dt of every particle with the fluid's density set to ``density(x, y)``, at rest: the
    continuity equation's own sum is zero (v_ij = 0), so what is left on the fluid is the diffusion.
    The density of the step before is the same (the term reads that one, DensityDiffusion)."""
    f = sim.state.fields
    fluid = f["kind"] == 0
    f["rho"][fluid] = f["rho_old"][fluid] = density(f["x"][fluid], f["y"][fluid])
    for name in ("eos", "forces"):
        sim.graph.get(name).run()
    return f["drho"].copy()


def equilibrium_density(sim: Simulation):
    """rho(y) of water at rest in equilibrium under the Tait equation (module docstring)."""
    d = sim.derived
    gamma = d.rho0 * d.c0**2 / d.b
    return lambda x, y: d.rho0 * (1.0 + (gamma - 1.0) * d.gravity * (d.fluid_depth - y) / d.c0**2) ** (1.0 / (gamma - 1.0))


def interior(sim: Simulation) -> np.ndarray:
    """Fluid particles whose support lies inside the water (more than 5 h from the floor, the surface and
    the side walls of the 0.6 m x 0.2 m water)."""
    f = sim.state.fields
    x, y = f["x"], f["y"]
    return (f["kind"] == 0) & (np.abs(x - 0.3) < 0.1) & (y > 0.05) & (y < 0.15)


@pytest.mark.parametrize("form", FORMS)
def test_the_term_is_delta_h_c0_times_the_laplacian_of_the_density(form: str) -> None:
    """rho = rho0 + b |x - x_c|^2 gives lap(rho) = 4 b in 2D; the term must be delta h c0 4 b inside the
    water. Measured on the 10 mm lattice (cubic spline, h = 1.2 dx): 0.985-0.994 of it for all three
    forms (the hydrostatic part is linear in x_ij and cancels on a full support). Asserted: within 2 %,
    the lattice error of Brookshaw's Laplacian at this h / dx."""
    sim = still_tank("correction=[diffusion]", f"correction.diffusion.form={form}")
    d = sim.derived
    b = 50.0
    rate = diffusion_rate(sim, lambda x, y: d.rho0 + b * ((x - 0.3) ** 2 + (y - 0.1) ** 2))
    inside = interior(sim)
    expected = float(sim.corrections["diffusion"].p["delta"]) * d.h * d.c0 * 4.0 * b
    assert inside.sum() == 200
    np.testing.assert_allclose(rate[inside] / expected, 1.0, atol=0.02)


def test_water_at_rest_in_equilibrium_diffuses_nothing_in_the_tait_form() -> None:
    """On the exact equilibrium density (module docstring) the plain difference (molteni) diffuses the
    hydrostatic gradient wherever the support is cut: the floor row loses 53 kg/m^3/s (measured). The
    fourtakas form, whose hydrostatic difference is taken at rho0, leaves 1.27 kg/m^3/s there, 2.4 % of
    it (the density at the floor is 1.005 rho0, and the gradient scales as (rho/rho0)^(2 - gamma)).
    The tait form, at the pair's mean density, leaves 2.0e-4 (third order in the pair distance).
    Asserted: molteni above 40, fourtakas below 4 % of molteni's and tait below 1e-5 of it."""
    largest = {}
    for form in FORMS:
        sim = still_tank("correction=[diffusion]", f"correction.diffusion.form={form}")
        rate = diffusion_rate(sim, equilibrium_density(sim))
        largest[form] = float(np.abs(rate[sim.state.fields["kind"] == 0]).max())
    assert largest["molteni"] > 40.0
    assert largest["fourtakas"] < 0.04 * largest["molteni"]
    assert largest["tait"] < 1e-5 * largest["molteni"]


@pytest.mark.parametrize("form", FORMS)
def test_the_term_moves_density_and_creates_none(form: str) -> None:
    """sum_i V_i D_i = 0 (antisymmetric pair sum) on the equilibrium density disturbed by 1 kg/m^3 of
    noise, to 1e-12 of sum_i V_i |D_i|; the wall particles' rates are those without the term."""
    sim = still_tank("correction=[diffusion]", f"correction.diffusion.form={form}")
    plain = still_tank()
    rng = np.random.default_rng(7)
    noise = rng.normal(0.0, 1.0, int((sim.state.fields["kind"] == 0).sum()))
    rho = equilibrium_density(sim)
    rate = diffusion_rate(sim, lambda x, y: rho(x, y) + noise)
    plain_rate = diffusion_rate(plain, lambda x, y: rho(x, y) + noise)
    f = sim.state.fields
    fluid = f["kind"] == 0
    volume = f["m"] / f["rho"]
    assert abs((volume[fluid] * rate[fluid]).sum()) < 1e-12 * (volume[fluid] * np.abs(rate[fluid])).sum()
    np.testing.assert_array_equal(f["x"], plain.state.fields["x"])  # the same particles in the same order
    np.testing.assert_array_equal(rate[~fluid], plain_rate[~fluid])
    assert np.abs(plain_rate[fluid]).max() == 0.0  # at rest the continuity equation adds nothing


def checkerboard_decay(*overrides: str, steps: int = 30) -> tuple[float, list[float], list[float]]:
    """The checkerboard rho = rho0 + (-1)^(ix + iy) kg/m^3 on the square lattice of water at rest (no gravity,
    a full closed tank, traditional SPH with the term), stepped ``steps`` times with no Euler step after
    the first. Returns (lam dt, the measured amplitude a_n inside the water, the lagged leapfrog's a_n),
    lam = - D / (rho - rho0) the term's rate on the mode as the force pass gives it for the step's dt."""
    sim = Simulation.build(make_config(
        "scene=still_tank", "correction=[diffusion]", "scene.gravity=0", "scene.fill_ratio=1.0", "eos.c0=20.0",
        "scene.probes=[]", "integrator.euler_every=1000", "run.guard_every=0", "run.output=false", *overrides))
    st, f, d = sim.state, sim.state.fields, sim.derived

    def inner_checkerboard() -> tuple[np.ndarray, np.ndarray]:
        sign = np.where((np.rint(f["x"] / d.dx - 0.5) + np.rint(f["y"] / d.dx - 0.5)) % 2 == 0, 1.0, -1.0)
        inner = (f["kind"] == 0) & (np.abs(f["x"] - 0.25) < 0.08) & (np.abs(f["y"] - 0.2) < 0.08)
        return sign, inner

    sim.graph.get("neighbour_search").run()
    sign, inner = inner_checkerboard()
    fluid = f["kind"] == 0
    f["rho"][fluid] = f["rho_old"][fluid] = d.rho0 + sign[fluid]
    sim.prepare()  # compiles, sorts the particles and sets the first dt; the densities stay
    sign, inner = inner_checkerboard()
    for name in ("eos", "forces"):
        sim.graph.get(name).run()
    lam = -f["drho"][inner] / sign[inner]
    assert lam.std() < 1e-2 * lam.mean()  # an eigenmode inside the water
    lam_dt = float(lam.mean()) * st.dt
    stages = sim.graph.by_schedule("step", "every")
    measured, predicted = [1.0], [1.0]
    for n in range(steps):
        st.step += 1
        for stage in stages:
            if stage.due(st.step):
                stage()
        sign, inner = inner_checkerboard()
        measured.append(float(np.mean((f["rho"][inner] - d.rho0) * sign[inner])))
        predicted.append(predicted[-1] * (1.0 - lam_dt) if n == 0 else predicted[-2] * (1.0 - 2.0 * lam_dt))
    return lam_dt, measured, predicted


def test_a_checkerboard_density_decays_as_the_lagged_leapfrog_says() -> None:
    """Stability of the term under the Verlet integrator's leapfrog in density (plugins/diffusion.py,
    DensityDiffusion; the leapfrog with lagged diffusion, Durran 2010, Numerical Methods for Fluid
    Dynamics). The checkerboard rho = rho0 + eps (-1)^(ix + iy) on the square lattice of water at rest
    is invisible to the pressure gradient (each neighbour has its mirror image with the same pressure)
    and an eigenmode of the diffusion, D = - lam (rho - rho0), so inside the water its amplitude a_n
    follows the scheme exactly: the Euler first step a_1 = (1 - lam dt) a_0, then a_{n+1} =
    (1 - 2 lam dt) a_{n-1} with D at the step before (rho_old), which decays for lam dt <= 1. With D at
    step n, a_{n+1} = a_{n-1} - 2 lam dt a_n has a root beyond -1 and the amplitude's odd-even part
    grows (measured with that code: a_30 = 0.135 and rising, against 0.0197 here); the Euler step every
    40 steps held it back only partly, and improved SPH with the term stopped on the Buchner dam break.
    Measured here (delta = 0.1, lam dt = 0.115): the recursion to 1e-5 of a_0 over 30 steps. Asserted:
    within 2e-3 of a_0 at every step."""
    lam_dt, measured, predicted = checkerboard_decay()
    assert 0.05 < lam_dt < 0.5  # the test's regime: a strongly damped mode, the rate limit not reached
    np.testing.assert_allclose(measured, predicted, atol=2e-3)
    assert measured[-1] < 0.03


def test_the_rate_limit_keeps_the_lagged_leapfrog_stable_where_particles_crowd() -> None:
    """Where particles crowd (a clump of the improved method's paired particles at a floor: 67-114 fluid
    particles within 2h of one, 21 on the lattice), the term's own rate lam_i = 2 delta h c0 sum_j
    F_ij V_j grows with them (measured in the two runs that lost a particle at 0.68 rho0: lam_i dt =
    1.02-1.14 in the last frames against 0.087 on the lattice), and past lam dt = 1 the lagged leapfrog's
    factors +- sqrt(1 - 2 lam dt) leave the unit circle. The same happens on the lattice with delta = 1
    (lam dt = 1.15 on the checkerboard): without the limit (rate_limit = 0) the checkerboard grows as
    the recursion says (a_30 = -53.4 measured, -53.6 predicted); with the default limit (lam_i dt <= 0.5,
    so that the mode's rate, at most twice lam_i, keeps lam dt <= 1) it decays as the recursion with the limited
    rate says (the mode's lam dt 0.70, measured within 3e-7 of a_0, a_30 = 1e-6). Asserted: the
    unlimited one grows past its start and follows its recursion within 1 %, the limited one within
    2e-3 of a_0 and below 0.05 a_0 after 30 steps."""
    lam_dt, measured, predicted = checkerboard_decay("correction.diffusion.delta=1.0",
                                                     "correction.diffusion.rate_limit=0")
    lam_dt_l, measured_l, predicted_l = checkerboard_decay("correction.diffusion.delta=1.0")
    assert lam_dt > 1.0 and lam_dt_l <= 1.0
    assert abs(measured[-1]) > 1.0
    np.testing.assert_allclose(measured, predicted, rtol=1e-2, atol=2e-3)
    np.testing.assert_allclose(measured_l, predicted_l, atol=2e-3)
    assert abs(measured_l[-1]) < 0.05


def test_delta_zero_removes_the_term_and_the_forms_name_theirs() -> None:
    """Simulate only what is asked for: delta = 0 compiles no diffusion code."""
    names = lambda sim: [t.name for t in sim.graph.get("forces").terms]  # noqa: E731
    assert "density_diffusion_tait" in names(still_tank("correction=[diffusion]"))
    assert "density_diffusion_hydrostatic" in names(still_tank("correction=[diffusion]",
                                                              "correction.diffusion.form=fourtakas"))
    assert "density_diffusion" in names(still_tank("correction=[diffusion]", "correction.diffusion.form=molteni"))
    assert not [n for n in names(still_tank("correction=[diffusion]", "correction.diffusion.delta=0"))
                if n.startswith("density_diffusion")]


def test_an_unknown_form_is_refused_with_key_value_and_choices() -> None:
    from sphframe.registry import ConfigError

    with pytest.raises(ConfigError) as err:
        still_tank("correction=[diffusion]", "correction.diffusion.form=antuono")
    message = str(err.value)
    assert "correction.diffusion.form" in message and "antuono" in message
    assert "tait" in message and "fourtakas" in message and "molteni" in message


def test_in_the_tank_frame_the_hydrostatic_part_turns_with_gravity(tmp_path) -> None:
    """frame = tank: gravity in the rolled tank's axes is R(theta)^T g = -g (sin theta, cos theta), and
    the term's hydrostatic vector -rho0 g / c0^2 turns with it (Term.gravity_vector) to
    (rho0 g / c0^2) (sin theta, cos theta), at the time of the last force pass."""
    from conftest import run_silently

    cfg = make_config("scene=case1", "frame=tank", "correction=[diffusion]", "run.dx=0.02", "run.max_steps=40",
                      "run.output=false", "scene.tank_loads=false")
    sim = run_silently(cfg, tmp_path / "run")
    npass = sim.passes["forces"]
    d = sim.derived
    theta = sim.plugins["excitation"].motion(sim.state.t - sim.state.dt_taken)[0]
    assert abs(theta) > 1e-4
    cst = {c: npass.constant(c) for c in ("ddt_hx", "ddt_hy")}
    scale = d.rho0 * d.gravity / d.c0**2
    assert cst["ddt_hx"] == pytest.approx(math.sin(theta) * scale, rel=1e-12)
    assert cst["ddt_hy"] == pytest.approx(math.cos(theta) * scale, rel=1e-12)


@pytest.fixture(scope="module")
def still_runs(tmp_path_factory):
    """The still tank (traditional, 10 mm, 2 s) without the term and with each form."""
    runs = {"none": run_scene(tmp_path_factory.mktemp("still_none"), "scene=still_tank", "run.t_end=2.0")}
    for form in ("tait", "molteni"):
        runs[form] = run_scene(tmp_path_factory.mktemp(f"still_{form}"), "scene=still_tank", "run.t_end=2.0",
                               "correction=[diffusion]", f"correction.diffusion.form={form}")
    return runs


def row_pressure_errors(sim, ds) -> tuple[np.ndarray, float]:
    """Per 2 cm layer of the last frame: the mean of p - rho0 g (d - y) over rho0 g d (floor first), and
    the RMS of the particles' scatter about their layer's mean, over rho0 g d."""
    d = sim.derived
    last = ds.isel(time=-1)
    fluid = ds.kind.values == 0
    y = last.y.values[fluid]
    err = (last.p.values[fluid] - d.rho0 * d.gravity * (d.fluid_depth - y)) / (d.rho0 * d.gravity * d.fluid_depth)
    layer = np.minimum((y / 0.02).astype(int), 9)
    means = np.array([err[layer == k].mean() for k in range(10)])
    scatter = math.sqrt(np.mean([err[layer == k].var() for k in range(10)]))
    return means, scatter


def test_the_tait_form_keeps_hydrostatics_and_quiets_the_particles(still_runs) -> None:
    """Hydrostatics p = rho0 g (d - y), after 2 s at rest (traditional SPH, dynamic walls, 10 mm).
    Measured: the particles' scatter about their layer's mean pressure 0.14 % of rho0 g d without the
    term, 0.04 % with it; the layers' mean error at the floor 1.52 % without and 1.55 % with it (the
    dynamic walls' offset, which the term neither adds to nor takes from), and under 1.5 % above.
    Asserted: scatter below half of the plain run's; every layer within 2.5 %; the hydrostatic
    bounds of tests/test_still_tank.py (probe within 3 %)."""
    plain_means, plain_scatter = row_pressure_errors(*still_runs["none"])
    means, scatter = row_pressure_errors(*still_runs["tait"])
    assert scatter < 0.5 * plain_scatter
    assert np.abs(means).max() < 0.025
    sim, ds = still_runs["tait"]
    assert ds.attrs["error_hydrostatic_probe"] < 0.03


def test_the_molteni_form_drains_the_floor(still_runs) -> None:
    """Why the hydrostatic part: with the plain difference the floor layer loses density to the layers
    above (it has no fluid below), and after 2 s its mean pressure is 8.3 % below hydrostatics
    (measured; the free-surface layer 1.2 % above). Asserted: more than 5 % below, and more than
    3x the tait form's largest layer error."""
    means, _ = row_pressure_errors(*still_runs["molteni"])
    tait_means, _ = row_pressure_errors(*still_runs["tait"])
    assert means[0] < -0.05
    assert abs(means[0]) > 3.0 * np.abs(tait_means).max()
