"""Scalar algebra with trace-time constant folding, shared by every backend of the fast path.

A *scalar* is a Python ``float`` (a model constant known at trace time) or a per-sample
value: a JAX array of the batch shape (XLA and Pallas backends), a symbolic C++ variable
(``codegen.Sym``, native backend) or a forward-mode ``dual.Dual`` of any of these. Products
and sums with the constants 0, 1 and -1 are folded in Python, so the program contains only
the arithmetic the model's numbers need: a joint whose fixed placement is a signed
permutation costs no multiplication to rotate through, a zero centre-of-mass component none
to multiply by. 3-vectors are tuples of three scalars.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Sequence
from typing import Any, Union

Scalar = Union[float, Any]
Vec3 = tuple[Scalar, Scalar, Scalar]

ZERO3: Vec3 = (0.0, 0.0, 0.0)

_FENCING = contextvars.ContextVar("lietorch_cartan_fast_fencing", default=False)


def is_const(x: Scalar) -> bool:
    return isinstance(x, float)


def is_zero(x: Scalar) -> bool:
    return isinstance(x, float) and x == 0.0


def add(a: Scalar, b: Scalar) -> Scalar:
    if is_zero(a):
        return b
    if is_zero(b):
        return a
    return a + b


def sub(a: Scalar, b: Scalar) -> Scalar:
    if is_zero(b):
        return a
    if is_zero(a):
        return -b
    return a - b


def mul(a: Scalar, b: Scalar) -> Scalar:
    if is_const(b) and not is_const(a):
        a, b = b, a
    if is_const(a):
        if a == 0.0 or is_zero(b):
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
    elif is_zero(b):
        return 0.0
    return a * b


def div(a: Scalar, b: Scalar) -> Scalar:
    if is_zero(a):
        return 0.0
    if is_const(b) and b == 1.0:
        return a
    return a / b


def lin(coeffs: Sequence[Scalar], xs: Sequence[Scalar]) -> Scalar:
    """sum_k coeffs[k] * xs[k], folding zeros and unit coefficients."""
    out: Scalar = 0.0
    for c, x in zip(coeffs, xs):
        out = add(out, mul(c, x))
    return out


def add3(a: Vec3, b: Vec3) -> Vec3:
    return (add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2]))


def sub3(a: Vec3, b: Vec3) -> Vec3:
    return (sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2]))


def scale3(k: Scalar, a: Vec3) -> Vec3:
    return (mul(k, a[0]), mul(k, a[1]), mul(k, a[2]))


def dot3(a: Vec3, b: Vec3) -> Scalar:
    return lin(a, b)


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (sub(mul(a[1], b[2]), mul(a[2], b[1])),
            sub(mul(a[2], b[0]), mul(a[0], b[2])),
            sub(mul(a[0], b[1]), mul(a[1], b[0])))


def cross_ez(x: Vec3) -> Vec3:
    """x × e_z."""
    return (x[1], sub(0.0, x[0]), 0.0)


def ez_cross(x: Vec3) -> Vec3:
    """e_z × x."""
    return (sub(0.0, x[1]), x[0], 0.0)


def matvec(m: Sequence[Sequence[Scalar]], x: Vec3) -> Vec3:
    """m @ x for a 3×3 nested sequence m."""
    return (lin(m[0], x), lin(m[1], x), lin(m[2], x))


def matTvec(m: Sequence[Sequence[Scalar]], x: Vec3) -> Vec3:
    """mᵀ @ x."""
    return tuple(lin((m[0][k], m[1][k], m[2][k]), x) for k in range(3))  # type: ignore[return-value]


def rotz(c: Scalar, s: Scalar, x: Vec3) -> Vec3:
    """Rz(θ) x with (c, s) = (cos θ, sin θ)."""
    return (sub(mul(c, x[0]), mul(s, x[1])), add(mul(s, x[0]), mul(c, x[1])), x[2])


def rotzT(c: Scalar, s: Scalar, x: Vec3) -> Vec3:
    """Rz(θ)ᵀ x."""
    return (add(mul(c, x[0]), mul(s, x[1])), sub(mul(c, x[1]), mul(s, x[0])), x[2])


def sincos(x: Scalar) -> tuple[Scalar, Scalar]:
    """(sin x, cos x) for whichever scalar type x is."""
    if hasattr(x, "sincos"):
        return x.sincos()
    from lietorch_cartan.dynamics._fast.trig import sincos as jax_sincos

    return jax_sincos(x)


@contextlib.contextmanager
def fencing(enabled: bool):
    """Within the block, `fence` materialises JAX arrays (the XLA:CPU backend)."""
    token = _FENCING.set(enabled)
    try:
        yield
    finally:
        _FENCING.reset(token)


def fence(tree):
    """Materialise the JAX-array leaves of a nested tuple (no-op unless `fencing`).

    XLA:CPU has no multi-output loop fusion: every materialised array is one loop that
    recomputes its whole producer cone, so an unrolled recursion read by n outputs costs
    O(n²) (Talos RNEA: 46 µs a sample unfenced, 1.5 µs fenced per body, measured). A size-2,
    half-padded ``reduce_window`` (x + 0 = x exactly) is a cheap op that XLA neither fuses
    nor simplifies away; ``optimization_barrier`` would not do: XLA:CPU strips it before
    fusion. Constants stay foldable Python floats.
    """
    if not _FENCING.get():
        return tree
    import jax
    import jax.numpy as jnp
    import numpy as np

    leaves, treedef = jax.tree_util.tree_flatten(tree)
    idx = [k for k, x in enumerate(leaves) if not is_const(x)]
    if not idx:
        return tree
    x = jnp.stack([leaves[k] for k in idx])[:, None]
    rest = (1,) * (x.ndim - 2)
    # a concrete (numpy) zero: JAX then takes its sum window rule, whose JVP stays linear
    # under jit + vmap (a traced init falls back to the generic rule, which breaks jacfwd)
    y = jax.lax.reduce_window(x, np.zeros((), x.dtype), jax.lax.add, (1, 2) + rest,
                              (1,) * x.ndim, ((0, 0), (1, 0)) + ((0, 0),) * len(rest))[:, 0]
    for j, k in enumerate(idx):
        leaves[k] = y[j]
    return jax.tree_util.tree_unflatten(treedef, leaves)
