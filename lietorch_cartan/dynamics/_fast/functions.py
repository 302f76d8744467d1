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
import hashlib

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero

from lietorch_cartan._internal.small import HIGHEST
from lietorch_cartan.dynamics._fast import algorithms as alg
from lietorch_cartan.dynamics._fast.dual import primal, seed, tangent
from lietorch_cartan.dynamics._fast.engine import Engine
from lietorch_cartan.dynamics._fast.programs import Program
from lietorch_cartan.dynamics._fast.tree import INERTIA_ROWS, with_inertia, with_placements


def _gname(gravity) -> str:
    return "ginput" if gravity is None else "g" + "_".join(repr(float(g)) for g in gravity)


def _program(name: str, gravity, inertia: bool, outputs, build, inputs=(1, 1, 1)) -> Program:
    """A program of the state inputs (q, qd, x or q alone), then the inertial parameters'
    rows when ``inertia`` (`tree.with_inertia`), then the placed bodies' rotations when the
    tree has any (`tree.with_placements`), then gravity's when ``gravity`` is None (folded
    when a tuple; False: a program without gravity). ``build(tree, *states[, g])``."""
    k = len(inputs)

    def run(tree, *rows):
        if inertia:
            tree = with_inertia(tree, rows[k])
        if tree.placed:
            tree = with_placements(tree, rows[k + inertia])
        if gravity is False:
            return build(tree, *rows[:k])
        return build(tree, *rows[:k], tuple(gravity) if gravity is not None
                     else tuple(rows[-1][j] for j in range(3)))

    tag = ("_inertia" if inertia else "") + ("" if gravity is False else "_" + _gname(gravity))
    return Program(f"{name}{tag}", inputs, outputs, run, gravity_input=gravity is None,
                   inertia_input=inertia)


@functools.cache
def rnea_program(gravity, inertia: bool = False) -> Program:
    return _program("rnea", gravity, inertia, ((1,),),
                    lambda tree, q, qd, qdd, g: [alg.rnea(tree, q, qd, qdd, g)])


@functools.cache
def forward_dynamics_program(gravity, inertia: bool = False) -> Program:
    return _program("aba", gravity, inertia, ((1,),),
                    lambda tree, q, qd, tau, g: [alg.aba(tree, q, qd, tau, g)])


@functools.cache
def mass_matrix_program(inertia: bool = False) -> Program:
    return _program("crba", False, inertia, ((1, 1),), lambda tree, q: [
        [x for r in alg.full_symmetric(tree, alg.crba(tree, q)) for x in r]], inputs=(1,))


def _jacobians(tree, outs, inputs=("q", "v")):
    return [[[tangent(outs[i], (key, j)) for j in range(tree.n)] for i in range(tree.n)]
            for key in inputs]


def _flat(matrix) -> list:
    return [x for row in matrix for x in row]


def _seed_q(q, fixed: int) -> list:
    """q seeded in the directions (q, j), j ≥ ``fixed``: the first ``fixed`` coordinates (a
    free root's virtual base, whose ∂/∂q columns `dynamics.api` forms from M) not
    differentiated, their columns constant zeros."""
    return [q[j] for j in range(fixed)] + seed([q[j] for j in range(fixed, len(q))], "q", fixed)


def _tag(name: str, fixed: int) -> str:
    return f"{name}_fixed{fixed}" if fixed else name


@functools.cache
def rnea_jacobian_program(gravity, inertia: bool = False, fixed: int = 0) -> Program:
    """(q, qd, qdd) -> (τ, ∂τ/∂q, ∂τ/∂qd, M) (∂τ/∂q's first ``fixed`` columns zero)."""

    def build(tree, q, qd, qdd, g):
        tau = alg.rnea(tree, _seed_q(q, fixed), seed(qd, "v"), qdd, g)
        dq, dv = _jacobians(tree, tau)
        M = alg.full_symmetric(tree, alg.crba(tree, q))
        return [[primal(t) for t in tau], _flat(dq), _flat(dv), _flat(M)]

    return _program(_tag("rnea_jac", fixed), gravity, inertia, ((1,), (1, 1), (1, 1), (1, 1)),
                    build)


@functools.cache
def forward_dynamics_jacobian_program(gravity, inertia: bool = False, fixed: int = 0) -> Program:
    """(q, qd, τ) -> (q̈, ∂q̈/∂q, ∂q̈/∂qd, M⁻¹) (∂q̈/∂q's first ``fixed`` columns zero)."""

    def build(tree, q, qd, tau, g):
        n = tree.n
        joints = alg.joint_states(tree, q)
        qdd = alg.aba(tree, q, qd, tau, g, joints=joints)
        dtau = alg.rnea(tree, _seed_q(q, fixed), seed(qd, "v"), qdd, g)
        dq, dv = _jacobians(tree, dtau)
        L, Dinv = alg.ltdl(tree, alg.crba(tree, q, joints=joints))

        def solve_columns(cols):  # M⁻¹ [c_0 … c_{n−1}] as a row-major n×n list
            sol = [alg.ltdl_solve(tree, L, Dinv, c) for c in cols]
            return [[sol[j][i] for j in range(n)] for i in range(n)]

        ddq = solve_columns([[-x for x in col] for col in zip(*dq)])
        ddv = solve_columns([[-x for x in col] for col in zip(*dv)])
        Minv = solve_columns([[1.0 if i == j else 0.0 for i in range(n)] for j in range(n)])
        return [qdd, _flat(ddq), _flat(ddv), _flat(Minv)]

    return _program(_tag("aba_jac", fixed), gravity, inertia, ((1,), (1, 1), (1, 1), (1, 1)),
                    build)


@functools.cache
def rnea_regressor_program(gravity) -> Program:
    """(q, qd, qdd) -> Y (n, 10 n), τ = Y π: the RNEA's Jacobian w.r.t. the inertial
    parameters π (`tree.inertia_rows`), exact since τ is linear in π: sparse forward mode
    from π = 0 (body i's parameters reach the joints of its support only)."""

    def build(tree, q, qd, qdd, g):
        pi = seed([0.0] * (INERTIA_ROWS * tree.n), "pi")
        tau = alg.rnea(with_inertia(tree, pi), q, qd, qdd, g)
        return [[tangent(t, ("pi", k)) for t in tau for k in range(INERTIA_ROWS * tree.n)]]

    return _program("rnea_regressor", gravity, False, ((1, INERTIA_ROWS),), build)


@functools.cache
def frame_program(n: int, body: int, rotation: tuple, translation: tuple,
                  jacobian: bool = True) -> Program:
    """q (n,) -> the world pose (R row-major (9,), p (3,)) and, with ``jacobian``, the body
    Jacobian (6, n) of a frame fixed on ``body`` of an n-body tree at (``rotation`` (3 × 3
    floats), ``translation`` (3,)) in that body's computation frame
    (`algorithms.frame_kinematics`)."""
    def build(tree, q):
        R, p, J = alg.frame_kinematics(tree, q, body, rotation, translation)
        return [[x for r in R for x in r], list(p)] + ([[x for r in J for x in r]]
                                                       if jacobian else [])

    tag = hashlib.sha256(repr((n, body, rotation, translation, jacobian)).encode()).hexdigest()
    return Program(f"frame_{tag[:12]}", (1,), ((9,), (3,)) + (((6, n),) if jacobian else ()),
                   build, fixed_outputs=True)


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
    mass_matrix, rnea_jacobians, forward_dynamics_jacobians; inputs (N, n), then the
    inertial parameters (N, 10 n) when the engine takes them (`tree.inertia_rows`), then
    gravity (N, 3) when it takes it.

    τ is linear in the inertial parameters π, τ = Y(q, q̇, q̈) π, so its π-tangent is Y dπ (the
    regressor kernel, `rnea_regressor_program`), and q̈'s follows from RNEA(q, q̇, q̈(π); π) = τ:
    dq̈ = −M⁻¹ Y(q, q̇, q̈) dπ (exact; einsums, so reverse mode transposes them)."""
    if eng.functions is not None:
        return eng.functions
    g, pi, fixed = eng.gravity, eng.inertia_input, 6 if eng.free_root else 0

    def kernel(program, what):
        return _first_order_only(lambda *xs: eng.run(program, *xs), eng.backend, what)

    rnea_values = rnea_program(g, pi)
    regressor = kernel(rnea_regressor_program(g), "the inertial-parameter derivatives")
    rnea_jac = kernel(rnea_jacobian_program(g, pi, fixed), "rnea / rnea_derivatives")
    aba_jac = kernel(forward_dynamics_jacobian_program(g, pi, fixed),
                     "forward_dynamics / forward_dynamics_derivatives")

    def regressor_times(primals, x, dpi):
        """Y(q, q̇, x) dπ with the primals' q, q̇ and gravity (N, n)."""
        Y = regressor(*primals[:2], x, *primals[4:])[0]
        return jnp.einsum("sik,sk->si", Y, dpi, precision=HIGHEST)

    def with_jacobians(program, jacobians, inertia_tangent, what, tangent_needs_jacobians):
        """f(q, qd, x[, π][, g]) = program's output, differentiated by the ``jacobians``
        kernel (value, ∂/∂q, ∂/∂qd, ∂/∂x): rnea's ∂/∂qdd is M, forward dynamics' ∂/∂τ is M⁻¹;
        ``inertia_tangent(primals, value, jacobians, dπ)`` the π-tangent."""
        @jax.custom_jvp
        def f(*xs):
            return eng.run(program, *xs)[0]

        @functools.partial(f.defjvp, symbolic_zeros=True)
        def _jvp(primals, tangents):
            active = [not isinstance(t, SymbolicZero) for t in tangents]
            if g is None and active[-1]:
                raise TypeError(f"{what}: the kernels take no derivative w.r.t. gravity; use "
                                "impl='reference' to differentiate w.r.t. gravity")
            if any(active[:3]) or (pi and active[3] and tangent_needs_jacobians):
                y, *J = jacobians(*primals)
            else:
                y, J = eng.run(program, *primals)[0], []
            dy = [jnp.einsum("sij,sj->si", Ji, ti, precision=HIGHEST)
                  for Ji, ti, a in zip(J, tangents, active) if a]
            if pi and active[3]:
                dy.append(inertia_tangent(primals, y, J, tangents[3]))
            return y, sum(dy[1:], dy[0]) if dy else jnp.zeros_like(y)

        return f

    eng.functions = {
        "rnea": with_jacobians(rnea_values, rnea_jac,
                               lambda p, y, J, dpi: regressor_times(p, p[2], dpi), "rnea", False),
        "forward_dynamics": with_jacobians(
            forward_dynamics_program(g, pi), aba_jac,
            lambda p, y, J, dpi: -jnp.einsum("sij,sj->si", J[2], regressor_times(p, y, dpi),
                                    precision=HIGHEST),
            "forward_dynamics", True),
        "mass_matrix": kernel(mass_matrix_program(pi), "mass_matrix"),
        "rnea_jacobians": rnea_jac,
        "forward_dynamics_jacobians": aba_jac,
    }
    return eng.functions
