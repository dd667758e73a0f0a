"""Asynchronous Advantage Actor-Critic: A2C's update computed by worker processes, applied Hogwild-style."""

from __future__ import annotations

import contextlib
import functools
import io
import itertools
import pathlib
import pickle
import resource
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any, ClassVar, TypeVar

import cloudpickle
import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import safe_mean
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_trust.a3c.infos import unpack_infos
from sb3_trust.a3c.policies import MlpPolicy, MultiInputPolicy
from sb3_trust.a3c.pool import WorkerError, WorkerPool
from sb3_trust.a3c.shared import init_optimizer_state, share_module, share_optimizer
from sb3_trust.a3c.worker import UpdateReport, WorkerSpec
from sb3_trust.common.checkpoints import resume_seed
from sb3_trust.common.model_zip import read_model_zip, resolve_model_path
from sb3_trust.common.non_finite import NON_FINITE_CHOICES
from sb3_trust.common.safe_load import SafeLoadMixin
from sb3_trust.common.validation import (
    MAX_SEED,
    check_base_arguments,
    check_bool,
    check_choice,
    check_number,
    check_policy,
)

SelfA3C = TypeVar("SelfA3C", bound="A3C")

START_METHODS = ("spawn", "forkserver")
#: memory of one worker process (torch, SB3, gymnasium imported, the specification's policy twice and a MuJoCo
#: environment): 372 MB resident, 255 MB of it its own (HalfCheetah-v5, measured here); used to refuse more workers
#: than the memory available can hold
WORKER_MEMORY_BYTES = 400 * 2**20
_UPDATE_KEYS = ("policy_loss", "value_loss", "entropy_loss", "explained_variance")


def max_workers() -> int:
    """How many worker processes this machine can start now: bounded by the memory available (about
    :data:`WORKER_MEMORY_BYTES` each) and by the per-user process limit."""
    limit = sys.maxsize
    with contextlib.suppress(OSError, ValueError), open("/proc/meminfo") as meminfo:
        for line in meminfo:
            if line.startswith("MemAvailable:"):
                limit = int(line.split()[1]) * 1024 // WORKER_MEMORY_BYTES
    soft, _ = resource.getrlimit(resource.RLIMIT_NPROC)
    if soft != resource.RLIM_INFINITY:
        limit = min(limit, soft)
    return max(int(limit), 1)


def _worker_env_source(env: Any) -> tuple[Callable[[], gym.Env] | None, Any]:
    """``(make_env for the workers, env for the main process)`` from what the user passed.

    An id is made in each worker (``gym.make``); a callable is called in each worker (and once here, for the
    spaces); a ``gymnasium.Env`` instance is copied to each worker by pickling (one that cannot be pickled is
    refused: pass an id or a callable). A ``VecEnv`` is refused: each worker makes its own environments.
    """
    if env is None:
        return None, None
    if isinstance(env, str):
        return functools.partial(gym.make, env), env
    if isinstance(env, DummyVecEnv) and env.num_envs == 1:  # rl_zoo3 and load_checkpoint pass one env so
        env = env.envs[0]
    if isinstance(env, VecEnv):
        raise ValueError(
            "A3C makes the environments in each worker process: pass an env id, a callable that makes the "
            f"environment or a gymnasium.Env, not a VecEnv ({type(env).__name__})"
        )
    if isinstance(env, gym.Env):
        try:
            pickled = cloudpickle.dumps(env)
        except Exception as error:
            raise ValueError(
                f"the environment {env} cannot be sent to a worker process ({type(error).__name__}: {error}); "
                "pass an env id or a callable that makes the environment"
            ) from error
        return functools.partial(pickle.loads, pickled), env
    if callable(env):
        return env, env()
    raise ValueError(f"env must be an env id, a callable that makes the environment or a gymnasium.Env, got {env!r}")


class A3C(SafeLoadMixin, BaseAlgorithm):
    """
    Asynchronous Advantage Actor-Critic (A3C)

    Paper: https://arxiv.org/abs/1602.01783 (Mnih et al., 2016, Algorithm S3)
    Code: sb3-trust's A2C (:class:`sb3_trust.A2C`) for the rollout and the loss; PyTorch's Hogwild pattern
    (``share_memory_()``, torch.multiprocessing) for the asynchrony.

    ``n_workers`` processes each make their own environment (seeded ``seed + k``; with ``envs_per_worker``
    E > 1, E of them stepped together, seeded ``seed + k * E + j``) and policy copy. A worker copies the shared
    parameters, runs ``n_steps`` steps, computes A2C's loss on them (same advantages, value and entropy terms,
    time-limit bootstrapping and gradient clipping as :class:`sb3_trust.A2C`, whose code it runs), and applies
    the gradient to the shared parameters without a lock, with an optimizer whose statistics are shared too
    (RMSprop as in the paper, ``use_rms_prop=False``: Adam). ``total_timesteps`` counts environment steps over
    all workers (a shared counter; each update takes ``n_steps * envs_per_worker`` of them).

    The paper's A3C has one environment per worker (the default). More environments per worker batch each
    forward pass, as A2C's ``n_envs`` does: on a machine with few cores, where A2C in one process already
    batches its environments, that is what lets the workers' parallel simulation show (see the docs' A3C page
    for the measurements).

    The main process keeps the model: ``self.policy`` holds the shared parameters (what ``predict`` and
    ``save`` use), and the callbacks, logger and progress bar run here, fed by the workers' reports: each
    worker update is a rollout (``on_rollout_start``, then ``on_step`` for each step of each of its
    environments, step by step, with ``num_timesteps`` advanced by one and ``new_obs``, ``rewards``, ``dones``,
    ``infos``, ``actions``, ``worker`` and ``env_index`` in ``locals``, shaped as a VecEnv of one environment,
    then ``on_rollout_end``). Reports arrive
    in batches (every 20 ms per worker), so callbacks see a step a few milliseconds after it happened, and the
    shared counter runs ahead of ``num_timesteps`` by the steps in flight; when ``learn`` returns they agree.
    A callback that calls ``predict`` or ``save`` pauses the workers between two updates until it returns
    (an ``EvalCallback``'s episodes are all played with the same parameters, and a checkpoint holds the
    result of whole updates, optimizer statistics and normalization buffers included).

    A worker that raises or dies stops the run with a :class:`~sb3_trust.a3c.pool.WorkerError` naming the
    worker and the cause; ``KeyboardInterrupt`` stops and joins every worker before it propagates. Workers
    are started with the ``"spawn"`` method (``start_method``): a script that calls ``learn`` at import time
    needs the usual ``if __name__ == "__main__":`` guard.

    Runs are not deterministic, even seeded: the order in which workers' updates reach the shared parameters
    depends on the operating system's scheduling. The seed fixes the initial parameters and each worker's
    environment and action noise.

    :param policy: The policy model to use (``"MlpPolicy"``, ``"MultiInputPolicy"`` or a policy class)
    :param env: The environment: an env id or a callable that makes it (made in each worker), or a
        ``gymnasium.Env`` that can be pickled (copied to each worker)
    :param n_workers: The number of worker processes (one per core uses every core)
    :param envs_per_worker: The number of environments each worker steps together (one batched forward pass
        per step; the paper's A3C: 1)
    :param learning_rate: The learning rate, constant or a schedule of the progress remaining (1 to 0)
    :param n_steps: The number of steps each worker runs per update (the paper's t_max), in each of its
        environments
    :param gamma: Discount factor
    :param gae_lambda: GAE factor: 0 one-step TD advantages, 1 n-step returns
    :param ent_coef: Entropy coefficient of the loss
    :param vf_coef: Value function coefficient of the loss
    :param max_grad_norm: Maximum norm of each worker's gradient over all trainable parameters (``None``: no
        clipping)
    :param normalize_advantage: Whether to normalize the advantages over each worker's batch
    :param use_rms_prop: RMSprop with shared statistics (the paper's), else Adam with shared statistics
    :param rms_prop_eps: RMSprop's epsilon (SB3's A2C's default)
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE; each worker draws its own noise)
    :param sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: only at each update's start)
    :param non_finite: What a NaN or inf in an observation or reward does in a worker: ``"raise"`` (the run
        stops with an error naming the worker) or ``"skip"`` (see :mod:`sb3_trust.common.non_finite`)
    :param start_method: How worker processes start: ``"spawn"`` or ``"forkserver"`` (never ``"fork"``: forking
        a process with torch threads or a MuJoCo simulator is fragile)
    :param stats_window_size: Window size for the rollout logging (episodes averaged)
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments to be passed to the policy on creation
    :param verbose: the verbosity level: 0 no output, 1 info, 2 debug
    :param seed: Seed for the pseudo random generators (worker ``k`` uses ``seed + k * envs_per_worker``)
    :param device: ``"cpu"`` or ``"auto"`` (the shared parameters live in CPU shared memory)
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }
    policy: ActorCriticPolicy

    def __init__(
        self,
        policy: str | type[ActorCriticPolicy],
        env: GymEnv | str | Callable[[], gym.Env] | None,
        n_workers: int = 2,
        envs_per_worker: int = 1,
        learning_rate: float | Schedule = 7e-4,
        n_steps: int = 5,
        gamma: float = 0.99,
        gae_lambda: float = 1.0,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        max_grad_norm: float | None = None,
        normalize_advantage: bool = False,
        use_rms_prop: bool = True,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rms_prop_eps: float = 1e-5,
        non_finite: str = "raise",
        start_method: str = "spawn",
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        check_number("n_workers", n_workers, low=1, integer=True)
        available = max_workers()
        if n_workers > available:
            raise ValueError(
                f"n_workers must be at most {available} on this machine (memory for about "
                f"{WORKER_MEMORY_BYTES // 2**20} MB per worker process, and the process limit), got {n_workers}"
            )
        check_number("envs_per_worker", envs_per_worker, low=1, integer=True)
        check_number("n_steps", n_steps, low=1, integer=True)
        check_number("gamma", gamma, low=0.0, high=1.0)
        check_number("gae_lambda", gae_lambda, low=0.0, high=1.0)
        check_number("learning_rate", learning_rate, low=0.0, low_open=True, schedule=True)
        check_number("ent_coef", ent_coef)
        check_number("vf_coef", vf_coef, low=0.0)
        check_number("max_grad_norm", max_grad_norm, low=0.0, low_open=True, allow_none=True)
        check_bool("normalize_advantage", normalize_advantage)
        if normalize_advantage and n_steps * envs_per_worker < 2:
            raise ValueError(
                "normalize_advantage needs n_steps * envs_per_worker >= 2 (a standard deviation of one sample)"
            )
        check_bool("use_rms_prop", use_rms_prop)
        check_number("sde_sample_freq", sde_sample_freq, low=-1, integer=True)
        check_number("rms_prop_eps", rms_prop_eps, low=0.0)
        check_choice("non_finite", non_finite, NON_FINITE_CHOICES)
        check_choice("start_method", start_method, START_METHODS)
        check_number("stats_window_size", stats_window_size, low=1, high=sys.maxsize, integer=True)
        check_number("seed", seed, low=0, high=MAX_SEED, integer=True, allow_none=True, python_number=True)
        if device not in ("auto", "cpu") and th.device(device).type != "cpu":
            raise ValueError(
                f"device must be 'cpu' or 'auto' (A3C shares its parameters in CPU memory), got {device!r}"
            )
        make_env, main_env = _worker_env_source(env)
        check_base_arguments(
            policy, self.policy_aliases, main_env, use_sde=use_sde, verbose=verbose, device=device,
            rollout_buffer_kwargs=None,
        )  # fmt: skip
        policy_kwargs = dict(policy_kwargs or {})
        if use_rms_prop and "optimizer_class" not in policy_kwargs:
            # SB3's A2C's RMSprop (alpha 0.99, as TensorFlow's), with statistics shared by the workers
            policy_kwargs["optimizer_class"] = th.optim.RMSprop
            policy_kwargs["optimizer_kwargs"] = dict(alpha=0.99, eps=rms_prop_eps, weight_decay=0)
        super().__init__(
            policy,
            main_env,
            learning_rate=learning_rate,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device="cpu",
            support_multi_env=False,
            seed=seed,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            supported_action_spaces=(spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary),
        )
        self.n_workers = n_workers
        self.envs_per_worker = envs_per_worker
        self.n_steps = n_steps
        self.gamma = gamma
        self.gae_lambda = gae_lambda
        self.ent_coef = ent_coef
        self.vf_coef = vf_coef
        self.max_grad_norm = max_grad_norm
        self.normalize_advantage = normalize_advantage
        self.use_rms_prop = use_rms_prop
        self.rms_prop_eps = rms_prop_eps
        self.non_finite = non_finite
        self.start_method = start_method
        self._env_maker = make_env
        self._pool: WorkerPool | None = None
        check_policy(
            self.policy_class,
            self.policy_kwargs,
            use_sde=use_sde,
            observation_space=getattr(self, "observation_space", None),
        )
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self.policy = self.policy_class(  # type: ignore[assignment]
            self.observation_space, self.action_space, self.lr_schedule, use_sde=self.use_sde, **self.policy_kwargs
        )
        self.policy = self.policy.to(self.device)
        if self.use_sde:
            self.policy.reset_noise()  # predict(deterministic=False) samples with it
        init_optimizer_state(self.policy.optimizer)  # refuses an optimizer whose state cannot be shared

    def _excluded_save_params(self) -> list[str]:
        # the worker pool, the env factory and learn()'s logging tallies are the run's, not the model's
        runtime = ["_env_maker", "_pool", "_update_sums", "_log_interval", "_updates_since_dump", "_last_update"]
        return [*super()._excluded_save_params(), *runtime, "_iterations"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer"], []

    # --- environments ---

    def set_env(self, env: GymEnv | str | Callable[[], gym.Env], force_reset: bool = True) -> None:
        """Set the environment the workers make (an id, a callable or a picklable ``gymnasium.Env``)."""
        make_env, main_env = _worker_env_source(env)
        main_vec_env = self._wrap_env(main_env if not isinstance(main_env, str) else gym.make(main_env), self.verbose)
        super().set_env(main_vec_env, force_reset=force_reset)
        self._env_maker = make_env

    # --- training ---

    def learn(
        self: SelfA3C,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 100,
        tb_log_name: str = "A3C",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfA3C:
        """Train for ``total_timesteps`` environment steps over all workers.

        The workers start here and are stopped, and joined, whenever ``learn`` returns or raises.

        :param total_timesteps: environment steps over all workers (the run ends when they are all reserved)
        :param callback: SB3 callback(s), run in the main process: each worker update is a rollout for them
        :param log_interval: updates (of all workers together) between two rows of the logger
        :param tb_log_name: the name of the run for TensorBoard logging
        :param reset_num_timesteps: whether to reset the step counter (``False`` continues a loaded run)
        :param progress_bar: display a progress bar using tqdm and rich
        :return: the trained model
        :raises WorkerError: when a worker raises or dies; the others are stopped first
        """
        check_number("total_timesteps", total_timesteps, low=0, integer=True)
        check_number("log_interval", log_interval, low=1, integer=True)
        if self._env_maker is None:
            raise ValueError("A3C needs an environment to learn: pass env to A3C(...) or load(), or call set_env")
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        callback.on_training_start(locals(), globals())
        self._log_interval = log_interval
        self._update_sums = {key: 0.0 for key in _UPDATE_KEYS}
        self._updates_since_dump = 0
        self._last_update: dict[str, float] = {}
        self._iterations = 0

        pool = self._start_workers()
        try:
            self._run(pool, callback)
        finally:
            self._pool = None
            pool.close()
        if self._updates_since_dump:
            self._dump_logs()
        callback.on_training_end()
        return self

    def _start_workers(self) -> WorkerPool:
        tensors, optimizer_state = self._share_state()
        pool = WorkerPool(
            self.n_workers, self._worker_spec(), tensors, optimizer_state, counter_start=self.num_timesteps,
            start_method=self.start_method,
        )  # fmt: skip
        pool.start()
        self._pool = pool
        return pool

    def _share_state(self) -> tuple[dict[str, th.Tensor], dict[str, dict[str, th.Tensor]]]:
        """The policy's parameters and buffers and the optimizer's state, moved into shared memory (in place: the
        same tensors, ``self.policy`` keeps them), by name."""
        tensors = share_module(self.policy)
        names = {id(p): name for name, p in self.policy.named_parameters()}
        return tensors, share_optimizer(self.policy.optimizer, names)

    def _worker_spec(self) -> WorkerSpec:
        first_seed = None
        if self.seed is not None:
            # a resumed run's workers start new episodes, not the first run's again (as load_checkpoint does)
            first_seed = self.seed if self.num_timesteps == 0 else resume_seed(self.seed, self.num_timesteps)
        return WorkerSpec(
            make_env=self._env_maker,  # type: ignore[arg-type]
            policy_class=self.policy_class,
            policy_kwargs=self.policy_kwargs,
            lr_schedule=self.lr_schedule,
            a2c_kwargs=dict(
                n_steps=self.n_steps,
                gamma=self.gamma,
                gae_lambda=self.gae_lambda,
                ent_coef=self.ent_coef,
                vf_coef=self.vf_coef,
                max_grad_norm=self.max_grad_norm,
                normalize_advantage=self.normalize_advantage,
                use_sde=self.use_sde,
                sde_sample_freq=self.sde_sample_freq,
                non_finite=self.non_finite,
            ),
            seed=first_seed,
            total_timesteps=self._total_timesteps,
            progress_total=self._total_timesteps,
            envs_per_worker=self.envs_per_worker,
        )

    def _run(self, pool: WorkerPool, callback: BaseCallback) -> None:
        """Feed the workers' reports to the callbacks and the logger until every worker is done (or a callback
        says stop)."""
        while not pool.done:
            for kind, _rank, payload in pool.receive(timeout=0.1):
                if kind != "updates":
                    continue
                for report in payload:
                    if not self._dispatch(report, callback, pool):
                        return

    def _dispatch(self, report: UpdateReport, callback: BaseCallback, pool: WorkerPool) -> bool:
        """One worker update as a rollout for the callbacks; False if a callback stopped training."""
        callback.on_rollout_start()
        new_obs, actions, clipped, rewards, dones = (
            report.new_obs, report.actions, report.clipped_actions, report.rewards, report.dones,
        )  # fmt: skip
        is_dict = isinstance(new_obs, dict)
        n_envs = rewards.shape[1]
        step_infos = unpack_infos(report.infos)
        # (step, environment) pairs in the order they ran; each is one step of a VecEnv of one environment
        for t, j in itertools.product(range(report.n_steps), range(n_envs)):
            self.num_timesteps += 1
            # one environment's row (rows of shape (1, ...)); with one environment per worker, the step's arrays
            at: Any = t if n_envs == 1 else (t, slice(j, j + 1))
            infos = step_infos[t] if n_envs == 1 else step_infos[t][j : j + 1]
            step_dones = dones[at]
            callback.update_locals(
                {
                    "self": self,
                    "new_obs": {k: v[at] for k, v in new_obs.items()} if is_dict else new_obs[at],
                    "actions": actions[at],
                    "clipped_actions": clipped[at],
                    "rewards": rewards[at],
                    "dones": step_dones,
                    "infos": infos,
                    "worker": report.worker,
                    "env_index": j,
                }
            )
            keep_going = callback.on_step()
            if pool.paused:  # a callback called predict or save: the workers go on
                pool.resume()
            if not keep_going:
                return False
            self._update_info_buffer(infos, step_dones)
        self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
        callback.on_rollout_end()
        if pool.paused:
            pool.resume()
        self._record_update(report)
        return True

    def _record_update(self, report: UpdateReport) -> None:
        self._iterations += 1
        self._n_updates += int(report.stepped)
        for key in _UPDATE_KEYS:
            self._update_sums[key] += report.losses[key]
        self._last_update = report.losses
        self._updates_since_dump += 1
        if self._updates_since_dump >= self._log_interval:
            self._dump_logs()

    def _dump_logs(self) -> None:
        """One logger row: the means of the updates since the last row, episode statistics, steps/s."""
        n = max(self._updates_since_dump, 1)
        for key in _UPDATE_KEYS:
            self.logger.record(f"train/{key}", self._update_sums[key] / n)
            self._update_sums[key] = 0.0
        self._updates_since_dump = 0
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if "learning_rate" in self._last_update:
            self.logger.record("train/learning_rate", self._last_update["learning_rate"])
        if "std" in self._last_update:
            self.logger.record("train/std", self._last_update["std"])
        elapsed = max((time.time_ns() - self.start_time) / 1e9, sys.float_info.epsilon)
        self.logger.record("time/iterations", self._iterations, exclude="tensorboard")
        if self.ep_info_buffer is not None and len(self.ep_info_buffer) > 0:
            self.logger.record("rollout/ep_rew_mean", safe_mean([ep["r"] for ep in self.ep_info_buffer]))
            self.logger.record("rollout/ep_len_mean", safe_mean([ep["l"] for ep in self.ep_info_buffer]))
        if self.ep_success_buffer is not None and len(self.ep_success_buffer) > 0:
            self.logger.record("rollout/success_rate", safe_mean(self.ep_success_buffer))
        self.logger.record("time/fps", int((self.num_timesteps - self._num_timesteps_at_start) / elapsed))
        self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(step=self.num_timesteps)

    # --- consistent snapshots while workers run ---

    @contextlib.contextmanager
    def _workers_held(self) -> Iterator[None]:
        """During ``learn``: pause the workers between two updates (they resume when the callback that asked
        returns); outside ``learn``: nothing to hold."""
        pool = self._pool
        if pool is not None:
            pool.pause()
        yield

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        with self._workers_held():
            return super().predict(observation, state, episode_start, deterministic)

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Any = None,
        include: Any = None,
    ) -> None:
        with self._workers_held():
            super().save(path, exclude=exclude, include=include)

    # --- loading ---

    @classmethod
    def load(
        cls: type[SelfA3C],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | str | Callable[[], gym.Env] | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        trust_pickles: bool = False,
        **kwargs: Any,
    ) -> SelfA3C:
        """Load an A3C model zip without unpickling anything (:func:`~sb3_trust.common.safe_load.safe_load`),
        or with SB3's ``load`` when ``trust_pickles=True`` (for a zip that needs it: a custom policy class, a
        callable schedule); ``env`` as in the constructor (an id, a callable or a picklable ``gymnasium.Env``).
        A missing file raises ``FileNotFoundError``; a zip that holds no A3C model, or that the safe path cannot
        read, ``ValueError`` with one line."""
        check_bool("trust_pickles", trust_pickles)
        if isinstance(path, str | pathlib.Path):
            path = resolve_model_path(path)
            label = str(path)
        else:
            path, label = io.BytesIO(path.read()), "the model file"
        data, _ = read_model_zip(path, name=label)
        if "n_workers" not in data:
            raise ValueError(f"{label} holds no A3C model (its data has no n_workers)")
        if isinstance(path, io.BytesIO):
            path.seek(0)
        model = super().load(
            path,
            env=None,
            device="cpu" if device == "auto" else device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            trust_pickles=trust_pickles,
            **kwargs,
        )
        model._pool = None
        model._env_maker = None
        if env is not None:
            model.set_env(env, force_reset=force_reset)
        return model


__all__ = ["A3C", "WorkerError", "max_workers"]
