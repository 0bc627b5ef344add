"""The commands still in flight: a Markov observation for tasks whose telemetry is delayed by the light time.

With ``telemetry_delay`` the observation at ground time ``t_k`` shows the sail at sail time
``s = t_k - lt``, ``lt = q(s)/c`` (observation entry 4). A command sent from the ground at ``t_j``
reaches the sail at ``a_j = t_j + q(a_j)/c``. Because ``a -> a - q(a)/c`` increases (the sail is
slower than light), ``a_j <= s`` exactly when ``t_j <= s - q(s)/c = t_k - 2 lt``: the commands sent
after ``t_k - 2 lt`` have not yet acted on anything the ground has seen. The last observation plus
those commands is the augmented state of the delayed-MDP literature (Katsikopoulos & Engelbrecht
2003; Walsh, Nouri, Li & Littman 2009), which restores the Markov property.

Everything here is computed from the observation and the commands the agent itself sent, in the
observation's own units (the ground clock ``t / t_F`` of entry 3, the light time ``(q/c) / (0.1 t_F)``
of entry 4), so no nominal constant is needed and ``info`` is never read. The same class builds the
input in training (:class:`agents.wrappers.DelayAwareObservation`) and at run time
(:class:`agents.controllers.learned.LearnedPolicy`), so the two cannot drift apart.

Features appended to the observation, ``n_commands`` slots, newest command first:

* per slot, the command as sent (``n_actions`` entries in [-1, 1], clipped as the env clips) and its
  lead ``(t_j - (t_k - 2 lt)) / (0.1 t_F)`` (> 0: how long it has acted at the sail beyond what the
  ground has seen, in the units of entry 4); an empty slot (no such command in flight) is all zeros;
* the ground clock ``t_k / t_F`` and the fraction of slots in use.

``n_commands`` must cover the longest round trip of the task in control intervals,
``ceil(2 lt_max / dt)``; a decision with more commands in flight raises a ValueError naming it
(nothing is dropped silently).
"""

from __future__ import annotations

import numpy as np

# entry 3: the ground clock t / t_F (never delayed); entry 4: the light time of the telemetry's sail time,
# (q/c) / (0.1 t_F): the env's layout, read from its one home
from mdep_env.envs.layout import OBS_ELAPSED, OBS_LIGHT_TIME

__all__ = ["OBS_ELAPSED", "OBS_LIGHT_TIME", "InFlightCommands", "delay_aware_of", "n_features"]

LT_UNITS_PER_T_F = 10.0  # one t_F in units of entry 4 (0.1 t_F)
WRAPPER_NAME = "DelayAwareObservation"


def n_features(n_obs: int, n_actions: int, n_commands: int) -> int:
    """Length of the delay-aware input: the observation, ``n_commands`` x (action + lead), clock, fill."""
    return n_obs + n_commands * (n_actions + 1) + 2


class InFlightCommands:
    """The delay-aware input, built decision by decision from observations and the agent's own commands.

    Call :meth:`reset` at the start of an episode, :meth:`push` with each decision's observation
    (returns the input for that decision) and :meth:`sent` with the action then sent.
    """

    def __init__(self, n_commands: int, n_actions: int) -> None:
        for name, v in (("n_commands", n_commands), ("n_actions", n_actions)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"DelayAwareObservation: {name} = {v!r} must be an integer >= 1")
        self.n_commands, self.n_actions = int(n_commands), int(n_actions)
        self._sent: list[tuple[float, np.ndarray]] = []  # (ground clock t_j / t_F, action), oldest first
        self._clock: float | None = None

    def reset(self) -> None:
        self._sent.clear()
        self._clock = None

    def in_flight(self, obs: np.ndarray) -> list[tuple[float, np.ndarray]]:
        """(lead, action) of the commands sent after ``t_k - 2 lt``, newest first."""
        o = np.asarray(obs, dtype=np.float64)
        horizon = float(o[OBS_ELAPSED]) - 2.0 * float(o[OBS_LIGHT_TIME]) / LT_UNITS_PER_T_F  # (t_k - 2 lt) / t_F
        out = []
        for t_j, a in reversed(self._sent):
            if t_j <= horizon:
                break  # the older ones reached the sail before the telemetry left it too
            out.append(((t_j - horizon) * LT_UNITS_PER_T_F, a))
        return out

    def push(self, obs: np.ndarray) -> np.ndarray:
        """The input of this decision: ``obs`` followed by the in-flight buffer, the clock and the fill."""
        o = np.asarray(obs, dtype=np.float32).reshape(-1)
        flying = self.in_flight(o)
        if len(flying) > self.n_commands:
            raise ValueError(
                f"DelayAwareObservation: {len(flying)} commands in flight at t/t_F = {float(o[OBS_ELAPSED]):.4f} "
                f"(light time {float(o[OBS_LIGHT_TIME]) / LT_UNITS_PER_T_F:.4g} t_F), more than n_commands = "
                f"{self.n_commands}: raise n_commands to ceil(2 x the largest light time / control interval)"
            )
        na = self.n_actions
        buf = np.zeros((self.n_commands, na + 1), np.float32)
        for i, (lead, a) in enumerate(flying):
            buf[i, :na] = a
            buf[i, na] = lead
        self._clock = float(o[OBS_ELAPSED])
        tail = np.array([o[OBS_ELAPSED], len(flying) / self.n_commands], np.float32)
        return np.concatenate([o, buf.reshape(-1), tail])

    def sent(self, action: np.ndarray) -> None:
        """Record the command sent at the decision of the last :meth:`push` (clipped to [-1, 1] as the env does)."""
        if self._clock is None:
            raise RuntimeError("InFlightCommands.sent before push: a command has no decision time")
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)
        if len(a) != self.n_actions:
            raise ValueError(f"InFlightCommands.sent: an action of {len(a)} entries; the env has {self.n_actions}")
        self._sent.append((self._clock, a))
        self._clock = None
        if len(self._sent) > 4 * self.n_commands:  # commands this old are never in flight again
            del self._sent[: len(self._sent) - 2 * self.n_commands]


def delay_aware_of(config: dict) -> int | None:
    """``n_commands`` of a run config's ``DelayAwareObservation`` wrapper, or None without one."""
    key = next((k for k in config if k not in ("agents", "distill", "warm_start")), None)
    w = (config.get(key) or {}).get("env_wrapper") if key else None
    for item in ([w] if isinstance(w, (str, dict)) else w) or []:
        name, kw = next(iter(item.items())) if isinstance(item, dict) else (item, {})
        if str(name).rsplit(".", 1)[-1] == WRAPPER_NAME:
            return int((kw or {}).get("n_commands", 0))
    return None
