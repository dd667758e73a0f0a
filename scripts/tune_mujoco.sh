#!/usr/bin/env bash
# The studies behind zoo_configs/' tuned MuJoCo entries (issue 16): TRPO and PPO on HalfCheetah-v5, Hopper-v5,
# Walker2d-v5 and Ant-v5, each from its shipped entry (trial 0), 30 trials of 300k steps on both cores; and the
# manipulation study, PPO on FetchReach-v4 (sparse reward) from its entry with 8 environments stepped together, 20
# trials of 100k steps scored on 10 episodes. Each study lives in docs/studies/<algo>-<env>/study.journal: running
# this again resumes where it stopped (a trial cut short is retried after 3 missed heartbeats), and a finished
# study is skipped at once. Commit docs/studies/ before a session ends: the machine does not keep /work.
#
#   nohup scripts/tune_mujoco.sh > tune_mujoco.log 2>&1 &      # all of them, in this order
#   scripts/tune_mujoco.sh trpo:Hopper-v5 ppo:Hopper-v5         # some
set -uo pipefail
cd "$(dirname "$0")/.."
studies=("$@")
if [ ${#studies[@]} -eq 0 ]; then
  studies=(trpo:Hopper-v5 trpo:Walker2d-v5 trpo:Ant-v5 trpo:HalfCheetah-v5
           ppo:HalfCheetah-v5 ppo:Hopper-v5 ppo:Walker2d-v5 ppo:Ant-v5 ppo:FetchReach-v4)
fi
for study in "${studies[@]}"; do
  algo=${study%%:*} env=${study#*:}
  case $env in
    # trial 0 is the entry with 8 envs (a rollout of 8 x 2048 steps); trial 1 keeps the entry's 2048-step
    # rollout with 8 envs and a 4x larger minibatch. Last in the queue: trial 1's configuration, trained by sb3-trust train
    # for 100k steps (seed 0), reached no success and its exploration faded (training episodes' mean return
    # -49.5 in the first 10k steps, -49.9 from 40k on); a search at this budget may see no signal at all
    Fetch*) budget=(--n-envs 8 --n-trials 20 --max-trials 20 --n-timesteps 100000 --n-eval-episodes 10
                    --enqueue n_steps=256,batch_size=256) ;;
    # Ant: the preset entry (trial 0) stays near its first evaluation (86, then -4..2) and the first sampled trials
    # fall from ~1000 (standing still) as they train; RL Zoo's TRPO Ant-v4 hyperparameters (its 2 x 1024 rollout is
    # the base's 2048) were queued into the running study as trials 6 and 7, on SB3's 64-64 network and the
    # preset's 256-256
    Ant-v5) budget=(--n-trials 30 --max-trials 30 --n-timesteps 300000
                    --enqueue learning_rate=1e-3,n_critic_updates=20,gamma=0.99,gae_lambda=0.95,net_arch=64-64
                    --enqueue learning_rate=1e-3,n_critic_updates=20,gamma=0.99,gae_lambda=0.95) ;;
    *) budget=(--n-trials 30 --max-trials 30 --n-timesteps 300000) ;;
  esac
  echo "$(date -u +%FT%TZ) start $algo $env"
  sb3-trust tune --algo "$algo" --env "$env" --config "zoo_configs/$algo.yml" "${budget[@]}" \
    --n-jobs 2 --output "docs/studies/$algo-$env" --no-progress-bar
  echo "$(date -u +%FT%TZ) end $algo $env (exit $?)"
done
