"""Cayley tables of real Clifford algebras with a diagonal metric (NumPy, built at import).

A basis blade is a tuple of generator indices (e.g. ``(2, 0)`` is e₃e₁); the table
``gp[i, j, k]`` is the coefficient of blade k in the geometric product of blades i and j.
Every other bilinear product is the geometric product restricted by grades, so all of them
are derived here once and used by the G3 and conformal multivector types alike.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np


def _canonical(blade: tuple[int, ...]) -> tuple[int, int]:
    """(bitmask, sign) of a product of distinct generators, reordered ascending."""
    seq = list(blade)
    if len(set(seq)) != len(seq):
        raise ValueError(f"basis blade {blade} repeats a generator")
    sign = 1
    for i in range(len(seq)):  # bubble sort, counting transpositions
        for j in range(len(seq) - 1 - i):
            if seq[j] > seq[j + 1]:
                seq[j], seq[j + 1] = seq[j + 1], seq[j]
                sign = -sign
    mask = 0
    for g in seq:
        mask |= 1 << g
    return mask, sign


def _product_of_masks(a: int, b: int, metric: tuple[int, ...]) -> tuple[int, int]:
    """e_A e_B for ascending blades given as bitmasks: (bitmask, sign incl. metric)."""
    sign = 1
    # Reordering sign: count generator pairs (x in A, y in B) with x > y.
    aa = a >> 1
    while aa:
        if bin(aa & b).count("1") % 2:
            sign = -sign
        aa >>= 1
    common = a & b
    g = 0
    while common:
        if common & 1:
            sign *= metric[g]
        common >>= 1
        g += 1
    return a ^ b, sign


@dataclass(frozen=True)
class CliffordTables:
    """Basis, grades and product tables of one algebra."""

    blades: tuple[tuple[int, ...], ...]
    grades: np.ndarray  # (n,)
    gp: np.ndarray  # (n, n, n) geometric product
    outer: np.ndarray  # ⟨AᵣBₛ⟩_{r+s}
    inner: np.ndarray  # Hestenes / Doran–Lasenby: ⟨AᵣBₛ⟩_{|r−s|}, zero if r or s is 0
    left: np.ndarray  # left contraction ⟨AᵣBₛ⟩_{s−r}
    commutator: np.ndarray  # (AB − BA)/2
    anticommutator: np.ndarray  # (AB + BA)/2
    reverse: np.ndarray  # (n,) signs (−1)^{r(r−1)/2}
    involution: np.ndarray  # (n,) grade involution signs (−1)^r


def build_tables(metric: tuple[int, ...], blades: tuple[tuple[int, ...], ...]) -> CliffordTables:
    """Tables for the algebra with generator squares ``metric`` and the listed basis."""
    n = len(blades)
    if n != 2 ** len(metric):
        raise ValueError(f"{n} blades given for an algebra of dimension {2 ** len(metric)}")
    canon = [_canonical(b) for b in blades]
    index = {mask: (i, s) for i, (mask, s) in enumerate(canon)}
    if len(index) != n:
        raise ValueError("basis blades are not linearly independent")
    grades = np.array([len(b) for b in blades])
    gp = np.zeros((n, n, n))
    for i, (ma, sa) in enumerate(canon):
        for j, (mb, sb) in enumerate(canon):
            m, s = _product_of_masks(ma, mb, metric)
            k, sk = index[m]
            gp[i, j, k] = sa * sb * s * sk
    r = grades[:, None, None]
    s = grades[None, :, None]
    t = grades[None, None, :]
    outer = np.where(t == r + s, gp, 0.0)
    inner = np.where((t == np.abs(r - s)) & (r > 0) & (s > 0), gp, 0.0)
    left = np.where(t == s - r, gp, 0.0)
    swapped = np.transpose(gp, (1, 0, 2))
    rev = np.array([(-1) ** (g * (g - 1) // 2) for g in grades], dtype=float)
    inv = np.array([(-1) ** g for g in grades], dtype=float)
    return CliffordTables(blades, grades, gp, outer, inner, left,
                          0.5 * (gp - swapped), 0.5 * (gp + swapped), rev, inv)


#: Algebras by name, so that product plans can be cached on hashable keys.
REGISTRY: dict[str, CliffordTables] = {}


def register(name: str, tables: CliffordTables) -> CliffordTables:
    REGISTRY[name] = tables
    return tables


#: Products with at most this many nonzero terms are unrolled into fused multiply-adds;
#: larger ones (full conformal products) use one dense contraction, which compiles faster.
UNROLL_LIMIT = 64


@functools.cache
def _plan(algebra: str, product: str, idx_a: tuple[int, ...], idx_b: tuple[int, ...]):
    """Plan of one restricted product: output support, its nonzero terms and dense matrix.

    ``terms[r]`` lists (sign, i, j) with output blade ``support[r]`` = Σ sign a_i b_j;
    ``dense`` is the (ka·kb, len(support)) matrix of the same map.
    """
    full = getattr(REGISTRY[algebra], product)[np.ix_(idx_a, idx_b)]  # (ka, kb, n)
    support = tuple(int(k) for k in np.nonzero(np.any(full != 0, axis=(0, 1)))[0])
    terms = tuple(tuple((float(full[i, j, k]), int(i), int(j))
                        for i, j in np.argwhere(full[:, :, k] != 0)) for k in support)
    dense = full[:, :, list(support)].reshape(len(idx_a) * len(idx_b), len(support))
    return support, terms, dense


def bilinear(algebra: str, product: str, a, b, idx_a, idx_b):
    """A restricted product of coefficient arrays a (..., ka) on blades ``idx_a`` and
    b (..., kb) on ``idx_b``: returns (support, coefficients (..., len(support)))."""
    support, terms, dense = _plan(algebra, product, tuple(idx_a), tuple(idx_b))
    dtype = jnp.result_type(a, b)
    shape = jnp.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    if not support:
        return support, jnp.zeros(shape + (0,), dtype)
    if sum(len(t) for t in terms) > UNROLL_LIMIT:
        outer = (a[..., :, None] * b[..., None, :]).reshape(shape + (-1,))
        return support, outer @ jnp.asarray(dense, dtype)
    cols = []
    for column in terms:
        acc = None
        for sign, i, j in column:
            t = a[..., i] * b[..., j]
            if abs(sign) != 1.0:
                t = abs(sign) * t
            acc = (t if sign > 0 else -t) if acc is None else (acc + t if sign > 0 else acc - t)
        cols.append(jnp.broadcast_to(acc, shape))
    return support, jnp.stack(cols, axis=-1)


def embed(coeffs, src: tuple[int, ...], dst: tuple[int, ...]):
    """Coefficients on blades ``src`` re-laid on blades ``dst`` (zeros where missing;
    blades of src not in dst are dropped). Slices and a stack: no scatter."""
    zero = jnp.zeros(coeffs.shape[:-1], coeffs.dtype)
    pos = {k: i for i, k in enumerate(src)}
    return jnp.stack([coeffs[..., pos[k]] if k in pos else zero for k in dst], axis=-1)
