"""Mutation tests for the Selig claims of ``selig.exponential_motion_claims`` (eqs. 16–17,
64–65, 67–74, 87–90) and ``first_variation_claims`` (eq. 51): each deliberately broken
implementation fails exactly the claims that check it (that every claim passes unbroken is
tests/test_claims.py::test_report_section_every_claim_passes[selig])."""

import jax.numpy as jnp
import pytest
from test_claims import _run, _verdicts

LABELS = ("eq. 17", "eq. 16", "eqs. 71–73", "eq. 74", "eq. 64", "eq. 65", "eqs. 67–69",
          "eqs. 87–90")


def _failing(ledger):
    """The labels whose claims failed; each label is recorded exactly once."""
    assert sorted(c.label for c in ledger.claims) == sorted(LABELS)
    return {label for label in LABELS if not all(_verdicts(ledger, label))}


def _body_dexp(monkeypatch):
    """dexp(−S) = the right Jacobian: the body velocity G⁻¹Ġ passed off as ĠG⁻¹."""
    from lietorch_cartan import algebra

    original = algebra.dexp
    monkeypatch.setattr(algebra, "dexp", lambda xi, name, order=None: original(-xi, name, order))


def _se2_ad_sign(monkeypatch):
    from lietorch_cartan.groups import SE2

    original = SE2.ad
    monkeypatch.setattr(SE2, "ad", staticmethod(lambda xi: -original(xi)))


def _se3_ad_sign(monkeypatch):
    from lietorch_cartan.groups import SE3

    original = SE3.ad
    monkeypatch.setattr(SE3, "ad", staticmethod(lambda xi: -original(xi)))


def _product_dV_sign(monkeypatch):
    """V̇ = Ad(e^{ts₁})[s₂, s₁] (the bracket reversed) in the product-of-exponentials jet."""
    from lietorch_cartan.curves import closed_form as cf

    original = cf.product_of_exponentials

    def wrong(t, s1, s2, group=cf.SE3, jet=False):
        out = original(t, s1, s2, group, jet)
        return out if not jet else (out[0], out[1], -out[2], out[3])

    monkeypatch.setattr(cf, "product_of_exponentials", wrong)


def _screw_pitch_off_axis(monkeypatch):
    """The pitch term h·eₓ instead of h·ω: no longer a translation along the axis."""
    from lietorch_cartan.curves import closed_form as cf

    original = cf.screw

    def wrong(direction, point=(0.0, 0.0, 0.0), pitch=0.0):
        return original(direction, point, 0.0) + pitch * jnp.array([0, 0, 0, 1.0, 0, 0])

    monkeypatch.setattr(cf, "screw", wrong)


@pytest.mark.parametrize("mutate, fails", [
    (_body_dexp, {"eq. 17"}),
    (_se2_ad_sign, {"eqs. 71–73", "eq. 74"}),
    (_se3_ad_sign, {"eq. 16", "eqs. 71–73", "eq. 74"}),
    (_product_dV_sign, {"eqs. 67–69", "eqs. 87–90"}),
    (_screw_pitch_off_axis, {"eq. 64", "eqs. 87–90"}),
])
def test_exponential_motion_claims_fail_when_broken(monkeypatch, mutate, fails):
    from lietorch_cartan.reproduce import selig

    mutate(monkeypatch)
    assert _failing(_run(selig.exponential_motion_claims)) == fails


# ---- eq. 51: the first variation on a non-stationary curve ---------------------------------

def _product_ddV_sign(monkeypatch):
    """V̈ = −Ad(e^{ts₁})[s₁, [s₁, s₂]] in the product-of-exponentials jet (so V⁽³⁾ too)."""
    from lietorch_cartan.curves import closed_form as cf

    original = cf.product_of_exponentials

    def wrong(t, s1, s2, group=cf.SE3, jet=False):
        out = original(t, s1, s2, group, jet)
        return out if not jet else (out[0], out[1], out[2], -out[3])

    monkeypatch.setattr(cf, "product_of_exponentials", wrong)


def _non_invariant_metric(monkeypatch):
    """Q_p plus a form that is not Ad-invariant: eq. 49, hence the integration by parts, fails."""
    from lietorch_cartan import algebra

    original = algebra.bi_invariant_metric
    skew = jnp.zeros((6, 6)).at[0, 3].set(1.0).at[3, 0].set(1.0)
    monkeypatch.setattr(algebra, "bi_invariant_metric", lambda a, b: original(a, b) + skew)


@pytest.mark.parametrize("mutate", [None, _product_ddV_sign, _non_invariant_metric])
def test_first_variation_claims_pass_and_fail_when_broken(monkeypatch, mutate):
    """Both metrics pass unbroken; broken, the formula fails and dJ/dε stays ≠ 0. Eq. 48 (with
    the printed eq. 40) and its erratum (with eq. 40 corrected, the covariant form) fail too:
    the jet's V̈ enters ∇²V, ∇³V, and eq. 48's integrations by parts need the Ad-invariance of
    Q (the connection ∇_X Y = ½[X, Y] is that of a bi-invariant metric). The reference dJ/dε
    (``selig._first_variation_lhs``) is compiled once for the three cases: neither mutation
    touches SE3.exp or the curve's G(t)."""
    from lietorch_cartan.reproduce import selig

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(selig.first_variation_claims, n=201)  # quadrature residual ≈ 3e-7 < 1e-6
    assert len(ledger.claims) == 8 and len(ledger.errata) == 2
    assert _verdicts(ledger, "eq. 51 (first variation)") == [mutate is None] * 2
    assert _verdicts(ledger, "eq. 51 (non-zero)") == [True, True]
    assert _verdicts(ledger, "eq. 48") == [mutate is None] * 4  # eq. 48 and its erratum


# ---- Fig. 1: the cycloid ---------------------------------------------------------------

def _rotation_first(monkeypatch):
    """exp(tω)exp(tv): the product of eq. 66 in the other order (the translation rotated)."""
    from lietorch_cartan.curves import closed_form as cf

    def wrong(t, v, omega, point=(0.0, 0.0, 0.0), jet=False):
        v = jnp.asarray(v, float)
        s1 = jnp.concatenate([jnp.zeros_like(v), v])
        return cf.product_of_exponentials(t, cf.screw(jnp.asarray(omega), point), s1, cf.SE3,
                                          jet)

    monkeypatch.setattr(cf, "translation_rotation", wrong)


def _rolling_backwards(monkeypatch):
    """ω's sign flipped: the circle turns against its rolling (a prolate curve, not Fig. 1's)."""
    from lietorch_cartan.curves import closed_form as cf

    original = cf.translation_rotation
    monkeypatch.setattr(cf, "translation_rotation", lambda t, v, omega, point=(0.0, 0.0, 0.0),
                        jet=False: original(t, v, -jnp.asarray(omega), point, jet))


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    (_rotation_first, {"Fig. 1"}),
    (_rolling_backwards, {"Fig. 1", "Fig. 1 (planar)"}),
])
def test_figure1_claims_fail_when_broken(monkeypatch, mutate, fails):
    from lietorch_cartan.reproduce import selig

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(selig.figure1_claims)
    assert sorted(c.label for c in ledger.claims) == ["Fig. 1", "Fig. 1 (planar)"]
    assert {c.label for c in ledger.claims if not c.passed} == fails


# ---- proof steps: eqs. 35, 37, 38 (∇ on SO(3)), eqs. 59–60 and Fig. 2 -----------------------

def _bracket_not_antisymmetric(monkeypatch):
    from lietorch_cartan import algebra

    original = algebra.bracket
    monkeypatch.setattr(algebra, "bracket", lambda x, y, a: original(x, y, a) + 0.1 * x * y)


def _bracket_reversed(monkeypatch):
    from lietorch_cartan import algebra

    original = algebra.bracket
    monkeypatch.setattr(algebra, "bracket", lambda x, y, a: original(y, x, a))


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    (_bracket_not_antisymmetric, {"eq. 38", "eq. 37"}),
    # eq. 37's ½[V, V] = Σaᵢ½[V, ωᵢ] vanishes for either order: only eq. 38 sees the sign
    (_bracket_reversed, {"eq. 38"}),
])
def test_levi_civita_claims_fail_when_broken(monkeypatch, mutate, fails):
    from lietorch_cartan.reproduce import selig

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(selig.levi_civita_claims)
    assert sorted(c.label for c in ledger.claims) == ["eq. 35 (erratum)", "eq. 37", "eq. 38"]
    assert {c.label for c in ledger.claims if not c.passed} == fails
    assert len(ledger.errata) == 1 and ledger.errata[0].passed  # no toolkit code in eq. 35


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    # pitch along x: s₁ = (0, 0, 0.6; 0.3, 0, 0) pairs with s₂ for β ≠ 0 (not stationary),
    # while with the counter-example's offset x axis s₁ᵀQ_p s₂ = β(0.6·(−0.6) + 0.3·1.2) = 0:
    # that curve becomes stationary, so its lower bound fails too
    (_screw_pitch_off_axis, {"Fig. 2", "eq. 59", "eq. 60", "eq. 59 (counter-example)"}),
    (_product_ddV_sign, {"eq. 60"}),  # eq. 59's V̈ is Taylor-mode autodiff of G, not the jet
])
def test_first_integral_claims_fail_when_broken(monkeypatch, mutate, fails):
    from lietorch_cartan.reproduce import selig

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(selig.first_integral_claims)
    assert sorted(c.label for c in ledger.claims) == ["Fig. 2", "eq. 59",
                                                      "eq. 59 (counter-example)", "eq. 60"]
    assert {c.label for c in ledger.claims if not c.passed} == fails


@pytest.mark.parametrize("mutate, fails", [
    (None, set()),
    # R(S, V)V = ¼[[s, v], v] with a bracket that is not antisymmetric: eq. 44 fails; eq. 46's
    # lower bound (the algebra bracket does not belong there) still holds; 42, 47 use none
    (_bracket_not_antisymmetric, {"eq. 44"}),
])
def test_variation_step_claims_fail_when_broken(monkeypatch, mutate, fails):
    """The family and its covariant derivatives are compiled once (``_variation_family``, no
    toolkit code); the toolkit's bracket enters eqs. 44 and 46 outside, on every call."""
    from lietorch_cartan.reproduce import selig

    if mutate is not None:
        mutate(monkeypatch)
    ledger = _run(selig.variation_step_claims)
    assert sorted(c.label for c in ledger.claims) == ["eq. 42", "eq. 42 (non-zero)", "eq. 44",
                                                      "eq. 46 (algebra bracket)", "eq. 47"]
    assert {c.label for c in ledger.claims if not c.passed} == fails
