"""Report section: the toolkit's rollouts against MuJoCo C and MJX (small defaults)."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import numpy as np

from lietorch_cartan import groundtruth as G

from .claims import check

TITLE = "Ground truth: rollouts against MuJoCo C (mj_step) and MJX"

#: small embedded defaults: (robot, integrator, batch, simulators)
CASES = (
    ("double_pendulum", "semi_implicit_euler", 8,
     ("toolkit_float64", "mujoco_c", "mujoco_c_ulp", "mjx_float64")),
    ("panda", "rk4", 4, ("toolkit_float64", "toolkit_fast_float64", "mujoco_c", "mujoco_c_ulp")),
)
DT, STEPS = 1e-3, 1000


def rollout_claims(results) -> None:
    """Each toolkit simulator's final q error against MuJoCo C, over the gap one ulp of
    noise on q and q̇ after every step opens in MuJoCo itself: "the same size as float64
    rounding" means within an order of magnitude (≤ 10)."""
    for r in results:
        m, final = r["meta"], r["final"]
        for sim in (s for s in final if s.startswith("toolkit")):
            check("toolkit", "rollout = mj_step", f"{sim} final q error on {m['robot']} "
                  f"({m['integrator']}) / MuJoCo's one-ulp gap", "dynamics.rollout", "peer",
                  final[sim]["q"] / final["mujoco_c_ulp"]["q"], 10.0)


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    results = []
    for robot, integrator, batch, sims in CASES:
        gt = G.ground_truth(robot, dt=DT, integrator=integrator)
        q0, qd0, tau = G.random_inputs(gt, batch, STEPS, seed=0)
        results.append(G.compare(gt, q0, qd0, tau, simulators=sims, dynamics_every=0,
                                 progress=progress))
    rollout_claims(results)
    G.plot_errors(results, out_dir / "groundtruth_errors.png")
    progress("energy drift")
    gt = G.ground_truth("double_pendulum", dt=DT, integrator="rk4")
    drift = G.energy_drift(gt, np.array([0.6, -0.4]), np.array([0.5, 0.0]),
                           [2e-3, 1e-3, 5e-4], 0.5)
    check("toolkit", "RK4 energy drift", "fitted order of the energy drift within 0.5 of 4",
          "dynamics.rollout (rk4)", "finite differences", abs(drift["slope"] - 4.0), 0.5)
    rows = "\n".join(f"| {dt:g} | {d:.2e} |" for dt, d in zip(drift["dts"], drift["drift"]))
    return f"""
Same integrator and time step on both sides (dt = {DT} s, {STEPS} steps, float64):
the toolkit's `dynamics.rollout` reproduces MuJoCo's `mj_step` (semi-implicit Euler:
velocity first, then position with the new velocity; RK4 with MuJoCo's tableau and order
of operations) with every non-rigid-body term switched off on MuJoCo's side (contacts,
limits, damping, springs, armature, friction loss). Torques are random (gravity
compensation at the start plus white noise). `mujoco_c_ulp` is MuJoCo against itself with
q and q̇ moved by one ulp (up or down at random) after every step: the gap float64 rounding
alone opens between two implementations of these dynamics; the
toolkit's gap is of the same size. `toolkit_fast_float64` is the fast path,
`dynamics.rollout` on the kernels (the same integrators, `impl="auto"`).

{G.summary_table(results)}
![per-step errors](groundtruth_errors.png)

Energy drift of the unforced double pendulum under RK4 over {drift['horizon']} s (max relative
|E(t) − E(0)|), fitted order **{drift['slope']:.2f}** (RK4: 4):

| dt | drift |
| --- | --- |
{rows}

The full study (Panda, UR5, Craig's arm, MJX in float32, 1024 × 1000 batches timed per side,
gradients against finite differences and MJX) is `experiments/mjx_groundtruth.py`.
"""
