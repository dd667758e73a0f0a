"""Training and evaluation runs: what ``sb3-trust train`` and ``sb3-trust eval`` do, callable from Python.

Hyperparameters are resolved in layers, lowest first: the algorithm's constructor defaults, a preset, the config
file's entry for the environment (or its ``default``), then ``KEY=VALUE`` overrides. Everything a user can get
wrong is checked (the model itself is constructed) before anything is written, so a rejected run leaves no
output folder behind; bad input raises :class:`~sb3_trust.config.BadInput`.
"""

from __future__ import annotations

import csv
import difflib
import inspect
import json
import time
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from datetime import datetime
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from sb3_trust.a2c import A2C
from sb3_trust.config import (
    DEFAULT_ENTRY,
    BadInput,
    RunConfig,
    WrapperSpec,
    ZooEntry,
    hyperparameter_names,
    load_zoo_file,
    parse_entry,
    parse_env_wrappers,
    select_entry,
    to_zoo_entry,
    wrap_env,
    zoo_yaml,
)
from sb3_trust.ppo import PPO
from sb3_trust.presets import preset_kwargs
from sb3_trust.trpo import TRPO

ALGORITHMS: Mapping[str, type[BaseAlgorithm]] = {"trpo": TRPO, "ppo": PPO, "a2c": A2C}
VEC_ENVS: Mapping[str, type[DummyVecEnv] | type[SubprocVecEnv]] = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
DEFAULT_N_TIMESTEPS = 1_000_000
# the final evaluation's environment is seeded apart from the training environments (seed, seed + 1, ...)
EVAL_SEED_OFFSET = 10_000


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    if algo not in ALGORITHMS:
        raise BadInput(f"unknown algorithm {algo!r}: choose one of {', '.join(ALGORITHMS)}")
    return ALGORITHMS[algo]


def check_env_id(env_id: str) -> None:
    """:raises BadInput: if no environment is registered under ``env_id``, naming the closest ids."""
    if env_id in gym.registry:
        return
    close = difflib.get_close_matches(env_id, list(gym.registry), n=3, cutoff=0.6)
    hint = f"; closest registered ids: {', '.join(close)}" if close else "; see gymnasium.pprint_registry()"
    raise BadInput(f"unknown environment id {env_id!r}{hint}")


# --- resolving a run --------------------------------------------------------------------------------------


def parse_overrides(overrides: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` strings as an entry; values are read as YAML scalars (``64``, ``true``, ``[64, 64]``)."""
    entry: dict[str, Any] = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise BadInput(f"-p {item!r}: expected KEY=VALUE")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        entry[key.strip()] = value
    return entry


def resolve_run_config(
    *,
    algo: str,
    env_id: str,
    preset: str | None = None,
    config_path: str | Path | None = None,
    overrides: Sequence[str] = (),
    n_timesteps: int | None = None,
    n_envs: int | None = None,
    seed: int | None = None,
    vec_env: str = "dummy",
) -> RunConfig:
    """The run's fully resolved configuration (explicit arguments win over every layer).

    :raises BadInput: for an unknown algorithm, environment, preset or key, or a value of the wrong type
    """
    algo_class = algorithm_class(algo)
    check_env_id(env_id)
    if vec_env not in VEC_ENVS:
        raise BadInput(f"unknown vec env {vec_env!r}: choose one of {', '.join(VEC_ENVS)}")
    layers: list[ZooEntry] = []
    if preset is not None:
        try:
            values = preset_kwargs(algo, preset)
        except ValueError as error:
            raise BadInput(str(error)) from error
        layers.append(parse_entry(values, algo_class=algo_class, source=f"preset {preset}"))
    if config_path is not None:
        key, raw = select_entry(load_zoo_file(config_path), env_id, source=str(config_path))
        layers.append(parse_entry(raw, algo_class=algo_class, source=f"{config_path} entry {key}"))
    if overrides:
        layers.append(parse_entry(parse_overrides(overrides), algo_class=algo_class, source="-p"))
    resolved = ZooEntry()
    for layer in layers:
        resolved = layer.over(resolved)

    parameters = inspect.signature(algo_class).parameters
    hyperparameters = {name: parameters[name].default for name in hyperparameter_names(algo_class)}
    hyperparameters.update(resolved.hyperparameters)
    hyperparameters["policy_kwargs"] = {**(hyperparameters.get("policy_kwargs") or {}), **resolved.policy_kwargs}
    wrappers = resolved.env_wrappers or ()
    return RunConfig(
        algo=algo,
        env_id=env_id,
        policy=resolved.policy or default_policy(env_id, wrappers),
        n_timesteps=n_timesteps or resolved.n_timesteps or DEFAULT_N_TIMESTEPS,
        n_envs=n_envs or resolved.n_envs or 1,
        hyperparameters=hyperparameters,
        env_wrappers=wrappers,
        seed=seed,
        vec_env=vec_env,
    )


def default_policy(env_id: str, wrappers: tuple[WrapperSpec, ...] = ()) -> str:
    """``MultiInputPolicy`` for ``Dict`` observations (goal environments), else ``MlpPolicy``."""
    env = wrap_env(gym.make(env_id), wrappers)
    try:
        return "MultiInputPolicy" if isinstance(env.observation_space, spaces.Dict) else "MlpPolicy"
    finally:
        env.close()


def make_env(
    env_id: str, *, n_envs: int = 1, seed: int | None = None, wrappers: tuple[WrapperSpec, ...] = (), vec_env="dummy"
) -> VecEnv:
    """``n_envs`` Monitor-wrapped copies of ``env_id`` (seeded ``seed``, ``seed + 1``, ...) in a VecEnv."""
    return make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        wrapper_class=partial(wrap_env, wrappers=wrappers) if wrappers else None,
        vec_env_cls=VEC_ENVS[vec_env],
    )


def build_model(run: RunConfig, *, device: str = "auto") -> BaseAlgorithm:
    """The run's model on its environments; the constructor's ``ValueError`` / ``TypeError`` become
    :class:`BadInput` (they are how the algorithms reject hyperparameters)."""
    env = make_env(run.env_id, n_envs=run.n_envs, seed=run.seed, wrappers=run.env_wrappers, vec_env=run.vec_env)
    try:
        return ALGORITHMS[run.algo](run.policy, env, seed=run.seed, device=device, **run.hyperparameters)
    except (ValueError, TypeError) as error:
        env.close()
        raise BadInput(f"invalid hyperparameters for {run.algo}: {error}") from error


def default_output(run: RunConfig) -> Path:
    """``runs/<algo>_<env>_<seed>`` (``<timestamp>`` in place of the seed when none was given)."""
    tag = str(run.seed) if run.seed is not None else datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{run.algo}_{run.env_id}_{tag}"


# --- training ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Episode:
    """One finished training episode."""

    timestep: int
    reward: float
    length: int
    success: float | None


class EpisodeRecorder(BaseCallback):
    """Records every finished episode (from the Monitor wrapper's ``info["episode"]``) for the learning curve."""

    def __init__(self) -> None:
        super().__init__()
        self.episodes: list[Episode] = []

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            episode = info.get("episode")
            if episode is not None:
                success = info.get("is_success")
                self.episodes.append(
                    Episode(
                        timestep=self.num_timesteps,
                        reward=float(episode["r"]),
                        length=int(episode["l"]),
                        success=None if success is None else float(success),
                    )
                )
        return True


@dataclass(frozen=True, kw_only=True)
class EvalResult:
    """Returns (and success rate where the environment reports ``info["is_success"]``) of evaluation episodes."""

    mean_reward: float
    std_reward: float
    n_episodes: int
    success_rate: float | None
    mean_length: float
    episode_rewards: list[float]


@dataclass(frozen=True, kw_only=True)
class TrainResult:
    """What a finished training run produced."""

    run: RunConfig
    output: Path
    files: list[str]
    n_timesteps: int
    """Steps actually taken (a whole number of rollouts, so at least ``run.n_timesteps``)."""
    seconds: float
    steps_per_second: float
    evaluation: EvalResult


def train(
    run: RunConfig,
    *,
    output: str | Path | None = None,
    command: str = "",
    device: str = "auto",
    progress_bar: bool = True,
    log_stdout: bool = False,
    n_eval_episodes: int = 5,
) -> TrainResult:
    """Train ``run`` and write into ``output``: ``model.zip``, ``config.yml`` (``run`` in the zoo format, to
    reproduce it with ``--config``), ``command.txt``, SB3's ``progress.csv`` and TensorBoard event file,
    ``episodes.csv``, ``learning_curve.png`` and ``evaluation.json``.

    :raises BadInput: before anything is written, if the run cannot start
    """
    folder = Path(output) if output is not None else default_output(run)
    # without a seed one is drawn (and written into config.yml), so that every run can be reproduced
    seed = run.seed if run.seed is not None else int(np.random.SeedSequence().generate_state(1)[0] >> 1)
    run = replace(run, seed=seed)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise BadInput(f"output folder {folder} already exists and is not empty; choose another --output")
    config_text = config_yaml(run, command=command, folder=folder)
    model = build_model(run, device=device)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.yml").write_text(config_text)
    (folder / "command.txt").write_text(command + "\n")

    formats = ["csv", "tensorboard"]
    model.set_logger(configure(str(folder), [*formats, *(["stdout"] if log_stdout else [])]))
    recorder = EpisodeRecorder()
    start = time.perf_counter()
    model.learn(run.n_timesteps, callback=recorder, progress_bar=progress_bar)
    seconds = time.perf_counter() - start
    model.save(folder / "model.zip")
    model.get_env().close()  # type: ignore[union-attr]

    write_episodes(recorder.episodes, folder / "episodes.csv")
    plot_learning_curve(recorder.episodes, folder / "learning_curve.png", title=f"{run.algo.upper()} on {run.env_id}")
    eval_env = make_env(run.env_id, seed=seed + EVAL_SEED_OFFSET, wrappers=run.env_wrappers)
    evaluation = evaluate(model, eval_env, n_episodes=n_eval_episodes, deterministic=True)
    eval_env.close()
    (folder / "evaluation.json").write_text(json.dumps(asdict(evaluation), indent=2) + "\n")
    return TrainResult(
        run=run,
        output=folder,
        files=sorted(path.name for path in folder.iterdir()),
        n_timesteps=model.num_timesteps,
        seconds=seconds,
        steps_per_second=model.num_timesteps / max(seconds, 1e-9),
        evaluation=evaluation,
    )


def config_yaml(run: RunConfig, *, command: str = "", folder: Path | None = None) -> str:
    """``run`` as a zoo file with one entry, headed by the command that made it and how to reproduce it."""
    config = folder / "config.yml" if folder is not None else "config.yml"
    again = f"sb3-trust train --algo {run.algo} --env {run.env_id} --config {config} --seed {run.seed}"
    header = [command, ""] if command else []
    header += ["Fully resolved hyperparameters of this run (RL Zoo format). To reproduce it:", f"  {again}"]
    try:
        return zoo_yaml({run.env_id: to_zoo_entry(run)}, header="\n".join(header))
    except ValueError as error:
        raise BadInput(str(error)) from error


def write_episodes(episodes: Sequence[Episode], path: Path) -> None:
    with path.open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["timestep", "reward", "length", "success"])
        for episode in episodes:
            writer.writerow([episode.timestep, episode.reward, episode.length, episode.success])


def plot_learning_curve(episodes: Sequence[Episode], path: Path, *, title: str) -> None:
    """Episode return against environment steps (and success rate, for goal environments), with a moving
    average over 10 episodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    successes = [e for e in episodes if e.success is not None]
    rows = 2 if successes else 1
    figure, axes = plt.subplots(rows, 1, figsize=(7, 3.2 * rows), sharex=True, squeeze=False)
    steps = np.array([e.timestep for e in episodes])
    returns = np.array([e.reward for e in episodes])
    axis = axes[0][0]
    axis.plot(steps, returns, ".", alpha=0.3, label="episode")
    if len(returns):
        axis.plot(steps, _moving_average(returns), label="mean of last 10")
    axis.set_ylabel("episode return")
    axis.set_title(title)
    axis.legend(loc="lower right")
    if successes:
        axis = axes[1][0]
        axis.plot([e.timestep for e in successes], _moving_average(np.array([e.success for e in successes])))
        axis.set_ylabel("success rate (last 10)")
        axis.set_ylim(-0.05, 1.05)
    axes[-1][0].set_xlabel("environment steps")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def _moving_average(values: np.ndarray, window: int = 10) -> np.ndarray:
    sums = np.cumsum(values, dtype=np.float64)
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    sums[window:] = sums[window:] - sums[:-window]
    return sums / counts


# --- evaluation -------------------------------------------------------------------------------------------


def evaluate(model: BaseAlgorithm, env: VecEnv, *, n_episodes: int, deterministic: bool = True) -> EvalResult:
    """Run ``n_episodes`` episodes of ``model`` on ``env`` (one Monitor-wrapped environment)."""
    successes: list[float] = []

    def record_success(local: dict[str, Any], _globals: dict[str, Any]) -> None:
        info = local["info"]
        if local["done"] and "episode" in info and "is_success" in info:
            successes.append(float(info["is_success"]))

    rewards, lengths = evaluate_policy(
        model,
        env,
        n_eval_episodes=n_episodes,
        deterministic=deterministic,
        return_episode_rewards=True,
        callback=record_success,
    )
    returns = np.asarray(rewards, dtype=np.float64)
    return EvalResult(
        mean_reward=float(returns.mean()),
        std_reward=float(returns.std()),
        n_episodes=len(returns),
        success_rate=float(np.mean(successes)) if successes else None,
        mean_length=float(np.mean(lengths)),
        episode_rewards=[float(r) for r in returns],
    )


def zip_data(path: Path) -> dict[str, Any]:
    """The ``data`` entry of an SB3 model zip (its JSON, not unpickled).

    :raises BadInput: if the file is missing, is not a zip, or is not an SB3 model
    """
    if not path.is_file():
        raise BadInput(f"model file {path} does not exist")
    if not zipfile.is_zipfile(path):
        raise BadInput(f"{path} is not a zip file (expected a model saved with model.save())")
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (KeyError, json.JSONDecodeError, zipfile.BadZipFile) as error:
        raise BadInput(f"{path} is not a Stable-Baselines3 model zip (no readable 'data' entry)") from error
    if not isinstance(data, dict):
        raise BadInput(f"{path} is not a Stable-Baselines3 model zip (no readable 'data' entry)")
    return data


def detect_algorithm(data: Mapping[str, Any]) -> str | None:
    """The algorithm of a zip's ``data``, from the arguments only it stores: TRPO has ``cg_max_steps``, PPO
    ``n_epochs``, A2C ``n_steps`` without ``batch_size`` (true of sb3-trust's, SB3's and sb3-contrib's zips)."""
    if "cg_max_steps" in data:
        return "trpo"
    if "n_epochs" in data:
        return "ppo"
    if "n_steps" in data and "batch_size" not in data:
        return "a2c"
    return None


def recorded_env(model_path: Path) -> tuple[str, tuple[WrapperSpec, ...]] | None:
    """The environment (and wrappers) recorded in ``config.yml`` beside a model, if it names exactly one."""
    config = model_path.parent / "config.yml"
    if not config.is_file():
        return None
    zoo = load_zoo_file(config)
    env_ids = [key for key in zoo if key != DEFAULT_ENTRY]
    if len(env_ids) != 1:
        return None
    wrappers = zoo[env_ids[0]].get("env_wrapper")
    try:
        return env_ids[0], () if wrappers is None else parse_env_wrappers(wrappers)
    except ValueError as error:
        raise BadInput(f"{config}: {error}") from error


@dataclass(frozen=True, kw_only=True)
class ZipEvaluation:
    """The evaluation of a saved model, with what was evaluated."""

    model: Path
    algo: str
    env_id: str
    deterministic: bool
    result: EvalResult


def evaluate_zip(
    path: str | Path,
    *,
    env_id: str | None = None,
    algo: str | None = None,
    n_episodes: int = 10,
    seed: int | None = None,
    deterministic: bool = True,
    device: str = "auto",
) -> ZipEvaluation:
    """Evaluate a model zip of sb3-trust's, SB3's or sb3-contrib's TRPO, PPO or A2C.

    The algorithm is told from the zip (``algo`` must agree with it; it is needed only when the zip does not
    tell), the environment defaults to the one in ``config.yml`` beside the zip.

    :raises BadInput: for a missing or foreign file, an algorithm other than ``algo``, an unknown environment,
        or an environment whose spaces differ from the model's
    """
    path = Path(path)
    data = zip_data(path)
    if "n_steps" not in data:
        raise BadInput(f"{path} holds no on-policy model (TRPO, PPO or A2C)")
    found = detect_algorithm(data)
    if algo is not None:
        algorithm_class(algo)
        if found is not None and found != algo:
            raise BadInput(f"{path} holds a {found.upper()} model, not {algo.upper()} (--algo {algo})")
    algo = algo or found
    if algo is None:
        raise BadInput(f"cannot tell the algorithm of {path}; pass --algo")
    wrappers: tuple[WrapperSpec, ...] = ()
    if env_id is None:
        recorded = recorded_env(path)
        if recorded is None:
            raise BadInput(f"no environment recorded beside {path} (config.yml); pass --env")
        env_id, wrappers = recorded
    check_env_id(env_id)
    env = make_env(env_id, seed=seed, wrappers=wrappers)
    try:
        # loaded without the env: SB3's load(env=...) would reseed it with the model's training seed
        model = ALGORITHMS[algo].load(path, device=device)
        try:
            check_for_correct_spaces(env, model.observation_space, model.action_space)
        except ValueError as error:
            raise BadInput(f"cannot evaluate {path} on {env_id}: {error}") from error
        result = evaluate(model, env, n_episodes=n_episodes, deterministic=deterministic)
    finally:
        env.close()
    return ZipEvaluation(model=path, algo=algo, env_id=env_id, deterministic=deterministic, result=result)


__all__ = [
    "ALGORITHMS",
    "EvalResult",
    "TrainResult",
    "ZipEvaluation",
    "build_model",
    "check_env_id",
    "detect_algorithm",
    "evaluate",
    "evaluate_zip",
    "make_env",
    "resolve_run_config",
    "train",
]
