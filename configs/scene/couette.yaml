# @package _global_
# Start-up of plane Couette flow (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214): fluid at rest
# between two walls L = 1 mm apart, periodic in x; at t = 0 the top wall starts sliding along x at
# U = 2.5e-5 m/s (geometry.top_wall_speed), the bottom wall stays at rest; nu = 1e-6 m^2/s, so
# Re = U L / nu = 0.025 and the steady profile is U y / L. Frames every 0.0225 s fall on the reference
# times 0.0225, 0.045, 0.1125 and 0.225 s of the series solution (validation couette_profile).
defaults:
  - override /integrator: verlet_euler1
  - override /geometry: periodic_channel
  - override /excitation: none
  - override /viscosity: laminar

# Every step is an Euler step, for the reason given in scene/poiseuille.yaml: the Verlet leapfrog's
# spurious mode grows under a term that diffuses, and this flow is viscosity-dominated (integrator
# verlet_euler1 above; integrator=symplectic needs no resets).

geometry:
  length: 1.0e-3
  width: 1.0e-3
  top_wall_speed: 2.5e-5

scene:
  name: couette
  description: start-up of plane Couette flow, top wall sliding, walls 1 mm apart, periodic in x (Morris et al. 1997)
  dx: 2.5e-5        # L / 40: 1600 fluid particles, about 1700 steps to 0.225 s
  t_end: 0.225
  fill_ratio: 1.0
  column_width: 0.0
  gravity: 0.0
  body_force_x: 0.0
  output_dt: 0.0225
  probe_dt: 0.0225
  probes: []
  gauges: []
  tank_loads: false  # a periodic channel has no tank to load
  validation: [couette_profile]
  baffles: []

fluid:
  rho0: 1000.0
  nu: 1.0e-6
  v_max: 2.5e-5     # the wall speed U: c0 = 10 v_max = 2.5e-4 m/s (Mach 0.1)
