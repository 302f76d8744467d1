"""Batched rollouts and dynamics by the three simulators, all in the toolkit's joint order.

Shapes: initial states ``q0``, ``qd0`` (B, nv); torques ``tau`` (B, T, nv), ``tau[b, k]``
held over step k (MuJoCo's ``qfrc_applied``); trajectories (B, T+1, nv), row 0 the initial
state. Dynamics at states ``q`` (N, nq), ``qd``, ``tau``, ``qdd`` (N, nv): forward
accelerations (N, nv), mass matrices (N, nv, nv), inverse dynamics (N, nv) (``mj_inverse``/
``mjx.inverse``: M q̈ + bias, the force that produces ``qdd``).

Models with free or spherical joints (`lietorch_cartan.models.configuration`): the peers'
dynamics at given states (``pinocchio_dynamics``, ``mujoco_dynamics``, ``toolkit_dynamics``)
take q (N, nq) and return everything in the toolkit's coordinates; the rollouts and MJX take
1-DoF models only (ValueError otherwise).

* toolkit: ``dynamics.rollout`` / ``forward_dynamics``, ``mass_matrix``, ``rnea`` through
  the reference recursion (``impl="reference"``) or the kernels (``impl="auto"``);
* MuJoCo C: ``mujoco.rollout`` (``mj_step`` on ``nthread`` threads), ``mj_forward``,
  ``mj_fullM``, ``mj_inverse``;
* MJX: a ``lax.scan`` of ``mjx.step`` with ``qfrc_applied`` set per step, jitted with the
  MJX model as a constant, batched by ``jax.vmap`` (accelerators) or ``lax.map`` (CPU, see
  ``mjx_rollouts``); ``mjx.forward``, ``mjx.full_m``, ``mjx.inverse``. ``dtype="float32"``
  runs MJX with x64 switched off (MJX's float32 mode); ``"float64"`` needs
  ``jax_enable_x64``.
"""

from __future__ import annotations

import contextlib
import functools
import os

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx
from mujoco import rollout as mj_rollout_module

from lietorch_cartan import dynamics
from lietorch_cartan.models import MULTI_DOF, configuration
from lietorch_cartan.models.robots import (mujoco_dof_index, mujoco_qpos_index,
                                           pinocchio_configuration, pinocchio_indices)
from lietorch_cartan.groundtruth.harness import GroundTruth

MJX_DTYPES = ("float32", "float64")


def _batch_inputs(gt: GroundTruth, q0, qd0, tau):
    q0, qd0, tau = (np.asarray(x, dtype=np.float64) for x in (q0, qd0, tau))
    nv = gt.nv
    if q0.ndim != 2 or q0.shape[1] != nv or qd0.shape != q0.shape:
        raise ValueError(f"q0 and qd0 must have shape (B, {nv}), got {q0.shape}, {qd0.shape}")
    if tau.ndim != 3 or tau.shape[0] != q0.shape[0] or tau.shape[2] != nv:
        raise ValueError(f"tau must have shape ({q0.shape[0]}, T, {nv}), got {tau.shape}")
    return q0, qd0, tau


def _states(gt: GroundTruth, *xs):
    """(q (N, nq), the others (N, nv)) as float64 arrays; ValueError on other shapes."""
    nq, nv = gt.model.nq, gt.model.nv
    out = [np.asarray(x, dtype=np.float64) for x in xs]
    for k, x in enumerate(out):
        n = nq if k == 0 else nv
        if x.ndim != 2 or x.shape[1] != n or x.shape[0] != out[0].shape[0]:
            raise ValueError(f"states must have shapes (N, {nq}) (q) and (N, {nv}), got "
                             f"{[y.shape for y in out]}")
    return out


def _one_dof_only(gt: GroundTruth, what: str):
    if gt.model.topology.multi_dof:
        raise ValueError(f"{what}: models with free or spherical joints "
                         f"({[e[2] for e in gt.model.topology.multi_dof]}) are not supported "
                         "(pinocchio_dynamics, mujoco_dynamics and toolkit_dynamics are)")


# -- toolkit ---------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _toolkit_functions(gt: GroundTruth, dtype: str | None, impl: str):
    """The jitted rollout and dynamics of ``gt`` in ``dtype`` (default: the model's) through
    ``impl`` (built once per gt, dtype, impl: the kernels are specialised on the model)."""
    model = gt.model if dtype is None else gt.model.astype(dtype)
    g = tuple(float(x) for x in gt.gravity)

    @jax.jit
    def roll(q0, qd0, tau):
        return dynamics.rollout(model, q0, qd0, tau, gt.dt, gt.integrator, g, impl=impl)

    @jax.jit
    def dyn(q, qd, tau, qdd):
        return (dynamics.forward_dynamics(model, q, qd, tau, g, impl=impl),
                dynamics.mass_matrix(model, q, impl=impl),
                dynamics.rnea(model, q, qd, qdd, g, impl=impl))

    return model.dtype, roll, dyn


def toolkit_rollouts(gt: GroundTruth, q0, qd0, tau, dtype=None, impl: str = "reference"):
    """The toolkit's rollouts (B, T+1, nv) ×2 (q, qd) in ``dtype`` (default: the model's)
    through ``impl`` (`lietorch_cartan.dynamics.rollout`: the reference or the kernels)."""
    q0, qd0, tau = _batch_inputs(gt, q0, qd0, tau)
    dt, roll, _ = _toolkit_functions(gt, None if dtype is None else str(jnp.dtype(dtype)), impl)
    return roll(*(jnp.asarray(x, dt) for x in (q0, qd0, tau)))


def toolkit_dynamics(gt: GroundTruth, q, qd, tau, qdd, dtype=None, impl: str = "reference"):
    """(qacc (N, nv), M (N, nv, nv), inverse (N, nv)) by the toolkit through ``impl``."""
    dt, _, dyn = _toolkit_functions(gt, None if dtype is None else str(jnp.dtype(dtype)), impl)
    return dyn(*(jnp.asarray(x, dt) for x in _states(gt, q, qd, tau, qdd)))


# -- Crocoddyl -------------------------------------------------------------------------------
def pinocchio_state(model, pin_model, x) -> np.ndarray:
    """Pinocchio's state (q_pin, v_pin) (pin nq + nv,) of ``model``'s x = (q, q̇) (nq + nv,):
    (cos, sin) for continuous joints, quaternions (x, y, z, w), velocities reordered
    (`models.pinocchio_configuration`, `models.pinocchio_indices`)."""
    x = np.asarray(x, np.float64)
    if x.shape != (model.nq + model.nv,):
        raise ValueError(f"x must have shape ({model.nq + model.nv},) (q, qd), got {x.shape}")
    _, _, iv = pinocchio_indices(model, pin_model)
    v = np.zeros(pin_model.nv)
    v[iv] = x[model.nq:]
    return np.concatenate([pinocchio_configuration(model, pin_model, x[:model.nq]), v])


def state_from_pinocchio(model, pin_model, xp) -> np.ndarray:
    """The inverse of `pinocchio_state`: ``model``'s x (nq + nv,) from Pinocchio's
    (q_pin, v_pin) (continuous joints' angle atan2(sin, cos))."""
    xp = np.asarray(xp, np.float64)
    if xp.shape != (pin_model.nq + pin_model.nv,):
        raise ValueError(f"xp must have shape ({pin_model.nq + pin_model.nv},), got {xp.shape}")
    idx_q, nq_j, iv = pinocchio_indices(model, pin_model)
    q = np.zeros(model.nq)
    for (_, kind, _, qs), iq, n in zip(model.topology.joint_units, idx_q, nq_j):
        y = xp[iq:iq + n]
        q[qs] = (np.concatenate([y[:-4], y[-1:], y[-4:-1]]) if kind in MULTI_DOF  # xyzw → wxyz
                 else np.arctan2(y[1], y[0]) if n == 2 else y[0])
    return np.concatenate([q, xp[pin_model.nq:][iv]])


def crocoddyl_reach(model, pin_model, *, frame: str, x0, target, weights: dict, horizon: int,
                    dt: float):
    """Crocoddyl's ``arm_manipulation_fwddyn`` problem (a ``crocoddyl.ShootingProblem``) on
    the Pinocchio model of ``model``'s URDF: running w_p·½‖log6(G_t⁻¹G)‖² + w_x·½‖x ⊖ x0‖² +
    w_u·½‖u‖² (``weights`` placement, state, control) with ``IntegratedActionModelEuler``
    (×dt), terminal w_T·½‖log6(…)‖² (``weights["terminal"]``); x0 (2·nv,) in ``model``'s
    coordinates, target (3,) the frame's position (identity rotation). Needs
    ``pip install crocoddyl==3.2.1 pin==4.0.0`` (Pinocchio 4.1 segfaults it); raises
    ImportError without it."""
    import crocoddyl
    import pinocchio as pin

    x0p = pinocchio_state(model, pin_model, x0)
    state = crocoddyl.StateMultibody(pin_model)
    actuation = crocoddyl.ActuationModelFull(state)
    place = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelFramePlacement(
        state, pin_model.getFrameId(frame), pin.SE3(np.eye(3), np.asarray(target, float)),
        state.nv))
    run, term = crocoddyl.CostModelSum(state), crocoddyl.CostModelSum(state)
    run.addCost("gripperPose", place, weights["placement"])
    run.addCost("xReg", crocoddyl.CostModelResidual(
        state, crocoddyl.ResidualModelState(state, x0p, state.nv)), weights["state"])
    run.addCost("uReg", crocoddyl.CostModelResidual(
        state, crocoddyl.ResidualModelControl(state, state.nv)), weights["control"])
    term.addCost("gripperPose", place, weights["terminal"])
    dam = lambda costs: crocoddyl.DifferentialActionModelFreeFwdDynamics(  # noqa: E731
        state, actuation, costs)
    return crocoddyl.ShootingProblem(
        x0p, [crocoddyl.IntegratedActionModelEuler(dam(run), dt)] * int(horizon),
        crocoddyl.IntegratedActionModelEuler(dam(term), 0.0))


# -- MuJoCo C --------------------------------------------------------------------------------
def mujoco_rollouts(gt: GroundTruth, q0, qd0, tau, nthread: int | None = None,
                    ulp_noise_seed: int | None = None):
    """MuJoCo C ``mj_step`` rollouts via ``mujoco.rollout`` on ``nthread`` threads (default:
    all cores): (q, qd) (B, T+1, nv) float64. ``ulp_noise_seed``: after every step each
    qpos and qvel moves by one ulp up or down (seeded random signs), a model of the
    rounding differences another implementation of the same step accumulates."""
    _one_dof_only(gt, "mujoco_rollouts")
    q0, qd0, tau = _batch_inputs(gt, q0, qd0, tau)
    m, idx = gt.mj_model, gt.dof_index
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    nstate = mujoco.mj_stateSize(m, spec)
    qpos_at = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME)
    qvel_at = qpos_at + m.nq
    data = mujoco.MjData(m)
    state0 = np.empty((q0.shape[0], nstate))
    for b in range(q0.shape[0]):
        mujoco.mj_resetData(m, data)
        data.qpos[idx], data.qvel[idx] = q0[b], qd0[b]
        mujoco.mj_getState(m, data, state0[b], spec)
    control = np.zeros(tau.shape[:2] + (m.nv,))
    control[..., idx] = tau
    nthread = nthread or os.cpu_count() or 1
    datas = [mujoco.MjData(m) for _ in range(nthread)]
    roll = functools.partial(mj_rollout_module.rollout, m, datas,
                             control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED)
    if ulp_noise_seed is None:
        state, _ = roll(state0, control)
    else:
        rng, qv = np.random.default_rng(ulp_noise_seed), slice(qpos_at, qvel_at + m.nv)
        state, s = np.empty(control.shape[:2] + (nstate,)), state0
        for k in range(control.shape[1]):
            s = roll(s, control[:, k:k + 1])[0][:, 0].copy()
            up = rng.integers(0, 2, s[:, qv].shape).astype(bool)
            s[:, qv] = np.nextafter(s[:, qv], np.where(up, np.inf, -np.inf))
            state[:, k] = s
    q = np.concatenate([q0[:, None], state[..., qpos_at:qpos_at + m.nq][..., idx]], axis=1)
    qd = np.concatenate([qd0[:, None], state[..., qvel_at:qvel_at + m.nv][..., idx]], axis=1)
    return q, qd


# -- Pinocchio and MuJoCo C at given states --------------------------------------------------
def _peer_states(model, q, qd, qdd, tau):
    xs = [np.atleast_2d(np.asarray(y, np.float64)) for y in (q, qd, qdd, tau)]
    if (xs[0].ndim != 2 or xs[0].shape[1] != model.nq
            or any(x.shape != (xs[0].shape[0], model.nv) for x in xs[1:])):
        raise ValueError(f"q must have shape (N, {model.nq}) and qd, qdd, tau (N, {model.nv}), "
                         f"got {[x.shape for x in xs]}")
    return xs


def pinocchio_dynamics(model, pin_model, *, q, qd, qdd, tau) -> dict[str, np.ndarray]:
    """Pinocchio's ``rnea`` at (q, qd, qdd), ``crba`` (N, nv, nv, symmetrised) and ``aba``
    at (q, qd, tau), q (N, nq), the others (N, nv), in ``model``'s joint order and
    coordinates (keys ``rnea``, ``mass_matrix``, ``forward_dynamics``), float64. Free and
    spherical joints: q through ``robots.pinocchio_configuration`` (quaternions x, y, z, w);
    Pinocchio's free-flyer and spherical v, a and τ are the toolkit's (body frame)."""
    import pinocchio as pin

    data = pin_model.createData()
    _, _, iv = pinocchio_indices(model, pin_model)
    out: dict[str, list] = {"rnea": [], "mass_matrix": [], "forward_dynamics": []}
    for x, v, a, t in zip(*_peer_states(model, q, qd, qdd, tau)):
        pq = pinocchio_configuration(model, pin_model, x)
        pv, pa, pt = (np.zeros(pin_model.nv) for _ in range(3))
        pv[iv], pa[iv], pt[iv] = v, a, t
        out["rnea"].append(pin.rnea(pin_model, data, pq, pv, pa)[iv])
        M = pin.crba(pin_model, data, pq)
        out["mass_matrix"].append((np.triu(M) + np.triu(M, 1).T)[np.ix_(iv, iv)])
        out["forward_dynamics"].append(pin.aba(pin_model, data, pq, pv, pt)[iv])
    return {k: np.asarray(v) for k, v in out.items()}


def _quat_matrix(wxyz) -> np.ndarray:
    w, x, y, z = np.asarray(wxyz, np.float64) / np.linalg.norm(wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _to_mujoco_batch(model, q, v, a, tau):
    """``configuration.to_mujoco`` over a batch, in float64: (qpos, qvel, qacc, qfrc)."""
    with jax.enable_x64(True):
        out = jax.vmap(lambda *xs: configuration.to_mujoco(model, *xs))(
            *(jnp.asarray(x, jnp.float64) for x in (q, v, a, tau)))
        return tuple(np.asarray(out[k], np.float64) for k in ("qpos", "qvel", "qacc", "qfrc"))


def mujoco_dynamics(model, mj_model, *, q, qd, qdd, tau) -> dict[str, np.ndarray]:
    """MuJoCo C's ``mj_inverse`` force at (q, qd, qdd), ``mj_fullM`` and ``mj_forward``'s
    qacc with ``qfrc_applied = tau``, q (N, nq), the others (N, nv), in ``model``'s joint
    order and coordinates (keys as `pinocchio_dynamics`), float64. Pass a model made
    ``rigid_body_only`` (a `GroundTruth`'s ``mj_model`` is) to compare rigid-body dynamics.

    Free joints (``configuration.to_mujoco``/``from_mujoco``): MuJoCo's velocity is
    qvel = T v with T = blockdiag(R, I₃) per free joint (R its world rotation: world-frame
    linear velocity, body-frame angular), identity elsewhere. The kinetic energy
    ½ qvelᵀ M_mj qvel = ½ vᵀ (Tᵀ M_mj T) v gives M = Tᵀ M_mj T; the power τ·v = qfrc·qvel
    gives τ = Tᵀ qfrc (``from_mujoco(qfrc=...)``) for the inverse dynamics and the applied
    force qfrc = T⁻ᵀ τ = T τ (``to_mujoco(tau=...)``); accelerations map with the
    derivative of T (qacc = T a + Ṫ v, ``to_mujoco``/``from_mujoco`` with qvel)."""
    data = mujoco.MjData(mj_model)
    di = mujoco_dof_index(model, mj_model)
    qi = mujoco_qpos_index(model, mj_model)
    xs = _peer_states(model, q, qd, qdd, tau)
    multi = bool(model.topology.multi_dof)
    free = [(vs.start, qs.start) for _, kind, vs, qs in model.topology.joint_units
            if kind == "free"]
    if multi:
        qpos, qvel, qacc, qfrc = _to_mujoco_batch(model, *xs)
    else:
        qpos, qvel, qacc, qfrc = xs
    out: dict[str, list] = {"rnea": [], "mass_matrix": [], "forward_dynamics": []}
    M = np.zeros((mj_model.nv, mj_model.nv))
    for x, v, a, t in zip(qpos, qvel, qacc, qfrc):
        data.qpos[:], data.qvel[:], data.qacc[:], data.qfrc_applied[:] = 0.0, 0.0, 0.0, 0.0
        data.qpos[qi], data.qvel[di], data.qacc[di] = x, v, a
        mujoco.mj_inverse(mj_model, data)
        out["rnea"].append(data.qfrc_inverse[di].copy())
        mujoco.mj_fullM(mj_model, data, M)
        Mk = M[np.ix_(di, di)].copy()
        if free:
            T = np.eye(model.nv)
            for iv, iq in free:  # R from MuJoCo's qpos quaternion (world rotation)
                T[iv:iv + 3, iv:iv + 3] = _quat_matrix(x[iq + 3:iq + 7])
            Mk = T.T @ Mk @ T
        out["mass_matrix"].append(Mk)
        data.qfrc_applied[di] = t
        mujoco.mj_forward(mj_model, data)
        out["forward_dynamics"].append(data.qacc[di].copy())
    res = {k: np.asarray(v) for k, v in out.items()}
    if multi:
        with jax.enable_x64(True):
            back = jax.vmap(lambda x, v, a, f: configuration.from_mujoco(
                model, x, qvel=v, qacc=a, qfrc=f))(
                *(jnp.asarray(y, jnp.float64) for y in (qpos, qvel, res["forward_dynamics"],
                                                         res["rnea"])))
            res["rnea"] = np.asarray(back["tau"], np.float64)
            res["forward_dynamics"] = np.asarray(back["a"], np.float64)
    return res


# -- MJX -------------------------------------------------------------------------------------
def mjx_precision(dtype: str):
    """Context in which MJX runs in ``dtype``: ``"float64"`` (requires ``jax_enable_x64``;
    a no-op) or ``"float32"`` (x64 off: MJX's float32 mode). Enter it once around
    ``put_mjx_model`` and every call that uses the model (nesting is cheap). float32 is
    IEEE float32 throughout: products at ``jax.default_matmul_precision("highest")`` (on a
    GPU a float32 dot is TF32 otherwise, and 4 of 1024 Panda rollouts went non-finite that
    way on an H100, none at "highest"; README)."""
    if dtype not in MJX_DTYPES:
        raise ValueError(f"MJX dtype must be one of {MJX_DTYPES}, got {dtype!r}")
    if dtype == "float64":
        if not jax.config.jax_enable_x64:
            raise ValueError("MJX in float64 needs jax_enable_x64 (jax.config.update("
                             "'jax_enable_x64', True) before creating arrays)")
        return contextlib.nullcontext()
    return _float32_mode()


_FLOAT32_DEPTH = [0]


@contextlib.contextmanager
def _float32_mode():
    """x64 off. JAX caches compiled helpers (e.g. ``jnp.tril``, which MJX's RK4 calls on a
    NumPy constant) without the x64 flag in the key, so a function compiled in one mode is
    reused in the other and fails to lower: the outermost entry and exit clear the caches."""
    outer = _FLOAT32_DEPTH[0] == 0 and jax.config.jax_enable_x64
    if outer:
        jax.clear_caches()
    _FLOAT32_DEPTH[0] += 1
    try:
        with jax.enable_x64(False), jax.default_matmul_precision("highest"):
            yield
    finally:
        _FLOAT32_DEPTH[0] -= 1
        if outer:
            jax.clear_caches()


def _mjx_data(mx, idx, q, qd):
    d = mjx.make_data(mx)
    return d.replace(qpos=d.qpos.at[idx].set(q), qvel=d.qvel.at[idx].set(qd))


def mjx_trajectory(mx, idx, q0, qd0, tau):
    """MJX's single rollout as a differentiable JAX function: ``(q, qd)`` (T+1, nv) from
    (nv,), (nv,), (T, nv) in toolkit order; ``mx = mjx.put_model(gt.mj_model)``,
    ``idx = gt.dof_index``."""
    def step(d, tau_k):
        d = mjx.step(mx, d.replace(qfrc_applied=d.qfrc_applied.at[idx].set(tau_k)))
        return d, (d.qpos[idx], d.qvel[idx])

    _, (q, qd) = jax.lax.scan(step, _mjx_data(mx, idx, q0, qd0), tau)
    return jnp.concatenate([q0[None], q]), jnp.concatenate([qd0[None], qd])


BATCHING = ("auto", "vmap", "map")


def _batching(batching: str) -> str:
    if batching not in BATCHING:
        raise ValueError(f"batching must be one of {BATCHING}, got {batching!r}")
    if batching == "auto":
        return "map" if jax.default_backend() == "cpu" else "vmap"
    return batching


@functools.lru_cache(maxsize=16)
def _mjx_batch(gt: GroundTruth, dtype: str, batching: str):
    """Jitted batched MJX rollout of ``gt`` (cached per model, precision and batching). The
    MJX model is a closed-over constant: passed as a traced argument, MJX's step runs
    several times slower on CPU (its index arrays become dynamic gathers)."""
    mx = mjx.put_model(gt.mj_model)
    idx = np.asarray(gt.dof_index)

    def one(a, b, c):
        return mjx_trajectory(mx, idx, a, b, c)

    if batching == "vmap":
        return jax.jit(jax.vmap(one))
    return jax.jit(lambda a, b, c: jax.lax.map(lambda x: one(*x), (a, b, c)))


def put_mjx_model(gt: GroundTruth, dtype: str = "float64"):
    """``mjx.put_model(gt.mj_model)`` in ``dtype``; use it inside ``mjx_precision(dtype)``."""
    with mjx_precision(dtype):
        return mjx.put_model(gt.mj_model)


def mjx_rollouts(gt: GroundTruth, q0, qd0, tau, dtype: str = "float64", batching: str = "auto"):
    """MJX rollouts (q, qd) (B, T+1, nv) in ``dtype`` ("float32" or "float64") as NumPy.

    ``batching``: ``"vmap"`` (one vectorised scan: the way to use an accelerator), ``"map"``
    (``lax.map``, one rollout after the other) or ``"auto"``: map on CPU, vmap elsewhere.
    On CPU, MJX's vmapped step can cost far more than B single steps (measured for the
    Panda: 7× the time of B = 1 at B = 2), so one at a time is faster there."""
    _one_dof_only(gt, "mjx_rollouts")
    q0, qd0, tau = _batch_inputs(gt, q0, qd0, tau)
    with mjx_precision(dtype):
        fn = _mjx_batch(gt, dtype, _batching(batching))
        q, qd = fn(*(jnp.asarray(x) for x in (q0, qd0, tau)))
        return np.asarray(q), np.asarray(qd)


@functools.lru_cache(maxsize=16)
def _mjx_dyn(gt: GroundTruth, dtype: str):
    mx = mjx.put_model(gt.mj_model)
    idx = np.asarray(gt.dof_index)

    def one(q, qd, tau, qdd):
        d = _mjx_data(mx, idx, q, qd)
        d = mjx.forward(mx, d.replace(qfrc_applied=d.qfrc_applied.at[idx].set(tau)))
        mass = mjx.full_m(mx, d)[idx][:, idx]
        inv = mjx.inverse(mx, d.replace(qacc=d.qacc.at[idx].set(qdd)))
        return d.qacc[idx], mass, inv.qfrc_inverse[idx]

    if _batching("auto") == "vmap":
        return jax.jit(jax.vmap(one))
    return jax.jit(lambda *xs: jax.lax.map(lambda x: one(*x), xs))


def mjx_dynamics(gt: GroundTruth, q, qd, tau, qdd, dtype: str = "float64"):
    """(qacc, M, inverse) by MJX (``mjx.forward``, ``mjx.full_m``, ``mjx.inverse``),
    batched as ``mjx_rollouts(batching="auto")``."""
    _one_dof_only(gt, "mjx_dynamics")
    xs = _states(gt, q, qd, tau, qdd)
    with mjx_precision(dtype):
        out = _mjx_dyn(gt, dtype)(*(jnp.asarray(x) for x in xs))
        return tuple(np.asarray(o) for o in out)
