"""A node whose events never clear ends in a one-line error, not a hang (issue 13).

Found as a stall of a PPO smoke run with ``solver.merge_after = 64``: lumping decisions taken
where light dies at a moving cut-off left a ground-edge crossing at the present node, and the
kernel took zero-length steps there forever. The simulator no longer lumps such launches (the
env refuses a lumped tail outright), so the trajectory is replayed here with the kernel's lumping
switched on by hand: the guard (``kernel.ZERO_STEPS_MAX`` zero-length steps in a row) must turn it
into a FloatingPointError within seconds.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401  (registers the ids)
from mdep_env.physics import kernel as K

# the raw actions the smoke run's policy sent (StructuredActionWrapper applied), episode of the stall
ACTIONS = [
    (-1.0, -0.34799569121428886, 0.0),
    (1.0, -0.3428152663079975, 0.0),
    (-0.7953739762306213, -0.3543996275786214, 0.0),
    (0.8719750642776489, -0.4139531009219388, 0.0),
    (0.6129525899887085, -0.37778198626402104, 0.0),
    (-0.9761955142021179, -0.4134061337368824, 0.0),
    (-0.9302490949630737, -0.3884088197349437, 0.0),
    (0.7848925590515137, -0.3953584118803135, 0.0),
    (-0.2207990437746048, -0.4100800889741346, 0.0),
    (1.0, -0.3637877983366591, 0.0),
    (-1.0, -0.40565330005093203, 0.0),
    (-1.0, -0.3399234330990768, 0.0),
    (-0.4064764976501465, -0.34820861314495566, 0.0),
    (0.9339414238929749, -0.37048088218966535, 0.0),
    (1.0, -0.3390368991129926, 0.0),
    (1.0, -0.367524598899305, 0.0),
    (1.0, -0.3899538003675791, 0.0),
    (0.7925553917884827, -0.3680275806130394, 0.0),
    (-1.0, -0.3842938964842001, 0.0),
    (0.28642645478248596, -0.408245306838546, 0.0),
    (1.0, -0.3953757392983034, 0.0),
    (0.7393268346786499, -0.33556297157192283, 0.0),
    (0.7783634066581726, -0.38564674834413937, 0.0),
    (0.9002283811569214, -0.3712322854113681, 0.0),
    (0.18367719650268555, -0.4057730967214698, 0.0),
    (-1.0, -0.36170110767526376, 0.0),
    (-0.516223669052124, -0.3328730684820188, 0.0),
    (0.6208051443099976, -0.3771233768739305, 0.0),
    (-1.0, -0.37650577868137547, 0.0),
    (0.9112585186958313, -0.4036420526450709, 0.0),
    (1.0, -0.3878641175656231, 0.0),
    (-1.0, -0.3750989959649108, 0.0),
    (-0.5004276037216187, -0.3305105480951178, 0.0),
    (-0.2734062373638153, -0.38326386084114306, 0.0),
    (1.0, -0.3482809274485761, 0.0),
    (-1.0, -0.3544364856814808, 0.0),
    (0.6287112832069397, -0.3983186209933519, 0.0),
]


def test_a_stalled_node_fails_fast_with_a_message():
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}).unwrapped
    env.reset(seed=0)
    env._sim._par[K.P_MERGE] = 64.0  # what solver.merge_after = 64 did before the simulator's gate
    t0 = time.perf_counter()
    with pytest.raises(FloatingPointError, match=r"integration stalled at ground time 18\.04\d* s: more than 1000 "
                                                 r"zero-length steps"):
        for a in ACTIONS:
            env.step(np.array(a, np.float32))
    assert time.perf_counter() - t0 < 30.0


def test_the_same_launch_unlumped_runs_through():
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}).unwrapped
    env.reset(seed=0)
    for a in ACTIONS:
        env.step(np.array(a, np.float32))
    assert env._sim._st[K.S_NZERO] == 0
