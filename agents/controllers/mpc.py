"""Model-predictive control with the Simulator as the model (model-based, not privileged).

The controller keeps its own :class:`~mdep_env.physics.cavity.Simulator` of the *nominal*
launch (the task's design values; on a task that draws q0 the q0 read from the first
telemetry, which shows the sail at launch), driven by the same commands as the real launch.
Unknowns are estimated online from telemetry: the in-band absorptance enters the heating
only (A <= 1e-5 takes a negligible share of the momentum), and the equilibrium T^4 is
proportional to it, so the ratio

    r = (T_seen^4 - T_bg^4) / (T_model(t_seen)^4 - T_bg^4)

at the seen sail time is the model's correction (the absorptance ratio on a task that draws
only A; on ``MDEP-Identify-v0`` it also absorbs the drawn mirrors and mass, which is where
identification is hard). Before any telemetry, ``r = r_prior`` (the hottest sail of the range).

Each decision forks the model twice (a copy of its state arrays) and runs both over the next
round trip plus two intervals: dark from now on, and full power for this interval then dark.
With the light at the sail linear in the commands, each future step's peak is predicted as
``T^4 = r ((1 - p) T_dark^4 + p T_full^4)`` and the command is the highest p that keeps every
predicted step below ``target x T_limit``. The cut-off tracks the seen beta as the thermostats'.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from agents.controllers.ground import GroundPolicy, GroundView
from agents.controllers.thermostat import T_BG_K, CutoffTracker
from agents.controllers.tuning import grid_search, load_tuned, save_tuned, tuning_seeds
from mdep_env.core.constants import C_M_S

__all__ = ["MPC", "BlindSafeExactMPC", "ExactModelMPC", "fork", "tune", "tuned"]

SUBSTEPS = 10  # model temperature samples per control interval (for the heating-ratio estimate)
R_MIN, R_MAX = 0.3, 30.0  # heating ratio against the nominal model: A spans 1e-6..1e-5, the mirrors +-5 %

# Simulator attributes that never change after construction (shared by a fork)
_SHARED = {"_sk", "_gk", "_th_p", "_th_c", "_par", "scenario", "_sail", "_ground", "_thermal"}


def fork(sim):
    """An independent copy of a Simulator's state (arrays copied, constant tables shared).

    ``copy.deepcopy`` also copies the scenario and the thermal table (~0.5 s here); this
    copies only what :meth:`Simulator.advance_to` and :meth:`Simulator.set_controls` write.
    """
    c = copy.copy(sim)
    for k, v in vars(sim).items():
        if k not in _SHARED and isinstance(v, np.ndarray):
            setattr(c, k, v.copy())
    return c


class MPC(GroundPolicy):
    """Simulator-based look-ahead with an online absorptance (heating) estimate.

    Parameters
    ----------
    target : float
        Highest predicted step peak, x T_limit.
    margin : float
        Cut-off over the Doppler threshold.
    r_prior : float
        Heating ratio against the nominal model before telemetry (10: A = 1e-5 on a 1e-6 model).
    memory : int
        The ratio in use is the largest of the last ``memory`` estimates, each clipped to
        [R_MIN, R_MAX].
    """

    name = "mpc"
    model_based = True
    estimate = True

    def __init__(self, target: float = 0.98, margin: float = 1.005, r_prior: float = 10.0, memory: int = 3) -> None:
        super().__init__()
        self.target, self.r_prior, self.memory = float(target), float(r_prior), int(memory)
        self._cut = CutoffTracker(margin)

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self._cut.reset()
        self._sim = None
        self._r = self.r_prior
        self._rs: list[float] = []
        self._hist: list[tuple[float, float]] = []  # (sail time, model T at the boundary)

    def _build(self, view: GroundView) -> None:
        from mdep_env.envs.mdep import MDEPEnv

        st = self.setup
        over = {}
        q0 = view.light_time_seen_s * C_M_S
        if abs(q0 / st.scenario.launch.q0_m - 1.0) > 1e-6:
            over["launch.q0_m"] = q0
        env = MDEPEnv(st.scenario, overrides=over or None, info_ledger="none")
        env.reset(seed=0)
        self._sim = env.simulator
        s = self._sim.state
        self._hist = [(s.t_s, float(s.temperature_K))]

    def _model_T(self, t: float) -> float:
        ts = [h[0] for h in self._hist]
        return float(np.interp(t, ts, [h[1] for h in self._hist]))

    def _run(self, sim, t: float, p: float, cut: float, t_end: float, dt: float) -> np.ndarray:
        sim.set_controls(ground_time_s=t, power_fraction=p, cutoff_ratio=cut, focus_ratio=1.0)
        sim.pop_peak_temperature_K()
        out = []
        tt = t
        first = True
        while tt < t_end - 1e-9:
            tt = min(t_end, tt + dt)
            sim.advance_to(tt)
            if first:
                sim.set_controls(ground_time_s=t + dt, power_fraction=0.0)
                first = False
            out.append(sim.pop_peak_temperature_K())
        return np.asarray(out)

    def controls(self, view: GroundView) -> dict[str, float]:
        st = self.setup
        dt = st.control_interval_s
        if self._sim is None:
            self._build(view)
        # the model follows the real commands up to now
        sim = self._sim
        if view.commands:
            tc, c = view.commands[-1]
            sim.set_controls(
                ground_time_s=tc,
                **{k: v for k, v in c.items() if k in ("power_fraction", "cutoff_ratio", "focus_ratio")},
            )
            # in sub-steps: the seen temperature is compared with the model's at the seen sail
            # time, anywhere inside an interval, and the temperature follows the power within ~1 s
            t0 = sim.state.t_s
            for k in range(1, SUBSTEPS + 1):
                tk = t0 + (view.t_s - t0) * k / SUBSTEPS
                if sim.state.t_s < tk - 1e-9:
                    s = sim.advance_to(tk)
                    self._hist.append((s.t_s, float(s.temperature_K)))
        cut = self._cut.cutoff(view, dt)
        if st.T_limit_K is None:
            return {"power_fraction": 1.0, "cutoff_ratio": cut}
        # heating ratio from the seen temperature against the model's at the same sail time
        if self.estimate and view.t_seen_s >= dt - 1e-9 and view.T_seen_K > 100.0:
            tm = self._model_T(view.t_seen_s)
            if tm > 100.0:
                # clipped to a physical range and the largest of the last few (conservative):
                # a seen temperature next to a dark model interval otherwise gives r ~ 0
                r = (view.T_seen_K**4 - T_BG_K**4) / (tm**4 - T_BG_K**4)
                self._rs.append(min(max(r, R_MIN), R_MAX))
                self._r = max(self._rs[-self.memory :])
        t_end = min(st.t_final_s, view.t_s + 2.0 * view.light_time_seen_s + 2.0 * dt)
        if t_end <= view.t_s + 1e-9:
            return {"power_fraction": 1.0, "cutoff_ratio": cut}
        dark = self._run(fork(sim), view.t_s, 0.0, cut, t_end, dt)
        full = self._run(fork(sim), view.t_s, 1.0, cut, t_end, dt)
        cap = ((self.target * st.T_limit_K) ** 4 - T_BG_K**4) / max(self._r, 1e-12)
        b = np.maximum(dark**4 - T_BG_K**4, 0.0)
        f = np.maximum(full**4 - T_BG_K**4, 0.0)
        room = cap - b
        gain = f - b
        if np.any(room < 0.0):
            p = 0.0
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                lim = np.where(gain > 1e-9 * cap, room / gain, np.inf)
            p = float(np.clip(np.min(lim), 0.0, 1.0))
        return {"power_fraction": p, "cutoff_ratio": cut}


def tune(env_id: str, verbose: bool = False) -> dict[str, Any]:
    """Grid over the set point on the tuning seeds."""
    grid = [{"target": t} for t in (0.8, 0.88, 0.93, 0.97)]
    out = grid_search(env_id, MPC, grid, tuning_seeds(env_id), verbose)
    save_tuned(env_id, "mpc", out)
    return out


def tuned(env_id: str) -> MPC:
    d = load_tuned(env_id).get("mpc") or tune(env_id)
    return MPC(**{k: v for k, v in d["best"].items() if k != "safe_delta_v_mean"})


class ExactModelMPC(MPC):
    """The MPC with the episode's true parameters as its model (privileged; an oracle candidate).

    Its model is a copy of the very episode (the task env reset with the episode's seed), so
    the heating ratio is exactly 1 and no estimation is needed.
    """

    name = "exact_model_mpc"
    privileged = True
    estimate = False

    def start(self, seed: int, info: dict[str, Any]) -> None:
        self._seed = int(seed)

    def _build(self, view: GroundView) -> None:
        import gymnasium as gym

        import mdep_env  # noqa: F401

        env = gym.make(self.setup.env_id, info_ledger="none").unwrapped
        env.reset(seed=self._seed)
        self._sim = env.simulator
        s = self._sim.state
        self._hist = [(s.t_s, float(s.temperature_K))]
        self._r = 1.0

    def act_privileged(self, view: GroundView, info: dict[str, Any]) -> np.ndarray:
        return self.act(view)


class BlindSafeExactMPC(ExactModelMPC):
    """The exact-model MPC, but as hot as the hottest sail of the task until the ground has seen one.

    Privileged (a distillation teacher, :mod:`agents.distill`). Until the first telemetry of the
    lit sail (seen sail time past one interval and a seen temperature above 100 K, as the MPC's
    own estimate waits for) its heating ratio is ``A_max / A``, with ``A_max`` the top of the
    task's absorptance draw: no ground controller can tell a cold sail from a hot one before that,
    and a student imitating an exact teacher there learns the teacher's average over sails,
    which overheats the hot ones. From then on the ratio is 1 (the exact episode).
    """

    name = "blind_safe_exact_mpc"

    def start(self, seed: int, info: dict[str, Any]) -> None:
        from mdep_env.envs.tasks import TASKS

        super().start(seed, info)
        draw = (TASKS[self.setup.env_id].randomization or {}).get("absorptance") if self.setup.env_id in TASKS else None
        span = draw.get("log_uniform") if isinstance(draw, dict) else draw  # {log_uniform: [lo, hi]} or [lo, hi]
        a_max = float(max(span)) if isinstance(span, (list, tuple)) and span else 0.0
        a = float((info.get("parameters") or {}).get("absorptance_in_band") or 0.0)
        self._r_blind = max(1.0, a_max / a) if a > 0.0 and a_max > 0.0 else 1.0

    def controls(self, view: GroundView) -> dict[str, float]:
        if self._sim is None:
            self._build(view)
        seen = view.t_seen_s >= self.setup.control_interval_s - 1e-9 and view.T_seen_K > 100.0
        self._r = 1.0 if seen else self._r_blind
        return super().controls(view)
