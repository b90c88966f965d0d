"""SPH corrections of the paper's improved method (Liu, Zhou & Shao 2014, section 1; Shao et al. 2012).

A correction plugin returns :class:`CorrectionPass` objects: neighbour passes (generated and cached
like the force pass) with the stage they form, where in the step it goes and which force terms use
its result. Nothing here runs unless the correction is selected.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from numba import njit, prange

from sphframe.codegen import Term
from sphframe.registry import Param, Plugin, register


@dataclass
class CorrectionPass:
    """One neighbour pass a correction adds, plus an optional jitted step applied after it."""

    name: str
    terms: list[Term]
    reason: str
    schedule: str = "step"
    every: int = 1
    only_kind: int | None = 0
    after: Callable[[dict], None] | None = None
    fields: dict[str, float] = field(default_factory=dict)  # scratch fields and their fill value


class Correction(Plugin):
    kind = "correction"
    corrects_pressure_gradient = False
    corrects_continuity = False

    def passes(self) -> list[CorrectionPass]:
        return []


KGC_FIELDS = ("kgc_l00", "kgc_l01", "kgc_l11", "kgc_det")  # L is symmetric: L_10 = L_01


@register
class KernelGradientCorrection(Correction):
    """Kernel gradient correction, eqs. (3)-(4) (Bonet & Lok 1999; Shao et al. 2012, Comput. Struct. 100:18):

    grad_i^new W_ij = L_i grad_i W_ij,  L_i = [ sum_j V_j (x_j - x_i) (x) grad_i W_ij ]^-1,  V_j = m_j / rho_j,
    so that sum_j V_j (f_j - f_i) grad_i^new W_ij is exact for linear f. Guard: where det M_i (M = L^-1)
    is below ``det_min`` (near-singular) the particle keeps the uncorrected gradient (L_i = I).

    Use in the governing equations:
    - pressure gradient in the ``momentum`` form, default ``conservative``:
      - sum_j m_j (p_i/rho_i^2 L_i + p_j/rho_j^2 L_j) grad_i W_ij, equal and opposite pair forces;
      ``particle``: - sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) L_i grad_i W_ij;
    - if ``continuity`` (default), eq. (1) with L_i grad_i W_ij. Conservative momentum with corrected
      continuity is the pair that conserves the energy of the semi-discrete system (Bonet & Lok 1999);
    - free-surface rule: a particle with det M_i < ``surface_det`` uses L = I in both. det M is about
      1 for a full support (0.98-1.02 on the lattice, 0.7-1.2 with particles displaced by 0.2 dx), 0.9
      on the second row below a flat free surface and 0.39 on the surface row itself (0.25-0.52
      displaced); walls with dummy particles do not lower it. There the p_i half of the symmetric sum
      is the SPH free-surface term, which L would scale (at rest: 0.9 g upwards on the surface row).

    Measured on the still tank (improved, dx = 10 mm, h = 1.2 dx, cdsbt, MLS every 20 steps, 5 s):
    this setting keeps every fluid particle below 0.005 m/s (below 0.001 m/s after 1 s, also to 10 s);
    ``surface_det`` = 0 (surface row corrected) 0.007 m/s; the ``particle`` form with the plain
    continuity equation 0.047 m/s, the water at rest keeps moving.

    The corrected continuity equation lets the fluid particles next to the walls pair up in long
    violent runs (session 13; case 1 rolled to 0.3 rad, improved, dx = 5 mm): pairs closer than
    0.05 dx 136 at t = 2.5 s and 1 384 at 4.6 s, most in the first row at the wall, against 9 and 5,
    none at a wall, with ``continuity`` = false (plain continuity, conservative momentum), which keeps
    water at rest as quiet (dx = 10 mm, 5 s: 0.0008 m/s against 0.0006 m/s). Corrected only in the
    fluid-fluid pairs (plain with the dummy particles) it still formed 58 by 2.5 s, at the walls.
    The default stays true. With the plain equation the paper's baffle damps case 1 less and far less
    reproducibly (session 19, dx = 5 mm: swing ratio with the baffle against without 0.53-0.78 over
    three time steps and dx = 4.5 mm, against 0.45-0.48 corrected; README, Stability suite), and the
    corrected one is the energy-consistent pair of Bonet & Lok. The pairs cost stability: in session 20
    case 1 rolled to 0.3 rad (dx = 5 mm) lost a slow particle through the wall line in 3 of 4 runs (cfl
    0.19 / 0.2 / 0.21, dx 4.5 mm) with the corrected equation, none of 4 with the plain one; the guard's
    message then says so (:meth:`stability_hint`).
    """

    name = "kgc"
    params = (
        Param("continuity", bool, True, "also correct the kernel gradient in the continuity equation"),
        Param("det_min", float, 0.3, "smallest det of the uncorrected moment matrix that is inverted", low=1e-6, high=1.0),
        Param("momentum", str, "conservative", "form of the corrected pressure gradient: conservative "
              "(p_i L_i + p_j L_j, Bonet & Lok 1999) or particle ((p_i + p_j) L_i)",
              choices=("conservative", "particle")),
        Param("surface_det", float, 0.6, "free-surface rule: below this det of the moment matrix the momentum "
              "and continuity equations use the plain gradient", low=0.0, high=1.0),
    )
    corrects_pressure_gradient = True

    def setup(self) -> None:
        self.corrects_continuity = bool(self.p["continuity"])

    def stability_hint(self, check: str) -> str:
        """A particle through a wall or a plate, with the corrected continuity equation: the wall pairs
        it forms (session 20, case 1 rolled to 0.3 rad, dx = 5 mm: 3 of 4 runs stopped so, all 4 with
        the plain equation complete and stable)."""
        if not self.corrects_continuity or check not in ("outside the tank", "inside a baffle"):
            return ""
        return ("the KGC-corrected continuity equation pairs fluid particles up at the walls in long violent "
                "runs, and a pair can cross the wall; correction.kgc.continuity=false (plain continuity) kept "
                "every long stability case inside (README, Stability suite)")

    def passes(self) -> list[CorrectionPass]:
        return [CorrectionPass("kgc_matrix", [kgc_matrix_term(self.p["det_min"])],
                               "correction 'kgc': L_i for the corrected kernel gradient (eqs. 3-4)",
                               fields={k: (1.0 if k in ("kgc_l00", "kgc_l11", "kgc_det") else 0.0) for k in KGC_FIELDS})]


def kgc_matrix_term(det_min: float) -> Term:
    """Moment matrix M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij, its guarded inverse L_i and det M_i.

    grad_i W_ij = F(r) x_ij is parallel to x_ij, so M_i = - sum_j V_j F x_ij (x) x_ij is symmetric and
    so is L_i: three entries are summed and stored (l00, l01 = l10, l11)."""
    return Term(
        name="kgc_matrix",
        doc=kgc_matrix_term.__doc__ or "",
        reason="kgc selected",
        pair="""
            vj = m_j / rho_j
            kl00 -= vj * xij * gx
            kl01 -= vj * yij * gx
            kl11 -= vj * yij * gy
        """,
        finish="""
            kdet = kl00 * kl11 - kl01 * kl01
            kgdet = kdet
            if kdet > kgc_det_min:
                kinv = 1.0 / kdet
                ka = kl11 * kinv
                kb = -kl01 * kinv
                kd = kl00 * kinv
                kl00 = ka
                kl01 = kb
                kl11 = kd
            else:
                kl00 = 1.0
                kl01 = 0.0
                kl11 = 1.0
        """,
        accumulators={"kl00": "kgc_l00", "kl01": "kgc_l01", "kl11": "kgc_l11", "kgdet": "kgc_det"},
        constants={"kgc_det_min": det_min},
    )


@njit(cache=True, parallel=True)
def apply_density(rho, rho_old, rho_new, kind):
    """rho <- rho_new for fluid particles, and rho_old shifted by the same amount.

    The Verlet scheme carries two interleaved levels (rho^n, rho^{n-1}); shifting both keeps their
    difference, so the correction neither is undone on the next step nor doubles the next increment.
    """
    for i in prange(rho.shape[0]):
        if kind[i] == 0:
            delta = rho_new[i] - rho[i]
            rho[i] = rho_new[i]
            rho_old[i] += delta


def shepard_term() -> Term:
    """rho_i = sum_j m_j W_ij / sum_j (m_j / rho_j) W_ij, the particle itself included."""
    return Term(
        name="shepard",
        doc=shepard_term.__doc__ or "",
        reason="shepard selected",
        needs_w=True,
        init="""
            sw0 = kernel_w(0.0, hinv, sigma)
            sh_num = m[i] * sw0
            sh_den = m[i] / rho_i * sw0
        """,
        pair="""
            sh_num += m_j * w
            sh_den += m_j / rho_j * w
        """,
        finish="sh_rho = sh_num / sh_den",
        accumulators={"sh_rho": "rho_new"},
    )


@register
class ShepardDensity(Correction):
    """Shepard density re-initialisation every N steps (Colagrossi & Landrini 2003, J. Comput. Phys. 191:448):

    rho_i = sum_j m_j W_ij / sum_j (m_j / rho_j) W_ij  (REFERENCE.md section 3).
    """

    name = "shepard"
    params = (Param("every", int, 20, "re-initialise the density every N steps", low=1, high=10000),)

    def passes(self) -> list[CorrectionPass]:
        return [CorrectionPass("shepard", [shepard_term()], f"correction 'shepard': density re-initialised every "
                               f"{self.p['every']} steps", schedule="every", every=int(self.p["every"]),
                               after=lambda f: apply_density(f["rho"], f["rho_old"], f["rho_new"], f["kind"]),
                               fields={"rho_new": 0.0})]


def mls_matrix_term(det_min: float) -> Term:
    """A_i = sum_j W_ij V_j [1, x_ij, y_ij]^T [1, x_ij, y_ij] (self included); beta_i = A_i^-1 (1, 0, 0)."""
    return Term(
        name="mls_matrix",
        doc=mls_matrix_term.__doc__ or "",
        reason="mls selected",
        needs_w=True,
        init="""
            mw0 = kernel_w(0.0, hinv, sigma) * m[i] / rho_i
            a00 = mw0
            a01 = 0.0
            a02 = 0.0
            a11 = 0.0
            a12 = 0.0
            a22 = 0.0
        """,
        pair="""
            vw = w * m_j / rho_j
            a00 += vw
            a01 += vw * xij
            a02 += vw * yij
            a11 += vw * xij * xij
            a12 += vw * xij * yij
            a22 += vw * yij * yij
        """,
        finish="""
            c00 = a11 * a22 - a12 * a12
            c01 = a02 * a12 - a01 * a22
            c02 = a01 * a12 - a02 * a11
            mdet = a00 * c00 + a01 * c01 + a02 * c02
            if abs(mdet) > mls_det_min * a00 * a00 * a00 * h ** 4:
                mb0 = c00 / mdet
                mb1 = c01 / mdet
                mb2 = c02 / mdet
            else:
                mb0 = 1.0 / a00
                mb1 = 0.0
                mb2 = 0.0
        """,
        accumulators={"mb0": "mls_b0", "mb1": "mls_b1", "mb2": "mls_b2"},
        constants={"mls_det_min": det_min},
    )


def mls_density_term() -> Term:
    """rho_i = sum_j m_j W^MLS_ij, W^MLS_ij = (beta0 + beta1 x_ij + beta2 y_ij) W_ij (self included)."""
    return Term(
        name="mls_density",
        doc=mls_density_term.__doc__ or "",
        reason="mls selected",
        needs_w=True,
        reads=("mls_b0", "mls_b1", "mls_b2"),
        init="""
            b0 = mls_b0[i]
            b1 = mls_b1[i]
            b2 = mls_b2[i]
            ml_rho = m[i] * b0 * kernel_w(0.0, hinv, sigma)
        """,
        pair="ml_rho += m_j * (b0 + b1 * xij + b2 * yij) * w",
        accumulators={"ml_rho": "rho_new"},
    )


@register
class MLSDensity(Correction):
    """First-order moving-least-squares density re-initialisation every N steps
    (Dilts 1999; Colagrossi & Landrini 2003, J. Comput. Phys. 191:448): exact for linear density fields.
    Where the 3x3 moment matrix is near-singular (|det| < det_min (sum V W)^3 h^4) it falls back to Shepard.
    """

    name = "mls"
    params = (
        Param("every", int, 20, "re-initialise the density every N steps", low=1, high=10000),
        Param("det_min", float, 1e-6, "relative determinant below which Shepard is used", low=0.0, high=1.0),
    )

    def passes(self) -> list[CorrectionPass]:
        every = int(self.p["every"])
        why = f"correction 'mls': density re-initialised every {every} steps"
        return [
            CorrectionPass("mls_matrix", [mls_matrix_term(self.p["det_min"])], why, schedule="every", every=every,
                           fields={"mls_b0": 0.0, "mls_b1": 0.0, "mls_b2": 0.0}),
            CorrectionPass("mls_density", [mls_density_term()], why, schedule="every", every=every,
                           after=lambda f: apply_density(f["rho"], f["rho_old"], f["rho_new"], f["kind"]),
                           fields={"rho_new": 0.0}),
        ]

