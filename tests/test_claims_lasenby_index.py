"""Mutation tests of the Lasenby claims that index the toolkit's rotors, linkages and rotor
derivatives (§1.2–1.4, §2.3): every claim passes, and each deliberately broken implementation
fails exactly the claims that check it."""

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
