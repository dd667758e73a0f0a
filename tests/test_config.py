"""RL Zoo-format configs: parsing without eval, typed values, round trips, and the shipped zoo_configs/."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import LinearSchedule
from torch import nn

from sb3_trust import A2C, PPO, TRPO
from sb3_trust.config import (
    BadInput,
    RunConfig,
    format_python_literal,
    load_zoo_file,
    parse_entry,
    parse_normalize,
    parse_policy_kwargs,
    select_entry,
    to_zoo_entry,
    zoo_yaml,
)
from sb3_trust.training import build_model, resolve_run_config

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))  # scripts/ is not a package
from confirm_verdict import candidate_trial, read_trials, verdict_lines

ZOO_CONFIGS = Path(__file__).resolve().parents[1] / "zoo_configs"
SHIPPED_ENVS = {
    "default",
    "Pendulum-v1",
    "CartPole-v1",
    "HalfCheetah-v5",
    "Hopper-v5",
    "Walker2d-v5",
    "Ant-v5",
    "Humanoid-v5",
    "Swimmer-v5",
    "FetchReach-v4",
    "FetchReachDense-v4",
    "FetchPush-v4",
    "FetchPushDense-v4",
}


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "zoo.yml"
    path.write_text(text)
    return path


def test_policy_kwargs_dict_string_is_parsed_without_eval():
    kwargs = parse_policy_kwargs(
        "dict(log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU,"
        " net_arch=[dict(pi=[256, 256], vf=[256, 256])], optimizer_class=th.optim.RMSprop,"
        " optimizer_kwargs=dict(eps=1e-5))"
    )
    assert kwargs == {
        "log_std_init": -2,
        "ortho_init": False,
        "activation_fn": nn.ReLU,
        "net_arch": [{"pi": [256, 256], "vf": [256, 256]}],
        "optimizer_class": th.optim.RMSprop,
        "optimizer_kwargs": {"eps": 1e-5},
    }


@pytest.mark.parametrize(
    "text",
    [
        "dict(net_arch=__import__('os').system('true'))",  # a call other than dict(...)
        "dict(activation_fn=os.system)",  # a name outside torch.nn / torch.optim
        "dict(**other)",
        "[x for x in range(3)]",
        "dict(a=1",  # not an expression at all
    ],
)
def test_policy_kwargs_rejects_anything_but_literals(text):
    with pytest.raises(ValueError, match="policy_kwargs"):
        parse_policy_kwargs(text)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("tanh", nn.Tanh), ("relu", nn.ReLU), ("nn.Tanh", nn.Tanh), ("nn.ReLU", nn.ReLU), ("torch.nn.ELU", nn.ELU)],
)
def test_activation_functions_by_name(name, expected):
    assert parse_policy_kwargs({"activation_fn": name, "net_arch": [64]}) == {
        "activation_fn": expected,
        "net_arch": [64],
    }


def test_unknown_activation_names_the_valid_ones():
    with pytest.raises(ValueError, match="unknown activation function 'swish'; choose one of tanh, relu"):
        parse_policy_kwargs({"activation_fn": "swish"})


def test_normalize_forms():
    # RL Zoo's normalize: true is VecNormalize() with its defaults: observations and rewards
    assert parse_normalize(True) == {"normalize_observations": True, "normalize_rewards": True}
    assert parse_normalize(False) == {}
    expected = {"normalize_observations": True, "normalize_rewards": False}
    assert parse_normalize("dict(norm_obs=True, norm_reward=False)") == expected
    assert parse_normalize("{'norm_obs': True, 'norm_reward': False}") == expected
    assert parse_normalize({"norm_reward": False}) == expected
    with pytest.raises(ValueError, match="unsupported key 'gamma'"):
        parse_normalize({"gamma": 0.9})


def test_entry_types_schedules_and_normalize():
    entry = parse_entry(
        {
            "n_timesteps": 1e5,  # YAML's !!float 1e5
            "n_envs": 4,
            "policy": "MlpPolicy",
            "normalize": True,
            "learning_rate": "lin_3e-4",
            "clip_range": "3e-1",  # PyYAML reads 3e-1 as a string
            "n_steps": 256.0,
            "target_kl": None,
            "policy_kwargs": "dict(net_arch=dict(pi=[64], vf=[64]))",
        },
        algo_class=PPO,
        source="test",
    )
    assert (entry.n_timesteps, entry.n_envs, entry.policy) == (100_000, 4, "MlpPolicy")
    learning_rate = entry.hyperparameters["learning_rate"]
    assert isinstance(learning_rate, LinearSchedule)
    # lin_3e-4: the value times the progress remaining
    assert learning_rate(1.0) == pytest.approx(3e-4)
    assert learning_rate(0.5) == pytest.approx(1.5e-4)
    assert learning_rate(0.0) == 0.0
    assert entry.hyperparameters["clip_range"] == 0.3
    assert entry.hyperparameters["n_steps"] == 256
    assert isinstance(entry.hyperparameters["n_steps"], int)
    assert entry.hyperparameters["target_kl"] is None
    assert entry.policy_kwargs == {
        "normalize_observations": True,
        "normalize_rewards": True,
        "net_arch": {"pi": [64], "vf": [64]},
    }


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"n_steps": "many"}, "n_steps must be an integer, got 'many'"),
        ({"n_steps": 64.5}, "n_steps must be an integer, got 64.5"),
        ({"learning_rate": "fast"}, "learning_rate must be a number or a schedule lin_<value>, got 'fast'"),
        ({"use_sde": "yes"}, "use_sde must be true or false, got 'yes'"),
        ({"policy": "LstmPolicy"}, "policy must be one of MlpPolicy, CnnPolicy, MultiInputPolicy, got 'LstmPolicy'"),
        ({"n_timesteps": 0}, "n_timesteps must be a positive integer, got 0"),
    ],
)
def test_wrong_types_are_named(raw, message):
    with pytest.raises(BadInput, match="^entry X: " + message.replace("(", r"\(").replace(")", r"\)")):
        parse_entry(raw, algo_class=PPO, source="entry X")


def test_unknown_key_names_the_constructor_arguments():
    with pytest.raises(BadInput) as error:
        parse_entry({"n_epochs": 3}, algo_class=TRPO, source="entry X")
    message = str(error.value)
    assert message.startswith("entry X: unknown hyperparameter 'n_epochs' for TRPO; valid: learning_rate, n_steps")
    valid = message.split("valid: ")[1].split(" (and the zoo's ")[0].split(", ")
    # TRPO's own arguments are listed, and what the command line sets (seed, device, env) is not
    assert {"cg_max_steps", "n_critic_updates", "target_kl", "policy_kwargs"} <= set(valid)
    assert not {"seed", "device", "env", "policy", "verbose", "_init_setup_model"} & set(valid)
    assert message.endswith("(and the zoo's n_timesteps, n_envs, policy, normalize, env_wrapper, env_kwargs)")


def test_anchors_merges_and_default_entry(tmp_path):
    path = write(
        tmp_path,
        "default: &base\n  n_timesteps: !!float 2e4\n  gamma: 0.98\nCartPole-v1:\n  <<: *base\n  n_steps: 32\n",
    )
    zoo = load_zoo_file(path)
    assert select_entry(zoo, "CartPole-v1", source="f") == (
        "CartPole-v1",
        {"n_timesteps": 2e4, "gamma": 0.98, "n_steps": 32},
    )
    # an env without an entry takes `default` as it is (RL Zoo's rule: no merging of the two)
    assert select_entry(zoo, "Acrobot-v1", source="f") == ("default", {"n_timesteps": 2e4, "gamma": 0.98})


def test_malformed_yaml_names_its_line(tmp_path):
    path = write(tmp_path, "CartPole-v1:\n  n_steps: 64\n   gamma: [0.9\n")
    with pytest.raises(BadInput, match=r"malformed YAML in .*zoo\.yml at line 3"):
        load_zoo_file(path)


@pytest.mark.parametrize("text", ["- a\n- b\n", "CartPole-v1: 3\n"])
def test_not_a_zoo_file(tmp_path, text):
    with pytest.raises(BadInput, match="is not a zoo config"):
        load_zoo_file(write(tmp_path, text))


def test_missing_entry_and_missing_file(tmp_path):
    with pytest.raises(BadInput, match="has no entry for Hopper-v5 and no 'default' entry"):
        select_entry({"CartPole-v1": {}}, "Hopper-v5", source="f")
    with pytest.raises(BadInput, match="cannot read config file"):
        load_zoo_file(tmp_path / "absent.yml")


def test_written_entry_reads_back_identically(tmp_path):
    run = resolve_run_config(
        algo="ppo",
        env_id="CartPole-v1",
        preset="stochastic",
        overrides=[
            "learning_rate=lin_1e-3",
            "n_steps=64",
            "policy_kwargs=dict(net_arch=dict(pi=[32], vf=[32]), activation_fn=nn.ReLU)",
            "normalize=dict(norm_obs=True, norm_reward=False)",
        ],
        seed=1,
    )
    text = zoo_yaml({run.env_id: to_zoo_entry(run)}, header="made by a test")
    assert text.startswith("# made by a test\nCartPole-v1:\n")
    raw = yaml.safe_load(text)["CartPole-v1"]
    assert raw["learning_rate"] == "lin_0.001"
    assert raw["clip_range"] == 0.3  # the stochastic preset
    assert raw["policy_kwargs"] == (
        "dict(normalize_observations=True, normalize_rewards=False, net_arch=dict(pi=[32], vf=[32]), "
        "activation_fn=nn.ReLU)"
    )
    path = write(tmp_path, text)
    again = resolve_run_config(algo="ppo", env_id="CartPole-v1", config_path=path, seed=1)
    assert to_zoo_entry(again) == to_zoo_entry(run)
    assert again.hyperparameters["policy_kwargs"] == run.hyperparameters["policy_kwargs"]
    assert again.hyperparameters["learning_rate"](0.25) == pytest.approx(2.5e-4)


def test_precedence_defaults_preset_config_overrides(tmp_path):
    path = write(tmp_path, "CartPole-v1:\n  gamma: 0.95\n  n_epochs: 4\n  n_timesteps: 5000\n")
    run = resolve_run_config(
        algo="ppo",
        env_id="CartPole-v1",
        preset="locomotion",  # lr 1e-4, gamma 0.995, gae_lambda 0.97, 15 epochs
        config_path=path,
        overrides=["n_epochs=2"],
    )
    hp = run.hyperparameters
    assert hp["learning_rate"] == 1e-4  # preset over the default 3e-4
    assert hp["gae_lambda"] == 0.97  # preset
    assert hp["gamma"] == 0.95  # config entry over the preset
    assert hp["n_epochs"] == 2  # -p over the config entry
    assert hp["batch_size"] == 64  # the algorithm's default
    assert run.n_timesteps == 5000
    assert run.policy == "MlpPolicy"


def test_goal_env_defaults_to_multi_input_policy():
    run = resolve_run_config(algo="a2c", env_id="FetchReach-v4", n_timesteps=100)
    assert run.policy == "MultiInputPolicy"


def test_format_python_literal_inverts_parsing():
    value = {"net_arch": {"pi": [64, 64], "vf": [64]}, "activation_fn": nn.Tanh, "log_std_init": -1.5}
    text = format_python_literal(value)
    assert text == "dict(net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh, log_std_init=-1.5)"
    assert parse_policy_kwargs(text) == value
    with pytest.raises(ValueError, match="cannot be written"):
        format_python_literal({"features_extractor_class": RunConfig})


@pytest.mark.parametrize("algo", ["trpo", "ppo", "a2c"])
def test_shipped_zoo_configs_build(algo):
    """Every entry of zoo_configs/<algo>.yml resolves and is accepted by the constructor."""
    path = ZOO_CONFIGS / f"{algo}.yml"
    zoo = load_zoo_file(path)
    assert set(zoo) == SHIPPED_ENVS
    for key in zoo:
        env_id = "Acrobot-v1" if key == "default" else key
        run = resolve_run_config(algo=algo, env_id=env_id, config_path=path, seed=0)
        model = build_model(run, device="cpu")
        model.get_env().close()  # type: ignore[union-attr]
        assert isinstance(model, {"trpo": TRPO, "ppo": PPO, "a2c": A2C}[algo])
        if key.startswith("Fetch"):
            assert run.policy == "MultiInputPolicy"
            assert run.hyperparameters["policy_kwargs"]["normalize_observations"] is True


def test_episodes_ended_by_an_env_wrapper_are_reported():
    """An ``env_wrapper`` TimeLimit of 50 steps on Pendulum-v1 (whose own limit is 200) sits outside Monitor,
    as SB3's make_vec_env puts it: every episode is reported at 50 steps with the sum of its rewards, and
    evaluation ends (before, evaluate_policy waited for a Monitor report that never came)."""
    from sb3_trust.training import evaluate, make_env

    wrappers = (("gymnasium.wrappers.TimeLimit", {"max_episode_steps": 50}),)
    env = make_env("Pendulum-v1", seed=0, wrappers=wrappers)
    env.reset()
    total, reported = 0.0, []
    for _ in range(120):
        _, rewards, dones, infos = env.step(np.zeros((1, 1), dtype=np.float32))
        total += float(rewards[0])
        if dones[0]:
            reported.append((infos[0]["episode"]["l"], infos[0]["episode"]["r"], total))
            total = 0.0
    assert [length for length, _, _ in reported] == [50, 50]
    for _, episode_return, summed in reported:
        assert episode_return == pytest.approx(summed, abs=1e-5)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    result = evaluate(model, env, n_episodes=3)
    assert result.n_episodes == 3
    assert result.mean_length == 50.0
    model.learn(128)  # training's episode statistics get them too: 128 steps hold 2 whole 50-step episodes
    assert [episode["l"] for episode in model.ep_info_buffer][:2] == [50, 50]


def test_a_wrapper_ended_episode_is_reported_even_if_the_env_reuses_its_info_dict():
    """An env that returns one info dict every step carries Monitor's "episode" key from its first episode on:
    an episode that an outer TimeLimit ends later is still recorded (Monitor's own state decides, not the key)."""
    from sb3_trust.training import EndedOutsideMonitor

    class SameInfo(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.info = {}

        def step(self, action):
            observation, reward, terminated, truncated, info = self.env.step(action)
            self.info.update(info)
            return observation, reward, terminated, truncated, self.info

    monitor = Monitor(SameInfo(gym.make("Pendulum-v1")))
    env = EndedOutsideMonitor(gym.wrappers.TimeLimit(monitor, max_episode_steps=30))
    env.reset(seed=0)
    lengths = []
    for _ in range(90):
        _, _, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        if terminated or truncated:
            lengths.append(info["episode"]["l"])
            env.reset()
    assert lengths == [30, 30, 30]
    assert monitor.get_episode_lengths() == [30, 30, 30]
    # no Monitor in the chain: the wrapper passes everything through
    bare = EndedOutsideMonitor(gym.wrappers.TimeLimit(gym.make("Pendulum-v1"), max_episode_steps=5))
    bare.reset(seed=0)
    for _ in range(5):
        *_, info = bare.step(np.zeros(1, dtype=np.float32))
    assert "episode" not in info


# The entries of zoo_configs/ that a study chose or confirmed, with the study's folder in docs/studies/
# (scripts/tune_mujoco.sh, docs/results.md)
TUNED_ENTRIES = [
    ("ppo", "HalfCheetah-v5", "ppo-HalfCheetah-v5-1m-paired"),
    ("ppo", "Hopper-v5", "ppo-Hopper-v5-1m-paired"),
    ("ppo", "Walker2d-v5", "ppo-Walker2d-v5-1m"),
    ("ppo", "Ant-v5", "ppo-Ant-v5-1m-paired"),
    ("trpo", "Ant-v5", "trpo-Ant-v5-1m-paired"),
    ("trpo", "HalfCheetah-v5", "trpo-HalfCheetah-v5-1m-paired"),
    ("trpo", "Hopper-v5", "trpo-Hopper-v5-1m-confirm"),
    ("trpo", "Walker2d-v5", "trpo-Walker2d-v5-1m"),
]


def chosen_config(study: Path) -> Path:
    """The config a study chose: its ``best.yml``; for a paired confirmation the point of its verdict
    (``scripts/confirm_verdict.py``, with the ``-preset`` study beside it as a candidate where there is one, as
    ``scripts/tune_mujoco.sh`` runs it): the best trial's ``best.yml`` if a sampled point won, the candidate's
    ``base.yml`` if it did, else the base, the 1M-step study's ``base.yml`` (the confirmation's ``--config``)."""
    if not study.name.endswith("-paired"):
        return study / "best.yml"
    trials = read_trials(study / "trials.csv")
    preset = study.parent / f"{study.name.removesuffix('-paired')}-preset"
    if (preset / "trials.csv").is_file():
        trials.append(candidate_trial(preset))
    _, chosen = verdict_lines(trials)
    base = next(trial["label"] for trial in trials if trial["base"])
    if chosen == base:
        return study.parent / study.name.removesuffix("-paired") / "base.yml"
    if chosen == f"{preset.name} trial 0":
        return preset / "base.yml"
    assert (study / "best.yml").read_text().startswith(f"# Best trial ({chosen}, "), "the verdict is not the best"
    return study / "best.yml"


@pytest.mark.parametrize(("algo", "env_id", "folder"), TUNED_ENTRIES)
def test_tuned_entries_train_their_studys_chosen_point(algo: str, env_id: str, folder: str):
    """A tuned entry of zoo_configs/<algo>.yml resolves to what its study chose resolves to (every constructor
    argument, n_envs, policy, normalization, wrappers, env_kwargs), the budget aside, and the comment above it
    names the study's folder: an edit of either that the other does not follow fails here. A paired confirmation
    chooses by its verdict: TRPO Ant-v5's kept its base (RL Zoo's point), which was not its best trial (3685.1
    against trial 1's 3843.4, whose paired interval contains 0), TRPO HalfCheetah-v5's and PPO Ant-v5's a sampled
    point, PPO Hopper-v5's the candidate beside it (the entry shipped before the study, ppo-Hopper-v5-1m-preset)."""
    shipped = ZOO_CONFIGS / f"{algo}.yml"
    study = ZOO_CONFIGS.parent / "docs" / "studies" / folder
    entry, chosen = (
        to_zoo_entry(resolve_run_config(algo=algo, env_id=env_id, config_path=path, n_timesteps=10**6, seed=0))
        for path in (shipped, chosen_config(study))
    )
    assert entry == chosen
    lines = shipped.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.split(":")[0] == env_id)
    comment = []
    for line in reversed(lines[:start]):
        if not line.startswith("#"):
            break
        comment.append(line)
    assert f"docs/studies/{folder}/" in " ".join(comment)


def test_env_kwargs_reach_gym_make_for_training_evaluation_and_the_recorded_run(tmp_path, capsys):
    """RL Zoo's ``env_kwargs``: Pendulum-v1 made with g=2.0 (its default is 10.0) for training, in config.yml
    (read back by eval), and for eval of the saved model; a -p override merges into the entry's mapping."""
    from sb3_trust.cli import main
    from sb3_trust.training import make_env, recorded_env, training_env

    config = tmp_path / "ppo.yml"
    config.write_text("Pendulum-v1:\n  n_steps: 64\n  batch_size: 64\n  env_kwargs:\n    g: 2.0\n")
    run = resolve_run_config(algo="ppo", env_id="Pendulum-v1", config_path=config, n_timesteps=64, seed=0)
    assert run.env_kwargs == {"g": 2.0}
    env = training_env(run)
    assert env.envs[0].unwrapped.g == 2.0
    env.close()
    assert make_env("Pendulum-v1").envs[0].unwrapped.g == 10.0  # without them, the env's own default
    overridden = resolve_run_config(
        algo="ppo", env_id="Pendulum-v1", config_path=config, overrides=["env_kwargs=dict(render_mode=None)"], seed=0
    )
    assert overridden.env_kwargs == {"g": 2.0, "render_mode": None}
    assert to_zoo_entry(run)["env_kwargs"] == {"g": 2.0}
    output = tmp_path / "run"
    argv = ["train", "--algo", "ppo", "--env", "Pendulum-v1", "--config", str(config), "--n-timesteps", "64"]
    assert main([*argv, "--seed", "0", "--output", str(output), "--n-eval-episodes", "1"]) == 0
    assert "env_kwargs:\n    g: 2.0" in (output / "config.yml").read_text()
    assert recorded_env(output / "model.zip") == ("Pendulum-v1", (), {"g": 2.0})
    capsys.readouterr()
    assert main(["eval", str(output / "model.zip"), "--n-episodes", "1"]) == 0


def test_ant_without_contact_forces_in_its_observation(tmp_path, capsys):
    """Ant-v5's observation is 105 numbers, 27 without the contact forces (include_cfrc_ext_in_observation):
    the policy is built for the env the entry makes, and eval of the saved model makes the same env (with the
    default 105-number one it would refuse the model: its spaces differ)."""
    from sb3_trust.cli import main

    overrides = ["env_kwargs={include_cfrc_ext_in_observation: false}", "n_steps=64", "batch_size=64"]
    run = resolve_run_config(algo="trpo", env_id="Ant-v5", overrides=overrides, seed=0)
    model = build_model(run, device="cpu")
    assert model.observation_space.shape == (27,)
    model.get_env().close()  # type: ignore[union-attr]
    default = build_model(resolve_run_config(algo="trpo", env_id="Ant-v5", seed=0), device="cpu")
    assert default.observation_space.shape == (105,)
    default.get_env().close()  # type: ignore[union-attr]
    output = tmp_path / "ant"
    argv = ["train", "--algo", "trpo", "--env", "Ant-v5", "--n-timesteps", "64", "--n-eval-episodes", "1"]
    assert main([*argv, "--seed", "0", "--output", str(output), "-p", *overrides]) == 0
    capsys.readouterr()
    assert main(["eval", str(output / "model.zip"), "--n-episodes", "1"]) == 0
    assert main(["eval", str(output / "model.zip"), "--env", "Ant-v5", "--n-episodes", "1"]) == 2


@pytest.mark.parametrize(
    ("env_kwargs", "message"),
    [
        ("[1, 2]", "env_kwargs must map argument names to values (or be a 'dict(...)' string), got [1, 2]"),
        ("dict(g=nn.ReLU)", "env_kwargs g: <class 'torch.nn.modules.activation.ReLU'> is not a plain value"),
        ("{nope: 1}", "cannot make environment 'Pendulum-v1' with env_kwargs {'nope': 1}: "),
    ],
)
def test_bad_env_kwargs_are_one_line_errors(env_kwargs, message, tmp_path):
    with pytest.raises(BadInput) as caught:
        resolve_run_config(algo="ppo", env_id="Pendulum-v1", overrides=[f"env_kwargs={env_kwargs}"], seed=0)
    assert message in str(caught.value)
    assert "\n" not in str(caught.value)
