"""Nothing is lost (issue 6): a killed run keeps every flushed frame, resumes from its checkpoint to the
same final state, and a write that cannot fit stops the run with a clear message and a readable file."""
from __future__ import annotations

import hashlib
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parent.parent
RUN = ["scene=dam_break", "method=traditional", "run.dx=0.05", "run.t_end=1.5", "run.output_dt=0.02",
       "run.checkpoint_every=5", "run.progress=false", "run.threads=1"]


def sphframe(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphframe", *args], cwd=ROOT, capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> xr.Dataset:
    """The same run, uninterrupted."""
    out = tmp_path_factory.mktemp("uninterrupted")
    assert sphframe(*RUN, f"hydra.run.dir={out}").returncode == 0
    return xr.open_dataset(out / "sim.nc")


@pytest.fixture(scope="module")
def killed(tmp_path_factory) -> Path:
    """The run killed with SIGKILL a moment after its first checkpoint."""
    from conftest import kill_after_first_checkpoint

    out = tmp_path_factory.mktemp("killed")
    kill_after_first_checkpoint(RUN, out, ROOT)
    return out


def test_a_killed_run_leaves_a_readable_file_with_its_frames(killed, reference) -> None:
    with xr.open_dataset(killed / "sim.nc") as ds:
        n = ds.sizes["time"]
        assert ds.attrs["status"] == "running"
        assert 5 <= n < reference.sizes["time"]
        # every frame that was flushed is there, equal to the uninterrupted run's
        for name in ("x", "y", "u", "v", "p", "rho"):
            np.testing.assert_array_equal(ds[name].values, reference[name].values[:n])


def test_a_new_run_into_an_unfinished_folder_is_refused_and_points_to_resume(killed) -> None:
    """The killed run's folder holds frames and a checkpoint: a new run there stops with exit 2 before
    any compute, says how to continue it, and leaves sim.nc as it was. (SIGKILL released the folder's
    lock, so this is the result check speaking, not the lock.)"""
    before = (killed / "sim.nc").read_bytes()
    res = sphframe(*RUN, f"hydra.run.dir={killed}")
    assert res.returncode == 2
    assert (f"hydra.run.dir = '{killed}' already holds an unfinished run (status 'running') with a checkpoint"
            in res.stderr)
    assert f"allowed: sphframe resume {killed} to continue it" in res.stderr and "run.overwrite=true" in res.stderr
    assert (killed / "sim.nc").read_bytes() == before


def test_resume_ends_in_the_state_of_the_uninterrupted_run(killed, reference) -> None:
    res = sphframe("resume", str(killed))
    assert res.returncode == 0, res.stderr
    with xr.open_dataset(killed / "sim.nc") as ds:
        assert ds.attrs["status"] == "complete" and ds.attrs["resumed_at_frame"] >= 5
        assert ds.sizes["time"] == reference.sizes["time"]
        for name in ("x", "y", "u", "v", "p", "rho", "time"):
            np.testing.assert_array_equal(ds[name].values, reference[name].values)
        np.testing.assert_array_equal(ds.probe_pressure.values, reference.probe_pressure.values)
    assert not (killed / "checkpoint.npz").exists()  # a complete run drops its checkpoint
    again = sphframe("resume", str(killed))
    assert again.returncode == 0 and "already complete" in again.stderr


def test_resume_without_a_checkpoint_is_a_config_error(tmp_path) -> None:
    res = sphframe("resume", str(tmp_path))
    assert res.returncode == 2
    assert f"resume: {tmp_path / 'sim.nc'} is not a readable sphframe run (" in res.stderr
    assert "; allowed: a run folder holding sim.nc and checkpoint.npz" in res.stderr


def _file_size_limit() -> None:
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (2_000_000, 2_000_000))


def test_a_write_that_cannot_fit_stops_the_run_and_keeps_the_file(tmp_path) -> None:
    """A 2 MB file-size limit stands in for a full disk. Frames every 10 ms (151 of about 42 kB) cannot
    fit at all: the run stops before any compute (exit 2) and names the interval that fits, 32 ms. At
    40 ms the frames' own bytes fit (38 frames, 1.6 MB), but the file's bookkeeping and the writer's
    margin (twice a frame plus 1 MiB) do not: the run stops (exit 4) before the frame that would not
    fit, says so, and sim.nc stays readable with the frames written so far."""
    early = sphframe(*RUN, "run.output_dt=0.01", f"hydra.run.dir={tmp_path / 'early'}", preexec_fn=_file_size_limit)
    assert early.returncode == 2
    assert ("run.output_dt = 0.01 writes at least 151 frames" in early.stderr
            and "allowed: run.output_dt >= 0.032 s here" in early.stderr)
    assert not (tmp_path / "early" / "sim.nc").exists()
    res = sphframe(*RUN, "run.output_dt=0.04", f"hydra.run.dir={tmp_path}", preexec_fn=_file_size_limit)
    assert res.returncode == 4
    assert "no room for frame" in res.stderr and "frames written so far are kept" in res.stderr
    with xr.open_dataset(tmp_path / "sim.nc") as ds:
        assert ds.sizes["time"] > 5
        assert ds.attrs["status"].startswith("stopped: no room for frame")
        assert np.isfinite(ds.x.values).all()


def test_a_complete_result_is_not_overwritten_without_run_overwrite(config, tmp_path) -> None:
    """A second run into a folder whose sim.nc is complete stops before any compute, names the key, the
    folder and what is allowed, and leaves the file as it was; ``run.overwrite=true`` replaces it."""
    from sphframe import runner
    from sphframe.registry import ConfigError

    short = config("scene=still_tank", "run.t_end=0.01", "run.output_dt=0.005", "run.progress=false")
    runner.run(short, str(tmp_path), log=lambda s: None)
    before = (tmp_path / "sim.nc").read_bytes()
    longer = config("scene=still_tank", "run.t_end=0.02", "run.output_dt=0.005", "run.progress=false")
    with pytest.raises(ConfigError) as info:
        runner.run(longer, str(tmp_path), log=lambda s: None)
    assert str(info.value) == (f"hydra.run.dir = '{tmp_path}' already holds a complete run in {tmp_path}/sim.nc; "
                               f"allowed: a folder without sim.nc, or run.overwrite=true to replace it")
    assert (tmp_path / "sim.nc").read_bytes() == before
    runner.run(config("scene=still_tank", "run.t_end=0.02", "run.output_dt=0.005", "run.progress=false",
                      "run.overwrite=true"), str(tmp_path), log=lambda s: None)
    with xr.open_dataset(tmp_path / "sim.nc") as ds:
        assert ds.attrs["status"] == "complete" and ds.time.values[-1] == pytest.approx(0.02)


READER = """
import hashlib, sys, time
import xarray as xr
for attempt in range(20):  # a read that meets the writer's flush half done is tried again
    try:
        with xr.open_dataset(sys.argv[1]) as ds:
            print(ds.attrs["status"], ds.sizes["time"], hashlib.sha256(ds.x.values[:5].tobytes()).hexdigest())
        break
    except (OSError, RuntimeError, KeyError, IndexError) as err:
        error = err
        time.sleep(0.1)
else:
    sys.exit(f"could not read the running file: {error}")
"""


def test_a_running_simulation_can_be_read_and_its_folder_is_locked(config, reference, tmp_path) -> None:
    """While a run writes sim.nc: (1) xarray in a separate process, with HDF5's defaults (file locking on,
    sphframe not imported), opens the file and reads the frames written so far, equal to those of the
    uninterrupted run; (2) a second run into the folder stops before any compute, naming the writer's pid.
    After the writer is killed, its lock is gone. (sphframe/run_folder.py)"""
    from sphframe import runner
    from sphframe.registry import ConfigError
    from sphframe.run_folder import FolderLock

    long_run = [o for o in RUN if not o.startswith("run.t_end")] + ["run.t_end=60"]
    proc = subprocess.Popen([sys.executable, "-m", "sphframe", *long_run, f"hydra.run.dir={tmp_path}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while not (tmp_path / "checkpoint.npz").exists():
            assert proc.poll() is None and time.time() < deadline, "the run ended before its first checkpoint"
            time.sleep(0.02)
        env = {k: v for k, v in os.environ.items() if k != "HDF5_USE_FILE_LOCKING"}
        read = subprocess.run([sys.executable, "-c", READER, str(tmp_path / "sim.nc")], env=env,
                              capture_output=True, text=True, timeout=120)
        assert read.returncode == 0, read.stderr
        status, frames, digest = read.stdout.split()
        assert status == "running" and int(frames) >= 5, read.stdout + read.stderr
        assert digest == hashlib.sha256(reference.x.values[:5].tobytes()).hexdigest()

        with pytest.raises(ConfigError) as info:
            runner.run(config(*RUN, "run.overwrite=true"), str(tmp_path), log=lambda s: None)
        assert str(info.value) == (f"hydra.run.dir = '{tmp_path}' is being written by another sphframe run "
                                   f"(pid {proc.pid}); allowed: a folder no run is writing, or wait until that "
                                   f"run ends")
        assert proc.poll() is None  # the refused run did not disturb the writer
    finally:
        proc.kill()
        proc.wait()
    FolderLock(str(tmp_path)).acquire().release()
