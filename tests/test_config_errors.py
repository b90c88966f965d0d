"""Wrong configs stop before any compute, with the key, the value and what is allowed."""
from __future__ import annotations

import math
import re
import subprocess
import sys

import pytest

from sphframe import registry
from sphframe.registry import ConfigError, UnknownPluginError
from sphframe.simulation import Simulation


def test_unknown_plugin_name_lists_registered_and_closest(config) -> None:
    cfg = config("kernel.name=wendland")
    with pytest.raises(UnknownPluginError) as err:
        Simulation.build(cfg)
    msg = str(err.value)
    assert "kernel.name = 'wendland'" in msg
    assert "registered: cubic_spline, quintic_spline, wendland_c2" in msg
    assert "closest match: 'wendland_c2'" in msg


def test_out_of_bounds_value_names_key_value_and_bounds(config) -> None:
    cfg = config("kernel.h_factor=5.0")
    with pytest.raises(ConfigError) as err:
        Simulation.build(cfg)
    msg = str(err.value)
    assert "kernel.h_factor = 5.0 is out of bounds" in msg
    assert "1.0 <= h_factor <= 2.5" in msg


def test_wrong_type_is_named(config) -> None:
    with pytest.raises(ConfigError, match=r"viscosity.alpha = 'lots' is not a number "
                                         r"\(.*; allowed: float with 0.0 <= alpha <= 1.0\)"):
        Simulation.build(config("viscosity.alpha=lots"))


def test_unknown_parameter_suggests_the_right_one(config) -> None:
    with pytest.raises(ConfigError, match=r"kernel.hfactor is not a parameter of kernel 'cubic_spline'.*did you mean 'h_factor'"):
        Simulation.build(config("+kernel.hfactor=1.2"))


def test_swapping_a_scenes_excitation_keeps_its_period(config) -> None:
    """The sloshing scenes set only their roll's period, a key every periodic excitation has: a sway or a
    heave swaps in with the case's period and its own amplitude, nothing to remove."""
    for scene, period in (("case1", 1.517), ("case2", 1.112)):
        for name in ("sway", "heave"):
            exc = Simulation.build(config(f"scene={scene}", f"excitation={name}")).plugins["excitation"]
            assert exc.name == name and exc.p["period"] == period and exc.p["amplitude"] == 0.01


def test_a_scenes_key_of_another_plugin_says_how_to_drop_it(config, tmp_path) -> None:
    """A key the scene sets that the swapped-in plugin lacks (case 2's period, for a measured table of
    motion) stops with what is allowed and how to drop the key; dropped, the table builds."""
    motion = tmp_path / "motion.csv"
    motion.write_text("time_s,angle_rad\n0.0,0.0\n1.0,0.05\n")
    table = ("scene=case2", "excitation=table", f"excitation.file={motion}")
    with pytest.raises(ConfigError, match=r"excitation.period is not a parameter of excitation 'table'; "
                                          r"allowed: .*; if a scene or preset sets it for another excitation, "
                                          r"remove it with ~excitation.period"):
        Simulation.build(config(*table))
    assert Simulation.build(config(*table, "~excitation.period")).plugins["excitation"].name == "table"


def test_a_sloshing_scene_without_excitation_is_one_override(config) -> None:
    """excitation=none on case 1 meets the scene's roll period: the message also names the one override
    that holds the tank still, a zero roll amplitude, which builds without a wall-motion stage (as
    excitation=none with ~excitation.period does). Sway and heave hold still at a zero amplitude."""
    with pytest.raises(ConfigError, match=r"excitation.period is not a parameter of excitation 'none'; allowed: "
                                          r"\(none\); .*remove it with ~excitation.period; or keep the scene's "
                                          r"excitation and hold the tank still in one override, excitation.theta0=0 "
                                          r"\(roll\) or excitation.amplitude=0 \(sway, heave\)"):
        Simulation.build(config("scene=case1", "excitation=none"))
    for overrides in (["excitation.theta0=0"], ["excitation=sway", "excitation.amplitude=0"],
                      ["excitation=none", "~excitation.period"]):
        sim = Simulation.build(config("scene=case1", *overrides))
        assert not sim.plugins["excitation"].moves and not sim.graph.has("wall_motion"), overrides


def test_fill_ratio_above_one_is_rejected(config) -> None:
    with pytest.raises(ConfigError, match=r"scene.fill_ratio = 1.5 is out of bounds.*0.0 < fill_ratio <= 1.0"):
        Simulation.build(config("scene=still_tank", "scene.fill_ratio=1.5"))


def test_negative_period_is_rejected(config) -> None:
    with pytest.raises(ConfigError, match=r"excitation.period = -1.0 is out of bounds.*0.0 < period"):
        Simulation.build(config("excitation=roll", "excitation.period=-1.0"))


def test_dx_too_coarse_for_the_water_depth(config) -> None:
    with pytest.raises(ConfigError, match=r"run.dx = 0.1 is too coarse: the water depth 0.2 m gives 2.0 particles; "
                                         r"allowed: run.dx <= 0.05 m \(at least 4 particles over the depth\)"):
        Simulation.build(config("scene=still_tank", "run.dx=0.1"))


def test_probe_outside_the_tank(config) -> None:
    with pytest.raises(ConfigError, match=r"scene.probes\[0\] at \(2, 0.1\) is outside the tank; "
                                         r"allowed: points inside the tank, 0.0 <= x <= 0.5, 0.0 <= y <= 0.4"):
        Simulation.build(config("scene=still_tank", "scene.probes=[{name: pressure, x: 2.0, y: 0.1}]"))


def test_cli_reports_config_error_and_exits_2(tmp_path) -> None:
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "sphframe", "scene=still_tank", "kernel.h_factor=0.5",
                          f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "kernel.h_factor = 0.5 is out of bounds" in res.stderr
    assert not (out / "sim.nc").exists()


@pytest.mark.parametrize("multirun", [False, True], ids=["run", "sweep"])
def test_a_run_folder_that_cannot_be_made_stops_before_hydra(tmp_path, multirun: bool) -> None:
    """hydra.run.dir (or, for a sweep, hydra.sweep.dir) under a file: Hydra makes the folder before the
    app starts and ended with a FileNotFoundError trace (exit 1); now exit 2, with the key, the value and
    what is allowed (sphframe.cli.check_run_folders)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    res = subprocess.run([sys.executable, "-m", "sphframe", *(["-m"] if multirun else []), "scene=still_tank",
                          f"{key}={blocker / 'run'}"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert f"{key} = '{blocker / 'run'}' lies under the file '{blocker}', not a folder; allowed: a folder" in res.stderr
    assert "Traceback" not in res.stderr and blocker.read_text() == "not a folder"


GROUP_TYPOS = [
    # (overrides, expected message): a config group option that does not exist, as a newcomer types it
    (["kernel=quintc"], r"kernel = 'quintc' is not a kernel config; allowed: cubic_spline, quintic_spline, "
                        r"wendland_c2 \(configs/kernel/\); closest match: 'quintic_spline'"),
    (["scene=case3"], r"scene = 'case3' is not a scene config; allowed: case1, .*still_tank .*closest match: 'case2'"),
    (["correction=[kgc,mlss]"], r"correction = 'mlss' is not a correction config; .*closest match: 'mls'"),
    (["-m", "kernel=cubic_spline,wendland"], r"kernel = 'wendland' .*closest match: 'wendland_c2'"),  # a sweep
    (["correction=[kgc,mls,kgc]"], r"correction = \[kgc,mls,kgc\] lists 'kgc' twice; allowed: each correction once"),
    (["method=improvd"], r"method = 'improvd' is not a method config; allowed: improved, improved_confined, "
                         r"improved_shifting, traditional \(configs/method/\); closest match: 'improved'"),
]


@pytest.mark.parametrize("overrides,message", GROUP_TYPOS, ids=[" ".join(o) for o, _ in GROUP_TYPOS])
def test_unknown_group_option_lists_the_options_and_the_closest(overrides, message) -> None:
    """``kernel=NAME`` is how the README selects a plugin; Hydra's own error for a missing option gives
    no closest match, so the command checks the choices first (sphframe.cli.check_group_choices)."""
    from sphframe.cli import check_group_choices, compose_config

    with pytest.raises(ConfigError, match=message):
        check_group_choices(overrides)
    with pytest.raises(ConfigError, match=message):
        compose_config([o for o in overrides if not o.startswith("-")])


def test_group_choice_check_leaves_valid_and_foreign_choices_to_hydra() -> None:
    from sphframe.cli import check_group_choices

    check_group_choices(["kernel=wendland_c2", "correction=[kgc, 'mls']", "correction=[]", "+sweep=resonance",
                         "-m", "scene=case1,case2", "excitation.period=1.2", "scene.name=mine",
                         "hydra/launcher=joblib",  # launchers come from installed Hydra plugins too
                         "kernel=glob(*)", "~excitation.period"])
    check_group_choices(["hydra.searchpath=[file:///elsewhere]", "kernel=my_kernel"])  # another search path


CLI_TYPOS = [  # (override, the message's start, its closest match): a group option and a key
    ("kernel=quintc", "kernel = 'quintc' is not a kernel config", "quintic_spline"),
    ("kernel.hfactor=2", "kernel.hfactor = 2 is not a key of kernel 'cubic_spline'", "h_factor"),
]


@pytest.mark.parametrize("override,message,closest", CLI_TYPOS, ids=[o for o, _, _ in CLI_TYPOS])
def test_cli_stops_on_a_typo_before_hydra(tmp_path, override: str, message: str, closest: str) -> None:
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "sphframe", override, f"hydra.run.dir={out}"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert f"sphframe: configuration error: {message}" in res.stderr
    assert f"closest match: {closest!r}" in res.stderr
    assert not out.exists()


KEY_TYPOS = [
    # (overrides, expected message): a key that the composed config does not have, without the "+" that
    # adds one; Hydra's own error ("Key 'dxx' is not in struct") lists nothing
    (["run.dxx=0.1"], r"run.dxx = 0.1 is not a key of run; allowed: checkpoint_every, dx, .*t_end, threads; "
                      r"closest match: 'dx'"),
    (["kernel.hfactor=2"], r"kernel.hfactor = 2 is not a key of kernel 'cubic_spline'; allowed: h_factor, name; "
                           r"closest match: 'h_factor'"),
    (["boundary=cdsbt", "boundary.profil=normal"], r"boundary.profil = normal is not a key of boundary 'cdsbt'; "
                                                   r"allowed: approach_gain, .*profile.*closest match: 'profile'"),
    (["correction.kgc.detmin=0.2"], r"correction.kgc.detmin = 0.2 is not a key of correction.kgc 'kgc'; .*"
                                    r"closest match: 'det_min'"),
    (["kernal.h_factor=1.2"], r"kernal.h_factor = 1.2: kernal is not a key of the config; allowed: boundary, .*"
                              r"closest match: 'kernel'"),
    (["-m", "scene.fill_ratio=0.3,0.5", "run.t_ned=1"], r"run.t_ned = 1 is not a key of run; .*closest match: 't_end'"),
    (["scene=still_tank", "excitation.period=1"], r"excitation.period = 1 is not a key of excitation 'none'; "
                                                  r"allowed: name$"),  # no close match: none is named
    (["-m", "scene=case1,still_tank", "excitation.period=1.2"],  # each member of a group sweep is checked
     r"excitation.period = 1.2 is not a key of excitation 'none' \(in the sweep member with scene=still_tank\)"),
]


@pytest.mark.parametrize("overrides,message", KEY_TYPOS, ids=[" ".join(o) for o, _ in KEY_TYPOS])
def test_unknown_key_lists_the_keys_and_the_closest(overrides, message) -> None:
    """A mistyped key stops with the key, the value, the keys allowed there and the closest match
    (sphframe.cli.check_override_keys), from the command and from compose_config alike."""
    from sphframe.cli import check_override_keys, compose_config

    with pytest.raises(ConfigError, match=message):
        check_override_keys(overrides)
    if "-m" not in overrides:  # compose_config composes one run, not a sweep
        with pytest.raises(ConfigError, match=message):
            compose_config(overrides)


SWEEP_MEMBERS = [
    # (multirun overrides, expected message): one member of the sweep is a wrong config, named with its
    # swept values before the sweep starts (sphframe.cli.wrong_sweep_members)
    (["-m", "scene=still_tank", "scene.fill_ratio=0.3,1.2"],
     r"scene.fill_ratio = 1.2 is out of bounds \(.*0.0 < fill_ratio <= 1.0\) \(in the sweep member with "
     r"scene.fill_ratio=1.2\)$"),
    (["-m", "scene=still_tank", "run.dx=0.01,0.08"],  # 0.05 m = the 0.2 m depth / 4
     r"run.dx = 0.08 is too coarse: .*allowed: run.dx <= 0.05 m .*\(in the sweep member with run.dx=0.08\)$"),
    (["--multirun", "scene=case1", "excitation.period=1.2,-1.5", "scene.fill_ratio=0.3"],
     r"excitation.period = -1.5 is out of bounds .*\(in the sweep member with excitation.period=-1.5\)$"),
    (["-m", "scene=case1,still_tank", "run.dx=0.004,0.04"],  # 128 mm of water in case 1, 200 mm in the still tank
     r"run.dx = 0.04 is too coarse: .*allowed: run.dx <= 0.03209 m .*\(in the sweep member with scene=case1 "
     r"run.dx=0.04\)$"),
]


@pytest.mark.parametrize("overrides,message", SWEEP_MEMBERS, ids=[" ".join(o) for o, _ in SWEEP_MEMBERS])
def test_a_wrong_sweep_member_is_named_before_the_sweep_starts(overrides, message) -> None:
    """The command warns of it before any member runs; the sweep then runs and records the member as
    failed, since a failing member does not stop the others (tests/test_sweeps.py)."""
    from sphframe.cli import wrong_sweep_members

    wrong = wrong_sweep_members(overrides)
    assert len(wrong) == 1 and re.search(message, wrong[0]), wrong


def test_sweep_member_check_leaves_single_runs_and_foreign_sweeps_to_hydra() -> None:
    from sphframe.cli import wrong_sweep_members

    assert wrong_sweep_members(["scene=still_tank", "scene.fill_ratio=1.2"]) == []  # one run: runner.run refuses it
    assert wrong_sweep_members(["-m", "scene=still_tank", "scene.fill_ratio=0.3,0.5", "run.dx=0.01,0.02"]) == []
    assert wrong_sweep_members(["-m", "scene=still_tank", "scene.fill_ratio=range(0.5,2.0,0.5)"]) == []  # a function
    assert wrong_sweep_members(["-m", "hydra.searchpath=[file:///elsewhere]", "scene.fill_ratio=0.3,1.2"]) == []
    assert wrong_sweep_members(["-m", "scene=still_tank", "scene.fill_ratio=1.2"]) == []  # nothing swept: one run


def test_key_check_leaves_valid_added_and_foreign_keys_to_hydra() -> None:
    from sphframe.cli import check_override_keys, sweep_items

    check_override_keys(["scene=case1", "run.dx=0.01", "kernel.h_factor=1.4", "explain=true", "+run.mine=1",
                         "~excitation.period", "hydra.run.dir=x", "hydra.sweeper.params.a=1",
                         "correction=[kgc,mls]", "correction.kgc.det_min=0.2"])
    check_override_keys(["-m", "scene=glob(case*)", "run.dxx=1"])  # a sweep function: left to Hydra
    check_override_keys(["-m", "scene=case1,case2", "excitation.period=1.2,1.5"])  # both have a roll
    check_override_keys(["hydra.searchpath=[file:///elsewhere]", "run.dxx=1"])  # another search path
    check_override_keys(["--config-dir", "/elsewhere", "run.dxx=1"])  # another config folder
    check_override_keys(["--config-dir=/elsewhere", "run.dxx=1"])
    assert sweep_items("0.3,0.5") == ["0.3", "0.5"] and sweep_items("[a],[a,b]") == ["[a]", "[a,b]"]
    assert sweep_items("range(1,3)") is None  # a sweep function
    assert sweep_items("[kgc,mls]") == ["[kgc,mls]"] and sweep_items("{name: p, x: 1, y: 2}") == ["{name: p, x: 1, y: 2}"]
    assert sweep_items("0.3") == ["0.3"]


def test_registry_kinds_and_parameter_declarations() -> None:
    for kind in ("kernel", "boundary", "excitation", "geometry", "eos", "viscosity", "integrator", "probe"):
        assert registry.names(kind), kind
    cls = registry.get("kernel", "cubic_spline")
    (p,) = cls.params
    assert (p.name, p.type, p.default, p.low, p.high) == ("h_factor", float, 1.3, 1.0, 2.5)
    assert p.description


def test_plugins_command_lists_every_plugin_with_its_parameters() -> None:
    """``sphframe plugins [KIND | KIND/NAME]`` prints the registry (as SPlisHSPlasH lists its methods): each
    plugin with its docstring's first paragraph and one line per parameter with default, bounds and
    description, and the energy guard's allowance of a plugin outside the energy balance; a kind or name that is not registered exits 2 with the allowed ones."""
    text = registry.describe()
    for kind in registry.KINDS:
        for name in registry.names(kind):
            cls = registry.get(kind, name)
            block = text.split(f"{kind}/{name}: ", 1)[1].split("\n\n", 1)[0]
            assert cls.__doc__ and block.split("\n", 1)[0].strip(), (kind, name)  # the docstring's formula and source
            for p in cls.params:
                assert f"  {p.name} = {p.default!r}  [{p.allowed()}]  {p.description}" in block, (kind, name, p.name)
            # a plugin outside the energy balance says what the guard allows it (docs/plugins.md)
            allowance = cls.energy_allowance > 0 or cls.energy_allowance_of_store > 0
            assert ("  energy guard allowance: " in block) == allowance, (kind, name)
    assert ("  energy guard allowance: 0.004 of M (g d + v_ref^2) (particle shifting moves particles without a "
            "force)") in text
    assert "  energy guard allowance: 0.001 of M (g d + v_ref^2) + 0.5 E_wall(0) (density diffusion " in text
    res = subprocess.run([sys.executable, "-m", "sphframe", "plugins", "kernel/wendland_c2", "eos"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("kernel/wendland_c2: Wendland C2, support 2h (Wendland 1995")
    assert "  h_factor = 1.3  [float with 1.0 <= h_factor <= 2.5]  smoothing length h in units of dx" in res.stdout
    assert "\n\neos/tait: Tait equation" in res.stdout and "kernel/cubic_spline" not in res.stdout
    for args, message in [(["kernl"], "plugin kind 'kernl' is not known; allowed: kernel, correction, "),
                          (["kernel/quintc"], "kernel = 'quintc' is not a registered kernel; registered: "
                                              "cubic_spline, quintic_spline, wendland_c2; closest match: 'quintic_spline'")]:
        res = subprocess.run([sys.executable, "-m", "sphframe", "plugins", *args], capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 2 and message in res.stderr, res.stderr


BAD_INPUTS = [
    # (overrides, expected message): each names the key, the value and what is allowed
    # (bounds worked out by hand: 0.3832 m = 0.389 m - 2 dx at case1's dx = 2.88 mm; 0.05 m = the 0.2 m depth / 4;
    # 4.0 m = dam_break's geometry.width)
    (["scene=still_tank", "scene.fill_ratio=0"], r"scene.fill_ratio = 0(.0)? is out of bounds.*0.0 < fill_ratio <= 1.0"),
    (["scene=still_tank", "scene.fill_ratio=1.2"], r"scene.fill_ratio = 1.2 is out of bounds.*0.0 < fill_ratio <= 1.0"),
    (["scene=case1", "scene.probes=[{wall: left, height: 0.5}]"],
     r"scene.probes\[0\].height = 0.5 is not on the left wall; allowed: 0 < scene.probes\[0\].height < 0.389"),
    (["scene=case1", "scene.probes=[{wall: left, height: 0.1, x: 0.3}]"],
     r"scene.probes\[0\].x = 0.3 is unused by a probe with wall = 'left'; allowed: x and y for a free point, "
     r"or wall, height and offset for a wall probe"),
    (["scene=still_tank", "scene.probes=[{x: 0.25, y: 0.02, height: 0.1}]"],
     r"scene.probes\[0\].height = 0.1 is unused by a probe with no wall \(a free point\); allowed: x and y"),
    (["scene=case1", "scene.gauges=[{method: highest_particle, level: 0.3}]"],
     r"scene.gauges\[0\].level = 0.3 is unused by a gauge with method = 'highest_particle'; allowed: level with "
     r"method = 'kernel' only"),
    (["scene=case1_baffle", "scene.probes=[{x: 0.3895, y: 0.05}]"],
     r"scene.probes\[0\] at \(0.3895, 0.05\) is inside centre_baffle, .*; allowed: points in the fluid region"),
    (["scene=case1", "scene.baffles=[{height: 0.6}]"],
     r"scene.baffles\[0\].height = 0.6 is as tall as the tank .*; allowed: scene.baffles\[0\].height <= 0.3832 m"),
    (["scene=still_tank", "run.dx=0.08"],
     r"run.dx = 0.08 is too coarse: the water depth 0.2 m .*; allowed: run.dx <= 0.05 m"),
    (["scene=case1", "run.dx=1e-6"],  # 1e11 particles: about 100 000 GB, more than any machine this runs on
     r"run.dx = 1e-06 is too fine for this machine's memory: a 0.779 m x 0.389 m tank at this dx needs about "
     r"1e\+11 particles and [0-9 ]+ GB, with .* GB available; allowed: run.dx >= .* m here"),
    (["scene=case1", "excitation.period=-1.5"], r"excitation.period = -1.5 is out of bounds.*0.0 < period"),
    # infinite values pass every bound "0 < x": an infinite period, end time or viscosity is refused as not finite
    (["scene=case1", "excitation.period=inf"], r"excitation.period = inf is not finite \(.*allowed: float with 0.0 < period\)"),
    (["scene=still_tank", "run.t_end=inf"], r"run.t_end = inf is not finite \(.*allowed: float with 0.0 < t_end\)"),
    (["scene=still_tank", "fluid.nu=inf"], r"fluid.nu = inf is not finite \(.*allowed: float with 0.0 <= nu\)"),
    (["scene=case1", "integrator.euler_every=-inf"],
     r"integrator.euler_every = -inf is not finite \(.*allowed: int with 1 <= euler_every <= 1000\)"),
    (["scene=case1", "run.dx=1e-300"],  # dx**2 underflows to 0: the estimate divides by dx twice instead
     r"run.dx = 1e-300 is too fine for this machine's memory: .* needs about inf particles"),
    (["scene=case1", "excitation.name=rock"],
     r"excitation.name = 'rock' is not a registered excitation; registered: .*\broll\b.*; closest match: 'roll'"),
    (["scene=still_tank", "viscosity.alpha=lots"],
     r"viscosity.alpha = 'lots' is not a number \(.*; allowed: float with 0.0 <= alpha <= 1.0\)"),
    (["scene=still_tank", "+speed=fast"],
     r"speed is not a known config key; allowed: boundary, correction, eos, excitation, .*, run, scene, viscosity"),
    (["scene=dam_break", "scene.column_width=5.0"],
     r"scene.column_width = 5.0 is wider than the tank; allowed: 0 <= scene.column_width <= geometry.width = 4.0"),
    (["scene=still_tank", "run.guard_density_band=-0.1"],
     r"run.guard_density_band = -0.1 is out of bounds \(.*; allowed: float with 0.0 < guard_density_band <= 1.0\)"),
    (["scene=still_tank", "run.output_dt=-0.1"], r"run.output_dt = -0.1 is out of bounds.*0.0 < output_dt"),
    (["scene=still_tank", "frame=ship"], r"frame = 'ship' is not a frame; allowed: inertial, tank"),
    # a list or a mapping where a plugin name or a list entry belongs (each raised a TypeError)
    (["scene=still_tank", "kernel.name=[1,2]"],
     r"kernel.name = \[1, 2\] is not a plugin name; allowed: the name of a registered kernel, one of .*cubic_spline"),
    (["scene=case1", "scene.probes=[1,2]"],
     r"scene.probes\[0\] = 1 is not an entry of scene.probes; allowed: a probe name, or a mapping of its parameters"),
    # null once meant a full tank, undocumented, and crashed the free-surface check of a closed tank (the cavity)
    (["scene=cavity", "scene.fill_ratio=null"],
     r"scene.fill_ratio = None is not a number \(.*; allowed: float with 0.0 < fill_ratio <= 1.0\)"),
    # water at rest that starts outside the guard's band: (1 + 7 g 0.2 m / c0^2)^(1/7) = 1.469 at c0 = 1 m/s,
    # and c0 = sqrt(7 g 0.2 m / (1.3^7 - 1)) = 1.614 m/s starts at the band's edge
    (["scene=still_tank", "eos.c0=1"],
     r"run.guard_density_band = 0.3: the water at rest starts outside it. With c0 = 1 m/s \(eos.c0 = 1.0\) the "
     r"hydrostatic start compresses it to 1.469 rho0 under 0.2 m of water; allowed: c0 >= 1.614 m/s here "
     r"\(raise eos.c0\), or run.guard_density_band >= 0.469"),
    # a roll about an axis 1e30 m away sweeps the tank over a box whose neighbour grid no memory holds
    # (numpy's "Maximum allowed dimension exceeded" before)
    (["scene=case1", "excitation.axis_x=1e30"],
     r"excitation 'roll' sweeps the tank over a \S+ m x \S+ m box \(angles up to 0.1 rad about \(1e\+30, 0.194\) m\), "
     r"and the neighbour grid over it needs \S+ cells of \S+ m, .* GB, with .* GB left beside the particles; allowed: "
     r"a sweep whose box is at most about \S+ m\^2 at run.dx = 0.00288"),
    # a run that needs more than 1e12 steps of its largest step: a dt_max of 1e-30 s, and a roll of period 1e-30 s,
    # whose walls' speed sets c0 = 10 theta0 (2 pi / T) R = 2.5e30 m/s
    (["scene=case1", "integrator.dt_max=1e-30"],
     r"run.t_end = 4.6 takes at least 4.6e\+30 steps of at most 1e-30 s, set by integrator.dt_max = 1e-30; allowed: "
     r"at most 1e\+12 steps, a largest step of at least 4.6e-12 s here"),
    (["scene=case1", "excitation.period=1e-30"],
     r"run.t_end = 4.6 takes at least \S+ steps of at most \S+ s, set by the acoustic limit C_cfl h / c0 at c0 = "
     r"2.536e\+30 m/s; allowed: at most 1e\+12 steps"),
    # a wall faster than a third of c0 (the bound c0_factor >= 3 sets): the lid at 1 m/s, a sway at 62.8 m/s
    (["scene=cavity", "fluid.v_max=0.2"],
     r"fluid.v_max = 0.2 is too slow: geometry 'rectangular_tank' slides a wall at up to 1 m/s, and c0 = 2 m/s is "
     r"less than 3 times that; allowed: fluid.v_max >= 0.3 \(with eos.c0_factor = 10\), or fluid.v_max = 0"),
    (["scene=case1", "excitation=sway", "excitation.period=0.001", "eos.c0=20"],  # 2 pi 0.01 m / 1 ms = 62.83 m/s
     r"eos.c0 = 20.0 is too slow: excitation 'sway' moves a wall at up to 62.83 m/s, .*; allowed: eos.c0 >= 188.5"),
    (["scene=still_tank", "scene.validation=[hydrostatics]"],
     r"scene.validation\[0\].name = 'hydrostatics' is not a registered validation.*closest match: 'hydrostatic'"),
]


@pytest.mark.parametrize("overrides,message", BAD_INPUTS, ids=[" ".join(o[1:]) or o[0] for o, _ in BAD_INPUTS])
def test_bad_input_stops_before_any_compute(config, tmp_path, overrides, message) -> None:
    """Each bad input raises a ConfigError from runner.run before a particle moves: no sim.nc is written."""
    from sphframe import runner

    with pytest.raises(ConfigError, match=message):
        runner.run(config(*overrides), str(tmp_path / "run"), log=lambda s: None)
    assert not (tmp_path / "run" / "sim.nc").exists()


MEMORY_SCENES = ["case1", "case2", "case1_baffle", "still_tank", "dam_break", "dam_break_buchner", "poiseuille",
                 "couette", "standing_wave"]


@pytest.mark.parametrize("scene", MEMORY_SCENES)
def test_memory_estimate_bounds_the_particles_a_scene_lays(config, monkeypatch, scene) -> None:
    """The memory check (schema.check_memory) estimates the particles from above, from the fluid's
    rectangle and four wall layers round the tank's box, so that it never refuses a run that fits, and
    by less than 2x (measured at the scenes' default dx: 1.10-1.35x)."""
    from sphframe import schema
    from sphframe.simulation import Simulation

    seen = []
    real = schema.memory_estimate
    monkeypatch.setattr(schema, "available_memory_bytes", lambda: 1e15)
    monkeypatch.setattr(schema, "memory_estimate", lambda *args: seen.append(real(*args)) or seen[-1])
    sim = Simulation.build(config(f"scene={scene}", "run.output=false"))
    (particles, _), = seen
    laid = len(sim.state.fields["x"])
    assert laid <= particles < 2.0 * laid, (scene, particles, laid)


@pytest.mark.parametrize("width", [0.779, 1e30], ids=["case1", "a tank 1e30 m wide"])
def test_memory_check_names_the_finest_dx_that_fits(width: float) -> None:
    """With 1 GB available, the finest dx it allows (two significant digits, rounded up) gives an estimate
    of at most 1 GB, and the next two-digit dx below it more. Also for a tank 1e30 m wide, where the
    quadratic's textbook root -b + sqrt(b^2 + 4 a c) cancels to 0 (it raised ZeroDivisionError)."""
    from sphframe import schema

    args = (0.128 * width, width, 0.389)  # case 1: fluid rectangle, tank box (m)
    with pytest.raises(ConfigError, match=r"allowed: run.dx >= (\S+) m here") as err:
        schema.check_memory(1e-4, *args, available=1e9)
    finest = float(str(err.value).rsplit(">= ", 1)[1].split(" m")[0])
    step = 10.0 ** (math.floor(math.log10(finest)) - 1)
    assert schema.memory_estimate(finest, *args)[1] <= 1e9 < schema.memory_estimate(finest - step, *args)[1]
    schema.check_memory(finest, *args, available=1e9)


def test_an_output_folder_that_cannot_be_made_stops_before_compute(config, tmp_path) -> None:
    from sphframe import runner

    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(ConfigError, match=r"hydra.run.dir = .* lies under the file .*a_file.*allowed: a folder"):
        runner.run(config("scene=still_tank"), str(blocker / "run"), log=lambda s: None)
