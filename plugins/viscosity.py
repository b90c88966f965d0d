"""Viscous terms: Morris/Lo & Shao laminar viscosity (eq. 2) and Monaghan artificial viscosity.

A viscosity plugin returns the :class:`~sphframe.codegen.Term` objects it adds
to the force pass; a zero coefficient returns no term at all, so the compiled
loop has no viscous code (DESIGN.md: simulate only the effects a scene needs).
"""
from __future__ import annotations

from sphframe.codegen import Term
from sphframe.registry import Param, Plugin, register

ALPHA = Param("alpha", float, 0.02, "Monaghan artificial viscosity coefficient alpha", low=0.0, high=1.0)
FREE_SLIP = Param("free_slip", bool, False, "laminar term over fluid neighbours only: walls without shear stress "
                  "(false: wall particles at the wall's velocity, no-slip walls)")


def laminar_term(rho0: float, nu: float, h: float, free_slip: bool = False) -> Term:
    """Laminar viscosity, second sum of eq. (2) (Lo & Shao 2002; Morris et al. 1997):

    dv_i/dt += sum_j 4 m_j (mu_i + mu_j) (x_ij . grad_i W_ij) v_ij / ((rho_i + rho_j)^2 (r_ij^2 + 0.01 h^2)),
    with mu = rho0 nu. Wall particles j (at rest with the wall) make the walls no-slip; with
    ``free_slip`` the sum runs over fluid neighbours only, so the wall exerts no shear stress (the
    usual free-slip wall of SPH: the cut support gives a zero normal velocity gradient).
    """
    wall = "if kind_j == 0:" if free_slip else "if True:"
    return Term(
        name="laminar_viscosity",
        doc=laminar_term.__doc__ or "",
        reason=f"fluid.nu = {nu} > 0 and viscosity includes the laminar term"
               + ("; free-slip walls (fluid neighbours only)" if free_slip else ""),
        pair=f"""
            {wall}
                rs = rho_i + rho_j
                lv = 4.0 * m_j * visc_mu2 * (xij * gx + yij * gy) / (rs * rs * (r2 + visc_eta2))
                acc_x += lv * uij
                acc_y += lv * vij
        """,
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        constants={"visc_mu2": 2.0 * rho0 * nu, "visc_eta2": 0.01 * h * h},
    )


def artificial_term(alpha: float, c0: float, h: float) -> Term:
    """Monaghan artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543):

    dv_i/dt -= sum_j m_j Pi_ij grad_i W_ij, Pi_ij = -alpha c0 mu_ij / rho_ij for v_ij . x_ij < 0,
    mu_ij = h v_ij . x_ij / (r_ij^2 + 0.01 h^2), rho_ij = (rho_i + rho_j) / 2; else 0.

    Written without a branch, mu_ij taking min(v_ij . x_ij, 0): once the flow develops, about half the
    pairs approach, in no order a branch predictor can follow. With the branch, the traditional force
    pass of the 24 000-particle dam break went from 2.2 ms per step on the initial lattice to 4.0-5.0 ms
    after 1 000 steps; without it, from 1.9 to 2.5 ms (sphframe-bench --steps 1500: 5.96 -> 8.47
    million particle-steps/s; README Speed).
    """
    return Term(
        name="artificial_viscosity",
        doc=artificial_term.__doc__ or "",
        reason=f"viscosity.alpha = {alpha} > 0",
        pair="""
            vr = min(uij * xij + vij * yij, 0.0)
            piij = -av_alpha_c0_h * vr / ((r2 + av_eta2) * 0.5 * (rho_i + rho_j))
            acc_x -= m_j * piij * gx
            acc_y -= m_j * piij * gy
        """,
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        constants={"av_alpha_c0_h": alpha * c0 * h, "av_eta2": 0.01 * h * h},
    )


class Viscosity(Plugin):
    kind = "viscosity"

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        raise NotImplementedError

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        """Effective kinematic viscosity, for the viscous time-step limit."""
        return 0.0


@register
class ArtificialViscosity(Viscosity):
    """Monaghan artificial viscosity only; acts like nu = alpha h c0 / 8 in 2D."""

    name = "artificial"
    params = (ALPHA,)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        return [artificial_term(self.p["alpha"], c0, h)] if self.p["alpha"] > 0 else []

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return self.p["alpha"] * h * c0 / 8.0


@register
class LaminarViscosity(Viscosity):
    """Laminar (physical) viscosity of eq. (2) only, with the fluid's nu; no-slip walls unless ``free_slip``."""

    name = "laminar"
    params = (FREE_SLIP,)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        return [laminar_term(rho0, nu, h, self.p["free_slip"])] if nu > 0 else []

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return nu


@register
class LaminarArtificialViscosity(Viscosity):
    """Laminar viscosity of eq. (2) plus Monaghan artificial viscosity."""

    name = "laminar_artificial"
    params = (ALPHA, FREE_SLIP)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        out = [laminar_term(rho0, nu, h, self.p["free_slip"])] if nu > 0 else []
        if self.p["alpha"] > 0:
            out.append(artificial_term(self.p["alpha"], c0, h))
        return out

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return nu + self.p["alpha"] * h * c0 / 8.0


@register
class NoViscosity(Viscosity):
    """Inviscid: no viscous term in the force pass."""

    name = "none"
    params = ()

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        return []
