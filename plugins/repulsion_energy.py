"""Potential energy stored in the repulsive wall force of plugins/boundaries.py, for the energy budget.

The radial force on fluid particle i from repulsive particle j (:func:`plugins.boundaries.repulsive_term`,
the contact term left out) is central and depends on r = |x_ij| alone, an acceleration

    a_ij = K chi(r) f(gamma) x_ij / r^2,  K = k c0^2,  chi = 1 - r / r_c,  gamma = r / (0.75 h),

so it has the potential (per unit mass of i) phi(r) = int_r^r_c K chi(s) f(s / (0.75 h)) / s ds, and
the fluid holds E_rep = sum_i m_i sum_j phi(r_ij). The normal profile
(:func:`plugins.boundaries.normal_repulsive_term`) pushes along the wall normal n_j with
K chi(d') f(d' / (0.75 h)) / d' (1 - t / s), d = x_ij . n_j, d' = max(d, d_min), t = |x_ij x n_j|;
its potential along n_j is phi_n(d) (1 - t / s), phi_n(d) = int_d^r_c of that magnitude at t = 0
(exact for a particle moving along the normal; the tangential weight makes the force not quite a
gradient). The contact term beta u_n^2 acts only while a particle closes in and only takes energy out:
it stores nothing.

A lattice laid out next to a sloping wall puts fluid particles inside the cut-off, and the force
gives that energy to the water as it starts (case 1 at fill 0.1, dx = 2.88 mm, cdsbt: E_rep = 0.0018 of
M (g d + v_ref^2), 4.6 times the elastic energy; the repulsive-only wall, whose cut-off 1.5 dx holds
the whole first row, in section A with its baffle at dx = 6 mm: 0.017 of it, session 35). Evaluated once per run, at the start, by a brute-force
scan over fluid and repulsive particles in fixed chunks (the sum does not depend on the thread count).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

TABLE_POINTS = 4001  # phi on a uniform grid of r in [0, r_c]: linear interpolation, 1e-5 relative
N_CHUNKS = 64


def force_profile(r: np.ndarray, inv_h: float) -> np.ndarray:
    """f(gamma) of the repulsive force, gamma = r inv_h: a numpy text of the F_GAMMA code of
    plugins/boundaries.py (tests/test_repulsion_energy.py holds the generated force to this potential's
    gradient)."""
    g = np.asarray(r, dtype=np.float64) * inv_h
    return np.where(g <= 2.0 / 3.0, 2.0 / 3.0,
                    np.where(g <= 1.0, 2.0 * g - 1.5 * g * g, np.where(g < 2.0, 0.5 * (2.0 - g) ** 2, 0.0)))


def potential_table(k_c0sq: float, cutoff: float, inv_h: float, d_min: float = 0.0) -> tuple[float, np.ndarray]:
    """(grid step, phi at r = 0, step, ..., cutoff): phi(r) = int_r^cutoff K (1 - s / cutoff) f(s) / max(s, d_min) ds
    by the trapezoidal rule. With d_min = 0 (the radial profile) the integrand's 1/s makes phi grow like
    ln(1/r) at the wall particle itself; the grid's first point takes the second's magnitude there."""
    r = np.linspace(0.0, cutoff, TABLE_POINTS)
    step = float(r[1])
    s = np.maximum(r, d_min if d_min > 0 else step)
    force = k_c0sq * (1.0 - r / cutoff) * force_profile(s, inv_h) / s
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (force[1:] + force[:-1]) * step)])
    return step, cumulative[-1] - cumulative


@njit(cache=True, parallel=True)
def potential_sums(x, y, m, kind, rep, along_normal, nx, ny, cutoff, back, spacing, step, phi, force_min, d_min,
                   out):
    """out[c] = sum over fluid particles i of chunk c of m_i sum_j phi, j in ``rep`` (the repulsive
    particles' indices). Radial: phi(r_ij) for r_ij < cutoff. Along the normal (nx, ny): phi_n(d)
    (1 - t / s) over the window back < d < cutoff, t < spacing, the force constant (force_min) below d_min."""
    n = x.shape[0]
    nch = out.shape[0]
    size = (n + nch - 1) // nch
    last = phi.shape[0] - 1
    for c in prange(nch):
        total = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            if kind[i] != 0:
                continue
            for j in rep:
                xij = x[i] - x[j]
                yij = y[i] - y[j]
                if along_normal:
                    d = xij * nx[j] + yij * ny[j]
                    t = abs(xij * ny[j] - yij * nx[j])
                    if not (back < d < cutoff and t < spacing):
                        continue
                    dd = max(d, d_min)
                    weight = 1.0 - t / spacing
                    below = force_min * (dd - d)
                else:
                    dd = np.sqrt(xij * xij + yij * yij)
                    if dd >= cutoff:
                        continue
                    weight = 1.0
                    below = 0.0
                q = dd / step
                k = min(int(q), last - 1)
                w = q - k
                total += m[i] * weight * ((1.0 - w) * phi[k] + w * phi[k + 1] + below)
        out[c] = total


def radial_potential(fields: dict, rep_kind: int, k_c0sq: float, cutoff: float, inv_h: float) -> float:
    """E_rep (J/m) of the radial profile in the current state."""
    step, phi = potential_table(k_c0sq, cutoff, inv_h)
    out = np.zeros(N_CHUNKS)
    rep = np.flatnonzero(fields["kind"] == rep_kind)
    none = np.empty(0)
    potential_sums(fields["x"], fields["y"], fields["m"], fields["kind"], rep, False, none, none, cutoff, 0.0, 0.0,
                   step, phi, 0.0, 0.0, out)
    return float(out.sum())


def normal_potential(fields: dict, rep_kind: int, k_c0sq: float, cutoff: float, inv_h: float, back: float,
                     spacing: float, d_min: float, theta: float) -> float:
    """E_rep (J/m) of the normal profile in the current state, the wall normals turned by the tank's theta."""
    step, phi = potential_table(k_c0sq, cutoff, inv_h, d_min)
    force_min = k_c0sq * (1.0 - d_min / cutoff) * float(force_profile(np.array([d_min]), inv_h)[0]) / d_min
    c, s = np.cos(theta), np.sin(theta)
    nx = c * fields["nx_ref"] - s * fields["ny_ref"]
    ny = s * fields["nx_ref"] + c * fields["ny_ref"]
    out = np.zeros(N_CHUNKS)
    rep = np.flatnonzero(fields["kind"] == rep_kind)
    potential_sums(fields["x"], fields["y"], fields["m"], fields["kind"], rep, True, nx, ny, cutoff, back, spacing,
                   step, phi, force_min, d_min, out)
    return float(out.sum())


def term_potential(fields: dict, rep_kind: int, constants: dict[str, float], theta: float) -> float:
    """E_rep (J/m) of a repulsive force term, read from the constants its pair code uses
    (plugins/boundaries.py: ``rep_coef`` = k c0^2, ``rep_range``, ``rep_inv_h``; the normal profile's
    ``rep_back``, ``rep_spacing``, ``rep_dmin``), so the potential is that of the force the run applies."""
    k_c0sq = constants["rep_coef"]
    if k_c0sq == 0:
        return 0.0
    if "rep_back" in constants:
        return normal_potential(fields, rep_kind, k_c0sq, constants["rep_range"], constants["rep_inv_h"],
                                constants["rep_back"], constants["rep_spacing"], constants["rep_dmin"], theta)
    return radial_potential(fields, rep_kind, k_c0sq, constants["rep_range"], constants["rep_inv_h"])
