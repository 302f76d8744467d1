"""Reproduction of Lasenby, Gamage, Ringer & Doran: rotor IK, rotors from frames, marker-based
inverse dynamics and EKF tracking (small defaults; see tests/test_ik.py, test_mocap.py)."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .claims import EPS64, check, erratum

TITLE = "Geometric algebra: rotor IK, inverse dynamics from markers, tracking (Lasenby et al.)"

LENGTHS = np.array([0.3, 0.5, 0.6])


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def ik_study(n: int = 2000, seed: int = 0) -> str:
    from lietorch_cartan.ga import insect_leg_points
    from lietorch_cartan.ik import insect_leg_arctan, insect_leg_ik

    rng = np.random.default_rng(seed)
    ang = rng.uniform(-np.pi, np.pi, (5, n))
    _, _, x_p = insect_leg_points(*ang, LENGTHS)
    x_p = np.asarray(x_p)

    def score(psi, alpha, beta, valid):
        _, _, foot = insect_leg_points(ang[0][:, None], ang[1][:, None], psi, alpha, beta, LENGTHS)
        err = np.linalg.norm(np.asarray(foot) - x_p[:, None], axis=-1)
        err = np.where(valid, err, np.inf)
        d = np.stack([_wrap(psi - ang[2][:, None]), _wrap(alpha - ang[3][:, None]),
                      _wrap(beta - ang[4][:, None])])
        truth = (np.abs(d).max(0) < 1e-8) & valid
        reach = err <= 1e-10
        return truth, reach, err

    sol = jax.jit(lambda xp, a, b: insect_leg_ik(xp, a, b, LENGTHS))(x_p, ang[0], ang[1])
    valid = np.asarray(sol.valid)
    truth, reach, err = score(sol.psi, sol.alpha, sol.beta, valid)
    found, eq28 = truth.any(1), truth[:, :2].any(1)
    check("Lasenby", "§1.4, eqs. 23–30", f"geometric IK: every candidate reaches the foot "
          f"({n} random configurations)", "ik.insect_leg_ik", "closed form", err[valid].max(),
          1e-10)
    erratum("Lasenby", "eq. 28", "x_B = x_A + l₁u/|u| (one knee)",
            "x_B = x_A ± l₁u/|u| (both knees)",
            f"fraction of {n} random configurations whose generating angles are missed "
            "(tolerance: none missed)", "ik.insect_leg_ik", 1.0 - eq28.mean(),
            1.0 - found.mean(), 0.5 / n)
    rows = [["geometric (§1.4, 4 candidates)", f"{found.mean():.2%}",
             f"{err[valid].max():.1e}", int((~reach.any(1)).sum()), int((~found).sum()),
             f"{valid.sum(1).mean():.2f}"]]
    rows.append(["geometric, eq. 28's x_B only", f"{eq28.mean():.2%}",
                 f"{err[:, :2][valid[:, :2]].max():.1e}", int((~reach[:, :2].any(1)).sum()),
                 int((~eq28).sum()), f"{valid[:, :2].sum(1).mean():.2f}"])
    for use_atan2, name in ((False, "eq. 16 as printed (arctan)"), (True, "eq. 16 with atan2")):
        psi, alpha, beta = insect_leg_arctan(x_p, ang[0], ang[1], LENGTHS, use_atan2=use_atan2)
        ok = np.ones(np.shape(psi), bool)
        truth, reach, err = score(psi, alpha, beta, ok)
        rows.append([name, f"{truth.any(1).mean():.2%}", f"{np.median(err.min(1)):.1e} (median)",
                     int((~reach.any(1)).sum()), int((~truth.any(1)).sum()), "2"])
    return (f"Insect leg (l = {tuple(float(x) for x in LENGTHS)}), {n} random configurations "
            "with ψ, α, β, φ, θ uniform on (−π, π]; φ, θ given. A solution *reaches* the foot if its forward "
            "kinematics is within 1e-10 of x_P; *truth found* means the generating angles are "
            "among the candidates (mod 2π).\n\n"
            + _table(["method", "truth found", "max foot error", "fail to reach foot",
                      "truth missed", "candidates/config"], rows)
            + "\n\nThe notes' eq. 28 gives only the knee on the foot's side of e₃′; over the full "
            "angle range the coxa can point away from the foot, and that second knee (two more "
            "x_C) is needed for the true configuration in about a third of the cases.")


_IN_RANGE = "fraction of configurations in eq. 16's range"


def conventional_ik_claims(n: int = 2000, seed: int = 0) -> dict[str, float]:
    """Eqs. 16–19, the conventional (DH-angle) IK of the insect leg, on ``n`` random
    configurations (ψ, α, β, φ, θ uniform on (−π, π]):

    - eqs. 17–19 (``ik.insect_leg.knee_to_foot``) at the generating ψ̃ = ψ + π/2 are the
      coordinates of x_P − x_B in the coxa frame R_φR_θ{eₖ} (rotation matrices, x_B and x_P
      from ``insect_leg_points``): O(1) lengths, 1e-12;
    - eq. 16 with atan2 (``insect_leg_arctan``) recovers the generating angles (one of its
      two β branches) on every configuration of its range, the knee on the foot's side of
      the coxa axis e₃′ and the foot ahead of the knee along the coxa (about half of them):
      foot within 1e-10, angles within 1e-8 (arctangents of O(1) ratios, ≈ 1e-15 each,
      amplified by at most 1/|sin β| over the sample);
    - outside that range eq. 16 has no branch for the truth (the notes' point: quadrant
      conditionals): the fraction of all configurations whose foot it misses is ≥ 0.1 with
      atan2, and larger with the printed one-argument arctan (a lower bound, not rounding:
      the geometric IK of §1.4 misses none, claim "§1.4, eqs. 23–30")."""
    from lietorch_cartan.ga import insect_leg_points
    from lietorch_cartan.ik import insect_leg_arctan
    from lietorch_cartan.ik.insect_leg import knee_to_foot

    rng = np.random.default_rng(seed)
    ang = rng.uniform(-np.pi, np.pi, (5, n))
    points = jax.jit(lambda *a: insect_leg_points(*a, LENGTHS))
    x_b, _, x_p = (np.asarray(v) for v in points(*ang))
    xyz = np.stack([np.asarray(v) for v in knee_to_foot(
        jnp.asarray(x_p), ang[0], ang[1], ang[2] + np.pi / 2, LENGTHS[0])], -1)
    frame = _rodrigues(np.array([0.0, 0.0, 1.0]), ang[0]) @ _rodrigues(
        np.array([1.0, 0.0, 0.0]), ang[1])
    ref = np.einsum("nji,nj->ni", frame, x_p - x_b)
    out = {"eqs. 17–19": float(np.abs(xyz - ref).max())}
    a1, a2 = frame[..., 0], frame[..., 1]
    side = (np.einsum("ni,ni->n", x_b, a1) * np.einsum("ni,ni->n", x_p, a1)
            + np.einsum("ni,ni->n", x_b, a2) * np.einsum("ni,ni->n", x_p, a2)) > 0
    ahead = np.einsum("ni,ni->n", x_p - x_b, x_b) > 0
    in_range = side & ahead
    for use_atan2, key in ((True, "atan2"), (False, "printed arctan")):
        psi, alpha, beta = (np.asarray(v) for v in jax.jit(
            lambda *a, u=use_atan2: insect_leg_arctan(*a, LENGTHS, use_atan2=u))(
                x_p, ang[0], ang[1]))
        _, _, foot = points(ang[0][:, None], ang[1][:, None], psi, alpha, beta)
        err = np.linalg.norm(np.asarray(foot) - x_p[:, None], axis=-1)
        d = np.abs(np.stack([_wrap(psi - ang[2][:, None]), _wrap(alpha - ang[3][:, None]),
                             _wrap(beta - ang[4][:, None])])).max(0)
        best = np.argmin(d, axis=1)
        pick = lambda a: np.take_along_axis(a, best[:, None], 1)[:, 0]  # noqa: E731
        if use_atan2:
            out["eq. 16 (atan2): foot error in range"] = float(pick(err)[in_range].max())
            out["eq. 16 (atan2): angle error in range"] = float(pick(d)[in_range].max())
        out[f"eq. 16 ({key}): fraction of feet missed"] = float((err.min(1) > 1e-10).mean())
    out[_IN_RANGE] = float(in_range.mean())
    check("Lasenby", "eqs. 17–19", f"(x, y, z) at the generating ψ̃ = ψ + π/2 are x_P − x_B "
          f"in the coxa frame R_φR_θ{{eₖ}} (rotation matrices; {n} random configurations)",
          "ik.insect_leg.knee_to_foot", "closed form", out["eqs. 17–19"], 1e-12)
    check("Lasenby", "eq. 16", f"eq. 16 with atan2 recovers the generating angles on its range "
          f"(knee on the foot's side, foot ahead of the knee: {in_range.sum()} of {n}): foot "
          "within 1e-10", "ik.insect_leg_arctan", "closed form",
          out["eq. 16 (atan2): foot error in range"], 1e-10)
    check("Lasenby", "eq. 16", "… and the angles (best of the two β branches) within 1e-8",
          "ik.insect_leg_arctan", "closed form", out["eq. 16 (atan2): angle error in range"],
          1e-8)
    for key in ("atan2", "printed arctan"):
        check("Lasenby", "eq. 16 (full range)", f"eq. 16 ({key}) over the full angle range: the "
              "fraction of feet it misses (no branch for the truth) is ≥ 0.1",
              "ik.insect_leg_arctan", "statistics",
              out[f"eq. 16 ({key}): fraction of feet missed"], 0.1, bound="lower")
    return out


def eq30_erratum(n: int = 1000, seed: int = 3) -> None:
    """Eq. 30: the knee-to-ankle circle intersection x_C = x_B + x_∥e_∥ + x_⊥e_⊥ with
    x_⊥² = [d² − (l₂ − l₃)²][(l₂ + l₃)² − d²]/(4d²), d = |x_P − x_B| (the notes print
    4|x_P − x_B|, the square lost). Both evaluated on reachable (l₂, l₃, d); the test is
    |x_C − x_B| = l₂ and |x_C − x_P| = l₃ (O(1) lengths: tolerance 1e-12)."""
    rng = np.random.default_rng(seed)
    l2, l3 = rng.uniform(0.2, 1.5, (2, n))
    d = rng.uniform(np.abs(l2 - l3), l2 + l3)
    x_par = (l2**2 - l3**2 + d**2) / (2 * d)  # eq. 29
    num = (d**2 - (l2 - l3) ** 2) * ((l2 + l3) ** 2 - d**2)

    def residual(x_perp2):
        x_perp = np.sqrt(np.maximum(x_perp2, 0.0))
        return max(np.abs(np.hypot(x_par, x_perp) - l2).max(),
                   np.abs(np.hypot(x_par - d, x_perp) - l3).max())

    erratum("Lasenby", "eq. 30", "x_⊥² = […][…]/(4|x_P − x_B|)", "x_⊥² = […][…]/(4|x_P − x_B|²)",
            f"|x_C − x_B| = l₂ and |x_C − x_P| = l₃ on {n} random reachable triangles",
            "ik.insect_leg_ik", residual(num / (4 * d)), residual(num / (4 * d**2)), 1e-12)


def frames_study(out_dir: pathlib.Path, n: int = 500, seed: int = 1) -> str:
    import matplotlib.pyplot as plt
    from scipy.spatial.transform import Rotation

    from lietorch_cartan.ga import Rotor, rotor_from_frames
    from lietorch_cartan.mocap import rotation_error

    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angle = np.concatenate([rng.uniform(0, np.pi, n // 2),
                            np.pi - 10.0 ** rng.uniform(-16, -6, n - n // 2)])
    r = Rotation.from_rotvec(angle[:, None] * axes)
    truth = Rotor.from_quaternion(r.as_quat(scalar_first=True))
    e = rng.normal(size=(n, 3, 3))
    f = np.stack([r.apply(e[:, k]) for k in range(3)], 1)
    solve = {m: jax.jit(lambda e, f, m=m: rotor_from_frames(e, f, m).coeffs)
             for m in ("eq20", "least_squares")}
    sigmas = [0.0, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 1e-1]
    rows, curves, worst = [], {m: [] for m in solve}, {m: [] for m in solve}
    exact = {}
    for s in sigmas:
        noisy = f + s * rng.normal(size=f.shape)
        row = [f"{s:g}"]
        for m, fn in solve.items():
            err = np.asarray(rotation_error(Rotor(fn(e, noisy)), truth))
            curves[m].append(np.median(err))
            worst[m].append(err.max())
            if s == 0.0:
                exact[m] = err.max()
            row += [f"{np.median(err):.2e}", f"{err.max():.2e}"]
        rows.append(row)
    for m, err in exact.items():  # half the rotations within 1e-6 of π: the robust forms
        check("Lasenby", "eq. 20 (robust form)", f"rotor_from_frames({m!r}) exact on exact "
              f"frames, {n} rotations, half near π", "ga.rotor_from_frames", "closed form",
              err, 1e-12)
    frame_errata(e[:50], r[:50])
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    names = {"eq20": "robust eq. 20", "least_squares": "least squares"}
    for (m, ys), colour in zip(curves.items(), ("tab:blue", "tab:orange")):
        # σ = 0 (exact data) is in the table, not on the log axes
        ax.loglog(sigmas[1:], ys[1:], "o-", color=colour, label=f"{names[m]}, median")
        ax.loglog(sigmas[1:], worst[m][1:], "s:", color=colour, label=f"{names[m]}, max")
    ax.set_xlabel("noise σ on fₖ (frame vectors ~ N(0, I): |eₖ| ≈ √3)")
    ax.set_ylabel("rotation error (rad)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "lasenby_frames_noise.png", dpi=120)
    plt.close(fig)
    return (f"Rotor from frames (eq. 20 with reciprocal frames), {n} random rotations, half of "
            "them within 1e-6 of π, on random non-orthogonal frames eₖ:\n\n"
            + _table(["σ", "eq20 median", "eq20 max", "least squares median",
                      "least squares max"], rows)
            + "\n\n![rotor from frames vs noise](lasenby_frames_noise.png)\n\n"
            + _frames_noise_text(frames_noise_bound()))


def _frames_noise_text(bound: dict) -> str:
    return ("**Why the error grows with noise.** Both methods read the linear map "
            "M = Σ fₖ(eᵏ)ᵀ, which the noise perturbs by δM = Σ nₖ(eᵏ)ᵀ, |δM| ≤ ‖N‖‖E⁻¹‖₂: the "
            "error is linear in σ, amplified by the reciprocal frame (‖E⁻¹‖₂, the inverse of the "
            "frame's smallest singular value). For these random non-orthogonal frames ‖E⁻¹‖₂ "
            f"(500 draws) has median {bound['median ‖E⁻¹‖₂']:.1f} but reaches "
            f"{bound['max ‖E⁻¹‖₂']:.0f}: "
            "the max column is the worst-conditioned frame, ~1e3–1e4 times the median. To "
            "first order the least-squares rotor (the polar factor of M) errs by at most "
            "‖N‖‖E⁻¹‖₂/√2 and the robust eq. 20 (one column of C = 4rrᵀ + δC, |4rₘ| ≥ 2) by "
            "√3‖N‖‖E⁻¹‖₂; measured maxima of error/(‖N‖‖E⁻¹‖₂): "
            f"{bound['least squares: error/(‖N‖‖E⁻¹‖)']:.2f} and "
            f"{bound['eq20: error/(‖N‖‖E⁻¹‖)']:.2f} (claims in the index). Eq. 20 keeps the "
            "symmetric part of δM that the polar factor discards, hence its ~25 % larger "
            "median error: nothing to fix beyond using least squares for noisy data, and "
            "well-conditioned marker frames.")


def frame_errata(e, r) -> None:
    """Eq. 20 (R ∝ 1 + fₖeᵏ, printed 1 + eᵏfₖ) and eq. 22 (E = e₁∧e₂∧e₃, printed e₃∧e₂∧e₁),
    evaluated as printed and corrected on exact frames fₖ = R eₖ R̃. Eq. 20's normalised sum
    loses accuracy like ε₆₄/⟨R⟩₀ (it degenerates at π): tolerance 1e-13/min ⟨R⟩₀; eq. 22:
    1e-12 (O(1) values). ``e`` (n, 3, 3) frames (rows), ``r`` scipy rotations."""
    from lietorch_cartan.ga import Rotor, Vector, inverse, reciprocal_frame
    from lietorch_cartan.mocap import rotation_error

    truth = Rotor.from_quaternion(r.as_quat(scalar_first=True))
    f = np.stack([r.apply(e[:, k]) for k in range(3)], 1)
    rec = reciprocal_frame(e)
    fe = sum((Vector(f[:, k]) * Vector(rec[:, k])).coeffs for k in range(3))
    ef = sum((Vector(rec[:, k]) * Vector(f[:, k])).coeffs for k in range(3))
    one = np.eye(4)[0]
    as_rotor = lambda c: Rotor(c / np.linalg.norm(c, axis=-1, keepdims=True))  # noqa: E731
    erratum("Lasenby", "eq. 20", "R ∝ 1 + eᵏfₖ", "R ∝ 1 + fₖeᵏ (the printed sum is ∝ R̃)",
            "max rotation angle between the normalised sum and the true rotor (exact frames)",
            "ga.rotor_from_frames", np.asarray(rotation_error(as_rotor(one + ef), truth)).max(),
            np.asarray(rotation_error(as_rotor(one + fe), truth)).max(),
            1e-13 / np.abs(np.asarray(truth.scalar)).min())
    v = [Vector(e[:, k]) for k in range(3)]

    def recip(E):
        Einv = inverse(E)
        return np.stack([((v[i] ^ v[j]) * Einv).full().coeffs[..., 1:4]
                         for i, j in ((1, 2), (2, 0), (0, 1))], -2)

    delta = lambda rf: np.abs(np.einsum("nki,nji->nkj", rf, e) - np.eye(3)).max()  # noqa: E731
    erratum("Lasenby", "eq. 22", "eᵏ = (eᵢ∧eⱼ)E⁻¹ with E = e₃∧e₂∧e₁",
            "E = e₁∧e₂∧e₃ (the frame's own pseudoscalar)", "max |eᵏ·eⱼ − δᵏⱼ| on random frames",
            "ga.reciprocal_frame", delta(recip((v[2] ^ v[1]) ^ v[0])),
            max(delta(recip((v[0] ^ v[1]) ^ v[2])), delta(np.asarray(rec))), 1e-12)


def eq21_claims(n: int = 200, seed: int = 11) -> dict[str, float]:
    """Eq. 21 (and the third vector of eq. 22): e¹ = I⁻¹e₂∧e₃, e² = I⁻¹e₃∧e₁, e³ = I⁻¹e₁∧e₂
    (I read as the frame's pseudoscalar E, see the eq. 22 erratum) from ``ga.reciprocal_frame``
    against the rows of (Eᵀ)⁻¹ = the inverse-transpose of the frame matrix (numpy's LU), on
    random frames. Both routes are backward stable: relative error ≤ 450 ε₆₄ · cond₂(e)."""
    from lietorch_cartan.ga import reciprocal_frame

    e = np.random.default_rng(seed).normal(size=(n, 3, 3))
    rec = np.asarray(reciprocal_frame(e))
    ref = np.linalg.inv(e).transpose(0, 2, 1)  # rows eᵏ: (e⁻ᵀ) e rows → δ
    cond = np.linalg.cond(e)
    rel = np.abs(rec - ref).max((-2, -1)) / np.abs(ref).max((-2, -1)) / cond
    out = {"eq. 21 (e¹, e²)": float(np.abs(rec[:, :2] - ref[:, :2]).max((-2, -1)).max()),
           "eq. 21: max relative error / cond₂": float(rel.max()),
           "e³ (eq. 22)": float(np.abs(rec[:, 2] - ref[:, 2]).max())}
    check("Lasenby", "eq. 21", f"e¹ = I⁻¹e₂∧e₃, e² = I⁻¹e₃∧e₁, e³ = I⁻¹e₁∧e₂ (I = e₁∧e₂∧e₃) = the "
          f"rows of the inverse-transpose of the frame matrix ({n} random frames; relative "
          "error / cond₂ ≤ 450 ε₆₄)", "ga.reciprocal_frame", "closed form",
          out["eq. 21: max relative error / cond₂"], 450 * EPS64)
    return out


def savgol_study(seed: int = 2) -> str:
    from scipy.signal import savgol_filter as scipy_savgol

    from lietorch_cartan.mocap import MODES, savgol_filter

    rng = np.random.default_rng(seed)
    x = rng.normal(size=(4, 60))
    rows = []
    for mode in MODES:
        worst = 0.0
        for window in (5, 8, 11, 21):
            for polyorder in (2, 3, 4):
                for deriv in range(3):
                    ref = scipy_savgol(x, window, polyorder, deriv=deriv, delta=0.01, mode=mode)
                    got = np.asarray(savgol_filter(x, window, polyorder, deriv=deriv, delta=0.01,
                                                   mode=mode))
                    worst = max(worst, np.abs(got - ref).max() / max(1.0, np.abs(ref).max()))
        rows.append([mode, f"{worst:.1e}"])
        # least-squares coefficients of windows ≤ 21, polyorder ≤ 4: conditioning ≲ 1e4 ⇒ 1e-10
        check("Lasenby", "§3 (Savitzky–Golay)", f"savgol_filter = scipy, mode {mode!r}",
              "mocap.savgol_filter", "peer", worst, 1e-10)
    return ("JAX Savitzky–Golay vs `scipy.signal.savgol_filter` (windows 5, 8, 11, 21; "
            "polyorders 2–4; derivatives 0–2; max relative difference):\n\n"
            + _table(["mode", "max rel. difference"], rows))


def mocap_study(out_dir: pathlib.Path, duration: float = 3.0) -> str:
    import matplotlib.pyplot as plt

    from lietorch_cartan.mocap import (add_marker_noise, leg_recovery, recovery_errors,
                                       simulate_leg)

    data = simulate_leg(duration, 100.0)
    noise = [0.0, 0.001, 0.002, 0.005]
    filters = [("central", 3), ("savgol", 11), ("savgol", 21), ("savgol", 41)]
    samples = len(data.t)
    rows, curves, clean = [], {}, []
    for method, window in filters:
        fn = leg_recovery(data, method, window, 3)
        label = "central (eq. 55)" if method == "central" else f"Savitzky–Golay w={window}"
        curves[label] = []
        for k, sigma in enumerate(noise):
            mk = tuple(jnp.asarray(m) for m in add_marker_noise(data.markers, sigma, seed=k))
            err = recovery_errors(data, fn(mk), max(5, window // 2))
            tau_err, f_err = err["torque"], err["force"]
            curves[label].append(tau_err)
            rows.append([label, f"{1000 * sigma:g}", f"{tau_err:.2e}", f"{f_err:.2e}"])
            if sigma == 0.0 and method == "savgol":
                clean.append((label, window, tau_err))
    bias_rows = savgol_bias_claims(clean, float(data.t[1] - data.t[0]))
    sg = [r for r in rows if r[0].startswith("Savitzky")]
    best_at = lambda s: min((r for r in sg if r[1] == f"{1000 * s:g}"),  # noqa: E731
                            key=lambda r: float(r[2]))[0]
    best = ", ".join(f"{best_at(s)} at {1000 * s:g} mm" for s in noise)
    conv = []
    for rate in (100.0, 200.0, 400.0):  # same sample count: one compilation
        d = simulate_leg((samples - 1) / rate, rate)
        out = leg_recovery(d, "central")(tuple(jnp.asarray(m) for m in d.markers))
        err = recovery_errors(d, out, times=(0.05, (samples - 1) / 400.0 - 0.05))
        conv.append((rate, err["torque"], err["force"]))
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for label, ys in curves.items():
        ax.semilogy([1000 * s for s in noise], np.maximum(ys, 1e-12), "o-", label=label)
    ax.set_xlabel("marker noise σ (mm), 100 Hz")
    ax.set_ylabel("relative RMS error of joint torques")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "lasenby_mocap_noise.png", dpi=120)
    plt.close(fig)
    conv_rows = [[f"{r:g}", f"{t:.2e}", f"{f:.2e}"] for r, t, f in conv]
    orders = np.log2(np.array([c[1] for c in conv[:-1]]) / np.array([c[1] for c in conv[1:]]))
    check("Lasenby", "eq. 55", "central differences: marker inverse dynamics converge at "
          "order 2 with the rate (within 0.2)", "mocap.leg_recovery", "finite differences",
          np.abs(orders - 2.0).max(), 0.2)
    eq52 = eq52_erratum(data)
    links = _exact_links(data)
    chain = chain_claims(data, links)
    return ("Leg (thigh, shank, foot: solid cylinders of 7, 3.5, 1 kg; ball hip, hinge knee and "
            "ankle) hanging from a platform that sways sideways (3 cm, 1 Hz, the bridge "
            "experiment), prescribed smooth motion, ground truth from MuJoCo's inverse dynamics "
            "(`mj_inverse`, `mj_rnePostConstraint`). Three markers per link (least-squares "
            f"poses), {duration:g} s at 100 Hz. Errors: relative RMS over interior samples of the "
            "five hinge torques (axis · recovered joint moment) and of the three joint forces.\n\n"
            + _table(["derivatives", "noise (mm)", "torque error", "force error"], rows)
            + "\n\n![error vs noise](lasenby_mocap_noise.png)\n\nZero noise, central "
            "differences, errors over the time span common to the three rates: the error is "
            "the differentiation error, O(h²) (fitted orders "
            + ", ".join(f"{o:.2f}" for o in orders) + "):\n\n"
            + _table(["rate (Hz)", "torque error", "force error"], conv_rows)
            + "\n\n**The Savitzky–Golay window's bias without noise.** The zero-noise rows "
            "grow with the window although nothing is noisy: a window of w samples fits a cubic "
            "over w·h seconds, and the second derivative of a sinusoid of frequency f comes out "
            "scaled by the filter's gain H(2πf)/(2πif)², whose error g₂(f) grows like "
            "(w·f·h)² for small w·f·h. The torques follow the accelerations, whose spectrum "
            "spans 0.5–2.3 Hz here, so the zero-noise torque error must lie between g₂ at the "
            "lowest and the highest frequency (claims in the index):\n\n"
            + _table(["filter", "torque error, no noise", "g₂(0.5 Hz)", "g₂(2.3 Hz)"], bias_rows)
            + "\n\nThe window trades this bias against the noise gain (‖c₂‖/h²: falls like "
            "w^-5/2): the best window here is " + best + "; no window removes the bias "
            "(`tests/test_mocap_ball.py` checks the same trade-off against the predicted noise "
            "covariance)."
            + "\n\nEqs. 50–51 on MuJoCo's exact accelerations and torques, the joint wrenches "
            "from the foot up (`chain_wrenches`) against MuJoCo's (relative): "
            + ", ".join(f"{k}: {v:.1e}" for k, v in chain.items()) + "."
            + f"\n\nEqs. 52–54 on MuJoCo's exact accelerations and forces: {eq52} "
            + eq53_54_errata(data, links))


def eq52_erratum(data) -> str:
    """Eq. 52 as printed (ΣF(1) = m_b ÿ_b) and corrected (the external force on the system =
    Σ_all m(ÿ − g), ``external_wrench``) against MuJoCo's force of the world on the platform;
    relative to max |F|, float64 forces from ``mj_rnePostConstraint`` (tolerance 1e-9)."""
    from types import SimpleNamespace

    from lietorch_cartan.ga import Bivector
    from lietorch_cartan.mocap import external_wrench

    T = len(data.t)
    links = [SimpleNamespace(com=jnp.asarray(data.com[:, b]),
                             com_acc=jnp.asarray(data.com_acc[:, b]),
                             torque=Bivector(jnp.zeros((T, 3)))) for b in range(len(data.mass))]
    force, _ = external_wrench(links, data.mass, data.gravity, jnp.zeros(3))
    world = data.force[:, 0]
    scale = np.abs(world).max()
    printed = np.abs(data.force[:, 1] - data.mass[0] * data.com_acc[:, 0]).max() / scale
    corrected = np.abs(np.asarray(force) - world).max() / scale
    erratum("Lasenby", "eq. 52", "ΣF(1) = m_b ÿ_b", "F_ext = Σ_all bodies m(ÿ − g) "
            "(the central body's weight and the chains' reaction −F(1) included)",
            "against MuJoCo's force of the world on the platform (relative)",
            "mocap.external_wrench", printed, corrected, 1e-9)
    return f"printed form off by {printed:.1e} (relative), corrected {corrected:.1e}."


def ekf_study(out_dir: pathlib.Path, steps: int = 200) -> str:
    import matplotlib.pyplot as plt

    from lietorch_cartan.mocap import (Cameras, TwoRodLegTracking, gimbal_lock_sequence,
                                       track_sequence)

    cams = Cameras.ring(3)
    models = {p: TwoRodLegTracking(cams, 0.01, pixel_noise=2.0, parametrisation=p)
              for p in ("rotor", "bivector", "euler")}

    rms = lambda e, s: float(np.sqrt(np.mean(e[s] ** 2)))
    lock, away = slice(steps // 2 - 10, steps // 2 + 30), slice(steps // 10, steps // 2 - 20)
    rows, shown, worst_ratio = [], None, 0.0
    for miss in (0.0, 0.03, 0.1, 0.3):
        seq = gimbal_lock_sequence(models["rotor"], steps, miss=miss)
        errs = {p: np.asarray(track_sequence(m, seq)[1]) for p, m in models.items()}
        rows.append([f"{miss:g}"] + [f"{rms(errs[p], lock):.4f} / {rms(errs[p], away):.4f}"
                                     for p in models])
        if miss == 0.1:
            shown = (np.asarray(seq.t), errs)
        worst_ratio = max(worst_ratio, rms(errs["rotor"], lock) / rms(errs["euler"], lock))
    check("Lasenby", "eq. 8 (tracking)", "the rotor EKF is no worse than Euler ZYX near the "
          "lock at every miss distance swept (0, 0.03, 0.1, 0.3 rad): max RMS ratio ≤ 1",
          "mocap.TwoRodLegTracking", "statistics", worst_ratio, 1.0)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for p, e in shown[1].items():
        ax.plot(shown[0], e, label=p)
    ax.axvline(shown[0][steps // 2], color="k", lw=0.5)
    ax.set_xlabel("t (s); hip 0.1 rad from gimbal lock at the line")
    ax.set_ylabel("hip rotation error (rad)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_dir / "lasenby_ekf.png", dpi=120)
    plt.close(fig)
    return ("Square-root EKF (eq. 8) tracking the two-rod leg (eqs. 5–7: hip rotor, knee angle, "
            "4 markers) from 3 pinhole cameras, 2 px noise, 10 % random occlusions plus a "
            "15-frame block hiding two markers from two cameras; constant-velocity process model "
            "in each parametrisation. The hip passes at distance *miss* from the ZYX gimbal lock "
            "at mid-sequence. RMS rotation error (rad) near the lock / away from it, over the "
            "sweep the comparison was measured on (miss = 0, 0.03, 0.1, 0.3 rad; 200 steps; "
            "one noise and occlusion draw per miss): the claim that the rotor filter is no "
            "worse than Euler near the lock is a statement about this sweep only:\n\n"
            + _table(["miss (rad)", "rotor (error state on the group)", "bivector (notes' state)",
                      "Euler ZYX"], rows)
            + "\n\nPassing exactly through the lock is benign for the Euler filter (a smooth "
            "lift exists, pitch crosses π/2); a near miss forces yaw and roll to turn by about π "
            "within a few frames, which a constant-rate model cannot follow.\n\n"
            "![EKF error](lasenby_ekf.png)")


# ---- eq. 20 as printed and as corrected, next to the robust form, approaching π ----------

def eq20_near_pi(n_axes: int = 20, seed: int = 5) -> tuple[str, dict]:
    """Rotations by θ = π − 10⁻ᵏ (k = 0…15) about random axes, exact frames of random
    non-orthogonal vectors: the rotation error of eq. 20 as printed (R ∝ 1 + eᵏfₖ), of eq. 20
    corrected (R ∝ 1 + fₖeᵏ, normalised: the sum is 4⟨R⟩₀R, its relative rounding error is
    ≈ ε₆₄/⟨R⟩₀ with ⟨R⟩₀ = cos(θ/2) ≈ (π − θ)/2) and of ``rotor_from_frames`` (the largest
    of the four candidate sums (★), exact for any angle)."""
    from scipy.spatial.transform import Rotation

    from lietorch_cartan.ga import Rotor, Vector, reciprocal_frame, rotor_from_frames
    from lietorch_cartan.mocap import rotation_error

    rng = np.random.default_rng(seed)
    gaps = 10.0 ** -np.arange(0, 16)
    axes = rng.normal(size=(n_axes, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    e = rng.normal(size=(n_axes, 3, 3))
    rec = np.asarray(reciprocal_frame(e))
    one = np.eye(4)[0]
    robust = jax.jit(lambda e, f: rotor_from_frames(e, f).coeffs)
    rows, worst = [], {"printed": [], "corrected": [], "robust": []}
    for gap in gaps:
        r = Rotation.from_rotvec((np.pi - gap) * axes)
        truth = Rotor.from_quaternion(r.as_quat(scalar_first=True))
        f = np.stack([r.apply(e[:, k]) for k in range(3)], 1)
        fe = sum((Vector(f[:, k]) * Vector(rec[:, k])).coeffs for k in range(3))
        ef = sum((Vector(rec[:, k]) * Vector(f[:, k])).coeffs for k in range(3))
        err = {}
        for name, c in (("printed", one + ef), ("corrected", one + fe)):
            c = np.asarray(c)
            err[name] = float(np.asarray(rotation_error(
                Rotor(c / np.linalg.norm(c, axis=-1, keepdims=True)), truth)).max())
        err["robust"] = float(np.asarray(rotation_error(Rotor(robust(e, f)), truth)).max())
        for k, v in err.items():
            worst[k].append(v)
        rows.append([f"{gap:.0e}", f"{err['printed']:.2e}", f"{err['corrected']:.2e}",
                     f"{err['robust']:.2e}"])
    half = 0.5 * gaps  # ⟨R⟩₀ = cos((π − gap)/2) = sin(gap/2) ≈ gap/2
    scaled = max(c * np.sin(h) / EPS64 for c, h in zip(worst["corrected"], half))
    out = {"robust, max": max(worst["robust"]), "corrected, at π − 1e-15": worst["corrected"][-1],
           "corrected error·⟨R⟩₀/ε₆₄, max": scaled, "printed, min": min(worst["printed"])}
    where = "ga.rotor_from_frames"
    check("Lasenby", "eq. 20 (robust form)", "rotor_from_frames exact up to π − 1e-15 "
          f"({n_axes} axes per angle)", where, "closed form", out["robust, max"], 1e-13)
    check("Lasenby", "eq. 20 (near π)", "corrected eq. 20 loses accuracy as ε₆₄/⟨R⟩₀: max "
          "error·⟨R⟩₀/ε₆₄ ≤ 100 (a sum of a few O(1) terms, normalised)", "(eq. 20 sum, this "
          "report)", "closed form", scaled, 100.0)
    check("Lasenby", "eq. 20 (near π)", "… and breaks down at π: error at π − 1e-15 ≥ 1e-2",
          "(eq. 20 sum, this report)", "closed form", out["corrected, at π − 1e-15"], 1e-2,
          bound="lower")
    table = _table(["π − θ", "printed 1 + eᵏfₖ (∝ R̃)", "corrected 1 + fₖeᵏ", "robust "
                    "(rotor_from_frames)"], rows)
    return table, out


# ---- rotor-from-frames error growth with noise, explained --------------------------------

def angular_velocity_claims(sizes=(0.0, 1e-6, 0.3, 1.0, 3.0), seed: int = 7) -> dict:
    """§2.4: Ω = −2ṘR̃ (eq. 35, ``ga.spatial_angular_velocity``) and Ω, Ω̇ from the rotor's
    bivector B(t) (R = e^B) and its derivatives (eqs. 43–45 for Ω, eq. 46 for Ω̇, ``ga.
    angular_velocity_from_bivector`` / ``angular_acceleration_from_bivector``), against the
    rotation-matrix route: Ω̂ = Ṙ_M R_Mᵀ by forward-mode autodiff of R_M(t) (columns R eₖ R̃),
    and Ω̇ its derivative; eq. 47, Ω̇_B = R̃Ω̇_S R (geometric products, Ω̇_S of eq. 46) and the
    derivative of ``ga.body_angular_velocity`` (autodiff), against the derivative of R_MᵀṘ_M;
    eq. 33, ḟₖ = Ṙeₖ R̃ + R eₖṘ̃ (geometric products, Ṙ by autodiff of the rotor's
    coefficients) against the derivative of R_M's columns; |B| from 0 (the series branch) to 3
    (θ = 6 rad); O(1) values, tolerance 1e-12."""
    from lietorch_cartan.ga import (Bivector, Rotor, Vector, angular_acceleration_from_bivector,
                                    angular_velocity_from_bivector, body_angular_velocity, exp,
                                    spatial_angular_velocity)

    c = np.random.default_rng(seed).normal(size=(4, 3))
    direction = c[0] / np.linalg.norm(c[0])
    err = {"eq. 35": 0.0, "eqs. 43–45": 0.0, "eq. 46": 0.0, "eq. 47": 0.0, "eq. 33": 0.0}
    vee = lambda W: jnp.stack([W[2, 1], W[0, 2], W[1, 0]])  # noqa: E731
    for size in sizes:
        k = jnp.asarray(np.concatenate([size * direction[None], c[1:]]))
        path = lambda t, k=k: k[0] + k[1] * t + k[2] * t * t + k[3] * jnp.sin(3 * t)  # noqa: E731
        frame = lambda s, path=path: jnp.stack([exp(Bivector(path(s))).apply(  # noqa: E731
            Vector(jnp.eye(3)[j])).coeffs for j in range(3)], -1)

        def omega_matrix(t, frame=frame, body=False):
            R, dR = jax.jvp(frame, (t,), (1.0,))
            return vee(R.T @ dR if body else dR @ R.T)

        t = jnp.asarray(0.0)
        d = lambda f, t: jax.jvp(f, (t,), (1.0,))[1]  # noqa: E731
        B, dB = Bivector(path(t)), Bivector(d(path, t))
        ddB = Bivector(d(lambda s: d(path, s), t))
        w_ref, dw_ref = omega_matrix(t), d(omega_matrix, t)
        dwb_ref = d(lambda s: omega_matrix(s, body=True), t)
        rotor = lambda s, path=path: exp(Bivector(path(s))).coeffs  # noqa: E731
        R, dR = jax.jvp(rotor, (t,), (1.0,))
        err["eq. 35"] = max(err["eq. 35"], float(jnp.abs(
            spatial_angular_velocity(Rotor(R), Rotor(dR)).coeffs - w_ref).max()))
        err["eqs. 43–45"] = max(err["eqs. 43–45"], float(jnp.abs(
            angular_velocity_from_bivector(B, dB).coeffs - w_ref).max()))
        dw = angular_acceleration_from_bivector(B, dB, ddB)
        err["eq. 46"] = max(err["eq. 46"], float(jnp.abs(dw.coeffs - dw_ref).max()))
        body = (Rotor(R).reverse() * dw * Rotor(R)).full().coeffs[4:7]  # R̃Ω̇_S R
        dwb = d(lambda s: body_angular_velocity(Rotor(rotor(s)), Rotor(d(rotor, s))).coeffs, t)
        err["eq. 47"] = max(err["eq. 47"], float(max(jnp.abs(body - dwb_ref).max(),
                                                     jnp.abs(dwb - dwb_ref).max())))
        dframe = d(frame, t)
        for j in range(3):
            e = Vector(jnp.eye(3)[j])
            prod = (Rotor(dR) * e * Rotor(R).reverse()
                    + Rotor(R) * e * Rotor(dR).reverse()).full().coeffs[1:4]
            err["eq. 33"] = max(err["eq. 33"], float(jnp.abs(prod - dframe[:, j]).max()))
    what = f"|B| ∈ {{{', '.join(f'{x:g}' for x in sizes)}}}, against Ṙ_M R_Mᵀ by autodiff"
    check("Lasenby", "eq. 35", f"Ω = −2ṘR̃ ({what})", "ga.spatial_angular_velocity",
          "closed form", err["eq. 35"], 1e-12)
    check("Lasenby", "eqs. 43–45", f"Ω from B and Ḃ via θ̇ and dB̂/dt ({what})",
          "ga.angular_velocity_from_bivector", "closed form", err["eqs. 43–45"], 1e-12)
    check("Lasenby", "eq. 46", f"Ω̇ from B, Ḃ and B̈ ({what}, differentiated)",
          "ga.angular_acceleration_from_bivector", "closed form", err["eq. 46"], 1e-12)
    check("Lasenby", "eq. 47", "Ω̇_B = R̃Ω̇_S R (Ω̇_S of eq. 46, geometric products) and d/dt of "
          f"Ω_B = −2R̃Ṙ = the derivative of R_MᵀṘ_M ({what.split(', ')[0]}, autodiff)",
          "ga.angular_acceleration_from_bivector, ga.body_angular_velocity", "closed form",
          err["eq. 47"], 1e-12)
    check("Lasenby", "eq. 33", "ḟₖ = Ṙeₖ R̃ + R eₖṘ̃ (geometric products, Ṙ by autodiff of the "
          f"rotor) = d/dt of R_M's columns fₖ ({what.split(', ')[0]})",
          "ga geometric product, Rotor.reverse, Rotor.apply", "closed form", err["eq. 33"],
          1e-12)
    return err


# ---- §1.2–1.4: rotors, rotated axes and the forward kinematics of the two linkages ---------

def _rodrigues(n, theta):
    """Right-handed rotation matrices by θ about unit n (..., 3): 1 + sin θ K + (1 − cos θ)K²."""
    n, theta = np.asarray(n, float), np.asarray(theta, float)[..., None, None]
    z = np.zeros(n.shape[:-1])
    K = np.stack([np.stack([z, -n[..., 2], n[..., 1]], -1), np.stack([n[..., 2], z, -n[..., 0]],
                  -1), np.stack([-n[..., 1], n[..., 0], z], -1)], -2)
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


def _sandwich(R, v):
    """R v R̃ by geometric products (not ``Rotor.apply``'s matrix), its vector part (..., 3)."""
    from lietorch_cartan.ga import Vector

    return np.asarray((R * Vector(jnp.asarray(v)) * R.reverse()).full().coeffs[..., 1:4])


def _sandwich_matrix(R):
    """The matrix of a ↦ R a R̃ (..., 3, 3), columns R eₖ R̃ by geometric products."""
    shape = R.coeffs.shape[:-1] + (3,)
    return np.stack([_sandwich(R, np.broadcast_to(np.eye(3)[k], shape)) for k in range(3)], -1)


def rotation_and_linkage_claims(n: int = 200, seed: int = 8) -> dict:
    """§1.2–1.4 against rotation matrices (numpy Rodrigues / scipy), random angles and axes:
    eq. 1 (R = exp(−Inθ/2) rotates by θ about n, right-handed: R a R̃ by geometric products and
    ``Rotor.apply``), eq. 2 (R(a∧b)R̃ = (RaR̃)∧(RbR̃) = I((Ma)×(Mb))), eqs. 3–4 (R₂R₁ = R₁R₂′),
    §1.2's Euler angles (R₃R₂R₁ about rotated axes = R₁′R₂′R₃′ = ``insect_leg_rotors``' R_A,
    matrix A₁A₂A₃ of active z–x–z rotations), eqs. 5–7 (``two_rod_leg``), eqs. 11–14
    (``insect_leg_points``) against the matrix chain about rotated axes, eq. 15
    (``insect_leg_dh``, ψ̃ = ψ + π/2) against the same chain; ψ̃ = ψ − π/2 must fail (the
    printed sign is lost). O(1) values through a few dozen flops: tolerance 1e-12 (≈ 5000
    ε₆₄); the counter-example is off by twice the horizontal reach, ≥ 0.1 over n samples."""
    from scipy.spatial.transform import Rotation

    from lietorch_cartan import ga
    from lietorch_cartan.ga import Rotor, Vector

    rng = np.random.default_rng(seed)
    e = np.eye(3)
    ex = lambda k: np.tile(e[k], (n, 1))  # noqa: E731
    err = {}
    # eq. 1: general axes (from_axis_angle) and the basis axes (axis_rotor), θ ∈ (−2π, 2π)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    theta = rng.uniform(-2 * np.pi, 2 * np.pi, n)
    a = rng.normal(size=(n, 3))
    M = _rodrigues(axis, theta)
    scipy_M = Rotation.from_rotvec(theta[:, None] * axis).as_matrix()
    R = ga.Rotor.from_axis_angle(axis, theta)
    ref = np.einsum("nij,nj->ni", M, a)
    errs = [np.abs(M - scipy_M).max(), np.abs(_sandwich(R, a) - ref).max(),
            np.abs(np.asarray(R.apply(Vector(a)).coeffs) - ref).max()]
    for k in range(3):
        Rk, Mk = ga.axis_rotor(k, theta), _rodrigues(ex(k), theta)
        errs.append(np.abs(_sandwich_matrix(Rk) - Mk).max())
    err["eq. 1 (rotor)"] = float(max(errs))
    # eq. 2 on rotors of scipy's random rotations
    r = Rotation.random(n, random_state=rng)
    R, M = Rotor.from_quaternion(r.as_quat(scalar_first=True)), r.as_matrix()
    b = rng.normal(size=(n, 3))
    A, Bv = Vector(jnp.asarray(a)), Vector(jnp.asarray(b))
    ref = np.cross(np.einsum("nij,nj->ni", M, a), np.einsum("nij,nj->ni", M, b))
    wedge = A ^ Bv
    sandwich = (R * wedge * R.reverse()).full().coeffs[..., 4:7]
    middle = (R * A * Bv * R.reverse()).full().coeffs[..., 4:7]  # ⟨R a b R̃⟩₂
    rhs = (R.apply(A) ^ R.apply(Bv)).coeffs
    err["eq. 2"] = float(max(np.abs(np.asarray(x) - ref).max() for x in (
        R.apply(wedge).coeffs, sandwich, middle, rhs)))
    # eqs. 3–4: R₂ about the rotated axis R₁e₂R̃₁, R₂′ about e₂
    theta2 = rng.uniform(-np.pi, np.pi, n)
    n2 = np.einsum("nij,nj->ni", M, ex(1))
    R2 = Rotor.from_axis_angle(n2, theta2)
    R2p = ga.axis_rotor(1, theta2)
    ref = _rodrigues(n2, theta2) @ M
    err["eqs. 3–4"] = float(max(np.abs(np.asarray((R2 * R).coeffs - (R * R2p).coeffs)).max(),
                                np.abs(_sandwich_matrix(R2 * R) - ref).max(),
                                np.abs(M @ _rodrigues(ex(1), theta2) - ref).max()))
    # §1.2: Euler angles φ, θ, ψ about e₃, the rotated e₁′, the rotated e₃″
    phi, th, psi, alpha, beta = rng.uniform(-np.pi, np.pi, (5, n))
    R1 = Rotor.from_axis_angle(ex(2), phi)
    R2 = Rotor.from_axis_angle(_sandwich(R1, ex(0)), th)
    R3 = Rotor.from_axis_angle(_sandwich(R2 * R1, ex(2)), psi)
    R_A = ga.insect_leg_rotors(phi, th, psi, alpha, beta)[0]  # R₁′R₂′R₃′ (eq. 9)
    A_T = _rodrigues(ex(2), phi) @ _rodrigues(ex(0), th) @ _rodrigues(ex(2), psi)
    err["§1.2 (Euler angles)"] = float(max(
        np.abs(np.asarray((R3 * R2 * R1).coeffs - R_A.coeffs)).max(),
        np.abs(_sandwich_matrix(R_A) - A_T).max(),
        np.abs(Rotation.from_euler("ZXZ", np.stack([phi, th, psi], 1)).as_matrix() - A_T).max()))
    # eqs. 5–7: the two-rod leg, knee about the rotated e₂
    x_a = rng.normal(size=(n, 3))
    d1, d2 = 0.45, 0.43
    x_b, x_c = ga.two_rod_leg(x_a, R, theta2, d1, d2)
    xb = x_a + d1 * np.einsum("nij,nj->ni", M, ex(0))
    xc = xb + d2 * np.einsum("nij,nj->ni", _rodrigues(n2, theta2) @ M, ex(0))
    err["eq. 5"] = float(np.abs(np.asarray(x_b) - xb).max())
    err["eqs. 6–7"] = float(np.abs(np.asarray(x_c) - xc).max())
    # eqs. 11–14: the insect leg, femur and tibia about the rotated e₁′, e₁″
    M_B = _rodrigues(np.einsum("nij,nj->ni", A_T, ex(0)), alpha)
    M_C = _rodrigues(np.einsum("nij,nj->ni", M_B @ A_T, ex(0)), beta)
    chain = [A_T, M_B @ A_T, M_C @ M_B @ A_T]
    ref, x = [], x_a
    for length, Mk in zip(LENGTHS, chain):
        x = x + length * np.einsum("nij,nj->ni", Mk, ex(1))
        ref.append(x)
    got = ga.insect_leg_points(phi, th, psi, alpha, beta, LENGTHS, x_a)
    err["eqs. 11–14"] = float(max(np.abs(np.asarray(g) - y).max() for g, y in zip(got, ref)))
    foot = ref[2] - x_a
    err["eq. 15"] = float(np.abs(np.asarray(ga.insect_leg_dh(
        phi, th, psi + np.pi / 2, alpha, beta, LENGTHS)) - foot).max())
    err["eq. 15 (ψ̃ = ψ − π/2)"] = float(np.abs(np.asarray(ga.insect_leg_dh(
        phi, th, psi - np.pi / 2, alpha, beta, LENGTHS)) - foot).max())

    what = f"{n} random"
    for label, statement, where in (
            ("eq. 1 (rotor)", f"R = exp(−Inθ/2) rotates a by θ about n, right-handed: R a R̃ "
             f"= Rodrigues (= scipy from_rotvec) ({what} n, θ, a; basis axes too)",
             "ga.Rotor.from_axis_angle, ga.axis_rotor, Rotor.apply"),
            ("eq. 2", f"R(a∧b)R̃ = ⟨RabR̃⟩₂ = (RaR̃)∧(RbR̃) = I((Ma)×(Mb)) ({what} R, a, b)",
             "ga outer / geometric product, Rotor.apply"),
            ("eqs. 3–4", f"R₂R₁ = R₁R₂′, R₂ about R₁e₂R̃₁, R₂′ about e₂; matrix "
             f"Rod(θ₂, M₁e₂)M₁ = M₁Rod(θ₂, e₂) ({what})", "ga.Rotor.from_axis_angle, "
             "ga.axis_rotor"),
            ("§1.2 (Euler angles)", f"R₃R₂R₁ (about e₃, e₁′, e₃″) = R₁′R₂′R₃′ (eq. 9's R_A); "
             f"its matrix is A₁A₂A₃ (active, fixed axes) = scipy 'ZXZ' ({what})",
             "ga.insect_leg_rotors"),
            ("eq. 5", f"two-rod leg: x_b = x_a + d₁R₁e₁R̃₁ = x_a + d₁M₁e₁ ({what})",
             "ga.two_rod_leg"),
            ("eqs. 6–7", f"two-rod leg: x_c (eq. 7, R₂′ about e₂) = x_b + d₂M₂M₁e₁, M₂ about "
             f"the rotated M₁e₂ (eq. 6) ({what})", "ga.two_rod_leg"),
            ("eqs. 11–14", f"insect leg: x_B, x_C, x_P (eq. 14, R_A R_B′ R_C′) = the matrix "
             f"chain about the rotated e₁′, e₁″ (eqs. 11–13) ({what} angles)",
             "ga.insect_leg_points"),
            ("eq. 15", f"DH form with ψ̃ = ψ + π/2 = the foot of eqs. 11–14 ({what} angles)",
             "ga.insect_leg_dh")):
        check("Lasenby", label, statement, where, "closed form", err[label], 1e-12)
    check("Lasenby", "eq. 15 (ψ̃ = ψ − π/2)", "… the other sign of π/2 (lost in the printed "
          f"text) misses the foot: max error ≥ 0.1 ({what} angles)", "ga.insect_leg_dh",
          "closed form", err["eq. 15 (ψ̃ = ψ − π/2)"], 0.1, bound="lower")
    return err


def rotor_derivative_claims(times=(0.0, 0.4, 1.3), seed: int = 9) -> dict:
    """§2.3: eq. 34 (Ṙ† = −R†ṘR†, R† = R̃), eq. 36 (Ṙ = −½Ω_S R, with Ω_S from
    ``ga.spatial_angular_velocity`` and from the matrix route Ṁ Mᵀ, M's columns R eₖ R̃ by
    geometric products), eqs. 38–39 (ẏ = (y − d)·Ω_S + ḋ, ``ga.point_velocity``) and the
    acceleration after eq. 39 (``ga.point_acceleration``, Ω̇_S by autodiff), against
    forward-mode autodiff of the rotor path R = exp(B(t)) and of y = R x R̃ + d (eq. 38).
    Errors relative to the largest reference entry (|ÿ| reaches ~250 here), a few dozen
    flops and one or two autodiff passes: tolerance 1e-12 (≈ 5000 ε₆₄)."""
    from lietorch_cartan import ga
    from lietorch_cartan.ga import Bivector, Rotor, Vector

    c = jnp.asarray(np.random.default_rng(seed).normal(size=(7, 3)))
    path = lambda t: c[0] + c[1] * t + c[2] * t * t + c[3] * jnp.sin(3 * t)  # noqa: E731
    com = lambda t: c[4] * t * t + jnp.sin(t) * c[5]  # noqa: E731
    x = c[6]
    d = lambda f, t: jax.jvp(f, (t,), (jnp.ones_like(t),))[1]  # noqa: E731
    rotor = lambda t: ga.exp(Bivector(path(t)))  # noqa: E731

    def omega(t):
        return ga.spatial_angular_velocity(rotor(t), Rotor(d(lambda s: rotor(s).coeffs, t)))

    def point(t):  # eq. 38
        return rotor(t).apply(Vector(x)).coeffs + com(t)

    err = {"eq. 34": 0.0, "eq. 36": 0.0, "eqs. 38–39": 0.0, "§2.3.1 (acceleration)": 0.0}

    def rel(label, got, ref):  # max |got − ref| / max |ref|
        e = float(jnp.abs(got - ref).max() / jnp.abs(ref).max())
        err[label] = max(err[label], e)

    for t in times:
        t = jnp.asarray(t)
        R, dR = rotor(t), Rotor(d(lambda s: rotor(s).coeffs, t))
        dR_rev = d(lambda s: rotor(s).reverse().coeffs, t)
        rel("eq. 34", -(R.reverse() * dR * R.reverse()).coeffs, dR_rev)
        Mt, dM = jax.jvp(lambda s: jnp.stack([(rotor(s) * Vector(jnp.eye(3)[k]) * rotor(
            s).reverse()).full().coeffs[1:4] for k in range(3)], -1), (t,), (1.0,))
        W = dM @ Mt.T
        w_matrix = Bivector(jnp.stack([W[2, 1], W[0, 2], W[1, 0]]))
        for w in (omega(t), w_matrix):
            rel("eq. 36", (-0.5 * (w * R)).coeffs, dR.coeffs)
        y, dy, ddy = point(t), d(point, t), d(lambda s: d(point, s), t)
        w, dw = omega(t), Bivector(d(lambda s: omega(s).coeffs, t))
        rel("eqs. 38–39", ga.point_velocity(y, com(t), w, d(com, t)), dy)
        rel("§2.3.1 (acceleration)",
            ga.point_acceleration(y, com(t), w, dw, d(lambda s: d(com, s), t)), ddy)
    what = f"R = exp(B(t)), t ∈ {{{', '.join(f'{s:g}' for s in times)}}}, relative, vs autodiff"
    check("Lasenby", "eq. 34", f"Ṙ† = −R†ṘR† ({what} of R̃(t))", "ga geometric product, reverse",
          "closed form", err["eq. 34"], 1e-12)
    check("Lasenby", "eq. 36", f"Ṙ = −½Ω_S R, Ω_S from −2ṘR̃ and from Ṁ Mᵀ ({what} of R(t))",
          "ga.spatial_angular_velocity", "closed form", err["eq. 36"], 1e-12)
    check("Lasenby", "eqs. 38–39", f"y = R x R̃ + d: ẏ = (y − d)·Ω_S + ḋ ({what} of y(t))",
          "ga.point_velocity", "closed form", err["eqs. 38–39"], 1e-12)
    check("Lasenby", "§2.3.1 (acceleration)", "ÿ = (y − d)·Ω̇_S + [(y − d)·Ω_S]·Ω_S + d̈ "
          f"({what} of y(t) twice)", "ga.point_acceleration", "closed form",
          err["§2.3.1 (acceleration)"], 1e-12)
    return err


def angular_momentum_claims(n_points: int = 9, seed: int = 12) -> dict:
    """§2.3: eq. 40, the inertia operator 𝓘(B) = Σ m x∧(x·B) of a cloud of point masses by
    geometric products, against ``ga.apply_inertia`` with the inertia tensor of the same
    cloud; eq. 41, τ = L̇ for L = R𝓘(Ω_B)R̃ (body rotating about its centre of mass), with
    ``ga.inertial_torque`` against autodiff of L(t) along a rotor path (Ω_B = −2R̃Ṙ). O(1)
    values: 1e-12."""
    from lietorch_cartan.ga import (Bivector, Vector, apply_inertia, body_angular_velocity,
                                    exp, inertial_torque)
    from lietorch_cartan.ga import Rotor

    rng = np.random.default_rng(seed)
    x, m = rng.normal(size=(n_points, 3)), rng.uniform(0.2, 1.0, n_points)
    J = np.einsum("k,kij->ij", m, np.einsum("ki,ki->k", x, x)[:, None, None] * np.eye(3)
                  - x[:, :, None] * x[:, None, :])
    B = Bivector(jnp.asarray(rng.normal(size=3)))
    cloud = sum(float(mk) * (Vector(jnp.asarray(xk)) ^ (Vector(jnp.asarray(xk)) | B)).coeffs
                for mk, xk in zip(m, x))
    err = {"eq. 40": float(jnp.abs(cloud - apply_inertia(jnp.asarray(J), B).coeffs).max())}
    c = jnp.asarray(rng.normal(size=(3, 3)))
    path = lambda t: c[0] + c[1] * t + c[2] * jnp.sin(2 * t)  # noqa: E731
    rotor = lambda t: exp(Bivector(path(t)))  # noqa: E731

    def omega_b(t):
        R, dR = jax.jvp(lambda s: rotor(s).coeffs, (t,), (1.0,))
        return body_angular_velocity(Rotor(R), Rotor(dR)).coeffs

    def momentum(t):
        return rotor(t).apply(apply_inertia(jnp.asarray(J), Bivector(omega_b(t)))).coeffs

    t = jnp.asarray(0.3)
    dL = jax.jvp(momentum, (t,), (1.0,))[1]
    tau = inertial_torque(rotor(t), jnp.asarray(J), Bivector(omega_b(t)),
                          Bivector(jax.jvp(omega_b, (t,), (1.0,))[1])).coeffs
    err["eq. 41"] = float(jnp.abs(tau - dL).max() / jnp.abs(dL).max())
    check("Lasenby", "eq. 40", f"𝓘(B) = Σ m x∧(x·B) ({n_points} point masses, geometric "
          "products) = the inertia tensor's action", "ga.apply_inertia", "closed form",
          err["eq. 40"], 1e-12)
    check("Lasenby", "eq. 41", "τ = R[𝓘(Ω̇_B) + 𝓘(Ω_B)×Ω_B]R̃ = L̇, L = R𝓘(Ω_B)R̃ (autodiff along "
          "a rotor path; relative)", "ga.inertial_torque", "closed form", err["eq. 41"], 1e-12)
    return err


def frames_noise_bound(n: int = 500, seed: int = 6) -> dict[str, float]:
    """Why the error grows with noise as the table shows: with fₖ = R eₖ + nₖ the linear map
    M = Σ fₖ(eᵏ)ᵀ that both methods read is R + δM, δM = Σ nₖ(eᵏ)ᵀ, ‖δM‖_F ≤ ‖N‖_F‖E⁻¹‖₂
    (E: rows eₖ). To first order the least-squares rotor (the polar factor of M) errs by
    |axial((A − Aᵀ)/2)| ≤ ‖A‖_F/√2, A = RᵀδM; eq. 20's robust form normalises one column of
    C = 4rrᵀ + δC whose entries are sums of at most three ±δMᵢⱼ (|δc| ≤ √3‖δM‖_F) and whose
    chosen |4rₘ| ≥ 2: error ≤ √3‖δM‖_F. The growth is linear in σ, amplified by ‖E⁻¹‖₂:
    random non-orthogonal frames have heavy-tailed condition numbers, so the max over 500
    draws is dominated by the worst-conditioned frame (and eq. 20 keeps the symmetric part
    of δM that the polar factor discards). Checked as max error/(‖N‖_F‖E⁻¹‖₂) over the
    first-order regime (‖N‖_F‖E⁻¹‖₂ ≤ 1e-3), against 1/√2 and √3 (5 % for second order)."""
    from scipy.spatial.transform import Rotation

    from lietorch_cartan.ga import Rotor, rotor_from_frames
    from lietorch_cartan.mocap import rotation_error

    rng = np.random.default_rng(seed)
    r = Rotation.random(n, random_state=seed)
    truth = Rotor.from_quaternion(r.as_quat(scalar_first=True))
    e = rng.normal(size=(n, 3, 3))
    f = np.stack([r.apply(e[:, k]) for k in range(3)], 1)
    inv_norm = np.linalg.norm(np.linalg.inv(e), ord=2, axis=(-2, -1))
    solve = {m: jax.jit(lambda e, f, m=m: rotor_from_frames(e, f, m).coeffs)
             for m in ("eq20", "least_squares")}
    ratio = {m: 0.0 for m in solve}
    for sigma in (1e-8, 1e-6, 1e-4):
        N = sigma * rng.normal(size=f.shape)
        b = np.linalg.norm(N, axis=(-2, -1)) * inv_norm
        ok = b <= 1e-3
        for m, fn in solve.items():
            err = np.asarray(rotation_error(Rotor(fn(e, f + N)), truth))
            ratio[m] = max(ratio[m], float((err[ok] / b[ok]).max()))
    out = {"least squares: error/(‖N‖‖E⁻¹‖)": ratio["least_squares"],
           "eq20: error/(‖N‖‖E⁻¹‖)": ratio["eq20"],
           "median ‖E⁻¹‖₂": float(np.median(inv_norm)), "max ‖E⁻¹‖₂": float(inv_norm.max())}
    check("Lasenby", "eq. 20 (noise)", "least squares: rotation error ≤ ‖N‖_F‖E⁻¹‖₂/√2 "
          "(first order; error growth ∝ σ‖E⁻¹‖₂), ratio to the bound", "ga.rotor_from_frames",
          "closed form", ratio["least_squares"] * np.sqrt(2), 1.05)
    check("Lasenby", "eq. 20 (noise)", "robust eq. 20: rotation error ≤ √3‖N‖_F‖E⁻¹‖₂ (first "
          "order), ratio to the bound", "ga.rotor_from_frames", "closed form",
          ratio["eq20"] / np.sqrt(3), 1.05)
    return out


# ---- Savitzky–Golay bias without noise ---------------------------------------------------

def savgol_gain_error(window: int, polyorder: int, deriv: int, frequency, dt: float):
    """|H(ω)/(iω)ᵈ − 1|: the relative error of the interior Savitzky–Golay d-th derivative of
    a sinusoid of the given frequency (Hz) sampled at dt, the filter's bias."""
    from lietorch_cartan.mocap import savgol_weights

    j = np.arange(window) - window // 2
    w = 2 * np.pi * np.asarray(frequency, float)
    c = np.asarray(savgol_weights(window, polyorder, deriv)[0])
    H = np.sum(c * np.exp(1j * w[..., None] * j * dt), -1) / dt**deriv
    return np.abs(H / (1j * w) ** deriv - 1)


def savgol_bias_claims(rows, dt: float, polyorder: int = 3) -> list[list[str]]:
    """The zero-noise rows of the marker study: (label, window, torque error). Without noise
    the error is the filter's bias: the torques are dominated by the accelerations, whose
    Savitzky–Golay estimate of each spectral component is off by the gain error g₂(f) of the
    second-derivative filter, increasing with f ∝ (window·f·dt)² at low f; the motion's
    frequencies are 0.5–2.3 Hz. Claim: g₂(0.5 Hz) ≤ error ≤ 1.5 g₂(2.3 Hz) (1.5: the
    velocity products and the geometry, nonlinear in the estimates)."""
    from lietorch_cartan.mocap.synthetic import LegMotion

    freqs = LegMotion.default().frequency
    f_lo, f_hi = freqs[freqs > 0].min(), freqs.max()
    out = []
    for label, window, err in rows:
        lo, hi = (float(savgol_gain_error(window, polyorder, 2, f, dt)) for f in (f_lo, f_hi))
        check("Lasenby", "§3 (Savitzky–Golay bias)", f"{label}, no noise: torque error "
              f"{err:.2e} within [g₂({f_lo:g} Hz), 1.5 g₂({f_hi:g} Hz)] = [{lo:.1e}, "
              f"{1.5 * hi:.1e}] (bias of the second derivative; reported: max(g₂(f_lo)/err, "
              "err/1.5g₂(f_hi)))", "mocap.savgol_filter", "closed form",
              max(lo / err, err / (1.5 * hi)), 1.0)
        out.append([label, f"{err:.2e}", f"{lo:.1e}", f"{hi:.1e}"])
    return out


# ---- eqs. 53–54: the external force and moment on the system -----------------------------

def _body_rates(data):
    """World-frame ω and ω̇ of the four bodies at every sample (MuJoCo, same states)."""
    import mujoco

    from lietorch_cartan.mocap.synthetic import leg_mjcf

    m = mujoco.MjModel.from_xml_string(leg_mjcf(data.hip))
    d = mujoco.MjData(m)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
           for n in ("platform", "thigh", "shank", "foot")]
    w, dw, res = np.zeros((len(data.t), 4, 3)), np.zeros((len(data.t), 4, 3)), np.zeros(6)
    for k in range(len(data.t)):
        d.qpos[:], d.qvel[:], d.qacc[:] = data.q[k], data.v[k], data.a[k]
        mujoco.mj_inverse(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        for b, i in enumerate(ids):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, i, res, 0)
            w[k, b] = res[:3]
            mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, i, res, 0)
            dw[k, b] = res[:3]
    return w, dw


def _exact_links(data):
    """Per body (platform, thigh, shank, foot) the link record of ``mocap.link_dynamics`` from
    MuJoCo's exact states: CoM, CoM acceleration and the inertial torque by eq. 41 with
    MuJoCo's ω, ω̇."""
    from types import SimpleNamespace

    from lietorch_cartan.ga import Bivector, Rotor
    from lietorch_cartan.ga.rigid_body import inertial_torque

    w, dw = _body_rates(data)
    links = []
    for b in range(len(data.mass)):
        R = Rotor.from_quaternion(jnp.asarray(data.rotation[:, b]))
        body = lambda x: R.reverse().apply(Bivector(jnp.asarray(x)))  # noqa: E731
        tau = inertial_torque(R, jnp.asarray(data.inertia[b]), body(w[:, b]), body(dw[:, b]))
        links.append(SimpleNamespace(com=jnp.asarray(data.com[:, b]),
                                     com_acc=jnp.asarray(data.com_acc[:, b]),
                                     force=jnp.asarray(data.mass[b] * data.com_acc[:, b]),
                                     torque=tau))
    return links


def chain_claims(data, links=None) -> dict[str, float]:
    """Eq. 50, F(l) − F(l+1) + m(l)g = m(l)ÿ(l) (F(l) the force of the parent on link l), and
    its torque analogue, by ``mocap.chain_wrenches`` from the foot up (no end load) on
    MuJoCo's exact accelerations and torques (``_exact_links``), against MuJoCo's joint
    forces and moments (``cfrc_int``: the parent's wrench on each link); eq. 51, its sum
    F(1) = F(L+1) + Σ m(l)ÿ(l) − Σ m(l)g, by ``mocap.external_wrench`` over the chain's links
    (F(L+1) = 0) against MuJoCo's force of the platform on the thigh. Relative to the largest
    |F|, |N| (float64 on both sides, a few hundred operations per sample: 1e-12)."""
    from lietorch_cartan.mocap import chain_wrenches, external_wrench

    links = _exact_links(data) if links is None else links
    joints = jnp.asarray(np.swapaxes(data.joint_anchor[:, 1:], 0, 1))
    F, N = (np.swapaxes(np.asarray(x), 0, 1) for x in chain_wrenches(
        links[1:], joints, links[-1].com, data.mass[1:], data.gravity))
    F_mj, N_mj = data.force[:, 1:], data.moment[:, 1:]
    sum_force, _ = external_wrench(links[1:], data.mass[1:], data.gravity, jnp.zeros(3))
    out = {"eq. 50 (forces)": float(np.abs(F - F_mj).max() / np.abs(F_mj).max()),
           "eq. 50 (moments)": float(np.abs(N - N_mj).max() / np.abs(N_mj).max()),
           "eq. 51": float(np.abs(np.asarray(sum_force) - F_mj[:, 0]).max()
                           / np.abs(F_mj[:, 0]).max())}
    where = "mocap.chain_wrenches"
    check("Lasenby", "eq. 50", "leg (thigh, shank, foot) from the foot up: F(l) = F(l+1) + "
          "m(l)(ÿ(l) − g) = MuJoCo's force of the parent on each link (relative)", where,
          "peer", out["eq. 50 (forces)"], 1e-12)
    check("Lasenby", "eq. 50 (torques)", "its torque analogue N(l) = N(l+1) + τ(l) + (y − t(l))"
          " × F(l) + (t(l+1) − y) × F(l+1) = MuJoCo's moment of the parent about each joint "
          "(relative)", where, "peer", out["eq. 50 (moments)"], 1e-12)
    check("Lasenby", "eq. 51", "F(1) = F(L+1) + Σ m(l)ÿ(l) − Σ m(l)g (F(L+1) = 0) = MuJoCo's "
          "force of the platform on the thigh (relative)", "mocap.external_wrench", "peer",
          out["eq. 51"], 1e-12)
    return out


def eq56_claims(times=(0.0, 0.35, 1.1), seed: int = 13) -> dict[str, float]:
    """Eq. 56 (with eq. 55's c̈) as ``mocap.link_dynamics`` evaluates it: F = m(c̈ + ẗ),
    Ω_B = R̃_TΩ_SR_T, τ = R_T[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃_T, from B, Ḃ, B̈ and t, ẗ of an analytic
    motion (B(t) generic, not small; the derivatives by autodiff), against m × the second
    derivative of the CoM's world position t + R_T c R̃_T and the rate of the world angular
    momentum L = R_T𝓘(Ω_B)R̃_T (Ω_B = −2R̃Ṙ), both by autodiff of the rotor path. Relative to
    the largest entry; O(1)–O(100) values, a few dozen flops: 1e-12 (as for eqs. 38–41)."""
    from lietorch_cartan.ga import (Bivector, Rotor, Vector, apply_inertia,
                                    body_angular_velocity, exp)
    from lietorch_cartan.mocap import link_dynamics

    rng = np.random.default_rng(seed)
    c = jnp.asarray(rng.normal(size=(6, 3)))
    com_local = jnp.asarray(rng.normal(size=3))
    A = rng.normal(size=(3, 3))
    inertia = jnp.asarray(A @ A.T + np.eye(3))
    mass = 1.7
    B_of = lambda t: c[0] + c[1] * t + c[2] * jnp.sin(2 * t)  # noqa: E731
    t_of = lambda t: c[3] * t + c[4] * t * t + c[5] * jnp.cos(t)  # noqa: E731
    d = lambda f, t: jax.jvp(f, (t,), (jnp.ones_like(t),))[1]  # noqa: E731
    rotor = lambda t: exp(Bivector(B_of(t)))  # noqa: E731
    com = lambda t: t_of(t) + rotor(t).apply(Vector(com_local)).coeffs  # noqa: E731

    def omega_b(t):
        R, dR = jax.jvp(lambda s: rotor(s).coeffs, (t,), (jnp.ones_like(t),))
        return body_angular_velocity(Rotor(R), Rotor(dR)).coeffs

    def momentum(t):
        return rotor(t).apply(apply_inertia(inertia, Bivector(omega_b(t)))).coeffs

    @jax.jit
    def routes(ts):
        jet = lambda f, k: jax.vmap(  # noqa: E731
            [f, lambda s: d(f, s), lambda s: d(lambda u: d(f, u), s)][k])(ts)
        lk = link_dynamics(Bivector(jet(B_of, 0)), Bivector(jet(B_of, 1)),
                           Bivector(jet(B_of, 2)), jet(t_of, 0), jet(t_of, 2), com_local, mass,
                           inertia)
        return (lk.force, lk.torque.coeffs, mass * jet(com, 2),
                jax.vmap(lambda s: d(momentum, s))(ts))

    force, torque, force_ref, torque_ref = routes(jnp.asarray(times))
    rel = lambda a, b: float(jnp.abs(a - b).max() / jnp.abs(b).max())  # noqa: E731
    out = {"eq. 56: F = m(c̈ + ẗ)": rel(force, force_ref),
           "eq. 56: τ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃": rel(torque, torque_ref)}
    where = "mocap.link_dynamics"
    check("Lasenby", "eq. 56 (force)", "F = m(c̈ + ẗ), c̈ by eq. 55 = m × the CoM's acceleration "
          "(autodiff of t + R c R̃ along an analytic rotor path; relative)", where, "closed form",
          out["eq. 56: F = m(c̈ + ẗ)"], 1e-12)
    check("Lasenby", "eq. 56 (torque)", "Ω_B = R̃Ω_SR, τ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃ = L̇, "
          "L = R𝓘(Ω_B)R̃ (autodiff; relative)", where, "closed form",
          out["eq. 56: τ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃"], 1e-12)
    return out


def eq53_54_errata(data, links=None) -> str:
    """Eq. 53 (external force) and eq. 54 (external torque) as printed and corrected, on
    MuJoCo's exact accelerations, angular velocities and accelerations, against MuJoCo's
    wrench of the world on the platform (the only external load on the system): relative to
    its max, float64 (tolerance 1e-9). Printed eq. 53 (for the external force on the
    system): Σ_chains m(ÿ − g) + m_b ÿ_b (the central body's weight missing); printed eq. 54,
    read most favourably (either sign of τ_b): the sum of the bodies' inertial torques about
    their own centres of mass, without the moments of the forces. Corrected (Newton and
    Euler for the whole system, ``external_wrench``): Σ m(ÿ − g) and Σ [τ + (y − p) × m(ÿ −
    g)] about the point p."""
    from lietorch_cartan.mocap import external_wrench

    links = _exact_links(data) if links is None else links
    point = jnp.asarray(data.joint_anchor[:, 0])
    force, moment = (np.asarray(x) for x in external_wrench(links, data.mass, data.gravity,
                                                            point))
    F_world, N_world = data.force[:, 0], data.moment[:, 0]
    sF, sN = np.abs(F_world).max(), np.abs(N_world).max()
    g = data.gravity
    chain_F = sum(data.mass[b] * (data.com_acc[:, b] - g) for b in range(1, 4))
    printed53 = np.abs(chain_F + data.mass[0] * data.com_acc[:, 0] - F_world).max() / sF
    taus = [np.asarray(link.torque.coeffs) for link in links]
    printed54 = min(np.abs(sum(taus[1:]) + s * taus[0] - N_world).max() / sN for s in (1, -1))
    erratum("Lasenby", "eq. 53", "Σ F(L+1) = Σ m g − Σ m ÿ − m_b ÿ_b",
            "Σ (external forces) = Σ_all bodies m(ÿ − g) (the central body's weight m_b g too)",
            "external force on the system against MuJoCo's force of the world on the platform "
            "(relative)", "mocap.external_wrench", printed53,
            np.abs(force - F_world).max() / sF, 1e-9)
    erratum("Lasenby", "eq. 54", "Σ T(L+1) = Σ τ(l) − τ_b (inertial torques only)",
            "Σ (external moments about p) = Σ_all bodies [τ + (y − p) × m(ÿ − g)]",
            "external moment about the platform's joint point against MuJoCo's moment of the "
            "world on the platform (relative; exact ω, ω̇ from MuJoCo, τ by eq. 41)",
            "mocap.external_wrench, ga.rigid_body.inertial_torque", printed54,
            np.abs(moment - N_world).max() / sN, 1e-9)
    return (f"eq. 53 printed off by {printed53:.1e} (relative), corrected "
            f"{np.abs(force - F_world).max() / sF:.1e}; eq. 54 printed off by {printed54:.1e}, "
            f"corrected {np.abs(moment - N_world).max() / sN:.1e}.")


# ---- an analogue of Figs. 5–6: recovered vs true joint trajectories over time ------------

def _hip_rotvec(quat):
    """Rotation vectors (T, 3) of hip quaternions (T, 4) wxyz."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(quat), scalar_first=True).as_rotvec()


def gait_study(out_dir: pathlib.Path, duration: float = 2.0, sigma: float = 0.0005) -> str:
    """Synthetic markers of the ball-hip leg (MuJoCo) → link rotors (eq. 48) → joint states
    of the tree model loaded from the same MJCF (``mocap.joint_states``) → ``dynamics.rnea``,
    over time, without noise (Savitzky–Golay window 9, degree 4) and with σ = 0.5 mm marker
    noise (window 31, degree 4; central differences for comparison), against MuJoCo's qpos,
    qvel and qfrc_inverse: the analogue of the notes' Figs. 5–6 (there: a real gait, no
    ground truth). Claims: without noise the relative RMS errors of v, a and τ are the
    filter's bias, ≤ 1.5 × its gain error at the motion's highest frequency (2.3 Hz; 1.5
    for the nonlinearity of τ in q, v, a); with noise the filter cuts the central-difference
    torque error by ≥ 10× (statistics)."""
    import matplotlib.pyplot as plt

    from lietorch_cartan import dynamics
    from lietorch_cartan.mocap import (add_marker_noise, fit_link_motion, joint_states,
                                       leg_marker_chain, simulate_leg)
    from lietorch_cartan.mocap.synthetic import LegMotion, leg_mjcf
    from lietorch_cartan.models import from_mjcf

    data = simulate_leg(duration, 100.0, hip="ball")
    model, chain = from_mjcf(leg_mjcf("ball")), leg_marker_chain(data)
    dt = float(data.t[1] - data.t[0])
    gravity = jnp.asarray(data.gravity)

    from lietorch_cartan.ga import Rotor

    filters = (("savgol", 9, 4), ("savgol", 31, 4), ("central", 3, 2))

    @jax.jit
    def states(markers):
        fits = [fit_link_motion(mk, off) for mk, off in zip(markers, chain.marker_offsets)]
        R = Rotor(jnp.stack([f[0].coeffs for f in fits]))
        t = jnp.stack([f[1] for f in fits])
        return [joint_states(model, R, t, dt, *f) for f in filters]

    torques = jax.jit(jax.vmap(lambda q, v, a: dynamics.rnea(model, q, v, a, gravity=gravity)))

    def recover(markers):
        S = states(tuple(jnp.asarray(m) for m in markers))
        tau = np.asarray(torques(*(jnp.concatenate([getattr(s, k) for s in S]) for k in "qva")))
        return [(np.asarray(s.q), np.asarray(s.v), np.asarray(s.a), tau_k)
                for s, tau_k in zip(S, np.split(tau, len(S)))]

    clean = recover(data.markers)
    noisy = recover(add_marker_noise(data.markers, sigma, seed=4))
    rel = lambda x, ref, s: float(np.sqrt(np.mean((x[s] - ref[s]) ** 2)  # noqa: E731
                                          / np.mean(ref[s] ** 2)))
    f_max = LegMotion.default().frequency.max()
    bias = max(float(savgol_gain_error(9, 4, d, f_max, dt)) for d in (1, 2))
    s9, s31 = slice(4, -4), slice(15, -15)
    _, v9, a9, tau9 = clean[0]
    errs = {"no noise, SG 9: v": rel(v9, data.v, s9), "no noise, SG 9: a": rel(a9, data.a, s9),
            "no noise, SG 9: τ": rel(tau9, data.joint_torque, s9),
            "0.5 mm, SG 31: τ": rel(noisy[1][3], data.joint_torque, s31),
            "0.5 mm, central: τ": rel(noisy[2][3], data.joint_torque, s31)}
    where = "mocap.joint_states, dynamics.rnea"
    check("Lasenby", "Figs. 5–6 (synthetic)", "no noise: relative RMS of v, a, τ recovered "
          f"from markers ≤ 1.5 × the SG(9, 4) gain error at {f_max:g} Hz ({bias:.1e})", where,
          "closed form", max(errs[k] for k in list(errs)[:3]) / (1.5 * bias), 1.0)
    check("Lasenby", "Figs. 5–6 (synthetic)", f"σ = {1000 * sigma:g} mm: SG(31, 4) cuts the "
          "central-difference torque error by ≥ 10×", where, "statistics",
          errs["0.5 mm, central: τ"] / errs["0.5 mm, SG 31: τ"], 10.0, bound="lower")
    # the figure: hip (y: flexion, thigh frame), knee, ankle
    t = data.t
    truth = {"angle (rad)": (_hip_rotvec(data.q[:, 1:5])[:, 1], data.q[:, 5], data.q[:, 6]),
             "velocity (rad/s)": (data.v[:, 2], data.v[:, 4], data.v[:, 5]),
             "torque (N·m)": (data.joint_torque[:, 2], data.joint_torque[:, 4],
                              data.joint_torque[:, 5])}

    def series(r):
        q, v, _, tau = r
        return {"angle (rad)": (_hip_rotvec(q[:, 1:5])[:, 1], q[:, 5], q[:, 6]),
                "velocity (rad/s)": (v[:, 2], v[:, 4], v[:, 5]),
                "torque (N·m)": (tau[:, 2], tau[:, 4], tau[:, 5])}

    lines = (("MuJoCo (truth)", truth, dict(color="k", lw=2.2)),
             ("markers, no noise, SG(9, 4)", series(clean[0]), dict(color="tab:blue", ls="--")),
             (f"markers, σ = {1000 * sigma:g} mm, SG(31, 4)", series(noisy[1]),
              dict(color="tab:orange", lw=1.0)))
    fig, axes = plt.subplots(4, 3, figsize=(11, 9.5), sharex=True)
    joints = ("hip (y)", "knee", "ankle")
    for i, quantity in enumerate(truth):
        for j, joint in enumerate(joints):
            ax = axes[i, j]
            for label, values, style in lines:
                ax.plot(t[s31], values[quantity][j][s31], label=label, **style)
            ax.set_title(f"{joint}: {quantity.split(' ')[0]}", fontsize=9)
            ax.set_ylabel(quantity)
            ax.legend(fontsize=6)
    for j, joint in enumerate(joints):  # the torque errors, which the overlays hide
        ax = axes[3, j]
        for label, values, style in lines[1:]:
            ax.plot(t[s31], values["torque (N·m)"][j][s31] - truth["torque (N·m)"][j][s31],
                    label=label, **style)
        ax.set_title(f"{joint}: torque error (recovered − truth)", fontsize=9)
        ax.set_ylabel("torque error (N·m)")
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out_dir / "lasenby_gait.png", dpi=110)
    plt.close(fig)
    return ("Analogue of the notes' Figs. 5–6 with ground truth: the ball-hip leg "
            f"({duration:g} s at 100 Hz, MuJoCo), its markers fitted per link (eq. 48), the "
            "joint states of the tree model loaded from the same MJCF (`mocap.joint_states`: "
            "hip quaternion, ω and ω̇ from one Savitzky–Golay pass) and the joint torques by "
            "`dynamics.rnea`, against MuJoCo's qpos, qvel and qfrc_inverse (the notes had no "
            "ground truth, only a measured bridge force). Hip: the y components (the "
            "flexion axis) of its rotation vector, of ω and of the torque in the thigh frame. "
            "Relative RMS errors over the interior samples:\n\n"
            + _table(["case", "relative RMS error"], [[k, f"{v:.2e}"] for k, v in errs.items()])
            + "\n\n![recovered vs true joint trajectories](lasenby_gait.png)")


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    out_dir = pathlib.Path(out_dir)
    parts = []
    progress("rotors and forward kinematics")
    fk = rotation_and_linkage_claims()
    parts.append("### Rotors, rotated axes and forward kinematics (§1.2–1.4, eqs. 1–7, "
                 "11–15)\n\nThe toolkit's rotors, rotor products and the linkage functions "
                 "against right-handed rotation matrices (Rodrigues, scipy) about the rotated "
                 "axes, 200 random cases each. The sign in eq. 15's ψ̃ = ψ ± π/2 is lost in "
                 "the printed text; the numbers fix it as +π/2 (−π/2 misses the foot).\n\n"
                 + _table(["claim", "max error"], [[k, f"{v:.1e}"] for k, v in fk.items()]))
    progress("geometric IK")
    parts.append("### Insect-leg IK: geometric vs arctan\n\n" + ik_study())
    conv = conventional_ik_claims()
    parts.append("The conventional IK (eqs. 16–19) checked on its own terms: eqs. 17–19 against "
                 "the knee-to-foot vector in the coxa frame; eq. 16 with atan2 against the "
                 "generating angles on its range (the knee on the foot's side of the coxa axis, "
                 f"the foot ahead of the knee: {conv[_IN_RANGE]:.0%} of the configurations); outside it there is no branch for the truth: "
                 + ", ".join(f"{k}: {v:.2g}" for k, v in conv.items()) + ".")
    eq30_erratum()
    progress("rotor from frames")
    parts.append("### Rotors from frames\n\n" + frames_study(out_dir))
    rec = eq21_claims()
    parts.append("Eq. 21's reciprocal vectors (`ga.reciprocal_frame`) against the rows of the "
                 "inverse-transpose of the frame matrix, 200 random frames: "
                 + ", ".join(f"{k}: {v:.1e}" for k, v in rec.items()) + ".")
    near_pi, _ = eq20_near_pi()
    parts.append("### Eq. 20 as printed, corrected and robust, approaching π\n\n"
                 "Exact frames (20 random axes and frames per angle), max rotation error (rad). "
                 "The printed 1 + eᵏfₖ is ∝ R̃, the reverse rotation: off by 2 min(θ, π − θ), "
                 "small here only because a rotation by π is its own inverse. "
                 "The corrected sum 1 + fₖeᵏ = 4⟨R⟩₀R is exact in exact arithmetic but its "
                 "relative rounding error is ε₆₄/⟨R⟩₀, ⟨R⟩₀ = cos(θ/2) → 0: it breaks down at "
                 "π. `rotor_from_frames` normalises the largest of the four candidate sums "
                 "(★) and is exact at every angle.\n\n" + near_pi)
    progress("angular velocity from rotors")
    w = angular_velocity_claims()
    parts.append("### Angular velocity and acceleration from rotors (§2.3–2.4, eqs. 33, "
                 "35, 43–47)\n\n"
                 "Against the rotation-matrix route (Ṙ_M R_Mᵀ by autodiff), |B| from 0 to 3: "
                 + ", ".join(f"{k}: {v:.1e}" for k, v in w.items()) + ".")
    dr = rotor_derivative_claims()
    parts.append("### Rotor and point derivatives (§2.3, eqs. 34, 36, 38–39)\n\nAgainst "
                 "forward-mode autodiff of R = exp(B(t)) and y = R x R̃ + d, relative errors: "
                 + ", ".join(f"{k}: {v:.1e}" for k, v in dr.items()) + ".")
    am = angular_momentum_claims() | eq56_claims()
    parts.append("### Angular momentum and torque (§2.3, eqs. 40–41; §3.2, eq. 56)\n\n𝓘 of a "
                 "point-mass cloud by geometric products against the inertia tensor; τ against "
                 "L̇ by autodiff; `mocap.link_dynamics` (eq. 56 with eq. 55's c̈) on an analytic "
                 "motion against m × the CoM's acceleration and L̇ by autodiff: " + ", ".join(f"{k}: {v:.1e}" for k, v in am.items()) + ".")
    progress("Savitzky–Golay")
    parts.append("### Savitzky–Golay filter\n\n" + savgol_study())
    progress("inverse dynamics from markers")
    parts.append("### Inverse dynamics from markers\n\n" + mocap_study(out_dir))
    progress("joint trajectories (Figs. 5–6)")
    parts.append("### Joint trajectories from markers over time (Figs. 5–6)\n\n"
                 + gait_study(out_dir))
    progress("EKF tracking")
    parts.append("### EKF tracking through gimbal lock\n\n" + ekf_study(out_dir))
    return "\n\n".join(parts)
