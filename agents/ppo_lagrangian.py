"""PPO-Lagrangian on Stable-Baselines3's PPO: the thermal limit as a constraint, not as a reward cliff.

A constrained MDP (Altman 1999): maximise the return subject to ``E[sum_t c_t] <= d`` per episode.
PPO-Lagrangian (Ray, Achiam & Amodei 2019, the Safety Gym baselines; OmniSafe's ``PPOLag``)
solves the saddle point ``min_{lambda >= 0} max_pi J_R(pi) - lambda (J_C(pi) - d)``:

* after each rollout the multiplier takes a projected gradient step on the episodes' mean cost
  ``J_C`` (the episodes that ended in the rollout), ``lambda <- clip(lambda + lr (J_C - d), 0, lambda_max)``;
  OmniSafe steps the same loss ``-lambda (J_C - d)`` with Adam, here plain ascent so that the step
  is ``lr`` per unit of excess cost and the multiplier reaches exactly 0 once the constraint holds;
* the policy is updated by SB3's PPO on the advantage ``(A_R - lambda A_C) / (1 + lambda)``
  (OmniSafe's ``_compute_adv_surrogate``), ``A_C`` the GAE of the costs under a separate cost
  critic trained here on the cost returns. Both advantages are standardised over the rollout first
  (OmniSafe does the same), so ``lambda`` weighs them independently of ``VecNormalize``'s reward scale.

Everything else (clipping, the reward critic, the optimiser, saving) is SB3's PPO, unchanged. A warm
start (:mod:`agents.warm_start`) adds a decaying imitation pass after each update.

The cost of a step is computed from ``info`` by the training loop only: ``min(1, max(0, T_peak_step /
T_limit - cost_margin) / (1 - cost_margin))`` (0 below ``cost_margin`` of the limit, rising to 1 at the
limit and held there past it; ``T_peak_step_K`` is the true peak over the step's solver samples), plus
``failure_cost`` on the step where the sail is destroyed (``info["failed"]``: the env ends the launch
there, and without it an early destruction would end the cost too). Bounded, as Safety Gym's costs
are: an unbounded excess (tried first, docs/learning.md) gave episode costs of 200-900 from a few
destroyed sails and drove the multiplier to its cap within five updates. The cost never enters the
observation: the policy's input is the env's (wrapped) observation, nothing else.

Logged each update (SB3 logger: the progress table, progress.csv, TensorBoard): ``lagrangian/lambda``,
``lagrangian/ep_cost_mean`` (J_C), ``lagrangian/cost_limit``, ``lagrangian/episodes``,
``lagrangian/cost_value_loss``, ``lagrangian/step_cost_mean``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.utils import obs_as_tensor

from agents.warm_start import imitation_coef

__all__ = ["PPOLagrangian", "step_cost", "update_multiplier", "update_pid_multiplier"]

COST_ADV_STD_FLOOR = 1e-2
"""Floor of the cost advantages' std when standardising: a rollout without cost has A_C ~ critic noise,
which must not be blown up to unit variance."""


def step_cost(
    T_peak_step_K: float | None,
    T_limit_K: float | None,
    margin: float,
    failed: bool = False,
    failure_cost: float = 0.0,
    overheat_cost: float = 0.0,
) -> float:
    """The constraint cost of one step: ``min(1, max(0, T_peak_step / T_limit - margin) / (1 - margin))``, plus
    ``overheat_cost`` if the step's peak is past the limit (the benchmark's violation), plus ``failure_cost``
    if the sail was destroyed in it; 0 without a limit."""
    if T_peak_step_K is None or not T_limit_K:
        return 0.0
    ratio = float(T_peak_step_K) / float(T_limit_K)
    c = min(1.0, max(0.0, ratio - margin) / (1.0 - margin))
    return c + (overheat_cost if ratio > 1.0 else 0.0) + (failure_cost if failed else 0.0)


def update_multiplier(lam: float, ep_cost_mean: float, cost_limit: float, lr: float, lam_max: float | None) -> float:
    """One projected gradient-ascent step of the Lagrange multiplier on ``lambda (J_C - d)``."""
    lam = lam + lr * (ep_cost_mean - cost_limit)
    lam = max(0.0, lam)
    return min(lam, lam_max) if lam_max is not None else lam


def update_pid_multiplier(
    integral: float,
    prev_cost: float | None,
    ep_cost_mean: float,
    cost_limit: float,
    kp: float,
    ki: float,
    kd: float,
    lam_max: float | None,
    relative: bool = False,
) -> tuple[float, float]:
    """One update of the PID Lagrange multiplier (Stooke, Achiam & Abbeel 2020, "Responsive Safety in
    Reinforcement Learning by PID Lagrangian Methods", Algorithm 2; OmniSafe's ``PIDLagrangian`` without
    its EMAs and delay): ``(lambda, integral)`` after a rollout whose ended episodes cost ``ep_cost_mean``.

    Plain gradient ascent is an integral controller alone: the multiplier grows while the cost is over
    budget and comes down by only ``lr (d - J_C)`` an update once it is under, so an early excess (episode
    costs ~50 against a budget of 1 in the pilots) left it at its cap long after the policy was safe. The
    proportional term answers the present excess and vanishes with it; the integral (kept in
    ``[0, lambda_max]``: no wind-up past the cap) settles the multiplier where the cost meets the budget;
    the derivative term answers a rising cost (only rising: a falling one must not pull the multiplier
    below the integral's level)::

        delta = J_C - d
        I' = clip(I + ki delta, 0, lambda_max)
        lambda = clip(kp delta + I' + kd max(0, J_C - J_C,prev), 0, lambda_max)

    ``relative=True`` puts the relative excess ``delta = (J_C - d) / (J_C + d)`` in [-1, 1] in place of
    ``J_C - d``: the cost is at least 0 and the budget near it (1 a launch), while an excess runs to
    ~50 (round 4 of docs/learning.md), so on the absolute excess the integral winds up ~50 times faster
    than it unwinds (with an integral gain of 0.01 it was at 4.6 after 81 updates, the multiplier at its
    cap of 5 after 90, and with no cost at all it comes down by 0.01 an update); on the relative one a
    cost at 0 lowers it as fast as a cost far over budget raises it. The derivative term stays on the
    absolute rise of the cost.
    """
    delta = ep_cost_mean - cost_limit
    if relative:
        delta = delta / (ep_cost_mean + cost_limit) if ep_cost_mean + cost_limit > 0.0 else 0.0
    hi = np.inf if lam_max is None else lam_max
    integral = float(min(max(integral + ki * delta, 0.0), hi))
    rise = 0.0 if prev_cost is None else max(0.0, ep_cost_mean - prev_cost)
    return float(min(max(kp * delta + integral + kd * rise, 0.0), hi)), integral


class _CostRecorder:
    """Collects each step's cost (from ``info``) and the costs of the episodes that end, during a rollout."""

    def __init__(self, margin: float, failure_cost: float, overheat_cost: float = 0.0) -> None:
        self.margin, self.failure_cost, self.overheat_cost = margin, failure_cost, overheat_cost
        self.costs: list[np.ndarray] = []
        self.episode_costs: list[float] = []
        self.episode_overheated: list[bool] = []
        self._running: np.ndarray | None = None
        self._hot: np.ndarray | None = None

    def start_rollout(self, n_envs: int) -> None:
        self.costs = []
        self.episode_costs = []
        self.episode_overheated = []
        if self._running is None or len(self._running) != n_envs:
            self._running = np.zeros(n_envs)
            self._hot = np.zeros(n_envs, bool)

    def record(self, infos, dones) -> None:
        c = np.array(
            [
                step_cost(
                    i.get("T_peak_step_K"),
                    i.get("T_limit_K"),
                    self.margin,
                    bool(i.get("failed")),
                    self.failure_cost,
                    self.overheat_cost,
                )
                for i in infos
            ]
        )
        self.costs.append(c)
        self._running += c
        self._hot |= np.array([bool(i.get("overheated")) for i in infos])
        for k in np.flatnonzero(dones):
            self.episode_costs.append(float(self._running[k]))
            self.episode_overheated.append(bool(self._hot[k]))
            self._running[k] = 0.0
            self._hot[k] = False


class PPOLagrangian(PPO):
    """SB3 ``PPO`` with a Lagrange multiplier on a per-episode cost budget (see the module docstring).

    Parameters (besides PPO's)
    --------------------------
    cost_limit : float
        The budget ``d`` on the episode's summed cost.
    cost_margin : float
        The fraction of ``T_limit`` where the cost starts (in [0, 1)).
    failure_cost : float
        The cost of the step that destroys the sail (a launch's worth of steps at the limit by default).
    lagrangian_init, lagrangian_lr, lagrangian_max : float
        Initial multiplier, its step per unit of excess episode cost, its upper bound (None: none).
    cost_gamma, cost_gae_lambda : float
        Discount and GAE lambda of the cost advantages (None: PPO's ``gamma`` and ``gae_lambda``).
    overheat_cost : float
        Added to the cost of a step whose peak is past ``T_limit`` (a violation in the benchmark).
    pid_kp, pid_ki, pid_kd : float, optional
        Gains of the PID multiplier (:func:`update_pid_multiplier`, per unit of excess episode cost); given, they replace the
        gradient step (``lagrangian_lr`` unused), ``lagrangian_init`` is the integral's start.
    pid_relative : bool
        The PID on the relative excess ``(J_C - d) / (J_C + d)`` instead of ``J_C - d``.
    action_log_std_init : list of float, optional
        The initial log-std of each action entry (SB3's ``log_std_init`` is one number for all): exploration
        on the cut-off costs more than on the power (a cut-off below the Doppler threshold destroys the sail).
    action_mean_init : list of float, optional
        The initial bias of the action head, i.e. the starting policy's mean action in [-1, 1] (SB3 initialises
        the head's weights with gain 0.01, so the mean is this bias in every state): a cool first launch
        instead of half power, which overheats most launches (docs/learning.md, round 4).
    """

    def __init__(
        self,
        policy,
        env,
        cost_limit: float = 1.0,
        cost_margin: float = 0.97,
        failure_cost: float = 100.0,
        lagrangian_init: float = 0.0,
        lagrangian_lr: float = 0.05,
        lagrangian_max: float | None = 100.0,
        cost_gamma: float | None = None,
        cost_gae_lambda: float | None = None,
        overheat_cost: float = 0.0,
        pid_kp: float | None = None,
        pid_ki: float | None = None,
        pid_kd: float | None = None,
        pid_relative: bool = False,
        action_log_std_init: list[float] | None = None,
        action_mean_init: list[float] | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        if not 0.0 <= cost_margin < 1.0:
            raise ValueError(f"PPOLagrangian: cost_margin = {cost_margin} must be in [0, 1)")
        self.cost_limit = float(cost_limit)
        self.cost_margin = float(cost_margin)
        self.failure_cost = float(failure_cost)
        self.lagrangian_multiplier = float(lagrangian_init)
        self.lagrangian_lr = float(lagrangian_lr)
        self.lagrangian_max = None if lagrangian_max is None else float(lagrangian_max)
        self.cost_gamma = cost_gamma
        self.cost_gae_lambda = cost_gae_lambda
        self.overheat_cost = float(overheat_cost)
        # plain floats (saved in the zip's JSON, restored on resume): the gains, the integral, the last cost
        self.use_pid = any(g is not None for g in (pid_kp, pid_ki, pid_kd))
        self.pid_kp, self.pid_ki, self.pid_kd = (0.0 if g is None else float(g) for g in (pid_kp, pid_ki, pid_kd))
        self.pid_relative = bool(pid_relative)
        self.pid_integral = float(lagrangian_init)
        self.pid_prev_cost: float | None = None
        self.action_log_std_init = None if action_log_std_init is None else [float(v) for v in action_log_std_init]
        self.action_mean_init = None if action_mean_init is None else [float(v) for v in action_mean_init]
        super().__init__(policy, env, _init_setup_model=_init_setup_model, **kwargs)

    # ----------------------------------------------------------------- model and saving
    def _setup_model(self) -> None:
        super()._setup_model()
        pol = self.policy
        arch = pol.net_arch.get("vf", [64, 64]) if isinstance(pol.net_arch, dict) else list(pol.net_arch)
        layers: list[th.nn.Module] = []
        n_in = int(np.prod(self.observation_space.shape))
        for width in arch:
            layers += [th.nn.Linear(n_in, width), pol.activation_fn()]
            n_in = width
        layers.append(th.nn.Linear(n_in, 1))
        self.cost_critic = th.nn.Sequential(th.nn.Flatten(), *layers).to(self.device)
        self.cost_optimizer = th.optim.Adam(self.cost_critic.parameters(), lr=self.lr_schedule(1.0))
        self._cost_recorder = _CostRecorder(self.cost_margin, self.failure_cost, self.overheat_cost)
        n_act = int(pol.log_std.numel())
        for name, values, param in (
            ("action_log_std_init", self.action_log_std_init, pol.log_std),
            ("action_mean_init", self.action_mean_init, pol.action_net.bias),
        ):
            if values is None:
                continue
            if len(values) != n_act:
                raise ValueError(f"PPOLagrangian: {name} has {len(values)} entries; the action has {n_act}")
            with th.no_grad():
                param.copy_(th.as_tensor(values, dtype=param.dtype))

    def _excluded_save_params(self) -> list[str]:
        # the imitation reference is re-attached from the warm_start section on resume (agents.warm_start)
        return [
            *super()._excluded_save_params(),
            "cost_critic",
            "cost_optimizer",
            "_cost_recorder",
            "imitation_reference",
            "warm_start",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, other = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic", "cost_optimizer"], other

    # ----------------------------------------------------------------- rollouts and updates
    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        self._cost_recorder.start_rollout(env.num_envs)
        return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)

    def _update_info_buffer(self, infos, dones=None) -> None:
        # SB3 calls this once per env step of a rollout, with every env's info: the costs are read here
        super()._update_info_buffer(infos, dones)
        self._cost_recorder.record(infos, dones)

    def _cost_values(self, obs) -> th.Tensor:
        return self.cost_critic(obs.float()).flatten()

    def _cost_advantages(self) -> tuple[np.ndarray, np.ndarray]:
        """GAE of the rollout's costs under the cost critic; (advantages, returns), shape (n_steps, n_envs)."""
        buf = self.rollout_buffer
        costs = np.stack(self._cost_recorder.costs)  # (n_steps, n_envs)
        gamma = self.gamma if self.cost_gamma is None else float(self.cost_gamma)
        lam = self.gae_lambda if self.cost_gae_lambda is None else float(self.cost_gae_lambda)
        n, m = costs.shape
        with th.no_grad():
            obs = th.as_tensor(buf.observations.reshape(n * m, -1), device=self.device)
            values = self._cost_values(obs).cpu().numpy().reshape(n, m)
            last = self._cost_values(obs_as_tensor(self._last_obs, self.device)).cpu().numpy()
        adv = np.zeros((n, m))
        gae = np.zeros(m)
        for t in reversed(range(n)):
            # the launch ends at t_F: no cost after an episode's last step, truncated or not
            if t == n - 1:
                nonterminal, v_next = 1.0 - self._last_episode_starts.astype(float), last
            else:
                nonterminal, v_next = 1.0 - buf.episode_starts[t + 1], values[t + 1]
            delta = costs[t] + gamma * v_next * nonterminal - values[t]
            gae = delta + gamma * lam * nonterminal * gae
            adv[t] = gae
        return adv, adv + values

    def _fit_cost_critic(self, returns: np.ndarray) -> float:
        obs = th.as_tensor(self.rollout_buffer.observations.reshape(returns.size, -1), device=self.device)
        target = th.as_tensor(returns.reshape(-1), dtype=th.float32, device=self.device)
        losses = []
        for _ in range(self.n_epochs):
            perm = th.randperm(len(target), device=self.device)
            for i in range(0, len(target), self.batch_size):
                idx = perm[i : i + self.batch_size]
                loss = th.nn.functional.mse_loss(self._cost_values(obs[idx]), target[idx])
                self.cost_optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.cost_critic.parameters(), self.max_grad_norm)
                self.cost_optimizer.step()
                losses.append(loss.item())
        return float(np.mean(losses))

    def train(self) -> None:
        rec = self._cost_recorder
        if rec.episode_costs:
            jc = float(np.mean(rec.episode_costs))
            if self.use_pid:
                self.lagrangian_multiplier, self.pid_integral = update_pid_multiplier(
                    self.pid_integral, self.pid_prev_cost, jc, self.cost_limit,
                    self.pid_kp, self.pid_ki, self.pid_kd, self.lagrangian_max, self.pid_relative,
                )
                self.pid_prev_cost = jc
                self.logger.record("lagrangian/pid_integral", self.pid_integral)
            else:
                self.lagrangian_multiplier = update_multiplier(
                    self.lagrangian_multiplier, jc, self.cost_limit, self.lagrangian_lr, self.lagrangian_max
                )
            self.logger.record("lagrangian/ep_cost_mean", jc)
            self.logger.record("lagrangian/overheated_fraction", float(np.mean(rec.episode_overheated)))
        adv_c, ret_c = self._cost_advantages()
        lam = self.lagrangian_multiplier
        buf = self.rollout_buffer
        adv_r = buf.advantages
        adv_r = (adv_r - adv_r.mean()) / (adv_r.std() + 1e-8)
        adv_c = (adv_c - adv_c.mean()) / max(float(adv_c.std()), COST_ADV_STD_FLOOR)
        buf.advantages = ((adv_r - lam * adv_c) / (1.0 + lam)).astype(np.float32)
        self.logger.record("lagrangian/cost_value_loss", self._fit_cost_critic(ret_c))
        self.logger.record("lagrangian/lambda", lam)
        self.logger.record("lagrangian/cost_limit", self.cost_limit)
        self.logger.record("lagrangian/episodes", len(rec.episode_costs))
        self.logger.record("lagrangian/step_cost_mean", float(np.mean(rec.costs)))
        super().train()
        ref = getattr(self, "imitation_reference", None)
        if ref is not None:
            coef = imitation_coef(self.warm_start, self.num_timesteps)
            self.logger.record("warm_start/imitation_coef", coef)
            if coef > 0.0:
                self.logger.record("warm_start/imitation_mse", self._imitate(ref, coef, self.warm_start.imitation_epochs))

    def _imitate(self, ref, coef: float, epochs: int) -> float:
        """``epochs`` passes of ``coef |mu(s) - mu_ref(s)|^2`` over the rollout's observations; the mean squared error."""
        buf = self.rollout_buffer
        obs = th.as_tensor(buf.observations.reshape(buf.buffer_size * buf.n_envs, -1), device=self.device).float()
        with th.no_grad():
            target = ref.get_distribution(obs).distribution.mean
        self.policy.set_training_mode(True)
        errs = []
        for _ in range(epochs):
            perm = th.randperm(len(obs), device=self.device)
            for i in range(0, len(obs), self.batch_size):
                idx = perm[i : i + self.batch_size]
                mse = th.nn.functional.mse_loss(self.policy.get_distribution(obs[idx]).distribution.mean, target[idx])
                self.policy.optimizer.zero_grad()
                (coef * mse).backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
                errs.append(mse.item())
        self.policy.set_training_mode(False)
        return float(np.mean(errs)) if errs else float("nan")
