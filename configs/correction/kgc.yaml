kgc:
  name: kgc
  continuity: true    # also correct grad W in the continuity equation (energy-consistent with momentum: conservative)
                      # false: plain continuity; long violent runs then do not pair particles up at the walls (README, Stability suite)
  det_min: 0.3        # guard: below this det(M) the particle keeps the plain gradient
  momentum: conservative  # corrected pressure gradient: conservative (p_i L_i + p_j L_j) or particle ((p_i + p_j) L_i)
  surface_det: 0.6    # free-surface rule: below this det(M) momentum and continuity use the plain gradient
