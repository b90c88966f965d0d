"""Viscous terms: Morris/Lo & Shao laminar viscosity (eq. 2), its stress-divergence form and Monaghan
artificial viscosity.

A viscosity plugin returns the :class:`~sphframe.codegen.Term` objects it adds
to the force pass; a zero coefficient returns no term at all, so the compiled
loop has no viscous code (DESIGN.md: simulate only the effects a scene needs).
"""
from __future__ import annotations

import dataclasses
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


def wall_image_term(name: str, doc: str, reason: str, image: str, reads: tuple[str, ...] = (),
                    constants: dict[str, float] | None = None) -> Term:
    """A wall particle's image velocity (u_visc, v_visc) from the Shepard average of the fluid around
    it, v~_w = sum_f v_f W_wf / sum_f W_wf (wv_su / wv_sw, wv_sv / wv_sw): ``image`` sets wv_u, wv_v
    from it; with no fluid in the wall particle's support, its own velocity."""
    return Term(
        name=name,
        doc=doc,
        reason=reason,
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
        finish="if wv_sw > 1e-12 * sigma:\n" + textwrap.indent(textwrap.dedent(image).strip("\n") + "\n", "    ")
               + "else:\n    wv_u = ui\n    wv_v = vi\n",
        accumulators={"wv_u": "u_visc", "wv_v": "v_visc"},
        reads=reads,
        constants=dict(constants or {}),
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
    return wall_image_term("wall_velocity_extrapolation", wall_velocity_term.__doc__ or "",
                           "viscosity.wall_velocity = extrapolated: wall particles mirror the fluid's velocity",
                           """
                               wv_u = 2.0 * ui - wv_su / wv_sw
                               wv_v = 2.0 * vi - wv_sv / wv_sw
                           """)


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


VELOCITY_GRADIENT = ("dudx", "dudy", "dvdx", "dvdy")
WALL_NORMALS = ("nx_ref", "ny_ref")


def wall_mirror_velocity_term() -> Term:
    """Free-slip wall velocity of the stress form: the mirror image of the fluid's velocity in the wall,

    v~_w = sum_f v_f W_wf / sum_f W_wf, (u_visc, v_visc)_w = v~_w - 2 ((v~_w - v_wall,w) . n_w) n_w,

    with n_w the wall particle's normal, turned with the tank: the tangential velocity carries through
    the wall (no shear) and the normal velocity relative to the wall is reversed (no flow through it);
    with no fluid in its support, v_wall,w itself. The no-slip counterpart is :func:`wall_velocity_term`.
    """
    return wall_image_term(
        "wall_velocity_mirror", wall_mirror_velocity_term.__doc__ or "",
        "viscosity 'stress' with free_slip: wall particles mirror the fluid's velocity in the wall",
        """
            wv_nx = wn_c * nx_ref[i] - wn_s * ny_ref[i]
            wv_ny = wn_s * nx_ref[i] + wn_c * ny_ref[i]
            wv_mu = wv_su / wv_sw
            wv_mv = wv_sv / wv_sw
            wv_dn = 2.0 * ((wv_mu - ui) * wv_nx + (wv_mv - vi) * wv_ny)
            wv_u = wv_mu - wv_dn * wv_nx
            wv_v = wv_mv - wv_dn * wv_ny
        """,
        reads=WALL_NORMALS, constants={"wn_c": 1.0, "wn_s": 0.0})


def image_difference(du: str, dv: str) -> str:
    """Code setting ``du``, ``dv`` to v_i - v_j, with a wall neighbour j at its image velocity (u_visc, v_visc)."""
    return (f"if kind_j == 0:\n    {du} = uij\n    {dv} = vij\n"
            f"else:\n    {du} = ui - u_visc[j]\n    {dv} = vi - v_visc[j]\n")


# M_i = sum_j V_j x_ij (x) grad_i W_ij, the renormalisation matrix of a velocity gradient (V_j = vs_v)
GRADIENT_MOMENTS = """
vs_mxx += vs_v * xij * gx
vs_mxy += vs_v * xij * gy
vs_myx += vs_v * yij * gx
vs_myy += vs_v * yij * gy
"""
# D_i = G_i M_i^-1, or -G_i where det M_i < det_min
GRADIENT_INVERSE = """
vs_det = vs_mxx * vs_myy - vs_mxy * vs_myx
if vs_det >= vs_det_min:
    vs_ixx = vs_myy / vs_det
    vs_ixy = -vs_mxy / vs_det
    vs_iyx = -vs_myx / vs_det
    vs_iyy = vs_mxx / vs_det
else:
    vs_ixx = -1.0
    vs_ixy = 0.0
    vs_iyx = 0.0
    vs_iyy = -1.0
vs_dudx = vs_gux * vs_ixx + vs_guy * vs_iyx
vs_dudy = vs_gux * vs_ixy + vs_guy * vs_iyy
vs_dvdx = vs_gvx * vs_ixx + vs_gvy * vs_iyx
vs_dvdy = vs_gvx * vs_ixy + vs_gvy * vs_iyy
"""


def with_wall_gradient(term: Term, det_min: float) -> Term:
    """``term`` (a wall velocity pass) also setting each wall particle's velocity gradient D_w, from its
    fluid neighbours and its own image velocity (u_visc, v_visc) as :func:`stress_pass_term` does for a
    fluid particle: G_w = sum_f V_f (v_w - v_f) (x) grad W = v_w (x) sum_f V_f grad W - sum_f V_f v_f (x) grad W."""
    init = textwrap.dedent(term.init) + textwrap.dedent("""
            vs_mxx = 0.0
            vs_mxy = 0.0
            vs_myx = 0.0
            vs_myy = 0.0
            vs_sx = 0.0
            vs_sy = 0.0
            vs_hux = 0.0
            vs_huy = 0.0
            vs_hvx = 0.0
            vs_hvy = 0.0
        """)
    sums = "vs_v = m_j / rho_j\n" + GRADIENT_MOMENTS.lstrip("\n") + textwrap.dedent("""\
        vs_sx += vs_v * gx
        vs_sy += vs_v * gy
        vs_hux += vs_v * u[j] * gx
        vs_huy += vs_v * u[j] * gy
        vs_hvx += vs_v * v[j] * gx
        vs_hvy += vs_v * v[j] * gy
        """)
    pair = textwrap.dedent(term.pair) + "if kind_j == 0:\n" + textwrap.indent(sums, "    ")
    finish = textwrap.dedent(term.finish) + textwrap.dedent("""\
        vs_gux = wv_u * vs_sx - vs_hux
        vs_guy = wv_u * vs_sy - vs_huy
        vs_gvx = wv_v * vs_sx - vs_hvx
        vs_gvy = wv_v * vs_sy - vs_hvy
        """) + GRADIENT_INVERSE
    return Term(
        name=term.name + "_gradient",
        doc=(term.doc or "") + "\n" + (with_wall_gradient.__doc__ or ""),
        reason=term.reason + "; and each wall particle's velocity gradient for the stress form",
        fluid_only=False,
        needs_w=True,
        init=init,
        pair=pair,
        finish=finish,
        accumulators={**term.accumulators, "vs_dudx": "dudx", "vs_dudy": "dudy", "vs_dvdx": "dvdx", "vs_dvdy": "dvdy"},
        reads=term.reads,
        constants={**term.constants, "vs_det_min": det_min},
    )


def stress_pass_term(rho0: float, nu: float, det_min: float) -> Term:
    """Velocity gradient of each fluid particle, renormalised, the first of the two steps of the
    stress-divergence form (Watkins et al. 1996, Astron. Astrophys. Suppl. 119:177; the renormalisation
    of Randles & Libersky 1996, Comput. Methods Appl. Mech. Eng. 139:375):

    D_i = G_i M_i^-1, G_i = sum_j V_j (v_i - v_j) (x) grad_i W_ij, M_i = sum_j V_j x_ij (x) grad_i W_ij,
    V_j = m_j / rho_j, x_ij = x_i - x_j; the stress tau = mu (D + D^T) - (2/3) mu tr(D) I follows from it
    in the force pass (:func:`stress_term`).

    Wall neighbours take part with the velocity the wall pass gives them (u_visc, v_visc: the fluid's
    image in the wall, no-slip or free-slip); that pass also sets the wall particles' own gradient
    (:func:`with_wall_gradient`). Where det M_i < det_min (too few neighbours) the plain sum, M_i = -I,
    is used.
    """
    return Term(
        name="viscous_stress",
        doc=stress_pass_term.__doc__ or "",
        reason=f"fluid.nu = {nu} > 0 and viscosity 'stress': each fluid particle's renormalised velocity "
               "gradient, wall neighbours at the fluid's image velocity",
        init="""
            vs_mxx = 0.0
            vs_mxy = 0.0
            vs_myx = 0.0
            vs_myy = 0.0
            vs_gux = 0.0
            vs_guy = 0.0
            vs_gvx = 0.0
            vs_gvy = 0.0
        """,
        pair=image_difference("vs_du", "vs_dv") + "vs_v = m_j / rho_j\n" + GRADIENT_MOMENTS.lstrip("\n") + textwrap.dedent("""\
            vs_gux += vs_v * vs_du * gx
            vs_guy += vs_v * vs_du * gy
            vs_gvx += vs_v * vs_dv * gx
            vs_gvy += vs_v * vs_dv * gy
            """),
        finish=GRADIENT_INVERSE,
        accumulators={"vs_dudx": "dudx", "vs_dudy": "dudy", "vs_dvdx": "dvdx", "vs_dvdy": "dvdy"},
        reads=("u_visc", "v_visc"),
        constants={"vs_det_min": det_min},
    )


def stress_term(rho0: float, nu: float, h: float, beta: float) -> Term:
    """Viscous force in stress-divergence form, the second step (Watkins et al. 1996), with a
    stabilisation of the modes the velocity gradient does not see:

    dv_i/dt += sum_j m_j (tau_i / rho_i^2 + tau_j / rho_j^2) . grad_i W_ij
             + beta sum_j 8 m_j mu (x_ij . grad_i W_ij) r_ij / ((rho_i + rho_j)^2 (r_ij^2 + 0.01 h^2)),
    tau = mu (D + D^T) - (2/3) mu tr(D) I, r_ij = v_i - v_j - (D_i + D_j) x_ij / 2.

    The first sum is the pressure term's form with -p I replaced by tau, over fluid and wall neighbours
    (each wall particle with the stress of the fluid's image, :func:`stress_pass_term`). As the pressure
    term's cut support makes the free surface p = 0, this one makes it traction-free, tau . n = 0: the
    free-surface condition of a viscous liquid, which the Laplacian form of the laminar term does not
    impose (Colagrossi et al. 2011, Phys. Rev. E 84:026705). A gradient of gradients does not see a
    velocity alternating from one particle row to the next, so the second sum, the laminar term's
    Laplacian (Morris et al. 1997) of the residual r_ij, damps it: r_ij is zero for a quadratic velocity
    field, so the sum leaves a smooth flow alone (as in the hourglass control of Ganzenmueller 2015,
    Comput. Methods Appl. Mech. Eng. 286:87).
    """
    tau_i = """
        vs_di3 = (dudx[i] + dvdy[i]) / 3.0
        vs_ixx = 2.0 * vs_mu * (dudx[i] - vs_di3)
        vs_iyy = 2.0 * vs_mu * (dvdy[i] - vs_di3)
        vs_ixy = vs_mu * (dudy[i] + dvdx[i])
    """
    pair_sums = """
        vs_dj3 = (dudx[j] + dvdy[j]) / 3.0
        vs_jxx = 2.0 * vs_mu * (dudx[j] - vs_dj3)
        vs_jyy = 2.0 * vs_mu * (dvdy[j] - vs_dj3)
        vs_jxy = vs_mu * (dudy[j] + dvdx[j])
        vs_a = 1.0 / (rho_i * rho_i)
        vs_b = 1.0 / (rho_j * rho_j)
        vs_sxx = vs_ixx * vs_a + vs_jxx * vs_b
        vs_sxy = vs_ixy * vs_a + vs_jxy * vs_b
        vs_syy = vs_iyy * vs_a + vs_jyy * vs_b
        vs_fx = vs_sxx * gx + vs_sxy * gy
        vs_fy = vs_sxy * gx + vs_syy * gy
    """
    stab = image_difference("vs_ru", "vs_rv") + textwrap.dedent("""\
        vs_ru -= 0.5 * ((dudx[i] + dudx[j]) * xij + (dudy[i] + dudy[j]) * yij)
        vs_rv -= 0.5 * ((dvdx[i] + dvdx[j]) * xij + (dvdy[i] + dvdy[j]) * yij)
        vs_rs = rho_i + rho_j
        vs_l = 8.0 * vs_beta_mu * (xij * gx + yij * gy) / (vs_rs * vs_rs * (r2 + vs_eta2))
        """) if beta > 0 else ""
    add_i = "acc_x += m_j * vs_fx\nacc_y += m_j * vs_fy\n" + (
        "acc_x += m_j * vs_l * vs_ru\nacc_y += m_j * vs_l * vs_rv\n" if beta > 0 else "")
    return Term(
        name="viscous_stress_divergence",
        doc=stress_term.__doc__ or "",
        reason=f"fluid.nu = {nu} > 0 and viscosity 'stress': the divergence of the viscous stress"
               + (f", its unseen modes damped (viscosity.stabilisation = {beta})" if beta > 0 else ""),
        init=tau_i,
        pair=textwrap.dedent(pair_sums) + stab + add_i,
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        reads=VELOCITY_GRADIENT + (("u_visc", "v_visc") if beta > 0 else ()),
        constants={"vs_mu": rho0 * nu, "vs_beta_mu": beta * rho0 * nu, "vs_eta2": 0.01 * h * h},
    )


class Viscosity(Plugin):
    kind = "viscosity"

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        raise NotImplementedError

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        """Effective kinematic viscosity, for the viscous time-step limit."""
        return 0.0

    carries_nu = False  # the term is the fluid's physical viscosity, fluid.nu (the study's viscous-form variants need one)
    walls_in_viscous_sum = True  # the run sets it from its boundary (Boundary.no_slip_kind) before taking the terms
    needs_wall_normals = False  # the run then stores every wall particle's normal (nx_ref, ny_ref)

    def stress_pass(self, rho0: float, nu: float) -> Term | None:
        """The pass that sets each fluid particle's velocity gradient before the forces, where the terms
        need one (viscosity 'stress'); None for the other forms."""
        return None

    def wall_velocity_pass(self) -> Term:
        """The pass that gives the wall particles the velocity the viscous sums see (u_visc, v_visc)."""
        return wall_velocity_term()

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
    carries_nu = True
    params = (FREE_SLIP, WALL_VELOCITY)

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        return [laminar_term(rho0, nu, h, self.p["free_slip"], self.extrapolates_wall_velocity)] if nu > 0 else []

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return nu


@register
class LaminarArtificialViscosity(Viscosity):
    """Laminar viscosity of eq. (2) plus Monaghan artificial viscosity."""

    name = "laminar_artificial"
    carries_nu = True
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


@register
class StressViscosity(Viscosity):
    """Laminar viscosity in stress-divergence form: each particle's stress from its renormalised
    velocity gradient, then the stress's divergence in the pressure term's form, so the free surface is
    traction-free; the wall particles carry the fluid's image (free slip or no slip). At Re = 20 it
    gives Wu et al.'s viscous standing wave, which the Laplacian form does not (docs/validation.md)."""

    name = "stress"
    carries_nu = True
    params = (
        Param("free_slip", bool, False, "walls without shear stress: wall particles carry the mirror image of the "
              "fluid's velocity (false: the no-slip image 2 v_wall - the fluid's average, Adami et al. 2012)"),
        Param("det_min", float, 0.3, "below this det M_i (1 in a full support) the velocity gradient is not "
              "renormalised: a particle with too few neighbours", low=0.0, high=1.0),
        Param("stabilisation", float, 1.0, "beta of the Laplacian of the residual v_ij - (D_i + D_j) x_ij / 2 "
              "that damps the velocity modes a gradient of gradients does not see (0: none)", low=0.0, high=2.0),
        dataclasses.replace(ALPHA, default=0.0, description=ALPHA.description + " alongside (0: none)"),
    )

    @property
    def needs_wall_normals(self) -> bool:
        return bool(self.p["free_slip"])

    def terms(self, rho0: float, nu: float, c0: float, h: float) -> list[Term]:
        out = [stress_term(rho0, nu, h, self.p["stabilisation"])] if nu > 0 else []
        if self.p["alpha"] > 0:
            out.append(artificial_term(self.p["alpha"], c0, h))
        return out

    def stress_pass(self, rho0: float, nu: float) -> Term | None:
        return stress_pass_term(rho0, nu, self.p["det_min"]) if nu > 0 else None

    def wall_velocity_pass(self) -> Term:
        image = wall_mirror_velocity_term() if self.p["free_slip"] else wall_velocity_term()
        return with_wall_gradient(image, self.p["det_min"])

    def kinematic(self, nu: float, c0: float, h: float) -> float:
        return nu + self.p["alpha"] * h * c0 / 8.0
