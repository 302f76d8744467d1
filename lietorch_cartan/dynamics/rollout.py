"""Time integration of the forward dynamics: fixed-step rollouts and adaptive simulation.

``rollout`` is a jitted ``lax.scan`` over a torque sequence held constant over each step
(a zero-order hold, as MuJoCo holds ``qfrc_applied``), with MuJoCo's integrators operation
for operation, so that with equal ``dt`` the toolkit and ``mj_step`` agree to rounding:

``"semi_implicit_euler"`` (``mjINT_EULER``, ``mj_Euler`` → ``mj_advance``; velocity first,
then the position with the new velocity)::

    q̈ₖ = FD(qₖ, q̇ₖ, τₖ),   q̇ₖ₊₁ = q̇ₖ + q̈ₖ·dt,   qₖ₊₁ = qₖ + dt·q̇ₖ₊₁

MuJoCo integrates joint damping implicitly in this step ((M + dt·D) q̈ = f); the toolkit has
no damping, and the ground-truth harness sets it to zero, where the two steps are identical.

``"rk4"`` (``mjINT_RK4``, ``mj_RungeKutta(m, d, 4)``): the classical tableau
A = diag(½, ½, 1) (sub-diagonal), B = (1/6, 1/3, 1/3, 1/6), stage i from the state at the
start of the step, and the final update through ``mj_advance`` with the B-weighted sums::

    (q₁, q̇₁) = (q, q̇),  a₁ = FD(q₁, q̇₁, τ)
    (qᵢ, q̇ᵢ) = (q + dt·(q̇ᵢ₋₁·Aᵢ), q̇ + (aᵢ₋₁·Aᵢ)·dt),  aᵢ = FD(qᵢ, q̇ᵢ, τ)   (i = 2, 3, 4)
    q̇ₖ₊₁ = q̇ + (Σᵢ aᵢ·Bᵢ)·dt,   qₖ₊₁ = q + dt·(Σᵢ q̇ᵢ·Bᵢ)

(the sums accumulated in stage order, as MuJoCo's ``mju_addToScl`` does).

``simulate`` integrates the same zero-order-hold ODE with diffrax's adaptive solvers (the
knots are jump times of the step-size controller), a reference for accuracy studies.

For 1-DoF joints positions integrate as q + dt·q̇ (MuJoCo's ``mj_integratePos`` for hinge
and slide joints). Free and spherical joints integrate on their groups
(`models.configuration`): q ⊕ dt·q̇ with the SE(3) / SO(3) exponential, and the RK4 stages
as Runge–Kutta–Munthe-Kaas (stage velocities mapped by ``dexp_inverse``, which is the
identity for 1-DoF joints, so those steps are unchanged): fourth order on the manifold.
MuJoCo steps a free joint in its own coordinates instead (qvel's linear part in the world
frame, positions by ``mj_integratePos``, RK4 stage velocities summed as vectors), a different
scheme of the same order: ``free_joints="mujoco"`` steps like MuJoCo's semi-implicit Euler
(`mujoco_stepping`: the state and its accelerations converted by
``configuration.to_mujoco``/``from_mujoco``, τ still this toolkit's), so that floating-base
rollouts agree with ``mj_step`` to rounding (measured 1e-15 per step, Solo-12 under gravity);
the default ``"lie"`` is the scheme on the groups above. MuJoCo 4.0.1's RK4 with a rotating
free joint is matched by neither (its documented stage sums, stepped in its coordinates,
land 5.7e-11 from ``mj_step`` after one 2 ms step, growing with |ω|; the Lie scheme 9.5e-9
after 50 steps): not reproduced to rounding, so ``"mujoco"`` is refused for RK4.
``simulate`` integrates raw coordinates with ``configuration_rate``. Everything is
differentiable (``jax.grad`` through the scan or the diffrax solve).
"""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import diffrax
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from lietorch_cartan.dynamics.aba import forward_dynamics
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY, gravity_vector
from lietorch_cartan.models import configuration
from lietorch_cartan.models.model import Model, state_dtype

INTEGRATORS: tuple[str, ...] = ("semi_implicit_euler", "rk4")
FREE_JOINT_STEPPING: tuple[str, ...] = ("lie", "mujoco")

#: MuJoCo's RK4 tableau (engine_forward.c: RK4_A is diagonal below the main diagonal).
_RK4_A = (0.5, 0.5, 1.0)
_RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def _check_inputs(model: Model, q0, qd0, tau, integrator: str | None = None):
    if integrator is not None and integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    q0, qd0, tau = jnp.asarray(q0), jnp.asarray(qd0), jnp.asarray(tau)
    nv = model.nv
    for name, x, n in (("q0", q0, model.nq), ("qd0", qd0, nv)):
        if x.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},) for joints {model.joint_names}, "
                             f"got {x.shape}")
    if tau.ndim != 2 or tau.shape[1] != nv:
        raise ValueError(f"tau must have shape (T, {nv}) (one torque per step), got {tau.shape}")
    dtype = state_dtype(model, q0, qd0, tau)
    return q0.astype(dtype), qd0.astype(dtype), tau.astype(dtype), dtype


class Manifold(NamedTuple):
    """How positions move: ``retract(q, d)`` = q ⊕ d and ``dexpinv(θ, v)`` the RKMK stage
    map (`models.configuration.integrate` / ``dexp_inverse``); None: q + d, v."""

    retract: Callable
    dexpinv: Callable


def manifold(model: Model) -> Manifold | None:
    """The per-sample Manifold of a model with free or spherical joints, else None."""
    if not model.topology.multi_dof:
        return None
    return Manifold(lambda q, d: configuration.integrate(model, q, d),
                    lambda t, v: configuration.dexp_inverse(model, t, v))


def mujoco_stepping(model: Model, fd):
    """MuJoCo's coordinates for a model with free or spherical joints: (fd_mj, space,
    to_mj, from_mj) with fd_mj(qpos, qvel, τ) = qacc (τ in this toolkit's convention),
    ``space`` MuJoCo's ``mj_integratePos`` (a free joint's qpos moved by its world-frame
    linear velocity, quaternions by q ⊗ exp(ω)) with stage velocities summed, and the
    state converters (q, v) ↔ (qpos, qvel); per sample or batched."""
    def to_mj(q, v):
        out = configuration.to_mujoco(model, q, v)
        return out["qpos"], out["qvel"]

    def from_mj(qpos, qvel):
        out = configuration.from_mujoco(model, qpos, qvel)
        return out["q"], out["v"]

    def fd_mj(qpos, qvel, tau):
        q, v = from_mj(qpos, qvel)
        return configuration.to_mujoco(model, q, v, fd(q, v, tau))["qacc"]

    def integrate_pos(qpos, d):  # d (nv,): a MuJoCo velocity × time at qpos
        q, v = from_mj(qpos, d)
        return to_mj(configuration.integrate(model, q, v, 1.0, free="r3so3"), v)[0]

    return fd_mj, Manifold(integrate_pos, lambda theta, v: v), to_mj, from_mj


def stepping_check(free_joints: str, integrator: str) -> None:
    """ValueError naming the option unless ``free_joints`` is one of `FREE_JOINT_STEPPING`
    and, for ``"mujoco"``, the integrator is semi-implicit Euler."""
    if free_joints not in FREE_JOINT_STEPPING:
        raise ValueError(f"free_joints must be one of {FREE_JOINT_STEPPING}, got {free_joints!r}")
    if free_joints == "mujoco" and integrator != "semi_implicit_euler":
        raise ValueError("free_joints='mujoco' reproduces mj_step with mjINT_EULER only "
                         "(integrator='semi_implicit_euler'); MuJoCo's RK4 with a rotating free "
                         "joint is matched by neither stepping (see dynamics.rollout); use "
                         "free_joints='lie'")


def _retract(space, q, d):
    return q + d if space is None else space.retract(q, d)


def _euler(fd, q, qd, tau, dt, space=None):
    """Semi-implicit Euler with the accelerations ``fd(q, qd, tau)``: (q, qd) → next."""
    qdd = fd(q, qd, tau)
    qd_next = qd + qdd * dt
    return _retract(space, q, dt * qd_next), qd_next


def _rk4(fd, q, qd, tau, dt, space=None):
    """Classical RK4 with the accelerations ``fd(q, qd, tau)``, in MuJoCo's order (on a
    ``space`` with group-valued joints: Runge–Kutta–Munthe-Kaas, module docstring).

    The four stages run as one ``lax.scan`` (one forward-dynamics graph to compile instead
    of four); the first stage uses A₁ = 0 on a zero acceleration, which reproduces
    (q, q̇) exactly, and the sums start from zero (0 + x·B₁ = x·B₁ exactly). Elementwise in
    the state (without a ``space``), so any layout works.
    """
    ab = jnp.asarray([(0.0, _RK4_B[0])] + list(zip(_RK4_A, _RK4_B[1:])), qd.dtype)

    def stage(carry, ab_i):
        k_i, qdd_i, k_sum, qdd_sum = carry
        a, b = ab_i[0], ab_i[1]
        theta = dt * (k_i * a)
        q_i, qd_i = _retract(space, q, theta), qd + (qdd_i * a) * dt
        qdd_i = fd(q_i, qd_i, tau)
        k_i = qd_i if space is None else space.dexpinv(theta, qd_i)
        return (k_i, qdd_i, k_sum + k_i * b, qdd_sum + qdd_i * b), None

    zero = jnp.zeros_like(qd)
    (_, _, k_sum, qdd_sum), _ = jax.lax.scan(stage, (qd, zero, zero, zero), ab)
    return _retract(space, q, dt * k_sum), qd + qdd_sum * dt


#: integrator name → step(fd, q, qd, tau, dt) → (q, qd) of the next step
STEPS = {"semi_implicit_euler": _euler, "rk4": _rk4}


def _model_fd(model: Model, gravity, method: str):
    return lambda q, qd, tau: forward_dynamics(model, q, qd, tau, gravity, method=method)


def euler_step(model: Model, q, qd, tau, dt, gravity=DEFAULT_GRAVITY, method: str = "aba"):
    """One semi-implicit Euler step (MuJoCo's ``mj_Euler`` without damping): (q, qd) → next."""
    return _euler(_model_fd(model, gravity, method), q, qd, tau, dt, manifold(model))


def rk4_step(model: Model, q, qd, tau, dt, gravity=DEFAULT_GRAVITY, method: str = "aba"):
    """One classical RK4 step in MuJoCo's ``mj_RungeKutta`` order of operations."""
    return _rk4(_model_fd(model, gravity, method), q, qd, tau, dt, manifold(model))


def scan_steps(integrator: str, fd, q0, qd0, tau, dt, space: Manifold | None = None):
    """(q, qd), each (T+1, ...): the ``integrator``'s step with the accelerations
    ``fd(q, qd, tau_k)`` applied once per row of ``tau`` (T, ...), row 0 the start;
    positions moved on ``space`` (None: q + d)."""
    step = STEPS[integrator]

    def body(state, tau_k):
        nxt = step(fd, *state, tau_k, dt, space)
        return nxt, nxt

    _, (q, qd) = jax.lax.scan(body, (q0, qd0), tau)
    return jnp.concatenate([q0[None], q]), jnp.concatenate([qd0[None], qd])


def stepped(integrator: str, free_joints: str, model: Model, fd, q0, qd0, tau, dt):
    """`scan_steps` of a model's accelerations ``fd``: on the groups, or (``free_joints=
    "mujoco"``, with free or spherical joints) in MuJoCo's coordinates, converted back."""
    if free_joints == "lie" or not model.topology.multi_dof:
        return scan_steps(integrator, fd, q0, qd0, tau, dt, manifold(model))
    fd_mj, space, to_mj, from_mj = mujoco_stepping(model, fd)
    return from_mj(*scan_steps(integrator, fd_mj, *to_mj(q0, qd0), tau, dt, space))


@functools.partial(jax.jit, static_argnames=("integrator", "method", "free_joints"))
def rollout(model: Model, q0: Float[Array, " nq"], qd0: Float[Array, " nv"],
            tau: Float[Array, "T nv"], dt, integrator: str = "semi_implicit_euler",
            gravity=DEFAULT_GRAVITY, method: str = "aba", free_joints: str = "lie"
            ) -> tuple[Float[Array, "T+1 nq"], Float[Array, "T+1 nv"]]:
    """Fixed-step simulation from q0 (nq,), qd0 (nv,) under torques ``tau`` (T, nv), ``tau[k]``
    held over [k·dt, (k+1)·dt]. Returns (q (T+1, nq), qd (T+1, nv)), row 0 the initial state.

    ``integrator``: ``"semi_implicit_euler"`` or ``"rk4"``, MuJoCo's ``mjINT_EULER`` and
    ``mjINT_RK4`` step for step (module docstring); ``gravity`` (3,); ``method`` the
    ``forward_dynamics`` method (``"aba"`` or ``"crba"``); ``free_joints`` ``"lie"`` (on the
    groups) or ``"mujoco"`` (semi-implicit Euler in MuJoCo's coordinates: ``mj_step``'s states
    to rounding; refused for RK4).
    Differentiable in every array argument (states, torques, dt, gravity, model parameters).
    """
    stepping_check(free_joints, integrator)
    q0, qd0, tau, dtype = _check_inputs(model, q0, qd0, tau, integrator)
    dt = jnp.asarray(dt, dtype)
    g = gravity_vector(gravity, dtype)
    return stepped(integrator, free_joints, model, _model_fd(model, g, method), q0, qd0, tau, dt)


def simulate(model: Model, q0: Float[Array, " nq"], qd0: Float[Array, " nv"],
             tau: Float[Array, "T nv"], dt, gravity=DEFAULT_GRAVITY, *, rtol: float = 1e-10,
             atol: float = 1e-10, solver: diffrax.AbstractSolver | None = None,
             max_steps: int = 100_000, adjoint: diffrax.AbstractAdjoint | None = None
             ) -> tuple[Float[Array, "T+1 nq"], Float[Array, "T+1 nv"]]:
    """Adaptive-step solution of q̈ = FD(q, q̇, τ(t)) with the zero-order-hold torque of
    :func:`rollout` (same arguments), sampled at the knots t_k = k·dt: (q, qd) (T+1, nv).

    diffrax ``diffeqsolve`` with ``solver`` (default ``Dopri8``), a PID controller with
    tolerances ``rtol``/``atol``, the knots as jump times (no step straddles a torque
    change), and ``adjoint`` (default ``RecursiveCheckpointAdjoint``: differentiable).
    Raises (through diffrax) if ``max_steps`` is exceeded.
    """
    q0, qd0, tau, dtype = _check_inputs(model, q0, qd0, tau)
    n_steps = tau.shape[0]
    dt = jnp.asarray(dt, dtype)
    g = gravity_vector(gravity, dtype)
    ts = dt * jnp.arange(n_steps + 1, dtype=dtype)

    def field(t, y, args):
        q, qd = y
        k = jnp.clip(jnp.searchsorted(ts, t, side="right") - 1, 0, n_steps - 1)
        rate = configuration.configuration_rate(model, q, qd) if model.topology.multi_dof else qd
        return rate, forward_dynamics(model, q, qd, tau[k], g)

    controller = diffrax.ClipStepSizeController(diffrax.PIDController(rtol=rtol, atol=atol),
                                                jump_ts=ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), diffrax.Dopri8() if solver is None else solver,
        t0=ts[0], t1=ts[-1], dt0=dt, y0=(q0, qd0), saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller, max_steps=max_steps,
        adjoint=diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint)
    return sol.ys
