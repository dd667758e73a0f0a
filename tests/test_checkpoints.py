"""Resumable checkpoints: what a checkpoint holds, where it is taken, how a run resumes, and what survives a
``kill -9``, SIGINT or SIGTERM (real signals, to this process or to a subprocess running ``sb3-trust train``).

Runs are tiny: PPO on CartPole-v1 with 2 environments x 32 steps (rollouts of 64 steps) and a 16-unit network.
"""

from __future__ import annotations

import os
import re
import signal
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from sb3_trust import PPO, TRPO
from sb3_trust.common.checkpoints import (
    DAMAGED_SUFFIX,
    STATE_ENTRY,
    ResumableCheckpointCallback,
    TrainingInterrupted,
    checkpoint_problem,
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    read_checkpoint_state,
    rng_state,
)

N_ENVS, N_STEPS = 2, 32
ROLLOUT = N_ENVS * N_STEPS  # steps per update


def cartpole(seed: int = 0, n_envs: int = N_ENVS):
    return make_vec_env("CartPole-v1", n_envs=n_envs, seed=seed)


def small_ppo(env=None, **kwargs: Any) -> PPO:
    return PPO(
        "MlpPolicy",
        env if env is not None else cartpole(),
        n_steps=N_STEPS,
        batch_size=64,
        n_epochs=2,
        seed=0,
        policy_kwargs={"net_arch": [16], "normalize_observations": True},
        **kwargs,
    )


def tensors_equal(first: dict[str, Any], second: dict[str, Any]) -> bool:
    return first.keys() == second.keys() and all(th.equal(first[key], second[key]) for key in first)


def policy_state(model) -> dict[str, th.Tensor]:
    return {key: value.clone() for key, value in model.policy.state_dict().items()}


def optimizer_moments(model) -> list[th.Tensor]:
    """Adam's first and second moments of every parameter, in order."""
    state = model.policy.optimizer.state_dict()["state"]
    return [state[index][name].clone() for index in sorted(state) for name in ("exp_avg", "exp_avg_sq")]


class Probe(BaseCallback):
    """Records the model at every rollout start (right after an update) and can act at a given step."""

    def __init__(self, at_step: int | None = None, action: Callable[[], None] | None = None) -> None:
        super().__init__()
        self.at_step, self.action = at_step, action
        self.starts: list[dict[str, Any]] = []

    def _on_rollout_start(self) -> None:
        self.starts.append(
            {
                "num_timesteps": self.model.num_timesteps,
                "episode_num": self.model._episode_num,
                "policy": policy_state(self.model),
                "torch_rng": th.get_rng_state().clone(),
            }
        )

    def _on_step(self) -> bool:
        if self.model.num_timesteps == self.at_step and self.action is not None:
            self.action()
        return True


# --- what a checkpoint holds ------------------------------------------------------------------------------


def test_final_checkpoint_holds_the_whole_training_state(tmp_path):
    model = small_ppo()
    callback = ResumableCheckpointCallback(tmp_path, save_every=2 * ROLLOUT, keep=2)
    model.learn(600, callback=callback)  # 10 rollouts of 64: ends at 640
    assert model.num_timesteps == 640
    # written at 128, 256, 384, 512 and at the end (640); the 2 newest kept
    assert [steps for steps, _ in list_checkpoints(tmp_path)] == [512, 640]
    live_rng = rng_state(model)
    path = callback.last_checkpoint
    assert path == tmp_path / "checkpoint_640_steps.zip"

    state = read_checkpoint_state(path)
    assert state["num_timesteps"] == 640
    assert state["total_timesteps"] == 600  # what learn() was asked for
    assert state["rng"] == live_rng  # taken when training ended: nothing drew a number since
    # the last update's train/ values, which SB3 writes with the next rollout's row
    assert state["logger_values"]["train/n_updates"][0] == model._n_updates == 20  # 10 updates x 2 epochs
    assert "train/approx_kl" in state["logger_values"]

    loaded = load_checkpoint(path, env=cartpole())
    restored = loaded.model
    assert tensors_equal(policy_state(restored), policy_state(model))  # weights and normalization statistics
    assert all(th.equal(a, b) for a, b in zip(optimizer_moments(restored), optimizer_moments(model), strict=True))
    assert len(optimizer_moments(model)) == 2 * len(list(model.policy.parameters()))
    assert (restored.num_timesteps, restored._n_updates, restored._episode_num) == (
        640,
        20,
        model._episode_num,
    )
    assert list(restored.ep_info_buffer) == list(model.ep_info_buffer)
    assert len(model.ep_info_buffer) > 0
    assert rng_state(restored) == live_rng  # generators restored after load reseeded them
    assert loaded.remaining_timesteps == 0
    assert loaded.metadata == {}


def test_vec_normalize_statistics_are_saved_and_restored(tmp_path):
    env = VecNormalize(cartpole())
    model = small_ppo(env)
    model.learn(3 * ROLLOUT, callback=ResumableCheckpointCallback(tmp_path, save_every=ROLLOUT))
    live = env.obs_rms
    assert live.count > 3 * ROLLOUT  # it did learn statistics
    restored = load_checkpoint(tmp_path, env=cartpole()).model.get_vec_normalize_env()
    assert restored is not None
    assert restored.obs_rms.count == live.count
    np.testing.assert_array_equal(restored.obs_rms.mean, live.mean)
    np.testing.assert_array_equal(restored.obs_rms.var, live.var)
    with pytest.raises(ValueError, match="pass a VecEnv without VecNormalize"):
        load_checkpoint(tmp_path, env=VecNormalize(cartpole()))


# --- where checkpoints are taken: real signals to this process ------------------------------------------------


def test_sigint_in_the_middle_of_a_rollout_saves_the_state_of_the_last_update(tmp_path):
    # the signal arrives 20 steps into the third rollout (steps 128..192)
    probe = Probe(at_step=2 * ROLLOUT + 20, action=lambda: os.kill(os.getpid(), signal.SIGINT))
    model = small_ppo()
    with pytest.raises(TrainingInterrupted) as raised:
        model.learn(10 * ROLLOUT, callback=[probe, ResumableCheckpointCallback(tmp_path)])
    interruption = raised.value
    assert isinstance(interruption, KeyboardInterrupt)
    assert interruption.exit_status == 130
    assert interruption.checkpoint == tmp_path / "checkpoint_128_steps.zip"
    assert model.num_timesteps == 2 * ROLLOUT + 20  # training stopped at the next step
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers given back

    # the checkpoint is the third rollout's start: parameters after the second update, its counters
    start = probe.starts[2]
    assert start["num_timesteps"] == 128
    checkpoint = load_checkpoint(tmp_path, env=cartpole())
    assert checkpoint.num_timesteps == checkpoint.model.num_timesteps == 128
    assert tensors_equal(policy_state(checkpoint.model), start["policy"])
    assert checkpoint.model._episode_num == start["episode_num"]
    assert th.equal(th.get_rng_state(), start["torch_rng"])
    assert checkpoint.remaining_timesteps == 10 * ROLLOUT - 128


def test_sigterm_during_an_update_saves_the_state_after_it(tmp_path):
    model = small_ppo()
    update = model.train
    updates = []

    def train_with_a_signal() -> None:
        updates.append(model.num_timesteps)
        if len(updates) == 2:
            os.kill(os.getpid(), signal.SIGTERM)  # handled between bytecodes: before the update starts
        update()

    model.train = train_with_a_signal  # type: ignore[method-assign]
    probe = Probe()
    with pytest.raises(TrainingInterrupted) as raised:
        model.learn(10 * ROLLOUT, callback=[probe, ResumableCheckpointCallback(tmp_path)])
    assert raised.value.exit_status == 143
    assert updates == [64, 128]  # the second update ran to its end
    checkpoint = load_checkpoint(tmp_path)
    assert checkpoint.num_timesteps == 128
    assert checkpoint.model._n_updates == 4  # 2 updates x 2 epochs
    assert tensors_equal(policy_state(checkpoint.model), probe.starts[2]["policy"])


def test_a_resumed_run_ends_at_the_uninterrupted_step_count_and_is_reproducible(tmp_path):
    total = 10 * ROLLOUT - 10  # not a whole number of rollouts: learn() ends at the next multiple, 640
    uninterrupted = small_ppo().learn(total)
    assert uninterrupted.num_timesteps == 640
    probe = Probe(at_step=3 * ROLLOUT + 6, action=lambda: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(TrainingInterrupted):
        small_ppo().learn(total, callback=[probe, ResumableCheckpointCallback(tmp_path)])

    finals = []
    for _ in range(2):
        checkpoint = load_checkpoint(tmp_path, env=cartpole())
        assert checkpoint.num_timesteps == 192
        model = checkpoint.model
        model.learn(checkpoint.remaining_timesteps, reset_num_timesteps=False)
        assert model.num_timesteps == uninterrupted.num_timesteps == 640
        assert model._n_updates == uninterrupted._n_updates == 20
        finals.append(policy_state(model))
    # same checkpoint, same run: the generators are restored and the environments reseeded from (seed, step)
    assert tensors_equal(finals[0], finals[1])


# --- finding the newest complete checkpoint ---------------------------------------------------------------------


def test_damaged_or_half_written_checkpoints_are_never_picked(tmp_path):
    model = small_ppo()
    model.learn(4 * ROLLOUT, callback=ResumableCheckpointCallback(tmp_path, save_every=ROLLOUT, keep=3))
    assert [steps for steps, _ in list_checkpoints(tmp_path)] == [128, 192, 256]
    newest = tmp_path / "checkpoint_256_steps.zip"
    # a write cut short leaves a temporary file, never a checkpoint's name
    (tmp_path / ".checkpoint_320_steps.zip.999.tmp").write_bytes(newest.read_bytes()[:1000])
    # the newest file damaged after its rename (a disk fault): cut to 60 % of its length
    newest.write_bytes(newest.read_bytes()[: int(newest.stat().st_size * 0.6)])
    skipped: list[tuple[Path, str]] = []
    assert latest_checkpoint(tmp_path, skipped=skipped) == tmp_path / "checkpoint_192_steps.zip"
    assert skipped == [(newest, f"{newest} is a truncated or damaged zip file")]
    # a model zip without the state entry is not a checkpoint either
    with zipfile.ZipFile(tmp_path / "checkpoint_192_steps.zip") as archive:
        assert STATE_ENTRY in archive.namelist()
    model.save(tmp_path / "checkpoint_64_steps.zip")
    assert "not a checkpoint" in str(checkpoint_problem(tmp_path / "checkpoint_64_steps.zip"))

    # training on from the newest complete one sets the damaged file aside and removes the temporary one
    checkpoint = load_checkpoint(tmp_path, env=cartpole())
    checkpoint.model.learn(
        2 * ROLLOUT, reset_num_timesteps=False, callback=ResumableCheckpointCallback(tmp_path, ROLLOUT)
    )
    # written at 256 and 320; the 3 newest kept (the model zip at 64, the oldest, is removed)
    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "checkpoint_192_steps.zip",
        "checkpoint_256_steps.zip",
        "checkpoint_256_steps.zip" + DAMAGED_SUFFIX,
        "checkpoint_320_steps.zip",
    ]
    assert checkpoint_problem(tmp_path / "checkpoint_256_steps.zip") is None  # written again, complete


def test_a_folder_with_a_later_checkpoint_is_refused(tmp_path):
    small_ppo().learn(2 * ROLLOUT, callback=ResumableCheckpointCallback(tmp_path, save_every=ROLLOUT))
    with pytest.raises(ValueError, match="holds a checkpoint of step 128, later than this model's step 0"):
        small_ppo().learn(ROLLOUT, callback=ResumableCheckpointCallback(tmp_path, save_every=ROLLOUT))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"save_every": 0}, "save_every must be a positive integer or None, got 0"),
        ({"save_every": 1.5}, "save_every must be a positive integer or None, got 1.5"),
        ({"keep": 0}, "keep must be a positive integer, got 0"),
    ],
)
def test_callback_arguments_are_checked(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ResumableCheckpointCallback(tmp_path, **kwargs)


def test_load_checkpoint_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_checkpoint(tmp_path / "absent.zip")
    with pytest.raises(ValueError, match="holds no complete checkpoint"):
        load_checkpoint(tmp_path)
    TRPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32).save(tmp_path / "model.zip")
    with pytest.raises(ValueError, match="is a model zip, not a checkpoint"):
        load_checkpoint(tmp_path / "model.zip")
