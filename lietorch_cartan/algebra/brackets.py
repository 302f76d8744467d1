"""Lie brackets, structure constants and Killing forms of so(3), su(2), se(3), se(2).

Coordinates are those of the groups (se(3): (ω, v); se(2): (ω, vx, vy)); every bracket
satisfies ``bracket(x, y) == vee(hat(x) hat(y) − hat(y) hat(x)) == G.ad(x) @ y``.

``algebra`` arguments are a name ("so3", "su2", "se3", "se2") or a group class (``SO3``,
``SU2``, ``SE3``, ``SE2``, and ``DualQuaternion`` for se(3)), as the ``curves`` functions take.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np

from ..groups import SE2, SE3, SO3, SU2, DualQuaternion, LieGroup
from ..groups._quaternion import cross
from ..groups.base import as_real
from ..groups.su2 import pauli_basis

#: algebra name → the group whose tangent coordinates it uses
GROUPS = {"so3": SO3, "su2": SU2, "se3": SE3, "se2": SE2}
#: group class → algebra name (the double cover of SE(3) shares se(3))
NAMES = {**{G: name for name, G in GROUPS.items()}, DualQuaternion: "se3"}


def algebra_name(algebra) -> str:
    """The name of an algebra given by name or by group class (ValueError/TypeError if unknown)."""
    if isinstance(algebra, type) and issubclass(algebra, LieGroup):
        try:
            return NAMES[algebra]
        except KeyError:
            raise ValueError(f"no algebra registered for group {algebra.__name__}; use one of "
                             f"{[G.__name__ for G in NAMES]}") from None
    if not isinstance(algebra, str):
        raise TypeError(f"algebra must be a name {sorted(GROUPS)} or a group class, got "
                        f"{type(algebra).__name__}")
    if algebra not in GROUPS:
        raise ValueError(f"unknown algebra {algebra!r}; choose from {sorted(GROUPS)}")
    return algebra


def group_of(algebra):
    """The group class whose tangent coordinates the algebra uses (name or group class)."""
    return GROUPS[algebra_name(algebra)]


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


def bracket(x, y, algebra):
    """[x, y] in the algebra (name or group class)."""
    return _BRACKETS[algebra_name(algebra)](x, y)


def basis_matrices(algebra) -> np.ndarray:
    """The basis of the algebra as matrices (n, d, d): hat(e_i); su(2): σ̄₁, σ̄₂, σ̄₃."""
    algebra = algebra_name(algebra)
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


def structure_constants(algebra) -> np.ndarray:
    """C (n, n, n) with [E_i, E_j] = Σ_k C_ijk E_k, computed from the basis matrices' commutators."""
    return _structure_constants(algebra_name(algebra)).copy()


def killing_form(algebra) -> np.ndarray:
    """K_ij = tr(ad E_i ad E_j) = Σ_kl C_ilk C_jkl from the structure constants (n, n).

    so(3) and su(2) (normalised Pauli basis) give −2δ_ij; se(3) gives [[−4I, 0], [0, 0]]
    (degenerate: Selig's Q_∞ up to the factor 2).
    """
    C = structure_constants(algebra)
    return np.einsum("ilk,jkl->ij", C, C)
