"""How long a step each scheme holds: the Courant number C = dt c0 / h up to which each integrator and
kernel holds water at rest, and the guard's hint when a run's step is above it.

Reference: the acoustic CFL condition dt <= C h / c0 of weakly compressible SPH (Monaghan 1992, Annu.
Rev. Astron. Astrophys. 30:543; REFERENCE.md section 2), whose bound C depends on the scheme: a leapfrog
is neutral for an undamped sound wave up to its stability limit, while the symplectic scheme's rho-v
coupling is the explicit midpoint rule, which amplifies an undamped mode by sqrt(1 + z^4 / 4) per step
(z = omega dt) and so holds a smaller C (plugins/integrators.py, Symplectic).

Measured in session 51 (``Integrator.held_courant``, docs/stability.md "How long a step each scheme
holds"): scene=still_tank at dx = 10 mm (h = 1.2 dx, c0 = 19.81 m/s), integrator.cfl = C in steps of
0.05 from 0.25, 4 s each; a scheme "holds" C when the guard (energy, density band, containment) passes
all 4 s, and every scheme held its bound and stopped on the energy guard 0.05 above it:

    integrator  kernel          traditional  improved
    verlet      cubic_spline    0.55         0.7
    verlet      wendland_c2     0.4          0.65
    verlet      quintic_spline  0.45         0.8 (the largest tried; it held)
    symplectic  cubic_spline    0.3          0.4
    symplectic  wendland_c2     0.3          0.4
    symplectic  quintic_spline  0.35         0.5

Neither side of the default suite's two checks is marginal: at its entry each scheme held the still tank
for 12 s (Verlet 0.55, symplectic 0.3), and 0.05 above it the guard stopped it at t = 1.2 s (Verlet) and
1.9 s (symplectic), well within the 4 s.

The default integrator.cfl = 0.2 is below every entry. The default suite checks the cubic spline with
traditional SPH (the baseline); the whole table runs with ``python -m pytest -m slow tests/test_courant.py``.
"""
from __future__ import annotations

import pytest

from sphframe import registry
from sphframe.guard import SimulationError

SCHEMES = ("verlet", "symplectic")
KERNELS = ("cubic_spline", "wendland_c2", "quintic_spline")
METHODS = ("traditional", "improved")
HELD_TO_THE_LARGEST_TRIED = {("verlet", "quintic_spline", "improved")}


def held(scheme: str, kernel: str, method: str) -> float:
    return registry.get("integrator", scheme).held_courant[kernel][METHODS.index(method)]


def run_still_tank(config, scheme: str, kernel: str, method: str, courant: float):
    from sphframe import runner

    cfg = config("scene=still_tank", f"method={method}", f"kernel={kernel}", f"integrator={scheme}",
                 f"integrator.cfl={courant:g}", "run.t_end=4", "run.output=false", "run.progress=false")
    return runner.run(cfg, "unused", log=lambda s: None)


def check_the_bound(config, scheme: str, kernel: str, method: str) -> None:
    """The scheme holds the still tank for 4 s at its measured C, and 0.05 above it the guard stops the
    run on the energy check with the integrator's hint naming that C."""
    bound = held(scheme, kernel, method)
    sim = run_still_tank(config, scheme, kernel, method, bound)
    assert sim.state.t == pytest.approx(4.0)
    if (scheme, kernel, method) in HELD_TO_THE_LARGEST_TRIED:
        return
    with pytest.raises(SimulationError) as info:
        run_still_tank(config, scheme, kernel, method, bound + 0.05)
    msg = str(info.value)
    traditional = held(scheme, kernel, "traditional")
    assert msg.startswith("stability guard: energy grew: "), msg
    assert (f"Hint: the step's Courant number dt c0 / h is {bound + 0.05:.3g} (integrator.cfl = {bound + 0.05:g}, "
            f"h = 0.012 m, c0 = 19.81 m/s), above {traditional:g}, the largest at which integrator {scheme!r} with "
            f"kernel {kernel!r} held the still tank at rest for 4 s with traditional SPH") in msg, msg
    assert f"integrator.cfl <= {traditional:g} stays below it" in msg


@pytest.mark.parametrize("scheme", SCHEMES)
def test_each_scheme_holds_its_measured_courant_number_and_no_more(config, scheme: str) -> None:
    check_the_bound(config, scheme, "cubic_spline", "traditional")


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_whole_table_of_held_courant_numbers(config, scheme: str, kernel: str, method: str) -> None:
    check_the_bound(config, scheme, kernel, method)


def test_the_default_step_is_below_every_measured_bound() -> None:
    """integrator.cfl's default, 0.2, is below the least entry of the table (0.3): the margin every
    shipped scene runs with."""
    for scheme in SCHEMES:
        cls = registry.get("integrator", scheme)
        default = next(p.default for p in cls.params if p.name == "cfl")
        assert default < min(min(pair) for pair in cls.held_courant.values())


def test_a_fixed_step_above_the_bound_is_named_with_one_that_fits(config, tmp_path) -> None:
    """dt = 2 ms in the still tank is C = 2e-3 x 19.81 / 0.012 = 3.3, six times Verlet's 0.55 with the cubic
    spline: the hint names the fixed step and the largest one within the bound, 0.55 h / c0 = 0.333 ms."""
    from sphframe import runner

    with pytest.raises(SimulationError) as info:
        runner.run(config("scene=still_tank", "integrator.dt_fixed=0.002", "run.t_end=1", "run.output=false",
                          "run.progress=false"), "unused", log=lambda s: None)
    assert str(info.value).endswith(
        "Hint: the step's Courant number dt c0 / h is 3.3 (integrator.dt_fixed = 0.002 s, h = 0.012 m, c0 = 19.81 "
        "m/s), above 0.55, the largest at which integrator 'verlet' with kernel 'cubic_spline' held the still tank "
        "at rest for 4 s with traditional SPH (0.7 with improved SPH; docs/stability.md); integrator.dt_fixed <= "
        "0.000333 s stays below it")


def test_a_step_within_the_bound_gets_no_such_hint(config) -> None:
    """At C = 0.55 (Verlet, cubic spline) the integrator has nothing to say, whatever stopped the run."""
    from sphframe.guard import Violation
    from sphframe.simulation import Simulation

    sim = Simulation.build(config("scene=still_tank", "integrator.cfl=0.55", "run.output=false"))
    sim.prepare()
    assert "Courant" not in sim.guard.describe(Violation("density out of band", -1, 0, 0.0), "sim.nc")


def test_explain_gives_the_step_s_courant_number_and_the_bounds(config) -> None:
    """explain=true tells how the step is set, its Courant number and the table's entries for the run's
    scheme and kernel: the adaptive step's C_cfl, and a fixed step's dt c0 / h (1e-4 s x 19.81 / 0.012)."""
    from sphframe.simulation import Simulation

    adaptive = Simulation.build(config("scene=still_tank", "run.output=false")).graph.explain()
    assert ("next adaptive dt, Courant number dt c0 / h <= 0.2 (integrator.cfl = 0.2); with kernel 'cubic_spline' "
            "this scheme held the still tank to 0.55 (traditional) and 0.7 (improved; docs/stability.md)") in adaptive
    fixed = Simulation.build(config("scene=still_tank", "integrator=symplectic", "integrator.dt_fixed=1e-4",
                                    "kernel=wendland_c2", "run.output=false")).graph.explain()
    assert ("fixed dt, Courant number dt c0 / h = 0.165 (integrator.dt_fixed = 0.0001 s); with kernel 'wendland_c2' "
            "this scheme held the still tank to 0.3 (traditional) and 0.4 (improved; docs/stability.md)") in fixed
