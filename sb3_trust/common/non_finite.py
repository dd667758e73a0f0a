"""NaN and inf: from the environment (observations, rewards) and in the updates (losses, gradients).

Environment data is checked at every step with one sum per array (a NaN or inf anywhere makes the sum
non-finite; about a microsecond), and only then searched element by element for the first offender. What
happens next is the algorithm's ``non_finite`` argument:

- ``"raise"`` (default): :class:`NonFiniteError` naming the environment, the time step and the field.
- ``"skip"``: the transition is left out of training (its row is dropped from the update), its episode ends
  there (the previous step is bootstrapped with the value of the last finite observation, as a time-limit
  truncation is) and the environment is reset. ``rollout/skipped_transitions`` counts them.

A gradient step whose gradient norm is not finite is discarded before the optimizer sees it (parameters
and optimizer state stay as they were); ``train/non_finite_steps`` counts them per update, and after
:data:`MAX_CONSECUTIVE_NON_FINITE_STEPS` discarded steps in a row training stops with :class:`NonFiniteError`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

NON_FINITE_CHOICES = ("raise", "skip")
#: discarded (non-finite) gradient steps in a row after which training stops
MAX_CONSECUTIVE_NON_FINITE_STEPS = 5


class NonFiniteError(ArithmeticError):
    """Training met a NaN or inf it cannot go on with (see the module docstring)."""


_sum = np.add.reduce


def all_finite(obs: np.ndarray | dict[str, np.ndarray], rewards: np.ndarray) -> bool:
    """True when no observation entry and no reward is NaN or inf (a fast check; may say False for finite
    values whose sum overflows, which :func:`non_finite_entries` then clears)."""
    # np.add.reduce: ndarray.sum without its Python wrapper (0.8 us less per step for two small arrays)
    total = float(_sum(rewards, None))
    if isinstance(obs, dict):
        for value in obs.values():
            total += float(_sum(value, None))
    else:
        total += float(_sum(obs, None))
    return math.isfinite(total)


def non_finite_entries(obs: np.ndarray | dict[str, np.ndarray], rewards: np.ndarray) -> dict[int, tuple[str, Any]]:
    """``env index -> (field, first offending value)`` for every environment whose step holds a NaN or inf."""
    found: dict[int, tuple[str, Any]] = {}
    fields: list[tuple[str, np.ndarray]] = [("reward", np.asarray(rewards).reshape(len(rewards), -1))]
    if isinstance(obs, dict):
        fields += [(f"observation[{key!r}]", value.reshape(len(value), -1)) for key, value in obs.items()]
    else:
        fields.append(("observation", obs.reshape(len(obs), -1)))
    for name, values in fields:
        if not np.issubdtype(values.dtype, np.floating):
            continue
        bad = ~np.isfinite(values)
        for env_index in np.flatnonzero(bad.any(axis=1)):
            if int(env_index) not in found:
                found[int(env_index)] = (name, values[env_index][bad[env_index]][0])
    return found


class NonFiniteSteps:
    """Counts discarded gradient steps: per update (for the log) and in a row (to stop training)."""

    def __init__(self, algorithm: str) -> None:
        self.algorithm = algorithm
        self.in_update = 0
        self.in_a_row = 0

    def start_update(self) -> None:
        self.in_update = 0

    def accept(self, gradient_norm: float, what: str = "gradient") -> bool:
        """True when the step may be taken; False (counted) when ``gradient_norm`` is NaN or inf."""
        if math.isfinite(gradient_norm):
            self.in_a_row = 0
            return True
        self.in_update += 1
        self.in_a_row += 1
        if self.in_a_row >= MAX_CONSECUTIVE_NON_FINITE_STEPS:
            raise NonFiniteError(
                f"{self.algorithm}: the {what} was NaN or inf in {self.in_a_row} gradient steps in a row, all "
                "discarded (the parameters are those before them); check the rewards' scale, the learning rate "
                "and the observations"
            )
        return False


def env_name(env: Any, index: int) -> str:
    """The id of environment ``index`` of a VecEnv (its class name when it has no spec)."""
    try:
        spec = env.get_attr("spec", indices=[index])[0]
    except Exception:  # an env without a spec attribute, or a VecEnv that cannot reach it
        spec = None
    if spec is not None and getattr(spec, "id", None):
        return str(spec.id)
    return type(env).__name__
