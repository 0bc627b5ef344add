# MDEP-v0: the seed's launch protocol (model.md section 8) made into a control problem.
# Same sail, laser, cavity and launch as seed.yaml; three changes:
#   * the sail is the seed's simplified band model (thermal.model: band, variant "low":
#     in-band absorptance 1e-6, mid-IR emissivity 0.9; reflection band from w_L/2 up),
#     so redshifted light that M_DE sends back below w_L/2 (sail frame) is absorbed;
#   * the array and M_DE focus is a control (diffraction: gaussian_focus);
#   * an env section (control interval, reward, action ranges).
# Figures (docs/env.md): constant full power with the seed's cut-off w_L/2 passes the
# 1500 K failure temperature within 20 s (redshifted light absorbed below the band);
# full power with w_c = 0.6 w_L peaks at ~1096 K at t ~ 6 s (the recycled beam builds
# up before the sail moves); power 0.6 with w_c = 0.6 w_L stays below the 1000 K limit
# for the whole launch (960 K, Delta v/c = 0.0998).
name: mdep_default
sail:
  mass_kg: 0.01               # m_S
  areal_density_kg_m2: 3.0e-3 # sigma -> d_S = 2.06 m
  payload_ratio: 0.0          # eta
  mirror: band                # the thermal band model below supplies the sail's R, A, T
  reflectance: 0.999999
  absorptance: 1.0e-6
  band_lo_ratio: 0.5
  band_hi_ratio: 10.0
laser:
  power_W: 5.0e10             # P0
  wavelength_m: 1.064e-6      # lambda_0
  array_diameter_m: 3.0e4     # d_DE
  truncation_phi: 2.0         # phi
ground_mirror:
  mirror: highpass            # r_DE = 1 above the cut-off (the cut-off is an action)
  cutoff_ratio: 0.5           # w_c / w_L of the light in flight before the first action
  fill_factor: 0.9            # b
launch:
  q0_m: 3.5e7
  t_final_s: 500.0
  power_fraction: 1.0         # laser on at -q0/c at full power (the first action acts from t = 0)
  focus_ratio: 1.0            # optimal focus
model:
  convention: einstein
  delay: exact
  diffraction: gaussian_focus # the focus is an action
solver:
  rtol: 1.0e-8                # episode returns within 2e-8 of rtol 1e-12 (docs/solver.md); ledger to ~1e-8
thermal:
  model: band
  variant: low                # in-band absorptance 1e-6
  emissivity_ir: 0.9
  limit_K: 1000.0             # thermal penalty above this
  failure_K: 1500.0           # the episode terminates above this
env:
  control_interval_s: null    # null: t_F / 100 (5 s here: 100 steps per launch)
  spectrum_bins: 8
  thermal_penalty: 1.0        # per unit of (T_peak / limit - 1) in a step
  failure_penalty: 0.0
  energy_cost: 0.0
  power_fraction_range: [0.0, 1.0]
  cutoff_ratio_range: [0.3, 1.0]
