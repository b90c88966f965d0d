"""The runtime stability guard: a run that blows up stops with what, where and when, and keeps the
last good state as the final frame of a readable sim.nc."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sphframe.guard import SimulationError
from sphframe.simulation import Simulation


@pytest.mark.parametrize("integrator", ["verlet", "symplectic"])
def test_a_time_step_far_too_large_stops_the_run_with_a_message(config, tmp_path, integrator: str) -> None:
    """dt = 2 ms is about 10x the acoustic CFL limit 0.2 h / c0 = 0.13 ms: the density explodes. With the
    symplectic integrator the guard replays the step's plan (Simulation.step_plan), the stages before the
    integrator twice, and names one of its stages. The energy check, which sees the same blow-up first
    (session 35), is off here so that the particle checks are the ones tested; with it on, it stops the
    run no later and names the fluid as a whole, with the integrator's hint that the step is above its
    measured bound (tests/test_courant.py) and without the Verlet plugin's Euler-step hint (the still
    tank has artificial viscosity)."""
    from sphframe import runner

    run_cfg = ("scene=still_tank", f"integrator={integrator}", "integrator.dt_fixed=0.002", "run.t_end=1.0",
               "run.output_dt=0.004", "run.guard_every=5", "run.progress=false")
    with pytest.raises(SimulationError) as energy:
        runner.run(config(*run_cfg), str(tmp_path / "energy"), log=lambda s: None)
    cfg = config(*run_cfg, "run.guard_energy_tolerance=0")
    with pytest.raises(SimulationError) as info:
        runner.run(cfg, str(tmp_path), log=lambda s: None)
    msg = str(info.value)
    assert msg.startswith("stability guard: ")
    for part in ("fluid particle ", " at (", ") m, velocity", "at t = ", "s, step ", "after stage '",
                 "The last good state (t = ", f"is the final frame of {tmp_path}/sim.nc"):
        assert part in msg, part
    assert any(check in msg for check in ("density out of band", "not finite", "outside the tank"))
    stage = msg.split("after stage '")[1].split("'")[0]
    assert stage in {"neighbour_search", "eos", "forces", "predict", "integrate"}
    ds = xr.open_dataset(tmp_path / "sim.nc")
    assert ds.attrs["status"].startswith("stopped: stability guard")
    last = ds.isel(time=-1)
    fluid = ds.kind.values == 0
    assert np.isfinite(last.x.values).all() and np.isfinite(last.rho.values).all()
    assert np.abs(last.rho.values[fluid] / 1000.0 - 1).max() <= 0.3
    step_good = int(msg.split("The last good state (t = ")[1].split("step ")[1].split(")")[0])
    assert int(last.step) == step_good and step_good % 5 == 0
    first = str(energy.value)
    assert first.startswith("stability guard: energy grew: ") and "the fluid as a whole" in first
    assert int(first.split(", step ")[1].split(" ")[0]) <= int(msg.split(", step ")[1].split(" ")[0])
    assert "Hint: the step's Courant number dt c0 / h is 3.3 (integrator.dt_fixed = 0.002 s" in first
    assert "Euler step" not in first


def test_no_frame_holds_a_state_the_guard_has_not_passed(config, tmp_path) -> None:
    """Frames are checked as they are written, not only every run.guard_every steps. A run of two steps
    of 0.5 s (250x the acoustic limit) ended before the guard's 20th step and was written as complete,
    the water 2.4 cm below the floor with rho down to -3217 kg/m^3 (session 50); it now stops at step 1
    and keeps t = 0 as its final frame. With frames every 2 steps and the guard every 50, every frame
    written holds finite fields in the density band."""
    from sphframe import runner

    with pytest.raises(SimulationError, match=r"at t = 0.5 s, step 1 after stage 'integrate'. The last good state "
                                              r"\(t = 0 s, step 0\) is the final frame"):
        runner.run(config("scene=still_tank", "run.dx=0.02", "integrator.dt_fixed=0.5", "run.t_end=1",
                          "run.progress=false"), str(tmp_path / "short"), log=lambda s: None)
    with xr.open_dataset(tmp_path / "short" / "sim.nc") as ds:
        assert ds.attrs["status"].startswith("stopped: stability guard") and list(ds.time.values) == [0.0, 0.0]
    with pytest.raises(SimulationError):
        runner.run(config("scene=still_tank", "integrator.dt_fixed=0.002", "run.t_end=1.0", "run.output_dt=0.004",
                          "run.guard_every=50", "run.guard_energy_tolerance=0", "run.progress=false"),
                   str(tmp_path / "between"), log=lambda s: None)
    with xr.open_dataset(tmp_path / "between" / "sim.nc") as ds:
        fluid = ds.kind.values == 0
        rho = ds.rho.values[:, fluid]
        assert np.isfinite(rho).all() and np.abs(rho / 1000.0 - 1).max() <= 0.3


def test_a_state_that_starts_out_of_band_is_named_as_the_initial_state(config) -> None:
    """A violation in the state the run starts from names the particle as it is and says no step was
    taken. (Until session 50 the first neighbour pass also ran the guard stage, which on a violation
    replayed and restored the last good state before any was saved, and reported memory: "fluid
    particle 94098422800232 at (4.6491e-310, 0) m".)"""
    sim = Simulation.build(config("scene=still_tank", "run.dx=0.02", "run.progress=false", "run.output=false"))
    f = sim.state.fields
    k = int(np.flatnonzero(f["kind"] == 0)[7])
    pid, x, y = int(f["pid"][k]), float(f["x"][k]), float(f["y"][k])
    f["rho"][k] = 2000.0
    with pytest.raises(SimulationError) as info:
        sim.prepare()
    assert str(info.value).startswith(
        f"stability guard: density out of band: fluid particle {pid} at ({x:.5g}, {y:.5g}) m, velocity (0, 0) m/s, "
        f"rho 2000 kg/m^3, at t = 0 s, in the initial state: no step was taken and no frame written")


def test_the_command_exits_non_zero(tmp_path) -> None:
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "sphframe", "scene=still_tank", "method=traditional",
                          "integrator.dt_fixed=0.002", "run.progress=false", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 3
    assert "sphframe: run stopped: stability guard:" in out.stderr


@pytest.fixture
def ready(config):
    sim = Simulation.build(config("scene=case1_baffle", "method=improved", "run.dx=0.006", "run.output=false"))
    sim.prepare()
    return sim


def test_guard_sees_a_particle_through_the_wall(ready) -> None:
    sim = ready
    assert sim.guard.find() is None
    f = sim.state.fields
    i = int(np.flatnonzero(f["kind"] == 0)[0])
    f["y"][i] = -0.5 * sim.derived.dx          # below the tank bottom
    found = sim.guard.find()
    assert found.check == "outside the tank" and found.index == i


def test_guard_sees_a_particle_inside_the_baffle_and_a_nan(ready) -> None:
    sim = ready
    f = sim.state.fields
    x0, y0, x1, y1 = sim.plates[0].rect
    i, j = np.flatnonzero(f["kind"] == 0)[:2]
    f["x"][i], f["y"][i] = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    assert sim.guard.find().check == "inside a baffle"
    f["x"][i], f["y"][i] = 0.3, 0.05
    f["u"][j] = np.nan
    found = sim.guard.find()
    assert found.check == "not finite" and found.index == j


def test_guard_reads_the_tank_pose(ready) -> None:
    """Particles at rest while the tank has rolled theta0 = 0.1 rad: the guard flags exactly the fluid
    particles that the rolled walls and baffle have passed, computed here independently from the
    section's polygon and plate in tank coordinates (each particle rotated back by -theta about the axis)."""
    from sphframe.guard import CHECKS
    from sphframe.lattice import inside_rectangles, signed_distance_inside

    sim = ready
    f = sim.state.fields
    sim.state.t = 1.517 / 4                   # theta = theta0
    found = sim.guard.find()
    assert found is not None and f["kind"][found.index] == 0
    th = sim.pose(sim.state.t)[0]
    assert th == pytest.approx(0.1)
    ox, oy = sim.plugins["excitation"].axis()
    fluid = f["kind"] == 0
    rx, ry = f["x"][fluid] - ox, f["y"][fluid] - oy
    tank_xy = np.stack([ox + np.cos(th) * rx + np.sin(th) * ry, oy - np.sin(th) * rx + np.cos(th) * ry], axis=1)
    outside = signed_distance_inside(sim.plugins["geometry"].polygon(), tank_xy) < 0
    in_plate = inside_rectangles(tank_xy, [sim.plates[0].rect], 0.0)
    flags = np.array([CHECKS.get(int(c), "") for c in sim.guard.flag[fluid]])
    assert outside.any() and in_plate.any()
    np.testing.assert_array_equal(flags == "outside the tank", outside)
    np.testing.assert_array_equal(flags == "inside a baffle", in_plate & ~outside)
    sim.state.t = 0.0
    assert sim.guard.find() is None


@pytest.mark.parametrize("excitation", ["sway", "heave"])
def test_guard_reads_a_translated_tank_pose(config, excitation: str) -> None:
    """Particles at rest while the tank has moved by its amplitude, 30 mm (t = T/4): the guard flags
    exactly the fluid particles that the moved walls have passed (the left wall for the sway, the
    bottom for the heave), computed independently from the particles' tank coordinates r = x - d.
    Before session 18 the guard checked r + d instead of r: a swayed still tank stopped as soon as it
    had moved dx/2 (at t = 0.116 s with a 10 mm sway, measured)."""
    from sphframe.guard import CHECKS
    from sphframe.lattice import signed_distance_inside

    sim = Simulation.build(config("scene=still_tank", f"excitation={excitation}", "excitation.amplitude=0.03",
                                  "run.output=false"))
    sim.prepare()
    f = sim.state.fields
    assert sim.guard.find() is None
    sim.state.t = 1.517 / 4
    _, _, sx, sy, _, _ = sim.pose(sim.state.t)
    assert (sx, sy) == pytest.approx((0.03, 0.0) if excitation == "sway" else (0.0, 0.03))
    fluid = f["kind"] == 0
    tank_xy = np.stack([f["x"][fluid] - sx, f["y"][fluid] - sy], axis=1)
    outside = signed_distance_inside(sim.plugins["geometry"].polygon(), tank_xy) < 0
    assert sim.guard.find() is not None
    flags = np.array([CHECKS.get(int(c), "") for c in sim.guard.flag[fluid]])
    assert outside.sum() >= 20
    np.testing.assert_array_equal(flags == "outside the tank", outside)


def test_a_swayed_tank_runs_past_half_a_particle_spacing(config, tmp_path) -> None:
    """The still tank swayed by 10 mm (period 1.517 s) for 0.6 s, 9 mm of travel: it completes, and every
    frame is contained in the tank (tests/test_stability.py's check, from the file's own pose)."""
    from sphframe import runner
    from test_stability import assert_contained

    runner.run(config("scene=still_tank", "excitation=sway", "run.t_end=0.6", "run.output_dt=0.1",
                      "run.progress=false"), str(tmp_path), log=lambda s: None)
    ds = xr.open_dataset(tmp_path / "sim.nc")
    assert float(ds.tank_shift_x.max()) > 0.009
    assert_contained(ds, 1000.0)


def _tripped(sim, field: str, value: float, check: str) -> str:
    """The guard's message once the first fluid particle's ``field`` is set to ``value``, which trips ``check``."""
    f = sim.state.fields
    sim.guard.save()
    i = int(np.flatnonzero(f["kind"] == 0)[0])
    f[field][i] = value
    found = sim.guard.find()
    assert found.check == check
    return sim.guard.describe(found, "sim.nc")


def _through_the_floor(sim) -> str:
    """The guard's message for the first fluid particle moved below the tank bottom."""
    return _tripped(sim, "y", -0.5 * sim.derived.dx, "outside the tank")


def test_a_particle_through_a_wall_names_the_setting_to_try(ready, config) -> None:
    """With the KGC-corrected continuity equation (the improved preset), a particle through a wall gets
    the KGC plugin's hint: the wall pairs that equation forms in long violent runs, and the plain equation
    that kept every long stability case inside (tests/test_stability.py, session 20), and particle
    shifting, which kept case 1 at 0.3 rad inside with the corrected one (session 21); a run that
    already shifts is told of the plain equation only. With the plain equation, or for another check
    (a NaN), the message carries no hint."""
    msg = _through_the_floor(ready)
    assert msg.endswith("Hint: the KGC-corrected continuity equation pairs fluid particles up at the walls in "
                        "long violent runs, and a pair can cross the wall; method=improved_shifting (particle "
                        "shifting, same equations) or correction.kgc.continuity=false (plain continuity) kept "
                        "the long case 1 at 0.3 rad inside (docs/stability.md)")
    f = ready.state.fields
    ready.guard.restore()  # the particle back in the tank
    assert ready.guard.find() is None
    j = int(np.flatnonzero(f["kind"] == 0)[1])
    f["u"][j] = np.nan
    found = ready.guard.find()
    assert found.check == "not finite"
    assert "Hint:" not in ready.guard.describe(found, "sim.nc")

    plain = Simulation.build(config("scene=case1_baffle", "method=improved", "correction.kgc.continuity=false",
                                    "run.dx=0.006", "run.output=false"))
    plain.prepare()
    assert "Hint:" not in _through_the_floor(plain)

    shifted = Simulation.build(config("scene=case1_baffle", "method=improved_shifting", "run.dx=0.006",
                                      "run.output=false"))
    shifted.prepare()
    assert _through_the_floor(shifted).endswith("; correction.kgc.continuity=false (plain continuity) kept every "
                                                "long stability case inside (docs/stability.md)")


def test_an_expanded_particle_with_particle_shifting_names_the_spray_floor(ready, config) -> None:
    """With particle shifting but without the spray density floor, a particle out of the density band gets
    the shifting plugin's hint: drops thrown off the water kept 0.70 rho0 and stopped 2 of 3 long dam
    breaks at A = 2 (session 22) and 4 of 15 runs at A = 1 (session 23), and the floor held those runs
    (tests/test_stability.py). With the floor (method=improved_shifting), without shifting, or for a
    particle through a wall, the message carries no such hint."""
    expanded = lambda sim: _tripped(sim, "rho", 0.6 * sim.derived.rho0, "density out of band")

    def build(*overrides: str) -> Simulation:
        sim = Simulation.build(config("scene=case1_baffle", "run.dx=0.006", "run.output=false", *overrides))
        sim.prepare()
        return sim

    shifted = build("method=improved_shifting", "correction=[kgc,mls,shifting]")
    assert expanded(shifted).endswith("Hint: with particle shifting, drops thrown off the water kept 0.70 rho0 and "
                                      "left the density band in the long dam break and case 1 at 0.3 rad; the "
                                      "spray density floor (correction 'spray', in method=improved_shifting) "
                                      "held those runs (docs/stability.md)")
    assert "spray density floor" not in _through_the_floor(shifted)
    assert "Hint:" not in expanded(build("method=improved_shifting"))
    assert "Hint:" not in expanded(ready)


def test_energy_from_the_verlet_resets_stops_a_weakly_viscous_wave(config, tmp_path) -> None:
    """Energy from nowhere (docs/stability.md): the standing wave at Re = 200 (fluid.nu = 4.95e-4 m^2/s,
    laminar term alone, traditional SPH) with an Euler step every step. That step amplifies each sound
    wave by sqrt(1 + z^2) (z = c k dt; tests/test_integrators.py), faster than the viscosity damps it:
    the kinetic energy passed twice the wave's own, E0 = rho0 g a^2 W / 4, at t = 0.031 s and 150 E0 by
    1 s, the density band and the tank holding (session 35). The energy check stops it: the fluid gained
    more than the elastic energy it started with (3.6 E0) plus 0.001 M (g d + v_ref^2) (3.2 E0; measured,
    session 36: at t = 0.023 s); the 0.05 of that scale without the elastic term before session 35 (158
    E0) never did within 1 s. The stop comes
    with the Verlet plugin's hint. The symplectic scheme runs the same wave through, the fluid's energy below
    its initial value plus the work of gravity at every frame."""
    from sphframe import runner

    wave = ("scene=standing_wave", "method=traditional", "fluid.nu=4.95227e-4", "run.t_end=0.1",
            "scene.output_dt=0.01", "scene.gauges=[]", "scene.validation=[]", "run.progress=false")
    with pytest.raises(SimulationError) as info:
        runner.run(config(*wave, "integrator.euler_every=1"), str(tmp_path / "verlet"), log=lambda s: None)
    msg = str(info.value)
    assert msg.startswith("stability guard: energy grew: kinetic energy in the tank frame ")
    assert "plus the energy its start stored (elastic " in msg and "the fluid as a whole" in msg
    t_stop = float(msg.split(", at t = ")[1].split(" s")[0])
    assert 0.02 < t_stop < 0.05, msg
    assert msg.endswith("Hint: the Verlet scheme's Euler step (every integrator.euler_every = 1 steps) puts energy "
                        "into sound waves that only viscosity takes out; with the laminar term alone it grew a "
                        "standing wave's energy 8-150 fold at Re = 200-2000, and integrator=symplectic held it at "
                        "Re = 2000 (docs/stability.md)")
    stopped = xr.open_dataset(tmp_path / "verlet" / "sim.nc")
    assert stopped.attrs["status"].startswith("stopped: stability guard: energy grew")

    sim = runner.run(config(*wave, "integrator=symplectic"), str(tmp_path / "symplectic"), log=lambda s: None)
    ds = xr.open_dataset(tmp_path / "symplectic" / "sim.nc")
    assert ds.attrs["status"] == "complete" and ds.time.values[-1] == pytest.approx(0.1)
    gained = ds.energy_kinetic.values - ds.energy_kinetic.values[0] - ds.energy_work.values
    assert gained.max() <= 1e-12 * sim.guard.energy.scale


WAVE_GROWTHS = {  # (Re, Euler step every N steps, method): where the energy check stopped it (session 36)
    "traditional_Re500_N2": (500.0, 2, "traditional", 0.870),
    "improved_Re2000_N5": (2000.0, 5, "improved", 0.647),
}


@pytest.mark.parametrize("growth", sorted(WAVE_GROWTHS))
def test_the_energy_check_stops_the_slow_growths_of_the_verlet_resets(config, tmp_path, growth: str) -> None:
    """Two of the three growing standing waves that the tolerance of session 35 (0.005 of
    M (g d + v_ref^2) on top of the stores) let through (docs/stability.md, "Energy from nowhere"):
    traditional SPH at Re = sqrt(g W^3) / nu = 500 with an Euler step every 2 steps, 8.5 E0 by 1 s and
    0.0014 of the scale beyond the stores; the improved method at Re = 2000 every 5 steps, 9.3 E0 by
    1.3 s (E0 = rho0 g a^2 W / 4, the wave's own energy). The third, Re = 2000 every 20 steps, stopped
    at 0.718 s. With the tolerance at 0.001 the check stops each within 1 s with the Verlet plugin's
    hint: measured at t = 0.870 s and 0.791 s, at 7.1 E0 and 7.7 E0 (session 36); the improved one at
    0.647 s since session 43 laid the wave exactly (its staircase start had a first mode 3.3 % high and
    a rounding residue in the others). Asserted: stopped
    within 0.1 s of that, and the file keeps the last good frame, at more than 5 E0."""
    import math

    from sphframe import runner

    re, every, method, t_measured = WAVE_GROWTHS[growth]
    nu = math.sqrt(9.81 * 0.1**3) / re
    cfg = config("scene=standing_wave", f"method={method}", "integrator=verlet", f"integrator.euler_every={every}",
                 f"fluid.nu={nu}", "run.t_end=1.0", "scene.output_dt=0.01", "run.progress=false")
    with pytest.raises(SimulationError) as info:
        runner.run(cfg, str(tmp_path), log=lambda s: None)
    msg = str(info.value)
    assert msg.startswith("stability guard: energy grew: ") and "Hint: the Verlet scheme's Euler step" in msg
    assert "(allowed: run.guard_energy_tolerance = 0.001" in msg  # the walls' store is next to nothing (below)
    t_stop = float(msg.split(", at t = ")[1].split(" s")[0])
    assert abs(t_stop - t_measured) < 0.1, msg
    ds = xr.open_dataset(tmp_path / "sim.nc")
    # the walls store next to nothing: the laid wave's columns, stretched to the surface, bring their
    # bottom particles up to (1 - s) dx/2 = 0.006 dx nearer the floor (1.5e-7 of the scale for cdsbt)
    assert ds.attrs["energy_tolerance"] == pytest.approx(0.001, abs=1e-6)
    assert ds.energy_kinetic.values[-1] > 5.0 * 1000.0 * 9.81 * 0.005**2 * 0.1 / 4.0


@pytest.mark.parametrize("method, corrections, allowed", [
    ("traditional", "[]", 0.001), ("improved", "[kgc,mls]", 0.001), ("improved", "[kgc,mls,shifting,spray]", 0.005),
    ("improved", "[kgc,mls,diffusion]", 0.002), ("traditional", "[diffusion,shifting]", 0.006)])
def test_the_energy_check_allows_what_a_plugin_adds_outside_the_balance(config, method: str, corrections: str,
                                                                        allowed: float) -> None:
    """Particle shifting moves particles and density diffusion changes densities without a force, and the
    coupled dynamic solid boundary's dummies answer the repulsive force's start push with an interpolated
    pressure that no store holds, so what they add is outside the energy balance (sphframe/energy.py).
    Each declares an allowance (Plugin.energy_allowance: shifting 0.004 and diffusion 0.001 of
    M (g d + v_ref^2); Plugin.energy_allowance_of_store: cdsbt 2 and diffusion 0.5 x E_wall(0), the walls'
    start store), which the guard adds to run.guard_energy_tolerance, 0.001 by default: the 167 sound
    starts measured used at most 0.57 of the sum (docs/stability.md, session 36). The explanation and a stop's message name each part;
    with the tolerance at 0 the check is off and no allowance is added. The still tank's walls store
    nothing; case 1 at fill 0.1 and dx = 6 mm stores E_wall(0) = 0.0010 of the scale (session 35), and
    the first check adds it for cdsbt."""
    overrides = (f"method={method}", f"correction={corrections}")
    sim = Simulation.build(config("scene=still_tank", *overrides))
    assert sim.guard.energy_tolerance == pytest.approx(allowed, abs=1e-15)
    allowed_text = sim.guard.energy_allowed()
    assert allowed_text.startswith("run.guard_energy_tolerance = 0.001")
    parts = {"shifting": " + 0.004 for correction 'shifting' (particle shifting moves particles without a force)",
             "diffusion": " + 0.001 + 0.5 E_wall(0) for correction 'diffusion' (density diffusion changes densities "
                          "without a force)",
             "cdsbt": " + 2 E_wall(0) for boundary 'cdsbt' (the dummies' interpolated pressure answers the repulsive "
                      "force's start push)"}
    for name, part in parts.items():
        assert (part in allowed_text) == (name in corrections or (name == "cdsbt" and method == "improved")), allowed_text
    guard_reason = next(s.reason for s in sim.graph.stages if s.name == "guard")
    assert f"energy gained beyond what the start stored at most {allowed_text} (fractions of M" in guard_reason
    off = Simulation.build(config("scene=still_tank", *overrides, "run.guard_energy_tolerance=0"))
    assert off.guard.energy_tolerance == 0 and off.guard.energy is None

    low = Simulation.build(config("scene=case1", "scene.fill_ratio=0.1", "run.dx=0.006", *overrides))
    assert low.guard.find() is None
    store = low.guard.energy.wall0 / low.guard.energy.scale
    assert (store > 5e-4) == (method == "improved")
    of_store = (2.0 if method == "improved" else 0.0) + (0.5 if "diffusion" in corrections else 0.0)
    assert low.guard.energy_tolerance == pytest.approx(allowed + of_store * store, rel=1e-12)
    if method == "improved":
        assert f"2 E_wall(0) = {2 * store:.3g} for boundary 'cdsbt'" in low.guard.energy_allowed()
        assert low.guard.energy_allowed().endswith(f" = {allowed + of_store * store:.3g}")


def test_the_cdsbt_start_push_is_allowed_in_a_shallow_low_fill(tmp_path) -> None:
    """Case 1 at fill 0.06 and dx = 5 mm (4.7 particles deep), the improved method with density
    diffusion, 30 ms from rest. The lattice lays fluid particles inside the repulsive cut-off next to the
    chamfers, the force pushes them off (E_wall(0) = 0.0097 of M (g d + v_ref^2)), and the dummies'
    interpolated pressure answers with work that no store holds: the fluid gains 6.8e-3 of the scale
    beyond its stores at t = 16 ms (session 36, docs/stability.md), more than session 35's fixed 0.005,
    which stopped this sound run. The allowances (0.001 + cdsbt's 2 E_wall(0) + diffusion's 0.001 +
    0.5 E_wall(0) = 0.026) hold it with 3.9 times that; asserted: complete, the gain above 0.005 (the
    frames, every 1 ms, see it) and below 0.4 of the allowance."""
    from conftest import run_scene

    sim, ds = run_scene(tmp_path, "scene=case1", "scene.fill_ratio=0.06", "run.dx=0.005", "method=improved",
                        "correction=[kgc,mls,diffusion]", "run.t_end=0.03", "scene.output_dt=0.001",
                        "scene.probes=[]", "scene.gauges=[]")
    budget = sim.guard.energy
    store = budget.wall0 / budget.scale
    assert ds.attrs["status"] == "complete"
    assert ds.attrs["energy_tolerance"] == pytest.approx(0.002 + 2.5 * store, rel=1e-12) and store > 0.005
    gained = (ds.energy_kinetic.values - ds.energy_kinetic.values[0] - ds.energy_work.values
              - ds.attrs["energy_elastic_initial"] - ds.attrs["energy_wall_initial"]) / budget.scale
    assert 0.005 < gained.max() < 0.4 * ds.attrs["energy_tolerance"]
