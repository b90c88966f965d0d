# @package _global_
# Free decay of a standing wave (first sloshing mode) in a closed rectangular tank: the period against
# linear theory and the decay against the viscous solution of Wu, Eatock Taylor & Greaves (2001),
# J. Eng. Math. 40:77, at Re = 20 (scene.validation: standing_wave; plugins/validations.py).
#
# Wu's non-dimensionalisation (as reproduced by the Lethe example): L = pi / k = W (here also the depth
# d, k d = pi), t* = t sqrt(g / L), Re = sqrt(g L^3) / nu. W = d = 0.1 m, g = 9.81 m/s^2:
#   Re = 20  ->  nu = sqrt(9.81 * 0.1^3) / 20 = 4.9523e-3 m^2/s (a syrup, not water), t_ref = 0.10096 s.
# Linear theory: T_lin = 2 pi / sqrt(g k tanh(k d)) = 0.3586 s; the viscous root gives T_visc = 0.4326 s
# and a decay rate 5.66 1/s (Lamb's 2 nu k^2 = 9.78 1/s holds only for Re >> 1).
# a = 5 mm: a/d = 0.05 (linear), 2 dx at the default dx = 2.5 mm (40 x 40 water particles). Any dx lays
# the surface exactly: each lattice column is stretched to it with its particles' volumes
# (sphframe.lattice.fit_columns_to_surface).
defaults:
  - override /integrator: verlet_euler5
  - override /geometry: rectangular_tank
  - override /excitation: none
  - override /viscosity: laminar

# Walls without shear stress, like the reference (slip walls): the laminar term runs over fluid
# neighbours only. No-slip side walls at Re = 20 would add a Stokes layer sqrt(2 nu / omega) = 0.24 W thick.
viscosity:
  free_slip: true

# The Verlet step v^{n+1} = v^{n-1} + 2 dt a^n is a leapfrog for the viscous term, whose parasitic mode
# grows by about 1 + lambda dt per step (lambda ~ 8 nu / h^2: lambda dt = 0.3 here, the time step being
# acoustic, 6e-5 s against the viscous limit 2.3e-4 s). The Euler step that resets it every 40 steps
# (the default) comes too late at nu = 5e-3 m^2/s: flat water at rest reached 1.8 m/s within 0.1 s and
# the wave run tripped the guard at 0.2 s (traditional) and 0.4 s (improved). Every 5 steps: quiet, and
# the gauges over 0.15 s agree with euler_every = 1 and 2 to 0.1 mm (measured, dx = 2.5 mm). Hence the
# integrator verlet_euler5 above; integrator=symplectic has no spurious mode and needs no resets.
# At low viscosity verlet_euler5 goes wrong: at Re = 2000 (fluid.nu = 4.95e-5) the kinetic energy grew to
# 7.7-73 times the wave's own energy by t = 1 s, the guard's checks all holding (session 34). Since
# session 35 the energy check stops the traditional run (at 0.6 s); the improved one's growth (9 E0 by
# 1.3 s) stays under it. Run integrator=symplectic there (docs/validation.md, the numerical damping
# floor; docs/stability.md, energy from nowhere).

# as in still_tank: the square start lattice is quiet at h = 1.2 dx
kernel:
  h_factor: 1.2

geometry:
  width: 0.1
  height: 0.2
  open_top: false

scene:
  name: standing_wave
  description: free decay of the first sloshing mode, W = d = 0.1 m, a = 5 mm, Re = 20 (Wu et al. 2001)
  dx: 0.0025
  t_end: 1.3                   # 3 viscous periods (t* = 12.9); the reference ends at t* = 12 in practice
  fill_ratio: 0.5              # d = 0.1 m
  column_width: 0.0
  initial_wave_amplitude: 0.005
  initial_wave_mode: 1
  gravity: 9.81
  output_dt: 0.05
  probe_dt: 0.002              # 216 samples per period
  probes: []
  # near the antinodes, 6 mm from each wall (cos(k x) = 0.982; the validation fits the mode through both),
  # away from the column touching the wall, whose contact line a dynamic wall holds back while it rises
  # (-3.8 mm against -2.5 mm one column further in, read by the highest-particle gauge). The kernel gauges
  # (the default) read a flat surface exactly from 2 dx off the wall: 6 mm is 2.4 dx at the scene's
  # dx = 2.5 mm, 1.2 dx at 5 mm (0.017 dx low there on a flat lattice at h = 1.2 dx; tests/test_gauges.py)
  gauges:
    - {name: wave_gauge, label: left, wall: left, distance: 0.006}
    - {name: wave_gauge, label: right, wall: right, distance: 0.006}
  tank_loads: false  # true: the fluid's force and moment on the tank at the probe times
  validation: [standing_wave]
  baffles: []

fluid:
  rho0: 1000.0
  nu: 4.9523e-3                # Re = sqrt(g W^3) / nu = 20
  v_max: 1.0                   # c0 = 10 v_max = 10 m/s; fluid speeds stay below a omega = 0.09 m/s (Mach 0.009),
                               # and v_max is about sqrt(g d) = 0.99 m/s, so rho varies by g d / c0^2 = 1 % at the floor
