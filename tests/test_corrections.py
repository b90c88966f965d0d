"""The paper's corrections on particle sets with full and cut supports.

KGC (eqs. 3-4 of Liu, Zhou & Shao 2014; Bonet & Lok 1999): sum_j V_j (f_j - f_i) L_i grad_i W_ij is the
exact gradient of a linear f, wherever L_i is inverted (the guard keeps L = I only where det M < det_min).
Shepard and first-order MLS re-initialisation (Colagrossi & Landrini 2003) restore a constant density.
The tests use the solver's own generated passes on the still tank, whose supports are cut by the free
surface and, with the repulsive wall (which takes no part in the sums), by the walls.
"""
from __future__ import annotations

import numpy as np
import pytest

from sphframe.codegen import Term, build_pass
from sphframe.simulation import Simulation

A, B, C = 2.5, -1.5, 7.0  # f = A x + B y + C


def gradient_term() -> Term:
    return Term(
        name="test_gradient",
        doc="sum_j V_j (f_j - f_i) L_i grad_i W_ij",
        reason="test",
        reads=("f", "kgc_l00", "kgc_l01", "kgc_l11"),
        init="fi = f[i]\ncl00 = kgc_l00[i]\ncl01 = kgc_l01[i]\ncl11 = kgc_l11[i]",
        pair="""
            df = m_j / rho_j * (f[j] - fi)
            tgx += df * (cl00 * gx + cl01 * gy)
            tgy += df * (cl01 * gx + cl11 * gy)
        """,
        accumulators={"tgx": "grad_x", "tgy": "grad_y"},
    )


def linear_gradient(config, jitter: float, corrected: bool):
    cfg = config("scene=still_tank", "boundary=repulsive", "correction=[kgc]", "scene.probes=[]")
    sim = Simulation.build(cfg)
    f = sim.state.fields
    fluid = f["kind"] == 0
    rng = np.random.default_rng(1)
    d = sim.derived
    f["x"][fluid] += jitter * d.dx * rng.uniform(-1, 1, fluid.sum())
    f["y"][fluid] += jitter * d.dx * rng.uniform(-1, 1, fluid.sum())
    sim.graph.get("neighbour_search").run()
    sim.graph.get("eos").run()
    if corrected:
        sim.graph.get("kgc_matrix").run()
    for name in ("f", "grad_x", "grad_y"):
        sim.state.add(name)
    f["f"][:] = A * f["x"] + B * f["y"] + C
    kernel = sim.plugins["kernel"]
    p = build_pass("test_gradient", [gradient_term()], kernel.w_func, kernel.dwdr_func, True, 0)
    p.bind(f, sim.grid, d.h, kernel.sigma(d.h, 2), d.support**2)()
    fluid = f["kind"] == 0
    err = np.hypot(f["grad_x"] - A, f["grad_y"] - B)[fluid] / np.hypot(A, B)
    inverted = ~((f["kgc_l00"] == 1.0) & (f["kgc_l01"] == 0.0))[fluid]
    depth = (d.fluid_depth - f["y"][fluid])
    near_wall = np.minimum(f["x"][fluid], sim.plugins["geometry"].p["width"] - f["x"][fluid]) < d.support
    cut = near_wall | (f["y"][fluid] < d.support) | (depth < d.support)
    return err, inverted, cut


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_kgc_gradient_of_a_linear_field_is_exact(config, jitter: float) -> None:
    err, inverted, cut = linear_gradient(config, jitter, corrected=True)
    assert inverted.mean() > 0.9
    assert (inverted & cut).sum() > 100  # wall- and surface-cut supports are among the exact ones
    assert (inverted & ~cut).sum() > 100
    assert err[inverted].max() < 1e-10


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_without_kgc_the_gradient_is_not_exact(config, jitter: float) -> None:
    err, _, cut = linear_gradient(config, jitter, corrected=False)
    assert err[cut].max() > 0.2           # a cut support loses a large part of the gradient
    if jitter > 0:
        assert np.median(err[~cut]) > 1e-3  # disorder spoils it in the interior too


def reinit_setup(config, method: str):
    cfg = config("scene=still_tank", "boundary=cdsbt", f"correction=[{method}]", "scene.probes=[]",
                 "scene.gravity=0", "kernel.h_factor=1.3")  # measured at 1.3 dx
    sim = Simulation.build(cfg)
    sim.graph.get("neighbour_search").run()
    return sim, sim.state.fields, sim.state.fields["kind"] == 0


def reinit(sim) -> None:
    for stage in sim.graph.by_schedule("every"):
        stage.run()


@pytest.mark.parametrize("method", ["shepard", "mls"])
def test_density_reinitialisation_keeps_a_constant_field_everywhere(config, method: str) -> None:
    """A constant density comes back to round-off, also where the free surface cuts the support."""
    sim, f, fluid = reinit_setup(config, method)
    f["rho"][:] = 1003.0
    step = f["rho"][fluid] - f["rho_old"][fluid]
    reinit(sim)
    assert np.abs(f["rho"][fluid] - 1003.0).max() < 1e-9
    # the Verlet level rho_old moves with rho: the increment rho - rho_old is kept
    np.testing.assert_allclose(f["rho"][fluid] - f["rho_old"][fluid], step, atol=1e-9)


def lattice_noise_reduction(h_factor: float, passes: int) -> float:
    """RMS reduction of white density noise by ``passes`` kernel-weighted means on an infinite square
    lattice: one pass is rho_i <- sum_j w_ij rho_j with w_ij = W(r_ij) / sum_k W(r_ik), so the RMS of
    independent noise falls by 1 / sqrt(sum_j K_ij^2), K the n-fold convolution of the stencil w
    (the variance of a weighted sum of independent variables). Shepard's rho_i = sum_j m_j W_ij /
    sum_j V_j W_ij is this mean to first order in the noise."""
    from plugins.kernels import cubic_spline_w

    reach = int(np.ceil(2 * h_factor))
    k = np.arange(-reach, reach + 1)
    r = np.hypot(*np.meshgrid(k, k))
    w = np.vectorize(lambda q: cubic_spline_w(q, 1.0 / h_factor, 1.0))(r)
    size = 2 * (2 * reach + 1) * passes
    stencil = np.zeros((size, size))
    stencil[: 2 * reach + 1, : 2 * reach + 1] = w / w.sum()
    kernel = np.real(np.fft.ifft2(np.fft.fft2(stencil) ** passes))
    return float(1.0 / np.sqrt((kernel**2).sum()))


NOISE_SEEDS = 8


@pytest.mark.parametrize("method", ["shepard", "mls"])
def test_density_reinitialisation_removes_noise(config, method: str) -> None:
    """2 % white noise on the density, the variance pooled over 8 realisations (a single one of the
    1 000 particles is too few: its ten-pass reduction spreads from 6x to 10x). Against the lattice
    theory (:func:`lattice_noise_reduction`, h = 1.3 dx: 2.65x after one pass, 8.19x after ten):
    one pass within 5 % for both (measured 2.62x Shepard, 2.56x MLS); ten passes within 15 % for
    Shepard (measured 8.09x); MLS, exact for linear fields, leaves the linear part of the noise where the
    free surface and the walls cut the support and smooths less: at least 0.75 of the theory
    (measured 7.16x, 0.87 of it). Noise is drawn per particle id, so it does not depend on the sort order."""
    sim, f, fluid = reinit_setup(config, method)
    rho0 = sim.derived.rho0
    def variance() -> float:
        return float(np.mean((f["rho"][f["kind"] == 0] / rho0 - 1.0) ** 2))

    before = after_one = after_ten = 0.0
    for seed in range(NOISE_SEEDS):
        noise = np.random.default_rng(seed).standard_normal(int(f["pid"].max()) + 1)
        f["rho"][fluid] = rho0 * (1.0 + 0.02 * noise[f["pid"][fluid]])
        f["rho"][~fluid] = rho0
        before += variance()
        reinit(sim)
        after_one += variance()
        for _ in range(9):
            reinit(sim)
        after_ten += variance()
    one, ten = np.sqrt(before / after_one), np.sqrt(before / after_ten)
    theory_one, theory_ten = lattice_noise_reduction(1.3, 1), lattice_noise_reduction(1.3, 10)
    assert one == pytest.approx(theory_one, rel=0.05)
    if method == "shepard":
        assert ten == pytest.approx(theory_ten, rel=0.15)
    else:
        assert ten > 0.75 * theory_ten


def test_mls_is_exact_for_a_linear_density_where_shepard_is_not(config) -> None:
    """First-order MLS reproduces a linear field (its defining property); Shepard only a constant."""
    errs = {}
    for method in ("mls", "shepard"):
        sim, f, fluid = reinit_setup(config, method)
        f["rho"][:] = 1000.0 + 50.0 * f["y"]
        reinit(sim)
        fl = f["kind"] == 0
        errs[method] = np.abs(f["rho"][fl] - (1000.0 + 50.0 * f["y"][fl])).max()
    assert errs["mls"] < 1e-8
    assert errs["shepard"] > 1e-3


@pytest.mark.parametrize("method", ["improved", "traditional"])
def test_summation_density_is_rho0_on_the_lattice_and_ignores_the_carried_density(config, method: str) -> None:
    """The summation density (Monaghan 1992) sum_j m_j W_ij of the cavity's start lattice, with cdsbt's
    dummies or the dynamic wall particles continuing it past the walls (cdsbt's repulsive row left out),
    is rho0 at every fluid particle to the lattice sum of the cubic spline at h = 1.3 dx (measured
    0.999947 everywhere, corners included), whatever density the particles carried before: unlike
    Shepard and MLS, which filter the carried field and keep a uniform drift, it reads the positions."""
    sim = Simulation.build(config("scene=cavity", f"method={method}", "correction=[summation]"))
    f = sim.state.fields
    fluid = f["kind"] == 0
    f["rho"][fluid] = 1.06 * sim.derived.rho0  # a drift: the carried density 6 % high everywhere
    sim.graph.get("neighbour_search").run()
    sim.graph.get("summation").run()
    fluid = f["kind"] == 0
    assert np.abs(f["rho"][fluid] / sim.derived.rho0 - 0.999947).max() < 1e-5


def test_summation_mean_resets_the_mean_and_keeps_the_carried_field(config) -> None:
    """correction 'summation_mean' scales the carried density by one factor, sum_f (sum_j m_j W_fj) /
    sum_f rho_f: on the cavity's start lattice, whose summation density is 0.999947 rho0 everywhere
    (the test above), a carried field 6 % high with a 1 % bump along y comes back with the lattice's
    mean and the bump's shape: every ratio rho_i / rho_j as carried, to rounding. The wall particles'
    densities are not touched (cdsbt sets them from the fluid)."""
    sim = Simulation.build(config("scene=cavity", "method=improved_confined"))
    f = sim.state.fields
    sim.graph.get("neighbour_search").run()  # sorts the particles: the masks below come after it
    fluid = f["kind"] == 0
    rho0 = sim.derived.rho0
    carried = rho0 * 1.06 * (1 + 0.01 * f["y"][fluid])
    f["rho"][fluid] = carried
    walls = f["rho"][~fluid].copy()
    sim.graph.get("summation_mean").run()
    got = f["rho"][fluid]
    assert got.mean() / rho0 == pytest.approx(0.999947, abs=1e-6)
    assert np.abs(got / got.mean() - carried / carried.mean()).max() < 1e-12
    assert np.array_equal(f["rho"][~fluid], walls)


def test_summation_density_is_refused_with_a_free_surface(config) -> None:
    """At a free surface the summation misses the neighbours above and reads low, so a scene with one
    stops before any compute, naming what makes the surface and what is allowed."""
    from sphframe.registry import ConfigError

    with pytest.raises(ConfigError) as err:
        Simulation.build(config("scene=still_tank", "correction=[summation]"))
    msg = str(err.value)
    assert "correction 'summation' with scene.fill_ratio = 0.5: the water has a free surface" in msg
    assert "allowed: 'summation' in a tank the water fills" in msg
    with pytest.raises(ConfigError, match="scene.column_width = 1"):
        Simulation.build(config("scene=dam_break", "correction=[summation]", "scene.fill_ratio=1.0"))
    Simulation.build(config("scene=couette", "correction=[summation]"))  # a full periodic channel is fine
    with pytest.raises(ConfigError, match="correction 'summation_mean' with scene.fill_ratio = 0.5"):
        Simulation.build(config("scene=still_tank", "method=improved_confined"))
