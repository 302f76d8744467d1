"""Batched rigid-body dynamics: one model, many states, batch-minor.

The fast path of `lietorch_cartan.dynamics`: the same quantities as ``rnea``,
``mass_matrix`` and ``forward_dynamics`` for states stacked batch-minor (q: (n, *batch),
coordinate first, the layout of Pinocchio's ``rneaInParallel``), computed by recursions
unrolled over the model's static topology with its numbers folded in (`_fast`):
structure-of-arrays, scalar component formulas, revolute joints about z of a rotated
frame, no 3×3 products of general form, sin/cos by polynomials that vectorise.
``rollout`` runs `lietorch_cartan.dynamics.rollout`'s integrators (MuJoCo's Euler and
RK4) on these kernels.

Backends (``backend=``): ``"native"`` (CPU; generated C++ through XLA FFI, needs ``g++``),
``"xla"`` (jax.numpy, any device), ``"pallas"`` (one GPU kernel), ``"auto"`` (native on
CPU when a compiler is found, else xla). The kernels are specialised on the model's
numbers: the model must be concrete (differentiate w.r.t. inertial parameters with the
per-sample functions of `lietorch_cartan.dynamics`).

`rnea` and `forward_dynamics` are differentiable in (q, qd, qdd/τ), forward and reverse
mode, by the analytical derivative kernels of `derivatives` as custom JVP rules (first
order only on the native and pallas backends); all functions jit and vmap (a vmapped axis
joins the batch).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lietorch_cartan.dynamics import derivatives as _der
from lietorch_cartan.dynamics._fast import algorithms as _alg
from lietorch_cartan.dynamics._fast.engine import Engine, engine_for
from lietorch_cartan.dynamics._fast.programs import Program
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY
from lietorch_cartan.dynamics.rollout import INTEGRATORS, scan_steps


@functools.cache
def rnea_program(gravity: tuple[float, float, float]) -> Program:
    return Program(f"rnea_{_der._gname(gravity)}", (1, 1, 1), ((1,),),
                   lambda tree, q, qd, qdd: [_alg.rnea(tree, q, qd, qdd, gravity)])


@functools.cache
def forward_dynamics_program(gravity: tuple[float, float, float]) -> Program:
    return Program(f"aba_{_der._gname(gravity)}", (1, 1, 1), ((1,),),
                   lambda tree, q, qd, tau: [_alg.aba(tree, q, qd, tau, gravity)])


MASS_MATRIX = Program("crba", (1,), ((1, 1),), lambda tree, q: [
    [x for r in _alg.full_symmetric(tree, _alg.crba(tree, q)) for x in r]])


def _contract(J, x):
    """J (n, n, *batch) applied to x (n, *batch)."""
    return jnp.einsum("ij...,j...->i...", J, x)


def _functions(eng: Engine):
    """The differentiable batched functions of one engine (built once)."""
    if eng.functions is not None:
        return eng.functions
    g = eng.gravity
    rnea_p, aba_p = rnea_program(g), forward_dynamics_program(g)
    rnea_jac, aba_jac = _der.rnea_jacobian_program(g), _der.forward_dynamics_jacobian_program(g)

    def with_jacobians(program, jacobians):
        """f(q, qd, x) = program's output, differentiated by the ``jacobians`` kernel
        (value, ∂/∂q, ∂/∂qd, ∂/∂x): rnea's ∂/∂qdd is M, forward dynamics' ∂/∂τ is M⁻¹."""
        @jax.custom_jvp
        def f(q, qd, x):
            return eng.run(program, q, qd, x)[0]

        @f.defjvp
        def _jvp(primals, tangents):
            y, *J = eng.run(jacobians, *primals)
            return y, sum(_contract(Ji, ti) for Ji, ti in zip(J, tangents))

        return f

    rnea = with_jacobians(rnea_p, rnea_jac)
    forward_dynamics = with_jacobians(aba_p, aba_jac)

    def mass_matrix(q):
        return eng.run(MASS_MATRIX, q)[0]

    if eng.backend != "xla":  # the kernel has no derivative: say so instead of failing deep in JAX
        mass_matrix = jax.custom_jvp(mass_matrix)

        @mass_matrix.defjvp
        def _mm_jvp(primals, tangents):
            raise TypeError(f"batched.mass_matrix is not differentiable on the {eng.backend!r} "
                            "backend; use backend='xla' or lietorch_cartan.dynamics.mass_matrix")

    eng.functions = {"rnea": rnea, "forward_dynamics": forward_dynamics, "mass_matrix": mass_matrix}
    return eng.functions


def rnea(model, q, qd, qdd, gravity=DEFAULT_GRAVITY, *, backend: str = "auto"):
    """Joint forces τ (n, *batch) at the states (q, qd, qdd), each (n, *batch)
    (Featherstone's RNEA, Table 5.1; equals `lietorch_cartan.dynamics.rnea` per sample)."""
    eng = engine_for(model, gravity, backend)
    return _functions(eng)["rnea"](*eng.check(q=q, qd=qd, qdd=qdd))


def mass_matrix(model, q, *, backend: str = "auto"):
    """M(q) (n, n, *batch) for q (n, *batch) (composite rigid bodies, Table 6.2)."""
    eng = engine_for(model, DEFAULT_GRAVITY, backend)
    return _functions(eng)["mass_matrix"](*eng.check(q=q))


def forward_dynamics(model, q, qd, tau, gravity=DEFAULT_GRAVITY, *, backend: str = "auto"):
    """Accelerations q̈ (n, *batch) under joint forces τ (articulated bodies, Table 7.1)."""
    eng = engine_for(model, gravity, backend)
    return _functions(eng)["forward_dynamics"](*eng.check(q=q, qd=qd, tau=tau))


def rollout(model, q0, qd0, tau, dt, integrator: str = "semi_implicit_euler",
            gravity=DEFAULT_GRAVITY, *, backend: str = "auto"):
    """Fixed-step rollouts of a batch, batch-minor: q0, qd0 (n, *batch), ``tau``
    (T, n, *batch) held over each step; returns (q, qd), each (T+1, n, *batch).

    The integrators of `lietorch_cartan.dynamics.rollout.rollout` (MuJoCo's Euler and RK4,
    operation for operation) on this module's ``forward_dynamics`` kernels: the same
    trajectories to rounding, at the fast path's speed. Differentiable in (q0, qd0, tau)
    like ``forward_dynamics``; jit it with the model closed over.
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    eng = engine_for(model, gravity, backend)
    q0, qd0 = eng.check(q0=q0, qd0=qd0)
    tau = jnp.asarray(tau)
    if tau.ndim != q0.ndim + 1 or tau.shape[1:] != q0.shape:
        raise ValueError(f"tau must have shape (T, {eng.n}, *batch) = (T, *{q0.shape}) "
                         f"(one torque per step, batch-minor), got {tau.shape}")
    fd = _functions(eng)["forward_dynamics"]
    return scan_steps(integrator, fd, q0, qd0, tau.astype(q0.dtype), jnp.asarray(dt, q0.dtype))
