"""Studies: storage, creating or resuming, and the worker processes that run the trials.

Storage: by default an Optuna journal file in the output folder (``study.journal``), so the same command again
resumes the study, and ``optuna-dashboard DIR/study.journal`` shows it; any Optuna RDB URL
(``postgresql://...``, ``sqlite:///...``) lets workers on many machines share one study. That shared storage is
the distributed engine: every worker, here or on another host, is just ``sb3-trust tune`` with the same
``--storage`` and ``--study-name``.

Workers record a heartbeat while a trial runs; a trial whose heartbeat stops (its worker was killed) is failed
by the next worker to start a trial and queued again with the same parameters (Optuna's
``RetryHeartbeatStaleTrialCallback``, formerly ``RetryFailedTrialCallback``). RDB storages do this natively;
the journal storage learns it here (:class:`HeartbeatJournalStorage`). A command's worker processes have a
supervisor (the command itself) that also waits for the trial of a worker that died to go stale, so that it is
retried within the command even when no other trial starts, and starts a worker in the dead one's place; the
workers end with the command, even when it is killed with ``kill -9`` (then the same command again resumes the
study and retries their trials).

Budgets: ``n_trials`` trials for this command, handed to its worker processes one ticket per trial (so J
workers run exactly ``n_trials`` between them, however long each trial takes; the ticket of a trial whose worker
died goes to its retry); ``max_trials`` finished (complete or pruned) trials in the whole study, across every
worker on every host (a check before each trial starts that counts running trials too, and waits while they fill
the budget, so that a failing one does not leave the study short; and a check after the trial is created, which
closes it unrun if trials started before it, by number, already fill the budget, so that workers that looked at
the study at the same moment do not overshoot); ``timeout``: no trial starts after it (a running trial is finished).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import random
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any, Protocol

import numpy as np
import optuna
import torch as th
from optuna.exceptions import ExperimentalWarning, StorageInternalError, UpdateFinishedTrialError
from optuna.storages import BaseStorage, JournalStorage, RDBStorage

# the journal storage has no heartbeat of its own; the worker loop runs Optuna's heartbeat thread itself
from optuna.storages._heartbeat import BaseHeartbeat, get_heartbeat_thread
from optuna.storages.journal import JournalFileBackend
from optuna.trial import FrozenTrial, TrialState
from sqlalchemy.exc import IntegrityError, ProgrammingError
from threadpoolctl import threadpool_limits

from sb3_trust.common.messages import first_line
from sb3_trust.config import BadInput
from sb3_trust.tuning.objective import Objective, TrialFailed

try:  # Optuna >= 4.9 names it for what it does; the old name is a deprecated alias
    from optuna.storages import RetryHeartbeatStaleTrialCallback as RetryCallback
except ImportError:  # pragma: no cover - Optuna < 4.9
    from optuna.storages import RetryFailedTrialCallback as RetryCallback

JOURNAL_FILE = "study.journal"
HEARTBEAT_KEY = "heartbeat"
# what a study made before an objective setting existed was made with (it records none)
RECORDED_BEFORE = {"objective": "best", "same_seeds": False}
# a trial whose heartbeat is older than this many intervals is taken for dead
GRACE_INTERVALS = 3
# a killed worker's trial is retried at most this many times (then it stays failed)
MAX_RETRY = 2
# attempts at opening an RDB storage whose tables other workers are creating at the same moment
RDB_ATTEMPTS = 5
# how often a worker waiting for the running trials (max_trials) looks at the study again
WAIT_SECONDS = 1.0
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
# a worker process's messages to its supervisor: a ticket request, a ticket given back, and (_STARTED, trial id)
_TICKET, _RETURNED, _STARTED = "ticket", "returned", "started"
PROG = "sb3-trust tune"
PRUNERS = ("median", "halving", "hyperband", "none")
SAMPLERS = ("tpe", "multivariate-tpe", "random")
DEFAULT_SAMPLER, DEFAULT_PRUNER = "tpe", "median"


class HeartbeatJournalStorage(JournalStorage, BaseHeartbeat):
    """A journal storage whose running trials record a heartbeat (a system attribute holding the trial's id
    and the time), so that Optuna fails and retries the trials of killed workers as it does with RDB storages.

    A trial counts as stale once its own heartbeat is older than ``grace_period``; the id tells a trial's own
    heartbeat from the one a retried trial copies from the trial it retries. A trial without a heartbeat of its
    own counts from its start (its worker died before the first beat, which comes as the trial starts).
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
            if isinstance(beat, list) and beat[0] == trial._trial_id:
                last = float(beat[1])
            elif trial.datetime_start is not None:
                last = trial.datetime_start.timestamp()
            else:
                continue
            if now - last > self._grace_period:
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
        for attempt in range(1, RDB_ATTEMPTS + 1):
            try:
                return RDBStorage(
                    _with_installed_driver(url),
                    heartbeat_interval=heartbeat_interval,
                    grace_period=grace_period,
                    **_stale_callback_argument(callback),
                )
            except (IntegrityError, ProgrammingError, StorageInternalError) as error:
                # workers that open a new database at once all create Optuna's tables and first rows: one wins,
                # the others collide (duplicate key in pg_type, table exists); opened again, all is in place
                if attempt == RDB_ATTEMPTS:
                    raise BadInput(f"cannot open storage {_redacted(url)}: {first_line(error)}") from error
                time.sleep(random.uniform(0.1, 0.5) * attempt)
            except Exception as error:  # SQLAlchemy's errors and a missing driver: say which, in one line
                raise BadInput(f"cannot open storage {_redacted(url)}: {first_line(error)}") from error
    raise AssertionError("unreachable")  # pragma: no cover


def _with_installed_driver(url: str) -> str:
    """``postgresql://`` through whichever PostgreSQL driver is installed: SQLAlchemy 2.1 made psycopg (3) the
    default, while 2.0 and our ``postgres`` extra use psycopg2."""
    import importlib.util

    import sqlalchemy

    scheme, _, rest = url.partition("://")
    if scheme != "postgresql":
        return url
    default = sqlalchemy.engine.make_url(url).get_dialect().driver
    if importlib.util.find_spec(default) is not None:
        return url
    installed = [driver for driver in ("psycopg2", "psycopg") if importlib.util.find_spec(driver) is not None]
    return f"postgresql+{installed[0]}://{rest}" if installed else url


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
    """``tpe`` (independent TPE), ``multivariate-tpe`` (one joint model of the dimensions, grouped by which
    conditional ones a trial has) or ``random``."""
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    multivariate = name == "multivariate-tpe"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)  # constant_liar, multivariate, group
        # constant liar: running trials count as bad, so parallel workers do not all propose the same point
        return optuna.samplers.TPESampler(
            n_startup_trials=n_startup_trials,
            seed=seed,
            constant_liar=True,
            multivariate=multivariate,
            group=multivariate,  # gSDE's sde_sample_freq exists only in trials with use_sde
        )


def make_pruner(name: str, *, n_startup_trials: int, n_evaluations: int) -> optuna.pruners.BasePruner:
    """``median``, ``halving`` (successive halving) or ``hyperband`` over a trial's ``n_evaluations``, or ``none``."""
    if name == "median":
        # as RL Zoo: no pruning before n_startup_trials trials have finished, nor in the first third of a trial
        return optuna.pruners.MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_evaluations // 3)
    if name == "halving":
        # rungs after the 2nd, 4th (and 10th) evaluation (steps count from 0): the best third goes on
        return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=3, min_early_stopping_rate=0)
    if name == "hyperband":
        return optuna.pruners.HyperbandPruner(min_resource=1, max_resource=n_evaluations, reduction_factor=3)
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
    """This command's remaining trials, shared by its workers: one ticket per trial."""

    def take(self) -> bool:
        """Take the ticket of the next trial; ``False`` once the command's trials are handed out."""
        ...

    def started(self, trial_id: int) -> None:
        """Say which trial the last ticket went to (its storage id)."""
        ...

    def give_back(self) -> None:
        """Return the last ticket: its trial did not count (over ``max_trials``, or taken over by another worker)."""
        ...


class LocalTickets:
    """The trial budget of a single in-process worker."""

    def __init__(self, count: int) -> None:
        self.count = count

    def take(self) -> bool:
        if self.count <= 0:
            return False
        self.count -= 1
        return True

    def started(self, trial_id: int) -> None:
        pass

    def give_back(self) -> None:
        self.count += 1


class _PipeTickets:
    """A worker process's side of :class:`_Supervisor`: it asks for each trial's ticket and says which trial
    it runs, over its own pipe (no lock shared between processes, which a killed worker could leave held)."""

    def __init__(self, connection: Connection) -> None:
        self.connection = connection

    def take(self) -> bool:
        try:
            self.connection.send(_TICKET)
            return bool(self.connection.recv())
        except (EOFError, OSError):  # the supervisor is gone: stop
            return False

    def started(self, trial_id: int) -> None:
        with contextlib.suppress(OSError):
            self.connection.send((_STARTED, trial_id))

    def give_back(self) -> None:
        with contextlib.suppress(OSError):
            self.connection.send(_RETURNED)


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
    recorded = {**RECORDED_BEFORE, **study.user_attrs}
    for key, value in check.items():
        if key in recorded and recorded[key] != value and key == "search_space":
            raise BadInput(
                f"study {spec.study_name!r} in this storage searches another space (another --search, --fixed, "
                "n_envs, action space or base); pass another --study-name or --output"
            )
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
    # the networks are small: one thread per worker (torch's, and NumPy's BLAS, which the rollouts' NumPy actor
    # calls) is faster than several fighting over the cores
    th.set_num_threads(1)
    threadpool_limits(limits=1, user_api="blas")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = spec.load(worker=worker)
    while not _past(spec.deadline):
        room = _room(study, spec.max_trials)
        if room == "full":
            break
        if room == "wait":  # the running trials fill max_trials, but one may yet fail (or its worker die)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExperimentalWarning)
                optuna.storages.fail_stale_trials(study)
            time.sleep(WAIT_SECONDS)
            continue
        if not tickets.take():
            break
        trial = run_trial(study, spec, tickets)
        if trial is not None and on_trial_end is not None:
            on_trial_end(study, trial)


def run_trial(study: optuna.Study, spec: StudySpec, tickets: Tickets) -> FrozenTrial | None:
    """One trial, asked and told here rather than in ``study.optimize``, for the two cases Optuna's loop gets wrong
    with many workers:

    - another worker started a trial between this one's look at ``max_trials`` and its own ask: the new trial is
      over budget, so it is closed at once as failed with ``fail_reason`` ``not run: ...`` and the ticket goes back
      (``max_trials`` counts the trials that started before it, by number, which every worker sees alike);
    - the trial was failed by another worker while it ran (its heartbeat starved: the process was stopped or
      starved of CPU for three intervals) and queued again: its result is dropped with one line on stderr, not
      Optuna's traceback, and the ticket goes back for the retry.

    :return: the finished trial, or ``None`` if it did not count (over budget, or taken over)
    """
    storage = study._storage
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)  # what study.optimize does before each trial
    with warnings.catch_warnings():
        # Optuna warns that heartbeats are meant for study.optimize: this loop runs the heartbeat thread itself
        warnings.filterwarnings("ignore", message="Heartbeat of storage", category=UserWarning)
        trial = study.ask()
    if spec.max_trials is not None and _n_before(study, trial.number) >= spec.max_trials:
        trial.set_user_attr("fail_reason", f"not run: --max-trials {spec.max_trials} reached by trials started before")
        study.tell(trial, state=TrialState.FAIL)
        tickets.give_back()
        return None
    value: float | None = None
    state = TrialState.COMPLETE
    with get_heartbeat_thread(trial._trial_id, storage):
        # one heartbeat before the supervisor hears of the trial, so that a trial it waits for can go stale
        # (the heartbeat thread records its first beat concurrently with this)
        if isinstance(storage, BaseHeartbeat) and storage.get_heartbeat_interval() is not None:
            storage.record_heartbeat(trial._trial_id)
        tickets.started(trial._trial_id)
        try:
            value = spec.objective(trial)
        except optuna.TrialPruned:
            state = TrialState.PRUNED
        except TrialFailed:
            state = TrialState.FAIL
        except UpdateFinishedTrialError:
            state = TrialState.FAIL  # the storage says who finished it: checked below
        except BaseException:  # Ctrl-C, SIGTERM: the trial fails, as in Optuna's loop, and the worker stops
            with contextlib.suppress(UpdateFinishedTrialError):
                study.tell(trial, state=TrialState.FAIL)
            raise
    try:
        if storage.get_trial(trial._trial_id).state != TrialState.RUNNING:
            raise UpdateFinishedTrialError(trial.number)
        if state == TrialState.COMPLETE:
            study.tell(trial, value)
        else:
            study.tell(trial, state=state)
    except UpdateFinishedTrialError:
        print(
            f"{PROG}: note: trial {trial.number} was failed by another worker while this one ran it (no heartbeat "
            f"for {GRACE_INTERVALS} intervals: the process was stopped or starved); its result is dropped and its "
            "retry runs it again",
            file=sys.stderr,
        )
        tickets.give_back()
        return None
    return storage.get_trial(trial._trial_id)


def _n_before(study: optuna.Study, number: int) -> int:
    """Trials numbered below ``number`` that count towards ``max_trials``: finished, running, or queued."""
    states = (*FINISHED, TrialState.RUNNING, TrialState.WAITING)
    return sum(trial.number < number for trial in study.get_trials(deepcopy=False, states=states))


def _room(study: optuna.Study, max_trials: int | None) -> str:
    """``full`` once ``max_trials`` trials are finished; ``wait`` while finished and running trials together
    reach it (a worker that stopped then could leave the study short, should a running trial fail); else
    ``open``."""
    if max_trials is None:
        return "open"
    trials = study.get_trials(deepcopy=False, states=(*FINISHED, TrialState.RUNNING))
    n_finished = sum(trial.state != TrialState.RUNNING for trial in trials)
    return "full" if n_finished >= max_trials else "wait" if len(trials) >= max_trials else "open"


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.time() >= deadline


def _worker_process(spec: StudySpec, connection: Connection, worker: int) -> None:
    """Entry point of a worker process."""
    warnings.simplefilter("ignore", ExperimentalWarning)
    _exit_with_parent()
    run_worker(spec, _PipeTickets(connection), worker=worker)


def _exit_with_parent() -> None:
    """End this process as soon as its parent dies, even by ``kill -9``: the command's workers do not outlive
    it (their running trials go stale and are retried when the study is resumed)."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="sb3-trust-parent-watch", daemon=True).start()


@dataclass(frozen=True, kw_only=True)
class WorkersOutcome:
    """What :func:`run_workers`'s processes did."""

    exit_codes: list[int]
    """Every worker process's, replacements included (negative: killed by that signal)."""
    crashes: list[int]
    """Exit codes of workers that died outside a trial (a bug, or a storage that went away)."""
    notes: list[str]
    """One line per worker that died in a trial: which trial, and what became of it."""


def run_workers(
    spec: StudySpec, *, n_trials: int, n_jobs: int, on_progress: Callable[[], None] | None = None
) -> WorkersOutcome:
    """Run the command's ``n_trials`` trials in ``n_jobs`` worker processes (spawned: no forked torch state).

    A worker that dies in a trial (``kill -9``, the OOM killer) is replaced; its trial is failed through its
    heartbeat and queued again with the same parameters (Optuna's retry callback, at most ``MAX_RETRY``
    times), and its ticket handed out again, so that the command still runs ``n_trials`` trials.

    :param on_progress: called about once a second while the workers run (to refresh a progress bar)
    """
    supervisor = _Supervisor(spec, n_trials=n_trials, n_jobs=n_jobs)
    try:
        supervisor.run(on_progress)
    except BaseException:
        supervisor.terminate()  # the workers are ours: take them down with us
        raise
    return WorkersOutcome(exit_codes=supervisor.exit_codes, crashes=supervisor.crashes, notes=supervisor.notes)


@dataclass(eq=False)
class _WorkerProcess:
    index: int
    process: BaseProcess
    connection: Connection
    holds_ticket: bool = False
    """Whether it was given a ticket and that trial is not over."""
    trial_id: int | None = None
    """The storage id of the trial its ticket went to."""
    denied: bool = False
    """Whether its last ticket request was refused (the command's trials were all handed out)."""


class _Supervisor:
    """Hands the command's trial tickets to its worker processes one at a time, over a pipe per worker, and
    knows which trial each ticket went to. When a worker dies in a trial, the supervisor waits for the trial's
    heartbeat to go stale, fails it (Optuna's ``fail_stale_trials``, which queues the retry), and hands its
    ticket out again: to a worker that asks for one, or to a new worker in the dead one's place. A worker that
    asks while a dead worker's trial is pending waits for the answer rather than being sent away."""

    def __init__(self, spec: StudySpec, *, n_trials: int, n_jobs: int) -> None:
        self.spec = spec
        self.n_jobs = n_jobs
        self.remaining = n_trials
        self.context = multiprocessing.get_context("spawn")
        self.workers: list[_WorkerProcess] = []
        self.waiting: list[_WorkerProcess] = []
        """Workers waiting for the answer to their ticket request."""
        self.orphans: list[_WorkerProcess] = []
        """Dead workers whose trial still runs in the storage: waiting for its heartbeat to go stale."""
        self.n_started = 0
        self.closed = False
        """No new workers: a worker stopped for the study's ``max_trials`` or the deadline, or one crashed."""
        self.exit_codes: list[int] = []
        self.crashes: list[int] = []
        self.notes: list[str] = []
        self._study: optuna.Study | None = None

    def run(self, on_progress: Callable[[], None] | None) -> None:
        self._top_up()
        last_progress = last_check = time.monotonic()
        while self.workers or self.orphans:
            handles = [handle for worker in self.workers for handle in (worker.connection, worker.process.sentinel)]
            ready = multiprocessing.connection.wait(handles, timeout=1.0)
            for worker in list(self.workers):
                if worker.connection in ready:
                    with contextlib.suppress(EOFError, OSError):  # if it died, its sentinel says so
                        self._take_message(worker, worker.connection.recv())
                if worker.process.sentinel in ready:
                    self._reap(worker)
            now = time.monotonic()
            if (self.orphans or self._stalled_candidates()) and now - last_check >= 1.0:
                self._resolve_orphans()
                self._resolve_stalled()
                last_check = now
            self._hand_out()
            self._top_up()
            if on_progress is not None and now - last_progress >= 1.0:
                on_progress()
                last_progress = now

    def terminate(self) -> None:
        for worker in self.workers:
            if worker.process.is_alive():
                worker.process.terminate()
        for worker in self.workers:
            worker.process.join()

    def _take_message(self, worker: _WorkerProcess, message: Any) -> None:
        if message == _TICKET:
            worker.holds_ticket, worker.trial_id = False, None  # its previous trial, if any, is over
            if worker.process.is_alive():
                self.waiting.append(worker)
        elif message == _RETURNED:
            self.remaining += worker.holds_ticket
            worker.holds_ticket, worker.trial_id = False, None
        else:
            _, worker.trial_id = message

    def _hand_out(self) -> None:
        """Answer the ticket requests: yes while tickets remain; no once none can come back (no dead worker's
        trial pending, and no live worker in a trial, whose heartbeat may yet starve)."""
        while self.waiting and (self.remaining > 0 or not (self.orphans or self._holders())):
            worker = self.waiting.pop(0)
            worker.holds_ticket = self.remaining > 0
            worker.denied = not worker.holds_ticket
            self.remaining -= worker.holds_ticket
            with contextlib.suppress(OSError):  # it died meanwhile: its sentinel says so
                worker.connection.send(worker.holds_ticket)

    def _top_up(self) -> None:
        """Start workers for the tickets that no worker without a trial (starting, or asking) will take."""
        while (
            not self.closed
            and len(self.workers) < self.n_jobs
            and sum(not worker.holds_ticket for worker in self.workers) < self.remaining
        ):
            parent_end, child_end = self.context.Pipe()
            index = self.n_started  # a new index for a replacement: its sampler draws new points
            process = self.context.Process(
                target=_worker_process, args=(self.spec, child_end, index), name=f"sb3-trust-tune-{index}"
            )
            process.start()
            child_end.close()
            self.workers.append(_WorkerProcess(index=index, process=process, connection=parent_end))
            self.n_started += 1

    def _reap(self, worker: _WorkerProcess) -> None:
        worker.process.join()
        self.workers.remove(worker)
        with contextlib.suppress(EOFError, OSError):
            while worker.connection.poll():  # what it said before it died
                self._take_message(worker, worker.connection.recv())
        worker.connection.close()
        if worker in self.waiting:
            self.waiting.remove(worker)
        code = int(worker.process.exitcode or 0)
        self.exit_codes.append(code)
        if code == 0:
            self.closed |= not worker.denied  # it stopped for max_trials or the deadline: so would a new one
        elif worker.holds_ticket and worker.trial_id is not None:
            self.orphans.append(worker)
        else:
            self.crashes.append(code)
            self.closed = True  # not in a trial: nothing says that a new worker would fare better
            self.remaining += worker.holds_ticket

    def _holders(self) -> list[_WorkerProcess]:
        """Live workers that hold a ticket (in a trial, or about to start one)."""
        return [worker for worker in self.workers if worker.holds_ticket and worker.process.is_alive()]

    def _stalled_candidates(self) -> list[_WorkerProcess]:
        """With every ticket out and a worker waiting for one: the live workers in a trial, any of which may have
        stopped beating (stopped, starved of CPU, swapped out) so that its trial goes stale and needs a retry."""
        if not self.waiting or self.remaining > 0:
            return []
        return [worker for worker in self._holders() if worker.trial_id is not None]

    def _resolve_stalled(self) -> None:
        """Fail the stale trials of live workers and give their tickets to the retries: the worker that was
        running one finds, when it goes on, that its trial was taken over, and gives back a ticket it no longer
        holds."""
        candidates = self._stalled_candidates()
        if not candidates:
            return
        study = self._load_study()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        for worker in candidates:
            assert worker.trial_id is not None
            trial = study._storage.get_trial(worker.trial_id)
            if trial.state != TrialState.FAIL or "fail_reason" in trial.user_attrs:
                continue  # running, or ended by the worker itself (it will ask for its next ticket)
            worker.holds_ticket, worker.trial_id = False, None
            if len(trial.system_attrs.get("retry_history", [])) < MAX_RETRY:
                self.remaining += 1  # the retry takes the ticket

    def _load_study(self) -> optuna.Study:
        if self._study is None:
            self._study = self.spec.load()
        return self._study

    def _resolve_orphans(self) -> None:
        if not self.orphans:
            return
        self._study = self._load_study()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            optuna.storages.fail_stale_trials(self._study)  # what any worker does before its next trial
        for worker in list(self.orphans):
            assert worker.trial_id is not None
            trial = self._study._storage.get_trial(worker.trial_id)
            if trial.state == TrialState.RUNNING:
                continue
            self.orphans.remove(worker)
            how = _death(int(worker.process.exitcode or 0))
            died = f"worker process {worker.process.pid} {how} in trial {trial.number}"
            if trial.state != TrialState.FAIL or "fail_reason" in trial.user_attrs:
                self.notes.append(f"{died} after it had ended ({trial.state.name.lower()})")
            elif len(trial.system_attrs.get("retry_history", [])) < MAX_RETRY:
                self.remaining += 1  # the retry takes the ticket
                self.notes.append(f"{died}: failed through its heartbeat and queued again with the same parameters")
            else:
                self.notes.append(f"{died}: failed through its heartbeat, retried {MAX_RETRY} times already")


def _death(exit_code: int) -> str:
    if exit_code < 0:
        with contextlib.suppress(ValueError):
            return f"was killed by {signal.Signals(-exit_code).name}"
    return f"exited with status {exit_code}"


__all__ = [
    "DEFAULT_PRUNER",
    "DEFAULT_SAMPLER",
    "JOURNAL_FILE",
    "PRUNERS",
    "SAMPLERS",
    "HeartbeatJournalStorage",
    "StudySpec",
    "WorkersOutcome",
    "create_or_load",
    "make_pruner",
    "make_sampler",
    "open_storage",
    "run_trial",
    "run_worker",
    "run_workers",
]
