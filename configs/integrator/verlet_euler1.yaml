# Verlet with an Euler step every 1 steps: the default of scenes whose flow a diffusive term dominates
# (the reasons are in those scenes' configs); integrator=symplectic needs no resets.
defaults:
  - verlet

euler_every: 1
