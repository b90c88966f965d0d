"""Shared helpers: compose a config exactly as the ``sphframe`` command does, and run it."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

from sphframe.cli import compose_config
from sphframe.threads import THREADS_ENV

# The suite runs in two pytest-xdist workers (pyproject.toml addopts): one numba thread each, for the
# runs in this process and the processes it starts, so two workers never put four threads on two
# cores (docs/speed.md: a descheduled thread stalls every parallel kernel call). run.threads = 0 reads
# the variable at run time, so setting it after the imports is in time.
if os.environ.get("PYTEST_XDIST_WORKER") and not os.environ.get(THREADS_ENV, "").strip():
    os.environ[THREADS_ENV] = "1"  # an empty value counts as unset, as in sphframe.threads.default_threads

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


def run_python(code: str, *args: str, env: dict[str, str] | None = None, timeout: float = 600) -> str:
    """Run ``python -c code args`` in a fresh process with ``env`` on top of this one's environment;
    asserts that it exits 0 (with its stderr's end) and returns its stdout."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code, *args], env={**os.environ, **(env or {})},
                          capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def run_force_pass(sim) -> None:
    """Neighbour search (which sorts the particles into their cells), EOS and the fused force pass of
    ``sim``, once, without stepping: every term's accumulators are filled for the current positions."""
    for name in ("neighbour_search", "eos", "forces"):
        sim.graph.get(name).run()


@pytest.fixture
def quiet_run(tmp_path):
    """Run a config into tmp_path without progress output; returns (simulation, run folder)."""

    def _run(cfg: dict[str, Any], name: str = "run"):
        out = os.path.join(tmp_path, name)
        return run_silently(cfg, out), out

    return _run


# The modules that take longest (cold caches, one thread each), first, longest first (session 28's
# module times, 400 s for the stability suite down to 36 s for the standing wave): the workers take whole
# modules (--dist loadfile) in collection order, so the longest start at once instead of ending the run
# alone, and the short ones fill in at the end.
LONGEST_FIRST = ("test_stability.py", "test_study.py", "test_couette.py", "test_sloshing.py", "test_loads.py",
                 "test_diffusion.py", "test_cdsbt.py", "test_sweeps.py", "test_output.py", "test_still_tank.py",
                 "test_poiseuille.py", "test_nothing_lost.py", "test_guard.py", "test_plot.py",
                 "test_integrators.py", "test_standing_wave.py")


def pytest_collection_modifyitems(config, items) -> None:
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: file order kept within


def kill_after_first_checkpoint(args: list[str], out: Path, cwd: Path) -> None:
    """Start ``python -m sphframe ARGS hydra.run.dir=OUT`` and kill it with SIGKILL a moment (0.3 s)
    after it wrote its first checkpoint; fails if the run ends before that."""
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "sphframe", *args, f"hydra.run.dir={out}"], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not (Path(out) / "checkpoint.npz").exists():
        assert proc.poll() is None and time.time() < deadline, "the run ended before its first checkpoint"
        time.sleep(0.02)
    time.sleep(0.3)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
