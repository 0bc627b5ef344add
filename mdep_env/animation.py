"""Animated GIFs of an episode: the sail, the beam components, temperature against its limit, the commands.

    mdep animate MDEP-Delayed-v0 --controls 0.5,0.6 --out docs/animations   # constant ground commands
    python docs/regenerate.py --all                    # every task under its best model-free baseline

:class:`FrameRecorder` wraps an env made with ``render_mode="rgb_array"`` and keeps a frame after the reset
and after every ``every``-th step (and the last), whatever drives the episode (a policy loop, an SB3 model,
:func:`agents.controllers.ground.run_ground_episode`); :func:`write_gif` writes them with imageio.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

from mdep_env.safe_io import atomic_path

__all__ = ["FrameRecorder", "constant_episode", "main", "write_gif"]


class FrameRecorder(gym.Wrapper):
    """Keep ``env.render()`` after the reset and after every ``every``-th step and the episode's last."""

    def __init__(self, env: gym.Env, every: int = 1) -> None:
        super().__init__(env)
        if env.render_mode != "rgb_array":
            raise ValueError(f"FrameRecorder needs render_mode='rgb_array', got {env.render_mode!r}")
        if every < 1:
            raise ValueError(f"every = {every} is out of range; allowed >= 1")
        self.every = every
        self.frames: list[np.ndarray] = []
        self._k = 0

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        self.frames = [self.env.render()]
        self._k = 0
        return out

    def step(self, action):
        out = self.env.step(action)
        self._k += 1
        if self._k % self.every == 0 or out[2] or out[3]:
            self.frames.append(self.env.render())
        return out


def write_gif(frames: Sequence[np.ndarray], path: Path, fps: float = 10.0) -> Path:
    """Write ``frames`` as a looping GIF at ``fps`` frames per second (atomically: a partial file never shows)."""
    import imageio.v3 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
    return path


def constant_episode(env_id: str, controls: dict[str, float], seed: int = 10_000, every: int = 1,
                     **make_kwargs) -> tuple[list[np.ndarray], dict]:
    """Frames of one episode under constant physical ``controls`` (``power_fraction``, ``cutoff_ratio``)
    and the last ``info``."""
    env = FrameRecorder(gym.make(env_id, render_mode="rgb_array", **make_kwargs), every=every)
    env.reset(seed=seed)
    action = env.unwrapped.controls_to_action(controls).astype(np.float32)  # a free focus stays optimal (0)
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return env.frames, info


def _controls(text: str) -> dict[str, float]:
    from mdep_env.cli_errors import UsageError

    try:
        p, c = (float(x) for x in text.split(","))
    except ValueError:
        raise UsageError(f"--controls = {text!r}: allowed POWER,CUTOFF (two numbers, e.g. 0.5,0.6)") from None
    if not (0.0 <= p <= 1.0 and 0.3 <= c <= 1.0):
        raise UsageError(f"--controls = {text!r} is out of range; allowed power in [0, 1], cut-off in [0.3, 1]")
    return {"power_fraction": p, "cutoff_ratio": c}


def main(argv: list[str] | None = None) -> int:
    """``mdep animate``: one episode under constant commands as ``OUT/<id>.gif``."""
    from mdep_env.cli_errors import ArgumentParser, bounded_int

    ap = ArgumentParser(prog="mdep animate", description="an animated GIF of one episode under constant commands")
    ap.add_argument("env_id", help="a registered id, e.g. MDEP-Delayed-v0")
    ap.add_argument("--controls", default="0.5,0.6", metavar="POWER,CUTOFF",
                    help="laser power / P0 and cut-off w_c / w_L held for the whole episode (default %(default)s)")
    ap.add_argument("--seed", type=bounded_int(0, 2**31), default=10_000)
    ap.add_argument("--every", type=bounded_int(1, 1000), default=2, help="a frame every N steps (default %(default)s)")
    ap.add_argument("--fps", type=bounded_int(1, 60), default=10)
    ap.add_argument("--out", default="out/animations", help="folder (default %(default)s)")
    a = ap.parse_args(argv)
    import mdep_env  # noqa: F401  (registers the ids)

    if a.env_id not in gym.registry:
        ap.error(f"env_id = {a.env_id!r} is not registered; allowed: "
                 f"{', '.join(i for i in gym.registry if i.startswith('MDEP-'))}")
    frames, info = constant_episode(a.env_id, _controls(a.controls), seed=a.seed, every=a.every)
    path = write_gif(frames, Path(a.out) / f"{a.env_id}.gif", fps=a.fps)
    print(f"wrote {path} ({len(frames)} frames; Delta v/c {info['delta_v_over_c']:.4f}, "
          f"peak T {info.get('T_peak_K') or float('nan'):.0f} K)")
    return 0
