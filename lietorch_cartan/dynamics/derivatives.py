"""Derivatives of inverse and forward dynamics w.r.t. (q, qd), batched (batch-minor).

RNEA: the unrolled recursion is differentiated at trace time in sparse forward mode
(`_fast.dual`): the direction q_j reaches only body j's subtree on the way out and its
support on the way in, the structure Carpentier & Mansard's analytical derivatives
(RSS 2018, §III) exploit, and the emitted kernel computes ∂τ/∂q, ∂τ/∂qd (and M = ∂τ/∂qdd by
composite inertias) in one pass with no zero tangent in it. It is not C&M's world-frame
algorithm line by line (their 6×6 inertia variations per body were not implemented): the
local-frame tangents already run several times faster per sample than Pinocchio's
``computeRNEADerivatives`` (experiments/bench_dynamics.py).

Forward dynamics (Carpentier & Mansard §IV): q̈ = ABA(q, qd, τ), then with τ = RNEA(q, qd, q̈)

    ∂q̈/∂q = −M⁻¹ ∂τ/∂q,   ∂q̈/∂qd = −M⁻¹ ∂τ/∂qd,   ∂q̈/∂τ = M⁻¹,

M⁻¹ applied through the tree-sparse factorisation M = Lᵀ D L (Featherstone Table 6.3).
These kernels are also the custom JVP rules of `batched.rnea` / `batched.forward_dynamics`
(the tangent maps are then einsums, so reverse mode transposes them).

Shapes: states (n, *batch); a Jacobian J (n, n, *batch) with J[i, j] = ∂out_i/∂in_j
(Pinocchio's ``dtau_dq`` per sample).
"""

from __future__ import annotations

import functools

from lietorch_cartan.dynamics._fast import algorithms as alg
from lietorch_cartan.dynamics._fast.dual import primal, seed, tangent
from lietorch_cartan.dynamics._fast.engine import engine_for
from lietorch_cartan.dynamics._fast.programs import Program
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY


def rnea_derivatives(model, q, qd, qdd, gravity=DEFAULT_GRAVITY, *, backend: str = "auto"):
    """(∂τ/∂q, ∂τ/∂qd, M), each (n, n, *batch), at the states (q, qd, qdd) (n, *batch):
    Pinocchio's ``computeRNEADerivatives`` for a batch."""
    eng = engine_for(model, gravity, backend)
    _, dq, dv, M = eng.run(rnea_jacobian_program(eng.gravity), *eng.check(q=q, qd=qd, qdd=qdd))
    return dq, dv, M


def forward_dynamics_derivatives(model, q, qd, tau, gravity=DEFAULT_GRAVITY, *,
                                 backend: str = "auto"):
    """(∂q̈/∂q, ∂q̈/∂qd, M⁻¹), each (n, n, *batch), at (q, qd, τ) (n, *batch):
    Pinocchio's ``computeABADerivatives`` for a batch."""
    eng = engine_for(model, gravity, backend)
    _, dq, dv, Minv = eng.run(forward_dynamics_jacobian_program(eng.gravity),
                              *eng.check(q=q, qd=qd, tau=tau))
    return dq, dv, Minv


def _jacobians(tree, outs, inputs=("q", "v")):
    return [[[tangent(outs[i], (key, j)) for j in range(tree.n)] for i in range(tree.n)]
            for key in inputs]


def _flat(matrix) -> list:
    return [x for row in matrix for x in row]


@functools.cache
def rnea_jacobian_program(gravity: tuple[float, float, float]) -> Program:
    """(q, qd, qdd) -> (τ, ∂τ/∂q, ∂τ/∂qd, M)."""

    def build(tree, q, qd, qdd):
        tau = alg.rnea(tree, seed(q, "q"), seed(qd, "v"), qdd, gravity)
        dq, dv = _jacobians(tree, tau)
        M = alg.full_symmetric(tree, alg.crba(tree, q))
        return [[primal(t) for t in tau], _flat(dq), _flat(dv), _flat(M)]

    return Program(f"rnea_jac_{_gname(gravity)}", (1, 1, 1), ((1,), (1, 1), (1, 1), (1, 1)), build)


@functools.cache
def forward_dynamics_jacobian_program(gravity: tuple[float, float, float]) -> Program:
    """(q, qd, τ) -> (q̈, ∂q̈/∂q, ∂q̈/∂qd, M⁻¹)."""

    def build(tree, q, qd, tau):
        n = tree.n
        joints = alg.joint_states(tree, q)
        qdd = alg.aba(tree, q, qd, tau, gravity, joints=joints)
        dtau = alg.rnea(tree, seed(q, "q"), seed(qd, "v"), qdd, gravity)
        dq, dv = _jacobians(tree, dtau)
        L, Dinv = alg.ltdl(tree, alg.crba(tree, q, joints=joints))

        def solve_columns(cols):  # M⁻¹ [c_0 … c_{n−1}] as a row-major n×n list
            sol = [alg.ltdl_solve(tree, L, Dinv, c) for c in cols]
            return [[sol[j][i] for j in range(n)] for i in range(n)]

        ddq = solve_columns([[-x for x in col] for col in zip(*dq)])
        ddv = solve_columns([[-x for x in col] for col in zip(*dv)])
        Minv = solve_columns([[1.0 if i == j else 0.0 for i in range(n)] for j in range(n)])
        return [qdd, _flat(ddq), _flat(ddv), _flat(Minv)]

    return Program(f"aba_jac_{_gname(gravity)}", (1, 1, 1), ((1,), (1, 1), (1, 1), (1, 1)), build)


def _gname(gravity) -> str:
    return "g" + "_".join(repr(float(g)) for g in gravity)
