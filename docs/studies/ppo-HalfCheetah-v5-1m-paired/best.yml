# Best trial (0, value 3754.93) of study 'ppo-HalfCheetah-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env HalfCheetah-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/ppo-HalfCheetah-v5-1m/base.yml --output docs/studies/ppo-HalfCheetah-v5-1m-paired --max-trials 3 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=relu,batch_size=256,clip_range=0.10297250219914861,ent_coef=0.005047416940043343,gae_lambda=0.957776445674523,learning_rate=0.00017263233224488743,learning_rate_schedule=constant,log_std_init=-2.4585585212615153,max_grad_norm=1.5219952286148017,n_epochs=13,n_steps=4096,gamma=0.9984536984518299,use_sde=False,vf_coef=0.30656500689729627 --enqueue activation_fn=relu,batch_size=256,clip_range=0.10613575486666899,ent_coef=0.002279110206554718,gae_lambda=0.9539310929155498,learning_rate=4.351531776423267e-05,learning_rate_schedule=constant,log_std_init=-2.3826774540050373,max_grad_norm=1.5293766639688684,n_epochs=12,n_steps=4096,gamma=0.9978599119183598,use_sde=False,vf_coef=0.35388835516577843
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env HalfCheetah-v5 --config docs/studies/ppo-HalfCheetah-v5-1m-paired/best.yml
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
