"""Selig, "Curves of stationary acceleration in SE(3)": Figures 1–3, the closed-form-vs-solver
error table, fitted convergence orders, and interpolation costs against two baselines."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

TITLE = "Selig: curves of stationary acceleration in SE(3)"


def _frames_2d(ax, G, scale):
    R = np.asarray(G.rotation.as_matrix())
    p = np.asarray(G.translation)
    for k in range(len(p)):
        for axis, colour in ((0, "tab:red"), (1, "tab:blue")):
            q = p[k] + scale * R[k, :, axis]
            ax.plot([p[k, 0], q[0]], [p[k, 1], q[1]], color=colour, lw=1.2)


def _frames_3d(ax, origins, R, scale):
    for k in range(len(origins)):
        for axis, colour in ((0, "tab:red"), (1, "tab:green"), (2, "tab:blue")):
            q = origins[k] + scale * R[k, :, axis]
            ax.plot(*zip(origins[k], q), color=colour, lw=1.0)


def _figure1(out: pathlib.Path) -> str:
    """Eq. 66 with v ⟂ ω: a unit circle rolling on a line; the body origin traces a cycloid."""
    import matplotlib.pyplot as plt

    from lietorch_cartan.curves import closed_form as cf

    def curve(t):
        return cf.translation_rotation(t, [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0])
    G, _ = curve(jnp.linspace(0.0, 4 * np.pi, 29))
    Gd, _ = curve(jnp.linspace(0.0, 4 * np.pi, 400))
    fig, ax = plt.subplots(figsize=(8, 2.8))
    ax.plot(Gd.translation[:, 0], Gd.translation[:, 1], color="0.6", lw=0.8)
    _frames_2d(ax, G, 0.35)
    ax.set_aspect("equal")
    ax.set_title("Fig. 1: stationary-acceleration motion in the plane (eq. 66, cycloid)")
    fig.tight_layout()
    fig.savefig(out / "selig_fig1_cycloid.png", dpi=110)
    plt.close(fig)
    return "selig_fig1_cycloid.png"


def _figure2(out: pathlib.Path) -> str:
    """Eq. 91: two screws with perpendicular axes meeting at the origin; pitch 0 about the
    horizontal (x) axis, 0.3 about the vertical (z) axis. Frames of the body point (0, 1, 0)."""
    import matplotlib.pyplot as plt

    from lietorch_cartan.curves import closed_form as cf

    G, _ = cf.two_screws(jnp.linspace(0.0, 6.0, 40), [0.0, 0.0, 0.6], [0, 0, 0], 0.3,
                         [1.2, 0.0, 0.0], [0, 0, 0], 0.0)
    origins = np.asarray(G @ jnp.broadcast_to(jnp.array([0.0, 1.0, 0.0]), (40, 3)))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot([0, 0], [0, 0], [-0.5, 1.6], color="k", lw=3)
    ax.plot([-1.2, 1.2], [0, 0], [0, 0], color="k", lw=3)
    ax.plot(*origins.T, color="0.6", lw=0.8)
    _frames_3d(ax, origins, np.asarray(G.rotation.as_matrix()), 0.25)
    ax.set_title("Fig. 2: two perpendicular screws meeting (eq. 91)")
    fig.tight_layout()
    fig.savefig(out / "selig_fig2_two_screws.png", dpi=110)
    plt.close(fig)
    return "selig_fig2_two_screws.png"


def _figure3(out: pathlib.Path, integrate: Callable) -> tuple[str, float]:
    """§9: Frenet–Serret motion with κ = t/2 + 1, τ = t: the frame integration (closed form)
    and the stationary-acceleration solver from its initial state, overlaid. (21 samples, the
    shapes already compiled for the error table; the line is the cubic Hermite through the
    samples with the exact tangents ṗ = t.)"""
    import matplotlib.pyplot as plt
    import scipy.interpolate

    from lietorch_cartan.curves import closed_form as cf

    ts = jnp.linspace(0.0, 6.0, 21)
    G, V, dV, ddV = cf.frenet_serret_motion(ts, jet=True)
    res = integrate(G[0], V[0], dV[0], ddV[0], ts, 6.0 / 3000)
    err = float(np.abs(np.asarray(res.G.translation) - np.asarray(G.translation)).max())
    p = np.asarray(G.translation)
    R = np.asarray(G.rotation.as_matrix())
    line = scipy.interpolate.CubicHermiteSpline(np.asarray(ts), p, R[:, :, 0])(
        np.linspace(0.0, 6.0, 400))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*line.T, color="k", lw=1.5, label="Frenet–Serret frame equations")
    q = np.asarray(res.G.translation)
    ax.plot(*q.T, "o", ms=3, color="tab:orange", label="stationary-acceleration solver")
    _frames_3d(ax, p[::2], R[::2], 0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Fig. 3: Frenet–Serret motion, κ = t/2 + 1, τ = t")
    fig.tight_layout()
    fig.savefig(out / "selig_fig3_frenet_serret.png", dpi=110)
    plt.close(fig)
    return "selig_fig3_frenet_serret.png", err


def _error_table(progress) -> tuple[str, Callable]:
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.curves.invariants import first_integral
    from lietorch_cartan.curves.stationary import integrate_stationary_acceleration

    ts = jnp.linspace(0.0, 2.0, 21)
    integrate = jax.jit(lambda G0, V0, dV0, ddV0, ts, dt: integrate_stationary_acceleration(
        G0, V0, dV0, ddV0, ts, dt=dt))
    rows = ["| curve | eq. | group | stationary | max ‖log(G G_cf⁻¹)‖ | max ‖V − V_cf‖ "
            "| max ‖X(t) − X(0)‖ |", "|---|---|---|---|---|---|---|"]
    for ex in cf.examples():
        progress(f"closed form: {ex.name}")
        G, V, dV, ddV = cf.example_jet(ex, ts)
        y0 = jax.tree_util.tree_map(lambda x: jnp.array(x[0], dtype=jnp.float64), (G, V, dV, ddV))
        res = integrate(*y0, ts, 2.0 / 1900)
        eG = float(np.abs((res.G @ G.inverse()).log()).max())
        eV = float(np.abs(res.V - V).max())
        X = first_integral(G, ddV)
        dev = float(np.abs(X - X[0]).max())
        rows.append(f"| {ex.name} | {ex.equation} | {ex.group.__name__} | "
                    f"{'yes' if ex.stationary else '**no**'} | {eG:.1e} | {eV:.1e} | {dev:.1e} |")
    return "\n".join(rows), integrate


def _convergence_table(progress) -> str:
    from lietorch_cartan.curves.solvers import CF4, CG3, RKMK4, RKMK45, LieODETerm
    from lietorch_cartan.curves.stationary import first_integral_vf
    from lietorch_cartan.groups import SE3

    X = jnp.array([0.4, -0.2, 0.5, 0.3, 0.1, -0.7])
    y0 = (SE3.exp(jnp.array([0.3, 0.1, -0.2, 1.0, 2.0, 3.0])),
          jnp.array([0.3, -0.5, 0.8, 0.2, 0.4, -0.1]), jnp.array([0.5, 0.2, -0.3, 0.1, -0.6, 0.3]))

    def make(solver):
        return jax.jit(lambda dt: diffrax.diffeqsolve(
            LieODETerm(first_integral_vf), solver, 0.0, 2.0, dt, y0, args=X,
            max_steps=4096).ys)

    ref = make(RKMK45())(2.0 / 2000)
    rows = ["| solver | steps → error | fitted order |", "|---|---|---|"]
    for solver, steps in ((RKMK4(), (25, 50, 100, 200)), (CF4(), (25, 50, 100, 200)),
                          (CG3(), (25, 50, 100, 200)), (RKMK45(), (20, 30, 40, 60))):
        progress(f"convergence: {type(solver).__name__}")
        f = make(solver)
        errs = []
        for n in steps:
            G, V, dV = f(2.0 / n)
            errs.append(max(float(np.abs((G[-1] @ ref[0][-1].inverse()).log()).max()),
                            float(np.abs(V - ref[1]).max()), float(np.abs(dV - ref[2]).max())))
        order = -np.polyfit(np.log(steps), np.log(errs), 1)[0]
        pairs = ", ".join(f"{n}: {e:.1e}" for n, e in zip(steps, errs))
        rows.append(f"| {type(solver).__name__} | {pairs} | {order:.2f} |")
    return "\n".join(rows)


def _cost_table(progress) -> str:
    from lietorch_cartan.curves.interpolate import hermite_so3xr3, interpolate, screw_motion
    from lietorch_cartan.curves.invariants import acceleration_cost, jerk_cost
    from lietorch_cartan.groups import SE3

    G0 = SE3.exp(jnp.array([0.1, 0.2, -0.3, 0.5, 0.0, 0.2]))
    G1 = SE3.exp(jnp.array([0.8, -0.4, 0.6, 1.0, 1.2, -0.5]))
    V0 = jnp.array([0.2, 0.0, 0.5, 0.3, -0.2, 0.1])
    V1 = jnp.array([-0.3, 0.4, 0.1, 0.0, 0.5, 0.2])
    T = 1.3
    ts = jnp.linspace(0.0, T, 101)
    progress("interpolate (shooting)")
    curve = jax.jit(interpolate)(G0, G1, V0, V1, T)
    stationary = jax.jit(jax.vmap(curve))(ts)[1:]

    def jet_of(fn):
        V = lambda t: fn(t)[1]  # noqa: E731
        dV = jax.jacfwd(V)
        return jax.jit(jax.vmap(lambda t: (V(t), dV(t), jax.jacfwd(dV)(t))))(ts)

    progress("baselines")
    curves = {
        "stationary acceleration (`interpolate`)": stationary,
        "cubic Hermite in SO(3) × ℝ³": jet_of(lambda t: hermite_so3xr3(t, G0, G1, V0, V1, T)),
        "screw motion (geodesic)": jet_of(lambda t: screw_motion(t, G0, G1, T)),
    }
    eye = jnp.eye(6)
    rot = jnp.diag(jnp.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]))
    rows = ["| curve | ½∫‖ω̇‖² | ½∫⟨V̇,V̇⟩_Q₀ | ½∫‖V̇‖² | ½∫‖jerk_ω‖² | ½∫‖jerk‖² "
            "| end-velocity error |", "|---|---|---|---|---|---|---|"]
    for name, (V, dV, ddV) in curves.items():
        cols = [acceleration_cost(SE3, dV, ts, Q=rot), acceleration_cost(SE3, dV, ts, 0.0, 1.0),
                acceleration_cost(SE3, dV, ts, Q=eye), jerk_cost(SE3, V, dV, ddV, ts, Q=rot),
                jerk_cost(SE3, V, dV, ddV, ts, Q=eye)]
        vel = max(float(np.abs(V[0] - V0).max()), float(np.abs(V[-1] - V1).max()))
        rows.append(f"| {name} | " + " | ".join(f"{float(c):.4f}" for c in cols)
                    + f" | {vel:.1e} |")
    return "\n".join(rows)


def run(out_dir: pathlib.Path, progress) -> str:
    out = pathlib.Path(out_dir)
    if not jax.config.jax_enable_x64:
        raise RuntimeError("the Selig reproduction is a float64 study: enable jax_enable_x64")
    progress("figure 1")
    f1 = _figure1(out)
    progress("figure 2")
    f2 = _figure2(out)
    table, integrate = _error_table(progress)
    progress("figure 3")
    f3, fs_err = _figure3(out, integrate)
    conv = _convergence_table(progress)
    costs = _cost_table(progress)
    return f"""
Velocity convention V = Ġ G⁻¹ (spatial, Selig eq. 17), Ġ = V G. Solver: RKMK4 in diffrax,
states on the group (G advanced by exp(Θ)·G), samples by dense output on the group.

![Figure 1]({f1})
![Figure 2]({f2})
![Figure 3]({f3})

Figure 3: the stationary-acceleration solver started from the Frenet–Serret motion's initial
state (V, V̇, V̈ at t = 0) stays on the curve integrated from the frame equations to
{fs_err:.1e} over t ∈ [0, 6].

### Closed forms vs solver (float64, t ∈ [0, 2], RKMK4, dt = 2/1900, 21 samples)

X(t) = G⁻¹V̈G (eq. 59) must be constant on a curve of stationary acceleration; the two
counter-examples (oblique bevel-gear axes, offset screw axes) are not stationary, so the solver
started from their initial state leaves them.

{table}

### Convergence on a non-commuting SE(3) problem (V̈ = Ad(G) X), errors against RKMK45 at dt = 1e-3

{conv}

### Interpolation: acceleration cost and jerk through the same data

G0, G1, V0, V1 generic, T = 1.3; costs by Simpson's rule on 101 samples. ω̇ is the rotational
part (the Killing form Q_∞ gives −2·½∫‖ω̇‖²); Q₀ is the Klein form (indefinite); jerk is
∇_V∇_V V = V̈ − ½[V, V̇] (eq. 40 with its sign corrected for spatial V). The screw motion has
constant V (zero cost) but misses the end velocities.

{costs}
"""
