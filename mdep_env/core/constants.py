"""Physical constants in SI units (CODATA 2018 exact values where defined)."""

C_M_S: float = 299_792_458.0
"""Speed of light in vacuum, m/s."""

H_J_S: float = 6.626_070_15e-34
"""Planck constant, J s."""

HBAR_J_S: float = H_J_S / (2.0 * 3.141592653589793)
"""Reduced Planck constant, J s."""

K_B_J_K: float = 1.380_649e-23
"""Boltzmann constant, J/K."""

SIGMA_SB_W_M2_K4: float = 5.670_374_419e-8
"""Stefan-Boltzmann constant, W m^-2 K^-4."""
