"""Particle placement: fluid on a square lattice of spacing dx, wall layers along polygon edges.

The tank is a convex polygon given counter-clockwise. Wall layer k (k = 0, 1, ...)
lies at distance (k + 1/2) dx outside the wall line and is sampled from each
offset vertex at spacing L/round(L/dx); fluid particles sit at the centres of
lattice cells, at least dx/2 inside every wall. For a rectangle whose sides are
multiples of dx this is the usual aligned layout, and the fluid mass equals
rho0 times the filled area exactly.
"""
from __future__ import annotations

from typing import Callable

import numpy as np


def outward_normals(poly: np.ndarray) -> np.ndarray:
    """Unit outward normals of the edges of a counter-clockwise polygon (edge k: vertex k to k+1)."""
    d = np.roll(poly, -1, axis=0) - poly
    n = np.stack([d[:, 1], -d[:, 0]], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def offset_polygon(poly: np.ndarray, dist: float) -> np.ndarray:
    """Vertices of the convex polygon moved outward by ``dist`` (mitred corners)."""
    n = outward_normals(poly)
    prev = np.roll(n, 1, axis=0)
    bis = n + prev
    return poly + dist * bis / (1.0 + np.sum(n * prev, axis=1))[:, None]


def signed_distance_inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """For a convex polygon: min over edges k of the distance inside the edge's line,
    -(p - v_k) . n_k (negative outside). One edge at a time, so the set-up holds a few arrays of the
    points' length, not one of (points x edges x 2)."""
    n = outward_normals(poly)
    x, y = pts[:, 0], pts[:, 1]
    d = np.full(len(pts), np.inf)
    for (vx, vy), (nx, ny) in zip(poly, n):
        np.minimum(d, -((x - vx) * nx + (y - vy) * ny), out=d)
    return d


def sample_edges(poly: np.ndarray, dx: float, skip: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Points along the closed polygon, starting at each vertex, spacing about dx, and the edge of each.

    Edges listed in ``skip`` are left out; the far vertex of an edge followed by a
    skipped edge is kept so that open tops still end in a corner particle.
    """
    pts, edge = [], []
    k = len(poly)
    for e in range(k):
        if e in skip:
            continue
        a, b = poly[e], poly[(e + 1) % k]
        length = float(np.linalg.norm(b - a))
        m = max(1, int(round(length / dx)))
        s = np.arange(m) / m
        pts.append(a[None, :] + s[:, None] * (b - a)[None, :])
        edge.append(np.full(m, e))
        if (e + 1) % k in skip:
            pts.append(b[None, :])
            edge.append(np.full(1, e))
    if not pts:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    return np.concatenate(pts), np.concatenate(edge)


def periodic_rows(poly: np.ndarray, dx: float, layers: int, first: float, skip: tuple[int, ...],
                  spacing: float, period_x: float) -> tuple[np.ndarray, np.ndarray]:
    """Wall rows of a geometry periodic in x: along each closed (horizontal) edge, ``layers`` rows at
    distances (first + k) dx outside it, each of period / spacing points x = xmin + (first + k) dx mod
    spacing + i spacing, as the open-wall sampling would give them, wrapped into one period."""
    inward = -outward_normals(poly)
    xmin = float(poly[:, 0].min())
    n = int(round(period_x / spacing))
    if n < 1 or abs(n * spacing - period_x) > 1e-9 * period_x:
        raise ValueError(f"wall particle spacing {spacing:g} m does not divide the period {period_x:g} m")
    pts, normals = [], []
    for e in range(len(poly)):
        if e in skip:
            continue
        if abs(inward[e, 0]) > 1e-12:
            raise ValueError(f"edge {e} of a geometry periodic in x is not horizontal")
        y_line = float(poly[e, 1])
        for k in range(layers):
            d = (first + k) * dx
            xs = xmin + (-d) % spacing + np.arange(n) * spacing
            xs = np.where(xs >= xmin + period_x - 1e-9 * spacing, xs - period_x, xs)
            pts.append(np.stack([xs, np.full(n, y_line - d * inward[e, 1])], axis=1))
            normals.append(np.repeat(inward[e][None, :], n, axis=0))
    if not pts:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(pts), np.concatenate(normals)


def wall_layers(poly: np.ndarray, dx: float, layers: int, first: float = 0.5, skip: tuple[int, ...] = (),
                spacing: float | None = None, period_x: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``layers`` rows of wall particles at distances (first + k) dx outside the polygon, sampled at
    ``spacing`` (default dx); returns (points, inward unit normals of the edge each point belongs to).
    ``period_x`` > 0: the geometry is periodic in x (:func:`periodic_rows`)."""
    if period_x > 0:
        return periodic_rows(poly, dx, layers, first, skip, spacing or dx, period_x)
    inward = -outward_normals(poly)
    rows, normals = [], []
    for k in range(layers):
        pts, edge = sample_edges(offset_polygon(poly, (first + k) * dx), spacing or dx, skip)
        rows.append(pts)
        normals.append(inward[edge])
    if not rows:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(rows), np.concatenate(normals)


def edge_points(a: np.ndarray, b: np.ndarray, spacing: float, include_end: bool) -> np.ndarray:
    """Points from a towards b at about ``spacing``, a included, b only if ``include_end``."""
    length = float(np.linalg.norm(b - a))
    m = max(1, int(round(length / spacing)))
    s = np.arange(m + (1 if include_end else 0)) / m
    return a[None, :] + s[:, None] * (b - a)[None, :]


def plate_interior(rect: tuple[float, float, float, float], dx: float, exposed: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Lattice points of spacing dx filling a plate (x0, y0, x1, y1), dx/2 inside its exposed faces,
    with the outward normal of the nearest exposed face ('left', 'right', 'top', 'bottom') of each."""
    x0, y0, x1, y1 = rect
    nx = max(1, int(round((x1 - x0) / dx)))
    ny = max(1, int(round((y1 - y0) / dx)))
    xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
    if "bottom" in exposed and "top" not in exposed:
        ys = y0 + (np.arange(ny) + 0.5) * dx
    else:
        ys = y1 - (np.arange(ny) + 0.5) * dx
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    faces = {"left": (x0 - pts[:, 0], (-1.0, 0.0)), "right": (pts[:, 0] - x1, (1.0, 0.0)),
             "bottom": (y0 - pts[:, 1], (0.0, -1.0)), "top": (pts[:, 1] - y1, (0.0, 1.0))}
    order = [f for f in ("top", "bottom", "left", "right") if f in exposed]
    dist = np.stack([-faces[f][0] for f in order], axis=1)
    nearest = np.argmin(dist, axis=1)
    normals = np.array([faces[f][1] for f in order])[nearest]
    return pts, normals


def plate_outline(rect: tuple[float, float, float, float], spacing: float, exposed: tuple[str, ...]) -> np.ndarray:
    """Points at about ``spacing`` along the exposed faces of a plate (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = rect
    c = {"ll": np.array([x0, y0]), "lr": np.array([x1, y0]), "ul": np.array([x0, y1]), "ur": np.array([x1, y1])}
    segs = {"left": ("ll", "ul"), "top": ("ul", "ur"), "right": ("ur", "lr"), "bottom": ("lr", "ll")}
    pts = [edge_points(c[segs[f][0]], c[segs[f][1]], spacing, include_end=True) for f in exposed]
    allp = np.concatenate(pts)
    # drop corner duplicates
    key = np.round(allp / (1e-6 * spacing)).astype(np.int64)
    _, idx = np.unique(key, axis=0, return_index=True)
    return allp[np.sort(idx)]


def plate_outline_normals(rect: tuple[float, float, float, float], pts: np.ndarray) -> np.ndarray:
    """Unit outward normals of the rectangle (x0, y0, x1, y1) at points on its outline: the face's
    normal, and the diagonal at a corner."""
    x0, y0, x1, y1 = rect
    tol = 1e-9 * max(x1 - x0, y1 - y0)
    nx = np.where(np.abs(pts[:, 0] - x0) < tol, -1.0, 0.0) + np.where(np.abs(pts[:, 0] - x1) < tol, 1.0, 0.0)
    ny = np.where(np.abs(pts[:, 1] - y0) < tol, -1.0, 0.0) + np.where(np.abs(pts[:, 1] - y1) < tol, 1.0, 0.0)
    n = np.stack([nx, ny], axis=1)
    return n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]


def inside_rectangles(pts: np.ndarray, rects: list[tuple[float, float, float, float]], margin: float) -> np.ndarray:
    """Mask of points within ``margin`` of any rectangle (x0, y0, x1, y1)."""
    mask = np.zeros(len(pts), dtype=bool)
    for x0, y0, x1, y1 in rects:
        mask |= ((pts[:, 0] > x0 - margin) & (pts[:, 0] < x1 + margin)
                 & (pts[:, 1] > y0 - margin) & (pts[:, 1] < y1 + margin))
    return mask


NEAR_MISS_BAND = 0.01  # in dx: a point this little closer than dx/2 to a wall is dropped on dx's last digits
NEAR_MISS_LINE = 8  # so many such points are a lattice line along a wall, not a corner's odd point


def lay_fluid_lattice(poly: np.ndarray, dx: float, fill_height: float, x_max: float | None = None,
                      solids: list[tuple[float, float, float, float]] | None = None,
                      surface: Callable[[np.ndarray], np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The water's lattice (``fluid_lattice``) and, from the same points, its near misses: the points
    it drops although they lie less than ``NEAR_MISS_BAND`` dx closer than dx/2 to a wall. A dx typed
    to five digits, 0.0016667 for a 0.1 m tank's 1/600, puts the column next to the far wall 1.2e-3 dx
    too close (the rounding adds up over the 60 columns), and the whole column is dropped: the water
    starts 1.5 dx from that wall. The corners of a slanted wall leave a few such points at any dx
    (case 1 at 5 mm: one at 3.4e-4 dx)."""
    lo = poly.min(axis=0)
    hi = poly.max(axis=0)
    nx = int(np.ceil((hi[0] - lo[0]) / dx))
    ny = int(np.ceil((hi[1] - lo[1]) / dx))
    gx, gy = np.meshgrid(lo[0] + (np.arange(nx) + 0.5) * dx, lo[1] + (np.arange(ny) + 0.5) * dx)
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    eps = 1e-9 * dx
    top = lo[1] + fill_height + (surface(pts[:, 0]) if surface is not None else 0.0)
    others = pts[:, 1] < top - eps  # every rule but the walls': below the surface, left of x_max, off the solids
    if x_max is not None:
        others &= pts[:, 0] < x_max - eps
    if solids:
        others &= ~inside_rectangles(pts, solids, 0.5 * dx - eps)
    inside = signed_distance_inside(poly, pts) / dx
    kept = inside >= 0.5 - 1e-9
    return pts[others & kept], pts[others & ~kept & (inside >= 0.5 - NEAR_MISS_BAND)]


def fit_columns_to_surface(points: np.ndarray, dx: float,
                           surface: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Stretch each lattice column so that its water ends at the prescribed surface y = surface(x); returns
    the moved points (same order) and each point's volume factor s, its volume being s dx^2.

    A lattice column holds whole particles, so its water height n dx misses the surface by up to dx/2.
    Over the standing wave's a cos(k x) (0.1 m tank, a = 5 mm) that rounding laid the first mode at
    1.136 a at a = dx, 1.033 a at a = 2 dx and 1.018 a at a = 3 dx, and at 0.81 a at a = 1.5 dx (its
    wall columns at 0.67 a). Here the column's top run, its particles from the top down to the first
    gap (the whole column in a plain tank), is stretched about its lower edge b = y_low - dx/2 by
    s = (S - b) / (y_top + dx/2 - b), S = surface(x): y' = b + s (y - b). Each of its particles then
    stands for s dx^2 of water (mass rho0 s dx^2), so the column holds exactly the water below S, and
    the lattice's first mode is a to rounding. A column whose top is not within dx/2 of S (cut by a wall
    or a solid) is left as it is (s = 1)."""
    pts = np.array(points, dtype=np.float64, copy=True)
    scale = np.ones(len(pts))
    if not len(pts):
        return pts, scale
    column = np.round((pts[:, 0] - pts[:, 0].min()) / dx).astype(np.int64)
    order = np.lexsort((pts[:, 1], column))
    starts = np.flatnonzero(np.r_[True, np.diff(column[order]) != 0])
    ends = np.r_[starts[1:], len(order)]
    x_col = pts[order[starts], 0]
    target = np.asarray(surface(x_col), dtype=np.float64)
    eps = 1e-9 * dx
    for c, (i0, i1) in enumerate(zip(starts, ends)):
        members = order[i0:i1]
        y = pts[members, 1]
        gaps = np.flatnonzero(np.diff(y) > 1.5 * dx)
        run = members[gaps[-1] + 1:] if len(gaps) else members
        top = pts[run[-1], 1] + 0.5 * dx
        if abs(target[c] - top) > 0.5 * dx + eps:
            continue
        bottom = pts[run[0], 1] - 0.5 * dx
        s = (target[c] - bottom) / (top - bottom)
        pts[run, 1] = bottom + s * (pts[run, 1] - bottom)
        scale[run] = s
    return pts, scale


def fluid_lattice(poly: np.ndarray, dx: float, fill_height: float, x_max: float | None = None,
                  solids: list[tuple[float, float, float, float]] | None = None,
                  surface: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Lattice points (cell centres, spacing dx) inside the polygon, at least dx/2 from its walls,
    below ``fill_height`` above the polygon's lowest point, left of ``x_max`` (if given) and at
    least dx/2 from every solid rectangle (x0, y0, x1, y1) such as a baffle.

    ``surface``, if given, replaces the flat fill: a point at x is kept below ``fill_height +
    surface(x)`` (the free-surface elevation above the still level, e.g. a cos(k x)). Each lattice
    column then holds round((fill_height + surface(x_c)) / dx) particles: its top particle lies within
    dx (below) of the prescribed surface, and the column's water height n dx within dx/2 of it."""
    return lay_fluid_lattice(poly, dx, fill_height, x_max, solids, surface)[0]
