# sb3-trust PPO hyperparameters in the RL Zoo format: keys are env ids, plus `default` for any other env.
#   sb3-trust train --algo ppo --env Hopper-v5 --config zoo_configs/ppo.yml
# RL Zoo's own train with sb3-trust's PPO (pip install 'sb3-trust[zoo]'; logs/trust_ppo/Hopper-v5_1/):
#   python -m sb3_trust.zoo --algo trust_ppo --env Hopper-v5 --conf-file zoo_configs/ppo.yml
# `normalize: true` is sb3-trust's in-model normalization (observations and rewards, saved in the zip), also
# under rl_zoo3 (sb3_trust.zoo translates it; rl_zoo3's VecNormalize is not used).

# The specification's default preset (sb3_trust.presets "default").
# Not measured: it serves only environments without an entry of their own (every one listed here has one).
default:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 3e-4
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  vf_coef: 0.5
  ent_coef: 0.01
  max_grad_norm: 0.5

# RL Zoo's published hyperparameters (rl-baselines3-zoo hyperparams/ppo.yml), adapted: the specification's
# network (separate 256-256 Tanh actor and critic) instead of SB3's 64-64.
# Measured (one seed, the entry's own budget): return -117.4 +/- 71.8 over 10
#   deterministic episodes after 100k steps, 201 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo ppo --env Pendulum-v1 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 100000
Pendulum-v1:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_steps: 1024
  gae_lambda: 0.95
  gamma: 0.9
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 1e-3
  clip_range: 0.2
  use_sde: true
  sde_sample_freq: 4

# RL Zoo's published hyperparameters (rl-baselines3-zoo hyperparams/ppo.yml), adapted: the specification's
# network instead of SB3's 64-64.
# Measured (one seed, the entry's own budget): return 500.0 +/- 0.0 over 10
#   deterministic episodes (the maximum) after 100k steps, 46 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo ppo --env CartPole-v1 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 100000
CartPole-v1:
  n_envs: 8
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_steps: 32
  batch_size: 256
  gae_lambda: 0.8
  gamma: 0.98
  n_epochs: 20
  ent_coef: 0.0
  learning_rate: lin_0.001
  clip_range: lin_0.2

# === MuJoCo locomotion ===
# From the locomotion preset (lr 1e-4, gamma 0.995, GAE lambda 0.97, clip 0.2, 15 epochs), with in-model
# normalization, and RL Zoo's longer budget for Humanoid. The other MuJoCo entries that are not tuned merge it.
# Measured (one seed, short budget; not converged): return 398.7 +/- 53.7 over 10
#   deterministic episodes after 100k steps, 168 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo ppo --env Humanoid-v5 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 100000
Humanoid-v5: &locomotion
  normalize: true
  n_timesteps: !!float 1e7
  policy: MlpPolicy
  learning_rate: !!float 1e-4
  gamma: 0.995
  gae_lambda: 0.97
  clip_range: 0.2
  n_epochs: 15

# RL Zoo's tuned hyperparameters (rl-baselines3-zoo hyperparams/ppo.yml HalfCheetah-v4: ReLU 256-256, log_std_init
# -2, no orthogonal initialization), kept by the paired confirmation of the 1M-step study (issue 16),
# docs/studies/ppo-HalfCheetah-v5-1m-paired/. SB3's PPO defaults where RL Zoo's entry names nothing (ent_coef,
# advantages normalized per minibatch), as the benchmark's rl-zoo entry trains it.
#   The study: scripts/tune_mujoco.sh ppo:HalfCheetah-v5:1m, i.e. sb3-trust tune --algo ppo --env HalfCheetah-v5
#   --config docs/studies/ppo-HalfCheetah-v5-1m/base.yml --n-trials 20 --max-trials 20 --n-timesteps 1000000
#   --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1
#   --output docs/studies/ppo-HalfCheetah-v5-1m, one worker (task search, TPE, median pruner): 1M steps on one
#   seed per trial (seeds 0-20), scored by the last of 5 deterministic evaluations of 10 episodes. This entry
#   (trial 0): 4819.6; the next, trials 17 and 16 (rollouts of 4096 steps, gamma 0.998): 3300.6 and 2848.2. 10
#   trials complete, 10 pruned, 1 failed (NaN gradients). 2026-12-24, 05:27-06:07, commit a861b88.
#   The paired confirmation, scripts/tune_mujoco.sh ppo:HalfCheetah-v5:1m-paired (all three on seeds 2000-2004,
#   unpruned, the mean of the last evaluations; 2026-12-24, 06:07-06:39, commit 1e09a49;
#   scripts/confirm_verdict.py): this entry 3754.9, trial 17's point 3236.1, trial 16's 3444.7; minus this entry,
#   paired: -518.8 [-1649.2, +611.6] and -310.2 [-1862.0, +1102.9].
# It replaces the locomotion preset's entry, which never ran at 1M steps.
HalfCheetah-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 2.0633e-5
  n_steps: 512
  batch_size: 64
  n_epochs: 20
  gamma: 0.98
  gae_lambda: 0.92
  clip_range: 0.1
  normalize_advantage: minibatch
  ent_coef: 0.000401762
  vf_coef: 0.58096
  max_grad_norm: 0.8
  policy_kwargs: "dict(log_std_init=-2, ortho_init=False, activation_fn=nn.ReLU, net_arch=dict(pi=[256, 256], vf=[256, 256]))"

# The locomotion preset under sb3-trust's PPO defaults (its separate 256-256 Tanh actor and critic, orthogonal
# initialization, advantages normalized over the rollout, ent_coef 0.01), the entry shipped before the 1M-step study
# (issue 16), kept by the study's paired confirmation, docs/studies/ppo-Hopper-v5-1m-paired/, where it ran as a
# candidate beside RL Zoo's point and the study's two best, docs/studies/ppo-Hopper-v5-1m-preset/.
#   The study: scripts/tune_mujoco.sh ppo:Hopper-v5:1m, i.e. sb3-trust tune --algo ppo --env Hopper-v5
#   --config docs/studies/ppo-Hopper-v5-1m/base.yml --n-trials 20 --max-trials 20 --n-timesteps 1000000
#   --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1
#   --output docs/studies/ppo-Hopper-v5-1m, two workers (task search from RL Zoo's point, TPE, median pruner): 1M
#   steps on one seed per trial (seeds 0-19), the last of 5 evaluations of 10 episodes. RL Zoo's point (trial 0,
#   ReLU 256-256, log_std_init -2) 188.5; the best, trials 10 and 6, 1017.6 and 1013.2: every complete trial at or
#   below about 1,000, a hopper standing still. 11 complete, 9 pruned. 2026-12-24, 09:18-10:04, commit a88817d.
#   The paired confirmation, scripts/tune_mujoco.sh ppo:Hopper-v5:1m-preset ppo:Hopper-v5:1m-paired (each point on
#   seeds 2000-2004, unpruned, the mean of the last evaluations; 2026-12-24, 10:58-12:03, commit 3bd4b4d;
#   scripts/confirm_verdict.py docs/studies/ppo-Hopper-v5-1m-paired
#   --candidate docs/studies/ppo-Hopper-v5-1m-preset):
#   RL Zoo's point 950.9, trials 10 and 6's points 483.4 and 1005.4, this entry 3448.6 (3351.2 to 3546.9); minus
#   RL Zoo's point, paired: -467.6 [-513.8, -411.8], +54.5 [-15.5, +134.3], +2497.7 [+2397.9, +2620.4].
Hopper-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 1e-4
  n_steps: 2048
  batch_size: 64
  n_epochs: 15
  gamma: 0.995
  gae_lambda: 0.97
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5

# RL Zoo's tuned hyperparameters (rl-baselines3-zoo hyperparams/ppo.yml Walker2d-v4: SB3's 64-64 Tanh network),
# kept by the 1M-step study (issue 16), docs/studies/ppo-Walker2d-v5-1m/. SB3's PPO defaults where RL Zoo's entry
# names nothing, as the benchmark's rl-zoo entry trains it.
#   The study: scripts/tune_mujoco.sh ppo:Walker2d-v5:1m, i.e. sb3-trust tune --algo ppo --env Walker2d-v5
#   --config docs/studies/ppo-Walker2d-v5-1m/base.yml --n-trials 20 --max-trials 20 --n-timesteps 1000000
#   --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1
#   --output docs/studies/ppo-Walker2d-v5-1m, two workers (task search, TPE, median pruner): 1M steps on one
#   seed per trial (seeds 0-19), scored by the last of 5 deterministic evaluations of 10 episodes. This entry
#   (trial 0): 3715.3; the next, trials 13 and 15 (rollouts of 1024 and 512 steps, log_std_init about -2.2, a
#   linear learning-rate schedule): 998.5 and 992.4. 13 trials complete, 7 pruned. 2026-12-24, 08:07-08:40,
#   commit a45554a. No paired confirmation: the best sampled point scored a quarter of this entry's, a gap no
#   seed's luck closes (the confirmations of the other studies moved points by at most about 1,300).
# It replaces the locomotion preset's entry, which never ran at 1M steps.
Walker2d-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 5.05041e-5
  n_steps: 512
  batch_size: 32
  n_epochs: 20
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  normalize_advantage: minibatch
  ent_coef: 0.000585045
  vf_coef: 0.871923
  max_grad_norm: 1
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# Trial 15 of the 1M-step study (issue 16), kept by its paired confirmation, docs/studies/ppo-Ant-v5-1m-paired/:
# rollouts of 512 steps in one minibatch for 9 epochs, a linear learning rate from 1.0e-3, log_std_init -0.82, on
# RL Zoo's network (SB3's 64-64 Tanh) and normalization, without the contact forces in the observation as the
# study's base (RL Zoo's hyperparams/ppo.yml Ant-v4, SB3's PPO defaults) and TRPO's Ant-v5 entry.
#   The study: scripts/tune_mujoco.sh ppo:Ant-v5:1m, i.e. sb3-trust tune --algo ppo --env Ant-v5
#   --config docs/studies/ppo-Ant-v5-1m/base.yml --n-trials 20 --max-trials 20 --n-timesteps 1000000
#   --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1
#   --output docs/studies/ppo-Ant-v5-1m, one worker then two (task search from RL Zoo's point, TPE, median pruner):
#   1M steps on one seed per trial (seeds 0-20), the last of 5 evaluations of 10 episodes. RL Zoo's point (trial 0)
#   782.3; the best, trials 15 and 13, 3025.3 and 2338.7. 15 complete, 5 pruned, 1 failed (its worker stopped).
#   2026-12-24, 10:58-11:12 and 12:43-13:14, commit 3bd4b4d.
#   The paired confirmation, scripts/tune_mujoco.sh ppo:Ant-v5:1m-preset ppo:Ant-v5:1m-paired (each point on
#   seeds 2000-2004, unpruned, the mean of the last evaluations; 2026-12-24, 13:27-13:39 and 13:58-14:47, commits
#   f0675a9-0b96ffa; scripts/confirm_verdict.py docs/studies/ppo-Ant-v5-1m-paired
#   --candidate docs/studies/ppo-Ant-v5-1m-preset):
#   RL Zoo's point 3018.1, this entry 4128.3 (3244.5 to 4927.8), trial 13's point 1963.2, the locomotion preset
#   (docs/studies/ppo-Ant-v5-1m-preset/) 1.7; minus RL Zoo's point, paired: +1110.3 [+544.2, +1910.4],
#   -1054.9 [-1360.2, -691.8], -3016.4 [-3460.0, -2569.6].
# It replaces the locomotion preset's entry, which never walked at 1M steps.
Ant-v5:
  normalize: true
  n_envs: 1
  n_timesteps: !!float 1e6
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-0.8219343679693446)"
  env_kwargs:
    include_cfrc_ext_in_observation: false

# From the locomotion preset.
# Measured (one seed, short budget; not converged): return 43.6 +/- 1.6 over 10
#   deterministic episodes after 100k steps, 85 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo ppo --env Swimmer-v5 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 100000
Swimmer-v5:
  <<: *locomotion
  n_timesteps: !!float 1e6

# === gymnasium-robotics manipulation (goal environments: Dict observations) ===
# From the manipulation preset (lr 3e-4, gamma 0.99, GAE lambda 0.95, clip 0.2, 10 epochs).
# Measured (one seed, short budget: 100k takes about 4.5 min here; not converged): return -0.6 +/- 0.3 over 10
#   deterministic episodes, success rate 1.00 after 50k steps, 135 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo ppo --env FetchReachDense-v4 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 50000
FetchReachDense-v4: &manipulation
  normalize: true
  n_timesteps: !!float 2e5
  policy: MultiInputPolicy
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  n_epochs: 10

# The sparse-reward FetchReach: the manipulation preset with 8 environments (rollouts of 8 x 256 steps, minibatches
# of 256) and gamma 0.95 for 0.99. Explored on seed 0 (2026-12-24, 300k steps, 20 deterministic episodes): with
# gamma 0.99 the policy never reached the goal (return -49.8 +/- 0.4, success rate 0.00; at 100k steps it had not
# either, with one environment or eight), with 0.95 it reached it in every episode (return -1.45 +/- 0.86, success
# rate 1.00; training episodes' success rate 0.01 at 83k steps, 0.44 at 165k, 0.98 at 206k), in 215 s of training:
#   sb3-trust train --algo ppo --env FetchReach-v4 --config zoo_configs/ppo.yml --seed 0 --n-timesteps 300000
#   --n-eval-episodes 20
# The benchmark's 5 seeds at 500k steps: docs/benchmark.md.
FetchReach-v4:
  <<: *manipulation
  n_envs: 8
  n_timesteps: !!float 5e5
  n_steps: 256
  batch_size: 256
  gamma: 0.95

# The pushing entries: the manipulation preset with the specification's advice for manipulation (more
# environments, larger batches: 16 environments, rollouts of 16 x 128 steps, minibatches of 512) and gamma 0.98,
# at the benchmark's budget of 1M steps. Not learning to push in the exploration (seed 0, 2026-12-24, commit
# 760bc10, 20 deterministic episodes): on FetchPushDense-v4 after 1M steps (1,480 s of training, two study
# workers beside it) -8.34 +/- 3.27, success rate 0.10, where a policy that never moves scored -8.3 +/- 3.4 and
# 0.10 on the first 10 of these episodes; training episodes' success rate 0.06-0.08 throughout. The FetchReach-v4
# entry's configuration scored -8.33 +/- 3.26 and 0.10 after 500k steps.
#   sb3-trust train --algo ppo --env FetchPushDense-v4 --config zoo_configs/ppo.yml --seed 0 --n-eval-episodes 20
# The sparse FetchPush-v4 takes the same configuration (not explored on its own). The benchmark's 5 seeds, beside
# the never-moves reference: docs/benchmark.md.
FetchPushDense-v4: &pushing
  <<: *manipulation
  n_timesteps: !!float 1e6
  n_envs: 16
  n_steps: 128
  batch_size: 512
  gamma: 0.98

FetchPush-v4:
  <<: *pushing
