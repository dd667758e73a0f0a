# Best trial (17, value 5418.96) of study 'trpo-Ant-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env Ant-v5 --n-trials 30 --n-timesteps 1000000 --search task --config docs/studies/trpo-Ant-v5-1m/base.yml --output docs/studies/trpo-Ant-v5-1m --max-trials 30 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env Ant-v5 --config docs/studies/trpo-Ant-v5-1m/best.yml
Ant-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  env_kwargs:
    include_cfrc_ext_in_observation: false
  learning_rate: 0.0014306751365512748
  n_steps: 2048
  batch_size: 512
  gamma: 0.9568494080600405
  cg_max_steps: 25
  cg_damping: 0.052344241288581304
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 8
  gae_lambda: 0.8993399470395105
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.011814113395328747
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
