"""NaN and inf, caused for real: an environment that returns them, and updates whose gradients are NaN."""

from __future__ import annotations

import csv
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

from sb3_trust import A2C, PPO, TRPO, NonFiniteError
from sb3_trust.common.non_finite import MAX_CONSECUTIVE_NON_FINITE_STEPS

SMALL: dict[str, Any] = {"n_steps": 64, "seed": 0}


class NaNAt(gym.Wrapper):
    """Pendulum that returns NaN (or inf) in one field at the given steps of its life (counted from 1)."""

    def __init__(self, env: gym.Env, steps: set[int], field: str, value: float = np.nan) -> None:
        super().__init__(env)
        self.steps, self.field, self.value, self.count = steps, field, value, 0

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.count += 1
        if self.count in self.steps:
            if self.field == "observation":
                obs = obs.copy()
                obs[1] = self.value
            else:
                reward = self.value
        return obs, reward, terminated, truncated, info


def nan_env(steps: set[int], field: str, value: float = np.nan, n_envs: int = 1):
    return make_vec_env("Pendulum-v1", n_envs=n_envs, seed=0, wrapper_class=NaNAt,
                        wrapper_kwargs={"steps": steps, "field": field, "value": value})  # fmt: skip


@pytest.mark.parametrize(("field", "value"), [("observation", np.nan), ("reward", np.inf)])
def test_non_finite_env_data_stops_training_naming_env_step_and_field(field: str, value: float):
    model = PPO("MlpPolicy", nan_env({37}, field, value), batch_size=64, **SMALL)
    with pytest.raises(NonFiniteError) as error:
        model.learn(128)
    message = str(error.value)
    assert "Pendulum-v1 (env 0 of 1)" in message
    assert f"{value} in its {field} at time step 37" in message
    assert "\n" not in message


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_skip_leaves_transitions_out_and_ends_their_episodes(algo: type, tmp_path):
    kwargs = {} if algo is A2C else {"batch_size": 64}
    model = algo("MlpPolicy", nan_env({10, 11, 70}, "observation", n_envs=2), non_finite="skip", **kwargs, **SMALL)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(128, log_interval=1)  # one rollout of 64 steps x 2 envs; NaN at steps 10, 11, 70 of each env: 4 in it
    with (tmp_path / "progress.csv").open() as f:
        assert [float(row["rollout/skipped_transitions"]) for row in csv.DictReader(f)] == [4.0]
    assert len(model.rollout_tensors()) == 64 * 2 - 4
    buffer = model.rollout_buffer
    # step 10 of each env (row 9) is skipped and its episode ends at the last finite observation: the reset
    # observation starts an episode at row 10, whose transition (NaN again at step 11 of the env) is skipped too
    assert buffer.episode_starts[9].tolist() == [1.0, 1.0]
    assert buffer.episode_starts[10].tolist() == [1.0, 1.0]
    assert np.isfinite(buffer.observations).all()
    assert all(th.isfinite(p).all() for p in model.policy.parameters())


def poison_rollouts(model: Any) -> None:
    """Every update sees NaN advantages and returns (as a diverged critic would give)."""
    real = model.rollout_tensors

    def poisoned():
        data = real()
        data.advantages = data.advantages * np.nan
        data.returns = data.returns * np.nan
        return data

    model.rollout_tensors = poisoned


@pytest.mark.parametrize("algo", [PPO, A2C, TRPO])
def test_non_finite_gradients_are_discarded_then_training_stops(algo: type):
    kwargs = {} if algo is A2C else {"batch_size": 16}
    model = algo("MlpPolicy", "Pendulum-v1", **kwargs, **SMALL)
    model.learn(64)  # one healthy update
    before = [p.detach().clone() for p in model.policy.parameters()]
    poison_rollouts(model)
    with pytest.raises(
        NonFiniteError, match=f"NaN or inf in {MAX_CONSECUTIVE_NON_FINITE_STEPS} gradient steps in a row"
    ):
        model.learn(64 * MAX_CONSECUTIVE_NON_FINITE_STEPS, reset_num_timesteps=False)
    # every poisoned step was discarded: the parameters are exactly those before them
    for b, p in zip(before, model.policy.parameters(), strict=True):
        assert th.equal(b, p)


def test_a_discarded_step_is_counted_and_training_goes_on():
    model = PPO("MlpPolicy", "Pendulum-v1", batch_size=16, n_epochs=1, **SMALL)  # 4 minibatches per update
    real = model._plain_minibatch
    calls = {"n": 0}

    def sometimes_nan(*args: Any, **kwargs: Any):
        step = real(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 2:  # the second minibatch's gradient is NaN
            backward = step.backward

            def nan_backward() -> None:
                backward()
                model.policy.log_std.grad.fill_(np.nan)

            step.backward = nan_backward
        return step

    model._plain_minibatch = sometimes_nan
    model.learn(64)
    assert model.logger.name_to_value["train/non_finite_steps"] == 1
    assert model._n_updates == 3  # 4 minibatches, one discarded
    assert all(th.isfinite(p).all() for p in model.policy.parameters())


def test_invalid_non_finite_choice_is_a_value_error():
    with pytest.raises(ValueError, match="non_finite must be one of 'raise', 'skip', got 'ignore'"):
        PPO("MlpPolicy", "Pendulum-v1", non_finite="ignore")


def test_command_line_reports_non_finite_env_data_in_one_line(tmp_path, capsys):
    from sb3_trust.cli import main

    config = tmp_path / "nan.yml"
    config.write_text(
        "Pendulum-v1:\n  n_timesteps: 256\n  n_steps: 64\n  batch_size: 64\n"
        "  env_wrapper:\n    - test_non_finite.NaNAt:\n        steps: [30]\n        field: reward\n"
    )
    argv = ["train", "--algo", "ppo", "--env", "Pendulum-v1", "--config", str(config), "--no-progress-bar"]
    status = main([*argv, "--output", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip()
    assert status == 1
    assert err.count("\n") == 0
    assert "training stopped: Pendulum-v1 (env 0 of 1) returned nan in its reward at time step 30" in err
