# Configurations of the runs of scripts/bench_mujoco.py, keyed by the CSV's `config` column
717c31b070e6:
  algo: trpo
  env: HalfCheetah-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/trpo.yml HalfCheetah-v4
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    batch_size: 128
    n_steps: 1024
    gamma: 0.99
    gae_lambda: 0.95
    sub_sampling_factor: 1
    cg_max_steps: 25
    cg_damping: 0.1
    n_critic_updates: 20
    learning_rate: 0.001
    target_kl: 0.04
  resolved:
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
    target_kl: 0.04
    sub_sampling_factor: 1
    ent_coef: 0.0
    kl_action_reduction: mean
    fisher_vector_product: analytic
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))
f8e1e36f9e81:
  algo: trpo
  env: Hopper-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/trpo.yml Hopper-v4
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    batch_size: 128
    n_steps: 1024
    gamma: 0.99
    gae_lambda: 0.95
    sub_sampling_factor: 1
    cg_max_steps: 25
    cg_damping: 0.1
    n_critic_updates: 20
    learning_rate: 0.001
  resolved:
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
0735475f2794:
  algo: trpo
  env: Walker2d-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/trpo.yml Walker2d-v4
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    batch_size: 128
    n_steps: 1024
    gamma: 0.99
    gae_lambda: 0.95
    sub_sampling_factor: 1
    cg_max_steps: 25
    cg_damping: 0.1
    n_critic_updates: 20
    learning_rate: 0.001
  resolved:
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
2dd147e5ee69:
  algo: trpo
  env: Walker2d-v5
  entry: sb3-trust
  source: zoo_configs/trpo.yml Walker2d-v5
  entry_as_given:
    normalize: true
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: 0.00012037096432444927
    gamma: 0.9954969894728047
    gae_lambda: 0.8907050637809222
    n_critic_updates: 19
    target_kl: 0.02825781340614622
    cg_damping: 0.1193534982714963
    policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
    learning_rate: 0.00012037096432444927
    n_steps: 2048
    batch_size: 128
    gamma: 0.9954969894728047
    cg_max_steps: 15
    cg_damping: 0.1193534982714963
    line_search_shrinking_factor: 0.8
    line_search_max_iter: 10
    n_critic_updates: 19
    gae_lambda: 0.8907050637809222
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    normalize_advantage: true
    target_kl: 0.02825781340614622
    sub_sampling_factor: 1
    ent_coef: 0.0
    kl_action_reduction: mean
    fisher_vector_product: analytic
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[256, 256], vf=[256, 256]),
      activation_fn=nn.Tanh)
289b87539454:
  algo: trpo
  env: Hopper-v5
  entry: sb3-trust
  source: zoo_configs/trpo.yml Hopper-v5
  entry_as_given:
    normalize: true
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: 0.0001
    gamma: 0.995
    gae_lambda: 0.97
    n_critic_updates: 15
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
    learning_rate: 0.0001
    n_steps: 2048
    batch_size: 128
    gamma: 0.995
    cg_max_steps: 15
    cg_damping: 0.1
    line_search_shrinking_factor: 0.8
    line_search_max_iter: 10
    n_critic_updates: 15
    gae_lambda: 0.97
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
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
6c1904c4569f:
  algo: trpo
  env: Ant-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/trpo.yml Ant-v4
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    batch_size: 128
    n_steps: 1024
    gamma: 0.99
    gae_lambda: 0.95
    sub_sampling_factor: 1
    cg_max_steps: 25
    cg_damping: 0.1
    n_critic_updates: 20
    learning_rate: 0.001
  resolved:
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
