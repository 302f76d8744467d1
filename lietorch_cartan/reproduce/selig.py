"""Selig, "Curves of stationary acceleration in SE(3)": Figures 1–3, the closed-form-vs-solver
error table, fitted convergence orders, and interpolation costs against two baselines."""

from __future__ import annotations

import functools
import pathlib
from collections.abc import Callable

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .claims import check, erratum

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


def _axes_legend_3d(ax, thick: str | None, frame=("body x", "body y", "body z")) -> None:
    """Axis labels (length units) and a legend naming the frame colours (and thick lines)."""
    if thick:
        ax.plot([], [], color="k", lw=3, label=thick)
    for name, colour in zip(frame, ("tab:red", "tab:green", "tab:blue")):
        ax.plot([], [], color=colour, lw=1.0, label=name)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z (length units)")
    ax.legend(loc="upper left", fontsize=7)


def figure1_curve(t):
    """Fig. 1's motion: eq. 66 with v = (1, 0, 0) ⟂ ω = (0, 0, −1) about the line through
    (0, 1, 0): a unit circle rolling on the x-axis."""
    from lietorch_cartan.curves import closed_form as cf

    return cf.translation_rotation(t, [1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0])


def figure1_claims(n: int = 400) -> dict[str, float]:
    """Fig. 1 / the text before it: for v ⟂ ω the motion of eq. 66 is planar and "the origin,
    where the lines meet, traces out a cycloid". On the figure's own curve (``figure1_curve``,
    t ∈ [0, 4π], n samples): the body origin against the cycloid (t − sin t, 1 − cos t, 0) of
    a unit circle rolling on y = 0, and the body's rotation against a rotation by −t about z
    (closed forms; O(10) lengths: 1e-13)."""
    from scipy.spatial.transform import Rotation

    ts = np.linspace(0.0, 4 * np.pi, n)
    G, _ = figure1_curve(jnp.asarray(ts))
    p = np.asarray(G.translation)
    cycloid = np.stack([ts - np.sin(ts), 1 - np.cos(ts), np.zeros_like(ts)], -1)
    R = np.asarray(G.rotation.as_matrix())
    out = {"Fig. 1: origin vs cycloid": float(np.abs(p - cycloid).max()),
           "Fig. 1: rotation vs exp(−t ẑ)": float(np.abs(
               R - Rotation.from_rotvec(-ts[:, None] * np.eye(3)[2]).as_matrix()).max())}
    check("Selig", "Fig. 1", "eq. 66 with v ⟂ ω (the figure's curve): the body origin traces the "
          "cycloid (t − sin t, 1 − cos t, 0) of a unit circle rolling on a line",
          "curves.closed_form.translation_rotation", "closed form",
          out["Fig. 1: origin vs cycloid"], 1e-13)
    check("Selig", "Fig. 1 (planar)", "… and the body turns in the plane: R(t) = exp(−t ẑ) "
          "(scipy)", "curves.closed_form.translation_rotation", "closed form",
          out["Fig. 1: rotation vs exp(−t ẑ)"], 1e-13)
    return out


def _figure1(out: pathlib.Path) -> str:
    """Eq. 66 with v ⟂ ω: a unit circle rolling on a line; the body origin traces a cycloid."""
    import matplotlib.pyplot as plt

    curve = figure1_curve
    G, _ = curve(jnp.linspace(0.0, 4 * np.pi, 29))
    Gd, _ = curve(jnp.linspace(0.0, 4 * np.pi, 400))
    fig, ax = plt.subplots(figsize=(8, 2.8))
    ax.plot(Gd.translation[:, 0], Gd.translation[:, 1], color="0.6", lw=0.8)
    _frames_2d(ax, G, 0.35)
    ax.plot([], [], color="0.6", lw=0.8, label="body origin (cycloid)")
    ax.plot([], [], color="tab:red", label="body x-axis")
    ax.plot([], [], color="tab:blue", label="body y-axis")
    ax.set_aspect("equal")
    ax.set_xlabel("x (length units)")
    ax.set_ylabel("y (length units)")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title("Fig. 1: stationary-acceleration motion in the plane (eq. 66, cycloid)")
    fig.tight_layout()
    fig.savefig(out / "selig_fig1_cycloid.png", dpi=110)
    plt.close(fig)
    return "selig_fig1_cycloid.png"


#: Fig. 2's two screws (eq. 91): axis z with pitch 0.3, axis x with pitch 0, meeting at 0
FIG2 = dict(direction1=(0.0, 0.0, 0.6), point1=(0.0, 0.0, 0.0), pitch1=0.3,
            direction2=(1.2, 0.0, 0.0), point2=(0.0, 0.0, 0.0), pitch2=0.0)


def figure2_curve(t, jet=False, **changes):
    """The curve drawn in Fig. 2 (``FIG2``; ``changes`` override its parameters)."""
    from lietorch_cartan.curves import closed_form as cf

    return cf.two_screws(t, **{**FIG2, **changes}, jet=jet)


def _figure2(out: pathlib.Path) -> str:
    """Eq. 91: two screws with perpendicular axes meeting at the origin; pitch 0 about the
    horizontal (x) axis, 0.3 about the vertical (z) axis. Frames of the body point (0, 1, 0)."""
    import matplotlib.pyplot as plt

    G, _ = figure2_curve(jnp.linspace(0.0, 6.0, 40))
    origins = np.asarray(G @ jnp.broadcast_to(jnp.array([0.0, 1.0, 0.0]), (40, 3)))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot([0, 0], [0, 0], [-0.5, 1.6], color="k", lw=3)
    ax.plot([-1.2, 1.2], [0, 0], [0, 0], color="k", lw=3)
    ax.plot(*origins.T, color="0.6", lw=0.8, label="path of the body point (0, 1, 0)")
    _frames_3d(ax, origins, np.asarray(G.rotation.as_matrix()), 0.25)
    _axes_legend_3d(ax, "screw axes (z: pitch 0.3, x: pitch 0)")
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
    _axes_legend_3d(ax, None, ("tangent t", "normal n", "binormal b"))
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
        _closed_form_claims(ex, eG, eV, dev)
        rows.append(f"| {ex.name} | {ex.equation} | {ex.group.__name__} | "
                    f"{'yes' if ex.stationary else '**no**'} | {eG:.1e} | {eV:.1e} | {dev:.1e} |")
    return "\n".join(rows), integrate


#: examples whose "closed form" integrates the frame equations (RK4, 256 steps on [0, 2]:
#: h⁴ ≈ 4e-9 times the curves' derivative bounds) rather than evaluating formulas
_INTEGRATED = ("Frenet", "Bishop")


def _closed_form_claims(ex, eG: float, eV: float, dev: float) -> None:
    """Stationary examples: X = G⁻¹V̈G constant to rounding (1e-12, O(1) values; 1e-6 for the
    integrated frame motions) and the solver on the curve (RKMK4, dt ≈ 1.05e-3: dt⁴ ≈ 1.2e-12
    times derivative bounds ≲ 1e4 ⇒ 1e-8; 1e-6 against the integrated ones).
    Counter-examples: X must vary by ≥ 1e-2 (their X(t) changes by O(1))."""
    integrated = any(k in ex.name for k in _INTEGRATED)
    where = f"curves.closed_form ({ex.group.__name__})"
    label = f"eq. {ex.equation}"
    if not ex.stationary:
        check("Selig", label, f"{ex.name}: not stationary, G⁻¹V̈G varies", where, "invariant",
              dev, 1e-2, bound="lower")
        return
    check("Selig", label, f"{ex.name} ({ex.group.__name__}): G⁻¹V̈G constant (eq. 59)", where,
          "invariant", dev, 1e-6 if integrated else 1e-12)
    check("Selig", "eq. 56", f"solver from {ex.name}'s initial jet stays on it "
          f"({ex.group.__name__})", "curves.stationary.integrate_stationary_acceleration",
          "closed form", max(eG, eV), 1e-6 if integrated else 1e-8)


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
        nominal = {"CG3": 3, "RKMK45": 5}.get(type(solver).__name__, 4)
        check("toolkit", "solver order", f"{type(solver).__name__}: fitted convergence order "
              f"within 0.5 of {nominal}", f"curves.solvers.{type(solver).__name__}",
              "finite differences", abs(order - nominal), 0.5)
        pairs = ", ".join(f"{n}: {e:.1e}" for n, e in zip(steps, errs))
        rows.append(f"| {type(solver).__name__} | {pairs} | {order:.2f} |")
    return "\n".join(rows)


def _cost_table(progress) -> str:
    from lietorch_cartan.curves.interpolation import hermite_so3xr3, solve_bvp, screw_motion
    from lietorch_cartan.curves.invariants import acceleration_cost, jerk_cost
    from lietorch_cartan.groups import SE3

    G0 = SE3.exp(jnp.array([0.1, 0.2, -0.3, 0.5, 0.0, 0.2]))
    G1 = SE3.exp(jnp.array([0.8, -0.4, 0.6, 1.0, 1.2, -0.5]))
    V0 = jnp.array([0.2, 0.0, 0.5, 0.3, -0.2, 0.1])
    V1 = jnp.array([-0.3, 0.4, 0.1, 0.0, 0.5, 0.2])
    T = 1.3
    ts = jnp.linspace(0.0, T, 101)
    progress("solve_bvp (shooting)")
    curve = jax.jit(solve_bvp)(G0, G1, V0, V1, T)
    stationary = jax.jit(jax.vmap(curve))(ts)[1:]

    def jet_of(fn):
        V = lambda t: fn(t)[1]  # noqa: E731
        dV = jax.jacfwd(V)
        return jax.jit(jax.vmap(lambda t: (V(t), dV(t), jax.jacfwd(dV)(t))))(ts)

    progress("baselines")
    curves = {
        "stationary acceleration (`solve_bvp`)": stationary,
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


def eq40_erratum(S) -> None:
    """Eq. 40 on SO(3) ⊂ ℝ³ˣ³ with the Frobenius (bi-invariant) metric: the Levi-Civita
    jerk is the projected derivative of the projected R̈; its spatial coordinates against
    V̈ ∓ ½[V, V̇] along R(t) = exp(S(t)[:3]) (tolerance 1e-12, exact autodiff)."""
    from lietorch_cartan.curves import invariants as inv
    from lietorch_cartan.curves.solvers import group_bracket
    from lietorch_cartan.groups import SO3

    from .claims import erratum

    tol = 1e-12
    R = lambda t: SO3.exp(S(t)[:3]).as_matrix()  # noqa: E731
    proj = lambda Rm, M: 0.5 * (M - Rm @ M.T @ Rm)  # noqa: E731
    acc = lambda t: proj(R(t), jax.jacfwd(jax.jacfwd(R))(t))  # noqa: E731
    Vs = lambda t: SO3.vee(jax.jacfwd(R)(t) @ R(t).T)  # noqa: E731
    jet = jax.jit(lambda t: (SO3.vee(proj(R(t), jax.jacfwd(acc)(t)) @ R(t).T), Vs(t),
                             jax.jacfwd(Vs)(t), jax.jacfwd(jax.jacfwd(Vs))(t)))
    j, v, dv, ddv = jet(0.4)
    erratum("Selig", "eq. 40", "∇_V∇_V V = V̈ + ½[V, V̇]",
            "V̈ − ½[V, V̇] for the spatial V = ĠG⁻¹ (+ holds for the body velocity)",
            "Levi-Civita jerk on SO(3) ⊂ ℝ³ˣ³ (projected derivative), t = 0.4",
            "curves.invariants.jerk",
            np.abs(j - (ddv + 0.5 * group_bracket(SO3, v, dv))).max(),
            np.abs(j - inv.jerk(SO3, v, dv, ddv)).max(), tol)


def errata_claims() -> None:
    """Selig's errata, each printed form beside its correction on generic data (all exact
    autodiff in float64, O(1) values: tolerance 1e-12 ≈ 4500 ε₆₄)."""
    from lietorch_cartan import algebra
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.curves import invariants as inv
    from lietorch_cartan.groups import SE3

    from .claims import erratum

    tol = 1e-12
    s0, s1, s2 = (jnp.array(v) for v in ([0.3, -0.2, 0.5, 0.1, 0.4, -0.3],
                                          [0.7, 0.4, -0.6, 0.5, -0.2, 0.8],
                                          [-0.5, 0.9, 0.3, -0.4, 0.6, 0.2]))
    S = lambda t: s0 + t * s1 + t * t * s2  # noqa: E731
    dS = s1 + 2 * 0.7 * s2
    # eq. 14 / 15: d/dt e^{S(t)} = S_d e^{S(t)}, S_d = dexp(S) Ṡ (printed: e^{θ(t)S}, S_d = θ̇S)
    V = jax.jit(lambda t: SE3.vee(jax.jacfwd(lambda u: SE3.exp(S(u)).as_matrix())(t)
                                  @ jnp.linalg.inv(SE3.exp(S(t)).as_matrix())))(0.7)
    erratum("Selig", "eq. 14", "d/dt e^{θ(t)S} (fixed S: S_d = θ̇S, the brackets vanish)",
            "d/dt e^{S(t)} = S_d e^{S(t)}, S_d = Σ ad(S)ⁱṠ/(i+1)! (eq. 15)",
            "V = Ġ G⁻¹ of G = exp(S(t)), S quadratic in t, at t = 0.7, against S_d",
            "algebra.dexp", np.abs(V - dS).max(),
            np.abs(V - algebra.dexp(S(0.7), "se3") @ dS).max(), tol)

    eq40_erratum(S)

    # eq. 61: V⁽³⁾ = V GXG⁻¹ − GXG⁻¹V = [V, V̈] (printed with +), on the stationary Fig. 2
    # curve; V, V̈ in closed form (eqs. 87–89), V⁽³⁾ by autodiff of V̈, all as 4×4 matrices
    fig2 = lambda t: cf.two_screws(t, [0.0, 0.0, 0.6], [0, 0, 0], 0.3,  # noqa: E731
                                   [1.2, 0.0, 0.0], [0, 0, 0], 0.0, jet=True)
    V, _, ddV = (SE3.hat(x) for x in fig2(0.9)[1:])
    dddV = SE3.hat(jax.jacfwd(lambda t: fig2(t)[3])(0.9))
    erratum("Selig", "eq. 61", "V⁽³⁾ = V GXG⁻¹ + GXG⁻¹ V",
            "V⁽³⁾ = V GXG⁻¹ − GXG⁻¹ V = [V, V̈] (dG⁻¹/dt = −G⁻¹V)",
            "4×4 matrices on the Fig. 2 curve (eq. 91, stationary), t = 0.9",
            "curves.closed_form.two_screws", np.abs(dddV - (V @ ddV + ddV @ V)).max(),
            np.abs(dddV - (V @ ddV - ddV @ V)).max(), tol)

    # eqs. 84–85: the particular integral's phase is δ (that of X = r(cos δ s₁ + sin δ s₂)),
    # not the complementary function's γ: G⁻¹V̈G must equal the prescribed X
    alpha, r, delta, gamma = 1.3, 0.6, 0.4, 1.5
    X_true = jnp.array([0.0, r * np.cos(delta), r * np.sin(delta)])

    def X_of(phase):
        curve = lambda t: cf.planar_motion(t, alpha, 0.2, A=0.5, gamma=gamma,  # noqa: E731
                                           r=r, delta=phase)
        ddV = jax.jacfwd(jax.jacfwd(lambda t: curve(t)[1]))(0.8)
        return inv.first_integral(curve(0.8)[0], ddV)

    X_of = jax.jit(X_of)
    erratum("Selig", "eqs. 84–85", "θ₁,₂ particular integral with phase αt + β + γ",
            "phase αt + β + δ (δ: the phase of X, eq. 78)",
            f"G⁻¹V̈G against X = r(cos δ, sin δ), r = {r}, δ = {delta}, γ = {gamma}, t = 0.8",
            "curves.closed_form.planar_motion", np.abs(X_of(gamma) - X_true).max(),
            np.abs(X_of(delta) - X_true).max(), tol)

    # eq. 86: "if ω₁ ≠ ω₂ then ω₁·ω₂ = 0" misses parallel axes (commuting rotations, X = 0)
    ts = jnp.linspace(0.0, 2.0, 9)
    G, _, _, ddV = cf.bevel_gears(ts, [0.0, 0.6, 0.8], [0.0, -1.2, -1.6], 1.0, 0.7, jet=True)
    X = inv.first_integral(G, ddV)
    check("Selig", "eq. 86 (parallel axes)", "bevel gears with parallel axes ω₂ = −2ω₁ are "
          "stationary too (they commute: one constant-rate rotation, X = 0), which the "
          "paper's 'ω₁·ω₂ = 0 is necessary' misses",
          "curves.closed_form.bevel_gears", "invariant", np.abs(X - X[0]).max(), tol)

    # §10: k̇₁k₂ − k₁k̇₂ = w gives α₁β₀ − α₀β₁ = w (printed α₀β₁ − α₁β₀)
    (a0, a1), (b0, b1) = (1.0, 0.5), (0.5, -0.25)
    ts = jnp.linspace(0.0, 2.0, 5)
    G, _, _, ddV = cf.bishop_motion(ts, (a0, a1), (b0, b1), jet=True)
    w = SE3.hat(inv.first_integral(G, ddV))[:, 1, 2]  # the (1, 2) entry of eq. 108
    erratum("Selig", "§10 (Bishop, eq. 108–112)", "α₀β₁ − α₁β₀ = w", "α₁β₀ − α₀β₁ = w",
            f"entry (1, 2) of G⁻¹V̈G on the Bishop move k₁ = {a0} + {a1}s, k₂ = {b0} {b1:+}s "
            "(RK4-integrated frame: tolerance 1e-6)", "curves.closed_form.bishop_motion",
            np.abs(w - (a0 * b1 - a1 * b0)).max(), np.abs(w - (a1 * b0 - a0 * b1)).max(), 1e-6)


def stationarity_claims(n: int = 401, T: float = 2.0) -> list[tuple[str, float]]:
    """Selig's central claim (eqs. 52–56): a solution of V⁽³⁾ + [V̈, V] = 0 makes
    J = ½∫⟨V̇, V̇⟩_Q dt stationary under every variation G_ε = exp(εη(t)) G(t) with η, η̇ = 0
    at the ends (G and V fixed there), for each bi-invariant Q_p; a non-stationary curve
    does not. Returns (curve, metric, |dJ/dε| / (‖Q‖∫|V̇||δV̇|dt)) rows."""
    from lietorch_cartan import algebra
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.curves.invariants import simpson
    from lietorch_cartan.groups import SE3

    ts = jnp.linspace(0.0, T, n)
    c0 = jnp.array([0.4, -0.3, 0.2, 0.5, 0.1, -0.6])
    c1 = jnp.array([-0.2, 0.5, 0.3, 0.1, -0.4, 0.2])
    eta = lambda t: (t * (T - t) / T**2) ** 3 * 20.0 * (c0 + t * c1)  # noqa: E731
    curves = {
        "two perpendicular screws meeting (eq. 91, stationary)": lambda t: cf.two_screws(
            t, [0.0, 0.0, 0.6], [0, 0, 0], 0.3, [1.2, 0.0, 0.0], [0, 0, 0], 0.0, jet=True),
        "translation × rotation (eq. 66, stationary, X = 0)": lambda t: cf.translation_rotation(
            t, [1.0, 0.3, 0.0], [0.0, 0.4, -1.0], jet=True),
        "bevel gears, oblique axes (eq. 86, not stationary)": lambda t: cf.bevel_gears(
            t, [0.0, 0.0, 1.0], [0.6, 0.0, 0.8], 1.0, 0.7, group=SE3, jet=True),
    }
    deta = jax.vmap(jax.jacfwd(eta))
    ddeta = jax.vmap(jax.jacfwd(jax.jacfwd(eta)))
    ad = jax.vmap(SE3.ad)

    @jax.jit
    def first_variation(jet, Qs):
        """dJ/dε at 0 from δV = η̇ + [η, V], δV̇ = η̈ + [η̇, V] + [η, V̇] (V_ε = dexp(εη)εη̇
        + Ad(exp(εη))V to first order), normalised; one value per metric in Qs."""
        _, V, dV = jet[:3]
        e, de, dde = jax.vmap(eta)(ts), deta(ts), ddeta(ts)
        ddV_var = dde + jnp.einsum("tij,tj->ti", ad(de), V) + jnp.einsum("tij,tj->ti", ad(e), dV)
        dJ = jax.vmap(lambda Q: simpson(jnp.einsum("ti,ij,tj->t", dV, Q, ddV_var), ts))(Qs)
        bound = simpson(jnp.linalg.norm(dV, axis=-1) * jnp.linalg.norm(ddV_var, axis=-1), ts)
        return jnp.abs(dJ) / (jnp.linalg.norm(Qs, 2, axis=(-2, -1)) * bound)

    metrics = ((1.0, 1.0), (0.0, 1.0))
    Qs = jnp.stack([algebra.bi_invariant_metric(a, b) for a, b in metrics])
    rows = []
    for name, curve in curves.items():
        ratios = first_variation(curve(ts), Qs)
        rows += [(name, f"Q_p, α = {a:g}, β = {b:g}", float(r))
                 for (a, b), r in zip(metrics, ratios)]
    return rows


def _stationarity_section() -> str:
    rows = stationarity_claims()
    for name, metric, ratio in rows:
        stationary = "not stationary" not in name
        # Simpson on 401 points of a degree-≲ 10 smooth integrand: h⁴·(bounds ≲ 1e3) ≈ 1e-6
        check("Selig", "eqs. 52–56 (central claim)",
              f"{name}: dJ/dε {'= 0' if stationary else '≠ 0'} under end-fixing variations, "
              f"{metric}", "curves.closed_form", "invariant",
              ratio, 1e-6 if stationary else 1e-3, bound="upper" if stationary else "lower")
    table = "\n".join(f"| {n} | {m} | {r:.1e} |" for n, m, r in rows)
    return ("Variations G_ε = exp(εη(t))G(t), η = 20(t(T − t)/T²)³(c₀ + c₁t) (η and η̇ vanish "
            "at t = 0, T = 2, so G and V are fixed at the ends); dJ/dε at ε = 0 by forward-mode "
            "the first variation (δV = η̇ + [η, V]), J by Simpson on 401 samples, normalised "
            "by ‖Q‖₂∫|V̇||δV̇|dt "
            "(Cauchy–Schwarz: 1 is the largest possible value).\n\n"
            "| curve | metric | normalised dJ/dε |\n|---|---|---|\n" + table)


# ---- point acceleration (§3, eqs. 25–31) -------------------------------------------------

def point_acceleration_claims(t0: float = 0.7) -> dict[str, float]:
    """Eqs. 27–31 on G = exp(S(t)), S quadratic in t (generic, non-commuting Ṡ, S): the
    velocity screw V = S_d = dexp(S)Ṡ (eqs. 15–17, ``algebra.dexp``) and V̇ (autodiff of it)
    give the velocity ṙ = ω × r + v (eq. 28) and the acceleration r̈ = ω̇ × r + v̇ + ω × (ω ×
    r) + ω × v (eq. 31; eq. 30 in 4×4 form) of the body point r(t) = G(t) r₀, against
    forward-mode derivatives of r(t) itself; and "acceleration is not a screw": V̇ alone
    misses r̈ by an O(1) amount. Exact autodiff, O(1) values: 1e-12."""
    from lietorch_cartan import algebra
    from lietorch_cartan.groups import SE3

    s0, s1, s2 = (jnp.array(v) for v in ([0.3, -0.2, 0.5, 0.1, 0.4, -0.3],
                                          [0.7, 0.4, -0.6, 0.5, -0.2, 0.8],
                                          [-0.5, 0.9, 0.3, -0.4, 0.6, 0.2]))
    r0 = jnp.array([0.4, -0.7, 1.1, 1.0])
    S = lambda t: s0 + t * s1 + t * t * s2  # noqa: E731
    V = lambda t: algebra.dexp(S(t), "se3") @ jax.jacfwd(S)(t)  # noqa: E731
    r = lambda t: SE3.exp(S(t)).as_matrix() @ r0  # noqa: E731

    @jax.jit
    def jet(t):
        return r(t), jax.jacfwd(r)(t), jax.jacfwd(jax.jacfwd(r))(t), V(t), jax.jacfwd(V)(t)

    p, dp, ddp, v, dv = (np.asarray(x) for x in jet(t0))
    w, u, dw, du, x = v[:3], v[3:], dv[:3], dv[3:], p[:3]
    eq28 = np.cross(w, x) + u
    eq31 = np.cross(dw, x) + du + np.cross(w, np.cross(w, x)) + np.cross(w, u)
    hat = lambda s: np.asarray(SE3.hat(jnp.asarray(s)))  # noqa: E731
    eq30 = (hat(dv) + hat(v) @ hat(v)) @ p
    import scipy.linalg

    eS_r0 = scipy.linalg.expm(hat(np.asarray(S(t0)))) @ np.asarray(r0)  # e^{S(t)}r₀, not G's
    eq29 = hat(dv) @ eS_r0 + hat(v) @ hat(v) @ eS_r0
    out = {"eq. 27 ((ṙ, 0) = S_d (r, 1))": float(np.abs(hat(v) @ p - dp).max()),
           "eq. 28 (ṙ = ω × r + v)": float(np.abs(eq28 - dp[:3]).max()),
           "eq. 30 ((Ṡ_d + S_d²) r)": float(np.abs(eq30 - ddp).max()),
           "eq. 31 (r̈ componentwise)": float(np.abs(eq31 - ddp[:3]).max()),
           "eq. 29 (Ṡ_d e^S r₀ + S_d² e^S r₀, e^S by scipy expm)": float(
               np.abs(eq29 - ddp).max()),
           "V̇ alone (ω̇ × r + v̇) vs r̈": float(np.abs(np.cross(dw, x) + du - ddp[:3]).max())}
    where = "algebra.dexp (S_d, eq. 15), groups.SE3"
    for key in list(out)[:5]:
        check("Selig", key.split(" (")[0], f"{key}: the point velocity/acceleration from the "
              "velocity screw = forward-mode derivatives of G(t)r₀", where, "closed form",
              out[key], 1e-12)
    check("Selig", "§3 (acceleration is not a screw)", "V̇ alone (ω̇ × r + v̇) misses r̈ by "
          "the S_d² term: |error| ≥ 1e-2", where, "closed form", out["V̇ alone (ω̇ × r + v̇) "
          "vs r̈"], 1e-2, bound="lower")
    return out


# ---- Levi-Civita connection and curvature of a bi-invariant metric (eqs. 24, 43, 49, 50) ---

def curvature_claims(n: int = 8, seed: int = 4) -> dict[str, float]:
    """The Levi-Civita connection of Q_p on left-invariant fields from the Koszul formula,
    2⟨∇_X Y, Z⟩ = ⟨[X, Y], Z⟩ − ⟨[Y, Z], X⟩ + ⟨[Z, X], Y⟩ (solved with Q_p: non-degenerate for
    β ≠ 0), against ∇_X Y = ½[X, Y] (eq. 24), torsion-free (eq. 45), ∇_X X = 0 (eq. 39); the curvature by its definition eq. 43,
    R(X, Y)W = −∇_X∇_Y W + ∇_Y∇_X W + ∇_[X,Y] W, with that connection, against eq. 50,
    ¼[[X, Y], W]; eq. 49 (⟨[X, Y], Z⟩ = ⟨X, [Y, Z]⟩); and the sectional curvature of SO(3)
    with ⟨x, y⟩ = x·y, −⟨R(X, Y)Y, X⟩ = 1/4 for orthonormal X, Y (SU(2) = S³ of radius 2:
    a unit-speed one-parameter subgroup closes after 4π). n random triples, O(1) values,
    linear solves with cond(Q_p) ≲ 10: 1e-12."""
    from lietorch_cartan import algebra
    from lietorch_cartan.curves.solvers import group_bracket
    from lietorch_cartan.groups import SE3, SO3

    rng = np.random.default_rng(seed)
    X, Y, W = (rng.normal(size=(n, 6)) for _ in range(3))
    br = lambda a, b: np.asarray(group_bracket(SE3, jnp.asarray(a), jnp.asarray(b)))  # noqa
    E = np.eye(6)
    res = {"eq. 49": 0.0, "eq. 24 (Koszul)": 0.0, "eq. 43 = eq. 50": 0.0,
           "eq. 45 (torsion-free)": 0.0, "eq. 39 (∇_X X = 0)": 0.0}
    for alpha, beta in ((1.0, 1.0), (0.0, 1.0), (-0.7, 2.5)):
        Q = np.asarray(algebra.bi_invariant_metric(alpha, beta))
        ip = lambda a, b, Q=Q: np.einsum("...i,ij,...j->...", a, Q, b)  # noqa: E731

        def nabla(a, b, Q=Q, ip=ip):
            rhs = 0.5 * np.stack([ip(br(a, b), E[k]) - ip(br(b, E[k]), a) + ip(br(E[k], a), b)
                                  for k in range(6)], -1)
            return np.linalg.solve(Q, rhs[..., None])[..., 0]

        res["eq. 49"] = max(res["eq. 49"], np.abs(ip(br(X, Y), W) - ip(X, br(Y, W))).max())
        res["eq. 45 (torsion-free)"] = max(res["eq. 45 (torsion-free)"], np.abs(
            nabla(X, Y) - nabla(Y, X) - br(X, Y)).max())
        res["eq. 39 (∇_X X = 0)"] = max(res["eq. 39 (∇_X X = 0)"], np.abs(nabla(X, X)).max())
        res["eq. 24 (Koszul)"] = max(res["eq. 24 (Koszul)"],
                                     np.abs(nabla(X, Y) - 0.5 * br(X, Y)).max())
        R = -nabla(X, nabla(Y, W)) + nabla(Y, nabla(X, W)) + nabla(br(X, Y), W)
        res["eq. 43 = eq. 50"] = max(res["eq. 43 = eq. 50"],
                                     np.abs(R - 0.25 * br(br(X, Y), W)).max())
    # SO(3), ⟨x, y⟩ = x·y: ∇ from the same Koszul formula, sectional curvature
    b3 = lambda a, b: np.asarray(group_bracket(SO3, jnp.asarray(a), jnp.asarray(b)))  # noqa

    def nabla3(a, b):
        return 0.5 * np.stack([np.sum(b3(a, b) * e, -1) - np.sum(b3(b, e) * a, -1)
                               + np.sum(b3(e, a) * b, -1) for e in np.eye(3)], -1)

    x, y = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
    R3 = -nabla3(x, nabla3(y, y)) + nabla3(y, nabla3(x, y)) + nabla3(b3(x, y), y)
    res["sectional curvature of SO(3) − 1/4"] = abs(-float(R3 @ x) - 0.25)
    where = "algebra.bi_invariant_metric, curves.solvers.group_bracket"
    for key, label, statement in (
            ("eq. 49", "eq. 49", "⟨[X, Y], Z⟩ = ⟨X, [Y, Z]⟩ for Q_p, three (α, β)"),
            ("eq. 24 (Koszul)", "eq. 24", "the Koszul (Levi-Civita) connection of Q_p on "
             "left-invariant fields is ½[X, Y]"),
            ("eq. 43 = eq. 50", "eqs. 43, 50", "the curvature eq. 43 of that connection is "
             "¼[[X, Y], W]"),
            ("sectional curvature of SO(3) − 1/4", "eq. 50 (so(3))", "sectional curvature "
             "of SO(3), ⟨x, y⟩ = x·y: 1/4 (SU(2) = S³ of radius 2)"),
            ("eq. 45 (torsion-free)", "eq. 45", "the connection is torsion-free: ∇_X Y − ∇_Y X "
             "= [X, Y]"),
            ("eq. 39 (∇_X X = 0)", "eq. 39", "∇_V V = ½[V, V] + V̇ = V̇: the Koszul connection "
             "of Q_p has ∇_X X = 0 on left-invariant fields")):
        check("Selig", label, statement, where, "invariant", res[key], 1e-12)
    return {k: float(v) for k, v in res.items()}


# ---- planar motions with X ≠ 0 (eqs. 75–81) ---------------------------------------------

def _planar_velocities(theta):
    """V, V̇, V̈ (eqs. 75–77 as printed) from θᵢ and derivatives, theta (4, 3): rows θ, θ̇, θ̈,
    θ⁽³⁾; coordinates (s₁, s₂, s₃)."""
    (t1, t2, t3), (d1, d2, d3), (a1, a2, a3), (j1, j2, j3) = theta
    V = np.array([d1 + d3 * t2, d2 - d3 * t1, d3])
    dV = np.array([a1 + d3 * d2 + a3 * t2, a2 - d3 * d1 - a3 * t1, a3])
    ddV = np.array([j1 + d3 * a2 + 2 * a3 * d2 + j3 * t2, j2 - d3 * a1 - 2 * a3 * d1 - j3 * t1,
                    j3])
    return V, dV, ddV


def planar_rhs(t, y, X, theta3):
    """Eqs. 79–81 as printed, solved for θ₁⁽³⁾, θ₂⁽³⁾: y = (θ₁, θ̇₁, θ̈₁, θ₂, θ̇₂, θ̈₂),
    X = (r, δ, φ), θ₃ = theta3(t) → (θ₃, θ̇₃, θ̈₃) (a cubic with θ₃⁽³⁾ = φ, eq. 79)."""
    r, delta, _ = X
    th3, d3, a3 = theta3(t)
    j1 = r * np.cos(th3 + delta) - d3 * y[5] - 2 * a3 * y[4]
    j2 = r * np.sin(th3 + delta) + d3 * y[2] + 2 * a3 * y[1]
    return np.array([y[1], y[2], j1, y[4], y[5], j2])


def planar_claims() -> dict[str, float]:
    """Eqs. 75–77 for arbitrary θᵢ(t) against forward-mode derivatives of V = ĠG⁻¹ of the 3×3
    matrices G = exp(θ₁s₁)exp(θ₂s₂)exp(θ₃s₃) (exact: 1e-12); and the planar case with X ≠ 0
    *and* φ ≠ 0 (θ₃ cubic, the case the paper leaves open): eqs. 80–81 integrated (DOP853,
    rtol = atol = 1e-12 on t ∈ [0, 2]), then G⁻¹V̈G (autodiff of the matrices along the
    solution's local cubic jets) must equal the prescribed X at every sample (integration
    error ≲ 1e-10 times derivative bounds: 1e-8)."""
    import scipy.integrate

    def G(th):
        c, s = jnp.cos(th[2]), jnp.sin(th[2])
        return jnp.array([[c, -s, th[0]], [s, c, th[1]], [0.0, 0.0, 1.0]])

    def jet(coeffs):
        """V, V̇, V̈ at s = 0 of θ(s) = Σ coeffs[k] s^k / k!, by autodiff of the matrices."""
        th = lambda s: sum(coeffs[k] * s**k / (1, 1, 2, 6)[k] for k in range(4))  # noqa
        V = lambda s: (lambda M: jnp.array([M[0, 2], M[1, 2], M[1, 0]]))(  # noqa: E731
            jax.jacfwd(lambda u: G(th(u)))(s) @ jnp.linalg.inv(G(th(s))))
        return jnp.stack([V(0.0), jax.jacfwd(V)(0.0), jax.jacfwd(jax.jacfwd(V))(0.0)])

    jets = jax.jit(jax.vmap(jet))
    Ad_inv = lambda th: np.array([  # noqa: E731 Ad(G⁻¹) on (s₁, s₂, s₃)
        [np.cos(th[2]), np.sin(th[2]), 0.0], [-np.sin(th[2]), np.cos(th[2]), 0.0], [0, 0, 1.0]]
    ) @ np.array([[1.0, 0.0, -th[1]], [0.0, 1.0, th[0]], [0.0, 0.0, 1.0]])
    # eqs. 75–77 on generic θ(t) at three times: Taylor coefficients of smooth θ
    rng = np.random.default_rng(7)
    generic = rng.normal(size=(9, 4, 3))  # nine, as the samples below: one compilation
    auto = np.asarray(jets(jnp.asarray(generic)))
    printed = np.stack([np.stack(_planar_velocities(c)) for c in generic])
    out = {"eqs. 75–77": float(np.abs(auto - printed).max())}
    # X = r(cos δ s₁ + sin δ s₂) + φ s₃ with φ ≠ 0
    X = (0.6, 0.4, 0.8)
    c3 = (0.2, 0.9, -0.3)  # θ₃ = c₀ + c₁t + c₂t² + φt³/6
    theta3 = lambda t: (c3[0] + c3[1] * t + c3[2] * t**2 + X[2] * t**3 / 6,  # noqa: E731
                        c3[1] + 2 * c3[2] * t + X[2] * t**2 / 2, 2 * c3[2] + X[2] * t)
    ts = np.linspace(0.0, 2.0, 9)
    sol = scipy.integrate.solve_ivp(planar_rhs, (0.0, 2.0), [0.1, 0.3, -0.2, -0.4, 0.5, 0.1],
                                    method="DOP853", t_eval=ts, rtol=1e-12, atol=1e-12,
                                    args=(X, theta3))
    coeffs = []
    for k, t in enumerate(ts):
        y = sol.y[:, k]
        th3 = theta3(t)
        d3 = planar_rhs(t, y, X, theta3)
        coeffs.append([[y[0], y[3], th3[0]], [y[1], y[4], th3[1]], [y[2], y[5], th3[2]],
                       [d3[2], d3[5], X[2]]])
    coeffs = np.asarray(coeffs)
    ddV = np.asarray(jets(jnp.asarray(coeffs)))[:, 2]
    Xt = np.stack([Ad_inv(c[0]) @ v for c, v in zip(coeffs, ddV)])
    X_true = np.array([X[0] * np.cos(X[1]), X[0] * np.sin(X[1]), X[2]])
    out["eqs. 79–81 (φ ≠ 0)"] = float(np.abs(Xt - X_true).max())
    check("Selig", "eqs. 75–77", "V, V̇, V̈ of G = exp(θ₁s₁)exp(θ₂s₂)exp(θ₃s₃) as printed = "
          "autodiff of ĠG⁻¹ (generic θ)", "(planar formulas, this report)", "closed form",
          out["eqs. 75–77"], 1e-12)
    check("Selig", "eqs. 78–81 (X ≠ 0, φ ≠ 0)", f"θ₃ cubic (θ₃⁽³⁾ = φ = {X[2]}) and θ₁, θ₂ "
          f"solving eqs. 80–81 numerically: G⁻¹V̈G = X = (r cos δ, r sin δ, φ), r = {X[0]}, "
          f"δ = {X[1]}, at 9 times in [0, 2]", "(eqs. 79–81 integrated, this report)",
          "closed form", out["eqs. 79–81 (φ ≠ 0)"], 1e-8)
    return out


# ---- Frenet–Serret and Bishop: the converse, the Cornu spiral, Bishop's w = 0 -----------

def _integrated_frame(omega_b, ts):
    """G(t) = (R(t), p(t)) of the frame motion with body twist ((ω_b(t)), (1, 0, 0)) from the
    identity: Ṙ = R ω̂_b, ṗ = R e₁ (a unit-speed curve), by SciPy's DOP853 at rtol = atol =
    1e-13 (an integrator independent of the library's RKMK), sampled at ``ts``."""
    import scipy.integrate

    def rhs(t, y):
        R = y[:9].reshape(3, 3)
        w = omega_b(t)
        W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        return np.concatenate([(R @ W).ravel(), R[:, 0]])

    sol = scipy.integrate.solve_ivp(rhs, (0.0, float(ts.max())), np.concatenate(
        [np.eye(3).ravel(), np.zeros(3)]), method="DOP853", t_eval=ts, rtol=1e-13, atol=1e-13)
    return sol.y[:9].T.reshape(-1, 3, 3), sol.y[9:].T


def _first_integral_fd(omega_b, ts, h):
    """G⁻¹V̈G (4×4, (T, 4, 4)) of the frame motion with body twist (ω_b(t), (1, 0, 0)): V =
    Ad(G)ξ_b from the integrated G, V̈ by the 5-point central difference (O(h⁴))."""
    shifts = (-2, -1, 0, 1, 2)
    grid = np.concatenate([ts + k * h for k in shifts])
    order = np.argsort(grid)
    R, p = (x[np.argsort(order)] for x in _integrated_frame(omega_b, grid[order]))
    w = np.stack([omega_b(t) for t in grid])
    Rw = np.einsum("tij,tj->ti", R, w)
    V = np.concatenate([Rw, np.cross(p, Rw) + R[:, :, 0]], -1).reshape(len(shifts), len(ts), 6)
    ddV = (-V[0] + 16 * V[1] - 30 * V[2] + 16 * V[3] - V[4]) / (12 * h * h)
    R0, p0 = R[2 * len(ts):3 * len(ts)], p[2 * len(ts):3 * len(ts)]
    om = np.einsum("tji,tj->ti", R0, ddV[:, :3])  # Ad(G⁻¹): Rᵀω, Rᵀ(v − p × ω)
    v = np.einsum("tji,tj->ti", R0, ddV[:, 3:] - np.cross(p0, ddV[:, :3]))
    X = np.zeros((len(ts), 4, 4))
    X[:, 0, 1], X[:, 0, 2], X[:, 1, 2] = -om[:, 2], om[:, 1], -om[:, 0]
    X[:, :3, :3] -= np.swapaxes(X[:, :3, :3], 1, 2)
    X[:, :3, 3] = v
    return X


def lie_algebra_claims() -> dict[str, float]:
    """§2's formulas (eqs. 4–8, 10–11, 13) on generic screws, and the first integrals of
    eq. 56 (eqs. 57–58) along the solver's curve. Eq. 8, ad(s₁)s₂ = [S₁, S₂] (the 4×4
    commutator), is the independent route for eq. 4's block matrix and eqs. 5–7; eqs. 10–11
    against scipy's ``expm`` in the 4×4 and the adjoint representation; eq. 13 (printed
    without the factor S) by autodiff; eq. 57, V̈ + [V̇, V] = C constant, and eq. 58,
    ⟨V̈, V̈⟩_Q constant for every Q_p, on the RKMK4 solution (dt = 1e-3: its O(h⁴) global
    error ≈ 1e-13 on O(1) jets; tolerance 1e-10)."""
    import scipy.linalg

    from lietorch_cartan import algebra
    from lietorch_cartan.curves.stationary import integrate_stationary_acceleration
    from lietorch_cartan.groups import SE3
    from lietorch_cartan.groups.base import hat3

    from .claims import erratum

    rng = np.random.default_rng(11)
    s1, s2, s3 = (jnp.asarray(rng.normal(size=6)) for _ in range(3))
    bracket = lambda a, b: algebra.bracket(a, b, "se3")  # noqa: E731  (the implementation)
    comm = lambda a, b: SE3.vee(SE3.hat(a) @ SE3.hat(b) - SE3.hat(b) @ SE3.hat(a))  # noqa: E731
    ad1, ad2 = SE3.ad(s1), SE3.ad(s2)
    block = jnp.block([[hat3(s1[:3]), jnp.zeros((3, 3))], [hat3(s1[3:]), hat3(s1[:3])]])
    out = {
        "eq. 8: ad(s₁)s₂ and [s₁, s₂] − [S₁, S₂]": float(max(
            jnp.abs(ad1 @ s2 - comm(s1, s2)).max(), jnp.abs(bracket(s1, s2) - comm(s1, s2)).max())),
        "eq. 4: ad(s) − [[Ω, 0], [U, Ω]]": float(jnp.abs(ad1 - block).max()),
        "eq. 5: ad([s₁, s₂]) − [ad s₁, ad s₂]": float(jnp.abs(
            SE3.ad(bracket(s1, s2)) - (ad1 @ ad2 - ad2 @ ad1)).max()),
        "eq. 6: [s₁, s₂] + [s₂, s₁]": float(jnp.abs(bracket(s1, s2) + bracket(s2, s1)).max()),
        "eq. 7: Jacobi": float(jnp.abs(bracket(s1, bracket(s2, s3)) + bracket(s2, bracket(s3, s1))
                                       + bracket(s3, bracket(s1, s2))).max()),
    }
    translation = jnp.concatenate([jnp.zeros(3), s1[3:]])
    out["eq. 10: e^S − (I + S), pure translation"] = float(max(
        np.abs(scipy.linalg.expm(np.asarray(SE3.hat(translation))) - np.eye(4)
               - np.asarray(SE3.hat(translation))).max(),
        np.abs(SE3.exp(translation).as_matrix() - jnp.eye(4) - SE3.hat(translation)).max()))
    unit, theta = jnp.concatenate([s1[:3] / jnp.linalg.norm(s1[:3]), jnp.zeros(3)]), 1.3
    rodrigues = lambda S: (np.eye(len(S)) + np.sin(theta) * S  # noqa: E731
                           + (1 - np.cos(theta)) * S @ S)
    group = SE3.exp(theta * unit)
    out["eq. 11: Rodrigues, 4×4 and adjoint"] = float(max(
        [np.abs(scipy.linalg.expm(theta * np.asarray(M)) - rodrigues(np.asarray(M))).max()
         for M in (SE3.hat(unit), SE3.ad(unit))]
        + [np.abs(np.asarray(group.as_matrix()) - rodrigues(np.asarray(SE3.hat(unit)))).max(),
           np.abs(np.asarray(group.adjoint()) - rodrigues(np.asarray(SE3.ad(unit)))).max()]))
    # eq. 13: d/dt e^{θ(t)S}, S generic (fixed), θ = 0.4 + 0.8t + 0.3t², at t = 0.6
    th = lambda t: 0.4 + 0.8 * t + 0.3 * t * t  # noqa: E731
    G = lambda t: SE3.exp(th(t) * s2).as_matrix()  # noqa: E731
    dG, dth = jax.jacfwd(G)(0.6), 0.8 + 0.6 * 0.6
    erratum("Selig", "eq. 13", "d/dt e^{θ(t)S} = θ̇ e^{θ(t)S}", "d/dt e^{θ(t)S} = θ̇ S e^{θ(t)S}",
            "autodiff of exp(θ(t)S) for a generic fixed screw S, θ quadratic, t = 0.6",
            "groups.SE3.exp", np.abs(dG - dth * G(0.6)).max(),
            np.abs(dG - dth * SE3.hat(s2) @ G(0.6)).max(), 1e-12)
    # eqs. 57–58 along the solver's curve of stationary acceleration
    ts = jnp.linspace(0.0, 2.0, 21)
    r = integrate_stationary_acceleration(SE3.exp(s3), 0.5 * s1, 0.5 * s2, 0.5 * s3, ts,
                                          dt=1e-3)
    C = r.ddV + jax.vmap(bracket)(r.dV, r.V)
    out["eq. 57: variation of V̈ + [V̇, V]"] = float(jnp.abs(C - C[0]).max())
    norms = jnp.stack([algebra.inner(SE3, r.ddV, r.ddV, a, b)
                       for a, b in ((1.0, 1.0), (0.0, 1.0), (-0.7, 2.5))])
    out["eq. 58: variation of ⟨V̈, V̈⟩_Q, three Q_p"] = float(jnp.abs(
        norms - norms[:, :1]).max())
    where = "groups.SE3.hat / ad / exp, algebra.bracket"
    for key, label, statement, method in (
            ("eq. 8: ad(s₁)s₂ and [s₁, s₂] − [S₁, S₂]", "eq. 8", "ad(s₁)s₂ and the bracket "
             "[s₁, s₂] equal the 4×4 commutator [S₁, S₂] on generic screws", "closed form"),
            ("eq. 4: ad(s) − [[Ω, 0], [U, Ω]]", "eq. 4", "the adjoint of s = (ω, u) is the "
             "block matrix [[Ω, 0], [U, Ω]]", "closed form"),
            ("eq. 5: ad([s₁, s₂]) − [ad s₁, ad s₂]", "eq. 5", "ad is a homomorphism: "
             "ad([s₁, s₂]) = [ad s₁, ad s₂]", "invariant"),
            ("eq. 6: [s₁, s₂] + [s₂, s₁]", "eq. 6", "the bracket is antisymmetric", "invariant"),
            ("eq. 7: Jacobi", "eq. 7", "the Jacobi identity", "invariant"),
            ("eq. 10: e^S − (I + S), pure translation", "eq. 10", "e^S = I + S for a pure "
             "translation (4×4, scipy expm and SE3.exp)", "closed form"),
            ("eq. 11: Rodrigues, 4×4 and adjoint", "eq. 11", "e^{θS} = I + sin θ S + "
             "(1 − cos θ)S² for a unit rotation, in the 4×4 and the adjoint representation "
             "(scipy expm; SE3.exp and its adjoint)", "closed form")):
        check("Selig", label, statement, where, method, out[key], 1e-13)
    where = "curves.stationary.integrate_stationary_acceleration"
    check("Selig", "eq. 57", "along a curve of stationary acceleration V̈ + [V̇, V] = C is "
          "constant (eq. 56 integrated once)", where, "invariant",
          out["eq. 57: variation of V̈ + [V̇, V]"], 1e-10)
    check("Selig", "eq. 58", "⟨V̈, V̈⟩_Q is constant for Q_p, (α, β) = (1, 1), (0, 1), "
          "(−0.7, 2.5)", where, "invariant",
          out["eq. 58: variation of ⟨V̈, V̈⟩_Q, three Q_p"], 1e-10)
    return out


def _matrix4(rows):
    """(T, 4, 4) from four rows of four (T,) arrays or 0."""
    T = next(len(x) for r in rows for x in r if np.ndim(x))
    return np.stack([np.stack([np.broadcast_to(x, (T,)) for x in r], -1) for r in rows], -2)


def printed_eq102(kappa, tau):
    """Eq. 102 as printed: G⁻¹V̈G of the Frenet–Serret motion from κ, τ and their first two
    derivatives ((κ, κ̇, κ̈), (τ, τ̇, τ̈), each (T,)), (T, 4, 4)."""
    (k, dk, ddk), (t, dt, ddt) = kappa, tau
    return _matrix4([[0, -ddk, dt * k - dk * t, 0], [ddk, 0, -ddt, -dk],
                     [dk * t - dt * k, ddt, 0, 0], [0, 0, 0, 0]])


def printed_eq112(k1, k2):
    """Eq. 112 as printed: G⁻¹V̈G of the Bishop move from (k₁, k̇₁, k̈₁), (k₂, k̇₂, k̈₂)."""
    (a, da, dda), (b, db, ddb) = k1, k2
    return _matrix4([[0, -dda, -ddb, 0], [dda, 0, da * b - a * db, -da],
                     [ddb, a * db - da * b, 0, -db], [0, 0, 0, 0]])


def frame_claims() -> dict[str, float]:
    """§9–10 beyond the stationary instances. (i) Eq. 102 and eq. 112 — G⁻¹V̈G in terms of
    κ, τ (resp. k₁, k₂) — for *non-linear* curvature functions, against V̈ by finite
    differences of V(t) of the frame motion integrated by SciPy (DOP853, tolerance 1e-13;
    5-point differences, h = 0.01: O(h⁴) ≈ 1e-8 times V⁽⁶⁾ bounds ≲ 10, plus 1e-13/h² ⇒
    1e-6). With eq. 102 for every κ, τ the "only if" follows: a constant G⁻¹V̈G forces
    κ̈ = τ̈ = 0 (its entries (1, 2), (2, 3)), and such a non-linear example is not stationary
    (X varies by O(1)). (ii) The Cornu spiral (κ = us, τ = 0; §9): the Frenet–Serret
    motion's curve is √(π/u)(C(s√(u/π)), S(s√(u/π))) (Fresnel integrals; 1e-8) and
    stationary. (iii) Bishop's moves: w ≠ 0 ⇒ the curve lies on the sphere |p − c| =
    √(a² + b²), c = p + a n₁ + b n₂, a k₁ + b k₂ = 1 (1e-8); w = 0 (k₂ ∝ k₁: a line through
    the origin) ⇒ stationary still, and the curve is planar (a Cornu spiral, curvature
    √(1 + c²)|k₁| linear) and on no sphere (the algebraic sphere fit leaves ≥ 1e-3). The
    library's motions are evaluated on the 21 samples of the error table (its compiled
    programs are reused)."""
    import scipy.special

    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.curves.invariants import first_integral

    ts = np.linspace(0.2, 1.8, 9)
    h = 0.01
    out = {}
    # (i) Frenet–Serret with κ = 1 + 0.5s + 0.3s², τ = 0.5 sin 2s (non-linear)
    kap = lambda s: (1 + 0.5 * s + 0.3 * s * s, 0.5 + 0.6 * s, 0.6 + 0 * s)  # noqa: E731
    tau = lambda s: (0.5 * np.sin(2 * s), np.cos(2 * s), -2 * np.sin(2 * s))  # noqa: E731
    X = _first_integral_fd(lambda s: np.array([tau(s)[0], 0.0, kap(s)[0]]), ts, h)
    out["eq. 102 (non-linear κ, τ)"] = float(np.abs(X - printed_eq102(kap(ts), tau(ts))).max())
    out["non-linear κ, τ: variation of X"] = float(np.abs(X - X[0]).max())
    # Bishop with k₁ = 1 + 0.4s², k₂ = 0.5 cos s
    k1 = lambda s: (1 + 0.4 * s * s, 0.8 * s, 0.8 + 0 * s)  # noqa: E731
    k2 = lambda s: (0.5 * np.cos(s), -0.5 * np.sin(s), -0.5 * np.cos(s))  # noqa: E731
    X = _first_integral_fd(lambda s: np.array([0.0, -k2(s)[0], k1(s)[0]]), ts, h)
    out["eq. 112 (non-linear k₁, k₂)"] = float(np.abs(X - printed_eq112(k1(ts), k2(ts))).max())
    # (ii) Cornu spiral
    u = 0.8
    s = jnp.linspace(0.0, 2.0, 21)  # the error table's samples: compiled programs reused
    Gc, _, _, ddVc = cf.frenet_serret_motion(s, (0.0, u), (0.0, 0.0), jet=True)
    S_, C_ = scipy.special.fresnel(np.asarray(s) * np.sqrt(u / np.pi))
    cornu = np.sqrt(np.pi / u) * np.stack([C_, S_, 0 * C_], -1)
    out["Cornu spiral vs Fresnel integrals"] = float(np.abs(np.asarray(Gc.translation)
                                                            - cornu).max())
    Xc = np.asarray(first_integral(Gc, ddVc))
    out["Cornu spiral: variation of X"] = float(np.abs(Xc - Xc[0]).max())
    # (iii) Bishop: w ≠ 0 (the defaults) on a sphere; w = 0 planar and on no sphere
    (al0, al1), (be0, be1) = (1.0, 0.5), (0.5, -0.25)
    Gb = cf.bishop_motion(s, (al0, al1), (be0, be1), jet=True)[0]
    A, B = np.linalg.solve([[al1, be1], [al0, be0]], [0.0, 1.0])
    Rb, pb = np.asarray(Gb.rotation.as_matrix()), np.asarray(Gb.translation)
    centre = pb + A * Rb[:, :, 1] + B * Rb[:, :, 2]
    out["Bishop w ≠ 0: max deviation of ‖p − c‖ from √(a² + b²), c constant"] = float(max(
        np.abs(np.linalg.norm(pb - centre[0], axis=-1) - np.hypot(A, B)).max(),
        np.abs(centre - centre[0]).max()))
    c = -0.5
    G0, _, _, ddV0 = cf.bishop_motion(s, (0.8, 0.4), (c * 0.8, c * 0.4), jet=True)
    X0 = np.asarray(first_integral(G0, ddV0))
    R0, p0 = np.asarray(G0.rotation.as_matrix()), np.asarray(G0.translation)
    d = c * R0[0, :, 1] - R0[0, :, 2]
    out["Bishop w = 0: variation of X"] = float(np.abs(X0 - X0[0]).max())
    out["Bishop w = 0: distance from the plane"] = float(np.abs((p0 - p0[0]) @ d).max()
                                                         / np.linalg.norm(d))

    def sphere_fit(p):  # |p|² = 2c·p + k, least squares; RMS residual of |p − c| − ρ
        M = np.concatenate([2 * p, np.ones((len(p), 1))], 1)
        sol = np.linalg.lstsq(M, np.sum(p * p, -1), rcond=None)[0]
        rho = np.sqrt(sol[3] + sol[:3] @ sol[:3])
        return float(np.sqrt(np.mean((np.linalg.norm(p - sol[:3], axis=-1) - rho) ** 2)))

    out["Bishop w ≠ 0: sphere fit residual"] = sphere_fit(pb)
    out["Bishop w = 0: sphere fit residual"] = sphere_fit(p0)
    where = "(frame equations integrated by SciPy, this report)"
    check("Selig", "eq. 102 (any κ, τ)", "G⁻¹V̈G of a Frenet–Serret motion with non-linear κ, τ "
          "= the printed matrix (V̈ by finite differences of the integrated motion)", where,
          "finite differences", out["eq. 102 (non-linear κ, τ)"], 1e-6)
    check("Selig", "§9 (only if)", "non-linear κ = 1 + s/2 + 0.3s², τ = ½ sin 2s: G⁻¹V̈G "
          "varies (≥ 1e-2), as eq. 102 requires", where, "finite differences",
          out["non-linear κ, τ: variation of X"], 1e-2, bound="lower")
    check("Selig", "eq. 112 (any k₁, k₂)", "G⁻¹V̈G of a Bishop move with non-linear k₁, k₂ = the "
          "printed matrix (V̈ by finite differences)", where, "finite differences",
          out["eq. 112 (non-linear k₁, k₂)"], 1e-6)
    check("Selig", "§9 (Cornu spiral)", f"κ = {u}s, τ = 0: the curve is √(π/u)(C, S)(s√(u/π)) "
          "(Fresnel integrals, scipy)", "curves.closed_form.frenet_serret_motion",
          "closed form", out["Cornu spiral vs Fresnel integrals"], 1e-8)
    check("Selig", "§9 (Cornu spiral)", "the Cornu-spiral motion is stationary: G⁻¹V̈G constant",
          "curves.closed_form.frenet_serret_motion", "invariant",
          out["Cornu spiral: variation of X"], 1e-6)
    check("Selig", "§10 (w ≠ 0: sphere)", f"k₁ = {al0} + {al1}s, k₂ = {be0} {be1:+}s: |p − c| = "
          "√(a² + b²) with c = p + a n₁ + b n₂ constant", "curves.closed_form.bishop_motion",
          "closed form", out["Bishop w ≠ 0: max deviation of ‖p − c‖ from √(a² + b²), "
                             "c constant"], 1e-8)
    check("Selig", "§10 (w = 0)", f"k₂ = {c}k₁ (w = 0): still stationary, G⁻¹V̈G constant",
          "curves.closed_form.bishop_motion", "invariant", out["Bishop w = 0: variation of X"],
          1e-6)
    check("Selig", "§10 (w = 0)", "k₂ = ck₁: the curve is planar (⟂ c n₁ − n₂, a Cornu spiral)",
          "curves.closed_form.bishop_motion", "invariant",
          out["Bishop w = 0: distance from the plane"], 1e-8)
    check("Selig", "§10 (w = 0)", "k₂ = ck₁: the curve lies on no sphere (fit residual ≥ 1e-3; "
          f"the w ≠ 0 curve's is {out['Bishop w ≠ 0: sphere fit residual']:.0e})",
          "curves.closed_form.bishop_motion", "invariant",
          out["Bishop w = 0: sphere fit residual"], 1e-3, bound="lower")
    return out


def run(out_dir: pathlib.Path, progress) -> str:
    out = pathlib.Path(out_dir)
    if not jax.config.jax_enable_x64:
        raise RuntimeError("the Selig reproduction is a float64 study: enable jax_enable_x64")
    progress("figure 1")
    f1 = _figure1(out)
    fig1 = figure1_claims()
    progress("figure 2")
    f2 = _figure2(out)
    table, integrate = _error_table(progress)
    progress("figure 3")
    f3, fs_err = _figure3(out, integrate)
    check("Selig", "Fig. 3, §9", "the solver from the Frenet–Serret motion's initial jet (κ = t/2 "
          "+ 1, τ = t) follows the frame-integrated curve on [0, 6] (reference: RK4, h⁴ ≈ 2e-8)",
          "curves.stationary.integrate_stationary_acceleration", "closed form", fs_err, 1e-6)
    conv = _convergence_table(progress)
    costs = _cost_table(progress)
    progress("errata")
    errata_claims()
    progress("stationarity of J")
    stationarity = _stationarity_section()
    progress("point acceleration, curvature")
    point = point_acceleration_claims()
    curvature = curvature_claims()
    steps = levi_civita_claims() | first_integral_claims() | variation_step_claims()
    progress("planar motions with X ≠ 0")
    planar = planar_claims()
    progress("Frenet–Serret and Bishop: converse, Cornu, w = 0")
    frames = frame_claims()
    progress("the Lie algebra (§2) and the first integrals")
    basics = lie_algebra_claims()
    progress("exponential motions (eqs. 16–17, 64–74, 87–90)")
    motions = exponential_motion_claims()
    progress("first variation on a non-stationary curve (eq. 51)")
    variation = first_variation_claims()
    table = lambda d: "\n".join(["| check | value |", "|---|---|"]  # noqa: E731
                                  + [f"| {k} | {v:.1e} |" for k, v in d.items()])
    return f"""
Velocity convention V = Ġ G⁻¹ (spatial, Selig eq. 17), Ġ = V G. Solver: RKMK4 in diffrax,
states on the group (G advanced by exp(Θ)·G), samples by dense output on the group.

![Figure 1]({f1})

Figure 1's curve against the closed form of the cycloid: {", ".join(f"{k}: {v:.1e}" for k, v in fig1.items())}.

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

### Stationary points of the acceleration functional (Selig's central claim)

{stationarity}

### The acceleration of a point (§3, eqs. 27–31)

G = exp(S(t)), S quadratic in t; V = S_d = dexp(S)Ṡ (eq. 15), V̇ by autodiff; the point
r(t) = G(t)r₀ differentiated directly. "Acceleration is not a screw": V̇ alone misses r̈ by the
S_d² term.

{table(point)}

### Levi-Civita connection and curvature of the bi-invariant metrics (eqs. 24, 43, 49, 50)

The connection from the Koszul formula with Q_p (α, β) ∈ {{(1, 1), (0, 1), (−0.7, 2.5)}}
(eq. 19; non-degenerate for β ≠ 0), 8 random triples; the curvature by its definition eq. 43
with that connection; the sectional curvature of SO(3) with ⟨x, y⟩ = x·y against 1/4 (SU(2)
is the 3-sphere of radius 2). Eq. 43 is Milnor's sign convention (the negative of
R(X, Y) = ∇_X∇_Y − ∇_Y∇_X − ∇_[X,Y]); with it eq. 50 reads +¼[[X, Y], W].

{table(curvature)}

### Proof steps: ∇_V V (eqs. 35, 37, 38), the first variation (eqs. 42–47), eqs. 59–60, Fig. 2

Eqs. 35–38 and 42–47 on SO(3) ⊂ ℝ³ˣ³ with the Frobenius metric (bi-invariant), whose
Levi-Civita connection along a curve is the tangential part of d/dt (autodiff): eq. 35's
Leibniz rule as printed (+ X da/dt) and corrected (+ Y da/dt); eqs. 42–47 on a two-parameter
family exp(εη(t))G(t), where the variation and velocity fields commute (so eq. 46 with the
algebra bracket of their body coordinates fails, as the eq. 48 erratum above finds). Eqs.
59–60 and Fig. 2 on the figure's curve; the offset-axis variant is the counter-example of
eq. 59.

{table(steps)}

### Planar motions with X ≠ 0 (eqs. 75–81)

Eqs. 75–77 (V, V̇, V̈ in canonical coordinates of the second kind) against autodiff of the
3×3 matrices for generic θᵢ(t). The paper solves eqs. 79–81 only for θ₃ linear (φ = 0); here
φ = 0.8, θ₃ cubic, r = 0.6, δ = 0.4: eqs. 80–81 integrated numerically (DOP853, tolerance
1e-12), and G⁻¹V̈G computed from the solution equals X at every sample.

{table(planar)}

### Frenet–Serret and Bishop motions: the converse, the Cornu spiral, Bishop with w = 0

Eqs. 102 and 112 for non-linear κ(s), τ(s) (resp. k₁, k₂), against finite differences of
the motion integrated by SciPy: they hold for any curvature functions, so a constant G⁻¹V̈G
forces κ̈ = τ̈ = 0 (the "only if" of §9, likewise k̈₁ = k̈₂ = 0 in §10). The Cornu spiral
(κ = 0.8s, τ = 0, α = β = w = 0) is the Fresnel-integral curve. Bishop: for w ≠ 0 the curve
lies on the sphere of centre c = p + a n₁ + b n₂ (a k₁ + b k₂ = 1, so ċ = 0); for w = 0
(k₂ = −0.5 k₁, a line through the origin of the (k₁, k₂)-plane) the move is still
stationary, but its curve is planar (a Cornu spiral: curvature √(1 + c²)|k₁|, linear) and on
no sphere.

{table(frames)}

### The Lie algebra se(3) (§2: eqs. 4–8, 10–11, 13) and the first integrals (eqs. 57–58)

ad(s₁)s₂ = [S₁, S₂] (eq. 8, 4×4 commutator) is the independent route for eq. 4's block matrix
and eqs. 5–7; eqs. 10–11 against scipy's expm; eq. 13 is printed without its factor S
(errata). Along the RKMK4 curve (dt = 1e-3, 21 samples on [0, 2]) V̈ + [V̇, V] and ⟨V̈, V̈⟩_Q
stay constant.

{table(basics)}

### Velocities of exponential motions (eqs. 16–17, 64–65, 67–74, 87–90)

G = exp(S(t)) with S quadratic in t: ĠG⁻¹ (Taylor-mode autodiff of the matrices) is S_d =
dexp(S)Ṡ (eq. 17) and the ad-series of eq. 16. The planar generators s₁ = (0, i), s₂ = (0, j),
s₃ = (k, 0): eqs. 71–73 against scipy's expm and the toolkit's exp, eq. 74 with its ad. A
screw of pitch h splits into commuting rotation and translation (eqs. 64–65). The motions
e^{{tA₁}}e^{{tA₂}} (eqs. 66, 86, 91) with generic (oblique, offset) axes: V, V̇, V̈, G⁻¹V̈G from
eqs. 67–69 and 87–90 (scipy expm, matrix commutators) against the toolkit's jets and
autodiff of its G(t); eqs. 87–89 are read with ω₁, ω₂ for the printed s₁, s₂ and eq. 89's
lost bracket restored (typographical: the printed symbols have no value of their own).

{table(motions)}

### The first variation on a non-stationary curve (eq. 51 with eqs. 53–56)

Oblique bevel gears in SE(3) (eq. 86, not stationary), G_ε = exp(εη(t))G(t) with the η of the
stationarity table (η, η̇ = 0 at t = 0, 2): dJ/dε at 0 by forward mode of J(ε), V_ε from
autodiff of the 4×4 matrices (no linearisation), against ∫⟨η, V⁽³⁾ + [V̈, V]⟩_Q dt, the
integrand of eq. 51 reduced by eqs. 53–56 (with the printed eq. 40 the ∇-form reduces to
exactly this); both by Simpson on 401 samples, relative to ‖Q‖₂∫|η||V⁽³⁾ + [V̈, V]|dt (the
residual falls 16-fold from 201 to 401 samples: quadrature, h⁴).

Eq. 48 (the first variation before eqs. 49–50 are used) on the same data: it equals dJ/dε
with ∇ read as printed in eq. 40 (the paper's chain 40 → 48 → 51 → 56 is self-consistent); with
the Levi-Civita ∇ for spatial V (eq. 40 corrected) the printed form is off by O(1), and the
covariant first variation ∫⟨S, ∇³V⟩ − ⟨R(S, V)V, ∇V⟩ dt holds (errata).

{table(variation)}

### Interpolation: acceleration cost and jerk through the same data

G0, G1, V0, V1 generic, T = 1.3; costs by Simpson's rule on 101 samples. ω̇ is the rotational
part (the Killing form Q_∞ gives −2·½∫‖ω̇‖²); Q₀ is the Klein form (indefinite); jerk is
∇_V∇_V V = V̈ − ½[V, V̇] (eq. 40 with its sign corrected for spatial V). The screw motion has
constant V (zero cost) but misses the end velocities.

{costs}
"""


# ---- velocities of exponential motions (eqs. 16–17, 64–74, 87–90) -----------------------

def _spatial_jet(G_of, vee, order: int = 2):
    """(V, V̇, V̈)[:order + 1] at t, V = ĠG⁻¹, from the Taylor-mode derivatives (``jax.
    experimental.jet``) of the matrix G_of(t): V̇ = G̈G⁻¹ − V², V̈ = G⃛G⁻¹ − G̈G⁻¹V − V̇V − VV̇
    (the independent route: no formula of the paper, not the toolkit's velocities)."""
    from jax.experimental import jet

    def derivatives(t):
        G, (d1, d2, d3) = jet.jet(G_of, (t,), ((1.0, 0.0, 0.0),))
        Gi = np.linalg.inv(np.asarray(G))
        V = np.asarray(d1) @ Gi
        dV = np.asarray(d2) @ Gi - V @ V
        ddV = np.asarray(d3) @ Gi - np.asarray(d2) @ Gi @ V - dV @ V - V @ dV
        return [np.asarray(vee(jnp.asarray(M))) for M in (V, dV, ddV)][:order + 1]

    return derivatives


def exponential_motion_claims(t0: float = 0.7) -> dict[str, float]:
    """Eq. 17 (ĠG⁻¹ = S_d = dexp(S)Ṡ) and eq. 16 (its ad-series) on G = exp(S(t)), S quadratic
    in t, in SE(3) and SE(2); eqs. 71–73 (the planar exponentials, s₁, s₂ the translations
    along i, j, s₃ the rotation about k) in the 4×4/3×3 and the adjoint representation,
    against scipy's ``expm`` and the toolkit's exp; eq. 74's brackets with the toolkit's ad;
    eq. 64 (a finite-pitch screw = a rotation plus a translation along its axis, commuting)
    and eq. 65 (``coaxial_screw``); eqs. 67–69 (``translation_rotation``, generic v, ω, axis
    off the origin) and eqs. 87–90 (``bevel_gears``, oblique axes, SO(3) and SE(3), and
    ``two_screws`` with offsets and pitches) in closed form (scipy ``expm`` of the matrices,
    the 4×4/3×3 commutators) against the toolkit's jets and Taylor-mode autodiff of its G(t)
    (``_spatial_jet``). Exact autodiff, O(1) values, series to order 30 (remainder ≲ 3³¹/32!
    ≈ 1e-21): 1e-12."""
    import scipy.linalg

    from lietorch_cartan import algebra
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.curves.invariants import first_integral
    from lietorch_cartan.groups import SE2, SE3, SO3

    expm = lambda M: scipy.linalg.expm(np.asarray(M))  # noqa: E731
    comm = lambda A, B: A @ B - B @ A  # noqa: E731
    out = {}
    # eqs. 16–17: G = exp(S(t)), S quadratic in t (generic, [S, Ṡ] ≠ 0)
    s0, s1, s2 = (jnp.array(v) for v in ([0.3, -0.2, 0.5, 0.1, 0.4, -0.3],
                                          [0.7, 0.4, -0.6, 0.5, -0.2, 0.8],
                                          [-0.5, 0.9, 0.3, -0.4, 0.6, 0.2]))
    e17, e16 = 0.0, 0.0
    for group, name, idx in ((SE3, "se3", slice(None)), (SE2, "se2", np.array([2, 3, 4]))):
        S = lambda t, idx=idx: (s0 + t * s1 + t * t * s2)[idx]  # noqa: E731
        V = _spatial_jet(lambda t, S=S, g=group: g.exp(S(t)).as_matrix(), group.vee,
                         0)(t0)[0]
        dS = jax.jacfwd(S)(t0)
        e17 = max(e17, float(jnp.abs(V - algebra.dexp(S(t0), name) @ dS).max()))
        if group is SE3:
            e16 = float(jnp.abs(V - algebra.dexp_series(SE3.ad(S(t0)), 30) @ dS).max())
    out["eq. 17: ĠG⁻¹ − dexp(S)Ṡ, SE(3) and SE(2)"] = e17
    out["eq. 16: ĠG⁻¹ − Σ ad(S)ⁱṠ/(i+1)!, SE(3)"] = e16
    # eqs. 71–74: s₁ = (0, i), s₂ = (0, j), s₃ = (k, 0); SE2 coordinates (ω, vx, vy)
    theta = 1.3
    e71 = 0.0
    for group, basis in ((SE2, np.eye(3)[[1, 2, 0]]), (SE3, np.eye(6)[[3, 4, 2]])):
        for k, s in enumerate(jnp.asarray(basis)):
            g = group.exp(theta * s)
            for A, M in ((group.hat(s), g.as_matrix()), (group.ad(s), g.adjoint())):
                A = np.asarray(A)
                I = np.eye(len(A))
                closed = (I + theta * A if k < 2
                          else I + np.sin(theta) * A + (1 - np.cos(theta)) * A @ A)
                e71 = max(e71, np.abs(expm(theta * A) - closed).max(),
                          np.abs(np.asarray(M) - closed).max())
    out["eqs. 71–73: e^{θ ad sᵢ} − closed form (scipy, toolkit exp)"] = float(e71)
    e74 = 0.0
    for group, basis in ((SE2, np.eye(3)[[1, 2, 0]]), (SE3, np.eye(6)[[3, 4, 2]])):
        a1, a2, a3 = (np.asarray(group.ad(jnp.asarray(s))) for s in basis)
        e74 = max(e74, np.abs(comm(a1, a2)).max(), np.abs(comm(a1, a3) + a2).max(),
                  np.abs(comm(a2, a3) - a1).max())
    out["eq. 74: [ad s₁, ad s₃] + ad s₂, [ad s₂, ad s₃] − ad s₁"] = float(e74)
    # eq. 64: X = (ω, q × ω + hω) = (ω, q × ω) + (0, hω), the two commuting; eq. 65
    w, q, h = np.array([0.6, -0.8, 0.5]), np.array([0.3, 1.1, -0.4]), 0.35
    X = np.asarray(cf.screw(jnp.asarray(w), jnp.asarray(q), h))
    rot = np.concatenate([w, np.cross(q, w)])
    tr = np.concatenate([np.zeros(3), h * w])
    hat = lambda s: np.asarray(SE3.hat(jnp.asarray(s)))  # noqa: E731
    split = [np.abs(X - rot - tr).max(), np.abs(comm(hat(rot), hat(tr))).max(),
             np.abs(algebra.bracket(jnp.asarray(rot), jnp.asarray(tr), "se3")).max()]
    for a, b in ((1.3, 0.7), (-0.4, 2.1)):
        E = expm(hat(a * rot + b * tr))
        split += [np.abs(expm(hat(a * rot)) @ expm(hat(b * tr)) - E).max(),
                  np.abs(np.asarray(SE3.exp(jnp.asarray(a * rot)).as_matrix()
                                    @ SE3.exp(jnp.asarray(b * tr)).as_matrix()) - E).max(),
                  np.abs(np.asarray(SE3.exp(jnp.asarray(a * rot + b * tr)).as_matrix())
                         - E).max()]
    out["eq. 64: X − rotation − translation, their bracket, exp split"] = float(max(split))
    th1, th2 = (0.2, -0.5, 0.3, 0.4), (0.1, 0.6, -0.2, 0.5)
    u = w / np.linalg.norm(w)
    r_u, t_u = np.concatenate([u, np.cross(q, u)]), np.concatenate([np.zeros(3), u])
    poly = lambda c, t: sum(ck * t**k for k, ck in enumerate(c))  # noqa: E731
    G65, V65 = cf.coaxial_screw(t0, u, q, th1, th2)
    dpoly = lambda c: sum(k * ck * t0 ** (k - 1) for k, ck in enumerate(c) if k)  # noqa: E731
    Vauto = _spatial_jet(lambda t: cf.coaxial_screw(t, u, q, th1, th2)[0].as_matrix(),
                         SE3.vee, 0)(t0)[0]
    out["eq. 65: coaxial screw G, V − closed form"] = float(max(
        np.abs(np.asarray(G65.as_matrix()) - expm(hat(poly(th1, t0) * r_u + poly(th2, t0)
                                                       * t_u))).max(),
        np.abs(np.asarray(V65) - dpoly(th1) * r_u - dpoly(th2) * t_u).max(),
        np.abs(np.asarray(Vauto) - dpoly(th1) * r_u - dpoly(th2) * t_u).max()))

    def product_closed_form(A1, A2, t, vee):
        """Eqs. 87–90 (67–69 with A1 = ad v, A2 = ad ω) for G = e^{tA1}e^{tA2}, matrices."""
        E1, E2 = expm(t * A1), expm(t * A2)
        Ad = lambda E, M: E @ M @ np.linalg.inv(E)  # noqa: E731
        b2 = comm(A1, comm(A1, A2))
        return ([vee(A1 + Ad(E1, A2)), vee(Ad(E1, comm(A1, A2))), vee(Ad(E1, b2))],
                vee(Ad(np.linalg.inv(E2), b2)), E1 @ E2)

    def motion_error(fn, A1, A2, group):
        vee = lambda M: np.asarray(group.vee(jnp.asarray(M)))  # noqa: E731
        jet_cf, X_cf, G_cf = product_closed_form(A1, A2, t0, vee)
        G, *jet = fn(t0)
        auto = _spatial_jet(lambda t: fn(t)[0].as_matrix(), group.vee)(t0)
        return max([np.abs(np.asarray(G.as_matrix()) - G_cf).max()]
                   + [np.abs(np.asarray(a) - c).max() for a, c in zip(jet, jet_cf)]
                   + [np.abs(np.asarray(a) - c).max() for a, c in zip(auto, jet_cf)]
                   + [np.abs(np.asarray(first_integral(G, jet[2])) - X_cf).max()])

    v, om, p = [1.0, 0.3, -0.2], [0.2, 0.4, -1.0], [0.5, -0.3, 0.2]
    out["eqs. 67–69: translation × rotation, V, V̇, V̈ − closed form"] = float(motion_error(
        lambda t: cf.translation_rotation(t, v, om, p, jet=True),
        hat(np.concatenate([np.zeros(3), v])), hat(np.concatenate([om, np.cross(p, om)])), SE3))
    w1, w2, al1, al2 = np.array([0.0, 0.6, 0.8]), np.array([0.5, -0.3, 0.7]), 1.3, 0.7
    d1, q1, h1 = np.array([0.2, 0.0, 0.9]), np.array([0.1, -0.4, 0.0]), 0.3
    d2, q2, h2 = np.array([1.1, 0.3, 0.0]), np.array([0.0, 0.5, 0.2]), -0.2
    screw = lambda d, q, h: hat(np.concatenate([d, np.cross(q, d) + h * d]))  # noqa: E731
    out["eqs. 87–90: bevel gears / two screws, V, V̇, V̈, G⁻¹V̈G − closed form"] = float(max(
        motion_error(lambda t: cf.bevel_gears(t, w1, w2, al1, al2, jet=True),
                     np.asarray(SO3.hat(jnp.asarray(al1 * w1))),
                     np.asarray(SO3.hat(jnp.asarray(al2 * w2))), SO3),
        motion_error(lambda t: cf.bevel_gears(t, w1, w2, al1, al2, group=SE3, jet=True),
                     screw(al1 * w1, np.zeros(3), 0.0), screw(al2 * w2, np.zeros(3), 0.0), SE3),
        motion_error(lambda t: cf.two_screws(t, d1, q1, h1, d2, q2, h2, jet=True),
                     screw(d1, q1, h1), screw(d2, q2, h2), SE3)))
    rows = (
        ("eq. 17", "ĠG⁻¹ = S_d = dexp(S)Ṡ for G = exp(S(t)), S quadratic in t, [S, Ṡ] ≠ 0 "
         "(autodiff of the 4×4 / 3×3 matrices)", "algebra.dexp (SE3 / SE2.jacobian_left)",
         "finite differences"),
        ("eq. 16", "S_d = Σ ad(S)ⁱṠ/(i+1)! (series to order 30 with the toolkit's ad)",
         "algebra.dexp_series, groups.SE3.ad", "finite differences"),
        ("eqs. 71–73", "e^{θ ad s₁,₂} = I + θ ad s₁,₂ (translations), e^{θ ad s₃} = I + sin θ "
         "ad s₃ + (1 − cos θ) ad(s₃)² (rotation), in SE(2) and SE(3), matrix and adjoint "
         "representations (scipy expm; the toolkit's exp)", "groups.SE2 / SE3 exp, hat, ad",
         "closed form"),
        ("eq. 74", "ad s₁, ad s₂ commute; [ad s₁, ad s₃] = −ad s₂, [ad s₂, ad s₃] = ad s₁ "
         "(SE(2) and SE(3))", "groups.SE2.ad, groups.SE3.ad", "closed form"),
        ("eq. 64", "a screw of pitch h is the rotation (ω, q × ω) plus the translation (0, hω) "
         "along its axis; they commute, so e^{θ₁ rot + θ₂ tr} = e^{θ₁ rot}e^{θ₂ tr}",
         "curves.closed_form.screw, algebra.bracket, groups.SE3.exp", "closed form"),
        ("eq. 65", "coaxial screw: G = e^{θ₁ rot + θ₂ tr} (scipy expm), V = θ̇₁ rot + θ̇₂ tr "
         "(and autodiff), θ₁, θ₂ cubics", "curves.closed_form.coaxial_screw", "closed form"),
        ("eqs. 67–69", "G = e^{t ad v}e^{t ad ω} (v, ω oblique, axis off the origin): V, V̇, "
         "V̈ (= 0) as printed, against the toolkit's jet and autodiff of G",
         "curves.closed_form.translation_rotation", "closed form"),
        ("eqs. 87–90", "two exponentials (bevel gears with oblique axes in SO(3), SE(3); two "
         "offset screws with pitch): V, V̇, V̈ and G⁻¹V̈G = α₁²α₂e^{−α₂t ad ω₂}[ad ω₁, [ad ω₁, "
         "ad ω₂]]e^{α₂t ad ω₂}, reading ω₁, ω₂ for the printed s₁ (eq. 87), s₂ (eq. 88) and "
         "restoring eq. 89's bracket", "curves.closed_form.bevel_gears / two_screws",
         "closed form"))
    for (label, statement, where, method), value in zip(rows, out.values()):
        check("Selig", label, statement, where, method, value, 1e-12)
    return out


#: the variation of the first-variation checks: η, η̇ = 0 at t = 0, T
_ETA_C = ((0.4, -0.3, 0.2, 0.5, 0.1, -0.6), (-0.2, 0.5, 0.3, 0.1, -0.4, 0.2))


def _eta(t, T):
    c0, c1 = (jnp.asarray(c) for c in _ETA_C)
    return (t * (T - t) / T**2) ** 3 * 20.0 * (c0 + t * c1)


def _oblique_bevel_gears(t, jet=True):
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.groups import SE3

    return cf.bevel_gears(t, [0.0, 0.0, 1.0], [0.6, 0.0, 0.8], 1.0, 0.7, group=SE3, jet=jet)


@functools.lru_cache(maxsize=4)
def _first_variation_lhs(n: int, T: float):
    """dJ/dε at ε = 0 of J(ε) = ½∫⟨V̇_ε, V̇_ε⟩_Q dt (Simpson, n samples on [0, T]) for
    G_ε = exp(εη)G, G the oblique bevel gears: V_ε = Ġ_εG_ε⁻¹ and V̇_ε = G̈_εG_ε⁻¹ − V_ε² from
    the Taylor-mode derivatives (``jax.experimental.jet``) of the 4×4 matrices G_ε(t), d/dε by
    forward mode (no linearisation, no formula of the paper). Jitted once per (n, T) and
    shared by every call (the metric Q is an argument): this reference route uses only
    ``SE3.exp`` and the curve's G(t), which the mutation tests leave alone (a test that breaks
    either must ``cache_clear()`` this)."""
    from jax.experimental import jet

    from lietorch_cartan.curves.invariants import simpson
    from lietorch_cartan.groups import SE3

    ts = jnp.linspace(0.0, T, n)

    def dV_eps(eps, t):
        G = lambda u: (SE3.exp(eps * _eta(u, T)).as_matrix()  # noqa: E731
                       @ _oblique_bevel_gears(u, jet=False)[0].as_matrix())
        G0, (d1, d2) = jet.jet(G, (t,), ((1.0, 0.0),))
        Gi = jnp.linalg.inv(G0)
        V = d1 @ Gi
        return SE3.vee(d2 @ Gi - V @ V)

    @jax.jit
    def lhs(Q):
        def J(eps):
            dV = jax.vmap(lambda t: dV_eps(eps, t))(ts)
            return 0.5 * simpson(jnp.einsum("ti,ij,tj->t", dV, Q, dV), ts)
        return jax.jacfwd(J)(0.0)

    return lhs


def first_variation_claims(n: int = 401, T: float = 2.0) -> dict[str, float]:
    """Eq. 51 reduced by eqs. 53–56: on a NON-stationary curve (bevel gears with oblique axes,
    eq. 86 in SE(3)) and for G_ε = exp(εη(t))G(t) with η, η̇ = 0 at the ends, dJ/dε at 0 of
    J = ½∫⟨V̇_ε, V̇_ε⟩_Q dt (``_first_variation_lhs``: V_ε = Ġ_εG_ε⁻¹ by Taylor-mode autodiff
    of the 4×4 matrices, d/dε by forward mode: no linearisation) equals ∫⟨η, V⁽³⁾ + [V̈, V]⟩_Q
    dt (the toolkit's V, V̈ jet, V⁽³⁾ by autodiff of V̈), for Q_p with (α, β) = (1, 1), (0, 1).
    Both sides by Simpson on n = 401 samples of different smooth integrands: h⁴ ≈ 6e-10
    times bounds ≲ 1e3 ⇒ 1e-6 relative to ‖Q‖₂∫|η||V⁽³⁾ + [V̈, V]|dt; and |dJ/dε| ≥ 1e-2 of
    that (the curve is not stationary).

    Eq. 48, the first variation before eqs. 49–50 are used, on the same data and with the
    same tolerance: ∫⟨S, ∇³V⟩ − 2⟨[S, V], ∇²V⟩ + ⟨[[S, V], V], ∇V⟩ − ⟨R(S, V)V, ∇V⟩ dt
    (S = η, R(X, Y)Z = ¼[[X, Y], Z] of eq. 50, ∇V = V̇ of eq. 39) with ∇ read as the printed
    eq. 40 (∇_V Y = Ẏ + ½[V, Y]) equals dJ/dε; with the Levi-Civita ∇ for spatial V (eq. 40
    corrected: ∇_V Y = Ẏ − ½[V, Y], ``invariants.jerk``) the printed form fails and the
    covariant first variation ∫⟨S, ∇³V⟩ − ⟨R(S, V)V, ∇V⟩ dt holds (eq. 46's [S, V] dropped:
    the variation and velocity fields of a two-parameter family commute)."""
    from lietorch_cartan import algebra
    from lietorch_cartan.curves.invariants import jerk, simpson
    from lietorch_cartan.groups import SE3

    ts = jnp.linspace(0.0, T, n)
    lhs = _first_variation_lhs(n, float(T))
    br = jax.vmap(lambda a, b: algebra.bracket(a, b, "se3"))

    @jax.jit
    def sides(Q):
        _, V, dV, ddV = jax.vmap(_oblique_bevel_gears)(ts)
        dddV = jax.vmap(jax.jacfwd(lambda t: _oblique_bevel_gears(t)[3]))(ts)
        E = dddV + br(ddV, V)
        e = jax.vmap(lambda t: _eta(t, T))(ts)
        ip = lambda a, b: jnp.einsum("ti,ij,tj->t", a, Q, b)  # noqa: E731
        scale = jnp.linalg.norm(Q, 2) * simpson(jnp.linalg.norm(e, axis=-1)
                                                * jnp.linalg.norm(E, axis=-1), ts)
        # eq. 48's ∇²V, ∇³V = ∇_V(∇²V) for the two readings of eq. 40 (sign s of ½[V, ·])
        spatial2 = jerk(SE3, V, dV, ddV)  # the toolkit's (corrected eq. 40)
        spatial3 = (jax.vmap(jax.jacfwd(lambda t: jerk(SE3, *_oblique_bevel_gears(t)[1:])))(ts)
                    - 0.5 * br(V, spatial2))
        printed2 = ddV + 0.5 * br(V, dV)
        printed3 = dddV + 0.5 * br(dV, dV) + 0.5 * br(V, ddV) + 0.5 * br(V, printed2)
        SV = br(e, V)
        curvature = -0.25 * ip(br(SV, V), dV)  # −⟨R(S, V)V, ∇V⟩, R of eq. 50
        eq48 = lambda n2, n3: simpson(  # noqa: E731
            ip(e, n3) - 2.0 * ip(SV, n2) + ip(br(SV, V), dV) + curvature, ts)
        covariant = simpson(ip(e, spatial3) + curvature, ts)
        return (simpson(ip(e, E), ts), scale, eq48(printed2, printed3), eq48(spatial2, spatial3),
                covariant)

    out = {}
    for a, b in ((1.0, 1.0), (0.0, 1.0)):
        Q = algebra.bi_invariant_metric(a, b)
        dJ = lhs(Q)
        rhs, scale, p48, s48, cov = sides(Q)
        m = f"α = {a:g}, β = {b:g}"
        out[f"eq. 51: error of dJ/dε = ∫⟨η, V⁽³⁾ + [V̈, V]⟩ (relative), {m}"] = float(
            abs(dJ - rhs) / scale)
        out[f"eq. 51: size of dJ/dε (relative), {m}"] = float(abs(dJ) / scale)
        out[f"eq. 48 with eq. 40 as printed: error (relative), {m}"] = float(abs(dJ - p48) / scale)
        out[f"eq. 48 with eq. 40 corrected: error (relative), {m}"] = float(abs(dJ - s48) / scale)
        out[f"covariant first variation: error (relative), {m}"] = float(abs(dJ - cov) / scale)
    where = "curves.closed_form.bevel_gears (jet), algebra.bracket, algebra.bi_invariant_metric"
    for key, value in out.items():
        metric = key.split("), ")[-1]
        if key.startswith("eq. 51: error"):
            check("Selig", "eq. 51 (first variation)", "oblique bevel gears (not stationary): "
                  "dJ/dε under end-fixing variations exp(εη)G = ∫⟨η, V⁽³⁾ + [V̈, V]⟩_Q dt "
                  f"(eq. 51 with eqs. 53–56), {metric}", where, "finite differences", value,
                  1e-6)
        elif key.startswith("eq. 51: size"):
            check("Selig", "eq. 51 (non-zero)", f"the same dJ/dε is ≠ 0 (≥ 1e-2), {metric}",
                  where, "finite differences", value, 1e-2, bound="lower")
        elif key.startswith("eq. 48 with eq. 40 as printed"):
            check("Selig", "eq. 48", "the same dJ/dε = eq. 48's ∫⟨S, ∇³V⟩ − 2⟨[S, V], ∇²V⟩ + "
                  "⟨[[S, V], V], ∇V⟩ − ⟨R(S, V)V, ∇V⟩ dt, ∇ as printed in eq. 40 (∇_V Y = Ẏ + "
                  f"½[V, Y]), R of eq. 50, S = η, {metric}", where + ", curves.invariants",
                  "finite differences", value, 1e-6)
    for a, b in ((1.0, 1.0), (0.0, 1.0)):
        m = f"α = {a:g}, β = {b:g}"
        erratum("Selig", f"eq. 48 (with eq. 40 corrected), {m}",
                "∫⟨S, ∇³V⟩ − 2⟨[S, V], ∇²V⟩ + ⟨[[S, V], V], ∇V⟩ − ⟨R(S, V)V, ∇V⟩ dt",
                "∫⟨S, ∇³V⟩ − ⟨R(S, V)V, ∇V⟩ dt (the brackets from eq. 46's [S, V] dropped)",
                "dJ/dε on the oblique bevel gears (relative), ∇ the Levi-Civita connection for "
                "spatial V (∇_V Y = Ẏ − ½[V, Y], invariants.jerk)",
                "curves.invariants.jerk, algebra.bracket",
                out[f"eq. 48 with eq. 40 corrected: error (relative), {m}"],
                out[f"covariant first variation: error (relative), {m}"], 1e-6)
    return out


# ---- proof steps of §3–§5 (eqs. 35, 37, 38, 59, 60) and Fig. 2 -----------------------------

def _rodrigues_jnp(w):
    """Rotation matrix of the rotation vector w (|w| > 0), jnp (independent of ``groups``)."""
    theta = jnp.linalg.norm(w)
    K = jnp.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]) / theta
    return jnp.eye(3) + jnp.sin(theta) * K + (1 - jnp.cos(theta)) * K @ K


def levi_civita_claims(t0: float = 0.6, seed: int = 11) -> dict[str, float]:
    """Eqs. 35, 37, 38 (the expansion of ∇_V V in a basis of left-invariant fields) on SO(3)
    ⊂ ℝ³ˣ³ with the Frobenius metric (bi-invariant), whose Levi-Civita connection along a
    curve is the tangential part of the ambient derivative, ∇_V W = P_G(dW/dt), P_G(M) =
    G skew(GᵀM) (a submanifold's induced connection: no formula of the paper). G(t) = Rodrigues
    of a quadratic r(t), V = Ġ = Σ aᵢ(t) G êᵢ (aᵢ the body velocity), the left-invariant
    fields ω_x, ω_y, ω_z = G êᵢ; d/dt by forward-mode autodiff. Eq. 38: ∇_V ω_k = G·½[a, e_k]
    with the toolkit's bracket; eq. 37: ∇_V V = Σ aᵢ∇_V ω_i + Σ ω_i ȧᵢ, and = ½[V, V] + V̇ (the
    toolkit's bracket, summed over the basis as in eq. 38); eq. 35 (Leibniz rule) printed
    ∇_X(aY) = a∇_X Y + X da/dt against the corrected a∇_X Y + Y da/dt (Schutz's X(a)Y) for
    X = V, Y = G ŷ, a(t) scalar. O(1) values, a few dozen operations: 1e-13."""
    from lietorch_cartan import algebra

    k = jnp.asarray(np.random.default_rng(seed).normal(size=(5, 3)))
    G = lambda t: _rodrigues_jnp(k[0] + k[1] * t + k[2] * t * t)  # noqa: E731
    d = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
    hat = lambda w: jnp.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]],  # noqa: E731
                               [-w[1], w[0], 0.0]])
    vee = lambda W: jnp.stack([W[2, 1], W[0, 2], W[1, 0]])  # noqa: E731
    body = lambda t: vee(G(t).T @ d(G, t))  # noqa: E731  aᵢ(t)
    Gm = G(t0)
    D = lambda W: Gm @ (Gm.T @ d(W, t0) - d(W, t0).T @ Gm) / 2  # noqa: E731  ∇_V W = P_G(Ẇ)
    a, da = body(t0), d(body, t0)
    E = jnp.eye(3)
    br = lambda x, y: algebra.bracket(x, y, "so3")  # noqa: E731
    field = lambda i: (lambda t: G(t) @ hat(E[i]))  # noqa: E731  ω_i = G êᵢ
    nabla_basis = [D(field(i)) for i in range(3)]
    out = {"eq. 38": float(max(jnp.abs(nabla_basis[i] - Gm @ hat(0.5 * br(a, E[i]))).max()
                               for i in range(3)))}
    acc = D(lambda t: d(G, t))  # ∇_V V, V = Ġ
    expansion = sum(a[i] * nabla_basis[i] + da[i] * Gm @ hat(E[i]) for i in range(3))
    half_bracket = 0.5 * sum(a[i] * br(a, E[i]) for i in range(3))  # ½[V, V] by eq. 38
    out["eq. 37"] = float(max(jnp.abs(acc - expansion).max(),
                              jnp.abs(acc - Gm @ hat(half_bracket + da)).max()))
    y, (c0, c1, c2) = k[3], k[4]
    scalar = lambda t: c0 + c1 * t + c2 * t * t  # noqa: E731
    Y = lambda t: G(t) @ hat(y)  # noqa: E731
    lhs = D(lambda t: scalar(t) * Y(t))
    common = scalar(t0) * D(Y)
    out["eq. 35 (printed: + X da/dt)"] = float(jnp.abs(
        lhs - common - d(G, t0) * d(scalar, t0)).max())
    out["eq. 35 (corrected: + Y da/dt)"] = float(jnp.abs(
        lhs - common - Y(t0) * d(scalar, t0)).max())
    where = "algebra.bracket (so3)"
    check("Selig", "eq. 38", "∇_V ω_k = ½[V, ω_k] for the left-invariant fields ω_x, ω_y, ω_z "
          "of SO(3), V = Σaᵢωᵢ: the Levi-Civita connection of the bi-invariant Frobenius "
          "metric (tangential part of d/dt in ℝ³ˣ³, autodiff) = G·½[a, e_k]", where,
          "closed form", out["eq. 38"], 1e-13)
    check("Selig", "eq. 37", "∇_V V = Σaᵢ∇_V ωᵢ + Σωᵢ daᵢ/dt = ½[V, V] + V̇ on SO(3) "
          "(∇_V V and ∇_V ωᵢ by the tangential part of d/dt, ½[V, V] as Σaᵢ½[V, ωᵢ] with the "
          "toolkit's bracket)", where, "closed form", out["eq. 37"], 1e-13)
    erratum("Selig", "eq. 35", "∇_X(aY) = a∇_X Y + X da/dt",
            "∇_X(aY) = a∇_X Y + Y da/dt (da/dt = X(a); eq. 37 uses this form)",
            "∇_V(aY) on SO(3), V = Ġ, Y = Gŷ, a(t) quadratic: the tangential part of d/dt(aY) "
            "(autodiff) against each form", "(SO(3) in ℝ³ˣ³, this report)",
            out["eq. 35 (printed: + X da/dt)"], out["eq. 35 (corrected: + Y da/dt)"], 1e-13)
    return out


def _fig2_first_integral(ts, point2):
    """G⁻¹V̈G (4×4) at the times ts on the Fig. 2 curve (its x axis through ``point2``), V̈ =
    G⃛G⁻¹ − G̈G⁻¹V − V̇V − VV̇ from the Taylor-mode derivatives of G(t) (as ``_spatial_jet``)."""
    from jax.experimental import jet

    def one(t):
        fn = lambda u: figure2_curve(u, point2=point2)[0].as_matrix()  # noqa: E731
        G, (d1, d2, d3) = jet.jet(fn, (t,), ((1.0, 0.0, 0.0),))
        Gi = jnp.linalg.inv(G)
        V = d1 @ Gi
        dV = d2 @ Gi - V @ V
        ddV = d3 @ Gi - d2 @ Gi @ V - dV @ V - V @ dV
        return Gi @ ddV @ G

    return jax.vmap(one)(ts)


def first_integral_claims(t0: float = 0.7) -> dict[str, float]:
    """Fig. 2 and eqs. 59–60 on the figure's curve (eq. 91, ``figure2_curve``): the frames drawn
    are e^{t s₁}e^{t s₂} with s₁ = (0, 0, 0.6; 0, 0, 0.18) (pitch 0.3 on z) and s₂ = (1.2, 0, 0;
    0, 0, 0) (pitch 0 on x), by scipy's expm of the 4×4 matrices written out here, the pitches
    h = ω·v/|ω|² of the toolkit's screws; eq. 59: X(t) = G⁻¹V̈G constant, V̈ from Taylor-mode
    autodiff of the figure's G(t) (``_fig2_first_integral``: no formula of the paper) at 7 times on
    [0, 6], and the same check fails (X varies by ≥ 1e-2) with the x axis offset by 0.5 along
    y; eq. 60 (with the text's dG⁻¹/dt = −G⁻¹V): V⁽³⁾ (autodiff of the toolkit's jet V̈) = V
    GXG⁻¹ + GX dG⁻¹/dt with X = G⁻¹V̈G from the Taylor-mode route and dG⁻¹/dt by autodiff of
    G(t)⁻¹, in 4×4 matrices. O(1)
    values, t ≤ 6: 1e-12."""
    import scipy.linalg

    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.groups import SE3

    ts = np.linspace(0.0, 6.0, 40)
    G, _ = figure2_curve(jnp.asarray(ts))
    s1, s2 = np.array([0, 0, 0.6, 0, 0, 0.18]), np.array([1.2, 0, 0, 0, 0, 0])
    hat = lambda s: np.asarray(SE3.hat(jnp.asarray(s)))  # noqa: E731
    ref = np.stack([scipy.linalg.expm(t * hat(s1)) @ scipy.linalg.expm(t * hat(s2)) for t in ts])
    pitch = lambda s: float(s[:3] @ s[3:] / (s[:3] @ s[:3]))  # noqa: E731
    screws = [np.asarray(cf.screw(jnp.asarray(FIG2[f"direction{i}"]), FIG2[f"point{i}"],
                                  FIG2[f"pitch{i}"])) for i in (1, 2)]
    out = {"Fig. 2: frames − closed form, pitches − (0.3, 0)": float(max(
        np.abs(np.asarray(G.as_matrix()) - ref).max(), abs(pitch(screws[0]) - 0.3),
        abs(pitch(screws[1])), np.abs(screws[0] - s1).max(), np.abs(screws[1] - s2).max()))}
    for key, point2 in (("eq. 59", (0.0, 0.0, 0.0)), ("eq. 59 (offset axes)", (0.0, 0.5, 0.0))):
        Xs = np.asarray(_fig2_first_integral(jnp.linspace(0.0, 6.0, 7), jnp.asarray(point2)))
        out[key] = float(np.abs(Xs - Xs[0]).max())
    d = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
    t = jnp.asarray(t0)
    Gm, Vt, _, _ = figure2_curve(t, jet=True)
    Gm, Vh = np.asarray(Gm.as_matrix()), hat(Vt)
    dddV = hat(d(lambda s: figure2_curve(s, jet=True)[3], t))
    X = np.asarray(_fig2_first_integral(t[None], jnp.zeros(3))[0])  # Taylor mode, not the jet
    dGinv = np.asarray(d(lambda s: jnp.linalg.inv(figure2_curve(s)[0].as_matrix()), t))
    out["eq. 60"] = float(max(np.abs(dddV - (Vh @ Gm @ X @ np.linalg.inv(Gm) + Gm @ X @ dGinv))
                              .max(), np.abs(dGinv + np.linalg.inv(Gm) @ Vh).max()))
    where = "curves.closed_form.two_screws"
    check("Selig", "Fig. 2", "the figure's curve (eq. 91) = e^{ts₁}e^{ts₂}, s₁ of pitch 0.3 on z, "
          "s₂ of pitch 0 on x, meeting at the origin (scipy expm, 40 frames on [0, 6]; pitches "
          "of the toolkit's screws)", where + ", curves.closed_form.screw", "closed form",
          out["Fig. 2: frames − closed form, pitches − (0.3, 0)"], 1e-12)
    check("Selig", "eq. 59", "V̈ = GXG⁻¹ with X constant along the Fig. 2 curve (a solution of "
          "eq. 56): max |G⁻¹V̈G(t) − G⁻¹V̈G(0)| over 7 times on [0, 6], V̈ by Taylor-mode "
          "autodiff of G(t)", where, "finite differences", out["eq. 59"], 1e-12)
    check("Selig", "eq. 59 (counter-example)", "… the same X(t) varies (≥ 1e-2) when the x "
          "axis is offset by 0.5 along y (not a solution of eq. 56)", where,
          "finite differences", out["eq. 59 (offset axes)"], 1e-2, bound="lower")
    check("Selig", "eq. 60", "V⁽³⁾ = V GXG⁻¹ + GX dG⁻¹/dt (X = G⁻¹V̈G by Taylor mode, V⁽³⁾ "
          "from the toolkit's jet, 4×4 matrices) and "
          "dG⁻¹/dt = −G⁻¹V on the Fig. 2 curve (V⁽³⁾, dG⁻¹/dt by autodiff)",
          where + " (jet)", "finite differences", out["eq. 60"], 1e-12)
    return out


@functools.lru_cache(maxsize=2)
def _variation_family(seed: int, n: int, T: float):
    """The two-parameter family of ``variation_step_claims``, compiled: its integrals (J(±h),
    ∫⟨∇_S∇_V V, ∇_V V⟩) and pointwise covariant derivatives. No toolkit code, so compiled once
    and shared by the mutation tests (the toolkit's bracket is applied outside)."""
    from lietorch_cartan.curves.invariants import simpson

    k = jnp.asarray(np.random.default_rng(seed).normal(size=(5, 3)))
    bump = lambda t: (t * (T - t) / T**2) ** 2 * 16.0  # noqa: E731  η, η̇ = 0 at 0, T
    eta = lambda t: bump(t) * (k[3] + t * k[4])  # noqa: E731
    base = lambda t: _rodrigues_jnp(k[0] + k[1] * t + k[2] * t * t)  # noqa: E731

    def G(t, e):
        w = e * eta(t) + jnp.asarray([1e-30, 0.0, 0.0])  # Rodrigues needs |w| > 0
        return _rodrigues_jnp(w) @ base(t)

    dt = lambda f: (lambda t, e: jax.jvp(lambda s: f(s, e), (t,), (1.0,))[1])  # noqa: E731
    de = lambda f: (lambda t, e: jax.jvp(lambda s: f(t, s), (e,), (1.0,))[1])  # noqa: E731

    def P(f):  # tangential part at G(t, e) of the ambient field f(t, e)
        def proj(t, e):
            g, m = G(t, e), f(t, e)
            return g @ (g.T @ m - m.T @ g) / 2
        return proj

    V, S = dt(G), de(G)
    acc = P(dt(V))  # ∇_V V
    ip = lambda A, B: jnp.sum(A * B)  # noqa: E731  tr(AᵀB)
    ts = jnp.linspace(0.0, T, n)
    nabla_S_acc = P(de(acc))

    @jax.jit
    def integrals(e):  # J(e), J(−e) and ∫⟨∇_S∇_V V, ∇_V V⟩ at ε = 0
        J = lambda x: 0.5 * simpson(jax.vmap(lambda t: ip(acc(t, x), acc(t, x)))(ts), ts)  # noqa
        return J(e), J(-e), simpson(jax.vmap(lambda t: ip(nabla_S_acc(t, 0.0),
                                                          acc(t, 0.0)))(ts), ts)

    @jax.jit
    def pointwise(t, e, h):  # the matrices of eqs. 44, 46 and the residual of eq. 47 at (t, e)
        nabla_S_V = P(de(V))
        jerk = P(dt(acc))  # ∇²V
        snap = P(dt(jerk))  # ∇³V
        pairing = lambda u: ip(S(u, e), jerk(u, e))  # noqa: E731  ⟨S, ∇²V⟩ along the curve
        # V⟨S, ∇²V⟩ by the fourth-order central difference
        f = jax.vmap(pairing)(t + h * jnp.array([-2.0, -1.0, 1.0, 2.0]))
        ddt = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
        r47 = jnp.abs(ip(P(dt(S))(t, e), jerk(t, e)) - (ddt - ip(S(t, e), snap(t, e))))
        return (G(t, e), S(t, e), V(t, e), nabla_S_V(t, e), P(dt(S))(t, e), nabla_S_acc(t, e),
                P(dt(nabla_S_V))(t, e), r47)

    return integrals, pointwise


def variation_step_claims(t0: float = 0.45, n: int = 41, T: float = 1.0,
                          seed: int = 12) -> dict[str, float]:
    """Eqs. 42, 44, 46, 47 (the steps from J to eq. 48) on SO(3) ⊂ ℝ³ˣ³ with the Frobenius
    metric ⟨A, B⟩ = tr(AᵀB) (bi-invariant), whose Levi-Civita connection along any field
    is the tangential part of the ambient derivative, P_G(M) = G skew(GᵀM). A two-parameter
    family G(t, ε) = exp(εη(t))G(t) (Rodrigues, η vanishing with η̇ at t = 0, T), V = ∂ₜG,
    S = ∂_εG (coordinate fields: their Lie bracket is 0); ∇_V = P∂ₜ, ∇_S = P∂_ε by
    forward-mode autodiff. Eq. 42: dJ/dε of J = ½∫⟨∇_V V, ∇_V V⟩dt (central differences in ε,
    h = 1e-4: truncation h²/6·|J'''| plus rounding ε₆₄|J|/h ≲ 1e-9) = ∫⟨∇_S∇_V V, ∇_V V⟩dt
    (Simpson on the same n = 41 samples, so the quadrature is common): relative 1e-7. Eq. 44
    at (t₀, 0): ∇_S∇_V V = ∇_V∇_S V + ∇_[S,V]V − R(S, V)V with [S, V] = 0 and R(S, V)V =
    G·¼[[s, v], v] (eq. 50, s, v the body coordinates GᵀS, GᵀV); eq. 46 as the paper uses it,
    [S, V] the algebra bracket G[s, v] of the body coordinates: ∇_S V − ∇_V S = 0 on a
    variation, so it fails (≥ 1e-2; the fields' own bracket, 0, is what holds); eq. 47's
    integration by parts ⟨∇_V S, ∇²V⟩ = d/dt⟨S, ∇²V⟩ − ⟨S, ∇³V⟩ (∇²V = ∇_V∇_V V, ∇³V =
    ∇_V∇²V; d/dt⟨S, ∇²V⟩ by the fourth-order central difference, h = 1e-3: h⁴/30·|f⁽⁵⁾| +
    ε₆₄|f|/h ≲ 1e-10 for |f⁽⁵⁾| ≲ 1e3, tolerance 1e-7; the second-order difference at h = 1e-4
    measured 3e-7 here, |f‴| ≈ 2e2: the pairing holds third derivatives of G). Brackets of R
    and of eq. 46 by the toolkit's so3 bracket. O(1) values, a few dozen operations: 1e-13 for
    eq. 44."""
    from lietorch_cartan import algebra

    integrals, pointwise = _variation_family(seed, n, float(T))
    h = 1e-4
    Jp, Jm, rhs42 = integrals(h)
    dJ = (Jp - Jm) / (2 * h)
    out = {"eq. 42 (relative)": float(abs(dJ - rhs42) / abs(rhs42)),
           "eq. 42: |dJ/dε| (non-zero)": float(abs(dJ))}
    g, Sm, Vm, nabla_S_V, nabla_V_S, lhs44, nabla_V_nabla_S_V, r47 = pointwise(
        jnp.asarray(t0), jnp.asarray(0.0), 1e-3)
    hat = lambda w: jnp.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]],  # noqa: E731
                               [-w[1], w[0], 0.0]])
    vee = lambda W: jnp.stack([W[2, 1], W[0, 2], W[1, 0]])  # noqa: E731
    s, v = vee(g.T @ Sm), vee(g.T @ Vm)  # body coordinates of S, V
    br = lambda x, y: algebra.bracket(x, y, "so3")  # noqa: E731
    curvature = g @ hat(0.25 * br(br(s, v), v))  # R(S, V)V, eq. 50
    out["eq. 44"] = float(jnp.abs(lhs44 - (nabla_V_nabla_S_V - curvature)).max())
    out["eq. 46 (algebra bracket [s, v]): |∇_S V − ∇_V S − G[s, v]|"] = float(jnp.abs(
        nabla_S_V - nabla_V_S - g @ hat(br(s, v))).max())
    out["eq. 47"] = float(r47)
    where = "(SO(3) in ℝ³ˣ³, this report)"
    check("Selig", "eq. 42", "L_S J = dJ/dε (central differences) = ∫⟨∇_S∇_V V, ∇_V V⟩dt on "
          "SO(3), J = ½∫⟨∇_V V, ∇_V V⟩, ∇ the tangential part of d/dt (relative)", where,
          "finite differences", out["eq. 42 (relative)"], 1e-7)
    check("Selig", "eq. 42 (non-zero)", "the same dJ/dε is ≠ 0 (≥ 1e-2)", where,
          "finite differences", out["eq. 42: |dJ/dε| (non-zero)"], 1e-2, bound="lower")
    check("Selig", "eq. 44", "∇_S∇_V V = ∇_V∇_S V + ∇_[S,V]V − R(S, V)V on a variation of a "
          "curve in SO(3) ([S, V] = 0 for the coordinate fields; R(S, V)V = ¼[[S, V], V] of "
          "eq. 50 in body coordinates)", where, "closed form", out["eq. 44"], 1e-13)
    check("Selig", "eq. 46 (algebra bracket)", "∇_S V = ∇_V S + [S, V] with [S, V] read as the "
          "algebra bracket of the body coordinates fails on a variation (≥ 1e-2): there the "
          "fields commute and ∇_S V = ∇_V S (eq. 45 holds for left-invariant fields)", where,
          "closed form", out["eq. 46 (algebra bracket [s, v]): |∇_S V − ∇_V S − G[s, v]|"], 1e-2,
          bound="lower")
    check("Selig", "eq. 47", "⟨∇_V S, ∇²_V V⟩ = V⟨S, ∇²_V V⟩ − ⟨S, ∇³_V V⟩ (the integration by "
          "parts; ∇ the tangential part of d/dt, V⟨·⟩ = d/dt by 4th-order differences, h = 1e-3)",
          where, "finite differences", out["eq. 47"], 1e-7)
    return out
