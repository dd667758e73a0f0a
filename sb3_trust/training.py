"""Training and evaluation runs: what ``sb3-trust train`` and ``sb3-trust eval`` do, callable from Python.

Hyperparameters are resolved in layers, lowest first: the algorithm's constructor defaults, a preset, the config
file's entry for the environment (or its ``default``), then ``KEY=VALUE`` overrides. Everything a user can get
wrong is checked (the model itself is constructed) before anything is written, so a rejected run leaves no
output folder behind; bad input raises :class:`~sb3_trust.config.BadInput`.
"""

from __future__ import annotations

import contextlib
import csv
import difflib
import inspect
import io
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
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
from stable_baselines3.common.logger import (
    CSVOutputFormat,
    HumanOutputFormat,
    KVWriter,
    Logger,
    TensorBoardOutputFormat,
    configure,
)
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from sb3_trust.a2c import A2C
from sb3_trust.a3c import A3C
from sb3_trust.common.checkpoints import (
    DAMAGED_STATE,
    ResumableCheckpointCallback,
    TrainingInterrupted,
    atomic_write_bytes,
    latest_checkpoint,
    load_checkpoint,
    read_checkpoint_state,
    remove_temporaries,
    restore_logger_values,
)
from sb3_trust.common.model_zip import check_model_zip, read_model_zip
from sb3_trust.common.model_zip import detect_algorithm as _detect_algorithm
from sb3_trust.common.safe_load import env_spaces_for, evaluation_placeholders
from sb3_trust.common.validation import check_rollout_size
from sb3_trust.common.vec_env import LeanDummyVecEnv
from sb3_trust.config import (
    DEFAULT_ENTRY,
    BadInput,
    RunConfig,
    WrapperSpec,
    ZooEntry,
    check_model_config,
    first_line,
    hyperparameter_names,
    load_zoo_file,
    parse_entry,
    parse_env_kwargs,
    parse_env_wrappers,
    select_entry,
    to_zoo_entry,
    wrap_env,
    zoo_yaml,
)
from sb3_trust.ppo import PPO
from sb3_trust.presets import preset_kwargs
from sb3_trust.trpo import TRPO

ALGORITHMS: Mapping[str, type[BaseAlgorithm]] = {"trpo": TRPO, "ppo": PPO, "a2c": A2C, "a3c": A3C}
# "dummy": SB3's DummyVecEnv without its per-step deep copies (same results; see sb3_trust.common.vec_env)
VEC_ENVS: Mapping[str, type[DummyVecEnv] | type[SubprocVecEnv]] = {"dummy": LeanDummyVecEnv, "subproc": SubprocVecEnv}
DEFAULT_N_TIMESTEPS = 1_000_000
# the final evaluation's environment is seeded apart from the training environments (seed, seed + 1, ...)
EVAL_SEED_OFFSET = 10_000
# the end of the refusal of a config that came with a model (check_model_config), for eval and for --resume
EVAL_CONFIG_HINT = (
    "pass --env explicitly (the config beside the model is then not read), or --trust-pickles if you trust the "
    "model's folder"
)
RESUME_CONFIG_HINT = "pass --trust-pickles if you trust the run folder"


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


def open_env(
    env_id: str, wrappers: tuple[WrapperSpec, ...] = (), env_kwargs: Mapping[str, Any] | None = None
) -> gym.Env:
    """One environment, as the run will make it (``gym.make(env_id, **env_kwargs)`` then the wrappers), made in
    this process first, so that failures are reported here and not from a subprocess environment's worker.

    :raises BadInput: if ``env_id`` is not registered or cannot be made here (a missing dependency), takes none
        of ``env_kwargs`` or rejects their values, or a wrapper rejects it
    """
    check_env_id(env_id)
    try:
        env = gym.make(env_id, **(env_kwargs or {}))
    except (gym.error.Error, ImportError) as error:  # gymnasium's DependencyNotInstalled, a missing module
        raise BadInput(f"cannot make environment {env_id!r}: {first_line(error)}") from error
    except (TypeError, ValueError) as error:
        if not env_kwargs:
            raise
        raise BadInput(
            f"cannot make environment {env_id!r} with env_kwargs {dict(env_kwargs)!r}: {first_line(error)}"
        ) from error
    return wrap_env(env, wrappers)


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
    env_kwargs = resolved.env_kwargs
    count = n_envs or resolved.n_envs or 1
    if algo == "a3c":  # its workers make the environments: n_envs of them each
        hyperparameters["envs_per_worker"] = a3c_envs_per_worker(count, resolved.hyperparameters.get("envs_per_worker"))
        count = 1
    policy = default_policy(env_id, wrappers, env_kwargs)  # makes the env: a failure is reported before any output
    return RunConfig(
        algo=algo,
        env_id=env_id,
        policy=resolved.policy or policy,
        n_timesteps=n_timesteps or resolved.n_timesteps or DEFAULT_N_TIMESTEPS,
        n_envs=count,
        hyperparameters=hyperparameters,
        env_wrappers=wrappers,
        env_kwargs=env_kwargs,
        seed=seed,
        vec_env=vec_env,
    )


def a3c_envs_per_worker(n_envs: int, envs_per_worker: int | None) -> int:
    """A3C's environments per worker: an entry's or ``--n-envs``'s ``n_envs`` is its ``envs_per_worker``, since it
    makes its environments in its workers.

    :param n_envs: the run's ``n_envs`` (1: not given)
    :param envs_per_worker: the ``envs_per_worker`` given explicitly, ``None`` if none was
    :raises BadInput: if both are given and differ
    """
    if n_envs != 1 and envs_per_worker is not None and envs_per_worker != n_envs:
        raise BadInput(
            f"a3c's n_envs is its envs_per_worker: give one of them, not n_envs={n_envs} and "
            f"envs_per_worker={envs_per_worker}"
        )
    return n_envs if n_envs != 1 else (envs_per_worker or 1)


def default_policy(
    env_id: str, wrappers: tuple[WrapperSpec, ...] = (), env_kwargs: Mapping[str, Any] | None = None
) -> str:
    """``MultiInputPolicy`` for ``Dict`` observations (goal environments), else ``MlpPolicy``."""
    env = open_env(env_id, wrappers, env_kwargs)
    try:
        return "MultiInputPolicy" if isinstance(env.observation_space, spaces.Dict) else "MlpPolicy"
    finally:
        env.close()


class EndedOutsideMonitor(gym.Wrapper):
    """Outermost, over the ``env_wrapper`` wrappers that SB3's ``make_vec_env`` puts outside ``Monitor``: an episode
    that one of them ends (a ``TimeLimit`` shorter than the env's own, an early reset) is recorded by the
    ``Monitor`` inside as if it had ended there (its return and length so far), so that ``info["episode"]``
    is there at every episode's end. Without it such an episode is never reported: training's episode
    statistics miss it and SB3's ``evaluate_policy``, which counts episodes by ``Monitor``'s reports, never
    ends."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        inner: Any = env
        while not isinstance(inner, Monitor) and isinstance(inner, gym.Wrapper):
            inner = inner.env
        self.monitor = inner if isinstance(inner, Monitor) else None

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        monitor = self.monitor
        # Monitor ended the episode itself iff it needs a reset (an env that reuses its info dict may still
        # carry an earlier episode's "episode" key, so that key says nothing)
        if (terminated or truncated) and monitor is not None and not monitor.needs_reset:
            monitor.needs_reset = True
            ep_rew, ep_len, elapsed = sum(monitor.rewards), len(monitor.rewards), time.time() - monitor.t_start
            episode = {"r": round(ep_rew, 6), "l": ep_len, "t": round(elapsed, 6), **monitor.current_reset_info}
            monitor.episode_returns.append(ep_rew)
            monitor.episode_lengths.append(ep_len)
            monitor.episode_times.append(elapsed)
            info = {**info, "episode": episode}
        return observation, reward, terminated, truncated, info


def _wrapped(env: gym.Env, wrappers: tuple[WrapperSpec, ...]) -> gym.Env:
    return EndedOutsideMonitor(wrap_env(env, wrappers))


def open_monitored_env(
    env_id: str, wrappers: tuple[WrapperSpec, ...] = (), env_kwargs: Mapping[str, Any] | None = None
) -> gym.Env:
    """One environment as :func:`make_env` builds each of its own: ``gym.make``, ``Monitor``, the wrappers, then
    :class:`EndedOutsideMonitor` (A3C's workers make theirs with it).

    :raises BadInput: as :func:`open_env`
    """
    env: gym.Env = Monitor(open_env(env_id, env_kwargs=env_kwargs))
    return _wrapped(env, wrappers) if wrappers else env


def make_env(
    env_id: str,
    *,
    n_envs: int = 1,
    seed: int | None = None,
    wrappers: tuple[WrapperSpec, ...] = (),
    env_kwargs: Mapping[str, Any] | None = None,
    vec_env="dummy",
) -> VecEnv:
    """``n_envs`` Monitor-wrapped copies of ``env_id`` (made with ``env_kwargs``, seeded ``seed``, ``seed + 1``,
    ...; the ``wrappers`` outside ``Monitor``, as SB3's and RL Zoo's ``make_vec_env`` put them, and
    :class:`EndedOutsideMonitor` over them) in a VecEnv, with channel-last images transposed by SB3's
    ``VecTransposeImage`` (as the algorithms do to the env they train on), so that a model trained on images can
    be evaluated on it.

    ``subproc`` workers ignore SIGINT and SIGTERM: Ctrl-C reaches the terminal's whole process group, and the
    main process, which stops training cleanly on either, still needs its workers to reach a checkpoint.
    """
    with _signals_ignored() if vec_env == "subproc" else contextlib.nullcontext():
        env = make_vec_env(
            env_id,
            n_envs=n_envs,
            seed=seed,
            env_kwargs=dict(env_kwargs) if env_kwargs else None,
            wrapper_class=partial(_wrapped, wrappers=wrappers) if wrappers else None,
            vec_env_cls=VEC_ENVS[vec_env],
        )
    return BaseAlgorithm._wrap_env(env, monitor_wrapper=False)


@contextlib.contextmanager
def _signals_ignored() -> Iterator[None]:
    """Ignore SIGINT and SIGTERM meanwhile: processes started now inherit it (an ignored signal stays ignored
    across ``exec``, and Python then installs no handler of its own), this process gets its handlers back."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, signal.SIG_IGN) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler if handler is not None else signal.SIG_DFL)


def build_model(run: RunConfig, *, device: str = "auto") -> BaseAlgorithm:
    """The run's model on its environments; the constructor's ``ValueError`` / ``TypeError`` become
    :class:`BadInput` (they are how the algorithms reject hyperparameters)."""
    n_steps = run.hyperparameters.get("n_steps")
    if isinstance(n_steps, int):
        try:  # a lower bound, before making n_envs environments (the constructor checks with the real spaces)
            check_rollout_size(n_steps, run.n_envs)
        except ValueError as error:
            raise BadInput(f"invalid hyperparameters for {run.algo}: {error}") from error
    env = training_env(run)
    hyperparameters = dict(run.hyperparameters)
    if run.algo == "a3c" and run.n_envs != 1:  # a RunConfig made by hand (resolve_run_config moves it already)
        per_worker = hyperparameters.get("envs_per_worker")
        hyperparameters["envs_per_worker"] = a3c_envs_per_worker(run.n_envs, None if per_worker == 1 else per_worker)
    try:
        return ALGORITHMS[run.algo](run.policy, env, seed=run.seed, device=device, **hyperparameters)
    except (ValueError, TypeError) as error:
        if isinstance(env, VecEnv):
            env.close()
        raise BadInput(f"invalid hyperparameters for {run.algo}: {error}") from error


def training_env(run: RunConfig) -> Any:
    """The run's training environments: a VecEnv of ``n_envs``, or for A3C, which makes its environments in each
    worker process (``envs_per_worker`` of them), the callable that makes one."""
    if run.algo == "a3c":
        return partial(open_monitored_env, run.env_id, run.env_wrappers, run.env_kwargs)
    return make_env(
        run.env_id,
        n_envs=run.n_envs,
        seed=run.seed,
        wrappers=run.env_wrappers,
        env_kwargs=run.env_kwargs,
        vec_env=run.vec_env,
    )


def evaluation_env(run: RunConfig, seed: int) -> VecEnv:
    """One environment of ``run``'s env, wrappers and ``env_kwargs``, seeded ``seed + EVAL_SEED_OFFSET``: the
    evaluation env of a run seeded ``seed``, whose training envs never share its seeds."""
    return make_env(run.env_id, seed=seed + EVAL_SEED_OFFSET, wrappers=run.env_wrappers, env_kwargs=run.env_kwargs)


def default_output(run: RunConfig) -> Path:
    """``runs/<algo>_<env>_<seed>`` (``<timestamp>`` in place of the seed when none was given)."""
    tag = str(run.seed) if run.seed is not None else datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{run.algo}_{run.env_id}_{tag}"


# --- training ---------------------------------------------------------------------------------------------

CHECKPOINT_FOLDER = "checkpoints"
DEFAULT_KEEP_CHECKPOINTS = 3
DEFAULT_N_EVAL_EPISODES = 5
EPISODE_COLUMNS = ("timestep", "reward", "length", "success")
# the column of SB3's progress.csv that every row has: the step count the row was written at
PROGRESS_STEP_COLUMN = "time/total_timesteps"


@dataclass(frozen=True)
class Episode:
    """One finished training episode."""

    timestep: int
    reward: float
    length: int
    success: float | None


class EpisodeRecorder(BaseCallback):
    """Records every finished episode (from the Monitor wrapper's ``info["episode"]``) for the learning curve,
    and appends it to ``path`` (CSV) as it ends, flushed at each rollout's end: after a crash the file holds
    every episode up to the last checkpoint (those after it are cut when the run resumes).

    :param path: the CSV file to append to (its header is written if it is new); ``None``: memory only
    :param episodes: episodes recorded before (a resumed run's)
    """

    def __init__(self, path: Path | None = None, episodes: Sequence[Episode] = ()) -> None:
        super().__init__()
        self.episodes: list[Episode] = list(episodes)
        self.path = path
        self._file: Any = None
        self._writer: Any = None

    def _on_training_start(self) -> None:
        if self.path is not None and self._file is None:
            new = not self.path.is_file() or self.path.stat().st_size == 0
            self._file = self.path.open("a", newline="")
            self._writer = csv.writer(self._file)
            if new:
                self._writer.writerow(EPISODE_COLUMNS)
                self._file.flush()

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            episode = info.get("episode")
            if episode is not None:
                success = info.get("is_success")
                recorded = Episode(
                    timestep=self.num_timesteps,
                    reward=float(episode["r"]),
                    length=int(episode["l"]),
                    success=None if success is None else float(success),
                )
                self.episodes.append(recorded)
                if self._writer is not None:
                    self._writer.writerow([recorded.timestep, recorded.reward, recorded.length, recorded.success])
        return True

    def _on_rollout_end(self) -> None:
        if self._file is not None:
            self._file.flush()

    def _on_training_end(self) -> None:
        self._on_rollout_end()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = self._writer = None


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
    """Training time of this call (of the resumed part, for a resumed run)."""
    steps_per_second: float
    evaluation: EvalResult
    resumed_from: Path | None = None
    """The checkpoint (or, when only the outputs were left to write, the model) a resumed run started from."""
    resumed_at: int | None = None
    """The step count the resumed run started from."""
    outputs_only: bool = False
    """``resume`` found the run's training finished (``model.zip`` written) and wrote only its missing outputs."""
    already_finished: bool = False
    """``resume`` found the run finished, outputs and all, and did nothing."""


class RunInterrupted(TrainingInterrupted):
    """``train`` or ``resume`` stopped on SIGINT or SIGTERM; ``folder`` can be resumed if ``resumable``."""

    def __init__(self, interruption: TrainingInterrupted, *, folder: Path, resumable: bool) -> None:
        super().__init__(interruption.signal_number, interruption.checkpoint, interruption.num_timesteps)
        self.folder = folder
        self.resumable = resumable


def train(
    run: RunConfig,
    *,
    output: str | Path | None = None,
    command: str = "",
    device: str = "auto",
    progress_bar: bool = True,
    log_stdout: bool = False,
    n_eval_episodes: int = DEFAULT_N_EVAL_EPISODES,
    checkpoint_every: int | None = None,
    keep_checkpoints: int = DEFAULT_KEEP_CHECKPOINTS,
) -> TrainResult:
    """Train ``run`` and write into ``output``: ``model.zip``, ``config.yml`` (``run`` in the zoo format, to
    reproduce it with ``--config``), ``command.txt``, SB3's ``progress.csv`` and TensorBoard event file,
    ``episodes.csv``, ``learning_curve.png`` and ``evaluation.json``.

    With ``checkpoint_every``, ``output/checkpoints/`` receives a checkpoint every that many steps and at the
    end (the newest ``keep_checkpoints`` are kept); on SIGINT or SIGTERM a checkpoint of the last update is
    written whatever ``checkpoint_every`` is, and :class:`RunInterrupted` is raised. :func:`resume` continues
    a run from its newest checkpoint.

    :raises BadInput: before anything is written, if the run cannot start
    :raises RunInterrupted: after SIGINT or SIGTERM, once the checkpoint is written
    """
    folder = Path(output) if output is not None else default_output(run)
    # without a seed one is drawn (and written into config.yml), so that every run can be reproduced
    seed = run.seed if run.seed is not None else int(np.random.SeedSequence().generate_state(1)[0] >> 1)
    run = replace(run, seed=seed)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise BadInput(f"output folder {folder} already exists and is not empty; choose another --output")
    _check_checkpoint_settings(checkpoint_every, keep_checkpoints)
    config_text = config_yaml(run, command=command, folder=folder)
    model = build_model(run, device=device)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        model.get_env().close()  # type: ignore[union-attr]
        raise BadInput(f"cannot create output folder {folder}: {error.strerror or error}") from error
    (folder / "config.yml").write_text(config_text)
    (folder / "command.txt").write_text(command + "\n")

    formats = ["csv", "tensorboard"]
    model.set_logger(configure(str(folder), [*formats, *(["stdout"] if log_stdout else [])]))
    settings = {
        "run": {
            "algo": run.algo,
            "env_id": run.env_id,
            "seed": seed,
            "vec_env": run.vec_env,
            "n_envs": run.n_envs,
            "n_timesteps": run.n_timesteps,
        },
        "checkpoint_every": checkpoint_every,
        "keep_checkpoints": keep_checkpoints,
        "n_eval_episodes": n_eval_episodes,
    }
    return _learn_and_finish(
        model,
        run,
        folder,
        steps=run.n_timesteps,
        recorder=EpisodeRecorder(folder / "episodes.csv"),
        settings=settings,
        progress_bar=progress_bar,
    )


def resume(
    output: str | Path,
    *,
    command: str = "",
    device: str = "auto",
    progress_bar: bool = True,
    log_stdout: bool = False,
    n_eval_episodes: int | None = None,
    checkpoint_every: int | None = None,
    keep_checkpoints: int | None = None,
    trust_pickles: bool = False,
) -> TrainResult:
    """Continue the run that :func:`train` wrote into ``output`` from its newest complete checkpoint, to the
    step count it would have reached without the interruption, and write its outputs.

    The checkpoint (or ``model.zip``) is read without unpickling anything (:mod:`sb3_trust.common.safe_load`);
    ``trust_pickles=True`` reads it as SB3 does, for a run of an earlier sb3-trust whose checkpoints pickle
    their state, when its files are trusted.

    The run's settings are read from ``output`` (``config.yml`` and the checkpoint); ``n_eval_episodes``,
    ``checkpoint_every`` and ``keep_checkpoints`` default to the run's own. ``progress.csv``, ``episodes.csv``
    and the TensorBoard log continue where the checkpoint was taken: rows and events written after it (by the
    process that was stopped) are dropped, so no step appears twice. A run whose training had finished gets
    its missing outputs; a run with all its outputs is left alone (``already_finished``).

    :raises BadInput: if ``output`` is not a run folder, or holds no complete checkpoint to resume from
    :raises RunInterrupted: after SIGINT or SIGTERM, once the checkpoint is written
    """
    folder = Path(output)
    if not folder.is_dir():
        raise BadInput(f"--resume {folder}: no such folder")
    if not (folder / "config.yml").is_file():
        raise BadInput(f"--resume {folder}: not the output folder of 'sb3-trust train' (no config.yml)")
    remove_temporaries(folder, lambda name: name in ("model.zip", "evaluation.json", "progress.csv", "episodes.csv"))
    model_path = folder / "model.zip"
    if model_path.is_file():
        return _finish_from_model(
            folder,
            model_path,
            command=command,
            device=device,
            n_eval_episodes=n_eval_episodes,
            trust_pickles=trust_pickles,
        )

    skipped: list[tuple[Path, str]] = []
    path = latest_checkpoint(folder / CHECKPOINT_FOLDER, skipped=skipped)
    for damaged, problem in skipped:
        print(f"sb3-trust: skipping checkpoint {damaged}: {problem}", file=sys.stderr)
    if path is None:
        raise BadInput(
            f"--resume {folder}: no complete checkpoint in {folder / CHECKPOINT_FOLDER} (the run stopped before "
            "its first one); start it again with another --output"
        )
    state = read_checkpoint_state(path)
    settings = dict(state.get("metadata") or {})
    recorded = settings.get("run")
    if not isinstance(recorded, dict):
        raise BadInput(f"--resume {folder}: {path} was not written by 'sb3-trust train' (no run settings)")
    if not (
        recorded.get("algo") in ALGORITHMS
        and (recorded.get("seed") is None or type(recorded.get("seed")) is int)
        and recorded.get("vec_env") in VEC_ENVS
        and (settings.get("n_eval_episodes") is None or type(settings.get("n_eval_episodes")) is int)
    ):
        raise BadInput(
            f"--resume {folder}: {path}: {DAMAGED_STATE}: its run settings are not those 'sb3-trust train' writes "
            f"(algo, seed, vec_env, n_eval_episodes: {str(recorded)[:80]})"
        )
    run = _recorded_run(
        folder, algo=recorded["algo"], seed=recorded["seed"], vec_env=recorded["vec_env"], trust_pickles=trust_pickles
    )
    checkpoint_every = checkpoint_every if checkpoint_every is not None else settings.get("checkpoint_every")
    keep_checkpoints = keep_checkpoints or settings.get("keep_checkpoints") or DEFAULT_KEEP_CHECKPOINTS
    n_eval_episodes = n_eval_episodes or settings.get("n_eval_episodes") or DEFAULT_N_EVAL_EPISODES
    _check_checkpoint_settings(checkpoint_every, keep_checkpoints)
    settings.update(
        checkpoint_every=checkpoint_every, keep_checkpoints=keep_checkpoints, n_eval_episodes=n_eval_episodes
    )

    env = training_env(run)
    try:
        checkpoint = load_checkpoint(
            path, env=env, device=device, algo_class=ALGORITHMS[run.algo], trust_pickles=trust_pickles
        )
    except ValueError as error:
        if isinstance(env, VecEnv):
            env.close()
        raise BadInput(f"--resume {folder}: {error}") from error
    model = checkpoint.model
    steps = checkpoint.num_timesteps
    print(f"sb3-trust: resuming from {path} (step {steps} of {checkpoint.total_timesteps})", file=sys.stderr)
    # an A3C update takes n_steps steps of each of the envs_per_worker environments of one worker
    n_steps, n_envs = getattr(model, "n_steps", 1), model.n_envs * getattr(model, "envs_per_worker", 1)
    logger = _continued_logger(folder, steps, log_stdout=log_stdout, iterations=steps // (n_steps * n_envs))
    model.set_logger(logger)
    restore_logger_values(logger, checkpoint.logger_values)
    _, rows = truncate_csv(folder / "episodes.csv", "timestep", steps)
    with (folder / "command.txt").open("a") as file:
        file.write(command + "\n")
    return _learn_and_finish(
        model,
        run,
        folder,
        steps=checkpoint.remaining_timesteps,
        recorder=EpisodeRecorder(folder / "episodes.csv", [_episode(row) for row in rows]),
        settings=settings,
        progress_bar=progress_bar,
        resumed_from=path,
        resumed_at=steps,
    )


def _check_checkpoint_settings(checkpoint_every: int | None, keep_checkpoints: int) -> None:
    if checkpoint_every is not None and (not isinstance(checkpoint_every, int) or checkpoint_every < 1):
        raise BadInput(f"checkpoint_every must be a positive integer, got {checkpoint_every!r}")
    if not isinstance(keep_checkpoints, int) or keep_checkpoints < 1:
        raise BadInput(f"keep_checkpoints must be a positive integer, got {keep_checkpoints!r}")


def _learn_and_finish(
    model: BaseAlgorithm,
    run: RunConfig,
    folder: Path,
    *,
    steps: int,
    recorder: EpisodeRecorder,
    settings: dict[str, Any],
    progress_bar: bool,
    resumed_from: Path | None = None,
    resumed_at: int | None = None,
) -> TrainResult:
    """Train ``steps`` more steps (checkpointing as ``settings`` say), then write the run's outputs."""
    checkpoints = ResumableCheckpointCallback(
        folder / CHECKPOINT_FOLDER,
        save_every=settings["checkpoint_every"],
        keep=settings["keep_checkpoints"],
        metadata=settings,
        raise_on_interrupt=False,
        verbose=1,
    )
    start_steps = model.num_timesteps
    start = time.perf_counter()
    with _interruptible(folder):
        try:
            if steps > 0:
                model.learn(
                    steps,
                    callback=[recorder, checkpoints],
                    progress_bar=progress_bar,
                    reset_num_timesteps=resumed_from is None,
                )
        finally:
            recorder.close()
            model.logger.close()
        seconds = time.perf_counter() - start
        model.get_env().close()  # type: ignore[union-attr]
        if checkpoints.interrupted is not None:
            raise TrainingInterrupted(checkpoints.interrupted, checkpoints.last_checkpoint, model.num_timesteps)
        save_model(model, folder / "model.zip")
        evaluation = _write_outputs(model, run, folder, recorder.episodes, n_eval_episodes=settings["n_eval_episodes"])
    trained = model.num_timesteps - start_steps
    return TrainResult(
        run=run,
        output=folder,
        files=sorted(path.name for path in folder.iterdir()),
        n_timesteps=model.num_timesteps,
        seconds=seconds,
        steps_per_second=trained / max(seconds, 1e-9),
        evaluation=evaluation,
        resumed_from=resumed_from,
        resumed_at=resumed_at,
    )


def _write_outputs(
    model: BaseAlgorithm, run: RunConfig, folder: Path, episodes: Sequence[Episode], *, n_eval_episodes: int
) -> EvalResult:
    """The learning curve, then the final evaluation; ``evaluation.json`` is written last, so its presence
    means the run's outputs are complete."""
    plot_learning_curve(episodes, folder / "learning_curve.png", title=f"{run.algo.upper()} on {run.env_id}")
    assert run.seed is not None  # train() draws one
    eval_env = evaluation_env(run, run.seed)
    try:
        evaluation = evaluate(model, eval_env, n_episodes=n_eval_episodes, deterministic=True)
    finally:
        eval_env.close()
    atomic_write_bytes(folder / "evaluation.json", (json.dumps(asdict(evaluation), indent=2) + "\n").encode())
    return evaluation


def save_model(model: BaseAlgorithm, path: Path) -> None:
    """``model.save(path)``, atomically (a crash leaves the old file or the new one, never a part)."""
    buffer = io.BytesIO()
    model.save(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def _finish_from_model(
    folder: Path,
    model_path: Path,
    *,
    command: str,
    device: str,
    n_eval_episodes: int | None,
    trust_pickles: bool = False,
) -> TrainResult:
    """Resume a run whose training finished (``model.zip`` is written): write what is missing of its outputs."""
    try:
        data = check_model_zip(model_path)
    except ValueError as error:
        raise BadInput(f"--resume {folder}: {error}") from error
    algo = detect_algorithm(data)
    if algo is None or algo not in ALGORITHMS:
        raise BadInput(f"--resume {folder}: cannot tell the algorithm of {model_path}")
    try:
        model = ALGORITHMS[algo].load(model_path, device=device, trust_pickles=trust_pickles)
    except ValueError as error:
        raise BadInput(f"--resume {folder}: {error}") from error
    run = _recorded_run(folder, algo=algo, seed=model.seed, trust_pickles=trust_pickles)
    evaluation_path = folder / "evaluation.json"
    if evaluation_path.is_file():
        evaluation = EvalResult(**json.loads(evaluation_path.read_text()))
        return TrainResult(
            run=run,
            output=folder,
            files=sorted(path.name for path in folder.iterdir()),
            n_timesteps=model.num_timesteps,
            seconds=0.0,
            steps_per_second=0.0,
            evaluation=evaluation,
            already_finished=True,
        )
    latest = latest_checkpoint(folder / CHECKPOINT_FOLDER)
    recorded = read_checkpoint_state(latest).get("metadata", {}) if latest is not None else {}
    n_eval_episodes = n_eval_episodes or recorded.get("n_eval_episodes") or DEFAULT_N_EVAL_EPISODES
    with (folder / "command.txt").open("a") as file:
        file.write(command + "\n")
    _, rows = truncate_csv(folder / "episodes.csv", "timestep", model.num_timesteps)
    with _interruptible(folder):
        evaluation = _write_outputs(
            model, run, folder, [_episode(row) for row in rows], n_eval_episodes=n_eval_episodes
        )
    return TrainResult(
        run=run,
        output=folder,
        files=sorted(path.name for path in folder.iterdir()),
        n_timesteps=model.num_timesteps,
        seconds=0.0,
        steps_per_second=0.0,
        evaluation=evaluation,
        resumed_from=model_path,
        resumed_at=model.num_timesteps,
        outputs_only=True,
    )


def _recorded_run(
    folder: Path, *, algo: str, seed: int | None, vec_env: str = "dummy", trust_pickles: bool = False
) -> RunConfig:
    """The run recorded in ``folder/config.yml`` (its one environment's entry), for ``algo``; unless
    ``trust_pickles``, refused if it would import a module of its own choosing (as :func:`recorded_env`)."""
    config = folder / "config.yml"
    zoo = load_zoo_file(config)
    env_ids = [key for key in zoo if key != DEFAULT_ENTRY]
    if len(env_ids) != 1:
        raise BadInput(f"--resume {folder}: {config} should hold one environment's entry, not {len(env_ids)}")
    if not trust_pickles:
        check_model_config(zoo[env_ids[0]], env_ids[0], source=str(config), hint=RESUME_CONFIG_HINT, folders=(folder,))
    return resolve_run_config(algo=algo, env_id=env_ids[0], config_path=config, seed=seed, vec_env=vec_env)


@contextlib.contextmanager
def _interruptible(folder: Path) -> Iterator[None]:
    """While a run writes ``folder``: SIGTERM raises as SIGINT does (the checkpoint callback handles both
    while ``learn`` runs), and an interruption is raised as :class:`RunInterrupted`, which says whether
    ``folder`` can be resumed."""
    handler_set = threading.current_thread() is threading.main_thread()
    previous: Any = None
    if handler_set:

        def terminate(number: int, _frame: Any) -> None:
            raise TrainingInterrupted(number, None)

        previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    except RunInterrupted:
        raise
    except KeyboardInterrupt as error:
        interruption = error if isinstance(error, TrainingInterrupted) else TrainingInterrupted(signal.SIGINT, None)
        resumable = (folder / "model.zip").is_file() or latest_checkpoint(folder / CHECKPOINT_FOLDER) is not None
        raise RunInterrupted(interruption, folder=folder, resumable=resumable) from None
    finally:
        if handler_set:
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


# --- continuing a run's logs ----------------------------------------------------------------------------


def truncate_csv(path: Path, column: str, last: int) -> tuple[list[str], list[dict[str, str]]]:
    """Cut a log CSV to the rows whose ``column`` is at most ``last`` (a resumed run's checkpoint step), in
    place and atomically; a row cut short by a crash is dropped too, and so are rows whose step goes back
    (a row written again by SB3's rewrite of the header, if a crash interrupted it).

    :return: the header and the rows kept; ``([], [])`` if the file is missing or has no header
    """
    if not path.is_file():
        return [], []
    lines = path.read_text().splitlines(keepends=True)
    if not lines or not lines[0].endswith("\n"):
        return [], []
    header = next(csv.reader([lines[0]]))
    if column not in header:
        return header, []
    index = header.index(column)
    kept_lines, rows = [lines[0]], []
    previous = -1
    for line in lines[1:]:
        if not line.endswith("\n"):
            continue  # cut short
        values = next(csv.reader([line]), [])
        if len(values) != len(header):
            continue
        try:
            step = int(float(values[index]))
        except ValueError:
            continue
        if step > last or step < previous:
            continue
        previous = step
        kept_lines.append(line)
        rows.append(dict(zip(header, values, strict=True)))
    if len(kept_lines) != len(lines):
        atomic_write_bytes(path, "".join(kept_lines).encode())
    return header, rows


def _episode(row: Mapping[str, str]) -> Episode:
    success = row.get("success", "")
    return Episode(
        timestep=int(float(row["timestep"])),
        reward=float(row["reward"]),
        length=int(float(row["length"])),
        success=float(success) if success not in ("", "None") else None,
    )


class _ContinuedCSVOutputFormat(CSVOutputFormat):
    """SB3's CSV log, appending to an existing file whose header is ``keys`` (SB3's own opens it with ``w+``,
    which would empty it)."""

    def __init__(self, filename: Path, keys: Sequence[str]) -> None:
        self.file = filename.open("r+" if filename.is_file() else "w+")
        self.file.seek(0, os.SEEK_END)
        self.keys = list(keys)
        self.separator = ","
        self.quotechar = '"'


class _ContinuedTensorBoardOutputFormat(TensorBoardOutputFormat):
    """SB3's TensorBoard log, with TensorBoard's own mechanism for restarts: ``purge_step`` hides the events
    of earlier event files at that step and after (those a stopped run wrote after its last checkpoint)."""

    def __init__(self, folder: Path, purge_step: int) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(folder), purge_step=purge_step)
        self._is_closed = False


class _ContinuedLogger(Logger):
    """SB3's logger, with ``time/iterations`` counted from the run's start rather than this ``learn`` call's."""

    def __init__(self, folder: str, output_formats: list[KVWriter], *, iterations: int) -> None:
        super().__init__(folder, output_formats)
        self.iterations = iterations

    def record(self, key: str, value: Any, exclude: str | tuple[str, ...] | None = None) -> None:
        if key == "time/iterations" and isinstance(value, int):
            value += self.iterations
        super().record(key, value, exclude)


def _continued_logger(folder: Path, steps: int, *, log_stdout: bool, iterations: int) -> Logger:
    """The logger of a run resumed at ``steps``: its CSV and TensorBoard logs, cut back to ``steps``."""
    header, _ = truncate_csv(folder / "progress.csv", PROGRESS_STEP_COLUMN, steps)
    formats: list[KVWriter] = [
        _ContinuedCSVOutputFormat(folder / "progress.csv", header),
        _ContinuedTensorBoardOutputFormat(folder, purge_step=steps + 1),
    ]
    if log_stdout:
        formats.append(HumanOutputFormat(sys.stdout))
    return _ContinuedLogger(str(folder), formats, iterations=iterations)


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

    :raises BadInput: if the file is missing, is not a zip, is truncated or damaged, or is not an SB3 model
    """
    try:
        data, _ = read_model_zip(path)
    except (FileNotFoundError, ValueError) as error:
        raise BadInput(str(error)) from error
    return data


def detect_algorithm(data: Mapping[str, Any]) -> str | None:
    """The algorithm of a zip's ``data``, from the arguments only it stores
    (:func:`sb3_trust.common.model_zip.detect_algorithm`)."""
    return _detect_algorithm(data)


def recorded_env(
    model_path: Path, *, trust_pickles: bool = False
) -> tuple[str, tuple[WrapperSpec, ...], dict[str, Any]] | None:
    """The environment (its id, wrappers and ``env_kwargs``) recorded in ``config.yml`` beside a model (or, for a
    checkpoint, in its run's folder), if it names exactly one.

    The file came with the model: unless ``trust_pickles``, an env id or wrapper that would import a module of
    the file's choosing is refused (:func:`~sb3_trust.config.check_model_config`), before anything is imported.

    :raises BadInput: for a config that cannot be read, or one that is refused
    """
    config = model_path.parent / "config.yml"
    if not config.is_file() and model_path.parent.name == CHECKPOINT_FOLDER:
        config = model_path.parent.parent / "config.yml"
    if not config.is_file():
        return None
    zoo = load_zoo_file(config)
    env_ids = [key for key in zoo if key != DEFAULT_ENTRY]
    if len(env_ids) != 1:
        return None
    if not trust_pickles:
        check_model_config(
            zoo[env_ids[0]], env_ids[0], source=str(config), hint=EVAL_CONFIG_HINT, folders=(config.parent,)
        )
    wrappers = zoo[env_ids[0]].get("env_wrapper")
    try:
        parsed = () if wrappers is None else parse_env_wrappers(wrappers)
        return env_ids[0], parsed, parse_env_kwargs(zoo[env_ids[0]].get("env_kwargs"))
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
    trust_pickles: bool = False,
) -> ZipEvaluation:
    """Evaluate a model zip of sb3-trust's, SB3's or sb3-contrib's TRPO, PPO or A2C.

    The algorithm is told from the zip (``algo`` must agree with it; it is needed only when the zip does not
    tell), the environment defaults to the one in ``config.yml`` beside the zip (or in the run folder of a
    checkpoint). The zip is read without unpickling anything (:mod:`sb3_trust.common.safe_load`; spaces that SB3
    writes only in part are taken from the environment, checked against the zip; a schedule it cannot read, a
    function, is replaced by a constant, as evaluation never calls it); ``trust_pickles=True`` loads it as SB3
    does, for a trusted zip that needs it (a custom policy class).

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
    env_kwargs: dict[str, Any] = {}
    if env_id is None:
        recorded = recorded_env(path, trust_pickles=trust_pickles)
        if recorded is None:
            raise BadInput(f"no environment recorded beside {path} (config.yml); pass --env")
        env_id, wrappers, env_kwargs = recorded
    open_env(env_id, wrappers, env_kwargs).close()
    env = make_env(env_id, seed=seed, wrappers=wrappers, env_kwargs=env_kwargs)
    try:
        # loaded without the env: SB3's load(env=...) would reseed it with the model's training seed
        try:
            # the env's spaces stand in for those the zip writes only in part (checked to print as it does), and
            # constants for the schedules the safe path cannot read (evaluation calls none)
            stand_ins = None
            if not trust_pickles:
                stand_ins = {**env_spaces_for(path, env, ALGORITHMS[algo]), **evaluation_placeholders(path)} or None
            model = ALGORITHMS[algo].load(path, device=device, custom_objects=stand_ins, trust_pickles=trust_pickles)
        except ValueError as error:  # the zip fails load's checks (an incompatible version...)
            raise BadInput(str(error)) from error
        # A zip that passes those checks but holds junk (in its data's values, say) fails in SB3's or torch's
        # loading steps with any exception (measured: KeyError, TypeError, RuntimeError, AttributeError,
        # AssertionError): all of them mean this file is not a model that can be loaded.
        except Exception as error:
            raise BadInput(f"cannot load {path} as a {algo.upper()} model: {first_line(error)}") from error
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
    "RunInterrupted",
    "TrainResult",
    "ZipEvaluation",
    "build_model",
    "check_env_id",
    "detect_algorithm",
    "evaluate",
    "evaluate_zip",
    "make_env",
    "open_env",
    "resolve_run_config",
    "resume",
    "train",
]
