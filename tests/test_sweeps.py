"""Hydra multirun sweeps: joblib and submitit_local launchers, provenance, open_sweep, failures, reruns.

Each sweep runs ``python -m sphframe -m ...`` in a subprocess (as a user would) on tiny members:
case 1 at dx = 20 mm for 0.05 s (about 160-240 fluid particles, 3 probes), one numba thread each."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sphframe import analysis, sweep

ROOT = Path(__file__).resolve().parent.parent
TINY = ["scene=case1", "run.dx=0.02", "run.t_end=0.05", "run.progress=false", "run.output_dt=0.025"]
GRID = ["scene.fill_ratio=0.3,0.4", "excitation.period=1.0,1.2"]


def multirun(sweep_dir: Path, *overrides: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """``sphframe -m overrides`` into ``sweep_dir``; one numba thread per member."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sphframe", "-m", *overrides, f"hydra.sweep.dir={sweep_dir}"]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def sim_files(sweep_dir: Path) -> list[Path]:
    return sorted(p for p in sweep_dir.rglob("sim.nc") if ".submitit" not in p.parts)


@pytest.fixture(scope="module")
def joblib_sweep(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    pytest.importorskip("hydra_plugins.hydra_joblib_launcher")
    d = tmp_path_factory.mktemp("joblib") / "sweep"
    res = multirun(d, *TINY, *GRID, "hydra/launcher=local", "hydra.launcher.n_jobs=2")
    assert res.returncode == 0, res.stderr[-3000:]
    return d, res


def test_joblib_2x2_writes_four_members(joblib_sweep):
    d, res = joblib_sweep
    files = sim_files(d)
    assert len(files) == 4
    assert "n_jobs=2" in res.stdout + res.stderr  # Hydra's launcher line: two parallel workers
    assert "4 complete, 0 skipped" in res.stderr
    names = sorted(p.parent.name for p in files)
    assert "excitation.period=1.0,run.dx=0.02,run.output_dt=0.025,run.t_end=0.05," \
           "scene.fill_ratio=0.3,scene=case1" in names


def test_members_carry_their_overrides(joblib_sweep):
    d, _ = joblib_sweep
    for f in sim_files(d):
        with xr.open_dataset(f) as ds:
            assert ds.attrs["status"] == "complete"
            assert ds.attrs["override_scene.fill_ratio"] in ("0.3", "0.4")
            assert ds.attrs["override_excitation.period"] in ("1.0", "1.2")
            assert "scene.fill_ratio=" in ds.attrs["overrides"]
            assert ds.attrs["numba_threads"] == 1  # 2 workers share the cores (NUMBA_NUM_THREADS=1 here)
            assert f"scene.fill_ratio={ds.attrs['override_scene.fill_ratio']}" in f.parent.name


def test_open_sweep_dims_and_coords(joblib_sweep):
    d, _ = joblib_sweep
    ds = analysis.open_sweep(d)
    assert set(ds["probe_pressure"].dims) == {"period", "fill_ratio", "probe_time", "probe"}
    np.testing.assert_allclose(ds["fill_ratio"].values, [0.3, 0.4])
    np.testing.assert_allclose(ds["period"].values, [1.0, 1.2])
    assert list(ds["probe"].values) == ["P1", "P2", "P3"]
    assert ds["fill_ratio"].attrs["override_key"] == "scene.fill_ratio"
    assert ds["probe_pressure"].chunks is not None  # lazy (dask)
    assert (ds["status"] == "complete").all()
    # each cell holds its own member: the fluid depth follows the fill ratio
    depth = ds["derived_fluid_depth"].sel(period=1.2)
    assert float(depth.sel(fill_ratio=0.4)) > float(depth.sel(fill_ratio=0.3))
    for point in analysis.grid_points(ds):
        member = str(ds["member_dir"].sel(point).values)
        assert f"scene.fill_ratio={point['fill_ratio']:g}" in member and f"excitation.period={point['period']}" in member
    m = analysis.probe_metrics(ds).compute()
    assert np.isfinite(m["peak_pressure"].sel(probe="P2")).all()


def test_rerun_skips_finished_members(joblib_sweep):
    d, _ = joblib_sweep
    before = {p: p.stat().st_mtime_ns for p in sim_files(d)}
    res = multirun(d, *TINY, *GRID, "hydra/launcher=local", "hydra.launcher.n_jobs=2")
    assert res.returncode == 0, res.stderr[-3000:]
    assert "0 complete, 4 skipped" in res.stderr
    assert res.stderr.count("already complete") >= 4
    assert {p: p.stat().st_mtime_ns for p in sim_files(d)} == before


def test_sweep_figure_and_table(joblib_sweep, tmp_path, capsys):
    """resonance.png has a peak and an RMS panel per probe, each cell its member's metric; the ablation
    table has one row per grid point with its values, status and metrics; a missing folder is named."""
    pytest.importorskip("matplotlib")
    from sphframe import plot

    d, _ = joblib_sweep
    assert plot.main(["sweep", str(d), "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.split() == [str(tmp_path / "resonance.png")]  # fill ratio x period: no table
    assert (tmp_path / "resonance.png").read_bytes()[:4] == b"\x89PNG"
    ds = analysis.open_sweep(d)
    metrics = analysis.probe_metrics(ds).compute()
    fig = plot.resonance_figure(metrics, ds)
    panels = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in panels] == [f"{p}: {m}" for p in ("P1", "P2", "P3")
                                                           for m in ("peak p", "RMS p")]
    for ax in panels:
        probe, label = ax.get_title(loc="left").split(": ")
        name = "peak_pressure" if label == "peak p" else "rms_pressure"
        cells = metrics[name].sel(probe=probe).transpose("fill_ratio", "period").values
        np.testing.assert_array_equal(ax.collections[0].get_array().reshape(2, 2), cells)
    lines = plot.ablation_table(metrics, ds).splitlines()
    points = list(analysis.grid_points(ds))
    dims = list(points[0])  # the swept dimensions, in the table's column order
    assert sorted(dims) == ["fill_ratio", "period"]
    assert [c.strip() for c in lines[0].split("|")][:3] == [*dims, "status"]
    rows = [[c.strip() for c in line.split("|")] for line in lines[2:]]
    assert len(rows) == len(points) == 4
    assert {(p["fill_ratio"], p["period"]) for p in points} == {(f, t) for f in (0.3, 0.4) for t in (1.0, 1.2)}
    for row, point in zip(rows, points):
        assert row[:3] == [str(point[dims[0]]), str(point[dims[1]]), "complete"]
        for cols, name in ((row[3:6], "peak_pressure"), (row[6:9], "rms_pressure")):
            assert cols == [f"{float(metrics[name].sel(point).sel(probe=p)):.1f}" for p in ("P1", "P2", "P3")]
    missing = tmp_path / "nothing"
    assert plot.main(["sweep", str(missing)]) == 2
    assert capsys.readouterr().err == (f"sphframe-plot: no such sweep folder: {missing}; allowed: a sweep "
                                       f"folder (hydra.sweep.dir) whose member folders hold sim.nc, member.json "
                                       f"or failed.json\n")


def test_submitit_local_2x2(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    d = tmp_path / "sweep"
    res = multirun(d, *TINY, *GRID, "hydra/launcher=submitit_local", "hydra.launcher.cpus_per_task=1",
                   "hydra.launcher.timeout_min=5")
    assert res.returncode == 0, res.stderr[-3000:]
    files = sim_files(d)
    assert len(files) == 4
    assert "4 complete" in res.stderr
    ds = analysis.open_sweep(d)
    assert ds.sizes["fill_ratio"] == 2 and ds.sizes["period"] == 2


def test_failing_members_do_not_stop_the_others(tmp_path):
    """fill ratio 1.5 is a configuration error; dt_fixed = 2 ms (10x too large) is stopped by the guard.
    The others run, and the sweep command then exits 1, so a script sees that members failed (it exited 0
    until session 50; a sweep whose members all complete exits 0, test_joblib_2x2_writes_four_members)."""
    d = tmp_path / "sweep"
    res = multirun(d, "scene=still_tank", "method=traditional", "run.dx=0.025", "run.t_end=0.05",
                   "run.progress=false", "scene.fill_ratio=0.5,1.5", "integrator.dt_fixed=0,0.002")
    assert res.returncode == 1, res.stderr[-3000:]
    # the two members with fill ratio 1.5 are named before any member runs (sphframe.cli.wrong_sweep_members)
    warnings = res.stderr.split("sphframe: scene still_tank")[0]
    assert warnings.count("sphframe: warning: configuration error: scene.fill_ratio = 1.5 is out of bounds") == 2
    assert "(in the sweep member with scene.fill_ratio=1.5 integrator.dt_fixed=0.002); this member will fail" in warnings
    assert "1 complete, 0 skipped (already complete), 3 failed" in res.stderr
    assert res.stderr.count("FAILED") == 3
    assert "configuration error: scene.fill_ratio = 1.5 is out of bounds" in res.stderr
    assert "run stopped: stability guard" in res.stderr
    records = {p.parent.name: json.loads(p.read_text()) for p in d.rglob(sweep.FAILED_FILE)}
    assert len(records) == 3 and {r["exit_code"] for r in records.values()} == {2, 3}
    assert "FAILED" in (d / "sweep_summary.txt").read_text()
    ds = analysis.open_sweep(d)
    assert ds.sizes["fill_ratio"] == 2 and ds.sizes["dt_fixed"] == 2
    ok = dict(fill_ratio=0.5, dt_fixed=0.0)
    assert str(ds["status"].sel(ok).values) == "complete"
    assert np.isfinite(ds["probe_pressure"].sel(ok)).all()
    assert str(ds["status"].sel(fill_ratio=1.5, dt_fixed=0.0).values).startswith("failed: configuration error")
    assert np.isnan(ds["probe_pressure"].sel(fill_ratio=1.5)).all()
    assert np.isnan(ds["probe_pressure"].sel(fill_ratio=0.5, dt_fixed=0.002)).all()


def test_a_member_replaces_an_unfinished_result_but_not_a_complete_one_of_another_config(config, tmp_path):
    """A rerun member whose sim.nc is not complete runs again in its folder; one whose sim.nc is a complete
    run of another config is recorded as failed (a configuration error naming run.overwrite) and its file
    is left as it was, until run.overwrite=true (sphframe/run_folder.py)."""
    from types import SimpleNamespace

    from sphframe import runner
    from sphframe.output import append_attrs

    hc = SimpleNamespace(overrides=SimpleNamespace(task=[]), sweep=SimpleNamespace(dir=str(tmp_path)),
                         job=SimpleNamespace(num=0))
    d = tmp_path / "member"
    nc = d / "sim.nc"

    def member(*overrides: str) -> dict:
        cfg = config("scene=still_tank", "run.dx=0.025", "run.output_dt=0.01", "run.progress=false", *overrides)
        return sweep.run_member(lambda: runner.run(cfg, str(d), log=lambda s: None, replace_unfinished=True),
                                cfg, str(d), hc)

    assert member("run.t_end=0.02")["status"] == "complete"
    append_attrs(str(nc), {"status": "stopped: marked by the test"})
    assert member("run.t_end=0.02")["status"] == "complete"
    with xr.open_dataset(nc) as ds:
        assert ds.attrs["status"] == "complete"
    before = nc.read_bytes()
    record = member("run.t_end=0.03")
    assert record["status"] == "failed" and record["error"] == "configuration error"
    assert "already holds a complete run" in record["reason"] and "run.overwrite=true" in record["reason"]
    assert nc.read_bytes() == before
    assert member("run.t_end=0.03", "run.overwrite=true")["status"] == "complete"
    with xr.open_dataset(nc) as ds:
        assert ds.time.values[-1] == pytest.approx(0.03)


def test_single_run_keeps_exit_codes(tmp_path):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-m", "sphframe", "scene=still_tank", "scene.fill_ratio=1.5",
                          f"hydra.run.dir={tmp_path / 'run'}"], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=300)  # generous: numba may compile
    assert res.returncode == 2 and "configuration error" in res.stderr
    assert re.search(r"scene.fill_ratio = 1.5 is out of bounds \(.*; allowed: float with 0.0 < fill_ratio <= 1.0\)",
                     res.stderr)
    assert not (tmp_path / "run" / "sim.nc").exists()


def test_member_name_is_stable_and_safe():
    a = sweep.member_name(["scene.fill_ratio=0.2", "correction=[kgc,mls]", "+sweep=resonance", "run.threads=2"])
    b = sweep.member_name(["correction=[kgc,mls]", "scene.fill_ratio=0.2"])
    assert a == b == "correction=kgc+mls,scene.fill_ratio=0.2"
    assert sweep.member_name([]) == "default"
    assert "/" not in sweep.member_name(["hydra.x=a/b", "scene.name='x y'"])


def test_member_threads_divide_the_cores(monkeypatch):
    monkeypatch.setattr(sweep, "cores", lambda: 8)
    joblib = {"_target_": "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher", "n_jobs": 4}
    assert sweep.member_threads(joblib, 0) == 2
    assert sweep.member_threads(dict(joblib, n_jobs=-1), 0) == 1
    assert sweep.member_threads(dict(joblib, n_jobs=16), 0) == 1
    assert sweep.member_threads(joblib, 3) == 3  # an explicit run.threads wins
    assert sweep.member_threads({"_target_": "x.SubmititLauncher", "cpus_per_task": 4}, 0) == 4
    assert sweep.member_threads({"_target_": "hydra._internal.core_plugins.basic_launcher.BasicLauncher"}, 0) == 0
    assert sweep.default_workers() == 4


def test_run_threads_zero_means_sphframe_threads_or_every_core(monkeypatch):
    """``run.threads = 0`` takes $SPHFRAME_THREADS where set (the suite's workers set 1), else every
    core numba may use; a non-positive or non-integer value stops with the variable and its value."""
    import numba

    from sphframe.threads import set_threads

    before = numba.get_num_threads()
    try:
        monkeypatch.setenv("SPHFRAME_THREADS", "1")
        assert set_threads(0) == 1
        assert set_threads(2) == min(2, numba.config.NUMBA_NUM_THREADS)  # explicit wins
        monkeypatch.delenv("SPHFRAME_THREADS")
        assert set_threads(0) == numba.config.NUMBA_NUM_THREADS
        for bad in ("zero", "0", "-2"):
            monkeypatch.setenv("SPHFRAME_THREADS", bad)
            with pytest.raises(ValueError, match=f"SPHFRAME_THREADS='{bad}': expected a positive integer"):
                set_threads(0)
    finally:
        numba.set_num_threads(before)


def test_first_mode_period_rectangular():
    """A 1 m wide, 1 m high box half full: T1 = 2 pi / sqrt(g k tanh(k h)), k = pi."""
    import math

    t = analysis.first_mode_period(np.array([0, 1, 1, 0.0]), np.array([0, 0, 1, 1.0]), 0.5)
    assert t == pytest.approx(2 * math.pi / math.sqrt(9.81 * math.pi * math.tanh(math.pi * 0.5)))
