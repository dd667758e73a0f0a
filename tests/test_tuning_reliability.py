"""The tuner under real faults, on the journal file and on PostgreSQL: a worker process killed with ``kill -9``
in a trial, the command itself killed, four workers of one command and four commands (hosts) on one storage,
bad storage URLs.

Each case runs ``sb3-trust tune`` in subprocesses, as a user does, with tiny CartPole trials (512 steps: under a
second on an idle core, 20 s with four workers on two loaded cores) and a 1 s heartbeat (a trial silent for 3 s
is stale). What is asserted is the study's bookkeeping: exactly the requested number of complete trials, every
trial number 0..N-1 once, a killed worker's trial failed (without a ``fail_reason`` of its own: its heartbeat
stopped) and retried once with the same parameters and seeds (Optuna's ``failed_trial`` and ``retry_history``).
Nothing waits a fixed time: every wait polls for what it waits for, with a timeout.

PostgreSQL: ``SB3_TRUST_TEST_POSTGRES_URL`` names a server whose user may create databases (``.ci/postgres``
starts one on 127.0.0.1 and prints it); every test gets a database of its own, dropped afterwards. Without the
variable these tests skip, unless ``SB3_TRUST_REQUIRE_POSTGRES=1`` (set by ``.ci/run``): then they fail.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import optuna
import pytest
import sqlalchemy
from optuna.trial import FrozenTrial, TrialState

from sb3_trust.tuning.cli import main
from sb3_trust.tuning.objective import trial_seeds
from sb3_trust.tuning.study import GRACE_INTERVALS, HEARTBEAT_KEY, open_storage

POSTGRES_URL = os.environ.get("SB3_TRUST_TEST_POSTGRES_URL")
REQUIRE_POSTGRES = os.environ.get("SB3_TRUST_REQUIRE_POSTGRES") == "1"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
HEARTBEAT = 1  # seconds between heartbeats; stale after GRACE_INTERVALS (3) of them
STUDY = "reliability"
# 2 evaluations of 2 episodes over 512 steps (4 rollouts of 128), a 16-unit network; no pruning, so that every
# trial that is not killed completes
CARTPOLE = [
    "--algo", "ppo", "--env", "CartPole-v1", "--preset", "default", "--n-timesteps", "512",
    "--n-evaluations", "2", "--n-eval-episodes", "2", "--pruner", "none", "--no-progress-bar",
    "--heartbeat-interval", str(HEARTBEAT), "--study-name", STUDY, "--device", "cpu",
    "-p", "n_steps=128", "policy_kwargs=dict(net_arch=[16])",
]  # fmt: skip
TIMEOUT = 300  # seconds for one command; they take 20..80 s on this loaded 2-core machine


# --- storages ---------------------------------------------------------------------------------------------


@pytest.fixture
def postgres_url() -> Iterator[str]:
    """A database of its own on the test server (``postgresql://`` with no driver named, as a user writes it)."""
    if not POSTGRES_URL:
        reason = "SB3_TRUST_TEST_POSTGRES_URL is not set (.ci/postgres starts a server on 127.0.0.1 and prints it)"
        if REQUIRE_POSTGRES:
            pytest.fail(f"SB3_TRUST_REQUIRE_POSTGRES=1 but {reason}")
        pytest.skip(reason)
    import psycopg2

    url = sqlalchemy.engine.make_url(POSTGRES_URL)
    try:
        server = psycopg2.connect(
            host=url.host, port=url.port, user=url.username, password=url.password, dbname=url.database,
            connect_timeout=10,
        )  # fmt: skip
    except psycopg2.OperationalError as error:
        pytest.fail(f"SB3_TRUST_TEST_POSTGRES_URL is set but the server does not answer: {error}")
    server.autocommit = True
    database = f"sb3trust_test_{uuid.uuid4().hex[:12]}"
    with server.cursor() as cursor:
        cursor.execute(f"CREATE DATABASE {database}")
    try:
        yield url.set(database=database).render_as_string(hide_password=False)
    finally:
        with server.cursor() as cursor:
            cursor.execute(f"DROP DATABASE {database} WITH (FORCE)")  # the commands' connections too
        server.close()


@pytest.fixture(params=["journal", "postgresql"])
def storage_url(request, tmp_path) -> str:
    if request.param == "journal":
        return str(tmp_path / "study.journal")
    return str(request.getfixturevalue("postgres_url"))


class Study:
    """The study as the tests see it, read fresh from the storage."""

    def __init__(self, url: str) -> None:
        self.storage = open_storage(url, heartbeat_interval=HEARTBEAT)
        # the journal's write lock (Optuna's symlink next to the file), or None for a database
        self.lock = None if "://" in url else Path(url + ".lock")

    def trials(self) -> list[FrozenTrial]:
        try:
            return optuna.load_study(study_name=STUDY, storage=self.storage).get_trials()
        except KeyError:  # not created yet
            return []

    def write_locked(self) -> bool:
        return self.lock is not None and self.lock.is_symlink()


# --- commands ---------------------------------------------------------------------------------------------


STARTED: list[subprocess.Popen[str]] = []
STOPPED: list[int] = []


@pytest.fixture(autouse=True)
def _no_command_left_behind() -> Iterator[None]:
    """A test that fails half-way kills the commands it started, and lets a worker it stopped go on (to see
    that its command is gone and end)."""
    yield
    while STARTED:
        process = STARTED.pop()
        if process.poll() is None:
            process.kill()
            process.wait()
    while STOPPED:
        with contextlib.suppress(ProcessLookupError):
            os.kill(STOPPED.pop(), signal.SIGCONT)


def start(folder: Path, *args: str) -> subprocess.Popen[str]:
    """``sb3-trust tune ...`` in the background, its output in ``folder/log.txt``."""
    folder.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "sb3_trust.cli", "tune", *CARTPOLE, "--output", str(folder), *args]
    with (folder / "log.txt").open("w") as log:
        STARTED.append(subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, text=True, env=ENV))
    return STARTED[-1]


def finish(process: subprocess.Popen[str], folder: Path) -> str:
    """Wait for a command; its output, asserting that it succeeded."""
    try:
        process.wait(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    output = (folder / "log.txt").read_text()
    assert process.returncode == 0, output
    return output


def wait_for(condition: Callable[[], Any], what: str, timeout: float = TIMEOUT) -> Any:
    """Poll ``condition`` until it returns something true (no fixed sleeps: the machine's speed varies)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def worker_pid(trial: FrozenTrial) -> int | None:
    """The pid of the process running ``trial`` on this host (the objective records ``host:pid``)."""
    host, _, pid = str(trial.user_attrs.get("worker", "")).rpartition(":")
    return int(pid) if host == socket.gethostname() else None


def parent_pid(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None


def worker_processes(pid: int) -> set[int]:
    """The worker processes of the command whose pid is ``pid`` (multiprocessing's spawned children, not its
    resource tracker)."""
    workers = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and parent_pid(int(entry.name)) == pid:
            with contextlib.suppress(FileNotFoundError, ProcessLookupError):
                if b"spawn_main" in (entry / "cmdline").read_bytes():
                    workers.add(int(entry.name))
    return workers


def stop_a_worker_in_a_trial(study: Study, command: subprocess.Popen[str]) -> tuple[FrozenTrial, int] | None:
    """Stop (SIGSTOP) a worker process of ``command`` that is training in a trial, and return the trial and the
    pid if, once the worker is stopped, the trial still runs (so that it cannot end before the worker is killed)
    and nobody holds the journal's write lock (a worker killed while it writes holds the other workers up for
    the lock's 30 s grace period: slow, not wrong)."""
    assert command.poll() is None, "the command ended before a worker was caught in a trial"
    for trial in study.trials():
        pid = worker_pid(trial)
        training = trial.state == TrialState.RUNNING and "seeds" in trial.user_attrs  # its parameters are drawn
        if not training or pid is None or parent_pid(pid) != command.pid:
            continue
        os.kill(pid, signal.SIGSTOP)
        try:
            now = study.trials()[trial.number]
            if now.state == TrialState.RUNNING and worker_pid(now) == pid and not study.write_locked():
                STOPPED.append(pid)
                return now, pid
        except BaseException:
            os.kill(pid, signal.SIGCONT)
            raise
        os.kill(pid, signal.SIGCONT)  # too late, or it may be writing: another time
    return None


def assert_retried(trials: list[FrozenTrial], killed: FrozenTrial) -> None:
    """``killed`` failed through its heartbeat (no error of its own) and was run again, exactly once, with the
    same parameters and seeds, by another process, to completion."""
    killed = trials[killed.number]  # as it ended (the snapshot may predate some of its parameters)
    assert killed.state == TrialState.FAIL
    assert "fail_reason" not in killed.user_attrs
    retries = [trial for trial in trials if trial.system_attrs.get("failed_trial") == killed.number]
    assert len(retries) == 1, [trial.number for trial in retries]
    (retry,) = retries
    assert retry.number > killed.number
    assert retry.system_attrs["retry_history"] == [killed.number]
    assert retry.state == TrialState.COMPLETE
    # the parameters drawn before the kill (all of them, once it trains), and the seeds of the killed trial's
    # number: the retry reruns that trial
    assert killed.params.items() <= retry.params.items()
    assert retry.user_attrs["seeds"] == trial_seeds(killed.number, n_seeds=1)
    assert retry.user_attrs["worker"] != killed.user_attrs["worker"]


# --- a worker killed in a trial; four workers of one command ---------------------------------------------


def test_a_worker_killed_in_a_trial_is_retried_and_the_study_holds_n_trials(storage_url, tmp_path):
    study = Study(storage_url)
    command = start(tmp_path / "out", "--storage", storage_url, "--n-trials", "4", "--n-jobs", "4")
    wait_for(lambda: len(worker_processes(command.pid)) == 4, "the command's 4 worker processes")
    killed, pid = wait_for(lambda: stop_a_worker_in_a_trial(study, command), "a worker process in a trial")
    os.kill(pid, signal.SIGKILL)
    output = finish(command, tmp_path / "out")

    trials = study.trials()
    # 4 trials asked: 4 complete, plus the killed one, failed; numbers 0..4 once each, nothing left running
    assert [trial.number for trial in trials] == list(range(5))
    assert [trial.state for trial in trials].count(TrialState.COMPLETE) == 4
    assert [trial.number for trial in trials if trial.state != TrialState.COMPLETE] == [killed.number]
    assert_retried(trials, killed)
    # killed while it trained: every parameter drawn (as many as the enqueued trial 0 has) and retried
    assert len(trials[killed.number].params) == len(trials[0].params)
    if HEARTBEAT_KEY in trials[killed.number].system_attrs:  # the journal's heartbeat (RDB keeps its own table)
        # failed once its last heartbeat was older than the grace period (3 intervals), not before
        failed_at = trials[killed.number].datetime_complete
        assert failed_at is not None
        assert (
            failed_at.timestamp() - trials[killed.number].system_attrs[HEARTBEAT_KEY][1] >= GRACE_INTERVALS * HEARTBEAT
        )
    assert f"worker process {pid} was killed by SIGKILL in trial {killed.number}: failed through" in output
    assert "study 'reliability' created: 5 trials in total" in output


def test_a_worker_whose_heartbeat_starves_drops_its_trial_in_one_line(tmp_path):
    # a worker stopped (SIGSTOP) in a trial for longer than 3 heartbeats: the other worker takes it for dead, fails
    # its trial and runs the retry. When the stopped worker goes on, its trial is no longer its own: before the fix
    # it printed Optuna's traceback (UpdateFinishedTrialError, then "Should not reach") and its process crashed
    url = str(tmp_path / "study.journal")
    study = Study(url)
    command = start(tmp_path / "out", "--storage", url, "--n-trials", "4", "--n-jobs", "2")
    wait_for(lambda: len(worker_processes(command.pid)) == 2, "the command's 2 worker processes")
    stopped, pid = wait_for(lambda: stop_a_worker_in_a_trial(study, command), "a worker process in a trial")
    wait_for(lambda: study.trials()[stopped.number].state == TrialState.FAIL, "the other worker failing the trial")
    os.kill(pid, signal.SIGCONT)
    STOPPED.remove(pid)
    output = finish(command, tmp_path / "out")

    assert "Traceback" not in output
    note = f"sb3-trust tune: note: trial {stopped.number} was failed by another worker while this one ran it"
    assert output.count(note) == 1, output
    trials = study.trials()
    assert_retried(trials, stopped)
    # its ticket went back: the command still ran 4 trials to completion, plus the one taken over
    assert [trial.number for trial in trials] == list(range(5))
    assert [trial.state for trial in trials].count(TrialState.COMPLETE) == 4


def test_a_journal_trial_whose_worker_died_before_its_first_heartbeat_goes_stale(tmp_path):
    storage = open_storage(str(tmp_path / "study.journal"), heartbeat_interval=HEARTBEAT)
    study = optuna.create_study(storage=storage, study_name=STUDY)
    started = time.time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "Heartbeat of storage is supposed to be used with optimize"
        dead, live = study.ask(), study.ask()  # dead: its worker was killed before the first beat

    def stale() -> list[int]:
        storage.record_heartbeat(live._trial_id)  # the live one keeps beating
        return storage._get_stale_trial_ids(study._study_id)

    assert wait_for(stale, "the trial without a heartbeat to go stale", 60) == [dead._trial_id]
    assert time.time() - started > GRACE_INTERVALS * HEARTBEAT  # counted from its start


# --- four commands (hosts) on one storage -----------------------------------------------------------------


def test_four_commands_on_one_storage_share_the_study(storage_url, tmp_path):
    # started together, as on four hosts: one creates the study, the others load it; 2 trials each
    commands = [
        (tmp_path / f"host{index}", start(tmp_path / f"host{index}", "--storage", storage_url, "--n-trials", "2"))
        for index in range(4)
    ]
    outputs = [finish(command, folder) for folder, command in commands]

    trials = Study(storage_url).trials()
    assert [trial.number for trial in trials] == list(range(8))
    assert all(trial.state == TrialState.COMPLETE for trial in trials)
    assert sorted(Counter(trial.user_attrs["worker"] for trial in trials).values()) == [2, 2, 2, 2]  # 2 each
    assert [trial.user_attrs.get("source") for trial in trials].count("preset default") == 1
    assert sum("study 'reliability' created" in output for output in outputs) == 1
    assert sum("study 'reliability' resumed" in output for output in outputs) == 3
    for folder, _ in commands:
        assert (folder / "best.yml").is_file()


def test_workers_that_open_a_new_database_at_once_all_get_it(postgres_url):
    # 8 at once, as hosts started together: each creates Optuna's tables, 7 of 8 collided before the retry
    barrier = threading.Barrier(8)
    errors: list[Exception] = []

    def open_it() -> None:
        barrier.wait()
        try:
            open_storage(postgres_url, heartbeat_interval=HEARTBEAT)
        except Exception as error:
            errors.append(error)

    threads = [threading.Thread(target=open_it) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []


# --- the command itself killed ----------------------------------------------------------------------------


def test_a_killed_command_takes_its_workers_down_and_the_same_command_resumes(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    study = Study(str(folder / "study.journal"))
    arguments = ["--n-trials", "2", "--n-jobs", "2"]
    command = start(folder, *arguments)
    in_trial, pid = wait_for(lambda: stop_a_worker_in_a_trial(study, command), "a worker process in a trial")
    workers = worker_processes(command.pid)
    command.kill()  # SIGKILL: the command does no cleanup of any kind
    command.wait()
    os.kill(pid, signal.SIGCONT)
    wait_for(lambda: all(parent_pid(worker) is None for worker in workers), "the workers to end with the command", 60)

    before = study.trials()
    dead = [trial for trial in before if trial.state == TrialState.RUNNING]
    assert in_trial.number in [trial.number for trial in dead]
    n_complete = [trial.state for trial in before].count(TrialState.COMPLETE)

    def stale() -> bool:  # what the next worker checks before its first trial (from the start, if no beat)
        beats = [trial.system_attrs.get(HEARTBEAT_KEY, [0, trial.datetime_start.timestamp()])[1] for trial in dead]
        return time.time() - max(beats) > GRACE_INTERVALS * HEARTBEAT

    wait_for(stale, "the dead trials' heartbeats to go stale", 60)
    output = finish(start(folder, *arguments), folder)  # the same command again

    trials = study.trials()
    assert "study 'reliability' resumed" in output
    assert [trial.number for trial in trials] == list(range(len(trials)))
    assert not [trial for trial in trials if trial.state in (TrialState.RUNNING, TrialState.WAITING)]
    for trial in dead:  # retried by the resumed command, within its 2 trials
        assert_retried(trials, trial)
    assert [trial.state for trial in trials].count(TrialState.COMPLETE) == n_complete + 2
    assert (folder / "best.yml").is_file()


# --- bad storage URLs: exit status 2, one line, nothing written -------------------------------------------


def check_bad_storage(url: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = [*CARTPOLE, "--n-trials", "1", "--storage", url, "--output", str(tmp_path / "out")]
    assert main(argv) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("sb3-trust tune: error: cannot open storage ")
    assert message in lines[0]
    assert "secret" not in lines[0]  # the password is not printed
    assert not (tmp_path / "out").exists()


def test_an_unreachable_server_is_bad_input(tmp_path, capsys):
    # port 1 on loopback: nothing listens there, so the connection is refused at once
    url = "postgresql://sb3trust:secret@127.0.0.1:1/sb3trust"
    check_bad_storage(url, 'connection to server at "127.0.0.1", port 1 failed', tmp_path, capsys)


@pytest.mark.parametrize("case", ["password", "database"])
def test_a_bad_login_is_bad_input(case, postgres_url, tmp_path, capsys):
    url = sqlalchemy.engine.make_url(postgres_url)
    if case == "password":
        bad, message = url.set(password="secret"), "password authentication failed"
    else:
        bad, message = url.set(database="no_such_database"), 'database "no_such_database" does not exist'
    check_bad_storage(bad.render_as_string(hide_password=False), message, tmp_path, capsys)
