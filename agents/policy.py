"""A trained PPO run folder (or a shipped policy folder) as a :class:`agents.common.Policy`.

Nothing is unpickled: the normalisation statistics are ``vecnormalize.npz`` (plain arrays), the
config is read with the bounded YAML loader (``mdep_env.yaml_input``) and its ``policy_kwargs``
with :mod:`agents.literals`, and the model zip is loaded by :func:`agents.artifacts.load_ppo`,
which replaces every pickled entry of SB3's zip by a rebuilt one. Still, **a model zip is an SB3 pickle container: SB3's own
``PPO.load`` executes code from it; use model zips from trusted sources only.** A shipped policy
folder (agents/policies/*) carries ``SHA256SUMS``, verified before anything is loaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.artifacts import CHECKSUM_FILE, NormalizationStats, UnsafeFileError, load_ppo, verify_checksums
from agents.common import OBS_BETA, Policy, structured_to_controls
from agents.literals import parse_kwargs
from mdep_env.yaml_input import load_yaml_file

__all__ = ["DEFAULT_POLICY_DIR", "SHIPPED_POLICIES_DIR", "PPOPolicy"]

SHIPPED_POLICIES_DIR = Path(__file__).resolve().parent / "policies"
DEFAULT_POLICY_DIR = SHIPPED_POLICIES_DIR / "default"
# wrappers whose action mapping PPOPolicy reproduces on a plain env
KNOWN_WRAPPERS = ("StructuredActionWrapper", "ResidualFeedbackWrapper")


def _is_shipped(folder: Path) -> bool:
    return folder.resolve().parent == SHIPPED_POLICIES_DIR


def run_hyperparameters(cfg: Path) -> dict:
    """A run folder's config.yaml: the env id's hyper-parameters, ``policy_kwargs`` parsed as a literal."""
    data = load_yaml_file(cfg) or {}  # bounded: a run folder may come from anywhere
    key = next((k for k in data if k != "agents"), None)
    hp = dict(data.get(key) or {}) if key else {}
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = parse_kwargs(hp["policy_kwargs"], f"{cfg}: {key}.policy_kwargs")
    return hp


class PPOPolicy(Policy):
    """Load ``model.zip`` (or ``model``), ``vecnormalize.npz`` and ``config.yaml`` of a run folder.

    ``predict(obs, info)`` normalises the observation with the saved statistics, asks the PPO
    model for its (wrapper) action, and maps it to the env's action the way the training
    wrapper did (:class:`agents.common.StructuredActionWrapper` or
    :class:`agents.wrappers.ResidualFeedbackWrapper`, read from config.yaml), so the policy
    runs on a plain ``gymnasium.make("MDEP-v0")``.

    A folder with ``SHA256SUMS`` is verified first (a shipped folder must have one, covering the
    model and statistics); a mismatch raises :class:`agents.artifacts.ChecksumError`. A folder
    whose statistics exist only as SB3's ``vecnormalize.pkl`` is refused
    (:class:`agents.artifacts.UnsafeFileError`, with the conversion command).

    Warning
    -------
    ``model.zip`` is an SB3 file with pickled entries; this loader does not unpickle them, but SB3's
    ``PPO.load`` would. Load model zips from trusted sources only.
    """

    def __init__(
        self,
        run_dir: str | Path = DEFAULT_POLICY_DIR,
        model: str = "model.zip",
        name: str | None = None,
        device: str = "cpu",
    ) -> None:
        super().__init__()
        self.run_dir = Path(run_dir)
        self.name = name or f"ppo:{self.run_dir.name}"
        stats = "best_vecnormalize.npz" if model == "best_model.zip" else "vecnormalize.npz"
        if (self.run_dir / CHECKSUM_FILE).exists() or _is_shipped(self.run_dir):
            required = (model, "config.yaml", *((stats,) if (self.run_dir / stats).exists() else ()))
            verify_checksums(self.run_dir, required=required)
        hp, self.wrapper, self.wrapper_kwargs = self._read_config()
        self.model = load_ppo(self.run_dir / model, hp=hp, device=device)
        self.vecnorm: NormalizationStats | None = None
        npz = self.run_dir / stats
        if npz.exists():
            self.vecnorm = NormalizationStats.load(npz)
        elif npz.with_suffix(".pkl").exists():
            pkl = npz.with_suffix(".pkl")
            raise UnsafeFileError(
                f"{pkl} is a pickle (loading it can run code) and is not read; if you trust it, convert it once: "
                f"python -m agents.artifacts convert {pkl} {npz}"
            )
        elif hp.get("normalize"):
            raise FileNotFoundError(f"{npz} does not exist (config.yaml trains with normalize)")
        self._heuristic = None
        if self.wrapper == "ResidualFeedbackWrapper":
            from agents.baselines import FeedbackHeuristic

            self._heuristic = FeedbackHeuristic(**dict((self.wrapper_kwargs or {}).get("heuristic") or {}))

    def _read_config(self) -> tuple[dict, str | None, dict]:
        cfg = self.run_dir / "config.yaml"
        if not cfg.exists():
            return {}, None, {}
        hp = run_hyperparameters(cfg)
        wrapper, wrapper_kwargs = None, {}
        w = hp.get("env_wrapper")
        if w:
            item = w[0] if isinstance(w, list) else w
            if isinstance(item, dict):
                ((wrapper, wrapper_kwargs),) = item.items()
            else:
                wrapper = item
            wrapper = str(wrapper).rsplit(".", 1)[-1]
            if wrapper not in KNOWN_WRAPPERS or (isinstance(w, list) and len(w) > 1):
                raise ValueError(f"{cfg}: env_wrapper {w!r}: PPOPolicy reproduces one of {', '.join(KNOWN_WRAPPERS)} only")
        return hp, wrapper, dict(wrapper_kwargs or {})

    def reset(self, env=None):
        super().reset(env)
        if self._heuristic is not None:
            self._heuristic.reset(env if env is not None else self._env)

    def raw_action(self, obs, deterministic: bool = True) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        if self.vecnorm is not None:
            o = self.vecnorm.normalize_obs(o[None])[0]
        a, _ = self.model.predict(o, deterministic=deterministic)
        return np.asarray(a, dtype=np.float64)

    def predict(self, obs, info=None, deterministic: bool = True) -> np.ndarray:
        a = self.raw_action(obs, deterministic)
        if self.wrapper == "StructuredActionWrapper":
            beta = float(obs[OBS_BETA]) * float(self._env.beta_ref)
            return self.to_action(structured_to_controls(a, beta))
        if self.wrapper == "ResidualFeedbackWrapper":
            from agents.wrappers import residual_controls

            base = self._heuristic.controls(obs, info)
            ctl = residual_controls(a, base)
            self._heuristic.commit(ctl["power_fraction"])
            return self.to_action(ctl)
        return np.clip(a, -1.0, 1.0).astype(np.float32)
