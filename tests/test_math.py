"""Conjugate gradient on systems whose solution is known by hand."""

from __future__ import annotations

import torch as th

from sb3_trust.common.math import conjugate_gradient, flatten, unflatten_like


def test_conjugate_gradient_solves_2x2_spd_system():
    # A = [[4, 1], [1, 3]], b = [1, 2]: det = 11, x = A^-1 b = [3 - 2, 8 - 1] / 11 = [1/11, 7/11]
    a = th.tensor([[4.0, 1.0], [1.0, 3.0]], dtype=th.float64)
    b = th.tensor([1.0, 2.0], dtype=th.float64)
    x, residual = conjugate_gradient(lambda v: a @ v, b, max_iter=2)
    assert th.allclose(x, th.tensor([1 / 11, 7 / 11], dtype=th.float64), atol=1e-12)
    # two iterations are exact for a 2x2 system
    assert residual < 1e-10


def test_conjugate_gradient_first_iterate_is_steepest_descent_step():
    # After one iteration x = (b.b / b.A b) b: b = [1, 2], A b = [6, 7], b.b = 5, b.A b = 20 -> x = [0.25, 0.5]
    a = th.tensor([[4.0, 1.0], [1.0, 3.0]], dtype=th.float64)
    b = th.tensor([1.0, 2.0], dtype=th.float64)
    x, residual = conjugate_gradient(lambda v: a @ v, b, max_iter=1)
    assert th.allclose(x, th.tensor([0.25, 0.5], dtype=th.float64))
    # r = b - A x = [1 - 1.5, 2 - 1.75] = [-0.5, 0.25], |r| = sqrt(0.3125)
    assert abs(residual - 0.3125**0.5) < 1e-12


def test_conjugate_gradient_on_random_spd_system_matches_direct_solve():
    g = th.Generator().manual_seed(3)
    m = th.randn(20, 20, generator=g, dtype=th.float64)
    a = m @ m.T + 20 * th.eye(20, dtype=th.float64)
    b = th.randn(20, generator=g, dtype=th.float64)
    x, residual = conjugate_gradient(lambda v: a @ v, b, max_iter=20)
    # CG stops once |r|^2 < 1e-10, i.e. |r| < 1e-5; the smallest eigenvalue is >= 20, so |x - x*| < 5e-7
    assert residual < 1e-5
    assert th.allclose(x, th.linalg.solve(a, b), atol=5e-7)


def test_flatten_and_unflatten_round_trip():
    like = [th.zeros(2, 3), th.zeros(4)]
    vector = th.arange(10.0)
    parts = unflatten_like(vector, like)
    assert [p.shape for p in parts] == [th.Size([2, 3]), th.Size([4])]
    assert th.equal(flatten(parts), vector)
