# A candidate for the paired confirmation of the PPO Walker2d-v5 1M-step study (scripts/confirm_verdict.py
# --candidate): the entry zoo_configs/ppo.yml shipped before the study (commit 71690a5: the locomotion preset
# under sb3-trust's PPO defaults, its 256-256 Tanh network).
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
