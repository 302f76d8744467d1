"""Lie brackets, structure constants and Killing forms of so(3), su(2), se(3), se(2).

Coordinates are those of the groups (se(3): (ω, v); se(2): (ω, vx, vy)); every bracket
satisfies ``bracket(x, y) == vee(hat(x) hat(y) − hat(y) hat(x)) == G.ad(x) @ y``.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np

from ..groups import SE2, SE3, SO3, SU2
from ..groups._quaternion import cross
from ..groups.base import as_real
from ..groups.su2 import pauli_basis

#: algebra name → the group whose tangent coordinates it uses
GROUPS = {"so3": SO3, "su2": SU2, "se3": SE3, "se2": SE2}


def group_of(algebra: str):
    """The group class of an algebra name ("so3", "su2", "se3", "se2")."""
    try:
        return GROUPS[algebra]
    except KeyError:
        raise ValueError(f"unknown algebra {algebra!r}; choose from {sorted(GROUPS)}") from None


def bracket_so3(x, y):
    """[x, y] = x × y (..., 3)."""
    return cross(as_real(x, (3,), "bracket_so3: x"), as_real(y, (3,), "bracket_so3: y"))


def bracket_su2(x, y):
    """[x·σ̄, y·σ̄] = (x × y)·σ̄ in the normalised Pauli basis (..., 3)."""
    return cross(as_real(x, (3,), "bracket_su2: x"), as_real(y, (3,), "bracket_su2: y"))


def bracket_se3(x, y):
    """[(ω₁, v₁), (ω₂, v₂)] = (ω₁ × ω₂, ω₁ × v₂ − ω₂ × v₁) (..., 6)."""
    x = as_real(x, (6,), "bracket_se3: x")
    y = as_real(y, (6,), "bracket_se3: y")
    w1, v1, w2, v2 = x[..., :3], x[..., 3:], y[..., :3], y[..., 3:]
    return jnp.concatenate([cross(w1, w2), cross(w1, v2) - cross(w2, v1)], axis=-1)


def bracket_se2(x, y):
    """[(ω₁, v₁), (ω₂, v₂)] = (0, ω₁ J v₂ − ω₂ J v₁), J the 90° rotation (..., 3)."""
    x = as_real(x, (3,), "bracket_se2: x")
    y = as_real(y, (3,), "bracket_se2: y")
    w1, w2 = x[..., 0], y[..., 0]
    a = w1 * y[..., 1] - w2 * x[..., 1]
    b = w1 * y[..., 2] - w2 * x[..., 2]
    return jnp.stack([jnp.zeros_like(a), -b, a], axis=-1)


_BRACKETS = {"so3": bracket_so3, "su2": bracket_su2, "se3": bracket_se3, "se2": bracket_se2}


def bracket(x, y, algebra: str):
    """[x, y] in the named algebra."""
    group_of(algebra)
    return _BRACKETS[algebra](x, y)


def basis_matrices(algebra: str) -> np.ndarray:
    """The basis of the algebra as matrices (n, d, d): hat(e_i); su(2): σ̄₁, σ̄₂, σ̄₃."""
    G = group_of(algebra)
    if algebra == "su2":
        return np.asarray(pauli_basis())
    return np.asarray(G.hat(np.eye(G.tangent_dim)))


@functools.cache
def _structure_constants(algebra: str) -> np.ndarray:
    E = basis_matrices(algebra)
    n = E.shape[0]
    flat = E.reshape(n, -1).T
    flat = np.concatenate([flat.real, flat.imag])  # real coordinates of complex matrices
    comm = np.einsum("iab,jbc->ijac", E, E) - np.einsum("jab,ibc->ijac", E, E)
    comm = comm.reshape(n * n, -1).T
    comm = np.concatenate([comm.real, comm.imag])
    coords, *_ = np.linalg.lstsq(flat, comm, rcond=None)
    return coords.T.reshape(n, n, n)


def structure_constants(algebra: str) -> np.ndarray:
    """C (n, n, n) with [E_i, E_j] = Σ_k C_ijk E_k, computed from the basis matrices' commutators."""
    group_of(algebra)
    return _structure_constants(algebra).copy()


def killing_form(algebra: str) -> np.ndarray:
    """K_ij = tr(ad E_i ad E_j) = Σ_kl C_ilk C_jkl from the structure constants (n, n).

    so(3) and su(2) (normalised Pauli basis) give −2δ_ij; se(3) gives [[−4I, 0], [0, 0]]
    (degenerate: Selig's Q_∞ up to the factor 2).
    """
    C = structure_constants(algebra)
    return np.einsum("ilk,jkl->ij", C, C)
