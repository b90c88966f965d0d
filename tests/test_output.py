"""sim.nc: streamed, self-describing, reproducible (DESIGN.md, "State and output")."""
from __future__ import annotations

import os
import tracemalloc

import numpy as np
import pytest
import xarray as xr
import yaml

from sphframe.output import NetCDFWriter
from sphframe.simulation import Simulation


def test_sim_nc_layout_units_and_provenance(config, quiet_run) -> None:
    cfg = config("scene=still_tank", "run.t_end=0.05", "run.output_dt=0.01", "run.probe_dt=0.005")
    sim, out = quiet_run(cfg)
    ds = xr.open_dataset(f"{out}/sim.nc")
    for name in ("x", "y", "u", "v", "p", "rho"):
        assert ds[name].dims == ("time", "particle")
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds.p.attrs["units"] == "Pa"
    assert ds.kind.dims == ("particle",)
    assert set(np.unique(ds.kind.values)) == {0, 1}
    assert "fluid" in ds.kind.attrs["flag_meanings"] and "dynamic_wall" in ds.kind.attrs["flag_meanings"]
    assert (ds.kind.values == 0).sum() == sim.state.n_fluid
    assert ds.probe_pressure.dims == ("probe_time", "probe")
    assert ds.probe_pressure.attrs["units"] == "Pa"
    assert list(ds.probe.values) == ["bottom_centre"]
    assert ds.sizes["time"] == 6 and ds.sizes["probe_time"] >= 10
    assert yaml.safe_load(ds.attrs["config"]) == cfg | {"run": dict(cfg["run"], progress=False)}
    for key in ("version_numpy", "version_numba", "version_xarray", "version_netCDF4", "git_revision", "machine_cpu"):
        assert ds.attrs[key]
    assert ds.attrs["machine_cores"] == os.cpu_count()  # the costs below are this machine's
    assert set(ds.stage.values) >= {"neighbour_search", "eos", "forces", "integrate"}
    assert (ds.stage_seconds.values >= 0).all()
    assert ds.attrs["cost_steps"] > 0 and ds.attrs["cost_particle_steps_per_s"] > 0
    # the cost accounting is consistent: particle-steps/s = (fluid + wall) x steps / stepping seconds,
    # the stages share the stepping time (the output stage also writes the first frame before it and the
    # last after it), the total adds the first compile and set-up
    n = ds.attrs["particles_fluid"] + ds.attrs["particles_wall"]
    assert ds.attrs["cost_particle_steps_per_s"] == pytest.approx(n * ds.attrs["cost_steps"] / ds.attrs["cost_seconds"],
                                                                  rel=1e-9)
    assert ds.stage_seconds.drop_sel(stage="output").values.sum() <= ds.attrs["cost_seconds"]
    assert ds.attrs["cost_total_seconds"] == pytest.approx(ds.attrs["cost_seconds"] + ds.attrs["cost_compile_seconds"])
    assert ds.attrs["cost_compile_seconds"] >= 0


def test_same_config_gives_identical_arrays(config, quiet_run) -> None:
    """Reductions use fixed chunks and every pair sum is a per-particle gather: thread-independent."""
    cfg = config("scene=dam_break", "run.dx=0.05", "run.max_steps=150", "run.output_dt=0.005")
    _, a = quiet_run(cfg, "a")
    _, b = quiet_run(cfg, "b")
    da, db = xr.open_dataset(f"{a}/sim.nc"), xr.open_dataset(f"{b}/sim.nc")
    for name in ("x", "y", "u", "v", "p", "rho", "time"):
        np.testing.assert_array_equal(da[name].values, db[name].values)
    np.testing.assert_array_equal(da.probe_pressure.values, db.probe_pressure.values)


THREADS = 4  # more threads than this sandbox's cores: the child process is started with NUMBA_NUM_THREADS = 4

THREAD_DIGESTS = """
import hashlib, sys, tempfile
import numba
import xarray as xr
from sphframe import runner
from sphframe.cli import compose_config
assert numba.config.NUMBA_NUM_THREADS == {threads}
for method in ("improved", "traditional"):
    for threads in (1, {threads}):
        out = tempfile.mkdtemp()
        cfg = compose_config(["scene=dam_break", f"method={{method}}", "run.dx=0.05", "run.max_steps=150",
                              "run.output_dt=0.005", "run.progress=false", f"run.threads={{threads}}"])
        sim = runner.run(cfg, out, log=lambda s: None)
        serial = sorted({{p.serial for p in sim.passes.values()}})
        with xr.open_dataset(out + "/sim.nc") as ds:
            assert ds.attrs["numba_threads"] == threads, ds.attrs["numba_threads"]
            digest = hashlib.sha256()
            for name in ("x", "y", "u", "v", "p", "rho", "time", "probe_pressure"):
                digest.update(name.encode() + ds[name].values.tobytes())
            print(method, threads, ds.sizes["time"], digest.hexdigest(), *serial)
"""


def test_thread_count_does_not_change_the_numbers() -> None:
    """One and four numba threads give bit-identical frames and probe series, improved (KGC, MLS and the
    CDSBT dummies) and traditional (each pair once, sphframe/pairs_once.py): each pair sum is gathered per
    particle in a fixed order or summed over fixed chunks, and every reduction runs over fixed chunks
    (plugins/integrators.py N_CHUNKS), so the split across threads does not matter. The improved one-thread
    run compiles its five passes serial (sphframe/threads.py), so this also shows that the serial and the
    parallel compiles give the same numbers; the traditional run's one pass, its pairs-once force pass,
    stays parallel on one thread (compiled serial it rounds j's sums differently, session 33). In a
    child process started with NUMBA_NUM_THREADS = 4: a process cannot raise its thread count past the
    NUMBA_NUM_THREADS it started with (by default its cores), so this compares two thread counts on any
    machine."""
    from conftest import run_python

    out = run_python(THREAD_DIGESTS.format(threads=THREADS), env={"NUMBA_NUM_THREADS": str(THREADS)}, timeout=900)
    rows = [line.split() for line in out.strip().splitlines()]
    assert [(m, int(t)) for m, t, *_ in rows] == [("improved", 1), ("improved", THREADS),
                                                   ("traditional", 1), ("traditional", THREADS)], rows
    assert [r[4:] for r in rows] == [["True"], ["False"], ["False"], ["False"]], rows  # passes serial
    assert all(int(frames) > 5 for _, _, frames, *_ in rows), rows
    for one, many in (rows[0:2], rows[2:4]):
        assert one[3] == many[3], (one, many)


STATE_DIGEST = """
import hashlib, sys, tempfile
from sphframe import runner
from sphframe.cli import compose_config
cfg = compose_config(sys.argv[1:])
sim = runner.run(cfg, tempfile.mkdtemp(), log=lambda s: None)
digest = hashlib.sha256()
for name in sorted(sim.state.fields):
    digest.update(name.encode() + sim.state.by_pid(name).tobytes())
print(sim.state.step, digest.hexdigest())
"""


def test_compiled_and_cache_loaded_kernels_give_identical_numbers(tmp_path) -> None:
    """A run that compiles its kernels and the next run, which loads them from the caches (numba's and
    the generated modules'), end in bit-identical float64 states (improved method: KGC, MLS, CDSBT).

    Not automatic: the branch-free recording scan of the KGC matrix pass (commit 6e73789, reverted)
    gives this code's digest when compiled and another one when loaded from numba's cache (this test
    fails on it; u differed by 4e-8 relative after 0.4 s of dam break). Each run is a fresh process;
    both share caches under tmp_path that start empty."""
    from conftest import run_python

    env = {"NUMBA_CACHE_DIR": str(tmp_path / "numba"), "SPHFRAME_CACHE_DIR": str(tmp_path / "modules")}
    args = ["scene=dam_break", "method=improved", "run.dx=0.05", "run.max_steps=150", "run.progress=false"]
    digests = [run_python(STATE_DIGEST, *args, env=env).split()[-2:] for _ in range(2)]
    assert any((tmp_path / "numba").rglob("*.nbi")), "the first run wrote no numba cache"
    assert digests[0][0] == "150"
    assert digests[0] == digests[1]


def test_a_run_can_be_rebuilt_from_its_output(config, quiet_run) -> None:
    cfg = config("scene=still_tank", "run.max_steps=30")
    sim, out = quiet_run(cfg)
    stored = yaml.safe_load(xr.open_dataset(f"{out}/sim.nc").attrs["config"])
    rebuilt = Simulation.build(stored)
    assert rebuilt.state.n == sim.state.n
    assert rebuilt.derived == sim.derived


def test_writer_memory_does_not_grow_with_frames(tmp_path) -> None:
    n = 20000
    kind = np.zeros(n, dtype=np.int64)
    w = NetCDFWriter(str(tmp_path / "sim.nc"), kind, ["a"], {"config": "x"})
    fields = {k: np.random.default_rng(0).random(n) for k in ("x", "y", "u", "v", "p", "rho")}
    for k in range(20):
        w.write_frame(0.01 * k, k, fields)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for k in range(20, 220):
        w.write_frame(0.01 * k, k, fields)
        w.write_probe(0.01 * k, np.array([1.0]))
    grown = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    w.close()
    assert grown < 200_000  # 200 frames of 20 000 particles are 96 MB of data: none of it is kept
    ds = xr.open_dataset(tmp_path / "sim.nc")
    assert ds.sizes["time"] == 220
    np.testing.assert_allclose(ds.x.values[-1], fields["x"].astype(np.float32))


def test_each_frame_is_on_disk_when_written(tmp_path) -> None:
    """A second reader sees every frame while the writer is still open (flushed per frame)."""
    kind = np.zeros(10, dtype=np.int64)
    w = NetCDFWriter(str(tmp_path / "sim.nc"), kind, [], {"config": "x"})
    fields = {k: np.arange(10.0) for k in ("x", "y", "u", "v", "p", "rho")}
    for k in range(3):
        w.write_frame(float(k), k, fields)
    ds = xr.open_dataset(tmp_path / "sim.nc", cache=False)
    assert ds.sizes["time"] == 3
    ds.close()
    w.close()


def test_probe_samples_are_written_in_blocks_and_synced_with_each_frame(tmp_path) -> None:
    """Probe samples are held in blocks of SAMPLE_BLOCK and written when a block fills and before each
    frame (and checkpoint, and close): a second reader sees, after each frame, every sample taken before
    it, and the closed file holds all of them in order, in more than two blocks, probe, gauge and load
    series alike, a sample without gauge values left NaN."""
    from sphframe.output import LOAD_SERIES, SAMPLE_BLOCK

    kind = np.zeros(4, dtype=np.int64)
    w = NetCDFWriter(str(tmp_path / "sim.nc"), kind, ["a", "b"], {"config": "x"}, ["g"], None, LOAD_SERIES)
    fields = {k: np.arange(4.0) for k in ("x", "y", "u", "v", "p", "rho")}
    n = 2 * SAMPLE_BLOCK + 77
    t = 1e-3 * np.arange(n)
    for k in range(n):
        gauge = np.array([-t[k]]) if k % 5 else None
        w.write_probe(t[k], np.array([t[k], 2 * t[k]]), gauge, {"tank_moment": 3 * t[k]})
        if k in (10, SAMPLE_BLOCK + 200):
            w.write_frame(t[k], k, fields)
            with xr.open_dataset(tmp_path / "sim.nc", cache=False) as seen:
                np.testing.assert_array_equal(seen.probe_time.values, t[:k + 1])
    w.close()
    ds = xr.open_dataset(tmp_path / "sim.nc")
    np.testing.assert_array_equal(ds.probe_time.values, t)
    np.testing.assert_array_equal(ds.probe_pressure.values, np.stack([t, 2 * t], axis=1))
    np.testing.assert_array_equal(ds.tank_moment.values, 3 * t)
    gauge = ds.gauge_elevation.values[:, 0]
    assert np.isnan(gauge[::5]).all()
    np.testing.assert_array_equal(np.delete(gauge, np.s_[::5]), np.delete(-t, np.s_[::5]))
    assert np.isnan(ds.tank_force_x.values).all()


def test_cpu_model_is_read_from_cpuinfo_and_falls_back(tmp_path) -> None:
    """The machine a run's costs belong to: the first 'model name' of /proc/cpuinfo; without that file,
    platform.processor() or 'unknown' (never an error)."""
    from sphframe.provenance import cpu_model

    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Example CPU @ 2.00GHz\n"
                    "processor\t: 1\nmodel name\t: Example CPU @ 2.00GHz\n")
    assert cpu_model(str(info)) == "Example CPU @ 2.00GHz"
    assert cpu_model(str(tmp_path / "missing"))


def test_run_output_false_writes_nothing_and_returns_the_run(tmp_path) -> None:
    """run.output = false (the programmatic use: a script that reads the simulation's fields) runs and
    creates no folder, no sim.nc and no cost.json (it once failed writing cost.json into a folder that
    was never made); the run's cost is on the returned simulation."""
    from conftest import make_config, run_silently

    out = tmp_path / "never_made"
    sim = run_silently(make_config("scene=still_tank", "run.dx=0.02", "run.max_steps=5", "run.output=false"), out)
    assert not out.exists()
    assert sim.cost["steps"] == 5 and sim.state.step == 5


def test_the_run_shows_its_progress(config, tmp_path) -> None:
    """Issue 2: a run shows the simulated time, the steps per second and the estimated time left, every
    run.progress_every seconds of wall time. Each line's rate and estimate come from the interval since
    the line before (sphframe/simulation.py), so the lines' simulated times and steps rise, each within
    the run, and the estimate is never negative."""
    import re

    from sphframe import runner

    lines: list[str] = []
    runner.run(config("scene=still_tank", "run.t_end=0.3", "run.progress_every=0.01", "run.output=false"),
               str(tmp_path / "run"), log=lines.append)
    form = re.compile(r"t = (\d+\.\d{4}) / 0.3 s   step (\d+)   dt = (\d\.\d\de-\d\d) s   ([0-9.e+-]+) steps/s   "
                      r"about (\d+) s left")
    progress = [form.fullmatch(line) for line in lines if line.startswith("t = ")]
    assert len(progress) >= 3 and all(progress), lines[:5]
    t = [float(m[1]) for m in progress]
    steps = [int(m[2]) for m in progress]
    # a line may fall on the last step, at t = t_end itself (measured with a line every step: the last one
    # reads t = 0.3000 at step 2477 of 2477), so the last time may equal 0.3 and the done line's steps the
    # last line's
    assert all(0 < a < b <= 0.3 for a, b in zip(t, t[1:])) and all(a < b for a, b in zip(steps, steps[1:]))
    assert all(float(m[4]) > 0 and int(m[5]) >= 0 for m in progress)
    done = [line for line in lines if line.startswith("sphframe: done, ")]
    assert len(done) == 1 and int(done[0].split()[2]) >= steps[-1]


def test_a_slow_progress_interval_does_not_print_a_zero_rate() -> None:
    """The progress line's rate is steps over the interval's seconds: one step in 3 s (a first compile in
    a clean clone can make such an interval) is 0.33 steps/s, which the old whole-number format printed
    as 0. Whole numbers from 10 steps/s up, two significant digits below."""
    from sphframe.simulation import rate_text

    assert rate_text(1 / 3) == "0.33" and rate_text(1 / 250) == "0.004" and rate_text(2.5) == "2.5"
    assert rate_text(1234.6) == "1235" and rate_text(10.0) == "10"


@pytest.mark.parametrize("output_dt", [1e-3, 1e-6], ids=["longer than a step", "shorter than a step"])
def test_least_frames_bounds_the_frames_a_run_writes(config, quiet_run, output_dt: float) -> None:
    """The disk check's count (schema.least_frames) is a bound from below that holds tight: with frames
    further apart than a step it is the run's own count, floor(t_end / output_dt) + 1; with frames
    closer than a step, one frame a step, and the steps at least t_end over the largest step
    (integrator.largest_step, C_cfl h / c0 at rest), within 5 % of the run's count."""
    from sphframe.schema import least_frames

    sim, out = quiet_run(config("scene=still_tank", "run.dx=0.02", "run.t_end=0.02", f"run.output_dt={output_dt}",
                                "scene.probes=[]"))
    d = sim.derived
    bound = least_frames(0.02, output_dt, sim.plugins["integrator"].largest_step(d.h, d.c0, d.nu_eff))
    with xr.open_dataset(os.path.join(out, "sim.nc")) as ds:
        frames = ds.sizes["time"]
    assert bound <= frames
    if output_dt == 1e-3:
        assert bound == frames == 21
    else:
        assert frames == sim.state.step + 1 and bound >= 0.95 * frames


def test_an_output_that_cannot_fit_the_disk_stops_before_compute(config, tmp_path) -> None:
    """A run.output_dt far too fine for the run (1e-9 s for 1e8 s of the still tank: at least 8e11 frames,
    30 PB) stops before a particle moves, with the count, the size, the room and the coarsest interval
    that fits; schema.check_output_fits with the room given names an interval whose frames fit it."""
    import re

    from sphframe import runner, schema
    from sphframe.registry import ConfigError

    cfg = config("scene=still_tank", "run.t_end=1e8", "run.output_dt=1e-9")
    with pytest.raises(ConfigError, match=r"run.output_dt = 1e-09 writes at least [0-9 ]+ frames of [0-9 ]+ particles "
                                          r"to 1e\+08 s, .* GB in sim.nc, with .* GB free for it in .*; allowed: "
                                          r"run.output_dt >= \S+ s here, or run.output=false"):
        runner.run(cfg, str(tmp_path / "run"), log=lambda s: None)
    assert not (tmp_path / "run" / "sim.nc").exists()
    frame_bytes = 1556 * 24
    with pytest.raises(ConfigError) as err:
        schema.check_output_fits(4.6, 1e-6, 4.7e-5, 1556, frame_bytes, str(tmp_path), room=1e8)
    coarsest = float(re.search(r"run.output_dt >= (\S+) s", str(err.value)).group(1))
    assert schema.least_frames(4.6, coarsest, 4.7e-5) * frame_bytes <= 1e8
    schema.check_output_fits(4.6, coarsest, 4.7e-5, 1556, frame_bytes, str(tmp_path), room=1e8)
