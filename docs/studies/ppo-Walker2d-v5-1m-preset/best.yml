# Best trial (0, value 3801.74) of study 'ppo-Walker2d-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Walker2d-v5 --n-trials 1 --n-timesteps 1000000 --search task --config docs/studies/ppo-Walker2d-v5-1m-preset/base.yml --output docs/studies/ppo-Walker2d-v5-1m-preset --max-trials 1 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Walker2d-v5 --config docs/studies/ppo-Walker2d-v5-1m-preset/best.yml
Walker2d-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: 0.0001
  n_steps: 2048
  batch_size: 64
  n_epochs: 15
  gamma: 0.995
  gae_lambda: 0.97
  clip_range: 0.2
  clip_range_vf: null
  normalize_advantage: true
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
