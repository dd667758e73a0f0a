# RL Zoo's tuned entry as the benchmark's rl-zoo entry trains it: rl_zoo3 2.9.2 hyperparams/ppo.yml HalfCheetah-v4
HalfCheetah-v5:
  learning_rate: 2.0633e-05
  n_steps: 512
  batch_size: 64
  n_epochs: 20
  gamma: 0.98
  gae_lambda: 0.92
  clip_range: 0.1
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.000401762
  vf_coef: 0.58096
  max_grad_norm: 0.8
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
  policy_kwargs: dict(log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU, net_arch=dict(pi=[256,
    256], vf=[256, 256]))
