"""``sb3-trust train`` and ``sb3-trust eval`` through the installed console script, in subprocesses.

Budgets are tiny (a few hundred steps): these tests check what the command line writes, prints and returns,
not how well the agents learn.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import torch as th
from sb3_contrib import TRPO as ContribTRPO
from stable_baselines3 import A2C as SB3A2C
from stable_baselines3 import PPO as SB3PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_trust import A2C, PPO
from sb3_trust.cli import main
from sb3_trust.config import load_zoo_file

# the console script pip installed beside this interpreter (pyproject: sb3-trust = "sb3_trust.cli:main")
SCRIPT = Path(sys.executable).parent / "sb3-trust"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def sb3_trust(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    assert SCRIPT.is_file(), f"{SCRIPT} is missing: run `pip install -e .` first"
    return subprocess.run(
        [str(SCRIPT), *map(str, args)], capture_output=True, text=True, env=ENV, cwd=cwd, timeout=300, check=False
    )


def policy_state(path: Path) -> dict[str, th.Tensor]:
    with zipfile.ZipFile(path) as archive:
        return th.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def check_ok(result: subprocess.CompletedProcess[str]) -> None:
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr


# --- train, then eval -------------------------------------------------------------------------------------


TRAIN_RUNS = {
    # PPO at a tiny budget: two updates of 256 steps
    "cartpole": [
        "train", "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", "500", "--seed", "3",
        "--n-eval-episodes", "2", "-p", "n_steps=256", "batch_size=64", "n_epochs=2",
    ],
    # TRPO, 2 envs, 2 updates of 2 x 100 steps, with a schedule, named activation and in-model normalization
    "pendulum": [
        "train", "--algo", "trpo", "--env", "Pendulum-v1", "--n-timesteps", "400", "--seed", "0",
        "--n-envs", "2", "--n-eval-episodes", "1", "--no-progress-bar",
        "-p", "n_steps=100", "batch_size=50", "n_critic_updates=2", "learning_rate=lin_1e-3",
        "policy_kwargs=dict(net_arch=dict(pi=[32, 32], vf=[32, 32]), activation_fn=nn.ReLU)",
        "normalize=dict(norm_obs=True, norm_reward=False)",
    ],
    # A2C in 2 subprocess environments, 10 updates of 2 x 10 steps, RL Zoo's normalize: true
    "a2c_subproc": [
        "train", "--algo", "a2c", "--env", "CartPole-v1", "--n-timesteps", "200", "--seed", "1",
        "--n-envs", "2", "--vec-env", "subproc", "--n-eval-episodes", "1", "--no-progress-bar",
        "-p", "n_steps=10", "normalize=true",
    ],
}  # fmt: skip


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> dict[str, tuple[Path, subprocess.CompletedProcess[str]]]:
    """The training runs of TRAIN_RUNS, run concurrently, each into its own output folder."""
    root = tmp_path_factory.mktemp("runs")

    def train(name: str) -> tuple[Path, subprocess.CompletedProcess[str]]:
        return root / name, sb3_trust(*TRAIN_RUNS[name], "--output", root / name)

    with ThreadPoolExecutor(max_workers=3) as pool:
        return dict(zip(TRAIN_RUNS, pool.map(train, TRAIN_RUNS), strict=True))


@pytest.fixture
def cartpole_run(trained) -> tuple[Path, subprocess.CompletedProcess[str]]:
    output, result = trained["cartpole"]
    check_ok(result)
    return output, result


def test_train_writes_the_run_folder(cartpole_run):
    output, result = cartpole_run
    names = sorted(path.name for path in output.iterdir())
    events = [name for name in names if name.startswith("events.out.tfevents.")]
    assert len(events) == 1  # SB3's TensorBoard log
    assert [name for name in names if name not in events] == [
        "command.txt",
        "config.yml",
        "episodes.csv",
        "evaluation.json",
        "learning_curve.png",
        "model.zip",
        "progress.csv",
    ]
    assert (output / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    command = (output / "command.txt").read_text()
    assert command.startswith("sb3-trust train --algo ppo --env CartPole-v1 --n-timesteps 500 --seed 3")
    # the config is keyed by the env id and holds every constructor argument, resolved
    entry = load_zoo_file(output / "config.yml")["CartPole-v1"]
    assert entry["n_timesteps"] == 500
    assert entry["n_steps"] == 256
    assert entry["n_epochs"] == 2
    assert entry["learning_rate"] == 3e-4  # PPO's default
    assert entry["policy"] == "MlpPolicy"
    # the summary: 500 steps asked, two rollouts of 256 taken
    lines = result.stdout.splitlines()
    assert lines[-3].startswith("trained PPO on CartPole-v1: 512 steps in ")
    assert "steps/s), seed 3" in lines[-3]
    assert lines[-2].startswith("final evaluation (2 episodes, deterministic): return ")
    assert lines[-1].startswith(f"files in {output}/: command.txt, config.yml")
    evaluation = json.loads((output / "evaluation.json").read_text())
    assert evaluation["n_episodes"] == 2
    assert evaluation["success_rate"] is None


def test_eval_finds_the_env_beside_the_model(cartpole_run):
    output, _ = cartpole_run
    result = sb3_trust("eval", output / "model.zip", "--n-episodes", "3", "--seed", "0", "--json")
    check_ok(result)
    report = json.loads(result.stdout)
    assert report["env_id"] == "CartPole-v1"  # from config.yml beside model.zip
    assert report["algo"] == "ppo"  # told from the zip
    assert report["n_episodes"] == 3
    assert len(report["episode_rewards"]) == 3
    assert report["success_rate"] is None  # CartPole reports no is_success
    assert report["deterministic"] is True
    # CartPole pays 1 per step: the returns are episode lengths, between 8 and 500 steps
    assert all(8 <= reward <= 500 for reward in report["episode_rewards"])
    assert report["std_reward"] >= 0.0


def test_written_config_reproduces_the_run(cartpole_run, tmp_path):
    output, _ = cartpole_run
    again = tmp_path / "again"
    result = sb3_trust(
        "train", "--algo", "ppo", "--env", "CartPole-v1", "--config", output / "config.yml", "--seed", "3",
        "--output", again, "--n-eval-episodes", "2", "--no-progress-bar",
    )  # fmt: skip
    check_ok(result)
    first, second = policy_state(output / "model.zip"), policy_state(again / "model.zip")
    assert first.keys() == second.keys()
    assert all(th.equal(first[key], second[key]) for key in first)
    # and the config it writes is the same, below the header naming the command
    body = [line for line in (output / "config.yml").read_text().splitlines() if not line.startswith("#")]
    assert body == [line for line in (again / "config.yml").read_text().splitlines() if not line.startswith("#")]


def test_train_then_eval_pendulum_trpo(trained):
    output, result = trained["pendulum"]
    check_ok(result)
    assert "trained TRPO on Pendulum-v1: 400 steps" in result.stdout
    entry = load_zoo_file(output / "config.yml")["Pendulum-v1"]
    assert entry["n_envs"] == 2
    assert entry["learning_rate"] == "lin_0.001"
    assert entry["policy_kwargs"] == (
        "dict(normalize_observations=True, normalize_rewards=False, net_arch=dict(pi=[32, 32], vf=[32, 32]), "
        "activation_fn=nn.ReLU)"
    )

    result = sb3_trust("eval", output / "model.zip", "--n-episodes", "2", "--seed", "1", "--stochastic")
    check_ok(result)
    lines = result.stdout.splitlines()
    assert lines[0] == f"TRPO {output / 'model.zip'} on Pendulum-v1, 2 episodes, stochastic"
    # Pendulum's episodes are 200 steps, with rewards in [-16.3, 0]
    assert lines[1].startswith("return -")
    assert lines[1].endswith("(mean +/- std), length 200.0")
    assert len(lines) == 2  # no success rate: Pendulum reports no is_success


def test_train_a2c_in_subprocess_envs(trained):
    output, result = trained["a2c_subproc"]
    check_ok(result)
    assert "trained A2C on CartPole-v1: 200 steps" in result.stdout
    entry = load_zoo_file(output / "config.yml")["CartPole-v1"]
    assert entry["n_envs"] == 2
    # normalize: true is written back as the in-model normalization it turned on
    assert entry["policy_kwargs"] == "dict(normalize_observations=True, normalize_rewards=True)"
    assert "normalize" not in entry


# --- eval of zips from sb3-trust, SB3 and sb3-contrib ---------------------------------------------------


def eval_report(args: list[str | Path], *, in_subprocess: bool, capsys: pytest.CaptureFixture[str]) -> dict:
    """``sb3-trust eval ... --json`` through the console script, or through ``cli.main`` in this process."""
    if in_subprocess:
        result = sb3_trust("eval", *args, "--json")
        check_ok(result)
        return json.loads(result.stdout)
    assert main(["eval", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_eval_reports_success_rate_of_goal_envs(tmp_path, capsys):
    model = A2C("MultiInputPolicy", "FetchReach-v4", n_steps=5, seed=0, policy_kwargs={"net_arch": [16]})
    model.save(tmp_path / "fetch.zip")
    args: list[str | Path] = [tmp_path / "fetch.zip", "--env", "FetchReach-v4", "--n-episodes", "2"]
    report = eval_report(args, in_subprocess=False, capsys=capsys)
    assert report["algo"] == "a2c"
    assert report["n_episodes"] == 2
    # FetchReach reports is_success: the rate over 2 episodes is 0, 0.5 or 1 (not null)
    assert report["success_rate"] in (0.0, 0.5, 1.0)


@pytest.mark.parametrize(
    ("algo_class", "env_id", "algo", "kwargs", "in_subprocess"),
    [
        (SB3PPO, "CartPole-v1", "ppo", {"n_steps": 64, "batch_size": 32}, True),
        (ContribTRPO, "Pendulum-v1", "trpo", {"n_steps": 64, "batch_size": 32}, True),
        (SB3A2C, "CartPole-v1", "a2c", {}, False),  # in this process: each script start costs seconds of imports
    ],
    ids=["sb3_ppo", "contrib_trpo", "sb3_a2c"],
)
def test_eval_of_sb3_and_sb3_contrib_zips_matches_their_own_evaluation(
    tmp_path, capsys, algo_class, env_id, algo, kwargs, in_subprocess
):
    model = algo_class("MlpPolicy", env_id, seed=0, policy_kwargs={"net_arch": [16]}, **kwargs)
    model.learn(64)
    model.save(tmp_path / "model.zip")
    # the library's own evaluation, on the environment `eval --seed 5` makes
    expected, _ = evaluate_policy(
        model, make_vec_env(env_id, n_envs=1, seed=5), n_eval_episodes=2, return_episode_rewards=True
    )
    args: list[str | Path] = [tmp_path / "model.zip", "--env", env_id, "--n-episodes", "2", "--seed", "5"]
    report = eval_report(args, in_subprocess=in_subprocess, capsys=capsys)
    assert report["algo"] == algo  # told from the zip
    # loaded into sb3-trust's class of the same algorithm, the model acts exactly as in its own library
    assert report["episode_rewards"] == pytest.approx(expected)


# --- bad input: exit status 2, one line on stderr, no traceback, nothing written ----------------------------

TRAIN = ["train", "--algo", "ppo", "--env", "CartPole-v1", "--n-timesteps", "256", "--output", "{out}"]
# case: (arguments, text the one stderr line contains); {tmp} is the test's folder, {out} its output folder
BAD_INPUTS = {
    "unknown env id": (
        ["train", "--algo", "ppo", "--env", "CartPol-v1", "--output", "{out}"],
        "unknown environment id 'CartPol-v1'; closest registered ids: CartPole-v1",
    ),
    "unknown algorithm": (
        ["train", "--algo", "sac", "--env", "CartPole-v1", "--output", "{out}"],
        "argument --algo: invalid choice: 'sac'",
    ),
    "unknown preset": ([*TRAIN, "--preset", "fast"], "argument --preset: invalid choice: 'fast'"),
    "unknown hyperparameter": (
        [*TRAIN, "-p", "n_epoch=3"],
        "-p: unknown hyperparameter 'n_epoch' for PPO; valid: learning_rate, n_steps, batch_size, n_epochs,",
    ),
    "wrong type": ([*TRAIN, "-p", "n_steps=many"], "-p: n_steps must be an integer, got 'many'"),
    "malformed yaml": ([*TRAIN, "--config", "{tmp}/malformed.yml"], "malformed.yml at line 3, column 9"),
    "missing model": (["eval", "{tmp}/absent.zip"], "absent.zip does not exist"),
    "not a zip": (["eval", "{tmp}/malformed.yml"], "malformed.yml is not a zip file"),
    "zip of another algorithm": (
        ["eval", "{tmp}/ppo.zip", "--algo", "trpo", "--env", "CartPole-v1"],
        "ppo.zip holds a PPO model, not TRPO (--algo trpo)",
    ),
}
# more bad input, checked in this process through cli.main (each start of the script costs seconds of imports)
MORE_BAD_INPUTS = {
    "unknown key in config": (
        [*TRAIN, "--config", "{tmp}/unknown_key.yml"],
        "unknown_key.yml entry CartPole-v1: unknown hyperparameter 'lr' for PPO; valid:",
    ),
    "rejected by the constructor": (
        [*TRAIN, "-p", "n_steps=32", "clip_range=-0.2"],
        "invalid hyperparameters for ppo: clip_range must be a number in (0, inf) or a schedule, got -0.2",
    ),
    "unknown policy argument": (
        [*TRAIN, "-p", "policy_kwargs=dict(net_arch=[8], widths=3)"],
        "invalid hyperparameters for ppo: ",
    ),
    "eval in policy_kwargs": (
        [*TRAIN, "-p", "policy_kwargs=dict(net_arch=__import__('os').getcwd())"],
        "-p: policy_kwargs: unsupported expression",
    ),
    "not KEY=VALUE": ([*TRAIN, "-p", "n_steps"], "-p 'n_steps': expected KEY=VALUE"),
    "missing config": ([*TRAIN, "--config", "{tmp}/absent.yml"], "cannot read config file"),
    "no entry in config": ([*TRAIN, "--config", "{tmp}/other_env.yml"], "has no entry for CartPole-v1"),
    "output folder in use": ([*TRAIN[:-1], "{tmp}"], "already exists and is not empty"),
    "no command": ([], "the following arguments are required: COMMAND"),
    "no env recorded": (["eval", "{tmp}/ppo.zip"], "no environment recorded beside"),
    "env of other spaces": (["eval", "{tmp}/ppo.zip", "--env", "Pendulum-v1"], "Observation spaces do not match"),
    "bad episode count": (["eval", "{tmp}/ppo.zip", "--n-episodes", "0"], "argument --n-episodes: expected a positive"),
}


@pytest.fixture(scope="module")
def bad_input_folder(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "malformed.yml").write_text("CartPole-v1:\n  n_steps: 64\n   gamma: [0.9\n")
    (tmp / "unknown_key.yml").write_text("CartPole-v1:\n  lr: 0.001\n")
    (tmp / "other_env.yml").write_text("Pendulum-v1:\n  n_steps: 64\n")
    PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs={"net_arch": [8]}).save(tmp / "ppo.zip")
    return tmp


def case_arguments(cases: dict[str, tuple[list[str], str]], case: str, tmp: Path) -> tuple[list[str], Path]:
    out = tmp / "out" / case.replace(" ", "_")
    return [arg.format(tmp=tmp, out=out) for arg in cases[case][0]], out


@pytest.fixture(scope="module")
def bad_input_results(bad_input_folder) -> dict[str, tuple[subprocess.CompletedProcess[str], Path]]:
    """Every case of BAD_INPUTS through the console script, run concurrently."""

    def run(case: str) -> tuple[subprocess.CompletedProcess[str], Path]:
        args, out = case_arguments(BAD_INPUTS, case, bad_input_folder)
        return sb3_trust(*args, cwd=bad_input_folder), out

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(zip(BAD_INPUTS, pool.map(run, BAD_INPUTS), strict=True))


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input(bad_input_results, case):
    result, output = bad_input_results[case]
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust: error: ")
    assert BAD_INPUTS[case][1] in lines[0]
    assert not output.exists()  # nothing half-written
    assert result.stdout == ""


@pytest.mark.parametrize("case", list(MORE_BAD_INPUTS))
def test_more_bad_input(bad_input_folder, case, capsys):
    args, output = case_arguments(MORE_BAD_INPUTS, case, bad_input_folder)
    assert main(args) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust: error: ")
    assert MORE_BAD_INPUTS[case][1] in lines[0]
    assert not output.exists()
    assert captured.out == ""


# --- tune (the tuner itself is tested in test_tuning.py) ---------------------------------------------------


def test_tune_is_a_subcommand_of_the_console_script(tmp_path):
    help_text = sb3_trust("tune", "--help")
    check_ok(help_text)
    for option in ["--n-trials", "--storage", "--n-jobs", "--pruner", "--sampler", "--n-seeds", "--n-evaluations"]:
        assert option in help_text.stdout
    out = tmp_path / "tune"
    result = sb3_trust(
        "tune", "--algo", "ppo", "--env", "CartPole-v1", "--preset", "fast", "--n-trials", "2",
        "--n-timesteps", "256", "--output", out,
    )  # fmt: skip
    assert result.returncode == 2
    assert len(result.stderr.splitlines()) == 1
    assert "fast" in result.stderr
    assert not out.exists()
