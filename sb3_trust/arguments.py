"""Command-line argument types and the parser class shared by ``sb3-trust`` and ``python -m sb3_trust.tuning``:
usage errors become :class:`~sb3_trust.config.BadInput` (one line on stderr, exit status 2)."""

from __future__ import annotations

import argparse
import math
from typing import NoReturn

from sb3_trust.common.validation import DEVICE_TYPES, MAX_SEED, check_device
from sb3_trust.config import BadInput


class Parser(argparse.ArgumentParser):
    """argparse, with its usage errors raised as :class:`BadInput` (one line, exit status 2)."""

    def error(self, message: str) -> NoReturn:
        raise BadInput(f"{message} (see '{self.prog} --help')")


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    return _integer(text, 1, "a positive integer")


def non_negative_int(text: str) -> int:
    return _integer(text, 0, "a non-negative integer")


def non_empty(text: str) -> str:
    """A path or a name: not empty, nor only spaces (an empty --output would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a non-empty value, got {text!r}")
    return text


def seed(text: str) -> int:
    """A seed of NumPy's global generator (which SB3 seeds): an integer in [0, 2**32 - 1]."""
    value = _integer(text, 0, f"an integer seed in [0, {MAX_SEED}]")
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer seed in [0, {MAX_SEED}], got {text!r}")
    return value


def torch_device(text: str) -> str:
    """``auto``, ``cpu``, ``cuda``, ``cuda:N`` or ``mps``."""
    try:
        check_device("device", text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected auto or a torch device of type {', '.join(DEVICE_TYPES)}, got {text!r}"
        ) from None
    return text


def positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def add_overrides_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """``-p/--hyperparameter KEY=VALUE ...``, collected into ``args.overrides``."""
    parser.add_argument(
        "-p",
        "--hyperparameter",
        dest="overrides",
        action="extend",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help=help,
    )


def add_trust_pickles_argument(parser: argparse.ArgumentParser, *, reads: str) -> None:
    """``--trust-pickles``: load model zips as SB3 does, unpickling their classes, spaces and schedules
    (by default nothing in a zip is unpickled: see :mod:`sb3_trust.common.safe_load`).

    :param reads: what the command reads, for the help text
    """
    parser.add_argument(
        "--trust-pickles",
        action="store_true",
        help=(
            f"read {reads} as SB3 does, unpickling its classes, spaces and schedules, which can run any code the "
            "file holds: only for trusted files that the default, safe loading refuses (a custom policy class, a "
            "callable schedule, a checkpoint of an earlier sb3-trust)"
        ),
    )
