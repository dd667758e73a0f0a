"""Hyperparameter tuning with Optuna, starting from the specification's presets.

- :mod:`~sb3_trust.tuning.spaces`: the search space of each algorithm (constructor argument names).
- :mod:`~sb3_trust.tuning.objective`: a trial, trained and evaluated through :mod:`sb3_trust.training`.
- :mod:`~sb3_trust.tuning.study`: storage, resuming, heartbeats, worker processes, budgets.
- :mod:`~sb3_trust.tuning.report`: ``best.yml``, ``trials.csv``, plots, the summary table.
- :mod:`~sb3_trust.tuning.cli`: the ``tune`` command's arguments (:func:`add_tune_arguments`, :func:`run_tune`).
"""

from sb3_trust.tuning.cli import add_tune_arguments, run_tune
from sb3_trust.tuning.spaces import FULL_SPACES, SearchSpace, search_space
from sb3_trust.tuning.tuner import TuneResult, TuneSettings, tune

__all__ = [
    "FULL_SPACES",
    "SearchSpace",
    "TuneResult",
    "TuneSettings",
    "add_tune_arguments",
    "run_tune",
    "search_space",
    "tune",
]
