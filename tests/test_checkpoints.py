"""Resumable checkpoints: what a checkpoint holds, where it is taken, how a run resumes, and what survives a
``kill -9``, SIGINT or SIGTERM (real signals, to this process or to a subprocess running ``sb3-trust train``).

Runs are tiny: PPO on CartPole-v1 with 2 environments x 32 steps (rollouts of 64 steps) and a 16-unit network.
"""

from __future__ import annotations

import csv
import json
import math
import os
import pickle
import random
import re
import signal
import subprocess
import sys
import time
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from sb3_trust import PPO, TRPO
from sb3_trust.cli import main
from sb3_trust.common.checkpoints import (
    DAMAGED_SUFFIX,
    PICKLED_VEC_NORMALIZE_ENTRY,
    STATE_ENTRY,
    VEC_NORMALIZE_ENTRY,
    ResumableCheckpointCallback,
    TrainingInterrupted,
    checkpoint_problem,
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    read_checkpoint_state,
    restore_vec_normalize,
    rng_state,
    save_checkpoint,
)
from sb3_trust.common.safe_load import SAFE_DATA_ENTRY, SafeLoadError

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


# --- nothing pickled: checkpoints load on the safe path (issue 14) -----------------------------------------------


@pytest.fixture
def no_unpickling(monkeypatch):
    """pickle, cloudpickle and a torch.load without weights_only=True fail if called."""

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("unpickled")

    load = th.load

    def weights_only(*args: Any, **kwargs: Any) -> Any:
        assert kwargs.get("weights_only") is True
        return load(*args, **kwargs)

    for module, name in ((pickle, "loads"), (pickle, "load"), (cloudpickle, "loads")):
        monkeypatch.setattr(module, name, refuse)
    monkeypatch.setattr(th, "load", weights_only)


def vec_normalized_run(folder: Path) -> Path:
    """A run with VecNormalize, stopped after 3 updates of 10; its checkpoint of step 192."""
    env = VecNormalize(cartpole())
    probe = Probe(at_step=3 * ROLLOUT + 6, action=lambda: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(TrainingInterrupted) as raised:
        small_ppo(env).learn(10 * ROLLOUT, callback=[probe, ResumableCheckpointCallback(folder)])
    assert raised.value.checkpoint is not None
    return raised.value.checkpoint


def as_format_1(path: Path, target: Path) -> Path:
    """The checkpoint as the previous sb3-trust wrote it: format 1, no JSON form of the model's pickled data, the
    VecNormalize statistics as a pickle (of the same object: restored from the JSON, then pickled)."""
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    state = json.loads(entries[STATE_ENTRY])
    state["format"] = 1
    entries[STATE_ENTRY] = json.dumps(state).encode()
    vec_normalize = restore_vec_normalize(json.loads(entries.pop(VEC_NORMALIZE_ENTRY)), cartpole())
    vec_normalize.venv = None  # what a pickled VecNormalize holds (its __getstate__ drops the wrapped env)
    entries[PICKLED_VEC_NORMALIZE_ENTRY] = pickle.dumps(vec_normalize)
    del entries[SAFE_DATA_ENTRY]
    target.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(target / path.name, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    return target / path.name


def test_a_checkpoint_pickles_nothing_and_loads_without_unpickling(tmp_path, python_sigint, no_unpickling):
    path = vec_normalized_run(tmp_path)
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        statistics = json.loads(archive.read(VEC_NORMALIZE_ENTRY))
    assert not [name for name in names if name.endswith(".pkl")]
    assert SAFE_DATA_ENTRY in names
    assert {"obs_rms", "ret_rms", "clip_obs", "gamma", "training"} <= set(statistics)
    checkpoint = load_checkpoint(path, env=cartpole())  # with pickle and cloudpickle refusing
    restored = checkpoint.model.get_vec_normalize_env()
    assert restored is not None
    # the observations of the first reset (one per env) and of the 3 rollouts, and SB3's epsilon: 2 + 192 + 1e-4
    assert restored.obs_rms.count == N_ENVS + 3 * ROLLOUT + 1e-4
    episodes = list(checkpoint.model.ep_info_buffer)  # the episode buffers too: CartPole pays 1 per step
    assert episodes
    assert all(episode["r"] == episode["l"] for episode in episodes)


def test_a_safe_resumption_equals_the_pickled_one(tmp_path, python_sigint):
    """From the same state, saved as this sb3-trust writes it and as the previous one wrote it (format 1, read by
    unpickling as before): the resumed runs end with the same parameters and VecNormalize statistics."""
    path = vec_normalized_run(tmp_path / "run")
    old = as_format_1(path, tmp_path / "old")
    finals = []
    for checkpoint_path, trust_pickles in ((path, False), (old, True)):
        checkpoint = load_checkpoint(checkpoint_path, env=cartpole(), trust_pickles=trust_pickles)
        model = checkpoint.model
        model.learn(checkpoint.remaining_timesteps, reset_num_timesteps=False)
        assert model.num_timesteps == 10 * ROLLOUT
        statistics = model.get_vec_normalize_env()
        assert statistics is not None
        finals.append((policy_state(model), optimizer_moments(model), statistics.obs_rms.mean, statistics.ret_rms.var))
    assert tensors_equal(finals[0][0], finals[1][0])
    assert all(th.equal(a, b) for a, b in zip(finals[0][1], finals[1][1], strict=True))
    np.testing.assert_array_equal(finals[0][2], finals[1][2])
    np.testing.assert_array_equal(finals[0][3], finals[1][3])


def test_a_checkpoint_of_format_1_needs_trust_pickles(tmp_path, python_sigint, capsys):
    old = as_format_1(vec_normalized_run(tmp_path / "new"), tmp_path / "old")
    with pytest.raises(SafeLoadError) as raised:
        load_checkpoint(old, env=cartpole())
    assert str(raised.value) == (
        f"{old} is a checkpoint of format 1 (an earlier sb3-trust), which pickles its training state (its "
        "'vec_normalize.pkl' entry); the safe loader does not read it: if you trust the file, load it with "
        "trust_pickles=True (--trust-pickles on the command line)"
    )
    assert load_checkpoint(old, env=cartpole(), trust_pickles=True).num_timesteps == 192

    # the command line: a run of the previous sb3-trust, stopped after its checkpoint of step 32
    folder = tmp_path / "cli"
    train = ["train", "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", "64", "--seed", "0", "--output"]
    options = ["--checkpoint-every", "32", "--n-eval-episodes", "1", "--no-progress-bar", "-p", "n_steps=32"]
    assert main([*train, str(folder), *options, "batch_size=32", "normalize=true"]) == 0
    for name in ("model.zip", "evaluation.json"):
        (folder / name).unlink()
    for _, path in list_checkpoints(folder / "checkpoints"):
        with zipfile.ZipFile(path) as archive:
            entries = {name: archive.read(name) for name in archive.namelist() if name != SAFE_DATA_ENTRY}
        state = json.loads(entries[STATE_ENTRY])
        entries[STATE_ENTRY] = json.dumps({**state, "format": 1}).encode()
        with zipfile.ZipFile(path, "w") as archive:
            for name, content in entries.items():
                archive.writestr(name, content)
    capsys.readouterr()
    assert main(["train", "--resume", str(folder), "--no-progress-bar"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"sb3-trust: error: --resume {folder}: ")
    assert "checkpoint of format 1" in lines[0]
    assert "--trust-pickles" in lines[0]
    assert main(["train", "--resume", str(folder), "--no-progress-bar", "--trust-pickles"]) == 0
    assert PPO.load(folder / "model.zip").num_timesteps == 64


# --- where checkpoints are taken: real signals to this process ------------------------------------------------


@pytest.fixture
def python_sigint():
    """Python's own Ctrl-C handler during the test: a process started in the background (CI, nohup) inherits
    SIGINT ignored, and Python then leaves it ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_sigint_in_the_middle_of_a_rollout_saves_the_state_of_the_last_update(tmp_path, python_sigint):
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
    assert interruption.checkpoint is not None
    assert rng_state(checkpoint.model) == read_checkpoint_state(interruption.checkpoint)["rng"]  # restored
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


def test_signals_after_learn_failed_are_not_swallowed(tmp_path, python_sigint):
    # learn() left by an exception never calls on_training_end: the callback's handlers are still installed
    def fail() -> None:
        raise ArithmeticError("a failing update")

    model = small_ppo()
    model.train = fail  # type: ignore[method-assign]
    with pytest.raises(ArithmeticError):
        model.learn(2 * ROLLOUT, callback=ResumableCheckpointCallback(tmp_path))

    # Ctrl-C outside learn() is Python's KeyboardInterrupt again, and then the default handler is back
    def interrupt_this_process() -> None:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)  # the handler runs at the next bytecode; the sleep bounds the wait if it does not raise

    with pytest.raises(KeyboardInterrupt) as raised:
        interrupt_this_process()
    assert type(raised.value) is KeyboardInterrupt
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert list_checkpoints(tmp_path) == []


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


# --- sb3-trust train in a subprocess: kill -9, SIGINT, SIGTERM --------------------------------------------------

# Runs `sb3-trust train` (cli.main) after optional hooks that make a moment last, so that the test can kill
# the process right then: the n-th checkpoint write stops half-way (half the zip is in its temporary file,
# cut at the fsync before the rename), or the final evaluation hangs (model.zip written, evaluation.json not).
DRIVER = r"""
import os, re, sys, time
from pathlib import Path

marker = os.environ.get("SB3_TRUST_TEST_MARKER", "")
hang_at_write = int(os.environ.get("SB3_TRUST_TEST_HANG_AT_WRITE", "0"))
if hang_at_write:
    real_fsync, writes = os.fsync, []

    def fsync(descriptor):
        name = os.readlink(f"/proc/self/fd/{descriptor}")
        if re.search(r"/\.checkpoint_\d+_steps\.zip\.\d+\.tmp$", name):
            writes.append(name)
            if len(writes) == hang_at_write:
                os.ftruncate(descriptor, os.fstat(descriptor).st_size // 2)
                Path(marker).write_text(name)
                time.sleep(600)
        real_fsync(descriptor)

    os.fsync = fsync
if os.environ.get("SB3_TRUST_TEST_HANG_IN_EVALUATION"):
    import sb3_trust.training as training

    def evaluate(*args, **kwargs):
        Path(marker).write_text("evaluating")
        time.sleep(600)

    training.evaluate = evaluate

from sb3_trust.cli import main

raise SystemExit(main(sys.argv[1:]))
"""
TIMEOUT = 120.0  # seconds any one wait may take on a loaded machine


def tiny_run(total: int, output: Path, *extra: str) -> list[str]:
    return [
        "train", "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", str(total), "--seed", "0",
        "--n-envs", str(N_ENVS), "-p", f"n_steps={N_STEPS}", "batch_size=64", "n_epochs=2",
        "policy_kwargs=dict(net_arch=[16])", "--no-progress-bar", "--n-eval-episodes", "1",
        *extra, "--output", str(output),
    ]  # fmt: skip


class Process:
    """``sb3-trust`` (through DRIVER) in a subprocess, its output in files (a pipe could fill and block it)."""

    def __init__(self, args: list[str], logs: Path, *, new_session: bool = False, **hooks: str) -> None:
        logs.mkdir(parents=True, exist_ok=True)
        self.stdout_path, self.stderr_path = logs / "stdout.txt", logs / "stderr.txt"
        self.marker = logs / "marker"
        env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
        env.update({f"SB3_TRUST_TEST_{key.upper()}": value for key, value in hooks.items()})
        env["SB3_TRUST_TEST_MARKER"] = str(self.marker)
        with self.stdout_path.open("w") as stdout, self.stderr_path.open("w") as stderr:
            self.popen = subprocess.Popen(
                [sys.executable, "-c", DRIVER, *args],
                stdout=stdout,
                stderr=stderr,
                env=env,
                start_new_session=new_session,
            )
        self.started = time.monotonic()

    @property
    def stdout(self) -> str:
        return self.stdout_path.read_text()

    @property
    def stderr(self) -> str:
        return self.stderr_path.read_text()

    def wait_for(self, condition: Callable[[], bool], what: str) -> None:
        deadline = time.monotonic() + TIMEOUT
        while not condition():
            assert self.popen.poll() is None, f"exited ({self.popen.returncode}) before {what}: {self.stderr}"
            assert time.monotonic() < deadline, f"timed out waiting for {what}: {self.stderr}"
            time.sleep(0.02)

    def kill(self) -> None:
        assert self.popen.poll() is None, f"exited before the kill: {self.stderr}"
        self.popen.kill()  # SIGKILL
        assert self.popen.wait(timeout=TIMEOUT) == -signal.SIGKILL

    def finish(self) -> int:
        return self.popen.wait(timeout=TIMEOUT)


def newest_step(folder: Path) -> int:
    found = list_checkpoints(folder / "checkpoints")
    return found[-1][0] if found else -1


def check_resumable(folder: Path, *, total: int, at_least: int) -> int:
    """After a kill: every file named as a checkpoint is complete, and the newest loads; its step."""
    named = list_checkpoints(folder / "checkpoints")
    assert named, "no checkpoint"
    assert all(checkpoint_problem(path) is None for _, path in named)  # an interrupted write replaced none
    newest = latest_checkpoint(folder / "checkpoints")
    assert newest == named[-1][1]
    state = read_checkpoint_state(newest)
    assert state["total_timesteps"] == total
    assert state["metadata"]["run"] == {
        "algo": "ppo", "env_id": "CartPole-v1", "seed": 0, "vec_env": "dummy", "n_envs": 2, "n_timesteps": total,
    }  # fmt: skip
    checkpoint = load_checkpoint(newest)
    assert checkpoint.model.num_timesteps == state["num_timesteps"] == named[-1][0]
    assert checkpoint.num_timesteps % ROLLOUT == 0  # taken at a rollout boundary
    assert checkpoint.num_timesteps >= at_least  # never older than one found before
    return checkpoint.num_timesteps


def resumed_from(process: Process) -> Path | None:
    found = re.search(r"^sb3-trust: resuming from (\S+) \(step \d+ of \d+\)$", process.stderr, re.MULTILINE)
    return Path(found[1]) if found else None


def progress_steps(folder: Path) -> list[int]:
    with (folder / "progress.csv").open() as file:
        return [int(row["time/total_timesteps"]) for row in csv.DictReader(file)]


def test_kill_9_at_any_moment_then_resume_ends_at_the_exact_step_count(tmp_path, capsys):
    total = 15_000
    final = ROLLOUT * math.ceil(total / ROLLOUT)  # 15_040: an uninterrupted run ends at the next whole rollout
    folder = tmp_path / "run"
    seed = int(os.environ.get("SB3_TRUST_TEST_SEED", time.time_ns() % 10_000))
    moments = random.Random(seed)
    note = f"(kill moments drawn with SB3_TRUST_TEST_SEED={seed})"
    command = tiny_run(total, folder, "--checkpoint-every", "512")

    # 1. killed while writing its third checkpoint (at step 1536), half of which is on disk
    first = Process(command, tmp_path / "1", hang_at_write="3")
    first.wait_for(first.marker.is_file, "the third checkpoint write")
    first.kill()
    temporary = Path(first.marker.read_text())
    assert temporary.parent == folder / "checkpoints"
    assert temporary.is_file()
    assert checkpoint_problem(temporary) is not None  # half a zip
    assert [steps for steps, _ in list_checkpoints(folder / "checkpoints")] == [512, 1024]
    steps = check_resumable(folder, total=total, at_least=1024)
    assert steps == 1024

    # 2. resumed, then killed at a random moment in its first 1.5 s (starting up, or training)
    resume = ["train", "--resume", str(folder), "--no-progress-bar"]
    second = Process(resume, tmp_path / "2")
    delay = moments.uniform(0.0, 1.5)
    second.wait_for(lambda: time.monotonic() - second.started > delay, f"{delay:.2f} s {note}")
    second.kill()
    assert resumed_from(second) in (None, folder / "checkpoints" / "checkpoint_1024_steps.zip"), note
    steps = check_resumable(folder, total=total, at_least=steps)

    # 3. resumed, then killed at a random moment of training: 1 to 4 checkpoints on, then up to 0.3 s more
    third = Process(resume, tmp_path / "3")
    target = steps + moments.randint(1, 4) * 512
    third.wait_for(lambda: newest_step(folder) >= target, f"a checkpoint at step {target} {note}")
    time.sleep(moments.uniform(0.0, 0.3))
    third.kill()
    assert resumed_from(third) == latest_checkpoint_before(steps, folder), note
    assert not temporary.exists()  # the half-written file, removed when training resumed
    steps = check_resumable(folder, total=total, at_least=target)
    assert steps < final, note

    # 4. resumed, then killed during the final evaluation: training is over, model.zip is written
    fourth = Process(resume, tmp_path / "4", hang_in_evaluation="1")
    fourth.wait_for(fourth.marker.is_file, "the final evaluation")
    fourth.kill()
    assert PPO.load(folder / "model.zip").num_timesteps == final
    assert not (folder / "evaluation.json").exists()
    assert check_resumable(folder, total=total, at_least=steps) == final  # the checkpoint at the end

    # 5. resumed: writes the missing outputs
    fifth = Process(resume, tmp_path / "5")
    assert fifth.finish() == 0, fifth.stderr
    assert "Traceback" not in fifth.stderr
    assert f"training had finished at {final} steps; wrote the outputs missing from {folder}" in fifth.stdout
    for name in ["model.zip", "evaluation.json", "learning_curve.png", "episodes.csv", "progress.csv"]:
        assert (folder / name).is_file(), name
    assert PPO.load(folder / "model.zip").num_timesteps == final
    # the logs hold each step once: rows written after a checkpoint by a killed process were dropped
    expected_steps = list(range(ROLLOUT, final + 1, ROLLOUT))
    assert progress_steps(folder) == expected_steps, note
    with (folder / "progress.csv").open() as file:
        iterations = [int(row["time/iterations"]) for row in csv.DictReader(file)]
    assert iterations == list(range(1, len(expected_steps) + 1))
    assert tensorboard_steps(folder, "time/fps") == expected_steps, note
    with (folder / "episodes.csv").open() as file:
        episode_steps = [int(row["timestep"]) for row in csv.DictReader(file)]
    assert episode_steps == sorted(episode_steps)
    assert 0 < episode_steps[-1] <= final
    # CartPole episodes last at least 8 steps: 2 environments finish at most 2 * final / 8 of them
    assert 10 < len(episode_steps) <= 2 * final // 8
    # the 3 newest checkpoints are kept, and no temporary file is left
    assert [steps for steps, _ in list_checkpoints(folder / "checkpoints")][-1] == final
    assert len(list((folder / "checkpoints").iterdir())) == 3
    # the train command, then each resume that got as far as loading (the one killed starting up may not have)
    commands = (folder / "command.txt").read_text().splitlines()
    assert commands[0].startswith("sb3-trust train --algo ppo --env CartPole-v1 --n-timesteps 15000")
    assert commands[1:] == [f"sb3-trust train --resume {folder} --no-progress-bar"] * (len(commands) - 1)
    assert 4 <= len(commands) <= 5

    # a checkpoint is a model zip: eval finds its environment in the run's folder
    newest = latest_checkpoint(folder / "checkpoints")
    assert main(["eval", str(newest), "--n-episodes", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["env_id"] == "CartPole-v1"

    # 6. resumed once more: nothing to do
    sixth = Process(resume, tmp_path / "6")
    assert sixth.finish() == 0, sixth.stderr
    assert (
        sixth.stdout.strip()
        == f"nothing to resume: {folder} finished training at {final} steps and wrote all its outputs"
    )


def latest_checkpoint_before(steps: int, folder: Path) -> Path:
    return folder / "checkpoints" / f"checkpoint_{steps}_steps.zip"


def tensorboard_steps(folder: Path, tag: str) -> list[int]:
    """The steps of ``tag``'s events in the folder's event files as TensorBoard shows them (a restarted
    writer's ``purge_step`` hides the earlier files' events from that step on)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(folder))
    accumulator.Reload()
    return [event.step for event in accumulator.Scalars(tag)]


def test_sigint_and_sigterm_save_a_checkpoint_and_exit_cleanly(tmp_path):
    # SIGINT as Ctrl-C sends it: to the whole process group, subprocess environments included
    interrupted = Process(
        tiny_run(20_000, tmp_path / "sigint", "--vec-env", "subproc"), tmp_path / "sigint_logs", new_session=True
    )
    # SIGTERM as `kill` sends it: to the main process only
    terminated = Process(tiny_run(8_000, tmp_path / "sigterm"), tmp_path / "sigterm_logs")
    # each signalled once its run has written three rows (three updates) of progress.csv
    pending: dict[Process, Callable[[int], None]] = {
        interrupted: lambda pid: os.killpg(pid, signal.SIGINT),
        terminated: lambda pid: os.kill(pid, signal.SIGTERM),
    }
    deadline = time.monotonic() + TIMEOUT
    while pending:
        for process, send in list(pending.items()):
            assert process.popen.poll() is None, f"exited before the signal: {process.stderr}"
            if len(progress_rows(Path(process.popen.args[-1]))) >= 3:  # --output is the last argument
                send(process.popen.pid)
                del pending[process]
        assert time.monotonic() < deadline, "timed out waiting for three updates"
        time.sleep(0.02)
    for process, name, status, total in [(interrupted, "SIGINT", 130, 20_000), (terminated, "SIGTERM", 143, 8_000)]:
        folder = Path(process.popen.args[-1])
        assert process.finish() == status, process.stderr
        assert "Traceback" not in process.stderr
        assert process.stdout == ""
        lines = process.stderr.splitlines()
        assert lines[0] == (
            f"{name} received: stopping at the next step and saving a checkpoint (send it again to stop at once, "
            "without saving)"
        )
        found = re.fullmatch(
            rf"sb3-trust: interrupted by {name}; saved the state after step (\d+) to (\S+); "
            rf"resume with: sb3-trust train --resume {re.escape(str(folder))}",
            lines[-1],
        )
        assert found, lines
        assert len(lines) == 2
        steps, path = int(found[1]), Path(found[2])
        assert [path] == [checkpoint for _, checkpoint in list_checkpoints(folder / "checkpoints")]
        assert check_resumable_signal(path, total=total) == steps
        assert 3 * ROLLOUT <= steps < total
        assert max(progress_steps(folder)) >= steps  # the logs reached the disk
        assert not (folder / "model.zip").exists()

    # the SIGTERM run resumed: ends where it would have, each step logged once
    folder = tmp_path / "sigterm"
    resumed = Process(["train", "--resume", str(folder), "--no-progress-bar"], tmp_path / "resume_logs")
    assert resumed.finish() == 0, resumed.stderr
    final = ROLLOUT * math.ceil(8_000 / ROLLOUT)
    assert f"trained PPO on CartPole-v1: {final} steps in " in resumed.stdout
    assert PPO.load(folder / "model.zip").num_timesteps == final
    assert progress_steps(folder) == list(range(ROLLOUT, final + 1, ROLLOUT))


def progress_rows(folder: Path) -> list[str]:
    path = folder / "progress.csv"
    return path.read_text().splitlines()[1:] if path.is_file() else []


def check_resumable_signal(path: Path, *, total: int) -> int:
    state = read_checkpoint_state(path)
    assert state["total_timesteps"] == total
    model = load_checkpoint(path).model
    assert model.num_timesteps == state["num_timesteps"]
    assert model.num_timesteps % ROLLOUT == 0
    assert model._n_updates == 2 * model.num_timesteps // ROLLOUT  # the parameters are those of that step
    return model.num_timesteps


# --- the command line's resume errors ------------------------------------------------------------------------


@pytest.fixture
def run_folder_without_checkpoint(tmp_path) -> Path:
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "config.yml").write_text("CartPole-v1:\n  n_timesteps: 1000\n")
    return folder


TRAIN_NEW = ["--algo", "ppo", "--env", "CartPole-v1"]
# case: (arguments after `train`, text of the one stderr line); {run} holds config.yml only, {tmp} is its parent
BAD_RESUME_INPUTS = {
    "run option with resume": (
        ["--resume", "{run}", "--algo", "ppo"],
        "--resume continues the run recorded in {run} with its own settings; drop --algo",
    ),
    "override with resume": (["--resume", "{run}", "-p", "gamma=0.9"], "with its own settings; drop -p"),
    "missing folder": (["--resume", "{tmp}/absent"], "--resume {tmp}/absent: no such folder"),
    "not a run folder": (
        ["--resume", "{tmp}"],
        "--resume {tmp}: not the output folder of 'sb3-trust train' (no config.yml)",
    ),
    "no checkpoint": (
        ["--resume", "{run}"],
        "--resume {run}: no complete checkpoint in {run}/checkpoints (the run stopped before its first one)",
    ),
    "no algorithm": (["--env", "CartPole-v1"], "the following arguments are required: --algo (or --resume DIR)"),
    "checkpoint every 0": (
        [*TRAIN_NEW, "--checkpoint-every", "0"],
        "argument --checkpoint-every: expected a positive integer, got '0'",
    ),
    "keep -1": ([*TRAIN_NEW, "--keep-checkpoints", "-1"], "argument --keep-checkpoints: expected a positive integer"),
}


@pytest.mark.parametrize("case", list(BAD_RESUME_INPUTS))
def test_bad_resume_input(run_folder_without_checkpoint, capsys, case):
    arguments, message = BAD_RESUME_INPUTS[case]
    run, tmp = run_folder_without_checkpoint, run_folder_without_checkpoint.parent
    assert main(["train", *(argument.format(run=run, tmp=tmp) for argument in arguments)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust: error: ")
    assert message.format(run=run, tmp=tmp) in lines[0]
    assert captured.out == ""
    assert sorted(path.name for path in tmp.iterdir()) == ["run"]  # nothing written
    assert sorted(path.name for path in run.iterdir()) == ["config.yml"]


# --- a damaged state entry: one line, never a traceback ---------------------------------------------------------


def with_state(path: Path, change: Callable[[dict[str, Any]], Any] | bytes) -> Path:
    """``path`` with its state entry changed in place (``change`` edits the JSON), or replaced by bytes."""
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    if isinstance(change, bytes):
        entries[STATE_ENTRY] = change
    else:
        state = json.loads(entries[STATE_ENTRY])
        change(state)
        entries[STATE_ENTRY] = json.dumps(state).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    return path


def _set(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda state: state.update({key: value})


def _set_rng(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda state: state["rng"].update({key: value})


def _cut_numpy_keys(state: dict[str, Any]) -> None:
    state["rng"]["numpy"][1] = state["rng"]["numpy"][1][:100]  # MT19937 has 624 keys


DAMAGED_STATES: dict[str, tuple[Callable[[dict[str, Any]], Any] | None, str]] = {
    "truncated": (None, "its sb3_trust_checkpoint.json entry is not JSON ("),
    "num_timesteps a string": (_set("num_timesteps", "many"), "its num_timesteps is 'many', not a count of steps"),
    "total_timesteps negative": (_set("total_timesteps", -1), "its total_timesteps is '-1', not a count of steps"),
    "rng missing": (_set("rng", None), "it holds no states of the random generators ('rng')"),
    "python state garbled": (_set_rng("python", [3, "x", None]), "its 'rng' 'python' entry is not a state of"),
    "numpy state garbled": (_set_rng("numpy", {"a": 1}), "its 'rng' 'numpy' entry is not a state of NumPy's"),
    "torch state a number": (_set_rng("torch", 5), "its 'rng' 'torch' or 'cuda' entry is not a text"),
    "logger values garbled": (_set("logger_values", {"train/loss": 0.5}), "its logger_values are not [value, "),
    "metadata a list": (_set("metadata", [1, 2]), "its metadata is not a mapping"),
    # of the right types, but not a state: found when restored
    "numpy keys cut short": (_cut_numpy_keys, "its random generators' states cannot be restored ("),
    "torch state not base64": (_set_rng("torch", "&&&"), "its random generators' states cannot be restored ("),
}


@pytest.mark.parametrize("case", list(DAMAGED_STATES))
def test_a_damaged_state_entry_is_one_line(tmp_path, case):
    change, expected = DAMAGED_STATES[case]
    model = small_ppo()
    model.learn(ROLLOUT)
    path = save_checkpoint(model, tmp_path)
    if change is None:
        with zipfile.ZipFile(path) as archive:
            text = archive.read(STATE_ENTRY)
        with_state(path, text[: len(text) // 2])
    else:
        with_state(path, change)
    with pytest.raises(ValueError, match="damaged checkpoint state") as raised:
        load_checkpoint(path, env=cartpole())
    message = str(raised.value)
    assert message.startswith(f"{path}: damaged checkpoint state: {expected}"), message
    assert "\n" not in message


def test_resume_of_a_run_with_damaged_state_entries_exits_2(tmp_path, capsys):
    folder = tmp_path / "run"
    assert main(tiny_run(2 * ROLLOUT, folder, "--checkpoint-every", str(ROLLOUT))) == 0
    for name in ("model.zip", "evaluation.json"):
        (folder / name).unlink()
    checkpoints = [path for _, path in list_checkpoints(folder / "checkpoints")]  # by step
    assert [path.name for path in checkpoints] == ["checkpoint_64_steps.zip", "checkpoint_128_steps.zip"]
    capsys.readouterr()
    # the run settings garbled in every checkpoint: --resume names the problem in one line
    for path in checkpoints:
        with_state(path, lambda state: state["metadata"]["run"].update(algo=7))
    assert main(["train", "--resume", str(folder), "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert f"{checkpoints[-1]}: damaged checkpoint state: its run settings are not those" in err
    assert "Traceback" not in err
    # the generators' states garbled in every checkpoint: each is skipped with a note, then one error line
    for path in checkpoints:
        with_state(path, _set_rng("python", "garbled"))
    assert main(["train", "--resume", str(folder), "--no-progress-bar"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines[:2] == [
        f"sb3-trust: skipping checkpoint {path}: {path}: damaged checkpoint state: its 'rng' 'python' entry is not "
        "a state of Python's generator"
        for path in reversed(checkpoints)
    ]
    assert len(lines) == 3
    assert lines[2].startswith(f"sb3-trust: error: --resume {folder}: no complete checkpoint in ")
