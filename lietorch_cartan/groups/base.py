"""The protocol every group follows, and input validation shared by all groups.

A group element is an ``equinox.Module`` pytree whose array leaves carry leading batch axes;
all operations broadcast over them. ``a @ b`` composes two elements of the same group,
``g @ points`` acts on (..., d) points. Tangent vectors live in ℝⁿ with the basis documented
on each group (se(3): (ω, v), angular first).

Jacobians are named by side (Barfoot/Solà convention):
``exp(ξ + δ) ≈ exp(J_l(ξ) δ) exp(ξ) ≈ exp(ξ) exp(J_r(ξ) δ)``, so
``J_l(ξ) = Σ ad(ξ)ᵏ/(k+1)!`` is Selig's dexp (eq. 16: the spatial velocity Ġ G⁻¹ of
G = exp(ξ(t)) is J_l(ξ) ξ̇) and ``J_r(ξ) = J_l(−ξ)`` gives the body velocity G⁻¹ Ġ.
"""

from __future__ import annotations

import abc
import functools
from typing import ClassVar, Self

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from . import checks


def _jit_keyed_on_debug(fn, static_argnums=()):
    """``jax.jit(fn)`` whose compilation cache is also keyed on the debug flag
    (``checks.debug``): turning it on re-traces with the checks, off costs nothing."""
    jitted = jax.jit(lambda flag, *a, **k: fn(*a, **k),
                     static_argnums=(0,) + tuple(i + 1 for i in static_argnums))

    @functools.wraps(fn)
    def call(*args, **kwargs):
        return jitted(checks.debug_enabled(), *args, **kwargs)

    return call


def jit_classmethod(fn):
    """A jitted classmethod (the class is a static argument). Group operations are jitted
    so that eager calls run one compiled kernel instead of dozens of op-by-op dispatches;
    under an outer jit/vmap/grad they inline."""
    return classmethod(_jit_keyed_on_debug(fn, (0,)))


def jit_staticmethod(fn):
    """A jitted staticmethod."""
    return staticmethod(_jit_keyed_on_debug(fn))


def jit_method(fn):
    """A jitted method (``self`` is a pytree argument)."""
    return _jit_keyed_on_debug(fn)


def default_dtype(dtype=None):
    """The canonical floating dtype (float64 → float32 when x64 is off, silently)."""
    return jax.dtypes.canonicalize_dtype(jnp.float64 if dtype is None else dtype)


def _check_trailing(x, trailing: tuple[int, ...], name: str):
    """``x`` if its last ``len(trailing)`` axes are ``trailing``, else ValueError naming it."""
    n = len(trailing)
    if x.ndim < n or tuple(x.shape[x.ndim - n:]) != tuple(trailing):
        raise ValueError(
            f"{name}: expected trailing shape {tuple(trailing)}, got array of shape {x.shape}"
        )
    return x


def _refuse_half(x, name: str):
    if jnp.issubdtype(x.dtype, jnp.floating) and jnp.finfo(x.dtype).bits < 32:
        raise TypeError(f"{name}: {x.dtype} is not supported (use float32 or float64)")


def as_real(x, trailing: tuple[int, ...], name: str):
    """``x`` as a real floating array with the given trailing shape, else a clear error.

    Raises TypeError for complex or float16/bfloat16 input, ValueError for a wrong trailing
    shape. Integer and boolean input is promoted to the default float dtype. Runs at trace
    time; in debug mode (``checks.debug``) also checks that the values are finite.
    """
    x = jnp.asarray(x)
    if jnp.issubdtype(x.dtype, jnp.complexfloating):
        raise TypeError(f"{name}: expected a real array, got dtype {x.dtype}")
    _refuse_half(x, name)
    if not jnp.issubdtype(x.dtype, jnp.floating):
        x = x.astype(default_dtype())
    return checks.debug_finite(_check_trailing(x, trailing, name), name)


def complex_dtype(real_dtype):
    """complex128 for float64, complex64 otherwise."""
    return jnp.complex128 if jnp.dtype(real_dtype) == jnp.float64 else jnp.complex64


def as_complex(x, trailing: tuple[int, ...], name: str):
    """``x`` as a complex array with the given trailing shape (real input is promoted)."""
    x = jnp.asarray(x)
    _refuse_half(x, name)
    if not jnp.issubdtype(x.dtype, jnp.complexfloating):
        if not jnp.issubdtype(x.dtype, jnp.floating):
            x = x.astype(default_dtype())
        x = x.astype(complex_dtype(x.dtype))
    return checks.debug_finite(_check_trailing(x, trailing, name), name)


def unpack(x):
    """The components of (..., k) as k arrays (...). Kernels compute on components and
    ``pack`` the result: XLA CPU then runs contiguous vectorised loops (a (..., 3/4) layout
    with last-axis slicing, reductions or stacking fused in is several times slower)."""
    return tuple(jnp.moveaxis(x, -1, 0))


def pack(*components):
    """Inverse of ``unpack``: k arrays (...) → (..., k)."""
    return jnp.moveaxis(jnp.stack(jnp.broadcast_arrays(*components), 0), 0, -1)


def hat3(w):
    """(..., 3) → (..., 3, 3) skew matrix [w]× with [w]× p = w × p."""
    z = jnp.zeros_like(w[..., 0])
    w0, w1, w2 = w[..., 0], w[..., 1], w[..., 2]
    return jnp.stack(
        [jnp.stack([z, -w2, w1], -1), jnp.stack([w2, z, -w0], -1), jnp.stack([-w1, w0, z], -1)],
        axis=-2,
    )


def vee3(W):
    """(..., 3, 3) skew → (..., 3), antisymmetrised: ((W₂₁−W₁₂)/2, …)."""
    return 0.5 * jnp.stack(
        [W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]],
        axis=-1,
    )


def _axes_indexed(i) -> int:
    """How many array axes one entry of an index consumes."""
    if i is None or i is Ellipsis:
        return 0
    if isinstance(i, (slice, int, np.integer)):
        return 1
    dtype = getattr(i, "dtype", None) or np.asarray(i).dtype
    return np.ndim(i) if dtype == np.bool_ else 1


class LieGroup(eqx.Module):
    """Shared protocol. Subclasses implement the abstract methods; the rest is derived."""

    tangent_dim: ClassVar[int]
    #: trailing shape of the points the group acts on
    point_shape: ClassVar[tuple[int, ...]]

    # ---- construction -------------------------------------------------------------------
    @classmethod
    @abc.abstractmethod
    def identity(cls, batch_shape=(), dtype=jnp.float64) -> Self: ...

    @classmethod
    @abc.abstractmethod
    def exp(cls, xi) -> Self: ...

    @classmethod
    @abc.abstractmethod
    def from_matrix(cls, matrix) -> Self: ...

    @classmethod
    @abc.abstractmethod
    def sample_uniform(cls, key, batch_shape=(), dtype=jnp.float64) -> Self: ...

    # ---- element operations -------------------------------------------------------------
    @abc.abstractmethod
    def log(self): ...

    @abc.abstractmethod
    def as_matrix(self): ...

    @abc.abstractmethod
    def inverse(self) -> Self: ...

    @abc.abstractmethod
    def adjoint(self): ...

    @abc.abstractmethod
    def normalize(self) -> Self: ...

    @abc.abstractmethod
    def _compose(self, other: Self) -> Self: ...

    @abc.abstractmethod
    def _act(self, points): ...

    # ---- algebra (static) -----------------------------------------------------------------
    @staticmethod
    @abc.abstractmethod
    def hat(xi): ...

    @staticmethod
    @abc.abstractmethod
    def vee(X): ...

    @staticmethod
    @abc.abstractmethod
    def ad(xi): ...

    @classmethod
    @abc.abstractmethod
    def jacobian_left(cls, xi): ...

    @classmethod
    @abc.abstractmethod
    def jacobian_left_inverse(cls, xi): ...

    @jit_classmethod
    def jacobian_right(cls, xi):
        """J_r(ξ) = J_l(−ξ): exp(ξ + δ) ≈ exp(ξ) exp(J_r(ξ) δ)."""
        return cls.jacobian_left(-cls._tangent(xi, "jacobian_right"))

    @jit_classmethod
    def jacobian_right_inverse(cls, xi):
        """J_r(ξ)⁻¹ = J_l(−ξ)⁻¹."""
        return cls.jacobian_left_inverse(-cls._tangent(xi, "jacobian_right_inverse"))

    # ---- derived ----------------------------------------------------------------------------
    def __matmul__(self, other):
        """``a @ b``: composition (same group); ``g @ p``: action on (..., d) points."""
        if isinstance(other, LieGroup):
            if type(other) is not type(self):
                raise TypeError(
                    f"cannot compose {type(self).__name__} with {type(other).__name__}"
                )
            return self._compose(other)
        return self._act(as_real(other, self.point_shape, f"{type(self).__name__} @ points"))

    @jit_method
    def interpolate(self, other: Self, t) -> Self:
        """Geodesic self·exp(t·log(self⁻¹·other)); t broadcasts over the batch (0 → self)."""
        t = jnp.asarray(t, dtype=self.dtype)
        delta = (self.inverse() @ other).log()
        return self @ type(self).exp(t[..., None] * delta)

    @classmethod
    def _tangent(cls, xi, what: str):
        return as_real(xi, (cls.tangent_dim,), f"{cls.__name__}.{what}: xi")

    @property
    def batch_shape(self) -> tuple[int, ...]:
        leaves = jax.tree_util.tree_leaves(self)
        return tuple(np.broadcast_shapes(*(leaf.shape[:-1] for leaf in leaves)))

    @property
    def dtype(self):
        return jax.tree_util.tree_leaves(self)[0].dtype

    def __getitem__(self, index) -> Self:
        """Index the batch axes as numpy indexes an array of shape ``batch_shape``: the leaves
        are first broadcast to it (as the operations broadcast them), the trailing parameter
        axes are never indexed. Ellipsis, None, slices, integer and boolean arrays work."""
        index = index if isinstance(index, tuple) else (index,)
        batch = self.batch_shape
        ellipses = [k for k, i in enumerate(index) if i is Ellipsis]
        if len(ellipses) > 1:
            raise IndexError(f"{type(self).__name__}[...]: an index can only have one ellipsis")
        used = sum(_axes_indexed(i) for i in index)
        if used > len(batch):
            raise IndexError(f"{type(self).__name__}[...]: {used} indices for batch shape {batch} "
                             f"(the parameter axes cannot be indexed)")
        if ellipses:
            k = ellipses[0]
            full = index[:k] + (Ellipsis,) + index[k + 1:] + (slice(None),)
        else:
            full = index + (Ellipsis, slice(None))
        return jax.tree_util.tree_map(
            lambda x: jnp.broadcast_to(x, batch + x.shape[-1:])[full], self)

    # ---- retractions (jaxlie's rplus / rminus) ----------------------------------------------
    @jit_method
    def retract(self, xi) -> Self:
        """g ⊕ ξ = g · exp(ξ) (jaxlie's ``rplus``): a right (body-frame) perturbation, ξ (..., n)."""
        return self @ type(self).exp(xi)

    @jit_method
    def local(self, other: Self):
        """other ⊖ g = log(g⁻¹ · other) (jaxlie's ``rminus(g, other)``) (..., n): the ξ with
        ``g.retract(ξ) == other`` (for the double covers SU2/DualQuaternion, up to sign)."""
        if type(other) is not type(self):
            raise TypeError(f"{type(self).__name__}.local: other must be a {type(self).__name__}, "
                            f"got {type(other).__name__}")
        return (self.inverse() @ other).log()

    @jit_method
    def adjoint_action(self, xi):
        """Ad(g) ξ (..., n), the tangent of g exp(ξ) g⁻¹ = exp(Ad(g) ξ)."""
        xi = self._tangent(xi, "adjoint_action")
        return jnp.einsum("...ij,...j->...i", self.adjoint(), xi)
