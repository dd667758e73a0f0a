"""Hyperparameter tuning with Optuna, starting from a preset or a config entry.

In Python, :func:`tune` with :class:`TuneSettings` is ``sb3-trust tune``::

    from sb3_trust.tuning import TuneSettings, tune

    result = tune(TuneSettings(algo="ppo", env_ids=("CartPole-v1",), n_trials=20, n_timesteps=50_000))

- :mod:`~sb3_trust.tuning.spaces`: the search spaces (``task``, ``spec``, ``narrow``), one function or tuple per
  algorithm in :data:`TASK_SPACES` / :data:`SPEC_SPACES`, named by constructor argument.
- :mod:`~sb3_trust.tuning.objective`: a trial, trained and evaluated through :mod:`sb3_trust.training`.
- :mod:`~sb3_trust.tuning.study`: storage, resuming, heartbeats, worker processes, budgets, samplers, pruners.
- :mod:`~sb3_trust.tuning.report`: ``best.yml``, ``trials.csv``, plots, the summary tables.
- :mod:`~sb3_trust.tuning.cli`: the ``tune`` command's arguments (:func:`add_tune_arguments`, :func:`run_tune`).
"""

from sb3_trust.tuning.cli import add_tune_arguments, run_tune
from sb3_trust.tuning.spaces import SPEC_SPACES, TASK_SPACES, SearchSpace, SpaceContext, search_space
from sb3_trust.tuning.tuner import TuneResult, TuneSettings, tune

__all__ = [
    "SPEC_SPACES",
    "TASK_SPACES",
    "SearchSpace",
    "SpaceContext",
    "TuneResult",
    "TuneSettings",
    "add_tune_arguments",
    "run_tune",
    "search_space",
    "tune",
]
