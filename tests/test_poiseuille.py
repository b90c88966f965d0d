"""Start-up of plane Poiseuille flow, periodic in x, against the series solution of Morris, Fox & Zhu
1997 (J. Comput. Phys. 136:214, eq. 21; tabulated in plugins/data/morris1997_poiseuille_series_COMPUTED.csv).

Walls at y = 0 and y = L = 1 mm, nu = 1e-6 m^2/s, body force F = 2e-4 m/s^2 along x, from rest; the
steady peak is F L^2 / (8 nu) = 2.5e-5 m/s. The error is the RMS over the rows of particles and the
reference times 0.0225, 0.045, 0.1125, 0.225 s of (row mean u - series u) / (F L^2 / 8 nu)
(validation ``poiseuille_profile``).

The wall particles (dynamic particles and cdsbt dummies alike) bring into the laminar viscous term,
by default, 2 v_wall minus the fluid's Shepard average around them (viscosity.wall_velocity =
extrapolated, Adami, Hu & Adams 2012). With the wall's own velocity (wall_velocity = wall) the fluid
slips a little at the wall: the measured profile runs ahead of the series by a nearly uniform offset
that halves with dx (first order), and grows with t as the wall shear builds up. Measured (session 24,
traditional, dx = L/10, L/20, L/40, L/80): extrapolated 0.99 %, 0.31 %, 0.097 %, 0.036 % (orders 1.7,
1.65, 1.4); wall 9.6 %, 5.0 %, 2.5 %.
"""
from __future__ import annotations


import numpy as np
import pytest

from sphframe.registry import ConfigError

L = 1e-3
NU = 1e-6
F = 2e-4


# ----------------------------------------------------------------------------- periodic neighbours
def _random_particles(n: int, period: float, height: float, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    f = {k: np.zeros(n) for k in ("u", "v", "p", "cnt", "sx", "sr")}
    f["x"] = rng.uniform(0.0, period, n)
    f["y"] = rng.uniform(0.0, height, n)
    f["rho"] = np.ones(n)
    f["m"] = np.ones(n)
    f["kind"] = np.zeros(n, dtype=np.int64)
    f["pid"] = np.arange(n, dtype=np.int64)
    return f


@pytest.mark.parametrize("period", [1.0, 0.61])
def test_periodic_neighbour_search_matches_brute_force_minimum_image(period: float) -> None:
    """Every pair within the support found by the generated periodic pass, with its minimum-image x_ij,
    is the brute-force set: same neighbour count, same sum of x_ij and of r^2 for every particle.
    The period 0.61 is no multiple of the support (cells enlarged to 0.203)."""
    from sphframe import registry
    from sphframe.codegen import Term, build_pass
    from sphframe.neighbours import CellGrid

    kernel = registry.build("kernel", {"name": "cubic_spline"})
    h, height, n = 0.1, 0.6, 400
    support = 2.0 * h
    f = _random_particles(n, period, height, seed=7)
    grid = CellGrid(0.0, -support, period, height + support, support, n, period_x=period)
    assert grid.ncx * grid.cell_size == pytest.approx(period) and grid.cell_size >= support
    grid.sort(f, ["x", "y", "pid"])
    term = Term("pairs", "neighbour count, sum x_ij, sum r^2", "test",
                pair="c_acc += 1.0\nsx_acc += xij\nsr_acc += r2",
                accumulators={"c_acc": "cnt", "sx_acc": "sx", "sr_acc": "sr"})
    npass = build_pass("test_periodic_pairs", [term], kernel.w_func, kernel.dwdr_func, period_x=period)
    npass.bind(f, grid, h, 1.0, support**2)()
    xij = f["x"][:, None] - f["x"][None, :]
    xij -= period * np.round(xij / period)
    r2 = xij**2 + (f["y"][:, None] - f["y"][None, :]) ** 2
    near = (r2 < support**2) & (r2 >= 1e-12 * h * h)
    assert near.sum() > 10 * n  # a real test: about 25 neighbours each
    assert np.array_equal(near.sum(axis=1), f["cnt"])
    assert np.allclose((xij * near).sum(axis=1), f["sx"], atol=1e-12)
    assert np.allclose((r2 * near).sum(axis=1), f["sr"], atol=1e-12)


def test_wrap_keeps_fluid_in_one_period() -> None:
    from sphframe.neighbours import wrap_x

    x = np.array([-0.25, 0.0, 0.5, 1.0, 1.75, -1e-17, 3.0])
    kind = np.array([0, 0, 0, 0, 0, 0, 1])
    wrap_x(x, kind, 0.0, 1.0)
    assert np.allclose(x[:5], [0.75, 0.0, 0.5, 0.0, 0.75])
    assert 0.0 <= x[5] < 1.0
    assert x[6] == 3.0  # walls are left alone


def test_non_periodic_passes_are_generated_as_before(config) -> None:
    """Periodicity is chosen at build time: a scene with walls all round compiles no wrap code."""
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=still_tank"))
    assert "xshift" not in sim.passes["forces"].source and "periodic_wrap" not in sim.graph.names()
    assert "body_force" not in [t.name for t in sim.graph.get("forces").terms]
    per = Simulation.build(config("scene=poiseuille"))
    assert "xshift" in per.passes["forces"].source and "periodic_wrap" in per.graph.names()
    assert "body_force" in [t.name for t in per.graph.get("forces").terms]


def test_periodic_configuration_errors(config) -> None:
    """Key, value and what is allowed. By hand: 1 mm / 3e-5 m = 33.3, so dx = 1 mm / 33 = 3.0303e-05 m,
    suggested in full so that it passes (session 42: to six digits, the suggestion was itself refused);
    kernel support = 2 h = 2 x 2.0 dx = 0.1 mm at dx = 25 um, three of them 0.3 mm."""
    from sphframe.simulation import Simulation

    with pytest.raises(ConfigError, match=r"run.dx = 3e-05 does not divide geometry.length = 0.001 \(the period\); "
                                         r"allowed: run.dx = geometry.length / n for a whole n to 1e-9, e.g. "
                                         r"3.0303030303030302e-05 \(n = 33\)"):
        Simulation.build(config("scene=poiseuille", "run.dx=3e-5"))
    Simulation.build(config("scene=poiseuille", f"run.dx={1e-3 / 33!r}"))  # the suggestion passes
    with pytest.raises(ConfigError, match=r"geometry.length = 0.00025 is shorter than 3 kernel supports "
                                         r"\(3 x 0.0001 m\) at run.dx = 2.5e-05; "
                                         r"allowed: geometry.length >= 0.0003 m or a smaller run.dx"):
        Simulation.build(config("scene=poiseuille", "geometry.length=2.5e-4", "kernel.h_factor=2.0"))
    with pytest.raises(ConfigError, match=r"excitation = 'sway' moves the walls of geometry 'periodic_channel', "
                                         r"which is periodic in x; allowed: excitation = none"):
        Simulation.build(config("scene=poiseuille", "excitation=sway"))
    with pytest.raises(ConfigError, match=r"scene.body_force_x = 1.0 with excitation 'roll', which moves the tank; "
                                         r"allowed: scene.body_force_x = 0 when the tank moves"):
        Simulation.build(config("scene=still_tank", "excitation=roll", "+scene.body_force_x=1.0"))


def test_series_reproduces_the_table() -> None:
    """The series of Morris et al. 1997 (eq. 21) evaluated by the validation equals the table to its
    7 digits at every reference time, and the steady column is F y (L - y) / (2 nu)."""
    from plugins.validations import MORRIS_POISEUILLE, poiseuille_series, reference_table, reference_times

    tab = reference_table(MORRIS_POISEUILLE)
    y = tab[:, 0] * L
    peak = F * L**2 / (8 * NU)
    assert tab[:, -1].max() == pytest.approx(peak, rel=1e-12)
    for k, t in enumerate(reference_times()):
        assert np.abs(poiseuille_series(y, t, F, NU, L) - tab[:, k + 1]).max() < 1e-6 * peak
    assert np.allclose(F * y * (L - y) / (2 * NU), tab[:, -1], atol=1e-12 * peak)


# ----------------------------------------------------------------------------- the scene
# (method, viscosity.wall_velocity) -> measured at L/40 (session 24): RMS over all rows and times, at
# t = 0.0225 s, at t = 0.225 s, each over the steady peak F L^2 / (8 nu); the bounds are those plus a margin
MEASURED = {("traditional", "extrapolated"): (0.00097, 0.00049, 0.00144),
            ("improved", "extrapolated"): (0.00097, 0.00049, 0.00145),
            ("traditional", "wall"): (0.0251, 0.0070, 0.0412)}
BOUNDS = {"extrapolated": (0.0015, 0.001, 0.002), "wall": (0.03, 0.01, 0.045)}


@pytest.fixture(scope="module", params=list(MEASURED), ids=lambda p: "-".join(p))
def poiseuille_run(request, tmp_path_factory):
    from conftest import run_scene

    method, wall = request.param
    sim, ds = run_scene(tmp_path_factory.mktemp(f"poiseuille_{method}_{wall}"), "scene=poiseuille",
                        f"method={method}", f"viscosity.wall_velocity={wall}")
    return sim, ds, wall


def test_startup_profile_matches_morris_series(poiseuille_run) -> None:
    """Plane Poiseuille start-up at the scene's dx = L/40 against the series of Morris, Fox & Zhu 1997
    (J. Comput. Phys. 136:214, eq. 21) at t = 0.0225, 0.045, 0.1125, 0.225 s (measured: MEASURED above).
    Traditional and improved alike, the flow having no pressure gradient. The extrapolated wall velocity
    is 26x closer than the wall's own, whose error is the first-order wall slip (9.6 % at L/10, 5.0 % at
    L/20)."""
    sim, ds, wall = poiseuille_run
    overall, first, last = BOUNDS[wall]
    assert ds.attrs["error_poiseuille"] < overall
    assert ds.attrs["error_poiseuille_t22p5ms"] < first
    assert ds.attrs["error_poiseuille_t225ms"] < last
    assert "Morris" in ds.attrs["error_poiseuille_reference"]
    assert set(ds.attrs["error_metrics"].split()) == {"poiseuille", "poiseuille_t22p5ms", "poiseuille_t45ms",
                                                      "poiseuille_t112p5ms", "poiseuille_t225ms"}
    # the flow stays parallel (measured |v| <= 6.4e-6 of the peak, improved; 1e-6, traditional)
    fluid = ds.kind.values == 0
    assert np.abs(ds.v.values[:, fluid]).max() < 1e-4 * F * L**2 / (8 * NU)
    assert ("wall_velocity" in sim.graph.names()) == (wall == "extrapolated")


# viscosity -> measured at L/40 with a kernel twice dx wide (kernel.h_factor = 2), traditional (session 41):
# RMS over all rows and times, at t = 0.0225 s, at t = 0.225 s; the bounds 1.5x these
WIDE_KERNEL = {"laminar": (0.0041, 0.0011, 0.0070), "stress": (0.00134, 0.00094, 0.00173)}


@pytest.mark.parametrize("viscosity", list(WIDE_KERNEL))
def test_wide_kernel_startup_matches_morris_series(tmp_path, viscosity: str) -> None:
    """The same start-up with kernel.h_factor = 2, with the laminar term's Laplacian form (the default)
    and its stress-divergence form (viscosity = stress, no-slip walls at the extrapolated velocity),
    against the series of Morris, Fox & Zhu 1997. At this width the stress form is the closer
    (WIDE_KERNEL); at the scene's h = 1.3 dx the Laplacian form is (the test above; the stress form,
    improved: 0.0021), and without its stabilisation the stress form's rows alternate and its
    error is 0.026 (viscosity.stabilisation = 0, improved, h = 1.3 dx)."""
    from conftest import run_scene

    sim, ds = run_scene(tmp_path, "scene=poiseuille", "method=traditional", "kernel.h_factor=2.0",
                        f"viscosity={viscosity}")
    overall, first, last = (1.5 * e for e in WIDE_KERNEL[viscosity])
    assert ds.attrs["error_poiseuille"] < overall
    assert ds.attrs["error_poiseuille_t22p5ms"] < first
    assert ds.attrs["error_poiseuille_t225ms"] < last
    fluid = ds.kind.values == 0
    assert np.abs(ds.v.values[:, fluid]).max() < 1e-4 * F * L**2 / (8 * NU)
    assert ("viscous_stress" in sim.graph.names()) == (viscosity == "stress")


def test_mass_is_exact_and_no_particle_leaves_the_channel(poiseuille_run) -> None:
    """Fixed particle masses fill length x L exactly; every fluid particle stays inside one period in x
    and between the walls; the walls do not move and their own velocity stays zero (the extrapolated no-slip
    velocity is a separate field, u_visc, v_visc, read by the laminar term alone)."""
    sim, ds, _ = poiseuille_run
    geom = sim.plugins["geometry"]
    f = sim.state.fields
    fluid_now = f["kind"] == 0
    assert f["m"][fluid_now].sum() == pytest.approx(1000.0 * geom.p["length"] * geom.p["width"], rel=1e-12)
    fluid = ds.kind.values == 0
    assert fluid.sum() == sim.state.n_fluid
    x, y = ds.x.values[:, fluid], ds.y.values[:, fluid]
    assert np.isfinite(x).all() and np.isfinite(y).all()
    assert x.min() >= 0.0 and x.max() < geom.p["length"]
    assert y.min() > 0.0 and y.max() < geom.p["width"]
    walls = ~fluid
    assert np.all(ds.u.values[:, walls] == 0.0) and np.all(ds.v.values[:, walls] == 0.0)


@pytest.mark.parametrize("method", ["traditional", "improved"])
def test_fast_channel_flow_goes_round_and_stays_in(tmp_path, method) -> None:
    """The Morris flow moves 0.2 dx by 0.225 s; to cross the seam many times, the same channel at
    L/20 with F = 20 m/s^2 (v_max 0.3 m/s, so c0 = 3 m/s; default Verlet, the time step being acoustic
    here) for 15 ms: the fastest rows travel 2.25 periods. Measured: every fluid particle stays in
    [0, length) x (0, L), the mass is exact, |rho/rho0 - 1| < 0.5 %."""
    from conftest import run_scene

    sim, ds = run_scene(tmp_path, "scene=poiseuille", f"method={method}", "run.dx=5e-5", "scene.body_force_x=20.0",
                        "fluid.v_max=0.3", "run.t_end=0.015", "scene.output_dt=0.0005", "integrator.euler_every=40")
    length, width = sim.plugins["geometry"].p["length"], sim.plugins["geometry"].p["width"]
    fluid = ds.kind.values == 0
    x, y = ds.x.values[:, fluid], ds.y.values[:, fluid]
    step = np.diff(x, axis=0)
    step -= length * np.round(step / length)  # frames 0.5 ms apart: at most 0.15 mm per frame
    travelled = step.sum(axis=0)
    assert travelled.max() > 2.0 * length
    assert np.isfinite(x).all() and x.min() >= 0.0 and x.max() < length
    assert y.min() > 0.0 and y.max() < width
    f = sim.state.fields
    assert f["m"][f["kind"] == 0].sum() == pytest.approx(1000.0 * length * width, rel=1e-12)
    assert np.abs(ds.rho.values[:, fluid] / 1000.0 - 1.0).max() < 0.005
