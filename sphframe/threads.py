"""How many numba threads a run uses, and whether its neighbour passes are compiled serial.

``run.threads = 0`` means $SPHFRAME_THREADS where set (several runs sharing the cores, e.g. the test
suite's workers or a sweep's members), else every core numba may use (NUMBA_NUM_THREADS).

A run on one thread compiles its generated neighbour passes without numba's parallel transform
(:func:`serial_loops`): the same loops, as plain ``range`` loops. Measured in session 33 (docs/speed.md):
the first compile of a scene's passes is 2.1-3.5x shorter (the improved still tank's five passes
22-26 s on two threads, 10 s on one), the steps are as fast on one thread, and the fields are bit for
bit those of the parallel passes on any thread count (tests/test_output.py). The pairs-once pass
(:mod:`sphframe.pairs_once`) stays parallel: compiled serial it rounds j's sums differently (LLVM fuses
other multiply-adds under the ``contract`` fast-math flag), so its numbers would change with the thread
count.
"""
from __future__ import annotations

import os

import numba

THREADS_ENV = "SPHFRAME_THREADS"


def default_threads() -> int:
    """The thread count of ``run.threads = 0``: $SPHFRAME_THREADS where set, else NUMBA_NUM_THREADS."""
    value = os.environ.get(THREADS_ENV, "")
    if value.strip():
        n = int(value) if value.strip().lstrip("+-").isdigit() else 0
        if n < 1:
            raise ValueError(f"{THREADS_ENV}={value!r}: expected a positive integer thread count")
        return min(n, numba.config.NUMBA_NUM_THREADS)
    return numba.config.NUMBA_NUM_THREADS


def run_threads(requested: int) -> int:
    """The thread count a run with ``run.threads = requested`` uses (0: :func:`default_threads`)."""
    return min(requested, numba.config.NUMBA_NUM_THREADS) if requested > 0 else default_threads()


def set_threads(requested: int) -> int:
    """Use :func:`run_threads` (``requested``) numba threads; returns the count in use."""
    numba.set_num_threads(run_threads(requested))
    return numba.get_num_threads()


def serial_loops(requested: int) -> bool:
    """Whether a run with ``run.threads = requested`` compiles its neighbour passes serial: on one thread."""
    return run_threads(requested) == 1
