# Best trial (1, value 3843.42) of study 'trpo-Ant-v5-config-task', made by:
#   sb3-trust tune --algo trpo --env Ant-v5 --n-trials 3 --n-timesteps 1000000 --search task --config docs/studies/trpo-Ant-v5-1m/base.yml --output docs/studies/trpo-Ant-v5-1m-paired --max-trials 3 --n-jobs 1 --n-seeds 5 --n-evaluations 5 --n-eval-episodes 10 --objective last --pruner none --sampler tpe --n-startup-trials 5 --seed 2000 --same-seeds --fixed net_arch normalize_observations normalize_rewards --enqueue activation_fn=tanh,batch_size=512,cg_damping=0.052344241288581304,gae_lambda=0.8993399470395105,learning_rate=0.0014306751365512748,n_critic_updates=8,n_steps=2048,gamma=0.9568494080600405,target_kl=0.011814113395328747,use_sde=False --enqueue activation_fn=tanh,batch_size=256,cg_damping=0.08766931303195062,gae_lambda=0.9566013610590278,learning_rate=0.0008435163425203864,n_critic_updates=15,n_steps=1024,gamma=0.9581503089315372,target_kl=0.005273481207982396,use_sde=False
# Train it (RL Zoo format, constructor argument names):
#   sb3-trust train --algo trpo --env Ant-v5 --config docs/studies/trpo-Ant-v5-1m-paired/best.yml
Ant-v5:
  n_timesteps: 1000000
  n_envs: 2
  policy: MlpPolicy
  env_kwargs:
    include_cfrc_ext_in_observation: false
  learning_rate: 0.0014306751365512748
  n_steps: 2048
  batch_size: 512
  gamma: 0.9568494080600405
  cg_max_steps: 25
  cg_damping: 0.052344241288581304
  line_search_shrinking_factor: 0.8
  line_search_max_iter: 10
  n_critic_updates: 8
  gae_lambda: 0.8993399470395105
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  normalize_advantage: true
  target_kl: 0.011814113395328747
  sub_sampling_factor: 1
  ent_coef: 0.0
  kl_action_reduction: mean
  fisher_vector_product: analytic
  non_finite: raise
  stats_window_size: 100
  policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)
