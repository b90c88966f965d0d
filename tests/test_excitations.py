"""Excitations (roll, sway, heave, table) and the tank-frame fictitious forces.

References: the roll of Liu, Zhou & Shao 2014, theta(t) = theta0 sin(omega t) (REFERENCE.md section 1);
the rigid-body kinematics and the tank-frame accelerations of REFERENCE.md section 5 (gravity,
centrifugal, Euler and Coriolis terms), checked here against their closed forms.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sphframe import registry
from sphframe.physics import add_tank_frame_forces
from sphframe.registry import ConfigError
from sphframe.simulation import Simulation


def build(**cfg):
    return registry.build("excitation", cfg)


def test_roll_is_theta0_sin_omega_t_with_analytic_rates() -> None:
    roll = build(name="roll", theta0=0.1, period=1.517)
    w = 2 * math.pi / 1.517
    for t in (0.0, 0.3, 1.1, 2.7):
        th, om, *_ = roll.motion(t)
        al, ax, ay = roll.acceleration(t)
        assert th == pytest.approx(0.1 * math.sin(w * t), abs=1e-15)
        assert om == pytest.approx(0.1 * w * math.cos(w * t), abs=1e-15)
        assert al == pytest.approx(-0.1 * w * w * math.sin(w * t), rel=1e-12)  # closed form, not a difference
        assert ax == 0.0 and ay == 0.0


def test_omega_overrides_the_period() -> None:
    roll = build(name="roll", omega=5.0)
    assert roll.p["period"] == pytest.approx(2 * math.pi / 5.0)
    assert roll.motion(0.2)[0] == pytest.approx(0.1 * math.sin(1.0))


def test_ramp_starts_the_roll_from_rest_smoothly() -> None:
    roll = build(name="roll", ramp_time=2.0)
    assert roll.motion(0.0)[:2] == (0.0, 0.0)
    full = build(name="roll")
    assert roll.motion(2.5) == pytest.approx(full.motion(2.5))


@pytest.mark.parametrize("name,axis", [("sway", 2), ("heave", 3)])
def test_translations_move_along_their_axis(name: str, axis: int) -> None:
    exc = build(name=name, amplitude=0.02, period=1.0)
    m = exc.motion(0.1)
    d = 0.02 * math.sin(2 * math.pi * 0.1)
    assert m[axis] == pytest.approx(d) and m[5 - axis + 2] == 0.0 and m[0] == 0.0
    acc = exc.acceleration(0.1)
    assert acc[axis - 1] == pytest.approx(-(2 * math.pi) ** 2 * d, rel=1e-12)  # closed form, not a difference


@pytest.mark.parametrize("name,widened", [("sway", 0), ("heave", 1)])
def test_a_translation_widens_the_domain_along_its_axis_only(config, name: str, widened: int) -> None:
    """The neighbour grid's box (configure.swept_box) holds every pose of the tank: a translation of
    amplitude A widens it by A on both sides along its own axis and not at all across it (until
    session 51 it widened both axes by A: a sway of 0.3 m grew the grid 0.6 m in height too)."""
    still = Simulation.build(config("scene=case1", f"excitation={name}", "excitation.amplitude=0", "run.dx=0.02",
                                    "run.output=false")).domain
    moved = Simulation.build(config("scene=case1", f"excitation={name}", "excitation.amplitude=0.3",
                                    "run.dx=0.02", "run.output=false")).domain
    lo, hi = np.array(moved[:2]) - np.array(still[:2]), np.array(moved[2:]) - np.array(still[2:])
    assert lo[widened] == pytest.approx(-0.3, abs=1e-9) and hi[widened] == pytest.approx(0.3, abs=1e-9)
    assert lo[1 - widened] == pytest.approx(0.0, abs=1e-9) and hi[1 - widened] == pytest.approx(0.0, abs=1e-9)


def test_table_interpolates_a_measured_angle(tmp_path) -> None:
    t = np.linspace(0, 3, 3001)
    theta = 0.1 * np.sin(2 * math.pi * t / 1.517)
    path = tmp_path / "roll.csv"
    np.savetxt(path, np.stack([t, np.degrees(theta)], axis=1), delimiter=",", header="t_s,theta_deg", comments="")
    table = build(name="table", file=str(path), quantity="angle", scale=math.pi / 180)
    roll = build(name="roll", theta0=0.1, period=1.517)
    for tq in (0.2345, 1.0, 2.5):
        assert table.motion(tq)[0] == pytest.approx(roll.motion(tq)[0], abs=1e-6)
        assert table.motion(tq)[1] == pytest.approx(roll.motion(tq)[1], abs=1e-4)
        assert table.acceleration(tq)[0] == pytest.approx(roll.acceleration(tq)[0], abs=2e-3)
    assert table.max_angle() == pytest.approx(0.1, rel=1e-4)


def test_table_rejects_a_missing_or_unsorted_file(tmp_path) -> None:
    with pytest.raises(ConfigError, match=r"excitation.file = 'nope.csv' is not a readable file; "
                                         r"allowed: a CSV with columns time \(s\) and value"):
        build(name="table", file="nope.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,0\n1,0.1\n0.5,0.2\n")
    with pytest.raises(ConfigError) as err:
        build(name="table", file=str(bad), quantity="x")
    assert str(err.value) == (f"excitation.file = {str(bad)!r}: the time column (excitation.time_column = 0) "
                              f"does not strictly increase; allowed: a CSV whose time column strictly increases "
                              f"over at least two rows")
    one = tmp_path / "one.csv"
    one.write_text("t,x\n0,0\n")
    with pytest.raises(ConfigError, match=r"the time column \(excitation.time_column = 0\) has fewer than two rows; "
                                         r"allowed: a CSV whose time column strictly increases over at least two rows"):
        build(name="table", file=str(one), quantity="x")


def test_wall_motion_is_a_rigid_rotation_about_the_axis(config) -> None:
    sim = Simulation.build(config("scene=case1", "run.dx=0.006"))
    f = sim.state.fields
    exc = sim.plugins["excitation"]
    sim.state.t = 0.3
    sim.graph.get("wall_motion").run()
    th, om, *_ = exc.motion(0.3)
    ox, oy = exc.axis()
    assert (ox, oy) == (pytest.approx(0.779 / 2), 0.194)
    walls = f["kind"] != 0
    rx, ry = f["x_ref"][walls] - ox, f["y_ref"][walls] - oy
    c, s = math.cos(th), math.sin(th)
    assert f["x"][walls] == pytest.approx(ox + c * rx - s * ry, abs=1e-12)
    assert f["y"][walls] == pytest.approx(oy + s * rx + c * ry, abs=1e-12)
    assert f["u"][walls] == pytest.approx(-om * (s * rx + c * ry), abs=1e-12)
    assert f["v"][walls] == pytest.approx(om * (c * rx - s * ry), abs=1e-12)


def test_tank_frame_forces_match_the_closed_form() -> None:
    """REFERENCE.md section 5: a_x = -g sin th + w^2 x + al z + 2 w v_z, a_z = -g cos th + w^2 z - al x - 2 w u."""
    rng = np.random.default_rng(1)
    n = 50
    x, y, u, v = (rng.normal(size=n) for _ in range(4))
    kind = np.zeros(n, dtype=np.int64)
    kind[-5:] = 1
    ax, ay = np.zeros(n), np.zeros(n)
    ox, oy, th, om, al, g = 0.4, 0.2, 0.07, 0.3, -1.2, 9.81
    add_tank_frame_forces(ax, ay, x, y, u, v, kind, ox, oy, math.cos(th), math.sin(th), 0.0, -g, 0.0, 0.0, om, al)
    X, Z = x - ox, y - oy
    ex = -g * math.sin(th) + om**2 * X + al * Z + 2 * om * v
    ez = -g * math.cos(th) + om**2 * Z - al * X - 2 * om * u
    assert ax[:-5] == pytest.approx(ex[:-5], abs=1e-12) and ay[:-5] == pytest.approx(ez[:-5], abs=1e-12)
    assert np.all(ax[-5:] == 0) and np.all(ay[-5:] == 0)


def test_tank_frame_translation_is_the_inertia_of_the_tank() -> None:
    """Sway only: the fluid feels -d'' (and gravity), nothing else."""
    x = np.array([0.1]); y = np.array([0.2]); z = np.zeros(1); kind = np.zeros(1, dtype=np.int64)
    ax, ay = np.zeros(1), np.zeros(1)
    add_tank_frame_forces(ax, ay, x, y, z, z, kind, 0.0, 0.0, 1.0, 0.0, 0.0, -9.81, 0.7, -0.2, 0.0, 0.0)
    assert ax[0] == pytest.approx(-0.7) and ay[0] == pytest.approx(-9.81 + 0.2)


def test_tank_frame_graph_has_no_wall_motion_and_no_gravity_term(config) -> None:
    sim = Simulation.build(config("scene=case1", "frame=tank", "run.dx=0.006"))
    names = [s.name for s in sim.graph.stages]
    assert "wall_motion" not in names and "tank_frame_forces" in names
    assert "gravity" not in [t.name for t in sim.passes["forces"].terms]
    inertial = Simulation.build(config("scene=case1", "run.dx=0.006"))
    assert "tank_frame_forces" not in [s.name for s in inertial.graph.stages]
    # the water starts at rest in the inertial frame: relative velocity -theta'(0) e_z x (r - O)
    f = sim.state.fields
    fluid = f["kind"] == 0
    om = sim.plugins["excitation"].motion(0.0)[1]
    ox, oy = sim.plugins["excitation"].axis()
    assert f["u"][fluid] == pytest.approx(om * (f["y"][fluid] - oy))
    assert f["v"][fluid] == pytest.approx(-om * (f["x"][fluid] - ox))


def test_peak_rates_are_the_amplitude_times_omega_and_bound_a_ramp() -> None:
    """Once ramped up, roll and translation peak at |q_dot| = A w (the derivative of A sin(w t)); a
    (1 - cos) ramp shorter than the period overshoots A w (f' A sin + f A w cos), and the sampled peak
    is at least every rate the motion takes during the ramp; a table peaks at its largest gradient."""
    w = 2 * math.pi / 1.517
    assert build(name="roll", theta0=0.1, period=1.517).peak_rates() == pytest.approx((0.1 * w, 0.0), rel=1e-12)
    assert build(name="sway", amplitude=0.01, period=1.517).peak_rates() == pytest.approx((0.0, 0.01 * w), rel=1e-12)
    ramped = build(name="roll", theta0=0.1, period=1.517, ramp_time=0.2)
    rates = [abs(ramped.motion(t)[1]) for t in np.linspace(0.0, 3.0, 30001)]
    assert max(rates) > 0.1 * w  # the short ramp overshoots
    assert ramped.peak_rates()[0] >= max(rates) * (1 - 1e-6)


def test_a_derived_sound_speed_follows_the_walls_peak_speed(config) -> None:
    """c0 = c0_factor v_ref with v_ref the larger of sqrt(2 g d) and the walls' peak speed (fluid.v_max
    = 0). The paper's roll moves its walls at up to theta0 w R = 0.17 m/s, R = 0.404 m from the axis
    (0.3895, 0.194) to the lower chamfer's top corner (0, 0.088) (REFERENCE.md section 4,
    reconstruction A), far below sqrt(2 g d) = 1.587 m/s: case 1's c0 stays 15.87 m/s. A roll of
    period 0.1 s moves them at 2.54 m/s, which sets c0; the lid-driven cavity's lid at U = 1 m/s sets
    its c0 with no gravity to take it from (it was 10 sqrt(2 x 1e-12 L) m/s with v_max = 0)."""
    reach = math.hypot(0.3895, 0.194 - 0.088)
    case1 = Simulation.build(config("scene=case1")).derived
    assert case1.c0 == pytest.approx(10 * math.sqrt(2 * 9.81 * 0.33 * 0.389), rel=1e-12)
    fast = Simulation.build(config("scene=case1", "excitation.period=0.1")).derived
    assert fast.c0 == pytest.approx(10 * 0.1 * 2 * math.pi / 0.1 * reach, rel=1e-9)
    cavity = Simulation.build(config("scene=cavity", "fluid.v_max=0")).derived
    assert cavity.c0 == pytest.approx(10 * 1.0, rel=1e-12)


def test_an_impulsive_start_is_named_and_a_ramp_runs_it(config) -> None:
    """Case 1's roll about an axis 2.5 m from the tank (x = 2.5 m) starts at theta0 omega = 0.414 rad/s
    against water at rest: the floor falls away at 0.87 m/s and the improved preset's energy check stops
    the run within 20 steps (step 11, measured in session 50), with the excitation's hint to ramp it up.
    With excitation.ramp_time = one period the same roll runs (to 0.05 s here; 1 s measured)."""
    from sphframe import runner
    from sphframe.guard import SimulationError

    base = ("scene=case1", "method=improved", "run.dx=0.01", "excitation.axis_x=2.5", "run.output=false",
            "run.progress=false")
    with pytest.raises(SimulationError) as info:
        runner.run(config(*base, "run.t_end=0.05"), "unused", log=lambda s: None)
    msg = str(info.value)
    assert msg.startswith("stability guard: energy grew") and int(msg.split(", step ")[1].split(" ")[0]) <= 20
    assert ("Hint: excitation 'roll' starts at its full angular speed theta0 omega = 0.4142 rad/s against water at "
            "rest" in msg and "excitation.ramp_time = 1.517 (one period) starts it from rest" in msg)
    sim = runner.run(config(*base, "run.t_end=0.05", "excitation.ramp_time=1.517"), "unused", log=lambda s: None)
    assert sim.state.t == pytest.approx(0.05)
