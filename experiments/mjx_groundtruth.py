"""The toolkit's rollouts against MuJoCo C (mj_step) and MJX, state by state, in batch.

Usage: python experiments/mjx_groundtruth.py [configs/mjx_groundtruth.yaml] [--quick]
       python experiments/mjx_groundtruth.py configs/mjx_groundtruth_gpu.yaml   (GPU)

Float64 throughout except the float32 simulators (x64 is switched on here). Per robot and
integrator: a batch of random initial states and torque sequences rolled out by every
simulator (``groundtruth.compare``): per-step errors against MuJoCo C plotted on a log
scale, with the one-ulp floor (MuJoCo against itself with one ulp of noise on q and q̇
after every step); q̈, M and inverse dynamics compared at the reference states. Then the
full-size batch (1024 × 1000 in one call per side, each side timed: first call = compile +
run, second call = run), a long horizon (where chaos sets in), the RK4 energy drift against
dt, and gradients through the rollouts against finite differences and MJX.
Device-agnostic: JAX runs on its default device (the toolkit and MJX), MuJoCo C on
``nthread`` CPU threads. Writes
``mjx_groundtruth.json``, ``mjx_groundtruth.md`` and PNG figures into ``out_dir``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import pathlib
import platform
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from lietorch_cartan import groundtruth as G  # noqa: E402


def _say(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def _gt(cfg, robot: dict, integrator: str):
    return G.ground_truth(robot["name"], dt=cfg["dt"], integrator=integrator,
                          gravity=robot.get("gravity", (0.0, 0.0, -9.81)))


def _robots(entries) -> list[dict]:
    return [r if isinstance(r, dict) else {"name": r} for r in entries]


def run_compare(cfg, section: dict, steps: int, label: str) -> list[dict]:
    """``groundtruth.compare`` for every robot × integrator × batch size of ``section``."""
    out = []
    batches = section["batch"] if isinstance(section["batch"], list) else [section["batch"]]
    for robot, integrator, batch in itertools.product(
            _robots(section["robots"]), section.get("integrators", cfg["integrators"]), batches):
        gt = _gt(cfg, robot, integrator)
        q0, qd0, tau = G.random_inputs(gt, batch, steps, seed=cfg["seed"])
        _say(f"{label}: {gt.name} {integrator} B={batch} T={steps}")
        r = G.compare(gt, q0, qd0, tau, simulators=section["simulators"],
                      dynamics_every=section.get("dynamics_every", cfg["dynamics_every"]),
                      nthread=cfg.get("nthread"), progress=_say)
        out.append(r)
        _say(json.dumps({"final": r["final"], "times": r["times"]}))
    return out


def run_energy(cfg) -> dict:
    e = cfg["energy"]
    gt = _gt(cfg, {"name": e["robot"]}, "rk4")
    _say(f"energy drift: {gt.name}")
    out = {"rk4": G.energy_drift(gt, np.asarray(e["q0"]), np.asarray(e["qd0"]), e["dts"],
                                 e["horizon"], "rk4"),
           "semi_implicit_euler": G.energy_drift(gt, np.asarray(e["q0"]), np.asarray(e["qd0"]),
                                                 e["dts"], e["horizon"], "semi_implicit_euler")}
    _say(json.dumps(out))
    return out


def run_gradients(cfg) -> list[dict]:
    g = cfg["gradients"]
    out = []
    for integrator in cfg["integrators"]:
        gt = _gt(cfg, {"name": g["robot"]}, integrator)
        q0, qd0, tau = (x[0] for x in G.random_inputs(gt, 1, g["steps"], seed=cfg["seed"] + 1))
        _say(f"gradients: {gt.name} {integrator}")
        r = G.gradient_comparison(gt, q0, qd0, tau, fd_eps=g["fd_eps"], seed=cfg["seed"])
        out.append(r)
        _say(json.dumps(r))
    return out


def _device() -> str:
    d = jax.devices()[0]
    return (f"{d.platform}: {d.device_kind} ({len(jax.devices())} device(s)); host "
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores")


def plot_energy(energy: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401  (matplotlib.ticker below)

    fig, ax = plt.subplots(figsize=(4.5, 3.4))
    for name, e in energy.items():
        ax.loglog(e["dts"], e["drift"], "o-", label=f"{name} (slope {e['slope']:.2f})")
    dts = next(iter(energy.values()))["dts"]
    ax.set_xticks(dts, [f"{dt:g}" for dt in dts], minor=False)
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("dt [s]")
    ax.set_ylabel("max |E(t) − E(0)| / |E(0)|")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _batched_table(results: list[dict]) -> str:
    lines = ["| robot | integrator | batch × steps | simulator | first call s (compile + run) "
             "| run s | µs per rollout step | × MuJoCo C | final q err | non-finite samples |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        m = r["meta"]
        ref = r["times"][G.REFERENCE]["run_s"]
        for sim, t in r["times"].items():
            err = "reference" if sim == G.REFERENCE else f"{r['final'][sim]['q']:.2e}"
            per = 1e6 * t["run_s"] / (m["batch"] * m["steps"])
            lines.append(f"| {m['robot']} | {m['integrator']} | {m['batch']} × {m['steps']} | "
                         f"{sim} | {t['first_s']:.3g} | {t['run_s']:.3g} | {per:.3g} | "
                         f"{t['run_s'] / ref:.3g} | {err} | {G.nonfinite_summary(r, sim)} |")
    return "\n".join(lines) + "\n"


def _gradient_table(results: list[dict]) -> str:
    keys = [k for k in results[0] if k.endswith("_vs_fd") or k.endswith("_vs_toolkit")]
    lines = ["| robot | integrator | T | comparison | d/dq0 | d/dqd0 | d/dτ |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        for k in keys:
            v = r[k]
            lines.append(f"| {r['robot']} | {r['integrator']} | {r['steps']} | "
                         f"{k.replace('_', ' ')} | {v['q0']:.1e} | {v['qd0']:.1e} | "
                         f"{v['tau']:.1e} |")
    return "\n".join(lines) + "\n"


def markdown(res: dict) -> str:
    parts = [f"# MJX / MuJoCo ground truth\n\nDevice: {res['device']}; jax {res['jax']}, "
             f"mujoco {res['mujoco']}. dt = {res['config']['dt']} s. Errors are max over the "
             "batch and the joints; `mujoco_c_ulp` is MuJoCo C with one ulp of noise "
             "on q and q̇ after every step: the floor float64 rounding alone reaches on "
             "these dynamics."
             + (" Relative errors of q̈, M, inverse dynamics (ID) are at MuJoCo's states every "
                f"{res['config']['dynamics_every']} steps." if res['config']['dynamics_every']
                else "") + "\n"]
    if res.get("compare"):
        parts += ["## Per robot: every simulator\n", G.summary_table(res["compare"]),
                  "\n![q errors](errors_q.png)\n\n![q̇ errors](errors_qd.png)\n"]
    if res.get("batched"):
        parts += ["## Full-size batches, one call per side\n", _batched_table(res["batched"])]
    if res.get("long_horizon"):
        parts += ["## Long horizon\n", G.summary_table([res["long_horizon"]]),
                  "\n![long horizon](long_horizon.png)\n"]
    if res.get("energy"):
        e = res["energy"]
        parts += ["## Energy drift of the unforced double pendulum\n",
                  "| dt | " + " | ".join(e) + " |\n| --- |" + " --- |" * len(e)]
        for i, dt in enumerate(e["rk4"]["dts"]):
            parts.append(f"| {dt:g} | " + " | ".join(f"{v['drift'][i]:.2e}" for v in e.values())
                         + " |")
        parts += ["| fitted slope | " + " | ".join(f"{v['slope']:.2f}" for v in e.values())
                  + " |", "\n![energy drift](energy_drift.png)\n"]
    if res.get("gradients"):
        parts += ["## Gradients of the final state (max |ΔJ| / max |J|)\n",
                  _gradient_table(res["gradients"])]
    return "\n".join(parts) + "\n"


def run(cfg: dict, quick: bool = False) -> dict:
    if quick:  # a smoke run: tiny batches and horizons (of the sections the config has)
        small = {"compare": lambda c: {**c, "batch": 2, "robots": c["robots"][:1]},
                 "batched": lambda c: {**c, "batch": 4, "robots": c["robots"][:1]},
                 "long_horizon": lambda c: {**c, "batch": 2, "steps": 100},
                 "energy": lambda c: {**c, "horizon": 0.1},
                 "gradients": lambda c: {**c, "steps": 10}}
        cfg = {**cfg, "steps": 50,
               **{k: shrink(cfg[k]) for k, shrink in small.items() if cfg.get(k)}}
    import mujoco

    res = {"device": _device(), "jax": jax.__version__, "mujoco": mujoco.__version__,
           "config": cfg}
    out = pathlib.Path(cfg["out_dir"])
    out.mkdir(parents=True, exist_ok=True)
    if cfg.get("compare"):
        res["compare"] = run_compare(cfg, cfg["compare"], cfg["steps"], "compare")
        G.plot_errors(res["compare"], out / "errors_q.png", "q_err")
        G.plot_errors(res["compare"], out / "errors_qd.png", "qd_err")
    if cfg.get("batched"):
        res["batched"] = run_compare(cfg, cfg["batched"], cfg["steps"], "batched")
    if cfg.get("long_horizon"):
        lh = cfg["long_horizon"]
        res["long_horizon"] = run_compare(
            cfg, {"robots": [lh["robot"]], "batch": lh["batch"], "integrators": [lh["integrator"]],
                  "simulators": ["toolkit_float64", "mujoco_c", "mujoco_c_ulp"]},
            lh["steps"], "long horizon")[0]
        G.plot_errors([res["long_horizon"]], out / "long_horizon.png", "q_err")
    if cfg.get("energy"):
        res["energy"] = run_energy(cfg)
        plot_energy(res["energy"], out / "energy_drift.png")
    if cfg.get("gradients"):
        res["gradients"] = run_gradients(cfg)
    (out / "mjx_groundtruth.json").write_text(json.dumps(res, indent=1))
    (out / "mjx_groundtruth.md").write_text(markdown(res))
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="configs/mjx_groundtruth.yaml")
    ap.add_argument("--quick", action="store_true", help="tiny smoke run of every part")
    ap.add_argument("--out-dir", help="override the config's out_dir")
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    if args.out_dir:
        cfg["out_dir"] = args.out_dir
    res = run(cfg, quick=args.quick)
    print(markdown(res))
    _say(f"wrote {cfg['out_dir']}/mjx_groundtruth.json and mjx_groundtruth.md")


if __name__ == "__main__":
    main()
