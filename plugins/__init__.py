"""Built-in sphframe plugins; importing this package registers them."""
from plugins import boundaries, corrections, diffusion, eos, excitations, geometries, integrators, kernels, probes, validations, viscosity  # noqa: F401
