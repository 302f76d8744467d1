"""Selig, "Curves of stationary acceleration in SE(3)": Figures 1–3, the closed-form-vs-solver
error table, fitted convergence orders, and interpolation costs against two baselines."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .claims import check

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
    check("Selig", "Fig. 3, §9", "the solver from the Frenet–Serret motion's initial jet (κ = t/2 "
          "+ 1, τ = t) follows the frame-integrated curve on [0, 6] (reference: RK4, h⁴ ≈ 2e-8)",
          "curves.stationary.integrate_stationary_acceleration", "closed form", fs_err, 1e-6)
    conv = _convergence_table(progress)
    costs = _cost_table(progress)
    progress("errata")
    errata_claims()
    progress("stationarity of J")
    stationarity = _stationarity_section()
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

### Stationary points of the acceleration functional (Selig's central claim)

{stationarity}

### Interpolation: acceleration cost and jerk through the same data

G0, G1, V0, V1 generic, T = 1.3; costs by Simpson's rule on 101 samples. ω̇ is the rotational
part (the Killing form Q_∞ gives −2·½∫‖ω̇‖²); Q₀ is the Klein form (indefinite); jerk is
∇_V∇_V V = V̈ − ½[V, V̇] (eq. 40 with its sign corrected for spatial V). The screw motion has
constant V (zero cost) but misses the end velocities.

{costs}
"""
