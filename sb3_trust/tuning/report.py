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
from sb3_trust.tuning.spaces import SearchSpace

BEST_FILE = "best.yml"
TRIALS_FILE = "trials.csv"
PLOTS = ("optimization_history.png", "param_importances.png", "parallel_coordinate.png")
# parameter importances from fewer complete trials than this say nothing (PedANOVA compares the best tenth
# of the trials against all of them)
MIN_TRIALS_FOR_IMPORTANCES = 4


def best_config(
    study: optuna.Study, space: SearchSpace, base_runs: Sequence[RunConfig], *, command: str = "", output: Path
) -> str:
    """The best trial's hyperparameters on top of the base runs, as a zoo file (one entry per env id), read
    from the trial's user attributes: constructor argument names only.

    :raises ValueError: if no trial has completed
    """
    best = study.best_trial
    hyperparameters = {name: best.user_attrs[name] for name in space.names}
    entries = {
        run.env_id: to_zoo_entry(replace(run, hyperparameters={**run.hyperparameters, **hyperparameters}))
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


def write_plots(study: optuna.Study, folder: Path) -> tuple[list[str], list[str]]:
    """Optimization history, parameter importances and parallel coordinates as PNG files (matplotlib).

    :return: the files written, and a note for each plot left out
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as optuna_plots

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    written: list[str] = []
    skipped: list[str] = []
    plots: list[tuple[str, Any]] = [("optimization_history.png", optuna_plots.plot_optimization_history)]
    if len(complete) >= MIN_TRIALS_FOR_IMPORTANCES:
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()  # no scikit-learn needed, unlike fANOVA
        plots.append(("param_importances.png", lambda s: optuna_plots.plot_param_importances(s, evaluator=evaluator)))
    else:
        skipped.append(
            f"param_importances.png: {len(complete)} complete trials, importances need {MIN_TRIALS_FOR_IMPORTANCES}"
        )
    plots.append(("parallel_coordinate.png", optuna_plots.plot_parallel_coordinate))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)  # Optuna's matplotlib plots are "experimental"
        warnings.simplefilter("ignore", UserWarning)  # identical axis limits for a parameter that never varied
        for name, plot in plots:
            axes = plot(study)
            figure = axes.figure if hasattr(axes, "figure") else axes.flat[0].figure
            figure.set_size_inches(9, 5)
            figure.tight_layout()
            figure.savefig(folder / name, dpi=100)
            plt.close(figure)
            written.append(name)
    return written, skipped


def summary_table(study: optuna.Study, space: SearchSpace, *, top: int = 10) -> Table:
    """The best ``top`` trials (then the rest, counted), with their hyperparameters by argument name."""
    trials = study.get_trials(deepcopy=False)
    counts = {state: sum(trial.state == state for trial in trials) for state in TrialState}
    caption = ", ".join(f"{count} {state.name.lower()}" for state, count in counts.items() if count)
    table = Table(title=f"study {study.study_name}: {len(trials)} trials", caption=caption)
    table.add_column("trial", justify="right")
    table.add_column("state")
    table.add_column("value", justify="right")
    table.add_column("final", justify="right")
    for name in space.names:
        table.add_column(name, justify="right")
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
            *(_number(trial.user_attrs.get(name)) for name in space.names),
            str(note)[:60],
        )
    return table


def _number(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def print_summary(console: Console, study: optuna.Study, space: SearchSpace) -> None:
    console.print(summary_table(study, space))


__all__ = ["BEST_FILE", "PLOTS", "TRIALS_FILE", "best_config", "summary_table", "write_plots", "write_trials_csv"]
