# RL Zoo's tuned entry as the benchmark's rl-zoo entry trains it: rl_zoo3 2.9.2 hyperparams/ppo.yml Ant-v4
# on Ant-v5 without the contact forces in the observation, as the v3 env of its published results had them
# (all zeros under MuJoCo 2.0, openai/gym#1541): 27 numbers instead of 105, the same reward
Ant-v5:
  learning_rate: 0.0003
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  clip_range_vf: null
  normalize_advantage: minibatch
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: false
  sde_sample_freq: -1
  rollout_buffer_class: null
  rollout_buffer_kwargs: null
  target_kl: null
  stats_window_size: 100
  desired_kl: null
  critic_learning_rate: null
  normalize: true
  n_timesteps: 1000000.0
  policy: MlpPolicy
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))
  env_kwargs:
    include_cfrc_ext_in_observation: false
