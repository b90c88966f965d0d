"""Third-party plugins arrive through the entry-point group ``sphframe.plugins``.

The test installs a small distribution (a module plus its ``.dist-info`` with an
``entry_points.txt``) into a folder on ``sys.path``, which is what pip does, and
checks that its kernel is registered, validated and compiled into the force pass.
"""
from __future__ import annotations

import sys
import textwrap

from sphframe import registry
from sphframe.simulation import Simulation

PLUGIN = '''
import math
from numba import njit
from plugins.kernels import Kernel
from sphframe.registry import Param, register


@njit(cache=True, inline="always")
def lucy_w(r, hinv, sigma):
    q = r * hinv
    if q >= 1.0:
        return 0.0
    return sigma * (1.0 + 3.0 * q) * (1.0 - q) ** 3


@njit(cache=True, inline="always")
def lucy_dwdr(r, hinv, sigma):
    q = r * hinv
    if q >= 1.0:
        return 0.0
    return -12.0 * sigma * hinv * q * (1.0 - q) ** 2


@register
class Lucy(Kernel):
    """Lucy (1977) quartic kernel, support h: W = 5/(pi h^2) (1 + 3q)(1 - q)^3."""

    name = "lucy_test"
    support = 1.0
    norm = {2: 5.0 / math.pi}
    params = (Param("h_factor", float, 2.6, "support radius in units of dx", low=2.0, high=4.0),)
    w_func = staticmethod(lucy_w)
    dwdr_func = staticmethod(lucy_dwdr)
'''


def test_entry_point_plugin_is_registered_and_used(tmp_path, monkeypatch, config) -> None:
    site = tmp_path / "site"
    (site / "sphframe_lucy").mkdir(parents=True)
    (site / "sphframe_lucy" / "__init__.py").write_text(textwrap.dedent(PLUGIN))
    info = site / "sphframe_lucy-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: sphframe-lucy\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[sphframe.plugins]\nlucy = sphframe_lucy\n")
    monkeypatch.syspath_prepend(str(site))
    try:
        registry.reload_entry_points()
        assert "lucy_test" in registry.names("kernel")
        assert registry.describe(["kernel/lucy_test"]) == (  # what `sphframe plugins kernel/lucy_test` prints
            "kernel/lucy_test: Lucy (1977) quartic kernel, support h: W = 5/(pi h^2) (1 + 3q)(1 - q)^3.\n"
            "  h_factor = 2.6  [float with 2.0 <= h_factor <= 4.0]  support radius in units of dx")
        sim = Simulation.build(config("scene=still_tank", "kernel.name=lucy_test", "kernel.h_factor=2.6"))
        assert "from sphframe_lucy import lucy_dwdr as kernel_dwdr" in sim.passes["forces"].source
        assert sim.derived.support == 2.6 * sim.derived.dx
        # it runs: the walls hold the water for a few steps
        sim.run_cfg.update(max_steps=20, progress=False)
        sim.run(log=lambda s: None)
        f = sim.state.fields
        assert f["y"][f["kind"] == 0].min() > 0.0
    finally:
        sys.modules.pop("sphframe_lucy", None)
