"""Time integrators with an adaptive time step."""
from __future__ import annotations

import math
from collections.abc import Sequence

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


STEP_PARAMS = (
    Param("cfl", float, 0.2, "acoustic Courant number C_cfl (the schemes held the still tank and case 1 to "
          "0.3-0.8: docs/stability.md)", low=0.01, high=1.0),
    Param("force_factor", float, 0.25, "force limit factor C_f", low=0.01, high=1.0),
    Param("viscous_factor", float, 0.125, "viscous limit factor C_v", low=0.01, high=0.5),
    Param("dt_max", float, 1e-3, "largest time step (s)", low=0.0, low_open=True),
    Param("dt_fixed", float, 0.0, "fixed time step (s); 0 means adaptive", low=0.0),
)


class Integrator(Plugin):
    """A time integrator. ``fields`` maps each extra per-particle level it keeps (sorted with the
    particles) to the field it starts as a copy of. ``evaluations`` is how many force evaluations one
    step takes: 2 means the simulation calls ``predict`` after the first, reruns the stages before the
    integrator at the predicted state (t + dt/2), then calls ``update``. ``diffusion_density`` is the
    density a diffusive term in drho/dt must read to be stable in this scheme (plugins/diffusion.py)."""

    kind = "integrator"
    fields: dict[str, str] = {}
    evaluations = 1
    diffusion_density = "rho"

    def predict(self, f: dict, dt: float, wall_rho_min: float) -> None:
        """The half step of a two-evaluation scheme (``evaluations`` = 2)."""
        raise NotImplementedError(f"integrator {self.name!r} takes one force evaluation per step")

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        """The integrator's own state besides the particle fields (saved in checkpoints)."""
        return {}

    def step_limits(self, h: float, c0: float, nu: float) -> dict[str, float]:
        """Each bound above every time step the run can take (s), by what sets it; {} where none is known."""
        return {}

    def largest_step(self, h: float, c0: float, nu: float) -> float:
        """The least of :meth:`step_limits`; inf where none is known."""
        return min(self.step_limits(h, c0, nu).values(), default=math.inf)

    def courant_hint(self, h: float, c0: float, kernel: str) -> str:
        """What is known about this scheme's step against its measured stability bound (a run the guard
        stopped); '' when the step is within it or nothing was measured."""
        return ""

    def step_note(self, h: float, c0: float, kernel: str) -> str:
        """How the step is set, its Courant number and the measured bounds with ``kernel`` (for explain)."""
        return "next dt"

    def start_levels(self, f: dict) -> None:
        """Every level in ``fields`` a copy of the field it starts as (a start from the lattice, and the
        clock's start after a relaxed start)."""
        for name, source in self.fields.items():
            np.copyto(f[name], f[source])


class AdaptiveStep(Integrator):
    """An integrator whose ``update`` fills per-chunk maxima of |v|^2 and |a|^2 over the fluid, from which
    the next step is dt = min(C_cfl h / (c0 + |v|max), C_f sqrt(h / |a|max), C_v h^2 / nu, dt_max), or
    ``dt_fixed`` (REFERENCE.md section 2; Monaghan 1992)."""

    params = STEP_PARAMS

    def setup(self) -> None:
        self.vmax2 = np.zeros(N_CHUNKS)
        self.amax2 = np.zeros(N_CHUNKS)

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        return {"vmax2": self.vmax2, "amax2": self.amax2}

    def step_limits(self, h: float, c0: float, nu: float) -> dict[str, float]:
        """dt_fixed, or C_cfl h / c0, C_v h^2 / nu and dt_max: |v|max >= 0 and the force limit only
        shorten the step of :meth:`next_dt`."""
        p = self.p
        if p["dt_fixed"] > 0:
            return {f"integrator.dt_fixed = {p['dt_fixed']}": float(p["dt_fixed"])}
        limits = {f"integrator.dt_max = {p['dt_max']}": float(p["dt_max"]),
                  f"the acoustic limit C_cfl h / c0 at c0 = {c0:.4g} m/s": p["cfl"] * h / c0}
        if nu > 0:
            limits[f"the viscous limit C_v h^2 / nu at nu = {nu:.4g} m^2/s"] = p["viscous_factor"] * h * h / nu
        return limits

    held_courant: dict[str, dict[str, float]] = {}
    """Per kernel, per measured run, the largest Courant number C = dt c0 / h (integrator.cfl = C, in
    steps of 0.05 from 0.25) at which the scheme held it; the next 0.05 up stopped on the guard, except
    Verlet's improved quintic still tank, which held the largest tried, 0.8 (session 51, docs/stability.md,
    "How long a step each scheme holds"). The runs: "still tank" (scene=still_tank, dx = 10 mm, h = 1.2 dx,
    4 s), and the paper's three cases at dx = 10 mm (h = 1.3 dx) for two roll periods: "case 1" (3.03 s),
    "case 2" (2.22 s) and "case 1 baffle" (3.03 s); each with "traditional" and "improved" SPH, except the
    baffle with traditional SPH, whose dynamic-wall plate lets a particle in at every C tried, 0.1 and
    0.2 included (a known failure: tests/test_stability.py)."""

    def courant(self, h: float, c0: float) -> tuple[float, str]:
        """The step's Courant number C = dt c0 / h and the key that sets it: dt_fixed c0 / h, or C_cfl
        (the adaptive step's largest; |v| and the force limit only shorten it)."""
        p = self.p
        if p["dt_fixed"] > 0:
            return p["dt_fixed"] * c0 / h, f"integrator.dt_fixed = {p['dt_fixed']:g} s"
        return float(p["cfl"]), f"integrator.cfl = {p['cfl']:g}"

    def held_text(self, kernel: str) -> str:
        """The C held in each measured run with ``kernel``: '0.55 (still tank, traditional), ...'."""
        return ", ".join(f"{c:g} ({run})" for run, c in self.held_courant[kernel].items())

    def courant_hint(self, h: float, c0: float, kernel: str) -> str:
        """A step above the least Courant number this scheme held with ``kernel`` in any measured run
        (:attr:`held_courant`) names it, every run's bound, and a step that stays within them all."""
        if kernel not in self.held_courant:
            return ""
        runs = self.held_courant[kernel]
        least = min(runs.values())
        courant, key = self.courant(h, c0)
        if courant <= least:
            return ""
        below = (f"integrator.dt_fixed <= {least * h / c0:.3g} s" if self.p["dt_fixed"] > 0
                 else f"integrator.cfl <= {least:g}")
        setting = " and ".join(run for run, c in runs.items() if c == least)
        return (f"the step's Courant number dt c0 / h is {courant:.3g} ({key}, h = {h:.4g} m, c0 = {c0:.4g} m/s), "
                f"above {least:g}, the least that integrator {self.name!r} with kernel {kernel!r} held in {len(runs)} "
                f"measured runs ({setting}; the others held up to {max(runs.values()):g}: docs/stability.md, "
                f"explain=true); {below} stays within them all")

    def step_note(self, h: float, c0: float, kernel: str) -> str:
        courant, key = self.courant(h, c0)
        fixed = self.p["dt_fixed"] > 0
        note = (f"{'fixed' if fixed else 'next adaptive'} dt, Courant number dt c0 / h {'=' if fixed else '<='} "
                f"{courant:.3g} ({key})")
        if kernel in self.held_courant:
            note += (f"; with kernel {kernel!r} this scheme held up to C = {self.held_text(kernel)} "
                     f"(docs/stability.md)")
        return note

    def next_dt(self, h: float, c0: float, nu: float) -> float:
        p = self.p
        if p["dt_fixed"] > 0:
            return float(p["dt_fixed"])
        vmax = math.sqrt(float(self.vmax2.max()))
        amax = math.sqrt(float(self.amax2.max()))
        dt = p["cfl"] * h / (c0 + vmax)
        if amax > 0:
            dt = min(dt, p["force_factor"] * math.sqrt(h / amax))
        if nu > 0:
            dt = min(dt, p["viscous_factor"] * h * h / nu)
        return min(dt, float(p["dt_max"]))


@register
class Verlet(AdaptiveStep):
    """Verlet scheme with one force evaluation per step (Verlet 1967; as used with dynamic boundaries by
    Crespo et al. 2015, DualSPHysics, Comput. Phys. Commun. 187:204):

    x^{n+1} = x^n + dt v^n + dt^2/2 a^n,  v^{n+1} = v^{n-1} + 2 dt a^n,  rho^{n+1} = rho^{n-1} + 2 dt (drho/dt)^n,
    and every ``euler_every`` steps v^{n+1} = v^n + dt a^n, rho^{n+1} = rho^n + dt (drho/dt)^n, which
    keeps the two interleaved solutions from drifting apart. Density is advanced like velocity in a
    central-difference (leapfrog) way, which is stable for the acoustic rho-v coupling; a kick-drift-kick
    scheme that kicks rho and v together is not. A diffusion term in drho/dt must be evaluated at
    rho^{n-1} (``rho_old``) to be stable in this leapfrog (correction ``diffusion``, plugins/diffusion.py).
    The Euler step amplifies a sound wave by sqrt(1 + z^2), z = c k dt, and a reset cycle by its spectral
    radius, which is not monotonic in ``euler_every``; only viscosity takes that energy out, so at low
    viscosity without artificial viscosity the scheme gains energy (docs/stability.md, "Energy from
    nowhere"; tests/test_integrators.py).
    Time step (REFERENCE.md section 2; Monaghan 1992):
    dt = min(C_cfl h / (c0 + |v|max), C_f sqrt(h / |a|max), C_v h^2 / nu), capped by dt_max.
    """

    name = "verlet"
    held_courant = {
        "cubic_spline": {"still tank, traditional": 0.55, "still tank, improved": 0.7, "case 1, traditional": 0.65,
                         "case 1, improved": 0.45, "case 2, traditional": 0.7, "case 2, improved": 0.55,
                         "case 1 baffle, improved": 0.55},
        "wendland_c2": {"still tank, traditional": 0.4, "still tank, improved": 0.65},
        "quintic_spline": {"still tank, traditional": 0.45, "still tank, improved": 0.8},
    }
    params = STEP_PARAMS + (Param("euler_every", int, 40, "an Euler step every N steps", low=1, high=1000),)
    fields = {"u_old": "u", "v_old": "v", "rho_old": "rho"}
    diffusion_density = "rho_old"

    def stability_hint(self, check: str, selected: Sequence[str] = ()) -> str:
        """Energy from nowhere: the Euler step puts energy into the sound waves (for the rho-v coupling its
        amplification is sqrt(1 + z^2), z = c k dt), which only viscosity takes out. The standing wave
        with the laminar term alone (traditional SPH, dx = 2.5 mm, session 35) grew to 8-150 times the
        wave's energy at Re = 200 with euler_every = 1, at Re = 500 with 2, at Re = 1000-2000 with 5-20;
        the symplectic scheme held it (docs/stability.md, "Energy from nowhere"). Runs with artificial
        viscosity (alpha = 0.02) stayed quiet, so they get no such hint."""
        if not check.startswith("energy grew") or {"artificial", "laminar_artificial"} & set(selected):
            return ""
        return (f"the Verlet scheme's Euler step (every integrator.euler_every = {self.p['euler_every']} steps) "
                "puts energy into sound waves that only viscosity takes out; with the laminar term alone it "
                "grew a standing wave's energy 8-150 fold at Re = 200-2000, and integrator=symplectic held "
                "it at Re = 2000 (docs/stability.md)")

    def update(self, f: dict, step: int, dt: float, wall_rho_min: float) -> None:
        euler = step % self.p["euler_every"] == 0 or step == 1
        verlet_update(f["x"], f["y"], f["u"], f["v"], f["rho"], f["u_old"], f["v_old"], f["rho_old"],
                      f["ax"], f["ay"], f["drho"], f["kind"], dt, euler, wall_rho_min, self.vmax2, self.amax2)


@njit(cache=True, parallel=True, fastmath=True)
def symplectic_predict(x, y, u, v, rho, x_n, y_n, u_n, v_n, rho_n, ax, ay, drho, kind, dt, wall_rho_min):
    """The symplectic scheme's half step from the rates at t^n: keep the state of t^n in the ``_n``
    levels, then x += dt/2 v, v += dt/2 a, rho += dt/2 drho/dt (walls: rho only, floored)."""
    half = 0.5 * dt
    for i in prange(x.shape[0]):
        r = rho[i]
        rho_n[i] = r
        rn = r + half * drho[i]
        if kind[i] == 0:
            x_n[i] = x[i]
            y_n[i] = y[i]
            u_n[i] = u[i]
            v_n[i] = v[i]
            x[i] += half * u[i]
            y[i] += half * v[i]
            u[i] += half * ax[i]
            v[i] += half * ay[i]
        elif rn < wall_rho_min:
            rn = wall_rho_min
        rho[i] = rn


@njit(cache=True, parallel=True, fastmath=True)
def symplectic_correct(x, y, u, v, rho, x_n, y_n, u_n, v_n, rho_n, ax, ay, drho, kind, dt, wall_rho_min,
                       vmax2, amax2):
    """The symplectic scheme's full step from the rates at t^{n+1/2} (held in ax, ay, drho, with rho at
    t^{n+1/2}), and per-chunk maxima of |v|^2 and |a|^2 over the fluid:
    v^{n+1} = v^n + dt a,  x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2,  rho^{n+1} = rho^n (2 - eps) / (2 + eps)
    with eps = - (drho/dt / rho) dt (walls: rho only, floored)."""
    n = x.shape[0]
    nch = vmax2.shape[0]
    for c in prange(nch):
        lo = c * n // nch
        hi = (c + 1) * n // nch
        vm = 0.0
        am = 0.0
        for i in range(lo, hi):
            eps = -drho[i] / rho[i] * dt
            rn = rho_n[i] * (2.0 - eps) / (2.0 + eps)
            if kind[i] == 0:
                axi = ax[i]
                ayi = ay[i]
                un = u_n[i] + dt * axi
                vn = v_n[i] + dt * ayi
                x[i] = x_n[i] + 0.5 * dt * (u_n[i] + un)
                y[i] = y_n[i] + 0.5 * dt * (v_n[i] + vn)
                u[i] = un
                v[i] = vn
                vm = max(vm, un * un + vn * vn)
                am = max(am, axi * axi + ayi * ayi)
            elif rn < wall_rho_min:
                rn = wall_rho_min
            rho[i] = rn
        vmax2[c] = vm
        amax2[c] = am


@register
class Symplectic(AdaptiveStep):
    """Symplectic position-Verlet scheme, second order in time, two force evaluations per step
    (Leimkuhler, Reich & Skeel 1996; for SPH Monaghan 2005, Rep. Prog. Phys. 68:1703; DualSPHysics'
    ``Symplectic``, Crespo et al. 2015, Comput. Phys. Commun. 187:204, and Dominguez et al. 2022,
    Comput. Part. Mech. 9:867):

    predictor, from the rates at t^n:  x^{n+1/2} = x^n + dt/2 v^n,  v^{n+1/2} = v^n + dt/2 a^n,
                                       rho^{n+1/2} = rho^n + dt/2 (drho/dt)^n;
    corrector, from the rates at t^{n+1/2}:  v^{n+1} = v^n + dt a^{n+1/2},
                                       x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2,
                                       rho^{n+1} = rho^n (2 - eps) / (2 + eps),  eps = - (drho/dt / rho)^{n+1/2} dt.

    The density update is the (1,1) Pade form of rho^n exp(-eps) (DualSPHysics). Unlike the Verlet
    leapfrog, the scheme has no spurious second solution: it needs no Euler resets, and a diffusive term
    (laminar viscosity, density diffusion) read at the current state is stable for lam dt <= 2 (explicit
    midpoint), where the leapfrog is unstable for any lam > 0. For the sound wave's rho-v coupling, whose
    two rates both come from the half step, it is the explicit midpoint rule too, which amplifies an
    undamped mode by sqrt(1 + z^4 / 4) per step (z = omega dt; a pure leapfrog is neutral there, Verlet's
    Euler step every 40 steps is not): the
    artificial viscosity has to take that out, and the scheme tolerates less than Verlet's Courant number
    (measured: the traditional dam break at cfl 0.6 stopped on the energy guard, Verlet's ran through;
    docs/accuracy.md). Every stage before the integrator (wall
    motion, neighbour search, the correction passes, EOS, boundary update, forces) runs twice per step,
    the second time at t^n + dt/2: a step costs about two Verlet steps. Time step as Verlet's
    (REFERENCE.md section 2), from |v| and |a| after the corrector.
    """

    name = "symplectic"
    held_courant = {
        "cubic_spline": {"still tank, traditional": 0.3, "still tank, improved": 0.4, "case 1, traditional": 0.35,
                         "case 1, improved": 0.45, "case 2, traditional": 0.35, "case 2, improved": 0.5,
                         "case 1 baffle, improved": 0.5},
        "wendland_c2": {"still tank, traditional": 0.3, "still tank, improved": 0.4},
        "quintic_spline": {"still tank, traditional": 0.35, "still tank, improved": 0.5},
    }
    fields = {"x_n": "x", "y_n": "y", "u_n": "u", "v_n": "v", "rho_n": "rho"}
    evaluations = 2

    def predict(self, f: dict, dt: float, wall_rho_min: float) -> None:
        symplectic_predict(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"],
                           f["rho_n"], f["ax"], f["ay"], f["drho"], f["kind"], dt, wall_rho_min)

    def update(self, f: dict, step: int, dt: float, wall_rho_min: float) -> None:
        symplectic_correct(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"],
                           f["rho_n"], f["ax"], f["ay"], f["drho"], f["kind"], dt, wall_rho_min,
                           self.vmax2, self.amax2)
