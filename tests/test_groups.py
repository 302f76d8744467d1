"""Lie groups against independent references: scipy (expm, Rotation, Slerp), Pinocchio,
finite differences, jacfwd/jacrev, power series, and the group axioms (also as hypothesis
properties); retract/local, adjoint_action, batch indexing. Gradients on the singular set:
test_singular_gradients.py; bad input: test_input_validation.py."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from lietorch_cartan import SE2, SE3, SO3, SU2, DualQuaternion
from lietorch_cartan.groups import LieGroup, pauli_basis

GROUPS = [SO3, SU2, SE3, SE2, DualQuaternion]
BATCHES = [(), (1,), (3, 1, 2)]
PI = math.pi
rng = np.random.default_rng(0)


def run_fast(f, *args):
    """jit f, compile without LLVM optimisation (results are the same; compiling is ~2.5×
    faster, which is what dominates these tests on a small CPU), and call it."""
    lowered = jax.jit(f).lower(*args)
    return lowered.compile(compiler_options={"xla_backend_optimization_level": 0})(*args)


def rot_dim(G):
    return 1 if G is SE2 else 3


def tangents(G, n=24, theta_max=PI - 1e-6, seed=0):
    """Random tangents with |ω| ≤ theta_max, plus θ = 0, 1e-8, 1e-4, 0.5, 1 and π − 1e-6."""
    r = np.random.default_rng(seed)
    d, k = G.tangent_dim, rot_dim(G)
    xi = r.normal(size=(n, d))
    axis = xi[:, :k] / np.linalg.norm(xi[:, :k], axis=-1, keepdims=True)
    theta = np.concatenate([[0.0, 1e-8, 1e-4, 0.5, 1.0, theta_max], r.uniform(0, theta_max, n - 6)])
    xi[:, :k] = axis * theta[:, None]
    return jnp.asarray(xi)


def matrices(g):
    """A group element as a comparable matrix (SU2: its complex matrix)."""
    return np.asarray(g.as_matrix())


def params(g):
    return np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(g)])


def sample(G, shape, seed=0):
    return G.sample_uniform(jax.random.PRNGKey(seed), shape)


# ---- shapes, broadcasting ------------------------------------------------------------------


@pytest.mark.parametrize("G", GROUPS)
@pytest.mark.parametrize("shape", BATCHES)
def test_batch_shapes(G, shape):
    """Output shapes of every operation (traced with jax.eval_shape: no compilation)."""
    d = G.tangent_dim

    def everything(xi, p, key):
        g = G.exp(xi)
        return {
            "log": g.log(), "compose": (g @ g.inverse()).log(), "act": g @ p,
            "adjoint": g.adjoint(), "ad": G.ad(xi), "J_l": G.jacobian_left(xi),
            "J_r": G.jacobian_right(xi), "J_l⁻¹": G.jacobian_left_inverse(xi),
            "J_r⁻¹": G.jacobian_right_inverse(xi), "vee": G.vee(G.hat(xi)),
            "identity": G.identity(shape).log(), "sample": G.sample_uniform(key, shape).log(),
            "from_matrix": G.from_matrix(g.as_matrix()).log(),
            "interpolate": g.interpolate(g, 0.5).log(), "normalize": g.normalize().log(),
        }

    xi = jax.ShapeDtypeStruct(shape + (d,), jnp.float64)
    p = jax.ShapeDtypeStruct(shape + G.point_shape, jnp.float64)
    out = jax.eval_shape(everything, xi, p, jax.random.PRNGKey(0))
    want = {"act": shape + G.point_shape}
    for k in ("adjoint", "ad", "J_l", "J_r", "J_l⁻¹", "J_r⁻¹"):
        want[k] = shape + (d, d)
    for k, v in out.items():
        assert v.shape == want.get(k, shape + (d,)), (k, v.shape)
    assert G.exp(jnp.zeros(shape + (d,))).batch_shape == shape


@pytest.mark.parametrize("G", GROUPS)
def test_broadcasting_compose(G):
    a = sample(G, (3, 1), 1)
    b = sample(G, (4,), 2)
    ab = a @ b
    assert ab.batch_shape == (3, 4)
    want = np.einsum("iab,jbc->ijac", matrices(a)[:, 0], matrices(b))
    np.testing.assert_allclose(matrices(ab), want, atol=1e-12)


# ---- axioms ------------------------------------------------------------------------------------


@pytest.mark.parametrize("G", GROUPS)
def test_group_axioms(G):
    a, b, c = (G.exp(tangents(G, seed=s)) for s in (1, 2, 3))
    e = G.identity((24,))
    tol = 1e-12
    np.testing.assert_allclose(matrices((a @ b) @ c), matrices(a @ (b @ c)), atol=tol)
    np.testing.assert_allclose(params(a @ e), params(a), atol=tol)
    np.testing.assert_allclose(params(e @ a), params(a), atol=tol)
    np.testing.assert_allclose(params(a @ a.inverse()), params(e), atol=tol)
    np.testing.assert_allclose(params(a.inverse() @ a), params(e), atol=tol)
    # composition is the matrix product, the action is the matrix action
    np.testing.assert_allclose(matrices(a @ b), matrices(a) @ matrices(b), atol=tol)
    if G is not SU2:
        p = rng.normal(size=(24,) + G.point_shape)
        M = matrices(a)
        if M.shape[-1] == p.shape[-1]:
            want = np.einsum("nij,nj->ni", M, p)
        else:  # homogeneous coordinates
            want = np.einsum("nij,nj->ni", M, np.concatenate([p, np.ones((24, 1))], -1))[:, :-1]
        np.testing.assert_allclose(np.asarray(a @ p), want, atol=tol)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-4, 4), min_size=6, max_size=6),
       st.lists(st.floats(-4, 4), min_size=6, max_size=6),
       st.lists(st.floats(-4, 4), min_size=3, max_size=3))
def test_se3_axioms_hypothesis(x, y, p):
    a, b = SE3.exp(jnp.asarray(x)), SE3.exp(jnp.asarray(y))
    p = jnp.asarray(p)
    np.testing.assert_allclose((a @ b) @ p, a @ (b @ p), atol=1e-11)
    np.testing.assert_allclose(a.inverse() @ (a @ p), p, atol=1e-11)
    np.testing.assert_allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix(), atol=1e-11)


# ---- round trips ---------------------------------------------------------------------------


@pytest.mark.parametrize("G", GROUPS)
def test_log_exp_roundtrip(G):
    xi = tangents(G)
    np.testing.assert_allclose(G.exp(xi).log(), xi, atol=1e-12, rtol=1e-9)
    tiny = G.exp(xi[1]).log()  # θ = 1e-8 keeps its relative accuracy
    np.testing.assert_allclose(tiny, xi[1], rtol=1e-14, atol=1e-22)


@pytest.mark.parametrize("G", [SU2, DualQuaternion])
def test_log_exp_roundtrip_double_cover(G):
    """No folding: θ up to 2π − 1e-6 comes back."""
    xi = tangents(G, theta_max=2 * PI - 1e-6)
    np.testing.assert_allclose(G.exp(xi).log(), xi, atol=1e-9)


@pytest.mark.parametrize("G", GROUPS)
def test_exp_log_roundtrip(G):
    g = sample(G, (64,))
    np.testing.assert_allclose(matrices(G.exp(g.log())), matrices(g), atol=1e-12)
    if G in (SU2, DualQuaternion):  # the sign survives
        np.testing.assert_allclose(params(G.exp(g.log())), params(g), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
def test_from_matrix_roundtrip(G):
    g = G.exp(tangents(G))
    h = G.from_matrix(g.as_matrix())
    np.testing.assert_allclose(matrices(h), matrices(g), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
def test_hat_vee(G):
    xi = tangents(G)
    np.testing.assert_allclose(G.vee(G.hat(xi)), xi, atol=1e-15)


def test_so3_log_at_pi():
    """θ = π exactly: log returns a rotation vector of length π whose exp is the rotation."""
    for axis in np.eye(3):
        R = SO3.exp(PI * jnp.asarray(axis))
        w = R.log()
        assert abs(np.linalg.norm(w) - PI) < 1e-12
        np.testing.assert_allclose(SO3.exp(w).as_matrix(), R.as_matrix(), atol=1e-12)


# ---- independent references: expm, scipy Rotation, Pinocchio -------------------------------


@pytest.mark.parametrize("G", GROUPS)
def test_exp_equals_expm_of_hat(G):
    xi = tangents(G, theta_max=2 * PI - 1e-3)
    got = matrices(G.exp(xi))
    want = np.stack([sla.expm(np.asarray(X)) for X in G.hat(xi)])
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_so3_against_scipy_rotation():
    xi = np.array(tangents(SO3))
    R = SO3.exp(xi)
    sp = Rotation.from_rotvec(xi)
    np.testing.assert_allclose(R.as_matrix(), sp.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(R.log(), sp.as_rotvec(), atol=1e-12)
    qs = sp.as_quat()  # scalar last, w ≥ 0
    np.testing.assert_allclose(SO3(np.roll(qs, 1, -1)).as_matrix(), sp.as_matrix(), atol=1e-14)
    M = Rotation.random(50, random_state=1).as_matrix()
    np.testing.assert_allclose(SO3.from_matrix(M).as_matrix(), M, atol=1e-14)
    q = np.roll(Rotation.from_matrix(M).as_quat(), 1, -1)
    q_ours = np.asarray(SO3.from_matrix(M).wxyz)
    np.testing.assert_allclose(np.abs(np.sum(q * q_ours, -1)), 1.0, atol=1e-14)
    # inverse, composition and the action
    a, b = Rotation.random(20, random_state=2), Rotation.random(20, random_state=3)
    A, B = SO3(np.roll(a.as_quat(), 1, -1)), SO3(np.roll(b.as_quat(), 1, -1))
    np.testing.assert_allclose((A @ B).as_matrix(), (a * b).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(A.inverse().as_matrix(), a.inv().as_matrix(), atol=1e-14)
    p = rng.normal(size=(20, 3))
    np.testing.assert_allclose(A @ p, a.apply(p), atol=1e-14)


def test_so3_exp_large_angles():
    """The argument reduction of the sin/cos series (θ up to 1e3) against scipy."""
    r = np.random.default_rng(3)
    xi = r.normal(size=(64, 3))
    xi *= np.geomspace(1.0, 1e3, 64)[:, None] / np.linalg.norm(xi, axis=-1, keepdims=True)
    np.testing.assert_allclose(SO3.exp(xi).as_matrix(), Rotation.from_rotvec(xi).as_matrix(),
                               atol=1e-12)
    R32 = SO3.exp(jnp.asarray(xi, jnp.float32)).as_matrix()
    want = Rotation.from_rotvec(np.asarray(jnp.asarray(xi, jnp.float32), np.float64)).as_matrix()
    np.testing.assert_allclose(R32, want, atol=2e-4)  # float32 θ = 1e3 carries 6e-5 rounding


def _swap(J):
    """(v, ω) ↔ (ω, v) block permutation of a 6×6 matrix."""
    P = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
    return P @ J @ P


def _series_jr(G, x, inverse=False):
    """J_r(ξ) = Σ (−ad ξ)ᵏ/(k+1)! summed directly (|θ| ≤ π, 60 terms), or its inverse."""
    ad = -np.asarray(G.ad(x))
    J = sum(np.linalg.matrix_power(ad, k) / math.factorial(k + 1) for k in range(60))
    return np.linalg.inv(J) if inverse else J


def test_against_pinocchio():
    """pin.exp3/log3/Jexp3/Jlog3/exp6/log6/Jexp6/Jlog6 (Pinocchio's Motion is (v, ω); its
    Jexp/Jlog are right Jacobians) agree to 1e-12 on 200 samples, except where Pinocchio
    itself is off: every sample is also compared with an independent reference (the tangent
    the element was made from, scipy expm, the power series of J_r), which we match to 1e-13;
    a disagreement > 1e-12 must be Pinocchio's own error against that reference (found:
    Jexp6 ≈ 2e-11 at θ ≈ 0.013 and log3/log6/Jlog ≈ 2e-12 near θ = π − 0.015)."""
    W = np.asarray(tangents(SO3, n=200))
    X = np.asarray(tangents(SE3, n=200, seed=5))
    R, T = SO3.exp(W), SE3.exp(X)
    ours = {
        "exp3": np.asarray(R.as_matrix()), "log3": np.asarray(SO3.from_matrix(R.as_matrix()).log()),
        "Jexp3": np.asarray(SO3.jacobian_right(W)), "Jlog3": np.asarray(SO3.jacobian_right_inverse(W)),
        "exp6": np.asarray(T.as_matrix()), "log6": np.asarray(SE3.from_matrix(T.as_matrix()).log()),
        "Jexp6": np.asarray(SE3.jacobian_right(X)), "Jlog6": np.asarray(SE3.jacobian_right_inverse(X)),
    }
    pins = {k: [] for k in ours}
    refs = {k: [] for k in ours}
    for w, x in zip(W, X):
        Rp = pin.exp3(w)
        m = pin.Motion(x[3:], x[:3])
        M = pin.exp6(m)
        lg = pin.log6(M).vector
        pins["exp3"].append(Rp), pins["log3"].append(pin.log3(Rp))
        pins["Jexp3"].append(pin.Jexp3(w)), pins["Jlog3"].append(pin.Jlog3(Rp))
        pins["exp6"].append(M.homogeneous), pins["log6"].append(np.r_[lg[3:], lg[:3]])
        pins["Jexp6"].append(_swap(pin.Jexp6(m))), pins["Jlog6"].append(_swap(pin.Jlog6(M)))
        refs["exp3"].append(sla.expm(np.asarray(SO3.hat(w)))), refs["log3"].append(w)
        refs["Jexp3"].append(_series_jr(SO3, w)), refs["Jlog3"].append(_series_jr(SO3, w, True))
        refs["exp6"].append(sla.expm(np.asarray(SE3.hat(x)))), refs["log6"].append(x)
        refs["Jexp6"].append(_series_jr(SE3, x)), refs["Jlog6"].append(_series_jr(SE3, x, True))
    worst = {}
    for k in ours:
        ax = tuple(range(1, ours[k].ndim))
        d_pin = np.abs(ours[k] - np.stack(pins[k])).max(axis=ax)
        d_ref = np.abs(ours[k] - np.stack(refs[k])).max(axis=ax)
        pin_ref = np.abs(np.stack(pins[k]) - np.stack(refs[k])).max(axis=ax)
        assert d_ref.max() < 1e-13, (k, d_ref.max())
        unexplained = (d_pin > 1e-12) & (pin_ref < 0.5 * d_pin)
        assert not unexplained.any(), (k, d_pin[unexplained])
        worst[k] = d_pin.max()
    assert max(worst.values()) < 1e-10, worst


# ---- adjoints ----------------------------------------------------------------------------------


def _conj_vee(G, g, xi):
    """vee(g hat(ξ) g⁻¹) computed with matrices (SU2: complex)."""
    M = matrices(g)
    Minv = np.linalg.inv(M)
    X = np.einsum("nij,njk,nkl->nil", M, np.asarray(G.hat(xi)), Minv)
    return np.asarray(G.vee(X))


@pytest.mark.parametrize("G", GROUPS)
def test_adjoint(G):
    g = sample(G, (24,), 4)
    xi = tangents(G, seed=6)
    Ad = np.asarray(g.adjoint())
    np.testing.assert_allclose(np.einsum("nij,nj->ni", Ad, xi), _conj_vee(G, g, xi), atol=1e-12)
    # exp(Ad ξ) = g exp(ξ) g⁻¹
    lhs = G.exp(jnp.einsum("nij,nj->ni", Ad, xi))
    np.testing.assert_allclose(matrices(lhs), matrices(g @ G.exp(xi) @ g.inverse()), atol=1e-12)
    # Ad is a homomorphism
    h = sample(G, (24,), 5)
    np.testing.assert_allclose((g @ h).adjoint(), Ad @ np.asarray(h.adjoint()), atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
def test_ad_is_matrix_commutator(G):
    x, y = tangents(G, seed=7), tangents(G, seed=8)
    H = lambda v: np.asarray(G.hat(v))  # noqa: E731
    want = np.asarray(G.vee(H(x) @ H(y) - H(y) @ H(x)))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", G.ad(x), y), want, atol=1e-12)


def test_se3_conventions():
    """ad(ξ) = [[Ω, 0], [V, Ω]] (Selig eq. 4), Ad = [[R, 0], [t×R, R]]."""
    xi = jnp.asarray([0.1, 0.2, 0.3, 1.0, -2.0, 0.5])
    A = np.asarray(SE3.ad(xi))
    np.testing.assert_array_equal(A[:3, :3], SO3.hat(xi[:3]))
    np.testing.assert_array_equal(A[3:, 3:], SO3.hat(xi[:3]))
    np.testing.assert_array_equal(A[3:, :3], SO3.hat(xi[3:]))
    np.testing.assert_array_equal(A[:3, 3:], 0)
    T = SE3.exp(xi)
    Ad = np.asarray(T.adjoint())
    R, t = np.asarray(T.rotation.as_matrix()), np.asarray(T.translation)
    np.testing.assert_allclose(Ad[3:, :3], np.cross(t[:, None], R, axis=0), atol=1e-15)
    # pure rotation about the origin then translation: the matrix layout
    M = np.asarray(SE3.from_rotation_translation(SO3.exp(xi[:3]), xi[3:]).as_matrix())
    np.testing.assert_allclose(M[:3, 3], xi[3:])
    np.testing.assert_array_equal(M[3], [0, 0, 0, 1])


# ---- Jacobians ---------------------------------------------------------------------------------


def _left_chart(G):
    return lambda xi, d: (G.exp(xi + d) @ G.exp(xi).inverse()).log()


def _right_chart(G):
    return lambda xi, d: (G.exp(xi).inverse() @ G.exp(xi + d)).log()


def _fd(f, xi, h=1e-6):
    """Central differences of d ↦ f(xi, d) at d = 0, batched over xi: (n, m, d)."""
    cols = [(f(xi, h * e) - f(xi, -h * e)) / (2 * h) for e in np.eye(xi.shape[-1])]
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("G", [SO3, SU2, SE3, SE2])
def test_jacobians_vs_autodiff_and_fd(G):
    """J_l, J_r, their inverses and d log against jacfwd/jacrev/finite differences of the
    group's own exp/log/compose. (DualQuaternion's Jacobians are SE3's functions and its
    exp/compose/log equal SE3's exactly: test_dual_quaternion_se3_conversion.)"""
    xi = tangents(G, n=10, theta_max=3.0, seed=9)
    zero = jnp.zeros_like(xi)
    left, right = _left_chart(G), _right_chart(G)

    def all_jacobians(xi, zero):
        per = lambda f, jac: jax.vmap(jac(f, argnums=1))(xi, zero)  # noqa: E731
        dlog = per(lambda x, d: (G.exp(x) @ G.exp(d)).log(), jax.jacfwd)
        return (per(left, jax.jacfwd), per(right, jax.jacrev), dlog, G.jacobian_left(xi),
                G.jacobian_right(xi), G.jacobian_left_inverse(xi), G.jacobian_right_inverse(xi))

    fwd, rev, dlog, Jl, Jr, Jli, Jri = run_fast(all_jacobians, xi, zero)
    np.testing.assert_allclose(fwd, Jl, atol=1e-10)
    np.testing.assert_allclose(rev, Jr, atol=1e-10)
    np.testing.assert_allclose(_fd(jax.jit(left), xi), Jl, atol=1e-7)
    eye = np.broadcast_to(np.eye(G.tangent_dim), Jl.shape)
    np.testing.assert_allclose(Jli @ Jl, eye, atol=1e-11)
    np.testing.assert_allclose(Jri @ Jr, eye, atol=1e-11)
    # d log(g exp(d))/dd = J_r⁻¹(log g)
    np.testing.assert_allclose(dlog, Jri, atol=1e-10)


@pytest.mark.parametrize("G", GROUPS)
def test_jacobian_power_series(G):
    """J_l = Σ ad^k/(k+1)!, J_l⁻¹ = Σ B_k ad^k/k! (60 terms, θ ≤ 3)."""
    xi = tangents(G, n=12, theta_max=3.0, seed=10)
    ad = np.asarray(G.ad(xi))
    J = sum(np.linalg.matrix_power(ad, k) / math.factorial(k + 1) for k in range(60))
    np.testing.assert_allclose(G.jacobian_left(xi), J, atol=1e-12)
    np.testing.assert_allclose(G.jacobian_left_inverse(xi), np.linalg.inv(J), atol=1e-11)


# ---- float32 accuracy -----------------------------------------------------------------------


def test_float32_accuracy_sweep():
    """Worst relative float32 error over θ ∈ [1e-8, π]: a few ulps (≤ 4 eps) for every function."""
    from lietorch_cartan.reproduce.algebra import float32_accuracy

    worst = float32_accuracy(n_theta=40, n_axes=2)
    eps = float(np.finfo(np.float32).eps)
    bad = {k: v for k, v in worst.items() if v[0] > 4 * eps}
    assert not bad, bad


# ---- jit, vmap, errors -----------------------------------------------------------------------


@pytest.mark.parametrize("G", GROUPS)
def test_jit_and_vmap(G):
    """jit(vmap(f)) == jit(f) on a batch, for every operation. θ ≤ 3: the double covers'
    logs are ill-conditioned near θ = 2π, which (g @ h) may reach for h = from_matrix(g)."""
    xi = tangents(G, n=8, theta_max=3.0, seed=11)
    p = jnp.asarray(rng.normal(size=(8,) + G.point_shape))

    def everything(x, pt):
        g = G.exp(x)
        h = G.from_matrix(g.as_matrix())
        return (g.log(), (g @ h).log(), g @ pt, g.inverse().log(), g.adjoint(), G.ad(x),
                G.jacobian_left(x), G.jacobian_right_inverse(x), G.vee(G.hat(x)),
                g.interpolate(h.inverse(), 0.25).log(), g.normalize().log())

    batched = run_fast(everything, xi, p)  # broadcasting over the batch axis
    for a, b in zip(run_fast(jax.vmap(everything), xi, p), batched):
        np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("G", GROUPS)
def test_bad_input_raises_at_trace_time(G):
    d = G.tangent_dim
    with pytest.raises(ValueError, match=r"exp: xi.*trailing shape"):
        jax.jit(G.exp)(jnp.zeros(d + 1))
    with pytest.raises(TypeError, match="real array"):
        G.exp(jnp.zeros(d, jnp.complex128))
    with pytest.raises(ValueError, match="trailing shape"):
        jax.jit(G.jacobian_left)(jnp.zeros((2, d - 1)))
    g = G.identity()
    with pytest.raises(ValueError, match="points"):
        jax.jit(lambda p: g @ p)(jnp.zeros(G.point_shape[0] + 1))
    other = SO3 if G is not SO3 else SE3
    with pytest.raises(TypeError, match="cannot compose"):
        g @ other.identity()
    with pytest.raises(ValueError, match="from_matrix"):
        G.from_matrix(jnp.zeros((5, 5)))


def test_constructor_validation():
    with pytest.raises(ValueError, match="SO3.wxyz"):
        SO3(jnp.zeros(3))
    with pytest.raises(TypeError, match="SE3.rotation"):
        SE3(jnp.zeros(4), jnp.zeros(3))
    with pytest.raises(TypeError, match="real array"):
        SE2(jnp.zeros(2, jnp.complex64), jnp.zeros(2))


# ---- SU(2) conventions ---------------------------------------------------------------------


def test_pauli_basis_conventions():
    """σ̄₁ = (i/2)σ₁, σ̄₂ = −(i/2)σ₂, σ̄₃ = (i/2)σ₃ give [σ̄₁,σ̄₂] = σ̄₃ (cyclic), σ̄ᵢ² = −I/4.
    With the opposite sign of σ̄₂ the bracket would be −σ̄₃: the issue's sign is the one that
    makes ξ ↦ ξ·σ̄ a Lie-algebra isomorphism of (ℝ³, ×)."""
    s = np.asarray(pauli_basis())
    com = lambda a, b: a @ b - b @ a  # noqa: E731
    for i, j, k in [(0, 1, 2), (1, 2, 0), (2, 0, 1)]:
        np.testing.assert_allclose(com(s[i], s[j]), s[k], atol=1e-16)
        np.testing.assert_allclose(s[i] @ s[i], -0.25 * np.eye(2), atol=1e-16)
    flipped = s.copy()
    flipped[1] = -flipped[1]
    np.testing.assert_allclose(com(flipped[0], flipped[1]), -flipped[2], atol=1e-16)


def test_su2_quaternion_matrix_is_homomorphism():
    """The issue's map q ↦ w I + 2(x σ̄₁ + y σ̄₂ + z σ̄₃) turns the Hamilton product into the
    matrix product (checked directly with the basis, not through SU2.as_matrix)."""
    s = np.asarray(pauli_basis())
    a, b = sample(SU2, (50,), 7), sample(SU2, (50,), 8)

    def mat(q):
        q = np.asarray(q)
        return q[:, 0, None, None] * np.eye(2) + 2 * np.einsum("ni,ijk->njk", q[:, 1:], s)

    np.testing.assert_allclose(mat((a @ b).wxyz), mat(a.wxyz) @ mat(b.wxyz), atol=1e-14)
    np.testing.assert_allclose(mat(a.wxyz), a.as_matrix(), atol=1e-15)


def test_su2_exp_conventions():
    xi = tangents(SU2, theta_max=2 * PI - 1e-3)
    S = SU2.exp(xi)
    theta = np.linalg.norm(xi, axis=-1)
    q = np.asarray(S.wxyz)
    np.testing.assert_allclose(q[:, 0], np.cos(theta / 2), atol=1e-15)
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = np.where(theta[:, None] > 0, np.asarray(xi) / theta[:, None], 0)
    np.testing.assert_allclose(q[:, 1:], np.sin(theta / 2)[:, None] * axis, atol=1e-15)
    np.testing.assert_allclose(S.to_so3().as_matrix(), SO3.exp(xi).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(S.adjoint(), SO3.exp(xi).as_matrix(), atol=1e-14)
    # no folding: exp(θ n) and exp((θ + 2π) n) differ by the sign, same rotation
    n = jnp.asarray([0.0, 0.6, 0.8])
    a, b = SU2.exp(1.0 * n), SU2.exp((1.0 + 2 * PI) * n)
    np.testing.assert_allclose(a.wxyz, -b.wxyz, atol=1e-14)
    np.testing.assert_allclose(a.to_so3().as_matrix(), b.to_so3().as_matrix(), atol=1e-14)
    # log of w < 0 returns θ ∈ (π, 2π]; SO3 folds to θ ≤ π
    g = SU2.exp(4.0 * n)
    assert abs(np.linalg.norm(g.log()) - 4.0) < 1e-12
    assert abs(np.linalg.norm(SO3(g.wxyz).log()) - (2 * PI - 4.0)) < 1e-12
    np.testing.assert_allclose(SU2(-jnp.eye(4)[0]).log(), [2 * PI, 0, 0])
    np.testing.assert_allclose(SU2.exp(SU2(-jnp.eye(4)[0]).log()).wxyz, [-1, 0, 0, 0],
                               atol=1e-15)


def test_su2_from_so3_lift():
    R = sample(SO3, (40,), 9)
    S = SU2.from_so3(R)
    assert np.all(np.asarray(S.wxyz)[:, 0] >= 0)
    np.testing.assert_allclose(S.to_so3().as_matrix(), R.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(SU2.from_matrix(S.as_matrix()).wxyz, S.wxyz, atol=1e-15)


# ---- dual quaternions ------------------------------------------------------------------------


def _dq_mul(a, b):
    """Dual-quaternion product from scipy-free quaternion algebra (independent reference)."""
    def qm(p, q):
        w1, v1, w2, v2 = p[0], p[1:], q[0], q[1:]
        return np.r_[w1 * w2 - v1 @ v2, w1 * v2 + w2 * v1 + np.cross(v1, v2)]
    return (qm(a[0], b[0]), qm(a[0], b[1]) + qm(a[1], b[0]))


def test_dual_quaternion_exp_is_power_series():
    """DualQuaternion.exp(ξ) = Σ Xⁿ/n! with X = ½(ω + εv) in the dual-quaternion algebra."""
    for xi in np.asarray(tangents(DualQuaternion, n=10, seed=12)):
        X = (np.r_[0.0, 0.5 * xi[:3]], np.r_[0.0, 0.5 * xi[3:]])
        term = (np.r_[1.0, 0, 0, 0], np.zeros(4))
        acc = [term[0].copy(), term[1].copy()]
        for n in range(1, 40):
            term = _dq_mul(term, X)
            term = (term[0] / n, term[1] / n)
            acc[0] += term[0]
            acc[1] += term[1]
        D = DualQuaternion.exp(xi)
        np.testing.assert_allclose(D.real, acc[0], atol=1e-13)
        np.testing.assert_allclose(D.dual, acc[1], atol=1e-13)


def test_dual_quaternion_se3_conversion():
    T, U = sample(SE3, (30,), 13), sample(SE3, (30,), 14)
    D, E = DualQuaternion.from_se3(T), DualQuaternion.from_se3(U)
    back = D.to_se3()
    np.testing.assert_array_equal(back.rotation.wxyz, T.rotation.wxyz)
    np.testing.assert_allclose(back.translation, T.translation, atol=1e-15)
    np.testing.assert_allclose((D @ E).as_matrix(), (T @ U).as_matrix(), atol=1e-14)
    p = rng.normal(size=(30, 3))
    np.testing.assert_allclose(D @ p, T @ p, atol=1e-14)
    np.testing.assert_allclose(D.inverse().as_matrix(), T.inverse().as_matrix(), atol=1e-14)
    np.testing.assert_allclose(D.adjoint(), T.adjoint(), atol=1e-14)
    # unit dual quaternion: |r| = 1, r·d = 0; normalize projects onto that
    np.testing.assert_allclose(np.sum(np.asarray(D.real * D.dual), -1), 0, atol=1e-15)
    noisy = DualQuaternion(D.real * 1.1, D.dual * 1.1 + 0.01 * D.real)
    n = noisy.normalize()
    np.testing.assert_allclose(np.linalg.norm(n.real, axis=-1), 1, atol=1e-15)
    np.testing.assert_allclose(np.sum(np.asarray(n.real * n.dual), -1), 0, atol=1e-15)


def test_sclerp():
    a, b = sample(DualQuaternion, (20,), 15), sample(DualQuaternion, (20,), 16)
    np.testing.assert_allclose(a.interpolate(b, 0.0).as_matrix(), a.as_matrix(), atol=1e-13)
    np.testing.assert_allclose(a.interpolate(b, 1.0).as_matrix(), b.as_matrix(), atol=1e-12)
    # constant screw: the midpoint applied twice from a reaches b; agrees with SE3 geodesic
    Ta, Tb = a.to_se3(), b.to_se3()
    for t in (0.25, 0.5, 0.9):
        np.testing.assert_allclose(a.interpolate(b, t).as_matrix(),
                                   Ta.interpolate(Tb, t).as_matrix(), atol=1e-12)
    m = a.interpolate(b, 0.5)
    np.testing.assert_allclose((m @ (a.inverse() @ m)).as_matrix(), b.as_matrix(), atol=1e-12)
    # pure translations interpolate linearly
    A = DualQuaternion.exp(jnp.asarray([0, 0, 0, 1.0, 2, 3]))
    B = DualQuaternion.exp(jnp.asarray([0, 0, 0, -1.0, 0, 1]))
    np.testing.assert_allclose(A.interpolate(B, 0.25).to_se3().translation, [0.5, 1.5, 2.5],
                               atol=1e-15)


# ---- SE(2), interpolation, sampling -------------------------------------------------------------


def test_se2_embeds_in_se3():
    for xi in np.asarray(tangents(SE2, seed=17)):
        M2 = np.asarray(SE2.exp(xi).as_matrix())
        M3 = np.asarray(SE3.exp(np.r_[0, 0, xi[0], xi[1], xi[2], 0]).as_matrix())
        np.testing.assert_allclose(M2[:2, :2], M3[:2, :2], atol=1e-14)
        np.testing.assert_allclose(M2[:2, 2], M3[:2, 3], atol=1e-14)


def test_so3_interpolate_is_slerp():
    r = Rotation.random(2, random_state=3)
    s = Slerp([0, 1], r)
    t = np.linspace(0, 1, 7)
    a = SO3(np.roll(r[0].as_quat(), 1))
    b = SO3(np.roll(r[1].as_quat(), 1))
    got = a.interpolate(b, t)  # t broadcasts to a batch
    np.testing.assert_allclose(got.as_matrix(), s(t).as_matrix(), atol=1e-13)


@pytest.mark.parametrize("G", GROUPS)
def test_interpolate_geodesic(G):
    a, b = sample(G, (10,), 18), sample(G, (10,), 19)
    np.testing.assert_allclose(matrices(a.interpolate(b, 0.0)), matrices(a), atol=1e-12)
    np.testing.assert_allclose(matrices(a.interpolate(b, 1.0)), matrices(b), atol=1e-12)
    m = a.interpolate(b, 0.5)
    np.testing.assert_allclose(matrices(m @ (a.inverse() @ m)), matrices(b), atol=1e-12)


def test_sample_uniform_is_haar():
    """E[R] = 0 and E[R ⊗ R] = I/3 component-wise for Haar rotations (20 000 samples)."""
    R = np.asarray(sample(SO3, (20000,), 20).as_matrix())
    assert np.abs(R.mean(0)).max() < 0.02
    np.testing.assert_allclose((R**2).mean(0), np.full((3, 3), 1 / 3), atol=0.01)
    q = np.asarray(sample(SU2, (100,), 21).wxyz)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1, atol=1e-15)
    assert (q[:, 0] < 0).any()  # SU2 samples cover both sheets


@pytest.mark.parametrize("G", GROUPS)
def test_normalize_and_dtype(G):
    g = sample(G, (5,), 22)
    scaled = {
        SO3: lambda: SO3(1.5 * g.wxyz), SU2: lambda: SU2(1.5 * g.wxyz),
        SE3: lambda: SE3(SO3(1.5 * g.rotation.wxyz), g.translation),
        SE2: lambda: SE2(1.5 * g.unit_complex, g.translation),
        DualQuaternion: lambda: DualQuaternion(1.5 * g.real, 1.5 * g.dual),
    }[G]()
    np.testing.assert_allclose(matrices(scaled.normalize()), matrices(g), atol=1e-14)
    assert G.identity(dtype=jnp.float32).dtype == jnp.float32
    assert G.exp(jnp.zeros(G.tangent_dim, jnp.float32)).log().dtype == jnp.float32
    assert issubclass(G, LieGroup)


# ---- properties (hypothesis) ------------------------------------------------------------------


def _tangent_strategy(G, bound):
    """Tangents with every component in [−bound, bound] (|ω| ≤ √3·bound)."""
    return st.lists(st.floats(-bound, bound), min_size=G.tangent_dim, max_size=G.tangent_dim)


@pytest.mark.parametrize("G", GROUPS)
def test_axioms_hypothesis(G):
    """For random elements a, b, c (|ω| < π) and ξ: exp∘log, log∘exp, inverse, associativity,
    the action, Ad(a) ξ = log(a exp(ξ) a⁻¹) = adjoint() ξ, local∘retract and retract∘local."""
    eye = matrices(G.identity())

    @settings(max_examples=12, deadline=None)
    @given(_tangent_strategy(G, 1.7), _tangent_strategy(G, 1.7), _tangent_strategy(G, 1.7),
           _tangent_strategy(G, 0.5), st.lists(st.floats(-3, 3), min_size=3, max_size=3))
    def check(x, y, z, xi, p):
        x, y, z, xi = (jnp.asarray(v) for v in (x, y, z, xi))
        a, b, c = G.exp(x), G.exp(y), G.exp(z)
        tol = {"atol": 1e-10}
        np.testing.assert_allclose(matrices(G.exp(a.log())), matrices(a), **tol)
        np.testing.assert_allclose(a.log(), x, **tol)
        np.testing.assert_allclose(matrices(a @ a.inverse()), eye, **tol)
        np.testing.assert_allclose(matrices((a @ b) @ c), matrices(a @ (b @ c)), **tol)
        if G is not SU2:
            pt = jnp.asarray(p[: G.point_shape[0]])
            np.testing.assert_allclose((a @ b) @ pt, a @ (b @ pt), **tol)
        Ad = a.adjoint_action(xi)
        np.testing.assert_allclose(Ad, (a @ G.exp(xi) @ a.inverse()).log(), **tol)
        np.testing.assert_allclose(Ad, a.adjoint() @ xi, **tol)
        np.testing.assert_allclose(a.local(a.retract(xi)), xi, **tol)
        np.testing.assert_allclose(matrices(a.retract(a.local(b))), matrices(b), **tol)

    check()


# ---- retract / local / adjoint_action / indexing (issue 14) ---------------------------------


@pytest.mark.parametrize("G", GROUPS)
def test_retract_local_definitions(G):
    """retract(ξ) = g exp(ξ) and local(h) = log(g⁻¹ h) (jaxlie's rplus/rminus), batched and
    broadcast; d retract(ξ)/dξ at 0 is the right-trivialised tangent (g⁻¹ ġ = ξ̇)."""
    g, h = sample(G, (8,), 30), sample(G, (8,), 31)
    xi = tangents(G, n=8, theta_max=2.0, seed=32)
    np.testing.assert_allclose(matrices(g.retract(xi)), matrices(g) @ matrices(G.exp(xi)),
                               atol=1e-12)
    np.testing.assert_allclose(g.local(h), (g.inverse() @ h).log(), atol=0)
    np.testing.assert_allclose(g[0].local(h), jnp.stack([g[0].local(h[i]) for i in range(8)]),
                               atol=1e-13)
    # identity: retract(0) = g, local(g) = 0
    np.testing.assert_allclose(matrices(g.retract(jnp.zeros(G.tangent_dim))), matrices(g),
                               atol=1e-15)
    np.testing.assert_allclose(g.local(g), 0.0, atol=1e-12)


def test_adjoint_action_se3_matches_matrix():
    """The matrix-free SE3 Ad(g) ξ equals adjoint() @ ξ, batched and broadcast."""
    g = sample(SE3, (5, 1), 33)
    xi = jnp.asarray(rng.normal(size=(3, 6)))
    want = np.einsum("...ij,...j->...i", np.asarray(g.adjoint()), np.asarray(xi))
    np.testing.assert_allclose(g.adjoint_action(xi), want, atol=1e-13)


@pytest.mark.parametrize("G", GROUPS)
def test_getitem_broadcasts_like_the_constructor(G):
    """g[i] indexes the broadcast batch: the same as indexing each parameter array after
    broadcasting; Ellipsis, None, slices, integer and boolean arrays, negative and traced
    indices; too many indices refused."""
    g = sample(G, (3, 4), 34)
    leaves = jax.tree_util.tree_leaves(g)
    if G is SE3:  # a rotation shared by the batch (broadcast leaf)
        g = SE3(SO3(leaves[0][0, :1]), leaves[1])
    if G is SE2:
        g = SE2(leaves[0][:1, :1], leaves[1])
    full = [np.broadcast_to(x, (3, 4) + x.shape[-1:]) for x in jax.tree_util.tree_leaves(g)]
    assert g.batch_shape == (3, 4)
    mask = np.array([True, False, True, True])
    s = slice(None)
    # (index, the same index written out for the (3, 4, k) parameter arrays, batch shape)
    for index, numpy_index, shape in [
            (1, (1,), (4,)), ((1, -1), (1, -1), ()), ((..., 2), (s, 2), (3,)),
            ((slice(None, 2), None, 0), (slice(None, 2), None, 0), (2, 1)),
            (np.array([0, 2]), (np.array([0, 2]),), (2, 4)), ((s, mask), (s, mask), (3, 3)),
            (None, (None,), (1, 3, 4)), ((..., None), (s, s, None), (3, 4, 1))]:
        got = g[index]
        assert got.batch_shape == shape, index
        for a, b in zip(jax.tree_util.tree_leaves(got), full):
            np.testing.assert_array_equal(a, b[numpy_index + (s,)])
    traced = jax.jit(lambda g, i: g[i])(g, 2)
    np.testing.assert_array_equal(params(traced), params(g[2]))
    with pytest.raises(IndexError, match=r"3 indices for batch shape \(3, 4\)"):
        g[0, 0, 0]
    with pytest.raises(IndexError, match="one ellipsis"):
        g[..., 0, ...]
