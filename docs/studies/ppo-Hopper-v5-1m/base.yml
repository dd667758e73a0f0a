# RL Zoo's tuned entry as the benchmark's rl-zoo entry trains it: rl_zoo3 2.9.2 hyperparams/ppo.yml Hopper-v4
Hopper-v5:
  learning_rate: 9.80828e-05
  n_steps: 512
  batch_size: 32
  n_epochs: 5
  gamma: 0.999
  gae_lambda: 0.99
  clip_range: 0.2
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.00229519
  vf_coef: 0.835671
  max_grad_norm: 0.7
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
