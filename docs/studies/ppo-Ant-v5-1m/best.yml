# Best trial (15, value 3025.28) of study 'ppo-Ant-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Ant-v5 --n-trials 20 --n-timesteps 1000000 --search task --config docs/studies/ppo-Ant-v5-1m/base.yml --output docs/studies/ppo-Ant-v5-1m --max-trials 20 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Ant-v5 --config docs/studies/ppo-Ant-v5-1m/best.yml
Ant-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  env_kwargs:
    include_cfrc_ext_in_observation: false
  learning_rate: lin_0.0010093485956882858
  n_steps: 512
  batch_size: 512
  n_epochs: 9
  gamma: 0.9962980212904283
  gae_lambda: 0.9112677999691928
  clip_range: 0.24303757574783175
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.006547834389672447
  vf_coef: 0.6719953760563265
  max_grad_norm: 0.7371126628843194
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh,
    log_std_init=-0.8219343679693446)
