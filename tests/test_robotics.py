"""Goal-conditioned Fetch environments (gymnasium-robotics) train with all three algorithms."""

from __future__ import annotations

import csv

import gymnasium as gym
import pytest
from stable_baselines3.common.logger import configure

from sb3_trust import A2C, PPO, TRPO


def test_import_registers_fetch_environments():
    # `import sb3_trust` is the only step needed (it registers gymnasium-robotics)
    env = gym.make("FetchReach-v4")
    assert isinstance(env.observation_space, gym.spaces.Dict)
    env.close()


@pytest.mark.parametrize("env_id", ["FetchReach-v4", "FetchReachDense-v4", "FetchPush-v4"])
@pytest.mark.parametrize("algo", [TRPO, PPO, A2C])
def test_fetch_trains_and_logs_success_rate(algo, env_id, tmp_path):
    kwargs = dict(n_steps=50) if algo is A2C else dict(n_steps=100, batch_size=50)
    model = algo(
        "MultiInputPolicy",
        env_id,
        seed=0,
        policy_kwargs=dict(normalize_observations=True, net_arch=dict(pi=[32], vf=[32])),
        **kwargs,
    )
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(200, log_interval=1)
    # Fetch episodes last 50 steps: 4 episodes, each ending with info["is_success"]
    assert len(model.ep_success_buffer) == 4
    with open(tmp_path / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    rates = [float(r["rollout/success_rate"]) for r in rows if r.get("rollout/success_rate")]
    assert rates
    assert all(0.0 <= r <= 1.0 for r in rates)
