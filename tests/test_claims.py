"""The reproduction report's claims: verdicts on the small defaults, and mutation tests
(each check fails when the implementation it checks is deliberately broken)."""

import importlib
import math
import re

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lietorch_cartan.reproduce import claims


def _run(fn, *args, **kwargs):
    with claims.collecting() as ledger:
        fn(*args, **kwargs)
    assert ledger.claims, f"{fn.__name__} recorded no claim"
    return ledger


def _verdicts(ledger, label):
    got = [c.passed for c in ledger.claims if c.label.startswith(label)]
    assert got, f"no claim labelled {label!r} in {[c.label for c in ledger.claims]}"
    return got


# ---- the ledger itself ---------------------------------------------------------------------

def test_claim_bounds_nan_and_bad_input():
    def c(err, bound="upper"):
        return claims.Claim("Selig", "eq. 1", "s", "f", "invariant", err, 1e-3, bound)

    assert c(1e-4).passed and not c(1e-2).passed
    assert c(1e-2, "lower").passed and not c(1e-4, "lower").passed
    assert not c(math.nan).passed and not c(math.nan, "lower").passed
    with pytest.raises(ValueError, match="Claim.paper"):
        claims.Claim("Nobody", "x", "s", "f", "invariant", 0.0, 1.0)
    with pytest.raises(ValueError, match="Claim.method"):
        claims.Claim("Selig", "x", "s", "f", "hope", 0.0, 1.0)
    with pytest.raises(ValueError, match="Claim.tolerance"):
        claims.Claim("Selig", "x", "s", "f", "invariant", 0.0, 0.0)


def test_erratum_fails_when_the_printed_form_also_holds():
    with claims.collecting() as ledger:
        ok = claims.erratum("Selig", "eq. 9", "a", "b", "t", "f", 1.0, 1e-14, 1e-12)
        both = claims.erratum("Selig", "eq. 10", "a", "b", "t", "f", 1e-14, 1e-14, 1e-12)
        wrong = claims.erratum("Selig", "eq. 11", "a", "b", "t", "f", 1.0, 1.0, 1e-12)
    assert ok.passed and not both.passed and not wrong.passed
    assert [c.passed for c in ledger.claims] == [True, False, False]
    index = claims.index_markdown(ledger)
    assert "| Selig | 3 | 1 | 2 |" in index and index.count("**FAIL**") == 2
    assert "| no |" in claims.errata_markdown(ledger).replace("**", "")


def test_cli_exits_nonzero_when_a_claim_fails(monkeypatch, tmp_path):
    import lietorch_cartan.reproduce as rep
    from lietorch_cartan.cli import main

    def fake(out, sections):
        with claims.collecting() as ledger:
            claims.check("Colón", "Thm. 2", "s", "f", "closed form", 1.0, 1e-12)
        return tmp_path / "report.md", ledger

    monkeypatch.setattr(rep, "reproduce", fake)
    assert main(["reproduce", "--out", str(tmp_path)]) == 1


# ---- algebra section -----------------------------------------------------------------------

def test_killing_claims_pass_and_fail_when_perturbed(monkeypatch):
    from lietorch_cartan import algebra
    from lietorch_cartan.reproduce import algebra as section

    assert all(c.passed for c in _run(section.killing_claims).claims)
    assert all(e.passed for e in _run(section.killing_claims).errata)
    original = algebra.killing_form
    monkeypatch.setattr(algebra, "killing_form", lambda name: 0.5 * original(name))
    ledger = _run(section.killing_claims)
    assert not any(_verdicts(ledger, "§3 / Lemma 4"))  # Colón's −2δ
    assert not ledger.errata[0].passed  # eq. 21: now the printed −2I "holds"


# ---- Colón section -------------------------------------------------------------------------

def test_colon_worked_example_claims_fail_without_coriolis(monkeypatch):
    from lietorch_cartan.reproduce import colon

    _, errors = colon.worked_example()
    assert all(c.passed for c in _run(colon.worked_example_claims, errors).claims)
    original = colon.rnea

    def no_coriolis(model, q, qd, qdd, **kw):  # the velocity-product terms dropped
        return original(model, q, jnp.zeros_like(jnp.asarray(qd)), qdd, **kw)

    monkeypatch.setattr(colon, "rnea", no_coriolis)
    _, errors = colon.worked_example()
    ledger = _run(colon.worked_example_claims, errors)
    assert _verdicts(ledger, "eqs. 36–37") == [False, False]  # rnea su2 and so3
    assert all(_verdicts(ledger, "Thm. 1"))  # the matrix route is independent of rnea


def test_colon_inertia_operator_claims_fail_for_a_wrong_basis(monkeypatch):
    """Lemma 4 / Prop. 2 / Thm. 2 pass; with a ϕ that is not a Lie-algebra isomorphism
    (σ̄₃ scaled by 1.02) the tensor, eigenvector and Euler checks fail."""
    from lietorch_cartan.groups import SU2
    from lietorch_cartan.reproduce import colon

    assert all(c.passed for c in _run(colon.inertia_operator_claims).claims)

    class Skewed:
        @staticmethod
        def hat(v):
            return SU2.hat(jnp.asarray(v) * jnp.array([1.0, 1.0, 1.02]))

    monkeypatch.setattr(colon, "SU2", Skewed)
    ledger = _run(colon.inertia_operator_claims)
    assert _verdicts(ledger, "Prop. 2") == [False, False]
    assert _verdicts(ledger, "Thm. 2") == [False]


# ---- Selig section -------------------------------------------------------------------------

def test_selig_eq22_invariance_fails_for_a_non_invariant_metric(monkeypatch):
    from lietorch_cartan import algebra
    from lietorch_cartan.reproduce import algebra as section

    assert max(r for *_, r in section.ad_invariance(n=32)) < 1e-11
    original = algebra.bi_invariant_metric
    skew = jnp.zeros((6, 6)).at[0, 3].set(1.0)  # not an Ad-invariant form
    monkeypatch.setattr(algebra, "bi_invariant_metric", lambda a, b: original(a, b) + skew)
    assert min(r for *_, r in section.ad_invariance(n=32)) > 1e-2


def test_selig_eq40_check_fails_for_the_printed_jerk(monkeypatch):
    from lietorch_cartan.curves import invariants
    from lietorch_cartan.curves.solvers import group_bracket
    from lietorch_cartan.reproduce import selig

    S = lambda t: jnp.array([0.3, -0.2, 0.5]) + t * jnp.array([0.7, 0.4, -0.6])  # noqa: E731
    assert all(e.passed for e in _run(selig.eq40_erratum, S).errata)
    monkeypatch.setattr(invariants, "jerk",
                        lambda G, V, dV, ddV: ddV + 0.5 * group_bracket(G, V, dV))
    assert not any(e.passed for e in _run(selig.eq40_erratum, S).errata)


def test_selig_stationarity_separates_and_fails_for_a_wrong_curve(monkeypatch):
    """dJ/dε = 0 on the stationary curves, ≠ 0 on the oblique bevel gears; with the
    stationary screws' second axis tilted (a non-stationary curve passed off as eq. 91) the
    'stationary' claim fails."""
    from lietorch_cartan.curves import closed_form as cf
    from lietorch_cartan.reproduce import selig

    rows = selig.stationarity_claims(n=201)
    ratios = {name: r for name, _, r in rows}
    assert all(r < 1e-6 for n, r in ratios.items() if "not stationary" not in n)
    assert all(r > 1e-3 for n, r in ratios.items() if "not stationary" in n)
    original = cf.two_screws
    monkeypatch.setattr(cf, "two_screws", lambda t, d1, p1, h1, d2, p2, h2, jet=False: original(
        t, d1, p1, h1, [1.2, 0.0, 0.5], p2, h2, jet=jet))
    rows = selig.stationarity_claims(n=201)
    assert min(r for name, _, r in rows if "eq. 91" in name) > 1e-3


# ---- Lasenby section -----------------------------------------------------------------------

def test_lasenby_frame_errata_fail_for_a_wrong_reciprocal_frame(monkeypatch):
    import lietorch_cartan.ga as ga
    from lietorch_cartan.reproduce import lasenby

    rng = np.random.default_rng(0)
    e, r = rng.normal(size=(20, 3, 3)), Rotation.random(20, random_state=1)
    assert all(x.passed for x in _run(lasenby.frame_errata, e, r).errata)
    original = ga.reciprocal_frame
    monkeypatch.setattr(ga, "reciprocal_frame", lambda f: -original(f))  # eq. 22 as printed
    errata = {x.label: x.passed for x in _run(lasenby.frame_errata, e, r).errata}
    assert errata == {"eq. 20": False, "eq. 22": False}


@pytest.mark.parametrize("check", ["eq52_erratum", "eq53_54_errata"])
def test_lasenby_external_wrench_errata_fail_without_the_weights(monkeypatch, check):
    """Eq. 52 (the central body's weight) and eqs. 53–54, corrected against MuJoCo's world
    wrench pass: an external wrench without the weights (g dropped from Σ m(ÿ − g) and its
    moment) fails each."""
    import lietorch_cartan.mocap as mocap
    from lietorch_cartan.reproduce import lasenby

    data = mocap.simulate_leg(0.3, 100.0)
    errata = getattr(lasenby, check)
    assert all(x.passed for x in _run(errata, data).errata)
    original = mocap.external_wrench
    monkeypatch.setattr(mocap, "external_wrench",
                        lambda links, masses, g, point: original(links, masses, 0.0 * g, point))
    assert not any(x.passed for x in _run(errata, data).errata)


# ---- ground-truth section -----------------------------------------------------------------

def test_rollout_claims_fail_when_the_toolkit_drifts_from_mujoco():
    from lietorch_cartan.reproduce import groundtruth

    def result(toolkit_q):
        return [{"meta": {"robot": "panda", "integrator": "rk4"},
                 "final": {"mujoco_c": {"q": 0.0}, "mujoco_c_ulp": {"q": 1e-12},
                           "toolkit_float64": {"q": toolkit_q}}}]

    assert [c.passed for c in _run(groundtruth.rollout_claims, result(5e-12)).claims] == [True]
    assert [c.passed for c in _run(groundtruth.rollout_claims, result(1e-9)).claims] == [False]


# ---- trajectory-optimisation section ------------------------------------------------------

def test_trajopt_claims_fail_for_a_wrong_cost_replay_or_gradient():
    from lietorch_cartan.reproduce import trajopt

    assert _verdicts(_run(trajopt.published_cost_claim, 8.12508), "Crocoddyl") == [True]
    assert _verdicts(_run(trajopt.published_cost_claim, 8.1257), "Crocoddyl") == [False]
    rows = [dict(simulator="mujoco_c", dt=trajopt.DT, feedback=False, joint=3e-13, final=0.0),
            dict(simulator="mujoco_c", dt=trajopt.DT, feedback=True, joint=2e-6, final=0.0),
            dict(simulator="mujoco_c", dt=trajopt.FINE_DT, feedback=False, joint=0.1, final=0.0)]
    assert _verdicts(_run(trajopt.replay_claims, rows), "plan = MuJoCo") == [True, False]
    fd = np.array([1.0, -2.0, 0.5])
    assert _verdicts(_run(trajopt.gradient_claim, fd * (1 + 1e-7), fd), "optimal") == [True]
    assert _verdicts(_run(trajopt.gradient_claim, fd * 0.99, fd), "optimal") == [False]


# ---- the report ----------------------------------------------------------------------------

# Each section of the small-default report end to end, one test per section (CI's workers
# share them out: together ~150 s on a 2-core machine); the index and errata layout once.
@pytest.mark.slow
@pytest.mark.parametrize("section", ["algebra", "colon", "selig", "lasenby", "groundtruth",
                                     "trajopt"])
def test_report_section_every_claim_passes(tmp_path, section):
    """``reproduce`` of one section: its claims recorded and every verdict PASS, every
    erratum's two forms evaluated and separated, the report opening with the claim index
    (its counts the ledger's), every figure it shows written."""
    from lietorch_cartan.reproduce import reproduce

    report, ledger = reproduce(tmp_path, [section])
    failed = [(c.label, c.statement, c.error, c.tolerance) for c in ledger.failed]
    assert ledger.claims and not failed, failed
    assert all(e.passed for e in ledger.errata)
    text = report.read_text()
    title = importlib.import_module(f"lietorch_cartan.reproduce.{section}").TITLE
    n = len(ledger.claims)
    assert text.index("## Claim index") < text.index("## Errata") < text.index(f"## {title}")
    assert f"| **all** | {n} | {n} | 0 |" in text  # the index's counts are the ledger's
    assert sum(line.endswith("| PASS |") for line in text.splitlines()) == n  # one row each
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert all((tmp_path / f).stat().st_size > 10_000 for f in figures), figures
