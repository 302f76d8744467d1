"""Studies that need no peer (energy drift against dt) and gradients through the rollouts
(toolkit reverse mode against central differences and against MJX)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.dynamics.energy import kinetic_energy, potential_energy
from lietorch_cartan.dynamics.rollout import rollout
from lietorch_cartan.groundtruth import peers
from lietorch_cartan.groundtruth.harness import GroundTruth


def energy_drift(gt: GroundTruth, q0, qd0, dts, horizon: float, integrator: str = "rk4") -> dict:
    """Unforced rollouts from (q0, qd0) (nv,) for each dt in ``dts`` over ``horizon`` s:
    the relative energy drift max_t |E(t) − E(0)| / |E(0)| per dt and the slope of
    log(drift) against log(dt) (the integrator's order: 4 for RK4). One scan length for
    all dt (the longest horizon needs ``horizon / min(dts)`` steps), so one compilation."""
    dts = np.asarray(dts, dtype=np.float64)
    steps = int(round(horizon / dts.min()))
    model, g = gt.model, jnp.asarray(gt.gravity)
    energy = jax.jit(jax.vmap(lambda q, qd: kinetic_energy(model, q, qd)
                              + potential_energy(model, q, g)))
    drift = []
    for dt in dts:
        q, qd = rollout(model, q0, qd0, jnp.zeros((steps, gt.nv)), dt, integrator, g)
        n = int(round(horizon / dt))
        e = np.asarray(energy(q[: n + 1], qd[: n + 1]))
        drift.append(float(np.max(np.abs(e - e[0])) / abs(e[0])))
    slope = float(np.polyfit(np.log(dts), np.log(drift), 1)[0])
    return {"dts": dts.tolist(), "drift": drift, "slope": slope, "integrator": integrator,
            "horizon": horizon}


def _central_differences(f, x, eps):
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = eps
        cols.append((np.asarray(f(x + e.reshape(x.shape))) - np.asarray(f(x - e.reshape(x.shape))))
                    / (2 * eps))
    return np.stack(cols, axis=-1)


def _rel(a, b) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def gradient_comparison(gt: GroundTruth, q0, qd0, tau, mjx_dtypes=("float64", "float32"),
                        fd_eps: float = 1e-6, fd_tau_entries: int = 8, seed: int = 0) -> dict:
    """Jacobians of the final state (q_T, q̇_T) (2nv,) w.r.t. q0, qd0 (nv,) and tau (T, nv):
    the toolkit's (reverse mode, float64) against central differences (all of q0, qd0; a
    random subset of ``fd_tau_entries`` torque entries) and against MJX's reverse mode in
    each of ``mjx_dtypes``. Returns max relative errors (max |ΔJ| / max |J|)."""
    q0, qd0, tau = (np.asarray(x, np.float64) for x in (q0, qd0, tau))

    def final_tk(a, b, c):
        q, qd = rollout(gt.model, a, b, c, gt.dt, gt.integrator, gt.gravity)
        return jnp.concatenate([q[-1], qd[-1]])

    jac = [np.asarray(j) for j in jax.jacrev(final_tk, argnums=(0, 1, 2))(q0, qd0, tau)]
    picks = np.random.default_rng(seed).choice(tau.size, min(fd_tau_entries, tau.size),
                                               replace=False)

    def of_tau(entries):
        t = tau.copy().reshape(-1)
        t[picks] = entries
        return final_tk(q0, qd0, t.reshape(tau.shape))

    fd = [_central_differences(lambda y: final_tk(y, qd0, tau), q0, fd_eps),
          _central_differences(lambda y: final_tk(q0, y, tau), qd0, fd_eps),
          _central_differences(of_tau, tau.reshape(-1)[picks], fd_eps)]
    jac_tau_picked = jac[2].reshape(2 * gt.nv, -1)[:, picks]
    out = {"robot": gt.name, "integrator": gt.integrator, "steps": int(tau.shape[0]),
           "fd_eps": fd_eps,
           "toolkit_vs_fd": {"q0": _rel(jac[0], fd[0]), "qd0": _rel(jac[1], fd[1]),
                             "tau": _rel(jac_tau_picked, fd[2])}}
    for dtype in mjx_dtypes:
        with peers.mjx_precision(dtype):
            mx = peers.put_mjx_model(gt, dtype)
            idx = np.asarray(gt.dof_index)

            @jax.jit
            def jac_mjx(a, b, c):
                def final(a, b, c):
                    q, qd = peers.mjx_trajectory(mx, idx, a, b, c)
                    return jnp.concatenate([q[-1], qd[-1]])
                return jax.jacrev(final, argnums=(0, 1, 2))(a, b, c)

            jm = [np.asarray(j) for j in jac_mjx(*(jnp.asarray(x) for x in (q0, qd0, tau)))]
        out[f"mjx_{dtype}_vs_toolkit"] = {"q0": _rel(jm[0], jac[0]), "qd0": _rel(jm[1], jac[1]),
                                          "tau": _rel(jm[2], jac[2])}
    return out
