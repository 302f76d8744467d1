"""Mutation tests of the report claims added for the open issue's missing results (Colón's
moving base, spatial arm, eq. 32 and quaternion numerics; Selig's point acceleration,
curvature and planar X ≠ 0; Lasenby's eqs. 20, 53–54, frame noise and Savitzky–Golay bias):
each check passes on the implementation and fails when the implementation it checks is
deliberately broken. Helpers from tests/test_claims.py."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from test_claims import _run, _verdicts

# ---- Colón ---------------------------------------------------------------------------------

def test_colon_moving_base_fails_when_the_recursion_assumes_an_inertial_base(monkeypatch):
    """Eqs. 2, 3, 11, 21 with Ξ(0) ≠ 0 and the library's recursion on a ball-jointed base
    pass; a recursion that drops the base's motion (Ξ(0) ≡ 0, as for a fixed base) fails the
    library claim while the matrix-route claims, independent of it, still pass."""
    from lietorch_cartan.reproduce import colon

    ledger = _run(colon.gauge_change_claims)
    assert all(c.passed for c in ledger.claims)
    original = colon.cartan_connections

    def inertial_base(model, q, qd, qdd, rep):
        still = lambda x: jnp.asarray(x).at[:3].set(0.0)  # noqa: E731 the ball's v, v̇
        return original(model, q, still(qd), still(qdd), rep)

    monkeypatch.setattr(colon, "cartan_connections", inertial_base)
    ledger = _run(colon.gauge_change_claims)
    assert _verdicts(ledger, "Prop. 1 / Thm. 1 (moving base)") == [False]
    assert all(_verdicts(ledger, "eq. 3 (Ξ(0) ≠ 0)") + _verdicts(ledger, "eq. 21 (Ξ(0) ≠ 0)"))


def test_colon_spatial_arm_fails_when_rnea_drops_the_inertia(monkeypatch):
    """The spatial arm's every-term, rnea, MuJoCo and eq. 31 claims pass; with the links'
    rotational inertia dropped inside rnea (the part Craig's point-mass example cannot
    see) the rnea claims fail, the MuJoCo one (independent of rnea) still passes."""
    import equinox as eqx

    from lietorch_cartan.reproduce import colon

    ledger = _run(colon.spatial_claims)
    assert all(c.passed for c in ledger.claims)
    original = colon.rnea

    def no_inertia(model, q, qd, qdd, **kw):
        return original(eqx.tree_at(lambda m: m.inertia, model, 0.0 * model.inertia), q, qd,
                        qdd, **kw)

    monkeypatch.setattr(colon, "rnea", no_inertia)
    ledger = _run(colon.spatial_claims)
    got = {c.statement: c.passed for c in ledger.claims if c.label.startswith("Thms. 1–3")}
    assert [v for k, v in got.items() if "rnea" in k] == [False, False]
    assert [v for k, v in got.items() if "MuJoCo" in k] == [True]


def test_colon_eq32_erratum_does_not_separate_for_a_principal_axis():
    """With I_xz ≠ 0 the printed simplification of eq. 32 fails and its σ̄₃ component holds
    (the erratum separates); with σ̄₃ a principal axis the printed form holds too, so the
    same erratum no longer separates (its check fails), as it must."""
    from lietorch_cartan.reproduce import colon

    ledger = _run(colon.eq32_claims)
    assert all(c.passed for c in ledger.claims) and all(e.passed for e in ledger.errata)
    diagonal = ((0.05, 0.0, 0.0), (0.0, 0.04, 0.0), (0.0, 0.0, 0.03))
    ledger = _run(colon.eq32_claims, inertia=diagonal)
    assert [e.passed for e in ledger.errata] == [False]
    assert _verdicts(ledger, "eq. 32 (brackets dropped)") == [False]


def test_colon_attitude_claims_record_the_outcome_either_way():
    """The quaternion-vs-matrix claims pass on the measured pattern (float64: ×16 accuracy,
    ×64 drift; float32: comparable) and fail if quaternions had been no more accurate in
    float64 or clearly worse in float32."""
    from lietorch_cartan.reproduce import colon

    def study(acc64, drift64, ratio32):
        one = np.ones(3)
        d64 = {"quaternion": (1e-9 * one, 1e-12 * one),
               "quaternion, renormalised": (1e-9 * one, 0 * one),
               "matrix": (acc64 * 1e-9 * one, drift64 * 1e-12 * one),
               "matrix, renormalised (polar)": (acc64 * 1e-9 * one, 0 * one)}
        d32 = {k: ((ratio32 if k.startswith("matrix") else 1.0) * 1e-6 * one, 1e-6 * one)
               for k in d64}
        return {"t": np.array([1.0, 2.0, 200.0]), "float64": d64, "float32": d32}

    assert all(c.passed for c in _run(colon.attitude_claims, study(18.0, 50.0, 0.8)).claims)
    ledger = _run(colon.attitude_claims, study(1.0, 1.0, 0.8))
    assert _verdicts(ledger, "abstract (quaternions, float64)") == [False, False]
    ledger = _run(colon.attitude_claims, study(18.0, 50.0, 5.0))
    assert _verdicts(ledger, "abstract (quaternions, float32)") == [False, False]


# ---- Selig ---------------------------------------------------------------------------------

def test_selig_point_acceleration_fails_with_the_fixed_axis_velocity(monkeypatch):
    """Eqs. 28–31 pass with S_d = dexp(S)Ṡ; with eq. 13's fixed-axis S_d = Ṡ (dexp ≡ I, the
    brackets of eq. 15 dropped) they fail."""
    from lietorch_cartan import algebra
    from lietorch_cartan.reproduce import selig

    assert all(c.passed for c in _run(selig.point_acceleration_claims).claims)
    monkeypatch.setattr(algebra, "dexp", lambda xi, name, order=None: jnp.eye(6))
    ledger = _run(selig.point_acceleration_claims)
    assert not any(_verdicts(ledger, "eq. 28") + _verdicts(ledger, "eq. 30")
                   + _verdicts(ledger, "eq. 31") + _verdicts(ledger, "eq. 29"))


def test_selig_curvature_fails_for_a_non_invariant_metric(monkeypatch):
    """Eqs. 24, 43, 49, 50 pass for Q_p; for Q_p plus a non-invariant symmetric term the
    Koszul connection is no longer ½[X, Y] and the curvature no longer ¼[[X, Y], W]."""
    from lietorch_cartan import algebra
    from lietorch_cartan.reproduce import selig

    assert all(c.passed for c in _run(selig.curvature_claims).claims)
    original = algebra.bi_invariant_metric
    bump = jnp.zeros((6, 6)).at[0, 0].set(0.3).at[4, 4].set(0.5)  # symmetric, not invariant
    monkeypatch.setattr(algebra, "bi_invariant_metric", lambda a, b: original(a, b) + bump)
    ledger = _run(selig.curvature_claims)
    assert not any(_verdicts(ledger, "eq. 24") + _verdicts(ledger, "eqs. 43, 50")
                   + _verdicts(ledger, "eq. 49"))
    assert _verdicts(ledger, "eq. 50 (so(3))") == [True]  # SO(3) does not use Q_p
    assert _verdicts(ledger, "eq. 45") == [True]  # any Koszul connection is torsion-free
    assert _verdicts(ledger, "eq. 39") == [False]  # ∇_X X = 0 needs an invariant metric


def test_selig_planar_x_nonzero_fails_for_a_wrong_coupling_sign(monkeypatch):
    """Eqs. 75–81 with φ ≠ 0 pass; with the Coriolis-like coupling 2θ̈₃θ̇₂ of eq. 80 given
    the wrong sign the integrated motion's G⁻¹V̈G is no longer X."""
    from lietorch_cartan.reproduce import selig

    assert all(c.passed for c in _run(selig.planar_claims).claims)
    original = selig.planar_rhs

    def flipped(t, y, X, theta3):
        dy = original(t, y, X, theta3)
        _, _, a3 = theta3(t)
        return dy + np.array([0.0, 0.0, 4 * a3 * y[4], 0.0, 0.0, 0.0])  # −2θ̈₃θ̇₂ → +2θ̈₃θ̇₂

    monkeypatch.setattr(selig, "planar_rhs", flipped)
    ledger = _run(selig.planar_claims)
    assert _verdicts(ledger, "eqs. 78–81") == [False]
    assert _verdicts(ledger, "eqs. 75–77") == [True]


# ---- Lasenby -------------------------------------------------------------------------------

def test_lasenby_eq20_near_pi_fails_for_the_plain_sum(monkeypatch):
    """rotor_from_frames is exact up to π; replaced by eq. 20's plain normalised sum
    (column 0 of (★) only) the robust-form claim fails near π."""
    import lietorch_cartan.ga as ga
    from lietorch_cartan.ga import Rotor, Vector, reciprocal_frame
    from lietorch_cartan.reproduce import lasenby

    assert all(c.passed for c in _run(lasenby.eq20_near_pi, n_axes=4).claims)

    def plain(e, f, method="eq20"):
        rec = reciprocal_frame(e)
        c = jnp.eye(4)[0] + sum((Vector(f[..., k, :]) * Vector(rec[..., k, :])).coeffs
                                for k in range(3))
        return Rotor(c / jnp.linalg.norm(c, axis=-1, keepdims=True))

    monkeypatch.setattr(ga, "rotor_from_frames", plain)
    assert _verdicts(_run(lasenby.eq20_near_pi, n_axes=4), "eq. 20 (robust form)") == [False]


def test_lasenby_frame_noise_bound_fails_with_an_error_floor(monkeypatch):
    """The first-order bounds error ≤ c‖N‖‖E⁻¹‖ hold for both methods; a rotor_from_frames
    with an error floor of 1e-7 rad independent of the data noise breaks them."""
    import lietorch_cartan.ga as ga
    from lietorch_cartan.ga import Rotor
    from lietorch_cartan.reproduce import lasenby

    assert all(c.passed for c in _run(lasenby.frames_noise_bound, n=100).claims)
    original = ga.rotor_from_frames
    tilt = Rotor(jnp.array([math.cos(5e-8), math.sin(5e-8), 0.0, 0.0]))

    def floored(e, f, method="eq20"):
        return tilt * original(e, f, method)

    monkeypatch.setattr(ga, "rotor_from_frames", floored)
    assert _verdicts(_run(lasenby.frames_noise_bound, n=100), "eq. 20 (noise)") == [False, False]


@pytest.mark.parametrize("scale, ok", [(1.0, True), (3.0, False), (0.01, False)])
def test_lasenby_savgol_bias_band(scale, ok):
    """The zero-noise torque error must lie in [g₂(f_lo), 1.5 g₂(f_hi)]: the measured
    errors (report defaults) pass; three times larger (a bias the filter cannot explain) or a
    hundred times smaller (a window that would not be smoothing) fail."""
    from lietorch_cartan.reproduce import lasenby

    rows = [("SG 11", 11, 3.35e-2 * scale), ("SG 21", 21, 0.119 * scale),
            ("SG 41", 41, 0.382 * scale)]
    assert [c.passed for c in _run(lasenby.savgol_bias_claims, rows, 0.01).claims] == [ok] * 3


def test_selig_frame_claims_fail_where_perturbed(monkeypatch):
    """§9–10 beyond the stationary instances pass; with a sign flipped in the printed eqs. 102
    and 112, the Cornu spiral's curvature scaled by 1.1 in the closed form and Bishop's k₂
    negated, exactly the claims on what was perturbed fail (the stationarity claims, which
    hold for any κ = us and any k₂ ∝ k₁, and the converse's lower bound still pass)."""
    from lietorch_cartan.curves import closed_form
    from lietorch_cartan.reproduce import selig

    assert all(c.passed for c in _run(selig.frame_claims).claims)
    eq102, eq112 = selig.printed_eq102, selig.printed_eq112
    fs, bishop = closed_form.frenet_serret_motion, closed_form.bishop_motion
    monkeypatch.setattr(selig, "printed_eq102", lambda k, t: eq102(k, t) * np.array(
        [[1, 1, -1, 1], [1, 1, 1, 1], [-1, 1, 1, 1], [1, 1, 1, 1]]))
    monkeypatch.setattr(selig, "printed_eq112", lambda a, b: eq112(a, b) * np.array(
        [[1, 1, 1, 1], [1, 1, -1, 1], [1, -1, 1, 1], [1, 1, 1, 1]]))
    monkeypatch.setattr(closed_form, "frenet_serret_motion", lambda s, kappa, tau, **kw: fs(
        s, tuple(1.1 * k for k in kappa), tau, **kw))
    monkeypatch.setattr(closed_form, "bishop_motion", lambda s, k1, k2, **kw: bishop(
        s, k1, tuple(-k for k in k2), **kw))
    ledger = _run(selig.frame_claims)
    assert _verdicts(ledger, "eq. 102") == [False]
    assert _verdicts(ledger, "eq. 112") == [False]
    assert _verdicts(ledger, "§9 (only if)") == [True]
    assert _verdicts(ledger, "§9 (Cornu spiral)") == [False, True]
    assert _verdicts(ledger, "§10 (w ≠ 0: sphere)") == [False]
    assert _verdicts(ledger, "§10 (w = 0)") == [True, False, True]


def test_lasenby_figs_5_6_fail_with_a_wrong_dynamics_model(monkeypatch, tmp_path):
    """The Figs. 5–6 analogue: torques recovered from markers match MuJoCo's within the
    filter's bias; with the inverse dynamics' gravity dropped they do not (the noise claim,
    a ratio of two recoveries through the same dynamics, is indifferent to it)."""
    from lietorch_cartan import dynamics
    from lietorch_cartan.reproduce import lasenby

    rnea = dynamics.rnea
    monkeypatch.setattr(dynamics, "rnea", lambda model, q, v, a, gravity, **kw: rnea(
        model, q, v, a, gravity=0.0 * gravity, **kw))
    ledger = _run(lasenby.gait_study, tmp_path)
    assert _verdicts(ledger, "Figs. 5–6 (synthetic)")[0] is False


def test_selig_lie_algebra_claims_fail_for_a_broken_bracket_and_adjoint(monkeypatch):
    """§2's checks pass; with a bracket that is not antisymmetric and an adjoint whose
    translation block has the wrong sign, the claims on them fail, and those on the
    exponential (eqs. 10–11, independent of both) still pass."""
    from lietorch_cartan import algebra
    from lietorch_cartan.groups import SE3
    from lietorch_cartan.reproduce import selig

    assert all(c.passed for c in _run(selig.lie_algebra_claims).claims)
    bracket, ad = algebra.bracket, SE3.ad
    monkeypatch.setattr(algebra, "bracket", lambda x, y, a: bracket(x, y, a) + 0.1 * x * y)
    flip = jnp.block([[jnp.ones((3, 3)), jnp.ones((3, 3))], [-jnp.ones((3, 3)), jnp.ones((3, 3))]])
    monkeypatch.setattr(SE3, "ad", staticmethod(lambda xi: ad(xi) * flip))
    ledger = _run(selig.lie_algebra_claims)
    for label in ("eq. 4", "eq. 6", "eq. 7", "eq. 8"):
        assert _verdicts(ledger, label) == [False], label
    for label in ("eq. 10", "eq. 11"):
        assert _verdicts(ledger, label) == [True], label


def test_lasenby_angular_velocity_claims_fail_for_the_body_rate_and_a_dropped_term(monkeypatch):
    """Eqs. 35 and 43–47 pass; Ω = −2R̃Ṙ (the body-frame rate, not eq. 35's spatial one) and
    Ω̇ without its B̈ term fail (eq. 46, and eq. 47's Ω̇_B = R̃Ω̇_S R built on it); eqs. 43–45
    (not perturbed) still pass."""
    from lietorch_cartan import ga
    from lietorch_cartan.reproduce import lasenby

    assert all(c.passed for c in _run(lasenby.angular_velocity_claims).claims)
    acc = ga.angular_acceleration_from_bivector
    monkeypatch.setattr(ga, "spatial_angular_velocity", ga.body_angular_velocity)
    monkeypatch.setattr(ga, "angular_acceleration_from_bivector",
                        lambda B, dB, ddB: acc(B, dB, ga.Bivector(0.0 * ddB.coeffs)))
    ledger = _run(lasenby.angular_velocity_claims)
    assert _verdicts(ledger, "eq. 35") == [False]
    assert _verdicts(ledger, "eq. 46") == [False]
    assert _verdicts(ledger, "eq. 47") == [False]
    assert _verdicts(ledger, "eqs. 43–45") == [True]


def test_colon_moving_frame_claims_fail_with_the_bracket_reversed(monkeypatch):
    """Eqs. 1, 6 and Lemma 1 pass; with the bracket's order reversed ([Ω, X] → [X, Ω], the
    Coriolis and transport terms' sign) eq. 1 and Lemma 1 fail, eq. 6 (no bracket) holds."""
    from lietorch_cartan import algebra
    from lietorch_cartan.reproduce import colon

    assert all(c.passed for c in _run(colon.moving_frame_claims).claims)
    bracket = algebra.bracket
    monkeypatch.setattr(algebra, "bracket", lambda x, y, a: bracket(y, x, a))
    ledger = _run(colon.moving_frame_claims)
    assert _verdicts(ledger, "eq. 1") == [False]
    assert _verdicts(ledger, "Lemma 1") == [False]
    assert _verdicts(ledger, "eq. 6") == [True]  # no bracket in it


def test_colon_point_kinematics_fail_with_the_angular_velocity_reversed(monkeypatch):
    """Lemmas 3 and 6 pass; with Ξ(i) negated in ``cartan_connections`` the point velocity
    fails, and the acceleration — even in Ξ, [Ξ, [Ξ, X]] — still passes."""
    import equinox as eqx

    from lietorch_cartan.reproduce import colon

    assert all(c.passed for c in _run(colon.point_kinematics_claims).claims)
    original = colon.cartan_connections
    monkeypatch.setattr(colon, "cartan_connections", lambda *a: eqx.tree_at(
        lambda c: c.xi, original(*a), -original(*a).xi))
    ledger = _run(colon.point_kinematics_claims)
    assert _verdicts(ledger, "Lemma 3") == [False]
    assert _verdicts(ledger, "Lemma 6") == [True]


def test_invariant_form_claims_fail_for_a_non_invariant_metric(monkeypatch):
    """Eq. 23, its infinitesimal form and Q_∞'s semi-definiteness pass for Q_p; with a
    symmetric non-invariant term added to Q_p they fail, and Colón's Killing-form identity
    on su(2) (no Q_p in it) still passes."""
    from lietorch_cartan import algebra
    from lietorch_cartan.algebra import metric
    from lietorch_cartan.reproduce import algebra as section

    assert all(c.passed for c in _run(section.invariant_form_claims).claims)
    original = algebra.bi_invariant_metric
    bump = jnp.zeros((6, 6)).at[4, 4].set(0.5)
    for where in (algebra, metric):  # the package's name and the one inner() calls
        monkeypatch.setattr(where, "bi_invariant_metric", lambda a, b, dtype=jnp.float64:
                            original(a, b, dtype) + bump.astype(dtype))
    ledger = _run(section.invariant_form_claims)
    assert _verdicts(ledger, "eq. 23") == [False]
    assert _verdicts(ledger, "eqs. 22–23") == [False]
    assert _verdicts(ledger, "§2 (after eq. 21)")[1] is False  # Q_∞ no longer ≤ 0
    assert _verdicts(ledger, "§3, K ad-invariant") == [True]
