"""Pictures that move: the GIF of an episode exists, reads back, and changes when the policy changes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from mdep_env.animation import constant_episode, write_gif

ROOT = Path(__file__).resolve().parents[2]
SHORT = {"overrides": {"launch.t_final_s": 15.0}, "control_interval_s": 5.0}  # 3 decisions: 4 frames


def test_gif_of_an_episode_changes_with_the_policy(tmp_path):
    dim, _ = constant_episode("MDEP-v0", {"power_fraction": 0.2, "cutoff_ratio": 0.9}, **SHORT)
    hot, info = constant_episode("MDEP-v0", {"power_fraction": 0.6, "cutoff_ratio": 0.6}, **SHORT)
    assert len(dim) == len(hot) == 4 and info["t_s"] == 15.0
    a = write_gif(dim, tmp_path / "dim.gif")
    b = write_gif(hot, tmp_path / "hot.gif")
    back = iio.imread(a, index=None)
    assert back.shape[0] == 4 and back.shape[1:3] == dim[0].shape[:2]
    assert not np.array_equal(dim[-1], hot[-1])  # the last frames differ (commands, beam, temperature)
    assert np.array_equal(dim[0], hot[0])  # the launch looks the same before any command acts
    assert a.read_bytes() != b.read_bytes()


def test_committed_animations_exist_for_every_task():
    sys.path.insert(0, str(ROOT / "docs"))
    from regenerate import ANIMATED

    for env_id in ANIMATED:
        gif = ROOT / "docs" / "animations" / f"{env_id}.gif"
        frames = iio.imread(gif, index=None)
        assert frames.shape[0] > 10, f"{gif}: {frames.shape[0]} frames"
        assert not np.array_equal(frames[0], frames[-1])


def test_mdep_animate_bad_input_is_one_line():
    out = subprocess.run([sys.executable, "-m", "mdep_env.cli", "animate", "MDEP-v0", "--controls", "2,0.5"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "--controls" in out.stderr and "allowed" in out.stderr
    out = subprocess.run([sys.executable, "-m", "mdep_env.cli", "animate", "MDEP-v9"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "not registered" in out.stderr and "Traceback" not in out.stderr
