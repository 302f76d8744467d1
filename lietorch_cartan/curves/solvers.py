"""Lie-group integrators that plug into diffrax (``diffrax.AbstractSolver`` subclasses).

The state ``y`` is any pytree whose leaves are group elements (``LieGroup`` instances: SO3,
SU2, SE3, SE2, …) or ordinary arrays. The vector field of a :class:`LieODETerm` returns a pytree
of the same outer structure where each *group* leaf is replaced by its right-trivialised
tangent ξ (shape (..., n)): the equation is

    ġ = ξ(t, y)^ g        (spatial velocity ξ = ġ g⁻¹, Selig's V; the group acts on the left)

and each array leaf by its ordinary time derivative (ℝⁿ acting on itself by translation). Group
leaves are only ever advanced by ``G.exp(θ) @ g``, so they stay on the group to rounding.

Solvers (all explicit, one step of size h from t₀):

- :class:`RKMK4` — Runge–Kutta–Munthe-Kaas with the classical RK4 tableau: the stages live in
  the algebra, g(t₀+τ) = exp(Θ(τ)) g₀ with Θ̇ = dexp_Θ⁻¹ ξ, dexp_Θ⁻¹ = Σ Bₖ/k! ad_Θᵏ
  (Bernoulli numbers, B₁ = −½; the right-trivialised form: Selig eq. 16 inverted). The series
  is truncated after ad_Θ^{p−1} for a method of order p (Munthe-Kaas 1999), which keeps the order.
- :class:`RKMK45` — the same with the Dormand–Prince 5(4) pair (diffrax's tableau); the local
  error is the difference of the two increments in the algebra, Θ − Θ̂ (see ``error``).
- :class:`CF4` — the commutator-free 4th-order method of Celledoni, Marthinsen & Owren (2003),
  two exponentials per step, no dexp⁻¹.
- :class:`CG3` — Crouch–Grossman, order 3 (Crouch & Grossman 1993; coefficients as in Owren &
  Marthinsen 1999): products of exponentials of frozen vector fields.

All solvers are FSAL in the sense that ξ(t₁, y₁), needed for dense output, is kept as the solver
state and re-used as the first stage of the next step. Dense output (``SaveAt(ts=…)``) is
:class:`LieHermiteInterpolation`: a cubic Hermite curve Θ(s) in the algebra, y(t₀ + s h) =
exp(Θ(s)) y₀, matching y, ẏ at both ends (local error O(h⁴)).

Restrictions: pass ``dt0`` to ``diffeqsolve`` (diffrax's automatic initial step adds a tangent to
the state, which is meaningless on a group); ``interpolation.evaluate(t0, t1)`` (increments) is
not defined for group states.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import ClassVar, NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
from jaxtyping import ArrayLike, PyTree

from lietorch_cartan.algebra import bracket as _algebra_bracket
from lietorch_cartan.algebra.brackets import GROUPS as _ALGEBRAS
from lietorch_cartan.groups import LieGroup
from lietorch_cartan._internal.series import bernoulli

RealScalarLike = float | ArrayLike

__all__ = [
    "CF4",
    "CG3",
    "LieHermiteInterpolation",
    "LieODETerm",
    "RKMK4",
    "RKMK45",
    "exp_act",
    "fixed_step_solve",
    "group_bracket",
    "is_group",
]

_ALGEBRA_OF = {cls: name for name, cls in _ALGEBRAS.items()}


def group_bracket(group: type[LieGroup], x, y):
    """[x, y] in the tangent coordinates of ``group`` (``lietorch_cartan.algebra.bracket`` for
    SO3/SU2/SE3/SE2, ``group.ad(x) @ y`` otherwise). se(3): Selig eqs. 4–8."""
    name = _ALGEBRA_OF.get(group)
    if name is not None:
        return _algebra_bracket(x, y, name)
    return jnp.einsum("...ij,...j->...i", group.ad(x), y)


def is_group(x) -> bool:
    """Whether ``x`` is a group leaf of a state pytree."""
    return isinstance(x, LieGroup)


def _map(fn, y, *rest):
    """tree_map over the leaves of ``y`` where group elements count as leaves."""
    return jtu.tree_map(fn, y, *rest, is_leaf=is_group)


def exp_act(theta, y):
    """y ↦ exp(θ)·y: ``G.exp(θ) @ g`` on group leaves, ``y + θ`` on array leaves."""
    return _map(lambda yi, ti: type(yi).exp(ti) @ yi if is_group(yi) else yi + ti, y, theta)


def _increment(y0, y1):
    """θ with exp(θ)·y0 = y1: log(g₁ g₀⁻¹) on group leaves, y1 − y0 on array leaves."""
    return _map(lambda a, b: (b @ a.inverse()).log() if is_group(a) else b - a, y0, y1)


def _dexpinv(y, theta, k, order: int):
    """dexp_θ⁻¹ k = Σ_{j ≤ order} Bⱼ/j! ad_θʲ k on group leaves (identity on array leaves)."""

    def leaf(yi, ti, ki):
        if not is_group(yi):
            return ki
        out, term = ki, ki
        for j in range(1, order + 1):
            term = group_bracket(type(yi), ti, term)
            c = float(bernoulli(j) / math.factorial(j))
            if c != 0.0:
                out = out + c * term
        return out

    return _map(leaf, y, theta, k)


def _lincomb(coeffs, ks):
    """Σ cⱼ kⱼ over tangent pytrees (zero coefficients skipped; Python-float weights)."""
    pairs = [(float(c), k) for c, k in zip(coeffs, ks) if c != 0]
    if not pairs:
        return jtu.tree_map(jnp.zeros_like, ks[0])
    cs = [c for c, _ in pairs]
    return jtu.tree_map(lambda *xs: sum(c * x for c, x in zip(cs, xs)), *[k for _, k in pairs])


def _scale(c, k):
    """c·k on every leaf, c cast to the leaf's dtype (float64 times never promote float32
    states)."""
    return jtu.tree_map(lambda x: jnp.asarray(c, x.dtype) * x, k)


def _error_in_state_coordinates(y1, err):
    """The algebra error δ as a state-shaped pytree: d/dε exp(εδ)·y1 at ε = 0.

    diffrax's step-size controllers compare the error leaf by leaf with the state, so the
    algebra error of a group leaf is handed over as its image in the leaf's coordinates.
    """

    def leaf(yi, ei):
        if not is_group(yi):
            return ei
        return jax.jvp(lambda e: type(yi).exp(e) @ yi, (jnp.zeros_like(ei),), (ei,))[1]

    return _map(leaf, y1, err)


class LieODETerm(diffrax.ODETerm):
    """An ODE term whose vector field returns right-trivialised tangents for group leaves.

    ``vector_field(t, y, args)`` returns a pytree shaped like ``y`` with each group leaf
    replaced by ξ (..., n) such that ġ = ξ^ g. (diffrax's ``ODETerm`` would broadcast the
    output to the state's leaves, which is wrong for group states.)
    """

    def vf(self, t, y, args):
        return self.vector_field(t, y, args)


class LieHermiteInterpolation(diffrax.AbstractLocalInterpolation):
    """Dense output on the group: y(t₀ + s h) = exp(Θ(s))·y₀, Θ the cubic Hermite curve with
    Θ(0) = 0, Θ'(0) = k0 = h ξ(y₀), Θ(1) = theta, Θ'(1) = k1 = h dexp_theta⁻¹ ξ(y₁)."""

    t0: RealScalarLike
    t1: RealScalarLike
    y0: PyTree
    theta: PyTree
    k0: PyTree
    k1: PyTree

    def evaluate(self, t0, t1=None, left=True):
        del left
        if t1 is not None:
            if any(is_group(x) for x in jtu.tree_leaves(self.y0, is_leaf=is_group)):
                raise NotImplementedError(
                    "LieHermiteInterpolation.evaluate(t0, t1): increments are not defined on "
                    "a group; evaluate the two points instead")
            a, b = self.evaluate(t0), self.evaluate(t1)
            return jtu.tree_map(lambda x, z: z - x, a, b)
        h = self.t1 - self.t0
        s = jnp.where(h == 0, 0.0, (t0 - self.t0) / jnp.where(h == 0, 1.0, h))
        s2, s3 = s * s, s * s * s
        h10, h01, h11 = s3 - 2 * s2 + s, 3 * s2 - 2 * s3, s3 - s2

        def leaf(k0, th, k1):
            dt = jnp.result_type(th)
            return (h10.astype(dt) * k0 + h01.astype(dt) * th + h11.astype(dt) * k1)

        theta_s = jtu.tree_map(leaf, self.k0, self.theta, self.k1)
        return exp_act(theta_s, self.y0)


class _Tableau(NamedTuple):
    """Explicit Butcher tableau: a (rows of the strict lower triangle), b, c, b − b̂ (or None)."""

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    b_error: tuple[float, ...] | None = None

    @classmethod
    def from_diffrax(cls, bt: diffrax.ButcherTableau) -> _Tableau:
        return cls(
            a=tuple(tuple(float(x) for x in row) for row in bt.a_lower),
            b=tuple(float(x) for x in bt.b_sol),
            c=(0.0,) + tuple(float(x) for x in bt.c),
            b_error=tuple(float(x) for x in bt.b_error),
        )

    @property
    def fsal(self) -> bool:
        """Last stage evaluated at y₁ (c = 1 and last row of a equal to b)."""
        last = self.a[-1] + (0.0,)
        return self.c[-1] == 1.0 and np.allclose(last, self.b) if self.a else False


_RK4 = _Tableau(
    a=((0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    b=(1 / 6, 1 / 3, 1 / 3, 1 / 6),
    c=(0.0, 0.5, 0.5, 1.0),
)


def _normalize(y):
    return _map(lambda yi: yi.normalize() if is_group(yi) else yi, y)


class _AbstractLieSolver(diffrax.AbstractSolver):
    """Shared FSAL bookkeeping and dense output. Subclasses implement ``_advance``.

    ``normalize`` (default True): re-normalise group leaves after every step
    (``LieGroup.normalize``, a rounding-level projection; without it the quaternion norm of an
    SE3 state drifts by ~3e-14 in 10⁴ steps, with it by ~1e-16)."""

    normalize: bool = eqx.field(default=True, static=True)
    term_structure: ClassVar = diffrax.AbstractTerm
    interpolation_cls: ClassVar[Callable[..., LieHermiteInterpolation]] = LieHermiteInterpolation
    #: truncation of dexp⁻¹ used for the Hermite end slope (terms up to ad⁴)
    _dense_dexpinv_order: ClassVar[int] = 4

    def init(self, terms, t0, t1, y0, args):
        return terms.vf(t0, y0, args)

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)

    def _advance(self, terms, t0, h, y0, f0, args):
        """One step: returns (y1, theta with exp(theta) y0 = y1, algebra error or None,
        raw ξ(t1, y1) if the method computed it, else None)."""
        raise NotImplementedError

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        if made_jump is False:
            f0 = solver_state
        else:
            f0 = jax.lax.cond(made_jump, lambda: terms.vf(t0, y0, args), lambda: solver_state)
        h = terms.contr(t0, t1)
        y1, theta, err, f1 = self._advance(terms, t0, h, y0, f0, args)
        if self.normalize:
            y1 = _normalize(y1)
        if f1 is None:
            f1 = terms.vf(t1, y1, args)
        k0 = _scale(h, f0)
        k1 = _scale(h, _dexpinv(y0, theta, f1, self._dense_dexpinv_order))
        dense_info = dict(y0=y0, theta=theta, k0=k0, k1=k1)
        y_error = None if err is None else _error_in_state_coordinates(y1, err)
        return y1, y_error, dense_info, f1, diffrax.RESULTS.successful


class _AbstractRKMK(_AbstractLieSolver):
    tableau: ClassVar[_Tableau]
    #: dexp⁻¹ series kept up to ad^{order−1}
    dexpinv_order: ClassVar[int]

    def _advance(self, terms, t0, h, y0, f0, args):
        tab = self.tableau
        ks = [_scale(h, f0)]
        raw = f0
        for i in range(1, len(tab.b)):
            theta_i = _lincomb(tab.a[i - 1], ks)
            raw = terms.vf(t0 + tab.c[i] * h, exp_act(theta_i, y0), args)
            ks.append(_scale(h, _dexpinv(y0, theta_i, raw, self.dexpinv_order)))
        theta = _lincomb(tab.b, ks)
        y1 = exp_act(theta, y0)
        err = None if tab.b_error is None else _lincomb(tab.b_error, ks)
        return y1, theta, err, (raw if tab.fsal else None)


class RKMK4(_AbstractRKMK):
    """Runge–Kutta–Munthe-Kaas, classical RK4 tableau, order 4, fixed step (4 ξ-evaluations
    and 4 exponentials per step). dexp⁻¹ truncated after ad² (B₃ = 0, so through ad³)."""

    tableau: ClassVar[_Tableau] = _RK4
    dexpinv_order: ClassVar[int] = 2

    def order(self, terms):
        return 4


class RKMK45(_AbstractRKMK, diffrax.AbstractAdaptiveSolver):
    """Adaptive RKMK with the Dormand–Prince 5(4) embedded pair (7 stages, FSAL), order 5.

    The local error is estimated in the algebra as Θ − Θ̂ (5th- minus 4th-order increment)
    and given to the step-size controller as its image at y₁ (d/dε exp(εδ) y₁), leaf by leaf.
    Use with ``diffrax.PIDController`` (and an explicit ``dt0``).
    """

    tableau: ClassVar[_Tableau] = _Tableau.from_diffrax(diffrax.Dopri5.tableau)
    dexpinv_order: ClassVar[int] = 4

    def order(self, terms):
        return 5


class CF4(_AbstractLieSolver):
    """Commutator-free Lie group method of order 4 (Celledoni, Marthinsen & Owren 2003):

        Y₂ = exp(h/2 F₁) y₀,  Y₃ = exp(h/2 F₂) y₀,  Y₄ = exp(h(F₃ − F₁/2)) Y₂,
        y₁ = exp(h/12 (−F₁ + 2F₂ + 2F₃ + 3F₄)) exp(h/12 (3F₁ + 2F₂ + 2F₃ − F₄)) y₀,

    Fᵢ = ξ(t₀ + cᵢh, Yᵢ), c = (0, ½, ½, 1). No dexp⁻¹, 5 exponentials per step.
    """

    def order(self, terms):
        return 4

    def _advance(self, terms, t0, h, y0, f0, args):
        f = lambda t, y: terms.vf(t, y, args)  # noqa: E731
        F1 = f0
        Y2 = exp_act(_scale(0.5 * h, F1), y0)
        F2 = f(t0 + 0.5 * h, Y2)
        Y3 = exp_act(_scale(0.5 * h, F2), y0)
        F3 = f(t0 + 0.5 * h, Y3)
        Y4 = exp_act(_scale(h, _lincomb((-0.5, 0.0, 1.0), (F1, F2, F3))), Y2)
        F4 = f(t0 + h, Y4)
        Fs = (F1, F2, F3, F4)
        first = _scale(h, _lincomb((3 / 12, 2 / 12, 2 / 12, -1 / 12), Fs))
        second = _scale(h, _lincomb((-1 / 12, 2 / 12, 2 / 12, 3 / 12), Fs))
        y1 = exp_act(second, exp_act(first, y0))
        return y1, _increment(y0, y1), None, None


#: Crouch–Grossman order-3 coefficients (Owren & Marthinsen 1999, Table 1).
_CG3 = _Tableau(
    a=((3 / 4,), (119 / 216, 17 / 108)),
    b=(13 / 51, -2 / 3, 24 / 17),
    c=(0.0, 3 / 4, 17 / 24),
)


class CG3(_AbstractLieSolver):
    """Crouch–Grossman method of order 3: Yᵢ = exp(h aᵢ,ᵢ₋₁ Fᵢ₋₁) ⋯ exp(h aᵢ₁ F₁) y₀,
    y₁ = exp(h b₃ F₃) exp(h b₂ F₂) exp(h b₁ F₁) y₀ (6 exponentials, 3 ξ-evaluations)."""

    def order(self, terms):
        return 3

    def _advance(self, terms, t0, h, y0, f0, args):
        tab = _CG3
        Fs = [f0]
        for i in range(1, len(tab.b)):
            Y = y0
            for aij, Fj in zip(tab.a[i - 1], Fs):
                Y = exp_act(_scale(aij * h, Fj), Y)
            Fs.append(terms.vf(t0 + tab.c[i] * h, Y, args))
        y1 = y0
        for bj, Fj in zip(tab.b, Fs):
            y1 = exp_act(_scale(bj * h, Fj), y1)
        return y1, _increment(y0, y1), None, None


def fixed_step_solve(solver: diffrax.AbstractSolver, term, y0, t0, t1, n_steps: int, args=None,
                     save_every_step: bool = False):
    """``n_steps`` equal steps of ``solver`` from t0 to t1 by ``lax.scan``.

    The same steps ``diffeqsolve`` with ``ConstantStepSize`` takes, but differentiable in both
    forward and reverse mode (diffrax's default adjoint is reverse-only), which the shooting
    method and the closed forms need; for the solvers of this module the dense-output and
    error-estimate work is skipped. Returns y(t1), or every yₖ (leading axis n_steps + 1) when
    ``save_every_step``. t1 < t0 and t1 == t0 are allowed.
    """
    if not isinstance(n_steps, int) or n_steps < 1:
        raise ValueError(f"fixed_step_solve: n_steps must be a positive int, got {n_steps!r}")
    t0 = jnp.asarray(t0)
    h = (jnp.asarray(t1) - t0) / n_steps
    lie = isinstance(solver, _AbstractLieSolver)
    state = solver.init(term, t0, t0 + h, y0, args)

    def body(carry, i):
        y, st = carry
        ta = t0 + i * h
        if lie:
            y1, _, _, f1 = solver._advance(term, ta, term.contr(ta, ta + h), y, st, args)
            y1 = _normalize(y1) if solver.normalize else y1
            st = term.vf(ta + h, y1, args) if f1 is None else f1
        else:
            y1, _, _, st, _ = solver.step(term, ta, ta + h, y, args, st, False)
        return (y1, st), (y1 if save_every_step else None)

    (y, _), ys = jax.lax.scan(body, (y0, state), jnp.arange(n_steps, dtype=h.dtype))
    if save_every_step:
        return jtu.tree_map(lambda a, b: jnp.concatenate([a[None], b]), y0, ys)
    return y
