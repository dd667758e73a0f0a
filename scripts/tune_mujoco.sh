#!/usr/bin/env bash
# The studies behind zoo_configs/' tuned MuJoCo entries (issue 16). Each study lives in
# docs/studies/<algo>-<env>[-1m]/study.journal: running this again resumes where it stopped (a trial cut short is
# retried after 3 missed heartbeats), and a finished study is skipped at once. Commit docs/studies/ before a session
# ends: the machine does not keep /work.
#
# <algo>:<env>: from the shipped entry (trial 0), with RL Zoo's hyperparameters queued as a trial, 30 (TRPO) or 20
#   (PPO) trials of 300k steps, each scored by the best of 5 evaluations; and the manipulation study, PPO on
#   FetchReach-v4 (sparse reward) from its entry (8 environments, gamma 0.95), 20 trials of 300k steps scored on
#   10 episodes.
# <algo>:<env>:1m: from RL Zoo's tuned hyperparameters for the v4 env (trial 0, written to the study's base.yml by
#   scripts/bench_mujoco.py's rl_zoo_entry, as the benchmark's rl-zoo entry trains them), 30 (PPO: 20) trials of
#   1M steps, the benchmark's budget, each scored by its last evaluation (10 episodes), as the benchmark scores a
#   run. The network (RL Zoo's entry's: SB3's 64-64 where it names none) and the in-model normalization are fixed:
#   TRPO Walker2d with RL Zoo's entry (64-64) took 3.6 CPU seconds for 20,480 steps, the 300k study's entry
#   (256-256) 9.2 (one thread, same process, 2026-12-24); a 1M-step run of the former 153-165 s (docs/benchmark.csv).
#   The 300k studies' best-of-5 scores predicted 1M-step results poorly (TRPO Walker2d's tuned entry: 3709.8 and
#   1553.8 on its first two benchmark seeds, RL Zoo's hyperparameters 4456.5 over five).
#   Ant-v5's base leaves the contact forces out of the observation (env_kwargs include_cfrc_ext_in_observation:
#   false): RL Zoo's TRPO point trained without them ended at 2334.3 after 1M steps, with them at 1295.5
#   (one seed each, seed 1, 2026-12-24); the v3 env of the published results observed them as zeros. The study
#   begun with them (3 trials) is kept in docs/studies/trpo-Ant-v5-1m-cfrc/.
# <algo>:<env>:1m-confirm: after the 1M-step study, its base (RL Zoo's point) and its two best sampled trials
#   (scripts/study_top.py) trained again on 3 more seeds each (1000-1008, apart from the study's 0-29 and the
#   benchmark's), no pruning, scored by the mean over seeds of the last evaluation: one seed per trial left the
#   study's ranking to its seeds' luck (TRPO Walker2d: 4538.9, 4520.1, 4414.1 for the first three). The best
#   mean was the entry the benchmark tests (TRPO Walker2d, Hopper, HalfCheetah).
# <algo>:<env>:1m-paired: its successor (from TRPO HalfCheetah's, whose confirmed point, 4036.5 against RL Zoo's
#   3733.0 on three seeds each, lost to RL Zoo's on the benchmark's first four seeds): the base and the same two
#   points, each on the same 5 seeds (2000-2004, `sb3-trust tune --same-seeds`), so that they differ by their
#   hyperparameters alone. scripts/confirm_verdict.py gives the entry: a sampled point replaces RL Zoo's only if
#   the 95% bootstrap interval of its paired differences lies above 0.
# <algo>:<env>:1m-preset: a configuration the 1M-step study cannot sample (its network and normalization are fixed
#   to RL Zoo's): the PPO entry zoo_configs/ppo.yml shipped before the study, the locomotion preset under sb3-trust's
#   PPO defaults (256-256 Tanh, orthogonal initialization, advantages normalized over the rollout, ent_coef 0.01;
#   on Ant-v5 without the contact forces, as the study's base), kept in docs/studies/<algo>-<env>-1m-preset/base.yml
#   and trained as one trial on the paired confirmation's seeds (2000-2004), unpruned. The paired confirmation's
#   verdict takes it as a candidate beside the sampled points (confirm_verdict.py --candidate), under the same rule.
#   PPO Hopper-v5's ran on 2026-12-24 with --config zoo_configs/ppo.yml at commit 3bd4b4d (the same entry).
#
#   nohup scripts/tune_mujoco.sh > tune_mujoco.log 2>&1 &      # the 1M-step studies and confirmations, in order
#   scripts/tune_mujoco.sh trpo:Hopper-v5 ppo:Hopper-v5:1m      # some
#   JOBS=1 scripts/tune_mujoco.sh trpo:Walker2d-v5:1m           # one worker (default 2)
#   scripts/tune_mujoco.sh ppo:Ant-v5:1m-preset                 # before ppo:Ant-v5:1m-paired: then its candidate
set -uo pipefail
cd "$(dirname "$0")/.."
studies=("$@")
if [ ${#studies[@]} -eq 0 ]; then
  studies=()
  for algo in trpo ppo; do
    for env in Walker2d-v5 Hopper-v5 HalfCheetah-v5 Ant-v5; do studies+=("$algo:$env:1m" "$algo:$env:1m-paired"); done
  done
  studies+=(ppo:FetchReach-v4)
fi
# what a 1M-step study and its confirmation share: the benchmark's budget and scoring, RL Zoo's network and normalization
at_1m=(--n-timesteps 1000000 --objective last --n-eval-episodes 10 --fixed net_arch normalize_observations normalize_rewards)
for study in "${studies[@]}"; do
  algo=${study%%:*} rest=${study#*:}
  env=${rest%%:*} kind=${rest#"$env"}
  output="docs/studies/$algo-$env"
  if [ "$kind" = ":1m-preset" ]; then
    output="$output-1m-preset"
    [ -f "$output/base.yml" ] || { echo "$output/base.yml: the candidate's configuration is missing" >&2; exit 1; }
    echo "$(date -u +%FT%TZ) start $algo $env 1M preset"
    sb3-trust tune --algo "$algo" --env "$env" --config "$output/base.yml" --n-trials 1 --max-trials 1 "${at_1m[@]}" \
      --n-seeds 5 --seed 2000 --same-seeds --pruner none --n-jobs 1 --output "$output" --no-progress-bar
    status=$?
    echo "$(date -u +%FT%TZ) end $algo $env 1M preset (exit $status)"
    continue
  fi
  if [ "$kind" = ":1m-confirm" ] || [ "$kind" = ":1m-paired" ]; then
    study_dir="$output-1m" output="$output-1m-${kind#:1m-}"
    if [ "$kind" = ":1m-confirm" ]; then seeds=(--n-seeds 3 --seed 1000); else seeds=(--n-seeds 5 --seed 2000 --same-seeds); fi
    points=$(python scripts/study_top.py "$study_dir" --top 2) || exit 1
    enqueue=()
    while read -r point; do [ -n "$point" ] && enqueue+=(--enqueue "$point"); done <<< "$points"
    echo "$(date -u +%FT%TZ) start $algo $env 1M ${kind#:1m-}"
    sb3-trust tune --algo "$algo" --env "$env" --config "$study_dir/base.yml" --n-trials 3 --max-trials 3 \
      "${at_1m[@]}" "${seeds[@]}" --pruner none ${enqueue[@]+"${enqueue[@]}"} \
      --n-jobs "${JOBS:-2}" --output "$output" --no-progress-bar
    status=$?
    echo "$(date -u +%FT%TZ) end $algo $env 1M ${kind#:1m-} (exit $status)"
    candidates=()
    [ -f "$study_dir-preset/trials.csv" ] && candidates=(--candidate "$study_dir-preset")
    [ "$kind" = ":1m-paired" ] && python scripts/confirm_verdict.py "$output" ${candidates[@]+"${candidates[@]}"}
    continue
  fi
  if [ "$kind" = ":1m" ]; then
    output="$output-1m"
    mkdir -p "$output"
    [ -f "$output/base.yml" ] || python -c "
import sys, yaml; sys.path.insert(0, 'scripts')
from bench_mujoco import rl_zoo_entry
entry, _, source = rl_zoo_entry('$algo', '$env')
print('# RL Zoo\'s tuned entry as the benchmark\'s rl-zoo entry trains it:', source)
if '$env' == 'Ant-v5':
    print('# on Ant-v5 without the contact forces in the observation, as the v3 env of its published results had them')
    print('# (all zeros under MuJoCo 2.0, openai/gym#1541): 27 numbers instead of 105, the same reward')
    entry['env_kwargs'] = {'include_cfrc_ext_in_observation': False}
print(yaml.safe_dump({'$env': entry}, sort_keys=False), end='')" > "$output/base.yml" || exit 1
    trials=30
    [ "$algo" = ppo ] && trials=20  # a PPO trial takes about 3x a TRPO one
    echo "$(date -u +%FT%TZ) start $algo $env 1M"
    sb3-trust tune --algo "$algo" --env "$env" --config "$output/base.yml" --n-trials $trials --max-trials $trials \
      "${at_1m[@]}" --n-jobs "${JOBS:-2}" --output "$output" --no-progress-bar
    status=$?
    echo "$(date -u +%FT%TZ) end $algo $env 1M (exit $status)"
    continue
  fi
  # RL Zoo's tuned hyperparameters for the v4 env (rl_zoo3's hyperparams/<algo>.yml), as far as the search has their
  # dimensions (not PPO's ortho_init=False), are queued as a trial of each 300k study: the benchmark's rl-zoo entry
  # is the bar an entry must clear
  zoo=()
  case $study in
    trpo:Ant-v5) zoo=(learning_rate=1e-3,n_critic_updates=20,gamma=0.99,gae_lambda=0.95,net_arch=64-64
                      learning_rate=1e-3,n_critic_updates=20,gamma=0.99,gae_lambda=0.95) ;;  # and the preset's net
    trpo:HalfCheetah-v5) zoo=(learning_rate=1e-3,n_critic_updates=20,gamma=0.99,gae_lambda=0.95,target_kl=0.04,net_arch=64-64) ;;
    ppo:HalfCheetah-v5) zoo=(n_steps=512,batch_size=64,gamma=0.98,learning_rate=2.0633e-05,ent_coef=0.000401762,clip_range=0.1,n_epochs=20,gae_lambda=0.92,max_grad_norm=0.8,vf_coef=0.58096,net_arch=256-256,activation_fn=relu,log_std_init=-2) ;;
    ppo:Hopper-v5) zoo=(n_steps=512,batch_size=32,gamma=0.999,learning_rate=9.80828e-05,ent_coef=0.00229519,clip_range=0.2,n_epochs=5,gae_lambda=0.99,max_grad_norm=0.7,vf_coef=0.835671,net_arch=256-256,activation_fn=relu,log_std_init=-2) ;;
    ppo:Walker2d-v5) zoo=(n_steps=512,batch_size=32,gamma=0.99,learning_rate=5.05041e-05,ent_coef=0.000585045,clip_range=0.1,n_epochs=20,gae_lambda=0.95,max_grad_norm=1,vf_coef=0.871923,net_arch=64-64) ;;
    ppo:Ant-v5) zoo=(n_steps=2048,batch_size=64,gamma=0.99,learning_rate=3e-4,ent_coef=0.0,clip_range=0.2,n_epochs=10,gae_lambda=0.95,max_grad_norm=0.5,vf_coef=0.5,net_arch=64-64) ;;  # SB3's defaults
  esac
  enqueue=()
  for point in "${zoo[@]}"; do enqueue+=(--enqueue "$point"); done
  case $study in
    # trial 0 is the entry (8 envs, rollouts of 8 x 256 steps, gamma 0.95); with gamma 0.99 no configuration tried
    # reached the goal in 100k-300k steps, with 0.95 the entry's first success came at about 80k steps (seed 0), so
    # trials get 300k
    *:Fetch*) budget=(--n-trials 20 --max-trials 20 --n-timesteps 300000 --n-eval-episodes 10) ;;
    # TRPO Hopper and Walker2d (30 trials each) were tuned before the RL Zoo points were queued. TRPO Ant: its preset
    # entry (trial 0) stays near its first evaluation (86, then -4..2), and the first sampled trials fall from ~1000
    # (standing still) as they train; the RL Zoo points went into the running study as trials 6 and 7
    trpo:*) budget=(--n-trials 30 --max-trials 30 --n-timesteps 300000) ;;
    # PPO trials take ~3x TRPO's time: 20 trials
    *) budget=(--n-trials 20 --max-trials 20 --n-timesteps 300000) ;;
  esac
  echo "$(date -u +%FT%TZ) start $algo $env"
  sb3-trust tune --algo "$algo" --env "$env" --config "zoo_configs/$algo.yml" "${budget[@]}" ${enqueue[@]+"${enqueue[@]}"} \
    --n-jobs "${JOBS:-2}" --output "$output" --no-progress-bar
  status=$?
  echo "$(date -u +%FT%TZ) end $algo $env (exit $status)"
done
