"""Stable-Baselines3's VecEnv interface over :class:`mdep_env.envs.vector.MDEPVectorEnv`.

SB3 does not take Gymnasium vector envs; its own SubprocVecEnv pickles every step
through pipes, which on 2 cores is slower than one process (docs/env.md). This
adapter gives SB3 (PPO, VecNormalize, VecMonitor, EvalCallback) the parallel vector
env, with DummyVecEnv's semantics: ``dones = terminated | truncated``, a finished
sub-env is reset in the same step, its info carries ``terminal_observation`` and
``TimeLimit.truncated``, and ``reset_infos`` holds the reset infos. For the same
seeds and actions it returns what DummyVecEnv returns (``tests/agents/test_vec_env.py``).

    venv = VecMonitor(MDEPSB3VecEnv("MDEP-v0", n_envs=8, wrappers=[...]))
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from mdep_env.envs.registration import ENV_IDS
from mdep_env.envs.vector import MDEPVectorEnv

__all__ = ["MDEPSB3VecEnv", "WrapperChain", "unbatch_infos"]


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
        name = env_id.split(":", 1)[-1]
        if name not in ENV_IDS:
            raise ValueError(f"env_id = {env_id!r} is not an MDEP id; allowed {', '.join(ENV_IDS)}")
        kwargs = {**ENV_IDS[name], **(env_kwargs or {})}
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
        classes = []
        for w in self._wrappers:
            w = getattr(w, "func", w)  # functools.partial(Monitor, ...)
            if isinstance(w, type):
                classes.append(w)
            classes.extend(cls for cls, _ in getattr(w, "classes", ()))
        wrapped = any(issubclass(c, wrapper_class) for c in classes)
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs
