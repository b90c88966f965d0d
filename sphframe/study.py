"""``sphframe-study accuracy``: what accuracy costs in time.

Sweeps the method variants (traditional, + shepard, + kgc, improved, each of the two ends also with
the Wendland C2 kernel, improved with the plain continuity equation, and improved with particle
shifting and the spray density floor, ``method=improved_shifting``; density diffusion and the
symplectic integrator with either end; and, in the scenes the water fills, improved_shifting with the
density's mean held to the summation density's, ``method=improved_confined``; improved with the
cdsbt wall's normal repulsive profile; and, in the scenes with a physical viscosity, the laminar term
in stress-divergence form, ``viscosity=stress``, with either method at the scene's kernel width and at
h = 2 dx, with its partners, the Laplacian form at h = 2 dx) across three
resolutions of every validation scene, runs each member into ``OUT/<scene>/<variant>/dx_<dx>/sim.nc`` (a member
already complete and made from the config its overrides compose to now is not run again, one made
from another config runs again, a member that fails is recorded and the study goes on), then
collects the members' ``error_*`` and ``cost_*`` attributes into

- ``OUT/study.nc``: every metric and cost on the dimensions (scene, variant, level), with the
  resolution ``dx`` (scene, level) and the observed convergence order (scene, variant);
- ``OUT/study.md``: one table per scene, error, stepping wall time and particle-steps per second per
  variant and dx, and the order;
- ``OUT/pareto.png``: error against wall time, one line per variant through its resolutions.

``--variant NAME OVERRIDE...`` adds a variant of the user's own to those the study runs (every
built-in one, or those ``--variants`` names): an ablation without editing this file. The study's
folder records it in ``OUT/variants.json``, so a later run or ``--collect-only`` in that folder
includes it, and a name given again with other overrides stops before any compute (its members were
run with the first ones).

The observed convergence order is the least-squares slope of log(error) against log(dx) over the
resolutions that ran (``nan`` with fewer than two finite errors). ``--quick`` runs every variant on a
reduced set of scenes and two coarse resolutions, for the tests.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np
import xarray as xr

from sphframe.provenance import machine

# the cdsbt wall's radial repulsive force on a wall line without corrugation: repulsive particles dx/2
# apart, cut-off at the first row's rest distance dx/2 (docs/validation.md, the walls' drag on the wave)
SMOOTH_WALL = ("boundary.spacing=0.5", "boundary.cutoff=0.5")

VARIANTS: dict[str, list[str]] = {
    "traditional": ["method=traditional"],
    "+shepard": ["method=traditional", "correction=[shepard]"],
    "+kgc": ["method=traditional", "correction=[kgc]"],
    "improved": ["method=improved"],
    "traditional/wendland": ["method=traditional", "kernel=wendland_c2"],
    "improved/wendland": ["method=improved", "kernel=wendland_c2"],
    "improved/plain_continuity": ["method=improved", "correction.kgc.continuity=false"],
    "improved/shifting": ["method=improved_shifting"],
    "+diffusion": ["method=traditional", "correction=[diffusion]"],
    "improved/diffusion": ["method=improved", "correction=[kgc,mls,diffusion]"],
    "traditional/symplectic": ["method=traditional", "integrator=symplectic"],
    "improved/symplectic": ["method=improved", "integrator=symplectic"],
    "improved/confined": ["method=improved_confined"],
    "traditional/wide": ["method=traditional", "kernel.h_factor=2"],
    "traditional/stress": ["method=traditional", "viscosity=stress"],
    "traditional/wide_stress": ["method=traditional", "viscosity=stress", "kernel.h_factor=2"],
    "improved/normal_wall": ["method=improved", "boundary.profile=normal"],
    "improved/smooth_wall": ["method=improved", *SMOOTH_WALL],
    "improved/stress": ["method=improved", "viscosity=stress", "boundary.profile=normal"],
    "improved/wide": ["method=improved", "kernel.h_factor=2", "boundary.profile=normal"],
    "improved/wide_stress": ["method=improved", "viscosity=stress", "kernel.h_factor=2", "boundary.profile=normal"],
}

# The kernel-width partners of the stress form: the same wide kernel with the scene's own (Laplacian)
# viscous term, so that the table tells the form from the width. They run where the stress form does.
# The improved stress variants take the cdsbt wall's normal repulsive profile, which does not drag a
# wave that slides along the wall as the paper's radial one does (docs/validation.md, the walls' drag on
# the wave); improved/normal_wall is that wall alone, in every scene, and improved/smooth_wall the paper's
# radial force on a wall line without the corrugation (repulsive particles dx/2 apart, cut-off dx/2).
VISCOUS_FORM_PARTNERS = ("traditional/wide", "improved/wide")

OWN_VARIANTS_FILE = "variants.json"  # in the study's folder: the user's own variants (--variant) it ran
OWN_VARIANTS: dict[str, list[str]] = {}  # the current study folder's own variants (set by use_own_variants)
STUDY_KEYS = ("scene=", "run.dx=", "run.threads=", "run.progress=")  # the study sets these for each member


def variant_overrides(variant: str) -> list[str]:
    """The overrides of a built-in variant (``VARIANTS``) or of one of the study folder's own."""
    return VARIANTS[variant] if variant in VARIANTS else OWN_VARIANTS[variant]


def recorded_own_variants(out: str) -> dict[str, list[str]]:
    """The own variants that the study in ``out`` recorded ({} where none)."""
    path = os.path.join(out, OWN_VARIANTS_FILE)
    if not os.path.exists(path):
        return {}
    with open(path) as fh:
        return {str(k): [str(o) for o in v] for k, v in json.load(fh).items()}


def check_own_variant(name: str, overrides: list[str], recorded: dict[str, list[str]], out: str) -> None:
    """A variant of the user's own: a new name of letters, digits and ``_ + - . /`` (its folder's name),
    overrides that set no key the study sets for each member, and, where ``out`` recorded the name
    before, the same overrides."""
    import re

    from sphframe.registry import ConfigError

    if name in VARIANTS:
        raise ConfigError(f"--variant {name} is a built-in variant's name; allowed: a name of your own "
                          f"(built-in: {', '.join(VARIANTS)})")
    if not re.fullmatch(r"[A-Za-z0-9_+.-]+(/[A-Za-z0-9_+.-]+)*", name) or ".." in name:
        raise ConfigError(f"--variant {name!r} is not a variant name; allowed: letters, digits and _ + - . /")
    if not overrides:
        raise ConfigError(f"--variant {name} has no overrides; allowed: one or more Hydra overrides after the name")
    for o in overrides:
        if o.lstrip("+").startswith(STUDY_KEYS):
            raise ConfigError(f"--variant {name}: {o} sets a key the study sets for each member; allowed: overrides "
                              f"of anything but {', '.join(k.rstrip('=') for k in STUDY_KEYS)}")
    if name in recorded and recorded[name] != list(overrides):
        raise ConfigError(f"--variant {name} = {' '.join(overrides)} differs from its definition in "
                          f"{os.path.join(out, OWN_VARIANTS_FILE)}: {' '.join(recorded[name])}, which its members "
                          "there were run with; allowed: the same overrides, another name, or another --out")


def use_own_variants(out: str, given: dict[str, list[str]] | None = None) -> list[str]:
    """Make the own variants that ``out`` recorded and those ``given`` (name: overrides) the study's
    (``OWN_VARIANTS``), record them in ``out``, and return their names, recorded ones first. Each given
    one is checked (:func:`check_own_variant`) and its overrides composed with every scene, so a
    mistyped key or option stops here, before any compute."""
    from sphframe.cli import compose_config

    recorded = recorded_own_variants(out)
    for name, overrides in (given or {}).items():
        check_own_variant(name, list(overrides), recorded, out)
        for scene in SCENES.values():
            compose_config([f"scene={scene.name}", *overrides, *scene.overrides])
    own = {**recorded, **{k: list(v) for k, v in (given or {}).items()}}
    OWN_VARIANTS.clear()
    OWN_VARIANTS.update(own)
    if given:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, OWN_VARIANTS_FILE), "w") as fh:
            json.dump(own, fh, indent=1)
    return list(own)


@dataclass
class StudyScene:
    """One validation scene of the study: its overrides, resolutions and headline metric."""

    name: str
    metric: str
    dx: list[float]
    quick_dx: list[float] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)
    quick_overrides: list[str] = field(default_factory=list)
    in_quick: bool = False


SCENES: dict[str, StudyScene] = {
    s.name: s for s in (
        StudyScene("still_tank", "hydrostatic_rms_mean", [0.02, 0.01, 0.005], [0.025, 0.02],
                   ["run.t_end=1.5", "scene.output_dt=0.05"], ["run.t_end=0.5"], in_quick=True),
        StudyScene("dam_break", "surge_front", [0.05, 0.0333333, 0.025], [0.1, 0.08],
                   ["run.t_end=0.59", "scene.output_dt=0.01", "scene.probes=[]"], ["run.t_end=0.45"], in_quick=True),
        StudyScene("dam_break_buchner", "wall_pressure", [0.03, 0.02, 0.015], [],
                   ["scene.output_dt=0.1"]),
        StudyScene("standing_wave", "wave_damping", [0.005, 0.0025, 0.1 / 60], [],
                   ["run.t_end=0.7"]),
        StudyScene("poiseuille", "poiseuille", [1e-4, 5e-5, 2.5e-5]),
        StudyScene("couette", "couette", [1e-4, 5e-5, 2.5e-5]),
        StudyScene("cavity", "cavity", [0.05, 0.0333333, 0.025]),
    )
}


def needs_full_supports(variant: str) -> bool:
    """The variant selects a correction that a free surface refuses (the summation density's mean:
    ``Plugin.needs_full_supports``), read from its composed config."""
    return _needs_full_supports(tuple(variant_overrides(variant)))


@functools.cache
def _needs_full_supports(overrides: tuple[str, ...]) -> bool:
    from sphframe import registry
    from sphframe.cli import compose_config

    corrections = compose_config(list(overrides)).get("correction") or {}
    return any(getattr(registry.get("correction", c["name"]), "needs_full_supports", False)
               for c in corrections.values())


@functools.cache
def scene_config(scene: str) -> dict[str, Any]:
    """The study scene's composed config, with its study overrides (composed once per scene)."""
    from sphframe.cli import compose_config

    return compose_config([f"scene={SCENES[scene].name}", *SCENES[scene].overrides])


@functools.cache
def has_free_surface(scene: str) -> bool:
    """The scene's water has a free surface, by the rule the build refuses such corrections with
    (``sphframe.configure.free_surface``), read from its composed config."""
    from sphframe.configure import free_surface
    from sphframe.schema import SCENE_PARAMS, check_block

    cfg = scene_config(scene)
    return bool(free_surface(check_block(cfg["scene"], SCENE_PARAMS, "scene"), cfg["geometry"]))


def replaces_physical_viscosity(variant: str) -> bool:
    """The variant selects another form of the fluid's physical viscosity (a viscosity plugin that
    ``carries_nu``, the stress form), or is such a variant's partner (``VISCOUS_FORM_PARTNERS``)."""
    from sphframe import registry

    chosen = [o.split("=", 1)[1] for o in variant_overrides(variant) if o.startswith("viscosity=")]
    return variant in VISCOUS_FORM_PARTNERS or any(registry.get("viscosity", name).carries_nu for name in chosen)


@functools.cache
def has_physical_viscosity(scene: str) -> bool:
    """The scene's own viscous term is the fluid's physical viscosity (a plugin that ``carries_nu``, with
    fluid.nu > 0), read from its composed config. Elsewhere (water with Monaghan's artificial viscosity
    only) the stress form would replace the artificial viscosity the scene needs."""
    from sphframe import registry

    cfg = scene_config(scene)
    return bool(registry.get("viscosity", cfg["viscosity"]["name"]).carries_nu and float(cfg["fluid"]["nu"]) > 0)


def not_applicable(scene: StudyScene, variant: str) -> str:
    """Why ``variant`` is not run on ``scene`` ('' where it is), recorded as the member's status: a
    variant that needs full supports runs only where the water fills the box ("free surface"), one that
    replaces the physical viscosity only where the scene has one ("no physical viscosity")."""
    if needs_full_supports(variant) and has_free_surface(scene.name):
        return "free surface"
    if replaces_physical_viscosity(variant) and not has_physical_viscosity(scene.name):
        return "no physical viscosity"
    return ""


def applies(scene: StudyScene, variant: str) -> bool:
    """The variant runs on the scene (``not_applicable`` gives no reason against it)."""
    return not not_applicable(scene, variant)


def slug(text: str) -> str:
    return text.replace("+", "plus_").replace("/", "_")


def member_dir(out: str, scene: str, variant: str, dx: float) -> str:
    return os.path.join(out, scene, slug(variant), f"dx_{dx:.4g}")


def member_overrides(scene: StudyScene, variant: str, dx: float, quick: bool, threads: int) -> list[str]:
    extra = scene.quick_overrides if quick else []
    return ([f"scene={scene.name}"] + variant_overrides(variant) + scene.overrides + extra
            + [f"run.dx={dx}", f"run.threads={threads}", "run.progress=false"])


def finished(path: str) -> bool:
    """``path`` holds a complete run (status attribute ``complete``)."""
    from sphframe.run_folder import existing_result

    return existing_result(os.path.dirname(path)) == "complete"


def made_from(folder: str, overrides: list[str]) -> bool:
    """The complete member in ``folder`` was made from the config ``overrides`` compose to now (threads
    and progress aside, as a sweep member: :func:`sphframe.sweep.finished`). A member made before a
    change to a default, a preset or the study's overrides was not, and runs again."""
    from sphframe import sweep
    from sphframe.cli import compose_config

    return sweep.finished(folder, compose_config(overrides))


REFUSED = "refused"  # the member's config was refused before any compute (no sim.nc): status "refused"
REFUSED_FILE = "refused.txt"  # in the member's folder: the refusal's message, so that a later collect knows it


def run_member(overrides: list[str], out_dir: str, log: Callable[[str], None]) -> str:
    """Run one member; returns '' on success or the reason it failed, which starts with ``REFUSED`` where
    its config was refused before any compute (a wide kernel in a periodic box too short for it, say)."""
    from sphframe import runner
    from sphframe.cli import compose_config
    from sphframe.registry import ConfigError

    refusal = os.path.join(out_dir, REFUSED_FILE)
    try:
        runner.run(compose_config(overrides), out_dir, log=lambda s: None, replace_unfinished=True)
        if os.path.exists(refusal):
            os.remove(refusal)
        return ""
    except ConfigError as err:
        log(f"  refused: {err}")
        os.makedirs(out_dir, exist_ok=True)
        with open(refusal, "w") as fh:
            fh.write(f"{err}\n")
        return f"{REFUSED}: {err}"
    except Exception as err:  # a failing member is a finding: record it, go on
        log(f"  failed: {type(err).__name__}: {err}")
        return f"{type(err).__name__}: {err}"


TIMING_FILE = "timing_rounds.json"  # in a member's folder: the stepping times of its timing rounds
TIMING_SCRATCH = "timing_round"  # the sub-folder a timing round runs in, removed after it


def timing_rounds(folder: str) -> list[dict[str, float]]:
    """The timing rounds recorded in a member's folder (its ``TIMING_FILE``), oldest first."""
    path = os.path.join(folder, TIMING_FILE)
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        return list(json.load(fh))


def time_member(overrides: list[str], folder: str, log: Callable[[str], None]) -> None:
    """Run a complete member again, for its stepping time only: into ``folder/TIMING_SCRATCH``, which is
    removed afterwards, its cost (seconds, steps, particle-steps per second) appended to the member's
    ``TIMING_FILE``. The run is deterministic, so it takes the member's steps. A rerun that fails is
    logged and records nothing (the member itself stays complete)."""
    from sphframe import runner
    from sphframe.cli import compose_config

    scratch = os.path.join(folder, TIMING_SCRATCH)
    shutil.rmtree(scratch, ignore_errors=True)
    try:
        cost = runner.run(compose_config(overrides), scratch, log=lambda s: None, replace_unfinished=True).cost
    except Exception as err:  # the member itself completed: a failed rerun only loses a time
        log(f"  timing round failed: {type(err).__name__}: {err}")
        return
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    rounds = timing_rounds(folder) + [{k: float(cost[k]) for k in ("seconds", "steps", "particle_steps_per_s")}]
    with open(os.path.join(folder, TIMING_FILE), "w") as fh:
        json.dump(rounds, fh)


def study_members(out: str, scenes: list[StudyScene], variants: list[str], quick: bool
                  ) -> Iterator[tuple[StudyScene, str, float, str]]:
    """(scene, variant, dx, member folder) of every member that applies, in the study's order."""
    for scene in scenes:
        for variant in variants:
            if applies(scene, variant):
                for dx in (scene.quick_dx if quick else scene.dx):
                    yield scene, variant, dx, member_dir(out, scene.name, variant, dx)


def run_timing_rounds(members: list[tuple[StudyScene, str, float, str]], rounds: int, quick: bool, threads: int,
                      log: Callable[[str], None], t0: float) -> None:
    """Time each complete member of ``members`` again, round after round, until it has been timed
    ``rounds`` times (its first run and the rounds already recorded in its folder count). A round
    changes no member's results, only its ``TIMING_FILE``."""
    complete = [m for m in members if finished(os.path.join(m[3], "sim.nc"))]
    for k in range(2, rounds + 1):
        for scene, variant, dx, folder in complete:
            if 1 + len(timing_rounds(folder)) >= k:
                continue
            log(f"{scene.name} {variant} dx={dx:g}: timing round {k} ({time.perf_counter() - t0:.0f} s into the study)")
            time_member(member_overrides(scene, variant, dx, quick, threads), folder, log)


def run_study(out: str, quick: bool = False, threads: int = 0, scenes: list[str] | None = None,
              variants: list[str] | None = None, log: Callable[[str], None] = print,
              collect_only: bool = False, rounds: int = 1, own_variants: dict[str, list[str]] | None = None
              ) -> xr.Dataset:
    """Run (or reuse) every member and write study.nc, study.md and pareto.png into ``out``.
    ``collect_only``: run no member, only gather those already in ``out`` (to redraw the tables and
    the figure after a change to them, without running the failed members again).
    ``rounds`` > 1: after every member has run, run each complete member again, round after round,
    until it has been timed ``rounds`` times (its first run included; rounds already recorded count);
    its stepping time is then the least of them (:func:`collect`). A round runs every member once, so
    its times are spread over the whole study's length, and another tenant's load on a shared machine
    reaches few of one member's rounds.
    ``own_variants`` (name: overrides): variants of the user's own, run with the chosen ones (all the
    built-in ones and those ``out`` recorded, where ``variants`` is None); see :func:`use_own_variants`."""
    chosen = [SCENES[s] for s in (scenes or [s for s in SCENES if SCENES[s].in_quick or not quick])]
    own = use_own_variants(out, own_variants)
    variants = list(dict.fromkeys([*(list(VARIANTS) + own if variants is None else variants),
                                   *(own_variants or {})]))
    unknown = [v for v in variants if v not in VARIANTS and v not in OWN_VARIANTS]
    if unknown:
        from sphframe.registry import ConfigError

        raise ConfigError(f"--variants {unknown[0]} is not a variant; allowed: {', '.join([*VARIANTS, *own])} "
                          f"(built-in, and the own ones of {out})")
    failures: dict[tuple[str, str, float], str] = {}
    t0 = time.perf_counter()
    members = [] if collect_only else list(study_members(out, chosen, variants, quick))
    for scene, variant, dx, folder in members:
        overrides = member_overrides(scene, variant, dx, quick, threads)
        replace = finished(os.path.join(folder, "sim.nc"))
        if replace and made_from(folder, overrides):
            log(f"{scene.name} {variant} dx={dx:g}: already complete")
            continue
        if replace:
            log(f"{scene.name} {variant} dx={dx:g}: complete, but made from another config (the code's defaults, the "
                "variant or the study's overrides changed since): running it again")
            if os.path.exists(os.path.join(folder, TIMING_FILE)):
                os.remove(os.path.join(folder, TIMING_FILE))  # the old member's times
            overrides = overrides + ["run.overwrite=true"]
        log(f"{scene.name} {variant} dx={dx:g}: running ({time.perf_counter() - t0:.0f} s into the study)")
        why = run_member(overrides, folder, log)
        if why:
            failures[(scene.name, variant, dx)] = why
    if rounds > 1:
        run_timing_rounds(members, rounds, quick, threads, log, t0)
    ran = {}  # with --collect-only, the study time and machine of the run that made the members
    if collect_only and os.path.exists(os.path.join(out, "study.nc")):
        with xr.open_dataset(os.path.join(out, "study.nc")) as before:
            ran = {k: v for k, v in before.attrs.items() if k == "study_seconds" or k.startswith("machine_")}
    ds = collect(out, chosen, variants, quick)
    elapsed = time.perf_counter() - t0
    ds.attrs["study_seconds"] = elapsed
    ds.attrs.update({f"machine_{k}": v for k, v in machine().items()})
    ds.attrs.update(ran)
    ds.to_netcdf(os.path.join(out, "study.nc"))
    with open(os.path.join(out, "study.md"), "w") as fh:
        fh.write(markdown(ds))
    pareto_plot(ds, os.path.join(out, "pareto.png"), log)
    log(f"study: {len(chosen)} scenes x {len(variants)} variants in {elapsed:.0f} s; "
        + ("ran none (--collect-only)" if collect_only else f"{len(failures)} members failed")
        + f"; wrote {out}/study.nc, study.md, pareto.png")
    return ds


COSTS = {"wall_seconds": "cost_seconds", "compile_seconds": "cost_compile_seconds",
         "particle_steps_per_s": "cost_particle_steps_per_s", "steps": "cost_steps"}


def collect(out: str, scenes: list[StudyScene], variants: list[str], quick: bool = False) -> xr.Dataset:
    """Gather the members' error and cost attributes into one Dataset; a member whose config was
    refused (its folder holds ``REFUSED_FILE`` and no sim.nc) has the status "refused"."""
    levels = max(len(s.quick_dx if quick else s.dx) for s in scenes)
    shape = (len(scenes), len(variants), levels)
    data: dict[str, np.ndarray] = {}
    status = np.full(shape, "not run", dtype=object)
    dx = np.full((len(scenes), levels), np.nan)
    particles = np.full(shape, np.nan)
    definitions: dict[str, str] = {}
    for a, scene in enumerate(scenes):
        for c, h in enumerate(scene.quick_dx if quick else scene.dx):
            dx[a, c] = h
            for b, variant in enumerate(variants):
                why_not = not_applicable(scene, variant)
                if why_not:
                    status[a, b, c] = why_not
                    continue
                folder = member_dir(out, scene.name, variant, h)
                path = os.path.join(folder, "sim.nc")
                if not os.path.exists(path):
                    if os.path.exists(os.path.join(folder, REFUSED_FILE)):
                        status[a, b, c] = REFUSED
                    continue
                with xr.open_dataset(path) as m:
                    attrs = dict(m.attrs)
                status[a, b, c] = str(attrs.get("status", "unknown"))
                particles[a, b, c] = float(attrs.get("particles_fluid", 0)) + float(attrs.get("particles_wall", 0))
                for key, value in attrs.items():
                    if key.startswith("error_") and not key.endswith(("_definition", "_reference")) \
                            and key != "error_metrics":
                        data.setdefault(key, np.full(shape, np.nan))[a, b, c] = float(value)
                        definitions[key] = str(attrs.get(f"{key}_definition", ""))
                    if key in COSTS.values():
                        name = next(k for k, v in COSTS.items() if v == key)
                        data.setdefault(name, np.full(shape, np.nan))[a, b, c] = float(value)
                timed = data.setdefault("timing_rounds", np.full(shape, np.nan))
                timed[a, b, c] = 1
                if status[a, b, c] == "complete":
                    least_time(data, (a, b, c), timing_rounds(folder))
    dims = ("scene", "variant", "level")
    ds = xr.Dataset(coords={"scene": [s.name for s in scenes], "variant": variants, "level": np.arange(levels)})
    ds["dx"] = (("scene", "level"), dx, {"units": "m", "long_name": "particle spacing"})
    ds["status"] = (dims, status.astype(str))
    ds["particles"] = (dims, particles, {"long_name": "fluid + wall particles"})
    for key, arr in data.items():
        ds[key] = (dims, arr, {"long_name": definitions.get(key, key)})
    if "timing_rounds" in ds:
        ds["timing_rounds"].attrs["long_name"] = ("runs of the member timed; wall_seconds and particle_steps_per_s "
                                                 "are its least stepping time's")
    ds["headline"] = (("scene",), [s.metric for s in scenes])
    err = np.full(shape, np.nan)
    for a, scene in enumerate(scenes):
        if f"error_{scene.metric}" in ds:
            err[a] = ds[f"error_{scene.metric}"].values[a]
    ds["error"] = (dims, err, {"long_name": "the scene's headline error metric (see headline)"})
    order = np.full((len(scenes), len(variants)), np.nan)
    for a in range(len(scenes)):
        for b in range(len(variants)):
            order[a, b] = convergence_order(dx[a], err[a, b])
    ds["order"] = (("scene", "variant"), order, {"long_name": "observed convergence order: slope of log(error) "
                                                              "against log(dx), least squares"})
    ds.attrs["variants"] = "; ".join(f"{k}: {' '.join(variant_overrides(k))}" for k in variants)
    return ds


def least_time(data: dict[str, np.ndarray], at: tuple[int, int, int], rounds: list[dict[str, float]]) -> None:
    """A member's cost from the least stepping time over its first run and its timing ``rounds`` (those
    that took its steps), and how many runs that was (``timing_rounds``)."""
    steps = data["steps"][at] if "steps" in data else math.nan
    same = [r for r in rounds if r["steps"] == steps]
    data["timing_rounds"][at] = 1 + len(same)
    for r in same:
        if r["seconds"] < data["wall_seconds"][at]:
            data["wall_seconds"][at] = r["seconds"]
            data["particle_steps_per_s"][at] = r["particle_steps_per_s"]


def convergence_order(dx: np.ndarray, err: np.ndarray) -> float:
    """Least-squares slope of log(err) against log(dx) over the finite, positive pairs."""
    ok = np.isfinite(dx) & np.isfinite(err) & (err > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(dx[ok]), np.log(err[ok]), 1)[0])


def pareto_front(seconds: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Indices of the members on the Pareto front of error against wall time, fastest first: those that
    no other member matches on both, as fast or faster and as accurate or more, being better at one. A
    member with a nan time or error is not on it."""
    ok = np.flatnonzero(np.isfinite(seconds) & np.isfinite(error))
    best = math.inf
    front = []
    for k in ok[np.lexsort((error[ok], seconds[ok]))]:
        if error[k] < best:
            front.append(int(k))
            best = float(error[k])
    return np.array(front, dtype=int)


def scene_front(s: xr.Dataset) -> list[tuple[str, int]]:
    """(variant, level) of one scene's complete members on its Pareto front, fastest first."""
    members = [(str(v), int(k)) for v in s.variant.values for k in s.level.values
               if str(s.status.sel(variant=v, level=k).values) == "complete"]
    if not members or "wall_seconds" not in s:
        return []
    seconds = np.array([float(s.wall_seconds.sel(variant=v, level=k)) for v, k in members])
    error = np.array([float(s.error.sel(variant=v, level=k)) for v, k in members])
    return [members[k] for k in pareto_front(seconds, error)]


def cost_base(variant: str) -> str | None:
    """The variant a variant's cost is measured against: improved for the improved family, traditional
    for the rest, none for traditional itself."""
    if variant == "traditional":
        return None
    return "improved" if variant.startswith("improved/") else "traditional"


COST_MIN_SECONDS = 1.0  # a member's stepping shorter than this measures the start-up of each step, not its pair loops


def cost_ratios(ds: xr.Dataset, min_seconds: float = COST_MIN_SECONDS) -> dict[str, tuple[str, float, float, float, int]]:
    """Per variant: (its base, and the median, least and largest over the members both completed of
    its time per particle-step over the base's, and how many members that is). The ratio of one run's
    members on one machine, so the machine's speed cancels out. Only members whose base stepped for at
    least ``min_seconds`` count: the channels' coarse members step for 0.1 s, in which the fixed cost of
    each step and of the output outweighs the pair loops whose cost the ratio is to measure."""
    out: dict[str, tuple[str, float, float, float, int]] = {}
    if "particle_steps_per_s" not in ds:
        return out
    done = ds.status == "complete"
    for variant in ds.variant.values:
        base = cost_base(str(variant))
        if base is None or base not in ds.variant.values:
            continue
        both = (done.sel(variant=variant) & done.sel(variant=base)).values \
            & (ds.wall_seconds.sel(variant=base).values >= min_seconds)
        ratio = (ds.particle_steps_per_s.sel(variant=base) / ds.particle_steps_per_s.sel(variant=variant)).values
        ratio = ratio[both & np.isfinite(ratio)]
        if ratio.size:
            out[str(variant)] = (base, float(np.median(ratio)), float(ratio.min()), float(ratio.max()), int(ratio.size))
    return out


def markdown(ds: xr.Dataset) -> str:
    """One table per scene: error, stepping wall time (s) and M particle-steps/s per variant and dx."""
    out = ["# Accuracy against cost\n"]
    if "machine_cpu" in ds.attrs:
        out.append(f"\nWall times measured on {ds.attrs['machine_cpu']}, {ds.attrs['machine_cores']} cores.\n")
    if "timing_rounds" in ds and np.nanmax(ds.timing_rounds.values, initial=1) > 1:
        timed = ds.timing_rounds.values[ds.status.values == "complete"]
        least, most = int(np.nanmin(timed)), int(np.nanmax(timed))
        out.append(f"\nEach time is the least of the member's {least if least == most else f'{least}-{most}'} "
                   "timed runs, round after round (`--rounds`).\n")
    for scene in ds.scene.values:
        s = ds.sel(scene=scene)
        levels = [int(k) for k in s.level.values if np.isfinite(s.dx.sel(level=k))]
        head = " | ".join(f"dx = {float(s.dx.sel(level=k)) * 1000:.3g} mm" for k in levels)
        out.append(f"\n## {scene}: error_{str(s.headline.values)} "
                   f"({s.error.attrs.get('long_name', '')})\n")
        defn = ds[f"error_{s.headline.values}"].attrs.get("long_name", "") if f"error_{s.headline.values}" in ds else ""
        if defn:
            out.append(f"\n{defn}. Each cell: error / wall time of the stepping (s) / M particle-steps per s.\n")
        out.append(f"\n| variant | {head} | order |\n|---|{'---|' * len(levels)}---|\n")
        for variant in s.variant.values:
            v = s.sel(variant=variant)
            cells = []
            for k in levels:
                st = str(v.status.sel(level=k).values)
                if st != "complete":
                    cells.append("failed" if st.startswith("stopped") else st)
                    continue
                cells.append(f"{float(v.error.sel(level=k)):.3g} / {float(v.wall_seconds.sel(level=k)):.1f} / "
                             f"{float(v.particle_steps_per_s.sel(level=k)) / 1e6:.2f}")
            out.append(f"| {variant} | {' | '.join(cells)} | {float(v.order):.2f} |\n")
        front = scene_front(s)
        if front:
            out.append("\nPareto front, fastest first (no other member is both faster and more accurate): "
                       + "; ".join(f"{v} at {float(s.dx.sel(level=k)) * 1000:.3g} mm "
                                   f"({float(s.error.sel(variant=v, level=k)):.3g} in "
                                   f"{float(s.wall_seconds.sel(variant=v, level=k)):.2g} s)" for v, k in front)
                       + ".\n")
    ratios = cost_ratios(ds)
    if ratios:
        out.append("\n## Cost per particle-step\n\nEach variant's time per particle-step over its base's, "
                   f"over the members both completed in this run whose base stepped for {COST_MIN_SECONDS:g} s or more.\n\n"
                   "| variant | against | median | least | largest | members |\n|---|---|---|---|---|---|\n")
        for variant, (base, med, low, high, n) in ratios.items():
            out.append(f"| {variant} | {base} | {med:.2f} | {low:.2f} | {high:.2f} | {n} |\n")
    return "".join(out)


def _plain_log_labels(axis: Any) -> None:
    """Label a log axis in plain numbers (0.2, 5, 30): the decades and, between them, the 2s, 3s and 5s. An
    axis spanning less than a decade otherwise labels every minor tick in 10^x form, and they overlap."""
    from matplotlib.ticker import FuncFormatter

    def label(value: float, _pos: int) -> str:
        if value <= 0:
            return ""
        mantissa = value / 10.0 ** math.floor(math.log10(value) + 1e-9)
        return f"{value:g}" if min(abs(mantissa - k) for k in (1.0, 2.0, 3.0, 5.0)) < 1e-6 else ""

    plain = FuncFormatter(label)
    axis.set_major_formatter(plain)
    axis.set_minor_formatter(plain)


def pareto_plot(ds: xr.Dataset, path: str, log: Callable[[str], None] = print) -> None:
    """Error against stepping wall time per scene, one line per variant through its resolutions. The
    variants with a member on the scene's Pareto front are drawn in colour (the same colour in every
    panel) and named in the panel's legend, the front itself as a black step line; the other variants
    are thin grey lines."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("study: matplotlib is not installed (pip install -e '.[plot]'); no pareto.png")
        return
    scenes = list(ds.scene.values)
    ncol = min(3, len(scenes))
    nrow = (len(scenes) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.8 * ncol, 3.9 * nrow), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.set_visible(False)
    palette = plt.get_cmap("tab20")
    colour = {str(v): palette(k % 20) for k, v in enumerate(ds.variant.values)}
    for ax, scene in zip(axes.flat, scenes):
        s = ds.sel(scene=scene)
        if "wall_seconds" not in s:
            continue
        front = scene_front(s)
        on_front = {v for v, _ in front}
        for variant in s.variant.values:
            v = s.sel(variant=variant)
            ok = (v.status == "complete").values & np.isfinite(v.error.values) & np.isfinite(v.wall_seconds.values)
            if not ok.any():
                continue
            if str(variant) in on_front:
                ax.loglog(v.wall_seconds.values[ok], v.error.values[ok], marker="o", ms=4, lw=1.6,
                          color=colour[str(variant)], label=str(variant), zorder=3)
            else:
                ax.loglog(v.wall_seconds.values[ok], v.error.values[ok], marker=".", ms=3, lw=0.7,
                          color="0.75", zorder=1)
        if front:
            t = [float(s.wall_seconds.sel(variant=v, level=k)) for v, k in front]
            e = [float(s.error.sel(variant=v, level=k)) for v, k in front]
            ax.step(t, e, where="post", color="black", lw=1.0, ls="--", label="Pareto front", zorder=4)
        for axis in (ax.xaxis, ax.yaxis):
            _plain_log_labels(axis)
        ax.set_xlabel("wall time of the stepping (s)")
        ax.set_ylabel(f"error_{s.headline.values}")
        ax.set_title(f"{scene} (grey: off the front)", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="sphframe-study", description="accuracy against cost of the SPH variants")
    ap.add_argument("study", choices=["accuracy"], help="the study to run")
    ap.add_argument("--out", default=os.path.join("outputs", "study_accuracy"), help="output folder")
    ap.add_argument("--quick", action="store_true", help="every variant, reduced scenes and resolutions")
    ap.add_argument("--threads", type=int, default=0, help="numba threads per member (0: all cores)")
    ap.add_argument("--scenes", nargs="*", choices=list(SCENES), help="only these scenes")
    ap.add_argument("--variants", nargs="*", help=f"only these variants (built-in: {', '.join(VARIANTS)}; and "
                    "the own ones that --out recorded)")
    ap.add_argument("--variant", nargs="+", action="append", default=[], metavar=("NAME", "OVERRIDE"),
                    help="a variant of your own: its name and its Hydra overrides (e.g. --variant improved/c0x2 "
                         "method=improved eos.c0_factor=20), run with the others; repeat for more")
    ap.add_argument("--collect-only", action="store_true",
                    help="run no member: write study.nc, study.md and pareto.png from the members already in --out")
    ap.add_argument("--rounds", type=int, default=1,
                    help="time each complete member this many times, round after round, and keep its least "
                         "stepping time (default 1: the member's own run)")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds = {args.rounds}; allowed: 1 or more")
    if args.threads < 0:
        ap.error(f"--threads = {args.threads}; allowed: 0 (all cores) or more")
    own: dict[str, list[str]] = {}
    for name, *overrides in args.variant:
        if name in own:
            ap.error(f"--variant {name} is given twice; allowed: each name once")
        own[name] = overrides
    os.makedirs(args.out, exist_ok=True)
    from sphframe.registry import ConfigError

    try:
        ds = run_study(args.out, quick=args.quick, threads=args.threads, scenes=args.scenes,
                       variants=args.variants or None, log=lambda s: print(s, file=sys.stderr, flush=True),
                       collect_only=args.collect_only, rounds=args.rounds, own_variants=own)
    except ConfigError as err:
        ap.error(str(err))
    print(markdown(ds))


if __name__ == "__main__":
    main()
