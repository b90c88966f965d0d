"""The ``sphframe`` command: a Hydra app that composes the configs and runs (or explains) the graph."""
from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, Callable

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from sphframe.sweep import register_resolvers

CONFIG_DIR = str(Path(__file__).resolve().parent.parent / "configs")
register_resolvers()  # before any config is composed (also in launcher workers, which import this module)


def _plain(cfg: DictConfig) -> dict:
    """The resolved config as plain containers, without the hydra block."""
    out = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(out, dict)
    out.pop("hydra", None)
    return out


def compose_config(overrides: list[str]) -> dict[str, Any]:
    """The resolved config for ``overrides``, composed exactly as the ``sphframe`` command does."""
    from hydra import compose, initialize_config_dir

    check_group_choices(list(overrides))
    try:
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose("config", overrides=list(overrides))
    except Exception:
        check_override_keys(list(overrides))  # an unknown key: the command's message, not Hydra's
        raise
    out = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(out, dict)
    out.pop("explain", None)
    out.pop("resume", None)
    return out


@hydra.main(version_base=None, config_path=CONFIG_DIR, config_name="config")
def app(cfg: DictConfig) -> None:
    """One run; in multirun mode one sweep member, which never raises (see :mod:`sphframe.sweep`)."""
    from hydra.types import RunMode

    from sphframe import runner, sweep

    plain = _plain(cfg)
    explain = bool(plain.pop("explain", False))
    resume = bool(plain.pop("resume", False))
    hc = HydraConfig.get()
    out_dir = hc.runtime.output_dir
    attrs = sweep.override_attrs(hc.overrides.task)
    if hc.mode == RunMode.MULTIRUN and not explain:
        plain["run"] = dict(plain["run"], threads=sweep.member_threads(hc.launcher, int(plain["run"]["threads"])))
        sweep.run_member(lambda: runner.run(plain, out_dir, attrs=attrs, replace_unfinished=True), plain, out_dir, hc)
        return
    guarded(lambda: print(runner.explain(plain)) if explain
            else runner.resume_run(out_dir) if resume else runner.run(plain, out_dir, attrs=attrs))


def guarded(action: Callable[[], object]) -> None:
    """Run ``action``; a config error exits 2, a stopped run 3, an output error 4, each with its message."""
    from sphframe.guard import SimulationError
    from sphframe.output import OutputError
    from sphframe.registry import ConfigError

    try:
        action()
    except ConfigError as err:
        print(f"sphframe: configuration error: {err}", file=sys.stderr)
        sys.exit(2)
    except SimulationError as err:
        print(f"sphframe: run stopped: {err}", file=sys.stderr)
        sys.exit(3)
    except OutputError as err:
        print(f"sphframe: output error: {err}", file=sys.stderr)
        sys.exit(4)


def group_options(group: str) -> list[str]:
    """The options of config group ``group`` (``configs/<group>/*.yaml``), sorted; [] if it is none."""
    folder = Path(CONFIG_DIR) / group
    # hydra's own groups (hydra/launcher, ...) also take the options of installed Hydra plugins
    own = group.isidentifier() and group != "hydra"
    return sorted(f.stem for f in folder.glob("*.yaml")) if own and folder.is_dir() else []


def uses_other_configs(args: list[str]) -> bool:
    """``args`` compose from another config folder or search path, whose groups and keys the checks
    below cannot know (they leave such runs to Hydra)."""
    return any(a.startswith(("hydra.searchpath", "--config-dir", "-cd", "--config-path", "-cp")) for a in args)


def check_group_choices(args: list[str]) -> None:
    """Stop on a config group option that does not exist (``kernel=quintc``) with the key, the value, the
    options and the closest match, as the registry does for a plugin name, before Hydra composes
    anything. Plain choices, lists (``correction=[kgc,mls]``, each option once) and comma sweeps
    (``-m kernel=a,b``) are checked; sweep functions, globs and interpolations, and runs with another
    config search path, are left to Hydra."""
    import re

    from sphframe.registry import ConfigError, closest_match

    if uses_other_configs(args):
        return
    for arg in args:
        key, eq, value = arg.lstrip("+").partition("=")
        options = group_options(key) if eq and not arg.startswith(("-", "~")) else []
        if not options or re.search(r"[()*${}]", value) or value in ("null", "[]"):
            continue
        items = [item.strip().strip("'\"") for item in value.strip("[]").split(",")]
        twice = sorted({item for item in items if items.count(item) > 1})
        if value.startswith("[") and twice:
            raise ConfigError(f"{key} = {value} lists {twice[0]!r} twice; allowed: each {key} once")
        for item in items:
            if item and item not in options:
                raise ConfigError(f"{key} = {item!r} is not a {key} config; allowed: {', '.join(options)} "
                                  f"(configs/{key}/){closest_match(item, options)}")


def sweep_items(value: str) -> list[str] | None:
    """The values an override's value sweeps over (``a,b`` outside brackets: ``["a", "b"]``; one value:
    ``[value]``), or None for a sweep function such as ``range(1,3)``."""
    import re

    if re.match(r"^\s*\w+\(", value):
        return None
    items, depth, start = [], 0, 0
    for k, ch in enumerate(value):
        depth += ch in "[{" and 1 or -(ch in "]}")
        if ch == "," and depth == 0:
            items.append(value[start:k])
            start = k + 1
    return items + [value[start:]]


def config_overrides(args: list[str]) -> list[str]:
    """The overrides of ``args`` that shape the run's config: ``key=value``, ``+key=value``, ``~key=...``,
    without the command's flags (``-m``) and Hydra's own ``hydra.*`` settings."""
    return [a for a in args if "=" in a and not a.startswith("-")
            and not a.partition("=")[0].lstrip("+~").startswith("hydra")]


def member_values(override: str) -> list[str] | None:
    """The one-value overrides a sweep's ``key=a,b`` stands for (``["key=a", "key=b"]``), or None for a
    sweep function (:func:`sweep_items`)."""
    key, _, value = override.partition("=")
    items = sweep_items(value)
    return None if items is None else [f"{key}={item}" for item in items]


MAX_CHECKED_MEMBERS = 64  # a sweep of more combinations than this is left to Hydra


def sweep_members(overrides: list[str]) -> list[tuple[list[str], str]] | None:
    """Each member of the cartesian product that ``overrides`` sweep (``key=a,b``), as (its one-value
    overrides, the swept ones joined by spaces: '' where nothing is swept); None for a sweep function
    or more than ``MAX_CHECKED_MEMBERS`` members."""
    import itertools

    choices = [member_values(a) for a in overrides]
    if None in choices or math.prod(len(c) for c in choices) > MAX_CHECKED_MEMBERS:
        return None
    return [(list(member), " ".join(m for m, c in zip(member, choices) if len(c) > 1))
            for member in itertools.product(*choices)]


def check_override_keys(args: list[str]) -> None:
    """Stop on an override of a key that the composed config does not have (``run.dxx=0.1``,
    ``kernel.hfactor=1.2``) with the key, the value, the keys allowed there and the closest match.
    Hydra's own error for it ("Key 'dxx' is not in struct") lists nothing. The config is composed from
    the group choices and added keys of ``args`` (about 0.2 s, only when ``args`` override a key), once
    per combination of a sweep's group choices (``-m scene=case1,still_tank excitation.period=1.2``
    stops on still_tank, which has no excitation), up to ``MAX_CHECKED_MEMBERS``; sweep functions,
    other config search paths, ``hydra.*`` keys and a composition that fails for another reason are
    left to Hydra."""
    from hydra import compose, initialize_config_dir

    if uses_other_configs(args):
        return
    args = config_overrides(args)

    def is_key(arg: str) -> bool:
        key = arg.partition("=")[0]
        return not arg.startswith(("+", "~")) and "/" not in key and not group_options(key)

    keys = [a for a in args if is_key(a)]
    rest = [a for a in args if not is_key(a)]
    members = sweep_members(rest) if keys else None
    if members is None:
        return
    for member, swept in members:
        try:
            with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
                cfg = compose("config", overrides=member)
        except Exception:  # noqa: BLE001 - Hydra reports it with its own message
            continue
        for arg in keys:
            check_key(cfg, arg, f" (in the sweep member with {swept})" if swept else "")


def wrong_sweep_members(args: list[str]) -> list[str]:
    """In a multirun (``-m``), the message of each member whose config is wrong (``-m
    scene.fill_ratio=0.3,1.2``: the second member's fill ratio; ``run.dx=0.01,0.08``: a dx too coarse
    for the water), each ending with the member's swept values. Each member of the sweep's cartesian
    product is composed and checked as a run checks its config before laying a particle
    (:func:`sphframe.configure.configure`), up to ``MAX_CHECKED_MEMBERS`` members (about 0.12 s each).
    Sweep functions, sweeps defined inside a config (``+sweep=...``), other config search paths and a
    composition that fails for another reason are left to Hydra: []."""
    from sphframe.configure import configure
    from sphframe.registry import ConfigError
    from sphframe.simulation import Simulation

    if not {"-m", "--multirun"} & set(args) or uses_other_configs(args):
        return []
    members = sweep_members(config_overrides(args))
    if members is None or len(members) < 2:  # one member: nothing swept, the run checks its own config
        return []
    wrong = []
    for member, swept in members:
        try:
            configure(Simulation(compose_config(member)))
        except ConfigError as err:
            wrong.append(f"{err} (in the sweep member with {swept})")
        except Exception:  # noqa: BLE001 - Hydra reports it with its own message
            continue
    return wrong


def warn_of_wrong_sweep_members(args: list[str]) -> None:
    """Before a sweep starts, name each member that will fail on its config (:func:`wrong_sweep_members`).
    The sweep still runs: a failing member does not stop the others, and it is recorded as failed in
    the sweep's summary (:mod:`sphframe.sweep`), but the user hears of it now, not when its turn comes."""
    wrong = wrong_sweep_members(args)
    for message in wrong:
        print(f"sphframe: warning: configuration error: {message}; this member will fail without running, "
              f"the others run", file=sys.stderr)
    if wrong:
        sys.stderr.flush()


def check_key(cfg: DictConfig, arg: str, where_swept: str = "") -> None:
    """Stop where the override ``arg`` (``key=value``) names a key that ``cfg`` lacks, with the keys
    allowed there and the closest match; a key below a list is not checked."""
    import difflib

    from omegaconf import ListConfig

    from sphframe.registry import ConfigError

    key, _, value = arg.partition("=")
    node, path = cfg, []
    for part in key.split("."):
        if isinstance(node, ListConfig) or not isinstance(node, DictConfig):
            return
        if part not in node:
            allowed = sorted(k for k in node.keys() if k != "hydra")
            where = ".".join(path)
            owner = (f" of {where} {node['name']!r}" if "name" in node else f" of {where}") if where \
                else " of the config"
            missing = ".".join(path + [part])
            head = f"{key} = {value}" + ("" if missing == key else f": {missing}")
            near = difflib.get_close_matches(part, allowed, n=1)  # only a near one: "period" is no "name"
            raise ConfigError(f"{head} is not a key{owner}{where_swept}; allowed: {', '.join(allowed)}"
                              + (f"; closest match: {near[0]!r}" if near else ""))
        node, path = node[part], path + [part]


def check_run_folders(args: list[str]) -> None:
    """``hydra.run.dir=DIR`` (a run) or ``hydra.sweep.dir=DIR`` (a sweep) must be a folder this process
    can make: Hydra makes it before the app starts, and a folder under a file or in a place it cannot
    write ended in a FileNotFoundError trace from Hydra."""
    import os

    from sphframe.registry import ConfigError
    from sphframe.schema import check_output_dir

    multirun = bool({"-m", "--multirun"} & set(args))
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    for arg in args:
        name, sep, value = arg.partition("=")
        if sep and name.lstrip("+") == key and value and "${" not in value:
            check_output_dir(value, key)
            try:
                os.makedirs(value, exist_ok=True)
            except OSError as err:
                raise ConfigError(f"{key} = {value!r} cannot be made ({err.strerror}); allowed: a folder you can "
                                  f"write to") from err


def main() -> None:
    """``sphframe [overrides]`` runs; ``sphframe resume DIR`` continues DIR from its last checkpoint;
    ``sphframe plugins [KIND | KIND/NAME ...]`` lists the registered plugins with their parameters."""
    if len(sys.argv) >= 2 and sys.argv[1] == "plugins":
        from sphframe import registry

        guarded(lambda: print(registry.describe(sys.argv[2:])))
        return
    guarded(lambda: check_group_choices(sys.argv[1:]))
    guarded(lambda: check_override_keys(sys.argv[1:]))
    guarded(lambda: warn_of_wrong_sweep_members(sys.argv[1:]))
    guarded(lambda: check_run_folders(sys.argv[1:]))  # last: it makes the folder, which a typo should not leave
    if len(sys.argv) >= 2 and sys.argv[1] == "resume":
        if len(sys.argv) != 3:
            print("usage: sphframe resume RUN_DIR", file=sys.stderr)
            sys.exit(2)
        from sphframe import runner

        guarded(lambda: runner.resume_run(sys.argv[2]))
        return
    app()
    from sphframe.sweep import LAST_SWEEP_UNFINISHED

    if LAST_SWEEP_UNFINISHED and LAST_SWEEP_UNFINISHED[0] > 0:  # a sweep's members each ran; say that some failed
        sys.exit(1)


if __name__ == "__main__":
    main()
