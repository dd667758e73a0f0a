# Best trial (25, value 3309.37) of study 'trpo-Hopper-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env Hopper-v5 --n-trials 30 --n-timesteps 1000000 --search task --config docs/studies/trpo-Hopper-v5-1m/base.yml --output docs/studies/trpo-Hopper-v5-1m --max-trials 30 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env Hopper-v5 --config docs/studies/trpo-Hopper-v5-1m/best.yml
Hopper-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  learning_rate: 0.0011468249365275847
  n_steps: 1024
  batch_size: 64
  gamma: 0.9973768828925346
  cg_max_steps: 25
  cg_damping: 0.08667558394966766
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 23
  gae_lambda: 0.9634812492838348
  use_sde: true
  sde_sample_freq: 16
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.0374281542304653
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
