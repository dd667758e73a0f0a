"""``python -m sb3_trust.tuning --algo ppo --env Pendulum-v1 --n-trials 20 --n-timesteps 50000``."""

from sb3_trust.tuning.cli import main

# the guard matters: worker processes are spawned, and re-import this module as ``__mp_main__``
if __name__ == "__main__":
    raise SystemExit(main())
