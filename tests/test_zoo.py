"""rl_zoo3's own ``train`` with sb3-trust's algorithms registered (``python -m sb3_trust.zoo``, sb3_trust/zoo.py).

The training runs are subprocesses of the documented command at a tiny budget (two rollouts): they check that
rl_zoo3 builds sb3-trust's model from ``zoo_configs/`` and saves a zip that sb3-trust's class loads, not how well
it learns.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import optuna
import pytest
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS
from sb3_contrib import TRPO as ContribTRPO
from stable_baselines3 import PPO as SB3PPO
from stable_baselines3.common.utils import LinearSchedule

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.config import BadInput, load_zoo_file, parse_policy_kwargs
from sb3_trust.tuning.spaces import SpaceContext, dimensions_of
from sb3_trust.zoo import ZOO_ALGOS, main, register, translate_entry, zoo_argv

ROOT = Path(__file__).resolve().parent.parent
ZOO_CONFIGS = ROOT / "zoo_configs"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def test_register_adds_trust_algorithms_beside_the_zoo_ones() -> None:
    register()
    assert (ALGOS["trust_trpo"], ALGOS["trust_ppo"], ALGOS["trust_a2c"]) == (TRPO, PPO, A2C)
    # the zoo's own names still mean the reference implementations
    assert (ALGOS["trpo"], ALGOS["ppo"]) == (ContribTRPO, SB3PPO)
    assert set(ZOO_ALGOS) <= set(HYPERPARAMS_SAMPLER)
    assert set(ZOO_ALGOS) <= set(HYPERPARAMS_CONVERTER)


def comparable(value: Any) -> Any:
    """``value`` with schedules as (start, end, end_fraction): two dicts of arguments compare by value."""
    if isinstance(value, LinearSchedule):
        return ("lin", value.start, value.end, value.end_fraction)
    if isinstance(value, dict):
        return {key: comparable(item) for key, item in value.items()}
    return value


@pytest.mark.parametrize("zoo_name", list(ZOO_ALGOS))
def test_samplers_give_constructor_arguments(zoo_name: str) -> None:
    register()
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(10):
        trial = study.ask()
        sampled = HYPERPARAMS_SAMPLER[zoo_name](trial, 1, 1, {})
        # every sampled name is an argument of the constructor (no one_minus_gamma, no batch_size_pow)
        assert set(sampled) <= set(inspect.signature(ALGOS[zoo_name]).parameters)
        assert 0.8 <= sampled["gamma"] <= 0.9999  # the task search's range
        # --trial-id reads a trial back through the converter: one_minus_gamma becomes gamma again, a network's
        # label its net_arch, learning_rate_schedule a schedule
        converted = HYPERPARAMS_CONVERTER[zoo_name](trial.params)
        assert comparable(converted) == comparable(sampled)


@pytest.mark.parametrize("n_actions", [0, 2])  # rl_zoo3: 0 for Discrete actions, the size of a Box
@pytest.mark.parametrize("zoo_name", list(ZOO_ALGOS))
def test_samplers_search_the_task_space(zoo_name: str, n_actions: int) -> None:
    register()
    algo, n_envs = ZOO_ALGOS[zoo_name], 8
    task = dimensions_of(algo, "task", SpaceContext(n_envs=n_envs, box_actions=n_actions > 0))
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    searched: set[str] = set()
    for _ in range(30):
        trial = study.ask()
        sampled = HYPERPARAMS_SAMPLER[zoo_name](trial, n_actions, n_envs, {})
        searched |= set(trial.params)
        for dimension in task:  # each parameter is drawn from its task-space dimension
            if dimension.parameter in trial.params:
                assert dimension.contains(dimension.from_parameter(trial.params[dimension.parameter]))
        if "batch_size" in sampled:  # fitted to the rollout of n_envs environments
            assert sampled["n_steps"] * n_envs % sampled["batch_size"] == 0
        assert not (n_actions == 0 and sampled.get("use_sde"))
    # the trials' parameters are the task space's dimensions (gSDE's only for Box actions), not the spec's
    assert searched == {dimension.parameter for dimension in task}
    assert ("use_sde" in searched) is (n_actions > 0)


def test_translate_normalize_to_in_model_normalization() -> None:
    entry = translate_entry(ZOO_CONFIGS / "ppo.yml", algo="ppo", env_id="Humanoid-v5")
    # rl_zoo3 would wrap VecNormalize for `normalize: true`; the translated entry normalizes inside the policy
    assert "normalize" not in entry
    assert parse_policy_kwargs(entry["policy_kwargs"]) == {"normalize_observations": True, "normalize_rewards": True}
    assert entry["learning_rate"] == pytest.approx(1e-4)


def test_translate_keeps_zoo_schedules_and_fills_the_policy(tmp_path: Path) -> None:
    config = tmp_path / "ppo.yml"
    config.write_text("default:\n  learning_rate: lin_1e-3\n  n_steps: 64\n")
    entry = translate_entry(config, algo="ppo", env_id="FetchReach-v4")
    assert entry["learning_rate"] == "lin_0.001"  # rl_zoo3 turns it into its linear schedule
    assert entry["policy"] == "MultiInputPolicy"  # Dict observations
    assert entry["n_timesteps"] == 1_000_000  # rl_zoo3 needs the key; sb3-trust's default


def test_translate_passes_env_kwargs_to_rl_zoo3(tmp_path: Path) -> None:
    """rl_zoo3 reads an entry's env_kwargs itself (training and evaluation environments): they pass as given."""
    config = tmp_path / "ppo.yml"
    config.write_text("Pendulum-v1:\n  env_kwargs: {g: 2.0}\n")
    assert translate_entry(config, algo="ppo", env_id="Pendulum-v1")["env_kwargs"] == {"g": 2.0}


def test_translate_rejects_schedules_rl_zoo3_cannot_read(tmp_path: Path) -> None:
    config = tmp_path / "ppo.yml"
    config.write_text("default:\n  critic_learning_rate: lin_1e-3\n")
    with pytest.raises(BadInput, match="critic_learning_rate"):
        translate_entry(config, algo="ppo", env_id="CartPole-v1")


def test_zoo_argv_translates_only_trust_algorithms(tmp_path: Path) -> None:
    argv = ["--algo", "trust_ppo", "--env", "CartPole-v1", "--gym-packages", "json", "-n", "10"]
    # no --conf-file: the repository's zoo_configs/ppo.yml, translated into tmp_path; the rest passes on
    assert zoo_argv(argv, tmp_path) == [
        "--algo", "trust_ppo", "--env", "CartPole-v1", "--conf-file", str(tmp_path / "ppo.yml"),
        "--gym-packages", "json", "-n", "10",
    ]  # fmt: skip
    assert list(load_zoo_file(tmp_path / "ppo.yml")) == ["CartPole-v1"]
    # the zoo's own algorithms get rl_zoo3's behaviour, untouched
    assert zoo_argv(["--algo", "ppo", "--env", "CartPole-v1"], tmp_path) == ["--algo", "ppo", "--env", "CartPole-v1"]


def test_bad_entry_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "trpo.yml"
    config.write_text("CartPole-v1:\n  n_epochs: 3\n")  # PPO's argument, not TRPO's
    status = main(["--algo", "trust_trpo", "--env", "CartPole-v1", "--conf-file", str(config)])
    assert status == 2
    err = capsys.readouterr().err
    assert "unknown hyperparameter 'n_epochs' for TRPO" in err
    assert "Traceback" not in err


ZOO_RUNS = {
    # TRPO's Pendulum entry (2 envs): two rollouts of 2 x 256 steps
    "trpo_pendulum": ("trust_trpo", "Pendulum-v1", "trpo.yml", TRPO, ["n_steps:256"], False),
    # PPO's HalfCheetah entry has `normalize: true`: two rollouts of 256 steps, normalized inside the model
    "ppo_halfcheetah": ("trust_ppo", "HalfCheetah-v5", "ppo.yml", PPO, ["n_steps:256", "n_epochs:1"], True),
}


@pytest.mark.parametrize("run", list(ZOO_RUNS))
def test_rl_zoo3_train_with_sb3_trust(run: str, tmp_path: Path) -> None:
    zoo_name, env_id, config, algo_class, overrides, normalized = ZOO_RUNS[run]
    command = [
        sys.executable, "-m", "sb3_trust.zoo", "--algo", zoo_name, "--env", env_id,
        "--conf-file", str(ZOO_CONFIGS / config), "-n", "512" if normalized else "1024", "--seed", "0",
        "--eval-freq", "-1", "--num-threads", "1", "-f", str(tmp_path / "logs"), "--hyperparams", *overrides,
    ]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=300, check=False)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]

    # rl_zoo3's layout: <log folder>/<algo>/<env>_<experiment id>/<env>.zip
    run_folder = tmp_path / "logs" / zoo_name / f"{env_id}_1"
    model = algo_class.load(run_folder / f"{env_id}.zip", device="cpu")
    assert type(model) is algo_class
    assert model.num_timesteps == (512 if normalized else 1024)  # whole rollouts: 2 x 256 x n_envs
    assert model.policy.normalize_observations is normalized
    # in-model normalization: rl_zoo3 wrote no VecNormalize statistics
    assert not (run_folder / env_id / "vecnormalize.pkl").exists()
    assert "sb3_trust.zoo" in (run_folder / env_id / "command.txt").read_text()


def test_rl_zoo3_optimize_with_sb3_trust_samplers(tmp_path: Path) -> None:
    # one trial of rl_zoo3's tuner on A2C's CartPole entry (8 envs): 2000 steps, one evaluation of 2 episodes
    command = [
        sys.executable, "-m", "sb3_trust.zoo", "--algo", "trust_a2c", "--env", "CartPole-v1",
        "--conf-file", str(ZOO_CONFIGS / "a2c.yml"), "-optimize", "--n-trials", "1", "-n", "2000",
        "--n-evaluations", "1", "--eval-episodes", "2", "--seed", "0", "--num-threads", "1", "--no-optim-plots",
        "-f", str(tmp_path / "logs"),
    ]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, env=ENV, cwd=tmp_path, timeout=300, check=False)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert "Number of finished trials:  1" in result.stdout
    # the trial's arguments under their constructor names (the tuner's user attributes): gamma, not one_minus_gamma
    attributes = result.stdout.split("User Attributes:", 1)[1]
    assert "gamma:" in attributes
    assert "one_minus_gamma" not in attributes
    assert list((tmp_path / "logs" / "trust_a2c").glob("report_CartPole-v1_1-trials-2000-*.csv"))
