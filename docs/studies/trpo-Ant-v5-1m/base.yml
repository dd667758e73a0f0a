# RL Zoo's tuned entry as the benchmark's rl-zoo entry trains it: rl_zoo3 2.9.2 hyperparams/trpo.yml Ant-v4
# on Ant-v5 without the contact forces in the observation, as the v3 env of its published results had them
# (all zeros under MuJoCo 2.0, openai/gym#1541): 27 numbers instead of 105, the same reward
Ant-v5:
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
  stats_window_size: 100
  ent_coef: 0.0
  kl_action_reduction: mean
  normalize: true
  n_envs: 2
  n_timesteps: 1000000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))
  env_kwargs:
    include_cfrc_ext_in_observation: false
