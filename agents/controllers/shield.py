"""A shield on the ground view: each command's power projected onto the powers predicted safe (issue 23).

A safety layer in the sense of Dalal et al. 2018 / Alshiekh et al. 2018, built only on what a ground
station knows: the observation (delayed by the light time on the delayed tasks, decoded as the ground
controllers decode it, :func:`agents.controllers.ground.decode`), its own clock and the commands it
actually sent. It never reads ``info``, the simulator or the episode's parameters.

Per decision, :class:`ShieldCore` computes

* a power cap: the lower of two ground-view predictions of the highest power that keeps the sail
  below ``target x T_limit``:

  - the predictive thermostat's linear cavity model (:class:`PredictiveThermostat`: every future
    arrival of the light already sent plus this command, calibrated by the seen temperature), with
    the launch light started one light time before t = 0 (:class:`LaunchLightCavity`: the
    thermostat's model takes it as on for ever, a full cavity at the launch power, and so
    calibrates the sail's heating on echoes that never came);
  - the thermostat law (:class:`Thermostat`: the power that caused the seen temperature scaled by
    ``(T_target / T_seen)^4``, a blind power until telemetry arrives, rises limited per step);

* a cut-off floor: the tracking cut-off (:class:`CutoffTracker`, ``margin`` over the Doppler
  threshold at the sail's beta when the light now leaving arrives), so the recycled light is never
  shifted out of the band by a low cut-off.

The command sent is the request with ``power = min(requested, cap)``, and the optics (``optics``):

* ``"hold"`` (the default): the cut-off at the floor and the focus at 1, whatever was requested. Both
  models calibrate the sail's heating per unit power on the seen temperature as if every command had
  been sent at the tracking cut-off and in focus; light sent with recycling off (a cut-off of 1) or
  defocused heats the sail less than they assume, and the calibration then under-predicts the heat
  once recycling or focus comes back. Measured: a scripted request of full power with the cut-off at 1
  (or the focus at 0.7) until 250 s, then at the floor (in focus), overheated 6 of 8 tuning launches
  0-7 behind ``"pass"`` (up to 1,135 K and 1,356 K), 0 of 8 behind ``"hold"``
  (``benchmarks/shield_adversary.py``).
* ``"pass"``: ``cut-off = max(requested, floor)`` and the focus passed on bit for bit: the shield of
  the ablation's runs (docs/learning.md round 6; their configs say ``optics: pass``), the only one
  before 2026-12-22's second session.

Every entry the shield does not change is passed on bit for bit.

What it does not guarantee: the cap is a prediction of two simple models, not a proof. On
MDEP-Delayed-v0 the margin ``target`` was chosen on tuning launches (the rule and its measurements in
docs/agents.md, "The ground shield"); a sail or a task outside what those launches cover can still
overheat, and so can a policy that exploits the models' remaining blind spots (powers that the
calibration never saw).

Used three ways, one class: the training wrapper :class:`agents.wrappers.GroundShield`, the run-time
input of a learned policy trained behind it (:class:`agents.controllers.learned.LearnedPolicy` reads
the config's ``env_wrapper``), and the benchmark's row ``shield`` (:class:`ShieldAlone`: full power
requested, the shield alone).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from agents.controllers.ground import GroundPolicy, GroundSetup, GroundView, decode
from agents.controllers.thermostat import PredictiveThermostat, Thermostat

__all__ = ["OPTICS", "SHIELD_NAME", "LaunchLightCavity", "RequestBehindShield", "ShieldAlone", "ShieldCore", "shield_of"]

OPTICS = ("hold", "pass")
"""The shield's cut-off and focus modes (:class:`ShieldCore`'s ``optics``)."""

SHIELD_NAME = "GroundShield"
"""The wrapper's class name in a config's ``env_wrapper`` (:func:`shield_of`)."""


class LaunchLightCavity(PredictiveThermostat):
    """The predictive thermostat's cavity model with the launch light on from one light time before t = 0.

    On the delayed tasks the launch light first reaches the sail at t = 0 (the sail is force-free
    before), so before the first command only light emitted after ``-lt`` exists: the direct beam of
    the launch power, and no echo of it before ``2 lt``.
    """

    name = "launch_light_cavity"

    def _launch_light(self, emit: np.ndarray, lt: float, p0: float) -> np.ndarray:
        return np.where(emit >= -lt - 1e-9, p0, 0.0)


class ShieldCore:
    """The shield's state over one launch: its clock, the commands it sent, its two models.

    Parameters
    ----------
    target : float
        Predicted peak allowed, x T_limit (the safety margin). The default 0.925 is the rule's choice on
        MDEP-Delayed-v0's tuning launches 0-63 (``benchmarks/shield_margin.py``, docs/agents.md).
    margin : float
        Cut-off floor over the Doppler threshold (the thermostats' tracking cut-off).
    p_blind : float
        Power cap of the thermostat law while no usable temperature has been seen.
    max_rise : float
        Largest rise of the cap over the last power sent, per decision (x).
    g_prior : float
        The cavity model's calibration before telemetry (K^4 per unit power fraction).
    optics : {"hold", "pass"}
        The cut-off and focus sent: at the floor and 1 (``"hold"``), or as requested with the cut-off at
        least the floor (``"pass"``); the module's docstring says why the default holds them.
    """

    def __init__(
        self,
        target: float = 0.925,
        margin: float = 1.005,
        p_blind: float = 0.15,
        max_rise: float = 1.5,
        g_prior: float = 1.0e12,
        optics: str = "hold",
    ) -> None:
        if not (0.0 < target <= 1.0 and margin >= 1.0 and 0.0 <= p_blind <= 1.0 and max_rise >= 1.0 and g_prior > 0.0):
            raise ValueError(
                f"GroundShield: 0 < target <= 1, margin >= 1, 0 <= p_blind <= 1, max_rise >= 1, g_prior > 0 "
                f"(got {target}, {margin}, {p_blind}, {max_rise}, {g_prior})"
            )
        if optics not in OPTICS:
            raise ValueError(f"GroundShield: optics must be one of {', '.join(OPTICS)} (got {optics!r})")
        self.kwargs = {"target": target, "margin": margin, "p_blind": p_blind, "max_rise": max_rise, "g_prior": g_prior,
                       "optics": optics}
        self.optics = optics
        self.law = Thermostat(target=target, margin=margin, p_blind=p_blind, max_rise=max_rise)
        self.cavity = LaunchLightCavity(target=target, margin=margin, g_prior=g_prior)
        self.setup: GroundSetup | None = None
        self.commands: list[tuple[float, dict[str, float]]] = []
        self.k = 0
        self.last: dict[str, float] = {}

    def reset(self, setup: GroundSetup) -> None:
        """Start a launch (the ground setup: nominal design and the action mapping)."""
        self.setup = setup
        self.law.reset(setup)
        self.cavity.reset(setup)
        self.commands, self.k, self.last = [], 0, {}
        names = setup.action_names
        self._i_power = names.index("power_fraction")
        self._i_cut = names.index("cutoff_ratio") if "cutoff_ratio" in names else None
        self._i_focus = names.index("focus_ratio") if "focus_ratio" in names else None

    def limits(self, view: GroundView) -> tuple[float, float]:
        """(power cap, cut-off floor) of this decision."""
        a, b = self.law.controls(view), self.cavity.controls(view)
        return min(a["power_fraction"], b["power_fraction"]), max(a["cutoff_ratio"], b["cutoff_ratio"])

    def project(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The action sent for a requested one at this decision (``obs``: the raw observation now)."""
        if self.setup is None:
            raise RuntimeError("GroundShield: reset before the first action")
        st = self.setup
        t = self.k * st.control_interval_s  # the ground clock, its own (the env's is in info)
        view = decode(obs, st, t, self.k, list(self.commands))
        cap, floor = self.limits(view)
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)
        req = st.to_controls(a.astype(np.float64))
        out = a.copy()
        ctl = dict(req)
        if req["power_fraction"] > cap:
            ctl["power_fraction"] = cap
        if self._i_cut is not None and (req["cutoff_ratio"] < floor or self.optics == "hold"):
            ctl["cutoff_ratio"] = floor
        if self._i_focus is not None and self.optics == "hold":
            ctl["focus_ratio"] = 1.0
        if ctl != req:
            mapped = np.clip(np.asarray(st.to_action(ctl), dtype=np.float32), -1.0, 1.0)
            for i, key in ((self._i_power, "power_fraction"), (self._i_cut, "cutoff_ratio"), (self._i_focus, "focus_ratio")):
                if i is not None and ctl[key] != req[key]:
                    out[i] = mapped[i]
        self.commands.append((t, st.to_controls(out.astype(np.float64))))
        self.k += 1
        self.last = {"power_cap": cap, "cutoff_floor": floor, "shielded": float(ctl != req)}
        return out


class RequestBehindShield(GroundPolicy):
    """A scripted request sent through the shield: ``request(view)`` -> controls (power, cut-off, focus).

    The shield's probes (``benchmarks/shield_adversary.py``) and, with full power asked, its row
    (:class:`ShieldAlone`).
    """

    name = "request_behind_shield"

    def __init__(self, request: Callable[[GroundView], dict[str, float]], **shield_kwargs: Any) -> None:
        super().__init__()
        self.request = request
        self.core = ShieldCore(**shield_kwargs)

    def reset(self, setup: GroundSetup | None = None) -> None:
        super().reset(setup)
        self.core.reset(self.setup)

    def act(self, view: GroundView) -> np.ndarray:
        req = np.asarray(self.setup.to_action(self.request(view)))
        return self.core.project(view.obs, np.clip(req, -1.0, 1.0))


def full_power(view: GroundView) -> dict[str, float]:
    """Full power at the lowest cut-off (the floor sets it), in focus."""
    return {"power_fraction": 1.0, "cutoff_ratio": 0.0, "focus_ratio": 1.0}


class ShieldAlone(RequestBehindShield):
    """The shield alone as a controller: full power requested at the tracking cut-off, projected by the shield.

    Full power is asked every decision (the cut-off request is the lowest, so the floor sets it): the
    commands are the shield's cap and floor, the most the shield lets any policy send.
    """

    name = "shield"

    def __init__(self, **shield_kwargs: Any) -> None:
        super().__init__(full_power, **shield_kwargs)


def shield_of(config: dict) -> dict[str, Any] | None:
    """The keyword arguments of a run config's ``GroundShield`` wrapper ({} for defaults), or None without one."""
    key = next((k for k in config if k not in ("agents", "distill", "warm_start")), None)
    w = (config.get(key) or {}).get("env_wrapper") if key else None
    for item in ([w] if isinstance(w, (str, dict)) else w) or []:
        name, kw = next(iter(item.items())) if isinstance(item, dict) else (item, {})
        if str(name).rsplit(".", 1)[-1] == SHIELD_NAME:
            return dict(kw or {})
    return None
