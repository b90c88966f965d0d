"""Shared helpers: compose a config exactly as the ``sphframe`` command does, and run it."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

from sphframe.cli import compose_config

DATA = Path(__file__).parent / "data"
REFERENCE_DATA = Path(__file__).parent.parent / "plugins" / "data"  # validation references, cited in its README


def make_config(*overrides: str) -> dict[str, Any]:
    """The resolved config for ``overrides``, as plain containers (what the runner receives).

    The command's default method is ``improved``; tests that do not name a method get ``traditional``,
    the baseline, so each test says which method it is about."""
    overrides = list(overrides)
    if not any(o.startswith("method=") for o in overrides):
        overrides.insert(0, "method=traditional")
    return compose_config(overrides)


@pytest.fixture
def config():
    return make_config


def run_silently(cfg: dict[str, Any], out: str | os.PathLike):
    """Run ``cfg`` into the folder ``out`` with progress output and log lines off; returns the simulation."""
    from sphframe import runner

    cfg = dict(cfg)
    cfg["run"] = dict(cfg["run"], progress=False)
    return runner.run(cfg, str(out), log=lambda s: None)


def run_scene(out: str | os.PathLike, *overrides: str):
    """Compose ``overrides`` (as ``make_config``), run them silently into ``out``; returns (simulation,
    dataset of ``out/sim.nc``). For module-scoped fixtures, with ``out = tmp_path_factory.mktemp(...)``."""
    import xarray as xr

    sim = run_silently(make_config(*overrides), out)
    return sim, xr.open_dataset(Path(out) / "sim.nc")


@pytest.fixture
def quiet_run(tmp_path):
    """Run a config into tmp_path without progress output; returns (simulation, run folder)."""

    def _run(cfg: dict[str, Any], name: str = "run"):
        out = os.path.join(tmp_path, name)
        return run_silently(cfg, out), out

    return _run
