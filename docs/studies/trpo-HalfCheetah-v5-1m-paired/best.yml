# Best trial (2, value 4879.19) of study 'trpo-HalfCheetah-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env HalfCheetah-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/trpo-HalfCheetah-v5-1m/base.yml --output docs/studies/trpo-HalfCheetah-v5-1m-paired --max-trials 3 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=relu,batch_size=64,cg_damping=0.004233759332765676,gae_lambda=0.8747947060867521,learning_rate=0.0008353358178033866,n_critic_updates=22,n_steps=2048,gamma=0.9970742274667862,target_kl=0.01679832921759442,use_sde=False --enqueue activation_fn=relu,batch_size=128,cg_damping=0.17134153712839736,gae_lambda=0.9233692149154568,learning_rate=0.0004646160759056585,n_critic_updates=14,n_steps=64,gamma=0.998573860030369,target_kl=0.00502098751698387,use_sde=False
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env HalfCheetah-v5 --config docs/studies/trpo-HalfCheetah-v5-1m-paired/best.yml
HalfCheetah-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  learning_rate: 0.0004646160759056585
  n_steps: 64
  batch_size: 128
  gamma: 0.998573860030369
  cg_max_steps: 25
  cg_damping: 0.17134153712839736
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 14
  gae_lambda: 0.9233692149154568
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.00502098751698387
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)
