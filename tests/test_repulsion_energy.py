"""The potential energy of the repulsive wall force (plugins/repulsion_energy.py), which the energy
budget lets the fluid take (sphframe/energy.py): the potential against the force it integrates, the
pair sums against hand-placed particles, and a wall at rest whose start it accounts for.

The radial force per unit mass (Liu, Shao & Chang 2012, Sci. China Tech. Sci. 55:244; plugins/boundaries.py,
repulsive_term) is K chi(r) f(gamma) / r along x_ij, chi = 1 - r / r_c, gamma = r / (0.75 h), so its
potential is phi(r) = int_r^r_c K chi f / s ds; the normal profile (Monaghan & Kos 1999) pushes along
the wall normal with the same magnitude at the floored distance d' = max(d, d_min), times 1 - t / s.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from plugins.repulsion_energy import force_profile, normal_potential, potential_table, radial_potential
from sphframe.state import WALL_REPULSIVE

K, DX, H = 2.5, 0.01, 0.013  # k c0^2 (m^2/s^2), particle spacing, smoothing length (h = 1.3 dx)
INV_H = 1.0 / (0.75 * H)


def force(r: np.ndarray, cutoff: float) -> np.ndarray:
    return K * (1.0 - r / cutoff) * force_profile(r, INV_H) / r


def reference_potential(r: float, cutoff: float) -> float:
    """int_r^cutoff of the force on 200 001 points (trapezoidal rule)."""
    s = np.linspace(r, cutoff, 200001)
    return float(np.trapezoid(force(s, cutoff), s))


@pytest.mark.parametrize("cutoff", [1.5 * DX, DX / math.sqrt(2.0)])
def test_the_potential_is_the_integral_of_the_force(cutoff: float) -> None:
    """phi(r_c) = 0, -dphi/dr = the force (central differences on the table, 1e-4 relative and 1e-8 of
    the largest force absolute, away from the kinks of f; measured 4e-9), and phi against a fine quadrature to 1e-5 of phi(dx / 4), at the repulsive-only wall's
    cut-off 1.5 dx and the cdsbt wall's 1 / sqrt(2) dx."""
    step, phi = potential_table(K, cutoff, INV_H)
    r = np.arange(len(phi)) * step
    assert phi[-1] == 0.0 and np.all(np.diff(phi) <= 0.0)
    inner = slice(len(phi) // 10, -2)
    slope = -(phi[2:] - phi[:-2]) / (2.0 * step)
    kinks = np.array([2.0 / 3.0, 1.0, 2.0]) / INV_H
    away = np.min(np.abs(r[1:-1, None] - kinks[None, :]), axis=1) > 3 * step
    expected = force(r[1:-1], cutoff)[inner][away[inner]]
    np.testing.assert_allclose(slope[inner][away[inner]], expected, rtol=1e-4, atol=1e-8 * expected.max())
    for x in (0.25 * DX, 0.5 * DX, 0.6 * cutoff):
        assert np.interp(x, r, phi) == pytest.approx(reference_potential(x, cutoff),
                                                     abs=1e-5 * reference_potential(0.25 * DX, cutoff))


def fields(points: list[tuple[float, float, int]], normals: list[tuple[float, float]] | None = None) -> dict:
    x, y, kind = (np.array(v) for v in zip(*points))
    f = {"x": x.astype(float), "y": y.astype(float), "kind": kind.astype(np.int64), "m": np.full(len(x), 0.1)}
    if normals is not None:
        f["nx_ref"], f["ny_ref"] = (np.array(v, dtype=float) for v in zip(*normals))
    return f


def test_the_radial_sum_counts_each_fluid_wall_pair_once() -> None:
    """Two repulsive particles dx apart on the floor, a fluid particle 0.3 dx above the first and one
    beyond the cut-off, a fluid pair 0.2 dx apart: E = m (phi(0.3 dx) + phi(sqrt(1.09) dx)), the fluid pair
    and the far particle adding nothing."""
    cutoff = 1.5 * DX
    f = fields([(0.0, 0.0, WALL_REPULSIVE), (DX, 0.0, WALL_REPULSIVE), (0.0, 0.3 * DX, 0),
                (0.0, 2.0 * DX, 0), (0.0, 2.2 * DX, 0)])
    expected = 0.1 * (reference_potential(0.3 * DX, cutoff) + reference_potential(math.sqrt(1.09) * DX, cutoff))
    assert radial_potential(f, WALL_REPULSIVE, K, cutoff, INV_H) == pytest.approx(expected, rel=1e-5)


def test_the_normal_sum_weighs_the_potential_along_the_wall() -> None:
    """One repulsive particle on a floor, normal (0, 1): a fluid particle at height d and t along the wall
    holds phi_n(d) (1 - t / s); below d_min the force stays at its d_min value, so the potential grows
    linearly; behind the window (d < -dx/2) or beyond s along the wall it holds nothing. The tank turned
    by 90 degrees with the particles turns the normal with it: the same energy."""
    cutoff, back, spacing, d_min = 0.5 * DX, -0.5 * DX, DX, 0.1 * DX
    step, phi = potential_table(K, cutoff, INV_H, d_min)
    table = lambda d: float(np.interp(d, np.arange(len(phi)) * step, phi))
    f_min = float(force(np.array([d_min]), cutoff)[0])

    def energy(px: float, py: float, turned: bool = False) -> float:
        if turned:  # x -> -y, y -> x; the reference normal stays the untilted one
            f = fields([(0.0, 0.0, WALL_REPULSIVE), (-py, px, 0)], [(0.0, 1.0), (0.0, 0.0)])
            return normal_potential(f, WALL_REPULSIVE, K, cutoff, INV_H, back, spacing, d_min, math.pi / 2)
        f = fields([(0.0, 0.0, WALL_REPULSIVE), (px, py, 0)], [(0.0, 1.0), (0.0, 0.0)])
        return normal_potential(f, WALL_REPULSIVE, K, cutoff, INV_H, back, spacing, d_min, 0.0)

    assert energy(0.25 * DX, 0.3 * DX) == pytest.approx(0.1 * table(0.3 * DX) * 0.75, rel=1e-9)
    assert energy(0.0, -0.2 * DX) == pytest.approx(0.1 * (table(d_min) + f_min * 0.3 * DX), rel=1e-9)
    assert energy(0.25 * DX, 0.3 * DX, turned=True) == pytest.approx(energy(0.25 * DX, 0.3 * DX), rel=1e-9)
    for outside in ((0.0, -0.6 * DX), (1.1 * DX, 0.2 * DX), (0.0, 0.6 * DX)):
        assert energy(*outside) == 0.0


def test_the_wall_potential_accounts_for_a_repulsive_wall_s_start(tmp_path) -> None:
    """Water at rest in section A with its baffle, walls of repulsive particles alone (cut-off 1.5 dx,
    k = 0.01, dx = 6 mm, t = 0.05 s). The lattice lays the first fluid row inside the cut-off, and the
    force pushes it off: the fluid gains 0.015 of M (g d + v_ref^2) beyond its initial kinetic energy,
    the work of gravity and its elastic energy, more than the guard's tolerance on top of them, so before
    session 35 (without the wall's store) the tightened guard stopped it. The wall's initial potential
    energy, 0.017 of the scale, accounts for all of it (measured: 0.0023 below). Traditional SPH."""
    from conftest import run_scene

    sim, ds = run_scene(tmp_path, "scene=case1_baffle", "method=traditional", "boundary=repulsive",
                        "excitation.theta0=0", "run.dx=0.006", "run.t_end=0.05", "scene.output_dt=0.001",
                        "scene.probes=[]")
    budget = sim.guard.energy
    assert ds.attrs["energy_wall_initial"] == budget.wall0 and ds.attrs["energy_scale"] == budget.scale
    gained = (ds.energy_kinetic.values - ds.energy_kinetic.values[0] - ds.energy_work.values
              - ds.attrs["energy_elastic_initial"]) / budget.scale
    assert gained.max() > 2 * sim.run_cfg["guard_energy_tolerance"]
    assert budget.wall0 / budget.scale > gained.max()
    assert ds.attrs["status"] == "complete"


@pytest.mark.parametrize("boundary", ["cdsbt_radial", "cdsbt_normal", "repulsive"])
def test_the_applied_force_is_the_potential_s_gradient(config, boundary: str) -> None:
    """The force the generated pair loop applies (the F_GAMMA code of plugins/boundaries.py) against
    -grad E_wall / m_i, E_wall from :meth:`Boundary.stored_energy` (the numpy ``force_profile`` and the
    table of plugins/repulsion_energy.py): central differences of E_wall under a move of one particle
    by 1e-3 dx. The still tank's first fluid row, at rest (no contact term), spread over one spacing of
    the repulsive particles and over heights 0.11-0.65 dx above the floor's repulsive particles, which
    puts gamma on all three pieces of f for the repulsive-only wall's cut-off, on the first one or two
    for cdsbt's (the normal profile's d_min = 0.1 dx kink is left out of the differences' reach).
    Radial profile (cdsbt with its cut-off dx / sqrt 2, and the repulsive-only wall's 1.5 dx): both
    components, each pair's force central, a gradient. Normal profile: the normal component (the
    tangential weight 1 - t / s makes the force not quite a gradient, plugins/repulsion_energy.py).
    The normal component within 1e-3 relative (measured at most 1.1e-4: the table's and the
    differences' error), the tangential within 1e-4 of the row's largest force (measured 3.5e-5; it
    nearly cancels between neighbours). A change of 1-2 % in any one piece of f fails it (checked).
    """
    from sphframe.codegen import build_pass
    from sphframe.simulation import Simulation

    method, *profile = boundary.split("_")
    overrides = ["scene=still_tank", "scene.probes=[]"]
    if method == "cdsbt":
        overrides += ["method=improved", f"boundary.profile={profile[0]}"]
    else:
        overrides += ["method=traditional", "boundary=repulsive"]
    sim = Simulation.build(config(*overrides))
    f, d = sim.state.fields, sim.derived
    fluid, rep = f["kind"] == 0, f["kind"] == WALL_REPULSIVE
    width = sim.plugins["geometry"].p["width"]
    floor_y = f["y"][rep & (f["x"] > 0.3 * width) & (f["x"] < 0.7 * width)].min()
    row = np.flatnonzero(fluid & (f["y"] < f["y"][fluid].min() + 0.1 * d.dx)
                         & (f["x"] > 3 * d.dx) & (f["x"] < width - 4 * d.dx))[:24]
    x0 = np.floor(f["x"][row].min() / d.dx) * d.dx
    phase = np.arange(len(row)) / len(row)
    f["x"][row] = x0 + (3.0 * np.arange(len(row)) + phase) * d.dx  # far apart: no fluid pair matters here
    f["y"][row] = floor_y + (0.11 + 0.54 * phase) * d.dx
    heights = f["y"][row].copy()
    f["u"][:] = 0.0
    f["v"][:] = 0.0
    sim.graph.get("neighbour_search").run()
    f = sim.state.fields  # the search sorts the particles by cell
    moved = np.flatnonzero(np.isin(f["y"], heights) & (f["kind"] == 0))
    assert len(moved) == len(row)
    for name in ("ax", "ay"):
        f[name][:] = 0.0
    bnd, kernel = sim.plugins["boundary"], sim.plugins["kernel"]
    npass = build_pass("test_repulsion_gradient", bnd.terms(d.c0, d.dx, d.h), kernel.w_func, kernel.dwdr_func,
                       False, 0)
    npass.bind(f, sim.grid, d.h, kernel.sigma(d.h, 2), d.support**2)()
    applied = np.stack([f["ax"][moved], f["ay"][moved]], axis=1)

    eps = 1e-3 * d.dx
    energy = lambda: bnd.stored_energy(f, d.c0, d.dx, d.h, 0.0)
    gradient = np.zeros_like(applied)
    for k, i in enumerate(moved):
        for axis, name in enumerate(("x", "y")):
            f[name][i] += eps
            up = energy()
            f[name][i] -= 2 * eps
            down = energy()
            f[name][i] += eps
            gradient[k, axis] = -(up - down) / (2 * eps * f["m"][i])
    scale = np.abs(applied[:, 1]).max()
    assert (applied[:, 1] > 0).sum() >= len(moved) // 2 and (applied[:, 1] >= 0).all()  # pushed up, or out of reach
    np.testing.assert_allclose(gradient[:, 1], applied[:, 1], rtol=1e-3, atol=1e-6 * scale)
    if profile != ["normal"]:
        np.testing.assert_allclose(gradient[:, 0], applied[:, 0], rtol=0, atol=1e-4 * scale)
