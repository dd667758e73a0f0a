# sb3-trust A3C hyperparameters in the RL Zoo format: keys are env ids, plus `default` for any other env.
#   sb3-trust train --algo a3c --env CartPole-v1 --config zoo_configs/a3c.yml --n-workers 2
# RL Zoo's own train with sb3-trust's A3C (pip install 'sb3-trust[zoo]'):
#   python -m sb3_trust.zoo --algo trust_a3c --env CartPole-v1 --conf-file zoo_configs/a3c.yml
# n_workers is A3C's number of worker processes; n_envs (or envs_per_worker) the environments each steps together.
# `normalize: true` is sb3-trust's in-model normalization, its statistics shared by the workers and saved in the zip.

# The specification's default preset (sb3_trust.presets "default", mapped as for A2C). Not measured.
default:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_workers: 2
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  vf_coef: 0.5
  ent_coef: 0.01
  max_grad_norm: 0.5

# 32-step rollouts, RMSprop 1e-3, a little entropy, normalized advantages and clipping, a 64-64 Tanh trunk: the
# settings of tests/test_a3c.py::test_learns_cartpole. Measured (2 workers, 30k steps, 10 deterministic episodes,
# seeds 0-4, on a shared 2-core machine, 2026-12-17): 116.8, 193.4, 95.5, 157.5, 91.4 (not converged).
CartPole-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_workers: 2
  n_steps: 32
  learning_rate: !!float 1e-3
  ent_coef: 0.01
  gae_lambda: 0.95
  max_grad_norm: 0.5
  normalize_advantage: true
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"

# sb3-trust A2C's Pendulum learning test (RL Zoo's A2C settings: gSDE, RMSprop, 8-step rollouts) with lr 1.5e-3:
# the settings of tests/test_a3c.py::test_learns_pendulum. Measured (2 workers, 100k steps, 10 deterministic
# episodes, seeds 0-4, 2026-12-17): -376.9, -391.7, -449.1, -806.8, -300.7. Without gSDE (Adam 1e-3, log-std -1)
# neither A3C nor A2C learned in 60k steps (-1392 and -1428, seed 0).
Pendulum-v1:
  normalize: true
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_workers: 2
  learning_rate: !!float 1.5e-3
  n_steps: 8
  gamma: 0.9
  gae_lambda: 0.9
  vf_coef: 0.4
  ent_coef: 0.0
  max_grad_norm: 0.5
  use_sde: true
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2, ortho_init=False)"
