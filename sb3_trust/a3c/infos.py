"""The ``infos`` of a worker's rollout, packed for the trip to the main process.

A worker sends the main process every step's ``infos`` (its callbacks read them). Pickled as they are, a MuJoCo
env's info dicts cost more than the rest of a report: each NumPy scalar in them (``x_velocity``,
``reward_ctrl``, ...) pickles on its own, about 15 us a step for 16 HalfCheetah-v5 environments against 0.5 us
for the observations, actions and rewards together. :func:`pack_infos` stores the dicts that look like the first one
(the same keys in the same order, each value of the same scalar type) as one column per key (a NumPy array for
NumPy scalars, a list for Python ones) and keeps every other dict (an episode's end: ``episode``,
``terminal_observation``) as it is. :func:`unpack_infos` gives back equal dicts, keys in their order and values of
their exact types (``list(array)`` yields the array's own NumPy scalars), so a callback computes what it
computed from the pickled dicts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: value types stored in columns: NumPy scalars as arrays of their own dtype, Python scalars as lists
NUMPY_SCALARS = (np.float64, np.float32, np.float16, np.int64, np.int32, np.int16, np.int8, np.uint8, np.bool_)
PYTHON_SCALARS = (float, int, bool, str, type(None))


@dataclass
class PackedInfos:
    """``n_steps`` lists of ``n_envs`` info dicts (:func:`pack_infos`)."""

    n_steps: int
    n_envs: int
    keys: tuple[str, ...]
    columns: list[Any]
    """per key, the values of the packed dicts in order: an array (NumPy scalars) or a list"""
    others: dict[int, dict[str, Any]]
    """the dicts not packed, by flat index ``step * n_envs + env``"""


def pack_infos(infos: list[list[dict[str, Any]]]) -> PackedInfos | list[list[dict[str, Any]]]:
    """``infos`` as :class:`PackedInfos`, or unchanged when its first dict holds a value that is not a scalar
    (nothing would be gained)."""
    flat = [info for step in infos for info in step]
    if not flat:
        return infos
    first = flat[0]
    keys = tuple(first)
    types = tuple(type(value) for value in first.values())
    if not all(kind in NUMPY_SCALARS or kind in PYTHON_SCALARS for kind in types):
        return infos
    packed: list[dict[str, Any]] = []
    others: dict[int, dict[str, Any]] = {}
    for index, info in enumerate(flat):
        if tuple(info) == keys and tuple(map(type, info.values())) == types:
            packed.append(info)
        else:
            others[index] = info
    columns: list[Any] = []
    for values, kind in zip(zip(*(info.values() for info in packed), strict=True), types, strict=True):
        columns.append(np.array(values, dtype=kind) if kind in NUMPY_SCALARS else list(values))
    return PackedInfos(len(infos), len(infos[0]), keys, columns, others)


def unpack_infos(infos: PackedInfos | list[list[dict[str, Any]]]) -> list[list[dict[str, Any]]]:
    """The lists of dicts :func:`pack_infos` was given (equal dicts, new objects)."""
    if not isinstance(infos, PackedInfos):
        return infos
    columns = [list(column) if isinstance(column, np.ndarray) else column for column in infos.columns]
    keys, others = infos.keys, infos.others
    rows = zip(*columns, strict=True) if keys else iter(lambda: (), None)
    flat = [others[index] if index in others else dict(zip(keys, next(rows), strict=True))
            for index in range(infos.n_steps * infos.n_envs)]  # fmt: skip
    return [flat[step * infos.n_envs : (step + 1) * infos.n_envs] for step in range(infos.n_steps)]


__all__ = ["PackedInfos", "pack_infos", "unpack_infos"]
