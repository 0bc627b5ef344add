"""An env wrapper whose ``info`` fails on any read: for the tests that a wrapper or controller never reads it."""

from __future__ import annotations

import gymnasium as gym


class PoisonedInfo(dict):
    def __getitem__(self, key):
        raise AssertionError(f"info[{key!r}] read")

    def get(self, key, default=None):
        raise AssertionError(f"info.get({key!r}) read")


class PoisonInfo(gym.Wrapper):
    """Hands out an ``info`` that fails on any read."""

    def reset(self, **kw):
        obs, _ = self.env.reset(**kw)
        return obs, PoisonedInfo()

    def step(self, a):
        obs, r, te, tr, _ = self.env.step(a)
        return obs, r, te, tr, PoisonedInfo()
