"""Hard cases stay numerically stable (issue 6), with the improved and the traditional method alike.

Throughout each run, at every output frame:
- every fluid field is finite;
- every fluid particle is inside the tank's wall line (in tank coordinates);
- the density stays within BAND of rho0 (the guard's default band, DualSPHysics' 700-1300 kg/m^3);
- the total fluid mass is exact (fixed particle masses, no particle lost);
- the fluid's kinetic energy in the tank frame never exceeds its initial value plus the work done by
  gravity and the excitation by more than ENERGY_SLACK of M g d (the budget of sphframe/energy.py;
  the slack is the elastic energy a weakly compressible fluid may give back, measured below 0.1 %).

The short versions run in the default suite at coarse dx over one or two excitation periods; the long
ones (`python -m pytest -m slow tests/test_stability.py`) run the paper's resolution or ten periods.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from conftest import SMOOTH_WALL
from sphframe.lattice import outward_normals

BAND = 0.3
ENERGY_SLACK = 0.01


def tank_coordinates(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Fluid positions per frame in tank coordinates: r_tank = O + R(-theta) (r - O - d)."""
    fluid = ds.kind.values == 0
    x, y = ds.x.values[:, fluid].astype(float), ds.y.values[:, fluid].astype(float)
    if ds.attrs.get("frame") == "tank":
        return x, y
    th = ds.tank_angle.values[:, None]
    ox, oy = ds.attrs["axis_x"], ds.attrs["axis_y"]
    rx = x - ox - ds.tank_shift_x.values[:, None]
    ry = y - oy - ds.tank_shift_y.values[:, None]
    c, s = np.cos(th), np.sin(th)
    return ox + c * rx + s * ry, oy - s * rx + c * ry


def assert_stable(ds: xr.Dataset, sim) -> None:
    """Every check of the module docstring, on every frame of a finished run."""
    assert_contained(ds, sim.derived.rho0)
    f = sim.state.fields
    fluid = ds.kind.values == 0
    assert (f["kind"] == 0).sum() == fluid.sum()
    assert f["m"][f["kind"] == 0].sum() == pytest.approx(fluid.sum() * sim.derived.mass, rel=1e-12)
    scale = f["m"][f["kind"] == 0].sum() * sim.derived.gravity * sim.derived.fluid_depth
    excess = (ds.energy_kinetic.values - ds.energy_kinetic.values[0] - ds.energy_work.values) / scale
    assert excess.max() < ENERGY_SLACK, f"energy grew by {excess.max():.3g} M g d above initial + work"


def assert_contained(ds: xr.Dataset, rho0: float) -> None:
    """The checks a run's file alone allows, on every frame: complete, finite, every fluid particle
    inside the wall line and outside the baffles (tank coordinates), density within BAND of rho0."""
    assert ds.attrs["status"] == "complete", ds.attrs["status"]
    fluid = ds.kind.values == 0
    for name in ("x", "y", "u", "v", "p", "rho"):
        assert np.isfinite(ds[name].values[:, fluid]).all(), name
    xt, yt = tank_coordinates(ds)
    poly = np.stack([ds.wall_x.values, ds.wall_y.values], axis=1)
    normals = outward_normals(poly)
    tol = 1e-6  # float32 output
    for k in range(len(poly)):
        outside = (xt - poly[k, 0]) * normals[k, 0] + (yt - poly[k, 1]) * normals[k, 1]
        assert outside.max() < tol, f"a fluid particle crossed wall edge {k}: {outside.max():.3g} m outside"
    for k in range(ds.sizes.get("baffle", 0)):
        bx, by = ds.baffle_x.values[k], ds.baffle_y.values[k]
        inside = (xt > bx.min()) & (xt < bx.max()) & (yt > by.min()) & (yt < by.max())
        assert not inside.any(), f"a fluid particle entered baffle {k}"
    assert np.abs(ds.rho.values[:, fluid] / rho0 - 1.0).max() <= BAND


def run_case(tmp_path, overrides: list[str]):
    from conftest import run_scene

    sim, ds = run_scene(tmp_path, *overrides, "scene.probes=[]", "scene.gauges=[]")
    return ds, sim


# (id, overrides): coarse and short; each still meets the hard part of its case
SHORT = {
    # 10 mm, not the long run's 8 mm: half the cost (64 s against 115 s improved, session 7) for the same
    # resonant build-up (run-up 0.134 m against 0.146 m, kinetic energy peak 0.022 M g d at both)
    "case2_resonance": ["scene=case2", "run.dx=0.01", "run.t_end=2.3", "scene.output_dt=0.05"],
    "case1_theta0.3": ["scene=case1", "run.dx=0.008", "excitation.theta0=0.3", "run.t_end=2.0",
                       "scene.output_dt=0.05"],
    "case1_baffle": ["scene=case1_baffle", "run.dx=0.006", "run.t_end=1.6", "scene.output_dt=0.05"],
    "dam_break_far_wall": ["scene=dam_break", "run.dx=0.05", "run.t_end=1.6", "scene.output_dt=0.04"],
    "low_fill_0.1": ["scene=case1", "run.dx=0.006", "scene.fill_ratio=0.1", "run.t_end=2.0",
                     "scene.output_dt=0.05"],
}
METHODS = ["improved", "traditional"]


def expect_failure(request, reason: str) -> None:
    """Mark a recorded finding as an expected failure while the case still runs and asserts in full, so
    the day it passes shows as XPASS (not strict: these runs are chaotic, a round-off change moves the
    failure in time)."""
    request.applymarker(pytest.mark.xfail(reason=reason, strict=False))


TRADITIONAL_FAILS = {
    # finding, not a bug to hide: dynamic boundary particles have no hard barrier, and the 2-row plate
    # of the baffle at dx = 6 mm lets a fluid particle in (measured: inside the plate at t = 0.35 s,
    # 0.26 m/s). The improved method's repulsive layer on the plate faces keeps it out.
    "case1_baffle": "traditional SPH (dynamic boundary) lets a particle into the 2-row baffle plate at t = 0.35 s",
}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """(case, method) -> (dataset, simulation) of the short run, run once for the module."""
    runs: dict[tuple[str, str], tuple] = {}

    def get(case: str, method: str):
        if (case, method) not in runs:
            runs[case, method] = run_case(tmp_path_factory.mktemp(f"{case}_{method}"),
                                          SHORT[case] + [f"method={method}"])
        return runs[case, method]

    return get


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("case", list(SHORT))
def test_hard_case_stays_stable(request, short_run, case: str, method: str) -> None:
    if method == "traditional" and case in TRADITIONAL_FAILS:
        expect_failure(request, TRADITIONAL_FAILS[case])
    ds, sim = short_run(case, method)
    assert_stable(ds, sim)


def test_dam_break_reaches_the_far_wall_and_runs_up(short_run) -> None:
    """The short dam break is the hard case it claims to be: the front hits the far wall (x = 4a) and
    the water runs up it above the height a (the jet rises to about the initial column height 2a)."""
    ds, sim = short_run("dam_break_far_wall", "improved")
    fluid = ds.kind.values == 0
    x, y = ds.x.values[:, fluid], ds.y.values[:, fluid]
    assert x.max() > 3.9
    near_wall = x > 3.5
    assert np.where(near_wall, y, 0.0).max() > 1.0


def test_case2_short_run_is_at_resonance(short_run) -> None:
    """The short case 2 is the hard case it claims to be: in two periods of roll at the first-mode
    period (1.112 s) the water climbs the side walls more than 0.1 m above the still level (measured
    0.134 m at dx = 10 mm, 0.146 m at 8 mm; case 1, off resonance, reaches 0.03 m at its left-wall
    gauge in its first second, measured on test_sloshing's frames run)."""
    ds, sim = short_run("case2_resonance", "improved")
    _, yt = tank_coordinates(ds)
    still_level = float(ds.wall_y.values.min()) + sim.derived.fluid_depth
    assert np.nanmax(yt) - still_level > 0.1


LONG = {
    "case2_resonance_10_periods": ["scene=case2", "run.dx=0.008", "run.t_end=11.12", "scene.output_dt=0.1"],
    "case1_theta0.3": ["scene=case1", "run.dx=0.005", "excitation.theta0=0.3", "run.t_end=4.6",
                       "scene.output_dt=0.05"],
    "case1_baffle": ["scene=case1_baffle", "run.dx=0.004", "scene.output_dt=0.05"],
    "dam_break_overturning": ["scene=dam_break", "run.dx=0.02", "run.t_end=2.5", "scene.output_dt=0.05"],
    "low_fill_0.1": ["scene=case1", "scene.fill_ratio=0.1", "scene.output_dt=0.05"],
}


LONG_FAILS = {
    # Improved SPH passed all five in sessions 5-13. Before the approach contact term of the cdsbt wall
    # (boundary.approach_gain, session 5) it failed two: case1_theta0.3 (a particle through the floor at
    # 1.2-1.3 m/s, t = 1.1 s) and dam_break_overturning (a spray particle thrown into the roof corner at
    # 10 m/s expanded to 0.70 rho0 at t = 0.96 s).
    # Session 20, after the rounding-level changes of sessions 16-17: case1_theta0.3 fails again, among the
    # wall pairs of the KGC-corrected continuity equation (131 pairs closer than 0.05 dx at 2.5 s, as in
    # session 13): a slow fluid particle (0.3-0.4 m/s) crosses the wall line in 3 of 4 runs (dx = 5 mm:
    # at t = 2.62 s into the corner of the right chamfer and side wall at cfl 0.2, the floor at 4.10 s at
    # cfl 0.19, complete at 0.21; dx = 4.5 mm: the floor at 3.26 s). With the plain continuity equation
    # (improved_plain_continuity below) the same case is stable (docs/stability.md), and so is it with
    # particle shifting and the corrected equation (session 21, test_shifting_preset_holds_the_spread_...).
    ("case1_theta0.3", "improved"): "the corrected continuity equation pairs particles at the walls and one "
                                    "crosses the wall line (session 20: t = 2.62 s, dx = 5 mm)",
    # findings for traditional SPH (dynamic boundary), measured in session 4 and again in session 10. In
    # session 4 case1_theta0.3 failed too (a spray particle thrown off at 4 m/s expanded to 0.70 rho0 at
    # t = 3.01 s); in session 10 it ran stable (lowest fluid density in the frames 0.88 rho0), so it is
    # asserted now.
    ("case1_baffle", "traditional"): "a fluid particle enters the 2-row baffle plate at t = 0.27 s (dx = 4 mm)",
    # Session 25, density diffusion (correction 'diffusion', tait form, delta 0.1), one run each: the baffle
    # plate lets traditional SPH's particle in with the term as without it (t = 0.376 s, dx = 4 mm).
    # The improved method with the term lagged but without its rate limit lost case 1 at 0.3 rad (4.52 s)
    # and the very low fill (3.17 s), which the preset alone holds, the same way: the corrected continuity
    # equation pairs particles at the floor (1 123 and 263 pairs closer than 0.05 dx; the preset alone
    # pairs as much in the low fill, 715 at most), 67-114 fluid particles gather within 2h of one (21 on
    # the lattice), the term's own rate there reaches lam_i dt = 1.02-1.14, past the lagged leapfrog's
    # limit, and one particle expands to 0.68 rho0. With the rate limit (lam_i dt <= 0.5,
    # plugins/diffusion.py) both ran through (case 1: 4.6 s, density 0.988-1.035 rho0 at the end; low
    # fill: 0.97-1.03 rho0, 858 pairs at most). Diffusing with the cdsbt dummies as well had not helped.
    ("case1_baffle", "traditional_diffusion"): "a fluid particle enters the 2-row baffle plate at t = 0.38 s "
                                               "(dx = 4 mm), as without diffusion",
    # Session 26, the symplectic integrator (two force evaluations per step), one run each on one thread:
    # the improved method lost two of five, where with Verlet it loses one (case 1 at 0.3 rad) and holds
    # the low fill. Case 1 at 0.3 rad: a particle thrown off the floor at 6.3 m/s expanded to 0.66 rho0
    # at t = 3.17 s (211 pairs closer than 0.05 dx at most, fewer than Verlet's); low fill: a particle at
    # the floor compressed to 1.31 rho0 at t = 3.20 s (329 pairs; Verlet's run holds 715). The scheme's
    # sound-wave coupling is the explicit midpoint rule, which amplifies what the viscosity does not damp
    # (plugins/integrators.py, Symplectic).
    ("case1_theta0.3", "improved_symplectic"): "a spray particle expands to 0.66 rho0 (session 26: t = 3.17 s, "
                                               "dx = 5 mm)",
    ("low_fill_0.1", "improved_symplectic"): "a particle at the floor compresses to 1.31 rho0 (session 26: "
                                             "t = 3.20 s)",
    # and traditional SPH with it held the four it holds with Verlet and let a particle into the plate
    ("case1_baffle", "traditional_symplectic"): "a fluid particle enters the 2-row baffle plate at t = 0.47 s "
                                                "(dx = 4 mm), as with Verlet",
    # Session 22, particle shifting without the spray floor: case2, case1_baffle and low_fill stable; the dam
    # break failed in 2 of 3 runs (cfl 0.19 / 0.2) as the improved wall did before the approach contact
    # term: a spray particle with 2-3 fluid neighbours hits the roof at 9 m/s, bounces off at 7 m/s and
    # expands to 0.70 rho0 (t = 0.966 s at cfl 0.2). Session 23: with A = 1 the same mode stopped 4 of 15
    # runs of the spread below (three drops of two particles 0.1 dx apart, one spray particle off the roof,
    # all at 0.70-0.73 rho0); the spray density floor (correction 'spray', now in method=improved_shifting)
    # held every run it was tried on, and the preset is asserted on all five long cases and the spread.
}


# the long runs also take the improved method with the plain continuity equation, the setting that keeps
# its particles from pairing up at the walls (test_plain_continuity_keeps_the_improved_method_from_pairing_at_the_walls);
# measured in session 13, one run each: stable in all five cases; again in session 20, and case1_theta0.3
# also at cfl 0.19 and 0.21 and at dx = 4.5 mm, where the corrected equation failed in 3 of 4 runs
LONG_METHODS = {method: [f"method={method}"] for method in METHODS}
LONG_METHODS["improved_plain_continuity"] = ["method=improved", "correction.kgc.continuity=false"]
LONG_METHODS["improved_shifting"] = ["method=improved_shifting"]
# density diffusion (correction 'diffusion', delta-SPH, not in the paper) added to either method, since session 25
LONG_METHODS["traditional_diffusion"] = ["method=traditional", "correction=[diffusion]"]
LONG_METHODS["improved_diffusion"] = ["method=improved", "correction=[kgc,mls,diffusion]"]
# the symplectic integrator (two force evaluations per step, plugins/integrators.py) with either method, since session 26
LONG_METHODS["traditional_symplectic"] = ["method=traditional", "integrator=symplectic"]
LONG_METHODS["improved_symplectic"] = ["method=improved", "integrator=symplectic"]
# the paper's radial repulsive force on a wall line without corrugation (repulsive particles dx/2 apart,
# cut-off dx/2; docs/validation.md, the walls' drag on the wave) with twice the approach gain, since
# session 46. Measured (one run each, one thread): all five stable in session 45; with beta = 20 the dam
# break stops (a spray particle off the roof at 0.69 rho0, t = 0.966 s). Case 1 at 0.3 rad held at the
# suite's cfl 0.2 twice but stopped in 4 of the 7 other settings of the spread below, and the dam break
# at a/60 stopped as at a/50 with beta = 20 (session 46, docs/stability.md), so the smooth line stays an
# option for gentle flows along the walls, not a preset.
LONG_METHODS["improved_smooth_wall"] = ["method=improved", *SMOOTH_WALL, "boundary.approach_gain=40"]
# the shifting preset on the smooth line (its own approach gain, 20): the preset's sturdiness with the smooth
# line's wave (session 46: all five long cases and the fourteen runs of the spread stable, at most 14 pairs)
LONG_METHODS["improved_shifting_smooth_wall"] = ["method=improved_shifting", *SMOOTH_WALL]
# the same runs as test_shifting_preset_holds_the_spread_...[case1_theta0.3-cfl0.2-*], which asserts more of them
LONG_RUNS = [(case, method) for case in LONG for method in LONG_METHODS
             if (case, method) not in {("case1_theta0.3", "improved_shifting"),
                                       ("case1_theta0.3", "improved_shifting_smooth_wall")}]


@pytest.mark.slow
@pytest.mark.parametrize("case, method", LONG_RUNS)
def test_hard_case_stays_stable_long(request, tmp_path, case: str, method: str) -> None:
    if (case, method) in LONG_FAILS:
        expect_failure(request, LONG_FAILS[(case, method)])
    ds, sim = run_case(tmp_path, LONG[case] + LONG_METHODS[method])
    assert_stable(ds, sim)


# the spread around the preset's time step (cfl 0.2) and resolution: session 20's four settings of case 1
# at 0.3 rad (cfl 5 % either side, dx = 4.5 mm), where method=improved failed 3 times, and since session 23
# cfl 10 % either side and a coarser and a finer dx, of case 1 and of the dam break (cfl 0.2 at the
# suite's dx is the long run of each); without the spray floor shifting lost 4 of these 15 runs at A = 1
TIME_STEPS = {"cfl0.18": ["integrator.cfl=0.18"], "cfl0.19": ["integrator.cfl=0.19"], "cfl0.2": [],
              "cfl0.21": ["integrator.cfl=0.21"], "cfl0.22": ["integrator.cfl=0.22"]}
RESOLUTIONS = {"case1_theta0.3": {"dx4mm": 0.004, "dx4.5mm": 0.0045, "dx5.5mm": 0.0055},
               "dam_break_overturning": {"dx_a40": 0.025, "dx_a60": 0.0166667}}
SHIFTING_SPREAD = ([("case1_theta0.3", s) for s in TIME_STEPS]
                   + [("dam_break_overturning", s) for s in TIME_STEPS if s != "cfl0.2"]
                   + [(case, s) for case, settings in RESOLUTIONS.items() for s in settings])


def spread_overrides(case: str, setting: str) -> list[str]:
    """The long case's overrides with the time step or the resolution of ``setting``."""
    if setting in TIME_STEPS:
        return LONG[case] + TIME_STEPS[setting]
    return [o for o in LONG[case] if not o.startswith("run.dx=")] + [f"run.dx={RESOLUTIONS[case][setting]}"]


SHIFTING_WALLS = {"default_wall": [], "smooth_wall": list(SMOOTH_WALL)}


@pytest.mark.slow
@pytest.mark.parametrize("wall", list(SHIFTING_WALLS))
@pytest.mark.parametrize("case, setting", SHIFTING_SPREAD)
def test_shifting_preset_holds_the_spread_of_time_steps_and_resolutions(tmp_path, case: str, setting: str,
                                                                        wall: str) -> None:
    """method=improved_shifting (the preset plus particle shifting, Lind et al. 2012, Skillen et al. 2013,
    and the spray density floor) keeps the KGC-corrected continuity equation's particles from pairing at
    the walls and its drops inside the density band: case 1 rolled to 0.3 rad (4.6 s) and the dam break
    at a/50 (2.5 s) stable by every criterion of the suite at every setting of SHIFTING_SPREAD.
    Measured in session 23, one run each, one thread: all 14 stable, density 0.82-1.22 rho0, pairs
    closer than 0.05 dx at most 11 in any frame, against 119-1 384 for case 1 without shifting and 5-17
    with the plain equation (docs/stability.md). On the smooth wall line (``wall`` smooth_wall:
    repulsive particles dx/2 apart, cut-off dx/2), where the improved preset with twice the approach
    gain stopped 5 of these 14 runs on spray particles, measured in session 46 the same way: all 14
    stable, density 0.84-1.25 rho0, at most 14 pairs. Asserted: stable, and fewer than 30 pairs in
    every frame, the bound the plain equation's pairing test uses."""
    from sphframe.pairing import pairing_series

    ds, sim = run_case(tmp_path, spread_overrides(case, setting) + ["method=improved_shifting"] + SHIFTING_WALLS[wall])
    assert_stable(ds, sim)
    assert pairing_series(ds, 0.05).values.max() < 30


PAIRING_CASE = ["scene=case1", "run.dx=0.005", "excitation.theta0=0.3", "run.t_end=2.5", "scene.output_dt=0.1"]


@pytest.mark.slow
def test_plain_continuity_keeps_the_improved_method_from_pairing_at_the_walls(tmp_path) -> None:
    """Particle pairing (sphframe/pairing.py; Swegle, Hicks & Attaway 1995: kernels are flat at r = 0, so
    nothing parts two particles that came close) in the long case 1 rolled to 0.3 rad, dx = 5 mm, to
    t = 2.5 s. With the KGC-corrected continuity equation (the improved preset) the fluid particles
    pair up in the first row next to the walls; with the plain one (correction.kgc.continuity=false)
    they do not. Measured in session 13 (pairs closer than 0.05 dx at 1.0 / 1.5 / 2.0 / 2.5 s):
    corrected 0 / 14 / 51 / 136, members' median distance to the nearest wall particle 0.70 dx, 93 %
    within 1.5 dx; plain 0 / 5 / 4 / 9, median 9.6 dx, none within 1.5 dx (traditional SPH: 22, 8.1 dx).
    Asserted, with margins for a chaotic count: corrected above 50 at the end, its members mostly at a
    wall (median below 1.5 dx); plain below 30 in every frame, and stable by the suite's criteria."""
    from sphframe.pairing import pair_wall_distance, pairing_series

    corrected, _ = run_case(tmp_path / "corrected", PAIRING_CASE + LONG_METHODS["improved"])
    plain, sim = run_case(tmp_path / "plain", PAIRING_CASE + LONG_METHODS["improved_plain_continuity"])
    assert_stable(plain, sim)
    assert pairing_series(corrected, 0.05).values[-1] > 50
    assert np.median(pair_wall_distance(corrected, -1, 0.05)) < 1.5
    assert pairing_series(plain, 0.05).values.max() < 30


def test_energy_budget_of_water_at_rest_is_closed(tmp_path) -> None:
    """At rest nothing does work and nothing moves: K stays 0 to round-off and W stays 0."""
    ds, sim = run_case(tmp_path, ["scene=still_tank", "run.t_end=0.3", "method=improved"])
    scale = sim.derived.mass * (ds.kind.values == 0).sum() * 9.81 * 0.2
    assert np.abs(ds.energy_kinetic.values).max() / scale < 1e-5
    assert np.abs(ds.energy_work.values).max() / scale < 1e-4
    assert math.isfinite(float(ds.energy_work.values[-1]))
