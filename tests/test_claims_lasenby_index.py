"""Mutation tests of the Lasenby claims that index the toolkit's rotors, linkages and rotor
derivatives (§1.2–1.4, §2.3): every claim passes, and each deliberately broken implementation
fails exactly the claims that check it."""

import jax.numpy as jnp
import numpy as np
import pytest
from test_claims import _run, _verdicts

import lietorch_cartan.ga as ga
from lietorch_cartan.ga import linkages
from lietorch_cartan.reproduce import lasenby

FK = ("eq. 1 (rotor)", "eq. 2", "eqs. 3–4", "§1.2 (Euler angles)", "eq. 5", "eqs. 6–7",
      "eqs. 11–14", "eq. 15", "eq. 15 (ψ̃ = ψ − π/2)")
RATES = ("eq. 34", "eq. 36", "eqs. 38–39", "§2.3.1 (acceleration)")


def _by_label(ledger):
    return {c.label: c.passed for c in ledger.claims}


def _failing(fn, labels):
    """The ledger and the labels whose claim fails (each label recorded exactly once)."""
    ledger = _run(fn)
    verdicts = _by_label(ledger)
    assert sorted(verdicts) == sorted(labels) and len(ledger.claims) == len(labels)
    return ledger, {label for label, ok in verdicts.items() if not ok}


def _reversed_axis_angle(monkeypatch):
    original = ga.Rotor.from_axis_angle
    monkeypatch.setattr(ga.Rotor, "from_axis_angle",
                        classmethod(lambda cls, axis, angle: original(axis, angle).reverse()))


def _left_handed_axis_rotor(monkeypatch):  # exp(+I e_k θ/2): the sign of eq. 1 lost
    original = linkages.axis_rotor
    flipped = lambda axis, angle, dtype=None: original(axis, angle, dtype).reverse()  # noqa: E731
    monkeypatch.setattr(linkages, "axis_rotor", flipped)
    monkeypatch.setattr(ga, "axis_rotor", flipped)


def _bivectors_rotated_back(monkeypatch):  # R̃ B R instead of R B R̃ on bivectors only
    original = ga.Rotor.apply

    def apply(self, x):
        return original(self.reverse(), x) if isinstance(x, ga.Bivector) else original(self, x)

    monkeypatch.setattr(ga.Rotor, "apply", apply)


def _knee_bent_back(monkeypatch):
    original = ga.two_rod_leg
    monkeypatch.setattr(ga, "two_rod_leg",
                        lambda x_a, R1, theta2, d1, d2: original(x_a, R1, -theta2, d1, d2))


def _femur_bent_back(monkeypatch):
    original = ga.insect_leg_points
    monkeypatch.setattr(ga, "insect_leg_points", lambda phi, theta, psi, alpha, beta, lengths,
                        x_a=None: original(phi, theta, psi, -alpha, beta, lengths, x_a))


def _dh_minus_half_pi(monkeypatch):  # eq. 15 read with ψ̃ = ψ − π/2
    original = ga.insect_leg_dh
    monkeypatch.setattr(ga, "insect_leg_dh", lambda phi, theta, psi, alpha, beta, lengths:
                        original(phi, theta, psi - np.pi, alpha, beta, lengths))


@pytest.mark.parametrize("mutation, fails", [
    (None, set()),
    (_reversed_axis_angle, {"eq. 1 (rotor)", "eqs. 3–4", "§1.2 (Euler angles)"}),
    (_left_handed_axis_rotor, {"eq. 1 (rotor)", "eqs. 3–4", "§1.2 (Euler angles)", "eqs. 6–7",
                               "eqs. 11–14"}),
    (_bivectors_rotated_back, {"eq. 2"}),
    (_knee_bent_back, {"eqs. 6–7"}),
    (_femur_bent_back, {"eqs. 11–14"}),
    (_dh_minus_half_pi, {"eq. 15", "eq. 15 (ψ̃ = ψ − π/2)"}),
])
def test_rotation_and_linkage_claims_fail_exactly_where_broken(monkeypatch, mutation, fails):
    if mutation is not None:
        mutation(monkeypatch)
    ledger, failing = _failing(lasenby.rotation_and_linkage_claims, FK)
    assert failing == fails
    # "eq. 15" also matches the lower bound, which fails once the other sign "fits" the foot
    assert _verdicts(ledger, "eq. 15") == [mutation is not _dh_minus_half_pi] * 2


def _omega_negated(monkeypatch):
    original = ga.spatial_angular_velocity
    monkeypatch.setattr(ga, "spatial_angular_velocity", lambda R, dR: -original(R, dR))


def _point_velocity_negated(monkeypatch):  # ẏ = (y − d)·(−Ω_S) + ḋ
    original = ga.point_velocity
    monkeypatch.setattr(ga, "point_velocity", lambda y, d, w, dd: original(y, d, -w, dd))


def _no_centripetal_term(monkeypatch):  # ÿ without [(y − d)·Ω_S]·Ω_S
    original = ga.point_acceleration

    def acceleration(y, d, w, dw, ddd):
        centripetal = ((ga.Vector(y - d) | w) | w).coeffs
        return original(y, d, w, dw, ddd) - centripetal

    monkeypatch.setattr(ga, "point_acceleration", acceleration)


def _rotor_not_unit(monkeypatch):  # exp scaled by 1.01: R R̃ ≠ 1
    original = ga.exp
    monkeypatch.setattr(ga, "exp", lambda B: ga.Rotor(1.01 * original(B).coeffs))


@pytest.mark.parametrize("mutation, fails", [
    (None, set()),
    (_omega_negated, {"eq. 36", "eqs. 38–39", "§2.3.1 (acceleration)"}),
    (_point_velocity_negated, {"eqs. 38–39"}),
    (_no_centripetal_term, {"§2.3.1 (acceleration)"}),
    (_rotor_not_unit, {"eq. 34", "eq. 36", "eqs. 38–39", "§2.3.1 (acceleration)"}),
])
def test_rotor_derivative_claims_fail_exactly_where_broken(monkeypatch, mutation, fails):
    if mutation is not None:
        mutation(monkeypatch)
    ledger, failing = _failing(lasenby.rotor_derivative_claims, RATES)
    assert failing == fails
    assert _verdicts(ledger, "eq. 3") == ["eq. 34" not in fails, "eq. 36" not in fails]


def test_angular_momentum_claims_fail_for_a_wrong_inertia_or_commutator_sign(monkeypatch):
    """Eqs. 40–41 pass; an inertia operator scaled by 1.01 fails eq. 40, and the gyroscopic
    commutator with its sign flipped fails eq. 41 while eq. 40 holds."""
    from lietorch_cartan import ga
    from lietorch_cartan.reproduce import lasenby

    assert all(c.passed for c in _run(lasenby.angular_momentum_claims).claims)
    apply = ga.apply_inertia
    monkeypatch.setattr(ga, "apply_inertia", lambda J, B: apply(1.01 * J, B))
    ledger = _run(lasenby.angular_momentum_claims)
    assert _verdicts(ledger, "eq. 40") == [False]
    monkeypatch.setattr(ga, "apply_inertia", apply)
    monkeypatch.setattr(ga, "inertial_torque", lambda R, J, w, wd: R.apply(ga.Bivector(
        -ga.commutator(apply(J, w), w).coeffs + apply(J, wd).coeffs)))
    ledger = _run(lasenby.angular_momentum_claims)
    assert _verdicts(ledger, "eq. 40") == [True] and _verdicts(ledger, "eq. 41") == [False]


# ---- eqs. 16–19 (conventional IK), eq. 21, eqs. 50–51, eq. 56 -----------------------------

def _failing_labels(ledger):
    return {c.label for c in ledger.claims if not c.passed}


IK = ("eqs. 17–19", "eq. 16", "eq. 16 (full range)")


def _y_sign(monkeypatch):
    """Eq. 18 with the sign of its p_z sin θ term flipped."""
    from lietorch_cartan.ik import insect_leg as module

    original = module.knee_to_foot

    def wrong(p, phi, theta, psi_dh, l1):
        x, y, z = original(p, phi, theta, psi_dh, l1)
        return x, y - 2 * p[..., 2] * jnp.sin(theta), z

    monkeypatch.setattr(module, "knee_to_foot", wrong)


@pytest.mark.parametrize("mutate, fails", [(None, set()), (_y_sign, {"eqs. 17–19", "eq. 16"})])
def test_conventional_ik_claims_fail_when_broken(monkeypatch, mutate, fails):
    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(lasenby.conventional_ik_claims, n=400)
    assert {c.label for c in ledger.claims} == set(IK)
    assert _failing_labels(ledger) == fails


def test_eq21_claim_fails_for_a_wrong_second_vector(monkeypatch):
    """e² = I⁻¹e₁∧e₃ (the order of eq. 21's second wedge reversed) fails the check."""
    original = ga.reciprocal_frame
    assert _failing_labels(_run(lasenby.eq21_claims)) == set()
    monkeypatch.setattr(ga, "reciprocal_frame",
                        lambda e: original(e) * np.array([1.0, -1.0, 1.0])[:, None])
    assert _failing_labels(_run(lasenby.eq21_claims)) == {"eq. 21"}


@pytest.fixture(scope="module")
def leg():
    from lietorch_cartan.mocap import simulate_leg

    data = simulate_leg(0.3, 100.0)
    return data, lasenby._exact_links(data)


def _gravity_sign(monkeypatch):
    """F(l) = F(l+1) + m(l)(ÿ(l) + g): the weight with the wrong sign in the chain."""
    import lietorch_cartan.mocap as mocap

    original = mocap.chain_wrenches
    monkeypatch.setattr(mocap, "chain_wrenches", lambda links, joints, end, masses, g, *a:
                        original(links, joints, end, masses, -np.asarray(g), *a))


def _link_torque_dropped(monkeypatch):
    """N(l) without the link's own inertial torque τ(l) (the moments of the forces only)."""
    from types import SimpleNamespace

    import lietorch_cartan.mocap as mocap
    from lietorch_cartan.ga import Bivector

    original = mocap.chain_wrenches

    def wrong(links, *a):
        still = [SimpleNamespace(**{**vars(lk), "torque": Bivector(0.0 * lk.torque.coeffs)})
                 for lk in links]
        return original(still, *a)

    monkeypatch.setattr(mocap, "chain_wrenches", wrong)


def _weight_dropped(monkeypatch):
    import lietorch_cartan.mocap as mocap

    original = mocap.external_wrench
    monkeypatch.setattr(mocap, "external_wrench",
                        lambda links, masses, g, point: original(links, masses, 0.0 * g, point))


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    (_gravity_sign, {"eq. 50", "eq. 50 (torques)"}),
    (_link_torque_dropped, {"eq. 50 (torques)"}),
    (_weight_dropped, {"eq. 51"}),
])
def test_chain_claims_fail_when_broken(monkeypatch, leg, mutate, fails):
    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(lasenby.chain_claims, *leg)
    assert {c.label for c in ledger.claims} == {"eq. 50", "eq. 50 (torques)", "eq. 51"}
    assert _failing_labels(ledger) == fails


def _tangential_dropped(monkeypatch):
    """c̈ without its c·Ω̇_S term (eq. 55) inside link_dynamics."""
    from lietorch_cartan.mocap import inverse_dynamics as module

    original = module.point_acceleration
    monkeypatch.setattr(module, "point_acceleration", lambda y, d, w, dw, ddd:
                        original(y, d, w, type(dw)(0.0 * dw.coeffs), ddd))


def _euler_term_sign(monkeypatch):
    """τ = R[𝓘(Ω_B)×Ω_B − 𝓘(Ω̇_B)]R̃: the sign of eq. 56's 𝓘(Ω̇_B) flipped."""
    from lietorch_cartan.mocap import inverse_dynamics as module

    original = module.inertial_torque
    monkeypatch.setattr(module, "inertial_torque", lambda R, I, wb, dwb:
                        original(R, I, wb, type(dwb)(-dwb.coeffs)))


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    (_tangential_dropped, {"eq. 56 (force)"}),
    (_euler_term_sign, {"eq. 56 (torque)"}),
])
def test_eq56_claims_fail_when_broken(monkeypatch, mutate, fails):
    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(lasenby.eq56_claims)
    assert {c.label for c in ledger.claims} == {"eq. 56 (force)", "eq. 56 (torque)"}
    assert _failing_labels(ledger) == fails


# ---- §2.3–2.4: eq. 33 (ḟₖ by the product rule), eqs. 35, 43–47 ------------------------------

OMEGAS = ("eq. 35", "eqs. 43–45", "eq. 46", "eq. 47", "eq. 33")


def _body_rate_is_spatial(monkeypatch):  # Ω_B = −2ṘR̃ (the spatial rate passed off as the body's)
    monkeypatch.setattr(ga, "body_angular_velocity", ga.spatial_angular_velocity)


def _vectors_rotated_back(monkeypatch):  # R̃ a R instead of R a R̃ on vectors only
    original = ga.Rotor.apply

    def apply(self, x):
        return original(self.reverse(), x) if isinstance(x, ga.Vector) else original(self, x)

    monkeypatch.setattr(ga.Rotor, "apply", apply)


@pytest.mark.parametrize("mutation, fails", [
    (None, set()),
    (_body_rate_is_spatial, {"eq. 47"}),
    # the reference frame R_M(t) is built with Rotor.apply: every comparison with it fails
    (_vectors_rotated_back, set(OMEGAS)),
])
def test_angular_velocity_claims_fail_exactly_where_broken(monkeypatch, mutation, fails):
    if mutation is not None:
        mutation(monkeypatch)
    assert _failing(lasenby.angular_velocity_claims, OMEGAS)[1] == fails
