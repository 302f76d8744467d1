"""Component-wise unit-quaternion kernels shared by SO3, SU2, SE3 and DualQuaternion (private).

Quaternions are (w, x, y, z), Hamilton product (ij = k). All functions broadcast over leading
axes and compute on unpacked components (see ``base.unpack``): no 4×4 matrices, no last-axis
reductions, so XLA fuses each into one vectorised loop.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from lietorch_cartan._internal.series import _TAN8, atan_over, cos_sinc_half
from .base import pack, unpack


def cross_c(a, b):
    """a × b on component tuples."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def cross(a, b):
    """a × b for (..., 3) arrays."""
    return pack(*cross_c(unpack(a), unpack(b)))


def qmul_c(a, b):
    """Hamilton product on component tuples."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def qmul(a, b):
    """Hamilton product a ⊗ b of (..., 4) arrays."""
    return pack(*qmul_c(unpack(a), unpack(b)))


def qconj(q):
    return q * jnp.asarray([1.0, -1.0, -1.0, -1.0], dtype=q.dtype)


def qrotate_c(q, p):
    """R(q) p = p + 2w (u × p) + 2 u × (u × p) on component tuples, u = (x, y, z)."""
    w, u = q[0], q[1:]
    c = cross_c(u, p)
    cc = cross_c(u, c)
    return tuple(pi + 2.0 * (w * ci + cci) for pi, ci, cci in zip(p, c, cc))


def qrotate(q, p):
    """R(q) p for (..., 4) unit quaternions and (..., 3) points."""
    return pack(*qrotate_c(unpack(q), unpack(p)))


def qexp(omega):
    """Unit quaternion (cos(θ/2), sin(θ/2) ω/θ) of the rotation vector ω (θ = |ω|)."""
    o0, o1, o2 = unpack(omega)
    w, k = cos_sinc_half(o0 * o0 + o1 * o1 + o2 * o2)
    return pack(w, k * o0, k * o1, k * o2)


def qlog_c(q, fold: bool):
    """Rotation vector of q and the pieces SE3.log reuses, on component tuples.

    Returns (omega, scale, w, n2) with omega = scale · v, scale = θ/|v|, θ = 2 atan2(|v|, w),
    after folding q to w ≥ 0 if ``fold`` (then θ ∈ [0, π]); without folding θ ∈ [0, 2π] and at
    q = −1 exactly (θ = 2π, axis undefined) the axis e_x is returned. Invariant to |q|.

    atan2 is evaluated as a series (XLA's CPU atan2 is a scalar library call, ~60 ns) after
    the reduction z = |v|/|w| ∈ [0, tan π/8] | (tan π/8, tan 3π/8] | beyond, mapped to
    atan z = z P(z²) | π/4 + atan((z−1)/(z+1)) | π/2 − atan(1/z). On the first branch (w > 0)
    θ/|v| = 2 P(z²)/w needs neither √ nor a division by |v|: exact and smooth down to v = 0.
    """
    w, x, y, z = q
    if fold:
        sign = jnp.where(w < 0, -1.0, 1.0).astype(w.dtype)
        w, x, y, z = w * sign, x * sign, y * sign, z * sign
    n2 = x * x + y * y + z * z
    aw = jnp.abs(w)
    w2 = w * w
    t8 = _TAN8 * _TAN8
    b0 = n2 <= t8 * w2  # z ≤ tan(π/8)
    b2 = n2 * t8 > w2  # z > tan(3π/8)
    direct = b0 & (w > 0)  # θ/|v| = 2P(z²)/w
    zero = n2 == 0
    n = jnp.sqrt(jnp.where(direct | zero, 1.0, n2))
    # one division for the reduced argument: z² = n²/w² | u = (n − |w|)/(n + |w|) | u = |w|/n
    num = jnp.where(b0, n2, jnp.where(b2, aw, n - aw))
    den = jnp.where(b0, w2, jnp.where(b2, n, n + aw))
    u = num / den
    z2 = jnp.where(b0, u, u * u)
    P = atan_over(z2)
    half = jnp.where(b2, 0.5 * math.pi - u * P, 0.25 * math.pi + u * P)
    if fold:
        top, bottom = jnp.where(direct, P, half), jnp.where(direct, aw, n)
    else:
        half = jnp.where(b0, n * P / jnp.where(b0, aw, 1.0), half)  # n = 1 if direct
        half = jnp.where(w < 0, math.pi - half, half)
        top, bottom = jnp.where(direct, P, half), jnp.where(direct, aw, n)
    scale = 2.0 * top / bottom
    omega = (scale * x, scale * y, scale * z)
    if not fold:
        minus_one = zero & (w < 0)
        omega = (jnp.where(minus_one, 2.0 * math.pi, omega[0]),) + omega[1:]
    return omega, scale, w, n2


def qlog(q, fold: bool):
    """Rotation vector (..., 3) of (..., 4) quaternions (see ``qlog_c``)."""
    return pack(*qlog_c(unpack(q), fold)[0])


def quat_to_matrix(q):
    """3×3 rotation matrix of a unit quaternion."""
    w, x, y, z = unpack(q)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    rows = [
        [1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
        [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
        [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)],
    ]
    return jnp.stack([pack(*r) for r in rows], axis=-2)


def matrix_to_quat(R):
    """Unit quaternion (w ≥ 0 where the trace branch is taken) of a rotation matrix.

    Shepperd's method: the largest of 1+tr, 1+2R₀₀−tr, … selects the branch (always ≥ 1),
    the other branches are evaluated at a safe argument (double-where).
    """
    r00, r11, r22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = r00 + r11 + r22
    cands = [1 + tr, 1 + 2 * r00 - tr, 1 + 2 * r11 - tr, 1 + 2 * r22 - tr]
    best = jnp.argmax(jnp.stack(cands, axis=-1), axis=-1)
    r01, r02, r10 = R[..., 0, 1], R[..., 0, 2], R[..., 1, 0]
    r12, r20, r21 = R[..., 1, 2], R[..., 2, 0], R[..., 2, 1]
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s21, s02, s10 = r21 + r12, r02 + r20, r10 + r01
    branches = [
        lambda a: (a, d21, d02, d10),
        lambda a: (d21, a, s10, s02),
        lambda a: (d02, s10, a, s21),
        lambda a: (d10, s02, s21, a),
    ]
    out = (jnp.zeros_like(tr),) * 4
    for i, make in enumerate(branches):
        sel = best == i
        a = jnp.where(sel, cands[i], 1.0)
        scale = 0.5 / jnp.sqrt(a)
        out = tuple(jnp.where(sel, c * scale, o) for c, o in zip(make(a), out))
    return pack(*out)
