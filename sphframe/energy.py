"""Mechanical energy budget of the fluid, in the tank's frame.

Seen from the tank (origin O on the roll axis, angular velocity omega, angular acceleration alpha,
acceleration of O a_O), the fluid's relative kinetic energy obeys

    d/dt K_rel = P_ext + P_walls + P_internal,   K_rel = sum_i m_i |v_rel,i|^2 / 2,
    P_ext = sum_i m_i (g + F - a_O - alpha x r_i + omega^2 r_i) . v_rel,i,

(the Coriolis force does no work on v_rel). The walls are at rest in this frame, so they do no work:
they store and return energy (and dissipate by friction). The internal forces dissipate D >= 0 or
exchange stored energy with the fluid: the elastic (compression) energy E_el = sum_i m_i e(rho_i) of
fluid and walls, e(rho) = int p / rho^2 drho (:meth:`plugins.eos.EquationOfState.elastic_energy`),
and the potential energy E_wall of a repulsive wall force (:meth:`plugins.boundaries.Boundary.stored_energy`,
plugins/repulsion_energy.py). So, with W(t) = integral_0^t P_ext dt and both stores >= 0,

    K_rel(t) - K_rel(0) - W(t) = - D - (E_el(t) - E_el(0)) - (E_wall(t) - E_wall(0)) <= E_el(0) + E_wall(0):

what the fluid gains beyond its initial kinetic energy and the work done on it is at most the energy
its start stores (a column laid out at its hydrostatic density gives its compression back as it
falls; a lattice laid inside a repulsive wall's cut-off is pushed off). W is the work of gravity, of
the body force F (scene.body_force_x) and of the excitation. For a tank at rest this is K + potential
energy <= its initial value plus the stores. A wall that slides along itself at speed U (plane
Couette flow, geometry periodic_channel; the lid of a lid-driven cavity, rectangular_tank.lid_speed)
also works on the fluid, through the shear it transmits;
that work is not summed here, and the slack grows by M U^2 / 2 instead, the kinetic energy of all the
fluid at the wall's speed (the steady Couette profile holds a third of it). The same budget holds
whichever frame the run uses: v_rel = v - V_O - omega x r in an inertial run; the run's own
velocities in a tank-frame run. W is integrated by the trapezoidal rule between updates (every guard
check and output frame). Corrections that move particles or change densities without a force
(shifting, density diffusion, density re-initialisation) are outside this balance, and so is a wall
whose dummies take an interpolated pressure (cdsbt: the fluid-dummy pressure force does work that no
store holds); what they add shows as a gain.

The guard allows run.guard_energy_tolerance of M (g d + v_ref^2) on top of the stores, 0.001 by default
(0.005 in session 35; 0.05 without the stores before), plus the allowance of each selected plugin that
acts outside the balance (Plugin.energy_allowance, a fraction of the scale: particle shifting 0.004,
density diffusion 0.001; Plugin.energy_allowance_of_store, a multiple of E_wall(0): cdsbt 2, diffusion
0.5). The largest gains beyond the stores measured in sound runs (sessions 35-36, 167 starts,
docs/stability.md): with cdsbt where the lattice is laid inside the repulsive cut-off next to a sloping
wall, 0.45 E_wall(0) at the scene's roll (case 1 at fill 0.05-0.1, dx = 4.5-7 mm: up to 4.3e-3) and
1.19 E_wall(0) in a violent roll (0.6 rad, fill 0.06, dx = 5 mm), 0.70 E_wall(0) with diffusion beside
it, 1.1e-3 with shifting at dx = 2.88 mm, all within the first 30 ms; nothing with traditional SPH's
dynamic walls. Those runs used at most 0.57 of what is allowed; session 35's 0.005 alone would have
stopped 15 of them. The
Verlet scheme's Euler resets at low viscosity grew a standing wave (E0 = rho0 g a^2 W / 4, 6e-4 M g d) to
8-150 E0, 0.0014-0.046 of the scale beyond the stores, with every other check holding: the default stops
all ten of those runs, session 35's seven, the one before it one (docs/stability.md, "Energy from
nowhere").
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange

if TYPE_CHECKING:
    from sphframe.simulation import Simulation

N_CHUNKS = 64  # fixed reduction chunks: the sums do not depend on the thread count


@njit(cache=True, parallel=True)
def energy_sums(x, y, u, v, m, kind, ox, oy, vox, voy, om_v, om, al, bx, by, ke, pw):
    """Per-chunk K_rel and P_ext over the fluid particles; (bx, by) = g - a_O in the run's axes,
    om_v the angular velocity subtracted from the velocities (0 in a tank-frame run)."""
    n = x.shape[0]
    nch = ke.shape[0]
    size = (n + nch - 1) // nch
    for c in prange(nch):
        k_sum = 0.0
        p_sum = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            if kind[i] != 0:
                continue
            rx = x[i] - ox
            ry = y[i] - oy
            wx = u[i] - vox + om_v * ry
            wy = v[i] - voy - om_v * rx
            k_sum += 0.5 * m[i] * (wx * wx + wy * wy)
            fx = bx + al * ry + om * om * rx
            fy = by - al * rx + om * om * ry
            p_sum += m[i] * (fx * wx + fy * wy)
        ke[c] = k_sum
        pw[c] = p_sum


class EnergyBudget:
    """K_rel, the work W of gravity and the excitation, and the excess K_rel - K_rel(0) - W."""

    def __init__(self, sim: "Simulation") -> None:
        self.sim = sim
        self.ke = np.zeros(N_CHUNKS)
        self.pw = np.zeros(N_CHUNKS)
        f = sim.state.fields
        fluid = f["kind"] == 0
        d = sim.derived
        self.body_force_x = float(sim.scene.get("body_force_x", 0.0))
        reach = float(np.ptp(f["x"][fluid])) if fluid.any() else 0.0
        # energy scale: potential energy of the column, kinetic energy at the reference speed, work of the
        # body force over the fluid's extent (the only scale of a channel flow without gravity)
        self.scale = float(f["m"][fluid].sum()) * (d.gravity * d.fluid_depth + d.v_ref**2
                                                   + abs(self.body_force_x) * reach)
        self.wall_allowance = 0.5 * float(f["m"][fluid].sum()) * sim.plugins["geometry"].sliding_wall_speed ** 2
        self.elastic0 = math.nan
        self.wall0 = math.nan
        self.laid_wall = math.nan  # E_wall of the lattice as laid, where a relaxed start settled it before t = 0
        self.kinetic0 = math.nan
        self.kinetic = 0.0
        self.work = 0.0
        self.power = 0.0
        self.t = math.nan

    def sums(self) -> tuple[float, float]:
        """(K_rel, P_ext) of the current state."""
        sim = self.sim
        st = sim.state
        f = st.fields
        exc = sim.plugins["excitation"]
        g = sim.derived.gravity
        th, om, ddx, ddy, vox, voy = exc.motion(st.t)
        al, adx, ady = exc.acceleration(st.t)
        ox, oy = exc.axis()
        if sim.frame == "tank":  # positions and velocities are already relative, in tank axes
            c, s = math.cos(th), math.sin(th)
            gx, gy = -adx, -g - ady
            bx, by = c * gx + s * gy, -s * gx + c * gy
            args = (ox, oy, 0.0, 0.0, 0.0, om, al, bx + self.body_force_x, by)
        else:
            args = (ox + ddx, oy + ddy, vox, voy, om, om, al, -adx + self.body_force_x, -g - ady)
        energy_sums(f["x"], f["y"], f["u"], f["v"], f["m"], f["kind"], *args, self.ke, self.pw)
        return float(self.ke.sum()), float(self.pw.sum())

    def elastic(self) -> float:
        """E_el = sum_i m_i e(rho_i) over fluid and walls (J/m), the elastic energy of the current state."""
        sim = self.sim
        f = sim.state.fields
        d = sim.derived
        return float(np.dot(f["m"], sim.plugins["eos"].elastic_energy(f["rho"], d.rho0, d.c0)))

    def wall_potential(self) -> float:
        """E_wall (J/m), the potential energy of the wall scheme's conservative force in the current state
        (the repulsive force; :meth:`plugins.boundaries.Boundary.stored_energy`)."""
        sim = self.sim
        d = sim.derived
        theta = sim.pose(sim.state.t)[0]
        return sim.plugins["boundary"].stored_energy(sim.state.fields, d.c0, d.dx, d.h, theta)

    def update(self) -> None:
        """Advance W to the current time and refresh K_rel (at the first update: K_rel(0), E_el(0), E_wall(0))."""
        t = self.sim.state.t
        kinetic, power = self.sums()
        if math.isnan(self.t):
            self.kinetic0 = kinetic
            self.elastic0 = self.elastic()
            self.wall0 = self.wall_potential()
        elif t > self.t:
            self.work += 0.5 * (self.power + power) * (t - self.t)
        self.kinetic, self.power, self.t = kinetic, power, t

    @property
    def allowance_store(self) -> float:
        """The store the plugins' allowances scale with (``Plugin.energy_allowance_of_store``): E_wall(0),
        or after a relaxed start the E_wall of the lattice as laid (the allowances were measured on starts
        from the lattice, impulsive ones among them, and are kept for relaxed starts: sphframe/relax.py)."""
        return self.wall0 if math.isnan(self.laid_wall) else self.laid_wall

    @property
    def excess(self) -> float:
        """(K_rel - K_rel(0) - W - E_el(0) - E_wall(0) - M U^2 / 2) over the energy scale
        M (g d + v_ref^2 + |F_x| extent), U the speed of a sliding wall (0 for most scenes): positive where
        the fluid gained energy from nowhere."""
        return (self.kinetic - self.kinetic0 - self.work - self.elastic0 - self.wall0 - self.wall_allowance) / self.scale

    def snapshot(self) -> tuple[float, float, float, float]:
        return (self.kinetic, self.work, self.power, self.t)

    def restore(self, saved: tuple[float, float, float, float]) -> None:
        self.kinetic, self.work, self.power, self.t = saved
