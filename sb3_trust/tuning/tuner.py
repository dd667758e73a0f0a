"""``sb3-trust tune`` as a function: check everything, open or resume the study, run the workers, report.

Everything a user can get wrong (algorithm, env ids, preset, config, numbers, storage) is checked before the
output folder is made, so bad input leaves nothing behind and raises :class:`~sb3_trust.config.BadInput`.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import optuna
import yaml
from optuna.trial import FrozenTrial, TrialState
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from sb3_trust.config import BadInput, RunConfig, to_zoo_entry
from sb3_trust.presets import PRESETS
from sb3_trust.training import build_model, open_env, resolve_run_config
from sb3_trust.tuning.objective import BASE_KEY, OBJECTIVES, Objective, random_return
from sb3_trust.tuning.report import BEST_FILE, TRIALS_FILE, best_config, print_summary, write_plots, write_trials_csv
from sb3_trust.tuning.spaces import SEARCH_MODES, SearchMode, SearchSpace, search_space
from sb3_trust.tuning.study import (
    DEFAULT_PRUNER,
    DEFAULT_SAMPLER,
    FINISHED,
    JOURNAL_FILE,
    PRUNERS,
    SAMPLERS,
    LocalTickets,
    StudySpec,
    WorkersOutcome,
    create_or_load,
    open_storage,
    run_worker,
    run_workers,
)


@dataclass(frozen=True, kw_only=True)
class TuneSettings:
    """Everything ``sb3-trust tune`` takes, by the command line's option names (``--n-trials`` is ``n_trials``).

    Example (in a script; the worker processes are spawned, so keep the call under ``if __name__ == "__main__":``)::

        from sb3_trust.tuning import TuneSettings, tune

        result = tune(TuneSettings(algo="ppo", env_ids=("Pendulum-v1",), n_trials=20, n_timesteps=50_000,
                                   config_path="zoo_configs/ppo.yml", n_jobs=2, output="runs/tune_pendulum"))
        print(result.study.best_value, result.output / "best.yml")

    :param algo: the algorithm: ``trpo``, ``ppo`` or ``a2c``
    :param env_ids: gymnasium environment ids; with several, each trial trains on all of them and scores the mean
        normalized return (see ``reference_returns``)
    :param n_trials: trials this call runs (shared by its workers); calling again on the same study adds as many
    :param n_timesteps: environment steps of training per seed (and env) of a trial
    :param preset: the preset the search starts from (``default``, ``manipulation``, ``locomotion``,
        ``stochastic``): with ``config_path`` and ``overrides`` on top, the *base*, which is trial 0 of a new study
        (trained exactly as given, never pruned) and the centre of a ``narrow`` search. ``None`` (the default):
        the ``default`` preset without ``config_path``; with it, no preset, so that the base is the config entry on
        the algorithm's defaults, exactly what ``sb3-trust train --config`` trains
    :param config_path: an RL-Zoo-format YAML file on top of the preset, if any (its entry for the env, or
        ``default``)
    :param overrides: ``KEY=VALUE`` items on top of preset and config (fixed values, or the base value of a searched
        hyperparameter), as ``sb3-trust tune -p``
    :param n_envs: environments stepped together in every trial (default: the config's, else 1)
    :param search: ``task`` (every hyperparameter that decides learning, :data:`~sb3_trust.tuning.spaces.TASK_SPACES`),
        ``spec`` (the specification's ranges) or ``narrow`` (the specification's, half as wide, centred on the base)
    :param fixed: dimensions of the search not to search (the base's value is kept)
    :param storage: an Optuna RDB URL (``postgresql://...``, ``sqlite:///...``) or a journal file path; default:
        ``study.journal`` in the output folder
    :param study_name: default ``<algo>-<env ids>-<preset, or "config">-<search>``, so that the same call resumes
        the same study
    :param output: the output folder; default ``runs/tune_<study name>``
    :param n_jobs: worker processes on this machine (processes, not threads: training holds the GIL)
    :param n_seeds: seeds each trial trains; the objective averages over them
    :param n_evaluations: deterministic evaluations during a trial's training, each reported to the pruner
    :param n_eval_episodes: episodes per evaluation (per seed)
    :param objective: a trial's value: ``best`` (the best of the per-evaluation means over seeds) or ``last`` (the
        last one, RL Zoo's); a study keeps the one it was made with
    :param pruner: ``median``, ``halving`` (successive halving), ``hyperband`` or ``none``
    :param sampler: ``tpe`` (independent TPE), ``multivariate-tpe`` (one joint model) or ``random``
    :param n_startup_trials: random trials before TPE models the results, and trials finished before the median
        pruner prunes
    :param timeout: seconds after which no new trial starts (a running trial is finished)
    :param max_trials: finished (complete or pruned) trials in the whole study at which every worker, on any host,
        stops
    :param enqueue: trials to run next (after the base, in a new study), each ``KEY=VALUE,KEY=VALUE`` changes of
        searched hyperparameters from the base; a resumed study gets those it holds no trial of (any state)
    :param reference_returns: ``ENV_ID=RETURN`` items: the return that scores 1 when several envs are tuned
        (default: the env's ``reward_threshold``); a random policy scores 0
    :param seed: base of the trial seeds (trial ``k`` trains seeds ``seed + k * n_seeds + i``) and of the samplers'
        random numbers
    :param same_seeds: every trial trains seeds ``seed + i`` (``i < n_seeds``), the same ones, so that trials
        differ only by their hyperparameters (paired comparisons of enqueued points); a study keeps its choice
    :param heartbeat_interval: seconds between a running trial's heartbeats; a trial silent for three intervals is
        failed and retried with the same parameters and seeds
    :param device: the torch device of the trials (``cpu``, ``cuda``, ``auto``)
    :param progress_bar: show a progress bar over trials (on stderr)
    :param command: the command line, recorded in the study and in ``best.yml``
    """

    algo: str
    env_ids: tuple[str, ...]
    n_trials: int
    n_timesteps: int
    preset: str | None = None
    config_path: str | None = None
    overrides: tuple[str, ...] = ()
    n_envs: int | None = None
    search: SearchMode = "task"
    fixed: tuple[str, ...] = ()
    storage: str | None = None
    study_name: str | None = None
    output: str | None = None
    n_jobs: int = 1
    n_seeds: int = 1
    n_evaluations: int = 5
    n_eval_episodes: int = 5
    objective: str = "best"
    pruner: str = DEFAULT_PRUNER
    sampler: str = DEFAULT_SAMPLER
    n_startup_trials: int = 5
    timeout: float | None = None
    max_trials: int | None = None
    enqueue: tuple[str, ...] = ()
    reference_returns: tuple[str, ...] = ()
    seed: int = 0
    same_seeds: bool = False
    heartbeat_interval: int = 60
    device: str = "auto"
    progress_bar: bool = True
    command: str = ""


@dataclass(frozen=True, kw_only=True)
class TuneResult:
    """What :func:`tune` did.

    :param study: the Optuna study, read fresh from the storage (every worker's trials)
    :param output: the output folder
    :param files: the files written into it (``best.yml`` first, when a trial completed)
    :param notes: one line each about what a user should know (a worker killed in a trial, a plot left out)
    :param created: whether this call created the study (else it resumed it)
    :param worker_crashes: exit codes of worker processes that died outside a trial (a worker killed in a trial is
        replaced, and its trial retried)
    """

    study: optuna.Study
    output: Path
    files: list[str]
    notes: list[str] = field(default_factory=list)
    created: bool = False
    worker_crashes: list[int] = field(default_factory=list)

    @property
    def n_complete(self) -> int:
        """Complete trials in the study."""
        return len(self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))

    @property
    def best_yml(self) -> Path | None:
        """``best.yml`` (``sb3-trust train --config`` trains it), or ``None`` if no trial completed."""
        return self.output / BEST_FILE if BEST_FILE in self.files else None


@dataclass(frozen=True, kw_only=True)
class _Plan:
    """The checked settings: what the study and its workers need."""

    settings: TuneSettings
    base_runs: tuple[RunConfig, ...]
    space: SearchSpace
    enqueued: tuple[dict[str, Any], ...]
    study_name: str
    output: Path
    storage_url: str


def tune(settings: TuneSettings, *, console: Console | None = None) -> TuneResult:
    """Tune hyperparameters: run ``settings.n_trials`` trials of the study (creating it, or resuming it), then
    write ``best.yml`` (RL Zoo format, constructor argument names), ``trials.csv`` and the plots
    (``optimization_history.png``, ``param_importances.png``, ``parallel_coordinate.png``) into the output folder
    and print a summary table. This is ``sb3-trust tune`` in Python.

    Everything a user can get wrong is checked before the output folder is made. With ``settings.n_jobs > 1`` the
    trials run in spawned worker processes, so call it under ``if __name__ == "__main__":`` in a script.

    :param settings: what to tune and how (:class:`TuneSettings`)
    :param console: where the summary tables go (default: a ``rich`` console on stdout)
    :return: the study, the output folder, the files written and notes (:class:`TuneResult`)
    :raises BadInput: (a ``ValueError``) before anything is written, for bad input, with one line saying what is
        wrong and what is allowed
    """
    console = console or Console()
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # the progress bar and the table say what INFO would
    plan = _plan(settings)
    if "://" in plan.storage_url:
        open_storage(plan.storage_url, heartbeat_interval=settings.heartbeat_interval)  # reachable, before mkdir
    output_existed = plan.output.exists()
    plan.output.mkdir(parents=True, exist_ok=True)
    spec = StudySpec(
        storage_url=plan.storage_url,
        study_name=plan.study_name,
        objective=Objective(
            space=plan.space,
            base_runs=plan.base_runs,
            n_seeds=settings.n_seeds,
            n_evaluations=settings.n_evaluations,
            n_eval_episodes=settings.n_eval_episodes,
            objective=settings.objective,
            seed=settings.seed,
            same_seeds=settings.same_seeds,
            device=settings.device,
        ),
        sampler=settings.sampler,
        pruner=settings.pruner,
        n_startup_trials=settings.n_startup_trials,
        seed=settings.seed,
        heartbeat_interval=settings.heartbeat_interval,
        max_trials=settings.max_trials,
        deadline=None if settings.timeout is None else time.time() + settings.timeout,
    )
    objective_attrs = {
        "algo": settings.algo,
        "env_ids": list(settings.env_ids),
        "n_timesteps": settings.n_timesteps,
        "n_seeds": settings.n_seeds,
        "n_evaluations": settings.n_evaluations,
        "n_eval_episodes": settings.n_eval_episodes,
        "objective": settings.objective,
        "same_seeds": settings.same_seeds,
    }
    try:
        study, created = create_or_load(
            spec,
            user_attrs={
                **objective_attrs,
                "command": settings.command,
                "preset": base_preset(settings),
                "search": settings.search,
                "search_space": plan.space.describe(),
                "base": {run.env_id: to_zoo_entry(run) for run in plan.base_runs},
            },
            # a study searched over other ranges or choices (another mode, n_envs or action space) cannot go on:
            # Optuna refuses a categorical dimension whose choices changed, in every trial
            check={**objective_attrs, "search_space": plan.space.describe()},
        )
    except BadInput:
        if not output_existed:  # a study of another objective: leave no folder behind (rmdir: only if empty)
            with contextlib.suppress(OSError):
                plan.output.rmdir()
        raise
    spec = replace(spec, n_previous_trials=len(study.get_trials(deepcopy=False)))
    if len(settings.env_ids) > 1:
        spec = replace(spec, objective=replace(spec.objective, normalization=_normalization(study, plan)))
    base_values = plan.space.base_values()
    if created:
        preset = base_preset(settings)
        sources = [f"config {settings.config_path}"] if settings.config_path else []
        source = " on ".join(sources + ([f"preset {preset}"] if preset else []))
        study.enqueue_trial(plan.space.parameters(base_values), user_attrs={"source": source, BASE_KEY: True})
    for changes in plan.enqueued:  # also into a resumed study; a point it already holds is not queued again
        parameters = plan.space.parameters({**base_values, **changes})
        study.enqueue_trial(parameters, user_attrs={"source": "--enqueue"}, skip_if_exists=True)

    outcome = WorkersOutcome(exit_codes=[], crashes=[], notes=[])
    with _progress(console, settings) as progress:
        task = progress.add_task("trials", total=settings.n_trials, best="")
        before = _n_finished(study)

        def refresh(*_: Any) -> None:
            done = _n_finished(study) - before
            progress.update(task, completed=min(done, settings.n_trials), best=_best_text(study))

        if settings.n_jobs == 1:
            run_worker(spec, LocalTickets(settings.n_trials), on_trial_end=refresh)
        else:
            outcome = run_workers(spec, n_trials=settings.n_trials, n_jobs=settings.n_jobs, on_progress=refresh)
        refresh()

    study = spec.load()  # fresh from the storage: the workers' trials
    return _report(study, plan, console=console, created=created, workers=outcome)


def _report(
    study: optuna.Study, plan: _Plan, *, console: Console, created: bool, workers: WorkersOutcome
) -> TuneResult:
    output = plan.output
    write_trials_csv(study, output / TRIALS_FILE)
    files = [TRIALS_FILE]
    plots, notes = write_plots(study, output, plan.space)
    notes = [*workers.notes, *notes]
    files += plots
    if study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        text = best_config(study, plan.space, plan.base_runs, command=plan.settings.command, output=output)
        (output / BEST_FILE).write_text(text)
        files.insert(0, BEST_FILE)
    else:
        notes.append(f"{BEST_FILE}: no trial completed (see fail_reason in {TRIALS_FILE})")
    print_summary(console, study, plan.space)
    return TuneResult(
        study=study, output=output, files=files, notes=notes, created=created, worker_crashes=workers.crashes
    )


def _n_finished(study: optuna.Study) -> int:
    return len(study.get_trials(deepcopy=False, states=(*FINISHED, TrialState.FAIL)))


def _best_text(study: optuna.Study) -> str:
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        return ""
    best: FrozenTrial = max(complete, key=lambda trial: trial.value if trial.value is not None else float("-inf"))
    return f"best {best.value:.4g} (trial {best.number})"


@contextlib.contextmanager
def _progress(console: Console, settings: TuneSettings) -> Iterator[Progress]:
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[best]}"),
        console=Console(stderr=True),
        disable=not settings.progress_bar,
    )
    with progress:
        yield progress


# --- checking the settings --------------------------------------------------------------------------------


def base_preset(settings: TuneSettings) -> str | None:
    """The preset under the base: the one named; without one, ``default`` unless a config file is given (then
    none: the base is the config entry on the algorithm's defaults, as ``sb3-trust train --config`` trains it)."""
    if settings.preset is not None:
        return settings.preset
    return None if settings.config_path else "default"


def _plan(settings: TuneSettings) -> _Plan:
    if settings.preset is not None and settings.preset not in PRESETS:
        raise BadInput(f"unknown preset {settings.preset!r}: choose one of {', '.join(PRESETS)}")
    if settings.search not in SEARCH_MODES:
        raise BadInput(f"unknown search mode {settings.search!r}: choose one of {', '.join(SEARCH_MODES)}")
    if settings.pruner not in PRUNERS:
        raise BadInput(f"unknown pruner {settings.pruner!r}: choose one of {', '.join(PRUNERS)}")
    if settings.sampler not in SAMPLERS:
        raise BadInput(f"unknown sampler {settings.sampler!r}: choose one of {', '.join(SAMPLERS)}")
    if not settings.env_ids or len(set(settings.env_ids)) != len(settings.env_ids):
        raise BadInput("--env needs one or more distinct environment ids")
    for name in ("n_trials", "n_timesteps", "n_jobs", "n_seeds", "n_evaluations", "n_eval_episodes"):
        _check_positive(name, getattr(settings, name))
    _check_positive("heartbeat_interval", settings.heartbeat_interval)
    if settings.max_trials is not None:
        _check_positive("max_trials", settings.max_trials)
    if settings.timeout is not None and not settings.timeout > 0:
        raise BadInput(f"--timeout must be a positive number of seconds, got {settings.timeout!r}")
    if settings.objective not in OBJECTIVES:
        raise BadInput(f"unknown objective {settings.objective!r}: choose one of {', '.join(OBJECTIVES)}")
    if settings.n_startup_trials < 0:
        raise BadInput(f"--n-startup-trials must be 0 or more, got {settings.n_startup_trials}")
    if settings.n_evaluations > settings.n_timesteps:
        raise BadInput(f"--n-evaluations ({settings.n_evaluations}) exceeds --n-timesteps ({settings.n_timesteps})")

    base_runs = tuple(
        resolve_run_config(
            algo=settings.algo,
            env_id=env_id,
            preset=base_preset(settings),
            config_path=settings.config_path,
            overrides=settings.overrides,
            n_timesteps=settings.n_timesteps,
            n_envs=settings.n_envs,
        )
        for env_id in settings.env_ids
    )
    first = base_runs[0]
    try:
        space = search_space(
            settings.algo,
            first.hyperparameters,
            mode=settings.search,
            n_envs=first.n_envs,
            box_actions=all(_box_actions(run) for run in base_runs),
            n_timesteps=settings.n_timesteps,
            policy=first.policy,
            fixed=settings.fixed,
        )
    except ValueError as error:
        raise BadInput(str(error)) from error
    for run in base_runs:  # the base must build (bad hyperparameters are caught before any trial)
        build_model(replace(run, seed=settings.seed), device="cpu").get_env().close()  # type: ignore[union-attr]
    enqueued = tuple(_parse_enqueue(item, space) for item in settings.enqueue)
    if len(settings.env_ids) > 1:
        _reference_returns(settings)  # checked now, used when the study is opened

    study_name = settings.study_name or "-".join(
        [settings.algo, "+".join(settings.env_ids), base_preset(settings) or "config", settings.search]
    )
    if not study_name.strip():
        raise BadInput("--study-name must not be empty")
    output = Path(settings.output) if settings.output else Path("runs") / f"tune_{_safe(study_name)}"
    if output.exists() and not output.is_dir():
        raise BadInput(f"output {output} exists and is not a folder")
    storage_url = settings.storage or str(output / JOURNAL_FILE)
    if "://" not in storage_url and Path(storage_url).is_dir():
        raise BadInput(f"--storage {storage_url} is a folder; give a journal file path or a database URL")
    if "://" not in storage_url and settings.storage and not Path(storage_url).parent.is_dir():
        raise BadInput(f"--storage {storage_url}: folder {Path(storage_url).parent} does not exist")
    return _Plan(
        settings=settings,
        base_runs=base_runs,
        space=space,
        enqueued=enqueued,
        study_name=study_name,
        output=output,
        storage_url=storage_url,
    )


def _box_actions(run: RunConfig) -> bool:
    env = open_env(run.env_id, run.env_wrappers, run.env_kwargs)
    try:
        return isinstance(env.action_space, gym.spaces.Box)
    finally:
        env.close()


def _check_positive(name: str, value: Any) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise BadInput(f"--{name.replace('_', '-')} must be a positive integer, got {value!r}")


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name)


def _parse_enqueue(item: str, space: SearchSpace) -> dict[str, Any]:
    """``learning_rate=1e-4,n_epochs=5``: values of searched arguments, each inside its dimension."""
    changes: dict[str, Any] = {}
    dimensions = {dimension.name: dimension for dimension in space.dimensions}
    for part in item.split(","):
        key, sep, text = part.partition("=")
        key = key.strip()
        if not sep or key not in dimensions:
            raise BadInput(f"--enqueue {item!r}: expected NAME=VALUE,... with NAME one of {', '.join(dimensions)}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        if isinstance(value, str):
            with contextlib.suppress(ValueError):
                value = float(value)  # YAML 1.1 reads 3e-4 (no dot) as a string
        if not dimensions[key].contains(value):
            raise BadInput(f"--enqueue {item!r}: {key}={value!r} is outside {dimensions[key].describe()}")
        changes[key] = value
    return changes


def _reference_returns(settings: TuneSettings) -> dict[str, float]:
    given: dict[str, float] = {}
    for item in settings.reference_returns:
        env_id, sep, text = item.rpartition("=")
        try:
            given[env_id] = float(text)
        except ValueError:
            raise BadInput(f"--reference-return {item!r}: expected ENV_ID=RETURN") from None
        if not sep or env_id not in settings.env_ids:
            raise BadInput(f"--reference-return {item!r}: expected ENV_ID=RETURN for one of the --env ids")
    references = {}
    for env_id in settings.env_ids:
        threshold = given.get(env_id, gym.spec(env_id).reward_threshold)
        if threshold is None:
            raise BadInput(
                f"{env_id} registers no reward_threshold to normalize its returns by; "
                f"pass --reference-return {env_id}=RETURN"
            )
        references[env_id] = float(threshold)
    return references


def _normalization(study: optuna.Study, plan: _Plan) -> dict[str, tuple[float, float]]:
    """Per env id, (random return, reference return): measured once and kept in the study, so that every
    worker and every resumed run scores alike."""
    recorded = study.user_attrs.get("normalization")
    if recorded is not None:
        return {env_id: (float(low), float(high)) for env_id, (low, high) in recorded.items()}
    references = _reference_returns(plan.settings)
    normalization = {
        run.env_id: (random_return(run, n_episodes=10, seed=plan.settings.seed), references[run.env_id])
        for run in plan.base_runs
    }
    for env_id, (low, high) in normalization.items():
        if not high > low:
            raise BadInput(f"{env_id}: the reference return {high} is not above a random policy's {low:.4g}")
    study.set_user_attr("normalization", {env_id: list(pair) for env_id, pair in normalization.items()})
    return normalization


__all__ = ["TuneResult", "TuneSettings", "tune"]
