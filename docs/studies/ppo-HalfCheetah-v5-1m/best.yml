# Best trial (0, value 4819.63) of study 'ppo-HalfCheetah-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env HalfCheetah-v5 --n-trials 20 --n-timesteps 1000000 --search task --config docs/studies/ppo-HalfCheetah-v5-1m/base.yml --output docs/studies/ppo-HalfCheetah-v5-1m --max-trials 20 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env HalfCheetah-v5 --config docs/studies/ppo-HalfCheetah-v5-1m/best.yml
HalfCheetah-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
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
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU,
    net_arch=dict(pi=[256, 256], vf=[256, 256]))
