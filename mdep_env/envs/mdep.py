"""MDEPEnv: a launch controller's view of the cavity, as a Gymnasium environment.

The env is a thin layer over :class:`mdep_env.physics.cavity.Simulator`: it maps
normalised actions to ground controls, advances the simulator by one control
interval, and turns the sail's state into a normalised observation and a
reward. No physics is computed here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mdep_env.core.constants import C_M_S
from mdep_env.core.mirrors import BandMirror, Mirror, scaled_reflectance
from mdep_env.envs.config import (
    _CONTROL_FIELD,
    ACTION_NAMES,
    ENV_DEFAULTS,
    RANDOMIZATION_KEYS,
    _env_options,
    _randomization,
    check_randomization_budget,
    drawn_overrides,
    load_env_scenario,
)
from mdep_env.envs.ids import ENV_IDS
from mdep_env.envs.layout import HEAD, N_HEAD
from mdep_env.envs.observation import assemble, bin_power, normalisers
from mdep_env.physics.budget import max_reflectance
from mdep_env.physics.cavity import Simulator, kernel_compile_notice, sail_mirror
from mdep_env.scenario import SCHEMA, Scenario, ScenarioError, build_scenario, short_repr

__all__ = [
    "ACTION_NAMES",
    "ENV_DEFAULTS",
    "RANDOMIZATION_KEYS",
    "MDEPEnv",
    "load_env_scenario",
    "observation_names",
]

# scenario fields the thermal model depends on (sail area, band edges, sail optics)
_THERMAL_KEYS = {
    "sail.mass_kg",
    "sail.areal_density_kg_m2",
    "laser.wavelength_m",
    "sail.mirror",
    "sail.reflectance",
    "sail.absorptance",
    "sail.band_lo_ratio",
    "sail.band_hi_ratio",
}

# bounds of the observation head (before the spectrum bins and the last action): mdep_env.envs.layout.HEAD
_OBS_HEAD_LOW = (-5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_OBS_HEAD_HIGH = (5.0, None, 1e6, 1.0, 1e4, 1e3, 1e3, 1.0, 10.0)  # None: 1 / beta_ref
assert len(_OBS_HEAD_LOW) == len(_OBS_HEAD_HIGH) == N_HEAD  # one bound per entry of the layout


# history row layout (one row per control-interval boundary)
_H_T, _H_Q, _H_B, _H_G, _H_TK, _H_TPK, _H_P, _H_N, _H_SPEC = range(9)


# ---------------------------------------------------------------- physics set-up (through the facade)


def _thermal(s: Scenario):
    """The scenario's thermal model (``mdep_env.physics.sail_thermal``); None without a 'thermal' section."""
    if "thermal" not in s.extra:
        return None
    from mdep_env.physics.sail_thermal import thermal_for_scenario

    return thermal_for_scenario(s)


# the estimator (agents/controllers/estimator.py) imports the env's scaling by this name
_scale_reflectance = scaled_reflectance


def _registered_id(made_with: Mapping[str, Any]) -> str | None:
    """The registered id whose keyword arguments all equal these (the one with the most, so MDEP-Delayed-v0
    wins over MDEP-v0, whose only keyword is its scenario), or None. Read from the arguments, not from
    ``self.spec``: a sub-env of a vector env has no spec. A user's ``overrides`` merge over a task's
    ``task_overrides``, so the task stays that task, "with overrides"; one whose ``task_overrides`` a user
    replaced is no longer it."""
    matches = [(len(kw), env_id) for env_id, kw in ENV_IDS.items()
               if all(k in made_with and made_with[k] == v for k, v in kw.items())]
    return max(matches)[1] if matches else None


def _title(made_with: Mapping[str, Any]) -> str:
    """``MDEP-Delayed-v0``, or ``MDEP-v0 with overrides, control_interval_s`` for the arguments it does not fix."""
    env_id = _registered_id(made_with)
    if env_id is None:
        scenario = made_with["scenario"]
        return f"scenario {scenario if isinstance(scenario, str) else '(given)'}"
    extra = [k for k, v in made_with.items() if v is not None and k not in ENV_IDS[env_id]]
    return f"{env_id} with {', '.join(extra)}" if extra else env_id


# ---------------------------------------------------------------- the environment


def merged_overrides(
    task_overrides: Mapping[str, Any] | None, overrides: Mapping[str, Any] | None
) -> Mapping[str, Any] | None:
    """A registered id's own overrides with the user's on top (the user's value wins on a key).

    Gymnasium's ``make`` replaces a registered keyword by the user's, so a task registers its overrides
    as ``task_overrides`` and ``gym.make("MDEP-Delayed-v0", overrides={...})`` keeps the task's own.
    """
    if task_overrides is None:
        return overrides
    for name, value in (("task_overrides", task_overrides), ("overrides", overrides)):
        if value is not None and not isinstance(value, Mapping):
            raise ScenarioError(f"{name} must be a mapping of dotted keys, got {type(value).__name__}")
    return {**task_overrides, **(overrides or {})}


T_FINAL_KEY = "launch.t_final_s"
"""The override a reset cannot honour (the horizon sets the step count and the observation scale)."""


def _scenario_and_controls(
    scenario: str | Mapping[str, Any] | Scenario, overrides: Mapping[str, Any] | None, options: dict[str, Any]
) -> tuple[Scenario, dict[str, Any], list[str]]:
    """The env's scenario (fixed controls as its launch values), its checked options and the free controls."""
    s = load_env_scenario(scenario, overrides)
    opt = _env_options(s, options)
    # fixed controls become the scenario's launch values
    free = list(ACTION_NAMES)
    fixed_over: dict[str, Any] = {}
    for name, val in opt["fixed"].items():
        free.remove(name)
        if val is not None:
            fixed_over[_CONTROL_FIELD[name]] = val
    if s.model.diffraction != "gaussian_focus" and "focus_ratio" in free:
        free.remove("focus_ratio")
    if not free:
        raise ScenarioError("env.fixed fixes every control; allowed: at least one free control")
    moved = [n for n in ("cutoff_ratio", "focus_ratio") if n in free]
    if s.solver.merge_after > 0 and moved:
        raise ScenarioError(
            f"solver.merge_after = {s.solver.merge_after}: a lumped tail needs a fixed cut-off and focus, and "
            f"this env's actions move {' and '.join(moved)}; allowed 0 here (or fix them with env.fixed)"
        )
    if fixed_over:
        try:
            s = s.replace(fixed_over)
        except ScenarioError as exc:
            raise ScenarioError(f"env.fixed: {exc}") from None
    return s, opt, free


class MDEPEnv(gym.Env):
    r"""A laser launch of a lightsail with photon recycling (MDEP), controlled from the ground.

    ## Description

    A sail of mass ``m_S (1 + eta)`` starts at rest at distance ``q0`` from a laser
    array whose mirror M_DE recycles the light the sail reflects back. One
    episode is one launch of duration ``t_F``; each step advances the cavity
    simulator (:class:`mdep_env.physics.cavity.Simulator`, the exact
    delay-differential model) by one control interval (default ``t_F / 100``) under
    the commanded ground controls. The agent pushes as hard as it can without
    overheating the sail: the recycled light multiplies the thrust, but
    redshifted light that M_DE lets back below the sail's reflection band, and
    the in-band absorption of a strongly recycled beam, heat it.

    Latency is real: a control is set at the *present* lab time at the ground.
    A laser change reaches the sail only after the light time ``q/c`` (up to
    ~44 s, i.e. ~9 control intervals, at the end of the default launch); a
    cut-off change acts on light reflected by M_DE from then on; a focus change
    on light leaving the array or M_DE from then on.

    ## Action Space

    ``Box(-1, 1, (n,), float32)`` with ``n`` the number of free controls, in this
    order (a control fixed by the scenario is dropped):

    | control          | mapping of a in [-1, 1]                             | default range              |
    |------------------|-----------------------------------------------------|----------------------------|
    | `power_fraction` | ``lo + (a + 1)/2 (hi - lo)``: laser power / P0      | ``[0, 1]``                 |
    | `cutoff_ratio`   | ``lo + (a + 1)/2 (hi - lo)``: M_DE cut-off w_c/w_L  | ``[0.3, 1.0]``             |
    | `focus_ratio`    | ``z_f/q = 1/(1 - delta a)``: ``1 - q/z_f = delta a`` | ``delta = 4 phi d_S/d_DE`` |

    ``focus_ratio`` is an action only with ``model.diffraction: gaussian_focus``
    (otherwise the focus has no effect and is fixed). ``a = 0`` is the optimal
    focus; ``|a| = 1`` spreads the geometric spot of the array's beam to twice
    the sail's diameter (about 12 % capture in the near field).
    ``env.fixed: {control: value}`` fixes a control at a value (``null``: the
    scenario's launch value) and drops it. A NaN or out-of-bounds action raises
    ``ValueError``; with ``clip_actions=True`` out-of-bounds entries are clipped
    instead and counted in ``info["clipped_actions"]`` (NaN always raises).

    ## Observation Space

    ``Box(float32)`` of ``9 + bins + n`` entries, each of order one:

    | index | observation                 | normalisation                                          |
    |-------|-----------------------------|--------------------------------------------------------|
    | 0     | distance q                  | ``ln(q / q0) / ln(1 + c t_F / q0)`` (0 at launch, <= 1) |
    | 1     | beta                        | ``beta / beta_ref``                                    |
    | 2     | gamma                       | ``(gamma - 1) / (beta_ref^2 / 2)``                     |
    | 3     | elapsed fraction            | ``t / t_F`` (ground clock)                             |
    | 4     | light time q / c            | ``(q / c) / (0.1 t_F)``                                |
    | 5     | temperature T               | ``T / T_limit`` (0 without a thermal model)            |
    | 6     | peak T over the step        | ``T_peak / T_limit`` (0 without a thermal model)       |
    | 7     | total beam power at sail    | ``P / P_max``, ``P_max = P0 / (1 - b)``                 |
    | 8     | live components             | ``ln(1 + n) / ln 16`` (1 at 15 components)             |
    | 9..   | spectrum summary            | beam power in ``bins`` equal sail-frame frequency bins |
    |       |                             | over ``[0, w_L]``, ``/ P_max`` (they sum to entry 7)   |
    | last n| last action                 | the action applied (in [-1, 1])                        |

    ``beta_ref = min(1, 2 P0 t_F / (M c^2))`` (the nonrelativistic Delta v / c of a
    single reflection at full power, for the nominal mass). Entries are
    clipped to the Box bounds. With ``telemetry_delay=True`` entries 0-2 and
    4-9.. describe the sail as seen from the ground now: the newest solver node
    (sail time ``s``) whose light has reached the ground, ``s + q(s)/c <= t``
    (the simulator stops just before each decision's ``s``, so it is a few ms old);
    entry 6 is the highest node temperature heard since the previous decision.
    Nothing later than ``s`` enters; before the first telemetry arrives, the state
    at launch.

    ## Rewards

    ``r = reward_scale * (beta_{k+1} - beta_k)``
    ``- thermal_penalty * max(0, T_peak / T_limit - 1)``
    ``- energy_cost * E_laser / (P0 t_F)`` ``- failure_penalty * [failed]``,
    where ``T_peak`` is the highest temperature over the step (every solver sample)
    and ``E_laser`` the laser energy emitted at the ground during the step.
    ``reward_scale`` defaults to ``1 / beta_ref``. The total reward of a
    thermally safe episode (no excess over the limit, ``energy_cost = 0``) is
    therefore ``reward_scale * Delta v / c`` at the end.

    ## Starting State

    The sail at rest at ``q0`` at ``t = 0``, the moment the first light reaches
    it (the laser switched on at ``-q0/c`` with the scenario's launch controls).
    With domain randomisation (``randomization`` section, or
    ``reset(options={"randomization": {...}})``) each reset draws from
    ``self.np_random``: every mirror's reflectance (sail and M_DE fill factor,
    independently) times ``U(1-x, 1+x)`` (clipped to ``R + A <= 1``), the sail
    absorptance, ``q0`` and the payload ratio. A number ``x`` is a relative
    half-width, a pair ``[lo, hi]`` an absolute range (for reflectance: of the
    factor). ``reset(options={"overrides": {"launch.q0_m": ...}})`` sets
    scenario fields for one episode.

    ## Episode End

    Terminated when the step's peak temperature exceeds the failure temperature
    (``thermal.failure_K``). Truncated when the sail's time reaches ``t_F``.

    ## Info

    Physical values: ``t_s, q_m, beta, gamma, delta_v_over_c, power_W,
    absorbed_power_W, force_N, T_K, T_peak_step_K, T_peak_K`` (None without a
    thermal model), ``T_limit_K, T_failure_K, components_alive,
    components_created, light_time_s, controls`` (the physical controls
    applied), ``clipped_actions``, ``reward_terms``, ``overheated``, ``failed``
    and ``ledger`` (the simulator's energy ledger as a dict, in J: at reset and
    at the last step of an episode with ``info_ledger="end"``, the default; at
    every step with ``"step"``, which costs ~30-40 us a step). ``reset`` adds
    ``parameters`` (the episode's physical parameters).

    ## Arguments

    ```python
    gymnasium.make("MDEP-v0", scenario="mdep_default", overrides={"laser.power_W": 4e10},
                   control_interval_s=5.0, clip_actions=False, telemetry_delay=False)
    ```

    * ``scenario``: a name under ``configs/scenarios``, a YAML path, a dict or a Scenario.
    * ``overrides``: dotted scenario keys, also ``env.*``, ``randomization.*`` and ``thermal.*``.
    * ``task_overrides``: a registered task's own overrides (its registration sets them, e.g.
      MDEP-Delayed-v0's far launch). ``overrides`` are merged over them key by key, the user's value
      winning, so ``gymnasium.make("MDEP-Delayed-v0", overrides={"launch.t_final_s": 50.0})`` keeps
      the task's settings (Gymnasium's ``make`` would replace a registered ``overrides`` whole).
    * ``randomization``: a mapping replacing the scenario's ``randomization`` section.
    * ``render_mode``: ``None`` or ``"rgb_array"``.
    * every key of :data:`ENV_DEFAULTS` (the ``env`` section) as a keyword:
      ``control_interval_s`` (default t_F/100), ``clip_actions``, ``telemetry_delay``,
      ``spectrum_bins`` (8), ``reward_scale`` (1/beta_ref), ``thermal_penalty`` (1),
      ``failure_penalty`` (0), ``energy_cost`` (0), ``fixed``,
      ``power_fraction_range`` ([0, 1]), ``cutoff_ratio_range`` ([0.3, 1]),
      ``focus_defocus_max`` (4 phi d_S / d_DE), ``info_ledger`` ("end" | "step" | "none").

    Keywords override ``overrides``, which override the scenario's sections.
    Invalid values raise :class:`mdep_env.scenario.ScenarioError` naming the field
    and its allowed range.

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Mapping[str, Any] | Scenario = "mdep_default",
        overrides: Mapping[str, Any] | None = None,
        randomization: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        task_overrides: Mapping[str, Any] | None = None,
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is not supported; allowed None, 'rgb_array'")
        self.render_mode = render_mode
        # the rendered frame's title: the registered id these arguments build (the same in every vector env)
        self._title = _title({"scenario": scenario, "overrides": overrides, "randomization": randomization,
                              "task_overrides": task_overrides, **options})
        s, opt, free = _scenario_and_controls(scenario, merged_overrides(task_overrides, overrides), options)
        self.scenario: Scenario = s
        self.options: dict[str, Any] = opt
        self._rand = _randomization(
            randomization if randomization is not None else s.extra.get("randomization"), s
        )
        self._init_physics(s, opt)
        self._init_constants(s, opt)
        self._init_actions(s, opt, free)
        self._init_observations()
        self._init_buffers(s)

    # ---------------------------------------------------------------- set-up
    def _init_physics(self, s: Scenario, opt: dict[str, Any]) -> None:
        """The thermal model and the nominal simulator; the randomisation box checked against the solver budget."""
        # with delayed telemetry the simulator records every node: the ground sees those
        self._record = "spectrum" if opt["telemetry_delay"] else None
        # a cold cache's one line before the thermal model's kernels compile too (and its shortcuts for them)
        with kernel_compile_notice():
            self._th = _thermal(s)
            self._base_sim = self._make_sim(s, self._th, record=self._record)
        self._sim = self._base_sim
        # no reset may draw past the solver budget: the whole box of draws is checked now
        self._checked_rand: dict[str, tuple[str, float, float]] | None = None
        self._check_box(self._rand, s, "randomization")

    def _init_constants(self, s: Scenario, opt: dict[str, Any]) -> None:
        """The nominal scenario's constants: steps, scales of the observation and the reward, thermal limits."""
        self._t_f = s.launch.t_final_s
        self._dt = opt["control_interval_s"]
        self._n_steps = max(1, math.ceil(self._t_f / self._dt - 1e-9))
        self._p0 = s.laser.power_W
        gm = s.ground_mirror
        b = (
            0.0
            if gm.mirror == "none"
            else gm.fill_factor * (gm.reflectance if gm.mirror == "constant" else 1.0)
        )
        self._p_max = self._p0 / max(1.0 - b, 1e-3)
        self._beta_ref = min(1.0, 2.0 * self._p0 * self._t_f / (s.total_mass_kg * C_M_S**2))
        self._reward_scale = opt["reward_scale"] if opt["reward_scale"] is not None else 1.0 / self._beta_ref
        self._q0 = s.launch.q0_m
        self._lq = 1.0 / math.log1p(C_M_S * self._t_f / self._q0)
        self._g_ref = 0.5 * self._beta_ref**2
        self._lt_ref = 1.0 / (0.1 * self._t_f)
        self._w_l = s.omega_L_rad_s
        self._nb = opt["spectrum_bins"]
        if self._th is not None:
            self._t_lim = float(self._th.limit_K)
            self._t_fail = float(self._th.failure_K)
            self._t_bg = float(self._th.table.background_temperature_K)
        else:
            self._t_lim = self._t_fail = self._t_bg = None
        self._inv_t_lim = 1.0 / self._t_lim if self._t_lim else 0.0

    def _init_actions(self, s: Scenario, opt: dict[str, Any], free: list[str]) -> None:
        """The free controls in action order, their ranges and the action space; the options step() reads."""
        self.action_names: tuple[str, ...] = tuple(free)
        self._na = len(free)
        self._idx_p = free.index("power_fraction") if "power_fraction" in free else -1
        self._idx_c = free.index("cutoff_ratio") if "cutoff_ratio" in free else -1
        self._idx_f = free.index("focus_ratio") if "focus_ratio" in free else -1
        self._p_lo, self._p_hi = opt["power_fraction_range"]
        self._c_lo, self._c_hi = opt["cutoff_ratio_range"]
        dm = opt["focus_defocus_max"]
        if dm is None:
            dm = min(0.5, 4.0 * s.laser.truncation_phi * s.sail_diameter_m / s.laser.array_diameter_m)
        self._defocus = dm
        self._clip = opt["clip_actions"]
        # read once: step() runs ~10^6 times in a training run
        self._delay = bool(opt["telemetry_delay"])
        self._thermal_penalty = opt["thermal_penalty"]
        self._energy_cost = opt["energy_cost"]
        self._failure_penalty = opt["failure_penalty"]
        self._ledger_mode = opt["info_ledger"]
        self.action_space = spaces.Box(-1.0, 1.0, (self._na,), np.float32)

    def _init_observations(self) -> None:
        """The observation space (head, spectrum bins, last action) and its normalisers."""
        n_obs = N_HEAD + self._nb + self._na
        high_head = [1.0 / self._beta_ref if h is None else h for h in _OBS_HEAD_HIGH]
        low = np.array(list(_OBS_HEAD_LOW) + [0.0] * self._nb + [-1.0] * self._na, np.float32)
        high = np.array(high_head + [1.0] * self._nb + [1.0] * self._na, np.float32)
        self.observation_space = spaces.Box(low, high, (n_obs,), np.float32)
        self._lo64 = low.astype(np.float64)
        self._hi64 = high.astype(np.float64)
        self._norm = normalisers(self._q0, self._lq, self._beta_ref, self._g_ref, self._t_f, self._lt_ref,
                                 self._inv_t_lim, self._p_max)
        self._bins_per_rad_s = self._nb / self._w_l
        self._n_obs = n_obs

    def _init_buffers(self, s: Scenario) -> None:
        """Per-episode buffers, reused: reset clears them by resetting the counter."""
        self._hist = np.zeros((self._n_steps + 1, _H_SPEC + self._nb))
        self._tel = np.zeros(_H_SPEC + self._nb)  # the newest sail state heard at the ground (telemetry)
        self._k = 0
        self._heard = 0  # solver nodes whose telemetry has reached the ground
        self._tel_next = 1  # the next decision whose telemetry sail time the simulator stops before
        # beta' bound for the first stop: every photon reflected, the most recycled power
        self._accel0 = 2.0 * self._p_max / (s.total_mass_kg * C_M_S**2)
        self._done = True
        self._last_action = np.zeros(self._na)
        self._controls: dict[str, float] = {}
        self._n_clipped = 0
        self._beta = 0.0
        self._t_now = 0.0
        self._params: dict[str, float] = {}
        self._renderer = None

    # ---------------------------------------------------------------- set-up helpers
    def _check_box(self, rand: Mapping[str, tuple[str, float, float]], s: Scenario, where: str) -> None:
        """Refuse a randomisation any of whose draws is past the solver budget (see config.check_randomization_budget)."""
        if not rand:
            return
        th = self._th
        r_sail = max_reflectance(th.mirror) if th is not None and th.mirror is not None else None
        check_randomization_budget(s, rand, where, record=self._record, sail_reflectance=r_sail)

    @staticmethod
    def _make_sim(s: Scenario, th, sail: Mirror | None = None, record: str | None = None,
                  reuse: Simulator | None = None) -> Simulator:
        if sail is None and th is not None:
            sail = th.mirror
        return Simulator(s, record=record, thermal=th.table if th is not None else None, sail=sail, reuse=reuse)

    def _episode_sim(
        self, rand: Mapping[str, tuple[str, float, float]], overrides: Mapping[str, Any]
    ) -> Simulator:
        """The simulator of this episode: the nominal one, or a new one with drawn parameters.

        Draws, in this order and only for the keys present: sail reflectance factor,
        M_DE reflectance factor, absorptance, q0, payload ratio.
        """
        if not rand and not overrides:
            self._params = self._nominal_params(self.scenario, self._th)
            return self._base_sim
        rng = self.np_random
        s = self.scenario.replace(overrides) if overrides else self.scenario

        def draw(key: str, nominal: float) -> float:
            kind, lo, hi = rand[key]
            if kind == "log":  # absolute, ln(u) ~ U(ln lo, ln hi)
                return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
            u = float(rng.uniform(lo, hi))
            return nominal * u if kind == "rel" else u

        over: dict[str, Any] = {}
        th_over: dict[str, Any] = {}
        f_sail = f_ground = 1.0
        if "reflectance" in rand:
            f_sail = draw("reflectance", 1.0)
            f_ground = draw("reflectance", 1.0)
            over.update(drawn_overrides(s, ground_reflectance_factor=f_ground))
        if "absorptance" in rand:
            if self._th is not None and (s.extra.get("thermal") or {}).get("model", "band") == "band":
                from mdep_env.physics.sail_thermal import thermal_config
                from mdep_env.physics.thermal import SEED_ABSORPTANCE_IN_BAND, SEED_ABSORPTANCE_IN_BAND_LOW

                cfg = thermal_config(s)
                a0 = cfg["absorptance_in_band"]
                if a0 is None:
                    a0 = (
                        SEED_ABSORPTANCE_IN_BAND
                        if cfg["variant"] == "nominal"
                        else SEED_ABSORPTANCE_IN_BAND_LOW
                    )
                th_over["absorptance_in_band"] = min(1.0, max(0.0, draw("absorptance", a0)))
            else:
                over["sail.absorptance"] = min(
                    1.0 - s.sail.reflectance, max(0.0, draw("absorptance", s.sail.absorptance))
                )
        if "q0" in rand:
            over.update(drawn_overrides(s, q0_m=draw("q0", s.launch.q0_m)))
        if "payload_ratio" in rand:
            over.update(drawn_overrides(s, payload_ratio=draw("payload_ratio", s.sail.payload_ratio)))
        if over:
            s = s.replace(over)
        if th_over:
            data = s.to_dict()
            data["thermal"] = {**(data.get("thermal") or {}), **th_over}
            # only the thermal section changed: the others (the randomisation box) were checked already
            s = build_scenario(data, name=s.name, _valid_extra=frozenset(set(s.extra) - {"thermal"}))
        th = self._th
        changed = set(overrides) | set(over)
        if th is not None and (th_over or changed & _THERMAL_KEYS):
            th = _thermal(s)  # the sail's optics or area changed
        sail = None
        if "reflectance" in rand:
            base = th.mirror if (th is not None and th.mirror is not None) else sail_mirror(s)
            sail = scaled_reflectance(base, f_sail)
        self._params = self._nominal_params(s, th)
        self._params["sail_reflectance_factor"] = f_sail
        self._params["ground_reflectance_factor"] = f_ground
        try:
            # the last episode's buffers, not ~13 MB of new zeros (bit for bit the same episode:
            # tests/envs/test_determinism.py); the previous simulator is not read after a reset
            return self._make_sim(s, th, sail, record=self._record, reuse=self._sim)
        except ScenarioError as exc:  # a backstop: the box was checked when the randomisation was given
            drawn = ", ".join(f"{k} = {v:.6g}" for k, v in self._params.items() if isinstance(v, float))
            raise ScenarioError(f"the episode drawn at this reset ({drawn}) is refused: {exc}") from None

    @staticmethod
    def _nominal_params(s: Scenario, th) -> dict[str, float]:
        p = {
            "q0_m": s.launch.q0_m,
            "payload_ratio": s.sail.payload_ratio,
            "total_mass_kg": s.total_mass_kg,
            "fill_factor": s.ground_mirror.fill_factor,
            "sail_reflectance_factor": 1.0,
            "ground_reflectance_factor": 1.0,
        }
        if th is not None and th.mirror is not None and isinstance(th.mirror, BandMirror):
            p["absorptance_in_band"] = th.mirror.A_in
        elif s.sail.mirror in ("constant", "band"):
            p["absorptance_in_band"] = s.sail.absorptance
        return p

    # ---------------------------------------------------------------- action mapping
    def action_to_controls(self, action: np.ndarray) -> dict[str, float]:
        """Physical controls of a normalised action (no validation)."""
        return self._controls_of(np.asarray(action, dtype=np.float64).reshape(self._na).tolist())

    def _controls_of(self, a: list[float]) -> dict[str, float]:
        out: dict[str, float] = {}
        if self._idx_p >= 0:
            out["power_fraction"] = self._p_lo + 0.5 * (a[self._idx_p] + 1.0) * (self._p_hi - self._p_lo)
        if self._idx_c >= 0:
            out["cutoff_ratio"] = self._c_lo + 0.5 * (a[self._idx_c] + 1.0) * (self._c_hi - self._c_lo)
        if self._idx_f >= 0:
            out["focus_ratio"] = 1.0 / (1.0 - self._defocus * a[self._idx_f])
        return out

    def controls_to_action(self, controls: Mapping[str, float]) -> np.ndarray:
        """Normalised action of physical controls (clipped to [-1, 1]); missing free controls give 0."""
        a = np.zeros(self._na)
        if self._idx_p >= 0 and "power_fraction" in controls:
            a[self._idx_p] = 2.0 * (controls["power_fraction"] - self._p_lo) / (self._p_hi - self._p_lo) - 1.0
        if self._idx_c >= 0 and "cutoff_ratio" in controls:
            a[self._idx_c] = 2.0 * (controls["cutoff_ratio"] - self._c_lo) / (self._c_hi - self._c_lo) - 1.0
        if self._idx_f >= 0 and "focus_ratio" in controls:
            a[self._idx_f] = (1.0 - 1.0 / controls["focus_ratio"]) / self._defocus
        return np.clip(a, -1.0, 1.0)

    def _validate_action(self, action: Any) -> list[float]:
        """The action as Python floats in [-1, 1] (float32 entries convert exactly), or a one-line ValueError."""
        if type(action) is np.ndarray and action.shape == (self._na,) and action.dtype.kind == "f":
            # the common case, checked without numpy's reductions (a NaN fails the comparison)
            x = action.tolist()
            if all(-1.0 <= v <= 1.0 for v in x):
                return x
        expected = f"expected shape ({self._na},): [{', '.join(self.action_names)}], real numbers in [-1, 1]"
        try:
            raw = np.asarray(action)
        except (TypeError, ValueError):  # ragged nesting, or an object numpy cannot hold
            raise ValueError(f"action {short_repr(action)} is not numeric (not an array); {expected}") from None
        if raw.dtype.kind not in "iuf":  # complex, bool, strings and objects are refused, not cast
            what = {"c": "complex", "b": "boolean"}.get(raw.dtype.kind, "not numeric")
            raise ValueError(f"action {short_repr(action)} is {what} (dtype {raw.dtype}); {expected}")
        if raw.shape != (self._na,):
            raise ValueError(f"action has shape {raw.shape}; {expected}")
        a = raw.astype(np.float64, copy=False)
        lo = a.min()
        hi = a.max()
        if lo >= -1.0 and hi <= 1.0:
            return a.tolist()
        for i, x in enumerate(a):
            if not math.isfinite(x):
                raise ValueError(
                    f"action[{i}] ({self.action_names[i]}) = {float(x)!r} is not finite; allowed [-1, 1]"
                )
        if not self._clip:
            i = int(np.argmax(np.abs(a)))
            raise ValueError(
                f"action[{i}] ({self.action_names[i]}) = {float(a[i])!r} is out of range; allowed [-1, 1] "
                "(or make the env with clip_actions=True)"
            )
        self._n_clipped += int(np.count_nonzero((a < -1.0) | (a > 1.0)))
        return np.clip(a, -1.0, 1.0).tolist()

    # ---------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rand = self._rand
        overrides: dict[str, Any] = {}
        if options is not None and not isinstance(options, Mapping):
            raise ScenarioError(
                f"reset options = {short_repr(options)} must be a dict (or None) with the keys "
                "'randomization', 'overrides'"
            )
        if options:
            unknown = sorted(str(k) for k in set(options) - {"randomization", "overrides"})
            if unknown:
                raise ScenarioError(
                    f"unknown reset option(s) {short_repr(unknown)}; known: 'randomization', 'overrides'"
                )
            where = "randomization"
            if options.get("randomization") is not None:
                where = "options.randomization"
                rand = _randomization(options["randomization"], self.scenario, where)
            ov = options.get("overrides") or {}
            if not isinstance(ov, Mapping):
                raise ScenarioError(
                    f"options.overrides = {short_repr(ov)} must be a mapping of dotted scenario keys "
                    "such as 'launch.q0_m'"
                )
            for key in ov:
                sec = key.split(".", 1)[0] if isinstance(key, str) else None
                if sec not in SCHEMA:
                    raise ScenarioError(
                        f"options.overrides key {short_repr(key)} is not a scenario field; "
                        f"allowed sections {', '.join(SCHEMA)}"
                    )
            t_f = ov.get(T_FINAL_KEY, self._t_f)
            if isinstance(t_f, bool) or not isinstance(t_f, (int, float)) or float(t_f) != self._t_f:
                raise ScenarioError(
                    f"options.overrides key {T_FINAL_KEY!r} = {short_repr(t_f)} cannot change at reset: the "
                    f"episode's horizon, step count and observation scale are fixed when the env is made "
                    f"({self._t_f:g} s); pass it to gymnasium.make(..., overrides=...) instead"
                )
            overrides = dict(ov)
            if overrides:
                self._check_box(rand, self.scenario.replace(overrides), where)
            elif rand is not self._rand and rand != self._checked_rand:
                self._check_box(rand, self.scenario, where)
                self._checked_rand = rand  # a repeated options.randomization is checked once
        self._sim = self._episode_sim(rand, overrides)
        sim = self._sim
        st = sim.reset()
        self._k = 0
        self._heard = 0
        self._tel_next = 1
        self._done = False
        self._n_clipped = 0
        self._beta = st.beta
        self._t_now = st.t_s
        self._controls = sim.controls
        self._last_action[:] = self.controls_to_action(self._controls)
        row = self._hist[0]
        row[:] = 0.0
        t_bg = self._t_bg if self._t_bg is not None else math.nan
        row[_H_T], row[_H_Q], row[_H_B], row[_H_G] = st.t_s, st.q_m, st.beta, st.gamma
        row[_H_TK] = row[_H_TPK] = t_bg
        row[_H_P] = st.power_W
        row[_H_N] = st.components_alive
        row[_H_SPEC + self._nb - 1] = st.power_W  # the first light, at w_L in the resting sail's frame
        self._tel[:] = row  # the launch state: all the ground knows until q0/c
        info = self._info(st, t_bg, t_bg, None, end=False)
        info["parameters"] = dict(self._params)
        return self._observation(), info

    def step(self, action: Any):
        if self._done:
            raise RuntimeError("the episode is over (terminated or truncated); call reset() before step()")
        a = self._validate_action(action)
        ctl = self._controls_of(a)
        sim = self._sim
        sim.set_controls(ground_time_s=self._t_now, **ctl)
        k = self._k + 1
        last = k >= self._n_steps
        t_prev = self._t_now
        t_next = self._t_f if last else k * self._dt
        if self._delay:
            self._stop_before_telemetry(t_next)
        st = sim.advance_to(t_next)
        thermal = self._th is not None
        if thermal:
            t_k = st.temperature_K
            t_pk = sim.pop_peak_temperature_K()
            if not t_pk >= t_k:  # no sample recorded (NaN/-inf watch): use the node value
                t_pk = t_k
        else:
            t_k = t_pk = math.nan
        # reward
        r_v = self._reward_scale * (st.beta - self._beta)
        r_t = 0.0
        failed = False
        overheated = False
        if thermal:
            excess = t_pk * self._inv_t_lim - 1.0
            if excess > 0.0:
                overheated = True
                r_t = -self._thermal_penalty * excess
            failed = t_pk > self._t_fail
        r_e = 0.0
        if self._energy_cost > 0.0:
            e = sim.emitted_J(st.t_s) - sim.emitted_J(t_prev)
            r_e = -self._energy_cost * e / (self._p0 * self._t_f)
        r_f = -self._failure_penalty if failed else 0.0
        reward = r_v + r_t + r_e + r_f
        # book-keeping
        self._k = k
        self._beta = st.beta
        self._t_now = st.t_s
        self._last_action[:] = a
        self._controls = {**self._controls, **ctl}
        row = self._hist[k]
        row[: _H_SPEC] = (st.t_s, st.q_m, st.beta, st.gamma, t_k, t_pk, st.power_W, st.components_alive)
        spec = sim.spectrum(copy=False)
        bin_power(spec["power_W"], spec["omega_sail_rad_s"], self._bins_per_rad_s, row[_H_SPEC:])
        terminated = failed
        truncated = last and not terminated
        self._done = terminated or truncated
        info = self._info(st, t_k, t_pk, (r_v, r_t, r_e, r_f), end=self._done)
        info["overheated"] = overheated
        info["failed"] = failed
        return self._observation(), float(reward), terminated, truncated, info

    # ---------------------------------------------------------------- observation and info
    def _stop_before_telemetry(self, t_end: float) -> None:
        """Make the simulator stop just before each sail time whose light reaches the ground at a decision.

        The ground decides at ``t_m = m dt``; it has heard the sail up to the sail time
        ``s_m`` with ``s_m + q(s_m)/c = t_m``. The nodes are where the solver happens to
        stop (up to a control interval apart on a smooth stretch), so without these stops
        the newest node heard can be a whole interval old. ``s_m`` is estimated from the
        present state with q extrapolated at constant beta (beta never falls, so this is
        late by about beta' (s_m - t)^2 / 2) and moved earlier by twice that; a stop that
        still lands after ``s_m`` is not heard at ``t_m`` (the ground then sees the node
        before it). The stops only add solver nodes: the trajectory changes at the
        solver's tolerance.
        """
        sim = self._sim
        n = self._n_steps
        m = self._tel_next
        while m <= n:
            st = sim.state
            t_m = self._t_f if m == n else m * self._dt
            s_m = (t_m - st.q_m / C_M_S + st.beta * st.t_s) / (1.0 + st.beta)
            span = s_m - st.t_s
            if span > 0.0:
                accel = self._accel0 if st.t_s <= 0.0 else max(st.beta / st.t_s, 1e-300) * 4.0
                s_m -= min(accel * span * span, 0.5 * span)
            if s_m >= t_end:
                break
            if s_m > st.t_s:
                sim.advance_to(s_m)
            m += 1
        self._tel_next = m

    def _telemetry_row(self) -> np.ndarray:
        """The newest sail state the ground has received by now, in the history-row layout.

        That is the newest solver node (sail time s) with ``s + q(s)/c <= now``: nothing
        later is interpolated in. Its peak temperature is the highest node temperature
        among the nodes received since the previous decision (the node's own if none).
        Before any node arrives: the launch state.
        """
        rows, spectra = self._sim.node_records()
        r0 = self._heard
        g = rows[r0:, 0] + rows[r0:, 2] * (1.0 / C_M_S)  # when each node's telemetry reaches the ground
        n_new = int(np.searchsorted(g, self._t_now, side="right"))
        tel = self._tel
        if n_new == 0:
            if r0 > 0:
                tel[_H_TPK] = tel[_H_TK]  # nothing new heard: the newest known temperature
            return tel
        r = r0 + n_new - 1
        self._heard = r + 1
        t, _, q, beta, _, p_w, _, t_k, n_alive, n_comp = rows[r].tolist()
        t_pk = float(np.max(rows[r0 : r + 1, 7])) if self._th is not None else math.nan
        tel[: _H_SPEC] = (t, q, beta, 1.0 / math.sqrt(1.0 - beta * beta), t_k, t_pk, p_w, n_alive)
        nc = int(n_comp)
        bin_power(spectra[r, :nc, 0], spectra[r, :nc, 1], self._bins_per_rad_s, tel[_H_SPEC:])
        return tel

    def _observation(self) -> np.ndarray:
        row = self._telemetry_row() if self._delay else self._hist[self._k]
        o = np.empty(self._n_obs, np.float32)  # a new array each step: callers keep observations
        assemble(row, _H_SPEC, self._t_now, self._norm, self._last_action, self._lo64, self._hi64, o)
        return o

    def _info(self, st, t_k: float, t_pk: float, terms, end: bool) -> dict[str, Any]:
        thermal = self._th is not None
        if thermal:
            t_peak = self._sim.peak_temperature_K
            t_k_out = t_k if t_k == t_k else None
            t_pk_out = t_pk if t_pk == t_pk else None
            t_peak_out = t_peak if math.isfinite(t_peak) else t_k
        else:
            t_k_out = t_pk_out = t_peak_out = None
        info: dict[str, Any] = {
            "t_s": st.t_s,
            "q_m": st.q_m,
            "beta": st.beta,
            "gamma": st.gamma,
            "delta_v_over_c": st.beta,
            "power_W": st.power_W,
            "absorbed_power_W": st.absorbed_power_W,
            "force_N": st.force_N,
            "T_K": t_k_out,
            "T_peak_step_K": t_pk_out,
            "T_peak_K": t_peak_out,
            "T_limit_K": self._t_lim,
            "T_failure_K": self._t_fail,
            "components_alive": st.components_alive,
            "components_created": st.components_created,
            "light_time_s": st.q_m / C_M_S,
            "controls": dict(self._controls),
            "clipped_actions": self._n_clipped,
            "step": self._k,
        }
        if terms is not None:
            info["reward_terms"] = {
                "velocity": terms[0],
                "thermal": terms[1],
                "energy": terms[2],
                "failure": terms[3],
            }
        mode = self._ledger_mode
        if mode == "step" or (mode == "end" and (end or terms is None)):
            info["ledger"] = _ledger_dict(self._sim.ledger())
        return info

    # ---------------------------------------------------------------- render, pickling
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from mdep_env.envs.render import Renderer

            self._renderer = Renderer(self._title)
        spec = self._sim.spectrum()
        row = self._hist[self._k]
        status = f"t = {row[_H_T]:.1f} s   beta = {row[_H_B]:.4f}"
        if self._th is not None:
            status += f"   T = {row[_H_TK]:.0f} K"
        c = self._controls
        status += "   " + "  ".join(f"{k} {v:.4g}" for k, v in c.items())
        return self._renderer.frame(
            history=self._hist[: self._k + 1],
            spectrum_omega=spec["omega_sail_rad_s"] / self._w_l,
            spectrum_power=spec["power_W"] / self._p0,
            t_final_s=self._t_f,
            t_limit_K=self._t_lim,
            t_failure_K=self._t_fail,
            status=status,
            controls=c,
            p_max_W=self._p_max,
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    # ---------------------------------------------------------------- introspection
    @property
    def simulator(self) -> Simulator:
        """The simulator of the current episode (read it, do not drive it)."""
        return self._sim

    @property
    def beta_ref(self) -> float:
        """Velocity scale of the observation (and, by default, 1 / reward_scale)."""
        return self._beta_ref

    @property
    def power_scale_W(self) -> float:
        """Observation scale of the beam power at the sail, W: P0 / (1 - b), b the round-trip reflectance of M_DE."""
        return self._p_max

    @property
    def reward_scale(self) -> float:
        """Reward per unit Delta v / c."""
        return self._reward_scale

    @property
    def n_steps(self) -> int:
        """Steps in a full episode: ceil(t_F / control_interval_s)."""
        return self._n_steps

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Name of each observation entry."""
        return observation_names(self._nb, self.action_names)


def _ledger_dict(led) -> dict[str, float]:
    """``Ledger.as_dict()`` without its deep copies (the fields are floats)."""
    d = dict(vars(led))
    d["left_cavity_J"] = led.left_cavity_J
    d["in_flight_J"] = led.in_flight_J
    d["relative_residual"] = led.relative_residual
    return d


def observation_names(spectrum_bins: int = 8, action_names: Sequence[str] = ACTION_NAMES) -> tuple[str, ...]:
    """Names of the observation entries for a number of spectrum bins and the free controls."""
    return (
        HEAD
        + tuple(f"spectrum_{i}" for i in range(spectrum_bins))
        + tuple(f"last_{a}" for a in action_names)
    )
