"""Equations of state p(rho) for weakly compressible SPH."""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphframe.registry import Param, Plugin, register


@njit(cache=True, parallel=True, fastmath=True)
def tait_pressure(rho, p, rho0, b, gamma):
    """p = B ((rho / rho0)^gamma - 1) for every particle. An integer ``gamma`` compiles to repeated
    multiplication, a float one to pow: on 24 000 particles (2 threads) 98 against 607 us per call,
    pressures equal to 1.2e-10 relative (measured in session 9)."""
    for i in prange(rho.shape[0]):
        p[i] = b * ((rho[i] / rho0) ** gamma - 1.0)


def tait_elastic_energy(rho: np.ndarray, rho0: float, b: float, gamma: float) -> np.ndarray:
    """Elastic energy per unit mass stored by compressing to rho, e(rho) = int_rho0^rho p / rho'^2 drho'
    (the internal energy of a barotropic fluid, de/dt = (p / rho^2) drho/dt, which the continuity
    equation feeds; Monaghan 2005, Rep. Prog. Phys. 68:1703). For the Tait equation, r = rho / rho0:

        e = (B / rho0) (r^(gamma - 1) / (gamma - 1) + 1 / r - gamma / (gamma - 1)),

    and for gamma = 1, the linear p = B (r - 1), its limit e = (B / rho0) (ln r + 1 / r - 1); zero at
    rest and c0^2 (r - 1)^2 / 2 for small compression. Evaluated once per run, not per step."""
    r = np.asarray(rho, dtype=np.float64) / rho0
    if gamma == 1.0:
        return (b / rho0) * (np.log(r) + 1.0 / r - 1.0)
    return (b / rho0) * (r ** (gamma - 1.0) / (gamma - 1.0) + 1.0 / r - gamma / (gamma - 1.0))


class EquationOfState(Plugin):
    kind = "eos"

    def elastic_energy(self, rho: np.ndarray, rho0: float, c0: float) -> np.ndarray:
        """Elastic energy per unit mass, e(rho) = int_rho0^rho p / rho'^2 drho' (J/kg), per particle."""
        raise NotImplementedError(f"eos {self.name!r} does not state its elastic energy")


@register
class Tait(EquationOfState):
    """Tait equation (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110:399):

    p = B ((rho / rho0)^gamma - 1), B = rho0 c0^2 / gamma, c0 = c0_factor x the largest expected speed
    (REFERENCE.md section 2: c0 = 10 to 20 times sqrt(g h) for sloshing).
    """

    name = "tait"
    params = (
        Param("gamma", float, 7.0, "polytropic exponent of the Tait equation", low=1.0, high=10.0),
        Param("c0_factor", float, 10.0, "speed of sound c0 in units of the scene's largest expected speed", low=3.0, high=100.0),
        Param("c0", float, 0.0, "speed of sound (m/s); 0 derives it from c0_factor", low=0.0),
    )
    pressure_func = staticmethod(tait_pressure)

    def sound_speed(self, v_ref: float) -> float:
        return float(self.p["c0"]) if self.p["c0"] > 0 else float(self.p["c0_factor"]) * v_ref

    def stiffness(self, rho0: float, c0: float) -> float:
        return rho0 * c0 * c0 / self.p["gamma"]

    def elastic_energy(self, rho: np.ndarray, rho0: float, c0: float) -> np.ndarray:
        return tait_elastic_energy(rho, rho0, self.stiffness(rho0, c0), float(self.p["gamma"]))

    def apply(self, rho, p, rho0: float, c0: float) -> None:
        gamma = float(self.p["gamma"])
        tait_pressure(rho, p, rho0, self.stiffness(rho0, c0), int(gamma) if gamma.is_integer() else gamma)
