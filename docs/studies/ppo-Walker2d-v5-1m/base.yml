# RL Zoo's tuned entry as the benchmark's rl-zoo entry trains it: rl_zoo3 2.9.2 hyperparams/ppo.yml Walker2d-v4
Walker2d-v5:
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
  max_grad_norm: 1
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  stats_window_size: 100
  desired_kl: null
  critic_learning_rate: null
  normalize: true
  n_envs: 1
  policy: MlpPolicy
  n_timesteps: 1000000.0
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))
