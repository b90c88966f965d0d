# @package _global_
# Lid-driven square cavity at Re = 100 (Ghia, Ghia & Shin 1982, J. Comput. Phys. 48:387): fluid at rest
# in a closed L x L box, L = 1 m; at t = 0 the lid starts moving along itself at U = 1 m/s
# (geometry.lid_speed; its particles stay in place), the other walls at rest; nu = 0.01 m^2/s, so
# Re = U L / nu = 100. No gravity. The flow is steady from about t = 7 L / U; the velocities on the two
# centre lines, averaged over the frames of the last quarter of the run, are compared with Ghia et
# al.'s Tables I and II (validation cavity_centrelines).
defaults:
  - override /geometry: rectangular_tank
  - override /excitation: none
  - override /viscosity: laminar
  - override /integrator: symplectic
  - override /method: improved_confined

# The symplectic integrator: the Verlet leapfrog's spurious mode grows under a term that diffuses
# (scene/poiseuille.yaml), and here the time step is the acoustic one, too long for forward Euler
# every step.
# method=improved_confined (improved_shifting with the density's mean held to the summation
# density's): at L/40 it follows Ghia et al. to 0.018 U (RMS) and holds the mean density at 1.008
# rho0; improved_shifting follows to 0.021 while its mean density drifts to 1.057 rho0 at 10 s (1.090
# at 30 s); method=improved runs to 0.155 (its particles disorder), method=traditional loses a
# particle through the lid at the top right corner within 0.25 s (measured, sessions 39-40;
# docs/validation.md). method=... on the command line still wins over this choice.
# The lid's particles include the corner blocks above the side walls: with those at rest, the
# velocity jumps at the corners and the run stopped there within 4.4 s.

geometry:
  width: 1.0
  height: 1.0
  open_top: false
  lid_speed: 1.0

scene:
  name: cavity
  description: lid-driven square cavity, L = 1 m, lid at 1 m/s, Re = 100 (Ghia et al. 1982)
  dx: 0.025         # L / 40: 1600 fluid particles
  t_end: 10.0
  fill_ratio: 1.0
  column_width: 0.0
  gravity: 0.0
  body_force_x: 0.0
  output_dt: 0.5
  probe_dt: 0.5
  probes: []
  gauges: []
  tank_loads: false
  validation: [cavity_centrelines]
  baffles: []

fluid:
  rho0: 1000.0
  nu: 0.01
  v_max: 1.0        # the lid speed U: c0 = 10 U (Mach 0.1)
