"""Time integrators (plugins/integrators.py): the symplectic scheme against analytic solutions of model
equations, its place in the graph, and SPH runs with it against the references the Verlet runs meet.

Model problems (each particle on its own, the integrator's own kernels, no SPH):
- harmonic oscillator x'' = - w^2 x, x(0) = 1, v(0) = 0: x = cos(w t) (the acoustic and gravity-wave
  modes of a weakly compressible fluid are such oscillators);
- velocity relaxation v' = - lam v: v = exp(-lam t) (what a viscous term does to a shear mode; lam the
  mode's damping rate, ~ 8 nu / h^2 for the shortest one);
- density relaxation drho/dt = - lam rho: rho = exp(-lam t).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from plugins.integrators import N_CHUNKS, symplectic_correct, symplectic_predict, verlet_update


def particles(n: int = 1) -> dict[str, np.ndarray]:
    f = {name: np.zeros(n) for name in ("x", "y", "u", "v", "rho", "x_n", "y_n", "u_n", "v_n", "rho_n",
                                         "u_old", "v_old", "rho_old", "ax", "ay", "drho")}
    f["kind"] = np.zeros(n, dtype=np.int64)
    f["rho"][:] = f["rho_n"][:] = f["rho_old"][:] = 1.0
    return f


def symplectic_run(f: dict, rates, dt: float, steps: int) -> None:
    """``steps`` symplectic steps, ``rates(f)`` filling ax and drho from the current state."""
    vmax2, amax2 = np.zeros(N_CHUNKS), np.zeros(N_CHUNKS)
    for _ in range(steps):
        rates(f)
        symplectic_predict(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"],
                           f["rho_n"], f["ax"], f["ay"], f["drho"], f["kind"], dt, 0.0)
        rates(f)
        symplectic_correct(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"],
                           f["rho_n"], f["ax"], f["ay"], f["drho"], f["kind"], dt, 0.0, vmax2, amax2)


def verlet_run(f: dict, rates, dt: float, steps: int, euler_every: int) -> None:
    vmax2, amax2 = np.zeros(N_CHUNKS), np.zeros(N_CHUNKS)
    for step in range(1, steps + 1):
        rates(f)
        verlet_update(f["x"], f["y"], f["u"], f["v"], f["rho"], f["u_old"], f["v_old"], f["rho_old"], f["ax"],
                      f["ay"], f["drho"], f["kind"], dt, step % euler_every == 0 or step == 1, 0.0, vmax2, amax2)


def oscillator(w: float):
    def rates(f: dict) -> None:
        f["ax"][:] = -w * w * f["x"]
    return rates


def oscillator_error(dt: float, periods: int = 10) -> tuple[float, float, float]:
    """Over ``periods``, at the step ends: (largest |x - cos(w t)|, largest relative error of the energy
    E = (v^2 + w^2 x^2) / 2, largest relative change of the scheme's invariant w^2 x^2 + (1 - z^2/4) v^2)."""
    w = 2.0 * math.pi
    z2 = (w * dt) ** 2
    f = particles()
    f["x"][:] = 1.0
    steps = round(periods / dt)
    err = energy = invariant = 0.0
    for k in range(1, steps + 1):
        symplectic_run(f, oscillator(w), dt, 1)
        x, u = f["x"][0], f["u"][0]
        err = max(err, abs(x - math.cos(w * k * dt)))
        energy = max(energy, abs(u * u + w * w * x * x - w * w) / (w * w))
        invariant = max(invariant, abs(w * w * x * x + (1.0 - 0.25 * z2) * u * u - w * w) / (w * w))
    return err, energy, invariant


def test_oscillator_converges_at_second_order() -> None:
    """x'' = - w^2 x (w = 2 pi, period 1) over 10 periods: the phase error of a second-order scheme falls
    4x per halving of dt. Measured: 0.0411, 0.0103, 0.00257 at w dt = 0.126, 0.063, 0.031."""
    errors = [oscillator_error(dt)[0] for dt in (0.02, 0.01, 0.005)]
    for coarse, fine in zip(errors, errors[1:]):
        assert coarse / fine == pytest.approx(4.0, rel=0.05), errors
    assert errors[-1] < 3e-3


def test_oscillator_energy_does_not_drift() -> None:
    """On x'' = - w^2 x the scheme's step is the linear map M = D K D (drift dt/2, kick dt, drift dt/2, the
    position Verlet of Hairer, Lubich & Wanner 2006, Geometric Numerical Integration, ch. I.1), which keeps
    the quadratic form w^2 x^2 + (1 - z^2/4) v^2 exactly (M^T Q M = Q, z = w dt): the energy oscillates
    within z^2 / (4 - z^2) of its initial value and does not drift. Over 100 periods at z = 0.126: the
    invariant to 1e-12, the energy within the bound, as over 10 periods."""
    z = 2.0 * math.pi * 0.02
    _, short, _ = oscillator_error(0.02, periods=10)
    _, long, invariant = oscillator_error(0.02, periods=100)
    assert invariant < 1e-12
    assert short <= long < z * z / (4.0 - z * z)
    assert long < 1.001 * short


def relaxation(lam: float):
    def rates(f: dict) -> None:
        f["ax"][:] = -lam * f["u"]
        f["drho"][:] = -lam * f["rho"]
    return rates


def test_viscous_relaxation_is_stable_and_second_order() -> None:
    """v' = - lam v, rho' = - lam rho at lam dt = 0.3 (the standing-wave scene's shortest viscous mode,
    scene/standing_wave.yaml) over 200 steps: the symplectic scheme follows exp(-lam t) with the error of
    its amplification factors (explicit midpoint for v, 1 - z + z^2/2; the Pade (2 - z) / (2 + z) for rho,
    z = lam dt), each within 1e-12 of that recursion, and both decay. The Verlet leapfrog without Euler
    resets has the factors - z +- sqrt(1 + z^2): its spurious mode grows by |-z - sqrt(1 + z^2)| = 1.34
    per step; the scenes with strong viscosity reset it every step or five (integrator verlet_euler1,
    verlet_euler5)."""
    lam, dt, steps = 1.0, 0.3, 200
    z = lam * dt
    f = particles()
    f["u"][:] = 1.0
    symplectic_run(f, relaxation(lam), dt, steps)
    assert f["u"][0] == pytest.approx((1.0 - z + 0.5 * z * z) ** steps, rel=1e-12)
    assert f["rho"][0] == pytest.approx(((2.0 - z) / (2.0 + z)) ** steps, rel=1e-12)
    assert abs(f["u"][0]) < 1e-20 and abs(f["rho"][0]) < 1e-20
    g = particles()
    g["u"][:] = g["u_old"][:] = 1.0
    verlet_run(g, relaxation(lam), dt, 60, euler_every=1000)
    assert abs(g["u"][0]) > 1e5  # 1.34^60 = 4e7 of the spurious mode's initial share


def acoustic(w: float, scale: float = 1e3):
    """The acoustic rho-v coupling of one mode: drho/dt = - w v / scale, dv/dt = w scale (rho - 1)."""
    def rates(f: dict) -> None:
        f["drho"][:] = -w * f["u"] / scale
        f["ax"][:] = w * scale * (f["rho"] - 1.0)
    return rates


def test_acoustic_mode_grows_as_the_explicit_midpoint_rule() -> None:
    """The sound wave couples density and velocity, whose rates both come from the force pass. The
    corrector takes both from the half step: for this coupling the scheme is the explicit midpoint rule,
    whose amplification |1 + i z - z^2 / 2| = sqrt(1 + z^4 / 4) exceeds 1 (z = w dt): undamped, a sound
    mode grows by z^4 / 8 per step, 2.0e-4 at z = 0.2, and the artificial viscosity must take it out, as
    it takes out the Verlet scheme's (whose Euler step every 40 steps gives 4.9e-4 per step here; the
    still-tank tests hold both at rest). Measured over 1 000 steps: 1.00019998 against 1.00019998."""
    z, steps = 0.2, 1000
    f = particles()
    f["rho"][:] = 1.0 + 1e-3
    symplectic_run(f, acoustic(1.0), z, steps)
    growth = math.hypot(1e3 * (f["rho"][0] - 1.0), f["u"][0]) ** (1.0 / steps)
    assert growth - 1.0 == pytest.approx(math.sqrt(1.0 + z**4 / 4.0) - 1.0, rel=0.01)
    g = particles()
    g["rho"][:] = g["rho_old"][:] = 1.0 + 1e-3
    verlet_run(g, acoustic(1.0), z, steps, euler_every=40)
    assert math.hypot(1e3 * (g["rho"][0] - 1.0), g["u"][0]) ** (1.0 / steps) > growth


def reset_cycle(z: float, euler_every: int) -> np.ndarray:
    """The Verlet scheme on the sound wave drho/dt = - z v, dv/dt = z rho (dt = 1) as a linear map of
    (rho^n, v^n, rho^{n-1}, v^{n-1}): euler_every - 1 Verlet steps, then the Euler step."""
    verlet = np.array([[0, -2 * z, 1, 0], [2 * z, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0]], dtype=float)
    euler = np.array([[1, -z, 0, 0], [z, 1, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]], dtype=float)
    return euler @ np.linalg.matrix_power(verlet, euler_every - 1)


@pytest.mark.parametrize("euler_every", [1, 2, 5, 10, 40])
def test_the_verlet_resets_feed_the_sound_waves(euler_every: int) -> None:
    """The Euler step amplifies the rho-v coupling of a sound wave: on its own (euler_every = 1) by
    |1 + i z| = sqrt(1 + z^2) per step, z = w dt. Between resets the Verlet leapfrog is neutral, and a
    cycle of euler_every steps grows by the spectral radius of its linear map (reset_cycle), which
    depends on how the reset meets the leapfrog's spurious mode, not monotonically on euler_every: at
    z = 0.1 per step 5.0e-3, 1.0e-4, 7.7e-4, 3.6e-4, 7.3e-5 for 1, 2, 5, 10, 40 (the symplectic scheme:
    z^4 / 8 = 1.25e-5). Only viscosity takes this energy out, which is why the Verlet runs of the
    standing wave at Re = 200-2000 gained 8-150 times the wave's energy (docs/stability.md, "Energy
    from nowhere"). Measured over 8 000 steps of the integrator's own kernel: the map's rate to 2 %."""
    z, steps = 0.1, 8000
    g = particles()
    g["rho"][:] = g["rho_old"][:] = 1.0 + 1e-3
    verlet_run(g, acoustic(1.0), z, steps, euler_every=euler_every)
    growth = math.hypot(1e3 * (g["rho"][0] - 1.0), g["u"][0]) ** (1.0 / steps) - 1.0
    cycle = np.abs(np.linalg.eigvals(reset_cycle(z, euler_every))).max() ** (1.0 / euler_every) - 1.0
    assert growth == pytest.approx(cycle, rel=0.02)
    if euler_every == 1:
        assert cycle == pytest.approx(math.sqrt(1.0 + z * z) - 1.0, rel=1e-12)
    assert growth > 5.0 * z**4 / 8.0


def test_density_update_is_second_order() -> None:
    """rho' = - lam rho to t = 1 (lam = 2): the Pade update's error falls 4x per halving of dt."""
    lam = 2.0
    errors = []
    for steps in (10, 20, 40):
        f = particles()
        symplectic_run(f, relaxation(lam), 1.0 / steps, steps)
        errors.append(abs(f["rho"][0] - math.exp(-lam)))
    for coarse, fine in zip(errors, errors[1:]):
        assert coarse / fine == pytest.approx(4.0, rel=0.05), errors


def test_walls_keep_their_place_and_their_density_floor() -> None:
    """Wall particles: positions are the wall-motion stage's, so the integrator moves only their density,
    floored at the boundary's wall_rho_min."""
    f = particles(2)
    f["kind"][1] = 1
    f["x"][:] = f["u"][:] = 1.0
    f["drho"][:] = -10.0
    f["ax"][:] = 3.0
    vmax2, amax2 = np.zeros(N_CHUNKS), np.zeros(N_CHUNKS)
    symplectic_predict(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"], f["rho_n"],
                       f["ax"], f["ay"], f["drho"], f["kind"], 0.1, 0.9)
    symplectic_correct(f["x"], f["y"], f["u"], f["v"], f["rho"], f["x_n"], f["y_n"], f["u_n"], f["v_n"], f["rho_n"],
                       f["ax"], f["ay"], f["drho"], f["kind"], 0.1, 0.9, vmax2, amax2)
    assert f["x"][1] == 1.0 and f["u"][1] == 1.0 and f["rho"][1] == 0.9
    assert f["u"][0] == pytest.approx(1.3) and f["x"][0] == pytest.approx(1.0 + 0.1 * (1.0 + 1.3) / 2)
    assert math.sqrt(amax2.max()) == pytest.approx(3.0) and math.sqrt(vmax2.max()) == pytest.approx(1.3)


# ------------------------------------------------------------------------------------------ graph


def test_symplectic_graph_repeats_the_stages_before_the_integrator(config) -> None:
    """integrator=symplectic adds a predict stage before integrate; a step runs the every-step stages
    before it twice (the second time at t + dt/2), the every-N density re-initialisation and the tank
    loads once, and the integrator's levels are sorted with the particles."""
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=case1", "method=improved", "integrator=symplectic", "scene.tank_loads=true"))
    names = sim.graph.names()
    assert names.index("predict") == names.index("integrate") - 1
    plan = [s.name for s in sim.step_plan()]
    for name in ("wall_motion", "neighbour_search", "kgc_matrix", "eos", "boundary_update", "forces"):
        assert plan.count(name) == 2, name
    for name in ("mls_matrix", "mls_density", "tank_loads", "predict", "integrate", "guard"):
        assert plan.count(name) == 1, name
    assert plan.index("predict") < plan.index("forces", plan.index("predict")) < plan.index("integrate")
    assert {"x_n", "y_n", "u_n", "v_n", "rho_n"} <= set(sim.state.persistent)
    assert "u_old" not in sim.state.fields
    assert "run again at the predicted state" in sim.graph.explain()
    verlet = Simulation.build(config("scene=case1", "method=improved"))
    assert "predict" not in verlet.graph.names()
    assert [s.name for s in verlet.step_plan()] == [s.name for s in verlet.graph.by_schedule("step", "every")]


def test_diffusion_reads_the_density_each_integrator_needs(config) -> None:
    """The diffusion term is lagged (rho_old) under Verlet's leapfrog and reads the current density under
    the symplectic scheme (plugins/diffusion.py)."""
    from sphframe.simulation import Simulation

    lagged = Simulation.build(config("scene=still_tank", "method=traditional", "correction=[diffusion]"))
    current = Simulation.build(config("scene=still_tank", "method=traditional", "correction=[diffusion]",
                                      "integrator=symplectic"))
    assert "rho_old" in lagged.graph.get("forces").reads
    assert "rho_old" not in current.graph.get("forces").reads
    term = [t for t in current.graph.get("forces").terms if t.name.startswith("density_diffusion")][0]
    assert "rho_j - rho_i" in term.pair and "rho_old" not in term.pair


def test_scenes_with_verlet_settings_take_the_symplectic_integrator(config) -> None:
    """The viscous scenes choose verlet with Euler resets from the integrator group (verlet_euler1,
    verlet_euler5), so integrator=symplectic replaces it rather than meeting a parameter it lacks."""
    assert config("scene=standing_wave")["integrator"]["euler_every"] == 5
    assert config("scene=couette")["integrator"]["euler_every"] == 1
    assert config("scene=poiseuille", "integrator.euler_every=3")["integrator"]["euler_every"] == 3
    for scene in ("standing_wave", "couette", "poiseuille"):
        assert config(f"scene={scene}", "integrator=symplectic")["integrator"]["name"] == "symplectic"


# ------------------------------------------------------------------------------------------ SPH


@pytest.fixture(scope="module")
def still_tank(tmp_path_factory):
    from conftest import run_scene

    return run_scene(tmp_path_factory.mktemp("still_symplectic"), "scene=still_tank", "method=improved",
                     "integrator=symplectic", "run.t_end=1.0", "scene.output_dt=0.1")


def test_still_tank_stays_hydrostatic_with_the_symplectic_scheme(still_tank) -> None:
    """Water at rest, improved method, symplectic scheme: p = rho0 g (d - y) (the headline metric of
    tests/test_still_tank.py, RMS below 1 % of rho0 g d deeper than 3 dx; measured 0.0026), the fluid at
    rest (|v| < 0.01 m/s; measured 0.0010), mass exact, the time advanced to t_end in steps of the
    same adaptive dt."""
    sim, ds = still_tank
    assert ds.attrs["error_hydrostatic_rms"] < 0.01
    fluid = ds.kind.values == 0
    speed = np.hypot(ds.u.values[-1, fluid], ds.v.values[-1, fluid])
    assert speed.max() < 0.01
    assert float(ds.time.values[-1]) == pytest.approx(1.0, abs=1e-9)
    f = sim.state.fields
    assert f["m"][f["kind"] == 0].sum() == pytest.approx(1000.0 * 0.5 * 0.2, rel=1e-12)  # W x d


def couette_error(tmp_path, integrator: str, viscous_factor: float) -> float:
    from conftest import run_scene

    _, ds = run_scene(tmp_path / f"{integrator}_{viscous_factor}", "scene=couette", "method=traditional",
                      f"integrator={integrator}", "run.dx=5e-5", f"integrator.viscous_factor={viscous_factor}")
    return float(ds.attrs["error_couette"])


def test_couette_is_converged_in_time_without_euler_resets(tmp_path) -> None:
    """Couette start-up against the series of Morris, Fox & Zhu 1997 (tests/test_couette.py), L/20, where
    the time step is the viscous limit C_v h^2 / nu. The symplectic scheme, with no Euler resets, is
    converged in time: halving C_v moves the error by 0.2 % of itself (measured 0.001828 -> 0.001824; RMS
    over U, all rows and reference times). The Verlet leapfrog needs an Euler step every step here
    (verlet_euler1: forward Euler), whose first-order time error partly cancels the spatial one: 0.001015
    at C_v = 0.125, rising to 0.001620 at C_v = 0.03125 as dt shrinks, towards the symplectic value. So
    the lower error of verlet_euler1 at the scene's dt is a cancellation, not accuracy."""
    symplectic = couette_error(tmp_path, "symplectic", 0.125)
    assert symplectic < 0.0025
    assert couette_error(tmp_path, "symplectic", 0.0625) == pytest.approx(symplectic, rel=0.01)
    euler_coarse = couette_error(tmp_path, "verlet_euler1", 0.125)
    euler_fine = couette_error(tmp_path, "verlet_euler1", 0.03125)
    assert euler_coarse < euler_fine < symplectic
    assert symplectic - euler_fine < 0.5 * (symplectic - euler_coarse)
