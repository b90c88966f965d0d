# sphframe main config: composes one plugin per group into a simulation graph.
# Override anything from the command line, e.g.  sphframe scene=still_tank run.dx=0.01 kernel=wendland_c2
defaults:
  - kernel: cubic_spline
  - eos: tait
  - viscosity: artificial
  - integrator: verlet
  - boundary: dynamic
  - correction: []
  - excitation: none
  - geometry: rectangular_tank
  - method: improved
  - scene: case1
  - _self_

run:
  dx: ${scene.dx}            # particle spacing (m)
  t_end: ${scene.t_end}      # end time (s)
  output_dt: ${scene.output_dt}
  probe_dt: ${scene.probe_dt}
  threads: 0                 # numba threads, 0 = $SPHFRAME_THREADS if set, else all cores
  progress: true
  progress_every: 5.0
  max_steps: 0
  output: true
  overwrite: false           # true: replace a result already in DIR/sim.nc (else such a folder is refused)
  checkpoint_every: 10        # write DIR/checkpoint.npz every N frames (0 = never); sphframe resume DIR continues
  neighbour_list: true       # the force pass reuses the pairs the KGC matrix pass found (same positions)
  pairs_once: true           # the force pass evaluates each pair once for both particles (where its terms allow)
  relax_time: 0.0            # relaxed start: settle this long (s) with the tank held still and the fluid damped, then start the clock
  guard_every: 20            # stability guard: check the fluid every N steps (0 = off)
  guard_energy_tolerance: 0.001  # stability guard: energy above initial + work + what the start stored, over M (g d + v_ref^2), plus the allowances of plugins outside that balance
  guard_density_band: 0.3    # largest allowed |rho/rho0 - 1| (DualSPHysics' default limits 700-1300 kg/m^3)

frame: inertial              # inertial: the walls move; tank: walls at rest, fictitious forces on the fluid
explain: false               # explain=true prints the graph and exits
resume: false                # resume=true hydra.run.dir=DIR continues DIR from its last checkpoint (= sphframe resume DIR)

hydra:
  run:
    dir: outputs/${scene.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    # one stable folder per member, named by its overrides (sphframe/sweep.py: member_name), e.g.
    # excitation.period=1.2,scene.fill_ratio=0.33; rerun with the same hydra.sweep.dir to skip finished ones
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${sphframe_member:${hydra.overrides.task}}
  job:
    chdir: false
  callbacks:
    sweep_summary:            # prints what completed, was skipped and failed (and why) at the end of -m
      _target_: sphframe.sweep.SweepSummary
