"""Wall boundary schemes."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from numba import njit, prange

from sphframe.codegen import Term
from sphframe.lattice import plate_interior, plate_outline, plate_outline_normals, wall_layers
from plugins.geometries import Plate
from plugins.repulsion_energy import term_potential
from sphframe.registry import Param, Plugin, register
from sphframe.state import WALL_DUMMY, WALL_DYNAMIC, WALL_REPULSIVE


class Boundary(Plugin):
    """A wall scheme lays the wall particles and says which extra stages and terms it needs."""

    kind = "boundary"
    walls_continuity = True
    has_repulsive = False

    def terms(self, c0: float, dx: float, h: float) -> list[Term]:
        """Extra force terms of the scheme."""
        return []

    def interpolation(self) -> Term | None:
        """The pass that sets the dummy particles' pressure, if the scheme has dummies."""
        return None

    def stored_energy(self, fields: dict, c0: float, dx: float, h: float, theta: float) -> float:
        """Potential energy (J/m) that the scheme's conservative wall forces hold in the state ``fields``
        (the tank turned by ``theta``), which the energy budget lets the fluid take (sphframe/energy.py):
        that of its repulsive force term, from the term's own constants (plugins/repulsion_energy.py);
        0 without one."""
        for term in self.terms(c0, dx, h):
            if term.name == "repulsive_force":
                return term_potential(fields, WALL_REPULSIVE, term.constants, theta)
        return 0.0

    def dummy_p_min(self) -> float:
        """Floor of the interpolated dummy pressure."""
        return -np.inf

    def no_suction_kind(self) -> int | None:
        """Wall particle kind whose pair pressure force on a fluid particle is kept non-attractive."""
        return None

    def no_slip_kind(self) -> int | None:
        """Wall particle kind that enters the fluid's laminar viscous sum, whose velocity there may be
        extrapolated from the fluid (``viscosity.wall_velocity = extrapolated``); None: no wall
        particle enters that sum."""
        return None

    def wall_particles(self, poly: np.ndarray, dx: float, open_edges: tuple[int, ...],
                       plates: Sequence[Plate] = (), period_x: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, kinds, unit normals towards the fluid side) of the wall particles of the tank
        outline ``poly`` and of the solid ``plates`` (baffles) inside it; ``period_x`` > 0: the geometry
        is periodic in x with that period (walls only on its closed edges, tiling the period)."""
        raise NotImplementedError

    def wall_rho_min(self, rho0: float) -> float:
        """Density floor applied to wall particles by the integrator."""
        return -np.inf


@register
class DynamicBoundary(Boundary):
    """Dynamic boundary particles (Crespo, Gomez-Gesteira & Dalrymple 2007, CMC 5:173).

    Several layers of wall particles that carry their own continuity equation (eq. 1, from the
    fluid neighbours) and the equation of state, but do not move with the fluid: they move only
    with the tank. The fluid feels them through the pressure and viscous terms. Their density is
    kept at or above rho0 (``clamp``), so the wall never pulls fluid in.
    """

    name = "dynamic"
    params = (
        Param("layers", int, 3, "number of wall particle layers", low=1, high=6),
        Param("clamp", bool, True, "keep the wall density at or above rho0"),
    )

    def wall_particles(self, poly: np.ndarray, dx: float, open_edges: tuple[int, ...],
                       plates: Sequence[Plate] = (), period_x: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xy, nrm = wall_layers(poly, dx, self.p["layers"], skip=open_edges, period_x=period_x)
        for plate in plates:  # the plate is filled with wall particles
            pxy, pn = plate_interior(plate.rect, dx, plate.exposed)
            xy, nrm = np.concatenate([xy, pxy]), np.concatenate([nrm, pn])
        return xy, np.full(len(xy), WALL_DYNAMIC, dtype=np.int64), nrm

    def wall_rho_min(self, rho0: float) -> float:
        return rho0 if self.p["clamp"] else -np.inf

    def no_slip_kind(self) -> int | None:
        return WALL_DYNAMIC


F_GAMMA = """\
                if gam <= 2.0 / 3.0:
                    fg = 2.0 / 3.0
                elif gam <= 1.0:
                    fg = 2.0 * gam - 1.5 * gam * gam
                elif gam < 2.0:
                    fg = 0.5 * (2.0 - gam) * (2.0 - gam)
                else:
                    fg = 0.0"""  # f(gamma) of the repulsive force (repulsive_term), in the generated pair loop


def repulsive_term(c0: float, dx: float, h: float, coefficient: float = 0.01, cutoff: float = 1.5,
                   approach_gain: float = 0.0) -> Term:
    """Soft repulsive force of the coupled dynamic solid boundary (Liu, Shao & Chang 2012,
    Sci. China Tech. Sci. 55:244; REFERENCE.md section 3), on fluid particle i from wall particle j,
    an acceleration (force per unit mass) added to eq. (2):

    F_ij = k c0^2 chi f(gamma) x_ij / r_ij^2,  chi = 1 - r_ij / r_c for r_ij < r_c (else 0),
    gamma = r_ij / (0.75 h),  f = 2/3 (0 < gamma <= 2/3), 2 gamma - 1.5 gamma^2 (2/3 < gamma <= 1),
    0.5 (2 - gamma)^2 (1 < gamma < 2), 0 beyond;  k = ``coefficient`` (0.01), r_c = ``cutoff`` dx.

    Secondary sources give r_c = 1.5 dx; the repulsive-only wall keeps that. Where dummy particles
    carry the wall pressure (cdsbt), r_c is the rest distance of the first fluid row (see
    :class:`CoupledDynamicBoundary`).

    ``approach_gain`` beta > 0 (cdsbt only, an addition of this code, not in the paper) adds a contact
    term for particles that approach the wall: k c0^2 becomes k c0^2 + beta u_n^2 with
    u_n = max(0, -(u_i - u_j) . n_j) the normal speed towards wall particle j, n_j its wall normal
    towards the fluid (``nx_ref``, ``ny_ref``, a unit vector on every repulsive particle, the diagonal
    at a plate's corner; turned with the tank by ``rep_c``, ``rep_s``). It is zero at rest and for
    tangential flow, and it only takes energy out (it acts while the particle closes in); over the barrier it reduces u_n^2
    by about exp(-0.144 beta) on the weakest path.

    The same force measured along the wall normal is :func:`normal_repulsive_term`.
    """
    pair = """
            if r < rep_range:
                gam = r * rep_inv_h
""" + F_GAMMA + """
                fr = rep_coef * (1.0 - r / rep_range) * fg / r2
                acc_x += fr * xij
                acc_y += fr * yij
        """
    approach = """
                nwx = rep_c * nx_ref[j] - rep_s * ny_ref[j]
                nwy = rep_s * nx_ref[j] + rep_c * ny_ref[j]
                u_n = -((ui - u[j]) * nwx + (vi - v[j]) * nwy)
                if u_n > 0.0:
                    fa = rep_gain * u_n * u_n * (1.0 - r / rep_range) * fg / r2
                    acc_x += fa * xij
                    acc_y += fa * yij
        """
    constants = {"rep_range": cutoff * dx, "rep_inv_h": 1.0 / (0.75 * h), "rep_coef": coefficient * c0 * c0}
    if approach_gain > 0:
        pair += approach
        constants.update(rep_gain=approach_gain, rep_c=1.0, rep_s=0.0)
    return Term(
        name="repulsive_force",
        doc=repulsive_term.__doc__ or "",
        reason="boundary has repulsive wall particles" + (" (with the approach contact term)" if approach_gain > 0 else ""),
        on_repulsive=True,
        pair=pair,
        reads=("nx_ref", "ny_ref") if approach_gain > 0 else (),
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        constants=constants,
    )


def normal_repulsive_term(c0: float, dx: float, h: float, coefficient: float, cutoff: float,
                          approach_gain: float, spacing: float) -> Term:
    """The repulsive force of :func:`repulsive_term` measured along the wall normal (cdsbt
    ``profile = "normal"``, an option of this code): the same k, f(gamma), chi and contact term, with
    the tangential weighting of Monaghan & Kos (1999, J. Waterway Port Coastal Ocean Eng. 125:145):

    F_ij = K chi(d) f(gamma) / d' (1 - t / s) n_j  for  -dx/2 < d < r_c and t < s,
    d = x_ij . n_j,  t = |x_ij x n_j|,  d' = max(d, dx / 10),  gamma = d' / (0.75 h),  chi = 1 - d' / r_c,

    K = k c0^2 + beta u_n^2, s the spacing of the repulsive particles (``spacing`` dx), r_c = ``cutoff``
    dx (measured along n_j; dx/2, the rest distance of the first fluid row, in the cdsbt wall). Along a
    straight wall the weights 1 - t/s of the two nearest repulsive particles add up to 1, so a fluid
    particle at distance d feels K chi f / d wherever it is along the wall: there is no weak path
    half-way between two repulsive particles and no well there to collect particles, and a particle
    that has crossed the wall line (d < 0) is pushed back instead of out.
    """
    pair = """
            nwx = rep_c * nx_ref[j] - rep_s * ny_ref[j]
            nwy = rep_s * nx_ref[j] + rep_c * ny_ref[j]
            dn = xij * nwx + yij * nwy
            tn = abs(xij * nwy - yij * nwx)
            if dn < rep_range and dn > rep_back and tn < rep_spacing:
                dd = max(dn, rep_dmin)
                gam = dd * rep_inv_h
""" + F_GAMMA + """
                u_n = max(-((ui - u[j]) * nwx + (vi - v[j]) * nwy), 0.0)
                fr = (rep_coef + rep_gain * u_n * u_n) * (1.0 - dd / rep_range) * fg / dd * (1.0 - tn / rep_spacing)
                acc_x += fr * nwx
                acc_y += fr * nwy
        """
    return Term(
        name="repulsive_force",
        doc=normal_repulsive_term.__doc__ or "",
        reason="boundary has repulsive wall particles (normal profile"
               + (", with the approach contact term)" if approach_gain > 0 else ")"),
        on_repulsive=True,
        pair=pair,
        reads=("nx_ref", "ny_ref"),
        accumulators={"acc_x": "ax", "acc_y": "ay"},
        constants={"rep_range": cutoff * dx, "rep_inv_h": 1.0 / (0.75 * h), "rep_coef": coefficient * c0 * c0,
                   "rep_gain": approach_gain, "rep_c": 1.0, "rep_s": 0.0, "rep_spacing": spacing * dx,
                   "rep_back": -0.5 * dx, "rep_dmin": 0.1 * dx},
    )


def interpolation_term(hydrostatic: bool) -> Term:
    """Dummy-particle pressure from the nearby fluid (normalised interpolation, with the hydrostatic
    part of Adami, Hu & Adams 2012, J. Comput. Phys. 231:7057):

    p_d = sum_f (p_f + rho_f (g - a_d) . (x_d - x_f)) W_df / sum_f W_df; no fluid in the support: p_d = 0,

    over the fluid particles f on the dummy's own side of the wall ((x_f - x_d) . n_d > 0, n_d the
    wall normal towards the fluid, turned with the tank), so that a thin plate with fluid on both
    sides gives each face its own pressure. g - a_d is the body force per unit mass less the wall's
    acceleration, a_d = a_O + theta'' e_z x (x_d - O) - theta'^2 (x_d - O): the stage sets the uniform
    part (bi_gx, bi_gy), the axis O (bi_ox, bi_oy), theta'' (bi_al) and theta'^2 (bi_w2) every step.
    In the tank frame the same expression holds with the fictitious forces (REFERENCE.md section 5).
    """
    return Term(
        name="dummy_interpolation",
        doc=interpolation_term.__doc__ or "",
        reason="dummy particles take their pressure from the fluid on their side of the wall",
        fluid_only=False,
        needs_w=True,
        reads=("nx_ref", "ny_ref"),
        pair="""
            if xij * bi_nx + yij * bi_ny < 0.0:
                bi_num += (p_j + rho_j * (bi_bx * xij + bi_by * yij)) * w
                bi_den += w
        """,
        finish="""
            if bi_den > 1e-12 * sigma:
                bi_p = bi_num / bi_den
            else:
                bi_p = 0.0
        """,
        init="""
            bi_num = 0.0
            bi_den = 0.0
            bi_nx = bi_c * nx_ref[i] - bi_s * ny_ref[i]
            bi_ny = bi_s * nx_ref[i] + bi_c * ny_ref[i]
            bi_rx = xi - bi_ox
            bi_ry = yi - bi_oy
            bi_bx = bi_hs * (bi_gx + bi_al * bi_ry + bi_w2 * bi_rx)
            bi_by = bi_hs * (bi_gy - bi_al * bi_rx + bi_w2 * bi_ry)
        """,
        accumulators={"bi_p": "p_interp"},
        constants={"bi_hs": 1.0 if hydrostatic else 0.0, "bi_gx": 0.0, "bi_gy": 0.0, "bi_c": 1.0, "bi_s": 0.0,
                   "bi_ox": 0.0, "bi_oy": 0.0, "bi_al": 0.0, "bi_w2": 0.0},
    )


@njit(cache=True, parallel=True)
def set_dummy_state(p, rho, p_interp, kind, dummy_kind, rho0, b, gamma, p_min):
    """p <- interpolated p (floored at p_min), rho <- Tait inverse of p, for particles of ``dummy_kind``."""
    inv = 1.0 / gamma
    floor = max(p_min, -0.9 * b)
    for i in prange(p.shape[0]):
        if kind[i] == dummy_kind:
            pi = max(p_interp[i], floor)
            p[i] = pi
            rho[i] = rho0 * (1.0 + pi / b) ** inv


@register
class CoupledDynamicBoundary(Boundary):
    """Coupled dynamic solid boundary treatment (Liu, Shao & Chang 2012, Sci. China Tech. Sci. 55:244):

    one layer of repulsive particles on the wall line, exerting the soft repulsive force on approaching
    fluid particles, and ``dummy_layers`` layers of dummy particles outside the wall, at (k + 1/2) dx,
    placed once and moved rigidly with the tank. The dummies take part in the fluid particles' sums;
    their pressure is interpolated from the nearby fluid every step and their density follows from the
    EOS; their velocity is the wall's.

    The dummies carry the wall pressure; the repulsive force only stops penetration. Its cut-off
    ``cutoff`` = 1/sqrt(2) (dx) is the distance at rest from a first-row fluid particle (dx/2 inside
    the wall line, half-way between two repulsive particles ``spacing`` = 1 dx apart) to its two
    nearest repulsive particles, so the water at rest feels no repulsion and the force acts only on a
    particle that comes closer. With r_c = 1.5 dx (the secondary sources' value) the first row at
    rest gets 28 g upwards on top of the dummy pressure, which already holds the water: measured on
    the still tank (dx = 10 mm) the column is lifted by half a dx and the fastest particle reaches
    1.1 m/s at 0.1 s, still 0.05 m/s at 5 s.

    The price is a lower barrier: the weakest path crosses the wall line half-way between two
    repulsive particles, where r goes from the rest distance down to spacing/2 only; the work per unit
    mass to get through, 4/3 k c0^2 [ln(r_c / a) - (r_c - a) / r_c] with a = spacing/2, is 0.072 k c0^2
    against 0.58 k c0^2 with r_c = 1.5 dx (with r_c = spacing/2 there is no barrier at all). Measured in
    the violent dam break of tests/test_cdsbt.py: closest approach to a wall 0.27 dx (0.50 dx with
    r_c = 1.5 dx); with Shepard instead of MLS density re-initialisation one particle went through the
    floor. With the paper's k = 0.01 that barrier (2.8 J/kg, a normal speed of 2.4 m/s, in the dam
    break at dx = a/20) let particles through the far wall at the impact and through the floor of case 1
    rolled to 0.3 rad at dx = 8 mm (tests/test_stability.py); k = 0.02 still failed the latter, k = 0.03
    (the default, barrier 0.22 of the paper's k c0^2 against its 0.58) passes both and leaves water at
    rest exactly as quiet, since the force is zero at the rest distance whatever k.

    k = 0.03 alone is not enough for the long case 1 at 0.3 rad and dx = 5 mm: a particle went through
    the floor (t = 1.1 s, and t = 1.7 s after a round-off change) at 1.2-1.3 m/s, just above the normal
    speed the barrier stops, sqrt(2 x 0.072 x 0.03) c0 = 1.0 m/s at c0 = 15.9 m/s; and in the dam break
    at dx = a/50 a small jet hitting the roof at 10 m/s bounced off with one particle expanded to
    0.70 rho0. Measured alternatives: ``spacing`` = 0.5 with ``cutoff`` = 0.5 (rest distance dx/2,
    a = dx/4: barrier 0.26 k c0^2, twice the repulsive particles) still let one through at t = 4.07 s.
    k = 0.1 passed all five long stability cases, but near sloping walls, where the lattice puts fluid
    particles inside the cut-off, it moves the water: section A with baffle at rest read P2 = 113 Pa
    against 146 Pa hydrostatic (-22 %, 99 Pa if the force acts only on approaching particles), and the
    inertial and tank frames of case 1 then differ by 16 % at P2 (3-7 % with k = 0.03).

    What holds both is ``approach_gain`` beta = 20 (this code's addition, :func:`repulsive_term`): k c0^2
    becomes k c0^2 + beta u_n^2 while a particle closes in on the wall at normal speed u_n. Water at rest
    and flow along the wall (u_n = 0) feel exactly the paper's force, so nothing changes near the
    chamfers; a fast particle meets a barrier that grows with its speed (over the barrier u_n^2 falls by
    about exp(-0.144 beta) = 0.056, u_n by 4.2x, besides the base barrier). Measured (session 5, one run
    each): all five long improved cases of tests/test_stability.py stable, among them case 1 at 0.3 rad
    and dx = 5 mm to 4.6 s and the dam break at a/50 to 2.5 s; the default suite's sloshing, still tank
    and frame tests unchanged. beta = 0 gives the paper's force alone.

    ``clamp``: the wall never pulls fluid in. The fluid-dummy pair pressure force is kept
    non-attractive (p_d / rho_d^2 >= - p_f / rho_f^2 in the pair, :class:`~sphframe.physics.PressureGradient`);
    the dummy pressure itself keeps its interpolated value, also where it is negative. Flooring the
    dummy pressure at 0 instead breaks the free-surface consistency of the hydrostatic interpolation
    at the contact line: the dummies just above the water line get p = 0 instead of about -p_f, and
    push the corner particles of a tank at rest sideways (still tank at rest: 0.53 m/s^2 sideways and
    0.97 m/s^2 down at the corner against 0 and 0.44 m/s^2 on the rest of the surface row; 0.02-0.05
    m/s within 0.1 s). With the pair rule the corner particle starts exactly like its row.

    ``profile`` = normal measures the force along the wall normal with Monaghan & Kos (1999) weights
    (:func:`normal_repulsive_term`): no weak path, and a particle past the wall line is pushed back. It does
    not stop the pairing of the first fluid row (case 1 at 0.3 rad, dx = 5 mm: 920 pairs closer than
    0.05 dx at t = 4.6 s against 1 384 with the radial profile; docs/stability.md), so the
    paper's radial profile stays the default.

    ``spacing`` = 0.5 with ``cutoff`` = 0.5 is the radial force on a wall line without corrugation
    (session 45): a particle sliding along the wall at the first row's rest distance dx/2 is out of
    every repulsive particle's reach wherever it is, where with one repulsive particle per dx and r_c
    = 0.707 dx it passes within reach of each in turn. On the Re = 20 standing wave (traditional,
    dx = 2.5 mm) Wu et al.'s first trough is then missed by 0.080 instead of 0.924 (docs/validation.md,
    the walls' drag on the wave). The default keeps one repulsive particle per dx, the spacing the
    paper's particle counts fit (docs/REFERENCE.md section 1), and the sturdier wall: with the cut-off
    at dx/2 the improved method lost the long dam break at a/50 to a spray particle off the roof (0.69
    rho0 at t = 0.966 s), which the default holds; with ``approach_gain`` = 40 it held all five long
    stability cases, one run each, and lost 5 of the 15 runs of the spread of time steps and dx to
    spray particles (session 46; the default wall lost 6 of the 10 tried; docs/stability.md). At rest
    nothing holds the water along the smooth line: the columns next to the side walls climb and the
    still tank's pressure error grows to 1.3-2.3 % in 1.5 s (docs/validation.md).
    """

    # The dummies' pressure is interpolated from the fluid, not set by a density the fluid's motion
    # changes, so the fluid-dummy pressure force does work that no store holds. Where the repulsive force
    # pushes a lattice laid inside its cut-off off a sloping wall, the dummies' reply gave the fluid up to
    # 0.45 E_wall(0) beyond the stores within 12 ms (case 1 at fill 0.05-0.1, dx = 4.5-7 mm, the scene's
    # roll of 0.1 rad: up to 4.3e-3 of M (g d + v_ref^2)), and up to 1.19 E_wall(0) where the roll starts
    # violently (0.6 rad, fill 0.06, dx = 5 mm: 1.15e-2); session 36, docs/stability.md. The guard allows
    # twice E_wall(0).
    energy_allowance_of_store = 2.0
    energy_allowance_reason = "the dummies' interpolated pressure answers the repulsive force's start push"

    name = "cdsbt"
    params = (
        Param("dummy_layers", int, 2, "number of dummy particle layers outside the wall", low=1, high=4),
        Param("hydrostatic", bool, True, "add rho_f g . (x_d - x_f) in the dummy interpolation (Adami et al. 2012)"),
        Param("coefficient", float, 0.03, "repulsive force coefficient k in F = k c0^2 chi f(gamma) x/r^2 "
              "(the paper's 0.01 goes with r_c = 1.5 dx)", low=0.0, high=1.0),
        Param("clamp", bool, True, "the wall never pulls fluid in: fluid-dummy pair pressure forces are kept "
              "non-attractive"),
        Param("cutoff", float, 0.7071, "repulsive cut-off r_c in units of dx (1/sqrt(2): the first fluid row at rest "
              "feels no repulsion)", low=0.1, high=3.0),
        Param("spacing", float, 1.0, "spacing of the repulsive particles along the wall in units of dx",
              low=0.25, high=1.0),
        Param("approach_gain", float, 20.0, "beta of the contact term beta u_n^2 added to k c0^2 for particles "
              "approaching the wall at normal speed u_n (0: the paper's force alone)", low=0.0, high=1000.0),
        Param("profile", str, "radial", "repulsive force along x_ij (radial, the paper's) or along the wall normal "
              "with Monaghan & Kos tangential weights (normal)", choices=("radial", "normal")),
        Param("normal_cutoff", float, 0.5, "cut-off of the normal profile, measured along the wall normal, in units "
              "of dx (1/2: the first fluid row at rest feels no repulsion)", low=0.1, high=3.0),
    )
    walls_continuity = False
    has_repulsive = True

    def wall_particles(self, poly: np.ndarray, dx: float, open_edges: tuple[int, ...],
                       plates: Sequence[Plate] = (), period_x: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        spacing = self.p["spacing"] * dx
        rep, rep_n = wall_layers(poly, dx, 1, first=0.0, skip=open_edges, spacing=spacing, period_x=period_x)
        dummy, dummy_n = wall_layers(poly, dx, self.p["dummy_layers"], first=0.5, skip=open_edges, period_x=period_x)
        for plate in plates:  # repulsive particles on the exposed faces, dummies fill the plate
            out = plate_outline(plate.rect, spacing, plate.exposed)
            pxy, pn = plate_interior(plate.rect, dx, plate.exposed)
            rep, rep_n = np.concatenate([rep, out]), np.concatenate([rep_n, plate_outline_normals(plate.rect, out)])
            dummy, dummy_n = np.concatenate([dummy, pxy]), np.concatenate([dummy_n, pn])
        kinds = np.concatenate([np.full(len(rep), WALL_REPULSIVE), np.full(len(dummy), WALL_DUMMY)])
        return np.concatenate([rep, dummy]), kinds.astype(np.int64), np.concatenate([rep_n, dummy_n])

    def terms(self, c0: float, dx: float, h: float) -> list[Term]:
        if self.p["coefficient"] == 0 and self.p["approach_gain"] == 0:
            return []
        if self.p["profile"] == "normal":
            return [normal_repulsive_term(c0, dx, h, self.p["coefficient"], self.p["normal_cutoff"],
                                          self.p["approach_gain"], self.p["spacing"])]
        return [repulsive_term(c0, dx, h, self.p["coefficient"], self.p["cutoff"], self.p["approach_gain"])]

    def interpolation(self) -> Term | None:
        return interpolation_term(self.p["hydrostatic"])

    def no_suction_kind(self) -> int | None:
        return WALL_DUMMY if self.p["clamp"] else None

    def no_slip_kind(self) -> int | None:
        return WALL_DUMMY  # the repulsive particles on the wall line take no part in the viscous sum


@register
class RepulsiveBoundary(Boundary):
    """Classical repulsive-force wall alone: one layer of repulsive particles on the wall line with the
    soft repulsive force of the coupled dynamic boundary (Liu, Shao & Chang 2012), at ``spacing`` dx.
    The wall particles take no part in the SPH sums, so the support of near-wall particles is cut.
    """

    name = "repulsive"
    params = (Param("spacing", float, 0.5, "spacing of the repulsive particles in units of dx", low=0.25, high=1.0),)
    walls_continuity = False
    has_repulsive = True

    def wall_particles(self, poly: np.ndarray, dx: float, open_edges: tuple[int, ...],
                       plates: Sequence[Plate] = (), period_x: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        spacing = dx * self.p["spacing"]
        xy, nrm = wall_layers(poly, dx, 1, first=0.0, skip=open_edges, spacing=spacing, period_x=period_x)
        for plate in plates:
            out = plate_outline(plate.rect, spacing, plate.exposed)
            xy, nrm = np.concatenate([xy, out]), np.concatenate([nrm, np.zeros_like(out)])
        return xy, np.full(len(xy), WALL_REPULSIVE, dtype=np.int64), nrm

    def terms(self, c0: float, dx: float, h: float) -> list[Term]:
        return [repulsive_term(c0, dx, h)]
