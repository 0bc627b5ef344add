"""MDEPVectorEnv: MDEP launches stepped in parallel worker processes through shared memory.

``gymnasium.make_vec("MDEP-v0", num_envs=N)`` builds this vector env (the ids'
``vector_entry_point``); ``vectorization_mode="sync"`` or ``"async"`` still gives
Gymnasium's own. It returns what :class:`gymnasium.vector.SyncVectorEnv` returns for
the same seeds, bit for bit (observations, rewards, terminations, truncations and
the info dict of arrays with its ``_key`` masks), but it is built for speed on a
few cores:

* each worker process steps a contiguous block of sub-envs and writes
  observations, rewards, flags and the numeric infos into shared memory; the
  main process exchanges one short message per worker and step;
* the infos that are the same every step (positions, speeds, temperatures, the
  controls, the reward terms: their keys and types are read off one probe step at
  start-up) travel as one float64 column each and are rebuilt as arrays with
  NumPy views; only what varies (``parameters`` and ``ledger`` at reset and at an
  episode's end, ``final_obs``/``final_info`` with ``SAME_STEP``) is pickled and
  merged with Gymnasium's own ``_add_info``.

Gymnasium's AsyncVectorEnv pickles every info dict and merges it key by key in the
main process: for this env that costs more than the physics of a step
(``benchmarks/bench_env.py`` prints both).
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import pickle
import signal
import time
import traceback
from collections.abc import Sequence
from operator import itemgetter
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mdep_env.envs.main_guard import MAIN_GUARD_HINT, check_main_guard
from mdep_env.envs.mdep import MDEPEnv

__all__ = ["InfoCodec", "MDEPVectorEnv"]

# the dtype Gymnasium's _add_info gives a batch of each scalar type, and the types it accepts per column
_DTYPES: dict[type, np.dtype | None] = {
    float: np.dtype(np.float64),
    np.float64: np.dtype(np.float64),
    int: np.dtype(np.int64),
    np.int64: np.dtype(np.int64),
    bool: np.dtype(np.bool_),
    type(None): None,  # an object array of None (np.bool_ is left out: _add_info makes an object array of it)
}
_INT_EXACT = 2**53  # ints travel in float64 columns: larger ones go the slow way
_ACCEPT: dict[np.dtype | None, frozenset[type]] = {}
for _t, _d in _DTYPES.items():
    _ACCEPT[_d] = _ACCEPT.get(_d, frozenset()) | {_t}


class InfoCodec:
    """Fixed-layout transport of the info keys that every step carries.

    Built from one sample step info: each top-level key whose value is a scalar
    (float, int, bool, None) or a one-level dict of scalars gets float64 columns.
    A worker :meth:`encode` s an info into a column of ``values`` (``(n_columns, num_envs)``)
    and a column of ``present`` (``(n_keys, num_envs)``); what does not fit is returned
    for pickling. The main process :meth:`decode` s the batch into Gymnasium's vector
    info layout.

    Parameters
    ----------
    sample : dict
        One step's info of a sub-env.
    """

    FULL = "full"
    """Returned by :meth:`encode` when a key of the layout has another type (the whole info is pickled)."""

    def __init__(self, sample: dict[str, Any]) -> None:
        keys: list[tuple[str, np.dtype | None, int | None, tuple[tuple[str, np.dtype | None, int], ...]]] = []
        col = 0
        for key, value in sample.items():
            if key in ("final_obs", "final_info"):
                continue
            if isinstance(value, dict):
                if type(value) is not dict or not value or any(type(v) not in _DTYPES for v in value.values()):
                    continue
                subs = []
                for sk, sv in value.items():
                    subs.append((sk, _DTYPES[type(sv)], col))
                    col += 1
                keys.append((key, None, None, tuple(subs)))
            elif type(value) in _DTYPES:
                keys.append((key, _DTYPES[type(value)], col, ()))
                col += 1
        self.keys = tuple(keys)
        self.n_keys = len(keys)
        self.n_columns = col
        self._names = frozenset(k[0] for k in keys)
        # the common case, an info with exactly the sample's keys and types, in a few C calls
        self._tops = _tuple_getter([k[0] for k in keys]) if keys else None
        self._subs = tuple(
            (frozenset(s[0] for s in k[3]), _tuple_getter([s[0] for s in k[3]])) if k[3] else None for k in keys
        )
        flat = []
        for key, _, _, subs in keys:
            if subs:
                flat.extend(type(sample[key][s[0]]) for s in subs)
            else:
                flat.append(type(sample[key]))
        self._types = tuple(flat)
        self._int_cols = tuple(j for j, t in enumerate(flat) if t is int or t is np.int64)

    def encode(self, info: dict[str, Any], i: int, values: np.ndarray, present: np.ndarray) -> Any:
        """Write ``info`` into column ``i``; return None, a dict of the keys outside the layout, or :attr:`FULL`."""
        if self._tops is not None and info.keys() == self._names:
            flat: list[Any] = []
            for v, sub in zip(self._tops(info), self._subs, strict=True):
                if sub is None:
                    flat.append(v)
                elif type(v) is dict and v.keys() == sub[0]:
                    flat.extend(sub[1](v))
                else:
                    break
            else:
                if tuple(map(type, flat)) == self._types and all(
                    -_INT_EXACT <= flat[j] <= _INT_EXACT for j in self._int_cols
                ):
                    values[:, i] = flat  # a None column gets NaN, never read
                    present[:, i] = True
                    return None
        n_found = 0
        for t, (key, dtype, col, subs) in enumerate(self.keys):
            v = info.get(key, _MISSING)
            if v is _MISSING:
                present[t, i] = False
                if subs:
                    for _, _, scol in subs:
                        values[scol, i] = 0.0
                else:
                    values[col, i] = 0.0
                continue
            present[t, i] = True
            n_found += 1
            if subs:
                if type(v) is not dict or v.keys() != self._subs[t][0]:
                    return self.FULL
                for sk, sdt, scol in subs:
                    sv = v[sk]
                    if not _fits(sv, sdt):
                        return self.FULL
                    if sdt is not None:
                        values[scol, i] = sv
            else:
                if not _fits(v, dtype):
                    return self.FULL
                if dtype is not None:
                    values[col, i] = v
        if n_found == len(info):
            return None
        return {k: v for k, v in info.items() if k not in self._names}

    def row(self, i: int, values: np.ndarray, present: np.ndarray) -> dict[str, Any]:
        """The single-env info of column ``i`` (for the ordered fallback merge)."""
        out: dict[str, Any] = {}
        for t, (key, dtype, col, subs) in enumerate(self.keys):
            if not present[t, i]:
                continue
            if subs:
                out[key] = {sk: _scalar(values[scol, i], sdt) for sk, sdt, scol in subs}
            else:
                out[key] = _scalar(values[col, i], dtype)
        return out

    def decode(self, values: np.ndarray, present: np.ndarray, num_envs: int) -> dict[str, Any]:
        """Gymnasium's vector info of the layout's keys (arrays are fresh copies; absent keys are left out)."""
        vals = values.copy()
        pres = present.copy()
        any_present = pres.any(axis=1)
        infos: dict[str, Any] = {}
        for t, (key, dtype, col, subs) in enumerate(self.keys):
            if not any_present[t]:
                continue
            mask = pres[t]
            if subs:
                sub: dict[str, Any] = {}
                for sk, sdt, scol in subs:
                    sub[sk] = _column(vals, scol, sdt, num_envs)
                    sub["_" + sk] = mask.copy()
                infos[key] = sub
            else:
                infos[key] = _column(vals, col, dtype, num_envs)
            infos["_" + key] = mask
        return infos


_MISSING = object()


def _fits(value: Any, dtype: np.dtype | None) -> bool:
    """Whether ``value`` travels exactly in a float64 column batched as ``dtype``."""
    if type(value) not in _ACCEPT[dtype]:
        return False
    return dtype is None or dtype.kind != "i" or abs(value) <= _INT_EXACT


def _tuple_getter(keys: list[str]):
    """``itemgetter`` that returns a tuple for one key too."""
    if len(keys) == 1:
        k = keys[0]
        return lambda d: (d[k],)
    return itemgetter(*keys)


def _scalar(x: float, dtype: np.dtype | None) -> Any:
    if dtype is None:
        return None
    if dtype.kind == "f":
        return float(x)
    if dtype.kind == "b":
        return bool(x)
    return int(x)


def _column(vals: np.ndarray, col: int, dtype: np.dtype | None, n: int) -> np.ndarray:
    if dtype is None:
        return np.full(n, None, dtype=object)
    if dtype.kind == "f":
        return vals[col]
    return vals[col].astype(dtype)


class _Buffers:
    """The shared-memory arrays of one vector env (created in the main process, mapped by the workers)."""

    def __init__(self, raw: dict[str, Any], shapes: dict[str, tuple[tuple[int, ...], str]]) -> None:
        self.raw = raw
        self.shapes = shapes
        for name, (shape, dt) in shapes.items():
            setattr(self, name, np.frombuffer(raw[name], dtype=dt).reshape(shape))

    @classmethod
    def create(cls, ctx, shapes: dict[str, tuple[tuple[int, ...], str]]) -> _Buffers:
        raw = {
            name: ctx.RawArray("b", max(1, int(np.prod(shape)) * np.dtype(dt).itemsize))
            for name, (shape, dt) in shapes.items()
        }
        return cls(raw, shapes)

    def __reduce__(self):
        return _Buffers, (self.raw, self.shapes)


# ---------------------------------------------------------------- sub-env blocks and workers


def _make_env(env_kwargs: dict[str, Any], wrappers: Sequence[Any]):
    env = MDEPEnv(**env_kwargs)
    for wrap in wrappers:
        env = wrap(env)
    return env


class _Block:
    """Sub-envs ``lo..hi-1`` and the code that steps them into the shared buffers (in a worker or inline)."""

    def __init__(self, w: int, lo: int, hi: int, make: tuple, buffers: _Buffers, codec: InfoCodec, mode) -> None:
        self.w = w
        self.lo = lo
        self.envs = [_make_env(*make) for _ in range(lo, hi)]
        self.buf = buffers
        self.codec = codec
        self.next_step = mode == AutoresetMode.NEXT_STEP
        self.same_step = mode == AutoresetMode.SAME_STEP
        self.needs_reset = [False] * (hi - lo)

    def step(self) -> list | None:
        """Step every sub-env with its row of ``act``; return the infos that did not fit the layout."""
        t0 = time.perf_counter()
        try:
            return self._step()
        finally:
            self.buf.busy[self.w] = time.perf_counter() - t0

    def _step(self) -> list | None:
        b = self.buf
        act = b.act
        f32 = b.act_f32[0] == 1
        extras = None
        for j, env in enumerate(self.envs):
            i = self.lo + j
            final = None
            if self.next_step and self.needs_reset[j]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(act[i].astype(np.float32) if f32 else act[i])
                if self.same_step and (te or tr):
                    final = {"final_obs": o, "final_info": info}
                    o, info = env.reset()
            self.needs_reset[j] = te or tr
            extra = self._store(i, o, r, te, tr, info, final)
            if extra is not None:
                if extras is None:
                    extras = []
                extras.append(extra)
        return extras

    def _store(self, i: int, obs, rew: float, term: bool, trunc: bool, info: dict, final: dict | None):
        """Write sub-env ``i``'s results; return its ``(i, final, info or extra keys, full)`` to pickle, or None."""
        b = self.buf
        b.obs[i] = obs
        b.rew[i] = rew
        b.term[i] = term
        b.trunc[i] = trunc
        ex = self.codec.encode(info, i, b.values, b.present)
        if ex is None and final is None:
            return None
        return i, final, info if ex is InfoCodec.FULL else ex, ex is InfoCodec.FULL

    def reset(self, seeds: Sequence[int | None], options: dict[str, Any] | None, mask: np.ndarray) -> list:
        extras = []
        for j, env in enumerate(self.envs):
            i = self.lo + j
            if not mask[i]:
                continue
            o, info = env.reset(seed=seeds[i], options=options)
            self.needs_reset[j] = False
            extra = self._store(i, o, 0.0, False, False, info, None)
            if extra is not None:
                extras.append(extra)
        return extras

    def run(self, cmd: str, arg: Any) -> Any:
        """A command other than a step: reset, call (a method or attribute), set_attr, close."""
        if cmd == "reset":
            return self.reset(*arg)
        if cmd == "call":
            name, args, kwargs = arg
            out = []
            for env in self.envs:
                f = env.get_wrapper_attr(name)
                out.append(f(*args, **kwargs) if callable(f) else f)
            return out
        if cmd == "set_attr":
            name, vals = arg
            for j, env in enumerate(self.envs):
                env.set_wrapper_attr(name, vals[self.lo + j])
            return None
        if cmd == "close":
            for env in self.envs:
                env.close()
            return None
        raise RuntimeError(f"unknown worker command {cmd!r}")


# a worker's command code (in shared memory) and reply code
_CMD_STEP, _CMD_OTHER = 1, 2
_REPLY_OK, _REPLY_PIPE = 1, 2


def _acquire(sem, spin_s: float, alive=None, timeout_s: float | None = None) -> None:
    """Take ``sem``: poll for ``spin_s`` (a sleeping vCPU takes ~40 us to wake), then block.

    Each poll yields the core, so that a process with work (another worker, another job)
    runs first: a plain spin would take a core from the work it waits for. Raises
    EOFError when ``alive()`` turns false, TimeoutError after ``timeout_s``.
    """
    if sem.acquire(False):
        return
    if spin_s > 0.0:
        deadline = time.perf_counter() + spin_s
        while time.perf_counter() < deadline:
            if sem.acquire(False):
                return
            os.sched_yield()
    end = None if timeout_s is None else time.perf_counter() + timeout_s
    while not sem.acquire(timeout=1.0):
        if alive is not None and not alive():
            raise EOFError
        if end is not None and time.perf_counter() > end:
            raise TimeoutError


def _worker(conn, parent_conn, w: int, lo: int, hi: int, make, buffers, codec, mode, go, done, spin_s) -> None:
    """Step sub-envs ``lo..hi-1`` on command until told to close."""
    # Ctrl-C reaches the whole process group: the main process handles it (and keeps the
    # workers in step); a worker that died of it would break the vector env
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent_conn is not None:
        parent_conn.close()
    cmd, reply = buffers.cmd, buffers.reply

    def answer(status: str, payload: Any) -> None:
        # signal first, then send: a payload larger than the pipe's buffer (a rendered frame)
        # would block the send until the main process, waiting on the signal, reads it
        msg = pickle.dumps((status, payload))
        reply[w] = _REPLY_PIPE
        done.release()
        conn.send_bytes(msg)

    try:
        block = _Block(w, lo, hi, make, buffers, codec, mode)
    except Exception as exc:  # noqa: BLE001 - reported to the main process
        answer("error", _portable(exc))
        return
    reply[w] = _REPLY_OK
    done.release()
    parent = mp.parent_process()
    parent_alive = parent.is_alive if parent is not None else None
    while True:
        try:
            _acquire(go, spin_s, parent_alive)  # a main process that died without closing: exit
        except (KeyboardInterrupt, EOFError):
            return
        try:
            if cmd[w] == _CMD_STEP:
                extras = block.step()
                if extras is None:
                    reply[w] = _REPLY_OK
                    done.release()
                else:
                    answer("ok", extras)
                continue
            name, arg = pickle.loads(conn.recv_bytes())
            answer("ok", block.run(name, arg))
            if name == "close":
                return
        except Exception as exc:  # noqa: BLE001 - reported to the main process
            answer("error", _portable(exc))


def _portable(exc: BaseException) -> tuple[BaseException, str]:
    """The exception (or a RuntimeError with its text, when it does not survive pickling) and its traceback."""
    tb = traceback.format_exc()
    try:
        pickle.loads(pickle.dumps(exc))  # some exceptions pickle but do not unpickle
    except Exception:  # noqa: BLE001
        exc = RuntimeError(f"{type(exc).__name__}: {exc}")
    return exc, tb


# ---------------------------------------------------------------- the vector env


def _checked_settings(
    num_envs: Any, num_workers: Any, autoreset_mode: Any, spin_us: Any, start_method: str | None
) -> tuple[int, int, AutoresetMode, float, str]:
    """The vector env's arguments checked (one line naming the argument and what is allowed); spin in seconds."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs = {num_envs!r} is invalid; allowed an integer >= 1")
    num_envs = int(num_envs)
    if num_workers is None:
        num_workers = min(num_envs, os.cpu_count() or 1)
    if (
        isinstance(num_workers, bool)
        or not isinstance(num_workers, (int, np.integer))
        or not 1 <= num_workers <= num_envs
    ):
        raise ValueError(f"num_workers = {num_workers!r} is invalid; allowed an integer in [1, num_envs = {num_envs}]")
    try:
        mode = AutoresetMode(autoreset_mode)
    except ValueError:
        raise ValueError(
            f"autoreset_mode = {autoreset_mode!r} is invalid; allowed "
            + ", ".join(repr(m.value) for m in AutoresetMode)
        ) from None
    try:
        spin_s = float(spin_us) * 1e-6
    except (TypeError, ValueError):
        spin_s = math.nan
    if not 0.0 <= spin_s <= 1.0:
        raise ValueError(f"spin_us = {spin_us!r} is invalid; allowed [0, 1e6] microseconds")
    methods = mp.get_all_start_methods()
    if start_method is None:
        start_method = "forkserver" if "forkserver" in methods else "spawn"
    if start_method not in methods:
        raise ValueError(f"start_method = {start_method!r} is invalid; allowed {', '.join(methods)}")
    if num_workers > 1:
        check_main_guard(start_method)
    return num_envs, num_workers, mode, spin_s, start_method


class MDEPVectorEnv(VectorEnv):
    """``num_envs`` MDEP launches stepped by ``num_workers`` processes, with Gymnasium's vector API.

    The main process is one of the workers: it steps the first block of sub-envs
    itself while ``num_workers - 1`` worker processes step the others, so two
    workers keep two cores busy. Workers and main process signal each other through
    semaphores in shared memory and spin for up to ``spin_us`` before they sleep:
    on a virtual machine a sleeping core takes tens of microseconds to wake, as
    long as a fifth of a step.

    Parameters
    ----------
    num_envs : int
        Number of sub-envs (>= 1).
    num_workers : int, optional
        Processes stepping sub-envs, the main process included (1 ... num_envs;
        default ``min(num_envs, os.cpu_count())``). 1 steps every sub-env in the
        main process.
    autoreset_mode : AutoresetMode or str
        ``"NextStep"`` (default, as Gymnasium), ``"SameStep"`` or ``"Disabled"``.
    spin_us : float
        How long a worker waiting for the next step, and the main process waiting
        for the workers, poll before they sleep, in microseconds (default 2000;
        0 sleeps at once, which saves CPU between steps and costs latency).
    start_method : str, optional
        Multiprocessing start method of the workers (default ``"forkserver"`` where
        available: safe beside torch's and numba's threads; ``"fork"`` starts fastest).
    render_mode : str, optional
        ``None`` or ``"rgb_array"`` (``render()`` returns one frame per sub-env).
    wrappers : sequence of callables
        Applied in order to each sub-env (``env = wrap(env)``), in its worker: they must
        pickle (classes, ``functools.partial``; not lambdas). Actions are then checked
        against the wrapped action space.
    **env_kwargs
        The keyword arguments of :class:`~mdep_env.envs.mdep.MDEPEnv` (``scenario``,
        ``overrides``, ``randomization``, every ``env`` option), the same for every
        sub-env. They are validated in the main process before any worker starts.

    Notes
    -----
    Actions are checked in the main process before they are sent (shape, finite,
    in [-1, 1] unless ``clip_actions=True``), so a bad batch raises without moving
    any sub-env. A failure inside a sub-env is re-raised in the main process (with
    the worker's traceback as a note); the batch is then inconsistent: call
    :meth:`reset`. Scripts that create the vector env at import time need the
    ``if __name__ == "__main__":`` guard of every multiprocessing program.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        num_workers: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        spin_us: float = 2000.0,
        start_method: str | None = None,
        render_mode: str | None = None,
        wrappers: Sequence[Any] = (),
        **env_kwargs: Any,
    ) -> None:
        self.closed = True  # until the workers are up
        self._started = False  # until every worker has answered its start-up
        num_envs, num_workers, mode, spin_s, start_method = _checked_settings(
            num_envs, num_workers, autoreset_mode, spin_us, start_method
        )
        env_kwargs = dict(env_kwargs, render_mode=render_mode)
        wrappers = tuple(wrappers)
        self.num_envs = num_envs
        self.num_workers = int(num_workers)
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self._spin_s = spin_s
        self._probe(env_kwargs, wrappers)
        self._start_workers(mp.get_context(start_method), (env_kwargs, wrappers), mode, spin_s)

    def _probe(self, env_kwargs: dict[str, Any], wrappers: tuple) -> None:
        """One env in this process: it validates the keywords, gives the spaces and the info layout, and
        compiles (or loads) the kernel once before the workers load it from numba's cache."""
        probe = _make_env(env_kwargs, wrappers)
        probe.reset(seed=0)
        _, _, _, _, sample = probe.step(np.zeros(probe.action_space.shape, np.float32))
        probe.close()
        self.codec = InfoCodec(sample)
        base = probe.unwrapped
        same_actions = probe.action_space.shape == base.action_space.shape
        self.action_names = (
            base.action_names if same_actions else tuple(f"action_{j}" for j in range(probe.action_space.shape[0]))
        )
        self._clip = same_actions and bool(base.options["clip_actions"])

        self.single_observation_space = probe.observation_space
        self.single_action_space = probe.action_space
        space = probe.action_space
        if not (
            isinstance(space, spaces.Box) and np.all(space.low == -1.0) and np.all(space.high == 1.0)
        ):
            raise ValueError(f"wrappers gave the action space {space}; allowed Box(-1, 1, (n,)) only")
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        obs_space = self.single_observation_space
        if not isinstance(obs_space, spaces.Box):
            raise ValueError(f"wrappers gave the observation space {obs_space}; allowed a Box only")

    def _start_workers(self, ctx, make: tuple, mode: AutoresetMode, spin_s: float) -> None:
        """The shared buffers, the sub-env blocks, the worker processes (the main process steps block 0)."""
        num_envs, n_act = self.num_envs, self.single_action_space.shape[0]
        obs_space = self.single_observation_space
        nw = self.num_workers
        self._buf = _Buffers.create(
            ctx,
            {
                "act": ((num_envs, n_act), "f8"),
                "obs": ((num_envs, *obs_space.shape), obs_space.dtype.str),
                "rew": ((num_envs,), "f8"),
                "term": ((num_envs,), "?"),
                "trunc": ((num_envs,), "?"),
                "values": ((self.codec.n_columns, num_envs), "f8"),
                "present": ((self.codec.n_keys, num_envs), "?"),
                "cmd": ((nw,), "i4"),
                "reply": ((nw,), "i4"),
                "busy": ((nw,), "f8"),
                "act_f32": ((1,), "i4"),  # 1: the caller's actions were float32 (hand them on as such)
            },
        )
        bounds = np.linspace(0, num_envs, nw + 1).round().astype(int)
        self._blocks = [(int(bounds[w]), int(bounds[w + 1])) for w in range(nw)]
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._conns: list[Any] = [None]
        self._procs: list[Any] = [None]
        self._go: list[Any] = [None]
        self._done: list[Any] = [None]
        try:
            for w in range(1, nw):
                lo, hi = self._blocks[w]
                parent, child = ctx.Pipe(duplex=True)
                go, done = ctx.Semaphore(0), ctx.Semaphore(0)
                p = ctx.Process(
                    target=_worker,
                    name=f"MDEPVectorEnv-worker-{w}",
                    args=(child, parent, w, lo, hi, make, self._buf, self.codec, mode, go, done, spin_s),
                    daemon=True,
                )
                p.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(p)
                self._go.append(go)
                self._done.append(done)
            self._local = _Block(0, *self._blocks[0], make, self._buf, self.codec, mode)
            self.closed = False
            self._gather(range(1, nw), local=None, spin_s=0.0)  # the workers' start-up replies
            self._started = True
        except BaseException:
            self._terminate()
            raise

    # ---------------------------------------------------------------- messaging
    def _wait(self, w: int, spin_s: float, timeout_s: float | None = None) -> Any:
        """Worker ``w``'s reply to the last command: None, a payload, or a :class:`_Failure`."""
        p = self._procs[w]
        try:
            _acquire(self._done[w], spin_s, p.is_alive, timeout_s)
            if self._buf.reply[w] == _REPLY_OK:
                return None
            msg = self._conns[w].recv_bytes()
            try:
                status, payload = pickle.loads(msg)
            except Exception as exc:  # noqa: BLE001 - the protocol stays in step: every reply is read
                return _Failure(RuntimeError(f"the reply of MDEPVectorEnv worker {w} does not unpickle: {exc!r}"))
        except EOFError:
            p.join(timeout=1.0)
            code = p.exitcode
            self._terminate()
            starting = not self._started
            raise RuntimeError(
                f"MDEPVectorEnv worker {w} (sub-envs {self._blocks[w][0]}..{self._blocks[w][1] - 1}) "
                f"died (exit code {code})" + (f" while starting; if the script has no main guard, {MAIN_GUARD_HINT}"
                                              if starting else "")
            ) from None
        if status == "error":
            exc, tb = payload
            lo, hi = self._blocks[w]
            exc.add_note(f"raised in MDEPVectorEnv worker {w} (sub-envs {lo}..{hi - 1}):\n{tb}")
            return _Failure(exc)
        return payload

    def _gather(self, workers, local, spin_s: float) -> list[Any]:
        """Run ``local`` (the main process's part) while the workers run theirs; collect every reply in order."""
        replies: list[Any] = []
        interrupt: BaseException | None = None
        if local is not None:
            try:
                replies.append(local())
            except Exception as exc:  # noqa: BLE001 - raised once the workers are done
                replies.append(_Failure(exc))
            except KeyboardInterrupt as exc:
                interrupt = exc
                replies.append(None)
        for w in workers:
            while True:
                try:
                    replies.append(self._wait(w, spin_s))
                    break
                except KeyboardInterrupt as exc:
                    # read every reply before raising: an unread one would answer the next command
                    interrupt = exc
        if interrupt is not None:
            raise interrupt
        for r in replies:
            if isinstance(r, _Failure):
                raise r.exc
        return replies

    def _send(self, name: str, arg: Any) -> None:
        """Give every worker process a command other than a step."""
        msg = pickle.dumps((name, arg))
        cmd = self._buf.cmd
        for w in range(1, self.num_workers):
            cmd[w] = _CMD_OTHER
            # signal first: the worker then reads the pipe, so a message larger than its buffer
            # does not block this send
            self._go[w].release()
            try:
                self._conns[w].send_bytes(msg)
            except OSError as exc:
                self._terminate()
                raise RuntimeError(f"MDEPVectorEnv worker {w} is gone ({exc!r}); the vector env is closed") from None

    def _command(self, name: str, arg: Any) -> list[Any]:
        self._check_open()
        self._send(name, arg)
        return self._gather(range(1, self.num_workers), lambda: self._local.run(name, arg), self._spin_s)

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError("the MDEPVectorEnv is closed")

    # ---------------------------------------------------------------- Gymnasium API
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (or those of ``options["reset_mask"]``), seeding sub-env i with ``seed + i``."""
        self._check_open()
        n = self.num_envs
        if isinstance(seed, bool) or not (
            seed is None or isinstance(seed, (int, np.integer, list, tuple, np.ndarray))
        ):
            raise ValueError(f"seed = {seed!r} is invalid; allowed None, an int, or a list of num_envs = {n} ints")
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed is a list of {len(seeds)} seeds; allowed exactly num_envs = {n}")
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=np.bool_)
        elif not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
            raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},)")
        elif not mask.any():
            raise ValueError("options['reset_mask'] must select at least one sub-env")
        b = self._buf
        b.present[:, ~mask] = False
        b.values[:, ~mask] = 0.0
        replies = self._command("reset", (seeds, options or None, mask))
        self._autoreset[mask] = False
        return b.obs.copy(), self._infos(replies)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env (with ``NextStep``, those that ended on the last step reset instead)."""
        self._check_open()
        a = self._validate(actions)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            i = int(np.argmax(self._autoreset))
            raise RuntimeError(
                f"sub-env {i} ended on the last step and autoreset_mode is Disabled: "
                "reset it with reset(options={'reset_mask': ...}) before stepping"
            )
        b = self._buf
        b.act[:] = a
        b.act_f32[0] = 1 if getattr(actions, "dtype", None) == np.float32 else 0
        cmd = b.cmd
        for w in range(1, self.num_workers):
            cmd[w] = _CMD_STEP
            self._go[w].release()
        replies = self._gather(range(1, self.num_workers), self._local.step, self._spin_s)
        term = b.term.copy()
        trunc = b.trunc.copy()
        self._autoreset = term | trunc
        return b.obs.copy(), b.rew.copy(), term, trunc, self._infos(replies)

    def _validate(self, actions: Any) -> np.ndarray:
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"actions are not numeric; expected an array of shape {self.action_space.shape} in [-1, 1]"
            ) from None
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"actions have shape {a.shape}; expected {self.action_space.shape} = "
                f"(num_envs, [{', '.join(self.action_names)}]), each in [-1, 1]"
            )
        if a.min() >= -1.0 and a.max() <= 1.0:
            return a
        bad = ~np.isfinite(a)
        if bad.any():
            i, j = map(int, np.argwhere(bad)[0])
            raise ValueError(
                f"actions[{i}, {j}] ({self.action_names[j]}) = {float(a[i, j])!r} is not finite; allowed [-1, 1]"
            )
        if not self._clip:
            i, j = map(int, np.argwhere((a < -1.0) | (a > 1.0))[0])
            raise ValueError(
                f"actions[{i}, {j}] ({self.action_names[j]}) = {float(a[i, j])!r} is out of range; "
                "allowed [-1, 1] (or make the env with clip_actions=True)"
            )
        return a  # the sub-envs clip and count

    def _infos(self, replies: list[Any]) -> dict[str, Any]:
        b = self._buf
        extras = [e for r in replies if r for e in r]
        if any(full for _, _, _, full in extras):
            # a key changed type: merge every sub-env's info in order, as SyncVectorEnv does
            by_env = {i: (final, info, full) for i, final, info, full in extras}
            infos: dict[str, Any] = {}
            present = b.present
            for i in range(self.num_envs):
                if not present[:, i].any() and i not in by_env:
                    continue
                final, info, full = by_env.get(i, (None, None, False))
                if final is not None:
                    infos = self._add_info(infos, final, i)
                if not full:
                    row = self.codec.row(i, b.values, present)
                    if info:
                        row.update(info)
                    info = row
                infos = self._add_info(infos, info, i)
            return infos
        infos = self.codec.decode(b.values, b.present, self.num_envs)
        for i, final, info, _ in extras:
            if final is not None:
                infos = self._add_info(infos, final, i)
            if info:
                infos = self._add_info(infos, info, i)
        return infos

    @property
    def block_seconds(self) -> np.ndarray:
        """Wall time each worker (0: the main process) spent stepping its sub-envs in the last step, s.

        The step took at least their maximum; the difference between the maximum and the
        others is time a worker waited for the slowest block.
        """
        return self._buf.busy.copy()

    # ---------------------------------------------------------------- attributes, rendering, closing
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call a method of every sub-env (or read an attribute); one result per sub-env."""
        return tuple(x for r in self._command("call", (name, args, kwargs)) for x in r)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """An attribute of every sub-env."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set an attribute of every sub-env: one value for all, or a list of ``num_envs`` values."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr got {len(values)} values; allowed one, or exactly num_envs = {self.num_envs}")
        self._command("set_attr", (name, list(values)))

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per sub-env with ``render_mode="rgb_array"``, else None."""
        if self.render_mode != "rgb_array":
            return None
        return self.call("render")

    def close_extras(self, **kwargs: Any) -> None:
        """Close the sub-envs (waiting at most 10 s for each worker) and stop the workers."""
        try:
            self._send("close", None)
            self._local.run("close", None)
            for w in range(1, self.num_workers):
                self._wait(w, 0.0, timeout_s=10.0)
            for p in self._procs[1:]:
                p.join(timeout=5.0)
        except (OSError, RuntimeError, TimeoutError):
            pass
        finally:
            self._terminate()

    def _terminate(self) -> None:
        """Stop the workers (killing those that do not stop) and mark the vector env closed."""
        self.closed = True
        for p in getattr(self, "_procs", [])[1:]:
            if p.is_alive():
                p.terminate()
                p.join(timeout=1.0)
        for conn in getattr(self, "_conns", [])[1:]:
            conn.close()
        self._procs = self._procs[:1] if hasattr(self, "_procs") else []
        self._conns = self._conns[:1] if hasattr(self, "_conns") else []

    def __del__(self) -> None:
        if not getattr(self, "closed", True):
            self.close()

    def __repr__(self) -> str:
        return f"MDEPVectorEnv(num_envs={self.num_envs}, num_workers={self.num_workers})"


class _Failure:
    """An exception a worker reported (raised once every worker has replied)."""

    __slots__ = ("exc",)

    def __init__(self, exc: BaseException) -> None:
        self.exc = exc
