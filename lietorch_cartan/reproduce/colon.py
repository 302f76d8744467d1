"""Report section: Colón's Cartan-connection dynamics, worked through and measured.

Craig's 2-link arm (Colón §6) computed step by step with 2×2 complex su(2) matrices (Ξ(1),
Ξ(2), ∂ₜΞ, A_O(2), the forces and torques of eqs. 33–37) and checked against the library's
recursion and the closed form; the closed form at many random states in both
representations; agreement of ``rnea``, ``mass_matrix`` and ``forward_dynamics`` with
Pinocchio and MuJoCo C on robots of example-robot-data; float32 against float64.
"""

from __future__ import annotations

import functools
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


def _printed_35_37(F1, F2, N1, N2) -> dict[str, float]:
    """Eqs. 35–37's printed results, transcribed term by term, against the matrix route
    (F(1), F(2) of eq. 35; n(2) = (…)σ̄₃ of eq. 36; the joint force f(1) = R(1)F(2)R(1)⁻¹ +
    F(1) and n(1) = (…)σ̄₃ of eq. 37) and the printed τ₁, τ₂ against Craig's closed form."""
    p = EXAMPLE
    m1, m2, l1, l2 = p["m1"], p["m2"], p["l1"], p["l2"]
    (_, th2), (d1, d2), (a1, a2) = p["q"], p["qd"], p["qdd"]
    c, s = np.cos(th2), np.sin(th2)
    e1, e2, e3 = (np.asarray(SU2.hat(jnp.asarray(v))) for v in np.eye(3))
    F1p = m1 * l1 * a1 * e2 - m1 * d1**2 * l1 * e1
    A = m2 * a1 * l1 * s - m2 * d1**2 * l1 * c - m2 * (d1 + d2) ** 2 * l2
    B = m2 * d1**2 * l1 * s + m2 * a1 * l1 * c + m2 * l2 * (a1 + a2)
    F2p = A * e1 + B * e2
    f1p = A * (c * e1 + s * e2) + B * (-s * e1 + c * e2) + F1p
    tau2 = m2 * l1 * l2 * d1**2 * s + m2 * l1 * l2 * a1 * c + m2 * l2**2 * (a1 + a2)
    tau1 = (tau2 + m1 * l1**2 * a1 + m2 * l1**2 * a1 - m2 * (d1 + d2) ** 2 * l1 * l2 * s
            + m2 * l1 * l2 * (a1 + a2) * c)
    R1 = np.asarray(SU2.exp(jnp.asarray([0.0, 0.0, th2])).as_matrix())
    f1 = R1 @ F2 @ np.linalg.inv(R1) + F1
    ref = np.asarray(craig_torques(m1, m2, l1, l2, np.asarray(p["q"]), np.asarray(p["qd"]),
                                   np.asarray(p["qdd"]), 0.0))
    return {
        "printed F(1), F(2) (35) vs matrices": float(max(np.abs(F1p - F1).max(),
                                                          np.abs(F2p - F2).max())),
        "printed n(2) (36) vs matrices": float(np.abs(tau2 * e3 - N2).max()),
        "printed f(1) (37) vs matrices": float(np.abs(f1p - f1).max()),
        "printed n(1) (37) vs matrices": float(np.abs(tau1 * e3 - N1).max()),
        "printed τ₁, τ₂ (36–37) vs Craig closed form": float(np.abs(np.array([tau1, tau2])
                                                                    - ref).max()),
    }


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
        **_printed_35_37(F1, F2, N1, N2),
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
        "Thm. 1 / Lemmas 2, 5, eqs. 9, 27, 30", "Ξ(2), ∂ₜΞ(2) by 2×2 su(2) matrices = the recursion",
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
    "printed F(1), F(2) (35) vs matrices": (
        "eq. 35 (printed)", "the printed F(1) = m₁L₁θ̈₁σ̄₂ − m₁θ̇₁²L₁σ̄₁ and F(2) = the matrix "
        "route", "(su(2) matrices, this report)"),
    "printed n(2) (36) vs matrices": (
        "eq. 36 (printed)", "the printed n(2) = (m₂L₁L₂θ̇₁² sin θ₂ + m₂L₁L₂θ̈₁ cos θ₂ + "
        "m₂L₂²(θ̈₁ + θ̈₂))σ̄₃ = [X(2), F(2)]", "(su(2) matrices, this report)"),
    "printed f(1) (37) vs matrices": (
        "eq. 37 (printed f(1))", "the printed joint force (…)(cos θ₂σ̄₁ + sin θ₂σ̄₂) + "
        "(…)(−sin θ₂σ̄₁ + cos θ₂σ̄₂) + F(1) = R(1)F(2)R(1)⁻¹ + F(1)",
        "(su(2) matrices, this report)"),
    "printed n(1) (37) vs matrices": (
        "eq. 37 (printed n(1))", "the printed final n(1) = (…)σ̄₃ = the matrix route",
        "(su(2) matrices, this report)"),
    "printed τ₁, τ₂ (36–37) vs Craig closed form": (
        "τ of eqs. 36–37 (printed)", "the printed τ₁, τ₂, evaluated as printed, = Craig's "
        "closed form at g = 0", "(transcription, this report)"),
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
    check("Colón", "Thm. 2 / eq. 16", "𝕀∂ₜΞ + [Ξ, 𝕀Ξ] = ϕ(I ω̇ + ω × I ω), non-zero inertia", where,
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


# ---- gauge change with a moving base (eqs. 2, 3, 11, 21 with Ξ(0) ≠ 0) -------------------

def _su2_ops():
    """(hat, vee, bracket, ⟨,⟩ = −2 tr(XY)) on 2×2 complex matrices (NumPy)."""
    hat = lambda v: np.asarray(SU2.hat(jnp.asarray(v, float)))  # noqa: E731
    vee = lambda X: np.asarray(SU2.vee(jnp.asarray(X)))  # noqa: E731
    br = lambda X, Y: X @ Y - Y @ X  # noqa: E731
    inner = lambda X, Y: float(np.real(-2.0 * np.trace(X @ Y)))  # noqa: E731
    return hat, vee, br, inner


#: the normalised Pauli basis σ̄ₖ (3, 2, 2), written out (independent of ``groups``)
_SIGMA = np.array([[[0, 0.5j], [0.5j, 0]], [[0, -0.5], [0.5, 0]], [[0.5j, 0], [0, -0.5j]]])


def _expm_su2(xi):
    """exp(ξ·σ̄) = cos(θ/2) I + (2/θ) sin(θ/2) ξ·σ̄, θ = |ξ| > 0 ((ξ·σ̄)² = −θ²/4 I), in jnp
    for forward-mode derivatives (the independent route of the checks below)."""
    theta = jnp.linalg.norm(xi)
    X = jnp.einsum("i,ijk->jk", xi.astype(complex), jnp.asarray(_SIGMA))
    return jnp.cos(theta / 2) * jnp.eye(2) + (2 * jnp.sin(theta / 2) / theta) * X


def _expm_so3(w):
    """Rodrigues' rotation matrix of w (|w| > 0), in jnp."""
    theta = jnp.linalg.norm(w)
    K = jnp.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]) / theta
    return jnp.eye(3) + jnp.sin(theta) * K + (1 - jnp.cos(theta)) * K @ K


#: the moving base and the two joints of the gauge-change check: b(t) = b₀ + b₁t + b₂t²
#: (the base frame S(0) = exp(b(t)·σ̄) relative to an inertial frame), joint axes, θ(t)
GAUGE = dict(b=((0.3, -0.5, 0.8), (0.7, 0.2, -0.4), (-0.3, 0.6, 0.25)),
             axes=((0.2, -0.3, 1.0), (0.3, 0.8, 0.5)), p=((0.1, 0.2, 0.0), (0.9, 0.1, -0.05)),
             theta=((0.4, 0.8, -0.25), (-1.1, 0.3, 0.85)), t=0.3)


def _gauge_mjcf(p=GAUGE) -> str:
    (a1, a2), (p1, p2) = p["axes"], p["p"]
    inertial = '<inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>'
    return f"""<mujoco><worldbody><body name="base"><joint name="base" type="ball"/>{inertial}
  <body name="l1" pos="{p1[0]} {p1[1]} {p1[2]}">
    <joint name="j1" type="hinge" axis="{a1[0]} {a1[1]} {a1[2]}"/>{inertial}
    <body name="l2" pos="{p2[0]} {p2[1]} {p2[2]}">
      <joint name="j2" type="hinge" axis="{a2[0]} {a2[1]} {a2[2]}"/>{inertial}
    </body></body></body></worldbody></mujoco>"""


@jax.jit
def _gauge_jets(b, axes, theta, t):
    """B, A₀, A₁ (b(t), θᵢ(t) quadratics: rows of coefficients), their first and second
    time derivatives, the Maurer–Cartan forms of B, BA₀, BA₀A₁ and their derivatives, at t
    (forward-mode autodiff of the 2×2 matrices)."""
    poly = lambda c, t: c[0] + c[1] * t + c[2] * t * t  # noqa: E731
    mats = lambda t: (_expm_su2(poly(b, t)),  # noqa: E731
                      _expm_su2(axes[0] * poly(theta[0], t)),
                      _expm_su2(axes[1] * poly(theta[1], t)))
    d1 = jax.jacfwd(mats)

    def mc(t):  # Maurer–Cartan forms of B, B A₀, B A₀ A₁ (the connections Ξ(0), Ξ(1), Ξ(2))
        Bt, A0t, A1t = mats(t)
        dBt, dA0t, dA1t = d1(t)
        M1, dM1 = Bt @ A0t, dBt @ A0t + Bt @ dA0t
        M2, dM2 = M1 @ A1t, dM1 @ A1t + M1 @ dA1t
        return tuple(jnp.linalg.solve(M, dM) for M, dM in ((Bt, dBt), (M1, dM1), (M2, dM2)))

    return mats(t), d1(t), jax.jacfwd(d1)(t), mc(t), jax.jacfwd(mc)(t)


def gauge_change_claims(p=GAUGE) -> dict[str, float]:
    """Colón eq. 2 (Ξ′ = A⁻¹dA + A⁻¹ΞA), Prop. 1 / eq. 3 and the recursions eqs. 11, 21 with
    a *moving* base frame (Ξ(0) = B⁻¹Ḃ ≠ 0), in 2×2 su(2) matrices, against the Maurer–Cartan
    form (BA₀A₁)⁻¹d(BA₀A₁) of the whole product and its time derivative by forward-mode
    autodiff; and ``kinematics.cartan_connections`` on the same chain with a ball joint for
    the base (q: the base quaternion, v = Ξ(0), v̇ = ∂ₜΞ(0)) against eq. 3. O(1) values, a
    few dozen operations: 1e-13."""
    from ..models import from_mjcf

    inv = np.linalg.inv
    vee = _su2_ops()[1]
    br = lambda X, Y: X @ Y - Y @ X  # noqa: E731
    b = jnp.asarray(p["b"])
    axes = jnp.asarray(p["axes"]) / jnp.linalg.norm(jnp.asarray(p["axes"]), axis=-1)[:, None]
    theta = jnp.asarray(p["theta"])
    t0 = p["t"]
    (B, A0, A1), (dB, dA0, dA1), (ddB, ddA0, ddA1), xi_direct, xid_direct = (
        [np.asarray(x) for x in group] for group in _gauge_jets(b, axes, theta, t0))
    poly = lambda c, t: c[0] + c[1] * t + c[2] * t * t  # noqa: E731
    xi0, xid0 = xi_direct[0], xid_direct[0]
    om = [inv(A0) @ dA0, inv(A1) @ dA1]  # Ω(i) = A(i)⁻¹ dA(i)
    omd = [inv(A0) @ ddA0 - inv(A0) @ dA0 @ inv(A0) @ dA0,
           inv(A1) @ ddA1 - inv(A1) @ dA1 @ inv(A1) @ dA1]
    eq2 = inv(A0) @ dA0 + inv(A0) @ xi0 @ A0
    A01, dA01 = A0 @ A1, dA0 @ A1 + A0 @ dA1
    eq3 = inv(A01) @ dA01 + inv(A01) @ xi0 @ A01
    rec1 = inv(A0) @ xi0 @ A0 + om[0]  # eq. 11
    rec2 = inv(A1) @ rec1 @ A1 + om[1]
    recd1 = inv(A0) @ xid0 @ A0 - br(om[0], inv(A0) @ xi0 @ A0) + omd[0]  # eq. 21
    recd2 = inv(A1) @ recd1 @ A1 - br(om[1], inv(A1) @ rec1 @ A1) + omd[1]

    model = from_mjcf(_gauge_mjcf(p))
    q = np.concatenate([np.asarray(SU2.exp(poly(b, t0)).wxyz),
                        [float(poly(theta[0], t0)), float(poly(theta[1], t0))]])
    qd = np.concatenate([vee(xi0), [float(theta[k][1] + 2 * theta[k][2] * t0) for k in (0, 1)]])
    qdd = np.concatenate([vee(xid0), [float(2 * theta[k][2]) for k in (0, 1)]])
    conn = cartan_connections(model, q, qd, qdd, "su2")
    tip = model.topology.body_names.index("l2")
    out = {
        "eq. 2 (Ξ(1) from Ξ(0) ≠ 0)": float(np.abs(eq2 - xi_direct[1]).max()),
        "eq. 3 (Ξ(2) from Ξ(0) ≠ 0)": float(np.abs(eq3 - xi_direct[2]).max()),
        "eq. 11 recursion, Ξ(0) ≠ 0": float(np.abs(rec2 - xi_direct[2]).max()),
        "eq. 21 recursion, Ξ(0) ≠ 0": float(np.abs(recd2 - xid_direct[2]).max()),
        "cartan_connections, moving base": float(max(
            np.abs(np.asarray(conn.xi[tip]) - vee(eq3)).max(),
            np.abs(np.asarray(conn.xi_dot[tip]) - vee(recd2)).max())),
        "smaller of max‖Ξ(0)‖, max‖∂ₜΞ(0)‖ coordinates (the base moves)": float(
            min(np.abs(vee(xi0)).max(), np.abs(vee(xid0)).max())),
    }
    where = "(su(2) matrices, this report)"
    for key in list(out)[:4]:
        check("Colón", key.split(" (")[0].split(" recursion")[0] + " (Ξ(0) ≠ 0)",
              f"{key}: the matrix formula = (BA₀A₁)⁻¹d(BA₀A₁) (autodiff)", where,
              "closed form", out[key], 1e-13)
    check("Colón", "Prop. 1 / Thm. 1 (moving base)", "cartan_connections (su2) of a chain on "
          "a ball-jointed base = eq. 3 with Ξ(0) = the base's angular velocity, and ∂ₜΞ",
          "kinematics.cartan_connections", "closed form",
          out["cartan_connections, moving base"], 1e-13)
    return out


def moving_frame_claims(t: float = 0.4) -> dict[str, float]:
    """Colón eq. 6 (conjugation of the Pauli matrices by e^{−iθσ₃/2}: scipy's expm and
    ``SU2.exp``); eq. 1 (the acceleration of a point in a rotating frame, written in so(3)):
    A′ = Ẍ′ + [Ω̇, X′] + 2[Ω, Ẋ′] + [Ω, [Ω, X′]] with Ω = R⁻¹Ṙ, against the second derivative
    of R X′ R⁻¹ (R(t) = ``SO3.exp`` of a quadratic, X′(t) generic; autodiff); and Lemma 1
    (eq. 7), the covariant derivative D_t X = ∂ₜX + [Ξ, X] with Ξ = S⁻¹Ṡ in su(2):
    S⁻¹ d/dt(S X S⁻¹) S (S(t) = ``SU2.exp``; brackets ``algebra.bracket``). O(1) values,
    tolerance 1e-13."""
    from ..algebra import bracket
    from ..groups import SO3

    k = jnp.asarray(np.random.default_rng(17).normal(size=(6, 3)))
    poly = lambda c, t: c[0] + c[1] * t + c[2] * t * t  # noqa: E731
    d = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
    x = lambda t: poly(k[3:], t) + jnp.sin(t) * k[0]  # noqa: E731
    out = {}
    for name, G, algebra in (("so3", SO3, "so3"), ("su2", SU2, "su2")):
        R = lambda t, G=G: G.exp(poly(k[:3], t))  # noqa: E731
        hat, vee = G.hat, G.vee
        X = lambda t, R=R, hat=hat: R(t).as_matrix() @ hat(x(t)) @ R(t).inverse().as_matrix()  # noqa: E731
        M, dM = R(t).as_matrix(), d(lambda s: R(s).as_matrix(), t)
        Om = vee(jnp.linalg.solve(M, dM))  # Ω = R⁻¹Ṙ (Ξ for su(2))
        dOm = d(lambda s, R=R, vee=vee: vee(jnp.linalg.solve(
            R(s).as_matrix(), d(lambda u: R(u).as_matrix(), s))), t)
        br = lambda a, b, algebra=algebra: bracket(a, b, algebra)  # noqa: E731
        Minv = jnp.linalg.inv(M)
        if name == "so3":  # eq. 1: the body-frame acceleration of the moving point
            A = vee(Minv @ d(lambda s: d(X, s), t) @ M)
            rhs = (d(lambda s: d(x, s), t) + br(dOm, x(t)) + 2 * br(Om, d(x, t))
                   + br(Om, br(Om, x(t))))
            out["eq. 1: body acceleration in a rotating frame"] = float(jnp.abs(A - rhs).max())
        else:  # Lemma 1: D_t X = ∂ₜX + [Ξ, X]
            D = vee(Minv @ d(X, t) @ M)
            out["Lemma 1 (eq. 7): D_t X"] = float(jnp.abs(D - (d(x, t) + br(Om, x(t)))).max())
    # eq. 6: e^{−iθσ₃/2} σ_k e^{iθσ₃/2} for the plain Pauli matrices, by scipy's expm and by
    # SU2.exp(−θ e₃) (e^{−iθσ₃/2} = e^{−θσ̄₃}, σ̄₃ = (i/2)σ₃)
    import scipy.linalg

    pauli = np.array([[[0, 1], [1, 0]], [[0, -1j], [1j, 0]], [[1, 0], [0, -1]]])
    err6 = 0.0
    for theta in (0.3, 1.1, 2.9):
        c, sn = np.cos(theta), np.sin(theta)
        rhs = (c * pauli[0] + sn * pauli[1], -sn * pauli[0] + c * pauli[1], pauli[2])
        for E in (scipy.linalg.expm(-0.5j * theta * pauli[2]),
                  np.asarray(SU2.exp(jnp.asarray([0.0, 0.0, -theta])).as_matrix())):
            err6 = max(err6, max(float(np.abs(E @ P @ np.linalg.inv(E) - r).max())
                                 for P, r in zip(pauli, rhs)))
    out["eq. 6: e^{−iθσ₃/2} σ_k e^{iθσ₃/2}"] = err6
    check("Colón", "eq. 6", "e^{−iθσ₃/2}σ₁e^{iθσ₃/2} = σ₁ cos θ + σ₂ sin θ, σ₂ ↦ −σ₁ sin θ + "
          "σ₂ cos θ, σ₃ fixed (Pauli matrices; scipy expm and SU2.exp)", "groups.SU2",
          "closed form", err6, 1e-13)
    check("Colón", "eq. 1", "A′ = Ẍ′ + [Ω̇, X′] + 2[Ω, Ẋ′] + [Ω, [Ω, X′]] in so(3) (Ω = R⁻¹Ṙ) = "
          "the second derivative of R X′ R⁻¹ in the moving frame", "algebra.bracket, groups.SO3",
          "closed form", out["eq. 1: body acceleration in a rotating frame"], 1e-13)
    check("Colón", "Lemma 1 (eq. 7)", "D_t X = ∂ₜX + [Ξ, X], Ξ = S⁻¹Ṡ in su(2) = S⁻¹ d/dt"
          "(S X S⁻¹) S", "algebra.bracket, groups.SU2", "closed form",
          out["Lemma 1 (eq. 7): D_t X"], 1e-13)
    return out


# ---- a spatial arm where every term of §5 is non-trivial --------------------------------

#: two links with non-parallel joint axes, centres of mass off the links, full inertia
#: tensors (about the CoM, body axes) and gravity; the state of the planar example
SPATIAL = dict(mass=(1.3, 0.7), axes=((0.2, -0.3, 1.0), (0.3, 0.8, 0.5)), p2=(0.9, 0.1, -0.05),
               com=((0.45, 0.06, -0.03), (0.3, -0.04, 0.08)),
               inertia=(((0.09, 0.01, -0.005), (0.01, 0.12, 0.008), (-0.005, 0.008, 0.05)),
                        ((0.03, -0.004, 0.006), (-0.004, 0.02, 0.003), (0.006, 0.003, 0.04))),
               gravity=(0.0, 0.0, -9.81))


def spatial_mjcf(p=SPATIAL) -> str:
    """MJCF of the spatial arm (joints at the body origins, MuJoCo's ``fullinertia``)."""
    def body(k):
        I, c, a = np.asarray(p["inertia"][k]), p["com"][k], p["axes"][k]
        full = " ".join(f"{x:g}" for x in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
        return (f'<joint name="j{k + 1}" type="hinge" axis="{a[0]} {a[1]} {a[2]}"/>'
                f'<inertial pos="{c[0]} {c[1]} {c[2]}" mass="{p["mass"][k]}" '
                f'fullinertia="{full}"/>')
    g, p2 = p["gravity"], p["p2"]
    return f"""<mujoco><option gravity="{g[0]} {g[1]} {g[2]}"/><worldbody>
  <body name="l1">{body(0)}<body name="l2" pos="{p2[0]} {p2[1]} {p2[2]}">{body(1)}</body></body>
</worldbody></mujoco>"""


@jax.jit
def _link_rates(axes, q, qd, qdd):
    """(ω, ω̇) (2, 3) of the two links in body axes: ω = vee(QᵀQ̇) of the rotation matrices
    Q₁ = exp(θ₁n₁), Q₂ = Q₁ exp(θ₂n₂) (Rodrigues) along θ(t) = θ + θ̇t + θ̈t²/2, and its
    forward-mode derivative at t = 0."""
    th = lambda t: q + qd * t + 0.5 * qdd * t * t  # noqa: E731

    def Qs(t):
        Q1 = _expm_so3(axes[0] * th(t)[0])
        return Q1, Q1 @ _expm_so3(axes[1] * th(t)[1])

    def omegas(t):
        dQ = jax.jacfwd(Qs)(t)
        return jnp.stack([jnp.stack([W[2, 1], W[0, 2], W[1, 0]])
                          for W in (Q.T @ d for Q, d in zip(Qs(t), dQ))])

    return omegas(0.0), jax.jacfwd(omegas)(0.0)


def _euler_classical(p, q, qd, qdd):
    """Per link (ω, ω̇, T = Iω̇ + ω × Iω) in body axes from rotation matrices (Rodrigues) and
    forward-mode autodiff (``_link_rates``): no brackets."""
    axes = np.asarray(p["axes"], float)
    axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
    w, dw = (np.asarray(x) for x in _link_rates(*(jnp.asarray(x, float)
                                                  for x in (axes, q, qd, qdd))))
    inertia = np.asarray(p["inertia"])
    T = np.stack([inertia[k] @ dw[k] + np.cross(w[k], inertia[k] @ w[k]) for k in (0, 1)])
    return w, dw, T


def spatial_example(p=SPATIAL, state=EXAMPLE):
    """Colón §4–5 on the spatial arm in 2×2 su(2) matrices (eqs. 11, 21, 24/26, 16 and the
    inward propagation of eqs. 36–37 with gravity as the base acceleration A_O(0) = −g and the
    Euler torques N(i)); the terms, the joint torques, and the residuals of eq. 31 against
    the classical Euler torques. Returns (terms: name → su(2) matrix, τ, eq. 31 residuals)."""
    hat, vee, br, inner = _su2_ops()
    inv = np.linalg.inv
    q, qd, qdd = (np.asarray(state[k]) for k in ("q", "qd", "qdd"))
    n = [np.asarray(a) / np.linalg.norm(a) for a in p["axes"]]
    S = [hat(a) for a in n]
    R0, R1 = (np.asarray(SU2.exp(jnp.asarray(n[k] * q[k])).as_matrix()) for k in (0, 1))
    I_op = [lambda X, I=np.asarray(I): hat(I @ vee(X)) for I in p["inertia"]]
    X = [hat(c) for c in p["com"]]
    P2 = hat(p["p2"])
    m = p["mass"]
    t = {}
    xi1, xid1 = qd[0] * S[0], qdd[0] * S[0]  # Ξ(1) = Ω(0), ∂ₜΞ(1) = Ω̇(0) (Ξ(0) ≡ 0)
    t["R(1)⁻¹Ξ(1)R(1) (eq. 11)"] = rxi = inv(R1) @ xi1 @ R1
    t["Ω(1) (eq. 11)"] = om1 = qd[1] * S[1]
    xi2 = rxi + om1
    t["R(1)⁻¹∂ₜΞ(1)R(1) (eq. 21)"] = rxid = inv(R1) @ xid1 @ R1
    t["−[Ω(1), R(1)⁻¹Ξ(1)R(1)] (eq. 21)"] = cor = -br(om1, rxi)
    t["Ω̇(1) (eq. 21)"] = omd1 = qdd[1] * S[1]
    xid2 = rxid + cor + omd1
    t["A_O(1) = R(0)⁻¹(−g)R(0) (gravity)"] = a_o1 = inv(R0) @ hat(-np.asarray(p["gravity"])) @ R0
    t["[∂ₜΞ(1), P(2)] (eq. 24)"] = e1 = br(xid1, P2)
    t["[Ξ(1), [Ξ(1), P(2)]] (eq. 24)"] = e2 = br(xi1, br(xi1, P2))
    a_o2 = inv(R1) @ (e1 + e2 + a_o1) @ R1
    F, N = [], []
    for k, (xi, xid, a_o) in enumerate(((xi1, xid1, a_o1), (xi2, xid2, a_o2)), 1):
        t[f"m{k}[∂ₜΞ({k}), X({k})] (eq. 26)"] = f1 = m[k - 1] * br(xid, X[k - 1])
        t[f"m{k}[Ξ({k}), [Ξ({k}), X({k})]] (eq. 26)"] = f2 = m[k - 1] * br(xi, br(xi, X[k - 1]))
        t[f"m{k}A_O({k}) (eq. 26)"] = f3 = m[k - 1] * a_o
        t[f"𝕀{k}∂ₜΞ({k}) (eq. 16)"] = n1 = I_op[k - 1](xid)
        t[f"[Ξ({k}), 𝕀{k}Ξ({k})] (eq. 16)"] = n2 = br(xi, I_op[k - 1](xi))
        F.append(f1 + f2 + f3)
        N.append(n1 + n2)
    f2_, n2_ = F[1], N[1] + br(X[1], F[1])
    t["R(1)n(2)R(1)⁻¹ (inward)"] = rn = R1 @ n2_ @ inv(R1)
    t["[X(1), F(1)] (inward)"] = c1 = br(X[0], F[0])
    t["[P(2), R(1)f(2)R(1)⁻¹] (inward)"] = c2 = br(P2, R1 @ f2_ @ inv(R1))
    n1_ = N[0] + rn + c1 + c2
    tau = np.array([inner(n1_, S[0]), inner(n2_, S[1])])
    # eq. 31 with the classical Euler torques T(i) = Iω̇ + ω × Iω
    w, dw, T = _euler_classical(p, q, qd, qdd)
    om0, omd0 = xi1, xid1
    line1 = I_op[0](omd0) - (hat(T[0]) - br(om0, I_op[0](om0)))
    r0 = inv(R1) @ om0 @ R1
    line2 = I_op[1](omd1) - (hat(T[1]) - I_op[1](inv(R1) @ omd0 @ R1) + I_op[1](br(om1, r0))
                             - br(r0 + om1, I_op[1](r0 + om1)))
    residual = {"eq. 31, first line": float(np.abs(line1).max()),
                "eq. 31, second line": float(np.abs(line2).max()),
                "Ξ, ∂ₜΞ vs classical ω, ω̇": float(max(
                    np.abs(np.stack([vee(xi1), vee(xi2)]) - w).max(),
                    np.abs(np.stack([vee(xid1), vee(xid2)]) - dw).max()))}
    return t, tau, residual


def spatial_claims(p=SPATIAL, state=EXAMPLE) -> tuple[str, dict]:
    """Claims of the spatial example: every term ≥ 1e-3 (lower bound: none vanishes), τ from
    the matrices = ``rnea`` (su2, so3) and MuJoCo's ``mj_inverse`` (O(10) N·m: 1e-12), eq. 31
    as printed (1e-13). Returns the Markdown table and the numbers."""
    import mujoco

    from ..models import from_mjcf

    terms, tau, residual = spatial_example(p, state)
    vee = _su2_ops()[1]
    q, qd, qdd = (np.asarray(state[k]) for k in ("q", "qd", "qdd"))
    xml = spatial_mjcf(p)
    model = from_mjcf(xml)
    g = jnp.asarray(p["gravity"])
    lib = {rep: np.asarray(rnea(model, q, qd, qdd, gravity=g, representation=rep))
           for rep in ("su2", "so3")}
    mj = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(mj)
    d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(mj, d)
    smallest = min(float(np.linalg.norm(vee(X))) for X in terms.values())
    err = {"τ (matrices) vs rnea su2": float(np.abs(tau - lib["su2"]).max()),
           "τ (matrices) vs rnea so3": float(np.abs(tau - lib["so3"]).max()),
           "τ (matrices) vs MuJoCo mj_inverse": float(np.abs(tau - d.qfrc_inverse).max()),
           **residual, "smallest term |·|": smallest}
    where = "(su(2) matrices, this report)"
    check("Colón", "§5 (every term non-trivial)", "spatial arm (non-parallel axes, CoM off the "
          "links, full inertia, gravity): the smallest of the recursion's 21 terms, |·| ≥ 1e-3 "
          "(≈ 1e13 ε₆₄: none vanishes)",
          where, "invariant", smallest, 1e-3, bound="lower")
    for key, peer in (("τ (matrices) vs rnea su2", "dynamics.rnea"),
                      ("τ (matrices) vs rnea so3", "dynamics.rnea"),
                      ("τ (matrices) vs MuJoCo mj_inverse", where)):
        check("Colón", "Thms. 1–3, eqs. 36–37 (spatial)", f"spatial arm: {key}", peer,
              "peer", err[key], 1e-12)
    check("Colón", "eq. 31", "both rotational equations, as printed, with T(i) = Iω̇ + ω × Iω "
          "from rotation matrices (spatial arm)", where, "closed form",
          max(residual["eq. 31, first line"], residual["eq. 31, second line"]), 1e-13)
    rows = ["| term (eq.) | su(2) coordinates | norm |", "|---|---|---|"]
    rows += [f"| {k} | {_vec(vee(X))} | {np.linalg.norm(vee(X)):.3f} |" for k, X in terms.items()]
    rows += ["", f"Joint torques τ = {_vec(tau)} (rnea su2 {_vec(lib['su2'])}, MuJoCo "
             f"{_vec(d.qfrc_inverse)}).", "", "| check | max abs difference |", "|---|---|"]
    rows += [f"| {k} | {v:.1e} |" for k, v in err.items() if k != "smallest term |·|"]
    return "\n".join(rows), err


def point_kinematics_claims(p=SPATIAL, state=EXAMPLE) -> dict[str, float]:
    """Colón Lemma 3 (eq. 14: v = [Ξ(i), X] + v_O(i)) and Lemma 6 (A = [∂ₜΞ(i), X] +
    [Ξ(i), [Ξ(i), X]] + A_O(i)) for points X fixed in each link of the spatial arm, with
    ``kinematics.cartan_connections`` (so3 and su2), against the first and second time
    derivatives of the points' world positions along q(t) = q + tq̇ + ½t²q̈ through
    ``kinematics.forward_kinematics`` (autodiff), rotated into link coordinates. O(1)
    values: 1e-13."""
    from ..algebra import bracket
    from ..kinematics import forward_kinematics
    from ..models import from_mjcf

    model = from_mjcf(spatial_mjcf(p))
    q, qd, qdd = (jnp.asarray(state[k], float) for k in ("q", "qd", "qdd"))
    X = jnp.asarray(np.random.default_rng(19).normal(size=(model.nb, 3)))
    world = lambda t: forward_kinematics(model, q + t * qd + 0.5 * t * t * qdd)  # noqa: E731
    points = lambda t: world(t) @ X  # noqa: E731  (nb, 3)
    d = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
    R = world(0.0).rotation.as_matrix()
    v_ref = jnp.einsum("bji,bj->bi", R, d(points, 0.0))
    a_ref = jnp.einsum("bji,bj->bi", R, d(lambda s: d(points, s), 0.0))
    out = {}
    for rep in ("so3", "su2"):
        c = cartan_connections(model, q, qd, qdd, rep)
        br = jax.vmap(lambda a, b, rep=rep: bracket(a, b, rep))
        v = br(c.xi, X) + c.v_origin
        a = br(c.xi_dot, X) + br(c.xi, br(c.xi, X)) + c.a_origin
        out[f"Lemma 3 ({rep})"] = float(jnp.abs(v - v_ref).max())
        out[f"Lemma 6 ({rep})"] = float(jnp.abs(a - a_ref).max())
    for lemma, eq in (("Lemma 3", "v = [Ξ(i), X] + v_O(i) (eq. 14)"),
                      ("Lemma 6", "A = [∂ₜΞ(i), X] + [Ξ(i), [Ξ(i), X]] + A_O(i) (eq. 24)")):
        number = {"Lemma 3": 14, "Lemma 6": 24}[lemma]
        check("Colón", f"{lemma} / eq. {number} (points)", f"{eq} for points fixed in each "
              "link of the spatial arm, so3 and su2, = the derivative of the world position "
              "(autodiff of forward kinematics)", "kinematics.cartan_connections", "closed form",
              max(out[f"{lemma} (so3)"], out[f"{lemma} (su2)"]), 1e-13)
    return out


def eq32_claims(state=EXAMPLE, inertia=((0.05, 0.0, 0.012), (0.0, 0.04, 0.0),
                                        (0.012, 0.0, 0.03))) -> dict[str, float]:
    """Eq. 32 on a planar arm (both axes σ̄₃, so Ω(0), R(1) commute) whose second link has
    the inertia tensor ``inertia`` (a product of inertia I_xz ≠ 0: σ̄₃ is not principal).
    As printed (with its brackets) eq. 32 holds; the paper then drops the brackets ("as
    [σ₃, σ₃] = 0"), but [Ω(0) + Ω(1), 𝕀₂(Ω(0) + Ω(1))] = 0 only when 𝕀₂σ̄₃ ∥ σ̄₃: the
    simplified 𝕀₂{Ω̇(1) + Ω̇(0)} = T(2) then holds only in its σ̄₃ component (the torque
    about the joint axis, ⟨[Ξ, 𝕀Ξ], Ξ⟩ = 0). T(2) classical (``_euler_classical``)."""
    hat, vee, br, inner = _su2_ops()
    q, qd, qdd = (np.asarray(state[k]) for k in ("q", "qd", "qdd"))
    s3 = hat([0.0, 0.0, 1.0])
    om0, om1, omd0, omd1 = qd[0] * s3, qd[1] * s3, qdd[0] * s3, qdd[1] * s3

    def residuals(I):
        p = dict(SPATIAL, axes=((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)),
                 inertia=(SPATIAL["inertia"][0], I))
        I2 = lambda X: hat(np.asarray(I) @ vee(X))  # noqa: E731
        T = _euler_classical(p, q, qd, qdd)[2]
        lhs = I2(omd1 + omd0)
        printed = hat(T[1]) + I2(br(om1, om0)) - br(om0 + om1, I2(om0 + om1))
        dropped = lhs - hat(T[1])
        return np.abs(lhs - printed).max(), np.abs(dropped).max(), abs(inner(dropped, s3))

    principal = np.diag(np.diag(inertia))
    printed, dropped, component = residuals(inertia)
    out = {"as printed": float(printed), "brackets dropped": float(dropped),
           "brackets dropped, σ̄₃ component": float(component),
           "brackets dropped, σ̄₃ principal": float(residuals(principal)[1])}
    check("Colón", "eq. 32", "planar arm, 𝕀₂ with I_xz ≠ 0: 𝕀₂{Ω̇(1) + Ω̇(0)} = T(2) + "
          "𝕀₂[Ω(1), Ω(0)] − [Ω(0) + Ω(1), 𝕀₂(Ω(0) + Ω(1))] (T(2) classical)",
          "(su(2) matrices, this report)", "closed form", out["as printed"], 1e-13)
    check("Colón", "eq. 32 (σ̄₃ principal)", "with 𝕀₂ diagonal (σ̄₃ a principal axis) the "
          "brackets vanish: 𝕀₂{Ω̇(1) + Ω̇(0)} = T(2) in full", "(su(2) matrices, this report)",
          "closed form", out["brackets dropped, σ̄₃ principal"], 1e-13)
    erratum("Colón", "eq. 32 (brackets dropped)", "as [σ₃, σ₃] = 0 all brackets vanish: "
            "𝕀₂{Ω̇(1) + Ω̇(0)} = T(2)",
            "[Ξ, 𝕀Ξ] vanishes only if σ̄₃ is a principal axis of 𝕀₂; in general only the σ̄₃ "
            "component (the joint torque) of the simplified equation holds",
            "max residual of the su(2) equation (printed) / of its σ̄₃ component (corrected), "
            f"planar arm with I_xz = {inertia[0][2]}", "(su(2) matrices, this report)",
            out["brackets dropped"], out["brackets dropped, σ̄₃ component"], 1e-13)
    return out


# ---- eqs. 28, 29 (Euler and Newton per link) and eq. 34 (the example's forces) ------------

@jax.jit
def _spatial_body_truth(axes, p2, com, inertia, mass, q, qd, qdd):
    """Per link of the spatial arm, in body axes, without brackets or recursions: the force
    m Qᵀÿ_CM and the torque about the CoM Qᵀ d/dt(Q 𝕀 Qᵀ ω_world) (the rate of the world
    angular momentum), by forward-mode autodiff of Q₁ = exp(θ₁n₁), Q₂ = Q₁exp(θ₂n₂)
    (Rodrigues), y₁ = Q₁c₁, y₂ = Q₁P(2) + Q₂c₂ along θ(t) = θ + θ̇t + θ̈t²/2 (g = 0)."""
    th = lambda t: q + qd * t + 0.5 * qdd * t * t  # noqa: E731

    def frames(t):
        Q1 = _expm_so3(axes[0] * th(t)[0])
        Q2 = Q1 @ _expm_so3(axes[1] * th(t)[1])
        return (Q1, Q2), (Q1 @ com[0], Q1 @ p2 + Q2 @ com[1])

    d = lambda f, t: jax.jvp(f, (t,), (jnp.ones_like(t),))[1]  # noqa: E731

    def momentum(t):  # world angular momenta about the CoMs, L = Q 𝕀 Qᵀ ω_w
        Qs = frames(t)[0]
        dQs = d(lambda s: frames(s)[0], t)
        out = []
        for Q, dQ, I in zip(Qs, dQs, inertia):
            W = dQ @ Q.T  # ω_w^
            out.append(Q @ I @ Q.T @ jnp.stack([W[2, 1], W[0, 2], W[1, 0]]))
        return jnp.stack(out)

    t0 = jnp.zeros(())
    Qs, _ = frames(t0)
    acc = d(lambda s: d(lambda u: jnp.stack(frames(u)[1]), s), t0)
    dL = d(momentum, t0)
    F = jnp.stack([mass[k] * Qs[k].T @ acc[k] for k in (0, 1)])
    T = jnp.stack([Qs[k].T @ dL[k] for k in (0, 1)])
    return F, T


def per_link_claims(p=SPATIAL, state=EXAMPLE) -> dict[str, float]:
    """Eq. 28 (Euler's equation of each link, 𝕀ᵢ∂ₜΞ(i) + [Ξ(i), 𝕀ᵢΞ(i)] = T(i)) and eq. 29
    (Newton's, mᵢ[∂ₜΞ(i), X(i)] + mᵢ[Ξ(i), [Ξ(i), X(i)]] + mᵢA_O(i) = F(i)) as the library
    evaluates them (``dynamics.rnea.body_wrenches`` on ``kinematics.cartan_connections``, so3
    and su2) on the spatial arm (non-parallel axes, CoMs off the links, full inertia tensors,
    g = 0), against the rate of each link's angular momentum and m × its CoM acceleration
    by autodiff of rotation matrices (``_spatial_body_truth``: no bracket, no recursion).
    Relative to the largest component (|F| ≈ 1, |T| ≈ 0.1), a few dozen float64 operations
    on each route: 1e-13 ≈ 450 ε₆₄. (In Craig's example 𝕀 = 0, so eq. 28 reads 0 = 0 there;
    the spatial arm is where it says something.)"""
    from ..kinematics import get_representation
    from ..dynamics.rnea import body_wrenches
    from ..models import from_mjcf

    q, qd, qdd = (jnp.asarray(state[k], float) for k in ("q", "qd", "qdd"))
    axes = np.asarray(p["axes"], float)
    axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
    F_ref, T_ref = (np.asarray(x) for x in _spatial_body_truth(
        *(jnp.asarray(x, float) for x in (axes, p["p2"], p["com"], p["inertia"], p["mass"])),
        q, qd, qdd))
    model = from_mjcf(spatial_mjcf(p))
    out = {"eq. 28": 0.0, "eq. 29": 0.0}
    for rep in ("so3", "su2"):
        conn = cartan_connections(model, q, qd, qdd, rep)
        F, N = (np.asarray(x) for x in body_wrenches(model, conn, get_representation(rep)))
        out["eq. 28"] = max(out["eq. 28"], float(np.abs(N - T_ref).max() / np.abs(T_ref).max()))
        out["eq. 29"] = max(out["eq. 29"], float(np.abs(F - F_ref).max() / np.abs(F_ref).max()))
    out["smallest |[Ξ, 𝕀Ξ]| (gyroscopic term)"] = float(min(
        np.linalg.norm(np.cross(w, np.asarray(I) @ w)) for w, I in zip(
            _euler_classical(p, q, qd, qdd)[0], p["inertia"])))
    where = "dynamics.rnea.body_wrenches, kinematics.cartan_connections"
    check("Colón", "eq. 28", "per link of the spatial arm, 𝕀ᵢ∂ₜΞ(i) + [Ξ(i), 𝕀ᵢΞ(i)] (so3, su2) "
          "= Qᵀ d/dt(Q𝕀Qᵀω), the rate of its angular momentum about the CoM (autodiff; "
          "relative)", where, "closed form", out["eq. 28"], 1e-13)
    check("Colón", "eq. 28 (gyroscopic term)", "… with the bracket [Ξ(i), 𝕀ᵢΞ(i)] non-trivial "
          "on both links: min |ω × 𝕀ω| ≥ 1e-3", where, "invariant",
          out["smallest |[Ξ, 𝕀Ξ]| (gyroscopic term)"], 1e-3, bound="lower")
    check("Colón", "eq. 29 (Thm. 3, eq. 26)", "per link of the spatial arm, "
          "mᵢ[∂ₜΞ(i), X(i)] + mᵢ[Ξ(i), [Ξ(i), "
          "X(i)]] + mᵢA_O(i) (so3, su2) = mᵢQᵀÿ_CM (autodiff of the CoM's world position; "
          "relative)", where, "closed form", out["eq. 29"], 1e-13)
    return out


def eq34_claims(state=EXAMPLE) -> dict[str, float]:
    """Eq. 34, the example's translational equations as printed, F(1) = m₁[θ̈₁σ̄₃, L₁σ̄₁] +
    m₁[θ̇₁σ̄₃, [θ̇₁σ̄₃, L₁σ̄₁]], F(2) = m₂[(θ̈₁ + θ̈₂)σ̄₃, L₂σ̄₁] + m₂[(θ̇₁ + θ̇₂)σ̄₃, [(θ̇₁ +
    θ̇₂)σ̄₃, L₂σ̄₁]] + m₂A_O(2) (A_O(2) the printed result of eq. 33, A_O(1) = 0), in 2×2
    matrices (``_su2_ops``), against mᵢQᵢᵀÿᵢ with ÿᵢ the second derivative of the point
    masses' plane positions (Craig's arm, g = 0) by autodiff. O(1) values: 1e-13. Also eq. 29
    on the library's planar arm (``body_wrenches`` = the same autodiff)."""
    from ..kinematics import get_representation
    from ..dynamics.rnea import body_wrenches

    hat, vee, br, _ = _su2_ops()
    p = EXAMPLE
    m1, m2, l1, l2 = p["m1"], p["m2"], p["l1"], p["l2"]
    th, d, a = (np.asarray(state[k], float) for k in ("q", "qd", "qdd"))
    e1, e2, e3 = (hat(v) for v in np.eye(3))
    c, s = np.cos(th[1]), np.sin(th[1])
    a_o2 = (a[0] * l1 * s - d[0] ** 2 * l1 * c) * e1 + (a[0] * l1 * c + d[0] ** 2 * l1 * s) * e2
    F1 = m1 * br(a[0] * e3, l1 * e1) + m1 * br(d[0] * e3, br(d[0] * e3, l1 * e1))
    w, dw = d[0] + d[1], a[0] + a[1]
    F2 = m2 * br(dw * e3, l2 * e1) + m2 * br(w * e3, br(w * e3, l2 * e1)) + m2 * a_o2

    def world(t):  # tips of the links and the links' angles along θ(t)
        q = jnp.asarray(th) + jnp.asarray(d) * t + 0.5 * jnp.asarray(a) * t * t
        y1 = l1 * jnp.stack([jnp.cos(q[0]), jnp.sin(q[0]), 0.0])
        return jnp.stack([y1, y1 + l2 * jnp.stack([jnp.cos(q[0] + q[1]),
                                                    jnp.sin(q[0] + q[1]), 0.0])])

    dd = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
    acc = np.asarray(dd(lambda s: dd(world, s), 0.0))
    rot = lambda g: np.array([[np.cos(g), -np.sin(g), 0], [np.sin(g), np.cos(g), 0],  # noqa
                              [0, 0, 1.0]])
    ref = np.stack([m1 * rot(th[0]).T @ acc[0], m2 * rot(th[0] + th[1]).T @ acc[1]])
    printed = np.stack([vee(F1), vee(F2)])
    arm = planar_2link(m1, m2, l1, l2)
    lib = max(float(np.abs(np.asarray(body_wrenches(arm, cartan_connections(
        arm, th, d, a, r), get_representation(r))[0]) - ref).max()) for r in ("so3", "su2"))
    out = {"eq. 34 (printed) vs autodiff": float(np.abs(printed - ref).max()),
           "eq. 29 (planar arm, body_wrenches) vs autodiff": lib}
    check("Colón", "eq. 34", "the printed F(1) = m₁[θ̈₁σ̄₃, L₁σ̄₁] + m₁[θ̇₁σ̄₃, [θ̇₁σ̄₃, L₁σ̄₁]], "
          "F(2) = m₂[(θ̈₁+θ̈₂)σ̄₃, L₂σ̄₁] + m₂[(θ̇₁+θ̇₂)σ̄₃, [(θ̇₁+θ̇₂)σ̄₃, L₂σ̄₁]] + m₂A_O(2) "
          "= mᵢQᵢᵀÿᵢ of the point masses (autodiff)", "(su(2) matrices, this report)",
          "closed form", out["eq. 34 (printed) vs autodiff"], 1e-13)
    check("Colón", "eq. 29 (worked example)", "Craig's arm: mᵢ[∂ₜΞ(i), X(i)] + mᵢ[Ξ(i), [Ξ(i), "
          "X(i)]] + mᵢA_O(i) (so3, su2) = mᵢQᵢᵀÿᵢ (autodiff)",
          "dynamics.rnea.body_wrenches, kinematics.cartan_connections", "closed form",
          out["eq. 29 (planar arm, body_wrenches) vs autodiff"], 1e-13)
    return out


# ---- "quaternions are numerically preferable" (Colón, abstract), tested --------------------

def _rodrigues_np(w):
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3), NumPy."""
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    K = (K - np.swapaxes(K, -1, -2)) / np.where(th == 0, 1.0, th)
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _attitude_motion(t):
    """Exact R(t) = exp(a n₁) exp(b n₂) with a = 0.7t + 0.3 sin 1.3t, b = 0.5t + 0.4 cos 0.9t
    and its body rate ω_b = ȧ R₂(b)ᵀn₁ + ḃ n₂ (|ω_b| ≈ 0.5–1.5 rad/s)."""
    n1, n2 = (np.asarray(a) / np.linalg.norm(a) for a in SPATIAL["axes"])
    a, da = 0.7 * t + 0.3 * np.sin(1.3 * t), 0.7 + 0.39 * np.cos(1.3 * t)
    b, db = 0.5 * t + 0.4 * np.cos(0.9 * t), 0.5 - 0.36 * np.sin(0.9 * t)
    R2 = _rodrigues_np(b[..., None] * n2)
    w = da[..., None] * np.einsum("...ji,j->...i", R2, n1) + db[..., None] * n2
    return _rodrigues_np(a[..., None] * n1) @ R2, w


def _polar(R):
    U, _, Vt = jnp.linalg.svd(R)
    return U @ Vt


@functools.partial(jax.jit, static_argnames=("every",))
def _integrate_attitude(q0, R0, omegas, h, every: int):
    """Classical RK4 in the embedding for q̇ = ½ q ⊗ (0, ω_b) (4 numbers) and Ṙ = R ω̂_b (9
    numbers), each raw and renormalised after every step (q/|q|; the polar factor of R, the
    nearest rotation). omegas (steps, 3, 3): ω_b at t, t + h/2, t + h. Returns the four
    states every ``every`` steps."""
    def fq(q, w):
        aw, av = q[:1], q[1:]
        return 0.5 * jnp.concatenate([-jnp.sum(av * w, keepdims=True), aw * w + jnp.cross(av, w)])

    def fR(R, w):
        z = jnp.zeros_like(w[0])
        return R @ jnp.stack([jnp.stack([z, -w[2], w[1]]), jnp.stack([w[2], z, -w[0]]),
                              jnp.stack([-w[1], w[0], z])])

    def rk4(f, x, w):
        k1 = f(x, w[0])
        k2 = f(x + 0.5 * h * k1, w[1])
        k3 = f(x + 0.5 * h * k2, w[1])
        k4 = f(x + h * k3, w[2])
        return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)

    def step(s, w):
        qa, qb, Ra, Rb = s
        qb = rk4(fq, qb, w)
        return (rk4(fq, qa, w), qb / jnp.linalg.norm(qb), rk4(fR, Ra, w),
                _polar(rk4(fR, Rb, w))), None

    def chunk(s, ws):
        s = jax.lax.scan(step, s, ws)[0]
        return s, s

    return jax.lax.scan(chunk, (q0, q0, R0, R0), omegas.reshape(-1, every, 3, 3))[1]


def _quat_matrix(q):
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    rows = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    return np.stack([np.stack(r, -1) for r in rows], -2)


def _rotation_angle(Ra, Rb):
    M = np.swapaxes(Ra, -1, -2) @ Rb
    s = 0.5 * np.linalg.norm(np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                                       M[..., 1, 0] - M[..., 0, 1]], -1), axis=-1)
    return np.arctan2(s, 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1))


def attitude_study(steps: int = 20000, h: float = 0.01, every: int = 100) -> dict:
    """Long-horizon attitude integration, quaternion vs rotation matrix, float64 and float32
    (inputs ω_b and the initial state computed in float64 and rounded: only the integration's
    own error is measured). Per dtype and variant: the final orientation error (rad, the
    estimate projected on the group) and the distance off the group (|‖q‖ − 1|, max|σᵢ(R) −
    1|), and the error histories for the figure."""
    from scipy.spatial.transform import Rotation

    t = np.arange(steps) * h
    _, w = _attitude_motion(np.stack([t, t + h / 2, t + h], 1))
    ts = (np.arange(steps // every) + 1) * every * h
    exact = _attitude_motion(ts)[0]
    R_init = _attitude_motion(np.zeros(1))[0][0]
    out = {"t": ts}
    for dt in (np.float64, np.float32):
        q0 = jnp.asarray(Rotation.from_matrix(R_init).as_quat(scalar_first=True), dt)
        qa, qb, Ra, Rb = (np.asarray(x, np.float64) for x in _integrate_attitude(
            q0, jnp.asarray(R_init, dt), jnp.asarray(w, dt), jnp.asarray(h, dt), every))
        sv = lambda R: np.abs(np.linalg.svd(R, compute_uv=False) - 1).max(-1)  # noqa: E731
        out[np.dtype(dt).name] = {
            "quaternion": (_rotation_angle(exact, _quat_matrix(qa)),
                           np.abs(np.linalg.norm(qa, axis=-1) - 1)),
            "quaternion, renormalised": (_rotation_angle(exact, _quat_matrix(qb)),
                                         np.abs(np.linalg.norm(qb, axis=-1) - 1)),
            "matrix": (_rotation_angle(exact, np.asarray(_polar(jnp.asarray(Ra)))), sv(Ra)),
            "matrix, renormalised (polar)": (_rotation_angle(exact, Rb), sv(Rb)),
        }
    return out


def attitude_claims(study) -> None:
    """Colón's abstract calls unit quaternions "better mathematical representations from the
    numerical point of view". Measured, with the outcome either way, and tolerances from the
    mechanism: (float64, truncation-dominated) the quaternion equation q̇ = ½q ⊗ ω turns at
    half the rate, so RK4's phase error per step, ∝ (rate·h)⁵, is 2⁵ smaller for the half angle,
    i.e. 2⁴ = 16 smaller in rotation angle, and its amplitude error ∝ (rate·h)⁶ is 2⁶ = 64
    smaller: ratios within a factor 2 of 16 and 64; (float32, rounding-dominated) neither is
    better: the orientation errors within a factor 2 of each other, raw and renormalised."""
    d64, d32 = study["float64"], study["float32"]
    ratio = lambda d, a, b, k=0: d[a][k][-1] / d[b][k][-1]  # noqa: E731
    where = "(attitude kinematics, RK4, this report)"
    acc = ratio(d64, "matrix", "quaternion")
    check("Colón", "abstract (quaternions, float64)", f"RK4 h = 0.01 s over "
          f"{study['t'][-1]:.0f} s: matrix/quaternion orientation error = {acc:.1f} ≈ 2⁴ "
          "(|log₂(ratio/16)| ≤ 1): quaternions are more accurate here", where, "statistics",
          abs(np.log2(acc / 16)), 1.0)
    drift = ratio(d64, "matrix", "quaternion", 1)
    check("Colón", "abstract (quaternions, float64)", f"distance off the group without "
          f"renormalisation: matrix/quaternion = {drift:.0f} ≈ 2⁶ (|log₂(ratio/64)| ≤ 1)",
          where, "statistics", abs(np.log2(drift / 64)), 1.0)
    for a, b in (("matrix", "quaternion"),
                 ("matrix, renormalised (polar)", "quaternion, renormalised")):
        r = ratio(d32, a, b)
        check("Colón", "abstract (quaternions, float32)", f"float32 ({a} vs {b}): orientation "
              f"errors comparable, ratio {r:.2f} (|log₂ ratio| ≤ 1): no advantage either way "
              "once rounding dominates", where, "statistics", abs(np.log2(r)), 1.0)


def attitude_section(out_dir: pathlib.Path, study) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharex=True)
    for ax, dt in zip(axes, ("float64", "float32")):
        for name, (err, _) in study[dt].items():
            ax.semilogy(study["t"], np.maximum(err, 1e-17), label=name,
                        ls="--" if "renormalised" in name else "-")
        ax.set_title(f"{dt}: RK4, h = 0.01 s")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("orientation error (rad)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "colon_attitude.png", dpi=110)
    plt.close(fig)
    d64 = study["float64"]
    acc = d64["matrix"][0][-1] / d64["quaternion"][0][-1]
    drift = d64["matrix"][1][-1] / d64["quaternion"][1][-1]
    rows = ["| dtype | representation | orientation error at t = "
            f"{study['t'][-1]:.0f} s (rad) | distance off the group |", "|---|---|---|---|"]
    for dt in ("float64", "float32"):
        rows += [f"| {dt} | {name} | {err[-1]:.2e} | {off[-1]:.1e} |"
                 for name, (err, off) in study[dt].items()]
    return "\n".join([
        "Colón's abstract: unit quaternions \"are known to be better mathematical "
        "representations from the numerical point of view\". Tested on the attitude "
        "kinematics alone (the part a representation changes): R(t) = exp(a n₁) exp(b n₂) with "
        "known body rate, integrated by classical RK4 in the embedding (q̇ = ½q ⊗ ω_b: 4 "
        "numbers; Ṙ = R ω̂_b: 9 numbers) for 2·10⁴ steps, each raw and renormalised every step "
        "(q/|q|, one square root; the polar factor of R, an SVD).", "", *rows, "",
        "![attitude integration](colon_attitude.png)", "",
        "Outcome: where the integrator's truncation error dominates (float64) the quaternion "
        f"is {acc:.0f}× more accurate and drifts {drift:.0f}× less off its group (predicted: "
        "2⁴ = 16 and 2⁶ = 64), because q̇ = ½q ⊗ ω turns "
        "at half the rate (RK4's phase error ∝ (rate·h)⁵, amplitude error ∝ (rate·h)⁶); this "
        "is the same as halving the step of the matrix integration. Where rounding dominates "
        "(float32) the two are equivalent, renormalised or not. Renormalising is cheaper for "
        "the quaternion (a norm vs an SVD or Gram–Schmidt), and a quaternion product costs 16 "
        "multiplications against 27 for 3×3 matrices."])


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    progress("worked example")
    example, errors = worked_example()
    worked_example_claims(errors)
    inertia = inertia_operator_claims()
    progress("spatial example")
    spatial, _ = spatial_claims()
    eq32 = eq32_claims()
    per_link = per_link_claims() | eq34_claims()
    gauge = gauge_change_claims()
    moving = moving_frame_claims() | point_kinematics_claims()
    steps = proof_step_claims()
    progress("closed form")
    closed = closed_form_agreement()
    start = time.perf_counter()
    peers = peer_table(progress=progress)
    peer_time = time.perf_counter() - start
    progress("float32")
    f32 = float32_table()
    dynamics_claims(closed, peers, f32)
    progress("quaternions vs matrices")
    attitude = attitude_study()
    attitude_claims(attitude)
    su2_so3 = [a[2] / b[2] for a, b in zip(f32[1::4], f32[0::4])]  # rnea su2 / so3 rows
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
        "", "### A spatial arm where every term is non-trivial", "",
        "The planar example exercises neither the Coriolis bracket of eq. 21 (parallel axes), "
        "nor Euler's equation (𝕀 = 0), nor gravity (g = 0). Two links with non-parallel joint "
        "axes n₁ ∝ (0.2, −0.3, 1), n₂ ∝ (0.3, 0.8, 0.5), P(2) = (0.9, 0.1, −0.05), centres of "
        "mass off the links, full inertia tensors, g = 9.81 along −z (A_O(0) = −g), at the "
        "state of the planar example; every term of eqs. 11, 21, 24, 26, 16 and of the inward "
        "propagation, in 2×2 matrices:", "", spatial, "",
        "### Eq. 32: the planar rotational equations", "",
        "Eq. 32 as printed (its brackets kept) holds on a planar arm whose second link has a "
        f"product of inertia I_xz = 0.012 (residual {eq32['as printed']:.1e}). The paper then "
        "drops the brackets because [σ₃, σ₃] = 0, but [Ξ, 𝕀Ξ] vanishes only when σ̄₃ is a "
        "principal axis of 𝕀₂: the simplified equation 𝕀₂{Ω̇(1) + Ω̇(0)} = T(2) misses the "
        f"gyroscopic torque (|residual| {eq32['brackets dropped']:.1e}, out of the plane: the "
        "joint's constraint torque), while its σ̄₃ component, the torque about the joint axis, "
        f"holds ({eq32['brackets dropped, σ̄₃ component']:.1e}); with a diagonal 𝕀₂ it holds in "
        f"full ({eq32['brackets dropped, σ̄₃ principal']:.1e}). In Craig's example 𝕀 = 0, so "
        "the worked example is unaffected.", "",
        "### Newton and Euler per link (eqs. 28, 29) and the example's forces (eq. 34)", "",
        "The library's per-link force and torque (`dynamics.rnea.body_wrenches`, on the outward "
        "recursion, so3 and su2) against autodiff of rotation matrices and positions: m × the "
        "CoM acceleration and the rate of the angular momentum about the CoM, in body axes "
        "(spatial arm, g = 0; eq. 28 is 0 = 0 in Craig's example, where 𝕀 = 0). Eq. 34 as "
        "printed, in 2×2 matrices, against the point masses' accelerations of Craig's arm:", "",
        "| check | max error (eqs. 28, 29: relative) |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in per_link.items()] + ["",
        "### Gauge change with a moving base (eqs. 2, 3 with Ξ(0) ≠ 0)", "",
        "The base frame turns, Ξ(0) = B⁻¹Ḃ with B(t) = exp(b(t)·σ̄), b quadratic in t; two "
        "joints A(i) = exp(θᵢ(t) nᵢ·σ̄). Each formula against the Maurer–Cartan form of the "
        "whole product, (BA₀A₁)⁻¹ d(BA₀A₁), and its derivative (forward-mode autodiff); the "
        "library's recursion on the same chain with a ball joint as the moving base:", "",
        "| check | max abs error |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in gauge.items()] + [
        "", "### Moving frames and points (eq. 1, Lemmas 1, 3, 6)", "",
        "R(t) = exp(r(t)) with r quadratic in t, a generic X′(t); against autodiff of R X′ R⁻¹; "
        "points fixed in the spatial arm's links against autodiff of forward kinematics:",
        "", "| check | max abs error |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in moving.items()] + [
        "", "### The proofs' intermediate steps (eqs. 8, 10, 13, 15, 17–20, 22–23, 25)", "",
        "Each step on generic curves exp(c(t)·σ̄) in 2×2 matrices against autodiff (eq. 8 as "
        "printed and corrected; eq. 18 under both signs of its extracted text):", "",
        "| check | value |", "|---|---|",
    ] + [f"| {k} | {v:.1e} |" for k, v in steps.items()] + [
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
    ] + [f"| {r} | {f} | {e:.1e} | {c:.1e} |" for r, f, e, c in f32] + [
        "", "### Are quaternions numerically preferable?", "", attitude_section(out_dir, attitude),
        "", "The dynamics recursions are not more accurate in su(2): in the float32 table above "
        "the su2/so3 ratio of rnea's relative errors is "
        + ", ".join(f"{r:.2f}" for r in su2_so3) + " (Panda, Talos)."]
    return "\n".join(parts)


# ---- proof steps (eqs. 8, 10, 13, 15, 17–20, 22–23, 25) in 2×2 su(2) matrices -------------

def _hat_sigma(v):
    """v·σ̄ with the basis ``_SIGMA`` written out (independent of ``groups.SU2.hat``)."""
    return jnp.einsum("...i,ijk->...jk", jnp.asarray(v).astype(complex), jnp.asarray(_SIGMA))


def _vee_sigma(X):
    """Coordinates in σ̄: vᵢ = ⟨σ̄ᵢ, X⟩ = −2 tr(σ̄ᵢX) (the basis is orthonormal for ⟨,⟩)."""
    return jnp.real(-2.0 * jnp.einsum("ijk,...kj->...i", jnp.asarray(_SIGMA), X))


def proof_step_claims(t0: float = 0.35, seed: int = 23) -> dict[str, float]:
    """The intermediate steps of Colón's proofs, each evaluated on generic data in 2×2
    complex su(2) matrices against forward-mode autodiff (α(t), R(t) = exp(c(t)·σ̄) with c
    quadratic in t, ``_expm_su2``; points X(t) quadratic; brackets are commutators):
    eq. 8 (Lemma 1's d/dt(αXα⁻¹), printed with "X(1/α²)α̇" against −αXα⁻¹α̇α⁻¹), eq. 10
    (Lemma 2), eq. 13 (Theorem 1's induction step, Q = R(0)R(1)), eq. 15 (Lemma 3's
    D_tX = Ẋ + [Ξ, X] for a point moving in the frame, the toolkit's bracket), eq. 17 (Theorem
    2's D_tΛ = 𝕀∂ₜΞ + [Ξ, 𝕀Ξ], Λ = 𝕀Ξ, against the rate of the world angular momentum
    SΛS⁻¹), eq. 18 (Lemma 4's ⟨𝕀Ξ₁, Ξ₂⟩ = −½ΣmK([X, Ξ₁], [X, Ξ₂]) with the toolkit's Killing
    form), eq. 19 (ϕ = ``SU2.hat`` maps x × ω, x × (x × ω) to the brackets), eq. 20 (the
    eigenvectors of [X, [X, ·]] are those of x × (x × ·), same eigenvalues), eqs. 22–23 (the
    derivative of eq. 11 before and after ∂ₜR⁻¹ = −R⁻¹ṘR⁻¹), eq. 25 (A = D_t²X + A_O, A_O = 0:
    the frame's origin fixed). O(1) values, a few dozen operations: 1e-13 (≈ 450 ε₆₄)."""
    from ..algebra import bracket, killing_form

    rng = np.random.default_rng(seed)
    c = jnp.asarray(rng.normal(size=(4, 3, 3)))
    poly = lambda k, t: k[0] + k[1] * t + k[2] * t * t  # noqa: E731
    curve = lambda k: (lambda t: _expm_su2(poly(k, t)))  # noqa: E731
    R0, R1, R2 = curve(c[0]), curve(c[1]), curve(c[2])
    Xt = lambda t: _hat_sigma(poly(c[3], t))  # noqa: E731  a point moving in the frame
    d = lambda f, t: jax.jvp(f, (t,), (jnp.ones_like(t),))[1]  # noqa: E731
    t = jnp.asarray(t0)
    inv, br = jnp.linalg.inv, (lambda A, B: A @ B - B @ A)
    mc = lambda F: inv(F(t)) @ d(F, t)  # noqa: E731  Maurer–Cartan form F⁻¹dF
    err = lambda A, B: float(jnp.abs(A - B).max())  # noqa: E731
    out = {}
    # eq. 8: d/dt(αXα⁻¹), X constant
    a, da, X = R0(t), d(R0, t), Xt(0.0)
    ref = d(lambda s: R0(s) @ X @ inv(R0(s)), t)
    out["eq. 8 (corrected)"] = err(ref, da @ X @ inv(a) - a @ X @ inv(a) @ da @ inv(a))
    out["eq. 8 (printed)"] = err(ref, da @ X @ inv(a) - a @ X @ inv(a @ a) @ da)
    out["[α, α̇] (non-commuting)"] = float(jnp.abs(br(a, da)).max())
    # eq. 10 (Lemma 2) and eq. 13 (Theorem 1's step, Q = R(0)R(1))
    P01 = lambda s: R0(s) @ R1(s)  # noqa: E731
    out["eq. 10"] = err(mc(P01), inv(R1(t)) @ mc(R0) @ R1(t) + mc(R1))
    P012 = lambda s: P01(s) @ R2(s)  # noqa: E731
    Q = P01(t)
    out["eq. 13"] = max(err(mc(P012), inv(R2(t)) @ mc(P01) @ R2(t) + mc(R2)),
                        err(inv(R2(t)) @ inv(Q) @ Q @ d(R2, t), mc(R2)))
    # eq. 15: v = S⁻¹ d/dt(S X S⁻¹) S = Ẋ + [Ξ, X], Ξ = S⁻¹Ṡ (S = R0), toolkit bracket
    S, Xi = R0(t), mc(R0)
    world = lambda s: R0(s) @ Xt(s) @ inv(R0(s))  # noqa: E731
    v = _vee_sigma(inv(S) @ d(world, t) @ S)
    out["eq. 15"] = err(v, _vee_sigma(d(Xt, t)) + bracket(_vee_sigma(Xi), _vee_sigma(Xt(t)),
                                                           "su2"))
    # eq. 17: a cloud of point masses, 𝕀 = −Σm[P, [P, ·]]
    m, p = rng.uniform(0.2, 1.5, 5), rng.normal(size=(5, 3))
    Ps = [_hat_sigma(x) for x in p]
    inertia = lambda Y: -sum(mk * br(Pk, br(Pk, Y)) for mk, Pk in zip(m, Ps))  # noqa: E731
    Lam = lambda s: inertia(mc_at(R0, s))  # noqa: E731

    def mc_at(F, s):
        return inv(F(s)) @ d(F, s)

    dXi = d(lambda s: mc_at(R0, s), t)
    rate = inv(S) @ d(lambda s: R0(s) @ Lam(s) @ inv(R0(s)), t) @ S  # S⁻¹ d/dt(world Λ) S
    out["eq. 17"] = max(err(rate, d(Lam, t) + br(Xi, Lam(t))),
                        err(rate, inertia(dXi) + br(Xi, inertia(Xi))))
    # eq. 18 with the toolkit's Killing form in σ̄ coordinates
    K = jnp.asarray(killing_form("su2"))
    kf = lambda A, B: _vee_sigma(A) @ K @ _vee_sigma(B)  # noqa: E731
    ip = lambda A, B: -0.5 * kf(A, B)  # noqa: E731  ⟨,⟩ = −½K
    X1, X2 = _hat_sigma(rng.normal(size=3)), _hat_sigma(rng.normal(size=3))
    lhs = ip(inertia(X1), X2)
    form = lambda A, B: sum(mk * kf(br(Pk, A), br(Pk, B)) for mk, Pk in zip(m, Ps))  # noqa
    out["eq. 18 (−½K)"] = float(abs(lhs - (-0.5) * form(X1, X2)))
    out["eq. 18 (+½K, the reading without a minus)"] = float(abs(lhs - 0.5 * form(X1, X2)))
    gram = jnp.array([[-0.5 * form(_hat_sigma(e), _hat_sigma(f)) for f in np.eye(3)]
                      for e in np.eye(3)])
    out["eq. 18: λ_min/λ_max of −½ΣmK([X, ·], [X, ·])"] = float(
        jnp.linalg.eigvalsh(gram).min() / jnp.abs(jnp.linalg.eigvalsh(gram)).max())
    # eq. 19 with the toolkit's ϕ = SU2.hat; eq. 20 (eigenvectors transferred)
    x, w = rng.normal(size=3), rng.normal(size=3)
    phi = lambda v: np.asarray(SU2.hat(jnp.asarray(v)))  # noqa: E731
    out["eq. 19"] = max(err(br(phi(x), phi(w)), phi(np.cross(x, w))),
                        err(br(phi(x), br(phi(x), phi(w))), phi(np.cross(x, np.cross(x, w)))))
    Xx = _hat_sigma(x)
    M = np.stack([np.asarray(_vee_sigma(br(Xx, br(Xx, _hat_sigma(e))))) for e in np.eye(3)], 1)
    lam, vecs = np.linalg.eigh(M)
    cross2 = np.outer(x, x) - (x @ x) * np.eye(3)  # x × (x × ·)
    out["eq. 20"] = float(max(np.abs(cross2 @ vecs - vecs * lam).max(),
                              np.abs(lam - np.linalg.eigvalsh(cross2)).max()))
    # eqs. 22–23: ∂ₜ of eq. 11, R = R1, Ξ(i−1) = Xt (generic)
    R, dR, Om = R1(t), d(R1, t), mc(R1)
    dOm = d(lambda s: mc_at(R1, s), t)
    full = d(lambda s: inv(R1(s)) @ Xt(s) @ R1(s) + mc_at(R1, s), t)
    dRinv = d(lambda s: inv(R1(s)), t)
    eq22 = dRinv @ Xt(t) @ R + inv(R) @ d(Xt, t) @ R + inv(R) @ Xt(t) @ dR + dOm
    eq23 = (-Om @ inv(R) @ Xt(t) @ R + inv(R) @ d(Xt, t) @ R + inv(R) @ Xt(t) @ R @ Om + dOm)
    out["eq. 22"] = max(err(full, eq22), err(dRinv, -inv(R) @ dR @ inv(R)))
    out["eq. 23"] = err(full, eq23)
    # eq. 25: A = S⁻¹ d²/dt²(S X S⁻¹) S = D_t(D_t X) = Ẍ + [Ξ̇, X] + 2[Ξ, Ẋ] + [Ξ, [Ξ, X]]
    acc = inv(S) @ d(lambda s: d(world, s), t) @ S
    DX = lambda s: d(Xt, s) + br(mc_at(R0, s), Xt(s))  # noqa: E731
    DDX = d(DX, t) + br(Xi, DX(t))
    expanded = (d(lambda s: d(Xt, s), t) + br(dXi, Xt(t)) + 2 * br(Xi, d(Xt, t))
                + br(Xi, br(Xi, Xt(t))))
    out["eq. 25"] = max(err(acc, DDX), err(acc, expanded))
    where = "(su(2) matrices, this report)"
    rows = (("eq. 10", "Lemma 2's proof: (R₀R₁)⁻¹d(R₀R₁) = R₁⁻¹Ω₀R₁ + R₁⁻¹dR₁ (R₀, R₁ generic "
             "curves in SU(2); left side by autodiff of the product)", where),
            ("eq. 13", "Theorem 1's induction step: (QR₂)⁻¹d(QR₂) = R₂⁻¹(Q⁻¹dQ)R₂ + R₂⁻¹dR₂, Q "
             "= R₀R₁, and R₂⁻¹Q⁻¹Q dR₂ = R₂⁻¹dR₂", where),
            ("eq. 15", "Lemma 3's proof: v = D_tX = Ẋ + [Ξ, X] (Ξ = S⁻¹Ṡ) for a point moving in "
             "the frame (Ẋ ≠ 0) = S⁻¹ d/dt(SXS⁻¹) S (autodiff); the same identity as Lemma "
             "1 (eq. 7), here with the toolkit's su2 bracket", "algebra.bracket (su2)"),
            ("eq. 17", "Theorem 2's proof: D_tΛ = ∂ₜΛ + [Ξ, Λ] = 𝕀∂ₜΞ + [Ξ, 𝕀Ξ] (Λ = 𝕀Ξ, 𝕀 of 5 "
             "point masses) = S⁻¹ d/dt(SΛS⁻¹) S, the rate of the world angular momentum", where),
            ("eq. 19", "Prop. 2's proof: [ϕ(x), ϕ(ω)] = ϕ(x × ω) and [X, [X, Ξ]] = ϕ(x × (x × ω)) "
             "with ϕ = SU2.hat", "groups.SU2.hat"),
            ("eq. 20", "Prop. 2's proof: the eigenvectors of [X, [X, ·]] (its matrix in σ̄, eigh) "
             "are eigenvectors of x × (x × ·) with the same eigenvalues", where),
            ("eq. 22", "Lemma 5's proof: ∂ₜ(R⁻¹ΞR + Ω) = ∂ₜ(R⁻¹)ΞR + R⁻¹∂ₜΞR + R⁻¹ΞṘ + Ω̇, and "
             "∂ₜR⁻¹ = −R⁻¹ṘR⁻¹ (Ξ(i−1) generic; autodiff)", where),
            ("eq. 23", "Lemma 5's proof: = −ΩR⁻¹ΞR + R⁻¹∂ₜΞR + R⁻¹ΞRΩ + Ω̇ (autodiff of eq. 11)",
             where),
            ("eq. 25", "Lemma 6's proof: A = (D_t)²X + A_O = Ẍ + [∂ₜΞ, X] + 2[Ξ, Ẋ] + [Ξ, [Ξ, "
             "X]] (A_O = 0: fixed origin) = S⁻¹ d²/dt²(SXS⁻¹) S, D_t applied twice and "
             "expanded", where))
    for label, statement, impl in rows:
        check("Colón", label, statement, impl, "closed form", out[label], 1e-13)
    check("Colón", "eq. 18", "Lemma 4's proof: ⟨𝕀Ξ₁, Ξ₂⟩ = −½ΣmK([X, Ξ₁], [X, Ξ₂]) (⟨,⟩ = −½K, "
          "the toolkit's Killing form). The extracted text shows no minus sign before ½K "
          "(the PDF extraction dropped many minus signs: ambiguous, not registered as an "
          "erratum)", "algebra.killing_form", "closed form", out["eq. 18 (−½K)"], 1e-13)
    check("Colón", "eq. 18 (+½K reading)", "… the reading +½ΣmK([X, Ξ₁], [X, Ξ₂]) does not hold "
          "(|difference| ≥ 1e-2)", "algebra.killing_form", "closed form",
          out["eq. 18 (+½K, the reading without a minus)"], 1e-2, bound="lower")
    check("Colón", "eq. 18 (positive definite)", "−½ΣmK([X, ·], [X, ·]) is positive definite "
          "(λ_min/λ_max ≥ 1e-3, a generic cloud): the minus sign is the one that makes 𝕀 "
          "positive for K = −2δ", "algebra.killing_form", "invariant",
          out["eq. 18: λ_min/λ_max of −½ΣmK([X, ·], [X, ·])"], 1e-3, bound="lower")
    erratum("Colón", "eq. 8", "d/dt(αXα⁻¹) = α̇Xα⁻¹ − αX(1/α²)α̇ (read (α²)⁻¹)",
            "d/dt(αXα⁻¹) = α̇Xα⁻¹ − αXα⁻¹α̇α⁻¹ (the two agree only where α, α̇ commute, e.g. "
            f"α = e; here |[α, α̇]| = {out['[α, α̇] (non-commuting)']:.2f})",
            "each form against autodiff of α(t)Xα(t)⁻¹, α a generic curve in SU(2)", where,
            out["eq. 8 (printed)"], out["eq. 8 (corrected)"], 1e-13)
    return out
