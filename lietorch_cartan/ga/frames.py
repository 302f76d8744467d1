"""Reciprocal frames and rotors from frames / vector correspondences (Lasenby et al. eqs. 20–22).

**Eq. 20, with the erratum.** If fₖ = R eₖ R̃ for a frame {eₖ} (any three non-coplanar
vectors) with reciprocal frame {eᵏ} (eᵏ·eⱼ = δᵏⱼ), then for every even multivector X

    X + Σₖ fₖ X eᵏ = 4 ⟨R̃ X⟩₀ R,                                                   (★)

because Σₖ eₖ A eᵏ = 3⟨A⟩₀ − ⟨A⟩₂ for even A in 3D. X = 1 gives R ∝ 1 + fₖeᵏ (eq. 20 as
it should read); the notes print 1 + eᵏfₖ, which equals 4⟨R⟩₀R̃ ∝ R̃, the reverse
(checked in tests/test_ga.py). Eq. 20 degenerates as ⟨R⟩₀ → 0 (rotations by π).

**Robust method (``method="eq20"``, the default).** (★) with X running over the even basis
Eₘ ∈ {1, e₂₃, e₃₁, e₁₂} gives four candidate sums Cₘ = Eₘ + Σₖ fₖEₘeᵏ = 4 rₘ R, where rₘ
are the coefficients of R, so together they form the 4×4 matrix C = 4 r rᵀ. The candidate
with the largest norm (|rₘ| ≥ ½ for at least one m) is normalised: exact for any rotation,
including π, with no conditionals beyond the argmax (this is Shepperd's quaternion-from-matrix
method written in geometric algebra; column 0 is eq. 20 itself).

**Least squares (``method="least_squares"``, and ``rotor_from_vectors``).** For noisy or
non-rigid data the rotor maximising Σₙ wₙ bₙ·(R aₙ R̃) = Σₙ wₙ⟨bₙ R aₙ R̃⟩₀ (equivalently
minimising Σₙ wₙ|bₙ − R aₙ R̃|² for fixed lengths) is the eigenvector of the largest
eigenvalue of the symmetric 4×4 matrix Kₘₚ = ½ Σₙ wₙ (⟨Ẽₘ bₙ Eₚ aₙ⟩₀ + ⟨Ẽₚ bₙ Eₘ aₙ⟩₀)
(Davenport's q-method; Horn's absolute orientation). With aₙ = eᵏ, bₙ = fₖ this is the
rotation nearest in Frobenius norm to the linear map eₖ ↦ fₖ, and K + 1 = C for exact
data, so both methods agree there. The eigenvector has a custom JVP (the top eigenvalue is
simple whenever the data determine the rotation), so gradients are finite even though the
other three eigenvalues are degenerate for exact data.

Sign: rotors are returned with ⟨R⟩₀ ≥ 0 (R and −R give the same rotation).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.groups.base import as_real

from .g3 import TABLES, Rotor, Vector

def reciprocal_frame(e):
    """Reciprocal frame of three vectors (rows of e, (..., 3, 3)): eᵏ·eⱼ = δᵏⱼ (eqs. 21–22).

    e¹ = (e₂∧e₃)E⁻¹, e² = (e₃∧e₁)E⁻¹, e³ = (e₁∧e₂)E⁻¹ with E = e₁∧e₂∧e₃, the frame's own
    pseudoscalar (the extracted notes read "I = e₃∧e₂∧e₁"; with that order the frame would
    come out negated).
    """
    e = as_real(e, (3, 3), "reciprocal_frame: e")
    v = [Vector(e[..., k, :]) for k in range(3)]
    det = ((v[0] ^ v[1]) ^ v[2]).coeffs[..., 7]  # E = det · I, so E⁻¹ = I⁻¹ / det
    out = []
    for i, j in ((1, 2), (2, 0), (0, 1)):
        dual = (v[i] ^ v[j]).dual().full().coeffs[..., 1:4]
        out.append(dual / det[..., None])
    return jnp.stack(out, axis=-2)


def _triple_product_table():
    """T[i, j, m, p] = ⟨Ẽₘ eᵢ Eₚ eⱼ⟩₀ from the G3 Cayley table (Eₘ: the even basis)."""
    gp = TABLES.gp
    even, vec = (0, 4, 5, 6), (1, 2, 3)
    left = np.einsum("ipk,kjl->ipjl", gp[np.ix_(vec, even)], gp[:, list(vec), :])  # eᵢEₚeⱼ
    rev = TABLES.reverse[list(even)]
    # ⟨Ẽₘ X⟩₀ = rev[m] · Σ_l gp[m, l, 0] X_l
    return np.einsum("m,ml,ipjl->ijmp", rev, gp[np.ix_(even, range(8), [0])][..., 0], left)


_TRIPLE = _triple_product_table()


def _candidate_matrix(a, b, w):
    """Cₘₚ = Σₙ wₙ ⟨Ẽₘ bₙ Eₚ aₙ⟩₀ (..., 4, 4): column p is the even part of Σₙ wₙ bₙ Eₚ aₙ.

    Linear in the correlation F = Σₙ wₙ bₙ aₙᵀ, so computed as F contracted with ``_TRIPLE``.
    """
    F = jnp.einsum("...n,...ni,...nj->...ij", w, b, a)
    return jnp.einsum("...ij,ijmp->...mp", F, jnp.asarray(_TRIPLE, F.dtype))


@jax.custom_jvp
def _top_eigenvector(S):
    return jnp.linalg.eigh(S)[1][..., :, -1]


@_top_eigenvector.defjvp
def _top_eigenvector_jvp(primals, tangents):
    (S,), (dS,) = primals, tangents
    lam, V = jnp.linalg.eigh(S)
    v, lam = V[..., :, -1], lam[..., -1]
    dS = 0.5 * (dS + jnp.swapaxes(dS, -1, -2))
    dSv = jnp.einsum("...ij,...j->...i", dS, v)
    rhs = dSv - jnp.sum(v * dSv, axis=-1, keepdims=True) * v
    A = lam[..., None, None] * jnp.eye(4, dtype=S.dtype) - S + v[..., :, None] * v[..., None, :]
    return v, jnp.linalg.solve(A, rhs[..., None])[..., 0]


def _positive_scalar(r):
    return r * jnp.where(r[..., :1] < 0, -1.0, 1.0).astype(r.dtype)


def _least_squares(C):
    K = 0.5 * (C + jnp.swapaxes(C, -1, -2))
    return Rotor(_positive_scalar(_top_eigenvector(K)))


def rotor_from_frames(e, f, method: str = "eq20") -> Rotor:
    """The rotor R with fₖ = R eₖ R̃ (eq. 20 with reciprocal frames; see the module notes).

    e, f: (..., 3, 3), row k is the vector eₖ (resp. fₖ); the eₖ need not be orthonormal.
    method: "eq20" (exact data: largest of the four candidate sums (★)) or
    "least_squares" (noisy / non-orthogonal data: nearest rotation of eₖ ↦ fₖ).
    """
    e = as_real(e, (3, 3), "rotor_from_frames: e")
    f = as_real(f, (3, 3), "rotor_from_frames: f")
    recip = reciprocal_frame(e)
    shape = jnp.broadcast_shapes(recip.shape[:-2], f.shape[:-2])
    C = _candidate_matrix(recip, f, jnp.ones(shape + (3,), jnp.result_type(e, f)))
    if method == "least_squares":
        return _least_squares(C)
    if method != "eq20":
        raise ValueError(f"rotor_from_frames: unknown method {method!r} (eq20, least_squares)")
    C = C + jnp.eye(4, dtype=C.dtype)
    best = jnp.argmax(jnp.abs(jnp.diagonal(C, axis1=-2, axis2=-1)), axis=-1)
    col = jnp.take_along_axis(C, best[..., None, None], axis=-1)[..., 0]
    return Rotor(_positive_scalar(col / jnp.linalg.norm(col, axis=-1, keepdims=True)))


def rotor_from_vectors(a, b, weights=None) -> Rotor:
    """Least-squares rotor with bₙ ≈ R aₙ R̃ for n = 1…N ≥ 2 pairs (Davenport / Horn).

    a, b: (..., N, 3); weights: (..., N) or None. Maximises Σ wₙ bₙ·(R aₙ R̃). Vectors are
    used as given (centre marker clouds first for absolute orientation).
    """
    if jnp.ndim(a) < 2:
        raise ValueError(f"rotor_from_vectors: a must be (..., N, 3), got shape {jnp.shape(a)}")
    a = as_real(a, (jnp.shape(a)[-2], 3), "rotor_from_vectors: a")
    b = as_real(b, a.shape[-2:], "rotor_from_vectors: b")
    if a.shape[-2] < 2:
        raise ValueError(f"rotor_from_vectors: need at least 2 vector pairs, got {a.shape[-2]}")
    shape = jnp.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    w = (jnp.ones(shape + a.shape[-2:-1], a.dtype) if weights is None
         else jnp.asarray(weights, a.dtype))
    return _least_squares(_candidate_matrix(a, b, w))
