# Best trial (0, value 3715.26) of study 'ppo-Walker2d-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Walker2d-v5 --n-trials 20 --n-timesteps 1000000 --search task --config docs/studies/ppo-Walker2d-v5-1m/base.yml --output docs/studies/ppo-Walker2d-v5-1m --max-trials 20 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Walker2d-v5 --config docs/studies/ppo-Walker2d-v5-1m/best.yml
Walker2d-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: 5.05041e-05
  n_steps: 512
  batch_size: 32
  n_epochs: 20
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.000585045
  vf_coef: 0.871923
  max_grad_norm: 1.0
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))
