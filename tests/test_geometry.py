"""Tank sections, baffles, fill ratio and probe placement.

References: Liu, Zhou & Shao 2014 (J. Hohai Univ. 42:257), the particle counts of cases 1 and 2
(9330 / 11439 and 19416 / 21525 water / total particles) and the probe heights A, B, C = 75, 113.5,
205 mm (REFERENCE.md section 1, copied into tests/data/liu2014_cases.csv); the prismatic section
is reconstruction A of REFERENCE.md section 4.
"""
from __future__ import annotations

import csv

import numpy as np
import pytest

from conftest import DATA
from sphframe import registry
from sphframe.lattice import signed_distance_inside
from sphframe.registry import ConfigError
from sphframe.simulation import Simulation
from sphframe.state import WALL_DUMMY


def paper_cases() -> dict[str, dict[str, float]]:
    with open(DATA / "liu2014_cases.csv") as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    return {r["scene"]: {k: float(v) for k, v in r.items() if k != "scene"} for r in rows}


def polygon_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def clip_below(poly: np.ndarray, level: float) -> np.ndarray:
    """The part of a polygon below y = level (Sutherland-Hodgman against one half-plane)."""
    out = []
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        if a[1] <= level:
            out.append(a)
        if (a[1] - level) * (b[1] - level) < 0:
            out.append(a + (level - a[1]) / (b[1] - a[1]) * (b - a))
    return np.array(out)


def test_prismatic_section_is_the_chamfered_rectangle() -> None:
    g = registry.build("geometry", {"name": "prismatic_tank"})
    poly = g.polygon()
    assert len(poly) == 8 and polygon_area(poly) > 0  # counter-clockwise
    p = g.p
    expected = (p["width"] * p["height"] - p["lower_chamfer_height"] * p["lower_chamfer_width"]
                - p["upper_chamfer_height"] * p["upper_chamfer_width"])
    assert polygon_area(poly) == pytest.approx(expected, rel=1e-12)
    assert g.width == pytest.approx(0.779) and g.height == pytest.approx(0.389)


def test_zero_chamfers_give_the_rectangle() -> None:
    g = registry.build("geometry", {"name": "prismatic_tank", "lower_chamfer_height": 0.0, "lower_chamfer_width": 0.0,
                                    "upper_chamfer_height": 0.0, "upper_chamfer_width": 0.0})
    assert len(g.polygon()) == 4
    assert polygon_area(g.polygon()) == pytest.approx(0.779 * 0.389)


@pytest.mark.parametrize("scene", ["case1", "case2"])
def test_particle_counts_match_the_paper_within_2_percent(config, scene: str) -> None:
    """At the scene's default dx, with the paper's method (one repulsive + two dummy layers).

    Measured here (docs/sloshing.md; water / total): case1 9 409 / 11 498 against the
    paper's 9 330 / 11 439 (+0.8 % / +0.5 %), case2 19 332 / 21 421 against 19 416 / 21 525 (-0.4 % / -0.5 %).
    2 % and not closer: the paper's figure of the tank is missing, so the section is a reconstruction
    fitted to these counts (docs/sloshing.md: Tank), and the lattice rounds the chamfers' sloped walls."""
    ref = paper_cases()[scene]
    sim = Simulation.build(config(f"scene={scene}", "method=improved"))
    water = sim.state.n_fluid
    total = sim.state.n
    assert water == pytest.approx(ref["water_particles"], rel=0.02)
    assert total == pytest.approx(ref["total_particles"], rel=0.02)


@pytest.mark.parametrize("scene,fill", [("case1", 0.33), ("case2", 0.61)])
def test_fill_ratio_fills_the_section_up_to_h(config, scene: str, fill: float) -> None:
    """Water mass = rho0 x (area of the section below h = fill H), to the lattice's resolution."""
    sim = Simulation.build(config(f"scene={scene}", "run.dx=0.004"))
    poly = sim.plugins["geometry"].polygon()
    h = fill * sim.plugins["geometry"].height
    area = polygon_area(clip_below(poly, h))
    fluid = sim.state.fields["kind"] == 0
    mass = sim.state.fields["m"][fluid].sum()
    assert mass == pytest.approx(1000.0 * area, rel=0.02)
    assert sim.state.fields["y"][fluid].max() < h
    from plugins.geometries import polygon_span
    assert polygon_span(poly, 0.3895) == (0.0, pytest.approx(0.389))


def test_baffle_plate_has_fluid_on_both_sides(config) -> None:
    sim = Simulation.build(config("scene=case1_baffle", "method=improved", "run.dx=0.004"))
    (plate,) = sim.plates
    x0, y0, x1, y1 = plate.rect
    dx = sim.derived.dx
    assert (x1 - x0) / dx == pytest.approx(round((x1 - x0) / dx)) and x1 - x0 >= 2 * dx - 1e-12
    assert y0 == 0.0 and y1 == pytest.approx(0.096, abs=dx)       # 95 mm, snapped to the lattice
    assert 0.5 * (x0 + x1) == pytest.approx(0.779 / 2, abs=dx)    # at the tank centre
    f = sim.state.fields
    fluid = f["kind"] == 0
    fx, fy = f["x"][fluid], f["y"][fluid]
    low = fy < y1
    left, right = fx[low & (fx < x0)], fx[low & (fx > x1)]
    assert left.size and right.size
    assert x0 - left.max() == pytest.approx(0.5 * dx) and right.min() - x1 == pytest.approx(0.5 * dx)
    assert not np.any(low & (fx > x0) & (fx < x1))
    # the dummies inside the plate face the nearest side
    walls = (f["kind"] == WALL_DUMMY) & (f["x"] > x0) & (f["x"] < x1) & (f["y"] > y0 + 2 * dx) & (f["y"] < y1 - dx)
    nx = f["nx_ref"][walls]
    assert set(np.round(nx).astype(int)) == {-1, 1}
    assert np.all(np.sign(nx) == np.sign(f["x"][walls] - 0.5 * (x0 + x1)))


def test_several_baffles_bottom_and_top(config) -> None:
    sim = Simulation.build(config(
        "scene=case1", "run.dx=0.005",
        "scene.baffles=[{x: 0.3, height: 0.05}, {x: 0.5, height: 0.08, mount: top}]"))
    (b0, b1) = sim.plates
    assert b0.rect[1] == 0.0 and b0.exposed == ("left", "top", "right")
    assert b1.rect[3] == pytest.approx(0.389) and b1.exposed == ("left", "bottom", "right")
    assert b1.rect[3] - b1.rect[1] == pytest.approx(0.08, abs=0.005)


def test_probes_sit_1_5_h_inside_the_wall_at_their_height(config) -> None:
    """P1 (75 mm) is on the lower chamfer of section A, P2 and P3 on the vertical wall."""
    sim = Simulation.build(config("scene=case1"))
    ref = paper_cases()["case1"]
    h = sim.derived.h
    poly = sim.plugins["geometry"].polygon()
    px, py = sim.probes.x_tank, sim.probes.y_tank
    assert sim.probes.names == ["P1", "P2", "P3"]
    dist = signed_distance_inside(poly, np.stack([px, py], axis=1))
    assert dist == pytest.approx(1.5 * h, rel=1e-9)
    # P1: on the chamfer from (0, 0.088) to (0.251, 0): the foot of the normal is at 75 mm
    n = np.array([0.088, 0.251]) / np.hypot(0.088, 0.251)
    foot = np.array([px[0], py[0]]) - 1.5 * h * n
    assert foot[1] == pytest.approx(ref["probe_A_mm"] / 1000, abs=1e-12)
    assert foot[0] == pytest.approx(0.251 * (1 - foot[1] / 0.088), abs=1e-12)
    # P2, P3 on the vertical wall x = 0
    assert px[1:] == pytest.approx(1.5 * h)
    assert py[1] == pytest.approx(ref["probe_B_mm"] / 1000) and py[2] == pytest.approx(ref["probe_C_mm"] / 1000)


def test_probes_on_the_right_wall_mirror_the_left(config) -> None:
    left = Simulation.build(config("scene=case1"))
    right = Simulation.build(config("scene=case1", "scene.probes=[{label: P1, wall: right, height: 0.075},"
                                    "{label: P2, wall: right, height: 0.1135}]"))
    assert right.probes.x_tank == pytest.approx(0.779 - left.probes.x_tank[:2], abs=1e-12)
    assert right.probes.y_tank == pytest.approx(left.probes.y_tank[:2], abs=1e-12)


def test_bad_geometry_inputs_stop_before_compute(config) -> None:
    """Each message names the key, the value and what is allowed (0.3832 m = 0.389 m - 2 dx, dx = 2.88 mm)."""
    with pytest.raises(ConfigError, match=r"scene.baffles\[0\].height = 0.5 is as tall as the tank at x = 0.3895 "
                                         r"\(0.389 m wall to wall\); allowed: scene.baffles\[0\].height <= 0.3832 m"):
        Simulation.build(config("scene=case1", "scene.baffles=[{height: 0.5}]"))
    with pytest.raises(ConfigError, match=r"scene.probes\[0\] at \(0.3895, 0.05\) is inside centre_baffle, "
                                         r".*; allowed: points in the fluid region"):
        Simulation.build(config("scene=case1_baffle", "scene.probes=[{x: 0.3895, y: 0.05}]"))
    with pytest.raises(ConfigError, match=r"scene.probes\[0\].height = 0.5 is not on the left wall; "
                                         r"allowed: 0 < scene.probes\[0\].height < 0.389 \(the tank height\)"):
        Simulation.build(config("scene=case1", "scene.probes=[{wall: left, height: 0.5}]"))
    with pytest.raises(ConfigError, match=r"geometry.lower_chamfer_width = 0.4 leaves no flat lower wall; "
                                         r"allowed: 0 <= geometry.lower_chamfer_width < geometry.width / 2 = 0.3895"):
        Simulation.build(config("scene=case1", "geometry.lower_chamfer_width=0.4"))
    with pytest.raises(ConfigError, match=r"scene.baffles\[0\].mount = 'side' is not allowed "
                                         r"\(.*; allowed: one of 'bottom', 'top'\)"):
        Simulation.build(config("scene=case1", "scene.baffles=[{mount: side}]"))
    with pytest.raises(ConfigError, match=r"frame = 'ship' is not a frame; allowed: inertial, tank"):
        Simulation.build(config("scene=case1", "frame=ship"))


def test_lattice_lines_that_dx_rounding_would_drop_are_found() -> None:
    """The near misses of ``sphframe.lattice.lay_fluid_lattice``: in a 0.1 m square box filled to 0.05 m, dx = 0.0016667 (the
    box's 1/60 to five digits) ends the 60th column 1.2e-3 dx inside the dx/2 gap to the right wall, so
    ``fluid_lattice`` drops all 30 of its points; at dx = 0.1/60 in full it keeps them and finds none.
    The prismatic section's chamfers leave at most a few such points (case 1 at 5 mm: one within the
    band, 3.4e-4 dx), fewer than ``NEAR_MISS_LINE``, so the build lets them be."""
    from sphframe.lattice import NEAR_MISS_LINE, fluid_lattice, lay_fluid_lattice

    def near_miss_points(*args):
        return lay_fluid_lattice(*args)[1]

    box = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    assert len(fluid_lattice(box, 0.0016667, 0.05)) == 59 * 30
    missed = near_miss_points(box, 0.0016667, 0.05)
    assert len(missed) == 30 and np.allclose(missed[:, 0], 59.5 * 0.0016667)
    assert len(fluid_lattice(box, 0.1 / 60, 0.05)) == 60 * 30 and len(near_miss_points(box, 0.1 / 60, 0.05)) == 0
    prismatic = registry.build("geometry", {"name": "prismatic_tank"})
    for dx in (0.008, 0.005, 0.004):  # case 1's fill ratio
        assert len(near_miss_points(prismatic.polygon(), dx, 0.33 * prismatic.height)) < NEAR_MISS_LINE


def test_columns_are_stretched_to_the_surface_above_a_gap_and_not_where_something_else_cuts_them() -> None:
    """fit_columns_to_surface (the laid initial wave, docs/validation.md "The laid wave"), on a 0.1 m box
    laid at dx = 10 mm below the surface y = 0.0536 m: a column's top run is stretched about its lower
    edge so that its water ends at the surface, each particle standing for s dx^2. Over a solid plate
    (x 0.04-0.06 m, y 0.02-0.03 m) the run above the plate is stretched from its own lower edge and the
    particles below the plate stay put. A column whose top is held more than dx/2 below the surface by a
    second solid (x 0.08-0.1 m, from y = 0.035 m up) is left as laid (s = 1)."""
    from sphframe.lattice import fit_columns_to_surface, fluid_lattice

    dx, level = 0.01, 0.0536
    box = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    plate, lid = (0.04, 0.02, 0.06, 0.03), (0.08, 0.035, 0.1, 0.1)
    laid = fluid_lattice(box, dx, level, solids=[plate, lid])
    moved, s = fit_columns_to_surface(laid, dx, lambda x: np.full(len(x), level))
    assert np.array_equal(moved[:, 0], laid[:, 0])
    for x in np.unique(laid[:, 0]):
        col = np.flatnonzero(laid[:, 0] == x)
        if x > lid[0]:  # held under the second solid: top at 0.025 + dx/2, 2.36 dx below the surface
            assert np.all(s[col] == 1.0) and np.array_equal(moved[col], laid[col])
            continue
        above = col[laid[col, 1] > plate[3]] if plate[0] < x < plate[2] else col
        below = np.setdiff1d(col, above)
        assert np.array_equal(moved[below], laid[below]) and np.all(s[below] == 1.0)
        bottom = laid[above, 1].min() - 0.5 * dx  # the run's lower edge stays: the floor, or the plate's top side
        assert (s[above] * dx).sum() == pytest.approx(level - bottom, rel=1e-12)  # its water ends at the surface
        top = np.argmax(moved[above, 1])
        assert moved[above[top], 1] + 0.5 * s[above[top]] * dx == pytest.approx(level, abs=1e-12)
    assert len(np.unique(s[s != 1.0])) == 2  # the open columns share one s, the runs over the plate another
