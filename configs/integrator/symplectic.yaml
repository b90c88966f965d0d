name: symplectic
cfl: 0.2
force_factor: 0.25
viscous_factor: 0.125
dt_max: 0.001
dt_fixed: 0.0
