"""Feedback thermostats on the ground view (model-free: no simulator at run time).

The ground-view ones read only the observation (delayed where the task delays telemetry), the clock, their own
commands and the nominal design. The cut-off of both tracks the Doppler threshold
``margin x 0.5 / sqrt(D(beta))`` at the beta the sail will have when the light now leaving
M_DE reaches it: the seen beta extrapolated over ``(t - t_seen) + q/c + dt``.

* :class:`Thermostat` - ``p = p_cause (T_target / T_peak_seen)^4``, with ``p_cause`` the command
  whose direct light produced the seen temperature (the ground sees the sail one light time late,
  and that light left one light time earlier). It ignores the recycled light already in flight.
* :class:`FeedbackHeuristic` - the privileged thermostat: the same law on the true ``info`` (the step's
  peak temperature, beta and light time), the base of the residual PPO policy and of the oracle.
* :class:`PredictiveThermostat` - a linear cavity model of the light at the sail,
  ``P(tau) = sum_k (b D^2)^k p(tau - (2k+1) q/c)`` over the bounces M_DE still reflects
  (``D^(2k) >= cut-off``), calibrated online by the seen temperature (``T^4 - T_bg^4 = g P``); each
  command is the highest power for which the model keeps every future arrival of the light
  already sent, plus this command, below ``T_target`` (the commands after it assumed dark).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.controllers.ground import GroundPolicy, GroundSetup, GroundView, Policy, cutoff_threshold, step_at
from agents.controllers.tuning import grid_search, load_tuned, save_tuned, tuning_seeds

__all__ = ["CutoffTracker", "FeedbackHeuristic", "PredictiveThermostat", "Thermostat", "limit_rise", "seen_power", "tune"]

T_BG_K = 3.0  # background temperature of the band model (K): negligible against T^4 at 500+ K


class CutoffTracker:
    """The tracking cut-off shared by the thermostats (also the env-side :class:`FeedbackHeuristic`) and the MPCs.

    The beta the sail will have when the light now leaving M_DE reaches it: the last beta extrapolated
    at its rate of rise over a look-ahead; the cut-off is ``margin x 0.5 / sqrt(D(beta ahead))``.
    """

    def __init__(self, margin: float) -> None:
        self.margin = float(margin)
        self._prev: tuple[float, float] | None = None

    def reset(self) -> None:
        self._prev = None

    def beta_ahead(self, t_s: float, beta: float, ahead_s: float) -> float:
        """``beta`` (at time ``t_s``, s) extrapolated ``ahead_s`` seconds at the rise rate since the last newer time."""
        rate = 0.0
        if self._prev is not None and t_s > self._prev[0] + 1e-9:
            rate = max(0.0, (beta - self._prev[1]) / (t_s - self._prev[0]))
        if self._prev is None or t_s > self._prev[0] + 1e-9:
            self._prev = (t_s, beta)
        return beta + rate * ahead_s

    def cutoff(self, view: GroundView, dt: float) -> float:
        """The cut-off for a ground view: the seen beta extrapolated over ``(t - t_seen) + q/c + dt``."""
        ahead = (view.t_s - view.t_seen_s) + view.light_time_seen_s + dt
        return self.margin * cutoff_threshold(self.beta_ahead(view.t_seen_s, view.beta_seen, ahead))




def seen_power(p_cause: float, T_target_K: float, T_seen_K: float, p_min: float) -> float:
    """The thermostat law, ``p_cause (T_target / T_seen)^4`` clipped to [p_min, 1].

    ``T^4`` scales with the absorbed power, so the power that produced the seen temperature, scaled by
    the fourth power of the temperature ratio, would bring the sail to ``T_target``. Taken from the
    command that caused the measurement, not the last one, the commands in flight do not compound.
    """
    return float(np.clip(p_cause * (T_target_K / T_seen_K) ** 4, p_min, 1.0))


def limit_rise(p: float, last: float, max_rise: float, p_min: float) -> float:
    """``p`` capped at ``max_rise`` times the last command (and never below ``p_min`` by the cap)."""
    return min(p, max(max_rise * last, p_min))


def _launch_power(setup: GroundSetup) -> float:
    return float(setup.scenario.launch.power_fraction)


def _telemetry_ready(view: GroundView, setup: GroundSetup) -> bool:
    """Whether the seen state is past the first control interval (real samples, not the launch row)."""
    return view.t_seen_s >= setup.control_interval_s - 1e-9


class Thermostat(GroundPolicy):
    """Power thermostat on the seen peak temperature, corrected for the round-trip latency.

    Parameters
    ----------
    target : float
        Set point, x T_limit.
    margin : float
        Cut-off over the Doppler threshold.
    p_blind : float
        Power while no usable temperature has been seen (the first round trip).
    max_rise : float
        Largest rise of the command per step (x).
    p_min : float
        Lowest command once telemetry arrives.
    """

    name = "thermostat"

    def __init__(
        self,
        target: float = 0.97,
        margin: float = 1.005,
        p_blind: float = 0.3,
        max_rise: float = 1.5,
        p_min: float = 0.02,
    ) -> None:
        super().__init__()
        self.target, self.p_blind, self.max_rise, self.p_min = (
            float(target),
            float(p_blind),
            float(max_rise),
            float(p_min),
        )
        self._cut = CutoffTracker(margin)

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self._cut.reset()

    def controls(self, view: GroundView) -> dict[str, float]:
        st = self.setup
        last = view.commands[-1][1]["power_fraction"] if view.commands else None
        if st.T_limit_K is None:
            p = 1.0
        elif not _telemetry_ready(view, st) or not view.T_peak_seen_K > T_BG_K:
            p = self.p_blind
        else:
            # the seen step's light left the ground one light time before the seen sail time
            t_cause = view.t_seen_s + 0.5 * st.control_interval_s - view.light_time_seen_s
            p_cause = view.command_at(t_cause, default=_launch_power(st))
            if p_cause < 1e-3:
                p = self.p_blind
            else:
                p = seen_power(p_cause, self.target * st.T_limit_K, view.T_peak_seen_K, self.p_min)
        if last is not None:
            p = limit_rise(p, last, self.max_rise, self.p_min)
        return {
            "power_fraction": float(np.clip(p, 0.0, 1.0)),
            "cutoff_ratio": self._cut.cutoff(view, st.control_interval_s),
        }


class PredictiveThermostat(GroundPolicy):
    """Thermostat that predicts the recycled light still to come (a linear cavity model, no simulator).

    Parameters
    ----------
    target : float
        Set point, x T_limit, for every predicted arrival.
    margin : float
        Cut-off over the Doppler threshold.
    g_prior : float
        Calibration ``(T^4 - T_bg^4) / P_model`` (K^4 per unit of power fraction) before telemetry
        (about 2.4e17 x A for these sails); tuned per task.
    bounces : int
        Bounces the model follows.
    memory : int
        The calibration is the largest of the last ``memory`` estimates (conservative).
    """

    name = "predictive_thermostat"

    def __init__(
        self, target: float = 0.97, margin: float = 1.005, g_prior: float = 2.5e12, bounces: int = 40, memory: int = 4
    ) -> None:
        super().__init__()
        self.target, self.g_prior, self.bounces, self.memory = float(target), float(g_prior), int(bounces), int(memory)
        self._cut = CutoffTracker(margin)

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self._cut.reset()
        self._g = self.g_prior
        self._gs: list[float] = []
        gm = self.setup.scenario.ground_mirror
        self._b = float(gm.fill_factor)

    def _weights(self, beta: float, cut: float) -> np.ndarray:
        b = min(max(beta, 0.0), 0.99)
        d2 = (1.0 - b) / (1.0 + b)
        k = np.arange(self.bounces)
        w = (self._b * d2) ** k
        w[d2**k < cut / 1.0 - 1e-12] = 0.0
        w[0] = 1.0
        return w

    def _power(
        self, view: GroundView, times: np.ndarray, lt: float, w: np.ndarray, extra: tuple[float, float, float] | None
    ):
        """Model light at the sail at sail times ``times`` from the commands sent (and one more)."""
        p0 = _launch_power(self.setup)
        ts = [c[0] for c in view.commands]
        ps = [c[1]["power_fraction"] for c in view.commands]
        emit = times[:, None] - (2 * np.arange(w.size) + 1)[None, :] * lt
        idx = np.searchsorted(np.asarray(ts), emit, side="right") - 1
        pv = np.where(idx >= 0, np.asarray(ps + [0.0])[np.maximum(idx, 0)] if ps else p0, self._launch_light(emit, lt, p0))
        if extra is not None:
            t0, t1, p = extra
            pv = np.where(emit >= t0 - 1e-9, np.where(emit < t1, p, 0.0), pv)
        return pv @ w

    def _launch_light(self, emit: np.ndarray, lt: float, p0: float) -> np.ndarray | float:
        """The power of light emitted at ground times ``emit`` (s) before the first command: the launch power.

        This model takes the launch light as on for ever (a full cavity at the launch power);
        :class:`agents.controllers.shield.LaunchLightCavity` starts it one light time before t = 0.
        """
        return p0

    def controls(self, view: GroundView) -> dict[str, float]:
        st = self.setup
        dt = st.control_interval_s
        cut = self._cut.cutoff(view, dt)
        if st.T_limit_K is None:
            return {"power_fraction": 1.0, "cutoff_ratio": cut}
        lt = max(view.light_time_seen_s, 1e-6)
        w = self._weights(view.beta_seen, cut)
        if _telemetry_ready(view, st) and view.T_peak_seen_K > 100.0:
            # the seen step's peak against the model's highest light over that step; the largest
            # of the last few estimates, because the model's echo timing is approximate
            s0 = st.control_interval_s * step_at(view.t_seen_s, st.control_interval_s)
            pm = float(np.max(self._power(view, np.linspace(s0, s0 + st.control_interval_s, 6), lt, w, None)))
            if pm > 1e-3:
                self._gs.append((view.T_peak_seen_K**4 - T_BG_K**4) / pm)
                self._g = max(self._gs[-self.memory :])
        p_allowed = ((self.target * st.T_limit_K) ** 4 - T_BG_K**4) / self._g
        # future arrivals of this command's light: direct and each echo, over one interval each
        t = view.t_s
        # (2 k lt) + [0, dt/2, dt] per bounce k, as one array (bit for bit the per-bounce linspace's values)
        echoes = (2 * np.arange(min(self.bounces, 12)) * lt)[:, None] + np.array([0.0, 0.5 * dt, dt])[None, :]
        arr = t + lt + echoes.reshape(-1)
        base = self._power(view, arr, lt, w, (t, t + dt, 0.0))
        unit = self._power(view, arr, lt, w, (t, t + dt, 1.0)) - base
        room = p_allowed - base
        with np.errstate(divide="ignore", invalid="ignore"):
            lim = np.where(unit > 1e-9, room / unit, np.inf)
        p = float(np.clip(np.min(lim), 0.0, 1.0))
        return {"power_fraction": p, "cutoff_ratio": cut}


class FeedbackHeuristic(Policy):
    """Privileged thermostat on the true ``info``, with light-time compensation; cut-off tracking the Doppler threshold.

    The env-side counterpart of :class:`Thermostat` (which reads the ground view only): the
    training wrapper :class:`agents.wrappers.ResidualFeedbackWrapper` and the oracle
    (:class:`agents.controllers.oracle.ScheduleOracle`) build on it.

    Power. The step's peak temperature ``T_pk`` (info) was produced by the power that left the
    ground one light time ``q/c`` earlier, ``p_sail`` (the command history is kept). With the
    absorbed power proportional to the laser power, ``T^4`` scales with it, so the command
    ``p = p_sail (T_target / T_pk)^4`` (clipped to [p_min, 1], rises limited to ``max_rise`` per step)
    would bring the sail to ``T_target = target x T_limit``. Because each command is computed from
    the power that produced the measurement, and not from the last command, the commands in
    flight do not compound (a Smith-predictor-like correction of the latency). The first command
    (before any temperature is seen) is ``p_first``, safe for the hottest randomised sail.

    Cut-off. ``margin x 0.5 / sqrt(D(beta_arr))`` with ``beta_arr = beta + (d beta / dt) q/c``,
    the sail's beta extrapolated to when the light now leaving M_DE reaches it.
    """

    name = "feedback"

    def __init__(
        self, target: float = 0.985, margin: float = 1.005, p_first: float = 0.3, p_min: float = 0.05, max_rise: float = 1.5
    ) -> None:
        super().__init__()
        self.target = target
        self.margin = margin
        self.p_first = p_first
        self.p_min = p_min
        self.max_rise = max_rise

    def reset(self, env=None):  # the env, or its GroundSetup
        super().reset(env)
        self._hist: list[tuple[float, float]] = []  # (ground time of command, power)
        self._trend = CutoffTracker(self.margin)  # its beta trend (the margin is read from self.margin)

    def _commanded_at(self, t_ground: float) -> float:
        p = self._hist[0][1]
        for tc, pc in self._hist:
            if tc <= t_ground + 1e-9:
                p = pc
            else:
                break
        return p

    def controls(self, obs, info):
        t = self.time_of(obs, info)
        beta = self.beta_of(obs, info)
        lt = float(info.get("light_time_s") or 0.0) if info else 0.0
        tpk = info.get("T_peak_step_K") if info else None
        lim = info.get("T_limit_K") if info else None
        if not self._hist or tpk is None or lim is None or info.get("step", 0) == 0:
            p = self.p_first if lim is not None else 1.0
        else:
            # the step just ended ran from t - dt to t; its light left the ground about q/c earlier
            dt = t - self._hist[-1][0]
            p_sail = max(self._commanded_at(t - 0.5 * dt - lt), 1e-3)
            # clipping before the rise cap (as Thermostat does) gives the very same number as capping first
            p = seen_power(p_sail, self.target * lim, max(tpk, 1.0), self.p_min)
            p = limit_rise(p, self._hist[-1][1], self.max_rise, self.p_min)
        c = self.margin * cutoff_threshold(self._trend.beta_ahead(t, beta, lt))
        self._hist.append((t, p))
        return {"power_fraction": p, "cutoff_ratio": c, "focus_ratio": 1.0}

    def commit(self, power_fraction: float) -> None:
        """Record the power actually applied for the last command (when a wrapper changed it)."""
        t, _ = self._hist[-1]
        self._hist[-1] = (t, float(power_fraction))


def tune(env_id: str, kind: str = "thermostat", verbose: bool = False) -> dict[str, Any]:
    """Grid-search a thermostat's set point (and blind power / prior) on the tuning seeds."""
    seeds = tuning_seeds(env_id)
    if kind == "thermostat":
        grid = [{"target": t, "p_blind": pb, "max_rise": 1.5} for t in (0.7, 0.8, 0.9, 0.97) for pb in (0.05, 0.15, 0.3)]
        out = grid_search(env_id, Thermostat, grid, seeds, verbose)
    else:
        grid = [{"target": t, "g_prior": g} for t in (0.8, 0.88, 0.93, 0.98) for g in (1.0e12, 3.0e12, 1.0e13)]
        out = grid_search(env_id, PredictiveThermostat, grid, seeds, verbose)
    save_tuned(env_id, kind, out)
    return out


def tuned(env_id: str, kind: str = "thermostat") -> GroundPolicy:
    """The tuned thermostat of a task (tuned now if the cache has none)."""
    d = load_tuned(env_id).get(kind) or tune(env_id, kind)
    kw = {k: v for k, v in d["best"].items() if k != "safe_delta_v_mean"}
    pol = Thermostat(**kw) if kind == "thermostat" else PredictiveThermostat(**kw)
    return pol
