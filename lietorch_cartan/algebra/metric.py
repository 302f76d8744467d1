"""The pencil of bi-invariant symmetric forms on se(3) (Selig eqs. 18–23)."""

from __future__ import annotations

import jax.numpy as jnp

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


def inner(x, y, alpha, beta):
    """⟨x, y⟩_{Q_p} = xᵀ Q_p y for se(3) vectors (..., 6) → (...)."""
    Qp = bi_invariant_metric(alpha, beta, jnp.result_type(x, y))
    return jnp.einsum("...i,ij,...j->...", x, Qp, y)
