"""Runtime stability guard: every N steps, check that the fluid is still physical; on a violation,
find the stage that produced it, keep the last good state and stop with a message saying what,
where and when.

Checks, over fluid particles (REFERENCE.md: weakly compressible, so |rho/rho0 - 1| stays at the
Mach-number-squared level, about 1 % for c0 = 10 v_max):
  finite      x, y, u, v, rho, p are finite;
  inside      the particle is inside the tank's wall line (tank coordinates, open edges excepted) and
              outside every baffle;
  density     |rho / rho0 - 1| <= run.guard_density_band;
  mass        the total fluid mass equals its initial value, to the rounding of its sum (unequal masses,
              as a laid wave's, sum in the order the particles' sort gives them);
  energy      the fluid's kinetic energy in the tank frame stays below its initial value plus the
              work of gravity and of the excitation plus the energy its start stored (elastic, and a
              repulsive wall's potential), within run.guard_energy_tolerance of M (g d + v_ref^2) plus
              the allowances of the plugins that act outside that balance (sphframe/energy.py).

The guard keeps a copy of the persistent state at the last good check (preallocated: no allocation
on the hot path). On a violation it restores that copy and replays the steps stage by stage with a
check after each stage, so the message names the first stage whose output is bad (the run is
deterministic, so the replay repeats the failure); then it restores the last good state again, which
the runner writes as the final frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange

from plugins.excitations import to_tank

if TYPE_CHECKING:
    from sphframe.simulation import Simulation

CHECKS = {1: "not finite", 2: "outside the tank", 3: "density out of band", 4: "inside a baffle"}


class SimulationError(RuntimeError):
    """The run became unphysical; the message says what, where and when, the output stays readable."""


@dataclass
class Violation:
    check: str
    index: int
    step: int
    t: float
    stage: str = ""


@njit(cache=True, parallel=True)
def scan(x, y, u, v, rho, p, kind, rho0, band, ox, oy, sx, sy, c, s, vx, vy, nx, ny, open_edge, plates, flag):
    """flag[i] = first failed check of fluid particle i (0: fine). Wall line: vertices (vx, vy),
    outward normals (nx, ny) in tank coordinates; plates: rows (x0, y0, x1, y1). Positions are taken
    to tank coordinates with :func:`plugins.excitations.to_tank`."""
    ne = vx.shape[0]
    for i in prange(x.shape[0]):
        flag[i] = 0
        if kind[i] != 0:
            continue
        if not (math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(u[i]) and math.isfinite(v[i])
                and math.isfinite(rho[i]) and math.isfinite(p[i])):
            flag[i] = 1
            continue
        xt, yt = to_tank(x[i], y[i], ox, oy, sx, sy, c, s)
        for e in range(ne):
            if open_edge[e] == 0 and (xt - vx[e]) * nx[e] + (yt - vy[e]) * ny[e] > 0.0:
                flag[i] = 2
        if flag[i] != 0:
            continue
        if abs(rho[i] / rho0 - 1.0) > band:
            flag[i] = 3
            continue
        for k in range(plates.shape[0]):
            if plates[k, 0] < xt < plates[k, 2] and plates[k, 1] < yt < plates[k, 3]:
                flag[i] = 4


class Guard:
    """The guard stage's state: wall line, snapshot buffers and the last good time."""

    def __init__(self, sim: "Simulation", every: int, band: float, energy_tolerance: float = 0.0) -> None:
        """``energy_tolerance``: run.guard_energy_tolerance (0: no energy check); the check allows it plus
        the allowances of each selected plugin that acts outside the balance (``Plugin.energy_allowance``
        and ``Plugin.energy_allowance_of_store`` times the walls' start store)."""
        from sphframe.energy import EnergyBudget
        from sphframe.lattice import outward_normals

        self.sim = sim
        self.every = every
        self.band = band
        self.energy_allowances = [pl for pl in sim.selected_plugins()
                                  if pl.energy_allowance > 0 or pl.energy_allowance_of_store > 0
                                  ] if energy_tolerance > 0 else []
        self.energy_base_tolerance = energy_tolerance
        self.energy = EnergyBudget(sim) if energy_tolerance > 0 else None
        self.saved_energy = (0.0, 0.0, 0.0, math.nan)
        geom = sim.plugins["geometry"]
        poly = geom.polygon()
        self.vx = np.ascontiguousarray(poly[:, 0])
        self.vy = np.ascontiguousarray(poly[:, 1])
        nrm = outward_normals(poly)
        self.nx = np.ascontiguousarray(nrm[:, 0])
        self.ny = np.ascontiguousarray(nrm[:, 1])
        self.open_edge = np.zeros(len(poly), dtype=np.int64)
        self.open_edge[list(geom.open_edges())] = 1
        self.plates = np.array([pl.rect for pl in sim.plates], dtype=np.float64).reshape(-1, 4)
        st = sim.state
        self.flag = np.zeros(st.n, dtype=np.int64)
        fluid_mass = st.fields["m"][st.fields["kind"] == 0]
        self.mass0 = float(fluid_mass.sum())
        # the sum's rounding bound, n eps M: 0 where every mass is the same (the sum is then the same in
        # any order), far below one particle's mass M / n otherwise
        self.mass_rounding = 0.0 if np.all(fluid_mass == fluid_mass[:1]) else len(fluid_mass) * 2.0**-52 * self.mass0
        self.saved = {k: np.empty_like(st.fields[k]) for k in st.persistent}
        self.saved_time = (0.0, 0, 0.0)
        self.checks = 0

    # ----------------------------------------------------------- checking
    def find(self) -> Violation | None:
        """The first violation in the current state, if any."""
        sim = self.sim
        st = sim.state
        f = st.fields
        th, _, ddx, ddy, _, _ = sim.pose(st.t)
        ox, oy = sim.plugins["excitation"].axis()
        scan(f["x"], f["y"], f["u"], f["v"], f["rho"], f["p"], f["kind"], sim.derived.rho0, self.band,
             ox, oy, ddx, ddy, math.cos(th), math.sin(th), self.vx, self.vy, self.nx, self.ny,
             self.open_edge, self.plates, self.flag)
        self.checks += 1
        bad = np.flatnonzero(self.flag)
        if bad.size:
            i = int(bad[0])
            return Violation(CHECKS[int(self.flag[i])], i, st.step, st.t)
        mass = float(f["m"][f["kind"] == 0].sum())
        if abs(mass - self.mass0) > self.mass_rounding:
            return Violation(f"total fluid mass changed from {self.mass0:.12g} to {mass:.12g} kg/m", -1, st.step, st.t)
        if self.energy is not None:
            self.energy.update()
            if self.energy.excess > self.energy_tolerance:
                e = self.energy
                return Violation(f"energy grew: kinetic energy in the tank frame {e.kinetic:.6g} J/m exceeds its initial "
                                 f"{e.kinetic0:.6g} J/m plus the work of gravity and the excitation {e.work:.6g} J/m "
                                 f"plus the energy its start stored (elastic {e.elastic0:.6g} J/m, wall "
                                 f"{e.wall0:.6g} J/m) by {e.excess:.3g} of "
                                 f"M (g d + v_ref^2) = {e.scale:.6g} J/m (allowed: {self.energy_allowed()})",
                                 -1, st.step, st.t)
        return None

    @property
    def energy_tolerance(self) -> float:
        """run.guard_energy_tolerance plus the selected plugins' allowances (0: no energy check), with the
        walls' start store E_wall(0) once the first check has measured it."""
        if self.energy is None:
            return 0.0
        store = self.wall_store() or 0.0
        return self.energy_base_tolerance + sum(pl.energy_allowance + pl.energy_allowance_of_store * store
                                                for pl in self.energy_allowances)

    def wall_store(self) -> float | None:
        """E_wall(0) over M (g d + v_ref^2) once the first budget update has measured it, else None (after a
        relaxed start, the E_wall of the lattice as laid: :attr:`EnergyBudget.allowance_store`)."""
        if self.energy is None or math.isnan(self.energy.t):
            return None
        return self.energy.allowance_store / self.energy.scale

    def energy_allowed(self) -> str:
        """What the energy check allows, and where each part comes from (with E_wall(0) in units of the
        scale once the first check has measured it)."""
        store = self.wall_store()
        parts = [f"run.guard_energy_tolerance = {self.energy_base_tolerance:g}"]
        for pl in self.energy_allowances:
            share = [f"{pl.energy_allowance:g}"] if pl.energy_allowance > 0 else []
            if pl.energy_allowance_of_store > 0:
                factor = "" if pl.energy_allowance_of_store == 1 else f"{pl.energy_allowance_of_store:g} "
                value = "" if store is None else f" = {pl.energy_allowance_of_store * store:.3g}"
                laid = " of the lattice as laid, before the relaxed start" if self.relaxed else ""
                share.append(f"{factor}E_wall(0){laid}{value}")
            parts.append(f"{' + '.join(share)} for {pl.kind} {pl.name!r} ({pl.energy_allowance_reason})")
        total = f" = {self.energy_tolerance:.3g}" if self.energy_allowances and store is not None else ""
        return " + ".join(parts) + total

    @property
    def relaxed(self) -> bool:
        """The run started from a relaxed state (run.relax_time > 0), its allowances from the lattice as laid."""
        return self.energy is not None and not math.isnan(self.energy.laid_wall)

    # ----------------------------------------------------------- snapshots
    def save(self) -> None:
        st = self.sim.state
        for k, buf in self.saved.items():
            np.copyto(buf, st.fields[k])
        self.saved_time = (st.t, st.step, st.dt)
        if self.energy is not None:
            self.saved_energy = self.energy.snapshot()

    def restore(self) -> None:
        st = self.sim.state
        for k, buf in self.saved.items():
            np.copyto(st.fields[k], buf)
        st.t, st.step, st.dt = self.saved_time
        if self.energy is not None:
            self.energy.restore(self.saved_energy)
        # fields derived within a step (p, forces) are recomputed from the restored state by the caller

    def locate(self, stages: list) -> Violation | None:
        """Replay from the last good state, checking after every stage; the first bad (step, stage)."""
        st = self.sim.state
        self.restore()
        target = st.step + 2 * self.every
        while st.step < target:
            st.step += 1
            for s in stages:
                if s.due(st.step):
                    s.run()
                    found = self.find()
                    if found is not None:
                        found.stage = s.name
                        return found
        return None

    def describe(self, v: Violation, out: str, initial: bool = False) -> str:
        """What went wrong, where and when, where the last good state is, and the hints: the integrator's
        on a step above its measured stability bound, then the selected plugins'; ``initial``: found in
        the state the run starts from, before any step or frame."""
        st = self.sim.state
        f = st.fields
        t_good, step_good, _ = self.saved_time
        if v.index >= 0:
            pid = int(f["pid"][v.index])
            where = (f"fluid particle {pid} at ({f['x'][v.index]:.5g}, {f['y'][v.index]:.5g}) m, "
                     f"velocity ({f['u'][v.index]:.4g}, {f['v'][v.index]:.4g}) m/s, rho {f['rho'][v.index]:.6g} kg/m^3")
        else:
            where = "the fluid as a whole"
        stage = f" after stage '{v.stage}'" if v.stage else ""
        plugins = self.sim.selected_plugins()
        names = [pl.name for pl in plugins]
        d = self.sim.derived
        step = self.sim.plugins["integrator"].courant_hint(d.h, d.c0, self.sim.plugins["kernel"].name)
        hints = [h for h in (step, *(pl.stability_hint(v.check, names) for pl in plugins)) if h]
        if initial:
            when = (f"at t = {v.t:.6g} s, in the initial state: no step was taken and no frame written to "
                    f"{out}.")
        else:
            when = (f"at t = {v.t:.6g} s, step {v.step}{stage}. The last good state (t = {t_good:.6g} s, step "
                    f"{step_good}) is the final frame of {out}.")
        return f"stability guard: {v.check}: {where}, {when}" + "".join(f" Hint: {h}" for h in hints)
