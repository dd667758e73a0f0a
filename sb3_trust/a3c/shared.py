"""Shared memory for A3C: the policy's tensors and the optimizer's statistics, seen by every worker process.

The main process moves every parameter and buffer of the policy (the normalization statistics included) and
every tensor of the optimizer's state into shared memory (``share_memory_()``: the same tensor objects, new
storage). A worker receives those tensors (torch.multiprocessing sends shared storage by handle, no copy) and
attaches them to a policy of its own building, so that its optimizer steps write the main process's
parameters, and its statistics updates the main process's buffers.
"""

from __future__ import annotations

import torch as th
from torch import nn
from torch.optim.optimizer import Optimizer

#: the optimizers whose state :func:`init_optimizer_state` knows how to create before the first step
SHARED_OPTIMIZERS: tuple[type[Optimizer], ...] = (th.optim.RMSprop, th.optim.Adam)


def module_tensors(module: nn.Module) -> dict[str, th.Tensor]:
    """Every parameter and buffer of ``module`` by name, non-persistent buffers included (the normalizers'
    float32 caches are such buffers: a worker must share them too, or its forward pass would read stale ones)."""
    tensors: dict[str, th.Tensor] = {name: param.data for name, param in module.named_parameters()}
    for name, buffer in module.named_buffers():
        tensors[name] = buffer
    return tensors


def share_module(module: nn.Module) -> dict[str, th.Tensor]:
    """Move ``module``'s parameters and buffers into shared memory (in place) and return them by name."""
    module.share_memory()  # parameters and every registered buffer, persistent or not
    return module_tensors(module)


def attach_tensors(module: nn.Module, tensors: dict[str, th.Tensor], *, buffers_only: bool = False) -> None:
    """Make ``module``'s parameters and buffers the given tensors (no copy): parameters keep their ``Parameter``
    objects (optimizers built on them stay valid) and take the tensors as ``.data``.

    :param buffers_only: attach the buffers alone (the parameters stay ``module``'s own)
    :raises ValueError: if the names or shapes differ from ``module``'s
    """
    own = module_tensors(module)
    if own.keys() != tensors.keys():
        raise ValueError(f"the shared tensors do not fit the policy: {sorted(own.keys() ^ tensors.keys())[:3]}")
    parameters = dict(module.named_parameters())
    for name, tensor in tensors.items():
        if buffers_only and name in parameters:
            continue
        if own[name].shape != tensor.shape:
            raise ValueError(f"the shared tensor {name} has shape {tuple(tensor.shape)}, not {tuple(own[name].shape)}")
        if name in parameters:
            parameters[name].data = tensor
        else:
            owner_name, _, buffer_name = name.rpartition(".")
            owner = module.get_submodule(owner_name)
            owner._buffers[buffer_name] = tensor


def init_optimizer_state(optimizer: Optimizer) -> None:
    """Create the state of every parameter of ``optimizer`` now, as its first ``step`` would (zeros), so that it
    can be shared before any step. State that exists (loaded from a zip) is kept.

    :raises ValueError: for an optimizer other than ``RMSprop`` or ``Adam``
    """
    if not isinstance(optimizer, SHARED_OPTIMIZERS):
        raise ValueError(
            f"A3C shares the statistics of RMSprop or Adam between its workers, not {type(optimizer).__name__}: "
            "pass optimizer_class=torch.optim.RMSprop or torch.optim.Adam in policy_kwargs"
        )
    for group in optimizer.param_groups:
        for param in group["params"]:
            state = optimizer.state[param]
            if len(state) > 0:
                continue
            # the dtype and device torch's own lazy initialization gives the step counter
            on_param_device = group.get("capturable", False) or group.get("fused", False)
            state["step"] = th.zeros((), dtype=th.float32, device=param.device if on_param_device else "cpu")
            if isinstance(optimizer, th.optim.RMSprop):
                state["square_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                if group["momentum"] > 0:
                    state["momentum_buffer"] = th.zeros_like(param, memory_format=th.preserve_format)
                if group["centered"]:
                    state["grad_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
            else:
                state["exp_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                state["exp_avg_sq"] = th.zeros_like(param, memory_format=th.preserve_format)
                if group["amsgrad"]:
                    state["max_exp_avg_sq"] = th.zeros_like(param, memory_format=th.preserve_format)


def share_optimizer(optimizer: Optimizer, parameter_names: dict[int, str]) -> dict[str, dict[str, th.Tensor]]:
    """Create ``optimizer``'s state (:func:`init_optimizer_state`), move it into shared memory (in place) and
    return it keyed by parameter name (``parameter_names``: ``id(param) -> name``)."""
    init_optimizer_state(optimizer)
    shared: dict[str, dict[str, th.Tensor]] = {}
    for param, state in optimizer.state.items():
        for tensor in state.values():
            if isinstance(tensor, th.Tensor):
                tensor.share_memory_()
        shared[parameter_names[id(param)]] = dict(state)
    return shared


def attach_optimizer_state(optimizer: Optimizer, module: nn.Module, state: dict[str, dict[str, th.Tensor]]) -> None:
    """Give ``optimizer`` (built on ``module``'s parameters) the shared state of :func:`share_optimizer`."""
    for name, param in module.named_parameters():
        if name in state:
            optimizer.state[param] = dict(state[name])


__all__ = [
    "SHARED_OPTIMIZERS",
    "attach_optimizer_state",
    "attach_tensors",
    "init_optimizer_state",
    "module_tensors",
    "share_module",
    "share_optimizer",
]
