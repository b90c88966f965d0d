"""Viscous terms: Morris/Lo & Shao laminar viscosity (eq. 2) and Monaghan artificial viscosity.

A viscosity plugin returns the :class:`~sphframe.codegen.Term` objects it adds
to the force pass; a zero coefficient returns no term at all, so the compiled
loop has no viscous code (DESIGN.md: simulate only the effects a scene needs).
"""
from __future__ import annotations

import textwrap

from sphframe.codegen import Term
from sphframe.registry import Param, Plugin, register

ALPHA = Param("alpha", float, 0.02, "Monaghan artificial viscosity coefficient alpha", low=0.0, high=1.0)
FREE_SLIP = Param("free_slip", bool, False, "laminar term over fluid neighbours only: walls without shear stress "
                  "(false: wall particles at the wall's velocity, no-slip walls)")
WALL_VELOCITY = Param("wall_velocity", str, "extrapolated", "velocity a wall particle brings into the laminar term: "
                      "2 v_wall - the fluid's Shepard average around it (extrapolated; Adami, Hu & Adams 2012), or the "
                      "wall's own (wall: a first-order wall slip); no effect with boundary = repulsive, whose particles take no "
                      "part in the viscous sum", choices=("extrapolated", "wall"))


def laminar_term(rho0: float, nu: float, h: float, free_slip: bool = False, extrapolated: bool = False) -> Term:
    """Laminar viscosity, second sum of eq. (2) (Lo & Shao 2002; Morris et al. 1997):

    dv_i/dt += sum_j 4 m_j (mu_i + mu_j) (x_ij . grad_i W_ij) v_ij / ((rho_i + rho_j)^2 (r_ij^2 + 0.01 h^2)),
    with mu = rho0 nu. Wall particles j make the walls no-slip, with v_j the wall's velocity, or, with
    ``extrapolated``, the field (u_visc, v_visc) = 2 v_wall - the fluid's Shepard average around the wall
    particle (:func:`wall_velocity_term`). With ``free_slip`` the sum runs over fluid neighbours only, so
    the wall exerts no shear stress (the usual free-slip wall of SPH: the cut support gives a zero
    normal velocity gradient).
    """
    du, dv = ("luij", "lvij") if extrapolated and not free_slip else ("uij", "vij")
    force = (f"rs = rho_i + rho_j\n"
             f"lv = 4.0 * m_j * visc_mu2 * (xij * gx + yij * gy) / (rs * rs * (r2 + visc_eta2))\n"
             f"acc_x += lv * {du}\nacc_y += lv * {dv}\n")
    # j's share: the same scalar with m_i (x_ji . grad_j W_ji = x_ij . grad_i W_ij), times v_ji = -v_ij
    force_j = ("rs_j = rho_i + rho_j\n"
               "lv_j = 4.0 * m_i * visc_mu2 * (xij * gx + yij * gy) / (rs_j * rs_j * (r2 + visc_eta2))\n"
               "acc_x -= lv_j * uij\nacc_y -= lv_j * vij\n")
    pair_j = force_j
    if free_slip:
        pair_j = "if kind_i == 0:\n" + textwrap.indent(force_j, "    ")
        pair = "if kind_j == 0:\n" + textwrap.indent(force, "    ")
    elif extrapolated:
        pair_j = ""  # j's share would read the wall's extrapolated velocity at i: not written
        pair = ("luij = uij\nlvij = vij\nif kind_j != 0:\n    luij = ui - u_visc[j]\n    lvij = vi - v_visc[j]\n"
                + force)
    else:
        pair = force
    return Term(
        name="laminar_viscosity",
        doc=laminar_term.__doc__ or "",
        reason=f"fluid.nu = {nu} > 0 and viscosity includes the laminar term"
               + ("; free-slip walls (fluid neighbours only)" if free_slip else "")
               + ("; no-slip walls at the extrapolated velocity (viscosity.wall_velocity = extrapolated)"
                  if extrapolated and not free_slip else ""),
        pair=pair,
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        reads=("u_visc", "v_visc") if extrapolated and not free_slip else (),
        constants={"visc_mu2": 2.0 * rho0 * nu, "visc_eta2": 0.01 * h * h},
        pair_j=pair_j,
    )


def wall_velocity_term() -> Term:
    """No-slip wall velocity of the laminar term (Adami, Hu & Adams 2012, J. Comput. Phys. 231:7057):

    v~_w = sum_f v_f W_wf / sum_f W_wf over the fluid particles f around the wall particle w,
    (u_visc, v_visc)_w = 2 v_wall,w - v~_w; with no fluid in its support, v_wall,w itself.

    The wall particles then mirror the fluid's velocity about the wall's, so the velocity that the
    laminar sum sees crosses v_wall near the wall line rather than being held at v_wall over the
    wall's layers (the first-order wall slip of wall particles at the wall's velocity). The wall's own
    velocity v_wall stays in u, v for every other term (continuity, artificial viscosity).
    """
    return Term(
        name="wall_velocity_extrapolation",
        doc=wall_velocity_term.__doc__ or "",
        reason="viscosity.wall_velocity = extrapolated: wall particles mirror the fluid's velocity",
        fluid_only=False,
        needs_w=True,
        init="""
            wv_su = 0.0
            wv_sv = 0.0
            wv_sw = 0.0
        """,
        pair="""
            if kind_j == 0:
                wv_su += u[j] * w
                wv_sv += v[j] * w
                wv_sw += w
        """,
        finish="""
            if wv_sw > 1e-12 * sigma:
                wv_u = 2.0 * ui - wv_su / wv_sw
                wv_v = 2.0 * vi - wv_sv / wv_sw
            else:
                wv_u = ui
                wv_v = vi
        """,
        accumulators={"wv_u": "u_visc", "wv_v": "v_visc"},
    )


def artificial_term(alpha: float, c0: float, h: float) -> Term:
    """Monaghan artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543):

    dv_i/dt -= sum_j m_j Pi_ij grad_i W_ij, Pi_ij = -alpha c0 mu_ij / rho_ij for v_ij . x_ij < 0,
    mu_ij = h v_ij . x_ij / (r_ij^2 + 0.01 h^2), rho_ij = (rho_i + rho_j) / 2; else 0.

    Written without a branch, mu_ij taking min(v_ij . x_ij, 0): once the flow develops, about half the
    pairs approach, in no order a branch predictor can follow. With the branch, the traditional force
    pass of the 24 000-particle dam break went from 2.2 ms per step on the initial lattice to 4.0-5.0 ms
    after 1 000 steps; without it, from 1.9 to 2.5 ms (sphframe-bench --steps 1500: 5.96 -> 8.47
    million particle-steps/s; docs/speed.md).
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
        # j's share: Pi_ji = Pi_ij, grad_j W_ji = - grad_i W_ij
        pair_j="""
            vr_j = min(uij * xij + vij * yij, 0.0)
            piji = -av_alpha_c0_h * vr_j / ((r2 + av_eta2) * 0.5 * (rho_i + rho_j))
            acc_x += m_i * piji * gx
            acc_y += m_i * piji * gy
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

    walls_in_viscous_sum = True  # the run sets it from its boundary (Boundary.no_slip_kind) before taking the terms

    @property
    def extrapolates_wall_velocity(self) -> bool:
        """The laminar term reads the wall particles' extrapolated velocity (u_visc, v_visc): asked for,
        no-slip walls, and a boundary whose wall particles enter the viscous sum."""
        return (self.p.get("wall_velocity", "") == "extrapolated" and not self.p.get("free_slip", False)
                and self.walls_in_viscous_sum)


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
    params = (FREE_SLIP, WALL_VELOCITY)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        return [laminar_term(rho0, nu, h, self.p["free_slip"], self.extrapolates_wall_velocity)] if nu > 0 else []

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return nu


@register
class LaminarArtificialViscosity(Viscosity):
    """Laminar viscosity of eq. (2) plus Monaghan artificial viscosity."""

    name = "laminar_artificial"
    params = (ALPHA, FREE_SLIP, WALL_VELOCITY)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        out = [laminar_term(rho0, nu, h, self.p["free_slip"], self.extrapolates_wall_velocity)] if nu > 0 else []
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
