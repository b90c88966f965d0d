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
