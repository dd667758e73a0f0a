"""Search spaces: the specification's "typical range" column, one registry entry per algorithm.

Every dimension is named by the constructor argument it sets. Each is sampled on the scale that suits it: log
for the learning rate, ``target_kl`` and ``cg_damping``, ``1 - gamma`` on a log scale for ``gamma`` (0.95 to
0.999 is a horizon of 20 to 1000 steps; a uniform draw of ``gamma`` would spend almost every trial below 0.99).
Optuna's samplers know only their own scales, so ``gamma`` is the one dimension whose Optuna parameter is not the
argument itself: it is searched as ``one_minus_gamma``, and every trial stores the argument values it ran under
their real names in its user attributes (:meth:`SearchSpace.suggest`). Exported configs are built from those, so
``one_minus_gamma`` never reaches a config file.

A space is made around a *base* (the preset, possibly with a config file and overrides on top): every range is
widened to contain the base's value, so the base is always a valid trial (it is enqueued as trial 0), and
``mode="narrow"`` keeps a window of half the range's width (on the sampling scale) centred on the base.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import optuna

SearchMode = Literal["full", "narrow"]
SEARCH_MODES: tuple[SearchMode, ...] = ("full", "narrow")
# narrow search: the base's value +- this fraction of the full range's width, on the sampling scale
NARROW_FRACTION = 0.25
ONE_MINUS_PREFIX = "one_minus_"


@dataclass(frozen=True, kw_only=True)
class Dimension:
    """One searched constructor argument and its range."""

    name: str
    """The constructor argument."""
    kind: Literal["float", "int", "categorical"]
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    """Sample on a log scale (of ``1 - value`` when :attr:`one_minus`)."""
    one_minus: bool = False
    """Sample ``1 - value`` (on a log scale: ``gamma``); ``low``/``high`` are still bounds of the value."""
    choices: tuple[Any, ...] = ()

    @property
    def parameter(self) -> str:
        """The Optuna parameter's name: the argument's, except ``one_minus_<name>`` for :attr:`one_minus`."""
        return ONE_MINUS_PREFIX + self.name if self.one_minus else self.name

    def to_parameter(self, value: Any) -> Any:
        """The Optuna parameter value that gives the argument ``value``."""
        return 1.0 - value if self.one_minus else value

    def from_parameter(self, parameter: Any) -> Any:
        """The argument value of the Optuna parameter value ``parameter``."""
        return 1.0 - parameter if self.one_minus else parameter

    def suggest(self, trial: optuna.Trial) -> Any:
        """Sample (or, for an enqueued trial, read) the argument's value."""
        if self.kind == "categorical":
            return trial.suggest_categorical(self.parameter, list(self.choices))
        if self.kind == "int":
            return trial.suggest_int(self.parameter, int(self.low), int(self.high))
        low, high = sorted((self.to_parameter(self.low), self.to_parameter(self.high)))
        return self.from_parameter(trial.suggest_float(self.parameter, low, high, log=self.log))

    def contains(self, value: Any) -> bool:
        if self.kind == "categorical":
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):  # '--enqueue gamma=x' is not in range
            return False
        return self.low <= value <= self.high

    def around(self, value: Any, *, mode: SearchMode) -> Dimension:
        """This dimension widened to contain ``value`` and, for ``narrow``, cut to a window centred on it.

        :raises ValueError: if ``value`` cannot be placed on the dimension's scale (``gamma=1`` on ``1 - gamma``)
        """
        if self.kind == "categorical":
            choices = sorted({*self.choices, value})
            if mode == "narrow":
                index = choices.index(value)
                choices = choices[max(index - 1, 0) : index + 2]
            return replace(self, choices=tuple(choices))
        if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
            raise ValueError(f"{self.name}: the base value {value!r} is not a number, so it cannot be searched")
        low, high = min(self.low, value), max(self.high, value)
        if self.log and self.to_parameter(value) <= 0:
            scale = f"1 - {self.name}" if self.one_minus else self.name
            raise ValueError(f"{self.name}={value!r} cannot be searched: {scale} is sampled on a log scale")
        if mode == "narrow":
            forward, backward = self._scale()
            center = forward(value)
            half = NARROW_FRACTION * abs(forward(high) - forward(low))
            ends = sorted(backward(center + sign * half) for sign in (-1, 1))
            low, high = max(low, ends[0]), min(high, ends[1])
        if self.kind == "int":
            low, high = math.ceil(low - 1e-9), math.floor(high + 1e-9)
        return replace(self, low=low, high=high)

    def _scale(self) -> tuple[Any, Any]:
        """The sampling scale as functions of the argument's value (to the scale, and back)."""
        if not self.log:
            return (lambda x: x), (lambda y: y)
        if self.one_minus:
            return (lambda x: math.log(1.0 - x)), (lambda y: 1.0 - math.exp(y))
        return math.log, math.exp

    def describe(self) -> str:
        """``learning_rate: 1e-05..0.001 (log)``, ``gamma: 0.95..0.999 (log of 1 - gamma)``, ``batch_size: 32|64``."""
        if self.kind == "categorical":
            return f"{self.name}: {'|'.join(str(choice) for choice in self.choices)}"
        scale = f" (log of 1 - {self.name})" if self.one_minus else " (log)" if self.log else ""
        return f"{self.name}: {self.low:.4g}..{self.high:.4g}{scale}"


@dataclass(frozen=True)
class SearchSpace:
    """The dimensions searched for one algorithm, around one base."""

    algo: str
    dimensions: tuple[Dimension, ...]

    @property
    def names(self) -> list[str]:
        """The searched constructor arguments."""
        return [dimension.name for dimension in self.dimensions]

    def suggest(self, trial: optuna.Trial) -> dict[str, Any]:
        """The trial's hyperparameters, by constructor argument name; also stored as its user attributes."""
        values = {dimension.name: dimension.suggest(trial) for dimension in self.dimensions}
        for name, value in values.items():
            trial.set_user_attr(name, value)
        return values

    def parameters(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Optuna parameters (for ``study.enqueue_trial``) of the argument values ``values``."""
        return {dimension.parameter: dimension.to_parameter(values[dimension.name]) for dimension in self.dimensions}

    def describe(self) -> list[str]:
        return [dimension.describe() for dimension in self.dimensions]


def _float(name: str, low: float, high: float, *, log: bool = False, one_minus: bool = False) -> Dimension:
    return Dimension(name=name, kind="float", low=low, high=high, log=log, one_minus=one_minus)


def _int(name: str, low: int, high: int) -> Dimension:
    return Dimension(name=name, kind="int", low=low, high=high)


def _choice(name: str, choices: Sequence[Any]) -> Dimension:
    return Dimension(name=name, kind="categorical", choices=tuple(choices))


# the specification's "typical range" column, shared by the algorithms that have the argument
LEARNING_RATE = _float("learning_rate", 1e-5, 1e-3, log=True)
GAMMA = _float("gamma", 0.95, 0.999, log=True, one_minus=True)
GAE_LAMBDA = _float("gae_lambda", 0.9, 0.98)
# powers of two, so that a minibatch divides the (usually power-of-two) rollout
BATCH_SIZE = _choice("batch_size", (32, 64, 128))

FULL_SPACES: Mapping[str, tuple[Dimension, ...]] = {
    "ppo": (
        LEARNING_RATE,
        _float("clip_range", 0.1, 0.3),
        GAMMA,
        GAE_LAMBDA,
        _int("n_epochs", 3, 15),
        BATCH_SIZE,
    ),
    "trpo": (
        LEARNING_RATE,  # the critic's (the actor takes natural-gradient steps)
        GAMMA,
        GAE_LAMBDA,
        _int("n_critic_updates", 3, 15),  # the preset's n_epochs becomes TRPO's critic epochs
        BATCH_SIZE,  # the critic's minibatch
        _float("target_kl", 1e-3, 0.1, log=True),
        _float("cg_damping", 1e-3, 0.5, log=True),
    ),
    "a2c": (
        LEARNING_RATE,
        GAMMA,
        GAE_LAMBDA,
        _choice("n_steps", (5, 8, 16, 32, 64, 128)),
        # linear, not log: 0 (A2C's default and the specification's) must stay reachable
        _float("ent_coef", 0.0, 0.1),
    ),
}


def search_space(algo: str, base: Mapping[str, Any], *, mode: SearchMode = "full", n_envs: int = 1) -> SearchSpace:
    """The search space of ``algo`` around the base hyperparameters ``base`` (resolved constructor arguments).

    :param n_envs: environments stepped together; minibatch sizes larger than a rollout (``n_steps * n_envs``)
        are left out, since the algorithms reject them
    :raises ValueError: for an unknown algorithm or mode, or a base value that cannot be searched
    """
    if algo not in FULL_SPACES:
        raise ValueError(f"unknown algorithm {algo!r}: choose one of {', '.join(FULL_SPACES)}")
    if mode not in SEARCH_MODES:
        raise ValueError(f"unknown search mode {mode!r}: choose one of {', '.join(SEARCH_MODES)}")
    dimensions = []
    for dimension in FULL_SPACES[algo]:
        if dimension.name not in base:
            raise ValueError(f"{algo} has no argument {dimension.name!r} to search")
        if dimension.name == "batch_size":
            rollout = int(base["n_steps"]) * n_envs
            dimension = replace(dimension, choices=tuple(c for c in dimension.choices if c <= rollout))
        dimensions.append(dimension.around(base[dimension.name], mode=mode))
    return SearchSpace(algo, tuple(dimensions))


__all__ = ["FULL_SPACES", "SEARCH_MODES", "Dimension", "SearchMode", "SearchSpace", "search_space"]
