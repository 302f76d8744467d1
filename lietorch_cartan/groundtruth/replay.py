"""Plans played back in the simulators: optimised torques stepped by MuJoCo C and MJX.

A plan is T torques ``u`` (T, nv) from the state ``x0`` = (q, q̇) (2·nv,), each held over one
step of length ``dt_plan``; a trajectory optimiser (``optim.solve``) also returns its states
``x_plan`` (T+1, 2·nv) and feedback gains ``K`` (T, nv, 2·nv). ``replay`` steps the
simulator at ``gt.dt`` = dt_plan / ``substeps`` with the torque

* open loop: u(t) = u_k on [t_k, t_{k+1});
* with feedback: u(t) = u_k − K_k (x(t_k) − x̄_k) on [t_k, t_{k+1}) (the optimiser's law
  u = u* − K (x̂ − x*), evaluated at the plan's rate and held, as discrete-time gains are
  designed for; x − x̄ is the plain difference, continuous joints are not wrapped).

With ``substeps=1`` and the plan's integrator the simulator reproduces the plan to rounding.
With a finer step the gap to the plan measures the plan's time discretisation; the gains of a
reach drive the task (the cost to go), not the distance to the plan's states, so compare the
task error too.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from lietorch_cartan.groundtruth.harness import GroundTruth
from lietorch_cartan.groundtruth.peers import (_mjx_data, _one_dof_only, mjx_precision,
                                               put_mjx_model)

REPLAY_SIMULATORS = ("mujoco_c", "mjx_float64", "mjx_float32")


def _plan_inputs(gt: GroundTruth, x0, u, K, x_plan, substeps):
    nv = gt.nv
    x0, u = np.asarray(x0, np.float64), np.asarray(u, np.float64)
    if x0.shape != (2 * nv,):
        raise ValueError(f"replay: x0 must have shape ({2 * nv},), got {x0.shape}")
    if u.ndim != 2 or u.shape[1] != nv:
        raise ValueError(f"replay: u must have shape (T, {nv}), got {u.shape}")
    T = u.shape[0]
    if (K is None) != (x_plan is None):
        raise ValueError("replay: feedback needs both K and x_plan (or neither)")
    if K is not None:
        K, x_plan = np.asarray(K, np.float64), np.asarray(x_plan, np.float64)
        if K.shape != (T, nv, 2 * nv) or x_plan.shape != (T + 1, 2 * nv):
            raise ValueError(f"replay: K must have shape ({T}, {nv}, {2 * nv}) and x_plan "
                             f"({T + 1}, {2 * nv}), got {K.shape}, {x_plan.shape}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"replay: substeps must be a positive integer, got {substeps!r}")
    for name, a in (("x0", x0), ("u", u), ("K", K), ("x_plan", x_plan)):
        if a is not None and not np.isfinite(a).all():
            raise ValueError(f"replay: {name} has non-finite values")
    return x0, u, K, x_plan, int(substeps)


def _mujoco_c(gt: GroundTruth, x0, u, K, x_plan, substeps):
    m, idx, nv = gt.mj_model, gt.dof_index, gt.nv
    d = mujoco.MjData(m)
    d.qpos[idx], d.qvel[idx] = x0[:nv], x0[nv:]
    xs = np.empty((u.shape[0] + 1, 2 * nv))
    xs[0] = x0
    for k in range(u.shape[0]):
        d.qfrc_applied[idx] = u[k] - K[k] @ (xs[k] - x_plan[k])
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        xs[k + 1, :nv], xs[k + 1, nv:] = d.qpos[idx], d.qvel[idx]
    return xs


@functools.lru_cache(maxsize=16)
def _mjx_replay(gt: GroundTruth, dtype: str, substeps: int):
    """Jitted MJX replay (x0, u, K, x̄) → x (T, 2·nv), cached per model, dtype and substeps;
    call it inside ``mjx_precision(dtype)``."""
    idx = np.asarray(gt.dof_index)
    nv = gt.nv
    mx = put_mjx_model(gt, dtype)
    state = lambda d: jnp.concatenate([d.qpos[idx], d.qvel[idx]])  # noqa: E731

    def plan_step(d, ref):
        u, K, xbar = ref
        d = d.replace(qfrc_applied=d.qfrc_applied.at[idx].set(u - K @ (state(d) - xbar)))
        d = jax.lax.fori_loop(0, substeps, lambda _, d: mjx.step(mx, d), d)
        return d, state(d)

    @jax.jit
    def run(x0, u, K, xbar):
        return jax.lax.scan(plan_step, _mjx_data(mx, idx, x0[:nv], x0[nv:]), (u, K, xbar))[1]

    return run


def _mjx(gt: GroundTruth, x0, u, K, x_plan, substeps, dtype: str):
    with mjx_precision(dtype):
        xs = _mjx_replay(gt, dtype, substeps)(*(jnp.asarray(a) for a in (x0, u, K, x_plan[:-1])))
        return np.concatenate([x0[None], np.asarray(xs, np.float64)])


def replay(gt: GroundTruth, x0, u, *, K=None, x_plan=None, substeps: int = 1,
           simulator: str = "mujoco_c") -> np.ndarray:
    """The plan ``u`` (T, nv) played from ``x0`` (2·nv,) in ``simulator`` (one of
    ``REPLAY_SIMULATORS``), open loop or with the feedback ``K`` (T, nv, 2·nv) around
    ``x_plan`` (T+1, 2·nv) (module docstring), ``substeps`` simulator steps of ``gt.dt`` per
    plan step (``gt`` built with dt = dt_plan / substeps and the plan's integrator). Returns the simulated states at the plan's nodes, x (T+1, 2·nv) float64."""
    _one_dof_only(gt, "replay")
    if simulator not in REPLAY_SIMULATORS:
        raise ValueError(f"replay: simulator must be one of {REPLAY_SIMULATORS}, "
                         f"got {simulator!r}")
    x0, u, K, x_plan, substeps = _plan_inputs(gt, x0, u, K, x_plan, substeps)
    if K is None:  # open loop: the law with zero gains
        K, x_plan = np.zeros(u.shape + (2 * gt.nv,)), np.zeros((u.shape[0] + 1, 2 * gt.nv))
    if simulator == "mujoco_c":
        return _mujoco_c(gt, x0, u, K, x_plan, substeps)
    return _mjx(gt, x0, u, K, x_plan, substeps, simulator.removeprefix("mjx_"))
