"""Gymnasium registration of the MDEP environments (idempotent).

Gymnasium 1.x has no plugin auto-registration: ``import mdep_env`` calls
:func:`register_envs`, after which ``gymnasium.make("MDEP-v0")`` works;
``gymnasium.make("mdep_env:MDEP-v0")`` imports the package itself (also in
SubprocVecEnv workers). Importing this module registers as well, so
``"mdep_env.envs.registration:MDEP-v0"`` works without the package hook.

The entry points are strings: registering imports only Gymnasium and the id
table (:mod:`mdep_env.envs.ids`, plain data), not the simulator. Each id also
has :func:`~mdep_env.envs.batched.make_vector_env` as its ``vector_entry_point``, so
``gymnasium.make_vec("MDEP-v0", num_envs=N)`` builds the batched
:class:`~mdep_env.envs.batched.MDEPBatchedVectorEnv` (N episodes in one compiled call; with
``num_workers=...`` the multi-process :class:`~mdep_env.envs.vector.MDEPVectorEnv`);
``vectorization_mode="sync"`` or ``"async"`` gives Gymnasium's own.
"""

from __future__ import annotations

from mdep_env.envs.ids import ENV_IDS  # the table lives apart: the env reads it too (its render title)

ENTRY_POINT = "mdep_env.envs.mdep:MDEPEnv"
VECTOR_ENTRY_POINT = "mdep_env.envs.batched:make_vector_env"


def register_envs() -> list[str]:
    """Register every id of :data:`ENV_IDS` that is not in Gymnasium's registry yet; return the new ones."""
    from gymnasium.envs.registration import register, registry

    added = []
    for env_id, kwargs in ENV_IDS.items():
        if env_id in registry:
            continue
        # no max_episode_steps: the env truncates itself at t_F, whatever the control interval
        register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=dict(kwargs))
        added.append(env_id)
    return added


register_envs()
