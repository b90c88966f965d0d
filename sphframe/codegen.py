"""Generate specialised, cached numba neighbour loops from a list of terms.

A *pass* is one loop over particles i and their neighbours j found through the
cell-linked list. Each :class:`Term` contributes source snippets: per-i set-up
(``init``), per-pair work (``pair``) and per-i wrap-up (``finish``). The code
generator writes one module-level ``@njit(parallel=True, cache=True)`` function
(``parallel=False`` for a run on one thread: :mod:`sphframe.threads`)
into a file in the cache folder, named by the hash of its source, and imports it.

Why source generation: numba recompiles, in every new process, a cached function
that receives another jitted function as an argument or that is a closure
(DESIGN.md, measured with numba 0.68). A module-level jitted function calling
module-level jitted functions *is* cached. So the loop is written out as a
module that imports the plugins' kernel functions by name. Constant values
(alpha, c0, ...) are passed in an array, so the source, and the compiled
binary, depend only on which terms are present: a sweep over values reuses one
compiled loop, and a term left out costs nothing.

Periodic in x (``period_x`` > 0): the pass is generated from a different template, in which each
row of neighbour cells is read as the particle's own (up to) three cells plus, for a particle in the
first or last cell column, the wrapped column at the other end, whose x_ij carries the
minimum-image shift -/+ period (:mod:`sphframe.neighbours`). The period travels in the constant
array; a non-periodic pass is generated exactly as before, with no extra branch.

Names available to snippets inside the pair loop:
  i, j, xij, yij, r, r2, gx, gy (grad_i W_ij), w (if ``needs_w``), uij, vij,
  rho_i, rho_j, p_i, p_j, m_j, kind_i, kind_j, h, hinv, sigma, and every
  declared constant and per-particle field by its name.
"""
from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import re
import sys
import tempfile
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Sequence

from sphframe.neighbours import CELL_REACH

CORE_ARGS = ("x", "y", "u", "v", "rho", "p", "m", "kind")


@dataclass
class Term:
    """One additive contribution inside a neighbour pass.

    ``accumulators`` maps a local accumulator name to the field it is written to
    at the end of the i loop (several terms may share one accumulator).
    ``fluid_only`` terms run only for fluid particles i (kind 0).
    ``gravity_vector`` names two constants (x, y) that hold a vector along gravity: in the tank frame of
    a moving tank, where gravity turns in the tank's axes, the force stage turns them with it.
    ``time_step_constant`` names a constant that the force stage sets to the time step the pass's rates
    will be integrated over (a term that limits itself to what the step can integrate).
    ``pair_j`` adds particle j's share of the pair to the same accumulator names, from the same
    x_ij, grad_i W_ij and v_ij (``m_i`` is i's mass): with it a pass can evaluate each pair once
    (:mod:`sphframe.pairs_once`, ``run.pairs_once``). Only for a term whose ``pair`` adds to nothing
    but its ``accumulators``: a sum kept in a local of its own for ``finish`` would miss j's share.
    """

    name: str
    doc: str
    reason: str
    pair: str = ""
    init: str = ""
    finish: str = ""
    accumulators: dict[str, str] = field(default_factory=dict)
    reads: tuple[str, ...] = ()
    constants: dict[str, float] = field(default_factory=dict)
    fluid_only: bool = True
    needs_w: bool = False
    wall_wall: bool = False
    on_repulsive: bool = False
    gravity_vector: tuple[str, ...] = ()  # two constants holding a vector along gravity, in the run's axes
    time_step_constant: str = ""  # a constant the force stage sets to the step's dt before each pass
    pair_j: str = ""  # j's share of the pair, in the same names (m_i for i's mass): sphframe/pairs_once.py

    @property
    def writes(self) -> tuple[str, ...]:
        return tuple(sorted(set(self.accumulators.values())))


def cache_dir() -> Path:
    """Folder for generated modules: $SPHFRAME_CACHE_DIR or ~/.cache/sphframe."""
    root = os.environ.get("SPHFRAME_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "sphframe")
    path = Path(root) / "generated"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _indent(code: str, n: int) -> str:
    code = textwrap.dedent(code).strip("\n")
    if not code:
        return ""
    return textwrap.indent(code, " " * n) + "\n"


def _func_ref(func: Any) -> tuple[str, str, str]:
    """(module, name, source) of a module-level jitted function."""
    py = getattr(func, "py_func", func)
    try:
        src = inspect.getsource(py)
    except (OSError, TypeError):
        src = py.__qualname__
    return py.__module__, py.__name__, src


PERIOD_CONSTANT = "period_x"

# the neighbour loop head (non-periodic): 2 CELL_REACH + 1 rows of 2 CELL_REACH + 1 contiguous cells.
# Neighbour indices j are unsigned: numba wraps a negative index around (a compare and a select at
# every array access), which an unsigned one skips (case 1 at t = 1 s, one thread, the same numbers:
# KGC matrix pass 0.79x, force pass over the list 0.46-0.68x)
# the particle's cell (cxi, cyi), clamped to the grid, and the columns cx0..cx1 of its block
CELL_OF_PARTICLE = """\
cxi = int((xi - xmin) * cell_inv)
cyi = int((yi - ymin) * cell_inv)
cxi = min(max(cxi, 0), ncx - 1)
cyi = min(max(cyi, 0), ncy - 1)
cx0 = max(cxi - REACH, 0)
cx1 = min(cxi + REACH, ncx - 1)
""".replace("REACH", str(CELL_REACH))
CELL_LOOP = CELL_OF_PARTICLE + """\
for cy in range(max(cyi - REACH, 0), min(cyi + REACH + 1, ncy)):
    row = cy * ncx
    for j in range(np.uint64(cell_start[row + cx0]), np.uint64(cell_start[row + cx1 + 1])):
        kind_j = kind[j]
""".replace("REACH", str(CELL_REACH))

# periodic in x: the same cells, then (first or last column only) the wrapped column with its shift
PERIODIC_CELL_LOOP = """\
cxi = int((xi - xmin) * cell_inv)
cyi = int((yi - ymin) * cell_inv)
cxi = min(max(cxi, 0), ncx - 1)
cyi = min(max(cyi, 0), ncy - 1)
cx0 = max(cxi - 1, 0)
cx1 = min(cxi + 1, ncx - 1)
if cxi == 0:
    cxw = ncx - 1
    xwrap = period_x
    nseg = 2
elif cxi == ncx - 1:
    cxw = 0
    xwrap = -period_x
    nseg = 2
else:
    cxw = 0
    xwrap = 0.0
    nseg = 1
for cy in range(max(cyi - 1, 0), min(cyi + 2, ncy)):
    row = cy * ncx
    for seg in range(nseg):
        if seg == 0:
            j0 = np.uint64(cell_start[row + cx0])
            j1 = np.uint64(cell_start[row + cx1 + 1])
            xshift = 0.0
        else:
            j0 = np.uint64(cell_start[row + cxw])
            j1 = np.uint64(cell_start[row + cxw + 1])
            xshift = xwrap
        for j in range(j0, j1):
            kind_j = kind[j]
"""


# LLVM fast-math flags of every generated pass. 'contract' (fused multiply-add) is the one that pays:
# without it the force pass takes 1.4x as long. 'reassoc' (and 'arcp', 'afn') are left out: they let
# the optimiser reorder sums and products by the shape of the surrounding code, so that two passes
# doing the same arithmetic (the KGC matrix pass with and without recording the neighbour list) round
# differently; with fused multiply-adds alone they agree bit for bit (tests/test_neighbour_list.py).
# A tuple, written into the source as a set literal in this fixed order: a Python set's order changes
# from process to process, and with it the source and its cache hash.
FASTMATH = ("contract", "ninf", "nnan", "nsz")

NEIGHBOUR_LIST = ("nbr_list", "nbr_count", "nbr_fac")
NEIGHBOUR_MAX = "nbr_max"  # the list stride, an int in the loop
NEIGHBOUR_MAX_CONSTANT = NEIGHBOUR_MAX + "_f"  # ... passed as a float in the constant array

# the neighbour loop head of a pass that reuses the list recorded earlier in the step
LIST_LOOP = """\
for kk in range(np.uint64(nb_cnt)):
    j = np.uint64(nbr_list[nb_base + kk])
    kind_j = kind[j]
"""


WALL_LOAD_TORQUE = "wall_torque"  # per fluid particle: sum over its wall pairs of (x_j - O) x (pair acceleration)
WALL_LOAD_AXIS = ("wl_ox", "wl_oy")  # the point O the torque is taken about, a pass-level constant


def pass_source(fname: str, terms: Sequence[Term], w_func: Any, dwdr_func: Any,
                skip_repulsive: bool = False, only_kind: int | None = None,
                periodic_x: bool = False, record_neighbours: bool = False,
                use_neighbours: bool = False, wall_load: bool = False,
                parallel: bool = True, record_walls: bool = False,
                wall_pairs: bool = False) -> tuple[str, list[str], list[str]]:
    """Source of one neighbour pass; returns (source, extra array args, constant names).

    ``periodic_x``: minimum-image pairs across x = xmin and x = xmin + period (constant ``period_x``).
    ``record_neighbours``: the pass also writes, for each particle i it visits, the indices j of every
    particle within the support (all kinds) to ``nbr_list[i * nbr_max:]`` (the first ``nbr_max`` of
    them), beside each the kernel factor F_ij = (dW/dr)(r_ij) / r_ij to ``nbr_fac`` (not for
    repulsive particles, kind 2, which take no kernel), and their number to ``nbr_count[i]``, and
    returns how many particles have more than ``nbr_max`` (the caller then grows the list and runs the
    pass again: :class:`NeighbourList`).
    ``record_walls`` (with ``record_neighbours`` and ``only_kind`` 0): the pass records the rows of the
    wall particles too, for a reading pass whose terms run for them (dynamic walls' continuity), while
    its own terms still run for the fluid only and leave the walls' fields as they are; a wall
    particle's row holds its fluid neighbours, or all of them with ``wall_pairs`` (a reading pass with
    a ``wall_wall`` term).
    ``use_neighbours``: the pass reads its pairs and their F_ij from that list instead of scanning the
    cells and evaluating the kernel (r is then computed only where a snippet reads it); valid while no
    position has changed since the recording pass and no count exceeds ``nbr_max``. Neither is
    available with ``periodic_x``.
    ``wall_load``: the pair sums run over wall neighbours j only (the terms' own code, unchanged), so the
    acceleration accumulators hold the walls' share of each fluid particle's acceleration; beside them,
    ``wall_torque[i]`` sums (x_j - O) x (the pair's acceleration) about O = (wl_ox, wl_oy) with the
    wall particle's position x_j, where the force on the wall acts (:mod:`sphframe.loads`).
    ``parallel=False``: compiled without numba's parallel transform, ``prange`` then running as
    ``range`` (:func:`sphframe.threads.serial_loops`)."""
    if periodic_x and (record_neighbours or use_neighbours):
        raise ValueError("neighbour lists are not available in periodic passes")
    if wall_load and (periodic_x or record_neighbours or use_neighbours):
        raise ValueError("a wall-load pass scans the cells of a geometry that is not periodic")
    if record_walls and not (record_neighbours and only_kind == 0):
        raise ValueError("record_walls records the wall rows of a fluid-only recording pass")
    extra, consts = term_arguments(terms)
    if periodic_x:
        consts.append(PERIOD_CONSTANT)
    if record_neighbours or use_neighbours:
        extra += [a for a in NEIGHBOUR_LIST if a not in extra]
        consts.append(NEIGHBOUR_MAX_CONSTANT)
    accs: dict[str, str] = {}
    for t in terms:
        accs.update(t.accumulators)
    if wall_load:
        acc_ax = [a for a, f in accs.items() if f == "ax"]
        acc_ay = [a for a, f in accs.items() if f == "ay"]
        if len(acc_ax) != 1 or len(acc_ay) != 1:
            raise ValueError(f"a wall-load pass needs one accumulator of ax and one of ay, got {acc_ax}, {acc_ay}")
        accs["wl_t"] = WALL_LOAD_TORQUE
        extra.append(WALL_LOAD_TORQUE)
        consts += list(WALL_LOAD_AXIS)
        torque = (f"wl_t += (x[j] - wl_ox) * ({acc_ay[0]} - wl_y0) - (y[j] - wl_oy) * ({acc_ax[0]} - wl_x0)\n")
    needs_w = any(t.needs_w for t in terms)
    wall_wall = wall_pairs if record_walls else any(t.wall_wall for t in terms)
    rep_terms = [t for t in terms if t.on_repulsive]
    terms = [t for t in terms if not t.on_repulsive]
    # recording the walls' rows, the loop visits every particle and the terms run, as with only_kind 0,
    # for the fluid only
    all_terms = [] if record_walls else [t for t in terms if not t.fluid_only]
    fluid_terms = terms if record_walls else [t for t in terms if t.fluid_only]
    loop_kind = None if record_walls else only_kind  # the kind of the particles i the loop visits

    block = term_block
    body = []
    body.append(f"def {fname}(x, y, u, v, rho, p, m, kind, cell_start, ncx, ncy, xmin, ymin, cell_inv, cst"
                + "".join(f", {a}" for a in extra) + "):\n")
    body.append("    n = x.shape[0]\n    h = cst[0]\n    hinv = cst[1]\n    sigma = cst[2]\n    support2 = cst[3]\n")
    body.append("    rmin2 = 1e-12 * h * h\n")
    for k, c in enumerate(consts):
        body.append(f"    {c} = cst[{4 + k}]\n")
    if record_neighbours or use_neighbours:
        body.append(f"    {NEIGHBOUR_MAX} = int({NEIGHBOUR_MAX}_f)\n")
    if record_neighbours:
        body.append("    overfull = 0\n")
    body.append("    for i in prange(n):\n")
    if loop_kind is not None:
        body.append(f"        if kind[i] != {int(loop_kind)}:\n            continue\n")
    elif not all_terms and not record_walls:
        # every term is fluid-only: a wall particle i has nothing to sum, so its neighbours are not visited
        body.append("        if kind[i] != 0:\n")
        for arr in dict.fromkeys(accs.values()):
            body.append(f"            {arr}[i] = 0.0\n")
        body.append("            continue\n")
    body.append("        xi = x[i]\n        yi = y[i]\n        ui = u[i]\n        vi = v[i]\n")
    body.append("        rho_i = rho[i]\n        p_i = p[i]\n        kind_i = kind[i]\n")
    body.append("        is_fluid_i = kind_i == 0\n")
    for a in accs:
        body.append(f"        {a} = 0.0\n")
    body.append(block("init", rep_terms, 8))
    body.append(block("init", all_terms, 8))
    if fluid_terms and block("init", fluid_terms, 12):
        body.append("        if is_fluid_i:\n" + block("init", fluid_terms, 12))
    if record_neighbours or use_neighbours:
        # unsigned where the row is read; the recording pass adds its signed count to it, and numba
        # would make an unsigned + signed sum a float
        base = f"i * {NEIGHBOUR_MAX}"
        body.append(f"        nb_base = {f'np.uint64({base})' if use_neighbours else base}\n")
        body.append("        nb_cnt = nbr_count[i]\n" if use_neighbours else "        nb_cnt = 0\n")
    pair_body = []  # the j-loop body, indented from column 0
    if not wall_wall:
        pair_body.append("if not is_fluid_i and kind_j != 0:\n    continue\n")
    if wall_load:
        pair_body.append(f"if kind_j == 0:\n    continue\nwl_x0 = {acc_ax[0]}\nwl_y0 = {acc_ay[0]}\n")
    pair_body.append("xij = xi - x[j] + xshift\n" if periodic_x else "xij = xi - x[j]\n")
    pair_body.append("yij = yi - y[j]\nr2 = xij * xij + yij * yij\n")
    # a listed pair lies in the support, and its dW/dr / r was stored when it was recorded: r is taken
    # only where a snippet reads it
    needs_r = not use_neighbours or needs_w or any(re.search(r"\br\b", t.pair) for t in terms)
    if not use_neighbours:
        pair_body.append("if r2 >= support2 or r2 < rmin2:\n    continue\n")
    if needs_r:
        pair_body.append("r = math.sqrt(r2)\n")
    if record_neighbours:
        pair_body.append(f"if nb_cnt < {NEIGHBOUR_MAX}:\n    nbr_list[nb_base + nb_cnt] = j\nnb_cnt += 1\n")
    if rep_terms:
        pair_body.append("if kind_j == 2:\n" + ("" if needs_r else "    r = math.sqrt(r2)\n") + "    if is_fluid_i:\n")
        pair_body.append(block("pair", rep_terms, 8))
        if wall_load:
            pair_body.append(textwrap.indent(torque, "    "))
        pair_body.append("    continue\n")
    elif skip_repulsive:
        pair_body.append("if kind_j == 2:\n    continue\n")
    if use_neighbours:
        pair_body.append("fac = nbr_fac[nb_base + kk]\n")
    else:
        pair_body.append("fac = kernel_dwdr(r, hinv, sigma) / r\n")
    if record_neighbours:
        pair_body.append(f"if nb_cnt <= {NEIGHBOUR_MAX}:\n    nbr_fac[nb_base + nb_cnt - 1] = fac\n")
    pair_body.append(textwrap.dedent("""\
        gx = fac * xij
        gy = fac * yij
        uij = ui - u[j]
        vij = vi - v[j]
        rho_j = rho[j]
        p_j = p[j]
        m_j = m[j]
        """))
    if needs_w:
        pair_body.append("w = kernel_w(r, hinv, sigma)\n")
    pair_body.append(block("pair", all_terms, 0))
    if fluid_terms and block("pair", fluid_terms, 4):
        pair_body.append("if is_fluid_i:\n" + block("pair", fluid_terms, 4))
    if wall_load:
        pair_body.append(torque)
    cell_loop = textwrap.indent(PERIODIC_CELL_LOOP if periodic_x else CELL_LOOP, " " * 8)
    pairs = "".join(pair_body)
    if use_neighbours:
        body.append(textwrap.indent(LIST_LOOP, " " * 8) + textwrap.indent(pairs, " " * 12))
    else:
        body.append(cell_loop + textwrap.indent(pairs, " " * (20 if periodic_x else 16)))
    if record_neighbours:
        body.append(f"        nbr_count[i] = nb_cnt\n        if nb_cnt > {NEIGHBOUR_MAX}:\n            overfull += 1\n")
    body.append(block("finish", all_terms, 8))
    if fluid_terms and block("finish", fluid_terms, 12):
        body.append("        if is_fluid_i:\n" + block("finish", fluid_terms, 12))
    if record_walls:  # a wall particle's fields keep their values
        body.append("        if is_fluid_i:\n" + "".join(f"            {arr}[i] = {a}\n" for a, arr in accs.items()))
    else:
        for a, arr in accs.items():
            body.append(f"        {arr}[i] = {a}\n")
    if record_neighbours:
        body.append("    return overfull\n")
    return pass_header("sphframe.codegen", terms, w_func, dwdr_func, parallel) + "".join(body), extra, consts


def term_arguments(terms: Sequence[Term]) -> tuple[list[str], list[str]]:
    """The array arguments a pass takes beyond CORE_ARGS (every field its terms read or write) and the
    names of its terms' constants, each in order of first use."""
    extra: list[str] = []
    consts: list[str] = []
    for t in terms:
        for name in list(t.reads) + list(t.accumulators.values()):
            if name not in CORE_ARGS and name not in extra:
                extra.append(name)
        for c in t.constants:
            if c not in consts:
                consts.append(c)
    return extra, consts


def term_block(part: str, group: Sequence[Term], n: int) -> str:
    """The ``part`` snippets (init, pair, finish) of the terms ``group``, indented by ``n``."""
    return "".join(_indent(getattr(t, part), n) for t in group if getattr(t, part).strip())


def pass_header(generator: str, terms: Sequence[Term], w_func: Any, dwdr_func: Any, parallel: bool = True) -> str:
    """A generated module's imports (the kernel's two functions by name, with a hash of their source,
    so an edited kernel makes a new module) and the decorator of its pass (``parallel``: numba's
    parallel transform, which turns the ``prange`` loops into threaded ones)."""
    kmod, kw, kwsrc = _func_ref(w_func)
    dmod, dd, ddsrc = _func_ref(dwdr_func)
    return (
        f"# generated by {generator}; do not edit\n"
        f"# terms: {', '.join(t.name for t in terms)}\n"
        "import math\nimport numpy as np\nfrom numba import njit, prange\n"
        f"from {kmod} import {kw} as kernel_w\nfrom {dmod} import {dd} as kernel_dwdr\n"
        f"# kernel source hash: {hashlib.sha1((kwsrc + ddsrc).encode()).hexdigest()}\n\n\n"
        f"@njit(parallel={parallel}, cache=True, fastmath={{" + ", ".join(repr(f) for f in FASTMATH) + "})\n"
    )


def load_generated(source: str, func_name: str) -> Callable[..., Any]:
    """Write ``source`` to the cache folder under its hash (once) and import ``func_name`` from it."""
    digest = hashlib.sha1(source.encode()).hexdigest()[:20]
    modname = f"sphframe_gen_{digest}"
    if modname in sys.modules:
        return getattr(sys.modules[modname], func_name)
    path = cache_dir() / f"{modname}.py"
    if not path.exists() or path.read_text() != source:
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(modname, path)
    assert spec is not None and spec.loader is not None
    module: ModuleType = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    return getattr(module, func_name)


@dataclass
class NeighbourPass:
    """A compiled neighbour pass with its argument binding (``fixed``: pass-level constants such as
    the period)."""

    name: str
    terms: list[Term]
    func: Callable[..., Any]
    extra: list[str]
    consts: list[str]
    source: str
    fixed: dict[str, float] = field(default_factory=dict)
    pairs_once: bool = False
    serial: bool = False

    def constant_array(self, h: float, hinv: float, sigma: float, support2: float) -> Any:
        import numpy as np

        values: dict[str, float] = dict(self.fixed)
        for t in self.terms:
            values.update(t.constants)
        return np.array([h, hinv, sigma, support2] + [float(values[c]) for c in self.consts], dtype=np.float64)

    def constant(self, name: str) -> float:
        """The current value of a declared constant of the bound pass."""
        return float(self.cst[4 + self.consts.index(name)])

    def set_constant(self, name: str, value: float) -> None:
        """Change a declared constant of the bound pass (e.g. a body force that varies in time); a
        pass-level constant (``fixed``, such as a grown neighbour-list stride) keeps the new value for
        a later :meth:`bind`."""
        self.cst[4 + self.consts.index(name)] = value
        if name in self.fixed:
            self.fixed[name] = float(value)

    def bind(self, fields: dict[str, Any], grid: Any, h: float, sigma: float, support2: float) -> Callable[[], Any]:
        """A no-argument callable running the pass on ``fields`` (arrays are bound once, not per call;
        :meth:`rebind` swaps them)."""
        self.cst = self.constant_array(h, 1.0 / h, sigma, support2)
        self._grid = grid
        self.rebind(fields)
        func = self.func
        return lambda: func(*self._args)

    def rebind(self, fields: dict[str, Any]) -> None:
        """Bind other arrays (a grown neighbour list) to the callable :meth:`bind` returned; the
        constants are kept."""
        if self.pairs_once:
            fields = {**fields, **self._pair_scratch(fields["x"].shape[0])}
        self._args = (tuple(fields[k] for k in CORE_ARGS) + tuple(self._grid.args) + (self.cst,)
                      + tuple(fields[k] for k in self.extra))

    def _pair_scratch(self, n: int) -> dict[str, Any]:
        """The per-chunk sums of a pass that evaluates each pair once, allocated once per binding."""
        import numpy as np

        from sphframe.pairs_once import PAIR_CHUNKS

        scratch = getattr(self, "_scratch", None)
        n_acc = len({a for t in self.terms for a in t.accumulators})
        if scratch is None or scratch["pair_acc"].shape != (PAIR_CHUNKS, n_acc, n):
            scratch = self._scratch = {"pair_acc": np.zeros((PAIR_CHUNKS, n_acc, n)),
                                       "pair_end": np.zeros(PAIR_CHUNKS, dtype=np.int64)}
        return scratch


def build_pass(name: str, terms: Sequence[Term], w_func: Any, dwdr_func: Any,
               skip_repulsive: bool = False, only_kind: int | None = None, period_x: float = 0.0,
               record_neighbours: bool = False, use_neighbours: bool = False,
               neighbour_max: int = 0, wall_load: bool = False, pairs_once: bool = False,
               serial: bool = False, record_walls: bool = False, wall_pairs: bool = False) -> NeighbourPass:
    """Generate, cache and import the loop for ``terms``; compilation happens on first call.

    ``skip_repulsive``: neighbours of kind 2 (repulsive wall particles) take no part in the sums;
    ``only_kind``: the loop runs only for particles i of that kind; ``period_x`` > 0: periodic in x
    with that period (the grid must be built with the same period); ``record_neighbours`` /
    ``use_neighbours``: write / read the per-step neighbour list of at most ``neighbour_max``
    entries per particle (``record_walls``, ``wall_pairs``: the wall particles' rows too, see
    :func:`pass_source`); ``wall_load``: the walls' share of the sums and their torque (see :func:`pass_source`);
    ``pairs_once``: each pair evaluated once, for both particles (:mod:`sphframe.pairs_once`), where
    the pass is eligible (else the standard pass; ``NeighbourPass.pairs_once`` says which was built);
    ``serial``: the standard pass compiled serial, for a run on one thread (:mod:`sphframe.threads`;
    the pairs-once pass stays parallel, ``NeighbourPass.serial`` says which was built).
    """
    from sphframe.pairs_once import pairs_once_eligible, pairs_once_source

    fname = f"pass_{name}"
    periodic = period_x > 0
    once = pairs_once and pairs_once_eligible(terms, skip_repulsive, only_kind, periodic, record_neighbours,
                                              use_neighbours, wall_load)
    if once:
        src, extra, consts = pairs_once_source(fname, terms, w_func, dwdr_func)
    else:
        src, extra, consts = pass_source(fname, terms, w_func, dwdr_func, skip_repulsive, only_kind, periodic,
                                         record_neighbours, use_neighbours, wall_load, parallel=not serial,
                                         record_walls=record_walls, wall_pairs=wall_pairs)
    func = load_generated(src, fname)
    fixed = {PERIOD_CONSTANT: float(period_x)} if periodic else {}
    if wall_load:
        fixed.update({name: 0.0 for name in WALL_LOAD_AXIS})
    if record_neighbours or use_neighbours:
        fixed[NEIGHBOUR_MAX_CONSTANT] = float(neighbour_max)
    return NeighbourPass(name, list(terms), func, extra, consts, src, fixed, pairs_once=once,
                         serial=serial and not once)
