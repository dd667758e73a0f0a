# sb3-trust TRPO hyperparameters in the RL Zoo format: keys are env ids, plus `default` for any other env.
#   sb3-trust train --algo trpo --env Hopper-v5 --config zoo_configs/trpo.yml
# RL Zoo's own train with sb3-trust's TRPO (pip install 'sb3-trust[zoo]'; logs/trust_trpo/Hopper-v5_1/):
#   python -m sb3_trust.zoo --algo trust_trpo --env Hopper-v5 --conf-file zoo_configs/trpo.yml
# `normalize: true` is sb3-trust's in-model normalization (observations and rewards, saved in the zip), also
# under rl_zoo3 (sb3_trust.zoo translates it; rl_zoo3's VecNormalize is not used).
# Presets are written in PPO's vocabulary; for TRPO their learning rate and batch size are the critic's and
# their epochs are n_critic_updates (sb3_trust.presets.preset_kwargs).

# The specification's default preset (sb3_trust.presets "default", mapped to TRPO).
# Not measured: it serves only environments without an entry of their own (every one listed here has one).
default:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 3e-4
  n_steps: 2048
  batch_size: 64
  n_critic_updates: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01

# RL Zoo's published hyperparameters (rl-baselines3-zoo hyperparams/trpo.yml), adapted: the specification's
# network (separate 256-256 Tanh actor and critic) instead of SB3's 64-64.
# Measured (one seed, the entry's own budget): return 500.0 +/- 0.0 over 10
#   deterministic episodes (the maximum) after 100k steps, 102 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env CartPole-v1 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 100000
CartPole-v1:
  n_envs: 2
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_steps: 512
  batch_size: 512
  cg_damping: !!float 1e-3
  gae_lambda: 0.98
  gamma: 0.99
  learning_rate: !!float 1e-3
  n_critic_updates: 20

# RL Zoo's published hyperparameters (rl-baselines3-zoo hyperparams/trpo.yml), adapted: the specification's
# network instead of SB3's 64-64.
# Measured (one seed, the entry's own budget): return -119.0 +/- 72.2 over 10
#   deterministic episodes after 100k steps, 63 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env Pendulum-v1 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 100000
Pendulum-v1:
  n_envs: 2
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_steps: 1024
  gamma: 0.9
  n_critic_updates: 15
  use_sde: true
  sde_sample_freq: 4

# === MuJoCo locomotion ===
# The 1M-step study's trial 16 (issue 16), chosen by its confirmation, docs/studies/trpo-HalfCheetah-v5-1m-confirm/:
# from RL Zoo's tuned hyperparameters (hyperparams/trpo.yml HalfCheetah-v4, SB3's 64-64 network), ReLU, rollouts of
# 2 x 64 steps, one minibatch of 128 for 14 critic epochs, gamma 0.9986, a KL bound of 0.005.
#   The study: scripts/tune_mujoco.sh trpo:HalfCheetah-v5:1m, i.e. sb3-trust tune --algo trpo --env HalfCheetah-v5
#   --config docs/studies/trpo-HalfCheetah-v5-1m/base.yml --n-trials 30 --max-trials 30 --n-timesteps 1000000
#   --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1
#   --output docs/studies/trpo-HalfCheetah-v5-1m, two such workers (task search, TPE, median pruner): 1M steps on
#   one seed per trial (seeds 0-31), scored by the last of 5 deterministic evaluations of 10 episodes. Trials 15
#   and 16: 4850.3 and 4552.1; RL Zoo's point (trial 0): 3466.4. 16 trials complete, 14 pruned, 2 cut short by the
#   end of a session (retried). 2026-12-24, 01:21-01:48 and 02:03-02:09, commits 25d0310-097de35.
#   The confirmation, scripts/tune_mujoco.sh trpo:HalfCheetah-v5:1m-confirm (3 more seeds each, 1000-1008,
#   unpruned, the mean of the last evaluations; 2026-12-24, 02:09-02:19): this entry 4036.5 (4914.0, 4350.5,
#   2845.0), trial 15's point 3937.4 (1778.9, 5061.8, 4971.5), RL Zoo's 3733.0 (4685.1, 1416.9, 5096.9).
#   The paired confirmation, scripts/tune_mujoco.sh trpo:HalfCheetah-v5:1m-paired (all three on seeds 2000-2004,
#   docs/studies/trpo-HalfCheetah-v5-1m-paired/; 2026-12-24, 02:36-03:04; scripts/confirm_verdict.py): this entry
#   4879.2, trial 15's point 4436.8, RL Zoo's 2289.4; this entry minus RL Zoo's, paired: +2589.8 [+1902.8, +3442.6].
# It replaces the locomotion preset's entry, which never ran at 1M steps.
HalfCheetah-v5:
  normalize: true
  n_envs: 2
  n_timesteps: !!float 1e6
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)"

# RL Zoo's tuned hyperparameters (rl-baselines3-zoo hyperparams/trpo.yml Hopper-v4, SB3's 64-64 network), kept by
# the confirmation of the 1M-step study (issue 16), docs/studies/trpo-Hopper-v5-1m-confirm/.
#   The study: scripts/tune_mujoco.sh trpo:Hopper-v5:1m, i.e. sb3-trust tune --algo trpo --env Hopper-v5 --config
#   docs/studies/trpo-Hopper-v5-1m/base.yml --n-trials 30 --max-trials 30 --n-timesteps 1000000 --objective last
#   --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1 --output
#   docs/studies/trpo-Hopper-v5-1m, two such workers (task search, TPE, median pruner): 1M steps on one seed per
#   trial (seeds 0-29), scored by the last of 5 deterministic evaluations of 10 episodes. This entry (trial 0):
#   2623.3 (3644.3 at 600k); above it trials 25 and 26 (gSDE, gamma 0.997): 3309.4 and 2842.1. 17 trials
#   complete, 13 pruned. 2026-12-23/24, 23:44-00:58, commits a3b4341-04b9dcc.
#   The confirmation, scripts/tune_mujoco.sh trpo:Hopper-v5:1m-confirm (3 more seeds each, 1000-1008, unpruned,
#   the mean of the last evaluations; 2026-12-24, 00:58-01:16): this entry 2935.0, trial 25's point 2402.6,
#   trial 26's 1406.5.
# It replaces the locomotion preset's entry, which the 300k-step study (docs/studies/trpo-Hopper-v5/) had kept
# (3048.7 at 300k, scored by the best of 5 evaluations) and which never ran at 1M steps.
Hopper-v5:
  normalize: true
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 1e-3
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.95
  n_critic_updates: 20
  cg_max_steps: 25
  cg_damping: 0.1
  target_kl: 0.01
  sub_sampling_factor: 1
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# RL Zoo's tuned hyperparameters (rl-baselines3-zoo hyperparams/trpo.yml Walker2d-v4, SB3's 64-64 network), kept
# by the 1M-step study (issue 16), docs/studies/trpo-Walker2d-v5-1m/: none of its 30 trials beat them.
#   scripts/tune_mujoco.sh trpo:Walker2d-v5:1m, i.e. sb3-trust tune --algo trpo --env Walker2d-v5 --config
#   docs/studies/trpo-Walker2d-v5-1m/base.yml --n-trials 30 --max-trials 30 --n-timesteps 1000000 --objective
#   last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1 --output
#   docs/studies/trpo-Walker2d-v5-1m, two such workers (task search, TPE, median pruner): 1M steps on one seed per
#   trial (seeds 0-29), scored by the last of 5 deterministic evaluations of 10 episodes. This entry (trial 0):
#   4538.9; the next, trials 13 and 22: 4520.1 and 4414.1. 12 trials complete, 18 pruned. 2026-12-23,
#   23:08-23:45, commits 558726d-a3b4341. Trained again on 3 more seeds each (scripts/tune_mujoco.sh
#   trpo:Walker2d-v5:1m-confirm, docs/studies/trpo-Walker2d-v5-1m-confirm/, seeds 1000-1008, 2026-12-24,
#   00:06-00:27): this entry 5124.5, trial 13's point 3427.3, trial 22's 4103.6 (means of the last evaluation).
# It replaces the entry of the 300k-step study (docs/studies/trpo-Walker2d-v5/, trial 26: the locomotion preset
# with target_kl 0.028, GAE lambda 0.89, 19 critic epochs), whose first two benchmark runs ended at 3709.8 and
# 1553.8 (docs/benchmark.csv).
Walker2d-v5:
  normalize: true
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 1e-3
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.95
  n_critic_updates: 20
  cg_max_steps: 25
  cg_damping: 0.1
  target_kl: 0.01
  sub_sampling_factor: 1
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# RL Zoo's tuned hyperparameters (rl-baselines3-zoo hyperparams/trpo.yml Ant-v4, SB3's 64-64 network) without the
# contact forces in the observation, kept by the paired confirmation of the 1M-step study (issue 16),
# docs/studies/trpo-Ant-v5-1m-paired/. The v3 env of RL Zoo's published results observed them as zeros (MuJoCo 2.0,
# openai/gym#1541); with them RL Zoo's point ended at 1295.5 after 1M steps, without them at 2334.3 (seed 1,
# scripts/ant_contact_forces.py).
#   The study: scripts/tune_mujoco.sh trpo:Ant-v5:1m, i.e. sb3-trust tune --algo trpo --env Ant-v5 --config
#   docs/studies/trpo-Ant-v5-1m/base.yml --n-trials 30 --max-trials 30 --n-timesteps 1000000 --objective last
#   --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards --n-jobs 1 --output
#   docs/studies/trpo-Ant-v5-1m, two such workers (task search, TPE, median pruner): 1M steps on one seed per trial
#   (seeds 0-30), scored by the last of 5 deterministic evaluations of 10 episodes. This entry (trial 0): 4266.1;
#   above it trials 17 and 14 (gamma 0.957): 5419.0 and 4491.3. 19 trials complete, 11 pruned, 1 failed (its
#   worker stopped). 2026-12-24, 03:05-04:33, commits 0f3d1ca-33570f3.
#   The paired confirmation, scripts/tune_mujoco.sh trpo:Ant-v5:1m-paired (all three on seeds 2000-2004, unpruned,
#   the mean of the last evaluations; 2026-12-24, 05:03-05:39, commit e7a5df6;
#   scripts/confirm_verdict.py): this entry 3685.1, trial 17's point 3843.4, trial 14's 3350.8; minus this entry,
#   paired: +158.3 [-523.6, +986.9] and -334.3 [-1398.1, +1099.6]: neither interval lies above 0.
# It replaces the locomotion preset's entry, which never ran at 1M steps.
Ant-v5:
  normalize: true
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  learning_rate: !!float 1e-3
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.95
  n_critic_updates: 20
  cg_max_steps: 25
  cg_damping: 0.1
  target_kl: 0.01
  sub_sampling_factor: 1
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    include_cfrc_ext_in_observation: false

# From the locomotion preset (critic lr 1e-4, gamma 0.995, GAE lambda 0.97, 15 critic epochs), with in-model
# normalization, and RL Zoo's longer budget for Humanoid.
# Measured (one seed, short budget; not converged): return 351.4 +/- 32.9 over 10
#   deterministic episodes after 100k steps, 98 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env Humanoid-v5 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 100000
#   (The same run with the joint-KL bound, `kl_action_reduction: sum`, TRPO's default before 8ca642a:
#   305.8 +/- 12.3.)
Humanoid-v5: &locomotion
  normalize: true
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  learning_rate: !!float 1e-4
  gamma: 0.995
  gae_lambda: 0.97
  n_critic_updates: 15

# From the locomotion preset.
# Measured (one seed, short budget; not converged): return 41.3 +/- 1.1 over 10
#   deterministic episodes after 100k steps, 44 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env Swimmer-v5 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 100000
#   (The same run with the joint-KL bound, `kl_action_reduction: sum`, TRPO's default before 8ca642a:
#   40.3 +/- 1.1.)
Swimmer-v5:
  <<: *locomotion
  n_timesteps: !!float 1e6

# === gymnasium-robotics manipulation (goal environments: Dict observations) ===
# From the manipulation preset (critic lr 3e-4, gamma 0.99, GAE lambda 0.95, 10 critic epochs).
# Measured (one seed, short budget; not converged): return -50.0 +/- 0.0 over 10
#   deterministic episodes, success rate 0.00 after 100k steps (sparse reward: no success yet), 215 s of training
#   on a shared 2-core machine (2026-12, with the kl_action_reduction: mean default):
#   sb3-trust train --algo trpo --env FetchReach-v4 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 100000
FetchReach-v4: &manipulation
  normalize: true
  n_timesteps: !!float 2e5
  policy: MultiInputPolicy
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  n_critic_updates: 10

# From the manipulation preset.
# Measured (one seed, short budget: 100k takes about 4.5 min here; not converged): return -0.6 +/- 0.2 over 10
#   deterministic episodes, success rate 1.00 after 50k steps, 98 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env FetchReachDense-v4 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 50000
#   (The same run with the joint-KL bound, `kl_action_reduction: sum`, TRPO's default before 8ca642a:
#   -0.6 +/- 0.3, success rate 1.00.)
FetchReachDense-v4:
  <<: *manipulation

# From the manipulation preset, with a longer budget (pushing is much harder than reaching).
# Measured (one seed, short budget: 100k takes about 4.5 min here; not converged): return -45.0 +/- 15.0 over 10
#   deterministic episodes, success rate 0.10 after 50k steps, 128 s of training on a shared 2-core machine (2026-12):
#   sb3-trust train --algo trpo --env FetchPush-v4 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 50000
#   (The same run with the joint-KL bound, `kl_action_reduction: sum`, TRPO's default before 8ca642a:
#   -45.0 +/- 15.0, success rate 0.10.)
#   Not learning yet: a policy that never moves scores the same 0.10 (-45.0 +/- 15.0) on these evaluation
#   seeds (one of the ten episodes starts with the object at the goal).
FetchPush-v4:
  <<: *manipulation
  n_timesteps: !!float 2e6

# From the manipulation preset, the dense-reward FetchPush (minus the object's distance to the goal at each
# step), with FetchPush-v4's budget.
# Measured (one seed, short budget; not converged): return -8.3 +/- 3.4 over 10 deterministic episodes, success
#   rate 0.10 after 50k steps, 533 s of training on a 2-core machine shared with 3 other processes (2026-12-23):
#   sb3-trust train --algo trpo --env FetchPushDense-v4 --config zoo_configs/trpo.yml --seed 0 --n-timesteps 50000
#   (evaluated by sb3-trust eval MODEL --n-episodes 10 --seed 10000, the final evaluation's environment seed).
#   Not learning yet: a policy that never moves scores the same (-8.3 +/- 3.4, success rate 0.10) on these
#   episodes.
FetchPushDense-v4:
  <<: *manipulation
  n_timesteps: !!float 2e6
