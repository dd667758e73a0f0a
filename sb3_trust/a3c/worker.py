"""One A3C worker process: its own environments and policy copy, A2C's loss, Hogwild steps on shared memory.

A worker repeats (Mnih et al., 2016, Algorithm S3): copy the shared parameters into its policy; reserve
``n_steps * envs_per_worker`` steps on the shared step counter (it stops when the run's total is reached);
collect them with sb3-trust's rollout code (truncations bootstrapped, normalization statistics merged into the
shared buffers under a lock); compute A2C's loss and gradient on them (:meth:`sb3_trust.A2C.loss_gradients`);
clip it as A2C does; step the optimizer whose parameters and statistics live in shared memory, without a lock.
What it did goes to the main process as reports (the steps' ``locals`` for the callbacks, the update's losses),
sent in batches every :data:`REPORT_INTERVAL` seconds.

The control word is written by the main process: :data:`RUN`, :data:`PAUSE` (a worker waits between two
updates, so that the shared state is the result of whole updates, for a snapshot) or :data:`STOP`.
"""

from __future__ import annotations

import functools
import multiprocessing as mp
import signal
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cloudpickle
import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.common.utils import explained_variance
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.patch_gym import _patch_env
from threadpoolctl import threadpool_limits

from sb3_trust.a2c.a2c import A2C
from sb3_trust.a3c.infos import PackedInfos, pack_infos
from sb3_trust.a3c.shared import attach_optimizer_state, attach_tensors

RUN, PAUSE, STOP = 0, 1, 2
#: seconds between two batches of reports from one worker (callbacks see the steps this much later at most)
REPORT_INTERVAL = 0.02


@dataclass
class WorkerSpec:
    """What every worker needs to build its copy of the run (sent cloudpickled: env factories and policy classes
    defined in ``__main__`` or a notebook travel by value)."""

    make_env: Callable[[], gym.Env]
    policy_class: type
    policy_kwargs: dict[str, Any]
    lr_schedule: Schedule
    a2c_kwargs: dict[str, Any]
    seed: int | None
    total_timesteps: int
    """the shared counter's value at which the run ends"""
    progress_total: int
    """the step count the learning-rate schedule's progress is measured against (SB3's ``_total_timesteps``)"""
    envs_per_worker: int = 1
    """environments each worker steps together (a ``DummyVecEnv``; one batched forward pass per step)"""


@dataclass
class Channels:
    """The shared objects of one ``learn`` call (sent to the worker at start-up)."""

    counter: Any
    """``Value('q')``: environment steps reserved by all workers"""
    control: Any
    """``RawValue('i')``: RUN, PAUSE or STOP, written under ``paused``'s lock"""
    paused: Any
    """``Value('i')``: how many workers wait in a pause"""
    resume: Any
    """``Event``: set when a pause ends"""
    stats_lock: Any
    """``Lock`` around the merging of rollout statistics into the shared normalization buffers"""
    reports: Any
    """``Queue`` of ``(kind, worker, payload)`` to the main process"""


@dataclass
class UpdateReport:
    """One update of one worker: its ``n_steps`` steps of its ``envs_per_worker`` environments (the callbacks'
    ``locals``, each array ``(n_steps, envs_per_worker, ...)``) and its losses."""

    worker: int
    new_obs: Any
    actions: np.ndarray
    clipped_actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    infos: list[list[dict[str, Any]]] | PackedInfos
    """each step's ``infos``, packed for pickling (:mod:`sb3_trust.a3c.infos`)"""
    losses: dict[str, float] = field(default_factory=dict)
    stepped: bool = True

    @property
    def n_steps(self) -> int:
        return len(self.rewards)


class _StepRecorder(BaseCallback):
    """Keeps what each step of a worker's rollout puts in ``locals``, for the main process's callbacks."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[Any, ...]] = []

    def _on_rollout_start(self) -> None:
        self.rows = []

    def _on_step(self) -> bool:
        loc = self.locals
        new_obs = loc["new_obs"]
        new_obs = {k: v.copy() for k, v in new_obs.items()} if isinstance(new_obs, dict) else new_obs.copy()
        self.rows.append(
            (
                new_obs,
                loc["actions"].copy(),
                np.copy(loc["clipped_actions"]),
                loc["rewards"].copy(),
                loc["dones"].copy(),
                loc["infos"],
            )
        )
        return True


class _WorkerA2C(A2C):
    """A2C's rollout and loss for one worker; the statistics of in-model normalization are merged into the
    shared buffers one worker at a time (each merge is a few in-place updates that must not interleave)."""

    stats_lock: Any = None

    def _finish_rollout(self, *args: Any, **kwargs: Any) -> None:
        policy = self.policy
        shared_stats = getattr(policy, "obs_normalizer", None) is not None or getattr(policy, "reward_scaler", None)
        if shared_stats and self.stats_lock is not None:
            with self.stats_lock:
                super()._finish_rollout(*args, **kwargs)
        else:
            super()._finish_rollout(*args, **kwargs)


#: seconds between two checks that the main process still runs (a check polls its sentinel: ~10 us)
PARENT_CHECK_INTERVAL = 0.2
_last_parent_check = 0.0


def _parent_alive() -> bool:
    """Whether the process that started this one still runs (its sentinel; with forkserver the OS parent is the
    fork server, not the main process), checked at most every :data:`PARENT_CHECK_INTERVAL` seconds."""
    global _last_parent_check
    now = time.monotonic()
    if now - _last_parent_check < PARENT_CHECK_INTERVAL:
        return True
    _last_parent_check = now
    parent = mp.parent_process()
    return parent is None or parent.is_alive()


def _stack(values: list[Any]) -> Any:
    if isinstance(values[0], dict):
        return {k: np.stack([v[k] for v in values]) for k in values[0]}
    return np.stack(values)


def make_monitored_env(make_env: Callable[[], gym.Env]) -> gym.Env:
    """The worker's environment, wrapped in ``Monitor`` (episode returns and lengths) unless it is already."""
    env = _patch_env(make_env())
    return env if is_wrapped(env, Monitor) else Monitor(env)


def run_worker(rank: int, spec_bytes: bytes, tensors: dict[str, th.Tensor], optimizer_state: Any, ch: Channels) -> None:
    """The worker process's target: run updates until the counter reaches the total or the main process says
    stop; report an exception (then exit with status 1) instead of printing it."""
    # Ctrl-C reaches the whole process group: the main process alone handles it (and stops the workers)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        ch.reports.put(("started", rank, None))  # past the main module's import (pool.WorkerPool.started)
        # one core per worker: torch's threads and NumPy's BLAS threads (the rollout's NumPy actor multiplies
        # matrices with it), else every worker's BLAS threads spin on every core (two HalfCheetah-v5 workers of
        # 8 environments each ran at half the steps/s of one worker on this 2-core machine)
        th.set_num_threads(1)
        threadpool_limits(limits=1)
        spec: WorkerSpec = cloudpickle.loads(spec_bytes)
        _Worker(rank, spec, tensors, optimizer_state, ch).run()
    except BaseException as error:
        summary = f"{type(error).__name__}: {error}".strip()
        try:
            payload = cloudpickle.dumps(error)
        except Exception:
            payload = None
        ch.reports.put(("error", rank, (summary, traceback.format_exc(), payload)))
        ch.reports.close()
        ch.reports.join_thread()
        sys.exit(1)
    ch.reports.close()
    ch.reports.join_thread()


class _Worker:
    def __init__(
        self, rank: int, spec: WorkerSpec, tensors: dict[str, th.Tensor], optimizer_state: Any, ch: Channels
    ) -> None:
        self.rank, self.spec, self.ch = rank, spec, ch
        n_envs = spec.envs_per_worker
        # worker k's environment j is seeded seed + k * envs_per_worker + j (SB3's VecEnv seeding from the first)
        seed = None if spec.seed is None else spec.seed + rank * n_envs
        env = DummyVecEnv([functools.partial(make_monitored_env, spec.make_env)] * n_envs)
        self.algo = _WorkerA2C(
            spec.policy_class,
            env,
            learning_rate=spec.lr_schedule,
            policy_kwargs=spec.policy_kwargs,
            seed=seed,
            device="cpu",
            **spec.a2c_kwargs,
        )
        self.algo.stats_lock = ch.stats_lock
        self.algo.set_logger(Logger(folder=None, output_formats=[]))
        local = self.algo.policy
        # the shared parameters, as a policy of their own whose optimizer steps them with the shared statistics
        self.shared = spec.policy_class(
            local.observation_space,
            local.action_space,
            spec.lr_schedule,
            use_sde=spec.a2c_kwargs.get("use_sde", False),
            **spec.policy_kwargs,
        )
        attach_tensors(self.shared, tensors)
        attach_optimizer_state(self.shared.optimizer, self.shared, optimizer_state)
        # the local copy's buffers are the shared ones (normalization statistics); its parameters are its own
        attach_tensors(local, tensors, buffers_only=True)
        shared_parameters = dict(self.shared.named_parameters())
        self.pairs = [(param, shared_parameters[name]) for name, param in local.named_parameters()]
        self.recorder = _StepRecorder()
        _, self.callback = self.algo._setup_learn(spec.total_timesteps, self.recorder, reset_num_timesteps=True)
        self.pending: list[UpdateReport] = []
        self.last_flush = time.monotonic()

    def run(self) -> None:
        while self.update_once():
            if time.monotonic() - self.last_flush >= REPORT_INTERVAL:
                self._flush()
        self._flush()
        self.ch.reports.put(("done", self.rank, None))

    def update_once(self) -> bool:
        """One update (Algorithm S3's loop body): sync, reserve ``n_steps`` steps, collect, compute and apply the
        gradient. False, with nothing done, when the run is over (total reached, stop, main process gone)."""
        ch, spec, algo = self.ch, self.spec, self.algo
        if ch.control.value != RUN and not self._wait_while_paused():
            return False
        if not _parent_alive():  # the main process died: nobody reads the reports
            return False
        n_steps = algo.n_steps
        with ch.counter.get_lock():
            start = ch.counter.value
            if start >= spec.total_timesteps:
                return False
            ch.counter.value = start + n_steps * spec.envs_per_worker
        lr = spec.lr_schedule(1.0 - start / spec.progress_total)
        for group in self.shared.optimizer.param_groups:
            group["lr"] = lr
        with th.no_grad():
            for local, shared in self.pairs:
                local.copy_(shared)
        assert algo.env is not None  # made above
        algo.collect_rollouts(algo.env, self.callback, algo.rollout_buffer, n_steps)
        self._update(lr)
        return True

    def _update(self, lr: float) -> None:
        algo = self.algo
        algo.policy.set_training_mode(True)
        gradients = algo.loss_gradients(algo.rollout_tensors())
        for local, shared in self.pairs:
            shared.grad = local.grad
        algo._non_finite_steps.start_update()
        stepped = algo._gradient_step(self.shared.optimizer, gradients.parameters, algo.max_grad_norm, gradients.fast)
        buffer = algo.rollout_buffer
        losses = {
            "policy_loss": gradients.policy_loss.item(),
            "value_loss": gradients.value_loss.item(),
            "entropy_loss": gradients.entropy_loss.item(),
            "explained_variance": float(explained_variance(buffer.values.flatten(), buffer.returns.flatten())),
            "learning_rate": lr,
        }
        if hasattr(self.shared, "log_std"):
            losses["std"] = th.exp(self.shared.log_std).mean().item()
        rows = self.recorder.rows
        self.pending.append(
            UpdateReport(
                worker=self.rank,
                new_obs=_stack([r[0] for r in rows]),
                actions=np.stack([r[1] for r in rows]),
                clipped_actions=np.stack([r[2] for r in rows]),
                rewards=np.stack([r[3] for r in rows]),
                dones=np.stack([r[4] for r in rows]),
                infos=pack_infos([r[5] for r in rows]),
                losses=losses,
                stepped=stepped,
            )
        )

    def _flush(self) -> None:
        if self.pending:
            self.ch.reports.put(("updates", self.rank, self.pending))
            self.pending = []
        self.last_flush = time.monotonic()

    def _wait_while_paused(self) -> bool:
        """Wait out a pause (reports flushed first); False if the main process says stop."""
        ch = self.ch
        if ch.control.value == STOP:
            return False
        self._flush()
        with ch.paused.get_lock():
            ch.paused.value += 1
        while True:
            with ch.paused.get_lock():
                state = ch.control.value
                if state != PAUSE:
                    ch.paused.value -= 1
                    return state == RUN
            ch.resume.wait(0.05)
            if not _parent_alive():
                return False


__all__ = ["PAUSE", "REPORT_INTERVAL", "RUN", "STOP", "Channels", "UpdateReport", "WorkerSpec", "run_worker"]
