# @package _global_
# method=improved_shifting for a flow that fills its box (no free surface: the lid-driven cavity, the
# periodic channels), plus correction 'summation_mean': every 20 steps the carried density is scaled
# so that its mean is the summation density's (sum_j m_j W_ij) mean. Particle shifting moves particles
# without correcting their density, and in a closed box the mean density then drifts up without
# bound (the cavity at L/40: 1.057 rho0 at 10 s, 1.090 at 30 s); this holds it at 1.005-1.009 and
# lowers the cavity's error at L/20, L/30, L/40 from 0.073, 0.033, 0.021 to 0.040, 0.025, 0.018 for
# 0.99-1.21x the time per particle-step (0.0130 against 0.0115 at L/80; session 40,
# docs/validation.md). A scene with a free surface refuses it (the summation reads low there).
defaults:
  - override /boundary: cdsbt
  - override /correction: [kgc, mls, summation_mean, shifting, spray]

method:
  name: improved_confined
