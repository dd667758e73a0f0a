"""The tuner: search spaces, studies of exactly N trials, the preset as trial 0, pruning, failures, worker
processes, resuming, stale trials, best.yml, bad input.

Budgets are tiny (the numbers asserted are about the study's bookkeeping, not about learning): CartPole-v1 runs
go through the command line in subprocesses, exactly as a user runs them; pruning and failures use a probe
environment registered here, whose reward and errors are forced by the seed its trial gets
(``trial_seeds``), so that which trial is pruned or fails does not depend on how well anything learns.
"""

from __future__ import annotations

import inspect
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import optuna
import pytest
import yaml
from gymnasium import spaces
from optuna.trial import TrialState

from sb3_trust import PPO
from sb3_trust.presets import preset_kwargs
from sb3_trust.training import EVAL_SEED_OFFSET
from sb3_trust.tuning.cli import main
from sb3_trust.tuning.objective import trial_seeds
from sb3_trust.tuning.spaces import SPEC_SPACES, search_space
from sb3_trust.tuning.study import HEARTBEAT_KEY, JOURNAL_FILE, open_storage

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
# CartPole trials: 2 evaluations of 2 episodes over 1024 steps (4 rollouts of 256), a 16-unit network: ~1 s each
CARTPOLE = [
    "--algo", "ppo", "--env", "CartPole-v1", "--preset", "default", "--n-timesteps", "1024",
    "--n-evaluations", "2", "--n-eval-episodes", "2", "--no-progress-bar",
    "-p", "n_steps=256", "policy_kwargs=dict(net_arch=[16])",
]  # fmt: skip
SEARCHED_PPO = ["learning_rate", "clip_range", "gamma", "gae_lambda", "n_epochs", "batch_size"]


def tune_command(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sb3_trust.tuning", *map(str, args)], capture_output=True, text=True, env=ENV
    )


def check_ok(result: subprocess.CompletedProcess[str]) -> None:
    assert result.returncode == 0, result.stdout + result.stderr


def load(folder: Path, name: str) -> optuna.Study:
    return optuna.load_study(study_name=name, storage=open_storage(str(folder / JOURNAL_FILE), heartbeat_interval=60))


# --- search spaces ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("algo", ["ppo", "trpo", "a2c"])
@pytest.mark.parametrize("preset", ["default", "manipulation", "locomotion", "stochastic"])
@pytest.mark.parametrize("mode", ["task", "spec", "narrow"])
def test_every_preset_lies_in_its_space(algo, preset, mode):
    from sb3_trust.training import resolve_run_config

    base = resolve_run_config(algo=algo, env_id="Pendulum-v1", preset=preset, n_timesteps=100_000).hyperparameters
    space = search_space(algo, base, mode=mode, box_actions=True, n_timesteps=100_000)
    values = space.base_values()
    # A2C's max_grad_norm None (no clipping) is the one base value no range holds: trial 0 trains it anyway
    unheld = {"max_grad_norm"} if algo == "a2c" and mode == "task" else set()
    for dimension in space.dimensions:
        if dimension.name in values and dimension.name not in unheld:
            assert dimension.contains(values[dimension.name]), dimension.describe()
    # enqueuing the base gives back exactly its values (gamma goes through 1 - gamma and back)
    parameters = space.parameters(values)
    for dimension in space.dimensions:
        if dimension.name in values and dimension.name not in unheld:
            assert dimension.from_parameter(parameters[dimension.parameter]) == values[dimension.name]


def test_ppo_ranges_are_the_specifications():
    base = {**preset_kwargs("ppo", "default")}
    space = {d.name: d for d in search_space("ppo", base, mode="spec").dimensions}
    assert list(space) == SEARCHED_PPO
    assert (space["learning_rate"].low, space["learning_rate"].high, space["learning_rate"].log) == (1e-5, 1e-3, True)
    assert (space["clip_range"].low, space["clip_range"].high) == (0.1, 0.3)
    assert (space["gae_lambda"].low, space["gae_lambda"].high) == (0.9, 0.98)
    assert (space["n_epochs"].low, space["n_epochs"].high) == (3, 15)
    assert space["batch_size"].choices == (32, 64, 128)
    # gamma 0.95..0.999 is searched as 1 - gamma in 0.001..0.05 on a log scale, under another parameter name
    gamma = space["gamma"]
    assert (gamma.low, gamma.high, gamma.log, gamma.parameter) == (0.95, 0.999, True, "one_minus_gamma")


def test_narrow_is_half_the_width_around_the_preset():
    base = preset_kwargs("ppo", "default")  # lr 3e-4, clip 0.2, gamma 0.99, lambda 0.95, 10 epochs, batch 64
    narrow = {d.name: d for d in search_space("ppo", base, mode="narrow").dimensions}
    assert list(narrow) == SEARCHED_PPO
    # log10 width of 1e-5..1e-3 is 2 decades; +-0.5 decade around 3e-4: 9.49e-5..9.49e-4
    assert narrow["learning_rate"].low == pytest.approx(3e-4 / math.sqrt(10))
    assert narrow["learning_rate"].high == pytest.approx(3e-4 * math.sqrt(10))
    # 0.1..0.3: +-0.05 around 0.2; 0.9..0.98: +-0.02 around 0.95; 3..15: +-3 around 10
    assert (narrow["clip_range"].low, narrow["clip_range"].high) == pytest.approx((0.15, 0.25))
    assert (narrow["gae_lambda"].low, narrow["gae_lambda"].high) == pytest.approx((0.93, 0.97))
    assert (narrow["n_epochs"].low, narrow["n_epochs"].high) == (7, 13)
    assert narrow["batch_size"].choices == (32, 64, 128)  # one choice either side of 64
    # 1 - gamma: log(0.001..0.05) is 3.91 wide; +-0.978 around log(0.01): 1 - gamma in 0.00376..0.0266
    assert narrow["gamma"].low == pytest.approx(1 - 0.01 * (0.05 / 0.001) ** 0.25)
    assert narrow["gamma"].high == pytest.approx(1 - 0.01 / (0.05 / 0.001) ** 0.25)


def test_spaces_widen_to_the_base_and_skip_minibatches_larger_than_a_rollout():
    base = {**preset_kwargs("ppo", "default"), "n_steps": 64, "batch_size": 48, "n_epochs": 20}
    space = {d.name: d for d in search_space("ppo", base, mode="spec").dimensions}
    assert space["batch_size"].choices == (32, 48, 64)  # 128 > 64 steps per rollout; 48 is the base's
    assert space["n_epochs"].high == 20
    a2c_base = preset_kwargs("a2c", "default") | {"n_steps": 5}
    a2c = {d.name: d for d in search_space("a2c", a2c_base, mode="spec").dimensions}
    assert a2c["ent_coef"].low == 0.0  # linear, so A2C's default 0 stays reachable
    assert set(SPEC_SPACES["trpo"][i].name for i in range(7)) == {
        "learning_rate", "gamma", "gae_lambda", "n_critic_updates", "batch_size", "target_kl", "cg_damping",
    }  # fmt: skip


def test_trial_seeds_come_from_the_trial_number():
    assert trial_seeds(0, n_seeds=3) == [0, 1, 2]
    assert trial_seeds(2, n_seeds=3, seed=100) == [106, 107, 108]
    assert trial_seeds(2, n_seeds=3, seed=100, same=True) == [100, 101, 102]  # --same-seeds: every trial's


def test_same_seeds_trains_every_trial_on_the_same_seeds_and_a_study_keeps_the_choice(tmp_path, capsys):
    """With --same-seeds --n-seeds 2 --seed 7 trials 0, 1 and 2 all train seeds 7 and 8 (without it trial 2 would
    train 11 and 12); resuming without the flag is refused in one line, nothing run."""
    folder = tmp_path / "study"
    command = [*CARTPOLE, "--n-trials", "3", "--n-seeds", "2", "--seed", "7", "--output", str(folder)]
    assert main([*command, "--same-seeds"]) == 0
    trials = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    assert [trial.user_attrs["seeds"] for trial in trials] == [[7, 8], [7, 8], [7, 8]]
    assert "--same-seeds" in (folder / "best.yml").read_text()  # the recorded command reproduces the study
    capsys.readouterr()
    assert main(command) == 2
    err = capsys.readouterr().err.strip()
    assert "was made with same_seeds=True, not False" in err
    assert "\n" not in err
    assert len(load(folder, "ppo-CartPole-v1-default-task").get_trials()) == 3


# --- a CartPole study through the command line: N trials, the preset first, resume, best.yml --------------


@pytest.fixture(scope="module")
def cartpole_study(tmp_path_factory):
    """The same command twice: 3 trials, then 3 more on the same journal."""
    folder = tmp_path_factory.mktemp("tune") / "cartpole"
    command = [*CARTPOLE, "--n-trials", "3", "--output", folder]
    first = tune_command(*command)
    first_trials = load(folder, "ppo-CartPole-v1-default-task").get_trials() if first.returncode == 0 else []
    second = tune_command(*command)
    return folder, first, first_trials, second


def cartpole_space():
    """The space the CartPole study searches (its base: the default preset with CARTPOLE's -p values)."""
    from sb3_trust.training import resolve_run_config

    run = resolve_run_config(
        algo="ppo", env_id="CartPole-v1", preset="default", n_timesteps=1024,
        overrides=["n_steps=256", "policy_kwargs=dict(net_arch=[16])"],
    )  # fmt: skip
    return search_space("ppo", run.hyperparameters, n_timesteps=1024)


def test_study_holds_exactly_n_trials_with_the_preset_first(cartpole_study):
    _, first, trials, _ = cartpole_study
    check_ok(first)
    assert "study 'ppo-CartPole-v1-default-task' created: 3 trials in total" in first.stdout
    assert [trial.number for trial in trials] == [0, 1, 2]
    assert all(trial.state == TrialState.COMPLETE for trial in trials)
    preset = trials[0]
    assert preset.user_attrs["source"] == "preset default"
    # trial 0 records the base's values of every dimension: the preset's, the -p n_steps and network, and the
    # policy's defaults for what neither sets (Tanh, no normalization)
    space = cartpole_space()
    expected = space.base_values()
    assert {name: preset.user_attrs[name] for name in expected} == expected
    assert expected["n_steps"] == 256
    assert expected["net_arch"] == "16"
    assert expected["activation_fn"] == "tanh"
    assert expected["learning_rate"] == 3e-4
    assert expected["learning_rate_schedule"] == "constant"
    # CartPole's actions are discrete: no gSDE dimension, no log_std_init
    assert not {"use_sde", "sde_sample_freq", "log_std_init"} & set(space.names)
    # the objective is the best of the 2 evaluation means, and each trial records both
    for trial in trials:
        assert len(trial.user_attrs["evaluations"]) == 2
        assert trial.value == max(trial.user_attrs["evaluations"])
        assert trial.user_attrs["seeds"] == [trial.number]


def test_rerunning_the_command_resumes(cartpole_study):
    folder, _, _, second = cartpole_study
    check_ok(second)
    assert "study 'ppo-CartPole-v1-default-task' resumed: 6 trials in total" in second.stdout
    trials = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    assert [trial.number for trial in trials] == list(range(6))
    assert [trial.user_attrs.get("source") for trial in trials].count("preset default") == 1  # not enqueued again
    # the resumed run's sampler is seeded apart from the first run's: no point drawn twice
    points = [tuple(trial.params[name] for name in sorted(trial.params)) for trial in trials]
    assert len(set(points)) == 6


def test_outputs(cartpole_study):
    from sb3_trust.training import resolve_run_config

    folder, _, _, second = cartpole_study
    check_ok(second)
    expected = ["best.yml", "optimization_history.png", "param_importances.png", "parallel_coordinate.png"]
    for name in [*expected, "trials.csv", JOURNAL_FILE]:
        assert (folder / name).is_file(), name
    lines = (folder / "trials.csv").read_text().splitlines()
    assert len(lines) == 1 + 6  # a header and one row per trial
    assert "user_attrs_gamma" in lines[0]
    assert "user_attrs_net_arch" in lines[0]
    assert "preset default" in second.stdout  # the summary table
    text = (folder / "best.yml").read_text()
    assert "one_minus" not in text
    entry = yaml.safe_load(text)["CartPole-v1"]
    assert set(entry) - {"n_timesteps", "n_envs", "policy"} <= set(inspect.signature(PPO).parameters)
    # best.yml read back gives the best trial's values of every dimension
    study = load(folder, "ppo-CartPole-v1-default-task")
    run = resolve_run_config(algo="ppo", env_id="CartPole-v1", config_path=folder / "best.yml")
    space = cartpole_space()
    recorded = {name: study.best_trial.user_attrs[name] for name in space.names if name in study.best_trial.user_attrs}
    assert space.values(run.hyperparameters) == recorded


def test_best_yml_trains(cartpole_study, tmp_path):
    folder, _, _, second = cartpole_study
    check_ok(second)
    output = tmp_path / "trained"
    result = subprocess.run(
        [sys.executable, "-m", "sb3_trust.cli", "train", "--algo", "ppo", "--env", "CartPole-v1", "--config",
         str(folder / "best.yml"), "--n-timesteps", "256", "--seed", "0", "--n-eval-episodes", "1",
         "--no-progress-bar", "--output", str(output)],
        capture_output=True, text=True, env=ENV,
    )  # fmt: skip
    check_ok(result)
    trained = yaml.safe_load((output / "config.yml").read_text())["CartPole-v1"]
    best = yaml.safe_load((folder / "best.yml").read_text())["CartPole-v1"]
    assert {key: value for key, value in trained.items() if key != "n_timesteps"} == {
        key: value for key, value in best.items() if key != "n_timesteps"
    }


def test_two_worker_processes_share_n_trials(tmp_path):
    folder = tmp_path / "two"
    result = tune_command(*CARTPOLE, "--n-trials", "4", "--n-jobs", "2", "--output", folder)
    check_ok(result)
    trials = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    # 4 tickets shared by 2 processes: exactly 4 trials, numbers 0..3 once each, run by both workers
    assert sorted(trial.number for trial in trials) == [0, 1, 2, 3]
    assert all(trial.state == TrialState.COMPLETE for trial in trials)
    assert len({trial.user_attrs["worker"] for trial in trials}) == 2
    assert trials[0].user_attrs["source"] == "preset default"


# --- pruning and failures, forced through the seeds of a probe environment ------------------------------

PRUNED_TRIAL, FAILED_TRIAL = 2, 1
# the probe env's seeds: trial 1's training env raises, trial 2's evaluation env pays -100 a step
RAISE_SEEDS = set(trial_seeds(FAILED_TRIAL, n_seeds=1))
TRAP_SEEDS = {seed + EVAL_SEED_OFFSET for seed in trial_seeds(PRUNED_TRIAL, n_seeds=1)}


class ProbeEnv(gym.Env):
    """Ten steps of a constant observation; reward 1 for action 1, 0 for action 0 (-100 for either when reset
    with a seed in ``TRAP_SEEDS``); ``step`` raises when reset with a seed in ``RAISE_SEEDS``."""

    metadata = {"render_modes": ["rgb_array"]}  # SB3's make_vec_env asks for rgb_array
    observation_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    action_space = spaces.Discrete(2)

    def __init__(self) -> None:
        self.t = 0
        self.trap = self.broken = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.trap, self.broken = seed in TRAP_SEEDS, seed in RAISE_SEEDS
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        if self.broken:
            raise RuntimeError("probe env blew up")
        self.t += 1
        reward = -100.0 if self.trap else float(action)
        return np.zeros(1, dtype=np.float32), reward, False, self.t >= 10, {}


gym.register("TuneProbe-v0", entry_point=ProbeEnv)
# 3 evaluations of 64 steps each (the median pruner's warm-up is 3 // 3 = 1 evaluation), 1 episode each
PROBE = [
    "--algo", "ppo", "--env", "TuneProbe-v0", "--n-timesteps", "192", "--n-evaluations", "3",
    "--n-eval-episodes", "1", "--no-progress-bar", "--pruner", "median", "--n-startup-trials", "1",
    "-p", "n_steps=64", "policy_kwargs=dict(net_arch=[8])", "--device", "cpu",
]  # fmt: skip


@pytest.fixture(scope="module")
def probe_study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("probe")
    status = main([*PROBE, "--n-trials", "4", "--output", str(folder)])
    return status, load(folder, "ppo-TuneProbe-v0-default-task").get_trials()


def test_a_bad_trial_is_pruned_by_the_median_pruner(probe_study):
    _, trials = probe_study
    # trial 0 completes (returns 0..10), trial 1 fails; trial 2 scores -1000 at its 2nd evaluation, below the
    # median of the 1 complete trial (n_startup_trials 1) at that step: pruned there, after 128 steps
    assert trials[PRUNED_TRIAL].state == TrialState.PRUNED
    assert trials[PRUNED_TRIAL].intermediate_values == {0: -1000.0, 1: -1000.0}
    assert trials[PRUNED_TRIAL].user_attrs["pruned_at_step"] == 128


def test_a_trial_that_raises_fails_and_the_study_goes_on(probe_study):
    status, trials = probe_study
    assert status == 0
    assert [trial.state for trial in trials] == [
        TrialState.COMPLETE, TrialState.FAIL, TrialState.PRUNED, TrialState.COMPLETE,
    ]  # fmt: skip
    assert trials[FAILED_TRIAL].user_attrs["fail_reason"] == "RuntimeError: probe env blew up"


def test_max_trials_caps_the_whole_study(tmp_path):
    # 5 trials asked, but the study stops at 2 complete or pruned ones (the probe's trial 1 fails: not counted)
    assert main([*PROBE, "--n-trials", "5", "--max-trials", "2", "--output", str(tmp_path)]) == 0
    states = [trial.state for trial in load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()]
    assert states == [TrialState.COMPLETE, TrialState.FAIL, TrialState.PRUNED]


def test_max_trials_waits_for_a_dead_workers_trial_and_runs_its_retry(tmp_path):
    assert main([*PROBE, "--n-trials", "1", "--output", str(tmp_path)]) == 0
    study = load(tmp_path, "ppo-TuneProbe-v0-default-task")
    dead = study.ask()  # trial 1 of a worker that was killed: its last heartbeat an hour ago
    study._storage.set_trial_system_attr(dead._trial_id, HEARTBEAT_KEY, [dead._trial_id, 0.0])
    # 1 complete and 1 running trial reach --max-trials 2, but the running one is dead: the worker waits, fails it
    # through its heartbeat, runs its retry (trial 2, with trial 1's seeds: the probe env raises) and then trial 3
    assert main([*PROBE, "--n-trials", "3", "--max-trials", "2", "--output", str(tmp_path)]) == 0
    trials = load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()
    assert [trial.state for trial in trials] == [
        TrialState.COMPLETE, TrialState.FAIL, TrialState.FAIL, TrialState.COMPLETE,
    ]  # fmt: skip
    assert trials[2].system_attrs["failed_trial"] == 1
    assert trials[2].user_attrs["fail_reason"] == "RuntimeError: probe env blew up"


def test_a_killed_workers_trial_is_retried(tmp_path):
    assert main([*PROBE, "--n-trials", "1", "--output", str(tmp_path)]) == 0
    study = load(tmp_path, "ppo-TuneProbe-v0-default-task")
    # a worker that started trial 1 and was killed: its last heartbeat an hour ago (grace: 3 x 60 s)
    dead = study.ask()
    study._storage.set_trial_system_attr(dead._trial_id, HEARTBEAT_KEY, [dead._trial_id, 0.0])
    assert main([*PROBE, "--n-trials", "1", "--output", str(tmp_path)]) == 0
    trials = load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()
    # the next worker failed trial 1 and queued it again as trial 2, which it then ran (with trial 1's seeds,
    # which make the probe env raise: it fails again, but it was retried)
    assert [trial.state for trial in trials] == [TrialState.COMPLETE, TrialState.FAIL, TrialState.FAIL]
    assert trials[2].system_attrs["failed_trial"] == 1
    assert trials[2].user_attrs["seeds"] == trial_seeds(1, n_seeds=1)
    assert "fail_reason" not in trials[1].user_attrs  # killed, not failed by its own error


# --- bad input: exit status 2, one line, nothing written --------------------------------------------------

BAD_INPUTS = {
    "unknown algo": (["--algo", "sac"], "argument --algo: invalid choice"),
    "unknown preset": (["--preset", "fast"], "argument --preset: invalid choice"),
    "unknown env": (["--env", "CartPol-v1"], "unknown environment id 'CartPol-v1'"),
    "zero trials": (["--n-trials", "0"], "argument --n-trials: expected a positive integer, got '0'"),
    "bad timeout": (["--timeout", "-5"], "argument --timeout: expected a positive number of seconds"),
    "bad override": (["-p", "n_epochs=many"], "n_epochs"),
    "bad enqueue": (["--enqueue", "learning_rate=0.5"], "learning_rate=0.5 is outside learning_rate: 1e-05..0.003"),
    "unknown search": (["--search", "full"], "argument --search: invalid choice: 'full'"),
    "unknown fixed dimension": (
        ["--fixed", "n_steps", "cg_damping"],
        "ppo's task search has no dimension 'cg_damping'",
    ),
    "fixed dimension of another mode": (["--search", "spec", "--fixed", "ent_coef"], "ppo's spec search has no dim"),
    "enqueue of another algorithm's": (["--enqueue", "target_kl=0.01"], "with NAME one of n_steps, batch_size"),
    "unreachable storage": (["--storage", "sqlite:////no/such/folder/x.db"], "cannot open storage sqlite:////no/such/"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input(case, tmp_path, capsys):
    changes, message = BAD_INPUTS[case]
    argv = [*CARTPOLE, "--n-trials", "2", "--output", str(tmp_path / "out")]
    for flag in changes[::2] if changes[0].startswith("--") else []:
        if flag in argv:
            index = argv.index(flag)
            del argv[index : index + 2]
    assert main([*argv, *changes]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust tune: error: ")
    assert message in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_study_of_another_objective_is_refused_without_leaving_a_folder(tmp_path, capsys):
    from sb3_trust.cli import main

    storage = f"sqlite:///{tmp_path / 'studies.db'}"
    optuna.create_study(storage=storage, study_name="shared", direction="maximize").set_user_attr("n_timesteps", 999)
    output = tmp_path / "new-output"
    argv = ["tune", "--algo", "ppo", "--env", "CartPole-v1", "--n-trials", "1", "--n-timesteps", "512"]
    status = main([*argv, "--storage", storage, "--study-name", "shared", "--output", str(output)])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert "made with n_timesteps=999, not 512" in err
    assert "\n" not in err
    assert not output.exists()


def test_enqueue_into_a_resumed_study_queues_each_point_once(tmp_path, capsys):
    folder = tmp_path / "study"
    command = [*CARTPOLE, "--n-trials", "1", "--output", str(folder)]
    enqueue = ["--enqueue", "learning_rate=1e-3,n_epochs=5"]
    assert main(command) == 0  # a new study: trial 0, the base (lr 3e-4, 10 epochs)
    assert main([*command, *enqueue]) == 0  # resumed: the enqueued point runs next
    assert main([*command, *enqueue]) == 0  # the same command again: the point exists, trial 2 is sampled
    capsys.readouterr()
    trials = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    assert [trial.state for trial in trials] == [TrialState.COMPLETE] * 3
    assert [trial.user_attrs.get("source") for trial in trials] == ["preset default", "--enqueue", None]
    assert (trials[0].params["learning_rate"], trials[0].params["n_epochs"]) == (3e-4, 10)
    assert (trials[1].params["learning_rate"], trials[1].params["n_epochs"]) == (1e-3, 5)
    assert trials[1].params["clip_range"] == trials[0].params["clip_range"]  # the rest is the base's
    assert (trials[2].params["learning_rate"], trials[2].params["n_epochs"]) != (1e-3, 5)


def test_objective_last_scores_the_last_evaluation_and_a_study_keeps_its_objective(tmp_path, capsys, monkeypatch):
    from sb3_trust.training import EvalResult
    from sb3_trust.tuning import objective

    returns = iter([500.0, 20.0, 100.0, 300.0])  # trial 0's two evaluations, then trial 1's

    def scripted(model, env, *, n_episodes, deterministic=True):  # trained as usual, evaluated by the script
        mean = next(returns)
        return EvalResult(mean_reward=mean, std_reward=0.0, n_episodes=n_episodes, success_rate=None,
                          mean_length=1.0, episode_rewards=[mean] * n_episodes)  # fmt: skip

    folder = tmp_path / "study"
    command = [*CARTPOLE, "--n-trials", "2", "--output", str(folder)]
    with monkeypatch.context() as patch:
        patch.setattr(objective, "evaluate", scripted)
        assert main([*command, "--objective", "last"]) == 0
    trials = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    assert [trial.user_attrs["evaluations"] for trial in trials] == [[500.0, 20.0], [100.0, 300.0]]
    assert [trial.value for trial in trials] == [20.0, 300.0]  # the last of each (best: 500 and 300)
    assert load(folder, "ppo-CartPole-v1-default-task").best_trial.number == 1
    capsys.readouterr()
    assert main(command) == 2  # resumed with the default objective (best): refused, nothing run
    err = capsys.readouterr().err.strip()
    assert "was made with objective='last', not 'best'" in err
    assert "\n" not in err
    # a study made before the setting existed records none: it was made with 'best'
    older = tmp_path / "older"
    assert main([*CARTPOLE, "--n-trials", "1", "--output", str(older)]) == 0
    journal = older / JOURNAL_FILE
    lines = journal.read_text().splitlines(keepends=True)
    kept = [line for line in lines if '"objective"' not in line]
    assert len(kept) == len(lines) - 1  # the one operation that recorded it
    journal.write_text("".join(kept))
    capsys.readouterr()
    assert main([*CARTPOLE, "--n-trials", "1", "--output", str(older), "--objective", "last"]) == 2
    assert "was made with objective='best', not 'last'" in capsys.readouterr().err


def test_a_trial_records_each_seeds_last_evaluation(tmp_path, monkeypatch):
    """With 2 seeds the objective is the mean over seeds, and each seed's own last return is kept: evaluations
    (seed 0, seed 1) of 10 and 30, then 40 and 100, score 20 and 70; the trial's value is 70 (best and last)."""
    from sb3_trust.training import EvalResult
    from sb3_trust.tuning import objective

    returns = iter([10.0, 30.0, 40.0, 100.0])

    def scripted(model, env, *, n_episodes, deterministic=True):
        mean = next(returns)
        return EvalResult(mean_reward=mean, std_reward=0.0, n_episodes=n_episodes, success_rate=None,
                          mean_length=1.0, episode_rewards=[mean] * n_episodes)  # fmt: skip

    folder = tmp_path / "study"
    monkeypatch.setattr(objective, "evaluate", scripted)
    assert main([*CARTPOLE, "--n-trials", "1", "--n-seeds", "2", "--output", str(folder)]) == 0
    (trial,) = load(folder, "ppo-CartPole-v1-default-task").get_trials()
    assert trial.user_attrs["seeds"] == [0, 1]
    assert trial.user_attrs["evaluations"] == [20.0, 70.0]
    assert trial.user_attrs["final_returns"] == {"CartPole-v1": [40.0, 100.0]}
    assert trial.value == 70.0


def test_enqueue_reads_numbers_yaml_reads_as_strings():
    from sb3_trust.tuning.tuner import _parse_enqueue

    space = search_space("ppo", preset_kwargs("ppo", "default"))
    assert _parse_enqueue("learning_rate=3e-4", space) == {"learning_rate": 3e-4}


def test_trial_seeds_stay_in_the_range_sb3_accepts():
    from sb3_trust.tuning.objective import trial_seeds

    assert trial_seeds(1, n_seeds=2, seed=0) == [2, 3]
    assert trial_seeds(2**31, n_seeds=2, seed=5) == [5, 6]  # 5 + 2**32 wraps to 5


# --- two defects of many workers: --max-trials overshoot, a starved heartbeat ----------------------------


def test_max_trials_is_not_overshot_by_a_worker_that_looked_at_the_same_moment(tmp_path, monkeypatch, capsys):
    import threading
    import time

    from sb3_trust.tuning import study as study_module

    assert main([*PROBE, "--n-trials", "1", "--output", str(tmp_path)]) == 0  # trial 0 completes
    study = load(tmp_path, "ppo-TuneProbe-v0-default-task")
    other = study.ask()  # trial 1: another host's worker, alive (a fresh heartbeat), started a moment ago
    study._storage.set_trial_system_attr(other._trial_id, HEARTBEAT_KEY, [other._trial_id, time.time()])
    # this worker looked at the study just before: 1 finished trial then, room for one more under --max-trials 2
    looks = iter(["open"])
    real_room = study_module._room
    monkeypatch.setattr(study_module, "_room", lambda s, m: next(looks, None) or real_room(s, m))
    threading.Timer(2.0, lambda: study.tell(other, 5.0)).start()  # the other host's trial then completes
    assert main([*PROBE, "--n-trials", "3", "--max-trials", "2", "--output", str(tmp_path)]) == 0
    trials = load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()
    # trial 2 was created over budget: closed unrun (no seeds drawn, no training), and the worker then waited for
    # trial 1 and stopped; the study holds exactly 2 finished trials (before the fix: 3)
    assert [trial.state for trial in trials] == [TrialState.COMPLETE, TrialState.COMPLETE, TrialState.FAIL]
    assert trials[2].user_attrs["fail_reason"] == "not run: --max-trials 2 reached by trials started before"
    assert "seeds" not in trials[2].user_attrs
    assert "Traceback" not in capsys.readouterr().err


def test_a_trial_failed_by_another_worker_meanwhile_is_one_line_not_a_traceback(tmp_path, monkeypatch, capsys):
    from sb3_trust.tuning.objective import Objective
    from sb3_trust.tuning.study import RetryCallback

    real = Objective.train_and_evaluate

    def taken_over_in_trial_1(self, trial, hyperparameters, seeds):
        if trial.number == 1:
            # what another worker's fail_stale_trials does to a trial whose heartbeat starved: fail it, queue a retry
            storage = trial.study._storage
            storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                RetryCallback(max_retry=2)(trial.study, storage.get_trial(trial._trial_id))
        return real(self, trial, hyperparameters, seeds)

    monkeypatch.setattr(Objective, "train_and_evaluate", taken_over_in_trial_1)
    assert main([*PROBE, "--pruner", "none", "--n-trials", "2", "--output", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    notes = [line for line in err.splitlines() if line.startswith("sb3-trust tune: note: trial 1 ")]
    assert len(notes) == 1
    assert "was failed by another worker while this one ran it" in notes[0]
    trials = load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()
    # trial 1's result was dropped (it stays failed, without a fail_reason of its own); its ticket went to the
    # retry, trial 2 (trial 1's seeds: the probe env raises in it, so it fails with that reason)
    assert [trial.state for trial in trials] == [TrialState.COMPLETE, TrialState.FAIL, TrialState.FAIL]
    assert "fail_reason" not in trials[1].user_attrs
    assert trials[2].system_attrs["failed_trial"] == 1
    assert trials[2].user_attrs["fail_reason"] == "RuntimeError: probe env blew up"


def test_a_study_of_another_search_space_is_refused_in_one_line(tmp_path, capsys):
    # Optuna would refuse every trial's categorical choices (they changed); the command says so once, up front
    argv = [*PROBE, "--n-trials", "1", "--study-name", "same", "--output", str(tmp_path)]
    assert main([*argv, "--search", "spec"]) == 0
    capsys.readouterr()
    assert main([*argv, "--search", "task"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "sb3-trust tune: error: study 'same' in this storage searches another space (another --search, --fixed, "
        "n_envs, action space or base); pass another --study-name or --output"
    )


def test_timeout_bounds_the_whole_study(tmp_path, capsys):
    # a deadline that passes before the first trial can start: no trial runs (the preset stays queued for the
    # next command), and with nothing complete the command exits 1 with one line
    assert main([*PROBE, "--n-trials", "3", "--timeout", "1e-9", "--output", str(tmp_path)]) == 1
    assert "no trial completed" in capsys.readouterr().err
    trials = load(tmp_path, "ppo-TuneProbe-v0-default-task").get_trials()
    assert [trial.state for trial in trials] == [TrialState.WAITING]
