"""Package versions, git revision and the machine, stored in every output file."""
from __future__ import annotations

import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

PACKAGES = ("sphframe", "numpy", "numba", "llvmlite", "hydra-core", "omegaconf", "xarray", "netCDF4")
REPO = Path(__file__).resolve().parent.parent


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def git_revision() -> str:
    """``git describe``-like revision of the source tree, with ``-dirty`` if it has local changes."""
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return "unknown (no git revision)"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, timeout=5)
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"


def cpu_model(cpuinfo: str = "/proc/cpuinfo") -> str:
    """The processor's model name: the first ``model name`` line of ``cpuinfo`` (Linux), else
    :func:`platform.processor`, else ``"unknown"``. Costs in seconds are this machine's: the name says
    which one (the same code ran 2-3x slower from one sandbox session to the next)."""
    try:
        with open(cpuinfo) as fh:
            for line in fh:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and value.strip():
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict[str, str | int]:
    """``cpu`` (model name) and ``cores`` (logical CPUs the OS reports) of this machine."""
    return {"cpu": cpu_model(), "cores": os.cpu_count() or 0}


def attrs() -> dict[str, str | int]:
    """Global attributes: one ``version_<pkg>`` per package, ``git_revision``, ``machine_cpu`` and
    ``machine_cores``."""
    out: dict[str, str | int] = {f"version_{k.replace('-', '_')}": v for k, v in versions().items()}
    out["git_revision"] = git_revision()
    out.update({f"machine_{k}": v for k, v in machine().items()})
    return out
