"""Checks of a model zip before it is loaded: one clear error, not a deep traceback.

SB3's ``load`` trusts its input: a truncated file fails inside :mod:`zipfile`, a zip without SB3's ``data``
entry with ``assert``, a class that no longer imports with a ``KeyError`` far from the cause, and a zip of
another algorithm may even load, with the wrong update rule. :func:`check_model_zip` reads the zip's table of
contents, checksums and ``data`` JSON and raises :class:`FileNotFoundError` or :class:`ValueError` with one
line naming the file and what is wrong. It unpickles nothing, unless asked to try the policy class and the
spaces that SB3's ``load`` will unpickle (``trust_pickles=True``).
"""

from __future__ import annotations

import base64
import binascii
import inspect
import json
import zipfile
import zlib
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import IO, Any

import cloudpickle

# what a model zip must hold to be loadable (SB3's save_to_zip_file writes these; pytorch_variables.pth too)
REQUIRED_ENTRIES = ("data", "policy.pth")
REQUIRED_DATA = ("policy_class", "observation_space", "action_space")
# entries of ``data`` that SB3's load unpickles and cannot do without
_UNPICKLED_DATA = ("policy_class", "observation_space", "action_space")
SB3_MAJOR_VERSION = 2
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")  # a local file header, or the end record of an empty zip

ZipSource = str | Path | IO[bytes]


def resolve_model_path(path: str | Path) -> Path:
    """``path``, or ``path.zip`` when only that exists (as SB3's ``load`` does).

    :raises FileNotFoundError: if neither exists
    :raises ValueError: if ``path`` is a folder
    """
    path = Path(path)
    if path.is_file():
        return path
    with_suffix = path.with_name(path.name + ".zip")
    if path.suffix != ".zip" and with_suffix.is_file():
        return with_suffix
    if path.is_dir():
        raise ValueError(f"{path} is a folder, not a model zip")
    raise FileNotFoundError(f"model file {path} does not exist")


def read_model_zip(source: ZipSource, *, name: str | None = None) -> tuple[dict[str, Any], list[str]]:
    """The ``data`` JSON (not unpickled) and the entry names of an SB3 model zip, checksums verified.

    :param source: a path or a binary file object (read from its current position, then rewound to it)
    :param name: how to call the file in messages (default: its path)
    :raises FileNotFoundError: for a missing file
    :raises ValueError: for a file that is not a zip, is truncated or damaged, or is not an SB3 model
    """
    if isinstance(source, str | Path):
        path = resolve_model_path(source)
        label = name or str(path)
        with path.open("rb") as file:
            return _read(file, label)
    start = source.tell()
    try:
        return _read(source, name or "the model file")
    finally:
        source.seek(start)


def _read(file: IO[bytes], label: str) -> tuple[dict[str, Any], list[str]]:
    start = file.tell()
    head = file.read(4)
    file.seek(start)
    if not head:
        raise ValueError(f"{label} is empty (a model saved with model.save() is a zip file)")
    if head not in _ZIP_MAGIC:
        raise ValueError(f"{label} is not a zip file (a model saved with model.save() is one)")
    try:
        with zipfile.ZipFile(file) as archive:
            # A zip cut short has lost its end record; zipfile then finds the end record of a zip stored
            # inside it (torch saves each .pth entry as a zip) and reads that one, offset into the file.
            if min((info.header_offset for info in archive.infolist()), default=0) != 0:
                raise zipfile.BadZipFile("end record of an inner archive")
            damaged = archive.testzip()
            if damaged is not None:
                raise ValueError(f"{label} is damaged: its entry {damaged!r} fails its checksum")
            names = archive.namelist()
            missing = [entry for entry in REQUIRED_ENTRIES if entry not in names]
            if missing:
                raise ValueError(f"{label} is a zip file but not a Stable-Baselines3 model (no {missing[0]!r} entry)")
            text = archive.read("data")
            version = archive.read("_stable_baselines3_version") if "_stable_baselines3_version" in names else None
    except zipfile.BadZipFile as error:  # e.g. "File is not a zip file": the end-of-archive record is missing
        raise ValueError(f"{label} is a truncated or damaged zip file") from error
    except (zlib.error, EOFError, OSError, NotImplementedError) as error:
        raise ValueError(f"{label} is a truncated or damaged zip file ({error})") from error
    try:
        data = json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise ValueError(f"{label} is damaged: its 'data' entry is not JSON ({error})") from error
    if not isinstance(data, dict):
        raise ValueError(f"{label} is damaged: its 'data' entry is not a JSON object")
    _check_version(version, label)
    return data, names


def _check_version(version: bytes | None, label: str) -> None:
    if version is None:
        raise ValueError(
            f"{label} was saved by Stable-Baselines3 1.2 or older (it records no version); "
            f"sb3-trust loads models of Stable-Baselines3 {SB3_MAJOR_VERSION}.x"
        )
    text = version.decode(errors="replace").strip()
    try:
        major = int(text.split(".")[0])
    except ValueError:
        raise ValueError(f"{label} records an unreadable Stable-Baselines3 version {text!r}") from None
    if major != SB3_MAJOR_VERSION:
        raise ValueError(
            f"{label} was saved by Stable-Baselines3 {text}; sb3-trust loads models of Stable-Baselines3 "
            f"{SB3_MAJOR_VERSION}.x (load it with {text} and save it again with {SB3_MAJOR_VERSION}.x)"
        )


def detect_algorithm(arguments: Collection[str]) -> str | None:
    """The on-policy algorithm of a zip's ``data`` keys, or of a constructor's argument names: TRPO has
    ``cg_max_steps``, PPO ``n_epochs``, A3C ``n_workers`` (sb3-trust's alone), A2C ``n_steps`` without
    ``batch_size`` (true of sb3-trust's, SB3's and sb3-contrib's classes and zips); ``None`` for anything else."""
    if "n_workers" in arguments and "n_steps" in arguments:
        return "a3c"
    if "cg_max_steps" in arguments:
        return "trpo"
    if "n_epochs" in arguments:
        return "ppo"
    if "n_steps" in arguments and "batch_size" not in arguments:
        return "a2c"
    return None


def algorithm_of_class(algo_class: type) -> str | None:
    """``trpo``, ``ppo`` or ``a2c`` for a class of that algorithm (or a subclass), told by its constructor's
    arguments as :func:`detect_algorithm` tells a zip's."""
    return detect_algorithm(inspect.signature(algo_class).parameters)


def check_model_zip(
    source: ZipSource,
    *,
    algorithm: str | None = None,
    custom_objects: Mapping[str, Any] | None = None,
    name: str | None = None,
    trust_pickles: bool = False,
) -> dict[str, Any]:
    """Check that ``source`` is an SB3 zip of an on-policy model that SB3's ``load`` can read.

    :param algorithm: ``trpo``, ``ppo`` or ``a2c``: the zip must hold a model of this algorithm
    :param custom_objects: as SB3's ``load``: entries given here are not read from the zip
    :param trust_pickles: also unpickle the policy class and the spaces (SB3's ``load`` will), so that one that
        no longer imports is reported here; without it nothing is unpickled (the safe loader reports its own)
    :return: the zip's ``data`` JSON (not unpickled)
    :raises FileNotFoundError: for a missing file
    :raises ValueError: naming the file and the problem
    """
    if isinstance(source, str | Path):
        source = resolve_model_path(source)
    label = name or (str(source) if isinstance(source, Path) else "the model file")
    data, _ = read_model_zip(source, name=label)
    skipped = set(custom_objects or ())
    missing = [key for key in REQUIRED_DATA if key not in data and key not in skipped]
    if missing:
        raise ValueError(f"{label} is damaged or from an incompatible version: its data lacks {missing[0]!r}")
    found = detect_algorithm(data)
    if found is None:
        raise ValueError(f"{label} holds no on-policy model (TRPO, PPO or A2C)")
    if algorithm is not None and found != algorithm:
        raise ValueError(
            f"{label} holds a {found.upper()} model, not {algorithm.upper()}: load it with {found.upper()}.load"
        )
    for key in _UNPICKLED_DATA if trust_pickles else ():
        if key not in skipped:
            _check_unpickles(data[key], key, label)
    return data


def _check_unpickles(item: Any, key: str, label: str) -> None:
    """SB3 stores classes and spaces as base64 cloudpickles under ``:serialized:``; unpickle one here so that a
    class that no longer imports (another version of sb3-trust or SB3) is reported, not a later ``KeyError``."""
    if not (isinstance(item, dict) and ":serialized:" in item):
        return
    try:
        cloudpickle.loads(base64.b64decode(str(item[":serialized:"]).encode(), validate=True))
    except (binascii.Error, ValueError, EOFError) as error:
        raise ValueError(f"{label} is damaged: its {key!r} cannot be decoded ({error})") from error
    except Exception as error:  # unpickling runs arbitrary imports: any failure means an incompatible zip
        module = item.get("__module__", "")
        origin = f" (defined in {module})" if module else ""
        raise ValueError(
            f"{label} is from an incompatible version: its {key!r}{origin} cannot be loaded here "
            f"({type(error).__name__}: {error})"
        ) from error


__all__ = [
    "SB3_MAJOR_VERSION",
    "algorithm_of_class",
    "check_model_zip",
    "detect_algorithm",
    "read_model_zip",
    "resolve_model_path",
]
