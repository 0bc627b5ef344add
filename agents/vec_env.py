"""Stable-Baselines3's VecEnv interface over the MDEP vector envs.

SB3 does not take Gymnasium vector envs; its own SubprocVecEnv pickles every step
through pipes, which on 2 cores is slower than one process (docs/env.md). Two adapters
give SB3 (PPO, VecNormalize, VecMonitor, EvalCallback) the MDEP envs with DummyVecEnv's
semantics: ``dones = terminated | truncated``, a finished sub-env is reset in the same
step, its info carries ``terminal_observation`` and ``TimeLimit.truncated``, and
``reset_infos`` holds the reset infos. For the same seeds and actions each returns what
DummyVecEnv returns (``tests/agents/test_vec_env.py``, ``tests/envs/test_batched_sb3.py``).

* :class:`MDEPBatchedVecEnv` (``agents.vec_env: batched``, the training default): the sub-envs
  are the slots of :class:`mdep_env.envs.batched.BatchedEpisodes`, stepped by one compiled call
  on both cores; no info dict is deep-copied (each step's are new). Per-env wrappers run
  around each slot, if they pass the action through (reward and observation wrappers).
* :class:`MDEPSB3VecEnv` (``mdep``): over the multi-process :class:`mdep_env.envs.vector.MDEPVectorEnv`,
  for wrappers that change the action.

    venv = VecMonitor(MDEPBatchedVecEnv("MDEP-Delayed-v0", n_envs=32, wrappers=[...]))
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from mdep_env.envs import batched_kernel as BK
from mdep_env.envs.batched import BatchedEpisodes, SlotEnv, wrap_slots
from mdep_env.envs.mdep import MDEPEnv
from mdep_env.envs.registration import ENV_IDS
from mdep_env.envs.vector import MDEPVectorEnv

__all__ = ["MDEPBatchedVecEnv", "MDEPSB3VecEnv", "WrapperChain", "batchable", "unbatch_infos"]


class WrapperChain:
    """A picklable ``env -> wrapped env``: wrapper classes with their keyword arguments, applied in order."""

    def __init__(self, classes: Sequence[tuple[type, dict[str, Any]]]) -> None:
        self.classes = [(cls, dict(kw)) for cls, kw in classes]

    def __call__(self, env: gym.Env) -> gym.Env:
        for cls, kw in self.classes:
            env = cls(env, **kw)
        return env


def unbatch_infos(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's vector info (arrays and ``_key`` masks) as one dict per sub-env, with Python scalars."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get("_" + key)
        idx = range(n) if mask is None else np.flatnonzero(mask)
        if isinstance(value, dict):
            sub = unbatch_infos(value, n)
            for i in idx:
                out[i][key] = sub[i]
        else:
            for i in idx:
                x = value[i]
                out[i][key] = x.item() if isinstance(x, np.generic) else x
    return out


def _env_kwargs(env_id: str, env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The MDEPEnv keyword arguments of a registered MDEP id, updated by ``env_kwargs``."""
    name = env_id.split(":", 1)[-1]
    if name not in ENV_IDS:
        raise ValueError(f"env_id = {env_id!r} is not an MDEP id; allowed {', '.join(ENV_IDS)}")
    return {**ENV_IDS[name], **(env_kwargs or {})}


def _wrapper_classes(wrappers: Sequence[Any]) -> list[type]:
    """The wrapper classes a sequence of wrapper callables applies (classes, partials, WrapperChains)."""
    classes = []
    for w in wrappers:
        w = getattr(w, "func", w)  # functools.partial(Monitor, ...)
        if isinstance(w, type):
            classes.append(w)
        classes.extend(cls for cls, _ in getattr(w, "classes", ()))
    return classes


def batchable(env_id: str, env_kwargs: dict[str, Any] | None, wrap: Any) -> bool:
    """Whether :class:`MDEPBatchedVecEnv` takes the wrapper ``wrap`` (None: no wrapper) on this env.

    It takes wrappers that keep the action space and pass the action through (a wrapper that maps a
    smaller action space onto the env's, as the structured and residual ones do, or that changes the
    action it is given, marked ``changes_action = True`` as :class:`agents.wrappers.GroundShield` is,
    needs a per-env vector env). Builds one env.
    """
    if env_id.split(":", 1)[-1] not in ENV_IDS:
        return False
    if wrap is None:
        return True
    if any(getattr(cls, "changes_action", False) for cls in _wrapper_classes([wrap])):
        return False
    env = MDEPEnv(**_env_kwargs(env_id, env_kwargs))
    return wrap(env).action_space == env.action_space


class MDEPBatchedVecEnv(VecEnv):
    """``n_envs`` MDEP sub-envs for SB3, stepped together by :class:`~mdep_env.envs.batched.BatchedEpisodes`.

    Parameters
    ----------
    env_id : str
        A registered MDEP id (its keyword arguments are used), e.g. ``"MDEP-Delayed-v0"``.
    n_envs : int
        Number of sub-envs.
    env_kwargs : dict, optional
        Keyword arguments of the env, over the id's.
    wrappers : sequence of callables
        Applied to each sub-env (``env -> env``), in order; each must pass the action through
        unchanged (a wrapper that changes it raises ``ValueError`` at the first step: use ``MDEPSB3VecEnv``).
    threads : int, optional
        Threads stepping the sub-envs (default: one per core).
    """

    def __init__(self, env_id: str, n_envs: int, env_kwargs: dict[str, Any] | None = None,
                 wrappers: Sequence[Any] = (), threads: int | None = None) -> None:
        self.batch = BatchedEpisodes(n_envs, _env_kwargs(env_id, env_kwargs), threads)
        self.slots = wrap_slots(self.batch, wrappers)
        self._wrappers = tuple(wrappers)
        one = self.slots[0] if self.slots else self.batch.envs[0]
        super().__init__(n_envs, one.observation_space, one.action_space)
        self._obs = np.zeros((n_envs, *self.observation_space.shape), self.observation_space.dtype)
        self._actions: np.ndarray | None = None
        self._innermost = [self._slot_env(env) for env in self.slots] if self.slots else None

    @staticmethod
    def _slot_env(env: gym.Env) -> SlotEnv:
        while not isinstance(env, SlotEnv):
            env = env.env
        return env

    # ---------------------------------------------------------------- stepping
    def _reset_one(self, i: int, seed: int | None = None, options: dict[str, Any] | None = None):
        if self.slots is not None:
            return self.slots[i].reset(seed=seed, options=options)
        return self.batch.reset_slot(i, seed=seed, options=options)

    def reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            o, self.reset_infos[i] = self._reset_one(i, self._seeds[i], self._options[i] or None)
            self._obs[i] = o
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        b = self.batch
        b.step(self._actions)
        out = b.out
        rows = out.tolist()
        obs = b.obs
        rews = out[:, BK.O_REWARD].astype(np.float32)
        dones = np.zeros(self.num_envs, bool)
        infos = []
        for i, row in enumerate(rows):
            term, trunc = row[BK.O_TERM] > 0.0, row[BK.O_TRUNC] > 0.0
            info = b.info(i, row)
            o = obs[i].copy()
            if self.slots is not None:
                self._innermost[i].offer(self._actions[i], (o, row[BK.O_REWARD], term, trunc, info))
                o, r, term, trunc, info = self.slots[i].step(self._actions[i])
                rews[i] = r
            done = term or trunc
            dones[i] = done
            info["TimeLimit.truncated"] = trunc and not term
            if done:
                info["terminal_observation"] = o
                b.end(i)  # (a wrapper may end an episode the env goes on with)
                o, self.reset_infos[i] = self._reset_one(i)
            self._obs[i] = o
            infos.append(info)
        return self._obs.copy(), rews, dones, infos

    def close(self) -> None:
        for env in self.slots or ():
            env.close()
        self.batch.close()

    # ---------------------------------------------------------------- attributes (on the synced sub-envs)
    def _target(self, i: int) -> gym.Env:
        self.batch.sync(i)
        return self.slots[i] if self.slots is not None else self.batch.envs[i]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [self._target(i).get_wrapper_attr(attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            self._target(i).set_wrapper_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [self._target(i).get_wrapper_attr(method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        wrapped = any(issubclass(c, wrapper_class) for c in _wrapper_classes(self._wrappers))
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


class MDEPSB3VecEnv(VecEnv):
    """``n_envs`` MDEP sub-envs for SB3, stepped in parallel by :class:`MDEPVectorEnv`.

    Parameters
    ----------
    env_id : str
        A registered MDEP id (its keyword arguments are used), e.g. ``"MDEP-v0"``.
    n_envs : int
        Number of sub-envs.
    env_kwargs : dict, optional
        Keyword arguments of the env, over the id's.
    wrappers : sequence of callables
        Applied to each sub-env in its worker (picklable, e.g. :class:`WrapperChain`).
    num_workers : int, optional
        Processes stepping sub-envs, the main process included (default: one per core).
    **vector_kwargs
        Other keywords of :class:`MDEPVectorEnv` (``spin_us``, ``start_method``).
    """

    def __init__(
        self,
        env_id: str,
        n_envs: int,
        env_kwargs: dict[str, Any] | None = None,
        wrappers: Sequence[Any] = (),
        num_workers: int | None = None,
        **vector_kwargs: Any,
    ) -> None:
        kwargs = _env_kwargs(env_id, env_kwargs)
        self.venv = MDEPVectorEnv(
            n_envs, num_workers=num_workers, autoreset_mode="SameStep", wrappers=wrappers, **vector_kwargs, **kwargs
        )
        self._wrappers = tuple(wrappers)
        self._actions: np.ndarray | None = None
        super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)

    # ---------------------------------------------------------------- stepping
    def reset(self) -> np.ndarray:
        options = self._options[0]
        if any(o != options for o in self._options):
            raise ValueError("MDEPSB3VecEnv resets every sub-env with the same options; got different ones per env")
        obs, infos = self.venv.reset(seed=list(self._seeds), options=options or None)
        self.reset_infos = unbatch_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, term, trunc, infos = self.venv.step(self._actions)
        per_env = unbatch_infos(infos, self.num_envs)
        dones = term | trunc
        out = []
        for i, info in enumerate(per_env):
            if dones[i]:
                final_obs = info.pop("final_obs")
                step_info = info.pop("final_info")
                self.reset_infos[i] = info
                info = step_info
                info["terminal_observation"] = final_obs
            info["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            out.append(info)
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    # ---------------------------------------------------------------- attributes
    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        values = list(self.venv.get_attr(attr_name))
        return [values[i] for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        idx = list(self._get_indices(indices))
        if len(idx) == self.num_envs:
            self.venv.set_attr(attr_name, [value] * self.num_envs)
            return
        values = list(self.venv.get_attr(attr_name))
        for i in idx:
            values[i] = value
        self.venv.set_attr(attr_name, values)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        idx = list(self._get_indices(indices))
        if len(idx) != self.num_envs:
            raise NotImplementedError("MDEPSB3VecEnv.env_method calls every sub-env; indices must be None")
        return list(self.venv.call(method_name, *method_args, **method_kwargs))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices=None) -> list[bool]:
        wrapped = any(issubclass(c, wrapper_class) for c in _wrapper_classes(self._wrappers))
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs
