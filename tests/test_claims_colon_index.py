"""Mutation tests for the Colón claims of ``colon.per_link_claims`` (eqs. 28, 29 on the
spatial arm) and ``colon.eq34_claims`` (eq. 34 as printed, eq. 29 on Craig's arm): each
deliberately broken implementation fails exactly the claims that check it (that every claim
passes unbroken is tests/test_claims.py::test_report_section_every_claim_passes[colon])."""

import importlib

import jax.numpy as jnp
import pytest
from test_claims import _run

LABELS = ("eq. 28", "eq. 28 (gyroscopic term)", "eq. 29 (Thm. 3, eq. 26)", "eq. 34",
          "eq. 29 (worked example)")


def _failing(*ledgers):
    claims = [c for ledger in ledgers for c in ledger.claims]
    assert sorted(c.label for c in claims) == sorted(LABELS)
    return {c.label for c in claims if not c.passed}


def _run_all():
    from lietorch_cartan.reproduce import colon

    return _failing(_run(colon.per_link_claims), _run(colon.eq34_claims))


def _gyroscopic_reversed(monkeypatch):
    """N = 𝕀∂ₜΞ + [𝕀Ξ, Ξ]: the bracket of Euler's equation in the wrong order."""
    module = importlib.import_module("lietorch_cartan.dynamics.rnea")  # (not the function)

    original = module.body_wrenches

    def wrong(model, conn, rep):
        F, N = original(model, conn, rep)
        Ixi = jnp.einsum("bij,bj->bi", model.inertia.astype(conn.xi.dtype), conn.xi)
        return F, N - 2.0 * rep.bracket(conn.xi, Ixi)

    monkeypatch.setattr(module, "body_wrenches", wrong)


def _origin_acceleration_dropped(monkeypatch):
    """F = m[∂ₜΞ, X] + m[Ξ, [Ξ, X]]: the acceleration of the body origin A_O(i) left out."""
    module = importlib.import_module("lietorch_cartan.dynamics.rnea")  # (not the function)

    original = module.body_wrenches

    def wrong(model, conn, rep):
        F, N = original(model, conn, rep)
        return F - model.mass.astype(F.dtype)[:, None] * conn.a_origin, N

    monkeypatch.setattr(module, "body_wrenches", wrong)


def _reversed_matrix_bracket(monkeypatch):
    """The report's 2×2 commutator as YX − XY (eq. 34's transcription evaluated with it)."""
    from lietorch_cartan.reproduce import colon

    original = colon._su2_ops

    def wrong():
        hat, vee, br, inner = original()
        return hat, vee, lambda X, Y: br(Y, X), inner

    monkeypatch.setattr(colon, "_su2_ops", wrong)


def test_per_link_and_eq34_claims_pass():
    assert _run_all() == set()


@pytest.mark.parametrize("mutate, fails", [
    (_gyroscopic_reversed, {"eq. 28"}),
    (_origin_acceleration_dropped, {"eq. 29 (Thm. 3, eq. 26)", "eq. 29 (worked example)"}),
    (_reversed_matrix_bracket, {"eq. 34"}),
])
def test_per_link_and_eq34_claims_fail_when_broken(monkeypatch, mutate, fails):
    mutate(monkeypatch)
    assert _run_all() == fails


# ---- the proofs' intermediate steps (eqs. 8, 10, 13, 15, 17–20, 22–23, 25) -----------------

STEPS = ("eq. 10", "eq. 13", "eq. 15", "eq. 17", "eq. 19", "eq. 20", "eq. 22", "eq. 23",
         "eq. 25", "eq. 18", "eq. 18 (+½K reading)", "eq. 18 (positive definite)",
         "eq. 8 (erratum)")


def _sigma2_sign(monkeypatch):
    """σ̄₂ = +(i/2)σ₂ in ``SU2.hat`` (the sign of Colón's basis lost): [σ̄₁, σ̄₂] = −σ̄₃."""
    from lietorch_cartan.groups import SU2

    original = SU2.hat
    flip = jnp.array([1.0, -1.0, 1.0])
    monkeypatch.setattr(SU2, "hat", staticmethod(lambda v: original(jnp.asarray(v) * flip)))


def _killing_sign(monkeypatch):
    """K = +2δ on su(2): ⟨,⟩ = −½K then negative definite."""
    from lietorch_cartan import algebra

    original = algebra.killing_form
    monkeypatch.setattr(algebra, "killing_form", lambda name: -original(name))


def _bracket_reversed_colon(monkeypatch):
    from lietorch_cartan import algebra

    original = algebra.bracket
    monkeypatch.setattr(algebra, "bracket", lambda x, y, a: original(y, x, a))


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    (_sigma2_sign, {"eq. 19"}),
    (_killing_sign, {"eq. 18 (positive definite)"}),
    (_bracket_reversed_colon, {"eq. 15"}),
])
def test_proof_step_claims_fail_when_broken(monkeypatch, mutate, fails):
    from lietorch_cartan.reproduce import colon

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(colon.proof_step_claims)
    assert sorted(c.label for c in ledger.claims) == sorted(STEPS)
    assert {c.label for c in ledger.claims if not c.passed} == fails
    assert len(ledger.errata) == 1 and ledger.errata[0].passed
