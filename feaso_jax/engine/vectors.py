"""Dot products and lengths of the engine's small vectors (positions on the pitch (2,), the
ball's position and contact normals (3,)), written out component by component.

``jnp.linalg.norm(v, axis=-1)`` and ``jnp.sum(a * b, -1)`` are reductions over an axis of 2 or
3. XLA compiles each reduction as a kernel of its own (a thunk on the CPU, a launch on a GPU)
that the code around it cannot fuse with, and a decision step has dozens of them: the policies'
distances to the ball, the referee's, the ball's contacts and Newton steps. The same sums
written as ``a0 * b0 + a1 * b1 (+ a2 * b2)`` are element-wise code that fuses into its
neighbours. Added in the order the reduction adds them, they are the same floating-point
numbers where no multiply-add is fused (the CPU, ``feaso_jax.xla_cpu``), but for the sign of
an exact zero (the reduction starts from +0).
"""

from __future__ import annotations

import functools
import operator

import jax.numpy as jnp


def dot(a, b):
    """The dot products of ``a`` and ``b`` over their last axis, of one length (the others
    broadcast)."""
    return functools.reduce(operator.add, [a[..., i] * b[..., i] for i in range(jnp.shape(a)[-1])])


def norm(v):
    """The lengths of the vectors ``v`` (..., n) over their last axis."""
    return jnp.sqrt(dot(v, v))
