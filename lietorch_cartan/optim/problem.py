"""Optimal-control problems on a toolkit model: dynamics, costs, torque box, constraints.

A :class:`Problem` is the discrete-time shooting problem

    min_u  Σₖ dt·ℓ(xₖ, uₖ; p) + ℓ_T(x_T; p)   s.t.  xₖ₊₁ = F(xₖ, uₖ),  x₀ given,  lb ≤ uₖ ≤ ub,
           h(xₖ, uₖ; p) = 0,  g(xₖ, uₖ; p) ≤ 0  (k < T),  h_T(x_T; p) = 0,  g_T(x_T; p) ≤ 0,

with x = (q, q̇) (2·nv,), u = τ (nv,), F one MuJoCo-exact step of
:mod:`lietorch_cartan.dynamics.rollout` (``"semi_implicit_euler"``: q̇ₖ₊₁ = q̇ₖ + dt·q̈ₖ,
qₖ₊₁ = qₖ + dt·q̇ₖ₊₁, which is also Crocoddyl's ``IntegratedActionModelEuler``; or ``"rk4"``),
and p a pytree of per-problem parameters (targets, references) that ``jax.vmap`` maps over.
The running cost is scaled by dt and the terminal one is not, as in Crocoddyl.

Time-varying parameters: a :class:`PerStep` leaf of p holds one value per node, its leaves
with a leading axis of length T + 1 (node k = 0…T); the terms at node k see p with every
PerStep replaced by its row k (:meth:`Problem.node_params`), the running terms rows 0…T−1,
the terminal ones row T. A p without PerStep is the same at every node. Under ``jax.vmap``
over problems a PerStep's leaves carry the batch axis first, (B, T+1, …).

Cost terms are plain JAX functions of (x, u, p) (u is zeros at the terminal node):
:class:`Residual` (½·w·‖r(x, u, p)‖², Gauss–Newton Hessian wᵣJᵀJ as Crocoddyl's residual
costs) or :class:`Cost` (a scalar w·c(x, u, p), exact Hessian by ``jax.hessian``). Ready-made
residuals: :func:`frame_placement` (log of the SE(3) pose error), :func:`state_error`,
:func:`control_error`, :func:`joint_acceleration` and :func:`frame_acceleration` (the
frame's spatial acceleration, Selig eqs. 17, 39). Tracking a path of poses, e.g. a curve of
stationary acceleration of :mod:`lietorch_cartan.curves` sampled at the nodes by
:func:`stationary_curve_path`: ``Residual(frame_placement(model, frame, target="path"), w)``
with ``p["path"]`` that :class:`PerStep` of SE3 poses (node k's term compares the frame
with the pose at t = k·dt).

Constraints beyond the torque box are :class:`Equality` (h = 0) and :class:`Inequality`
(g ≤ 0) terms, plain JAX functions of (x, u, p) returning vectors, listed as the problem's
``constraints`` (path: every step k < T) and ``terminal_constraints`` (at x_T, u zeros);
ready-made: :func:`position_limits` and :func:`velocity_limits` (joint limits, e.g. read
from a URDF by :func:`lietorch_cartan.models.urdf_joint_limits`; list them among both to
bound x₁ … x_T). They are solved by :func:`~.constrained.solve_constrained` (an augmented
Lagrangian around the DDP); the other solvers refuse a problem that has them.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan._internal import small
from lietorch_cartan.dynamics import DEFAULT_GRAVITY, INTEGRATORS
from lietorch_cartan.groups import SE3, SO3
from lietorch_cartan.kinematics import frame_jacobian, frame_pose
from lietorch_cartan.models.model import Model
from lietorch_cartan.optim import _gauss_newton
from lietorch_cartan.optim._dynamics import difference


class PerStep(NamedTuple):
    """A time-varying parameter: ``values`` a pytree (arrays, an SE3 batch, …) whose leaves
    all have a leading axis of length T + 1, row k the value at node k = 0…T (row T the
    terminal node's). Put it anywhere in a problem's params; :meth:`Problem.node_params`
    gives the terms each node's row."""
    values: Any


def _is_per_step(leaf) -> bool:
    return isinstance(leaf, PerStep)


def has_per_step(params) -> bool:
    """Whether the pytree ``params`` holds a :class:`PerStep`."""
    return any(_is_per_step(leaf) for leaf in jax.tree.leaves(params, is_leaf=_is_per_step))


@dataclasses.dataclass(frozen=True, eq=False)
class Residual:
    """Cost ½·weight·‖fn(x, u, p)‖²; its quadratic model is Gauss–Newton, with the value and
    Jacobian ``fn.value_and_jacobian(x, u, p)`` ((m,), (m, nx + nu)) where ``fn`` has one
    (`frame_placement`, `state_error`, `control_error`), else by automatic differentiation
    (`quadratic_model`). A ``fn.jacobian_columns(nx, nu)`` = (a, b) says that the Jacobian
    is zero outside columns a…b−1 (``fn.identity_jacobian``: the identity there)."""
    fn: Callable
    weight: float = 1.0


@dataclasses.dataclass(frozen=True, eq=False)
class Cost:
    """Cost weight·fn(x, u, p) (a scalar); its quadratic model uses the exact Hessian."""
    fn: Callable
    weight: float = 1.0


@dataclasses.dataclass(frozen=True, eq=False)
class Equality:
    """Constraint fn(x, u, p) = 0 (a vector)."""
    fn: Callable


@dataclasses.dataclass(frozen=True, eq=False)
class Inequality:
    """Constraint fn(x, u, p) ≤ 0 (a vector)."""
    fn: Callable


def _limit(bound, n: int, name: str) -> np.ndarray:
    b = np.broadcast_to(np.asarray(bound, float), (n,)).copy()
    if np.isnan(b).any():
        raise ValueError(f"{name} must not be NaN, got {b}")
    return b


def position_limits(model: Model, lower, upper) -> Inequality:
    """q_lower ≤ q ≤ q_upper (each (nv,) or a scalar; ±inf: none) as the Inequality
    (q − upper, lower − q) on the finite bounds."""
    nv = model.nv
    lo, hi = _limit(lower, nv, "lower"), _limit(upper, nv, "upper")
    if np.any(lo > hi):
        raise ValueError(f"lower must be <= upper, got {lo} > {hi}")
    up, down = np.flatnonzero(np.isfinite(hi)), np.flatnonzero(np.isfinite(lo))
    return Inequality(lambda x, u, p: jnp.concatenate([x[up] - hi[up], lo[down] - x[down]]))


def velocity_limits(model: Model, limit) -> Inequality:
    """|q̇| ≤ limit ((nv,) or a scalar, > 0; inf: none) as the Inequality (q̇ − limit,
    −limit − q̇) on the finite limits."""
    nv = model.nv
    lim = _limit(limit, nv, "limit")
    if np.any(lim <= 0):
        raise ValueError(f"velocity limits must be positive, got {lim}")
    i = np.flatnonzero(np.isfinite(lim))
    return Inequality(lambda x, u, p: jnp.concatenate([x[nv + i] - lim[i], -lim[i] - x[nv + i]]))


def frame_placement(model: Model, frame: str, target: str = "target") -> Callable:
    """Residual r = log(G_target⁻¹ · G_frame(q)) (6,), (ω, v) order, with G_target the SE3
    ``p[target]``: Crocoddyl's ``ResidualModelFramePlacement`` (Pinocchio's log6 in (v, ω)
    order, same norm)."""
    frame_pose(model, jnp.zeros(model.nv), frame)  # raises on an unknown frame name
    kernel, pose_kernel = (_frame_kernel(model, frame, jacobian) for jacobian in (True, False))

    def native(q) -> bool:
        return (kernel is not None and jax.default_backend() == "cpu"
                and q.dtype in (jnp.float32, jnp.float64))

    def xla_residual(x, u, p):
        pose = frame_pose(model, x[:model.nv], frame)
        return (p[target].inverse() @ pose).log()

    @jax.custom_jvp
    def residual(x, u, p):
        """The value from the native pose kernel where it applies (the solvers' line
        searches evaluate it), derivatives of any order from the XLA residual."""
        q = x[:model.nv]
        if not native(q):
            return xla_residual(x, u, p)
        return (p[target].inverse() @ pose_kernel(q)).log()

    residual.defjvp(lambda primals, tangents: jax.jvp(xla_residual, primals, tangents))

    def value_and_jacobian(x, u, p):
        """(r, ∂r/∂(x, u) (6, nx + nu) = [J_r(r)⁻¹ J_b(q), 0]): G(q ⊕ δ) = G exp(J_b δ) with
        J_b the frame's body Jacobian, and log(E exp(ξ)) = r + J_r(r)⁻¹ξ + O(ξ²),
        J_r(r) = J_l(−r). Pose and J_b from one native kernel on the CPU where it applies
        (`_frame_kernel`; not differentiable, as the solvers need it)."""
        q = x[:model.nv]
        if native(q):
            pose, Jb = kernel(q)
        else:
            pose = frame_pose(model, q, frame)
            Jb = frame_jacobian(model, q, frame, velocity="body")
        r = (p[target].inverse() @ pose).log()
        dr = small.unrolled_matmul(SE3.jacobian_left_inverse(-r), Jb)
        return r, jnp.concatenate([dr, jnp.zeros((6, x.shape[0] + u.shape[0] - model.nv),
                                                 dr.dtype)], axis=1)

    residual.value_and_jacobian = value_and_jacobian
    residual.jacobian_columns = lambda nx, nu: (0, model.nv)
    return residual


def _frame_kernel(model: Model, frame: str, jacobian: bool = True):
    """q (nv,) -> the frame's pose (an SE3) and, with ``jacobian``, its body Jacobian
    (6, nv), on one native kernel (`dynamics._fast.functions.frame_program`: the
    rotation-matrix sweep; pose and Jacobian at the 101 nodes of the Kinova reach 0.05 ms
    against 0.10–0.19 ms for `frame_pose` + `frame_jacobian` in XLA), first order only;
    None without a C++ compiler, for a model with free or spherical joints or traced
    geometry, or a frame on the root."""
    from lietorch_cartan.dynamics import api
    from lietorch_cartan.dynamics._fast import engine, functions, native
    from lietorch_cartan.dynamics._fast.tree import _quat_to_matrix
    from lietorch_cartan.kinematics.forward import _frame

    if not native.available() or api._floating(model) or api._traced(model):
        return None
    body, rotation, translation = _frame(model, frame)
    if body < 0:
        return None
    eng = engine.engine_for(model, DEFAULT_GRAVITY, "native")
    A = np.asarray(eng.tree.bodies[body].frame)  # computation frame = joint frame · A
    C = A.T @ _quat_to_matrix(np.asarray(rotation, np.float64))
    c = A.T @ np.asarray(translation, np.float64)
    program = functions.frame_program(eng.tree.n, body, tuple(map(tuple, C.tolist())),
                                      tuple(c.tolist()), jacobian)
    run = functions._first_order_only(lambda q: eng.run(program, q), "native",
                                      "the native frame kinematics")

    def kinematics(q):
        R, p, *J = run(q[None])
        pose = SE3(SO3._from_rotation_matrix(R[0].reshape(3, 3)), p[0])
        return (pose, J[0][0]) if jacobian else pose

    return kinematics


def stationary_curve_path(curve, horizon: int, dt: float) -> PerStep:
    """The poses G(tₖ) (an SE3 batch (horizon + 1,)) of a curve of stationary acceleration
    (:class:`lietorch_cartan.curves.StationaryCurve`, from ``curves.solve_bvp`` on SE3) at
    the nodes tₖ = k·dt, k = 0…horizon, as a :class:`PerStep`: the ``p["path"]`` of the
    tracking residual ``frame_placement(model, frame, target="path")``. The curve must span
    the horizon: a ValueError when its T differs from horizon·dt by more than rounding
    (1e-9 relative; checked where T is concrete, not under ``jax.vmap`` over curves). Only
    the poses are sampled: the curve's (spatial) velocities do not enter."""
    from lietorch_cartan.curves import StationaryCurve

    if not isinstance(curve, StationaryCurve):
        raise TypeError(f"curve must be a curves.StationaryCurve, got {type(curve).__name__}")
    if not isinstance(curve.G0, SE3):
        raise TypeError(f"curve must be on SE3 (frame poses), got {type(curve.G0).__name__}")
    if int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
    if not float(dt) > 0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    span = int(horizon) * float(dt)
    if not isinstance(curve.T, jax.core.Tracer):
        T = float(curve.T)
        if abs(T - span) > 1e-9 * max(abs(T), span):
            raise ValueError(f"the curve spans T = {T!r} but horizon·dt = {horizon}·{dt} = "
                             f"{span!r}")
    t = jnp.arange(int(horizon) + 1, dtype=curve.V0.dtype) * jnp.asarray(dt, curve.V0.dtype)
    return PerStep(_sample_poses(curve, t))


@jax.jit
def _sample_poses(curve, t):
    """G(tᵢ) of a StationaryCurve at the times t (n,): an SE3 batch (n,)."""
    return jax.vmap(lambda s: curve(s)[0])(t)


def _linear_residual(fn: Callable, block: str) -> Callable:
    """``fn`` with its Jacobian [I 0] (``block`` "x") or [0 I] ("u") as
    ``value_and_jacobian`` (the wrap of `difference` has derivative 1 almost everywhere)."""
    def value_and_jacobian(x, u, p):
        nx, nu = x.shape[0], u.shape[0]
        n, before = (nx, 0) if block == "x" else (nu, nx)
        J = jnp.eye(n, nx + nu, before, dtype=x.dtype)
        return fn(x, u, p), J

    fn.value_and_jacobian = value_and_jacobian
    fn.jacobian_columns = lambda nx, nu: (0, nx) if block == "x" else (nx, nx + nu)
    fn.identity_jacobian = True
    return fn


def state_error(reference: str = "x_ref", model: Model | None = None) -> Callable:
    """Residual x − p[reference] (2·nv,), or with the ``model`` x ⊖ p[reference], the
    continuous joints' angle differences wrapped into [−π, π] (Crocoddyl's
    ``ResidualModelState``, whose continuous joints live on the circle; the cost is
    continuous where the wrap jumps)."""
    if model is None:
        return _linear_residual(lambda x, u, p: x - p[reference], "x")
    return _linear_residual(lambda x, u, p: difference(model, x, p[reference]), "x")


def control_error(reference: str | None = None) -> Callable:
    """Residual u − p[reference], or u when ``reference`` is None (Crocoddyl's
    ``ResidualModelControl``)."""
    if reference is None:
        return _linear_residual(lambda x, u, p: u, "u")
    return _linear_residual(lambda x, u, p: u - p[reference], "u")


def joint_acceleration(model: Model, gravity=DEFAULT_GRAVITY) -> Callable:
    """Residual q̈ = forward_dynamics(q, q̇, u) (nv,) (``gravity`` the problem's): with a
    weight, the minimum-joint-acceleration cost ½w‖q̈‖² (Gauss–Newton through the
    analytical derivatives of forward dynamics)."""
    from lietorch_cartan.dynamics import forward_dynamics

    nv = model.nv

    def residual(x, u, p):
        return forward_dynamics(model, x[:nv], x[nv:], u, jnp.asarray(gravity, x.dtype))

    return residual


def frame_acceleration(model: Model, frame: str, gravity=DEFAULT_GRAVITY) -> Callable:
    """Residual V̇ (6,), (ω̇, v̇): the time derivative of the frame's spatial velocity
    V = ĠG⁻¹ = J(q)q̇ (Selig eq. 17), V̇ = ∇_V V (eq. 39: the covariant acceleration of
    the bi-invariant connection) = J q̈ + (d/dε J(q + εq̇)) q̇, q̈ from forward dynamics."""
    from lietorch_cartan.dynamics import forward_dynamics
    from lietorch_cartan.kinematics import frame_jacobian

    frame_jacobian(model, jnp.zeros(model.nv), frame)  # raises on an unknown frame name
    nv = model.nv

    def residual(x, u, p):
        q, v = x[:nv], x[nv:]
        a = forward_dynamics(model, q, v, u, jnp.asarray(gravity, x.dtype))
        J, dJ = jax.jvp(lambda e: frame_jacobian(model, q + e * v, frame),
                        (jnp.zeros((), x.dtype),), (jnp.ones((), x.dtype),))
        return J @ a + dJ @ v

    return residual


def _terms(terms, where: str, kinds=(Residual, Cost)) -> tuple:
    terms = tuple(terms)
    for t in terms:
        if not isinstance(t, kinds):
            names = " or ".join(k.__name__ for k in kinds)
            raise TypeError(f"{where} terms must be {names}, got {type(t).__name__}")
    return terms


@dataclasses.dataclass(frozen=True, eq=False)
class Problem:
    """A shooting problem (module docstring) of ``horizon`` steps of length ``dt``.

    ``running`` / ``terminal``: sequences of :class:`Residual` / :class:`Cost`;
    ``u_lower`` / ``u_upper``: the torque box (nv,) (None: unbounded); ``gravity`` a
    3-tuple; ``constraints`` / ``terminal_constraints``: sequences of :class:`Equality` /
    :class:`Inequality` (module docstring). Hashable by identity, so it can be a static
    argument of ``jax.jit``.
    """
    model: Model
    horizon: int
    dt: float
    running: tuple
    terminal: tuple
    integrator: str = "semi_implicit_euler"
    u_lower: np.ndarray | None = None
    u_upper: np.ndarray | None = None
    gravity: tuple = DEFAULT_GRAVITY
    constraints: tuple = ()
    terminal_constraints: tuple = ()

    def __post_init__(self):
        nv = self.model.nv
        if int(self.horizon) != self.horizon or self.horizon < 1:
            raise ValueError(f"horizon must be a positive integer, got {self.horizon!r}")
        if not float(self.dt) > 0:
            raise ValueError(f"dt must be positive, got {self.dt!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        object.__setattr__(self, "running", _terms(self.running, "running"))
        object.__setattr__(self, "terminal", _terms(self.terminal, "terminal"))
        for name in ("constraints", "terminal_constraints"):
            object.__setattr__(self, name, _terms(getattr(self, name), name,
                                                  (Equality, Inequality)))
        object.__setattr__(self, "gravity", tuple(float(g) for g in self.gravity))
        if len(self.gravity) != 3:
            raise ValueError(f"gravity must be a 3-vector, got {self.gravity!r}")
        for name, fill in (("u_lower", -np.inf), ("u_upper", np.inf)):
            b = getattr(self, name)
            b = np.full(nv, fill) if b is None else np.broadcast_to(np.asarray(b, float), (nv,))
            object.__setattr__(self, name, b.copy())
        if np.any(self.u_lower > self.u_upper):
            raise ValueError(f"u_lower must be <= u_upper, got {self.u_lower} > {self.u_upper}")

    @property
    def nx(self) -> int:
        return 2 * self.model.nv

    @property
    def nu(self) -> int:
        return self.model.nv

    @property
    def constrained(self) -> bool:
        return bool(self.constraints or self.terminal_constraints)

    def node_params(self, p, k):
        """p as the terms at node k see it: every :class:`PerStep` in p replaced by its row
        k of ``values`` (k an int or a traced integer, 0…T; T the terminal node). ``k`` None
        is allowed only for a p without PerStep. A p without PerStep is returned as it is."""
        if not has_per_step(p):
            return p
        if k is None:
            raise ValueError("params hold an optim.PerStep: give the node k (0…T) at which "
                             "to evaluate the terms")
        n = self.horizon + 1

        def row(leaf):
            if not _is_per_step(leaf):
                return leaf

            def take(a):
                a = jnp.asarray(a)
                if a.ndim == 0 or a.shape[0] != n:
                    raise ValueError(f"an optim.PerStep leaf must have a leading axis of "
                                     f"length horizon + 1 = {n}, got shape {a.shape}")
                return a[k]

            return jax.tree.map(take, leaf.values)

        return jax.tree.map(row, p, is_leaf=_is_per_step)

    def path_constraint_values(self, x, u, p, k=None):
        """(h, g): the path equalities and inequalities at (x, u) at step k (``node_params``),
        concatenated."""
        return _constraint_values(self.constraints, x, u, self.node_params(p, k))

    def terminal_constraint_values(self, x, p):
        """(h_T, g_T) at x (u zeros), with the params of node T."""
        return _constraint_values(self.terminal_constraints, x, jnp.zeros(self.nu, x.dtype),
                                  self.node_params(p, self.horizon))

    def running_cost(self, x, u, p, k=None):
        """dt·ℓ(x, u; p) at step k (``node_params``; k may be left out when p holds no
        :class:`PerStep`), a scalar."""
        return self.dt * _cost(self.running, x, u, self.node_params(p, k))

    def terminal_cost(self, x, p):
        """ℓ_T(x; p) with the params of node T, a scalar."""
        return _cost(self.terminal, x, jnp.zeros(self.nu, x.dtype),
                     self.node_params(p, self.horizon))

    def total_cost(self, xs, us, p):
        """Σₖ dt·ℓ(xₖ, uₖ; pₖ) + ℓ_T(x_T; p_T) for xs (T+1, nx), us (T, nu), pₖ =
        ``node_params(p, k)`` (:meth:`by_node`)."""
        run, term = self.by_node(
            xs, us, p, lambda fn, x, u, q: fn(x, u, q),
            lambda x, u, q, given: self.dt * _cost(self.running, x, u, q, given),
            lambda x, u, q, given: _cost(self.terminal, x, u, q, given))
        return jnp.sum(run) + term

    def shared_residuals(self) -> tuple:
        """The residual functions of the terminal cost that a running residual has too
        (the same function, e.g. the reach's placement): evaluated at the T + 1 nodes in
        one batch, not T and then 1 (XLA:CPU runs a batch's elementwise operations as
        small loops of their own, ~1 µs each: the Kinova reach's DDP iteration and its
        line search ran 97 and 45 of them before, 61 and 28 with the placement shared)."""
        running = [t.fn for t in self.running if isinstance(t, Residual)]
        return tuple(dict.fromkeys(t.fn for t in self.terminal if isinstance(t, Residual)
                                   and any(t.fn is fn for fn in running)))

    def by_node(self, xs, us, p, evaluate, running, terminal):
        """(running(xₖ, uₖ, pₖ, given) stacked over the steps k = 0…T−1,
        terminal(x_T, 0, p_T, given)) for xs (T+1, nx), us (T, nu), pₖ = ``node_params(p, k)``,
        where ``given`` maps each of the :meth:`shared_residuals` to evaluate(fn, xₖ, uₖ, pₖ),
        taken at the T + 1 nodes in one batch (u_T zeros)."""
        shared = self.shared_residuals()
        T = self.horizon
        us_all = jnp.concatenate([us, jnp.zeros((1, self.nu), us.dtype)])
        given = jax.vmap(lambda x, u, k: tuple(evaluate(fn, x, u, self.node_params(p, k))
                                               for fn in shared))(xs, us_all, jnp.arange(T + 1))
        run = jax.vmap(lambda x, u, k, g: running(x, u, self.node_params(p, k),
                                                  dict(zip(shared, g))))(
            xs[:-1], us, jnp.arange(T), jax.tree.map(lambda a: a[:-1], given))
        term = terminal(xs[-1], us_all[-1], self.node_params(p, T),
                        dict(zip(shared, jax.tree.map(lambda a: a[-1], given))))
        return run, term


REACH_WEIGHTS = ("placement", "state", "control", "terminal")


def reach_problem(model: Model, frame: str, *, horizon: int, dt: float, weights: dict,
                  **options) -> Problem:
    """Crocoddyl's ``arm_manipulation_fwddyn`` reach (the problem
    `groundtruth.crocoddyl_reach` builds in Crocoddyl): running
    w_p·½‖log(G_t⁻¹G)‖² + w_x·½‖x − x_ref‖² + w_u·½‖u‖² (×dt), terminal w_T·½‖log(G_t⁻¹G)‖²,
    with ``weights`` keys placement, state, control, terminal, G the pose of ``frame``;
    parameters ``target`` (SE3) and ``x_ref`` (2·nv,). ``options`` go to :class:`Problem`
    (integrator, torque box, constraints)."""
    missing = [k for k in REACH_WEIGHTS if k not in weights]
    if missing:
        raise ValueError(f"reach_problem: weights lack {missing} (needs {REACH_WEIGHTS})")
    place = frame_placement(model, frame)
    return Problem(model, horizon, dt,
                   running=[Residual(place, weights["placement"]),
                            Residual(state_error(model=model), weights["state"]),
                            Residual(control_error(), weights["control"])],
                   terminal=[Residual(place, weights["terminal"])], **options)


def _constraint_values(terms, x, u, p):
    def stack(kind):
        parts = [jnp.atleast_1d(t.fn(x, u, p)) for t in terms if isinstance(t, kind)]
        return jnp.concatenate(parts) if parts else jnp.zeros(0, x.dtype)

    return stack(Equality), stack(Inequality)


def _cost(terms, x, u, p, given=None):
    """The terms' cost at (x, u); ``given`` maps a residual's fn to its value here."""
    total = jnp.zeros((), x.dtype)
    for t in terms:
        if isinstance(t, Residual):
            r = given[t.fn] if given and t.fn in given else t.fn(x, u, p)
            total = total + 0.5 * t.weight * jnp.sum(r * r)
        else:
            total = total + t.weight * t.fn(x, u, p)
    return total


def residual_jacobian(fn, x, u, p):
    """(r (m,), ∂r/∂(x, u) (m, nx + nu)) of a residual function at (x, u)
    (:func:`quadratic_model`)."""
    if hasattr(fn, "value_and_jacobian"):
        return fn.value_and_jacobian(x, u, p)
    nx = x.shape[0]
    f = lambda z: fn(z[:nx], z[nx:], p)  # noqa: E731
    z = jnp.concatenate([x, u])
    r = f(z)
    return r, (jax.jacrev if r.size < z.size else jax.jacfwd)(f)(z)


def quadratic_model(terms, x, u, p, scale, given=None):
    """scale·(ℓ, ℓₓ, ℓᵤ, ℓₓₓ, ℓᵤₓ, ℓᵤᵤ) of the terms at (x, u): Gauss–Newton for residuals,
    exact second derivatives for scalar costs; ``given`` maps a residual's fn to its value
    and Jacobian here. A residual's Jacobian is its own
    (``fn.value_and_jacobian``), else taken in reverse mode when it has fewer rows than (x, u) has
    entries (measured 2.7× faster than forward mode for a pose residual), else forward; a
    residual's ``jacobian_columns`` confine its products (`._gauss_newton.products`) to
    those columns (an identity Jacobian adds w·r and w alone), each block padded into ℓₓₓ,
    ℓᵤₓ, ℓᵤᵤ directly (no (nx + nu)² matrix to slice: the Kinova and Panda reach solves
    ×0.95, 2026-12-24)."""
    nx, nu = x.shape[0], u.shape[0]
    z = jnp.concatenate([x, u])
    split = lambda z: (z[:nx], z[nx:])
    value = jnp.zeros((), x.dtype)
    gx, gu = jnp.zeros(nx, x.dtype), jnp.zeros(nu, x.dtype)
    hxx, hux, huu = (jnp.zeros(s, x.dtype) for s in ((nx, nx), (nu, nx), (nu, nu)))
    for t in terms:
        if isinstance(t, Residual):
            r, J = given[t.fn] if given and t.fn in given else residual_jacobian(t.fn, x, u, p)
            value += 0.5 * t.weight * jnp.sum(r * r)
            a, b = getattr(t.fn, "jacobian_columns", lambda nx, nu: (0, nx + nu))(nx, nu)
            xs, us = (min(a, nx), min(b, nx)), (max(a, nx) - nx, max(b, nx) - nx)  # in x, u
            px, pu = (xs[0], nx - xs[1]), (us[0], nu - us[1])  # their blocks' padding
            if getattr(t.fn, "identity_jacobian", False):
                w = jnp.full(b - a, t.weight, x.dtype)
                gx += jnp.pad(t.weight * r[:xs[1] - xs[0]], px)
                gu += jnp.pad(t.weight * r[xs[1] - xs[0]:], pu)
                hxx += jnp.diag(jnp.pad(w[:xs[1] - xs[0]], px))
                huu += jnp.diag(jnp.pad(w[xs[1] - xs[0]:], pu))
                continue
            g, H = _gauss_newton.products(J[:, a:b], r)  # on the block's columns
            g, H = t.weight * g, t.weight * H
            mx = xs[1] - xs[0]  # the block's first mx columns are in x, the rest in u
            gx += jnp.pad(g[:mx], px)
            gu += jnp.pad(g[mx:], pu)
            hxx += jnp.pad(H[:mx, :mx], (px, px))
            hux += jnp.pad(H[mx:, :mx], (pu, px))
            huu += jnp.pad(H[mx:, mx:], (pu, pu))
        else:
            f = lambda z, t=t: t.fn(*split(z), p)
            value += t.weight * f(z)
            g = t.weight * jax.grad(f)(z)
            h = t.weight * jax.hessian(f)(z)
            gx, gu = gx + g[:nx], gu + g[nx:]
            hxx, hux, huu = hxx + h[:nx, :nx], hux + h[nx:, :nx], huu + h[nx:, nx:]
    return tuple(scale * v for v in (value, gx, gu, hxx, hux, huu))
