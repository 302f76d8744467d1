"""Selig's closed-form families: the solver reproduces each one from its initial conditions,
the counter-examples are not stationary, the paper's velocity formulas equal Ġ G⁻¹, and the
Frenet–Serret/Bishop motions agree with scipy's integration of the frame equations."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate

from lietorch_cartan.curves import closed_form as cf
from lietorch_cartan.curves.invariants import first_integral, inner
from lietorch_cartan.curves.stationary import integrate_stationary_acceleration
from lietorch_cartan.groups import SE3

EXAMPLES = cf.examples()
IDS = [f"{e.name} ({e.group.__name__}, eq {e.equation})" for e in EXAMPLES]
TS = jnp.linspace(0.0, 2.0, 21)
DT = 2.0 / 1900  # the samples fall between steps: dense output is exercised


@functools.cache
def _jet_samples(i):
    """(G, V, V̇, V̈) of example i at TS: derivatives by jacfwd of the closed-form V(t), or the
    closed-form jet of the frame motions."""
    return cf.example_jet(EXAMPLES[i], TS)


@functools.cache
def _integrator(group):
    del group  # one compiled integrator per group class (jit caches by argument structure)
    return jax.jit(lambda G0, V0, dV0, ddV0: integrate_stationary_acceleration(
        G0, V0, dV0, ddV0, TS, dt=DT))


def _solve_from_closed_form(i):
    G, V, dV, ddV = _jet_samples(i)
    # strong float64 leaves, so that every example of a group hits the same compiled integrator
    y0 = jax.tree_util.tree_map(lambda x: jnp.array(x[0], dtype=jnp.float64), (G, V, dV, ddV))
    return _integrator(EXAMPLES[i].group)(*y0)


@pytest.mark.parametrize("i", [i for i, e in enumerate(EXAMPLES) if e.stationary],
                         ids=[n for n, e in zip(IDS, EXAMPLES) if e.stationary])
def test_solver_reproduces_closed_form(i):
    G, V, _, _ = _jet_samples(i)
    res = _solve_from_closed_form(i)
    assert bool(res.converged)
    err_G = float(np.abs((res.G @ G.inverse()).log()).max())
    err_V = float(np.abs(res.V - V).max())
    print(IDS[i], "max |log(G_num G_cf^-1)|", err_G, "max |dV|", err_V)
    assert err_G <= 1e-10 and err_V <= 1e-10


@pytest.mark.parametrize("i", range(len(EXAMPLES)), ids=IDS)
def test_stationarity_and_counter_examples(i):
    """G⁻¹V̈G constant (eq. 59) to rounding for the families, off by ≥ 0.1 for the
    counter-examples; the stationary curve from a counter-example's initial data leaves it."""
    G, V, dV, ddV = _jet_samples(i)
    X = first_integral(G, ddV)
    dev = float(np.abs(X - X[0]).max())
    print(IDS[i], "max |X(t) - X(0)|", dev)
    if EXAMPLES[i].stationary:
        assert dev <= 1e-10
    else:
        assert dev >= 0.1
        res = _solve_from_closed_form(i)
        assert float(np.abs((res.G @ G.inverse()).log()).max()) >= 1e-2


@pytest.mark.parametrize("i", [i for i, e in enumerate(EXAMPLES) if e.jet is not None],
                         ids=[n for n, e in zip(IDS, EXAMPLES) if e.jet is not None])
def test_closed_form_jets_match_finite_differences(i):
    """The closed-form V̇, V̈ (eqs. 68–69, 88–89; frame motions: V̇ = Ad(G)ξ̇_b,
    V̈ = Ad(G)(ξ̈_b + [ξ_b, ξ̇_b])) equal central differences of V(t)."""
    ex = EXAMPLES[i]
    t, h = 0.7, 1e-3
    _, V, dV, ddV = ex.jet(jnp.array([t - h, t, t + h]))
    np.testing.assert_allclose((V[2] - V[0]) / (2 * h), dV[1], rtol=0, atol=1e-5)
    np.testing.assert_allclose((V[2] - 2 * V[1] + V[0]) / h**2, ddV[1], rtol=0, atol=1e-5)


@pytest.mark.parametrize("i", [i for i, e in enumerate(EXAMPLES) if e.jet is None
                               or e.equation[:2] in ("66", "86", "91")],
                         ids=[n for n, e in zip(IDS, EXAMPLES) if e.jet is None
                              or e.equation[:2] in ("66", "86", "91")])
def test_paper_velocity_is_spatial_velocity(i):
    """The V(t) of eqs. 62–91 (and eq. 75 for SE(2)) equals vee(dG/dt G⁻¹) by autodiff of G."""
    ex = EXAMPLES[i]
    M = lambda t: ex.curve(t)[0].as_matrix()  # noqa: E731
    ts = TS[::4]
    dM, Mt = jax.jit(jax.vmap(lambda t: (jax.jacfwd(M)(t), M(t))))(ts)
    V_ad = ex.group.vee(dM @ jnp.linalg.inv(Mt))
    V = jax.vmap(lambda t: ex.curve(t)[1])(ts)
    np.testing.assert_allclose(V_ad, V, rtol=0, atol=1e-12)


def _frame_reference(d_of_s, t_end):
    """Columns (e₁, e₂, e₃) of R with Ṙ = R hat(d(s)) and ṗ = R e₁, by scipy DOP853."""

    def rhs(s, y):
        R = y[:9].reshape(3, 3)
        d = d_of_s(s)
        W = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        return np.concatenate([(R @ W).ravel(), R[:, 0]])

    y0 = np.concatenate([np.eye(3).ravel(), np.zeros(3)])
    sol = scipy.integrate.solve_ivp(rhs, (0, t_end), y0, method="DOP853", rtol=1e-13,
                                    atol=1e-14, dense_output=True)
    return sol.sol


@pytest.mark.parametrize("which", ["frenet", "bishop"])
def test_frame_motions_against_scipy(which):
    if which == "frenet":  # Fig. 3: κ = t/2 + 1, τ = t, Frenet frame (t | n | b), eqs. 94–96
        d = lambda s: (s, 0.0, 1.0 + 0.5 * s)  # noqa: E731
        G = cf.frenet_serret_motion(TS, jet=True)[0]
    else:  # k₁ = 1 + s/2, k₂ = 1/2 − s/4, Bishop frame (t | n₁ | n₂), eqs. 103–105
        d = lambda s: (0.0, -(0.5 - 0.25 * s), 1.0 + 0.5 * s)  # noqa: E731
        G = cf.bishop_motion(TS, jet=True)[0]
    ref = _frame_reference(d, 2.0)
    y = ref(np.asarray(TS)).T
    np.testing.assert_allclose(G.rotation.as_matrix().reshape(-1, 9), y[:, :9], atol=1e-11)
    np.testing.assert_allclose(G.translation, y[:, 9:], atol=1e-11)


def test_bishop_stationary_curve_lies_on_a_sphere():
    """§10: k₁, k₂ linear with α₀β₁ − α₁β₀ = w ≠ 0 ⇒ the curve lies on a sphere (Bishop 1975)."""
    G = cf.bishop_motion(TS, jet=True)[0]
    p = np.asarray(G.translation)
    A = np.concatenate([2 * p, np.ones((len(p), 1))], axis=1)
    sol, *_ = np.linalg.lstsq(A, np.sum(p * p, axis=1), rcond=None)
    c = sol[:3]
    r = np.linalg.norm(p - c, axis=1)
    assert np.ptp(r) <= 1e-9 * r.mean()
    # and a Frenet–Serret curve of the same kind is not spherical (a contrast for the test)
    Gf = cf.frenet_serret_motion(TS, jet=True)[0]
    pf = np.asarray(Gf.translation)
    A = np.concatenate([2 * pf, np.ones((len(pf), 1))], axis=1)
    solf, *_ = np.linalg.lstsq(A, np.sum(pf * pf, axis=1), rcond=None)
    rf = np.linalg.norm(pf - solf[:3], axis=1)
    assert np.ptp(rf) >= 1e-3 * rf.mean()


def test_eq91_condition_on_screws():
    """Eq. 91: perpendicular meeting axes ⇔ s₁ᵀ Q_p s₂ = 0 for all p (pitches arbitrary)."""
    meet = (cf.screw(jnp.array([1.0, 0, 0]), [0.2, 0.3, -0.1], 0.0),
            cf.screw(jnp.array([0, 0, 1.2]), [0.2, 0.3, -0.1], 0.5))
    offset = (cf.screw(jnp.array([1.0, 0, 0]), [0.0, 0.0, 0.0], 0.0),
              cf.screw(jnp.array([0, 0, 1.2]), [0.0, 0.6, 0.0], 0.5))
    for alpha, beta in [(1.0, 0.0), (0.0, 1.0), (0.7, -1.3)]:
        assert abs(float(inner(SE3, *meet, alpha, beta))) < 1e-15
    assert abs(float(inner(SE3, *offset, 0.0, 1.0))) > 0.1


def test_embedded_planar_motion_matches_se2():
    G2, V2 = cf.planar_motion(TS, 0.9, 0.1, A=0.5, gamma=0.2, B=0.3, r=0.4, delta=-0.6)
    G3, V3 = cf.planar_motion(TS, 0.9, 0.1, A=0.5, gamma=0.2, B=0.3, r=0.4, delta=-0.6,
                              embed=True)
    M2, M3 = np.asarray(G2.as_matrix()), np.asarray(G3.as_matrix())
    np.testing.assert_allclose(M3[:, :2, :2], M2[:, :2, :2], atol=1e-14)
    np.testing.assert_allclose(M3[:, :2, 3], M2[:, :2, 2], atol=1e-14)
    np.testing.assert_allclose(V3[:, 2:5], V2, atol=1e-14)
