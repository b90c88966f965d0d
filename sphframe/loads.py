"""Sloshing loads: the force and the moment that the fluid exerts on the tank (``scene.tank_loads``).

The walls act on fluid particle i through its pair terms with wall particles j (pressure, viscosity,
the repulsive force); the force on the tank is their reaction, summed:

    F = - sum_i m_i sum_{j wall} a_ij,     M_O = - sum_i m_i sum_{j wall} (x_j - O) x a_ij,

with a_ij the pair's acceleration of i, x_j the wall particle where the reaction acts and O the
excitation's axis (moving with the tank). A wall-load pass (:func:`sphframe.codegen.pass_source`,
``wall_load``) runs the force pass's own pair terms over wall neighbours only, right after the force
pass of each step that ends on a probe time, on the same state, so F and M come from the same
discrete forces the fluid feels, whatever the boundary scheme and corrections, and cost nothing
between samples. (On the state after the step instead, with the walls still where the step began,
the stiff wall pairs turned one step's relative motion into a force in phase with the tank's
velocity: in a slow sway the force led the fluid's momentum balance by 30 degrees.) In 2D, F is per unit depth (N/m) and M in N m/m = N;
F is given in tank axes (x along the tank floor), M counter-clockwise.

For water at rest this is its weight and the weight's moment about O; in every state the fluid-fluid
pairs, being equal and opposite, drop out of the fluid's momentum balance, so F = - (sum_i m_i (a_i - g)),
with a_i the whole acceleration of the force pass; in a slow sway the force follows linear sloshing
theory, the rigid body's M A omega^2 plus the modal masses' share, and in a slow roll the moment
follows hydrostatics with the free-surface correction, M g theta (W^2 / (12 d) + d / 2) about the
floor's middle (tests/test_loads.py).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable

import numpy as np
from numba import njit

from sphframe.codegen import WALL_LOAD_AXIS, WALL_LOAD_TORQUE, build_pass
from sphframe.stages import set_wall_rotation

if TYPE_CHECKING:
    from sphframe.simulation import Simulation



@njit(cache=True)
def sum_loads(ax, ay, torque, m, kind):
    """(- sum m a_x, - sum m a_y, - sum m torque) over the fluid particles, in index order (a serial
    sum: the same numbers whatever the thread count)."""
    fx = 0.0
    fy = 0.0
    mz = 0.0
    for i in range(ax.shape[0]):
        if kind[i] == 0:
            fx -= m[i] * ax[i]
            fy -= m[i] * ay[i]
            mz -= m[i] * torque[i]
    return fx, fy, mz


class TankLoads:
    """The wall-load pass of a run and its three numbers at the current state (``sample``)."""

    def __init__(self, sim: "Simulation", terms: list, skip_repulsive: bool, sigma: float, support2: float) -> None:
        self.sim = sim
        kernel, d, f = sim.plugins["kernel"], sim.derived, sim.state.fields
        wall_terms = [t for t in terms if "ax" in t.accumulators.values() and t.pair.strip()]
        self.npass = build_pass("tank_loads", wall_terms, kernel.w_func, kernel.dwdr_func, skip_repulsive,
                                wall_load=True, serial=sim.serial_loops)
        written = {w for t in wall_terms for w in t.writes} | {WALL_LOAD_TORQUE}
        self.scratch = {name: np.zeros(sim.state.n) for name in written}
        self.run_pass: Callable[[], object] = self.npass.bind({**f, **self.scratch}, sim.grid, d.h, sigma, support2)
        self.terms = wall_terms
        self.values = np.full(3, math.nan)

    def sample(self) -> np.ndarray:
        """(F_x, F_y) in tank axes and M about the excitation axis, at the current state."""
        sim, st = self.sim, self.sim.state
        th, _, ddx, ddy, _, _ = sim.pose(st.t)
        ox, oy = sim.plugins["excitation"].axis()
        tank_frame = sim.frame == "tank"
        self.npass.set_constant(WALL_LOAD_AXIS[0], ox if tank_frame else ox + ddx)
        self.npass.set_constant(WALL_LOAD_AXIS[1], oy if tank_frame else oy + ddy)
        if "rep_c" in self.npass.consts:  # the repulsive force's wall normals turn with the tank
            set_wall_rotation(sim, self.npass, "rep")
        self.run_pass()
        f = st.fields
        fx, fy, mz = sum_loads(self.scratch["ax"], self.scratch["ay"], self.scratch[WALL_LOAD_TORQUE], f["m"], f["kind"])
        if not tank_frame:  # inertial axes -> tank axes
            c, s = math.cos(th), math.sin(th)
            fx, fy = c * fx + s * fy, -s * fx + c * fy
        self.values[:] = (fx, fy, mz)
        return self.values
