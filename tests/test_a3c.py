"""A3C: the worker's update is A2C's, updates of several workers reach the shared state, learning within budgets,
save/load, callbacks, and that no worker process outlives ``learn`` (an error, a kill, Ctrl-C)."""

from __future__ import annotations

import copy
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import torch.multiprocessing as tmp
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import Logger

from sb3_trust import A2C
from sb3_trust.a3c import A3C, WorkerError
from sb3_trust.a3c.infos import unpack_infos
from sb3_trust.a3c.worker import RUN, Channels, _Worker

SMALL = dict(net_arch=[32, 32])
REPO = Path(__file__).resolve().parents[1]


def _worker_processes() -> list[int]:
    """Live children of this process that are multiprocessing workers (the standard library's resource tracker,
    one per Python process and not a worker, is left out)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == os.getpid() and fields[0] != "Z" and "spawn_main" in cmdline:
            found.append(int(entry.name))
    return found


def _assert_no_workers_left() -> None:
    assert multiprocessing.active_children() == []
    assert _worker_processes() == []


# --- in-process workers: the update itself -------------------------------------------------------------------


def _in_process_workers(model: A3C, n: int, total: int) -> list[_Worker]:
    """``n`` workers of ``model`` built in this process on its shared state (no processes: each update runs
    when the test calls it)."""
    model._total_timesteps = total
    ctx = tmp.get_context("spawn")
    channels = Channels(
        counter=ctx.Value("q", 0), control=ctx.RawValue("i", RUN), paused=ctx.Value("i", 0),
        resume=ctx.Event(), stats_lock=ctx.Lock(), reports=ctx.Queue(),
    )  # fmt: skip
    tensors, optimizer_state = model._share_state()
    spec = model._worker_spec()
    return [_Worker(rank, spec, tensors, optimizer_state, channels) for rank in range(n)]


# autograd (categorical), closed-form (Gaussian) and gSDE (autograd) gradients; a worker with 3 environments
# against A2C with 3
@pytest.mark.parametrize(
    ("env_id", "use_sde", "n_envs"),
    [("CartPole-v1", False, 1), ("Pendulum-v1", False, 1), ("Pendulum-v1", True, 1), ("Pendulum-v1", False, 3)],
)
def test_worker_update_equals_a2c(env_id, use_sde, n_envs):
    kwargs = dict(n_steps=8, gamma=0.9, gae_lambda=0.95, ent_coef=0.01, vf_coef=0.4, max_grad_norm=0.5, use_sde=use_sde)
    policy_kwargs = dict(SMALL, normalize_observations=True)
    model = A3C("MlpPolicy", env_id, n_workers=1, envs_per_worker=n_envs, seed=3, policy_kwargs=policy_kwargs, **kwargs)
    (worker,) = _in_process_workers(model, 1, total=1000)
    shared_before = copy.deepcopy(model.policy.state_dict())
    # the worker's own steps, as update_once does them, with the A2C reference taken before the update
    for local, shared in worker.pairs:
        local.data.copy_(shared)
    algo = worker.algo
    algo.collect_rollouts(algo.env, worker.callback, algo.rollout_buffer, algo.n_steps)

    # the reference: sb3-trust's A2C with the same settings (RMSprop as A3C's), parameters and rollout
    env = make_vec_env(env_id, n_envs=n_envs)
    a2c = A2C("MlpPolicy", env, seed=3, policy_kwargs=model.policy_kwargs, learning_rate=7e-4, **kwargs)
    assert algo.rollout_buffer.rewards.shape == (8, n_envs)
    a2c.policy.load_state_dict(algo.policy.state_dict())  # the statistics after this rollout's merge
    a2c.rollout_buffer = copy.deepcopy(algo.rollout_buffer)
    a2c.set_logger(Logger(folder=None, output_formats=[]))
    a2c.train()

    worker._update(7e-4)
    shared = model.policy.state_dict()
    changed = 0
    for name, value in a2c.policy.state_dict().items():
        # same code, same numbers: equal to float32 rounding
        np.testing.assert_allclose(shared[name].numpy(), value.numpy(), rtol=0, atol=1e-6, err_msg=name)
        changed += int(not th.equal(shared[name], shared_before[name]))
    assert changed >= 6  # every weight and bias moved (and the statistics)
    for name, param in worker.shared.named_parameters():  # the worker's Parameters on the shared storage
        reference = dict(a2c.policy.named_parameters())[name]
        np.testing.assert_allclose(param.grad.numpy(), reference.grad.numpy(), rtol=0, atol=1e-6, err_msg=name)


def test_two_workers_updates_reach_shared_state():
    model = A3C("MlpPolicy", "CartPole-v1", n_workers=2, seed=0, policy_kwargs=SMALL)
    first, second = _in_process_workers(model, 2, total=1000)
    optimizer = model.policy.optimizer
    weight = model.policy.action_net.weight
    state = optimizer.state[weight]
    start = weight.detach().clone()
    assert first.update_once()
    after_first = weight.detach().clone()
    assert not th.equal(after_first, start)
    assert float(state["step"]) == 1.0  # the shared statistics advanced once
    square_avg_first = state["square_avg"].clone()
    assert square_avg_first.abs().sum() > 0

    assert second.update_once()
    # the second worker started from the first one's result: its local copy holds it
    second_local = dict(second.algo.policy.named_parameters())["action_net.weight"]
    assert th.equal(second_local.detach(), after_first)
    assert not th.equal(weight.detach(), after_first)
    assert float(state["step"]) == 2.0  # both steps went to the same statistics
    assert not th.equal(state["square_avg"], square_avg_first)
    # and the shared step counter holds both workers' steps: 2 updates of n_steps = 5
    assert first.ch.counter.value == 10


def test_workers_with_several_environments():
    model = A3C("MlpPolicy", "CartPole-v1", n_workers=2, envs_per_worker=3, seed=10, policy_kwargs=SMALL)
    workers = _in_process_workers(model, 2, total=1000)
    # worker k's environment j is seeded 10 + 3k + j: its first observation is that seed's reset
    for k, worker in enumerate(workers):
        assert worker.algo.env.num_envs == 3
        for j in range(3):
            expected, _ = gym.make("CartPole-v1").reset(seed=10 + 3 * k + j)
            np.testing.assert_array_equal(worker.algo._last_obs[j], expected)
    assert workers[0].update_once()
    assert workers[1].update_once()
    # each update reserves n_steps (5) steps of each of the 3 environments: 2 x 15
    assert workers[0].ch.counter.value == 30
    report = workers[0].pending[0]
    assert report.rewards.shape == (5, 3)
    assert len(unpack_infos(report.infos)[0]) == 3


def _same(a, b) -> bool:
    """Equal values of the exact same types, arrays by value, dict keys in the same order."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def test_packed_infos_come_back_equal_in_value_type_and_order():
    import pickle

    from sb3_trust.a3c.infos import PackedInfos, pack_infos

    def step_info(x: float) -> dict:  # HalfCheetah-v5's info, then SB3's truncation flag
        return {"x_position": np.float64(x), "x_velocity": np.float64(-x), "reward_ctrl": np.float32(x / 3),
                "steps": 7, "ok": np.bool_(x > 0), "TimeLimit.truncated": False}  # fmt: skip

    infos = [[step_info(t + 0.1 * j) for j in range(3)] for t in range(4)]
    # an episode's end in env 1 at step 2: Monitor's episode, SB3's keys, in their own order
    infos[2][1] = {**step_info(9.0), "episode": {"r": 1.5, "l": 10, "t": 0.2}, "TimeLimit.truncated": True,
                   "terminal_observation": np.arange(3.0)}  # fmt: skip
    infos[3][0] = {"x_position": 1.0, **{k: v for k, v in step_info(1.0).items() if k != "x_position"}}  # float
    packed = pack_infos(infos)
    assert isinstance(packed, PackedInfos)
    assert sorted(packed.others) == [2 * 3 + 1, 3 * 3 + 0]  # kept whole: other keys, another type
    assert _same(unpack_infos(pickle.loads(pickle.dumps(packed))), infos)
    # a first dict holding an array is sent as it is; so are empty lists; dicts without keys round-trip
    with_array = [[{"contact": np.zeros(2)}]]
    assert pack_infos(with_array) is with_array
    assert pack_infos([]) == []
    assert _same(unpack_infos(pack_infos([[{}, {}], [{}, {"a": 1}]])), [[{}, {}], [{}, {"a": 1}]])


# --- whole runs ----------------------------------------------------------------------------------------------


class _StepLog(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.counts: list[int] = []
        self.workers: set[int] = set()
        self.rollouts = 0

    def _on_rollout_start(self) -> None:
        self.rollouts += 1

    def _on_step(self) -> bool:
        self.counts.append(self.num_timesteps)
        self.workers.add(self.locals["worker"])
        assert self.locals["rewards"].shape == (1,)
        assert self.locals["dones"].shape == (1,)
        return True


def test_callbacks_see_every_step_and_statistics_are_shared(tmp_path):
    model = A3C(
        "MlpPolicy", "Pendulum-v1", n_workers=2, seed=0, n_steps=10,
        policy_kwargs=dict(SMALL, normalize_observations=True),
    )  # fmt: skip
    log = _StepLog()
    checkpoints = CheckpointCallback(save_freq=1000, save_path=str(tmp_path / "ckpt"), name_prefix="a3c")
    evaluations = EvalCallback(
        gym.make("Pendulum-v1"), eval_freq=1000, n_eval_episodes=1, log_path=str(tmp_path / "eval"), verbose=0
    )
    model.learn(2000, callback=[log, checkpoints, evaluations], progress_bar=True)
    # 2000 steps = 200 updates of 10 steps; every step seen once, in order, by the main process
    assert log.counts == list(range(1, 2001))
    assert model.num_timesteps == 2000
    assert log.rollouts == 200
    assert model._n_updates == 200
    assert log.workers == {0, 1}
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == ["a3c_1000_steps.zip", "a3c_2000_steps.zip"]
    assert evaluations.evaluations_timesteps == [1000, 2000]
    # every worker merged its observations into the one shared set of statistics: 2000 + the initial 1e-4
    rms = model.policy.obs_normalizer.stats["obs"]
    assert float(rms.count) == pytest.approx(2000 + 1e-4)
    # the optimizer's shared step counter: 200 steps, less any increment lost to two workers adding at once
    steps = float(model.policy.optimizer.state[model.policy.action_net.weight]["step"])
    assert 180 <= steps <= 200
    _assert_no_workers_left()


class _EnvStepLog(_StepLog):
    def __init__(self) -> None:
        super().__init__()
        self.pairs: list[tuple[int, int]] = []

    def _on_step(self) -> bool:
        self.pairs.append((self.locals["worker"], self.locals["env_index"]))
        return super()._on_step()


def test_callbacks_see_every_step_of_every_environment():
    # 2 workers x 2 environments, 5-step rollouts: an update is 10 steps, 1000 steps are 100 updates
    model = A3C("MlpPolicy", "CartPole-v1", n_workers=2, envs_per_worker=2, n_steps=5, seed=0, policy_kwargs=SMALL)
    log = _EnvStepLog()
    model.learn(1000, callback=log)
    assert log.counts == list(range(1, 1001))  # one on_step per environment step, each shaped as one env's
    assert model.num_timesteps == 1000
    assert log.rollouts == 100
    # within an update: step by step, each step's environments in order (worker, 0), (worker, 1)
    first_worker = log.pairs[0][0]
    assert log.pairs[:10] == [(first_worker, j) for _ in range(5) for j in (0, 1)]
    # every worker that stepped stepped both its environments (which workers step is the scheduler's: on a loaded
    # machine the first worker up can finish all 100 updates before the second has started)
    workers = {worker for worker, _ in log.pairs}
    assert workers <= {0, 1}
    assert set(log.pairs) == {(k, j) for k in workers for j in (0, 1)}
    assert len(model.ep_info_buffer) > 0  # episodes of every environment reach the main process's statistics
    _assert_no_workers_left()


def test_save_load_predicts_identically(tmp_path):
    model = A3C(
        "MlpPolicy", "Pendulum-v1", n_workers=2, envs_per_worker=2, seed=1,
        policy_kwargs=dict(SMALL, normalize_observations=True),
    )  # fmt: skip
    model.learn(1000)
    path = tmp_path / "a3c.zip"
    model.save(path)
    loaded = A3C.load(path, env="Pendulum-v1")
    obs = np.stack([model.observation_space.sample() for _ in range(20)])
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    for name, value in model.policy.state_dict().items():
        assert th.equal(value, loaded.policy.state_dict()[name]), name
    assert loaded.num_timesteps == 1000
    assert (loaded.n_workers, loaded.envs_per_worker) == (2, 2)
    for name, value in model.policy.optimizer.state_dict()["state"][0].items():
        assert th.equal(th.as_tensor(value), th.as_tensor(loaded.policy.optimizer.state_dict()["state"][0][name]))
    # the loaded model trains on (its shared state is made again) and is not an A2C zip
    loaded.learn(200, reset_num_timesteps=False)
    assert loaded.num_timesteps == 1200
    a2c = A2C("MlpPolicy", "Pendulum-v1")
    a2c.save(tmp_path / "a2c.zip")
    with pytest.raises(ValueError, match="holds no A3C model"):
        A3C.load(tmp_path / "a2c.zip")
    _assert_no_workers_left()


# Budgets and thresholds from calibration runs of this code (2 workers, 10 deterministic evaluation episodes,
# seeds 0-4); asynchrony makes runs of one seed differ too, so the margins are wide.
def test_learns_cartpole():
    # 100k steps, zoo_configs/a3c.yml's CartPole entry (32-step rollouts, RMSprop 1e-3, ent_coef 0.01, GAE 0.95,
    # normalized advantages, clipping 0.5, 64-64 Tanh trunk); an untrained policy's deterministic return is ~9.4.
    # Calibration (2026-12-24, one torch thread as here, seed 0; worker scheduling is what differs between runs):
    # quiet machine 132.7, 143.6, 159.2, 180.5, 184.2, 191.5, 218.1, 403.2; two such runs side by side (4 workers
    # on 2 cores) 52.2, 96.6, 106.3, 114.2, 122.1, 131.7, 184.2, 222.9 -> threshold 40. At 60k steps, the budget
    # before, a quiet machine gave 37.9-177.3 (5 runs) and full-suite runs 44.5 and 24.3: below its threshold of 60.
    model = A3C(
        "MlpPolicy", "CartPole-v1", n_workers=2, seed=0, n_steps=32, learning_rate=1e-3, ent_coef=0.01,
        gae_lambda=0.95, max_grad_norm=0.5, normalize_advantage=True,
        policy_kwargs=dict(net_arch=[64, 64], activation_fn=th.nn.Tanh),
    )  # fmt: skip
    model.learn(100_000)
    mean, _ = evaluate_policy(model, gym.make("CartPole-v1"), n_eval_episodes=10, deterministic=True)
    assert mean >= 40


def test_learns_pendulum():
    # 100k steps, zoo_configs/a3c.yml's Pendulum entry: sb3-trust A2C's Pendulum test settings (RL Zoo's, gSDE,
    # RMSprop 1.5e-3, 8-step rollouts). Calibration: -376.9, -391.7, -449.1, -806.8, -300.7 (untrained ~ -1400)
    # -> threshold -1000
    model = A3C(
        "MlpPolicy", "Pendulum-v1", n_workers=2, seed=0, ent_coef=0.0, max_grad_norm=0.5, n_steps=8,
        gae_lambda=0.9, vf_coef=0.4, gamma=0.9, learning_rate=1.5e-3, use_sde=True,
        policy_kwargs=dict(net_arch=[64, 64], normalize_observations=True, log_std_init=-2, ortho_init=False),
    )  # fmt: skip
    model.learn(100_000)
    mean, _ = evaluate_policy(model, gym.make("Pendulum-v1"), n_eval_episodes=10, deterministic=True)
    assert mean >= -1000


# --- errors, kills, interrupts ---------------------------------------------------------------------------------


class _FailingEnv(gym.Wrapper):
    """CartPole whose ``step`` raises after 300 steps in the worker whose environment was seeded 11."""

    def __init__(self) -> None:
        super().__init__(gym.make("CartPole-v1"))
        self.steps = 0
        self.doomed = False

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.doomed = seed == 11
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.steps += 1
        if self.doomed and self.steps > 300:
            raise RuntimeError("the simulator broke")
        return self.env.step(action)


def test_worker_exception_stops_the_run():
    model = A3C("MlpPolicy", _FailingEnv, n_workers=2, seed=10, policy_kwargs=SMALL)
    with pytest.raises(WorkerError, match=r"^A3C worker 1 raised RuntimeError: the simulator broke$") as info:
        model.learn(100_000)
    assert info.value.worker == 1
    assert "the simulator broke" in info.value.worker_traceback
    assert isinstance(info.value.__cause__, RuntimeError)
    _assert_no_workers_left()


class _KillWorker(BaseCallback):
    def _on_step(self) -> bool:
        if self.num_timesteps == 500:
            os.kill(self.model._pool.processes[1].pid, signal.SIGKILL)
        return True


def test_killed_worker_stops_the_run():
    model = A3C("MlpPolicy", "CartPole-v1", n_workers=2, seed=0, policy_kwargs=SMALL)
    with pytest.raises(WorkerError, match=r"^A3C worker 1 \(pid \d+\) killed by SIGKILL$"):
        model.learn(1_000_000, callback=_KillWorker())
    # noticed while the other worker's reports keep coming (20 ms batches; 30k steps are seconds of its steps)
    assert model.num_timesteps < 30_000
    _assert_no_workers_left()


def test_callback_stop_ends_workers():
    class Stop(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < 700

    model = A3C("MlpPolicy", "CartPole-v1", n_workers=2, seed=0, policy_kwargs=SMALL)
    model.learn(1_000_000, callback=Stop())
    assert model.num_timesteps == 700
    _assert_no_workers_left()


def test_ctrl_c_stops_every_worker(tmp_path):
    script = tmp_path / "run.py"
    pids = tmp_path / "pids"
    script.write_text(
        textwrap.dedent(
            f"""
            import sys
            from stable_baselines3.common.callbacks import BaseCallback
            from sb3_trust.a3c import A3C

            class Announce(BaseCallback):
                def _on_step(self):
                    if self.num_timesteps == 100:
                        pids = [p.pid for p in self.model._pool.processes]
                        open({str(pids)!r}, "w").write(" ".join(map(str, pids)))
                    return True

            if __name__ == "__main__":
                A3C("MlpPolicy", "CartPole-v1", n_workers=2, policy_kwargs=dict(net_arch=[32])).learn(
                    10_000_000, callback=Announce()
                )
            """
        )
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    # SIGINT's default disposition in the child even when this test runs in the background (where it is ignored)
    process = subprocess.Popen(
        [sys.executable, str(script)], env=env, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not pids.exists() or not pids.read_text():
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.1)
    workers = [int(pid) for pid in pids.read_text().split()]
    assert len(workers) == 2
    assert all(Path(f"/proc/{pid}").exists() for pid in workers)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode != 0
    assert stderr.strip().splitlines()[-1] == "KeyboardInterrupt"
    # the workers were joined (reaped) before the main process left: none is still there
    assert not any(Path(f"/proc/{pid}").exists() for pid in workers)


def test_a_script_without_a_main_guard_gets_told_to_add_one(tmp_path):
    """With spawn, each worker imports the main script: without ``if __name__ == "__main__":`` the worker runs
    the script's training code itself and dies (exit status 1) before its work starts. The error says so."""
    script = tmp_path / "unguarded.py"
    script.write_text(
        "from sb3_trust.a3c import A3C\n"
        "A3C('MlpPolicy', 'CartPole-v1', n_workers=1, policy_kwargs=dict(net_arch=[8])).learn(1_000)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert re.fullmatch(
        r"sb3_trust\.a3c\.pool\.WorkerError: A3C worker 0 \(pid \d+\) exited with status 1 before it started, "
        r"while it imported the main module \(its traceback is above\); with the 'spawn' start method every worker "
        r"imports the script that called learn\(\), so that script must start training under "
        r'`if __name__ == "__main__":`',
        last,
    ), last
    # the worker's own traceback, above it, is Python's explanation
    assert "bootstrapping phase" in result.stderr


# --- bad input -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_workers", [0, -1, 1.5, True, "2", None])
def test_n_workers_must_be_a_positive_integer(n_workers):
    with pytest.raises(ValueError, match=r"^n_workers must be"):
        A3C("MlpPolicy", "CartPole-v1", n_workers=n_workers)
    with pytest.raises(ValueError, match=r"^envs_per_worker must be"):
        A3C("MlpPolicy", "CartPole-v1", envs_per_worker=n_workers)


def test_more_workers_than_the_machine_can_start():
    with pytest.raises(ValueError, match=r"^n_workers must be at most \d+ on this machine .*, got 10000000$"):
        A3C("MlpPolicy", "CartPole-v1", n_workers=10_000_000)


def test_env_that_cannot_be_sent_to_a_worker():
    env = gym.make("CartPole-v1")
    env.unwrapped.lock = __import__("threading").Lock()  # a lock cannot be pickled
    with pytest.raises(ValueError, match=r"cannot be sent to a worker process .*pass an env id or a callable"):
        A3C("MlpPolicy", env)
    with pytest.raises(ValueError, match="not a VecEnv"):
        A3C("MlpPolicy", make_vec_env("CartPole-v1", n_envs=2))


def test_other_bad_input():
    with pytest.raises(ValueError, match=r"^A3C shares the statistics of RMSprop or Adam"):
        A3C("MlpPolicy", "CartPole-v1", policy_kwargs=dict(optimizer_class=th.optim.SGD))
    with pytest.raises(ValueError, match=r"^device must be 'cpu' or 'auto'"):
        A3C("MlpPolicy", "CartPole-v1", device="cuda")
    with pytest.raises(ValueError, match=r"^start_method must be one of 'spawn', 'forkserver', got 'fork'"):
        A3C("MlpPolicy", "CartPole-v1", start_method="fork")


# --- everywhere the others are: configs, command line, tuner -----------------------------------------------


def test_shipped_zoo_config_builds():
    from sb3_trust.config import load_zoo_file
    from sb3_trust.training import build_model, resolve_run_config

    path = REPO / "zoo_configs" / "a3c.yml"
    for key in load_zoo_file(path):
        env_id = "Acrobot-v1" if key == "default" else key
        model = build_model(resolve_run_config(algo="a3c", env_id=env_id, config_path=path, seed=0), device="cpu")
        assert isinstance(model, A3C)
        assert model.n_workers == 2


def test_command_line_train_eval_resume(tmp_path, capsys):
    from sb3_trust.cli import main

    out = tmp_path / "run"
    args = ["train", "--algo", "a3c", "--env", "CartPole-v1", "--n-workers", "2", "--n-timesteps", "600"]
    args += ["--seed", "0", "--output", str(out), "--checkpoint-every", "300", "--no-progress-bar"]
    assert main([*args, "-p", "policy_kwargs=dict(net_arch=[16])"]) == 0
    assert load_zoo_file_entry(out / "config.yml")["n_workers"] == 2
    capsys.readouterr()
    assert main(["eval", str(out / "model.zip"), "--n-episodes", "2", "--json"]) == 0
    assert '"algo": "a3c"' in capsys.readouterr().out
    # resume: the run as if stopped after its first checkpoint
    (out / "model.zip").unlink()
    (out / "evaluation.json").unlink()
    (out / "checkpoints" / "checkpoint_600_steps.zip").unlink()
    assert main(["train", "--resume", str(out), "--no-progress-bar"]) == 0
    assert "resuming from" in capsys.readouterr().err
    assert A3C.load(out / "model.zip").num_timesteps == 600
    _assert_no_workers_left()


def load_zoo_file_entry(path: Path) -> dict:
    from sb3_trust.config import load_zoo_file

    return next(iter(load_zoo_file(path).values()))


def test_command_line_bad_input(capsys):
    from sb3_trust.cli import main

    assert main(["train", "--algo", "ppo", "--env", "CartPole-v1", "--n-workers", "2"]) == 2
    assert capsys.readouterr().err.strip() == (
        "sb3-trust: error: --n-workers is for --algo a3c (--algo ppo steps --n-envs environments)"
    )
    args = ["train", "--algo", "a3c", "--env", "CartPole-v1", "--n-envs", "2", "--n-timesteps", "10"]
    assert main([*args, "-p", "envs_per_worker=3"]) == 2
    assert capsys.readouterr().err.strip() == (
        "sb3-trust: error: a3c's n_envs is its envs_per_worker: give one of them, not n_envs=2 and envs_per_worker=3"
    )


def test_n_envs_are_environments_per_worker(tmp_path):
    from sb3_trust.config import BadInput
    from sb3_trust.training import build_model, resolve_run_config
    from sb3_trust.zoo import translate_entry

    run = resolve_run_config(algo="a3c", env_id="CartPole-v1", n_envs=3, seed=0)
    # the run holds it as the hyperparameter (config.yml, --resume): the workers' count, not a VecEnv's
    assert (run.n_envs, run.hyperparameters["envs_per_worker"]) == (1, 3)
    model = build_model(run, device="cpu")
    assert (model.n_workers, model.envs_per_worker) == (2, 3)
    run = resolve_run_config(algo="a3c", env_id="CartPole-v1", overrides=["envs_per_worker=2"], seed=0)
    assert build_model(run, device="cpu").envs_per_worker == 2
    # an explicit envs_per_worker, 1 included, that differs from n_envs is refused
    with pytest.raises(BadInput, match=r"^a3c.s n_envs is its envs_per_worker: give one of them, not n_envs=3 and"):
        resolve_run_config(algo="a3c", env_id="CartPole-v1", n_envs=3, overrides=["envs_per_worker=1"])
    # rl_zoo3 gets the same: an entry with n_envs 4 becomes 4 environments per worker, rl_zoo3's n_envs 1
    config = tmp_path / "a3c.yml"
    config.write_text("CartPole-v1:\n  n_envs: 4\n  n_workers: 2\n")
    entry = translate_entry(config, algo="a3c", env_id="CartPole-v1")
    assert (entry["n_envs"], entry["envs_per_worker"]) == (1, 4)


def test_tuner_space():
    from sb3_trust.presets import preset_kwargs
    from sb3_trust.tuning.spaces import search_space

    base = preset_kwargs("a3c", "default") | {"n_steps": 5}
    space = search_space("a3c", base, mode="spec")
    assert [d.name for d in space.dimensions] == ["learning_rate", "gamma", "gae_lambda", "n_steps", "ent_coef"]
    # the task search: A2C's dimensions with short rollouts and the shared optimizer, which the preset leaves at
    # A3C's constructor default (RMSprop)
    space = search_space("a3c", base, mode="task")
    names = [d.name for d in space.dimensions]
    assert names[0] == "n_steps"
    assert names[-1] == "use_rms_prop"
    assert "optimizer_class" not in names
    n_steps = next(d for d in space.dimensions if d.name == "n_steps")
    assert n_steps.choices == (5, 8, 16, 32)
