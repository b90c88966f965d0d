"""Lid-driven square cavity at Re = 100 against Ghia, Ghia & Shin 1982 (J. Comput. Phys. 48:387, Tables I
and II: u on the vertical and v on the horizontal centre line of the steady flow, 129 x 129 multigrid;
plugins/data/ghia1982_table{1,2}_*.csv).

The scene (``scene=cavity``): L = 1 m, the lid moving along itself at U = 1 m/s (``geometry.lid_speed``;
its particles carry (U, 0) and stay where they are laid), nu = 0.01 m^2/s, no gravity, the symplectic
integrator and ``method=improved_confined`` (improved_shifting with the density's mean held to the
summation density's), to t = 10 L / U. The validation ``cavity_centrelines``
interpolates the SPH velocity at Ghia et al.'s 15 + 15 interior points by first-order MLS, averages the
frames of the last quarter of the run and takes the RMS of (SPH - Ghia) / U.

Measured (session 40, dx = L/40): improved_confined 0.0181 averaged over 7.5-10 s (0.0159 over 22.5-30 s
of a 30 s run), 0.0122 at L/80 (to 12 s, 9-12 s averaged); its mean density 1.005-1.009 rho0.
``method=improved_shifting`` (session 39, the scene's method until session 40): the flow is steady from
t = 7 s (the single-frame error falls from 0.094 at 1 s to 0.02-0.04 after 7 s, the particles' noise);
averaged over 7.5-10 s, 0.021 (over 11.25-15 s of a 15 s run, 0.023), 0.0114 at L/80: first order;
its mean density drifts up without bound (1.057 rho0 at 10 s, 1.090 at 30 s). The other methods
(dx = L/40, docs/validation.md): ``method=improved``
0.155 at 15 s (no shifting: the particles disorder and the profiles with them); ``method=traditional``
stops at t = 0.25 s, a fluid particle through the lid's dynamic wall particles at the top right corner;
traditional with shifting runs, but its dynamic walls push the water off the lid (a gap of 1 dx
opens under it by t = 4 s), the flow dies out and the error is 0.31.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

L = 1.0
U = 1.0


def test_ghia_tables_give_the_re100_profiles() -> None:
    """The reader picks Ghia et al.'s Re = 100 columns (within 1 %), drops the wall points and keeps the
    15 interior ones; Table I's minimum u / U = -0.21090 at y = 0.4531 and Table II's extremes v / U =
    0.17527 at x = 0.2344 and -0.24533 at x = 0.8047, as printed in the paper."""
    from plugins.validations import GHIA_U, GHIA_V, ghia_profile, ghia_reynolds_numbers

    u, v = ghia_profile(GHIA_U, 100.0), ghia_profile(GHIA_V, 100.4)
    assert u.shape == v.shape == (15, 2)
    assert 0 < u[:, 0].min() and u[:, 0].max() < 1
    k = int(np.argmin(u[:, 1]))
    assert (u[k, 0], u[k, 1]) == (0.4531, -0.21090)
    assert (v[np.argmax(v[:, 1])] == [0.2344, 0.17527]).all()
    assert (v[np.argmin(v[:, 1])] == [0.8047, -0.24533]).all()
    assert ghia_reynolds_numbers() == [100, 400, 1000, 3200, 5000, 7500, 10000]
    assert ghia_profile(GHIA_U, 150.0) is None


def test_mls_interpolation_is_exact_for_a_linear_field_at_a_wall() -> None:
    """First-order MLS (Dilts 1999) reproduces a linear field exactly, also at points whose support the
    particles fill on one side only, next to a wall: f = 2 + 3 x - 5 y on a lattice filling y < 1,
    sampled up to the wall line. A Shepard average, the zeroth-order interpolation, is off there:
    by 0.048 at 0.01 from the wall line and 0.080 on it (measured), exact 0.1 (3 h) away."""
    from plugins.kernels import cubic_spline_w
    from plugins.validations import mls_interpolate
    from sphframe.registry import build

    dx = 0.025
    h = 1.3 * dx
    kernel = build("kernel", {"name": "cubic_spline"})
    sigma = kernel.sigma(h, 2)
    gx, gy = np.meshgrid(np.arange(dx / 2, 1, dx), np.arange(dx / 2, 1, dx))
    x, y = gx.ravel(), gy.ravel()
    f = 2 + 3 * x - 5 * y
    vol = np.full(len(x), dx * dx)
    py = np.array([0.5, 0.9, 0.97, 0.99, 1.0])
    px = np.full(len(py), 0.5)
    exact = 2 + 3 * px - 5 * py
    got = mls_interpolate(px, py, x, y, vol, f, h, kernel.w_func, sigma)
    assert np.abs(got - exact).max() < 1e-10
    w = cubic_spline_w
    shepard = [sum(vol[j] * w(math.hypot(x[j] - a, y[j] - b), 1 / h, sigma) * f[j] for j in range(len(x)))
               / sum(vol[j] * w(math.hypot(x[j] - a, y[j] - b), 1 / h, sigma) for j in range(len(x)))
               for a, b in zip(px, py)]
    assert abs(shepard[-1] - exact[-1]) > 0.05  # the wall point: one-sided support


def test_mls_interpolation_falls_back_where_the_particles_cannot_fix_a_plane() -> None:
    """A point whose neighbours lie on one line (a lone row: the moment matrix is singular) takes their
    Shepard average, and a point with no particle in reach is NaN, instead of the validation failing
    (a void in a disordered run did that to the accuracy study's improved/wendland member at L/30)."""
    from plugins.validations import mls_interpolate
    from sphframe.registry import build

    dx = 0.025
    h = 1.3 * dx
    kernel = build("kernel", {"name": "cubic_spline"})
    x = np.arange(dx / 2, 1, dx)
    y = np.full(len(x), 0.5)
    f = 1 + x
    got = mls_interpolate(np.array([0.5, 0.5]), np.array([0.51, 0.9]), x, y, np.full(len(x), dx * dx), f, h,
                          kernel.w_func, kernel.sigma(h, 2))
    assert got[0] == pytest.approx(1.5, abs=1e-12)  # the row's Shepard average, symmetric about x = 0.5
    assert math.isnan(got[1])


@pytest.fixture(scope="module")
def cavity(tmp_path_factory):
    from conftest import run_scene

    return run_scene(tmp_path_factory.mktemp("cavity"), "scene=cavity", "method=improved_confined")


def test_centre_line_velocities_follow_ghia(cavity) -> None:
    """The scene's default (dx = L/40, improved_confined, to 10 s, frames of 7.5-10 s averaged) against
    Ghia et al.'s Re = 100 profiles. Measured (session 40): cavity 0.0181, cavity_u 0.0159, cavity_v
    0.0200 of U; unsteady 0.0077 (the particles' noise); a 30 s run's last quarter gave 0.0159.
    (improved_shifting, session 39: 0.0206, 0.0204, 0.0208, unsteady 0.0137.) The bounds are 1.5x the
    larger of the measured."""
    sim, ds = cavity
    assert ds.attrs["error_metrics"].split() == ["cavity", "cavity_u", "cavity_v", "cavity_unsteady"]
    assert ds.attrs["error_cavity"] < 0.03
    assert ds.attrs["error_cavity_u"] < 0.03
    assert ds.attrs["error_cavity_v"] < 0.03
    assert ds.attrs["error_cavity_unsteady"] < 0.012
    assert "Ghia" in ds.attrs["error_cavity_reference"] and "Re = 100" in ds.attrs["error_cavity_reference"]


def test_shifting_drifts_the_closed_box_s_density_and_the_summation_densities_do_not(tmp_path) -> None:
    """Particle shifting moves particles without correcting their density. In the closed box, with MLS
    (method=improved_shifting), which filters the carried density but keeps its mean, the fluid's mean
    density creeps up: measured 1.0128, 1.0183, 1.0216, 1.0241 rho0 at 0.5, 1, 1.5, 2 s (1.057 at 10 s,
    1.090 at 30 s). With the summation density in place of MLS (correction=[kgc,summation,shifting,spray]),
    which reads the positions, it settles: measured 1.0051, 1.0054, 1.0054 rho0 at 1, 1.5, 2 s. With the
    scene's method=improved_confined (MLS, and the mean alone reset to the summation density's) likewise:
    1.0050, 1.0069, 1.0070, 1.0068 rho0 at 0.5-2 s. Asserted: the MLS run above 1.015 at 2 s; the other
    two within 0.01 of rho0 at every frame and within 0.001 over their last three. (The summation
    density itself is not the scene's method: at L/80 it let a particle through the wall line at the
    top-right corner within 1.3 s, docs/validation.md.)"""
    from conftest import run_scene

    short = ("scene=cavity", "run.t_end=2", "scene.output_dt=0.5")
    _, mls = run_scene(tmp_path / "mls", *short, "method=improved_shifting")
    _, summed = run_scene(tmp_path / "summation", *short, "method=improved_shifting",
                          "correction=[kgc,summation,shifting,spray]")
    _, confined = run_scene(tmp_path / "confined", *short, "method=improved_confined")
    assert confined.attrs["config"].count("name: summation_mean") == 1
    fluid = mls.kind.values == 0
    assert mls.rho.values[-1, fluid].mean() / 1000.0 > 1.015
    for ds in (summed, confined):
        mean = ds.rho.values[:, fluid].mean(axis=1) / 1000.0
        assert np.abs(mean - 1).max() < 0.01, mean
        assert np.ptp(mean[-3:]) < 0.001, mean


def test_primary_vortex_strength(cavity) -> None:
    """The primary vortex's return flow, the minimum of u on x = L/2, within 10 % of Ghia et al.'s
    -0.2109 U at y = 0.453 L, and its place within 2 dx. Measured (session 39): -0.208 U at y = 0.45 L."""
    from plugins.validations import averaged_frames, centreline_velocities

    sim, ds = cavity
    line = np.linspace(0.05, 0.95, 91)
    su, _ = centreline_velocities(ds, averaged_frames(ds.time.values, 0.25), line, line[:1], L,
                                  sim.plugins["kernel"], sim.derived.h, sim.derived.mass)
    u = su.mean(axis=0) / U
    k = int(np.argmin(u))
    assert abs(u[k] - -0.2109) < 0.1 * 0.2109, u[k]
    assert abs(line[k] - 0.4531) < 2 * sim.derived.dx, line[k]


def test_the_lid_moves_in_place_and_the_water_stays_in(cavity) -> None:
    """The lid's particles (above y = L) carry (U, 0) in every frame and never move; every other wall
    particle is at rest; the fluid stays inside the box."""
    sim, ds = cavity
    wall = ds.kind.values != 0
    lid = wall & (ds.y.values[0] > L)
    assert lid.sum() > 0 and (wall & ~lid).sum() > 0
    assert np.all(ds.u.values[:, lid] == U) and np.all(ds.v.values[:, lid] == 0)
    assert np.all(ds.u.values[:, wall & ~lid] == 0) and np.all(ds.v.values[:, wall & ~lid] == 0)
    assert np.all(ds.x.values[:, wall] == ds.x.values[0, wall]) and np.all(ds.y.values[:, wall] == ds.y.values[0, wall])
    fluid = ds.kind.values == 0
    assert ds.x.values[:, fluid].min() > 0 and ds.x.values[:, fluid].max() < L
    assert ds.y.values[:, fluid].min() > 0 and ds.y.values[:, fluid].max() < L
    assert ds.attrs["status"] == "complete"


def test_a_lid_moving_towards_minus_x_is_judged_against_ghia_mirrored(cavity, config, tmp_path) -> None:
    """Ghia et al.'s lid moves towards +x. The scene's run mirrored about x = L/2 (x -> L - x, u -> -u)
    is the cavity with its lid moving towards -x; judged as such (geometry.lid_speed = -1), its metrics
    are the run's own, to the float32 rounding of the mirrored positions."""
    from plugins.validations import evaluate_all
    from sphframe.simulation import Simulation

    sim, ds = cavity
    mirrored = ds.copy(deep=True)
    mirrored["x"] = L - ds.x
    mirrored["u"] = -ds.u
    path = str(tmp_path / "mirrored.nc")
    mirrored.to_netcdf(path)
    backwards = Simulation.build(config("scene=cavity", "method=improved_confined", "geometry.lid_speed=-1"))
    assert [v.name for v in backwards.validations] == ["cavity_centrelines"]
    metrics = {m.name: m.value for m in evaluate_all(backwards.validations, path, backwards)}
    for name in ("cavity", "cavity_u", "cavity_v", "cavity_unsteady"):
        assert metrics[name] == pytest.approx(ds.attrs[f"error_{name}"], rel=1e-4, abs=1e-6), name


def test_the_scene_chooses_its_method_and_the_command_line_wins() -> None:
    """``sphframe scene=cavity`` runs method=improved_confined (configs/scene/cavity.yaml, ``override
    /method``; the method group is listed before the scene in configs/config.yaml), with its corrections;
    ``method=...`` on the command line still wins, corrections included."""
    from sphframe.cli import compose_config

    chosen = compose_config(["scene=cavity"])
    assert chosen["method"]["name"] == "improved_confined" and chosen["boundary"]["name"] == "cdsbt"
    assert list(chosen["correction"]) == ["kgc", "mls", "summation_mean", "shifting", "spray"]
    overridden = compose_config(["scene=cavity", "method=traditional"])
    assert overridden["method"]["name"] == "traditional" and not overridden.get("correction")


def test_a_lid_needs_a_closed_tank(config) -> None:
    """geometry.lid_speed with an open top stops before any compute, naming both keys and what is allowed."""
    from sphframe.registry import ConfigError
    from sphframe.simulation import Simulation

    with pytest.raises(ConfigError) as err:
        Simulation.build(config("scene=cavity", "geometry.open_top=true"))
    msg = str(err.value)
    assert "geometry.lid_speed = 1" in msg and "geometry.open_top = true" in msg
    assert "allowed: geometry.lid_speed = 0 or geometry.open_top = false" in msg


@pytest.mark.parametrize("override, reason", [
    ("fluid.nu=0.0066667", "Re = U L / nu = 150 is not one of Ghia et al.'s (100, 400, 1000, 3200"),
    ("geometry.width=1.2", "the tank is 1.2 x 1 m; Ghia et al.'s cavity is square"),
    ("geometry.lid_speed=0", "geometry 'rectangular_tank' has no moving lid"),
])
def test_the_validation_says_why_it_cannot_judge_a_run(config, override: str, reason: str) -> None:
    """A cavity that is not Ghia et al.'s (another Re, not square, no lid) is run without the validation,
    which says why (the reason is written to sim.nc as validation_left_out)."""
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=cavity", override))
    assert not sim.validations
    assert sim.validations_skipped["cavity_centrelines"].startswith(reason)


def test_ghia_re400_is_picked_when_the_run_is_at_re400(config) -> None:
    """At nu = U L / 400 the validation judges the run against the Re = 400 columns."""
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=cavity", "fluid.nu=0.0025"))
    assert [v.name for v in sim.validations] == ["cavity_centrelines"]
    assert sim.validations[0].reynolds(sim) == pytest.approx(400.0)


@pytest.mark.slow
def test_centre_line_error_converges_at_first_order_with_improved_shifting(tmp_path_factory) -> None:
    """dx = L/80 to 12 s (frames of 9-12 s averaged) against the default-suite's L/40. Measured (session
    39): 0.0114 against 0.023, order 1.0. Asserted: below 0.016, and at most 0.65 of the L/40 bound
    run's error, order >= 0.6. Session 39: 239 s for both runs on two threads (-n 0)."""
    from conftest import run_scene

    _, coarse = run_scene(tmp_path_factory.mktemp("cavity_40"), "scene=cavity", "method=improved_shifting")
    _, fine = run_scene(tmp_path_factory.mktemp("cavity_80"), "scene=cavity", "method=improved_shifting",
                        "run.dx=0.0125", "run.t_end=12", "scene.output_dt=1")
    assert fine.attrs["error_cavity"] < 0.016
    assert fine.attrs["error_cavity"] < 0.65 * coarse.attrs["error_cavity"]


@pytest.mark.slow
def test_improved_confined_at_l80_follows_ghia_with_its_density_held(tmp_path_factory) -> None:
    """The scene's method (improved_confined) at dx = L/80 to 12 s, frames of 9-12 s averaged, against
    Ghia et al.'s Re = 100 profiles, the run where the summation density itself lost a particle through
    the top-right lid corner at t = 1.24 s. Measured (session 40, two threads, about 2 min): cavity
    0.0130 (u 0.0093, v 0.0159), unsteady 0.0035, the mean density 1.0051-1.0067 rho0 from 1 s to 12 s;
    improved_shifting's run in the test above, the same way: 0.0115, its mean density 1.052 rho0 at
    12 s. Asserted: below 0.016, and the fluid's mean density within 0.01 of rho0 in every frame."""
    from conftest import run_scene

    _, ds = run_scene(tmp_path_factory.mktemp("cavity_80_confined"), "scene=cavity", "method=improved_confined",
                      "run.dx=0.0125", "run.t_end=12", "scene.output_dt=1")
    assert ds.attrs["error_cavity"] < 0.016
    fluid = ds.kind.values == 0
    mean = ds.rho.values[:, fluid].mean(axis=1) / 1000.0
    assert np.abs(mean - 1).max() < 0.01, mean


@pytest.mark.slow
def test_re400_at_l80_follows_ghia(tmp_path_factory) -> None:
    """Re = 400 (nu = U L / 400) at dx = L/80 to 30 s, frames of 22.5-30 s averaged, against Ghia et
    al.'s Re = 400 columns, with the scene's method (improved_confined). Measured (session 40, two
    threads with other work beside it, 17 min): cavity 0.0344 (u 0.0228, v 0.0430), unsteady 0.0055, the
    mean density 1.005 rho0 from 5 s to 30 s. improved_shifting (session 39, one thread): 0.0335 (u
    0.0236, v 0.0411), unsteady 0.0169, 1.058 rho0 at 30 s; at L/40 it gives 0.128 (the thinner boundary
    layers need the finer dx). Asserted: below 0.05, and the v line below 0.06."""
    from conftest import run_scene

    _, ds = run_scene(tmp_path_factory.mktemp("cavity_re400"), "scene=cavity", "method=improved_confined",
                      "fluid.nu=0.0025", "run.dx=0.0125",
                      "run.t_end=30", "scene.output_dt=1")
    assert "Re = 400" in ds.attrs["error_cavity_reference"]
    assert ds.attrs["error_cavity"] < 0.05
    assert ds.attrs["error_cavity_v"] < 0.06


@pytest.mark.slow
def test_re1000_at_l80_follows_ghia(tmp_path_factory) -> None:
    """Re = 1000 (nu = U L / 1000) at dx = L/80 to 30 s, frames of 23-30 s averaged, against Ghia et
    al.'s Re = 1000 columns, with the scene's method (improved_confined). Measured (session 40, two
    threads, 9.2 min): cavity 0.0434 (u 0.0370, v 0.0490), unsteady 0.0098, the mean density 1.004-1.006
    rho0; improved_shifting the same way (session 39): 0.091, unsteady 0.019, its mean density 1.053 rho0
    at 30 s. Asserted: below 0.065 and the v line below 0.075 (1.5x)."""
    from conftest import run_scene

    _, ds = run_scene(tmp_path_factory.mktemp("cavity_re1000"), "scene=cavity", "method=improved_confined",
                      "fluid.nu=0.001", "run.dx=0.0125", "run.t_end=30", "scene.output_dt=1")
    assert "Re = 1000" in ds.attrs["error_cavity_reference"]
    assert ds.attrs["error_cavity"] < 0.065
    assert ds.attrs["error_cavity_v"] < 0.075
