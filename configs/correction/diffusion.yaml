diffusion:
  name: diffusion
  delta: 0.1          # delta of the density diffusion term (Molteni & Colagrossi 2009; DualSPHysics' default 0.1); 0 removes the term
  form: tait          # tait: the pair's hydrostatic density difference at its mean density removed; fourtakas: the same at rho0 (Fourtakas et al. 2019); molteni: plain difference
  rate_limit: 0.5     # largest lam_i dt (the term's own damping rate times the step) before it is scaled down; 0 = none
