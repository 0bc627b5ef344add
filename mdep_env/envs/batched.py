"""Batched MDEP episodes: one compiled call steps N of them, in parallel over the cores, in one process.

:class:`BatchedEpisodes` holds N independent episodes (*slots*). Each slot is a real
:class:`~mdep_env.envs.mdep.MDEPEnv` (its scenario draw, ``np_random`` stream, telemetry delay
and history), which resets it: a reset is once per episode and stays the readable Python. A step
of every slot is compiled code, :func:`mdep_env.envs.batched_kernel.step_slots` (MDEPEnv.step
transcribed; one thread per core steps a part of the slots, without the GIL); Python then only
builds the info dicts. Every slot is bit for bit the single env with the same seed and actions
(``tests/envs/test_batched.py``).

Two faces use it: :class:`MDEPBatchedVectorEnv` here (Gymnasium's ``VectorEnv``, what
``gymnasium.make_vec("MDEP-v0", num_envs=N)`` builds) and ``agents.vec_env.MDEPBatchedVecEnv``
(SB3's ``VecEnv``, the training path).

    venv = gymnasium.make_vec("MDEP-Delayed-v0", num_envs=64)    # autoreset NextStep
    obs, info = venv.reset(seed=0)
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mdep_env.core.constants import C_M_S
from mdep_env.envs import batched_kernel as BK
from mdep_env.envs.mdep import MDEPEnv, _ledger_dict
from mdep_env.envs.vector import MDEPVectorEnv
from mdep_env.physics import kernel as K
from mdep_env.physics.first_compile import compile_notice

__all__ = ["BatchedEpisodes", "MDEPBatchedVectorEnv", "SlotEnv", "make_vector_env", "merge_infos"]

_FIELDS = {"f1": BK.F1, "f2": BK.F2, "f3": BK.F3, "i1": BK.I1}
_ORDER = BK.F1 + BK.F2 + BK.F3 + BK.I1  # point_slot's array arguments


class BatchedEpisodes:
    """N independent MDEP episodes stepped together (no autoreset: the faces decide when a slot resets).

    Parameters
    ----------
    num_envs : int
        Number of slots.
    env_kwargs : dict
        Keyword arguments of :class:`MDEPEnv` (every slot the same).
    threads : int, optional
        Threads stepping the slots, the calling one included (default: one per core, at most
        ``NUMBA_NUM_THREADS``; on a machine whose cores are busy with other jobs 1 measured faster).
    """

    def __init__(self, num_envs: int, env_kwargs: dict[str, Any], threads: int | None = None) -> None:
        if not (isinstance(num_envs, int) and num_envs >= 1):
            raise ValueError(f"num_envs = {num_envs!r} is out of range; allowed an int >= 1")
        default = min(numba.config.NUMBA_NUM_THREADS, len(os.sched_getaffinity(0)))
        if threads is None:
            threads = default
        if not (isinstance(threads, int) and 1 <= threads <= 64):
            raise ValueError(f"threads = {threads!r} is out of range; allowed an int in [1, 64] (default: {default}, "
                             "the cores or NUMBA_NUM_THREADS)")
        #: threads stepping the slots (the calling one included)
        self.threads = min(threads, num_envs)
        self._pool = ThreadPoolExecutor(self.threads - 1) if self.threads > 1 else None
        self.num_envs = n = num_envs
        self.envs = [MDEPEnv(**env_kwargs) for _ in range(n)]
        e0 = self.envs[0]
        self.observation_space = e0.observation_space
        self.action_space = e0.action_space
        self._na = e0.action_space.shape[0]
        lists = BK.new_lists(n, np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1)), np.zeros(1, np.int64))
        self._lists = dict(zip(_FIELDS, lists, strict=True))
        self._ep = np.zeros((n, BK.NE))
        self._ei = np.zeros((n, BK.NI), np.int64)
        self._out = np.zeros((n, BK.NO))
        self._obs = np.zeros((n, e0.observation_space.shape[0]), np.float32)
        self._status = np.zeros(n, np.int64)
        self._actions = np.zeros((n, self._na))
        self._live = np.zeros(n, bool)  # reset and not over
        self._loaded = np.zeros(n, bool)  # reset at least once (ep / ei hold its state)

    # ---------------------------------------------------------------- slots
    def reset_slot(self, i: int, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset slot ``i`` (MDEPEnv.reset); returns its observation and info."""
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._load(i)
        self._live[i] = True
        self._loaded[i] = True
        return obs, info

    def _load(self, i: int) -> None:
        """Point slot ``i``'s lists at its env's and simulator's arrays; copy their scalars into ep / ei."""
        env = self.envs[i]
        sim = env.simulator
        buf = sim.kernel_buffers()
        buf.update(tel=env._tel, norm=env._norm, lo=env._lo64, hi=env._hi64, last_action=env._last_action,
                   hist=env._hist)
        self._point(i, buf)
        ep, ei = self._ep[i], self._ei[i]
        ei[:] = 0
        ei[BK.I_K] = env._k
        ei[BK.I_N_STEPS] = env.n_steps
        ei[BK.I_HEARD] = env._heard
        ei[BK.I_TEL_NEXT] = env._tel_next
        ei[BK.I_DELAY] = int(env._delay)
        ei[BK.I_THERMAL] = int(env._th is not None)
        ei[BK.I_IDX_P], ei[BK.I_IDX_C], ei[BK.I_IDX_F] = env._idx_p, env._idx_c, env._idx_f
        ei[BK.I_NCTRL] = sim.control_count
        ei[BK.I_SK], ei[BK.I_GK], ei[BK.I_LEVEL] = buf["sk"], buf["gk"], buf["rec_level"]
        ei[BK.I_NA] = self._na
        ei[BK.I_SPEC] = 8  # MDEPEnv's _H_SPEC: the history row's first spectrum bin
        c = env._controls
        ep[:] = (env._t_f, env._dt, env.reward_scale, env._inv_t_lim,
                 env._t_fail if env._t_fail is not None else math.nan, env._thermal_penalty, env._energy_cost,
                 env._failure_penalty, env._p0, env._accel0, env._bins_per_rad_s, env._p_lo, env._p_hi, env._c_lo,
                 env._c_hi, env._defocus, sim.cut_design_ratio, env._beta, env._t_now, 0.0,
                 c["power_fraction"], c["cutoff_ratio"], c["focus_ratio"])

    def _point(self, i: int, buf: dict[str, Any]) -> None:
        L = self._lists
        BK.point_slot(i, L["f1"], L["f2"], L["f3"], L["i1"], *(buf[name] for name in _ORDER))

    def sync(self, i: int) -> MDEPEnv:
        """Write slot ``i``'s step state back into its MDEPEnv (which can then step on its own); returns it."""
        env = self.envs[i]
        if not self._loaded[i]:
            return env
        ep, ei = self._ep[i], self._ei[i]
        env._k = int(ei[BK.I_K])
        env._heard = int(ei[BK.I_HEARD])
        env._tel_next = int(ei[BK.I_TEL_NEXT])
        env._beta = float(ep[BK.E_BETA])
        env._t_now = float(ep[BK.E_T_NOW])
        env._done = not self._live[i]
        env._controls = {"power_fraction": float(ep[BK.E_CTL_P]), "cutoff_ratio": float(ep[BK.E_CTL_C]),
                         "focus_ratio": float(ep[BK.E_CTL_F])}
        env.simulator.control_count = int(ei[BK.I_NCTRL])
        return env

    # ---------------------------------------------------------------- stepping
    def step(self, actions: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Step the slots of ``mask`` (default: all) with their rows of ``actions`` ``(num_envs, n_actions)``.

        The results are in :attr:`out` / :attr:`obs`; :meth:`info` builds a slot's info dict.
        """
        run = self._live.copy() if mask is None else np.asarray(mask, bool).copy()
        over = ~self._live if mask is None else run & ~self._live
        if over.any():
            i = int(np.flatnonzero(over)[0])
            raise RuntimeError(f"sub-env {i}: the episode is over (terminated or truncated) or was never reset; "
                               "reset it before stepping")
        self._actions[run] = self._validated(actions, run)
        stepped = run.copy()
        ei = self._ei
        ei[:, BK.I_RUN] = run
        lists = self._lists
        status = self._status
        while True:
            with compile_notice(BK.step_slots, "the batched env's step", "15-30 s"):
                self._step_parts(lists, status)
            pending = np.flatnonzero(run & (status != K.ST_DONE))
            if pending.size == 0:
                break
            run[:] = False
            for i in pending.tolist():
                self._grow(i, int(status[i]))
                run[i] = True
            ei[:, BK.I_RUN] = run
        done = (self._out[:, BK.O_TERM] + self._out[:, BK.O_TRUNC]) > 0.0
        self._live[stepped] = ~done[stepped]

    def _step_parts(self, lists: dict[str, Any], status: np.ndarray) -> None:
        """:func:`batched_kernel.step_slots` of every part, the parts on the pool's threads and this one."""
        args = (self._actions, self._ep, self._ei, lists["f1"], lists["f2"], lists["f3"], lists["i1"], self._out,
                self._obs, status)
        n = self.threads
        if self._pool is None or int(self._ei[:, BK.I_RUN].sum()) < 2:
            BK.step_slots(0, 1, *args)
            return
        futures = [self._pool.submit(BK.step_slots, part, n, *args) for part in range(1, n)]
        BK.step_slots(0, n, *args)
        for f in futures:
            f.result()

    def close(self) -> None:
        """Stop the stepping threads and close the sub-envs."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        for env in self.envs:
            env.close()

    def end(self, i: int) -> None:
        """Mark slot ``i``'s episode over (a wrapper ended it): it steps again after a reset."""
        self._live[i] = False

    def _grow(self, i: int, status: int) -> None:
        sim = self.envs[i].simulator
        if status == BK.ST_GROW_CTRL:
            sim.grow_controls()
        else:
            try:
                sim.handle_status(status)
            except FloatingPointError as exc:
                self._live[i] = False
                raise FloatingPointError(f"sub-env {i}: {exc}") from None
        buf = sim.kernel_buffers()
        env = self.envs[i]
        buf.update(tel=env._tel, norm=env._norm, lo=env._lo64, hi=env._hi64, last_action=env._last_action,
                   hist=env._hist)
        self._point(i, buf)

    def _validated(self, actions: Any, run: np.ndarray) -> np.ndarray:
        """The actions of the running slots as float64, checked (and clipped) as MDEPEnv._validate_action does."""
        a = np.asarray(actions)
        if a.shape != (self.num_envs, self._na):
            raise ValueError(f"actions have shape {a.shape}; expected ({self.num_envs}, {self._na}): one row per sub-env")
        a = a[run]
        if a.dtype.kind == "f" and np.all((a >= -1.0) & (a <= 1.0)):  # (NaN fails both)
            return a.astype(np.float64)
        return np.array([self._one(int(i), actions[i]) for i in np.flatnonzero(run)], np.float64)

    def _one(self, i: int, action: Any) -> list[float]:
        try:
            return self.envs[i]._validate_action(action)
        except ValueError as exc:
            raise ValueError(f"sub-env {i}: {exc}") from None

    # ---------------------------------------------------------------- results
    @property
    def out(self) -> np.ndarray:
        """Per-slot results of the last step, ``(num_envs, NO)`` (columns ``batched_kernel.O_*``)."""
        return self._out

    @property
    def obs(self) -> np.ndarray:
        """Per-slot observations of the last step (a view: copy before the next step)."""
        return self._obs

    def info(self, i: int, row: list[float] | None = None) -> dict[str, Any]:
        """Slot ``i``'s step info, the keys and values of MDEPEnv.step's (``row``: ``out[i].tolist()``)."""
        o = self._out[i].tolist() if row is None else row
        env = self.envs[i]
        if env._th is not None:
            t_k, t_pk = o[BK.O_TK], o[BK.O_TPK]
            t_k_out = t_k if t_k == t_k else None
            t_pk_out = t_pk if t_pk == t_pk else None
            t_peak_out = o[BK.O_TPEAK]
        else:
            t_k_out = t_pk_out = t_peak_out = None
        ep = self._ep[i]
        info: dict[str, Any] = {
            "t_s": o[BK.O_T],
            "q_m": o[BK.O_Q],
            "beta": o[BK.O_B],
            "gamma": o[BK.O_G],
            "delta_v_over_c": o[BK.O_B],
            "power_W": o[BK.O_P],
            "absorbed_power_W": o[BK.O_ABS],
            "force_N": o[BK.O_F],
            "T_K": t_k_out,
            "T_peak_step_K": t_pk_out,
            "T_peak_K": t_peak_out,
            "T_limit_K": env._t_lim,
            "T_failure_K": env._t_fail,
            "components_alive": int(o[BK.O_NALIVE]),
            "components_created": int(o[BK.O_NCREATED]),
            "light_time_s": o[BK.O_Q] / C_M_S,
            "controls": {"power_fraction": float(ep[BK.E_CTL_P]), "cutoff_ratio": float(ep[BK.E_CTL_C]),
                         "focus_ratio": float(ep[BK.E_CTL_F])},
            "clipped_actions": env._n_clipped,
            "step": int(self._ei[i, BK.I_K]),
            "reward_terms": {"velocity": o[BK.O_RV], "thermal": o[BK.O_RT], "energy": o[BK.O_RE],
                             "failure": o[BK.O_RF]},
        }
        mode = env._ledger_mode
        end = o[BK.O_TERM] > 0.0 or o[BK.O_TRUNC] > 0.0
        if mode == "step" or (mode == "end" and end):
            env.simulator.control_count = int(self._ei[i, BK.I_NCTRL])
            info["ledger"] = _ledger_dict(env.simulator.ledger())
        info["overheated"] = o[BK.O_OVERHEATED] > 0.0
        info["failed"] = o[BK.O_FAILED] > 0.0
        return info


class SlotEnv(gym.Env):
    """One slot of a :class:`BatchedEpisodes` as a Gymnasium env, for per-env wrappers over the batch.

    The batch steps every slot first; a wrapper chain around this env then calls :meth:`step`,
    which returns the slot's result. A wrapper that changes the action before passing it down
    would need the batch stepped with the new action: :meth:`step` refuses it (``ValueError``),
    and such wrappers need a per-env vector env (``agents.vec_env``'s ``dummy``).
    """

    def __init__(self, batch: BatchedEpisodes, i: int) -> None:
        self.batch = batch
        self.i = i
        self.observation_space = batch.observation_space
        self.action_space = batch.action_space
        self._result: tuple | None = None
        self._action: np.ndarray | None = None

    @property
    def unwrapped(self) -> MDEPEnv:  # wrappers reach the env's methods (controls_to_action, ...)
        return self.batch.envs[self.i]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        return self.batch.reset_slot(self.i, seed=seed, options=options)

    # attributes are the slot's MDEPEnv's (synced: the caller syncs the slot first)
    def get_wrapper_attr(self, name: str) -> Any:
        return getattr(self.unwrapped, name)

    def has_wrapper_attr(self, name: str) -> bool:
        return hasattr(self.unwrapped, name)

    def set_wrapper_attr(self, name: str, value: Any, *, force: bool = True) -> bool:
        setattr(self.unwrapped, name, value)
        return True

    def offer(self, action: np.ndarray, result: tuple) -> None:
        """The batch's result of this slot for ``action``, returned by the next :meth:`step`."""
        self._action, self._result = action, result

    def step(self, action: Any):
        if self._result is None:
            raise RuntimeError("SlotEnv.step: the batch has not stepped this slot")
        if action is not self._action and not np.array_equal(np.asarray(action, np.float32),
                                                             np.asarray(self._action, np.float32)):
            raise ValueError(
                f"a wrapper of sub-env {self.i} changed the action ({type(self).__name__} got {action!r}, the batch "
                f"stepped {self._action!r}); the batched env takes only wrappers that pass the action through "
                "(use a per-env vector env for this wrapper)"
            )
        result, self._result = self._result, None
        return result


def wrap_slots(batch: BatchedEpisodes, wrappers: Sequence[Callable[[gym.Env], gym.Env]]) -> list[gym.Env] | None:
    """Each slot as a :class:`SlotEnv` inside ``wrappers`` (applied in order); None without wrappers."""
    if not wrappers:
        return None
    out = []
    for i in range(batch.num_envs):
        env: gym.Env = SlotEnv(batch, i)
        for w in wrappers:
            env = w(env)
        if env.action_space != batch.action_space:
            raise ValueError(
                f"the wrappers of sub-env {i} change the action space ({batch.action_space} -> {env.action_space}); "
                "the batched env takes only wrappers that pass the action through (use a per-env vector env)"
            )
        out.append(env)
    return out


def merge_infos(num_envs: int, infos: Sequence[tuple[int, dict[str, Any]]]) -> dict[str, Any]:
    """Gymnasium's vector info of ``(env index, info)`` pairs: what ``VectorEnv._add_info`` builds, key by key.

    ``_add_info`` merges one env's info at a time (a few us per key and env: for 64 envs more than the
    compiled step itself); this merges one key at a time, with the same arrays (dtype from the first
    env that has the key, in env order), ``_key`` masks and nesting.
    """
    pairs = sorted(infos, key=lambda p: p[0])
    keys: dict[str, list[tuple[int, Any]]] = {}
    for i, info in pairs:
        for k, v in info.items():
            keys.setdefault(k, []).append((i, v))
    out: dict[str, Any] = {}
    for k, col in keys.items():
        idx = [i for i, _ in col]
        first = col[0][1]
        if k == "final_obs":
            array = np.full(num_envs, None, dtype=object)
            for i, v in col:
                array[i] = v
        elif isinstance(first, dict) and all(isinstance(v, dict) for _, v in col):
            array = merge_infos(num_envs, col)
        elif type(first) in (int, float, bool) or isinstance(first, np.number):
            array = np.zeros(num_envs, dtype=type(first))
            array[idx] = [v for _, v in col]
        elif isinstance(first, np.ndarray):
            array = np.zeros((num_envs, *first.shape), dtype=first.dtype)
            array[idx] = [v for _, v in col]
        else:
            array = np.full(num_envs, None, dtype=object)
            for i, v in col:
                array[i] = v
        mask = np.zeros(num_envs, dtype=np.bool_)
        mask[idx] = True
        out[k], out["_" + k] = array, mask
    return out


class MDEPBatchedVectorEnv(VectorEnv):
    """Gymnasium's vector env over :class:`BatchedEpisodes` (``gymnasium.make_vec``'s ``vector_entry_point``).

    Parameters
    ----------
    num_envs : int
        Number of sub-envs.
    autoreset_mode : AutoresetMode or str
        ``"NextStep"`` (Gymnasium's default: a finished sub-env is reset by the next ``step``, which
        returns its reset observation with reward 0) or ``"SameStep"`` (reset in the same step;
        ``info["final_obs"]`` / ``info["final_info"]`` carry the last step). Declared in ``metadata``.
    wrappers : sequence of callables
        Per-sub-env wrappers (each ``env -> env``) that pass the action through (see :class:`SlotEnv`).
    threads : int, optional
        Threads stepping the sub-envs (default: one per core).
    **env_kwargs
        Keyword arguments of :class:`MDEPEnv` (a registered id's are given by ``make_vec``).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 wrappers: Sequence[Callable[[gym.Env], gym.Env]] = (), threads: int | None = None,
                 **env_kwargs: Any) -> None:
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode = {autoreset_mode!r} is not supported; allowed 'NextStep', 'SameStep'") \
                from None
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode = 'Disabled' is not supported; allowed 'NextStep', 'SameStep'")
        if env_kwargs.get("render_mode") is not None:
            raise ValueError("render_mode: the batched env does not render; allowed None (render a single MDEPEnv)")
        self.batch = BatchedEpisodes(num_envs, env_kwargs, threads)
        self.slots = wrap_slots(self.batch, wrappers)
        self.num_envs = num_envs
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        one = self.slots[0] if self.slots else self.batch.envs[0]
        self.single_observation_space = one.observation_space
        self.single_action_space = one.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._needs_reset = np.zeros(num_envs, bool)
        self._obs = np.zeros((num_envs,) + self.single_observation_space.shape, self.single_observation_space.dtype)

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} sub-envs; allowed one per sub-env")
        infos = []
        for i in range(self.num_envs):
            o, info = self._reset_one(i, seeds[i], options)
            self._obs[i] = o
            infos.append((i, info))
        self._needs_reset[:] = False
        return self._obs.copy(), merge_infos(self.num_envs, infos)

    def _reset_one(self, i: int, seed: int | None, options: dict[str, Any] | None):
        if self.slots is not None:
            return self.slots[i].reset(seed=seed, options=options)
        return self.batch.reset_slot(i, seed=seed, options=options)

    def step(self, actions):
        b = self.batch
        n = self.num_envs
        stepping = ~self._needs_reset
        rew = np.zeros(n)
        term = np.zeros(n, bool)
        trunc = np.zeros(n, bool)
        infos: list[tuple[int, dict[str, Any]]] = []
        if stepping.any():
            b.step(actions, mask=None if stepping.all() else stepping)
            out = b.out
            rows = out.tolist()
            for i in np.flatnonzero(stepping).tolist():
                o = b.obs[i].copy()
                info = b.info(i, rows[i])
                r, te, tr = rows[i][BK.O_REWARD], rows[i][BK.O_TERM] > 0.0, rows[i][BK.O_TRUNC] > 0.0
                if self.slots is not None:
                    self._innermost(i).offer(actions[i], (o, r, te, tr, info))
                    o, r, te, tr, info = self.slots[i].step(actions[i])
                    if te or tr:
                        b.end(i)  # (a wrapper may end an episode the env goes on with)
                if self.autoreset_mode == AutoresetMode.SAME_STEP and (te or tr):
                    info = {**self._reset_info(i), "final_obs": o, "final_info": info}
                    o = self._obs[i]
                else:
                    self._obs[i] = o
                rew[i], term[i], trunc[i] = r, te, tr
                infos.append((i, info))
        for i in np.flatnonzero(self._needs_reset).tolist():
            o, info = self._reset_one(i, None, None)
            self._obs[i] = o
            infos.append((i, info))
        self._needs_reset = (term | trunc) if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(n, bool)
        return self._obs.copy(), rew, term, trunc, merge_infos(n, infos)

    def _reset_info(self, i: int) -> dict[str, Any]:
        o, info = self._reset_one(i, None, None)
        self._obs[i] = o
        return info

    def _innermost(self, i: int) -> SlotEnv:
        env = self.slots[i]
        while not isinstance(env, SlotEnv):
            env = env.env
        return env

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        out = []
        for i in range(self.num_envs):
            env = self.batch.sync(i)
            f = getattr(env, name)
            out.append(f(*args, **kwargs) if callable(f) else f)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        for env, v in zip(self.batch.envs, values, strict=True):
            setattr(env, name, v)

    def close_extras(self, **kwargs: Any) -> None:
        self.batch.close()


_PROCESS_OPTIONS = ("num_workers", "spin_us", "start_method")


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> VectorEnv:
    """The registered ids' ``vector_entry_point``: an :class:`MDEPBatchedVectorEnv` of ``num_envs`` sub-envs.

    Given a worker-process option (``num_workers``, ``spin_us``, ``start_method``) or a ``render_mode``,
    the multi-process :class:`~mdep_env.envs.vector.MDEPVectorEnv` instead (it renders, and steps any
    wrapper); the other keywords go to either as they are.
    """
    if any(k in kwargs for k in _PROCESS_OPTIONS) or kwargs.get("render_mode") is not None:
        return MDEPVectorEnv(num_envs, **kwargs)
    return MDEPBatchedVectorEnv(num_envs, **kwargs)
