# Best trial (0, value 2935.05) of study 'trpo-Hopper-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env Hopper-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/trpo-Hopper-v5-1m/base.yml --output docs/studies/trpo-Hopper-v5-1m-confirm --max-trials 3 --n-jobs 1 --n-seeds 3 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 1000 --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=tanh,batch_size=64,cg_damping=0.08667558394966766,gae_lambda=0.9634812492838348,learning_rate=0.0011468249365275847,n_critic_updates=23,n_steps=1024,gamma=0.9973768828925346,sde_sample_freq=16,target_kl=0.0374281542304653,use_sde=True --enqueue activation_fn=tanh,batch_size=1024,cg_damping=0.07943906072133447,gae_lambda=0.930246942204869,learning_rate=0.00019919895690226021,n_critic_updates=22,n_steps=1024,gamma=0.9972534366648537,sde_sample_freq=16,target_kl=0.0619020284073595,use_sde=True
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env Hopper-v5 --config docs/studies/trpo-Hopper-v5-1m-confirm/best.yml
Hopper-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  learning_rate: 0.001
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  cg_max_steps: 25
  cg_damping: 0.1
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 20
  gae_lambda: 0.95
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.01
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))
