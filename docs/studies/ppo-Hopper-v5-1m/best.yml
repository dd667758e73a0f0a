# Best trial (10, value 1017.62) of study 'ppo-Hopper-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Hopper-v5 --n-trials 20 --n-timesteps 1000000 --search task --config docs/studies/ppo-Hopper-v5-1m/base.yml --output docs/studies/ppo-Hopper-v5-1m --max-trials 20 --n-jobs 1 --n-seeds 1 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner median --sampler tpe --n-startup-trials 5 --seed 0 --fixed net_arch normalize_observations normalize_rewards
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Hopper-v5 --config docs/studies/ppo-Hopper-v5-1m/best.yml
Hopper-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: 5.18301414199543e-05
  n_steps: 128
  batch_size: 128
  n_epochs: 2
  gamma: 0.993898895822844
  gae_lambda: 0.8123422578775631
  clip_range: 0.3974627919911912
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 9.053635993873214e-05
  vf_coef: 0.13855964761386447
  max_grad_norm: 0.9289366112350942
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, log_std_init=0.19063788590051334, ortho_init=False,
    activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))
