"""The task search space: every sampled trial constructs, its constraints hold by construction, and each
dimension maps to constructor arguments and back through ``best.yml``; a tiny study in each search mode.

Sampling uses Optuna's seeded ``RandomSampler`` (40 trials per algorithm, action space and ``n_envs``), so the
same points are checked every run; constructing the models builds the networks but trains nothing.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import optuna
import pytest
import yaml
from stable_baselines3.common.utils import LinearSchedule
from torch import nn

from sb3_trust.config import RunConfig, to_zoo_entry, zoo_yaml
from sb3_trust.presets import preset_kwargs
from sb3_trust.training import ALGORITHMS, make_env, resolve_run_config
from sb3_trust.tuning.cli import main
from sb3_trust.tuning.objective import with_overrides
from sb3_trust.tuning.spaces import (
    MAX_ROLLOUT,
    MIN_ROLLOUT,
    SCHEDULE_DIMENSION,
    SearchSpace,
    SpaceContext,
    fit_batch_size,
    net_arch_label,
    rollout_n_steps,
    search_space,
)

ENVS = {"box": "Pendulum-v1", "discrete": "CartPole-v1"}
N_TIMESTEPS = 20_000  # rollouts of at most 20_000 / 4 = 5_000 steps
N_SAMPLES = 40


def sampled(
    algo: str,
    actions: str,
    n_envs: int,
    *,
    overrides: tuple[str, ...] = (),
    fixed: tuple[str, ...] = (),
    n_samples: int = N_SAMPLES,
) -> tuple[RunConfig, SearchSpace, list[tuple[dict, dict]]]:
    """The base run, its task space, and ``n_samples`` (recorded values, constructor arguments) pairs."""
    run = resolve_run_config(
        algo=algo, env_id=ENVS[actions], preset="default", n_timesteps=N_TIMESTEPS, n_envs=n_envs, overrides=overrides
    )
    space = search_space(
        algo, run.hyperparameters, n_envs=n_envs, box_actions=actions == "box", n_timesteps=N_TIMESTEPS, fixed=fixed
    )
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    samples = []
    for _ in range(n_samples):
        trial = study.ask()
        arguments = space.suggest(trial)
        study.tell(trial, 0.0)
        samples.append((dict(study.trials[-1].user_attrs), arguments))
    return run, space, samples


@pytest.mark.parametrize("n_envs", [1, 3])
@pytest.mark.parametrize("actions", ["box", "discrete"])
@pytest.mark.parametrize("algo", ["ppo", "trpo", "a2c"])
def test_every_sampled_trial_constructs_and_keeps_the_constraints(algo, actions, n_envs):
    run, space, samples = sampled(algo, actions, n_envs)
    env = make_env(run.env_id, n_envs=n_envs, seed=0)
    for recorded, arguments in samples:
        hyperparameters = with_overrides(run.hyperparameters, arguments)
        rollout = hyperparameters["n_steps"] * n_envs
        if algo != "a2c":  # PPO and TRPO: rollouts of 64..8192 steps that fit four times into the trial; the
            # base's own (the preset's 2048 steps: 6144 with 3 envs) does not widen the range (trial 0 trains it)
            assert MIN_ROLLOUT <= rollout <= min(MAX_ROLLOUT, N_TIMESTEPS // 4)
            batch_size = hyperparameters["batch_size"]
            assert rollout % batch_size == 0, (rollout, batch_size)
            assert batch_size <= rollout
            assert recorded["batch_size"] == batch_size  # the fitted minibatch is what the trial records
        if actions == "discrete":
            assert not hyperparameters["use_sde"]
            assert not {"use_sde", "sde_sample_freq", "log_std_init"} & set(recorded)
        elif not recorded["use_sde"]:
            assert "sde_sample_freq" not in recorded  # asked only with gSDE
        for dimension in space.dimensions:  # every recorded value lies in its dimension
            if dimension.name in recorded and dimension.name != "batch_size":  # fitted to the rollout: above
                assert dimension.contains(recorded[dimension.name]), (dimension.describe(), recorded)
        # the recorded values give the arguments back (best.yml is built from them)
        assert space.values(arguments) == recorded
        model = ALGORITHMS[algo](run.policy, env, seed=0, device="cpu", **hyperparameters)
        assert model.n_steps == hyperparameters["n_steps"]
    env.close()
    # over 40 trials every choice of a few dimensions comes up, so the space is really searched
    assert {recorded["net_arch"] for recorded, _ in samples} == {
        "64-64",
        "128-128",
        "256-256",
        "400-300",
        "256-256-256",
    }
    if actions == "box":
        assert {recorded["use_sde"] for recorded, _ in samples} == {False, True}


@pytest.mark.parametrize("algo", ["ppo", "trpo", "a2c"])
def test_each_dimension_maps_to_constructor_arguments_and_back_through_best_yml(algo, tmp_path):
    run, space, samples = sampled(algo, "box", 1)
    names = set(ALGORITHMS[algo].__init__.__code__.co_varnames)
    for index, (recorded, arguments) in enumerate(samples[:10]):
        # constructor arguments, and policy_kwargs keys under policy_kwargs
        assert set(arguments) - {"policy_kwargs"} <= names
        trained = replace(run, hyperparameters=with_overrides(run.hyperparameters, arguments))
        path = tmp_path / f"best_{index}.yml"
        path.write_text(zoo_yaml({run.env_id: to_zoo_entry(trained)}))
        text = path.read_text()
        assert "one_minus" not in text
        assert SCHEDULE_DIMENSION not in text
        if recorded.get(SCHEDULE_DIMENSION) == "linear":
            assert "learning_rate: lin_" in text
        back = resolve_run_config(algo=algo, env_id=run.env_id, config_path=path)
        assert space.values(back.hyperparameters) == recorded
        if recorded.get(SCHEDULE_DIMENSION) == "linear":
            assert isinstance(back.hyperparameters["learning_rate"], LinearSchedule)
        activation = back.hyperparameters["policy_kwargs"]["activation_fn"]
        assert activation is {"tanh": nn.Tanh, "relu": nn.ReLU}[recorded["activation_fn"]]
        entry = yaml.safe_load(text)[run.env_id]
        assert "net_arch=" in entry["policy_kwargs"]
        assert "activation_fn=nn." in entry["policy_kwargs"]


def test_minibatches_and_rollouts_by_hand():
    # 3 envs x 32 steps = 96; the largest divisor of 96 not above 64 is 48
    assert fit_batch_size(64, 96) == 48
    assert fit_batch_size(4096, 256) == 256  # a minibatch never exceeds the rollout
    assert fit_batch_size(32, 640) == 32
    # n_envs 8: n_steps 8..1024 give rollouts of 64..8192; 100k steps per trial allows up to 25k, so all of them
    assert rollout_n_steps(SpaceContext(n_envs=8, n_timesteps=100_000)) == (8, 16, 32, 64, 128, 256, 512, 1024)
    # n_envs 1 and 20k steps per trial: rollouts up to 5000 steps, so n_steps 64..4096
    assert rollout_n_steps(SpaceContext(n_envs=1, n_timesteps=20_000)) == (64, 128, 256, 512, 1024, 2048, 4096)
    assert net_arch_label({"pi": [64, 64], "vf": [64, 64]}) == "64-64"
    assert net_arch_label({"pi": [64], "vf": [256]}) == "pi:64,vf:256"


@pytest.mark.parametrize(
    ("overrides", "n_envs", "fixed"),
    [
        (("n_steps=7",), 3, ()),  # a base rollout of 21 steps, below the task search's: not a choice
        (("n_steps=7",), 3, ("batch_size",)),  # nor with the base's minibatch (64) fixed: rollouts of 64 * k
        (("batch_size=100",), 3, ("batch_size",)),  # a fixed minibatch that is no power of two: n_steps 100 * 2**k
        (("n_steps=32", "batch_size=256"), 8, ("batch_size",)),  # RL Zoo's CartPole minibatch: no 8 x 8 rollout
    ],
)
@pytest.mark.parametrize("algo", ["ppo", "trpo"])
def test_minibatches_divide_the_rollouts_whatever_the_base_and_n_envs(algo, overrides, n_envs, fixed):
    run, space, samples = sampled(algo, "discrete", n_envs, overrides=overrides, fixed=fixed, n_samples=60)
    env = make_env(run.env_id, n_envs=n_envs, seed=0)
    base_n_steps, base_batch_size = run.hyperparameters["n_steps"], run.hyperparameters["batch_size"]
    for recorded, arguments in samples:
        hyperparameters = with_overrides(run.hyperparameters, arguments)
        rollout, batch_size = hyperparameters["n_steps"] * n_envs, hyperparameters["batch_size"]
        assert MIN_ROLLOUT <= rollout <= N_TIMESTEPS // 4, (rollout, recorded)
        assert rollout % batch_size == 0, (rollout, batch_size)
        assert batch_size <= rollout
        if fixed:
            assert batch_size == base_batch_size
            assert "batch_size" not in recorded
        ALGORITHMS[algo](run.policy, env, seed=0, device="cpu", **hyperparameters)
    env.close()
    n_steps = space.dimension("n_steps")
    if base_n_steps == 7:  # not widened to the base; trial 0 trains it, its parameter is the nearest choice
        assert 7 not in n_steps.choices
        assert space.parameters(space.base_values())["n_steps"] == min(n_steps.choices)


def test_a_fixed_minibatch_no_rollout_can_hold_is_refused_in_one_line(tmp_path, capsys):
    # 128 steps per trial: rollouts of 64 steps only, and 64 is no multiple of a fixed batch_size of 48
    argv = [*(item if item != "batch_size=32" else "batch_size=48" for item in TINY), "--fixed", "batch_size"]
    assert main([*argv, "--output", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust tune: error: --fixed batch_size: no rollout")
    assert "batch_size 48" in lines[0]
    assert not (tmp_path / "out").exists()
    # the same minibatch where a rollout can hold it (96 steps with 3 envs of 32) is searched, not refused
    space = search_space("ppo", {"n_steps": 64, "batch_size": 48}, n_envs=3, n_timesteps=100_000, fixed=["batch_size"])
    assert space.dimension("n_steps").choices == (32, 64, 128, 256, 512, 1024, 2048)


SEPARATE_256 = {"pi": [256, 256], "vf": [256, 256]}


@pytest.mark.parametrize(
    ("algo", "net_arch", "label", "argument"),
    [
        # PPO and TRPO build a list as separate networks of those layers: the choice 256-256 itself, not a second one
        ("ppo", [256, 256], "256-256", SEPARATE_256),
        ("trpo", SEPARATE_256, "256-256", SEPARATE_256),
        ("ppo", [32, 32], "32-32", {"pi": [32, 32], "vf": [32, 32]}),  # a new choice, in the choices' form
        ("ppo", {"pi": [64], "vf": [256]}, "pi:64,vf:256", {"pi": [64], "vf": [256]}),
        # A2C's list is a shared trunk, its dict separate networks: another network than the choice 256-256
        ("a2c", [256, 256], "256-256", [256, 256]),
        ("a2c", SEPARATE_256, "pi:256-256,vf:256-256", SEPARATE_256),
    ],
)
def test_net_arch_labels_stay_unique_when_widened_to_the_base(algo, net_arch, label, argument):
    base = {**preset_kwargs(algo, "default"), "policy_kwargs": {"net_arch": net_arch}}
    space = search_space(algo, base, n_timesteps=100_000)
    dimension = space.dimension("net_arch")
    assert len(set(dimension.choices)) == len(dimension.choices), dimension.choices
    assert space.base_values()["net_arch"] == label
    # through Optuna: the base's label is a choice and gives its network back
    study = optuna.create_study()
    study.enqueue_trial(space.parameters(space.base_values()))
    assert space.suggest(study.ask())["policy_kwargs"]["net_arch"] == argument


def test_a_shipped_config_is_trial_0_exactly_even_where_the_space_cannot_hold_it():
    # RL Zoo's CartPole entry, shipped in zoo_configs/ppo.yml: clip_range lin_0.2, learning_rate lin_0.001,
    # 8 envs x 32 steps. The task space searches clip_range as a constant, so trial 0's parameters hold the nearest
    # point (0.2), while trial 0 trains the entry itself (user attribute "base"; see Objective)
    run = resolve_run_config(algo="ppo", env_id="CartPole-v1", config_path=Path("zoo_configs/ppo.yml"))
    space = search_space("ppo", run.hyperparameters, n_envs=run.n_envs, n_timesteps=100_000)
    values = space.base_values()
    assert (values["n_steps"], values["batch_size"], values["n_epochs"]) == (32, 256, 20)
    assert (values["learning_rate"], values[SCHEDULE_DIMENSION], values["clip_range"]) == (0.001, "linear", 0.2)
    assert values["ent_coef"] == 0.0
    assert space.parameters(values)["ent_coef"] == 1e-6
    assert space.dimension("ent_coef").from_parameter(1e-6) == 0.0


def test_a_config_without_a_preset_is_the_base_train_trains_and_a_named_preset_goes_under_it():
    # zoo_configs/trpo.yml's Pendulum-v1 entry sets neither learning_rate, batch_size nor ent_coef. `sb3-trust train
    # --config` trains it on TRPO's defaults (1e-3, 128, 0.0); the `default` preset maps to 3e-4, 64, 0.01 for TRPO.
    # Without --preset the tuner's base (trial 0) must be what train trains; with --preset default, the preset's.
    from sb3_trust.tuning.tuner import TuneSettings, _plan

    settings = TuneSettings(
        algo="trpo", env_ids=("Pendulum-v1",), n_trials=1, n_timesteps=1024, config_path="zoo_configs/trpo.yml"
    )
    trained = resolve_run_config(algo="trpo", env_id="Pendulum-v1", config_path="zoo_configs/trpo.yml")
    plan = _plan(settings)
    base = plan.base_runs[0].hyperparameters
    assert base == {**trained.hyperparameters}
    assert (base["learning_rate"], base["batch_size"], base["ent_coef"]) == (1e-3, 128, 0.0)
    assert (base["n_steps"], base["gamma"], base["use_sde"]) == (1024, 0.9, True)  # the entry's own
    assert plan.study_name == "trpo-Pendulum-v1-config-task"
    under = _plan(replace(settings, preset="default"))
    preset = under.base_runs[0].hyperparameters
    assert (preset["learning_rate"], preset["batch_size"], preset["ent_coef"]) == (3e-4, 64, 0.01)
    assert (preset["n_steps"], preset["gamma"]) == (1024, 0.9)  # the entry still on top
    assert under.study_name == "trpo-Pendulum-v1-default-task"
    # no config: the default preset, as before
    assert _plan(replace(settings, config_path=None)).study_name == "trpo-Pendulum-v1-default-task"


# a probe of the tuning tests' kind: 2 trials of 128 steps (2 rollouts of 64) on CartPole
TINY = [
    "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", "128", "--n-evaluations", "2", "--n-eval-episodes",
    "1", "--n-trials", "2", "--no-progress-bar", "--device", "cpu", "-p", "n_steps=64", "batch_size=32",
    "policy_kwargs=dict(net_arch=[8])",
]  # fmt: skip


@pytest.mark.parametrize("mode", ["task", "spec", "narrow"])
def test_a_tiny_study_in_each_search_mode(mode, tmp_path):
    assert main([*TINY, "--search", mode, "--output", str(tmp_path)]) == 0
    best = yaml.safe_load((tmp_path / "best.yml").read_text())["CartPole-v1"]
    assert "one_minus_gamma" not in best
    assert SCHEDULE_DIMENSION not in best
    study = optuna.load_study(
        study_name=f"ppo-CartPole-v1-default-{mode}",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(tmp_path / "study.journal"))
        ),
    )
    assert len(study.trials) == 2
    assert study.trials[0].user_attrs["source"] == "preset default"
    searched = {"task": 15, "spec": 6, "narrow": 6}[mode]  # PPO on discrete actions: no gSDE in task
    assert len(study.user_attrs["search_space"]) == searched


def test_the_python_entry_tunes_and_documents_every_setting(tmp_path):
    import dataclasses

    from rich.console import Console

    from sb3_trust.tuning import TuneResult, TuneSettings, tune

    # the API reference is generated from these docstrings: every field has its :param:
    for cls in (TuneSettings, TuneResult):
        for item in dataclasses.fields(cls):
            assert f":param {item.name}:" in (cls.__doc__ or ""), (cls.__name__, item.name)
    for name in ("settings", "console"):
        assert f":param {name}:" in (tune.__doc__ or "")
    settings = TuneSettings(
        algo="ppo", env_ids=("CartPole-v1",), n_trials=2, n_timesteps=128, n_evaluations=2, n_eval_episodes=1,
        overrides=("n_steps=64", "batch_size=32", "policy_kwargs=dict(net_arch=[8])"), output=str(tmp_path),
        progress_bar=False, device="cpu",
    )  # fmt: skip
    with open(os.devnull, "w") as devnull:
        result = tune(settings, console=Console(file=devnull))
    assert result.created
    assert result.n_complete == 2
    assert result.best_yml == tmp_path / "best.yml"
    assert result.best_yml.is_file()


def test_a_fixed_learning_rate_keeps_its_schedule_and_exports_unchanged(tmp_path):
    # RL Zoo's kind of base: a linear schedule from 3e-4. Fixing the learning rate fixes its schedule too: no
    # learning_rate_schedule dimension is left to sample (it would change nothing), and best.yml keeps lin_0.0003
    argv = [*TINY, "learning_rate=lin_3e-4", "--fixed", "learning_rate", "--n-trials", "3"]
    assert main([*argv, "--output", str(tmp_path)]) == 0
    best = yaml.safe_load((tmp_path / "best.yml").read_text())["CartPole-v1"]
    assert best["learning_rate"] == "lin_0.0003"
    study = optuna.load_study(
        study_name="ppo-CartPole-v1-default-task",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(tmp_path / "study.journal"))
        ),
    )
    assert not [
        line for line in study.user_attrs["search_space"] if line.startswith(("learning_rate", SCHEDULE_DIMENSION))
    ]
    assert all(SCHEDULE_DIMENSION not in trial.params for trial in study.trials)


def test_a_fixed_schedule_is_the_bases_kind_for_every_sampled_learning_rate():
    _, space, samples = sampled(
        "ppo", "discrete", 1, overrides=("learning_rate=lin_3e-4",), fixed=(SCHEDULE_DIMENSION,)
    )
    assert SCHEDULE_DIMENSION not in space.names
    for recorded, arguments in samples:
        assert isinstance(arguments["learning_rate"], LinearSchedule)
        assert arguments["learning_rate"].start == recorded["learning_rate"]


def _comparable(value):
    """``value`` with schedules as (start, end, end_fraction), so that two dicts of arguments compare by value."""
    if isinstance(value, LinearSchedule):
        return ("lin", value.start, value.end, value.end_fraction)
    if isinstance(value, dict):
        return {key: _comparable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_comparable(item) for item in value]
    return value


def test_best_yml_of_a_study_trains_the_trials_constructor_arguments_exactly(tmp_path, monkeypatch):
    from rich.console import Console

    from sb3_trust import cli, training
    from sb3_trust.tuning import TuneSettings, objective, tune

    built = []  # the hyperparameters of every model built by a trial or by sb3-trust train, in order
    build_model = training.build_model

    def recording_build_model(run, **kwargs):
        built.append(run.hyperparameters)
        return build_model(run, **kwargs)

    monkeypatch.setattr(objective, "build_model", recording_build_model)
    monkeypatch.setattr(training, "build_model", recording_build_model)
    train_and_evaluate = objective.Objective.train_and_evaluate

    def scored_by_number(self, trial, hyperparameters, seeds):  # trained as usual; the last trial is the best
        train_and_evaluate(self, trial, hyperparameters, seeds)
        return float(trial.number)

    monkeypatch.setattr(objective.Objective, "train_and_evaluate", scored_by_number)
    policy_kwargs = "policy_kwargs=dict(net_arch=[8], normalize_observations=True, normalize_rewards=True)"
    settings = TuneSettings(
        algo="ppo", env_ids=("CartPole-v1",), n_trials=2, n_timesteps=128, n_evaluations=2, n_eval_episodes=1,
        overrides=("n_steps=64", "batch_size=32", "learning_rate=lin_3e-4", policy_kwargs),
        # trial 1: a linear schedule from another rate, a network of the search, normalization on (the base's)
        enqueue=("learning_rate=1e-3,learning_rate_schedule=linear,net_arch=64-64,activation_fn=relu",),
        output=str(tmp_path / "tune"), progress_bar=False, device="cpu",
    )  # fmt: skip
    with open(os.devnull, "w") as devnull:
        result = tune(settings, console=Console(file=devnull))
    assert result.study.best_trial.number == 1
    trial = built[-1]  # the best trial's constructor arguments (one seed)
    assert _comparable(trial["learning_rate"]) == ("lin", 1e-3, 0.0, 1.0)
    assert trial["policy_kwargs"]["net_arch"] == {"pi": [64, 64], "vf": [64, 64]}
    assert trial["policy_kwargs"]["activation_fn"] is nn.ReLU
    assert trial["policy_kwargs"]["normalize_observations"] is trial["policy_kwargs"]["normalize_rewards"] is True
    built.clear()
    argv = [
        "train", "--algo", "ppo", "--env", "CartPole-v1", "--config", str(result.best_yml), "--n-timesteps", "64",
        "--seed", "0", "--n-eval-episodes", "1", "--no-progress-bar", "--output", str(tmp_path / "train"),
    ]  # fmt: skip
    assert cli.main(argv) == 0
    (trained,) = built
    assert _comparable(trained) == _comparable(trial)
