"""The paper's cases at full resolution (slow: 8-19 minutes per run on 2 cores in session 10; run with
``python -m pytest -m slow``).

Reference: Liu, Zhou & Shao 2014, section 4 (REFERENCE.md section 1): with the 95 mm centre baffle
the case-1 sloshing is strongly damped and P2 becomes a single smooth peak per period; case 2
(T = 1.112 s, h/H = 0.61) is violent, with a much larger P2 than case 1.
"""
from __future__ import annotations

import pytest
import xarray as xr

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from conftest import run_scene

    return {scene: run_scene(tmp_path_factory.mktemp(scene), f"scene={scene}", "method=improved")[1]
            for scene in ("case1", "case1_baffle", "case2")}


def late(ds: xr.Dataset, var: str, t0: float = 1.5) -> xr.DataArray:
    return ds[var].sel(probe_time=slice(t0, None))


def gauge_swing(ds: xr.Dataset) -> float:
    """Free-surface swing (max - min) after 1.5 s, averaged over the gauges (m)."""
    g = late(ds, "gauge_elevation")
    return float((g.max("probe_time") - g.min("probe_time")).mean())


def test_baffle_damps_the_sloshing(runs) -> None:
    """Free-surface swing at both gauges after the first period: at most 60 % of the case without baffle.
    Measured (improved, dx = 2.88 mm, session 4): 0.086 m with the baffle against 0.192 m without (ratio
    0.45). With the session-2 wall (r_c = 1.5 dx, k = 0.01, dummy pressure floored at 0) it was 0.152
    against 0.191 m (0.79), and this was a strict expected failure."""
    assert gauge_swing(runs["case1_baffle"]) < 0.6 * gauge_swing(runs["case1"])


def test_baffle_lowers_the_p2_peak(runs) -> None:
    """Liu, Zhou & Shao 2014, section 4: with the baffle P2 is 'greatly reduced'; read here as at most half
    the peak without it, after the first period. Measured (improved): 665 against 4 231 Pa at dx = 2.88 mm
    (session 10, ratio 0.16; sessions 4 and 8: 0.20 and 0.19), 678 against 2 955 Pa at 5 mm (session 14,
    0.23)."""
    plain, baffle = (late(runs[k], "probe_pressure").sel(probe="P2") for k in ("case1", "case1_baffle"))
    assert float(baffle.max()) < 0.5 * float(plain.max())


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="measured at dx = 2.88 mm (session 10): case-2 P2 amplitude 1 421 Pa against 3 618 Pa "
                   "for case 1, whose P2 is dominated by impact spikes (at 4 mm: 1 599 against 4 522 Pa; "
                   "at 5 mm, session 14: 1 929 against 2 365 Pa)")
def test_case2_p2_is_much_larger_than_case1(runs) -> None:
    """P2 amplitude (peak minus mean) in case 2 at least twice that of case 1 (paper: 'much larger').
    Strict: it reports the day it holds. Other readings of 'much larger', measured on session 14's
    5 mm runs, not asserted: P2's time mean with dry samples as 0 Pa is 3.8 times case 1's (1 028
    against 270 Pa: case 2's P2 sits 124 mm under the still surface, case 1's 15 mm, dry 54 % of the
    time), and the peak of its 50 ms running mean 1.7 times (2 249 against 1 293 Pa)."""
    amp = lambda ds: float((late(ds, "probe_pressure").sel(probe="P2") - late(ds, "probe_pressure").sel(probe="P2").mean()).max())
    assert amp(runs["case2"]) > 2.0 * amp(runs["case1"])


@pytest.mark.parametrize("scene", ["case1", "case1_baffle", "case2"])
def test_full_runs_stay_contained_and_finite(runs, scene: str) -> None:
    """Every frame of the paper's three runs: finite, inside the wall line and out of the baffle, density
    within the stability band (tests/test_stability.py: assert_contained), to the scenes' t_end."""
    from test_stability import assert_contained

    ds = runs[scene]
    assert_contained(ds, 1000.0)
    assert float(ds.time[-1]) == pytest.approx(4.6)


def baffle_swing_ratio(plain: xr.Dataset, baffle: xr.Dataset) -> float:
    """Mean free-surface swing at the gauges after 1.5 s with the baffle over that without it."""
    return gauge_swing(baffle) / gauge_swing(plain)


# the time steps of the continuity runs: the preset's CFL number and 5 % either side of it
CONTINUITY_CFLS = (0.19, 0.2, 0.21)


@pytest.fixture(scope="module")
def continuity_runs(tmp_path_factory):
    """Case 1 with and without the baffle at dx = 5 mm, improved, with the corrected (the preset) and
    the plain continuity equation, and the preset with particle shifting and the spray floor
    (method=improved_shifting), each at three time steps: ``integrator.cfl`` = 0.19, 0.2 (the preset's)
    and 0.21. Eighteen runs, about 3.5 min each on two threads in session 19, 5 min on one thread in
    session 21, 2.3-3 min on one thread in session 23."""
    from conftest import run_scene

    settings = {"corrected": ["method=improved"],
                "plain": ["method=improved", "correction.kgc.continuity=false"],
                "shifting": ["method=improved_shifting"]}
    return {(scene, name, cfl): run_scene(tmp_path_factory.mktemp(f"{scene}_{name}_cfl{cfl}"), f"scene={scene}",
                                          "run.dx=0.005", f"integrator.cfl={cfl}", *extra)[1]
            for scene in ("case1", "case1_baffle") for name, extra in settings.items() for cfl in CONTINUITY_CFLS}


def continuity_ratios(continuity_runs, name: str) -> list[float]:
    """The baffle's swing ratio with the continuity equation ``name``, one per time step."""
    return [baffle_swing_ratio(continuity_runs["case1", name, cfl], continuity_runs["case1_baffle", name, cfl])
            for cfl in CONTINUITY_CFLS]


def test_the_baffle_damps_the_sloshing_with_the_preset_at_5_mm(continuity_runs) -> None:
    """Liu, Zhou & Shao 2014, section 4: with the baffle the sloshing is strongly damped; at dx = 5 mm with
    the preset (KGC-corrected continuity) the swing ratio is below 0.6 as at full resolution, at each of
    the three time steps. Measured in session 19: 0.466 / 0.478 / 0.453 at cfl = 0.19 / 0.2 / 0.21
    (0.478: 0.0898 against 0.1878 m; 0.48 in sessions 14-15), and 0.481 at dx = 4.5 mm."""
    assert max(continuity_ratios(continuity_runs, "corrected")) < 0.6


def test_the_preset_s_baffle_damping_does_not_hang_on_the_time_step(continuity_runs) -> None:
    """A 5 % change of the time step moves these impact-driven runs about as much as a rounding-level
    change does (the probe histories after 0.5 s by about half their standard deviation;
    docs/stability.md and docs/speed.md).
    The baffle's swing ratio with the corrected equation moves less than half as much over the three
    steps as the plain equation's. Measured in session 19: corrected 0.453-0.478 (range 0.025), plain
    0.528-0.714 (range 0.186); without the baffle both swing 0.188-0.191 m."""
    spread = lambda r: max(r) - min(r)
    assert spread(continuity_ratios(continuity_runs, "corrected")) < 0.5 * spread(continuity_ratios(continuity_runs, "plain"))


def test_the_baffle_damps_less_with_the_plain_continuity_equation(continuity_runs) -> None:
    """Why the improved preset keeps the KGC-corrected continuity equation although the plain one keeps
    the particles from pairing at the walls (tests/test_stability.py): over the three time steps the
    baffle damps the sloshing less with the plain one, on average, than with the corrected one at any
    step. Measured in session 19: plain 0.651 / 0.528 / 0.714 at cfl = 0.19 / 0.2 / 0.21 (mean 0.631),
    corrected at most 0.478. One run per equation does not decide it: session 14-15 measured plain 0.71,
    session 18, after session 17's rounding-level change, 0.53 (this module asserted plain > 0.6 on that
    one run, and session 18 made it an expected failure)."""
    plain = continuity_ratios(continuity_runs, "plain")
    assert sum(plain) / len(plain) > max(continuity_ratios(continuity_runs, "corrected"))


def test_particle_shifting_keeps_the_preset_s_baffle_damping(continuity_runs) -> None:
    """Particle shifting (Lind et al. 2012, Skillen et al. 2013; docs/stability.md) and the spray
    floor are there to keep the corrected equation's particles from pairing at the walls and its drops
    inside the density band, not to change the flow: with it the
    baffle damps the sloshing as the preset does (Liu, Zhou & Shao 2014, section 4: ratio below 0.6 at
    every step; the mean over the three steps within 0.05 of the preset's, under a third of the 0.165
    between the preset's and the plain equation's means in session 19), and the damping hangs less on
    the time step than the plain equation's (spread under half of it). Measured in session 21, shifting
    alone: 0.468 / 0.461 / 0.465 at cfl = 0.19 / 0.2 / 0.21 (0.0878 against 0.1905 m at 0.2), spread
    0.007; in session 23 with the spray floor too (method=improved_shifting now), six runs of the same
    settings outside pytest: 0.454 / 0.453 / 0.468 (0.0860 against 0.1898 m at 0.2), spread 0.015; the
    preset's mean 0.466, spread 0.025 (session 19)."""
    spread = lambda r: max(r) - min(r)
    mean = lambda r: sum(r) / len(r)
    shifted = continuity_ratios(continuity_runs, "shifting")
    assert max(shifted) < 0.6
    assert abs(mean(shifted) - mean(continuity_ratios(continuity_runs, "corrected"))) < 0.05
    assert spread(shifted) < 0.5 * spread(continuity_ratios(continuity_runs, "plain"))
