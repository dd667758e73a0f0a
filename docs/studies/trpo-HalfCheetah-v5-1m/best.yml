# Best trial (15, value 4850.27) of study 'trpo-HalfCheetah-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env HalfCheetah-v5 --n-trials 30 --n-timesteps 1000000 --search task --config docs/studies/trpo-HalfCheetah-v5-1m/base.yml --output docs/studies/trpo-HalfCheetah-v5-1m --max-trials 30 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env HalfCheetah-v5 --config docs/studies/trpo-HalfCheetah-v5-1m/best.yml
HalfCheetah-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  learning_rate: 0.0008353358178033866
  n_steps: 2048
  batch_size: 64
  gamma: 0.9970742274667862
  cg_max_steps: 25
  cg_damping: 0.004233759332765676
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 22
  gae_lambda: 0.8747947060867521
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.01679832921759442
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)
