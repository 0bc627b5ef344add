"""Kept for one release: the constants moved to :mod:`mdep_env.core.constants` (import them from there)."""

from mdep_env.core.constants import C_M_S, H_J_S, HBAR_J_S, K_B_J_K, SIGMA_SB_W_M2_K4

__all__ = ["C_M_S", "HBAR_J_S", "H_J_S", "K_B_J_K", "SIGMA_SB_W_M2_K4"]
