"""Time integrators with an adaptive time step."""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphframe.registry import Param, Plugin, register

N_CHUNKS = 64  # fixed reduction chunks: results do not depend on the thread count


@njit(cache=True, parallel=True, fastmath=True)
def verlet_update(x, y, u, v, rho, u_old, v_old, rho_old, ax, ay, drho, kind, dt, euler, wall_rho_min,
                  vmax2, amax2):
    """One Verlet step for every particle, and per-chunk maxima of |v|^2 and |a|^2 over the fluid.

    Fluid: x += dt v + dt^2/2 a; v_new = v_old + 2 dt a (or v + dt a on an Euler step); same for rho.
    Walls: only rho, floored at wall_rho_min (their positions come from the wall-motion stage).
    """
    n = x.shape[0]
    nch = vmax2.shape[0]
    for c in prange(nch):
        lo = c * n // nch
        hi = (c + 1) * n // nch
        vm = 0.0
        am = 0.0
        for i in range(lo, hi):
            r = rho[i]
            rn = r + dt * drho[i] if euler else rho_old[i] + 2.0 * dt * drho[i]
            rho_old[i] = r
            if kind[i] == 0:
                ui = u[i]
                vi = v[i]
                axi = ax[i]
                ayi = ay[i]
                x[i] += dt * ui + 0.5 * dt * dt * axi
                y[i] += dt * vi + 0.5 * dt * dt * ayi
                if euler:
                    un = ui + dt * axi
                    vn = vi + dt * ayi
                else:
                    un = u_old[i] + 2.0 * dt * axi
                    vn = v_old[i] + 2.0 * dt * ayi
                u_old[i] = ui
                v_old[i] = vi
                u[i] = un
                v[i] = vn
                vm = max(vm, un * un + vn * vn)
                am = max(am, axi * axi + ayi * ayi)
            elif rn < wall_rho_min:
                rn = wall_rho_min
            rho[i] = rn
        vmax2[c] = vm
        amax2[c] = am


class Integrator(Plugin):
    kind = "integrator"

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        """The integrator's own state besides the particle fields (saved in checkpoints)."""
        return {}


@register
class Verlet(Integrator):
    """Verlet scheme with one force evaluation per step (Verlet 1967; as used with dynamic boundaries by
    Crespo et al. 2015, DualSPHysics, Comput. Phys. Commun. 187:204):

    x^{n+1} = x^n + dt v^n + dt^2/2 a^n,  v^{n+1} = v^{n-1} + 2 dt a^n,  rho^{n+1} = rho^{n-1} + 2 dt (drho/dt)^n,
    and every ``euler_every`` steps v^{n+1} = v^n + dt a^n, rho^{n+1} = rho^n + dt (drho/dt)^n, which
    keeps the two interleaved solutions from drifting apart. Density is advanced like velocity in a
    central-difference (leapfrog) way, which is stable for the acoustic rho-v coupling; a kick-drift-kick
    scheme that kicks rho and v together is not. A diffusion term in drho/dt must be evaluated at
    rho^{n-1} (``rho_old``) to be stable in this leapfrog (correction ``diffusion``, plugins/diffusion.py).
    Time step (REFERENCE.md section 2; Monaghan 1992):
    dt = min(C_cfl h / (c0 + |v|max), C_f sqrt(h / |a|max), C_v h^2 / nu), capped by dt_max.
    """

    name = "verlet"
    params = (
        Param("cfl", float, 0.2, "acoustic Courant number C_cfl", low=0.01, high=1.0),
        Param("force_factor", float, 0.25, "force limit factor C_f", low=0.01, high=1.0),
        Param("viscous_factor", float, 0.125, "viscous limit factor C_v", low=0.01, high=0.5),
        Param("dt_max", float, 1e-3, "largest time step (s)", low=0.0, low_open=True),
        Param("dt_fixed", float, 0.0, "fixed time step (s); 0 means adaptive", low=0.0),
        Param("euler_every", int, 40, "an Euler step every N steps", low=1, high=1000),
    )
    fields = ("u_old", "v_old", "rho_old")

    def setup(self) -> None:
        self.vmax2 = np.zeros(N_CHUNKS)
        self.amax2 = np.zeros(N_CHUNKS)

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        return {"vmax2": self.vmax2, "amax2": self.amax2}

    def first_dt(self, h: float, c0: float, nu: float) -> float:
        return self.next_dt(h, c0, nu)

    def next_dt(self, h: float, c0: float, nu: float) -> float:
        """Adaptive step from the chunk maxima filled by the last update."""
        if self.p["dt_fixed"] > 0:
            return float(self.p["dt_fixed"])
        vmax = math.sqrt(float(self.vmax2.max()))
        amax = math.sqrt(float(self.amax2.max()))
        dt = self.p["cfl"] * h / (c0 + vmax)
        if amax > 0:
            dt = min(dt, self.p["force_factor"] * math.sqrt(h / amax))
        if nu > 0:
            dt = min(dt, self.p["viscous_factor"] * h * h / nu)
        return min(dt, float(self.p["dt_max"]))

    def update(self, f: dict, step: int, dt: float, wall_rho_min: float) -> None:
        euler = step % self.p["euler_every"] == 0 or step == 1
        verlet_update(f["x"], f["y"], f["u"], f["v"], f["rho"], f["u_old"], f["v_old"], f["rho_old"],
                      f["ax"], f["ay"], f["drho"], f["kind"], dt, euler, wall_rho_min, self.vmax2, self.amax2)
