"""Where sb3-trust's PPO spends its time, in microseconds, against the arithmetic it cannot avoid.

Two tables. **Rollout step**: the raw environment, SB3's Monitor, the actor, and everything else
``collect_rollouts`` does (the step loop, the VecEnv, the buffer, callbacks, NaN checks, the end-of-rollout
pass and GAE). Collection can reach half the raw environment's step rate only if the actor and everything else
together cost less than one raw environment step. **PPO minibatch** (the specification's network and batch of
64): one whole gradient step of sb3-trust (closed-form forward and backward, norm, clipping, Adam) as ``train``
runs it, its parts, the floor of the same matrix products and the fused Adam kernel alone on preallocated
tensors, and SB3's PPO ``train()`` per minibatch with the same network and hyperparameters.

Each part is timed alone with ``time.perf_counter`` in this process with ``torch.set_num_threads(1)``,
interleaved, keeping the fastest of ``--repeats`` (the cost without interference from other processes). The
parts are timed separately, so they need not add up exactly to the whole.

    python scripts/profile_speed.py                         # HalfCheetah-v5 and Pendulum-v1, both tables
    python scripts/profile_speed.py --envs Hopper-v5 --tables rollout
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import stable_baselines3
import torch as th
from _machine import cpu_model, git_commit  # scripts/_machine.py, beside this script
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor

import sb3_trust
from sb3_trust.common.on_policy import _action_sampler


def env_steps(env: gym.Env, steps: int, seed: int) -> float:
    """Seconds for ``steps`` calls of ``env.step`` with random actions drawn beforehand (resets not timed)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    seconds = 0.0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            seconds += time.perf_counter() - start
            env.reset()
            start = time.perf_counter()
    env.close()
    return seconds + time.perf_counter() - start


def rollout_parts(env_id: str, steps: int, seed: int) -> dict[str, Callable[[], float]]:
    """Each part's measurement: a call returning seconds per step."""

    def raw() -> float:
        return env_steps(gym.make(env_id), steps, seed) / steps

    def monitored() -> float:
        return env_steps(Monitor(gym.make(env_id)), steps, seed) / steps

    model = sb3_trust.PPO("MlpPolicy", make_vec_env(env_id, 1, seed=seed), n_steps=steps, seed=seed)
    _, callback = model._setup_learn(10 * steps, callback=None, reset_num_timesteps=True, tb_log_name="profile")
    callback.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, callback, model.rollout_buffer, steps)  # warm-up
    observations = model.rollout_buffer.observations[:, :1]  # (steps, 1, ...): one env's observations

    def actor() -> float:
        sample = _action_sampler(model.policy, model.device, steps, 1)
        start = time.perf_counter()
        for obs in observations:
            sample(obs)
        return (time.perf_counter() - start) / steps

    def collection() -> float:
        start = time.perf_counter()
        model.collect_rollouts(model.env, callback, model.rollout_buffer, steps)
        return (time.perf_counter() - start) / steps

    return {"raw env.step": raw, "Monitor(env).step": monitored, "actor": actor, "collect_rollouts": collection}


def minibatch_parts(env_id: str, seed: int) -> dict[str, Callable[[], float]]:
    """Each part's measurement for PPO minibatches: a call returning seconds per minibatch."""
    model = sb3_trust.PPO("MlpPolicy", make_vec_env(env_id, 1, seed=seed), seed=seed)
    model.learn(model.n_steps)  # one rollout and one update: the buffer is full, Adam's state exists
    fast = model.plain_actor_critic()
    assert fast is not None, "the specification's policy has the closed-form passes"
    data = model.rollout_tensors()
    inputs = fast.inputs(data.observations)  # type: ignore[arg-type]
    permutation = th.randperm(len(data))
    shuffled, shuffled_inputs, advantages = data.rows(permutation), inputs[permutation], data.advantages[permutation]
    size = model.batch_size
    batches = [slice(start, start + size) for start in range(0, len(data), size)]
    parameters = [p for p in model.policy.parameters() if p.requires_grad]
    optimizer = model.policy.optimizer

    def minibatch(rows: slice) -> Any:
        return model._plain_minibatch(fast, shuffled_inputs[rows], shuffled.rows(rows), advantages[rows], 0.2, None)

    def whole_step() -> float:
        start = time.perf_counter()
        for rows in batches:
            step = minibatch(rows)
            step.backward()
            model._gradient_step(optimizer, parameters, model.max_grad_norm, fast)
        return (time.perf_counter() - start) / len(batches)

    def forward() -> float:
        start = time.perf_counter()
        for rows in batches:
            minibatch(rows)
        return (time.perf_counter() - start) / len(batches)

    def backward() -> float:
        steps = [minibatch(rows) for rows in batches]
        start = time.perf_counter()
        for step in steps:
            step.backward()
        return (time.perf_counter() - start) / len(batches)

    def gradient_step() -> float:
        start = time.perf_counter()
        for _ in batches:
            model._gradient_step(optimizer, parameters, model.max_grad_norm, fast)
        return (time.perf_counter() - start) / len(batches)

    # the same matrix products on preallocated tensors: forward (addmm), weight gradients and input gradients
    products: list[tuple[Callable[..., th.Tensor], tuple[th.Tensor, ...], th.Tensor]] = []
    for net in (fast.actor, fast.critic):
        assert net is not None
        for i, layer in enumerate(net.layers):
            n_out, n_in = layer.linear.weight.shape
            x, g, w = th.randn(size, n_in), th.randn(size, n_out), th.randn(n_out, n_in)
            products.append((th.addmm, (th.randn(n_out), x, w.t()), th.empty(size, n_out)))
            products.append((th.mm, (g.t(), x), th.empty(n_out, n_in)))
            if i > 0:
                products.append((th.mm, (g, w), th.empty(size, n_in)))

    def matrix_products() -> float:
        start = time.perf_counter()
        for _ in batches:
            for function, arguments, out in products:
                function(*arguments, out=out)
        return (time.perf_counter() - start) / len(batches)

    state = [optimizer.state[p] for p in parameters]
    copies = [[t.clone() for t in tensors] for tensors in (parameters, [p.grad for p in parameters])]
    moments = [[s[key].clone() for s in state] for key in ("exp_avg", "exp_avg_sq")]
    counters = [s["step"].clone() for s in state]

    def adam_kernel() -> float:
        start = time.perf_counter()
        for _ in batches:
            th._foreach_add_(counters, 1)
            th._fused_adam_(
                copies[0], copies[1], moments[0], moments[1], [], counters,
                amsgrad=False, lr=3e-4, beta1=0.9, beta2=0.999, weight_decay=0.0, eps=1e-5, maximize=False,
            )  # fmt: skip
        return (time.perf_counter() - start) / len(batches)

    def train_per_minibatch(algorithm: Any) -> Callable[[], float]:
        per_update = algorithm.n_epochs * -(-algorithm.n_steps // algorithm.batch_size)

        def run() -> float:
            start = time.perf_counter()
            algorithm.train()
            return (time.perf_counter() - start) / per_update

        return run

    sb3 = stable_baselines3.PPO(
        "MlpPolicy",
        make_vec_env(env_id, 1, seed=seed),
        seed=seed,
        ent_coef=0.01,
        n_steps=2048,
        batch_size=64,
        n_epochs=10,
        policy_kwargs=dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=th.nn.Tanh),
    )
    sb3.learn(sb3.n_steps)
    return {
        "SB3 PPO train(), per minibatch": train_per_minibatch(sb3),
        "sb3-trust train(), per minibatch": train_per_minibatch(model),
        "one gradient step": whole_step,
        "forward and loss terms": forward,
        "backward": backward,
        "norm, clipping, Adam": gradient_step,
        "matrix products alone": matrix_products,
        "fused Adam kernel alone": adam_kernel,
    }


def minibatch_gradient(
    actor: list[th.Tensor], critic: list[th.Tensor], log_std: th.Tensor, x: th.Tensor, actions: th.Tensor,
    old_log_prob: th.Tensor, advantages: th.Tensor, returns: th.Tensor,
) -> list[th.Tensor]:  # fmt: skip
    """The PPO minibatch gradient of fast_mlp's closed form as one pure function of tensors (2-hidden-layer Tanh
    actor and critic, clip range 0.2, vf_coef 0.5, ent_coef 0.01), for torch.compile to trace whole."""
    n, dim = actions.shape

    def forward(w: list[th.Tensor]) -> list[th.Tensor]:
        h1 = th.tanh(th.addmm(w[1], x, w[0].t()))
        h2 = th.tanh(th.addmm(w[3], h1, w[2].t()))
        return [h1, h2, th.addmm(w[5], h2, w[4].t())]

    def backward(w: list[th.Tensor], h: list[th.Tensor], g: th.Tensor) -> list[th.Tensor]:
        grads = [g.t() @ h[1], g.sum(0)]
        g = (g @ w[4]) * (1 - h[1] * h[1])
        grads = [g.t() @ h[0], g.sum(0), *grads]
        g = (g @ w[2]) * (1 - h[0] * h[0])
        return [g.t() @ x, g.sum(0), *grads]

    a, c = forward(actor), forward(critic)
    inv_std = th.exp(-log_std)
    z = (actions - a[2]) * inv_std
    z_squared = z * z
    log_prob = -0.5 * z_squared.sum(1) - (log_std.sum() + dim * 0.9189385332046727)
    ratio = th.exp(log_prob - old_log_prob)
    surrogate = ratio * advantages
    clipped = th.clamp(ratio, 0.8, 1.2) * advantages
    grad_log_prob = th.where(surrogate <= clipped, surrogate, 0.0) * (-1.0 / n)
    grad_mean = grad_log_prob[:, None] * z * inv_std
    grad_log_std = (grad_log_prob[:, None] * (z_squared - 1.0)).sum(0) - 0.01
    grad_values = ((c[2].flatten() - returns) * (1.0 / n))[:, None]
    return [*backward(actor, a, grad_mean), *backward(critic, c, grad_values), grad_log_std]


def compile_parts(env_id: str, seed: int, repeats: int) -> dict[str, float]:
    """Seconds to compile :func:`minibatch_gradient` and microseconds per call, eager and compiled."""
    model = sb3_trust.PPO("MlpPolicy", make_vec_env(env_id, 1, seed=seed), seed=seed)
    model.learn(model.n_steps)
    fast = model.plain_actor_critic()
    assert fast is not None
    assert fast.actor is not None
    data = model.rollout_tensors()
    rows = slice(0, model.batch_size)
    weights = [[p.detach() for p in net.parameters()] for net in (fast.actor, fast.critic)]
    arguments = (*weights, model.policy.log_std.detach(), fast.inputs(data.observations)[rows])  # type: ignore[arg-type]
    arguments += (data.actions[rows], data.old_log_prob[rows], data.advantages[rows], data.returns[rows])
    start = time.perf_counter()
    compiled = th.compile(minibatch_gradient, fullgraph=True, dynamic=False)
    compiled(*arguments)
    compile_seconds = time.perf_counter() - start

    def per_call(function: Callable[..., Any]) -> Callable[[], float]:
        def run() -> float:
            start = time.perf_counter()
            for _ in range(200):
                function(*arguments)
            return (time.perf_counter() - start) / 200

        return run

    us = fastest({"eager": per_call(minibatch_gradient), "compiled": per_call(compiled)}, repeats)
    return {"compile_seconds": compile_seconds, **us}


def fastest(measures: dict[str, Callable[[], float]], repeats: int) -> dict[str, float]:
    """Microseconds: the fastest of ``repeats`` interleaved runs of each measure."""
    times: dict[str, list[float]] = {name: [] for name in measures}
    for _ in range(repeats):
        for name, measure in measures.items():
            times[name].append(measure())
    return {name: 1e6 * min(values) for name, values in times.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", nargs="+", default=["HalfCheetah-v5", "Pendulum-v1"], help="gymnasium env ids")
    parser.add_argument(
        "--tables",
        nargs="+",
        choices=["rollout", "minibatch", "compile"],
        default=["rollout", "minibatch"],
        help="what to time (compile: torch.compile of the closed-form minibatch gradient, eager against compiled; "
        "needs a C++ compiler, about 30 s per env)",
    )
    parser.add_argument("--steps", type=int, default=2048, help="rollout steps per measurement (one rollout)")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats (the fastest is kept)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be at least 1")
    th.set_num_threads(1)
    print(f"$ python {' '.join(sys.argv)}")
    print(f"sb3-trust {git_commit()}; {cpu_model()}; torch.set_num_threads(1); fastest of {args.repeats}")
    if "rollout" in args.tables:
        print("\n| env | raw env.step | Monitor overhead | actor (NumPy, sampled) | everything else | collect_rollouts "
              "| collection / raw rate |")  # fmt: skip
        print("|---|---:|---:|---:|---:|---:|---:|")
        for env_id in args.envs:
            us = fastest(rollout_parts(env_id, args.steps, args.seed), args.repeats)
            monitor = us["Monitor(env).step"] - us["raw env.step"]
            rest = us["collect_rollouts"] - us["Monitor(env).step"] - us["actor"]
            print(
                f"| {env_id} | {us['raw env.step']:.1f} µs | {monitor:.1f} µs | {us['actor']:.1f} µs | {rest:.1f} µs "
                f"| {us['collect_rollouts']:.1f} µs | {us['raw env.step'] / us['collect_rollouts']:.2f}x |"
            )
        print(
            "\neverything else = collect_rollouts - Monitor(env).step - actor: the step loop, the VecEnv, the buffer, "
            "callbacks, NaN checks, the end-of-rollout pass and GAE, per step."
        )
    if "minibatch" in args.tables:
        for env_id in args.envs:
            us = fastest(minibatch_parts(env_id, args.seed), args.repeats)
            print(f"\nPPO minibatch of 64, spec network, {env_id} (µs per minibatch)\n")
            print("| part | µs |\n|---|---:|")
            for name, value in us.items():
                print(f"| {name} | {value:.0f} |")
    if "compile" in args.tables:
        print(
            "\n| env | compile time | eager µs per minibatch | compiled | saved per minibatch "
            "| break-even minibatches |"
        )
        print("|---|---:|---:|---:|---:|---:|")
        for env_id in args.envs:
            r = compile_parts(env_id, args.seed, args.repeats)
            saved = r["eager"] - r["compiled"]
            even = f"{r['compile_seconds'] * 1e6 / saved:,.0f}" if saved > 0 else "never"
            print(
                f"| {env_id} | {r['compile_seconds']:.1f} s | {r['eager']:.0f} | {r['compiled']:.0f} "
                f"| {saved:.0f} | {even} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
