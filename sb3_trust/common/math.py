"""Small numerical routines shared by the algorithms."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch as th


def conjugate_gradient(
    matrix_vector_product: Callable[[th.Tensor], th.Tensor],
    b: th.Tensor,
    max_iter: int,
    residual_tol: float = 1e-10,
) -> tuple[th.Tensor, float]:
    """Approximately solve ``A x = b`` for symmetric positive-definite ``A``, given only ``v -> A v``.

    Starts from ``x = 0`` and stops after ``max_iter`` iterations or when ``|r|^2 < residual_tol``
    (Nocedal & Wright, Algorithm 5.2). In exact arithmetic it is exact after ``dim(b)`` iterations.

    :return: ``(x, |r|)`` with ``r`` the recursively updated residual, ``b - A x`` in exact arithmetic
    """
    x = th.zeros_like(b)
    r = b.clone()
    p = b.clone()
    r_dot_r = th.dot(r, r)
    for _ in range(max_iter):
        if r_dot_r < residual_tol:
            break
        a_p = matrix_vector_product(p)
        alpha = r_dot_r / th.dot(p, a_p)
        x += alpha * p
        r -= alpha * a_p
        new_r_dot_r = th.dot(r, r)
        p = r + (new_r_dot_r / r_dot_r) * p
        r_dot_r = new_r_dot_r
    return x, float(th.sqrt(r_dot_r))


def flatten(tensors: Sequence[th.Tensor]) -> th.Tensor:
    return th.cat([t.reshape(-1) for t in tensors])


def unflatten_like(vector: th.Tensor, like: Sequence[th.Tensor]) -> list[th.Tensor]:
    """Split a flat vector into tensors shaped as ``like``."""
    out, start = [], 0
    for t in like:
        out.append(vector[start : start + t.numel()].view_as(t))
        start += t.numel()
    return out


@th.no_grad()
def assign_flat(params: Sequence[th.Tensor], vector: th.Tensor) -> None:
    """Copy a flat vector into parameters in place (their storage and identity are kept)."""
    for param, value in zip(params, unflatten_like(vector, params), strict=True):
        param.copy_(value)
