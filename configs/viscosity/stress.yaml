name: stress        # laminar viscosity with fluid.nu in stress-divergence form: a traction-free free surface
free_slip: false    # true: walls without shear stress (the fluid's mirror image); false: no-slip (Adami et al. 2012)
det_min: 0.3        # below this det M_i the velocity gradient is not renormalised (too few neighbours)
stabilisation: 1.0  # beta of the residual Laplacian that damps the row-to-row modes a gradient of gradients misses
# Use it with KGC's corrected gradient (method=improved) or a wide kernel (kernel.h_factor=2), and with
# walls that add no drag (boundary.profile=normal): traditional SPH at h = 1.2-1.3 dx gets no better
# than the Laplacian form (viscosity=laminar), and in no-slip channels the Laplacian form at the scenes'
# kernel converges further and costs less (docs/validation.md, docs/accuracy.md).
alpha: 0.0          # Monaghan artificial viscosity alongside, as in laminar_artificial (0: none)
