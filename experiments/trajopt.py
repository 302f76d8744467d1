"""Reaching by trajectory optimisation: the toolkit's box-DDP against Crocoddyl's FDDP on
Crocoddyl's ``arm_manipulation_fwddyn`` problem, then a batch of random targets, then the
optimised torques played open loop in MuJoCo C; on the nominal target also the toolkit's
direct single shooting with optax (``optim.solve_direct``: L-BFGS / Adam on spline knots,
the variants of the config's ``direct`` section) from the same start, and (with
``compare_efforts: true``) the reach with its effort term ½‖τ‖², ½‖q̈‖² or ½‖V̇‖² (the end
effector's spatial acceleration), and the end effector tracking the stationary-acceleration
curve from its start pose to the target (``curves.solve_bvp`` at rest at both ends over the
horizon, sampled by ``optim.stationary_curve_path``) with ½‖τ‖², each solution measured in
every effort, in the end effector's covariant jerk and in its distance to that curve (a
table and a plot); with a ``constrained`` section, the
nominal reach under the URDF's joint velocity limits and effort box by
``optim.solve_constrained`` (residuals and multipliers in the table).

Usage: python experiments/trajopt.py [configs/trajopt_cpu.yaml] [--quick]

The problem (Crocoddyl's example, per robot of the config): x = (q, q̇) from the SRDF
reference configuration at rest, T steps of dt with semi-implicit Euler (Crocoddyl's
``IntegratedActionModelEuler``: v⁺ = v + dt·a, q⁺ = q ⊕ dt·v⁺, running cost ×dt), running
cost w_p·½‖log(G_target⁻¹G_frame)‖² + w_x·½‖x − x0‖² + w_u·½‖u‖², terminal w_T·½‖log(…)‖².
Both solvers start from the same feasible guess: the gravity torques at q0 (which hold x0
still), and from Crocoddyl's default guess (every state the neutral configuration at rest,
x̄₀ included, zero torques: an infeasible start, solved by the toolkit's multiple shooting,
``optim.solve(..., x_init=...)``). Crocoddyl (``pip install crocoddyl==3.2.1 pin==4.0.0``)
is optional: without it only the toolkit's numbers are written. As a check of the problem
definition Crocoddyl also evaluates the toolkit's solution (cost and rollout).

Writes ``trajopt.json`` and ``trajopt.md`` into ``out_dir``. Timings: wall clock, after a
compile call; one solve = median of ``repeats``; the batch = one call of
``optim.solve_batch`` for the toolkit (on the CPU its problems one at a time in a thread per
core, the config's ``workers``, default all; on a GPU one vmapped call, or with the config's
``narrow: true`` rounds narrowed to the problems still running) and sequential solves for
Crocoddyl.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import platform
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from lietorch_cartan import curves  # noqa: E402
from lietorch_cartan import groundtruth as G  # noqa: E402
from lietorch_cartan import optim  # noqa: E402
from lietorch_cartan.dynamics import forward_dynamics_derivatives, gravity_torques  # noqa: E402
from lietorch_cartan.optim.batch import available_cpus  # noqa: E402
from lietorch_cartan.groups import SE3, SO3  # noqa: E402
from lietorch_cartan.kinematics import frame_pose  # noqa: E402
from lietorch_cartan import models  # noqa: E402
from lietorch_cartan.models import robots  # noqa: E402


def _say(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def build_problem(model, cfg: dict, robot: dict) -> optim.Problem:
    return optim.reach_problem(model, robot["frame"], horizon=cfg["horizon"], dt=cfg["dt"],
                               weights=cfg["weights"])


EFFORTS = ("torque", "joint_acceleration", "frame_acceleration", "curve_tracking")
_LABEL = {"torque": "min ½‖τ‖²", "joint_acceleration": "min ½‖q̈‖²",
          "frame_acceleration": "min ½‖V̇‖²",
          "curve_tracking": "track the stationary-acceleration curve, ½‖τ‖²"}


def build_objective(model, cfg: dict, robot: dict, effort: str) -> optim.Problem:
    """The reach with its effort term ½w_u‖e‖² chosen: ``"torque"`` (e = τ, Crocoddyl's
    control regularisation: the problem of `build_problem`), ``"joint_acceleration"``
    (e = q̈) or ``"frame_acceleration"`` (e = V̇, the end effector's spatial acceleration,
    Selig eq. 39); or ``"curve_tracking"``: the running placement term compares the frame
    with ``params["path"]`` (the `reach_curve` poses, an ``optim.PerStep``) instead of the
    target, weighted ``weights.tracking`` (default: the placement weight; with the reach's
    w_p = 1 the torque term dominates and the tracking reach is the torque reach), with
    e = τ and the same state and terminal terms."""
    if effort == "torque":
        return build_problem(model, cfg, robot)
    w = cfg["weights"]
    place = optim.frame_placement(model, robot["frame"])
    if effort == "curve_tracking":
        running = optim.Residual(optim.frame_placement(model, robot["frame"], target="path"),
                                 w.get("tracking", w["placement"]))
        term = optim.control_error()
    else:
        running = optim.Residual(place, w["placement"])
        term = (optim.joint_acceleration(model) if effort == "joint_acceleration"
                else optim.frame_acceleration(model, robot["frame"]))
    return optim.Problem(
        model, cfg["horizon"], cfg["dt"],
        running=[running,
                 optim.Residual(optim.state_error(model=model), w["state"]),
                 optim.Residual(term, w["control"])],
        terminal=[optim.Residual(place, w["terminal"])])


def reach_curve(model, cfg: dict, robot: dict, x0, target) -> curves.StationaryCurve:
    """The stationary-acceleration curve on SE3 from the frame's pose at q0 to the reach's
    target pose (rotation the identity, as in the placement cost), at rest at both ends
    (V = 0), over the horizon T·dt."""
    start = frame_pose(model, x0[:model.nv], robot["frame"])
    goal = SE3(SO3.identity(), jnp.asarray(target))
    c = curves.solve_bvp(start, goal, jnp.zeros(6), jnp.zeros(6), cfg["horizon"] * cfg["dt"])
    if not bool(c.converged):
        raise RuntimeError(f"the reach curve did not converge: residual {c.residual}")
    return c


def trajectory_measures(model, frame: str, x, u, dt: float, path=None) -> dict:
    """Of one trajectory x (T+1, 2nv), u (T, nv): ∫‖τ‖², ∫‖q̈‖², ∫‖V̇‖² (the frame's spatial
    acceleration), ∫‖jerk‖² with Selig's covariant jerk ∇_V∇_V V = V̈ − ½[V, V̇] (eq. 40,
    its sign corrected for spatial V; V̈ by central differences of V̇), by the rectangle rule;
    with ``path`` (an SE3 batch (T+1,)) the frame's pose error to it, max over the nodes of
    ‖log(Pₖ⁻¹ G(qₖ))‖."""
    from lietorch_cartan import algebra
    from lietorch_cartan.kinematics import frame_jacobian

    nv = model.nv
    xs, us = jnp.asarray(x[:-1]), jnp.asarray(u)
    qdd = jax.vmap(optim.joint_acceleration(model), (0, 0, None))(xs, us, None)
    Vdot = jax.vmap(optim.frame_acceleration(model, frame), (0, 0, None))(xs, us, None)
    V = jax.vmap(lambda x: frame_jacobian(model, x[:nv], frame) @ x[nv:])(xs)
    Vddot = (Vdot[2:] - Vdot[:-2]) / (2 * dt)
    jerk = Vddot - 0.5 * jax.vmap(lambda a, b: algebra.bracket(a, b, "se3"))(V[1:-1], Vdot[1:-1])
    integral = lambda y: float(dt * jnp.sum(y * y))  # noqa: E731
    out = dict(torque=integral(us), joint_acceleration=integral(qdd),
               frame_acceleration=integral(Vdot), frame_jerk=integral(jerk),
               frame_acceleration_norm=np.linalg.norm(np.asarray(Vdot), axis=-1).tolist())
    if path is not None:
        G = jax.vmap(lambda q: frame_pose(model, q, frame))(jnp.asarray(x)[:, :nv])
        out["path_error"] = float(np.max(np.linalg.norm(
            np.asarray((path.inverse() @ G).log()), axis=-1)))
    return out


def compare_efforts(model, cfg: dict, robot: dict, x0, target) -> list[dict]:
    """The nominal reach solved with each effort term of ``EFFORTS`` (box-DDP, same start;
    ``"curve_tracking"`` with params["path"] the `reach_curve` sampled at the nodes), every
    solution measured by every effort and by its distance to that curve
    (`trajectory_measures`)."""
    params = dict(target=SE3(SO3.identity(), jnp.asarray(target)), x_ref=x0)
    curve = reach_curve(model, cfg, robot, x0, target)
    path = optim.stationary_curve_path(curve, cfg["horizon"], cfg["dt"])
    rows = []
    for effort in EFFORTS:
        problem = build_objective(model, cfg, robot, effort)
        p = dict(params, path=path) if effort == "curve_tracking" else params
        t = time.perf_counter()
        sol = jax.block_until_ready(optim.solve(problem, x0, p, max_iter=cfg["max_iter"],
                                                tol=cfg["tol"]))
        place = optim.frame_placement(model, robot["frame"])(sol.x[-1], None, params)
        extra = {}
        if effort == "curve_tracking":  # the curve's own ‖V̇(tₖ)‖ (spatial, as the frame's)
            dV = jax.vmap(lambda t: curve(t)[2])(cfg["dt"] * jnp.arange(cfg["horizon"]))
            extra["curve_acceleration_norm"] = np.linalg.norm(np.asarray(dV), axis=-1).tolist()
        rows.append(dict(effort=effort, converged=bool(sol.converged),
                         iterations=int(sol.iterations), cost=float(sol.cost),
                         first_call_s=time.perf_counter() - t,
                         final_placement_error=float(jnp.linalg.norm(place)),
                         **trajectory_measures(model, robot["frame"], np.asarray(sol.x),
                                               np.asarray(sol.u), cfg["dt"], path.values),
                         **extra))
        _say(f"effort {effort}: " + json.dumps({k: v for k, v in rows[-1].items()
                                                 if not k.endswith("acceleration_norm")}))
    return rows


def plot_efforts(rows: list[dict], dt: float, path: pathlib.Path) -> None:
    """‖V̇(t)‖ of the end effector for each effort term (and of the tracked curve)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for r in rows:
        a = np.asarray(r["frame_acceleration_norm"])
        tracking = r["effort"] == "curve_tracking"
        ax.plot(dt * np.arange(len(a)), a, "--" if tracking else "-", label=_LABEL[r["effort"]])
        if tracking:
            c = np.asarray(r["curve_acceleration_norm"])
            ax.plot(dt * np.arange(len(c)), c, "k:", label="the stationary-acceleration curve")
    ax.set_xlabel("time (s)")
    ax.set_yscale("log")
    low = min(np.min(r["frame_acceleration_norm"]) for r in rows)
    ax.set_ylim(bottom=0.5 * low)  # the curve's ‖V̇‖ passes through 0 where it turns
    ax.set_ylabel("end-effector ‖V̇‖ (ω̇ rad/s² and v̇ m/s² together)")
    ax.set_title("Reach: the effort term's effect on the end effector's acceleration",
                 fontsize="medium")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def targets(robot: dict, cfg: dict) -> np.ndarray:
    """(1 + count, 3): the nominal target, then ``count`` uniform in a ball around it."""
    rt = cfg["random_targets"]
    rng = np.random.default_rng(rt["seed"])
    d = rng.normal(size=(rt["count"], 3))
    d *= (rt["radius"] * rng.uniform(size=(rt["count"], 1)) ** (1 / 3)
          / np.linalg.norm(d, axis=1, keepdims=True))
    return np.concatenate([np.asarray(robot["target"])[None], np.asarray(robot["target"]) + d])


def _timed(fn, repeats: int):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return out, float(np.median(times))


def run_ours(problem, x0, tgts, cfg) -> dict:
    solve = lambda x0, p: optim.solve(problem, x0, p, max_iter=cfg["max_iter"], tol=cfg["tol"])  # noqa: E731
    params = lambda t: dict(target=SE3(SO3.identity(), jnp.asarray(t)), x_ref=x0)  # noqa: E731
    # the target built once, outside the timed solves, as Crocoddyl's problem is (its eager
    # SE3 construction alone took ~0.3 ms)
    nominal = params(tgts[0])
    t = time.perf_counter()
    one = jax.block_until_ready(solve(x0, nominal))
    first = time.perf_counter() - t
    one, t_one = _timed(lambda: solve(x0, nominal), cfg["repeats"])
    _say(f"one solve: first call {first:.1f} s, then {t_one * 1e3:.1f} ms; the batch of {len(tgts)}")
    p_all = jax.vmap(params)(jnp.asarray(tgts))
    workers, on_cpu = cfg.get("workers"), jax.default_backend() == "cpu"
    batched = lambda p: optim.solve_batch(problem, x0, p, workers=workers,  # noqa: E731
                                          narrow=cfg.get("narrow", False),
                                          max_iter=cfg["max_iter"], tol=cfg["tol"])
    t = time.perf_counter()
    jax.block_until_ready(batched(p_all))
    first_batch = time.perf_counter() - t
    many, t_batch = _timed(lambda: batched(p_all), 1)
    _say(f"batch: first call {first_batch:.1f} s, then {t_batch:.2f} s; the default guess")
    # Crocoddyl's default guess: every state the neutral one (q = 0, q̇ = 0), zero torques;
    # multiple shooting from its gaps (x_init[0] ≠ x0 too)
    T, nv = problem.horizon, problem.nu
    u_zero, x_neutral = jnp.zeros((T, nv)), jnp.zeros((T + 1, 2 * nv))
    default = lambda: optim.solve(  # noqa: E731
        problem, x0, nominal, u_zero, x_neutral,
        max_iter=cfg["max_iter"], tol=cfg["tol"])
    t = time.perf_counter()
    jax.block_until_ready(default())
    first_default = time.perf_counter() - t
    inf, t_inf = _timed(default, cfg["repeats"])
    n = int(inf.iterations)
    # a floor under every DDP iteration: the forward-dynamics derivatives at the T nodes
    # (one batched call on the kernels), the part no solver of this family can skip
    nv = problem.model.nv
    nodes = jax.jit(lambda xs, us: forward_dynamics_derivatives(
        problem.model, xs[:, :nv], xs[:, nv:], us, problem.gravity))
    jax.block_until_ready(nodes(one.x[:-1], one.u))
    _, t_nodes = _timed(lambda: nodes(one.x[:-1], one.u), 20)
    return dict(derivatives_per_iteration_s=t_nodes,
                solve_nominal=lambda: solve(x0, nominal),
                nominal=dict(cost=float(one.cost), iterations=int(one.iterations),
                             converged=bool(one.converged), stop=float(one.stop),
                             time_s=t_one, first_call_s=first),
                default_start=dict(cost=float(inf.cost), iterations=n,
                                   converged=bool(inf.converged), stop=float(inf.stop),
                                   gap=np.asarray(inf.log.gap[:n + 1]).tolist(),
                                   time_s=t_inf, first_call_s=first_default),
                batch=dict(cost=np.asarray(many.cost).tolist(),
                           iterations=np.asarray(many.iterations).tolist(),
                           converged=np.asarray(many.converged).tolist(),
                           time_s=t_batch, first_call_s=first_batch,
                           workers=(workers or available_cpus()) if on_cpu else None),
                x=np.asarray(one.x), u=np.asarray(one.u),
                plans=dict(x=np.asarray(many.x), u=np.asarray(many.u), K=np.asarray(many.K)))


def run_direct(problem, x0, target, cfg) -> list[dict]:
    """``optim.solve_direct`` on the nominal target, one entry per ``cfg["direct"]``
    variant (its keyword arguments), timed as ``run_ours``."""
    params = dict(target=SE3(SO3.identity(), jnp.asarray(target)), x_ref=x0)
    out = []
    for variant in cfg["direct"]["variants"]:
        solve = lambda: optim.solve_direct(  # noqa: E731
            problem, x0, params, max_iter=cfg["direct"]["max_iter"], tol=cfg["direct"]["tol"],
            **variant)
        t = time.perf_counter()
        jax.block_until_ready(solve())
        first = time.perf_counter() - t
        d, t_one = _timed(solve, cfg["repeats"])
        out.append(dict(variant=variant, cost=float(d.cost), iterations=int(d.iterations),
                        converged=bool(d.converged), failed=bool(d.failed), stop=float(d.stop),
                        time_s=t_one, first_call_s=first))
        _say(json.dumps(out[-1]))
    return out


def run_constrained(model, urdf: str, cfg: dict, robot: dict, x0, target, free_x) -> dict:
    """The nominal reach with the URDF's joint velocity limits (at every step and at x_T) and
    its effort limits as the torque box, by ``optim.solve_constrained`` (the config's
    ``constrained`` options) from the gravity torques: residuals, multipliers, iterations;
    ``free_x`` the unconstrained solution's states, for the limits it exceeds."""
    lim = models.urdf_joint_limits(urdf, model.joint_names)
    vel = optim.velocity_limits(model, lim["velocity"])
    problem = dataclasses.replace(build_problem(model, cfg, robot), constraints=[vel],
                                  terminal_constraints=[vel], u_lower=-lim["effort"],
                                  u_upper=lim["effort"])
    params = dict(target=SE3(SO3.identity(), jnp.asarray(target)), x_ref=x0)
    solve = lambda: optim.solve_constrained(  # noqa: E731
        problem, x0, params, max_iter=cfg["max_iter"], tol=cfg["tol"], **cfg["constrained"])
    t = time.perf_counter()
    jax.block_until_ready(solve())
    first = time.perf_counter() - t
    s, t_one = _timed(solve, cfg["repeats"])
    nv = model.nv
    lam = np.concatenate([np.asarray(s.multipliers.ineq),
                          np.asarray(s.multipliers.terminal_ineq)[None]])
    out = dict(converged=bool(s.converged), failed=bool(s.failed), iterations=int(s.iterations),
               inner_iterations=int(s.inner_iterations), cost=float(s.cost),
               max_inequality=float(s.max_inequality), violation=float(s.violation),
               penalty=float(s.penalty), active=int(np.sum(lam > 0)),
               max_multiplier=float(lam.max()), min_multiplier=float(lam.min()),
               max_speed_ratio=float(np.max(np.abs(np.asarray(s.x)[:, nv:]) / lim["velocity"])),
               unconstrained_speed_ratio=float(np.max(np.abs(free_x[:, nv:]) / lim["velocity"])),
               max_torque_ratio=float(np.max(np.abs(np.asarray(s.u)) / lim["effort"])),
               time_s=t_one, first_call_s=first)
    _say(f"constrained: {json.dumps(out)}")
    return out


def run_crocoddyl(model, urdf: str, robot: dict, cfg: dict, x0, tgts, ours) -> dict | None:
    """Crocoddyl's example on the Pinocchio model of the same URDF, or None if missing."""
    try:
        import crocoddyl
        import pinocchio as pin
    except ImportError as e:
        _say(f"crocoddyl not available ({e}); skipped")
        return None
    pm = pin.buildModelFromUrdf(urdf)
    to_pin = lambda x: G.pinocchio_state(model, pm, x)  # noqa: E731
    from_pin = lambda x: G.state_from_pinocchio(model, pm, x)  # noqa: E731
    x0p = to_pin(x0)
    nv, iv = model.nv, robots.pinocchio_indices(model, pm)[2]

    def problem(target):
        return G.crocoddyl_reach(model, pm, frame=robot["frame"], x0=x0, target=target,
                                 weights=cfg["weights"], horizon=cfg["horizon"], dt=cfg["dt"])

    g = np.zeros(pm.nv)
    g[iv] = np.asarray(gravity_torques(model, x0[:nv]))
    T = cfg["horizon"]

    def solve(target, default_start=False):
        s = crocoddyl.SolverFDDP(problem(target))
        s.th_stop = cfg["tol"]
        t = time.perf_counter()
        if default_start:
            s.solve([], [], cfg["max_iter"])
        else:
            s.solve([x0p] * (T + 1), [g] * T, cfg["max_iter"], True)
        return s, time.perf_counter() - t

    out = {"version": crocoddyl.__version__ if hasattr(crocoddyl, "__version__") else "?",
           "pinocchio": pin.__version__}
    runs = [solve(tgts[0], default_start=True) for _ in range(cfg["repeats"])]
    s = runs[0][0]
    out["default_start"] = dict(cost=s.cost, iterations=s.iter, stop=s.stop,
                                time_s=float(np.median([r[1] for r in runs])))
    runs = [solve(tgts[0]) for _ in range(cfg["repeats"])]
    s = runs[0][0]
    out["nominal"] = dict(cost=s.cost, iterations=s.iter, stop=s.stop,
                          time_s=float(np.median([r[1] for r in runs])))
    # one solve each, timed in alternating blocks (this VM's speed drifts between blocks)
    blocks, calls = cfg.get("alternating_blocks", 5), cfg["repeats"]
    t_ours, t_croc = [], []
    for _ in range(blocks):
        t_ours += [_timed(ours["solve_nominal"], 1)[1] for _ in range(calls)]
        t_croc += [solve(tgts[0])[1] for _ in range(calls)]
    out["alternating"] = dict(blocks=blocks, calls=calls, ours_s=float(np.median(t_ours)),
                              crocoddyl_s=float(np.median(t_croc)), ours_all=t_ours,
                              crocoddyl_all=t_croc)
    # the problem definitions agree: Crocoddyl's cost and rollout of our solution
    p = problem(tgts[0])
    xs = [to_pin(x) for x in ours["x"]]
    out["cost_of_our_solution"] = p.calc(xs, list(ours["u"]))
    roll = np.array([from_pin(x) for x in p.rollout(list(ours["u"]))])
    out["rollout_max_abs_diff"] = float(np.max(np.abs(roll - ours["x"])))
    batch = [solve(t) for t in tgts]
    out["batch"] = dict(cost=[b[0].cost for b in batch], iterations=[b[0].iter for b in batch],
                        converged=[bool(b[0].stop < cfg["tol"]) for b in batch],
                        time_s=float(sum(b[1] for b in batch)))
    return out


def validate_mujoco(urdf: str, model, robot: dict, cfg: dict, x0, tgts, plans) -> dict:
    """The optimised plans (``plans``: x, u, K of every target) played from x0 in MuJoCo C
    (every problem) and MJX float64 (the nominal one), open loop and with the feedback law
    u = u* − K (x − x*) (`groundtruth.replay`), MuJoCo stepping at the plan's dt (Euler, as
    planned) and at ``validate_dt`` (each plan torque held over dt / validate_dt steps): per
    setting the max joint error to the plan and the final placement error, over problems."""
    sub = round(cfg["dt"] / cfg.get("validate_dt", 0.001))
    place = optim.frame_placement(model, robot["frame"])
    place_error = jax.jit(jax.vmap(lambda x, t: jnp.linalg.norm(
        place(x, None, dict(target=SE3(SO3.identity(), t))))))
    nv, tgts = model.nv, jnp.asarray(tgts)
    out = dict(substeps=sub, plan_final_placement_error=np.asarray(
        place_error(jnp.asarray(plans["x"][:, -1]), tgts)).tolist(), settings=[])
    for substeps in (1, sub):
        gt = G.ground_truth(urdf, dt=cfg["dt"] / substeps, integrator="semi_implicit_euler",
                            contacts="disable")
        for sim, n in (("mujoco_c", len(tgts)), ("mjx_float64", 1)):
            for feedback in (False, True):
                xs = np.stack([G.replay(gt, x0, plans["u"][i], substeps=substeps, simulator=sim,
                                        **(dict(K=plans["K"][i], x_plan=plans["x"][i])
                                           if feedback else {}))
                               for i in range(n)])
                joint = np.max(np.abs(xs[..., :nv] - plans["x"][:n, :, :nv]), axis=(1, 2))
                final = np.asarray(place_error(jnp.asarray(xs[:, -1]), tgts[:n]))
                out["settings"].append(dict(
                    simulator=sim, dt=cfg["dt"] / substeps, feedback=feedback, problems=n,
                    max_joint_error=float(joint.max()), median_joint_error=float(np.median(joint)),
                    nominal_joint_error=float(joint[0]),
                    max_final_placement_error=float(final.max()),
                    nominal_final_placement_error=float(final[0])))
                _say(f"replay: {json.dumps(out['settings'][-1])}")
    return out


def run(cfg: dict, quick: bool = False) -> dict:
    if quick:
        cfg = dict(cfg, random_targets=dict(cfg["random_targets"], count=2), repeats=1)
    res = dict(config=cfg, machine=dict(platform=platform.platform(), cpus=os.cpu_count(),
                                        device=str(jax.devices()[0]),
                                        load_average=list(os.getloadavg())), robots=[])
    for robot in cfg["robots"]:
        urdf = str(robots.example_robot_urdf(robot["name"]))
        model = robots.load_example_robot(robot["name"])
        q0 = models.srdf_configuration(model, robot["srdf"], robot["reference"],
                                     robot.get("extra_joints"))
        x0 = jnp.concatenate([jnp.asarray(q0), jnp.zeros(model.nv)])
        problem = build_problem(model, cfg, robot)
        tgts = targets(robot, cfg)
        _say(f"{robot['name']}: ours, {len(tgts)} targets")
        ours = run_ours(problem, x0, tgts, cfg)
        _say(json.dumps(ours["nominal"]))
        direct = run_direct(problem, x0, tgts[0], cfg) if "direct" in cfg else []
        _say(f"{robot['name']}: crocoddyl")
        croc = run_crocoddyl(model, urdf, robot, cfg, x0, tgts, ours)
        mj = validate_mujoco(urdf, model, robot, cfg, x0, tgts, ours["plans"])
        efforts = (compare_efforts(model, cfg, robot, x0, tgts[0])
                   if cfg.get("compare_efforts") else [])
        constrained = (run_constrained(model, urdf, cfg, robot, x0, tgts[0], ours["x"])
                       if "constrained" in cfg else None)
        entry = dict(robot=robot["name"],
                     ours={k: ours[k] for k in ("nominal", "default_start", "batch",
                                                "derivatives_per_iteration_s")},
                     direct=direct, crocoddyl=croc, replay=mj, efforts=efforts,
                     constrained=constrained, load_average=list(os.getloadavg()))
        if croc is not None:
            entry["default_start_cost_ratio"] = (ours["default_start"]["cost"]
                                                 / croc["default_start"]["cost"])
            ratio = np.asarray(ours["batch"]["cost"]) / np.asarray(croc["batch"]["cost"])
            entry["cost_ratio"] = dict(max=float(ratio.max()), median=float(np.median(ratio)),
                                       within_1pct=int(np.sum(ratio <= 1.01)), n=len(ratio))
        _say(json.dumps({k: v for k, v in entry.items()
                         if k not in ("ours", "direct", "efforts")},
                        default=str))
        res["robots"].append(entry)
    return res


def markdown(res: dict) -> str:
    m = res["machine"]
    lines = ["# Trajectory optimisation: box-DDP vs Crocoddyl FDDP and direct shooting", "",
             f"Machine: {m['platform']}, {m['cpus']} CPUs, JAX device {m['device']}, load "
             f"average at start {m['load_average']}. Horizon {res['config']['horizon']}, "
             f"dt {res['config']['dt']}, tolerance {res['config']['tol']}.", ""]
    for r in res["robots"]:
        o, c = r["ours"], r["crocoddyl"]
        lines += [f"## {r['robot']}", "",
                  "| solver | start | iterations | cost | time per solve (s) |",
                  "| --- | --- | --- | --- | --- |",
                  f"| toolkit box-DDP | gravity torques | {o['nominal']['iterations']} | "
                  f"{o['nominal']['cost']:.6f} | {o['nominal']['time_s']:.4f} |",
                  f"| toolkit DDP, multiple shooting | default (infeasible) | "
                  f"{o['default_start']['iterations']} | {o['default_start']['cost']:.10f} | "
                  f"{o['default_start']['time_s']:.4f} |"]
        if c is not None:
            lines += [f"| Crocoddyl FDDP | gravity torques | {c['nominal']['iterations']} | "
                      f"{c['nominal']['cost']:.6f} | {c['nominal']['time_s']:.4f} |",
                      f"| Crocoddyl FDDP | default (infeasible) | "
                      f"{c['default_start']['iterations']} | {c['default_start']['cost']:.10f} | "
                      f"{c['default_start']['time_s']:.4f} |"]
        for d in r["direct"]:
            v = d["variant"]
            name = (f"toolkit direct {v['optimizer']}, {v.get('knots', 'T')} "
                    f"{v.get('spline', 'linear')} knots"
                    + (f", lr {v['learning_rate']}" if "learning_rate" in v else ""))
            status = ("failed" if d["failed"] else "converged" if d["converged"]
                      else "not converged")
            lines.append(f"| {name} ({status}) | gravity torques | {d['iterations']} | "
                         f"{d['cost']:.6f} | {d['time_s']:.4f} |")
        if c is not None:
            a = c["alternating"]
            blocks = [np.median(np.reshape(a[k], (a["blocks"], -1)), axis=1)
                      for k in ("ours_all", "crocoddyl_all")]
            ratios = blocks[0] / blocks[1]
            fastest = min(a["ours_all"]), min(a["crocoddyl_all"])
            lines += ["", f"One solve from the gravity torques, {a['blocks']} alternating blocks "
                      f"of {a['calls']} calls each (medians): toolkit {a['ours_s'] * 1e3:.2f} ms, "
                      f"Crocoddyl {a['crocoddyl_s'] * 1e3:.2f} ms, toolkit / Crocoddyl "
                      f"{a['ours_s'] / a['crocoddyl_s']:.3f} (per block {ratios.min():.3f}–"
                      f"{ratios.max():.3f}); the fastest calls {fastest[0] * 1e3:.2f} and "
                      f"{fastest[1] * 1e3:.2f} ms ({fastest[0] / fastest[1]:.3f})."]
        lines += ["", "From the default (infeasible) start the gaps ‖f̄‖∞ per iteration: "
                  + ", ".join(f"{g:.3g}" for g in o["default_start"]["gap"][:4]) + " …"]
        if c is not None:
            lines[-1] += (f"; cost toolkit / Crocoddyl − 1 = "
                          f"{r['default_start_cost_ratio'] - 1:.2e}.")
            lines += ["", f"Crocoddyl {c['version']} (Pinocchio {c['pinocchio']}) evaluates the "
                      f"toolkit's solution at cost {c['cost_of_our_solution']:.10f}; its rollout "
                      f"of our torques differs from ours by {c['rollout_max_abs_diff']:.2e}."]
        n = len(o["batch"]["cost"])
        how = (f"{o['batch']['workers']} worker threads" if o["batch"].get("workers")
               else "one vmapped call")
        lines += ["", f"Batch of {n} targets: toolkit (one `optim.solve_batch` call: {how}) "
                  f"{o['batch']['time_s']:.3f} s, {sum(o['batch']['converged'])}/{n} converged, "
                  f"{n / o['batch']['time_s']:.1f} problems/s"]
        if c is not None:
            cr = r["cost_ratio"]
            lines[-1] += (f"; Crocoddyl (sequential) {c['batch']['time_s']:.3f} s, "
                          f"{n / c['batch']['time_s']:.1f} problems/s "
                          f"(toolkit throughput ×{c['batch']['time_s'] / o['batch']['time_s']:.2f}); "
                          f"cost ratio toolkit/Crocoddyl median {cr['median']:.4f}, max "
                          f"{cr['max']:.4f}, {cr['within_1pct']}/{cr['n']} within 1 %.")
        t_d, it = o["derivatives_per_iteration_s"], float(np.mean(o["batch"]["iterations"]))
        bound = m["cpus"] / (t_d * it)
        lines += ["", f"A floor: the forward-dynamics derivatives at the {res['config']['horizon']}"
                  f" nodes take {t_d * 1e3:.3f} ms (one batched kernel call), every DDP iteration "
                  f"needs them, and the batch's problems take {it:.1f} iterations on average: "
                  f"at most {bound:.0f} problems/s on {m['cpus']} cores for any solver of this "
                  "family on these kernels"
                  + (f", ×{bound * c['batch']['time_s'] / n:.1f} Crocoddyl's throughput."
                     if c is not None else ".")]
        k = r.get("constrained")
        if k is not None:
            status = "converged" if k["converged"] else "failed" if k["failed"] else "not converged"
            lines += ["", "The nominal reach with the URDF's joint velocity limits (every step and "
                      "x_T) and its efforts as the torque box (`optim.solve_constrained`, "
                      f"augmented Lagrangian): {status}, {k['iterations']} outer / "
                      f"{k['inner_iterations']} DDP iterations, {k['time_s']:.3f} s.", "",
                      "| cost | max violation g | V (with complementarity) | penalty ρ | "
                      "active multipliers | max λ | max |q̇ᵢ|/limitᵢ (unconstrained) | "
                      "max |τᵢ|/effortᵢ |", "|---|---|---|---|---|---|---|---|",
                      f"| {k['cost']:.6f} | {k['max_inequality']:.2e} | {k['violation']:.2e} | "
                      f"{k['penalty']:.0e} | {k['active']} | {k['max_multiplier']:.3g} | "
                      f"{k['max_speed_ratio']:.6f} ({k['unconstrained_speed_ratio']:.3f}) | "
                      f"{k['max_torque_ratio']:.3f} |"]
        mj = r["replay"]
        lines += ["", "The optimised torques played from x0 in MuJoCo C (every problem) and MJX "
                  "float64 (the nominal one), open loop and with the DDP's feedback law "
                  "u = u* − K (x − x*) evaluated at the plan's rate (`groundtruth.replay`); "
                  "the plan's own final placement error: max "
                  f"{max(mj['plan_final_placement_error']):.2e}, nominal "
                  f"{mj['plan_final_placement_error'][0]:.2e}.", "",
                  "| simulator | step (s) | feedback | problems | max joint error (rad) | "
                  "median | nominal | max final placement error | nominal |",
                  "|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {e['simulator']} | {e['dt']:g} | {'K' if e['feedback'] else 'open loop'} | "
                  f"{e['problems']} | {e['max_joint_error']:.2e} | {e['median_joint_error']:.2e} | "
                  f"{e['nominal_joint_error']:.2e} | {e['max_final_placement_error']:.2e} | "
                  f"{e['nominal_final_placement_error']:.2e} |" for e in mj["settings"]]
        lines.append("")
        if r.get("efforts"):
            lines += ["The same reach with each effort term (weight w_u on ½‖τ‖², ½‖q̈‖² or "
                      "½‖V̇‖², V̇ the end effector's spatial acceleration), and with ½‖τ‖² "
                      "while the end effector tracks the stationary-acceleration curve from "
                      "its start pose to the target (at rest at both ends, over the horizon; "
                      "weight w_p on the pose error to the curve's pose at each node instead "
                      "of to the target), every solution measured by every effort (∫ over "
                      "the horizon; jerk V̈ − ½[V, V̇], Selig eq. 40 corrected) and by its "
                      "largest pose error ‖log(G_curve⁻¹G)‖ to that curve:", "",
                      "| minimised | converged | iterations | ∫‖τ‖² | ∫‖q̈‖² | ∫‖V̇‖² | "
                      "∫‖jerk‖² | final placement error | max error to the curve |",
                      "|---|---|---|---|---|---|---|---|---|"]
            lines += [f"| {e['effort']} | {e['converged']} | {e['iterations']} | "
                      f"{e['torque']:.4g} | {e['joint_acceleration']:.4g} | "
                      f"{e['frame_acceleration']:.4g} | {e['frame_jerk']:.4g} | "
                      f"{e['final_placement_error']:.2e} | {e['path_error']:.3g} |"
                      for e in r["efforts"]]
            lines += ["", f"![effort terms]({r['robot']}_efforts.png)", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/trajopt_cpu.yaml")
    ap.add_argument("--quick", action="store_true", help="2 random targets, one repeat")
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    res = run(cfg, quick=args.quick)
    out = pathlib.Path(cfg["out_dir"])
    out.mkdir(parents=True, exist_ok=True)
    (out / "trajopt.json").write_text(json.dumps(res, indent=1, default=float))
    for r in res["robots"]:
        if r.get("efforts"):
            plot_efforts(r["efforts"], cfg["dt"], out / f"{r['robot']}_efforts.png")
    (out / "trajopt.md").write_text(markdown(res))
    _say(f"wrote {out / 'trajopt.md'}")


if __name__ == "__main__":
    main()
