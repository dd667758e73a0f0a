"""Shared test set-up: one thread (the CI machine has two cores) and small helpers."""

from __future__ import annotations

import pytest
import torch as th

th.set_num_threads(1)


@pytest.fixture(autouse=True)
def _seed() -> None:
    th.manual_seed(0)
