# The seed's cut-off study (mdep cutoff-study, mdep_env/studies/cutoff.py) as a grid: Delta v/c and
# peak T against the M_DE cut-off w_c / w_L for the two launches of the seed's spectra figure
# (q0 = 5e-4 l_rel and 5e-7 l_rel), with the seed's band thermal model.
#   mdep sweep configs/grids/cutoff.yaml --out out/sweep-cutoff
scenario: seed
set:
  sail.mass_kg: 0.23561944901923448      # d_S = 10 m at sigma = 3 g/m^2
  launch.t_final_s: 2000.0
  solver.rtol: 1.0e-8
thermal: {model: band, variant: nominal}
grid:
  launch.q0_m: [6.348531003954581e+10, 6.3485310039545804e+07]   # 5e-4 and 5e-7 l_rel (l_rel = M c^3 / P0)
  ground_mirror.cutoff_ratio: {start: 0.3, stop: 1.0, num: 15}
