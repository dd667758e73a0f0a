# Best trial (2, value 1005.38) of study 'ppo-Hopper-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Hopper-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/ppo-Hopper-v5-1m/base.yml --output docs/studies/ppo-Hopper-v5-1m-paired --max-trials 3 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=tanh,batch_size=128,clip_range=0.3974627919911912,ent_coef=9.053635993873214e-05,gae_lambda=0.8123422578775631,learning_rate=5.18301414199543e-05,learning_rate_schedule=constant,log_std_init=0.19063788590051334,max_grad_norm=0.9289366112350942,n_epochs=2,n_steps=128,gamma=0.993898895822844,use_sde=False,vf_coef=0.13855964761386447 --enqueue activation_fn=tanh,batch_size=64,clip_range=0.3981511299789432,ent_coef=0.07245200910581052,gae_lambda=0.8008921483194182,learning_rate=1.1694371123780548e-05,learning_rate_schedule=linear,log_std_init=0.9443102826185243,max_grad_norm=0.3138768014900554,n_epochs=1,n_steps=128,gamma=0.9998826032207256,use_sde=False,vf_coef=0.6114507188645202
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Hopper-v5 --config docs/studies/ppo-Hopper-v5-1m-paired/best.yml
Hopper-v5:
  n_timesteps: 1000000
  n_envs: 1
  policy: MlpPolicy
  learning_rate: lin_1.1694371123780548e-05
  n_steps: 128
  batch_size: 64
  n_epochs: 1
  gamma: 0.9998826032207256
  gae_lambda: 0.8008921483194182
  clip_range: 0.3981511299789432
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.07245200910581052
  vf_coef: 0.6114507188645202
  max_grad_norm: 0.3138768014900554
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  desired_kl: null
  critic_learning_rate: null
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, log_std_init=0.9443102826185243, ortho_init=False,
    activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))
