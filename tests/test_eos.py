"""Tait equation of state p = B ((rho / rho0)^gamma - 1), B = rho0 c0^2 / gamma (Monaghan 1994,
J. Comput. Phys. 110:399; REFERENCE.md section 2), evaluated in numpy here as the reference."""
from __future__ import annotations

import numpy as np
import pytest

from plugins.eos import Tait


@pytest.mark.parametrize("gamma", [7.0, 1.4])
def test_tait_pressure_matches_the_formula(gamma: float) -> None:
    """gamma = 7 takes the integer-power path, 1.4 the pow path; both give the formula to round-off."""
    eos = Tait(gamma=gamma)
    rho0, c0 = 1000.0, 14.0
    rho = np.linspace(700.0, 1300.0, 1001)
    p = np.empty_like(rho)
    eos.apply(rho, p, rho0, c0)
    b = rho0 * c0 * c0 / gamma
    expected = b * ((rho / rho0) ** gamma - 1.0)
    np.testing.assert_allclose(p, expected, rtol=1e-12, atol=1e-12 * b)
    assert p[500] == pytest.approx(0.0, abs=1e-9 * b)  # rho = rho0: no pressure


@pytest.mark.parametrize("gamma", [7.0, 1.5, 1.0])
def test_elastic_energy_is_the_work_of_compression(gamma: float) -> None:
    """e(rho) = int_rho0^rho p / rho'^2 drho' (the internal energy of a barotropic fluid, Monaghan 2005,
    Rep. Prog. Phys. 68:1703): zero at rest, de/drho = p / rho^2 (central differences of the closed form,
    to 1e-7), and for small compression eps = r - 1 = -+1e-3 the Taylor series c0^2 (eps^2 / 2 + (gamma - 5)
    eps^3 / 6) (the second derivative of e in r at rest is gamma B / rho0, the third (gamma^2 - 5 gamma)
    B / rho0; to 1e-5, the next order eps^2); also for the linear EOS gamma = 1 the bounds allow, whose
    closed form has a log (it divided by gamma - 1)."""
    eos = Tait(gamma=gamma)
    rho0, c0 = 1000.0, 14.0
    rho = np.linspace(700.0, 1300.0, 61)
    assert eos.elastic_energy(np.array([rho0]), rho0, c0)[0] == pytest.approx(0.0, abs=1e-12 * c0 * c0)
    step = 1e-3
    slope = (eos.elastic_energy(rho + step, rho0, c0) - eos.elastic_energy(rho - step, rho0, c0)) / (2 * step)
    p = np.empty_like(rho)
    eos.apply(rho, p, rho0, c0)
    np.testing.assert_allclose(slope, p / rho**2, rtol=1e-7, atol=1e-9 * c0 * c0 / rho0)
    eps = np.array([-1e-3, 1e-3])
    np.testing.assert_allclose(eos.elastic_energy(rho0 * (1 + eps), rho0, c0),
                               c0**2 * (eps**2 / 2 + (gamma - 5) * eps**3 / 6), rtol=1e-5)
    assert (eos.elastic_energy(rho, rho0, c0) >= 0.0).all()


def test_water_at_rest_starts_with_the_hydrostatic_elastic_energy(config) -> None:
    """The still tank laid out at its hydrostatic density stores the elastic energy the energy guard lets
    the fluid give back (sphframe/energy.py). With p = rho0 g (d - y), e = p^2 / (2 rho0^2 c0^2)
    (1 - 2 (gamma + 1) p / (3 rho0 c0^2)) to second order (the series of the closed form), so per unit depth

        E_el = int rho0 e dA = rho0 g^2 W d^3 / (6 c0^2) (1 - (gamma + 1) g d / (2 c0^2)),

    -2.0 % for gamma = 7 at c0^2 = 200 g d; the lattice's rows at mid-cell heights sum (d - y)^2 to
    d^3 / 3 - d dx^2 / 12, -0.25 % at dx = d / 10. Measured 5e-4 from both together; within 2e-3 (the
    third order, (4 g d / c0^2)^2, is 4e-4)."""
    from sphframe.energy import EnergyBudget
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=still_tank", "method=traditional", "run.dx=0.02", "run.output=false",
                                  "run.guard_every=0"))
    sim.prepare()
    f, d = sim.state.fields, sim.derived
    fluid = f["kind"] == 0
    width = sim.plugins["geometry"].width
    depth = d.fluid_depth
    elastic = float(np.dot(f["m"][fluid], sim.plugins["eos"].elastic_energy(f["rho"][fluid], d.rho0, d.c0)))
    gamma = sim.plugins["eos"].p["gamma"]
    analytic = (d.rho0 * d.gravity**2 * width * depth**3 / (6.0 * d.c0**2)
                * (1.0 - (gamma + 1.0) * d.gravity * depth / (2.0 * d.c0**2)) * (1.0 - d.dx**2 / (4.0 * depth**2)))
    assert elastic == pytest.approx(analytic, rel=2e-3)
    budget = EnergyBudget(sim)
    budget.update()
    assert budget.elastic0 > elastic  # the walls, laid out at their hydrostatic density too, store some
