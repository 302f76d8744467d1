"""Reproduction of Lasenby, Gamage, Ringer & Doran: rotor IK, rotors from frames, marker-based
inverse dynamics and EKF tracking (small defaults; see tests/test_ik.py, test_mocap.py)."""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .claims import check, erratum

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
    rows, curves = [], {m: [] for m in solve}
    exact = {}
    for s in sigmas:
        noisy = f + s * rng.normal(size=f.shape)
        row = [f"{s:g}"]
        for m, fn in solve.items():
            err = np.asarray(rotation_error(Rotor(fn(e, noisy)), truth))
            curves[m].append(np.median(err))
            if s == 0.0:
                exact[m] = err.max()
            row += [f"{np.median(err):.2e}", f"{err.max():.2e}"]
        rows.append(row)
    for m, err in exact.items():  # half the rotations within 1e-6 of π: the robust forms
        check("Lasenby", "eq. 20 (robust form)", f"rotor_from_frames({m!r}) exact on exact "
              f"frames, {n} rotations, half near π", "ga.rotor_from_frames", "closed form",
              err, 1e-12)
    frame_errata(e[:50], r[:50])
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for m, ys in curves.items():  # σ = 0 (exact data) is in the table, not on the log axes
        ax.loglog(sigmas[1:], ys[1:], "o-", label=m)
    ax.set_xlabel("noise σ on fₖ (frames of random, non-orthogonal vectors)")
    ax.set_ylabel("median rotation error (rad)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_dir / "lasenby_frames_noise.png", dpi=120)
    plt.close(fig)
    return (f"Rotor from frames (eq. 20 with reciprocal frames), {n} random rotations, half of "
            "them within 1e-6 of π, on random non-orthogonal frames eₖ:\n\n"
            + _table(["σ", "eq20 median", "eq20 max", "least squares median",
                      "least squares max"], rows)
            + "\n\n![rotor from frames vs noise](lasenby_frames_noise.png)")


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
    rows, curves = [], {}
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
            + f"\n\nEq. 52 on MuJoCo's exact accelerations and forces: {eq52}")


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
            "at mid-sequence. RMS rotation error (rad) near the lock / away from it:\n\n"
            + _table(["miss (rad)", "rotor (error state on the group)", "bivector (notes' state)",
                      "Euler ZYX"], rows)
            + "\n\nPassing exactly through the lock is benign for the Euler filter (a smooth "
            "lift exists, pitch crosses π/2); a near miss forces yaw and roll to turn by about π "
            "within a few frames, which a constant-rate model cannot follow.\n\n"
            "![EKF error](lasenby_ekf.png)")


def run(out_dir: pathlib.Path, progress: Callable[[str], None]) -> str:
    out_dir = pathlib.Path(out_dir)
    parts = []
    progress("geometric IK")
    parts.append("### Insect-leg IK: geometric vs arctan\n\n" + ik_study())
    eq30_erratum()
    progress("rotor from frames")
    parts.append("### Rotors from frames\n\n" + frames_study(out_dir))
    progress("Savitzky–Golay")
    parts.append("### Savitzky–Golay filter\n\n" + savgol_study())
    progress("inverse dynamics from markers")
    parts.append("### Inverse dynamics from markers\n\n" + mocap_study(out_dir))
    progress("EKF tracking")
    parts.append("### EKF tracking through gimbal lock\n\n" + ekf_study(out_dir))
    return "\n\n".join(parts)
