"""Side-by-side rollouts and per-step errors: the toolkit against MuJoCo C and MJX.

``compare(gt, q0, qd0, tau)`` rolls the same batch out with every requested simulator
(``"toolkit_float64"``, ``"toolkit_float32"``, the fast path's ``"toolkit_fast_float64"``
and ``"toolkit_fast_float32"``, ``"mujoco_c"``, ``"mjx_float64"``,
``"mjx_float32"``, and ``"mujoco_c_ulp"``: MuJoCo C with q and q̇ moved by one ulp, up or
down, after every step, the rounding floor: how far float64 rounding alone drives two
implementations of these dynamics apart),
times each (first call: compile + run; second call: run), and reports against the
reference ``"mujoco_c"`` (MuJoCo C, float64):

* per step k (T+1,): max over the batch and the joints of |q − q_ref| and |q̇ − q̇_ref|;
* every ``dynamics_every`` steps (0 or None: never), at the reference's states (so that
  the dynamics, not the drift of the trajectories apart, is compared): forward
  accelerations q̈ (at the applied torques), mass matrices and inverse dynamics (at random
  q̈ of scale ``accel_scale``, normal with ``seed``): max abs error and max relative error
  (per sample ‖x − x_ref‖∞ / ‖x_ref‖∞) over the batch.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.dynamics.crba import gravity_torques, mass_matrix
from lietorch_cartan.groundtruth import peers
from lietorch_cartan.groundtruth.harness import GroundTruth

SIMULATORS = ("toolkit_float64", "toolkit_float32", "toolkit_fast_float64", "toolkit_fast_float32",
              "mujoco_c", "mujoco_c_ulp", "mjx_float64", "mjx_float32")
REFERENCE = "mujoco_c"
QUANTITIES = ("qacc", "mass_matrix", "inverse")


def random_inputs(gt: GroundTruth, batch: int, steps: int, seed: int = 0,
                  q_range: float = 1.0, prismatic_range: float = 0.04, qd_scale: float = 0.3,
                  accel_scale: float = 1.0):
    """Random (q0 (B, nv), qd0 (B, nv), tau (B, T, nv)), float64 NumPy: q0 uniform in
    ±``q_range`` (revolute) or [0, ``prismatic_range``] (prismatic), qd0 normal with scale
    ``qd_scale``; the torques hold the robot against gravity at q0 (``gravity_torques``)
    plus white noise scaled per joint by the diagonal of M(q0), so that it causes
    accelerations of order ``accel_scale`` on every joint, light or heavy."""
    rng = np.random.default_rng(seed)
    nv = gt.nv
    rotational = np.asarray(gt.model.topology.is_rotational)
    q0 = np.where(rotational, rng.uniform(-q_range, q_range, (batch, nv)),
                  rng.uniform(0.0, prismatic_range, (batch, nv)))
    qd0 = qd_scale * rng.standard_normal((batch, nv))
    model = gt.model.astype(jnp.float64)
    gravity = jnp.asarray(gt.gravity)

    @jax.jit
    @jax.vmap
    def hold_and_scale(q):
        return gravity_torques(model, q, gravity), jnp.diagonal(mass_matrix(model, q))

    hold, diag = (np.asarray(x) for x in hold_and_scale(q0))
    tau = hold[:, None, :] + accel_scale * diag[:, None, :] * rng.standard_normal(
        (batch, steps, nv))
    return q0, qd0, tau


def _block(x):
    return jax.block_until_ready(x) if isinstance(x, (jax.Array, tuple, list)) else x


def timed(fn: Callable, *args, repeat: bool = True):
    """(result, {"first_s", "run_s"}): wall times of a first call (for jitted functions:
    compile + run) and, if ``repeat``, of a second call (run only), results blocked on."""
    t0 = time.perf_counter()
    out = _block(fn(*args))
    first = time.perf_counter() - t0
    times = {"first_s": first, "run_s": first}
    if repeat:
        t0 = time.perf_counter()
        out = _block(fn(*args))
        times["run_s"] = time.perf_counter() - t0
    return out, times


def per_step_max(a, b) -> np.ndarray:
    """(T+1,): max over batch (axis 0) and trailing axes of |a − b|, a, b (B, T+1, ...)."""
    diff = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64))
    return diff.reshape(diff.shape[0], diff.shape[1], -1).max(axis=(0, 2))


def _errors(x, ref) -> dict:
    x, ref = np.asarray(x, np.float64), np.asarray(ref, np.float64)
    diff = np.abs(x - ref).reshape(len(x), -1).max(axis=1)
    scale = np.abs(ref).reshape(len(ref), -1).max(axis=1)
    return {"abs": float(diff.max()), "rel": float((diff / np.maximum(scale, 1e-300)).max())}


def _run(gt: GroundTruth, sim: str, q0, qd0, tau, nthread):
    if sim == "mujoco_c":
        return timed(peers.mujoco_rollouts, gt, q0, qd0, tau, nthread, repeat=False)
    if sim == "mujoco_c_ulp":
        noisy = lambda *a: peers.mujoco_rollouts(*a, ulp_noise_seed=0)  # noqa: E731
        return timed(noisy, gt, q0, qd0, tau, nthread, repeat=False)
    if sim.startswith("toolkit_"):
        dtype, impl = _toolkit(sim)
        return timed(lambda: tuple(np.asarray(x) for x in
                                   peers.toolkit_rollouts(gt, q0, qd0, tau, dtype, impl)))
    if sim.startswith("mjx_"):
        dtype = sim.split("_")[1]
        with peers.mjx_precision(dtype):  # one precision switch around compile and run
            return timed(peers.mjx_rollouts, gt, q0, qd0, tau, dtype)
    raise ValueError(f"unknown simulator {sim!r}; choose from {SIMULATORS}")


def _toolkit(sim: str) -> tuple[str, str]:
    """(dtype, impl) of a toolkit simulator: ``toolkit_<dtype>`` runs the reference
    recursion, ``toolkit_fast_<dtype>`` the kernels (``impl="auto"``)."""
    return sim.rsplit("_", 1)[1], "auto" if sim.startswith("toolkit_fast_") else "reference"


def _dynamics(gt: GroundTruth, sim: str, states):
    if sim.startswith("toolkit_"):
        dtype, impl = _toolkit(sim)
        return tuple(np.asarray(x) for x in peers.toolkit_dynamics(gt, *states, dtype, impl))
    return peers.mjx_dynamics(gt, *states, dtype=sim.split("_")[1])


def compare(gt: GroundTruth, q0, qd0, tau, simulators: Sequence[str] = SIMULATORS,
            dynamics_every: int = 100, nthread: int | None = None, accel_scale: float = 1.0,
            seed: int = 0, progress: Callable[[str], None] | None = None) -> dict:
    """Roll (q0, qd0, tau) out with every simulator and compare with MuJoCo C (module
    docstring). Returns a JSON-ready dict: ``meta``, ``times`` {sim: {first_s, run_s}},
    ``t`` (T+1,) times, ``q_err``/``qd_err`` {sim: (T+1,) list}, ``final`` {sim: {q, qd}}
    (max error at the last step), ``dynamics`` {quantity: {sim: {abs, rel}}} and
    ``dynamics_steps``."""
    unknown = sorted(set(simulators) - set(SIMULATORS))
    if unknown:
        raise ValueError(f"unknown simulator(s) {unknown}; choose from {SIMULATORS}")
    sims = [REFERENCE] + [s for s in simulators if s != REFERENCE]
    say = progress or (lambda _msg: None)
    traj, times = {}, {}
    for sim in sims:
        say(f"{gt.name}: {sim} rollouts")
        traj[sim], times[sim] = _run(gt, sim, q0, qd0, tau, nthread)
    q_ref, qd_ref = traj[REFERENCE]
    steps = tau.shape[1]
    ks = (np.arange(0, steps, max(1, min(int(dynamics_every), steps))) if dynamics_every
          else np.zeros(0, int))
    dyn = {name: {} for name in QUANTITIES}
    if ks.size:
        q_s, qd_s = q_ref[:, ks].reshape(-1, gt.nv), qd_ref[:, ks].reshape(-1, gt.nv)
        tau_s = np.asarray(tau)[:, ks].reshape(-1, gt.nv)
        say(f"{gt.name}: dynamics at {len(q_s)} states")
        qdd_s = accel_scale * np.random.default_rng(seed).standard_normal(q_s.shape)
        states = (q_s, qd_s, tau_s, qdd_s)
        mj = peers.mujoco_dynamics(gt.model, gt.mj_model, q=q_s, qd=qd_s, qdd=qdd_s, tau=tau_s)
        ref_dyn = (mj["forward_dynamics"], mj["mass_matrix"], mj["rnea"])  # QUANTITIES' order
        for sim in sims[1:]:
            if sim == "mujoco_c_ulp":  # same dynamics as the reference
                continue
            for name, x, ref in zip(QUANTITIES, _dynamics(gt, sim, states), ref_dyn):
                dyn[name][sim] = _errors(x, ref)
    bad = {s: nonfinite_samples(*traj[s], q0, qd0) for s in sims}
    keep = ~np.isin(np.arange(q0.shape[0]), [b for r in bad.values() for b in r["samples"]])
    if not keep.any():
        raise ValueError(f"{gt.name}: every sample's trajectory is non-finite in some "
                         f"simulator: {[s for s in sims if bad[s]['count']]}")
    # errors over the samples every simulator kept finite; the others are reported, not folded in
    q_err = {s: per_step_max(traj[s][0][keep], q_ref[keep]) for s in sims[1:]}
    qd_err = {s: per_step_max(traj[s][1][keep], qd_ref[keep]) for s in sims[1:]}
    return {
        "meta": {"robot": gt.name, "nv": gt.nv, "batch": int(q0.shape[0]), "steps": steps,
                 "dt": gt.dt, "integrator": gt.integrator, "gravity": list(gt.gravity),
                 "device": str(jax.devices()[0]), "switched_off": list(gt.switched_off),
                 "nthread_mujoco": nthread},
        "times": times,
        "t": (gt.dt * np.arange(steps + 1)).tolist(),
        "q_err": {s: v.tolist() for s, v in q_err.items()},
        "qd_err": {s: v.tolist() for s, v in qd_err.items()},
        "final": {s: {"q": float(q_err[s][-1]), "qd": float(qd_err[s][-1]),
                      "q_max": float(q_err[s].max())} for s in sims[1:]},
        "dynamics": dyn,
        "dynamics_steps": ks.tolist(),
        "nonfinite": {s: r for s, r in bad.items() if r["count"]},
    }


def nonfinite_samples(q, qd, q0, qd0, show: int = 5) -> dict:
    """The samples of trajectories q, qd (B, T+1, nv) with a non-finite value: ``count``,
    their indices ``samples``, and for the first ``show`` of them the first bad step and the
    initial state (``q0``, ``qd0`` (B, nv)) that reproduces it."""
    finite = np.isfinite(np.asarray(q)).all(axis=2) & np.isfinite(np.asarray(qd)).all(axis=2)
    idx = np.flatnonzero(~finite.all(axis=1))
    first = [{"sample": int(b), "step": int(np.argmin(finite[b])),
              "q0": np.asarray(q0[b]).tolist(), "qd0": np.asarray(qd0[b]).tolist()}
             for b in idx[:show]]
    return {"count": int(idx.size), "samples": idx.tolist(), "first": first}


def summary_table(results: Sequence[dict]) -> str:
    """Markdown table of a list of ``compare`` results: per robot and simulator, the error
    in q and q̇ at the last step, the worst relative error of q̈, M and inverse dynamics, and
    the run time (and its ratio to MuJoCo C's)."""
    head = ("| robot | integrator | batch × steps | simulator | non-finite samples | q err (final) "
            "| q̇ err (final) | q̈ rel | M rel | ID rel | run s | × MuJoCo C |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n")
    rows = []
    for r in results:
        m = r["meta"]
        ref_t = r["times"][REFERENCE]["run_s"]
        rows.append(f"| {m['robot']} | {m['integrator']} | {m['batch']} × {m['steps']} | "
                    f"{REFERENCE} (reference) | {nonfinite_summary(r, REFERENCE)} | – | – | – | – | – | "
                    f"{ref_t:.3g} | 1 |")
        for sim, fin in r["final"].items():
            rel = [f"{r['dynamics'][k][sim]['rel']:.1e}" if sim in r["dynamics"][k] else "–"
                   for k in QUANTITIES]
            t = r["times"][sim]["run_s"]
            rows.append(f"| {m['robot']} | {m['integrator']} | {m['batch']} × {m['steps']} | "
                        f"{sim} | {nonfinite_summary(r, sim)} | {fin['q']:.2e} | {fin['qd']:.2e} | "
                        f"{' | '.join(rel)} | "
                        f"{t:.3g} | {t / ref_t:.3g} |")
    return head + "\n".join(rows) + "\n"


def nonfinite_summary(result: dict, sim: str) -> str:
    """"0", or "k (first: sample b at step s)" for a simulator's non-finite trajectories."""
    r = result.get("nonfinite", {}).get(sim)
    if not r:
        return "0"
    f = r["first"][0]
    return f"**{r['count']}** (first: sample {f['sample']} at step {f['step']})"


def plot_errors(results: Sequence[dict], path, quantity: str = "q_err") -> None:
    """One panel per result: ``quantity`` ("q_err" or "qd_err") against time, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False)
    for ax, r in zip(axes[0], results):
        t = np.asarray(r["t"])
        for k, (sim, err) in enumerate(r[quantity].items()):  # exact zeros drawn at 1e-17
            ax.semilogy(t[1:], np.maximum(np.asarray(err)[1:], 1e-17), label=sim,
                        linestyle=("-", "--", ":", "-.")[k % 4])
        m = r["meta"]
        ax.set_title(f"{m['robot']} ({m['integrator']}, B={m['batch']})", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel(("max |q − q_MuJoCo|" if quantity == "q_err"
                           else "max |q̇ − q̇_MuJoCo|"))
    for ax in axes[0]:  # every panel names its own curves (the simulators differ per result)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
