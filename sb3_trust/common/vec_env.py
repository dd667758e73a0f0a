"""A ``DummyVecEnv`` without the per-step deep copies.

SB3's ``DummyVecEnv.step_wait`` returns ``deepcopy(self.buf_infos)`` and a deep copy of the observation buffer
every step. On a MuJoCo task that is a quarter of rollout collection's time (measured with cProfile on
HalfCheetah-v5: 92,000 ``deepcopy`` calls for 6,144 steps), more than the actor's forward pass. The copies
guard against an environment that reuses one info dict from step to step; :class:`LeanDummyVecEnv` gets the
same protection from a shallow copy of each info dict (the keys it adds, ``TimeLimit.truncated`` and
``terminal_observation``, never reach the environment's own dict) and copies the observation arrays with
``ndarray.copy``. What differs from SB3: values inside an info dict are the environment's own objects, not
copies.

sb3-trust's algorithms wrap a ``gymnasium.Env`` or an env id in this class, and ``sb3-trust train`` uses it;
a plain ``DummyVecEnv`` passed by the user is stepped the same way during rollout collection
(:func:`vec_env_stepper`). Any other ``VecEnv`` (``SubprocVecEnv``, ``VecNormalize``, a subclass) is stepped
through its own ``step``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn
from stable_baselines3.common.vec_env.util import dict_to_obs


def _lean_step_wait(venv: DummyVecEnv) -> VecEnvStepReturn:
    """``DummyVecEnv.step_wait`` with shallow copies of the info dicts and no deep copies."""
    infos: list[dict[str, Any]] = []
    for i, env in enumerate(venv.envs):
        obs, reward, terminated, truncated, env_info = env.step(venv.actions[i])
        info = dict(env_info)
        done = terminated or truncated
        venv.buf_rews[i] = reward
        venv.buf_dones[i] = done
        info["TimeLimit.truncated"] = truncated and not terminated
        if done:
            info["terminal_observation"] = obs
            obs, venv.reset_infos[i] = env.reset()
        venv._save_obs(i, obs)
        infos.append(info)
    venv.buf_infos = infos
    return _lean_obs_from_buf(venv), venv.buf_rews.copy(), venv.buf_dones.copy(), list(infos)


def _lean_obs_from_buf(venv: DummyVecEnv) -> VecEnvObs:
    if venv.keys == [None]:  # not a Dict or Tuple space
        # SB3 keys the buffer of a non-Dict space by None
        return venv.buf_obs[None].copy()  # type: ignore[index]
    return dict_to_obs(venv.observation_space, {key: array.copy() for key, array in venv.buf_obs.items()})


class LeanDummyVecEnv(DummyVecEnv):
    """SB3's ``DummyVecEnv`` (same constructor, same results) without its per-step deep copies."""

    def step_wait(self) -> VecEnvStepReturn:
        return _lean_step_wait(self)

    def _obs_from_buf(self) -> VecEnvObs:
        return _lean_obs_from_buf(self)


def vec_env_stepper(env: VecEnv) -> Callable[[np.ndarray], VecEnvStepReturn]:
    """``actions -> env.step(actions)``, without the deep copies when ``env`` is exactly a ``DummyVecEnv``."""
    if type(env) is not DummyVecEnv:
        return env.step
    dummy = env

    def step(actions: np.ndarray) -> VecEnvStepReturn:
        dummy.actions = actions
        return _lean_step_wait(dummy)

    return step
