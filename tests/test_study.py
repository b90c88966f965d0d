"""``sphframe-study accuracy --quick``: every variant runs and gets a finite error; the table, the
netCDF and the convergence orders come out of one call (issue 5)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from sphframe import study


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    ds = study.run_study(str(out), quick=True, log=lambda s: None)
    return out, ds


def test_every_variant_gets_a_finite_error_on_every_quick_scene(quick) -> None:
    """Every variant that applies runs to a finite error. The quick scenes have a free surface and only
    Monaghan's artificial viscosity, so the confined-only variants (the summation density's mean needs
    full supports) and the viscous-form ones (the stress form would replace the artificial viscosity)
    are not run there, and say why."""
    out, ds = quick
    assert list(ds.variant.values) == list(study.VARIANTS)
    assert all(study.has_free_surface(str(s)) and not study.has_physical_viscosity(str(s)) for s in ds.scene.values)
    confined = [str(v) for v in ds.variant.values if study.needs_full_supports(str(v))]
    viscous = [str(v) for v in ds.variant.values if study.replaces_physical_viscosity(str(v))]
    assert confined and viscous
    free = ds.sel(variant=[v for v in ds.variant.values if v not in confined + viscous])
    assert (free.status.values == "complete").all()
    assert np.isfinite(free.error.values).all()
    assert (free.wall_seconds.values > 0).all() and (free.particle_steps_per_s.values > 0).all()
    assert (ds.sel(variant=confined).status.values == "free surface").all()
    assert (ds.sel(variant=viscous).status.values == "no physical viscosity").all()
    stored = xr.open_dataset(out / "study.nc")
    np.testing.assert_array_equal(stored.error.values, ds.error.values)
    table = (out / "study.md").read_text()
    assert f"Wall times measured on {stored.attrs['machine_cpu']}, {stored.attrs['machine_cores']} cores." in table
    for variant in study.VARIANTS:
        assert f"| {variant} |" in table


def test_quick_errors_are_within_the_references_tolerances(quick) -> None:
    """The errors themselves, against the references the scenes' own tests use: the surge front's mean
    error of every variant that runs with a free surface below the 20 % that tests/test_dam_break.py
    allows its largest error (Martin & Moyce 1952; measured 2.9-6.7 % at these coarse dx), and the improved method's hydrostatic RMS
    (p = rho0 g (d - y)) below 1 % of rho0 g d: the headline, averaged over the frames of 0.25-0.5 s, measured
    0.36 % and 0.32 % at the quick 25 and 20 mm, traditional SPH 1.09 % and 1.94 % (session 47; the last frame
    alone, session 28: 0.18 % and 0.25 %, traditional 1.3 % and 2.0 %); tests/test_still_tank.py asserts 0.4 %
    at 10 mm."""
    _, ds = quick
    free_surface_variants = [v for v in ds.variant.values  # the others are not run there
                             if study.applies(study.SCENES["dam_break"], str(v))]
    assert (ds.error.sel(scene="dam_break", variant=free_surface_variants).values < 0.20).all()
    assert (ds.error.sel(scene="still_tank", variant="improved").values < 0.01).all()


def test_improved_hydrostatic_error_is_below_traditional(quick) -> None:
    """Hydrostatics p = rho0 g (d - y) on the still tank, at each quick resolution."""
    _, ds = quick
    err = ds.error.sel(scene="still_tank")
    assert (err.sel(variant="improved").values < err.sel(variant="traditional").values).all()


def test_which_variants_need_a_box_the_water_fills_comes_from_the_configs() -> None:
    """The study reads from the composed configs, by the build's own rule (sphframe.configure.free_surface
    and the corrections' needs_full_supports), which members it runs: only method=improved_confined
    selects a correction a free surface refuses (summation_mean), and only the channels and the cavity
    are full (fill ratio 1, no column, no wave, a closed top or walls on both sides)."""
    assert [v for v in study.VARIANTS if study.needs_full_supports(v)] == ["improved/confined"]
    assert [s for s in study.SCENES if not study.has_free_surface(s)] == ["poiseuille", "couette", "cavity"]
    assert not study.applies(study.SCENES["dam_break"], "improved/confined")
    assert study.applies(study.SCENES["cavity"], "improved/confined") and study.applies(study.SCENES["dam_break"],
                                                                                         "improved")


def test_which_variants_need_a_physical_viscosity_comes_from_the_configs() -> None:
    """The viscous-form variants (``viscosity=stress``, whose plugin ``carries_nu``, and their kernel-width
    partners) run only in the scenes whose own viscous term is the fluid's nu: the standing wave, the two
    channels and the cavity. The others have Monaghan's artificial viscosity alone, which the stress form
    (alpha 0 by default) would remove."""
    assert [v for v in study.VARIANTS if study.replaces_physical_viscosity(v)] == \
        ["traditional/wide", "traditional/stress", "traditional/wide_stress", "improved/stress", "improved/wide",
         "improved/wide_stress"]
    assert [s for s in study.SCENES if study.has_physical_viscosity(s)] == \
        ["standing_wave", "poiseuille", "couette", "cavity"]
    assert study.not_applicable(study.SCENES["dam_break"], "traditional/stress") == "no physical viscosity"
    assert study.not_applicable(study.SCENES["standing_wave"], "traditional/wide_stress") == ""
    assert study.not_applicable(study.SCENES["standing_wave"], "improved/confined") == "free surface"


def test_a_member_whose_config_is_refused_says_so(tmp_path) -> None:
    """A member the config check refuses before any compute is recorded as "refused", not as "not run":
    Couette's periodic box (L = 1 mm) is shorter than three supports of the wide kernel (h = 2 dx) at
    the study's coarse dx = L/10."""
    scene = study.SCENES["couette"]
    folder = study.member_dir(str(tmp_path), "couette", "traditional/wide", 1e-4)
    why = study.run_member(study.member_overrides(scene, "traditional/wide", 1e-4, False, 1), folder,
                           log=lambda s: None)
    assert why.startswith("refused: ") and "geometry.length = 0.001" in why, why
    # collect reads the refusal from the member's folder, so a later --collect-only still says so
    ds = study.collect(str(tmp_path), [scene], ["traditional/wide"])
    assert list(ds.status.values[0, 0]) == ["refused", "not run", "not run"]
    assert "| traditional/wide | refused | not run | not run |" in study.markdown(ds)
    assert "geometry.length = 0.001" in open(f"{folder}/{study.REFUSED_FILE}").read()


def test_order_is_the_log_log_slope() -> None:
    dx = np.array([0.04, 0.02, 0.01])
    assert study.convergence_order(dx, 3.0 * dx**2) == pytest.approx(2.0)
    assert math.isnan(study.convergence_order(dx, np.array([np.nan, np.nan, 1.0])))


def test_the_pareto_front_keeps_the_members_nothing_beats_on_both() -> None:
    """The Pareto front of error against time (fastest first): a member stays unless another is as fast
    or faster and as accurate or more, and better at one. Here the 3 s member is beaten by the 2 s one
    (0.1 < 0.3), the second 4 s member by the first (same time, 0.05 < 0.08), and the nan member is
    not a result."""
    seconds = np.array([1.0, 2.0, 3.0, 4.0, 4.0, 8.0, np.nan])
    error = np.array([0.5, 0.1, 0.3, 0.05, 0.08, 0.01, 0.001])
    assert list(study.pareto_front(seconds, error)) == [0, 1, 3, 5]
    assert list(study.pareto_front(np.array([1.0, 1.0]), np.array([0.2, 0.2]))) == [0]


def test_the_quick_study_names_its_front_and_its_costs(quick) -> None:
    """Every scene's table is followed by its Pareto front, and every variant with a base by its median
    time per particle-step over that base's, both from the run's own members."""
    _, ds = quick
    s = ds.sel(scene="still_tank")
    front = study.scene_front(s)
    assert front, "a scene with complete members has a front"
    times = [float(s.wall_seconds.sel(variant=v, level=k)) for v, k in front]
    errors = [float(s.error.sel(variant=v, level=k)) for v, k in front]
    assert times == sorted(times) and errors == sorted(errors, reverse=True)
    fastest = np.nanmin(np.where(s.status.values == "complete", s.wall_seconds.values, np.nan))
    assert times[0] == fastest
    ratios = study.cost_ratios(ds, min_seconds=0.0)  # the quick members step for well under a second
    base, med, low, high, n = ratios["improved"]
    by_hand = (ds.particle_steps_per_s.sel(variant="traditional") / ds.particle_steps_per_s.sel(variant="improved")).values
    assert base == "traditional" and n == 4
    assert (med, low, high) == pytest.approx((np.median(by_hand), by_hand.min(), by_hand.max()))
    assert study.cost_ratios(ds, min_seconds=1e9) == {}
    assert "improved/stress" not in ratios  # no member of it ran: no physical viscosity in these scenes
    assert ratios["improved/wendland"][0] == "improved" and ratios["+kgc"][0] == "traditional"
    text = study.markdown(ds)
    assert text.count("Pareto front, fastest first") == len(ds.scene)


def test_collect_only_runs_nothing_and_gives_the_same_tables(quick, monkeypatch, tmp_path) -> None:
    """``--collect-only`` rebuilds study.nc, study.md and pareto.png from the members on disk: no member
    runs, and every status, error and cost is the run's own."""
    out, ds = quick
    ran = []
    monkeypatch.setattr(study, "run_member", lambda *a, **k: ran.append(a) or "")
    again = study.run_study(str(out), quick=True, log=lambda s: None, collect_only=True)
    assert ran == []
    assert (again.status.values == ds.status.values).all()
    np.testing.assert_array_equal(again.error.values, ds.error.values)
    np.testing.assert_array_equal(again.wall_seconds.values, ds.wall_seconds.values)
    assert study.markdown(again) == study.markdown(ds)
    assert again.attrs["study_seconds"] == ds.attrs["study_seconds"]  # the run's time, not the collect's


def test_a_complete_member_is_not_run_again(quick, monkeypatch) -> None:
    out, _ = quick
    ran = []
    monkeypatch.setattr(study, "run_member", lambda *a, **k: ran.append(a) or "")
    study.run_study(str(out), quick=True, log=lambda s: None)
    assert ran == []


def test_improved_converges_at_least_as_fast_on_the_smooth_viscous_case(tmp_path) -> None:
    """Poiseuille start-up against the series of Morris, Fox & Zhu 1997 at L/10, L/20, L/40 (the full
    study's resolutions). Measured (session 24): both 1.67, with errors equal to three digits (0.99 %,
    0.31 %, 0.097 %), since the flow has no pressure gradient for KGC to correct and both walls enter
    the viscous sum alike, at the extrapolated no-slip velocity (with the walls' own velocity, before
    session 24: first order, 0.97, 9.6 % to 2.5 %)."""
    ds = study.run_study(str(tmp_path), scenes=["poiseuille"], variants=["traditional", "improved"],
                         log=lambda s: None)
    order = ds.order.sel(scene="poiseuille")
    assert float(order.sel(variant="improved")) >= float(order.sel(variant="traditional")) - 1e-2
    assert float(order.sel(variant="traditional")) > 1.5
    assert (ds.error.sel(scene="poiseuille").values < 0.012).all()


def test_pareto_axes_are_labelled_in_plain_numbers_at_1_2_3_5() -> None:
    """The Pareto figure's log axes: plain numbers at the decades and their 2s, 3s and 5s, nothing at the
    other minor ticks (which, in 10^x form on a sub-decade axis, overlapped in session 18's figure)."""
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    study._plain_log_labels(ax.xaxis)
    label = ax.xaxis.get_minor_formatter()
    assert [label(v, 0) for v in (0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 20.0, 30.0, 60.0)] == \
        ["0.1", "0.2", "0.3", "", "0.5", "", "1", "20", "30", ""]
    assert ax.xaxis.get_major_formatter()(100.0, 0) == "100"
    plt.close(fig)


def test_timing_rounds_keep_each_member_s_least_time(tmp_path, monkeypatch) -> None:
    """``--rounds 2``: after the members ran, each complete one runs once more in a scratch folder (then
    removed) for its time only. The rerun takes the member's steps (the run is deterministic), the table's
    time is the least of the two, the errors are the member's own, and a study run again with the same
    rounds times nothing more."""
    import json
    import os

    ds = study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"],
                         log=lambda s: None, rounds=2)
    level = {"scene": "still_tank", "variant": "traditional"}
    for k, dx in enumerate(study.SCENES["still_tank"].quick_dx):
        folder = study.member_dir(str(tmp_path), "still_tank", "traditional", dx)
        assert not os.path.exists(os.path.join(folder, study.TIMING_SCRATCH))
        with xr.open_dataset(os.path.join(folder, "sim.nc")) as member:
            first, steps = float(member.attrs["cost_seconds"]), float(member.attrs["cost_steps"])
            error = float(member.attrs[f"error_{study.SCENES['still_tank'].metric}"])
        with open(os.path.join(folder, study.TIMING_FILE)) as fh:
            (again,) = json.load(fh)
        assert again["steps"] == steps
        cell = ds.sel(level=k, **level)
        assert float(cell.timing_rounds) == 2
        assert float(cell.wall_seconds) == min(first, again["seconds"])
        assert float(cell.error) == error
    assert "least of the member's 2 timed runs" in study.markdown(ds)

    def no_more(*args, **kwargs):
        raise AssertionError("a member already timed twice was timed again")

    monkeypatch.setattr(study, "time_member", no_more)
    study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"],
                    log=lambda s: None, rounds=2)
    with pytest.raises(SystemExit):
        study.main(["accuracy", "--out", str(tmp_path), "--rounds", "0"])


def test_a_negative_thread_count_stops_the_study_before_any_member(tmp_path, capsys) -> None:
    """--threads -2 ran the whole study on every core (session 50's search of the commands' flags)."""
    from sphframe import study

    with pytest.raises(SystemExit) as info:
        study.main(["accuracy", "--quick", "--out", str(tmp_path), "--threads", "-2"])
    assert info.value.code == 2 and "--threads = -2; allowed: 0 (all cores) or more" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


C0X2 = {"traditional/c0x2": ["method=traditional", "eos.c0_factor=20"]}


def test_an_own_variant_runs_with_the_built_in_ones_and_is_recorded(tmp_path) -> None:
    """``--variant NAME OVERRIDE...``: a variant of the user's own runs beside the chosen built-in ones,
    into its own member folders, and the study's folder records it, so that ``--collect-only`` there
    tables it again. Its physics: twice the speed of sound halves the acoustic time step
    dt = C_cfl h / (c0 + |v|max) (Monaghan 1992; plugins/integrators.py), and water at rest has
    |v|max << c0, so the member takes twice the steps (1.9-2.05x, the force limit and the last step
    aside)."""
    import json

    ds = study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"],
                         log=lambda s: None, own_variants=C0X2)
    assert list(ds.variant.values) == ["traditional", "traditional/c0x2"]
    assert (ds.status.values == "complete").all()
    steps = ds.steps.sel(scene="still_tank")
    ratio = (steps.sel(variant="traditional/c0x2") / steps.sel(variant="traditional")).values
    assert ((ratio > 1.9) & (ratio < 2.05)).all(), ratio
    assert "traditional/c0x2: method=traditional eos.c0_factor=20" in ds.attrs["variants"]
    assert json.loads((tmp_path / study.OWN_VARIANTS_FILE).read_text()) == C0X2
    assert "| traditional/c0x2 |" in (tmp_path / "study.md").read_text()
    again = study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], log=lambda s: None, collect_only=True)
    assert list(again.variant.values) == [*study.VARIANTS, "traditional/c0x2"]
    np.testing.assert_array_equal(again.error.sel(variant="traditional/c0x2").values,
                                  ds.error.sel(variant="traditional/c0x2").values)


OWN_VARIANT_ERRORS = [
    # (name, overrides, expected message): each stops before any compute
    ("improved", ["method=improved"], r"--variant improved is a built-in variant's name; allowed: a name of your own"),
    ("../up", ["method=improved"], r"--variant '../up' is not a variant name; allowed: letters, digits and _ \+ - \. /"),
    ("mine", [], r"--variant mine has no overrides"),
    ("mine", ["method=improved", "run.dx=0.01"], r"--variant mine: run.dx=0.01 sets a key the study sets for each "
                                                 r"member; allowed: overrides of anything but scene, run.dx"),
    ("mine", ["method=improved", "eos.c0factor=20"], r"eos.c0factor = 20 is not a key of eos 'tait'; .*"
                                                     r"closest match: 'c0_factor'"),
    ("traditional/c0x2", ["method=traditional", "eos.c0_factor=40"],
     r"--variant traditional/c0x2 = method=traditional eos.c0_factor=40 differs from its definition in .*"
     r"variants.json: method=traditional eos.c0_factor=20, which its members there were run with"),
]


@pytest.mark.parametrize("name,overrides,message", OWN_VARIANT_ERRORS, ids=[e[2][:40] for e in OWN_VARIANT_ERRORS])
def test_a_wrong_own_variant_stops_before_any_compute(tmp_path, monkeypatch, name, overrides, message) -> None:
    from sphframe.registry import ConfigError

    (tmp_path / study.OWN_VARIANTS_FILE).write_text('{"traditional/c0x2": ["method=traditional", "eos.c0_factor=20"]}')

    def no_compute(*args, **kwargs):
        raise AssertionError("a member ran")

    monkeypatch.setattr(study, "run_member", no_compute)
    with pytest.raises(ConfigError, match=message):
        study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"],
                        log=lambda s: None, own_variants={name: overrides})
    with pytest.raises(ConfigError, match=r"--variants mine2 is not a variant; allowed: traditional, .*, "
                                          r"traditional/c0x2 \(built-in, and the own ones of"):
        study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["mine2"], log=lambda s: None)


def test_the_command_takes_own_variants(tmp_path, monkeypatch) -> None:
    """``sphframe-study accuracy --variant NAME OVERRIDE... --variant ...`` hands each to run_study; a name
    given twice, or a wrong one, stops with the usage (exit 2)."""
    seen = {}

    def fake_run_study(out, **kwargs):
        seen.update(kwargs)
        raise SystemExit(0)

    monkeypatch.setattr(study, "run_study", fake_run_study)
    with pytest.raises(SystemExit):
        study.main(["accuracy", "--out", str(tmp_path), "--variants", "improved", "--variant", "improved/c0x2",
                    "method=improved", "eos.c0_factor=20", "--variant", "mine", "kernel=wendland_c2"])
    assert seen["own_variants"] == {"improved/c0x2": ["method=improved", "eos.c0_factor=20"],
                                    "mine": ["kernel=wendland_c2"]}
    assert seen["variants"] == ["improved"]
    with pytest.raises(SystemExit) as stop:
        study.main(["accuracy", "--out", str(tmp_path), "--variant", "a", "x=1", "--variant", "a", "y=1"])
    assert stop.value.code == 2


def test_a_member_made_from_another_config_runs_again(tmp_path, monkeypatch) -> None:
    """A complete member is reused only while its stored config is the one its overrides compose to now
    (threads and progress aside, as a sweep member). After a change to the study's overrides (here the
    quick still tank's end time) it runs again, replacing its sim.nc and its old timing rounds; run
    again unchanged, nothing runs."""
    import os

    quick_dx = study.SCENES["still_tank"].quick_dx
    study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"], log=lambda s: None)
    folders = [study.member_dir(str(tmp_path), "still_tank", "traditional", dx) for dx in quick_dx]
    for folder in folders:
        with open(os.path.join(folder, study.TIMING_FILE), "w") as fh:
            fh.write('[{"seconds": 1e-9, "steps": 1, "particle_steps_per_s": 1}]')
    monkeypatch.setattr(study.SCENES["still_tank"], "quick_overrides", ["run.t_end=0.3"])
    lines: list[str] = []
    study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"], log=lines.append)
    assert sum("made from another config" in line for line in lines) == len(quick_dx)
    for folder in folders:
        assert not os.path.exists(os.path.join(folder, study.TIMING_FILE))
        with xr.open_dataset(os.path.join(folder, "sim.nc")) as member:
            assert member.attrs["status"] == "complete"
            assert float(member.time[-1]) == pytest.approx(0.3)

    def no_run(*args, **kwargs):
        raise AssertionError("a member made from this config ran again")

    monkeypatch.setattr(study, "run_member", no_run)
    study.run_study(str(tmp_path), quick=True, scenes=["still_tank"], variants=["traditional"], log=lambda s: None)
