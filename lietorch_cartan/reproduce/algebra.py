"""Report section: the algebra identities of the Lie-group core, measured.

Killing forms from structure constants, Ad-invariance of Selig's Q_p, the SU(2) → SO(3)
homomorphism, dexp/dexp⁻¹ series against the closed forms by order, and the float32 accuracy
of every group function against float64 across θ ∈ [1e-8, π].
"""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .. import algebra
from ..groups import SE2, SE3, SO3, SU2, DualQuaternion
from .claims import EPS32, check, erratum

TITLE = "Lie algebra identities (groups and algebra core)"


def _axes(key, n, dtype=jnp.float64):
    a = jax.random.normal(key, (n, 3), dtype)
    return a / jnp.linalg.norm(a, axis=-1, keepdims=True)


def killing_table() -> list[tuple[str, str, float]]:
    """(algebra, expected, max |K − expected|) for so3, su2 (−2δ) and se3 ([[−4I,0],[0,0]])."""
    rows = []
    expected = {
        "so3": ("−2δ", -2.0 * np.eye(3)),
        "su2": ("−2δ", -2.0 * np.eye(3)),
        "se3": ("[[−4I, 0], [0, 0]]", np.diag([-4.0] * 3 + [0.0] * 3)),
        "se2": ("diag(−2, 0, 0)", np.diag([-2.0, 0.0, 0.0])),
    }
    for name, (label, K) in expected.items():
        rows.append((name, label, float(np.abs(algebra.killing_form(name) - K).max())))
    return rows


def ad_invariance(n: int = 256, seed: int = 0) -> list[tuple[float, float, float]]:
    """(α, β, max |Ad(G)ᵀ Q_p Ad(G) − Q_p|) over n random G ∈ SE(3) (Selig eq. 22)."""
    G = SE3.sample_uniform(jax.random.PRNGKey(seed), (n,))
    G = SE3(G.rotation, 3.0 * G.translation)
    Ad = G.adjoint()
    out = []
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (-0.7, 2.5)]:
        Qp = algebra.bi_invariant_metric(alpha, beta)
        res = jnp.abs(jnp.swapaxes(Ad, -1, -2) @ Qp @ Ad - Qp).max()
        out.append((alpha, beta, float(res)))
    return out


def invariant_form_claims(seed: int = 2) -> dict[str, float]:
    """Selig eq. 23 (⟨Ad(G)s₁, Ad(G)s₂⟩ = ⟨s₁, s₂⟩, ``algebra.inner`` and
    ``SE3.adjoint_action`` on random G) and its infinitesimal form (⟨[x, y], z⟩ +
    ⟨y, [x, z]⟩ = 0, i.e. ad(x)ᵀQ_p + Q_p ad(x) = 0), the text after eq. 21 (Q_∞ is degenerate and semi-definite,
    every Q_p with β ≠ 0 non-degenerate and indefinite: the eigenvalues of
    ``algebra.bi_invariant_metric``), and Colón §3's K([X, Y], Z) = −K(Y, [X, Z]) on su(2)
    (``algebra.killing_form``, ``algebra.bracket``). O(1) values: 1e-13."""
    x, y, z = np.random.default_rng(seed).normal(size=(3, 6))
    out = {}
    pencil = [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (-0.7, 2.5)]
    inner = lambda a, b, Q: float(a @ Q @ b)  # noqa: E731
    br = lambda a, b: np.asarray(algebra.bracket(jnp.asarray(a), jnp.asarray(b), "se3"))  # noqa: E731
    G = SE3.sample_uniform(jax.random.PRNGKey(seed), (64,))
    G = SE3(G.rotation, 3.0 * G.translation)
    s1, s2 = jnp.asarray(x), jnp.asarray(y)
    out["eq. 23: ⟨Ad(G)s₁, Ad(G)s₂⟩ − ⟨s₁, s₂⟩, four Q_p"] = max(float(jnp.abs(
        algebra.inner(SE3, G.adjoint_action(s1), G.adjoint_action(s2), a, b)
        - algebra.inner(SE3, s1, s2, a, b)).max()) for a, b in pencil)
    out["ad-invariance: ⟨[x, y], z⟩ + ⟨y, [x, z]⟩, four Q_p"] = max(
        abs(inner(br(x, y), z, Q) + inner(y, br(x, z), Q)) + float(np.abs(
            np.asarray(SE3.ad(jnp.asarray(x))).T @ Q + Q @ np.asarray(SE3.ad(jnp.asarray(x)))).max())
        for Q in (np.asarray(algebra.bi_invariant_metric(a, b)) for a, b in pencil))
    eig = {ab: np.linalg.eigvalsh(np.asarray(algebra.bi_invariant_metric(*ab))) for ab in pencil}
    out["Q_∞: smallest |eigenvalue| (degenerate)"] = float(np.abs(eig[(1.0, 0.0)]).min())
    out["Q_∞: largest eigenvalue (≤ 0: semi-definite)"] = float(eig[(1.0, 0.0)].max())
    out["β ≠ 0: min over Q_p of min(−λ_min, λ_max, min |λ|) (indefinite, non-degenerate)"] = min(
        float(min(-e.min(), e.max(), np.abs(e).min())) for ab, e in eig.items() if ab[1] != 0)
    K = np.asarray(algebra.killing_form("su2"))
    X, Y, Z = (v[:3] for v in (x, y, z))
    brs = lambda a, b: np.asarray(algebra.bracket(jnp.asarray(a), jnp.asarray(b), "su2"))  # noqa: E731
    out["Colón: K([X, Y], Z) + K(Y, [X, Z])"] = abs(float(brs(X, Y) @ K @ Z + Y @ K @ brs(X, Z)))
    # |t| ≤ 3√3: Ad entries ≤ ~6, products ≤ ~100 ⇒ 1e-11 (as eq. 22)
    check("Selig", "eq. 23", "⟨Ad(G)s₁, Ad(G)s₂⟩ = ⟨s₁, s₂⟩ for Q_p, 64 random G, four (α, β)",
          "algebra.inner, SE3.adjoint_action", "invariant",
          out["eq. 23: ⟨Ad(G)s₁, Ad(G)s₂⟩ − ⟨s₁, s₂⟩, four Q_p"], 1e-11)
    check("Selig", "eqs. 22–23 (infinitesimal)", "⟨[x, y], z⟩ = −⟨y, [x, z]⟩ and ad(x)ᵀQ_p + "
          "Q_p ad(x) = 0, four (α, β)", "algebra.bi_invariant_metric, algebra.bracket",
          "invariant", out["ad-invariance: ⟨[x, y], z⟩ + ⟨y, [x, z]⟩, four Q_p"], 1e-13)
    check("Selig", "§2 (after eq. 21)", "Q_∞ is degenerate (an eigenvalue 0)",
          "algebra.bi_invariant_metric", "closed form",
          out["Q_∞: smallest |eigenvalue| (degenerate)"], 1e-15)
    check("Selig", "§2 (after eq. 21)", "Q_∞ is semi-definite (largest eigenvalue ≤ 0: −2I ⊕ 0)",
          "algebra.bi_invariant_metric", "closed form",
          max(out["Q_∞: largest eigenvalue (≤ 0: semi-definite)"], 0.0), 1e-15)
    check("Selig", "§2 (after eq. 21)", "every Q_p with β ≠ 0 is non-degenerate and indefinite "
          "(eigenvalues of both signs, none 0; (0, 1), (1, 1), (−0.7, 2.5))",
          "algebra.bi_invariant_metric", "closed form",
          out["β ≠ 0: min over Q_p of min(−λ_min, λ_max, min |λ|) (indefinite, non-degenerate)"],
          0.1, bound="lower")
    check("Colón", "§3, K ad-invariant", "K([X, Y], Z) = −K(Y, [X, Z]) on su(2)",
          "algebra.killing_form, algebra.bracket", "invariant",
          out["Colón: K([X, Y], Z) + K(Y, [X, Z])"], 1e-13)
    return out


def su2_homomorphism(n: int = 256, seed: int = 1) -> dict[str, float]:
    """Residuals of SU2 → SO3: to_so3(ab) = to_so3(a) to_so3(b), S X S⁻¹ = (R ξ)·σ̄, and
    SU2.exp(ξ).to_so3() = SO3.exp(ξ)."""
    k1, k2, k3 = jax.random.split(jax.random.PRNGKey(seed), 3)
    a, b = SU2.sample_uniform(k1, (n,)), SU2.sample_uniform(k2, (n,))
    xi = 2.0 * jax.random.normal(k3, (n, 3))
    hom = jnp.abs((a @ b).to_so3().as_matrix() - a.to_so3().as_matrix() @ b.to_so3().as_matrix())
    S = a.as_matrix()
    conj = S @ SU2.hat(xi) @ jnp.conj(jnp.swapaxes(S, -1, -2))
    adj = jnp.abs(conj - SU2.hat(a.to_so3() @ xi))
    expo = jnp.abs(SU2.exp(xi).to_so3().as_matrix() - SO3.exp(xi).as_matrix())
    mat = jnp.abs((a @ b).as_matrix() - S @ b.as_matrix())
    return {
        "to_so3(ab) − to_so3(a)·to_so3(b)": float(hom.max()),
        "S (ξ·σ̄) S⁻¹ − (R ξ)·σ̄": float(adj.max()),
        "SU2.exp(ξ).to_so3() − SO3.exp(ξ)": float(expo.max()),
        "matrix(a ⊗ b) − matrix(a)·matrix(b)": float(mat.max()),
    }


def dexp_convergence(orders=(1, 2, 4, 8, 12, 16, 24), n: int = 64, seed: int = 2,
                     scale: float = 2.0) -> dict[str, list[float]]:
    """max |series(order) − closed form| of dexp and dexp⁻¹ for so3 and se3, |ω| ≲ scale."""
    out = {}
    for name in ("so3", "se3", "se2"):
        G = algebra.group_of(name)
        key = jax.random.PRNGKey(seed)
        xi = jax.random.normal(key, (n, G.tangent_dim))
        xi = scale * xi / jnp.maximum(jnp.linalg.norm(xi[..., :3] if name != "se2" else
                                                      xi[..., :1], axis=-1, keepdims=True), 1.0)
        closed, closed_inv = algebra.dexp(xi, name), algebra.dexp_inv(xi, name)
        out[f"dexp {name}"] = [float(jnp.abs(algebra.dexp(xi, name, k) - closed).max())
                               for k in orders]
        out[f"dexp⁻¹ {name}"] = [float(jnp.abs(algebra.dexp_inv(xi, name, k) - closed_inv).max())
                                 for k in orders]
    return out


def _functions() -> dict[str, tuple[int, Callable, bool]]:
    """name → (tangent dim, f(ξ) → array, input is a group element (log) or a tangent)."""
    return {
        "SO3.exp": (3, lambda x: SO3.exp(x).wxyz, False),
        "SO3.log": (3, lambda q: SO3(q).log(), True),
        "SO3.jacobian_left": (3, SO3.jacobian_left, False),
        "SO3.jacobian_left_inverse": (3, SO3.jacobian_left_inverse, False),
        "SU2.exp": (3, lambda x: SU2.exp(x).wxyz, False),
        "SU2.log": (3, lambda q: SU2(q).log(), True),
        "SE3.exp": (6, lambda x: SE3.exp(x).as_matrix(), False),
        "SE3.log": (6, lambda m: SE3.from_matrix(m).log(), True),
        "SE3.jacobian_left": (6, SE3.jacobian_left, False),
        "SE3.jacobian_left_inverse": (6, SE3.jacobian_left_inverse, False),
        "SE2.exp": (3, lambda x: SE2.exp(x).as_matrix(), False),
        "SE2.log": (3, lambda m: SE2.from_matrix(m).log(), True),
        "DualQuaternion.exp": (6, lambda x: _dq_params(DualQuaternion.exp(x)), False),
        "DualQuaternion.log": (6, lambda a: DualQuaternion(a[..., :4], a[..., 4:]).log(), True),
    }


def _dq_params(d):
    return jnp.concatenate([d.real, d.dual], -1)


def _element(name: str, xi):
    if name.startswith("SO3") or name.startswith("SU2"):
        return SO3.exp(xi).wxyz
    if name.startswith("SE3"):
        return SE3.exp(xi).as_matrix()
    if name.startswith("DualQuaternion"):
        return _dq_params(DualQuaternion.exp(xi))
    return SE2.exp(xi).as_matrix()


def float32_accuracy(n_theta: int = 64, n_axes: int = 4, seed: int = 3,
                     theta_max: float = float(np.pi)) -> dict[str, tuple[float, float]]:
    """Worst norm-wise relative error of float32 vs float64, θ log-spaced in [1e-8, θ_max].

    Both precisions evaluate the *same* float32 input (the float32 rounding of the argument
    is not counted, only the function's own error). Returns name → (worst error, its θ).
    Tangents: ω = θ·axis, v a random unit-scale vector; SE2: (θ, v).
    """
    theta = np.geomspace(1e-8, theta_max, n_theta)
    k1, k2 = jax.random.split(jax.random.PRNGKey(seed))
    axes = np.asarray(_axes(k1, n_axes))
    v = np.asarray(jax.random.normal(k2, (n_axes, 3)))
    w = (theta[:, None, None] * axes[None]).reshape(-1, 3)
    vv = np.broadcast_to(v[None], (n_theta, n_axes, 3)).reshape(-1, 3)
    signs = np.where(np.arange(n_axes) % 2 == 0, 1.0, -1.0)
    se2 = np.concatenate([(theta[:, None] * signs[None]).reshape(-1, 1), vv[:, :2]], -1)
    tangents = {3: w, 6: np.concatenate([w, vv], -1)}
    th_flat = np.repeat(theta, n_axes)
    fns = _functions()
    args = {}
    for name, (dim, _, on_group) in fns.items():
        xi = se2 if name.startswith("SE2") else tangents[dim]
        arg = _element(name, jnp.asarray(xi)) if on_group else jnp.asarray(xi)
        args[name] = jnp.asarray(arg, jnp.float32)

    evaluate = jax.jit(lambda a: {k: fns[k][1](v) for k, v in a.items()})
    y32 = evaluate(args)
    y64 = evaluate(jax.tree_util.tree_map(lambda a: jnp.asarray(a, jnp.float64), args))
    out = {}
    for name in fns:
        lo = np.asarray(y32[name], np.float64).reshape(len(th_flat), -1)
        hi = np.asarray(y64[name]).reshape(len(th_flat), -1)
        err = np.linalg.norm(lo - hi, axis=-1) / np.maximum(np.linalg.norm(hi, axis=-1), 1e-30)
        i = int(np.argmax(err))
        out[name] = (float(err[i]), float(th_flat[i]))
    return out


def killing_claims() -> None:
    """Colón §3 / Lemma 4's proof (K = −2δ on su(2)), so(3), se(2), and Selig eq. 21's
    normalisation."""
    rows = killing_table()
    for name, label, res in rows:
        paper, where = (("Colón", "§3 / Lemma 4 (proof), K(σ̄ᵢ, σ̄ⱼ)") if name == "su2"
                        else ("toolkit", name))
        check(paper, where, f"Killing form tr(ad x ad y) of {name} = {label}",
              "algebra.killing_form", "closed form", res, 1e-12)
    # Selig eq. 21 calls Q_∞ = [[−2I, 0], [0, 0]] the Killing form; tr(ad x ad y) on se(3) is
    # twice that. −2I is the trace form tr(S₁S₂) of the 4×4 representation (= K of so(3)).
    K = algebra.killing_form("se3")
    Qinf = np.asarray(algebra.bi_invariant_metric(1.0, 0.0))
    B = np.asarray(algebra.basis_matrices("se3"))
    trace_form = np.einsum("iab,jba->ij", B, B)
    erratum("Selig", "eq. 21 (normalisation)",
            "Q_∞ = [[−2I, 0], [0, 0]] is the Killing form of se(3)",
            "K_se3 = tr(ad x ad y) = [[−4I, 0], [0, 0]] = 2Q_∞; Q_∞ = tr(S₁S₂), the 4×4 "
            "trace form (the Killing form of so(3) on ω)",
            "max |K_se3 − Q| with Q = Q_∞ (printed) / 2Q_∞ (corrected), and max |Q_∞ − tr(S₁S₂)|",
            "algebra.killing_form, algebra.bi_invariant_metric",
            np.abs(K - Qinf).max(), max(np.abs(K - 2 * Qinf).max(),
                                        np.abs(trace_form - Qinf).max()), 1e-12)


def run(out_dir: pathlib.Path, progress) -> str:
    lines = ["### Killing forms from structure constants", "",
             "| algebra | expected | max residual |", "|---|---|---|"]
    lines += [f"| {a} | {e} | {r:.1e} |" for a, e, r in killing_table()]
    killing_claims()
    progress("killing forms")

    inv = ad_invariance()
    lines += ["", "### Ad-invariance of Q_p (Selig eq. 22), 256 random G ∈ SE(3)", "",
              "| α | β | max ‖Ad(G)ᵀ Q_p Ad(G) − Q_p‖ |", "|---|---|---|"]
    lines += [f"| {a:g} | {b:g} | {r:.1e} |" for a, b, r in inv]
    # |t| ≤ 3√3: Ad entries ≤ ~6, products of three ≤ ~100 ⇒ 1e-11 ≈ 450 ε₆₄·100
    check("Selig", "eq. 22", "Ad(G)ᵀ Q_p Ad(G) = Q_p for all G ∈ SE(3), four (α, β)",
          "algebra.bi_invariant_metric, SE3.adjoint", "invariant",
          max(r for *_, r in inv), 1e-11)
    progress("Q_p invariance")

    forms = invariant_form_claims()
    lines += ["", "### Invariant forms: eq. 23, the Q_p pencil's signature, Colón's K", "",
              "| check | value |", "|---|---|"]
    lines += [f"| {k} | {v:.1e} |" for k, v in forms.items()]

    hom = su2_homomorphism()
    lines += ["", "### SU(2) → SO(3) homomorphism (normalised Pauli basis), 256 samples", "",
              "| identity | max residual |", "|---|---|"]
    lines += [f"| {k} | {v:.1e} |" for k, v in hom.items()]
    for k, v in hom.items():  # entries O(1) (|ξ| ~ 2): 1e-13 ≈ 450 ε₆₄
        check("Colón", "§3, SU(2) → SO(3)", k + " = 0", "groups.SU2", "invariant", v, 1e-13)
    progress("SU2 → SO3")

    orders = (1, 2, 4, 8, 12, 16, 24)
    conv = dexp_convergence(orders)
    lines += ["", "### dexp / dexp⁻¹ series (Selig eqs. 15–16) vs closed form, |ω| ≤ 2", "",
              "| series | " + " | ".join(f"order {k}" for k in orders) + " |",
              "|---|" + "---|" * len(orders)]
    lines += [f"| {k} | " + " | ".join(f"{e:.1e}" for e in v) + " |" for k, v in conv.items()]
    for k, v in conv.items():
        # order-24 remainder of Σ adⁱ/(i+1)! with ‖ad‖ ≲ 2 is ≤ 2²⁵/26! ≈ 1e-19, and dexp⁻¹'s
        # Bernoulli series converges for ‖ad‖ < 2π at rate (2/2π)²⁴ ≈ 1e-12: 1e-9 covers both
        check("Selig", "eqs. 15–16", f"{k}: the series converges to the closed form",
              "algebra.dexp / dexp_inv", "closed form", v[-1], 1e-9)
    progress("dexp series")

    acc = float32_accuracy()
    lines += ["", "### float32 vs float64, θ ∈ [1e-8, π] (same float32 inputs)", "",
              "| function | worst relative error | at θ |", "|---|---|---|"]
    lines += [f"| {k} | {e:.2e} | {t:.2e} |" for k, (e, t) in acc.items()]
    lines += ["", f"float32 machine epsilon: {np.finfo(np.float32).eps:.2e}."]
    for k, (e, _) in acc.items():
        # a few ulp per elementary operation over a few dozen of them: 64 ε₃₂
        tol = 64 * EPS32
        check("toolkit", "float32", f"{k}: float32 relative error vs float64",
              k, "peer", e, tol)
    progress("float32 accuracy")
    return "\n".join(lines)
