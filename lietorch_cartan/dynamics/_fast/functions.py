"""The differentiable kernel functions of one engine, on batch-major arrays (N, n).

``rnea`` and ``forward_dynamics`` are differentiable in (q, qd, qdd/τ), forward and reverse
mode, by the analytical derivative kernels as custom JVP rules (the tangent maps are
einsums, so reverse mode transposes them); on the native and pallas backends first order
only, with an error naming the implementations that go further.

Derivatives (Carpentier & Mansard, RSS 2018). RNEA: the unrolled recursion is differentiated
at trace time in sparse forward mode (`dual`): the direction q_j reaches only body j's
subtree on the way out and its support on the way in; the kernel computes ∂τ/∂q, ∂τ/∂qd
and M = ∂τ/∂qdd (composite inertias) in one pass. Forward dynamics (their §IV): q̈ =
ABA(q, qd, τ), then with τ = RNEA(q, qd, q̈)

    ∂q̈/∂q = −M⁻¹ ∂τ/∂q,   ∂q̈/∂qd = −M⁻¹ ∂τ/∂qd,   ∂q̈/∂τ = M⁻¹,

M⁻¹ applied through the tree-sparse factorisation M = Lᵀ D L (Featherstone Table 6.3).
A Jacobian J (N, n, n) has J[s, i, j] = ∂out_i/∂in_j of sample s (Pinocchio's ``dtau_dq``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero

from lietorch_cartan.dynamics._fast import algorithms as alg
from lietorch_cartan.dynamics._fast.dual import primal, seed, tangent
from lietorch_cartan.dynamics._fast.engine import Engine
from lietorch_cartan.dynamics._fast.programs import Program


def _gname(gravity) -> str:
    return "ginput" if gravity is None else "g" + "_".join(repr(float(g)) for g in gravity)


def _gravity(gravity, rows):
    """The build's gravity: the folded constants, or the last input's 3 rows."""
    return tuple(gravity) if gravity is not None else tuple(rows[-1][k] for k in range(3))


def _program(name: str, gravity, outputs, build) -> Program:
    """A program of inputs (q, qd, x) (and gravity when ``gravity`` is None)."""
    return Program(f"{name}_{_gname(gravity)}", (1, 1, 1), outputs,
                   lambda tree, *rows: build(tree, *rows[:3], _gravity(gravity, rows)),
                   gravity_input=gravity is None)


@functools.cache
def rnea_program(gravity) -> Program:
    return _program("rnea", gravity, ((1,),),
                    lambda tree, q, qd, qdd, g: [alg.rnea(tree, q, qd, qdd, g)])


@functools.cache
def forward_dynamics_program(gravity) -> Program:
    return _program("aba", gravity, ((1,),),
                    lambda tree, q, qd, tau, g: [alg.aba(tree, q, qd, tau, g)])


MASS_MATRIX = Program("crba", (1,), ((1, 1),), lambda tree, q: [
    [x for r in alg.full_symmetric(tree, alg.crba(tree, q)) for x in r]])


def _jacobians(tree, outs, inputs=("q", "v")):
    return [[[tangent(outs[i], (key, j)) for j in range(tree.n)] for i in range(tree.n)]
            for key in inputs]


def _flat(matrix) -> list:
    return [x for row in matrix for x in row]


@functools.cache
def rnea_jacobian_program(gravity) -> Program:
    """(q, qd, qdd) -> (τ, ∂τ/∂q, ∂τ/∂qd, M)."""

    def build(tree, q, qd, qdd, g):
        tau = alg.rnea(tree, seed(q, "q"), seed(qd, "v"), qdd, g)
        dq, dv = _jacobians(tree, tau)
        M = alg.full_symmetric(tree, alg.crba(tree, q))
        return [[primal(t) for t in tau], _flat(dq), _flat(dv), _flat(M)]

    return _program("rnea_jac", gravity, ((1,), (1, 1), (1, 1), (1, 1)), build)


@functools.cache
def forward_dynamics_jacobian_program(gravity) -> Program:
    """(q, qd, τ) -> (q̈, ∂q̈/∂q, ∂q̈/∂qd, M⁻¹)."""

    def build(tree, q, qd, tau, g):
        n = tree.n
        joints = alg.joint_states(tree, q)
        qdd = alg.aba(tree, q, qd, tau, g, joints=joints)
        dtau = alg.rnea(tree, seed(q, "q"), seed(qd, "v"), qdd, g)
        dq, dv = _jacobians(tree, dtau)
        L, Dinv = alg.ltdl(tree, alg.crba(tree, q, joints=joints))

        def solve_columns(cols):  # M⁻¹ [c_0 … c_{n−1}] as a row-major n×n list
            sol = [alg.ltdl_solve(tree, L, Dinv, c) for c in cols]
            return [[sol[j][i] for j in range(n)] for i in range(n)]

        ddq = solve_columns([[-x for x in col] for col in zip(*dq)])
        ddv = solve_columns([[-x for x in col] for col in zip(*dv)])
        Minv = solve_columns([[1.0 if i == j else 0.0 for i in range(n)] for j in range(n)])
        return [qdd, _flat(ddq), _flat(ddv), _flat(Minv)]

    return _program("aba_jac", gravity, ((1,), (1, 1), (1, 1), (1, 1)), build)


def _first_order_only(f, backend: str, what: str):
    """``f`` with a JVP that raises: the kernel has no derivative of its own."""
    if backend == "xla":
        return f  # plain jax.numpy: JAX differentiates it
    g = jax.custom_jvp(f)

    @g.defjvp
    def _jvp(primals, tangents):
        raise TypeError(f"{what}: no (further) derivative on impl={backend!r}: its kernels are "
                        "differentiated once, by the analytical derivative kernels; use "
                        "impl='xla' or impl='reference' for higher orders")

    return g


def functions(eng: Engine) -> dict:
    """The differentiable functions of ``eng`` (built once): rnea, forward_dynamics,
    mass_matrix, rnea_jacobians, forward_dynamics_jacobians; inputs (N, n) (gravity (N, 3)
    last when the engine takes it as an input)."""
    if eng.functions is not None:
        return eng.functions
    g = eng.gravity

    def kernel(program, what):
        return _first_order_only(lambda *xs: eng.run(program, *xs), eng.backend, what)

    rnea_jac = kernel(rnea_jacobian_program(g), "rnea / rnea_derivatives")
    aba_jac = kernel(forward_dynamics_jacobian_program(g),
                     "forward_dynamics / forward_dynamics_derivatives")

    def with_jacobians(program, jacobians, what):
        """f(q, qd, x[, g]) = program's output, differentiated by the ``jacobians`` kernel
        (value, ∂/∂q, ∂/∂qd, ∂/∂x): rnea's ∂/∂qdd is M, forward dynamics' ∂/∂τ is M⁻¹."""
        @jax.custom_jvp
        def f(*xs):
            return eng.run(program, *xs)[0]

        @functools.partial(f.defjvp, symbolic_zeros=True)
        def _jvp(primals, tangents):
            if len(tangents) > 3 and not isinstance(tangents[3], SymbolicZero):
                raise TypeError(f"{what}: the kernels take no derivative w.r.t. gravity; use "
                                "impl='reference' to differentiate w.r.t. gravity")
            y, *J = jacobians(*primals)
            dy = [jnp.einsum("sij,sj->si", Ji, ti) for Ji, ti in zip(J, tangents)
                  if not isinstance(ti, SymbolicZero)]
            return y, sum(dy[1:], dy[0]) if dy else jnp.zeros_like(y)

        return f

    eng.functions = {
        "rnea": with_jacobians(rnea_program(g), rnea_jac, "rnea"),
        "forward_dynamics": with_jacobians(forward_dynamics_program(g), aba_jac,
                                           "forward_dynamics"),
        "mass_matrix": kernel(MASS_MATRIX, "mass_matrix"),
        "rnea_jacobians": rnea_jac,
        "forward_dynamics_jacobians": aba_jac,
    }
    return eng.functions
