"""Command-line argument types and the parser class shared by ``sb3-trust`` and ``python -m sb3_trust.tuning``:
usage errors become :class:`~sb3_trust.config.BadInput` (one line on stderr, exit status 2)."""

from __future__ import annotations

import argparse
import math
from typing import NoReturn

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
