"""What a run may find in its folder before it writes there: another run, or a result.

* **One writer per folder.** A run (or a resume) holds an exclusive ``flock`` on ``DIR/.sphframe.lock``
  for as long as it writes; a second run into the same folder stops before any compute, naming the pid
  that holds it. The kernel drops the lock when the process ends, a SIGKILL included, so no stale lock
  is left behind.
* **Readers may follow a running simulation.** Because of that lock, sphframe turns HDF5's own file lock
  off (``HDF5_USE_FILE_LOCKING=FALSE``, set in ``sphframe/__init__.py`` before netCDF4 loads HDF5). With
  HDF5's lock on, the writer's exclusive lock on ``sim.nc`` makes every ``xarray.open_dataset`` of a
  running file fail with "NetCDF: HDF error". The writer syncs after every frame, so a reader sees the
  frames written so far; an explicit ``HDF5_USE_FILE_LOCKING`` in the environment wins.
* **A result is never overwritten by accident.** A folder whose ``sim.nc`` exists is refused unless
  ``run.overwrite=true``; the message says what the file holds (a complete run, an unfinished one that
  ``sphframe resume DIR`` continues, a stopped one) and what is allowed. Sweep and study members, which
  are re-run only when not complete, pass ``replace_unfinished`` and still refuse a complete result.
"""
from __future__ import annotations

import os
from typing import IO

from sphframe.checkpoint import CHECKPOINT_FILE
from sphframe.registry import ConfigError

LOCK_FILE = ".sphframe.lock"
SIM_FILE = "sim.nc"

try:
    import fcntl
except ImportError:  # not POSIX: no lock, the existing-result check still holds
    fcntl = None  # type: ignore[assignment]


class FolderLock:
    """An exclusive, non-blocking ``flock`` on ``DIR/.sphframe.lock``, holding this process's pid."""

    def __init__(self, out_dir: str) -> None:
        self.path = os.path.join(out_dir, LOCK_FILE)
        self._fh: IO[str] | None = None

    def acquire(self) -> "FolderLock":
        """Take the lock, or raise ConfigError naming the process that holds it."""
        os.makedirs(os.path.dirname(self.path) or ".", exist_ok=True)
        fh = open(self.path, "a+")
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                holder = fh.read().strip() or "unknown"
                fh.close()
                folder = os.path.dirname(self.path)
                raise ConfigError(f"hydra.run.dir = {folder!r} is being written by another sphframe run "
                                  f"(pid {holder}); allowed: a folder no run is writing, or wait until "
                                  f"that run ends") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self._fh = fh
        return self

    def release(self) -> None:
        """Drop the lock (closing the file drops the flock); the file itself stays, empty of meaning."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def existing_result(out_dir: str) -> str | None:
    """The ``status`` attribute of ``out_dir/sim.nc`` ('complete', 'running', 'stopped: ...'),
    'unreadable (...)' when the file cannot be read, None when there is no such file."""
    import netCDF4

    path = os.path.join(out_dir, SIM_FILE)
    if not os.path.exists(path):
        return None
    try:
        with netCDF4.Dataset(path) as ds:
            return str(ds.getncattr("status")) if "status" in ds.ncattrs() else "unreadable (no status attribute)"
    except OSError as err:
        return f"unreadable ({err})"


def check_no_result(out_dir: str, overwrite: bool, replace_unfinished: bool = False) -> None:
    """Refuse to start a run in ``out_dir`` when its sim.nc holds a result, unless ``overwrite``
    (``run.overwrite``); ``replace_unfinished`` lets a run replace anything but a complete result."""
    if overwrite:
        return
    status = existing_result(out_dir)
    if status is None or (replace_unfinished and status != "complete"):
        return
    path = os.path.join(out_dir, SIM_FILE)
    replace = "or run.overwrite=true to replace it"
    if status == "complete":
        what, allowed = "a complete run", f"a folder without {SIM_FILE}, {replace}"
    elif os.path.exists(os.path.join(out_dir, CHECKPOINT_FILE)):
        what = f"an unfinished run (status {status!r}) with a checkpoint"
        allowed = f"sphframe resume {out_dir} to continue it, a folder without {SIM_FILE}, {replace}"
    else:
        what, allowed = f"a run with status {status!r}", f"a folder without {SIM_FILE}, {replace}"
    raise ConfigError(f"hydra.run.dir = {out_dir!r} already holds {what} in {path}; allowed: {allowed}")
