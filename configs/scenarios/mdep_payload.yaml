# MDEP-Payload-v0: the default control problem (mdep_default.yaml) with a payload as heavy as the sail (eta = 1).
# Same sail, laser, cavity and launch as seed.yaml; three changes:
#   * the sail is the seed's simplified band model (thermal.model: band, variant "low":
#     in-band absorptance 1e-6, mid-IR emissivity 0.9; reflection band from w_L/2 up),
#     so redshifted light that M_DE sends back below w_L/2 (sail frame) is absorbed;
#   * the array and M_DE focus is a control (diffraction: gaussian_focus);
#   * an env section (control interval, reward, action ranges).
# Figures (docs/env.md): full power with w_c = w_L/2 terminates at t ~ 25 s; full power with
# w_c = 0.55 w_L peaks at 1112 K; power 0.65 with w_c = 0.58 w_L is safe (992 K).
name: mdep_payload
sail:
  mass_kg: 0.01               # m_S
  areal_density_kg_m2: 3.0e-3 # sigma -> d_S = 2.06 m
  payload_ratio: 1.0          # eta: payload mass = sail mass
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
