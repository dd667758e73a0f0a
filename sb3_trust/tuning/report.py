"""What a study leaves behind: ``best.yml``, ``trials.csv``, plots, and a summary table in the terminal."""

from __future__ import annotations

import csv
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.trial import FrozenTrial, TrialState
from rich.console import Console
from rich.table import Table

from sb3_trust.config import RunConfig, to_zoo_entry, zoo_yaml
from sb3_trust.tuning.objective import BASE_KEY, with_overrides
from sb3_trust.tuning.spaces import SearchSpace

BEST_FILE = "best.yml"
TRIALS_FILE = "trials.csv"
PLOTS = ("optimization_history.png", "param_importances.png", "parallel_coordinate.png")
# parameter importances from fewer complete trials than this say nothing (PedANOVA compares the best tenth
# of the trials against all of them)
MIN_TRIALS_FOR_IMPORTANCES = 4


def trial_hyperparameters(trial: FrozenTrial, space: SearchSpace) -> dict[str, Any]:
    """The constructor arguments a trial changed from the base, rebuilt from its user attributes (the values it
    ran, by dimension name); none for the base trial, which trains the base itself."""
    if trial.user_attrs.get(BASE_KEY):
        return {}
    values = {name: trial.user_attrs[name] for name in space.names if name in trial.user_attrs}
    return space.arguments(values)


def best_config(
    study: optuna.Study, space: SearchSpace, base_runs: Sequence[RunConfig], *, command: str = "", output: Path
) -> str:
    """The best trial's hyperparameters on top of the base runs, as a zoo file (one entry per env id): constructor
    argument names only, the network and normalization in ``policy_kwargs``, schedules as ``lin_<value>``.

    :raises ValueError: if no trial has completed
    """
    best = study.best_trial
    hyperparameters = trial_hyperparameters(best, space)
    entries = {
        run.env_id: to_zoo_entry(replace(run, hyperparameters=with_overrides(run.hyperparameters, hyperparameters)))
        for run in base_runs
    }
    first = base_runs[0]
    header = [
        f"Best trial ({best.number}, value {best.value:.6g}) of study {study.study_name!r}, made by:",
        f"  {command}" if command else "",
        "Train it (RL Zoo format, constructor argument names):",
        f"  sb3-trust train --algo {first.algo} --env {first.env_id} --config {output / BEST_FILE}",
    ]
    return zoo_yaml(entries, header="\n".join(line for line in header if line))


def write_trials_csv(study: optuna.Study, path: Path) -> None:
    """Every trial, one row each, with the columns of ``study.trials_dataframe()`` (``number``, ``value``,
    ``datetime_start``, ``datetime_complete``, ``duration``, ``params_*``, ``user_attrs_*``, ``system_attrs_*``,
    ``state``), written without pandas (not a dependency of sb3-trust). Lists and mappings are JSON."""
    trials = study.get_trials(deepcopy=False)
    groups = {
        "params": sorted({key for trial in trials for key in trial.params}),
        "user_attrs": sorted({key for trial in trials for key in trial.user_attrs}),
        "system_attrs": sorted({key for trial in trials for key in trial.system_attrs}),
    }
    columns = ["number", "value", "datetime_start", "datetime_complete", "duration"]
    columns += [f"{group}_{key}" for group, keys in groups.items() for key in keys] + ["state"]
    with path.open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(columns)
        for trial in trials:
            duration = trial.duration.total_seconds() if trial.duration is not None else None
            row: list[Any] = [trial.number, trial.value, trial.datetime_start, trial.datetime_complete, duration]
            for group, keys in groups.items():
                values = getattr(trial, group)
                row += [_cell(values.get(key)) for key in keys]
            writer.writerow([*row, trial.state.name])


def _cell(value: Any) -> Any:
    if isinstance(value, list | tuple | dict):
        return json.dumps(value)
    return value


def display_study(study: optuna.Study, space: SearchSpace) -> optuna.Study:
    """An in-memory copy of the study's complete trials whose parameters are the values they ran, by dimension
    name (``gamma``, not ``one_minus_gamma``; the minibatch that was fitted to the rollout): what the plots show."""
    shown = optuna.create_study(direction="maximize", study_name=study.study_name)
    distributions = {dimension.name: dimension.distribution() for dimension in space.dimensions}
    for trial in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        params, used = {}, {}
        for name, distribution in distributions.items():
            value = trial.user_attrs.get(name)
            if _holds(distribution, value):
                params[name], used[name] = value, distribution
        shown.add_trial(
            optuna.trial.create_trial(
                value=trial.value,
                params=params,
                distributions=used,
                intermediate_values=trial.intermediate_values,
                user_attrs=trial.user_attrs,
            )
        )
    return shown


def _holds(distribution: optuna.distributions.BaseDistribution, value: Any) -> bool:
    """Whether ``value`` lies in ``distribution`` (a base trial's ``None`` or outside label does not)."""
    if value is None:
        return False
    try:
        return bool(distribution._contains(distribution.to_internal_repr(value)))
    except (ValueError, TypeError):
        return False


def write_plots(study: optuna.Study, folder: Path, space: SearchSpace | None = None) -> tuple[list[str], list[str]]:
    """Optimization history, parameter importances and parallel coordinates as PNG files (matplotlib), with the
    dimensions labelled by argument name when ``space`` is given (:func:`display_study`).

    :return: the files written, and a note for each plot left out
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as optuna_plots

    shown = display_study(study, space) if space is not None else study
    complete = shown.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    n_dimensions = len(space.dimensions) if space is not None else len(study.best_trial.params) if complete else 1
    written: list[str] = []
    skipped: list[str] = []
    plots: list[tuple[str, Any, tuple[float, float]]] = [
        ("optimization_history.png", optuna_plots.plot_optimization_history, (9, 5))
    ]
    if len(complete) >= MIN_TRIALS_FOR_IMPORTANCES:
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()  # no scikit-learn needed, unlike fANOVA
        plots.append(
            (
                "param_importances.png",
                lambda s: optuna_plots.plot_param_importances(s, evaluator=evaluator),
                (9, max(4.0, 0.35 * n_dimensions + 1.5)),
            )
        )
    else:
        skipped.append(
            f"param_importances.png: {len(complete)} complete trials, importances need {MIN_TRIALS_FOR_IMPORTANCES}"
        )
    # an axis per dimension: about 1.2 inches each, so that neither names nor tick values overlap
    plots.append(("parallel_coordinate.png", optuna_plots.plot_parallel_coordinate, (max(9, 1.2 * n_dimensions), 6)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)  # Optuna's matplotlib plots are "experimental"
        warnings.simplefilter("ignore", UserWarning)  # identical axis limits for a parameter that never varied
        for name, plot, size in plots:
            axes = plot(shown)
            figure = axes.figure if hasattr(axes, "figure") else axes.flat[0].figure
            figure.set_size_inches(*size)
            if name == "parallel_coordinate.png":
                for label in axes.get_xticklabels():
                    label.set_rotation(30)
                    label.set_horizontalalignment("right")
            figure.tight_layout()
            figure.savefig(folder / name, dpi=100)
            plt.close(figure)
            written.append(name)
    return written, skipped


def summary_table(study: optuna.Study, space: SearchSpace, *, top: int = 10) -> Table:
    """The best ``top`` trials (then the rest, counted): value, last evaluation, where the trial came from."""
    trials = study.get_trials(deepcopy=False)
    counts = {state: sum(trial.state == state for trial in trials) for state in TrialState}
    caption = ", ".join(f"{count} {state.name.lower()}" for state, count in counts.items() if count)
    table = Table(title=f"study {study.study_name}: {len(trials)} trials", caption=caption)
    table.add_column("trial", justify="right")
    table.add_column("state")
    table.add_column("value", justify="right")
    table.add_column("final", justify="right")
    table.add_column("note")

    def order(trial: FrozenTrial) -> tuple[int, float]:
        value = trial.value if trial.value is not None else -math.inf
        return (0 if trial.state == TrialState.COMPLETE else 1, -value)

    for trial in sorted(trials, key=order)[:top]:
        note = trial.user_attrs.get("fail_reason") or trial.user_attrs.get("source") or ""
        table.add_row(
            str(trial.number),
            trial.state.name.lower(),
            _number(trial.value),
            _number(trial.user_attrs.get("final_return")),
            str(note)[:80],
        )
    return table


def best_table(study: optuna.Study, space: SearchSpace) -> Table:
    """The best trial's value of every dimension beside the base's (trial 0's)."""
    best = study.best_trial
    base = space.base_values()
    table = Table(title=f"best trial {best.number}: {_number(best.value)}")
    table.add_column("hyperparameter")
    table.add_column("best", justify="right")
    table.add_column("base", justify="right")
    for dimension in space.dimensions:
        shown = f"policy_kwargs.{dimension.name}" if dimension.target == "policy" else dimension.name
        table.add_row(shown, _number(best.user_attrs.get(dimension.name)), _number(base.get(dimension.name)))
    return table


def _number(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def print_summary(console: Console, study: optuna.Study, space: SearchSpace) -> None:
    console.print(summary_table(study, space))
    if study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        console.print(best_table(study, space))


__all__ = [
    "BEST_FILE",
    "PLOTS",
    "TRIALS_FILE",
    "best_config",
    "best_table",
    "display_study",
    "summary_table",
    "trial_hyperparameters",
    "write_plots",
    "write_trials_csv",
]
