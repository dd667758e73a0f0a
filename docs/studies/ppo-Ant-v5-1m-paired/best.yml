# Best trial (4, value 4128.34) of study 'ppo-Ant-v5-config-task', made by:
#   sb3-trust tune --algo ppo --env Ant-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/ppo-Ant-v5-1m/base.yml --output docs/studies/ppo-Ant-v5-1m-paired --max-trials 3 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=tanh,batch_size=512,clip_range=0.24303757574783175,ent_coef=0.006547834389672447,gae_lambda=0.9112677999691928,learning_rate=0.0010093485956882858,learning_rate_schedule=linear,log_std_init=-0.8219343679693446,max_grad_norm=0.7371126628843194,n_epochs=9,n_steps=512,gamma=0.9962980212904283,use_sde=False,vf_coef=0.6719953760563265 --enqueue activation_fn=tanh,batch_size=512,clip_range=0.26470376000927,ent_coef=0.0016116428132680017,gae_lambda=0.9260714269728666,learning_rate=0.002436823106813083,learning_rate_schedule=linear,log_std_init=-0.6982384592458091,max_grad_norm=0.6078281241944361,n_epochs=8,n_steps=512,gamma=0.997482372613506,use_sde=False,vf_coef=0.6999758782787648
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo ppo --env Ant-v5 --config docs/studies/ppo-Ant-v5-1m-paired/best.yml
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
