"""Bi-invariant symmetric forms: the pencil Q_p on se(3) (Selig eqs. 18–23) and the forms of
the other groups' algebras; ``inner`` takes the group class, as ``curves`` does."""

from __future__ import annotations

import jax.numpy as jnp

from ..groups import SE2, SE3, SO3, SU2, LieGroup
from ..groups.base import default_dtype


def bi_invariant_metric(alpha, beta, dtype=jnp.float64):
    """Q_p = [[−2α I₃, β I₃], [β I₃, 0]] (6, 6) in (ω, v) order, p = α/β (Selig eq. 19).

    Ad(G)ᵀ Q_p Ad(G) = Q_p for every G ∈ SE(3) (eq. 22); Q_0 is the Klein form (indefinite,
    α = 0), Q_∞ ∝ the Killing form (β = 0, degenerate). alpha/beta may be traced scalars.
    """
    dtype = default_dtype(dtype)
    eye = jnp.eye(3, dtype=dtype)
    a = jnp.asarray(alpha, dtype)
    b = jnp.asarray(beta, dtype)
    top = jnp.concatenate([-2.0 * a * eye, b * eye], axis=-1)
    bottom = jnp.concatenate([b * eye, jnp.zeros_like(eye)], axis=-1)
    return jnp.concatenate([top, bottom], axis=-2)


def bi_invariant_form(group: type[LieGroup], alpha=1.0, beta=1.0, dtype=jnp.float64):
    """The matrix Q (n, n) of a bi-invariant symmetric form on the algebra of ``group``:
    Q_p for SE3, −2α I for SO3 and SU2, −2α on the rotation of SE2 (degenerate)."""
    if group is SE3:
        return bi_invariant_metric(alpha, beta, dtype)
    if group not in (SO3, SU2, SE2):
        raise TypeError("bi_invariant_form: no form implemented for "
                        f"{getattr(group, '__name__', group)}; use SE3, SO3, SU2 or SE2")
    n = group.tangent_dim
    diag = jnp.zeros(n, dtype).at[0 if group is SE2 else slice(None)].set(-2.0 * alpha)
    return jnp.diag(diag)


def inner(group: type[LieGroup], x, y, alpha=1.0, beta=1.0):
    """⟨x, y⟩ = xᵀ Q y under :func:`bi_invariant_form` (Selig eq. 18): (..., n) → (...)."""
    Q = bi_invariant_form(group, alpha, beta, jnp.result_type(x, y))
    return jnp.einsum("...i,ij,...j->...", x, Q, y)
