# @package _global_
# Start-up of plane Poiseuille flow (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214, section 4.1):
# fluid at rest between two walls L = 1 mm apart, periodic in x, set moving at t = 0 by a uniform body
# force F = 2e-4 m/s^2 along x; nu = 1e-6 m^2/s, so Re = u_max L / nu = 0.025 and the steady peak is
# F L^2 / (8 nu) = 2.5e-5 m/s. Frames every 0.0225 s fall on the reference times 0.0225, 0.045, 0.1125
# and 0.225 s of the series solution (validation poiseuille_profile).
defaults:
  - override /integrator: verlet_euler1
  - override /geometry: periodic_channel
  - override /excitation: none
  - override /viscosity: laminar

# Every step is an Euler step: the Verlet leapfrog v^{n+1} = v^{n-1} + 2 dt a^n is unstable for a term
# that diffuses (its spurious mode grows by about 1 + nu k^2 dt per step whatever dt), which the water
# scenes never notice but this viscosity-dominated flow (Re = 0.025) does: with the default euler_every
# = 40 the velocity grew from 1e-6 to 0.1 m/s within 0.02 s (measured, dx = L/20). The time step is the
# viscous limit 0.125 h^2 / nu here (c0 dt / h = 0.002), so forward Euler is stable for the sound waves too.
# Hence the integrator verlet_euler1 above; integrator=symplectic has no spurious mode and needs no resets.

geometry:
  length: 1.0e-3
  width: 1.0e-3

scene:
  name: poiseuille
  description: start-up of plane Poiseuille flow between walls 1 mm apart, periodic in x (Morris et al. 1997)
  dx: 2.5e-5        # L / 40: 1600 fluid particles, about 1700 steps to 0.225 s (3 s on one thread)
  t_end: 0.225
  fill_ratio: 1.0
  column_width: 0.0
  gravity: 0.0
  body_force_x: 2.0e-4
  output_dt: 0.0225
  probe_dt: 0.0225
  probes: []
  gauges: []
  tank_loads: false  # a periodic channel has no tank to load
  validation: [poiseuille_profile]
  baffles: []

fluid:
  rho0: 1000.0
  nu: 1.0e-6
  v_max: 2.5e-5     # the steady peak F L^2 / (8 nu): c0 = 10 v_max = 2.5e-4 m/s (Mach 0.1)
