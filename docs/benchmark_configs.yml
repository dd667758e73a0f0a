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
5bc838bfe583:
  algo: ppo
  env: Hopper-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/ppo.yml Hopper-v4
  entry_as_given:
    normalize: true
    n_envs: 1
    policy: MlpPolicy
    n_timesteps: 1000000.0
    batch_size: 32
    n_steps: 512
    gamma: 0.999
    learning_rate: 9.80828e-05
    ent_coef: 0.00229519
    clip_range: 0.2
    n_epochs: 5
    gae_lambda: 0.99
    max_grad_norm: 0.7
    vf_coef: 0.835671
    policy_kwargs: dict( log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU, net_arch=dict(pi=[256, 256], vf=[256, 256])
      )
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
    learning_rate: 9.80828e-05
    n_steps: 512
    batch_size: 32
    n_epochs: 5
    gamma: 0.999
    gae_lambda: 0.99
    clip_range: 0.2
    clip_range_vf: null
    normalize_advantage: minibatch
    ent_coef: 0.00229519
    vf_coef: 0.835671
    max_grad_norm: 0.7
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
70b668130c68:
  algo: ppo
  env: HalfCheetah-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/ppo.yml HalfCheetah-v4
  entry_as_given:
    normalize: true
    n_envs: 1
    policy: MlpPolicy
    n_timesteps: 1000000.0
    batch_size: 64
    n_steps: 512
    gamma: 0.98
    learning_rate: 2.0633e-05
    ent_coef: 0.000401762
    clip_range: 0.1
    n_epochs: 20
    gae_lambda: 0.92
    max_grad_norm: 0.8
    vf_coef: 0.58096
    policy_kwargs: dict( log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU, net_arch=dict(pi=[256, 256], vf=[256, 256])
      )
  resolved:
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
9a093fbd9559:
  algo: trpo
  env: HalfCheetah-v5
  entry: sb3-trust
  source: zoo_configs/trpo.yml HalfCheetah-v5
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: 0.0004646160759056585
    n_steps: 64
    batch_size: 128
    gamma: 0.998573860030369
    gae_lambda: 0.9233692149154568
    n_critic_updates: 14
    cg_max_steps: 25
    cg_damping: 0.17134153712839736
    target_kl: 0.00502098751698387
    sub_sampling_factor: 1
    policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)
  resolved:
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
d3c49652aff0:
  algo: ppo
  env: Walker2d-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/ppo.yml Walker2d-v4
  entry_as_given:
    normalize: true
    n_envs: 1
    policy: MlpPolicy
    n_timesteps: 1000000.0
    batch_size: 32
    n_steps: 512
    gamma: 0.99
    learning_rate: 5.05041e-05
    ent_coef: 0.000585045
    clip_range: 0.1
    n_epochs: 20
    gae_lambda: 0.95
    max_grad_norm: 1
    vf_coef: 0.871923
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
    learning_rate: 5.05041e-05
    n_steps: 512
    batch_size: 32
    n_epochs: 20
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.1
    clip_range_vf: null
    normalize_advantage: minibatch
    ent_coef: 0.000585045
    vf_coef: 0.871923
    max_grad_norm: 1.0
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    target_kl: null
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))
e28219a0dd03:
  algo: ppo
  env: Ant-v5
  entry: rl-zoo
  source: rl_zoo3 2.9.2 hyperparams/ppo.yml Ant-v4
  entry_as_given:
    normalize: true
    n_timesteps: 1000000.0
    policy: MlpPolicy
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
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
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))
4d1463ff4496:
  algo: ppo
  env: FetchReach-v4
  entry: sb3-trust
  source: zoo_configs/ppo.yml FetchReach-v4
  entry_as_given:
    normalize: true
    n_timesteps: 500000.0
    policy: MultiInputPolicy
    learning_rate: 0.0003
    gamma: 0.95
    gae_lambda: 0.95
    clip_range: 0.2
    n_epochs: 10
    n_envs: 8
    n_steps: 256
    batch_size: 256
  resolved:
    n_timesteps: 500000
    n_envs: 8
    policy: MultiInputPolicy
    learning_rate: 0.0003
    n_steps: 256
    batch_size: 256
    n_epochs: 10
    gamma: 0.95
    gae_lambda: 0.95
    clip_range: 0.2
    clip_range_vf: null
    normalize_advantage: true
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    target_kl: null
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
9507d49bcbb6:
  algo: ppo
  env: FetchReach-v4
  entry: never-moves
  source: zero actions, no training
  entry_as_given:
    actions: zeros
    training: none
  resolved:
    actions: zeros
    env_wrapper: null
    rollout: 2048
00013ce78e57:
  algo: trpo
  env: Ant-v5
  entry: sb3-trust
  source: zoo_configs/trpo.yml Ant-v5
  entry_as_given:
    normalize: true
    n_envs: 2
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: 0.001
    n_steps: 1024
    batch_size: 128
    gamma: 0.99
    gae_lambda: 0.95
    n_critic_updates: 20
    cg_max_steps: 25
    cg_damping: 0.1
    target_kl: 0.01
    sub_sampling_factor: 1
    policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))
    env_kwargs:
      include_cfrc_ext_in_observation: false
  resolved:
    n_timesteps: 1000000
    n_envs: 2
    policy: MlpPolicy
    env_kwargs:
      include_cfrc_ext_in_observation: false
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
b6942a6834fb:
  algo: ppo
  env: FetchPushDense-v4
  entry: never-moves
  source: zero actions, no training
  entry_as_given:
    actions: zeros
    training: none
  resolved:
    actions: zeros
    env_wrapper: null
    rollout: 2048
a903545b3cca:
  algo: ppo
  env: FetchPushDense-v4
  entry: sb3-trust
  source: zoo_configs/ppo.yml FetchPushDense-v4
  entry_as_given:
    normalize: true
    n_timesteps: 1000000.0
    policy: MultiInputPolicy
    learning_rate: 0.0003
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    n_epochs: 10
    n_envs: 16
    n_steps: 128
    batch_size: 512
  resolved:
    n_timesteps: 1000000
    n_envs: 16
    policy: MultiInputPolicy
    learning_rate: 0.0003
    n_steps: 128
    batch_size: 512
    n_epochs: 10
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    clip_range_vf: null
    normalize_advantage: true
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    target_kl: null
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
442ceee938b7:
  algo: ppo
  env: FetchPush-v4
  entry: never-moves
  source: zero actions, no training
  entry_as_given:
    actions: zeros
    training: none
  resolved:
    actions: zeros
    env_wrapper: null
    rollout: 2048
dadc4c643fdf:
  algo: ppo
  env: FetchPush-v4
  entry: sb3-trust
  source: zoo_configs/ppo.yml FetchPush-v4
  entry_as_given:
    normalize: true
    n_timesteps: 1000000.0
    policy: MultiInputPolicy
    learning_rate: 0.0003
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    n_epochs: 10
    n_envs: 16
    n_steps: 128
    batch_size: 512
  resolved:
    n_timesteps: 1000000
    n_envs: 16
    policy: MultiInputPolicy
    learning_rate: 0.0003
    n_steps: 128
    batch_size: 512
    n_epochs: 10
    gamma: 0.98
    gae_lambda: 0.95
    clip_range: 0.2
    clip_range_vf: null
    normalize_advantage: true
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    target_kl: null
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
ef71977dd003:
  algo: ppo
  env: Hopper-v5
  entry: sb3-trust
  source: zoo_configs/ppo.yml Hopper-v5
  entry_as_given:
    normalize: true
    n_envs: 1
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: 0.0001
    n_steps: 2048
    batch_size: 64
    n_epochs: 15
    gamma: 0.995
    gae_lambda: 0.97
    clip_range: 0.2
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
  resolved:
    n_timesteps: 1000000
    n_envs: 1
    policy: MlpPolicy
    learning_rate: 0.0001
    n_steps: 2048
    batch_size: 64
    n_epochs: 15
    gamma: 0.995
    gae_lambda: 0.97
    clip_range: 0.2
    clip_range_vf: null
    normalize_advantage: true
    ent_coef: 0.01
    vf_coef: 0.5
    max_grad_norm: 0.5
    use_sde: false
    sde_sample_freq: -1
    rollout_buffer_class: null
    rollout_buffer_kwargs: null
    target_kl: null
    desired_kl: null
    critic_learning_rate: null
    non_finite: raise
    stats_window_size: 100
    policy_kwargs: dict(normalize_observations=True, normalize_rewards=True)
912a970e0747:
  algo: ppo
  env: Ant-v5
  entry: sb3-trust
  source: zoo_configs/ppo.yml Ant-v5
  entry_as_given:
    normalize: true
    n_envs: 1
    n_timesteps: 1000000.0
    policy: MlpPolicy
    learning_rate: lin_0.0010093485956882858
    n_steps: 512
    batch_size: 512
    n_epochs: 9
    gamma: 0.9962980212904283
    gae_lambda: 0.9112677999691928
    clip_range: 0.24303757574783175
    normalize_advantage: minibatch
    ent_coef: 0.006547834389672447
    vf_coef: 0.6719953760563265
    max_grad_norm: 0.7371126628843194
    policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-0.8219343679693446)
    env_kwargs:
      include_cfrc_ext_in_observation: false
  resolved:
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
