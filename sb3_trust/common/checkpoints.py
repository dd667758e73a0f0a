"""Resumable checkpoints of a training run: written atomically, found again after any crash.

A checkpoint is one file, ``checkpoint_<steps>_steps.zip``. It is the zip SB3's ``save`` writes (the policy's
parameters with the in-model normalization statistics, the optimizers' states, ``num_timesteps``,
``_n_updates``, ``_episode_num``, the episode-info buffers, schedules and every hyperparameter), so
``TRPO.load`` and ``sb3-trust eval`` read it as any model, plus two entries ``save`` leaves out:

- ``sb3_trust_checkpoint.json``: the step count training runs to, the random-number generators' states when
  it is written (Python's, NumPy's global, torch's, the action space's), the logger's values recorded but not
  yet written
  (SB3 writes an update's ``train/`` values with the next rollout's row), the algorithm's class, and the
  caller's metadata;
- ``vec_normalize.json``: the ``VecNormalize`` statistics, when the model's environment has them, in the JSON
  form of :mod:`sb3_trust.common.serialization` (arrays as dtype, shape and bytes).

Nothing in a checkpoint needs unpickling: the model zip carries the JSON form of what SB3 pickles
(:mod:`sb3_trust.common.safe_load`), and :func:`load_checkpoint` reads it all without pickle. Checkpoints of
the previous format (1: the statistics in ``vec_normalize.pkl``, the episode buffers only as pickles) are
read only with ``trust_pickles=True``.

Checkpoints are taken where the model is consistent: at a rollout's start, right after an update, when the
parameters, statistics and counters all belong to the same step. A checkpoint asked for in the middle of a
rollout (a signal, or another callback stopping training) holds the state of the rollout's start: collection
changes no parameter or in-model statistic, and the counters and buffers are those recorded then (recording
them costs microseconds per rollout; the generators are saved as they are, any state of theirs is a valid
continuation).

Writing is atomic: the zip is built in memory, written to ``.checkpoint_<steps>_steps.zip.<pid>.tmp`` in the
same folder, flushed to disk (``fsync``), and renamed over the final name (``os.replace``), then the folder is
flushed. A write cut short (``kill -9``, power loss) leaves a temporary file that no name pattern matches, so
it is never picked and never replaces a good checkpoint; the next run removes it. :func:`latest_checkpoint`
also verifies each candidate (zip checksums, the state entry, the step in its name) and falls back to the
previous one if the newest is damaged.

Resuming reloads the model with its environment, restores the generators, and reseeds the environments from
``(seed, steps)``: the environments' own state is not saved (a MuJoCo simulator cannot be pickled), so every
environment starts a new episode, and a run resumed twice from the same checkpoint is the same run.
"""

from __future__ import annotations

import base64
import binascii
import contextlib
import importlib
import importlib.metadata
import io
import json
import os
import pickle
import random
import re
import signal
import sys
import threading
import zipfile
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from types import FrameType
from typing import Any, TypeGuard

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from sb3_trust.common.messages import first_line
from sb3_trust.common.model_zip import read_model_zip
from sb3_trust.common.safe_load import OPT_OUT, SafeLoadError, add_json_form, load_model
from sb3_trust.common.serialization import Unreadable, from_json_form, to_json_form

# 2: nothing pickled (the VecNormalize statistics as JSON, the model zip with its JSON form); 1: before that
CHECKPOINT_FORMAT = 2
READABLE_FORMATS = (1, 2)
STATE_ENTRY = "sb3_trust_checkpoint.json"
VEC_NORMALIZE_ENTRY = "vec_normalize.json"
# format 1's statistics, and format 2's when they hold something the JSON form cannot express
PICKLED_VEC_NORMALIZE_ENTRY = "vec_normalize.pkl"
CHECKPOINT_NAME = re.compile(r"^checkpoint_(\d+)_steps\.zip$")
_TEMPORARY_NAME = re.compile(r"^\.(?P<name>.+)\.\d+\.tmp$")
DAMAGED_SUFFIX = ".damaged"
# how a state entry that cannot be used is named in the one-line error
DAMAGED_STATE = "damaged checkpoint state"
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def checkpoint_path(folder: str | Path, num_timesteps: int) -> Path:
    return Path(folder) / f"checkpoint_{num_timesteps}_steps.zip"


# --- atomic files ---------------------------------------------------------------------------------------


def atomic_write_bytes(path: str | Path, payload: bytes) -> None:
    """Write ``payload`` to ``path`` so that ``path`` holds either its old content or all of ``payload``:
    write a temporary file beside it, ``fsync`` it, rename it over ``path``, ``fsync`` the folder."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with temporary.open("wb") as file:
            file.write(payload)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (POSIX; a no-op where folders cannot be opened)."""
    try:
        descriptor = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


def remove_temporaries(folder: str | Path, names: Callable[[str], bool]) -> list[Path]:
    """Remove the temporary files :func:`atomic_write_bytes` left behind (a killed write) for the file names
    ``names`` accepts; one run writes into a folder at a time, so none of them is still being written."""
    removed: list[Path] = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for path in folder.iterdir():
        match = _TEMPORARY_NAME.match(path.name)
        if match and names(match["name"]) and path.is_file():
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed


# --- the state SB3's save leaves out ----------------------------------------------------------------------


def rng_state(model: BaseAlgorithm | None = None) -> dict[str, Any]:
    """The random-number generators' states as JSON values: Python's, NumPy's global, torch's (and CUDA's
    where initialized) and, given a model, its action space's."""
    version, internal, gauss = random.getstate()
    # NumPy's legacy global generator: the one SB3's set_random_seed seeds and libraries still draw from
    name, keys, position, has_gauss, cached_gaussian = np.random.get_state()  # noqa: NPY002
    state: dict[str, Any] = {
        "python": [version, list(internal), gauss],
        "numpy": [name, [int(key) for key in keys], int(position), int(has_gauss), float(cached_gaussian)],
        "torch": _tensor_text(th.get_rng_state()),
    }
    if th.cuda.is_available() and th.cuda.is_initialized():
        state["cuda"] = [_tensor_text(tensor) for tensor in th.cuda.get_rng_state_all()]
    if model is not None:
        generator = getattr(model.action_space, "np_random", None)
        if isinstance(generator, np.random.Generator):
            state["action_space"] = generator.bit_generator.state
    return state


def restore_rng_state(state: Mapping[str, Any], model: BaseAlgorithm | None = None) -> None:
    """Set the generators to a state of :func:`rng_state`."""
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    name, keys, position, has_gauss, cached_gaussian = state["numpy"]
    np.random.set_state((name, np.asarray(keys, dtype=np.uint32), position, has_gauss, cached_gaussian))  # noqa: NPY002
    th.set_rng_state(_tensor_from_text(state["torch"]))
    if "cuda" in state and th.cuda.is_available() and len(state["cuda"]) == th.cuda.device_count():
        th.cuda.set_rng_state_all([_tensor_from_text(text) for text in state["cuda"]])
    saved = state.get("action_space")
    generator = getattr(model.action_space, "np_random", None) if model is not None else None
    if (
        saved is not None
        and isinstance(generator, np.random.Generator)
        and saved.get("bit_generator") == generator.bit_generator.state.get("bit_generator")
    ):
        generator.bit_generator.state = saved


def _tensor_text(tensor: th.Tensor) -> str:
    return base64.b64encode(tensor.cpu().numpy().tobytes()).decode()


def _tensor_from_text(text: str) -> th.Tensor:
    return th.frombuffer(bytearray(base64.b64decode(text)), dtype=th.uint8)


def logger_values(logger: Logger) -> dict[str, Any]:
    """The values recorded in ``logger`` and not yet written (numbers and strings only), with their
    exclusions: ``{key: [value, excluded formats or None]}``."""
    values = {}
    for key, value in logger.name_to_value.items():
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, bool | int | float | str):
            excluded = logger.name_to_excluded.get(key)
            values[key] = [value, list(excluded) if excluded else None]
    return values


def restore_logger_values(logger: Logger, values: Mapping[str, Any]) -> None:
    """Record again the values of :func:`logger_values` (they are written with the logger's next row)."""
    for key, (value, excluded) in values.items():
        logger.record(key, value, exclude=tuple(excluded) if excluded else None)


# a VecEnv's per-reset arguments and infos: replaced by the reset that every resumption starts with
_RESET_STATE: dict[str, Callable[[], Any]] = {"reset_infos": dict, "_seeds": lambda: None, "_options": dict}


def vec_normalize_state(vec_normalize: VecNormalize) -> dict[str, Any]:
    """What pickling a ``VecNormalize`` keeps (its statistics, settings and spaces; not the wrapped env), in the
    JSON form of :func:`~sb3_trust.common.serialization.to_json_form`: ``{attribute: form}``."""
    state = {}
    for key, value in vec_normalize.__getstate__().items():
        form = to_json_form(value)
        if "unsupported" in form and key in _RESET_STATE:
            continue
        state[key] = form
    return state


def restore_vec_normalize(state: Mapping[str, Any], venv: VecEnv, *, label: str = "the checkpoint") -> VecNormalize:
    """A ``VecNormalize`` around ``venv`` with the statistics of :func:`vec_normalize_state`, as unpickling it
    and ``set_venv(venv)`` would give.

    :raises SafeLoadError: for a value that the JSON form could not express (it was saved as a pickle too)
    :raises ValueError: for a damaged state
    """
    if not isinstance(state, Mapping):
        raise ValueError(f"{label} is damaged: its {VEC_NORMALIZE_ENTRY!r} entry is not a JSON object")
    values = {}
    for key, form in state.items():
        try:
            values[str(key)] = from_json_form(form)
        except Unreadable as problem:
            raise SafeLoadError(
                f"{label}: the VecNormalize's {key!r} cannot be read without unpickling it: it is {problem}; {OPT_OUT}"
            ) from None
    if not (isinstance(values.get("observation_space"), spaces.Space) and "obs_rms" in values):
        raise ValueError(f"{label} is damaged: its {VEC_NORMALIZE_ENTRY!r} entry holds no VecNormalize statistics")
    vec_normalize = VecNormalize.__new__(VecNormalize)
    vec_normalize.__setstate__(values)  # SB3's own restore of a pickled state, given the values
    vec_normalize.set_venv(venv)
    for key, default in _RESET_STATE.items():
        if key not in values:
            setattr(vec_normalize, key, [default() for _ in range(venv.num_envs)])
    return vec_normalize


def resume_seed(seed: int, num_timesteps: int) -> int:
    """The seed of the environments of a run with ``seed`` resumed at ``num_timesteps``: not the run's seed
    (its first episodes would be replayed), and the same at every resumption from the same step."""
    return int(np.random.SeedSequence([seed, num_timesteps]).generate_state(1)[0])


@dataclass(frozen=True)
class TrainingState:
    """What changes while a rollout is collected: recorded at its start, it is saved in place of the
    current values when a checkpoint is taken in the middle of a rollout."""

    num_timesteps: int
    episode_num: int
    ep_info_buffer: deque | None
    ep_success_buffer: deque | None
    logger_values: dict[str, Any]
    vec_normalize: dict[str, Any] | None = field(default=None, repr=False)
    """The ``VecNormalize`` statistics, as :func:`vec_normalize_state` (a copy: they change as the env steps)."""

    @classmethod
    def capture(cls, model: BaseAlgorithm) -> TrainingState:
        logger = getattr(model, "_logger", None)
        vec_normalize = model.get_vec_normalize_env()
        return cls(
            num_timesteps=model.num_timesteps,
            episode_num=model._episode_num,
            ep_info_buffer=_copy_deque(model.ep_info_buffer),
            ep_success_buffer=_copy_deque(model.ep_success_buffer),
            logger_values=logger_values(logger) if logger is not None else {},
            vec_normalize=vec_normalize_state(vec_normalize) if vec_normalize is not None else None,
        )


def _copy_deque(buffer: deque | None) -> deque | None:
    # SB3 appends new dicts and never changes one: a shallow copy keeps the contents
    return None if buffer is None else deque(buffer, maxlen=buffer.maxlen)


def _version() -> str:
    try:
        return importlib.metadata.version("sb3-trust")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def save_checkpoint(
    model: BaseAlgorithm,
    folder: str | Path,
    *,
    total_timesteps: int | None = None,
    metadata: Mapping[str, Any] | None = None,
    state: TrainingState | None = None,
) -> Path:
    """Write a checkpoint of ``model`` into ``folder`` atomically.

    :param total_timesteps: the step count the run trains to (default: that of the model's last ``learn``)
    :param metadata: JSON values stored with the checkpoint (``sb3-trust train`` stores its run's settings)
    :param state: the counters and buffers to save in place of the current ones (the state of the rollout's
        start, for a checkpoint taken in the middle of a rollout); default: the current ones
    :return: the checkpoint's path, ``folder/checkpoint_<steps>_steps.zip``
    """
    state = state or TrainingState.capture(model)
    current = {name: getattr(model, name) for name in ("num_timesteps", "_episode_num")}
    current_buffers = (model.ep_info_buffer, model.ep_success_buffer)
    model.num_timesteps, model._episode_num = state.num_timesteps, state.episode_num
    model.ep_info_buffer, model.ep_success_buffer = state.ep_info_buffer, state.ep_success_buffer
    buffer = io.BytesIO()
    try:
        model.save(buffer)
        add_json_form(model, buffer)  # sb3-trust's save has written it; SB3's algorithms' have not
    finally:
        for name, value in current.items():
            setattr(model, name, value)
        model.ep_info_buffer, model.ep_success_buffer = current_buffers
    algo_class = type(model)
    record = {
        "format": CHECKPOINT_FORMAT,
        "sb3_trust_version": _version(),
        "algorithm": f"{algo_class.__module__}:{algo_class.__qualname__}",
        "num_timesteps": state.num_timesteps,
        "total_timesteps": int(total_timesteps if total_timesteps is not None else model._total_timesteps),
        "saved_at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "rng": rng_state(model),
        "logger_values": state.logger_values,
        "metadata": dict(metadata or {}),
    }
    with zipfile.ZipFile(buffer, mode="a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(STATE_ENTRY, json.dumps(record))
        if state.vec_normalize is not None:
            archive.writestr(VEC_NORMALIZE_ENTRY, json.dumps(state.vec_normalize))
            if any("unsupported" in form for form in state.vec_normalize.values()):
                # for trust_pickles=True: the safe loader names what it cannot read
                archive.writestr(PICKLED_VEC_NORMALIZE_ENTRY, pickle.dumps(model.get_vec_normalize_env()))
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = checkpoint_path(folder, state.num_timesteps)
    atomic_write_bytes(path, buffer.getvalue())
    return path


# --- finding checkpoints --------------------------------------------------------------------------------


def list_checkpoints(folder: str | Path) -> list[tuple[int, Path]]:
    """``(steps, path)`` of the files in ``folder`` named as checkpoints, by step (complete or not)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    found = []
    for path in folder.iterdir():
        match = CHECKPOINT_NAME.match(path.name)
        if match and path.is_file():
            found.append((int(match[1]), path))
    return sorted(found)


def read_checkpoint_state(path: str | Path) -> dict[str, Any]:
    """The ``sb3_trust_checkpoint.json`` entry of a checkpoint.

    :raises FileNotFoundError: for a missing file
    :raises ValueError: if the file is not a complete checkpoint of this format
    """
    path = Path(path)
    _, names = read_model_zip(path)
    if STATE_ENTRY not in names:
        raise ValueError(f"{path} is a model zip, not a checkpoint (no {STATE_ENTRY} entry)")
    with zipfile.ZipFile(path) as archive:
        try:
            state = json.loads(archive.read(STATE_ENTRY))
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
            raise ValueError(f"{path}: {DAMAGED_STATE}: its {STATE_ENTRY} entry is not JSON ({error})") from None
    if not isinstance(state, dict) or state.get("format") not in READABLE_FORMATS:
        found = state.get("format") if isinstance(state, dict) else None
        raise ValueError(
            f"{path} is a checkpoint of format {found!r}; this sb3-trust reads formats "
            f"{', '.join(map(str, READABLE_FORMATS))}"
        )
    problem = _state_problem(state)
    if problem is not None:
        raise ValueError(f"{path}: {DAMAGED_STATE}: {problem}")
    match = CHECKPOINT_NAME.match(path.name)
    if match is not None and int(match[1]) != state.get("num_timesteps"):
        raise ValueError(f"{path} holds step {state.get('num_timesteps')}, not the step in its name")
    return state


def _state_problem(state: Mapping[str, Any]) -> str | None:
    """What is wrong with the values of a state entry that loading and resuming use, or ``None`` (their
    types and shapes, as :func:`save_checkpoint` writes them; the generators' states are checked by
    restoring them)."""
    for key in ("num_timesteps", "total_timesteps"):
        value = state.get(key)
        if type(value) is not int or value < 0:
            return f"its {key} is {str(value)[:40]!r}, not a count of steps"
    rng = state.get("rng")
    if not isinstance(rng, dict):
        return "it holds no states of the random generators ('rng')"
    python, numpy = rng.get("python"), rng.get("numpy")
    if not (_is_list(python, 3) and type(python[0]) is int and _is_list(python[1], None, int)):
        return "its 'rng' 'python' entry is not a state of Python's generator"
    if not (_is_list(numpy, 5) and isinstance(numpy[0], str) and _is_list(numpy[1], None, int)):
        return "its 'rng' 'numpy' entry is not a state of NumPy's generator"
    if not isinstance(rng.get("torch"), str) or not _is_list(rng.get("cuda", []), None, str):
        return "its 'rng' 'torch' or 'cuda' entry is not a text of torch's generator state"
    if not isinstance(rng.get("action_space", {}), dict):
        return "its 'rng' 'action_space' entry is not a state of NumPy's generator"
    values = state.get("logger_values") or {}
    if not isinstance(values, dict) or not all(_is_logger_value(item) for item in values.values()):
        return "its logger_values are not [value, excluded formats] pairs"
    if not isinstance(state.get("metadata") or {}, dict):
        return "its metadata is not a mapping"
    return None


def _is_logger_value(item: Any) -> bool:
    return (
        _is_list(item, 2)
        and type(item[0]) in (bool, int, float, str)
        and (item[1] is None or _is_list(item[1], None, str))
    )


def _is_list(value: Any, length: int | None, kind: type | None = None) -> TypeGuard[list[Any]]:
    """``value`` is a list (of ``length`` items, of type ``kind``, where given)."""
    return (
        type(value) is list
        and (length is None or len(value) == length)
        and (kind is None or all(type(item) is kind for item in value))
    )


def checkpoint_problem(path: str | Path) -> str | None:
    """Why ``path`` is not a complete checkpoint, or ``None`` if it is one."""
    try:
        read_checkpoint_state(path)
    except (OSError, ValueError) as error:
        return str(error)
    return None


def latest_checkpoint(folder: str | Path, *, skipped: list[tuple[Path, str]] | None = None) -> Path | None:
    """The complete checkpoint of the most steps in ``folder``, or ``None``.

    :param skipped: if given, receives ``(path, problem)`` of each newer file that was not complete
    """
    for _, path in reversed(list_checkpoints(folder)):
        problem = checkpoint_problem(path)
        if problem is None:
            return path
        if skipped is not None:
            skipped.append((path, problem))
    return None


# --- loading --------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Checkpoint:
    """A loaded checkpoint; continue its run with
    ``checkpoint.model.learn(checkpoint.remaining_timesteps, reset_num_timesteps=False, ...)``."""

    model: BaseAlgorithm
    """The model, with its parameters, optimizer states, counters and (with an env) generators restored."""
    path: Path
    """The checkpoint file that was loaded."""
    num_timesteps: int
    """Steps trained when the checkpoint was written."""
    total_timesteps: int
    """Steps the run trains to."""
    metadata: dict[str, Any]
    """What the run stored with it (``sb3-trust train``: its settings)."""
    logger_values: dict[str, Any]
    """Values recorded but not yet written when it was taken; see :func:`restore_logger_values`."""

    @property
    def remaining_timesteps(self) -> int:
        """Steps to ``learn`` for the run to end where it would have ended without the interruption."""
        return max(self.total_timesteps - self.num_timesteps, 0)


def load_checkpoint(
    source: str | Path,
    env: GymEnv | None = None,
    *,
    device: th.device | str = "auto",
    algo_class: type[BaseAlgorithm] | None = None,
    trust_pickles: bool = False,
) -> Checkpoint:
    """Load a checkpoint, or the newest complete one in a folder, to continue training on ``env``.

    With ``env``, the generators are restored and ``env`` is reseeded with :func:`resume_seed` (if the model
    has a seed); ``env`` is wrapped in the checkpoint's ``VecNormalize`` when it has one (pass the environment
    without ``VecNormalize``). Without ``env`` the model can predict but not learn, as with SB3's ``load``::

        checkpoint = load_checkpoint("checkpoints/", env=make_vec_env("CartPole-v1", n_envs=4))
        checkpoint.model.learn(
            checkpoint.remaining_timesteps,
            reset_num_timesteps=False,
            callback=ResumableCheckpointCallback("checkpoints/", save_every=10_000),
        )

    Nothing is unpickled (:mod:`sb3_trust.common.safe_load`) unless ``trust_pickles=True``, which reads the
    checkpoint as SB3's ``load`` and ``pickle`` do: only for files you trust, such as checkpoints of format 1
    (an earlier sb3-trust), which the safe path refuses.

    :param source: a checkpoint zip, or a folder: its newest checkpoint that verifies (damaged ones are set
        aside as ``*.damaged``)
    :param env: the environment to continue on, without ``VecNormalize`` (``None``: predict only)
    :param device: torch device to load the model on
    :param algo_class: the model's class (default: the one recorded in the checkpoint; on the safe path, only a
        class of a module already imported)
    :param trust_pickles: read the checkpoint by unpickling, as SB3's ``load`` does (only for files you trust)
    :return: the model and the step counts to continue from
    :raises FileNotFoundError: for a missing path
    :raises ValueError: if ``source`` is not a complete checkpoint, or a folder without one
    :raises SafeLoadError: (a ``ValueError``) for a checkpoint that cannot be read without unpickling
    """
    path = Path(source)
    if path.is_dir():
        skipped: list[tuple[Path, str]] = []
        found = latest_checkpoint(path, skipped=skipped)
        if found is None:
            reason = f" ({skipped[0][0].name}: {skipped[0][1]})" if skipped else ""
            raise ValueError(f"{path} holds no complete checkpoint{reason}")
        path = found
    elif not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    state = read_checkpoint_state(path)
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        if state["format"] == 1 and not trust_pickles:
            pickled = (
                f"its {PICKLED_VEC_NORMALIZE_ENTRY!r} entry"
                if PICKLED_VEC_NORMALIZE_ENTRY in names
                else "the episode buffers in its 'data' entry"
            )
            raise SafeLoadError(
                f"{path} is a checkpoint of format 1 (an earlier sb3-trust), which pickles its training state "
                f"({pickled}); the safe loader does not read it: {OPT_OUT}"
            )
        entry = VEC_NORMALIZE_ENTRY if VEC_NORMALIZE_ENTRY in names else None
        if trust_pickles and PICKLED_VEC_NORMALIZE_ENTRY in names:
            entry = PICKLED_VEC_NORMALIZE_ENTRY
        statistics = archive.read(entry) if entry is not None and env is not None else None
    algo_class = algo_class or _algorithm_class(state.get("algorithm", ""), path, trust_pickles=trust_pickles)
    if statistics is not None:
        if not isinstance(env, VecEnv) or isinstance(env, VecNormalize):
            raise ValueError(
                f"{path} holds VecNormalize statistics: pass a VecEnv without VecNormalize (it is restored)"
            )
        if entry == PICKLED_VEC_NORMALIZE_ENTRY:
            vec_normalize = pickle.loads(statistics)  # trust_pickles=True: the caller trusts the file
            vec_normalize.set_venv(env)
        else:
            try:
                form = json.loads(statistics)
            except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
                raise ValueError(f"{path} is damaged: its {VEC_NORMALIZE_ENTRY!r} entry is not JSON") from error
            vec_normalize = restore_vec_normalize(form, env, label=str(path))
        env = vec_normalize
    model = load_model(algo_class, path, env=env, device=device, trust_pickles=trust_pickles)
    if env is not None:
        try:
            restore_rng_state(state["rng"], model)
        # what random.setstate, np.random.set_state, torch.set_rng_state and the bit generator's state setter
        # raise for states of the right types but wrong values (a length, a key, bytes of another size)
        except (TypeError, ValueError, KeyError, IndexError, OverflowError, RuntimeError, binascii.Error) as error:
            raise ValueError(
                f"{path}: {DAMAGED_STATE}: its random generators' states cannot be restored ({first_line(error)})"
            ) from None
        if model.seed is not None:
            model.get_env().seed(resume_seed(model.seed, model.num_timesteps))  # type: ignore[union-attr]
    return Checkpoint(
        model=model,
        path=path,
        num_timesteps=int(state["num_timesteps"]),
        total_timesteps=int(state["total_timesteps"]),
        metadata=dict(state.get("metadata") or {}),
        logger_values=dict(state.get("logger_values") or {}),
    )


def _algorithm_class(name: str, path: Path, *, trust_pickles: bool = False) -> type[BaseAlgorithm]:
    module_name, _, qualname = name.partition(":")
    found: Any = None
    if trust_pickles:
        with contextlib.suppress(ImportError):
            found = importlib.import_module(module_name)
    else:
        # a name read from the file is not imported (an import runs the module's code): only classes of modules
        # already loaded, as sb3-trust's, SB3's and any the caller imported are
        found = sys.modules.get(module_name)
    for part in qualname.split("."):
        found = getattr(found, part, None)
    if not (isinstance(found, type) and issubclass(found, BaseAlgorithm)):
        raise ValueError(f"{path} records the algorithm {name!r}, which cannot be imported here; pass algo_class")
    return found


# --- the callback ---------------------------------------------------------------------------------------


class TrainingInterrupted(KeyboardInterrupt):
    """Training stopped on a signal after saving a checkpoint (a ``KeyboardInterrupt``, so that
    ``except Exception`` does not swallow it).

    :param signal_number: the signal that stopped training (``signal.SIGINT`` or ``signal.SIGTERM``)
    :param checkpoint: the checkpoint written on the way out (``None``: none could be saved)
    :param num_timesteps: the step count the checkpoint holds
    """

    def __init__(self, signal_number: int, checkpoint: Path | None, num_timesteps: int | None = None) -> None:
        self.signal_number = signal_number
        self.checkpoint = checkpoint
        self.num_timesteps = num_timesteps
        saved = f"; checkpoint {checkpoint}" if checkpoint is not None else "; no checkpoint saved"
        super().__init__(f"training interrupted by {self.signal_name}{saved}")

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signal_number).name

    @property
    def exit_status(self) -> int:
        """The shell's status of a process ended by the signal: 128 + its number (130 SIGINT, 143 SIGTERM)."""
        return 128 + self.signal_number


class ResumableCheckpointCallback(BaseCallback):
    """Save resumable checkpoints (see :mod:`sb3_trust.common.checkpoints`) while training, and a final one
    on SIGINT (Ctrl-C) or SIGTERM.

    ::

        model.learn(1_000_000, callback=ResumableCheckpointCallback("checkpoints/", save_every=50_000))

    A checkpoint is written at the first rollout start at or after each multiple of ``save_every`` steps, and
    when training ends. On SIGINT or SIGTERM training stops at the next step, a checkpoint of the last
    consistent state is written (the parameters after the last update, with the step count at that update),
    and ``learn`` raises :class:`TrainingInterrupted` (``raise_on_interrupt=False``: it returns, and
    :attr:`interrupted` holds the signal). A second signal while stopping acts at once, without saving;
    the checkpoints already written stay intact. Resume with :func:`load_checkpoint`.

    One run writes into a folder: a model that starts training behind a complete checkpoint in ``folder``
    (a checkpoint of a later step) is refused, so that resuming never continues the wrong run.

    :param folder: where the checkpoints go
    :param save_every: steps between checkpoints; ``None``: only on a signal
    :param keep: how many of the newest checkpoints to keep (older ones are removed)
    :param metadata: JSON values saved with every checkpoint
    :param catch_signals: handle SIGINT and SIGTERM while ``learn`` runs (in the main thread only: Python
        delivers signals there)
    :param raise_on_interrupt: raise :class:`TrainingInterrupted` out of ``learn`` after a signal
    :param verbose: 1: print a line on stderr when a signal arrives
    """

    def __init__(
        self,
        folder: str | Path,
        save_every: int | None = None,
        *,
        keep: int = 3,
        metadata: Mapping[str, Any] | None = None,
        catch_signals: bool = True,
        raise_on_interrupt: bool = True,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose=verbose)
        if save_every is not None and (isinstance(save_every, bool) or not isinstance(save_every, int)):
            raise ValueError(f"save_every must be a positive integer or None, got {save_every!r}")
        if save_every is not None and save_every < 1:
            raise ValueError(f"save_every must be a positive integer or None, got {save_every!r}")
        if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
            raise ValueError(f"keep must be a positive integer, got {keep!r}")
        self.folder = Path(folder)
        self.save_every = save_every
        self.keep = keep
        self.metadata = dict(metadata or {})
        self.catch_signals = catch_signals
        self.raise_on_interrupt = raise_on_interrupt
        self.interrupted: int | None = None
        """The signal that stopped training, or ``None``."""
        self.last_checkpoint: Path | None = None
        """The newest checkpoint this callback wrote (or resumed from)."""
        self._saved_steps: int | None = None
        self._start_steps = 0
        self._state: TrainingState | None = None
        self._in_rollout = False
        self._previous_handlers: dict[int, Any] = {}

    # --- training hooks (SB3 calls these) ---

    def _on_training_start(self) -> None:
        self.interrupted = None
        self._in_rollout = False
        self._total_timesteps = int(self.model._total_timesteps)
        steps = self._start_steps = self.model.num_timesteps
        remove_temporaries(self.folder, lambda name: CHECKPOINT_NAME.match(name) is not None)
        self._saved_steps = None
        later = []
        for saved_steps, path in list_checkpoints(self.folder):
            problem = checkpoint_problem(path)
            if problem is not None and saved_steps >= steps:
                # a damaged file would otherwise count among the `keep` newest
                path.replace(path.with_name(path.name + DAMAGED_SUFFIX))
                self._log(f"set aside damaged checkpoint {path} ({problem})")
            elif problem is None and saved_steps > steps:
                later.append(saved_steps)
            elif problem is None and saved_steps == steps:
                self._saved_steps, self.last_checkpoint = steps, path
        if later:
            raise ValueError(
                f"{self.folder} holds a checkpoint of step {later[-1]}, later than this model's step {steps}: "
                "write this run's checkpoints into another folder, or resume from that checkpoint"
            )
        self._state = TrainingState.capture(self.model)
        self._install_signal_handlers()

    def _on_rollout_start(self) -> None:
        # right after an update (or at the start): parameters, statistics and counters belong to one step
        self._in_rollout = True
        self._state = TrainingState.capture(self.model)
        steps = self.model.num_timesteps
        # due at the first rollout start at or after each multiple of save_every past the last one saved (or
        # past the step training started from: a checkpoint of that step is not new)
        reference = max(self._start_steps, self._saved_steps or 0)
        due = self.save_every is not None and steps // self.save_every > reference // self.save_every
        if due or self.interrupted is not None:
            self._save(self._state)

    def _on_step(self) -> bool:
        return self.interrupted is None

    def _on_rollout_end(self) -> None:
        self._in_rollout = False

    def _on_training_end(self) -> None:
        # in the middle of a rollout (a signal, or another callback stopped training): the rollout start's
        # state; after an update: the current one
        state = self._state if self._in_rollout and self._state is not None else TrainingState.capture(self.model)
        try:
            if self.interrupted is not None or self.save_every is not None:
                self._save(state)
        finally:
            self._restore_signal_handlers()
        if self.interrupted is not None and self.raise_on_interrupt:
            raise TrainingInterrupted(self.interrupted, self.last_checkpoint, state.num_timesteps)

    # --- saving ---

    def _save(self, state: TrainingState) -> None:
        if self._saved_steps == state.num_timesteps:
            return
        _flush_logger(self.model.logger)  # TensorBoard's events up to this step reach the disk
        self.last_checkpoint = save_checkpoint(
            self.model, self.folder, total_timesteps=self._total_timesteps, metadata=self.metadata, state=state
        )
        self._saved_steps = state.num_timesteps
        for _, path in list_checkpoints(self.folder)[: -self.keep]:
            path.unlink(missing_ok=True)

    # --- signals ---

    def _install_signal_handlers(self) -> None:
        if not self.catch_signals or threading.current_thread() is not threading.main_thread():
            return
        for number in SIGNALS:
            self._previous_handlers[number] = signal.signal(number, self._handle_signal)

    def _restore_signal_handlers(self) -> None:
        for number, handler in self._previous_handlers.items():
            signal.signal(number, handler if handler is not None else signal.SIG_DFL)
        self._previous_handlers = {}

    def _handle_signal(self, number: int, frame: FrameType | None) -> None:
        self._restore_signal_handlers()  # a second signal acts at once, as it would without this callback
        if not self._inside_learn(frame):
            # learn() left by an exception, without on_training_end: the signal is not ours to handle
            signal.raise_signal(number)
            return
        if self.interrupted is None:
            self.interrupted = number
        self._log(
            f"{signal.Signals(number).name} received: stopping at the next step and saving a checkpoint "
            f"(send it again to stop at once, without saving)"
        )

    def _inside_learn(self, frame: FrameType | None) -> bool:
        """Whether the interrupted code runs inside this callback's model's ``learn``."""
        while frame is not None:
            if frame.f_code.co_name == "learn" and frame.f_locals.get("self") is self.model:
                return True
            frame = frame.f_back
        return False

    def _log(self, message: str) -> None:
        if self.verbose >= 1:
            print(message, file=sys.stderr, flush=True)


def _flush_logger(logger: Logger) -> None:
    for output in logger.output_formats:
        writer = getattr(output, "writer", None)  # SB3's TensorBoardOutputFormat holds a SummaryWriter
        flush = getattr(writer, "flush", None)
        if callable(flush):
            flush()


__all__ = [
    "Checkpoint",
    "ResumableCheckpointCallback",
    "TrainingInterrupted",
    "TrainingState",
    "atomic_write_bytes",
    "checkpoint_path",
    "checkpoint_problem",
    "latest_checkpoint",
    "list_checkpoints",
    "load_checkpoint",
    "read_checkpoint_state",
    "remove_temporaries",
    "restore_logger_values",
    "restore_vec_normalize",
    "resume_seed",
    "vec_normalize_state",
]
