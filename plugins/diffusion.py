"""Density diffusion in the continuity equation (the delta-SPH family): correction ``diffusion``."""
from __future__ import annotations

from typing import TYPE_CHECKING

from plugins.corrections import Correction
from sphframe.codegen import Term
from sphframe.registry import Param, register

if TYPE_CHECKING:
    from sphframe.configure import Derived

# the hydrostatic density difference per metre along x_ij, -rho0 g / c0^2: a vector along gravity, which
# the force stage turns with it in the tank frame of a moving tank (Term.gravity_vector)
HYDROSTATIC_CONSTANTS = ("ddt_hx", "ddt_hy")


def density_diffusion_term(coefficient: float, hydrostatic: tuple[float, float] | None, reason: str,
                           tait: tuple[float, float] | None = None, rate_limit: float = 0.0,
                           density: str = "rho_old") -> Term:
    """D_i = 2 delta h c0 sum_j (rho_j - rho_i - rho^H_ij) F_ij V_j over the fluid neighbours j of fluid
    particle i, with the densities of the field ``density``: the step before (``rho_old``) for the
    Verlet leapfrog, the current ones (``rho``) for the symplectic scheme (DensityDiffusion),
    F_ij = - (dW/dr)(r_ij) / r_ij >= 0, V_j = m_j / rho_j, added to drho_i/dt.

    ``coefficient`` is 2 delta h c0; ``hydrostatic`` is (-rho0 g_x / c0^2, -rho0 g_y / c0^2), so that
    rho^H_ij = - rho0 g . x_ij / c0^2, or None (rho^H = 0, Molteni & Colagrossi's form); ``tait`` is
    (1 / rho0, 2 - gamma): rho^H_ij is then scaled by s(rho_ij) = (rho_ij / rho0)^(2 - gamma) at the pair's
    mean density rho_ij, to second order in rho_ij / rho0 - 1. ``rate_limit`` > 0: D_i is scaled down
    where lam_i dt > rate_limit, lam_i = 2 delta h c0 sum_j F_ij V_j (its own damping rate), to
    rate_limit / (lam_i dt); dt is the step's (the constant ``ddt_dt``, Term.time_step_constant)."""
    lagged = density != "rho"  # lagged one step for the leapfrog: see DensityDiffusion
    lines = [f"dd = {density}[j] - {density}[i]" if lagged else "dd = rho_j - rho_i"]
    if hydrostatic is not None:
        lines.append("dh = ddt_hx * xij + ddt_hy * yij")
        if tait is not None:
            lines += ["de = 0.5 * (rho_i + rho_j) * ddt_rho0_inv - 1.0",
                      "dh *= 1.0 + de * (ddt_a + 0.5 * ddt_a * (ddt_a - 1.0) * de)"]
        lines.append("dd -= dh")
    init = finish = ""
    if rate_limit > 0:
        lines += ["ddt_v = fac * m_j / rho_j", "ddt_sum += dd * ddt_v", "ddt_w -= ddt_v"]
        init = "ddt_sum = 0.0\nddt_w = 0.0\n"
        finish = ("ddt_lam = ddt_coef * ddt_w * ddt_dt\n"
                  "drho_acc -= ddt_coef * ddt_sum * (1.0 if ddt_lam <= ddt_limit else ddt_limit / ddt_lam)\n")
    else:
        lines.append("drho_acc -= ddt_coef * dd * fac * m_j / rho_j")
    constants = {"ddt_coef": coefficient}
    if rate_limit > 0:
        constants.update(ddt_limit=rate_limit, ddt_dt=0.0)
    if hydrostatic is not None:
        constants.update(zip(HYDROSTATIC_CONSTANTS, hydrostatic))
    if tait is not None:
        constants.update(ddt_rho0_inv=tait[0], ddt_a=tait[1])
    return Term(
        name="density_diffusion" + ("" if hydrostatic is None else "_hydrostatic" if tait is None else "_tait"),
        doc=density_diffusion_term.__doc__ or "",
        reason=reason,
        init=init,
        pair="if kind_j == 0:\n" + "".join(f"    {line}\n" for line in lines),
        finish=finish,
        accumulators={"drho_acc": "drho"},  # the continuity equation's own accumulator: one sum
        reads=(density,) if lagged else (),
        constants=constants,
        gravity_vector=HYDROSTATIC_CONSTANTS if hydrostatic is not None else (),
        time_step_constant="ddt_dt" if rate_limit > 0 else "",
    )


@register
class DensityDiffusion(Correction):
    """Density diffusion term in the continuity equation (delta-SPH; Molteni & Colagrossi 2009, Comput.
    Phys. Commun. 180:861; in DualSPHysics' fluid-fluid form, Fourtakas et al. 2019, Comput. Fluids
    190:346):

    drho_i/dt = (eq. 1) + delta h c0 sum_j psi_ij . grad_i W_ij V_j,
    psi_ij = 2 (rho_j - rho_i - rho^H_ij) (x_j - x_i) / |x_ij|^2,  V_j = m_j / rho_j,

    summed over the fluid neighbours j of fluid particles i; walls neither give nor take (their density
    is not the fluid's: dynamic particles' runs by their own continuity equation, dummies' is
    interpolated). With grad_i W_ij = (dW/dr) x_ij / r, psi_ij . grad_i W_ij = 2 (rho_j - rho_i - rho^H_ij)
    (- dW/dr / r): a Laplacian of the density (Brookshaw's form), D_i -> delta h c0 lap(rho), which
    damps the acoustic noise of the weakly compressible pressure field.

    ``form``:
    - ``tait`` (default): rho^H_ij = - (rho0 g . x_ij / c0^2) (rho_ij / rho0)^(2 - gamma), rho_ij the pair's
      mean density: the density difference of water at rest between the two particles, from
      d rho / dz = - rho g / c^2 with the Tait sound speed c^2 = c0^2 (rho / rho0)^(gamma - 1), exact to
      third order in |x_ij| (the power to second order in rho_ij / rho0 - 1). Water at rest in
      equilibrium then diffuses nothing, also where the support is cut by the floor or the free surface
      (tests/test_diffusion.py: 2e-4 kg/m^3/s at most, the plain difference 55).
    - ``fourtakas`` (DualSPHysics' ``DensityDT`` 2; Fourtakas et al. 2019): the same at rho0,
      rho^H_ij = - rho0 g . x_ij / c0^2 (to first order in rho0 g |x_ij| / B). The true gradient is
      (rho / rho0)^(2 - gamma) times that, 2.5 % less at the floor of the 0.2 m deep still tank, so
      there a one-sided support still diffuses its share (the floor row: 1.27 kg/m^3/s, 2.4 % of the
      plain difference's).
    - ``molteni``: rho^H = 0. The hydrostatic density gradient is diffused wherever the fluid's
      support is truncated: at the floor the bottom rows lose density (and pressure) to the rows above,
      at the free surface the top row gains it (still tank after 2 s: the floor layer 8.3 % below
      hydrostatics).
    In the tank frame of a moving tank, g is gravity in the tank's axes (it turns with the tank).

    Time stepping: the Verlet integrator advances the density as a leapfrog, rho^{n+1} = rho^{n-1} +
    2 dt (drho/dt)^n, and a leapfrog is unstable for any diffusion evaluated at step n: a mode the term
    damps at the rate lam has the amplification factors - lam dt +- sqrt(1 + lam^2 dt^2), one beyond -1
    for every lam > 0, and only the Euler step every ``integrator.euler_every`` steps holds it back. So the
    term is evaluated at the density of the step before, D(rho^{n-1}) (the leapfrog with lagged
    diffusion, Durran 2010, Numerical Methods for Fluid Dynamics, 2nd ed.): factors +- sqrt(1 - 2 lam dt),
    stable for lam dt <= 1 and damping the leapfrog's spurious mode as well. Measured, improved SPH
    with diffusion on the Buchner dam break at 15 mm: with D(rho^n) the density near the wall fell to
    0.6 rho0 and the run stopped at t = 0.78 s (it ran with euler_every = 10); with D(rho^{n-1}) it runs
    through, density within 0.998-1.006 rho0 at the end. The symplectic integrator has no such mode: there
    the term reads the current density (``integrator=symplectic``; explicit midpoint, stable for lam dt <= 2).

    Rate limit: the lagged leapfrog needs lam dt <= 1 for every mode, and a mode's rate is at most twice
    the particle's own, lam_i = 2 delta h c0 sum_j F_ij V_j (Gershgorin: the row sums of the diffusion
    matrix are zero). On the lattice lam_i dt is 0.087 (delta 0.1, h = 1.3 dx, cfl 0.2), but where
    particles crowd it grows with them: in the clumps of the improved method's paired particles at a
    floor (67-114 fluid particles within 2h of one, 21 on the lattice) lam_i dt reached 1.02-1.14 and
    one particle expanded to 0.68 rho0 (case 1 at 0.3 rad, t = 4.52 s; the very low fill, 3.17 s). So
    D_i is scaled by rate_limit / (lam_i dt) where lam_i dt > ``rate_limit`` (0.5): the term does there
    what the step can integrate, and nothing changes elsewhere. The scaling is per particle, so where it
    acts sum_i V_i D_i = 0 no longer holds exactly.

    Sums are antisymmetric in i and j (rho^H_ij = - rho^H_ji), so sum_i V_i D_i = 0: the term moves
    density between fluid particles and creates none. Mass is exact in any case (constant particle
    masses). Cost: a few more lines in the force pass's fluid-fluid pairs (the densities of the step
    before, the particle's own rate for the limit), no extra pass: 1.20-1.25x the time per particle-step
    of traditional SPH, 1.09-1.18x that of the improved method (sphframe-bench, dam break, session 25).
    Not part of the paper's method: ``correction=[diffusion]`` (traditional SPH with delta-SPH), or
    ``correction=[kgc,mls,diffusion]`` added to the improved method.
    """

    name = "diffusion"
    # measured, sound runs (session 35/36, docs/stability.md): 3.1e-4 beyond the stores in case 1 at fill
    # 0.1, dx = 2.88 mm, within 7 ms, with dynamic walls nothing; beside the cdsbt wall's start push
    # 0.25 E_wall(0) more than without diffusion (fill 0.06, dx = 5 mm: 6.8e-3 against 4.3e-3)
    energy_allowance = 0.001
    energy_allowance_of_store = 0.5
    energy_allowance_reason = "density diffusion changes densities without a force"
    params = (
        Param("delta", float, 0.1, "delta of the diffusion term (Molteni & Colagrossi 2009, DualSPHysics: 0.1)",
              low=0.0, high=1.0),
        Param("form", str, "tait", "tait (the pair's hydrostatic density difference at its mean density removed), "
              "fourtakas (the same at rho0, Fourtakas et al. 2019) or molteni (the plain density difference, "
              "Molteni & Colagrossi 2009)", choices=("tait", "fourtakas", "molteni")),
        Param("rate_limit", float, 0.5, "largest lam_i dt, lam_i = 2 delta h c0 sum_j F_ij V_j the term's own damping "
              "rate of particle i, above which the term is scaled down (the lagged leapfrog needs <= 0.5; 0 = none)",
              low=0.0, high=0.5),
    )
    after_step_writes = ()

    def force_terms(self, d: Derived) -> list[Term]:
        if self.p["delta"] == 0:
            return []  # delta = 0: no term, no code
        coefficient = 2.0 * float(self.p["delta"]) * d.h * d.c0
        form = self.p["form"]
        hydrostatic = None if form == "molteni" else (0.0, d.rho0 * d.gravity / (d.c0 * d.c0))  # g = (0, -gravity)
        tait = (1.0 / d.rho0, 2.0 - d.rho0 * d.c0 * d.c0 / d.b) if form == "tait" else None  # gamma = rho0 c0^2 / B
        return [density_diffusion_term(coefficient, hydrostatic,
                                       f"correction 'diffusion': density diffusion in the continuity equation, "
                                       f"delta = {self.p['delta']}, {form} form"
                                       + ("" if d.diffusion_density == "rho" else
                                          f", at the densities of the step before ({d.diffusion_density})"), tait,
                                       float(self.p["rate_limit"]), d.diffusion_density)]
