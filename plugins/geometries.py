"""Tank geometries: convex polygons (counter-clockwise) in tank coordinates, bottom-left at the origin,
and add-ons (baffles) placed inside a tank."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sphframe.registry import ConfigError, Param, Plugin, register


@dataclass
class Plate:
    """A solid rectangle (x0, y0, x1, y1) inside the tank, e.g. a baffle; ``exposed`` faces touch the fluid."""

    rect: tuple[float, float, float, float]
    exposed: tuple[str, ...]
    label: str = ""


def polygon_span(poly: np.ndarray, x: float) -> tuple[float, float]:
    """(lowest, highest) y of a convex polygon on the vertical line at x."""
    ys = []
    k = len(poly)
    for e in range(k):
        (ax, ay), (bx, by) = poly[e], poly[(e + 1) % k]
        if min(ax, bx) - 1e-12 <= x <= max(ax, bx) + 1e-12:
            if abs(bx - ax) < 1e-12:
                ys += [ay, by]
            else:
                ys.append(ay + (x - ax) / (bx - ax) * (by - ay))
    if not ys:
        raise ValueError(f"x = {x} is outside the polygon")
    return min(ys), max(ys)


class Geometry(Plugin):
    """A tank section. ``polygon()`` gives its inner wall line; ``open_edges()`` the edges without a wall."""

    kind = "geometry"
    addon = False
    sliding_walls_move = False  # True: a sliding wall's particles travel with it (through a period in x)

    @property
    def period_x(self) -> float:
        """Period of a geometry that is periodic in x (m); 0: walls all round."""
        return 0.0

    def polygon(self) -> np.ndarray:
        raise NotImplementedError

    def open_edges(self) -> tuple[int, ...]:
        return ()

    def wall_velocity(self, xy: np.ndarray) -> np.ndarray:
        """Constant (u, v) of the wall particles at ``xy`` (n x 2) of a wall that slides along itself;
        zero for walls at rest (an excitation's rigid motion is not this: it moves the whole tank)."""
        return np.zeros_like(xy)

    @property
    def sliding_wall_speed(self) -> float:
        """Largest speed of a sliding wall (m/s): the energy the walls may give the fluid (sphframe/energy.py)."""
        return 0.0

    @property
    def width(self) -> float:
        poly = self.polygon()
        return float(poly[:, 0].max() - poly[:, 0].min())

    @property
    def height(self) -> float:
        poly = self.polygon()
        return float(poly[:, 1].max() - poly[:, 1].min())


@register
class RectangularTank(Geometry):
    """Rectangular tank of inner width x height; the top may be left open.

    With ``lid_speed`` = U != 0 the lid is a belt that moves along itself at U (the lid-driven cavity
    of Ghia, Ghia & Shin 1982, J. Comput. Phys. 48:387): its wall particles, every one above the inner
    top line y = height (the corner blocks included, as in Ghia et al.'s grid, where the lid's own
    nodes run into the corners), carry the velocity (U, 0) into the pair terms but stay where they are
    laid, so the lid keeps its place and the flow sees a wall sliding tangentially. The side walls and
    the floor are at rest.
    """

    name = "rectangular_tank"
    params = (
        Param("width", float, 1.0, "inner width of the tank (m)", low=0.0, low_open=True),
        Param("height", float, 0.5, "inner height of the tank (m)", low=0.0, low_open=True),
        Param("open_top", bool, False, "leave the lid out (no wall particles on the top edge)"),
        Param("lid_speed", float, 0.0, "speed U of the lid moving along itself in x (m/s), the lid-driven "
              "cavity; 0: the lid at rest", low=-1e3, high=1e3),
    )

    def setup(self) -> None:
        if self.p["lid_speed"] != 0 and self.p["open_top"]:
            raise ConfigError(f"geometry.lid_speed = {self.p['lid_speed']:g} with geometry.open_top = true: an open "
                              f"tank has no lid to move; allowed: geometry.lid_speed = 0 or geometry.open_top = false")

    def polygon(self) -> np.ndarray:
        w, h = self.p["width"], self.p["height"]
        return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])

    def open_edges(self) -> tuple[int, ...]:
        return (2,) if self.p["open_top"] else ()

    def wall_velocity(self, xy: np.ndarray) -> np.ndarray:
        """(U, 0) for the lid's particles (above y = height), (0, 0) for the others."""
        vel = np.zeros_like(xy)
        vel[xy[:, 1] > self.p["height"], 0] = self.p["lid_speed"]
        return vel

    @property
    def sliding_wall_speed(self) -> float:
        return abs(float(self.p["lid_speed"]))


@register
class PeriodicChannel(Geometry):
    """Plane channel between two walls at y = 0 and y = ``width``, periodic in x with period ``length``
    (the plane Poiseuille and Couette problems of Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214).

    The polygon is the rectangle length x width; its left and right edges (1 and 3) are open: no wall
    particles there, a fluid particle leaving through one enters through the other
    (:mod:`sphframe.neighbours`). ``length`` must be a whole number of dx and of the wall particle
    spacing, and hold at least 3 kernel supports.

    With ``top_wall_speed`` = U != 0 the top wall slides along x at U (plane Couette flow): its
    particles carry the velocity (U, 0) into the pair terms and move with it, wrapped into the period
    (stage ``wall_slide``, :func:`sphframe.neighbours.slide_walls`).
    """

    name = "periodic_channel"
    sliding_walls_move = True
    params = (
        Param("length", float, 1e-3, "channel length along x, the period (m)", low=0.0, low_open=True),
        Param("width", float, 1e-3, "distance L between the walls (m)", low=0.0, low_open=True),
        Param("top_wall_speed", float, 0.0, "speed U of the top wall sliding along x (m/s): plane Couette flow; "
              "0: both walls at rest", low=-1e3, high=1e3),
    )

    def wall_velocity(self, xy: np.ndarray) -> np.ndarray:
        """(U, 0) for the top wall's particles (those above mid-channel), (0, 0) for the bottom wall's."""
        vel = np.zeros_like(xy)
        vel[xy[:, 1] > 0.5 * self.p["width"], 0] = self.p["top_wall_speed"]
        return vel

    @property
    def sliding_wall_speed(self) -> float:
        return abs(float(self.p["top_wall_speed"]))

    @property
    def period_x(self) -> float:
        return float(self.p["length"])

    @property
    def height(self) -> float:
        return float(self.p["width"])

    @property
    def width(self) -> float:
        return float(self.p["length"])

    def polygon(self) -> np.ndarray:
        length, width = self.p["length"], self.p["width"]
        return np.array([[0.0, 0.0], [length, 0.0], [length, width], [0.0, width]])

    def open_edges(self) -> tuple[int, ...]:
        return (1, 3)

    def check_dx(self, dx: float) -> None:
        """The period must be a whole number of dx, so that the fluid lattice tiles it."""
        n = round(self.p["length"] / dx)
        if n < 1 or abs(n * dx - self.p["length"]) > 1e-9 * self.p["length"]:
            raise ConfigError(f"run.dx = {dx:g} does not divide geometry.length = {self.p['length']:g} (the period); "
                              f"allowed: run.dx = geometry.length / n for a whole n to 1e-9, e.g. "
                              f"{self.p['length'] / max(n, 1)!r} (n = {max(n, 1)})")


@register
class PrismaticTank(Geometry):
    """Prismatic (ship-hold) tank section: a width x height rectangle with symmetric lower and upper chamfers,
    each given as height x width (the Mikelis et al. 1984 1:40 hold model used by Liu, Zhou & Shao 2014).

    The paper's figure of the tank is missing; the presets in configs/geometry are reconstructions
    (REFERENCE.md section 4) that fit both of the paper's particle counts and sloshing periods.
    """

    name = "prismatic_tank"
    params = (
        Param("width", float, 0.779, "inner width W of the tank (m)", low=0.0, low_open=True),
        Param("height", float, 0.389, "inner height H of the tank (m)", low=0.0, low_open=True),
        Param("lower_chamfer_height", float, 0.088, "vertical leg of each lower chamfer (m)", low=0.0),
        Param("lower_chamfer_width", float, 0.251, "horizontal leg of each lower chamfer (m)", low=0.0),
        Param("upper_chamfer_height", float, 0.176, "vertical leg of each upper chamfer (m)", low=0.0),
        Param("upper_chamfer_width", float, 0.161, "horizontal leg of each upper chamfer (m)", low=0.0),
        Param("label", str, "", "which reconstruction this is (written to the output)"),
    )

    def setup(self) -> None:
        p = self.p
        for part in ("lower", "upper"):
            if 2 * p[f"{part}_chamfer_width"] >= p["width"]:
                raise ConfigError(
                    f"geometry.{part}_chamfer_width = {p[f'{part}_chamfer_width']} leaves no flat {part} wall; "
                    f"allowed: 0 <= geometry.{part}_chamfer_width < geometry.width / 2 = {p['width'] / 2}")
        if p["lower_chamfer_height"] + p["upper_chamfer_height"] > p["height"]:
            raise ConfigError(
                f"geometry.lower_chamfer_height + geometry.upper_chamfer_height = "
                f"{p['lower_chamfer_height'] + p['upper_chamfer_height']} exceeds geometry.height = {p['height']}; "
                f"allowed: their sum <= geometry.height")

    def polygon(self) -> np.ndarray:
        p = self.p
        w, h = p["width"], p["height"]
        lh, lw, uh, uw = (p["lower_chamfer_height"], p["lower_chamfer_width"],
                          p["upper_chamfer_height"], p["upper_chamfer_width"])
        pts = [(lw, 0.0), (w - lw, 0.0), (w, lh), (w, h - uh), (w - uw, h), (uw, h), (0.0, h - uh), (0.0, lh)]
        out = []
        for q in pts:  # a zero chamfer gives coincident vertices: keep one
            if not out or np.hypot(q[0] - out[-1][0], q[1] - out[-1][1]) > 1e-12:
                out.append(q)
        if np.hypot(out[0][0] - out[-1][0], out[0][1] - out[-1][1]) < 1e-12:
            out.pop()
        return np.array(out, dtype=np.float64)


@register
class Baffle(Geometry):
    """A thin vertical plate added to any tank (``scene.baffles``), mounted on the bottom or hanging from the lid.

    Its faces are snapped to the fluid lattice (multiples of dx from the tank's left wall) and it is at
    least two particle rows thick, so fluid particles sit dx/2 from every face, on both sides.
    """

    name = "baffle"
    addon = True
    params = (
        Param("x", float, -1.0, "centre line of the plate in tank coordinates (m); negative: the tank centre"),
        Param("height", float, 0.095, "how far the plate reaches from its mounting wall (m)", low=0.0, low_open=True),
        Param("thickness", float, 0.006, "plate thickness (m); at least two particle rows are used",
              low=0.0, low_open=True),
        Param("mount", str, "bottom", "wall the plate stands on", choices=("bottom", "top")),
        Param("label", str, "", "name of the baffle in the output"),
    )

    def plate(self, poly: np.ndarray, dx: float, key: str) -> Plate:
        """The plate's rectangle for this tank and dx (snapped), checked to lie inside the tank."""
        p = self.p
        xmin, xmax = float(poly[:, 0].min()), float(poly[:, 0].max())
        xc = p["x"] if p["x"] >= 0 else 0.5 * (xmin + xmax)
        n = max(2, int(round(p["thickness"] / dx)))
        x0 = xmin + round((xc - 0.5 * n * dx - xmin) / dx) * dx
        x1 = x0 + n * dx
        if x0 < xmin + 2 * dx or x1 > xmax - 2 * dx:
            raise ConfigError(f"{key}.x = {p['x']} puts the baffle at the wall or outside the tank; "
                              f"allowed: {xmin + 2 * dx + 0.5 * n * dx:.4g} <= {key}.x <= {xmax - 2 * dx - 0.5 * n * dx:.4g}")
        spans = [polygon_span(poly, x) for x in (x0, 0.5 * (x0 + x1), x1)]
        low, high = max(s[0] for s in spans), min(s[1] for s in spans)
        room = high - low
        if p["height"] > room - 2 * dx:
            raise ConfigError(f"{key}.height = {p['height']} is as tall as the tank at x = {xc:.4g} "
                              f"({room:.4g} m wall to wall); allowed: {key}.height <= {room - 2 * dx:.4g} m")
        ny = max(1, int(round(p["height"] / dx)))
        if p["mount"] == "bottom":
            return Plate((x0, low, x1, low + ny * dx), ("left", "top", "right"), p["label"])
        return Plate((x0, high - ny * dx, x1, high), ("left", "bottom", "right"), p["label"])
