"""What MDEPEnv's observation vector holds: the names and indices of its head entries (plain data, no imports).

The one home of the layout: :mod:`mdep_env.envs.observation` assembles the vector by these indices, the
env names its entries from :data:`HEAD`, and the agents (the ground view, the delay-aware buffer) read
entries by the ``OBS_*`` indices. After the head come ``spectrum_bins`` bins of the beam power and the
last action (the env docstring's observation table). Kept apart from the compiled assembly so reading
the layout loads nothing (no numba).
"""

from __future__ import annotations

__all__ = ["HEAD", "N_HEAD", "OBS_ALIVE", "OBS_BETA", "OBS_DISTANCE", "OBS_ELAPSED", "OBS_GAMMA",
           "OBS_LIGHT_TIME", "OBS_POWER", "OBS_T", "OBS_T_PEAK_STEP"]

HEAD = (
    "distance",
    "beta",
    "gamma",
    "elapsed_fraction",
    "light_time",
    "temperature",
    "peak_temperature_step",
    "power",
    "components_alive",
)
"""The entries before the spectrum bins, by name (the env docstring's observation table); the one home of
the layout: the env names its entries from it, the agents read entries by the indices below."""

N_HEAD = len(HEAD)

# the index of each head entry
OBS_DISTANCE, OBS_BETA, OBS_GAMMA, OBS_ELAPSED, OBS_LIGHT_TIME, OBS_T, OBS_T_PEAK_STEP, OBS_POWER, OBS_ALIVE = range(N_HEAD)
