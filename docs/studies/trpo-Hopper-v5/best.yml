# Best trial (0, value 3048.73) of study 'trpo-Hopper-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env Hopper-v5 --n-trials 30 --n-timesteps 300000 --search task --config zoo_configs/trpo.yml --output docs/studies/trpo-Hopper-v5 --max-trials 30 --n-jobs 2 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 5 --pruner median --sampler tpe --n-startup-trials 5 --seed 0
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env Hopper-v5 --config docs/studies/trpo-Hopper-v5/best.yml
Hopper-v5:
  n_timesteps: 300000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: 0.0001
  n_steps: 2048
  batch_size: 128
  gamma: 0.995
  cg_max_steps: 15
  cg_damping: 0.1
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 15
  gae_lambda: 0.97
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.01
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
