"""Report section: Colón's Cartan-connection dynamics, worked through and measured.

Craig's 2-link arm (Colón §6) computed step by step with 2×2 complex su(2) matrices (Ξ(1),
Ξ(2), ∂ₜΞ, A_O(2), the forces and torques of eqs. 33–37) and checked against the library's
recursion and the closed form; the closed form at many random states in both
representations; agreement of ``rnea``, ``mass_matrix`` and ``forward_dynamics`` with
Pinocchio and MuJoCo C on robots of example-robot-data; float32 against float64.
"""

from __future__ import annotations

import pathlib
import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ..dynamics import forward_dynamics, mass_matrix, rnea
from ..groups import SU2
from ..kinematics import cartan_connections
from ..groundtruth import mujoco_dynamics, pinocchio_dynamics
from ..models import example_robot_urdf, load_example_robot, mujoco_from_urdf, planar_2link
from .claims import EPS32, check, erratum

TITLE = "Colón: Cartan connections and the recursive dynamics of robots"

ROBOTS = ("double_pendulum", "ur5", "kinova", "panda", "talos")
#: m1, m2, L1, L2 and the state (θ, θ̇, θ̈) of the worked example
EXAMPLE = dict(m1=1.3, m2=0.7, l1=0.9, l2=0.6, q=(0.4, -1.1), qd=(0.8, 0.3), qdd=(-0.5, 1.7))


def craig_torques(m1, m2, l1, l2, q, qd, qdd, g):
    """Craig's closed form (the digest), gravity g along −y of the base frame."""
    c1, c2, s2 = jnp.cos(q[0]), jnp.cos(q[1]), jnp.sin(q[1])
    c12 = jnp.cos(q[0] + q[1])
    t2 = (m2 * l1 * l2 * c2 * qdd[0] + m2 * l1 * l2 * s2 * qd[0] ** 2
          + m2 * l2**2 * (qdd[0] + qdd[1]) + m2 * l2 * g * c12)
    t1 = (m2 * l2**2 * (qdd[0] + qdd[1]) + m2 * l1 * l2 * c2 * (2 * qdd[0] + qdd[1])
          + (m1 + m2) * l1**2 * qdd[0] - m2 * l1 * l2 * s2 * qd[1] ** 2
          - 2 * m2 * l1 * l2 * s2 * qd[0] * qd[1] + m2 * l2 * g * c12 + (m1 + m2) * l1 * g * c1)
    return jnp.stack([t1, t2])


def _c(z: complex) -> str:
    re, im = float(np.real(z)), float(np.imag(z))
    if abs(im) < 5e-13:
        return f"{re:.4f}"
    if abs(re) < 5e-13:
        return f"{im:.4f}i"
    return f"{re:.4f}{im:+.4f}i"


def _mat(X) -> str:
    X = np.asarray(X)
    return "[[" + ", ".join(_c(z) for z in X[0]) + "], [" + ", ".join(_c(z) for z in X[1]) + "]]"


def _vec(x) -> str:
    return "(" + ", ".join(f"{float(v):.6f}" for v in np.asarray(x)) + ")"


def _example_errata(R1, acc1, a_o2, s1, expm) -> None:
    """Eq. 33 and eq. 37 of §6 evaluated as printed (2×2 matrices, O(1): tolerance 1e-13).

    Eq. 33 expands R(1)⁻¹(θ̈₁L₁σ̄₂ − θ̇₁²L₁σ̄₁)R(1) as e^{i(θ₂/2)σ₃}(…)e^{−i(θ₂/2)σ₃}, which is
    R(1)(…)R(1)⁻¹ since R(1) = e^{θ₂σ̄₃} = e^{i(θ₂/2)σ₃}; the printed result (the next line)
    is R(1)⁻¹(…)R(1). Eq. 37 expands R(1)σ̄₁R(1)⁻¹ with e^{i(θ₁/2)σ₃}; the printed result
    cos θ₂σ̄₁ + sin θ₂σ̄₂ needs θ₂."""
    inv = np.linalg.inv
    p = EXAMPLE
    (_, th2), (thd1, _), (thdd1, _), l1 = p["q"], p["qd"], p["qdd"], p["l1"]
    c, s = np.cos(th2), np.sin(th2)
    printed_a = np.asarray(SU2.hat(jnp.asarray([thdd1 * l1 * s - thd1**2 * l1 * c,
                                                thdd1 * l1 * c + thd1**2 * l1 * s, 0.0])))
    check("Colón", "eq. 33 (result)", "the printed A_O(2) = (θ̈₁L₁ sin θ₂ − θ̇₁²L₁ cos θ₂)σ̄₁ + "
          "(θ̈₁L₁ cos θ₂ + θ̇₁²L₁ sin θ₂)σ̄₂ equals the recursion", "kinematics.cartan_connections",
          "closed form", np.abs(printed_a - a_o2).max(), 1e-13)
    erratum("Colón", "eq. 33 (expansion)", "R(1)⁻¹XR(1) = e^{i(θ₂/2)σ₃} X e^{−i(θ₂/2)σ₃}",
            "R(1)⁻¹XR(1) = e^{−i(θ₂/2)σ₃} X e^{i(θ₂/2)σ₃} (R(1) = e^{i(θ₂/2)σ₃})",
            "each expansion against the printed result of eq. 33 (worked-example state)",
            "(su(2) matrices, this report)", np.abs(R1 @ acc1 @ inv(R1) - printed_a).max(),
            np.abs(inv(R1) @ acc1 @ R1 - printed_a).max(), 1e-13)
    rot = lambda a: expm(a) @ s1 @ inv(expm(a))  # noqa: E731
    printed_rot = c * s1 + s * np.asarray(SU2.hat(jnp.asarray([0.0, 1.0, 0.0])))
    erratum("Colón", "eq. 37 (expansion)", "R(1)σ̄₁R(1)⁻¹ = e^{i(θ₁/2)σ₃}σ̄₁e^{−i(θ₁/2)σ₃}",
            "e^{i(θ₂/2)σ₃}σ̄₁e^{−i(θ₂/2)σ₃} (R(1) rotates by θ₂)",
            "each against the printed next line cos θ₂σ̄₁ + sin θ₂σ̄₂ (worked-example state)",
            "(su(2) matrices, this report)", np.abs(rot(p["q"][0]) - printed_rot).max(),
            np.abs(rot(th2) - printed_rot).max(), 1e-13)


def worked_example() -> tuple[str, dict[str, float]]:
    """Colón §6 step by step in su(2) matrices (g = 0, as in the paper); Markdown and the
    discrepancies with the library recursion and the closed form."""
    p = EXAMPLE
    m1, m2, l1, l2 = p["m1"], p["m2"], p["l1"], p["l2"]
    th, thd, thdd = (np.asarray(p[k]) for k in ("q", "qd", "qdd"))
    s3 = np.asarray(SU2.hat(jnp.asarray([0.0, 0.0, 1.0])))
    s1 = np.asarray(SU2.hat(jnp.asarray([1.0, 0.0, 0.0])))
    expm = lambda a: np.asarray(SU2.exp(jnp.asarray([0.0, 0.0, a])).as_matrix())  # noqa: E731
    br = lambda X, Y: X @ Y - Y @ X  # noqa: E731
    inner = lambda X, Y: float(np.real(-2.0 * np.trace(X @ Y)))  # ⟨X, Y⟩ = −½ K(X, Y)  # noqa: E731
    R1 = expm(th[1])  # R(1) = e^{θ₂ σ̄₃}: S(2) → S(1)
    inv = np.linalg.inv
    # eq. 27 and eq. 30 (Ξ(0) ≡ 0)
    xi1, xi1d = thd[0] * s3, thdd[0] * s3
    xi2 = inv(R1) @ xi1 @ R1 + thd[1] * s3
    xi2d = inv(R1) @ xi1d @ R1 - br(thd[1] * s3, inv(R1) @ xi1 @ R1) + thdd[1] * s3
    X1, X2 = l1 * s1, l2 * s1  # centres of mass (the link tips); also P(2) = L1 σ̄₁
    # Lemma 6 / eq. 33: A_O(2) = R(1)⁻¹ (∂ₜΞ(1) X(1) + Ξ(1)(Ξ(1) X(1))) R(1), A_O(1) = 0
    a_o2 = inv(R1) @ (br(xi1d, X1) + br(xi1, br(xi1, X1))) @ R1
    # Theorem 3 / eq. 35 (point masses: 𝕀 = 0, so T(i) = 0)
    F1 = m1 * (br(xi1d, X1) + br(xi1, br(xi1, X1)))
    F2 = m2 * (br(xi2d, X2) + br(xi2, br(xi2, X2)) + a_o2)
    # eq. 36: n(2) = [X(2), F(2)];  eq. 37: n(1) = R n(2) R⁻¹ + [X(1), F(1)] + [P(2), R F(2) R⁻¹]
    N2 = br(X2, F2)
    N1 = R1 @ N2 @ inv(R1) + br(X1, F1) + br(X1, R1 @ F2 @ inv(R1))
    _example_errata(R1, br(xi1d, X1) + br(xi1, br(xi1, X1)), a_o2, s1, expm)
    tau = np.asarray([inner(N1, s3), inner(N2, s3)])

    arm = planar_2link(m1, m2, l1, l2)
    conn = cartan_connections(arm, th, thd, thdd, "su2")
    ref = np.asarray(craig_torques(m1, m2, l1, l2, th, thd, thdd, 0.0))
    lib = {rep: np.asarray(rnea(arm, th, thd, thdd, gravity=(0.0, 0.0, 0.0), representation=rep))
           for rep in ("su2", "so3")}
    vee = lambda X: np.asarray(SU2.vee(jnp.asarray(X)))  # noqa: E731
    errors = {
        "Ξ(2), ∂ₜΞ(2) vs cartan_connections": float(max(
            np.abs(vee(xi2) - conn.xi[1]).max(), np.abs(vee(xi2d) - conn.xi_dot[1]).max())),
        "A_O(2) vs cartan_connections": float(np.abs(vee(a_o2) - conn.a_origin[1]).max()),
        "τ (matrices) vs Craig closed form": float(np.abs(tau - ref).max()),
        "rnea su2 vs Craig closed form": float(np.abs(lib["su2"] - ref).max()),
        "rnea so3 vs Craig closed form": float(np.abs(lib["so3"] - ref).max()),
    }
    lines = [
        f"Craig's arm with point masses m₁ = {m1}, m₂ = {m2} at the tips of links L₁ = {l1}, "
        f"L₂ = {l2}, g = 0 (as in the paper), at θ = {p['q']}, θ̇ = {p['qd']}, "
        f"θ̈ = {p['qdd']}. Elements of su(2) are 2×2 complex matrices x·σ̄ in the normalised "
        "Pauli basis (σ̄₃ = (i/2)σ₃ = " + _mat(s3) + "); brackets are matrix commutators, the "
        "adjoint action S X S⁻¹ a matrix product, ⟨X, Y⟩ = −½K(X, Y) = −2 tr(XY).",
        "",
        "| quantity (paper eq.) | su(2) matrix | coordinates in σ̄ |",
        "|---|---|---|",
        f"| R(1) = e^(θ₂σ̄₃) | {_mat(R1)} | quaternion {_vec(SU2.from_matrix(R1).wxyz)} |",
        f"| Ξ(1) = Ω(0) (27) | {_mat(xi1)} | {_vec(vee(xi1))} |",
        f"| Ξ(2) = R(1)⁻¹Ξ(1)R(1) + Ω(1) (27) | {_mat(xi2)} | {_vec(vee(xi2))} |",
        f"| ∂ₜΞ(1) = Ω̇(0) (30) | {_mat(xi1d)} | {_vec(vee(xi1d))} |",
        f"| ∂ₜΞ(2) (30) | {_mat(xi2d)} | {_vec(vee(xi2d))} |",
        f"| A_O(2) (33) | {_mat(a_o2)} | {_vec(vee(a_o2))} |",
        f"| F(1) (35) | {_mat(F1)} | {_vec(vee(F1))} |",
        f"| F(2) (35) | {_mat(F2)} | {_vec(vee(F2))} |",
        f"| n(2) = [X(2), F(2)] (36) | {_mat(N2)} | {_vec(vee(N2))} |",
        f"| n(1) (37) | {_mat(N1)} | {_vec(vee(N1))} |",
        "",
        f"Joint torques τᵢ = ⟨n(i), σ̄₃⟩ = {_vec(tau)}; Craig's closed form {_vec(ref)}.",
        "",
        "| check | max abs difference |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in errors.items()]
    return "\n".join(lines), errors


#: the worked example's checks: error key → (label, statement, implemented in)
_EXAMPLE_CLAIMS = {
    "Ξ(2), ∂ₜΞ(2) vs cartan_connections": (
        "Thm. 1 / Lemma 5, eqs. 27, 30", "Ξ(2), ∂ₜΞ(2) by 2×2 su(2) matrices = the recursion",
        "kinematics.cartan_connections"),
    "A_O(2) vs cartan_connections": (
        "Lemma 6, eq. 33", "A_O(2) = R(1)⁻¹(∂ₜΞ(1)X(1) + Ξ(1)(Ξ(1)X(1)))R(1) = the recursion",
        "kinematics.cartan_connections"),
    "τ (matrices) vs Craig closed form": (
        "Thm. 3, eqs. 35–37", "τ from the su(2) matrix forces and torques = Craig's closed form",
        "(su(2) matrices, this report)"),
    "rnea su2 vs Craig closed form": ("eqs. 36–37", "rnea (su2) = Craig's closed form, g = 0",
                                      "dynamics.rnea"),
    "rnea so3 vs Craig closed form": ("eqs. 36–37", "rnea (so3) = Craig's closed form, g = 0",
                                      "dynamics.rnea"),
}


def worked_example_claims(errors: dict[str, float]) -> None:
    """Quantities O(1) in float64, a few dozen operations: 1e-13 ≈ 450 ε₆₄."""
    for key, (label, statement, where) in _EXAMPLE_CLAIMS.items():
        check("Colón", label, statement, where, "closed form", errors[key], 1e-13)


def inertia_operator_claims(n: int = 7, seed: int = 3) -> dict[str, float]:
    """Lemma 4, Prop. 2 and Theorem 2 on a random rigid cloud of n point masses, in 2×2 su(2)
    matrices: 𝕀(X) = −Σ m [P, [P, X]] is symmetric and positive definite for
    ⟨X, Y⟩ = −2 tr(XY), its matrix in σ̄ is the inertia tensor Σ m(|p|²I − ppᵀ), ϕ(principal
    axes) are its eigenvectors with the principal moments as eigenvalues, and Euler's
    equation 𝕀∂ₜΞ + [Ξ, 𝕀Ξ] equals the classical I ω̇ + ω × Iω. O(1) values: 1e-13."""
    rng = np.random.default_rng(seed)
    m, p = rng.uniform(0.2, 1.5, n), rng.normal(size=(n, 3))
    hat = lambda v: np.asarray(SU2.hat(jnp.asarray(v)))  # noqa: E731
    br = lambda X, Y: X @ Y - Y @ X  # noqa: E731
    inner = lambda X, Y: float(np.real(-2.0 * np.trace(X @ Y)))  # noqa: E731
    P = [hat(x) for x in p]
    op = lambda X: -sum(mk * br(Pk, br(Pk, X)) for mk, Pk in zip(m, P))  # noqa: E731
    basis = [hat(e) for e in np.eye(3)]
    M = np.array([[inner(Bi, op(Bj)) for Bj in basis] for Bi in basis])
    tensor = sum(mk * (pk @ pk * np.eye(3) - np.outer(pk, pk)) for mk, pk in zip(m, p))
    moments, axes = np.linalg.eigh(tensor)
    eig = max(np.abs(op(hat(a)) - lam * hat(a)).max() for lam, a in zip(moments, axes.T))
    w, dw = rng.normal(size=3), rng.normal(size=3)
    Xi, dXi = hat(w), hat(dw)
    euler_su2 = op(dXi) + br(Xi, op(Xi))
    euler = tensor @ dw + np.cross(w, tensor @ w)
    out = {"symmetric": float(np.abs(M - M.T).max()), "tensor": float(np.abs(M - tensor).max()),
           "min eigenvalue / max": float(np.linalg.eigvalsh(M).min() / np.abs(M).max()),
           "eigenvectors": float(eig), "Euler": float(np.abs(euler_su2 - hat(euler)).max())}
    where = "groups.SU2.hat (brackets in 2×2 matrices)"
    check("Colón", "Lemma 4", "𝕀 is symmetric for ⟨,⟩ = −½K", where, "invariant",
          out["symmetric"], 1e-13)
    check("Colón", "Lemma 4", "𝕀 is positive definite: λ_min/‖𝕀‖ (a generic cloud: ≥ 1e-3)",
          where, "invariant", out["min eigenvalue / max"], 1e-3, bound="lower")
    check("Colón", "Prop. 2", "matrix of 𝕀 in σ̄ = the inertia tensor Σm(|p|²I − ppᵀ)", where,
          "closed form", out["tensor"], 1e-13)
    check("Colón", "Prop. 2", "𝕀 ϕ(principal axis) = principal moment · ϕ(axis)", where,
          "closed form", out["eigenvectors"], 1e-13)
    check("Colón", "Thm. 2", "𝕀∂ₜΞ + [Ξ, 𝕀Ξ] = ϕ(I ω̇ + ω × I ω), non-zero inertia", where,
          "closed form", out["Euler"], 1e-13)
    return out


def closed_form_agreement(n: int = 1000, seed: int = 0) -> list[tuple[str, float, float]]:
    """(representation, g, max |rnea − closed form|) over n random arms and states."""
    rng = np.random.default_rng(seed)
    params = rng.uniform(0.3, 2.0, (n, 4))
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    qd, qdd = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    rows = []
    for rep in ("su2", "so3"):
        ours = jax.jit(lambda g, rep=rep: jax.vmap(
            lambda p, *s: rnea(planar_2link(*p), *s, gravity=jnp.stack([0.0, -g, 0.0]),
                               representation=rep))(params, q, qd, qdd))
        for g in (0.0, 9.81):
            ref = jax.vmap(lambda p, *s: craig_torques(*p, *s, g))(params, q, qd, qdd)
            rows.append((rep, g, float(jnp.abs(ours(g) - ref).max())))
    return rows


def _errors(ours, ref) -> tuple[float, float]:
    """(max abs, max over samples of the ∞-norm relative error)."""
    ours, ref = np.asarray(ours, np.float64), np.asarray(ref, np.float64)
    axes = tuple(range(1, ref.ndim))
    abs_err = np.abs(ours - ref).max(axis=axes)
    return float(abs_err.max()), float((abs_err / np.abs(ref).max(axis=axes)).max())


def _states(model, n, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (n, model.nq)), rng.normal(size=(n, model.nv)),
            rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv)))


@jax.jit
def _ours(model, q, qd, qdd, tau) -> dict[str, jax.Array]:
    """The four functions of the peer table on a batch of states, in one compiled program."""
    return {
        "rnea (so3)": jax.vmap(lambda *s: rnea(model, *s))(q, qd, qdd),
        "rnea (su2)": jax.vmap(lambda *s: rnea(model, *s, representation="su2"))(q, qd, qdd),
        "mass_matrix": jax.vmap(lambda x: mass_matrix(model, x))(q),
        "forward_dynamics": jax.vmap(lambda *s: forward_dynamics(model, *s))(q, qd, tau),
    }


def peer_table(n: int = 4, seed: int = 0, progress: Callable[[str], None] = lambda s: None):
    """Rows (robot, nq, function, peer, max abs, max rel) against Pinocchio and MuJoCo C
    (each loading the same URDF; MuJoCo with limits, damping, friction, armature, springs
    and equality constraints off)."""
    import pinocchio as pin

    rows = []
    for name in ROBOTS:
        progress(name)
        model = load_example_robot(name)
        urdf = str(example_robot_urdf(name))
        q, qd, qdd, tau = _states(model, n, seed)
        ours = _ours(model, q, qd, qdd, tau)
        states = {"q": q, "qd": qd, "qdd": qdd, "tau": tau}
        peers = {"Pinocchio": pinocchio_dynamics(model, pin.buildModelFromUrdf(urdf), **states),
                 "MuJoCo": mujoco_dynamics(model, mujoco_from_urdf(urdf), **states)}
        for fname, value in ours.items():
            key = fname.split(" ")[0]
            for peer, ref in peers.items():
                rows.append((name, model.nq, fname, peer, *_errors(value, ref[key])))
    return rows


def float32_table(n: int = 4, seed: int = 1) -> list[tuple[str, str, float, float]]:
    """(robot, function, max relative error of float32 vs float64, max cond₂ M(q)) for the
    Panda and Talos (float32 parameters and states; float64 at the float32-rounded states)."""
    rows = []
    for name in ("panda", "talos"):
        model = load_example_robot(name)
        m32 = model.astype(jnp.float32)
        q, qd, qdd, _ = (x.astype(np.float32) for x in _states(model, n, seed))
        r64 = _ours(model, *(x.astype(np.float64) for x in (q, qd, qdd, qdd)))
        r32 = _ours(m32, q, qd, qdd, qdd)
        cond = float(np.linalg.cond(np.asarray(r64["mass_matrix"])).max())
        for fname in ("rnea (so3)", "rnea (su2)", "mass_matrix", "forward_dynamics"):
            rows.append((name, fname, _errors(r32[fname], r64[fname])[1], cond))
    return rows


def dynamics_claims(closed, peers, f32) -> None:
    """Tolerances: torques ≲ 100 N·m over 1000 arms: 1e-10 absolute (≈ 5 ε₆₄·100·dozens of
    ops); peers (different algorithms, same float64 model): 1e-10 relative for rnea and M,
    cond(M)·1e-12 ≤ 1e-8 for forward dynamics (cond ≲ 1e4 on these robots); float32: 1e3 ε₃₂
    for rnea and M, and cond₂(M)·1e2 ε₃₂ for forward dynamics (a linear solve)."""
    check("Colón", "eqs. 36–37 + gravity", "rnea (su2, so3) = Craig's closed form over 1000 "
          "random arms and states, g = 0 and 9.81", "dynamics.rnea", "closed form",
          max(e for *_, e in closed), 1e-10)
    for robot, _, fname, peer, _, rel in peers:
        tol = 1e-8 if fname == "forward_dynamics" else 1e-10
        check("Colón", "§5 recursion", f"{fname} = {peer} on {robot} (relative)",
              f"dynamics.{fname.split(' ')[0]}", "peer", rel, tol)
    for robot, fname, rel, cond in f32:
        tol = (1e2 * cond if fname == "forward_dynamics" else 1e3) * EPS32
        check("toolkit", "float32", f"{fname} on {robot}: float32 vs float64 (relative; "
              f"cond₂ M = {cond:.0e})", f"dynamics.{fname.split(' ')[0]}", "peer", rel, tol)


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    progress("worked example")
    example, errors = worked_example()
    worked_example_claims(errors)
    inertia = inertia_operator_claims()
    progress("closed form")
    closed = closed_form_agreement()
    start = time.perf_counter()
    peers = peer_table(progress=progress)
    peer_time = time.perf_counter() - start
    progress("float32")
    f32 = float32_table()
    dynamics_claims(closed, peers, f32)
    parts = [
        "Colón's recursions, as implemented in `lietorch_cartan.kinematics.cartan_connections` "
        "and `lietorch_cartan.dynamics.rnea`: the Cartan connection Ξ(i) = R⁻¹Ξ(i−1)R + Ω "
        "(eq. 11), its derivative ∂ₜΞ(i) = R⁻¹∂ₜΞ(i−1)R − [Ω, R⁻¹Ξ(i−1)R] + Ω̇ (eq. 21), origin "
        "accelerations by Lemma 6, Newton (Theorem 3) and Euler (Theorem 2) per body, and the "
        "inward Craig-style propagation with brackets and adjoint actions.",
        "", "### Craig's 2-link arm worked through (§6)", "", example, "",
        "### The inertia operator (Lemma 4, Prop. 2) and Euler's equation (Thm. 2)", "",
        "A random cloud of 7 point masses, 𝕀(X) = −Σ m[P, [P, X]] in 2×2 matrices:", "",
        "| check | value |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in inertia.items()] + ["",
        "The paper's final expressions for τ₂ (eq. 36) and τ₁ (eq. 37) equal Craig's closed "
        "form at g = 0; with gravity along −y the digest's closed form is reproduced too:",
        "", "| representation | g | max abs error over 1000 random arms and states |",
        "|---|---|---|",
    ] + [f"| {r} | {g} | {e:.1e} |" for r, g, e in closed] + [
        "", "### Agreement with Pinocchio and MuJoCo C", "",
        "Random states q ∈ [−π, π], q̇, q̈, τ ~ N(0, 1), 4 per robot, float64; forward dynamics "
        "at the sampled τ. Relative error: max over samples of max|ours − peer| / max|peer|. "
        "Joint vectors are mapped by joint name (Pinocchio: (cos, sin) for continuous joints).",
        "", "| robot | nq | function | peer | max abs error | max rel error |",
        "|---|---|---|---|---|---|",
    ] + [f"| {r} | {nq} | {f} | {p} | {a:.1e} | {e:.1e} |" for r, nq, f, p, a, e in peers] + [
        "", f"(peer comparisons computed in {peer_time:.1f} s, compilation included)", "",
        "### float32 against float64", "",
        "| robot | function | max rel error | max cond₂ M(q) |", "|---|---|---|---|",
    ] + [f"| {r} | {f} | {e:.1e} | {c:.1e} |" for r, f, e, c in f32]
    return "\n".join(parts)
