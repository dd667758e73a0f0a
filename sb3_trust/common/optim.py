"""The fused Adam step without ``torch.optim.Adam.step``'s per-call Python work.

``Adam(fused=True).step()`` spends about as long in Python (hooks, lazy state, regrouping the tensors by
device and dtype, converting the step counters) as its one fused kernel takes on the specification's
142k-parameter network: roughly 0.1 ms of a PPO minibatch's 1-2 ms. :func:`adam_step` calls the same two
kernels ``torch.optim.Adam`` calls (``_foreach_add_`` on the step counters, then ``_fused_adam_``) with the
same arguments, on the optimizer's own state, so the parameters and the saved optimizer state are the same
bit for bit (``tests/test_fast_paths.py`` compares them). Anything it does not cover goes through
``optimizer.step()``, and so does everything when the private kernels differ from what this module expects
(another torch version): a one-time check against ``Adam.step`` on a tiny optimizer decides.
"""

from __future__ import annotations

import functools

import torch as th
from torch.optim import optimizer as optimizer_module
from torch.optim.optimizer import Optimizer

# hyperparameters whose non-default values adam_step leaves to Adam.step (they change the kernel or its inputs)
_DEFAULT_FLAGS = {"amsgrad": False, "maximize": False, "capturable": False, "differentiable": False}


def adam_step(optimizer: Optimizer) -> None:
    """``optimizer.step()``, by the direct fused-kernel call when ``optimizer`` is a plain CPU
    ``torch.optim.Adam(fused=True)`` whose state exists and whose parameters all have gradients."""
    if not _direct_step(optimizer):
        optimizer.step()


def _direct_step(optimizer: Optimizer) -> bool:
    """Step ``optimizer`` through the kernels and return True, or return False (nothing done) when it is not a
    case :func:`_kernel_calls` covers, has hooks, or this torch's kernels failed the one-time check."""
    if not direct_step_matches_adam() or _has_hooks(optimizer):
        return False
    calls = _kernel_calls(optimizer)
    if calls is None:
        return False
    _run_kernels(calls)
    return True


@functools.cache
def direct_step_matches_adam() -> bool:
    """Whether this torch's private kernels give ``Adam.step``'s results bit for bit, checked once on two steps
    of a 3-parameter optimizer (False, for the whole process, if hooks are registered globally at that moment:
    the check would call them)."""
    try:
        if _has_hooks(None):
            return False
        generator = th.Generator().manual_seed(0)
        start, grads = th.randn(3, generator=generator), [th.randn(3, generator=generator) for _ in range(2)]
        ours, reference = (th.optim.Adam([th.nn.Parameter(start.clone())], fused=True, eps=1e-5) for _ in range(2))
        for i, grad in enumerate(grads):
            for optimizer in (ours, reference):
                optimizer.param_groups[0]["params"][0].grad = grad.clone()
            if i == 0:
                ours.step()  # the first step creates the state
            else:
                calls = _kernel_calls(ours)
                if calls is None:
                    return False
                _run_kernels(calls)
            reference.step()
        return all(
            th.equal(a, b)
            for a, b in zip(ours.param_groups[0]["params"], reference.param_groups[0]["params"], strict=True)
        )
    except (AttributeError, RuntimeError, TypeError, ValueError):
        return False


def _has_hooks(optimizer: Optimizer | None) -> bool:
    """Step hooks registered globally, or on ``optimizer`` (which Adam.step would call)."""
    if optimizer_module._global_optimizer_pre_hooks or optimizer_module._global_optimizer_post_hooks:
        return True
    return optimizer is not None and bool(optimizer._optimizer_step_pre_hooks or optimizer._optimizer_step_post_hooks)


_KernelCall = tuple[dict, list[th.Tensor], list[th.Tensor], list[th.Tensor], list[th.Tensor], list[th.Tensor]]


def _kernel_calls(optimizer: Optimizer) -> list[_KernelCall] | None:
    """Per parameter group: the group and its parameters, gradients, moments and step counters; None when
    ``optimizer`` is anything but a plain fused CPU Adam with state for every parameter, all with gradients."""
    if type(optimizer) is not th.optim.Adam or "step" in vars(optimizer):
        return None  # a subclass, or a step replaced on the instance (a test's probe, say): its own step
    if getattr(optimizer, "grad_scale", None) is not None or getattr(optimizer, "found_inf", None) is not None:
        return None  # Adam.step would pass these (gradient unscaling) to the kernel
    calls = []
    for group in optimizer.param_groups:
        if not group.get("fused") or group.get("decoupled_weight_decay", False) or isinstance(group["lr"], th.Tensor):
            return None
        if any(group.get(key, default) != default for key, default in _DEFAULT_FLAGS.items()):
            return None
        if any(isinstance(beta, th.Tensor) for beta in group["betas"]):
            return None
        params, grads, exp_avgs, exp_avg_sqs, steps = [], [], [], [], []
        for p in group["params"]:
            state = optimizer.state.get(p)
            if p.grad is None or not state or p.device.type != "cpu" or p.grad.is_sparse:
                return None  # Adam.step skips or initializes these: leave it to Adam
            params.append(p)
            grads.append(p.grad)
            exp_avgs.append(state["exp_avg"])
            exp_avg_sqs.append(state["exp_avg_sq"])
            steps.append(state["step"])
        if len({(p.dtype, s.dtype, s.device) for p, s in zip(params, steps, strict=True)}) > 1:
            return None  # Adam regroups mixed dtypes into several kernel calls
        calls.append((group, params, grads, exp_avgs, exp_avg_sqs, steps))
    return calls


def _run_kernels(calls: list[_KernelCall]) -> None:
    """The two kernels ``Adam(fused=True).step`` runs per group: step counters + 1, then the fused update."""
    with th.no_grad():
        for group, params, grads, exp_avgs, exp_avg_sqs, steps in calls:
            if not params:
                continue
            beta1, beta2 = group["betas"]
            th._foreach_add_(steps, 1)
            th._fused_adam_(
                params,
                grads,
                exp_avgs,
                exp_avg_sqs,
                [],
                steps,
                amsgrad=False,
                lr=group["lr"],
                beta1=beta1,
                beta2=beta2,
                weight_decay=group["weight_decay"],
                eps=group["eps"],
                maximize=False,
                grad_scale=None,
                found_inf=None,
            )
