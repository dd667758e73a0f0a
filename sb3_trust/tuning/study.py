"""Studies: storage, creating or resuming, and the worker processes that run the trials.

Storage: by default an Optuna journal file in the output folder (``study.journal``), so the same command again
resumes the study, and ``optuna-dashboard DIR/study.journal`` shows it; any Optuna RDB URL
(``postgresql://...``, ``sqlite:///...``) lets workers on many machines share one study. That shared storage is
the distributed engine: every worker, here or on another host, is just ``sb3-trust tune`` with the same
``--storage`` and ``--study-name``.

Workers record a heartbeat while a trial runs; a trial whose heartbeat stops (its worker was killed) is failed
by the next worker to start a trial and queued again with the same parameters (Optuna's
``RetryHeartbeatStaleTrialCallback``, formerly ``RetryFailedTrialCallback``). RDB storages do this natively;
the journal storage learns it here (:class:`HeartbeatJournalStorage`).

Budgets: ``n_trials`` trials for this command, shared by its worker processes through a counter (so J workers
run exactly ``n_trials`` between them, however long each trial takes); ``max_trials`` finished (complete or
pruned) trials in the whole study, across every worker on every host (Optuna's ``MaxTrialsCallback``, plus a
check before each trial starts that counts running trials too, so that workers do not overshoot); ``timeout``:
no trial starts after it (a running trial is finished).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import optuna
import torch as th
from optuna.exceptions import ExperimentalWarning, UpdateFinishedTrialError
from optuna.storages import BaseStorage, JournalStorage, RDBStorage
from optuna.storages._heartbeat import BaseHeartbeat  # the journal storage has no heartbeat of its own
from optuna.storages.journal import JournalFileBackend
from optuna.study import MaxTrialsCallback
from optuna.trial import FrozenTrial, TrialState

from sb3_trust.config import BadInput
from sb3_trust.tuning.objective import Objective, TrialFailed

try:  # Optuna >= 4.9 names it for what it does; the old name is a deprecated alias
    from optuna.storages import RetryHeartbeatStaleTrialCallback as RetryCallback
except ImportError:  # pragma: no cover - Optuna < 4.9
    from optuna.storages import RetryFailedTrialCallback as RetryCallback

JOURNAL_FILE = "study.journal"
HEARTBEAT_KEY = "heartbeat"
# a trial whose heartbeat is older than this many intervals is taken for dead
GRACE_INTERVALS = 3
# a killed worker's trial is retried at most this many times (then it stays failed)
MAX_RETRY = 2
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
PRUNERS = ("median", "halving", "none")
SAMPLERS = ("tpe", "random")


class HeartbeatJournalStorage(JournalStorage, BaseHeartbeat):
    """A journal storage whose running trials record a heartbeat (a system attribute holding the trial's id
    and the time), so that Optuna fails and retries the trials of killed workers as it does with RDB storages.

    A trial counts as stale only if it has a heartbeat of its own that is older than ``grace_period``; the id
    tells a trial's own heartbeat from the one a retried trial copies from the trial it retries.
    """

    def __init__(
        self,
        backend: JournalFileBackend,
        *,
        heartbeat_interval: int,
        grace_period: int,
        stale_trial_callback: Callable[[optuna.Study, FrozenTrial], None] | None,
    ) -> None:
        super().__init__(backend)
        self._heartbeat_interval = heartbeat_interval
        self._grace_period = grace_period
        self._stale_trial_callback = stale_trial_callback

    def record_heartbeat(self, trial_id: int) -> None:
        with contextlib.suppress(UpdateFinishedTrialError):  # another worker took it for dead and failed it
            self.set_trial_system_attr(trial_id, HEARTBEAT_KEY, [trial_id, time.time()])

    def _get_stale_trial_ids(self, study_id: int) -> list[int]:
        now = time.time()
        stale = []
        for trial in self.get_all_trials(study_id, deepcopy=False, states=(TrialState.RUNNING,)):
            beat = trial.system_attrs.get(HEARTBEAT_KEY)
            if isinstance(beat, list) and beat[0] == trial._trial_id and now - beat[1] > self._grace_period:
                stale.append(trial._trial_id)
        return stale

    def get_heartbeat_interval(self) -> int | None:
        return self._heartbeat_interval

    def get_heartbeat_stale_trial_callback(self) -> Callable[[optuna.Study, FrozenTrial], None] | None:
        return self._stale_trial_callback

    def get_failed_trial_callback(self) -> Callable[[optuna.Study, FrozenTrial], None] | None:
        return self._stale_trial_callback  # the name Optuna < 4.9 asks for


def open_storage(url: str, *, heartbeat_interval: int) -> BaseStorage:
    """An RDB storage for a URL (``postgresql://``, ``mysql://``, ``sqlite:///``), else a journal file path.

    :raises BadInput: if the URL is malformed, its driver is missing, or the database cannot be reached
    """
    grace_period = GRACE_INTERVALS * heartbeat_interval
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)  # heartbeats and the retry callback
        callback = RetryCallback(max_retry=MAX_RETRY)
        if "://" not in url:
            backend = JournalFileBackend(url)
            return HeartbeatJournalStorage(
                backend,
                heartbeat_interval=heartbeat_interval,
                grace_period=grace_period,
                stale_trial_callback=callback,
            )
        try:
            return RDBStorage(
                url,
                heartbeat_interval=heartbeat_interval,
                grace_period=grace_period,
                **_stale_callback_argument(callback),
            )
        except Exception as error:  # SQLAlchemy's errors and a missing driver: say which, in one line
            message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise BadInput(f"cannot open storage {_redacted(url)}: {message}") from error


def _stale_callback_argument(callback: Any) -> dict[str, Any]:
    import inspect

    names = inspect.signature(RDBStorage.__init__).parameters
    key = "heartbeat_stale_trial_callback" if "heartbeat_stale_trial_callback" in names else "failed_trial_callback"
    return {key: callback}


def _redacted(url: str) -> str:
    """The URL without its password."""
    scheme, sep, rest = url.partition("://")
    credentials, at, host = rest.rpartition("@")
    if not at or ":" not in credentials:
        return url
    return f"{scheme}{sep}{credentials.split(':', 1)[0]}:***@{host}"


def make_sampler(name: str, *, n_startup_trials: int, seed: int | None) -> optuna.samplers.BaseSampler:
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)  # constant_liar
        # constant liar: running trials count as bad, so parallel workers do not all propose the same point
        return optuna.samplers.TPESampler(n_startup_trials=n_startup_trials, seed=seed, constant_liar=True)


def make_pruner(name: str, *, n_startup_trials: int, n_evaluations: int) -> optuna.pruners.BasePruner:
    if name == "median":
        # as RL Zoo: no pruning before n_startup_trials trials have finished, nor in the first third of a trial
        return optuna.pruners.MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_evaluations // 3)
    if name == "halving":
        return optuna.pruners.SuccessiveHalvingPruner()
    return optuna.pruners.NopPruner()


@dataclass(frozen=True, kw_only=True)
class StudySpec:
    """How a worker opens the study and what it runs; pickled to worker processes."""

    storage_url: str
    study_name: str
    objective: Objective
    sampler: str = "tpe"
    pruner: str = "median"
    n_startup_trials: int = 5
    seed: int = 0
    heartbeat_interval: int = 60
    max_trials: int | None = None
    deadline: float | None = None
    """``time.time()`` after which no trial starts."""
    n_previous_trials: int = 0
    """Trials the study held when this command started: mixed into the samplers' seeds, so that a resumed
    study (or a second worker) does not draw the same points again."""

    def load(self, *, worker: int = 0) -> optuna.Study:
        sampler_seed = int(np.random.SeedSequence([self.seed, worker, self.n_previous_trials]).generate_state(1)[0])
        return optuna.load_study(
            study_name=self.study_name,
            storage=open_storage(self.storage_url, heartbeat_interval=self.heartbeat_interval),
            sampler=make_sampler(self.sampler, n_startup_trials=self.n_startup_trials, seed=sampler_seed),
            pruner=make_pruner(
                self.pruner, n_startup_trials=self.n_startup_trials, n_evaluations=self.objective.n_evaluations
            ),
        )


class Tickets(Protocol):
    """This command's remaining trials, shared by its workers."""

    def take(self) -> bool: ...


class LocalTickets:
    """The trial budget of a single in-process worker."""

    def __init__(self, count: int) -> None:
        self.count = count

    def take(self) -> bool:
        if self.count <= 0:
            return False
        self.count -= 1
        return True


class SharedTickets:
    """The trial budget shared by worker processes (a locked counter in shared memory)."""

    def __init__(self, count: int, context: Any) -> None:
        self.value = context.Value("i", count)

    def take(self) -> bool:
        with self.value.get_lock():
            if self.value.value <= 0:
                return False
            self.value.value -= 1
            return True


def create_or_load(
    spec: StudySpec, *, user_attrs: Mapping[str, Any], check: Mapping[str, Any]
) -> tuple[optuna.Study, bool]:
    """Create the study (recording ``user_attrs``) or load it, checking that it was made for the same
    objective (``check``: names and values that must agree).

    :return: the study, and whether this call created it
    :raises BadInput: if an existing study of that name was made for another objective
    """
    storage = open_storage(spec.storage_url, heartbeat_interval=spec.heartbeat_interval)
    try:
        optuna.create_study(storage=storage, study_name=spec.study_name, direction="maximize")
        created = True
    except optuna.exceptions.DuplicatedStudyError:
        created = False
    study = spec.load()
    if created:
        for key, value in user_attrs.items():
            study.set_user_attr(key, value)
        return study, True
    if study.direction != optuna.study.StudyDirection.MAXIMIZE:
        raise BadInput(f"study {spec.study_name!r} minimizes; sb3-trust's studies maximize the return")
    recorded = study.user_attrs
    for key, value in check.items():
        if key in recorded and recorded[key] != value:
            raise BadInput(
                f"study {spec.study_name!r} in this storage was made with {key}={recorded[key]!r}, not {value!r}; "
                "pass another --study-name or --output"
            )
    return study, False


def run_worker(
    spec: StudySpec,
    tickets: Tickets,
    *,
    worker: int = 0,
    on_trial_end: Callable[[optuna.Study, FrozenTrial], None] | None = None,
) -> None:
    """Run trials of the study until this command's budget, the study's ``max_trials`` or the deadline is spent."""
    th.set_num_threads(1)  # the networks are small: one thread per worker is faster than several fighting
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = spec.load(worker=worker)
    callbacks: list[Callable[[optuna.Study, FrozenTrial], None]] = []
    if spec.max_trials is not None:
        callbacks.append(MaxTrialsCallback(spec.max_trials, states=FINISHED))
    if on_trial_end is not None:
        callbacks.append(on_trial_end)
    while not _study_is_full(study, spec.max_trials) and not _past(spec.deadline) and tickets.take():
        study.optimize(spec.objective, n_trials=1, catch=(TrialFailed,), callbacks=callbacks)


def _study_is_full(study: optuna.Study, max_trials: int | None) -> bool:
    """Whether finished and running trials together reach ``max_trials`` (a running trial will finish)."""
    if max_trials is None:
        return False
    return len(study.get_trials(deepcopy=False, states=(*FINISHED, TrialState.RUNNING))) >= max_trials


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.time() >= deadline


def _worker_process(spec: StudySpec, tickets: SharedTickets, worker: int) -> None:
    """Entry point of a worker process."""
    warnings.simplefilter("ignore", ExperimentalWarning)
    run_worker(spec, tickets, worker=worker)


def run_workers(
    spec: StudySpec, *, n_trials: int, n_jobs: int, on_progress: Callable[[], None] | None = None
) -> list[int]:
    """Run the command's ``n_trials`` trials in ``n_jobs`` worker processes (spawned: no forked torch state).

    :param on_progress: called about once a second while the workers run (to refresh a progress bar)
    :return: the workers' exit codes
    """
    context = multiprocessing.get_context("spawn")
    tickets = SharedTickets(n_trials, context)
    processes = [
        context.Process(target=_worker_process, args=(spec, tickets, worker), name=f"sb3-trust-tune-{worker}")
        for worker in range(n_jobs)
    ]
    for process in processes:
        process.start()
    try:
        while any(process.is_alive() for process in processes):
            for process in processes:
                process.join(timeout=1.0 / n_jobs)
            if on_progress is not None:
                on_progress()
    except BaseException:
        for process in processes:  # the workers are ours: take them down with us
            if process.is_alive():
                process.terminate()
        for process in processes:
            process.join()
        raise
    return [int(process.exitcode or 0) for process in processes]


__all__ = [
    "JOURNAL_FILE",
    "PRUNERS",
    "SAMPLERS",
    "HeartbeatJournalStorage",
    "StudySpec",
    "create_or_load",
    "make_pruner",
    "make_sampler",
    "open_storage",
    "run_worker",
    "run_workers",
]
