"""Hydra multirun support: stable member folders, thread division, per-member records, the sweep summary.

A sweep member is one Hydra job of ``sphframe -m ...``. Each member

* runs in ``hydra.sweep.dir/<member name>``, the name made from its task overrides by
  :func:`member_name` (resolver ``sphframe_member``), so a rerun finds the same folder;
* is skipped when its ``sim.nc`` is ``complete`` and was made from the same config;
* replaces a ``sim.nc`` that is not complete, and fails (recorded, the others go on) on a complete one
  made from another config unless ``run.overwrite=true`` (:mod:`sphframe.run_folder`);
* records how it ended in ``member.json`` (``complete``, ``skipped``, ``failed``) and, when it fails,
  the error in ``failed.json`` as well, then returns normally so that the launcher goes on;
* divides the cores between the launcher's workers (:func:`member_threads`).

:class:`SweepSummary` (a Hydra callback, ``hydra.callbacks.sweep_summary`` in ``configs/config.yaml``)
prints what completed, what was skipped and what failed and why, at the end of the sweep.
"""
from __future__ import annotations

import json
import os
import re
import sys
import time
import traceback
import uuid
from pathlib import Path
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf

MEMBER_FILE = "member.json"
FAILED_FILE = "failed.json"
SWEEP_FILE = "sweep.json"
# overrides that do not change a member's numbers: left out of its folder name and of the skip check
NEUTRAL_KEYS = ("run.threads", "run.progress", "run.progress_every", "sweep", "resume", "explain")
_UNSAFE = re.compile(r"[^A-Za-z0-9._=+-]")


def cores() -> int:
    """CPU cores this process may use (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def default_workers() -> int:
    """Default worker count of the local (joblib) launcher: min(cores, 4)."""
    return max(1, min(cores(), 4))


def _key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def member_name(task_overrides: Any) -> str:
    """A stable, file-name-safe folder name for one member: its task overrides sorted by key,
    ``key=value`` joined by ``,``; brackets and quotes dropped, list commas written ``+``, other
    unsafe characters ``_``. ``default`` without overrides. E.g. ``correction=[kgc,mls]`` ->
    ``correction=kgc+mls``."""
    items = []
    for o in sorted(str(s) for s in (task_overrides or [])):
        key = _key(o)
        if key in NEUTRAL_KEYS or "=" not in o:
            continue
        value = o.split("=", 1)[1]
        value = re.sub(r"[\[\]{}'\"\s]", "", value).replace(",", "+")
        items.append(_UNSAFE.sub("_", f"{key}={value}"))
    return ",".join(items) or "default"


def register_resolvers() -> None:
    """``${sphframe_member:${hydra.overrides.task}}`` and ``${sphframe_workers:}`` for the configs."""
    if not OmegaConf.has_resolver("sphframe_member"):
        OmegaConf.register_new_resolver("sphframe_member", member_name)
    if not OmegaConf.has_resolver("sphframe_workers"):
        OmegaConf.register_new_resolver("sphframe_workers", default_workers)


def member_threads(launcher: Any, requested: int) -> int:
    """numba threads for one member: ``requested`` when set (> 0); else the cores divided between the
    launcher's parallel workers (joblib: ``n_jobs``, -1 = all cores; submitit: ``cpus_per_task``),
    at least 1; 0 (all cores) for the basic launcher, which runs one member at a time."""
    if requested > 0:
        return requested
    target = str(launcher.get("_target_", "")) if launcher is not None else ""
    if "joblib" in target.lower():
        n = int(launcher.get("n_jobs", -1) or -1)
        n = cores() if n < 0 else n
        return max(1, cores() // max(1, n))
    if "submitit" in target.lower():
        return max(1, int(launcher.get("cpus_per_task", 0) or 0) or cores())
    return 0


def override_attrs(task_overrides: Any) -> dict[str, str]:
    """Provenance attributes: ``overrides`` (the task overrides joined by spaces) and one
    ``override_<key>`` per override with its value as given, e.g. ``override_scene.fill_ratio = "0.2"``."""
    overrides = [str(o) for o in (task_overrides or [])]
    attrs = {"overrides": " ".join(overrides)}
    for o in overrides:
        if "=" in o:
            attrs[f"override_{_key(o)}"] = o.split("=", 1)[1]
    return attrs


def _comparable(cfg: dict[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(cfg, default=str))
    run = out.get("run", {})
    for k in ("threads", "progress", "progress_every", "overwrite"):
        run.pop(k, None)
    return out


def finished(out_dir: str, cfg: dict[str, Any]) -> bool:
    """True when ``out_dir/sim.nc`` is ``complete`` and was made from ``cfg`` (threads and progress aside)."""
    import netCDF4
    import yaml

    path = os.path.join(out_dir, "sim.nc")
    if not os.path.isfile(path):
        return False
    try:
        with netCDF4.Dataset(path) as ds:
            status, stored = str(ds.getncattr("status")), yaml.safe_load(ds.getncattr("config"))
    except (OSError, AttributeError, ValueError):
        return False
    return status == "complete" and _comparable(stored) == _comparable(cfg)


def sweep_id(sweep_dir: str) -> str:
    """The id of the sweep now running in ``sweep_dir`` (written by :class:`SweepSummary`); '' if none."""
    try:
        return str(json.loads(Path(sweep_dir, SWEEP_FILE).read_text())["id"])
    except (OSError, ValueError, KeyError):
        return ""


def write_record(out_dir: str, record: dict[str, Any]) -> None:
    """``member.json`` (and ``failed.json`` for a failure; a stale one is removed otherwise)."""
    os.makedirs(out_dir, exist_ok=True)
    record = dict(record, time=time.time())
    Path(out_dir, MEMBER_FILE).write_text(json.dumps(record, indent=1))
    failed = Path(out_dir, FAILED_FILE)
    if record["status"] == "failed":
        failed.write_text(json.dumps(record, indent=1))
    elif failed.exists():
        failed.unlink()


def classify(err: BaseException) -> tuple[str, int]:
    """``(kind, exit code of a single run)`` of an error that ended a member."""
    from sphframe.guard import SimulationError
    from sphframe.output import OutputError
    from sphframe.registry import ConfigError

    if isinstance(err, ConfigError):
        return "configuration error", 2
    if isinstance(err, SimulationError):
        return "run stopped", 3
    if isinstance(err, OutputError):
        return "output error", 4
    return f"unexpected error ({type(err).__name__})", 1


def run_member(action: Callable[[], object], cfg: dict[str, Any], out_dir: str, hydra_cfg: Any) -> dict[str, Any]:
    """One sweep member: skip it when already finished, else run ``action``; any error is recorded
    and reported, never raised, so the other members go on. Returns the member's record."""
    overrides = [str(o) for o in hydra_cfg.overrides.task]
    base = {"overrides": overrides, "dir": out_dir, "sweep_id": sweep_id(str(hydra_cfg.sweep.dir)),
            "job_num": int(hydra_cfg.job.num)}
    if finished(out_dir, cfg):
        print(f"sphframe: skipped {out_dir}: already complete", file=sys.stderr, flush=True)
        record = dict(base, status="skipped", reason="already complete")
    else:
        try:
            action()
            record = dict(base, status="complete", reason="")
        except Exception as err:  # a member's failure must not stop the sweep
            kind, code = classify(err)
            print(f"sphframe: member {out_dir} failed: {kind}: {err}", file=sys.stderr, flush=True)
            record = dict(base, status="failed", error=kind, exit_code=code, reason=str(err),
                          traceback=traceback.format_exc() if code == 1 else "")
    write_record(out_dir, record)
    return record


def collect(sweep_dir: str) -> list[dict[str, Any]]:
    """The records (``member.json``) of every member under ``sweep_dir``, sorted by folder."""
    records = []
    for path in sorted(Path(sweep_dir).rglob(MEMBER_FILE)):
        try:
            records.append(json.loads(path.read_text()))
        except (OSError, ValueError):
            records.append({"dir": str(path.parent), "status": "failed", "error": "unreadable record",
                            "reason": f"{path} is not valid JSON"})
    return records


def tally(sweep_dir: str, this_sweep: str = "") -> tuple[dict[str, list[dict]], list[str]]:
    """The member records under ``sweep_dir`` by status (complete, skipped, failed), with ``this_sweep``
    only those of that sweep id, and the member folders (``.hydra`` without ``member.json``) that left
    no record."""
    every = collect(sweep_dir)
    records = [r for r in every if not this_sweep or r.get("sweep_id") == this_sweep]
    seen = {os.path.abspath(r.get("dir", "")) for r in every}
    missing = [str(p.parent) for p in sorted(Path(sweep_dir).rglob(".hydra"))
               if os.path.abspath(p.parent) not in seen]
    by = {s: [r for r in records if r.get("status") == s] for s in ("complete", "skipped", "failed")}
    return by, missing


def summary(sweep_dir: str, this_sweep: str = "",
            counted: tuple[dict[str, list[dict]], list[str]] | None = None) -> str:
    """What completed, was skipped and failed (and why) under ``sweep_dir``; with ``this_sweep`` only
    the members of that sweep id. Members that left no record (a killed worker) are listed as missing
    when ``.hydra`` exists without ``member.json``. ``counted``: the :func:`tally` already made."""
    by, missing = counted or tally(sweep_dir, this_sweep)
    lines = [f"sphframe sweep {sweep_dir}: {len(by['complete'])} complete, {len(by['skipped'])} skipped "
             f"(already complete), {len(by['failed'])} failed, {len(missing)} without a record"]
    for r in by["failed"]:
        name = os.path.basename(os.path.normpath(r.get("dir", "")))
        lines.append(f"  FAILED {name}: {r.get('error', '')}: {r.get('reason', '')}")
    for m in missing:
        lines.append(f"  NO RECORD {os.path.basename(m)}: the member did not finish (killed or still running)")
    return "\n".join(lines)


try:
    from hydra.experimental.callback import Callback
except ImportError:  # pragma: no cover - hydra-core < 1.1
    Callback = object  # type: ignore[misc,assignment]


# the members of the last sweep in this process that failed or left no record (SweepSummary sets it;
# sphframe.cli.main exits non-zero on it)
LAST_SWEEP_UNFINISHED: list[int] = []


class SweepSummary(Callback):  # type: ignore[misc,valid-type]
    """Hydra callback: marks the sweep's start (``sweep.json``) and prints :func:`summary` at its end
    (also into ``sweep_summary.txt`` in the sweep folder)."""

    def __init__(self) -> None:
        self.id = ""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = str(config.hydra.sweep.dir)
        os.makedirs(sweep_dir, exist_ok=True)
        self.id = uuid.uuid4().hex
        Path(sweep_dir, SWEEP_FILE).write_text(json.dumps({"id": self.id, "started": time.time()}))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = str(config.hydra.sweep.dir)
        by, missing = counted = tally(sweep_dir, self.id or sweep_id(sweep_dir))
        text = summary(sweep_dir, counted=counted)
        LAST_SWEEP_UNFINISHED[:] = [len(by["failed"]) + len(missing)]
        print(text, file=sys.stderr, flush=True)
        try:
            Path(sweep_dir, "sweep_summary.txt").write_text(text + "\n")
        except OSError:
            pass
