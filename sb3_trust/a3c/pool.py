"""The main process's side of A3C's workers: start them, read their reports, pause, stop, and notice a death.

Nothing here runs callbacks: :meth:`WorkerPool.receive` hands the reports to the caller (``A3C.learn``), which
runs them in the main process. Every way out of a run (the end, a callback's ``False``, a worker's exception or
death, ``KeyboardInterrupt``) goes through :meth:`WorkerPool.close`, which stops the workers and joins them
(``terminate``, then ``kill``, for any that does not stop in time), so that no worker outlives ``learn``.
"""

from __future__ import annotations

import contextlib
import pickle
import queue
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator
from typing import Any

import cloudpickle
import torch as th
import torch.multiprocessing as mp

from sb3_trust.a3c.worker import PAUSE, RUN, STOP, Channels, UpdateReport, WorkerSpec, run_worker

#: seconds a worker gets to stop by itself (it finishes its update and flushes its reports) before SIGTERM
STOP_TIMEOUT = 10.0


class WorkerError(RuntimeError):
    """An A3C worker raised an exception or died; the message names the worker and the cause.

    :param worker: the worker's index (its environment was seeded ``seed + worker``)
    :param worker_traceback: the worker's formatted traceback (None if it died without one)
    """

    def __init__(self, message: str, *, worker: int, worker_traceback: str | None = None) -> None:
        super().__init__(message)
        self.worker = worker
        self.worker_traceback = worker_traceback


def death_cause(exitcode: int) -> str:
    """How a process ended, from ``Process.exitcode`` (negative: killed by that signal)."""
    if exitcode < 0:
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(-exitcode).name}"
        return f"killed by signal {-exitcode}"
    return f"exited with status {exitcode}"


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored while the workers start: a spawned child inherits the ignored disposition, so a Ctrl-C
    during its start-up (a couple of seconds of imports) reaches the main process alone. Only the main thread
    can change handlers; elsewhere the worker sets it itself once it runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class WorkerPool:
    """``n_workers`` worker processes of one ``learn`` call.

    :param spec: what each worker builds (sent cloudpickled)
    :param tensors: the policy's shared parameters and buffers, by name
    :param optimizer_state: the optimizer's shared state, by parameter name
    :param counter_start: the shared step counter's initial value (the model's ``num_timesteps``)
    :param start_method: ``"spawn"`` or ``"forkserver"``
    """

    def __init__(
        self,
        n_workers: int,
        spec: WorkerSpec,
        tensors: dict[str, th.Tensor],
        optimizer_state: dict[str, dict[str, th.Tensor]],
        *,
        counter_start: int,
        start_method: str = "spawn",
    ) -> None:
        ctx = mp.get_context(start_method)
        self.start_method = start_method
        self.channels = Channels(
            counter=ctx.Value("q", counter_start),
            control=ctx.RawValue("i", RUN),
            paused=ctx.Value("i", 0),
            resume=ctx.Event(),
            stats_lock=ctx.Lock(),
            reports=ctx.Queue(),
        )
        try:
            spec_bytes = cloudpickle.dumps(spec)
        except (pickle.PicklingError, TypeError, AttributeError) as error:
            raise ValueError(
                f"the environment or the policy cannot be sent to a worker process ({error}); pass an env id or "
                "a callable that makes the environment"
            ) from error
        self.processes = [
            ctx.Process(  # type: ignore[attr-defined]
                target=run_worker,
                args=(rank, spec_bytes, tensors, optimizer_state, self.channels),
                name=f"A3C worker {rank}",
                daemon=True,
            )
            for rank in range(n_workers)
        ]
        self.finished: set[int] = set()
        #: workers that reached ``run_worker`` (sent "started"): a death before it happened while the worker
        #: imported the main module
        self.started: set[int] = set()
        self.paused = False
        self._stash: deque[tuple[str, int, Any]] = deque()
        self._closed = False

    # --- life cycle ---

    def start(self) -> None:
        """Start every worker; a worker the machine cannot start closes the pool and raises ``RuntimeError``."""
        with _sigint_ignored():
            for rank, process in enumerate(self.processes):
                try:
                    process.start()
                except OSError as error:
                    self.close()
                    raise RuntimeError(
                        f"could not start A3C worker {rank} of {len(self.processes)} ({error}); use fewer workers"
                    ) from error

    @property
    def done(self) -> bool:
        """Every worker has reported its end (its last reports were received before)."""
        return len(self.finished) == len(self.processes)

    @property
    def steps_reserved(self) -> int:
        """The shared counter: environment steps the workers have taken or are taking."""
        return int(self.channels.counter.value)

    def close(self) -> None:
        """Stop the workers and join them: each gets :data:`STOP_TIMEOUT` seconds to finish its update, then
        SIGTERM, then SIGKILL. Safe to call again."""
        if self._closed:
            return
        self._closed = True
        self._set_control(STOP)
        deadline = time.monotonic() + STOP_TIMEOUT
        started = [p for p in self.processes if p.pid is not None]
        while any(p.is_alive() for p in started) and time.monotonic() < deadline:
            self._read(timeout=0.02)  # a worker's exit waits until its reports are read off the pipe
        for process in started:
            if process.is_alive():
                process.terminate()
        for process in started:
            process.join(timeout=2.0)
            if process.is_alive():
                process.kill()
                process.join()
        reports = self.channels.reports
        reports.close()
        reports.cancel_join_thread()

    # --- reports ---

    def receive(self, timeout: float) -> list[tuple[str, int, Any]]:
        """The workers' messages that have arrived (waiting up to ``timeout`` seconds for the first): ``("updates",
        worker, [UpdateReport, ...])`` and ``("done", worker, None)``.

        :raises WorkerError: a worker raised (its exception is the error's ``__cause__`` when it could be sent) or
            died
        """
        if not self._stash:
            self._read(timeout)
        messages = list(self._stash)
        self._stash.clear()
        for kind, rank, payload in messages:
            if kind == "error":
                self._raise_worker_error(rank, payload)
        # every time, not only when nothing arrived: the other workers' reports keep arriving after one died
        self._check_alive()
        return messages

    def _read(self, timeout: float) -> None:
        reports = self.channels.reports
        try:
            message = reports.get(timeout=timeout)
        except queue.Empty:
            return
        while True:
            if message[0] == "started":
                self.started.add(message[1])
            else:
                if message[0] == "done":
                    self.finished.add(message[1])
                self._stash.append(message)
            try:
                message = reports.get_nowait()
            except queue.Empty:
                return

    def _check_alive(self) -> None:
        for rank, process in enumerate(self.processes):
            code = process.exitcode
            if code is not None and code != 0:
                # its error report, if it sent one, was written before it exited
                self._read(timeout=0.2)
                for kind, sender, payload in self._stash:
                    if kind == "error" and sender == rank:
                        self._raise_worker_error(rank, payload)
                message = f"A3C worker {rank} (pid {process.pid}) {death_cause(code)}"
                if code == 1 and rank not in self.started:
                    message += (
                        " before it started, while it imported the main module (its traceback is above); with the "
                        f"'{self.start_method}' start method every worker imports the script that called learn(), "
                        'so that script must start training under `if __name__ == "__main__":`'
                    )
                raise WorkerError(message, worker=rank)
            if code == 0 and rank not in self.finished:
                self._read(timeout=0.2)
                if rank not in self.finished:
                    raise WorkerError(f"A3C worker {rank} (pid {process.pid}) exited without finishing", worker=rank)

    def _raise_worker_error(self, rank: int, payload: tuple[str, str, bytes | None]) -> None:
        summary, worker_traceback, pickled = payload
        cause: BaseException | None = None
        if pickled is not None:
            with contextlib.suppress(Exception):
                cause = pickle.loads(pickled)
        error = WorkerError(f"A3C worker {rank} raised {summary}", worker=rank, worker_traceback=worker_traceback)
        raise error from cause

    # --- pausing ---

    def _set_control(self, value: int) -> None:
        ch = self.channels
        with ch.paused.get_lock():
            ch.control.value = value
            if value == PAUSE:
                ch.resume.clear()
            else:
                ch.resume.set()

    def pause(self) -> None:
        """Wait until every running worker is between two updates and holds there: the shared parameters,
        optimizer statistics and normalization buffers are then the result of whole updates, unchanging until
        :meth:`resume`. Reports that arrive meanwhile are kept for the next :meth:`receive`."""
        if self.paused or self._closed:
            return
        self._set_control(PAUSE)
        self.paused = True
        ch = self.channels
        while True:
            running = sum(
                1
                for rank, p in enumerate(self.processes)
                if p.is_alive() and rank not in self.finished and p.exitcode is None
            )
            if ch.paused.value >= running:
                return
            self._read(timeout=0.001)  # a worker's last flush must not block on a full pipe

    def resume(self) -> None:
        if self.paused and not self._closed:
            self._set_control(RUN)
        self.paused = False


__all__ = ["STOP_TIMEOUT", "UpdateReport", "WorkerError", "WorkerPool", "death_cause"]
