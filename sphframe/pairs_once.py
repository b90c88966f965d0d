"""A neighbour pass that evaluates each pair once and gives both particles their share (``run.pairs_once``).

The standard pass (:func:`sphframe.codegen.pass_source`) visits every pair twice, once from each
particle, and each visit sums only into its own particle i: no two threads write the same place, and
the sums do not depend on the number of threads. Here each particle i scans only the forward half of
its 5 x 5 cell block, the particles j > i in cell-sorted order (the rest of its own row of cells, then
the two rows above), and every pair term is written twice: ``Term.pair`` adds i's share, as before,
and ``Term.pair_j`` adds j's share from the same kernel gradient (grad_j W_ji = -grad_i W_ij, x_ji =
-x_ij, v_ji = -v_ij). Half the support tests, square roots and kernel evaluations.

Who writes j's sums: the particles are split into PAIR_CHUNKS contiguous chunks, a fixed number,
whatever the thread count, and chunk c sums into its own row ``pair_acc[c]``. Every j a chunk reaches
lies above its first particle and within two cell rows of its last, so the chunk clears and writes
only that window (``pair_end[c]`` records where it ends), and a last loop adds each particle's rows in
chunk order, then runs the terms' ``finish`` code. The order of every sum is fixed by the particles'
order alone: the same numbers with one thread or sixteen, and from one run to the next. It is not the
standard pass's order, so the two agree to rounding (``tests/test_pairs_once.py``), not bit for bit.

Measured on the traditional dam break's force pass (24 236 particles, the same state for both passes,
60-100 interleaved calls, minima), after 400 and 2 500 steps: 0.83x and 0.74x the standard pass's time
on one thread, 0.89x and 0.81x on two; whole 1 500-step runs 0.81-0.91x (docs/speed.md).

Eligible (:func:`pairs_once_eligible`): every pair term has a ``pair_j``; the pass is not periodic,
records or reads no neighbour list, takes no repulsive (kind 2) particles and no wall load, and runs for
every particle. Otherwise the standard pass is built.
"""
from __future__ import annotations

import re
import textwrap
from typing import Any, Sequence

from sphframe.codegen import CELL_OF_PARTICLE, Term, _indent, pass_header, term_arguments, term_block
from sphframe.neighbours import CELL_REACH

PAIR_CHUNKS = 16  # fixed, so that the sums' order never depends on the thread count
PAIR_ARRAYS = ("pair_acc", "pair_end")


def pairs_once_eligible(terms: Sequence[Term], skip_repulsive: bool = False, only_kind: int | None = None,
                        periodic_x: bool = False, record_neighbours: bool = False,
                        use_neighbours: bool = False, wall_load: bool = False) -> bool:
    """Whether :func:`pairs_once_source` can build this pass (see the module docstring)."""
    if skip_repulsive or only_kind is not None or periodic_x or record_neighbours or use_neighbours or wall_load:
        return False
    if any(t.on_repulsive for t in terms):
        return False
    return all(t.pair_j.strip() and not private_sums(t) for t in terms if t.pair.strip())


def private_sums(term: Term) -> list[str]:
    """Locals that ``term`` starts in its ``init`` and adds to in its ``pair`` without declaring them
    accumulators: sums j's share would miss, so such a term cannot evaluate its pairs once."""
    started = set(re.findall(r"^\s*(\w+)\s*=[^=]", textwrap.dedent(term.init), re.M))
    added = re.findall(r"^\s*(\w+)\s*[-+*/]=", textwrap.dedent(term.pair), re.M)
    return sorted({a for a in added if a in started and a not in term.accumulators})


def _rename(code: str, names: Sequence[str], suffix: str) -> str:
    for name in names:
        code = re.sub(rf"\b{re.escape(name)}\b", name + suffix, code)
    return code


# the forward half of the 5 x 5 block: in the particle's own cell row, the particles after it up to the
# end of the block's row slice; in the CELL_REACH rows above, the whole slice
FORWARD_CELL_LOOP = CELL_OF_PARTICLE + """\
for cy in range(cyi, min(cyi + REACH + 1, ncy)):
    row = cy * ncx
    if cy == cyi:
        j0 = np.uint64(i + 1)
    else:
        j0 = np.uint64(cell_start[row + cx0])
    for j in range(j0, np.uint64(cell_start[row + cx1 + 1])):
        kind_j = kind[j]
""".replace("REACH", str(CELL_REACH))


def pairs_once_source(fname: str, terms: Sequence[Term], w_func: Any,
                      dwdr_func: Any) -> tuple[str, list[str], list[str]]:
    """Source of the pass; returns (source, extra array args, constant names), as
    :func:`sphframe.codegen.pass_source` does. The extra arrays end with ``pair_acc`` (PAIR_CHUNKS x
    accumulators x n) and ``pair_end`` (PAIR_CHUNKS), the pass's own scratch."""
    if not pairs_once_eligible(terms):
        raise ValueError("this pass cannot evaluate its pairs once (see sphframe/pairs_once.py)")
    extra, consts = term_arguments(terms)
    extra += list(PAIR_ARRAYS)
    accs: dict[str, str] = {}
    for t in terms:
        accs.update(t.accumulators)
    locals_ = list(accs)
    needs_w = any(t.needs_w for t in terms)
    wall_wall = any(t.wall_wall for t in terms)
    all_terms = [t for t in terms if not t.fluid_only]
    fluid_terms = [t for t in terms if t.fluid_only]

    block = term_block

    def shares(part: str, group: Sequence[Term], suffix: str) -> str:
        """The ``part`` snippets (pair or pair_j) of ``group``, their accumulators renamed with ``suffix``."""
        return "".join(_indent(_rename(getattr(t, part), locals_, suffix), 0)
                       for t in group if getattr(t, part).strip())

    per_i = ("xi = x[i]\nyi = y[i]\nui = u[i]\nvi = v[i]\nrho_i = rho[i]\np_i = p[i]\nm_i = m[i]\n"
             "kind_i = kind[i]\nis_fluid_i = kind_i == 0\n")
    # a fluid-only term's per-i values are needed for j's share too (i may be a wall particle there)
    inits = block("init", all_terms, 0) + block("init", fluid_terms, 0)

    body = [f"def {fname}(x, y, u, v, rho, p, m, kind, cell_start, ncx, ncy, xmin, ymin, cell_inv, cst"
            + "".join(f", {a}" for a in extra) + "):\n"]
    body.append("    n = x.shape[0]\n    h = cst[0]\n    hinv = cst[1]\n    sigma = cst[2]\n    support2 = cst[3]\n")
    body.append("    rmin2 = 1e-12 * h * h\n")
    for k, c in enumerate(consts):
        body.append(f"    {c} = cst[{4 + k}]\n")
    body.append("    nchunk = pair_acc.shape[0]\n    chunk = (n + nchunk - 1) // nchunk\n")
    body.append("    for c in prange(nchunk):\n")
    body.append("        lo = min(c * chunk, n)\n        hi = min(lo + chunk, n)\n")
    # the window: from lo to the end of the block rows above the chunk's particles
    body.append(textwrap.indent(textwrap.dedent(f"""\
        end = hi
        for i in range(lo, hi):
            cyi = min(max(int((y[i] - ymin) * cell_inv), 0), ncy - 1)
            top = min(cyi + {CELL_REACH}, ncy - 1)
            end = max(end, cell_start[(top + 1) * ncx])
        pair_end[c] = end
        acc = pair_acc[c]
        for k in range(lo, end):
        """), " " * 8))
    for s in range(len(locals_)):
        body.append(f"            acc[{s}, k] = 0.0\n")
    body.append("        for i in range(lo, hi):\n")
    body.append(_indent(per_i, 12))
    for a in locals_:
        body.append(f"            {a} = 0.0\n")
    body.append(_indent(inits, 12))
    pair_body = []
    if not wall_wall:
        pair_body.append("is_fluid_j = kind_j == 0\nif not is_fluid_i and not is_fluid_j:\n    continue\n")
    else:
        pair_body.append("is_fluid_j = kind_j == 0\n")
    pair_body.append("xij = xi - x[j]\nyij = yi - y[j]\nr2 = xij * xij + yij * yij\n")
    pair_body.append("if r2 >= support2 or r2 < rmin2:\n    continue\n")
    pair_body.append("r = math.sqrt(r2)\nfac = kernel_dwdr(r, hinv, sigma) / r\n")
    pair_body.append("gx = fac * xij\ngy = fac * yij\nuij = ui - u[j]\nvij = vi - v[j]\n"
                     "rho_j = rho[j]\np_j = p[j]\nm_j = m[j]\n")
    if needs_w:
        pair_body.append("w = kernel_w(r, hinv, sigma)\n")
    # the fluid-only terms' two shares are computed for every pair, into temporaries kept for a fluid
    # particle only: in one block, the optimiser computes what the two share (p_j / rho_j^2, Pi_ij)
    # once, and the choice is a select, not a branch
    fluid_i = shares("pair", fluid_terms, "__i")
    fluid_j = shares("pair_j", fluid_terms, "__jf")
    pair_body.append(block("pair", all_terms, 0))
    for a in locals_:
        pair_body.append(f"{a}__j = 0.0\n")
    pair_body.append(shares("pair_j", all_terms, "__j"))
    if fluid_i:
        pair_body.append("".join(f"{a}__i = 0.0\n{a}__jf = 0.0\n" for a in locals_) + fluid_i + fluid_j)
        pair_body.append("".join(f"if is_fluid_i:\n    {a} += {a}__i\n" for a in locals_))
        pair_body.append("".join(f"if is_fluid_j:\n    {a}__j += {a}__jf\n" for a in locals_))
    for s, a in enumerate(locals_):
        pair_body.append(f"acc[{s}, j] += {a}__j\n")
    body.append(textwrap.indent(FORWARD_CELL_LOOP, " " * 12) + textwrap.indent("".join(pair_body), " " * 20))
    for s, a in enumerate(locals_):
        body.append(f"            acc[{s}, i] += {a}\n")
    # every particle's rows, in chunk order; then the terms' finish, as the standard pass runs it
    body.append("    for i in prange(n):\n")
    body.append(_indent(per_i, 8))
    body.append(_indent(inits, 8))
    for a in locals_:
        body.append(f"        {a} = 0.0\n")
    body.append("        for c in range(min(i // chunk, nchunk - 1) + 1):\n"
                "            if i < pair_end[c]:\n")
    for s, a in enumerate(locals_):
        body.append(f"                {a} += pair_acc[c, {s}, i]\n")
    body.append(block("finish", all_terms, 8))
    if block("finish", fluid_terms, 12):
        body.append("        if is_fluid_i:\n" + block("finish", fluid_terms, 12))
    for a, arr in accs.items():
        body.append(f"        {arr}[i] = {a}\n")
    return pass_header("sphframe.pairs_once", terms, w_func, dwdr_func) + "".join(body), extra, consts
