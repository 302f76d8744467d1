"""Report section: trajectory optimisation on Crocoddyl's reach, replayed in MuJoCo (small defaults)."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan import groundtruth as G
from lietorch_cartan import models, optim
from lietorch_cartan.groups import SE3, SO3

from .claims import check

TITLE = "Trajectory optimisation: Crocoddyl's reach by box-DDP, replayed in MuJoCo"

#: Crocoddyl's ``arm_manipulation_fwddyn`` example (Kinova j2s6s200 from ``arm_up``)
ROBOT, FRAME = "kinova", "j2s6s200_end_effector"
SRDF, STATE = "kinova_description/srdf/kinova.srdf", "arm_up"
TARGET = (0.6, 0.2, 0.5)
HORIZON, DT, TOL, MAX_ITER = 100, 0.01, 1e-9, 200
#: the gradient check's tolerance on d₁: the envelope theorem's error is first order in the
#: distance to the optimum (~√d₁), so its solves go far below Crocoddyl's 1e-9
TIGHT = 1e-14
WEIGHTS = dict(placement=1.0, state=0.1, control=0.1, terminal=1000.0)
#: the example's printed final cost from its default start, to the digits it prints
PUBLISHED_COST, PUBLISHED_DIGITS = 8.1251, 4
FINE_DT = 1e-3


def reach(model) -> optim.Problem:
    """The example's problem (`optim.reach_problem`, semi-implicit Euler as Crocoddyl's
    ``IntegratedActionModelEuler``)."""
    return optim.reach_problem(model, FRAME, horizon=HORIZON, dt=DT, weights=WEIGHTS)


def _params(target, x0):
    return dict(target=SE3(SO3.identity(), jnp.asarray(target)), x_ref=x0)


def _crocoddyl_cost(urdf: str, model, x0):
    """Crocoddyl FDDP's (final cost, iterations) from its default start, or None when
    Crocoddyl is not installed (``pip install crocoddyl==3.2.1 pin==4.0.0``)."""
    try:
        import crocoddyl
        import pinocchio as pin
    except ImportError:
        return None
    pm = pin.buildModelFromUrdf(urdf)
    problem = G.crocoddyl_reach(model, pm, frame=FRAME, x0=x0, target=TARGET, weights=WEIGHTS,
                                horizon=HORIZON, dt=DT)
    s = crocoddyl.SolverFDDP(problem)
    s.th_stop = TOL
    s.solve([], [], MAX_ITER)
    return float(s.cost), int(s.iter)


def cost_gradients(problem, x0, solve, solution):
    """dJ*/dt (the target's translation) by ``optim.cost_gradient`` at ``solution``, and by
    central differences of optimal costs re-solved by ``solve(params)`` (h = 1e-4)."""
    grad = np.asarray(optim.cost_gradient(problem, _params(TARGET, x0), solution)["target"]
                      .translation)
    h, fd = 1e-4, []
    for e in np.eye(3):
        plus, minus = (float(solve(_params(np.asarray(TARGET) + s * h * e, x0)).cost)
                       for s in (1, -1))
        fd.append((plus - minus) / (2 * h))
    return grad, np.asarray(fd)


def gradient_claim(grad, fd) -> float:
    """The relative error of the envelope-theorem gradient against the differences, each
    solve converged to d₁ < 1e-14: the envelope theorem's error is first order in the
    distance to the optimum, ~√d₁ = 1e-7 (measured on this reach: 1.2e-6, 3.7e-7, 1.1e-7 at
    d₁ < 1e-12, 1e-13, 1e-14), O(h²) truncation ~1e-8; so below 1e-6."""
    err = float(np.max(np.abs(grad - fd)) / np.max(np.abs(fd)))
    check("toolkit", "optimal-cost gradient",
          "dJ*/d(target) by the envelope theorem = central differences of re-solved costs",
          "optim.cost_gradient", "finite differences", err, 1e-6)
    return err


def published_cost_claim(cost: float) -> None:
    """The final cost from Crocoddyl's default start against the example's printed value,
    within half a unit of its last printed digit."""
    check("toolkit", "Crocoddyl's reach", "final cost from Crocoddyl's default start = the "
          f"example's printed {PUBLISHED_COST} (to its {PUBLISHED_DIGITS} decimals)",
          "optim.solve (multiple shooting)", "peer", abs(cost - PUBLISHED_COST),
          0.5 * 10.0 ** -PUBLISHED_DIGITS)


def replay_claims(rows) -> None:
    """At the plan's step the simulators integrate the plan's discrete dynamics: the joint
    error is rounding, ≤ 1e-9 rad over 100 steps."""
    for r in rows:
        if r["dt"] == DT:
            check("toolkit", "plan = MuJoCo", f"{r['simulator']}, "
                  f"{'feedback' if r['feedback'] else 'open'} loop, same dt: max joint error "
                  "(rad) of the replayed reach", "groundtruth.replay", "peer", r["joint"], 1e-9)


def replay_rows(urdf: str, model, x0, sol) -> list[dict]:
    """The nominal solution played from x0 in MuJoCo C and MJX float64 at the plan's step
    and in MuJoCo C at 1 ms, open loop and with its feedback gains: max joint error to the
    plan and final pose error per setting."""
    x, u, K = (np.asarray(a) for a in (sol.x, sol.u, sol.K))
    place = optim.frame_placement(model, FRAME)
    params = _params(TARGET, x0)
    rows = []
    for dt, sims in ((DT, ("mujoco_c", "mjx_float64")), (FINE_DT, ("mujoco_c",))):
        gt = G.ground_truth(urdf, dt=dt, integrator="semi_implicit_euler", contacts="disable")
        sub = round(DT / dt)
        for sim in sims:
            for feedback in (False, True):
                xs = G.replay(gt, x0, u, substeps=sub, simulator=sim,
                              **(dict(K=K, x_plan=x) if feedback else {}))
                joint = float(np.max(np.abs(xs[:, :model.nv] - x[:, :model.nv])))
                final = float(jnp.linalg.norm(place(jnp.asarray(xs[-1]), None, params)))
                rows.append(dict(simulator=sim, dt=dt, feedback=feedback, joint=joint,
                                 final=final))
    return rows


def plot(sol, model, x0, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, u = np.asarray(sol.x), np.asarray(sol.u)
    place = optim.frame_placement(model, FRAME)
    err = np.linalg.norm(np.asarray(jax.vmap(lambda x: place(x, None, _params(TARGET, x0)))(
        jnp.asarray(x))), axis=1)
    t = DT * np.arange(HORIZON + 1)
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.4))
    ax[0].plot(t, x[:, :model.nv])
    ax[0].set(xlabel="time (s)", ylabel="q (rad)", title="joint angles")
    ax[1].step(t[:-1], u, where="post")
    ax[1].set(xlabel="time (s)", ylabel="τ (N m)", title="torques")
    ax[2].semilogy(t, err)
    ax[2].set(xlabel="time (s)", ylabel="‖log(G_target⁻¹ G)‖", title="end-effector pose error")
    fig.suptitle("Kinova reach (Crocoddyl's arm_manipulation_fwddyn), box-DDP")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    urdf = str(models.example_robot_urdf(ROBOT))
    model = models.load_example_robot(ROBOT)
    q0 = models.srdf_configuration(model, SRDF, STATE)
    x0 = jnp.concatenate([jnp.asarray(q0), jnp.zeros(model.nv)])
    problem = reach(model)
    # one compiled solve: Crocoddyl's default start (every state neutral at rest, zero
    # torques) at its tolerance, and warm starts to a tight one for the gradient
    solve = jax.jit(lambda p, u, x, tol: optim.solve(problem, x0, p, u, x, max_iter=MAX_ITER,
                                                     tol=tol))
    progress("DDP from Crocoddyl's default start")
    sol = solve(_params(TARGET, x0), jnp.zeros((HORIZON, model.nv)),
                jnp.zeros((HORIZON + 1, 2 * model.nv)), TOL)
    published_cost_claim(float(sol.cost))
    progress("cost gradient")
    tight = solve(_params(TARGET, x0), sol.u, sol.x, TIGHT)
    grad_err = gradient_claim(*cost_gradients(
        problem, x0, lambda p: solve(p, tight.u, tight.x, TIGHT), tight))
    progress("replay in MuJoCo")
    rows = replay_rows(urdf, model, x0, sol)
    replay_claims(rows)
    plot(sol, model, x0, out_dir / "trajopt_reach.png")
    progress("Crocoddyl")
    croc = _crocoddyl_cost(urdf, model, x0)
    if croc is None:
        peer = ("Crocoddyl is not installed here, so only the example's printed cost is "
                "compared; with `pip install crocoddyl==3.2.1 pin==4.0.0` (Pinocchio 4.1 "
                "segfaults it) this section also solves the problem with `crocoddyl.SolverFDDP` "
                "and checks both costs, and `experiments/trajopt.py` times both.")
    else:
        check("toolkit", "Crocoddyl's reach", "final cost ≤ 1.01 × Crocoddyl FDDP's (its "
              "default start)", "optim.solve", "peer", float(sol.cost) / croc[0] - 1, 0.01)
        peer = (f"Crocoddyl FDDP on the same problem, same run: {croc[0]:.10f} "
                f"({croc[1]} iterations).")
    table = "\n".join(f"| {r['simulator']} | {r['dt']:g} | {'K' if r['feedback'] else 'open'} | "
                      f"{r['joint']:.2e} | {r['final']:.2e} |" for r in rows)
    return f"""
Crocoddyl's `arm_manipulation_fwddyn` example on the Kinova j2s6s200 (from `arm_up` at rest,
T = {HORIZON}, dt = {DT}, target {TARGET}, weights: placement {WEIGHTS['placement']}, state
{WEIGHTS['state']}, control {WEIGHTS['control']}, terminal placement {WEIGHTS['terminal']};
semi-implicit Euler), solved by `optim.solve` (box-DDP on the analytical derivatives of
forward dynamics, tolerance d₁ < {TOL:g}):

from Crocoddyl's default start (every state the neutral configuration at rest, zero torques:
an infeasible guess, closed by multiple shooting) in {int(sol.iterations)} iterations to the
final cost {float(sol.cost):.10f}; the example prints {PUBLISHED_COST}. {peer}
The gradient of the optimal cost with respect to the target (envelope theorem,
`optim.cost_gradient`) agrees with central differences of re-solved costs to {grad_err:.1e}
(relative).

![optimised reach](trajopt_reach.png)

The optimised torques played from x0 in MuJoCo C and MJX (`groundtruth.replay`), open loop and
with the DDP's feedback u = u* − K (x − x*) at the plan's rate; at the plan's step the
simulators integrate the same discrete dynamics, at 1 ms each plan torque is held over 10
MuJoCo steps (the plan's time discretisation then shows):

| simulator | step (s) | feedback | max joint error to the plan (rad) | final pose error |
| --- | --- | --- | --- | --- |
{table}

Timings against Crocoddyl, 256 random targets and the Panda: `experiments/trajopt.py`
(README, Performance).
"""
