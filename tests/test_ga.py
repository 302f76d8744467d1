"""G3 and conformal GA, rotors from frames, rotor kinematics (Lasenby et al. §1–2)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.spatial.transform import Rotation

from lietorch_cartan import SO3, SU2
from lietorch_cartan.dynamics import rnea
from lietorch_cartan.ga import (PSEUDOSCALAR, Bivector, Multivector, Rotor, Vector,
                                anticommutator, apply_inertia, axis_rotor,
                                angular_acceleration_from_bivector,
                                angular_velocity_from_bivector, body_angular_velocity,
                                commutator, exp, inertial_torque, insect_leg_points, insect_leg_dh,
                                insect_leg_rotors, left_contraction, log, point_acceleration,
                                point_velocity, reciprocal_frame, rotor_from_frames,
                                rotor_from_vectors, spatial_angular_velocity, two_rod_leg)
from lietorch_cartan.ga import conformal as cga
from lietorch_cartan.kinematics import body_poses, frame_pose
from lietorch_cartan.models import Model, Topology
from lietorch_cartan.models import insect_leg as insect_leg_model
from lietorch_cartan.mocap import rotation_error

RNG = np.random.default_rng(20010812)


def mv(n=None):
    shape = (8,) if n is None else (n, 8)
    return Multivector(RNG.normal(size=shape))


def rand_rotors(n):
    return Rotation.random(n, random_state=RNG)


def rotor_of(r: Rotation) -> Rotor:
    return Rotor.from_quaternion(r.as_quat(scalar_first=True))


def same_rotation(a: Rotor, b: Rotor):
    """1 − |⟨a b̃⟩₀| (0 when a = ±b)."""
    return np.max(np.abs(1 - np.abs(np.sum(np.asarray(a.coeffs) * np.asarray(b.coeffs), -1))))


# ---- algebra ------------------------------------------------------------------------------

def test_clifford_relations_and_pseudoscalars():
    e = [Vector(np.eye(3)[i]) for i in range(3)]
    for i in range(3):
        for j in range(3):
            s = anticommutator(e[i], e[j])
            assert float(s) == (1.0 if i == j else 0.0)
    assert np.allclose((PSEUDOSCALAR * PSEUDOSCALAR).coeffs, np.eye(8)[0] * -1)
    # I e_k are the stored bivector basis: B = I b
    b = RNG.normal(size=3)
    assert np.allclose((PSEUDOSCALAR * Vector(b)).coeffs, Bivector(b).full().coeffs)
    # conformal: generator squares (1, 1, 1, 1, −1), anticommute, I² = −1, null n0, n∞
    for g in range(5):
        for h in range(5):
            a, c = cga.vector(np.eye(5)[g]), cga.vector(np.eye(5)[h])
            s = (a * c + c * a)
            val = s if isinstance(s, jax.Array) else s.scalar()
            assert float(val) == (2.0 * (1 if g < 4 else -1) if g == h else 0.0)
    I5 = cga.Conformal(np.ones(1), (31,))
    assert float((I5 * I5)) == -1.0
    n0, ninf = cga.n_origin(), cga.n_inf()
    assert float(n0 | n0) == 0.0 and float(ninf | ninf) == 0.0 and float(n0 | ninf) == -1.0


def test_geometric_product_associative_and_reverse_antiautomorphism():
    a, b, c = mv(50), mv(50), mv(50)
    assert np.allclose(((a * b) * c).coeffs, (a * (b * c)).coeffs, atol=1e-12)
    assert np.allclose((a * b).reverse().coeffs, (b.reverse() * a.reverse()).coeffs, atol=1e-12)
    A = cga.Conformal(RNG.normal(size=(20, 32)), range(32))
    B = cga.Conformal(RNG.normal(size=(20, 32)), range(32))
    C = cga.Conformal(RNG.normal(size=(20, 32)), range(32))
    assert np.allclose(((A * B) * C).coeffs, (A * (B * C)).coeffs, atol=1e-10)


def test_vector_products_against_vector_algebra():
    a, b, c = RNG.normal(size=(3, 100, 3))
    A, Bv, C = Vector(a), Vector(b), Vector(c)
    assert np.allclose(A | Bv, np.sum(a * b, -1), atol=1e-13)
    assert np.allclose((A ^ Bv).coeffs, np.cross(a, b), atol=1e-13)  # a∧b = I(a×b)
    assert np.allclose((A * Bv).coeffs, np.concatenate([np.sum(a * b, -1)[:, None],
                                                        np.cross(a, b)], -1), atol=1e-13)
    # a·(Ib) = b × a; the commutator of a vector with a bivector is the inner product
    B = Bivector(b)
    assert np.allclose((A | B).coeffs, np.cross(b, a), atol=1e-13)
    assert np.allclose(commutator(A, B).coeffs, (A | B).coeffs, atol=1e-13)
    # a⌋(b∧c) = (a·b)c − (a·c)b
    lhs = left_contraction(A, Bv ^ C).coeffs
    rhs = np.sum(a * b, -1)[:, None] * c - np.sum(a * c, -1)[:, None] * b
    assert np.allclose(lhs, rhs, atol=1e-13)
    # bivector commutator: (Ib)×(Ic) = −I(b×c)
    assert np.allclose(commutator(Bivector(b), Bivector(c)).coeffs, -np.cross(b, c), atol=1e-13)
    # (a∧b)∧c = det[a, b, c] I
    tri = ((A ^ Bv) ^ C).coeffs[:, 7]
    assert np.allclose(tri, np.linalg.det(np.stack([a, b, c], 1)), atol=1e-12)


def hamilton(p, q):
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], -1)


def test_even_subalgebra_is_the_quaternions():
    """The map w + B ↦ (w, −B) is a ring isomorphism onto the quaternions (Hamilton product
    and Colón's SU(2) matrices), on arbitrary (non-unit) even multivectors."""
    A, B = Rotor(RNG.normal(size=(200, 4))), Rotor(RNG.normal(size=(200, 4)))
    qa, qb = A.to_quaternion(), B.to_quaternion()
    assert isinstance(A * B, Rotor)
    assert np.allclose((A * B).to_quaternion(), hamilton(qa, qb), atol=1e-12)
    ma, mb = SU2(qa).as_matrix(), SU2(qb).as_matrix()
    assert np.allclose(SU2((A * B).to_quaternion()).as_matrix(), ma @ mb, atol=1e-12)
    assert np.allclose(Rotor.from_quaternion(qa).coeffs, A.coeffs)
    # rotors rotate as the quaternions / scipy, and compose alike
    r1, r2 = rand_rotors(200), rand_rotors(200)
    R1, R2 = rotor_of(r1), rotor_of(r2)
    v = RNG.normal(size=(200, 3))
    assert np.allclose(R1.apply(Vector(v)).coeffs, r1.apply(v), atol=1e-12)
    sandwich = (R1 * Vector(v)) * R1.reverse()
    assert np.allclose(sandwich.full().coeffs[:, 1:4], r1.apply(v), atol=1e-12)
    assert np.allclose(sandwich.full().coeffs[:, [0, 4, 5, 6, 7]], 0, atol=1e-12)
    assert same_rotation(R2 * R1, rotor_of(r2 * r1)) < 1e-14
    assert np.allclose(R1.as_matrix(), r1.as_matrix(), atol=1e-12)
    assert np.allclose(R1.to_so3().as_matrix(), SO3(R1.to_quaternion()).as_matrix())
    assert np.array_equal(Rotor.from_su2(R1.to_su2()).coeffs, R1.coeffs)
    # bivectors rotate as R(a∧b)R̃ = (RaR̃)∧(RbR̃) (eq. 2)
    a, b = RNG.normal(size=(2, 200, 3))
    lhs = R1.apply(Vector(a) ^ Vector(b)).coeffs
    rhs = (R1.apply(Vector(a)) ^ R1.apply(Vector(b))).coeffs
    assert np.allclose(lhs, rhs, atol=1e-12)
    general = R1.apply(Multivector(RNG.normal(size=(200, 8))))
    assert isinstance(general, Multivector)


def test_exp_log():
    b = RNG.normal(size=(300, 3))
    b *= RNG.uniform(0, 3.1, (300, 1)) / np.linalg.norm(b, axis=-1, keepdims=True)  # |b| < π
    B = Bivector(b)

    @jax.jit
    def power_series(B):
        series, term = Rotor.identity((300,)), Rotor.identity((300,))
        for k in range(1, 40):
            term = (term * B) / k
            series = series + term
        return series.coeffs

    assert np.allclose(exp(B).coeffs, power_series(B), atol=1e-13)
    assert np.allclose(log(exp(B)).coeffs, b, atol=1e-12)
    # eq. 1: exp(−Inθ/2) rotates by θ about n (scipy's rotation vector θn)
    n = b / np.linalg.norm(b, axis=-1, keepdims=True)
    theta = RNG.uniform(0, 2 * np.pi, 300)
    R = Rotor.from_axis_angle(n, theta)
    assert same_rotation(R, rotor_of(Rotation.from_rotvec(theta[:, None] * n))) < 1e-14
    # exp∘log on all rotors, including ±1 and near −1 (|b| → π)
    q = np.concatenate([rand_rotors(100).as_quat(scalar_first=True),
                        [[1, 0, 0, 0], [-1, 0, 0, 0], [-1, 1e-9, 0, 0], [1e-12, 1, 0, 0]]])
    Rq = Rotor(q / np.linalg.norm(q, axis=-1, keepdims=True))
    assert np.allclose(exp(log(Rq)).coeffs, Rq.coeffs, atol=1e-12)
    assert np.all(np.linalg.norm(log(Rq).coeffs, axis=-1) <= np.pi + 1e-12)
    # finite gradients at B = 0 (double-where), equal to finite differences nearby
    g = jax.grad(lambda c: jnp.sum(exp(Bivector(c)).coeffs * jnp.arange(1.0, 5.0)))(jnp.zeros(3))
    assert np.allclose(g, [2, 3, 4], atol=1e-12)  # d/db (cos|b|, b sinc|b|) = (0, I) at 0
    tiny = jnp.asarray([1e-9, -2e-9, 0.5e-9])
    check_grads(jax.jit(lambda c: exp(Bivector(c)).coeffs), (tiny,), 1)
    check_grads(jax.jit(lambda c: log(Rotor(c)).coeffs), (jnp.asarray(Rq.coeffs[3]),), 1)


def test_float32_rotors():
    r = rand_rotors(500)
    R64 = rotor_of(r)
    R32 = Rotor(R64.coeffs.astype(jnp.float32))
    assert R32.coeffs.dtype == jnp.float32
    B = log(R32)
    assert B.coeffs.dtype == jnp.float32
    assert same_rotation(Rotor(exp(B).coeffs.astype(jnp.float64)), R64) < 1e-6
    e = RNG.normal(size=(500, 3, 3))
    f = np.stack([r.apply(e[:, k]) for k in range(3)], 1)
    est = rotor_from_frames(e.astype(np.float32), f.astype(np.float32))
    assert est.coeffs.dtype == jnp.float32
    assert same_rotation(Rotor(est.coeffs.astype(jnp.float64)), R64) < 1e-5


def test_rotated_axis_composition_eq4():
    """R₂R₁ = R₁R₂′, R₂ about the rotated axis R₁e₂R̃₁, R₂′ about e₂ (eqs. 3–4)."""
    r1 = rand_rotors(100)
    R1 = rotor_of(r1)
    theta2 = RNG.uniform(-np.pi, np.pi, 100)
    n2 = R1.apply(Vector(np.tile([0.0, 1.0, 0.0], (100, 1)))).coeffs
    R2 = Rotor.from_axis_angle(n2, theta2)
    R2p = axis_rotor(1, theta2)
    assert np.allclose((R2 * R1).coeffs, (R1 * R2p).coeffs, atol=1e-13)


# ---- frames -------------------------------------------------------------------------------

def test_reciprocal_frame():
    e = RNG.normal(size=(200, 3, 3))
    r = reciprocal_frame(e)
    assert np.allclose(np.einsum("nki,nji->nkj", r, e), np.eye(3), atol=1e-10)
    assert np.allclose(r, np.swapaxes(np.linalg.inv(e), -1, -2), atol=1e-10)


def rotated_frames(r: Rotation, e):
    return np.stack([r.apply(e[:, k]) for k in range(3)], 1)


@pytest.mark.parametrize("method", ["eq20", "least_squares"])
def test_rotor_from_frames_exact_including_pi(method):
    n = 400
    axes = RNG.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angle = np.concatenate([RNG.uniform(0, np.pi, n - 100),
                            np.pi - 10.0 ** RNG.uniform(-16, -6, 90), np.full(10, np.pi)])
    r = Rotation.from_rotvec(angle[:, None] * axes)
    e = RNG.normal(size=(n, 3, 3))  # general, non-orthogonal frames
    e[:50] = np.eye(3)
    R = rotor_from_frames(e, rotated_frames(r, e), method=method)
    assert same_rotation(R, rotor_of(r)) < 1e-13
    assert np.allclose(R.as_matrix(), r.as_matrix(), atol=1e-12)
    assert np.all(np.asarray(R.scalar) >= 0)


def test_eq20_reciprocal_sum_and_its_printed_reverse():
    """1 + fₖeᵏ = 4⟨R⟩₀R (eq. 20 as it should read); the printed 1 + eᵏfₖ is 4⟨R⟩₀R̃."""
    r = rand_rotors(50)
    R = rotor_of(r)
    e = RNG.normal(size=(50, 3, 3))
    f = rotated_frames(r, e)
    rec = reciprocal_frame(e)
    fe = sum((Vector(f[:, k]) * Vector(rec[:, k])).coeffs for k in range(3))
    ef = sum((Vector(rec[:, k]) * Vector(f[:, k])).coeffs for k in range(3))
    one = np.eye(4)[0]
    w = np.asarray(R.scalar)[:, None]
    assert np.allclose(one + fe, 4 * w * R.coeffs, atol=1e-12)
    assert np.allclose(one + ef, 4 * w * R.reverse().coeffs, atol=1e-12)


def test_rotor_from_vectors_matches_scipy_align_vectors():
    """Weighted least squares (Davenport/Horn) = scipy's Kabsch on noisy correspondences."""
    for trial in range(20):
        r = Rotation.random(random_state=RNG)
        a = RNG.normal(size=(6, 3))
        b = r.apply(a) + 0.2 * RNG.normal(size=(6, 3))
        w = RNG.uniform(0.1, 2.0, 6)
        ref, _ = Rotation.align_vectors(b, a, weights=w)
        est = rotor_from_vectors(a, b, w)
        assert same_rotation(est, rotor_of(ref)) < 1e-12


def test_rotor_from_frames_noise_and_gradients():
    """Noisy frames: least squares is the nearest rotation of the linear map (Kabsch on
    (eᵏ, fₖ)) and beats the normalised eq. 20 candidate; gradients are finite and right."""
    n, sigma = 300, 0.05
    r = rand_rotors(n)
    e = RNG.normal(size=(n, 3, 3))
    f = rotated_frames(r, e) + sigma * RNG.normal(size=(n, 3, 3))
    ls = rotor_from_frames(e, f, "least_squares")
    cand = rotor_from_frames(e, f, "eq20")
    F = np.einsum("nki,nkj->nij", f, reciprocal_frame(e))
    U, _, Vt = np.linalg.svd(F)
    D = np.ones((n, 3))
    D[:, 2] = np.sign(np.linalg.det(U @ Vt))
    nearest = (U * D[:, None, :]) @ Vt
    assert np.allclose(ls.as_matrix(), nearest, atol=1e-10)
    err = lambda est: np.asarray(rotation_error(est, rotor_of(r)))
    assert np.mean(err(ls)) < np.mean(err(cand))
    check_grads(jax.jit(lambda ff: rotor_from_frames(e[0], ff, "least_squares").coeffs), (f[0],), 1)
    check_grads(jax.jit(lambda ff: rotor_from_frames(e[0], ff, "eq20").coeffs), (f[0],), 1)
    exact = rotated_frames(r[:1], e[:1])[0]
    g = jax.jacobian(lambda ff: rotor_from_frames(e[0], ff, "least_squares").coeffs)(exact)
    assert np.all(np.isfinite(g))  # degenerate lower eigenvalues do not leak NaNs


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="rotor_from_frames: e"):
        rotor_from_frames(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="unknown method"):
        rotor_from_frames(np.eye(3), np.eye(3), method="svd")
    with pytest.raises(ValueError, match="at least 2"):
        rotor_from_vectors(np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="Vector.coeffs"):
        Vector(np.zeros(4))
    with pytest.raises(TypeError, match="Bivector"):
        exp(Vector(np.zeros(3)))
    with pytest.raises(TypeError, match="real"):
        Rotor(np.zeros(4, complex))


# ---- conformal GA -------------------------------------------------------------------------

def test_conformal_incidence_and_meets():
    n = 200
    c1, c2 = RNG.normal(size=(2, n, 3))
    d = np.linalg.norm(c2 - c1, axis=-1)
    r1 = RNG.uniform(0.6, 1.4, n) * d
    r2 = RNG.uniform(0.6, 1.4, n) * d
    x = RNG.normal(size=(n, 3))
    y = RNG.normal(size=(n, 3))
    assert np.allclose(cga.point(x) | cga.point(y), -0.5 * np.sum((x - y) ** 2, -1))
    assert np.allclose(cga.to_euclidean(3.0 * cga.point(x)), x)
    u = RNG.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    on_sphere = c1 + r1[:, None] * u
    assert np.allclose(cga.point(on_sphere) | cga.sphere(c1, r1), 0, atol=1e-12)
    normal = RNG.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    dist = RNG.normal(size=n)
    pl = cga.plane(normal, dist)
    in_plane = np.cross(normal, u) + dist[:, None] * normal
    assert np.allclose(cga.point(in_plane) | pl, 0, atol=1e-12)
    # sphere ∩ sphere ∩ plane through both centres: the circle-intersection formulas
    # (eqs. 29–30) in closed form
    m = np.cross(c2 - c1, RNG.normal(size=(n, 3)))
    m /= np.linalg.norm(m, axis=-1, keepdims=True)
    pi = cga.plane(m, np.sum(m * c1, -1))
    xp, xm, valid = cga.point_pair_points(cga.meet(cga.sphere(c1, r1), cga.sphere(c2, r2), pi))
    reach = (d <= r1 + r2) & (d >= np.abs(r1 - r2))
    assert np.array_equal(np.asarray(valid), reach)
    e_par = (c2 - c1) / d[:, None]
    e_perp = np.cross(m, e_par)
    x_par = (r1**2 - r2**2 + d**2) / (2 * d)
    x_perp = np.sqrt(np.clip((d**2 - (r1 - r2) ** 2) * ((r1 + r2) ** 2 - d**2), 0, None)) / (2 * d)
    ref = [c1 + x_par[:, None] * e_par + s * x_perp[:, None] * e_perp for s in (1, -1)]
    got = np.stack([xp, xm], 1)[reach]
    for k in range(2):
        dists = np.linalg.norm(got - ref[k][reach][:, None], axis=-1).min(-1)
        assert dists.max() < 1e-10
    # circles and lines: their points satisfy X·A = 0
    circle = cga.meet(cga.sphere(c1, r1), pl)
    foot = c1 - (np.sum(c1 * normal, -1) - dist)[:, None] * normal
    rho2 = r1**2 - np.sum((foot - c1) ** 2, -1)
    ok = rho2 > 0
    on_circle = foot + np.sqrt(np.where(ok, rho2, 0))[:, None] * np.cross(normal, u) / \
        np.linalg.norm(np.cross(normal, u), axis=-1, keepdims=True)
    inc = (cga.point(on_circle) | circle).coeffs
    assert np.abs(inc[ok]).max() < 1e-11
    line = cga.meet(pl, pi)
    direction = np.cross(normal, m)
    base = np.linalg.lstsq  # a point on both planes, per sample
    pts = np.stack([base(np.stack([normal[i], m[i]]), np.array([dist[i], np.sum(m[i] * c1[i])]),
                         rcond=None)[0] for i in range(n)])
    on_line = pts + RNG.normal(size=(n, 1)) * direction
    assert np.abs((cga.point(on_line) | line).coeffs).max() < 1e-11
    off_line = on_line + normal
    assert np.abs((cga.point(off_line) | line).coeffs).max() > 0.1


# ---- linkages -----------------------------------------------------------------------------

def two_rod_model(d1, d2) -> Model:
    """Hip: z–x–z revolute joints at the origin (R₁ = Euler ZXZ), knee about y at d₁e₁."""
    top = Topology(parents=(-1, 0, 1, 2), joint_types=("revolute",) * 4,
                   axes=((0, 0, 1.0), (1.0, 0, 0), (0, 0, 1.0), (0, 1.0, 0)),
                   joint_names=("a", "b", "c", "knee"), body_names=("h1", "h2", "thigh", "shank"),
                   frame_names=("ankle",), frame_bodies=(3,), root_name="hip")
    inertia = np.stack([np.zeros((3, 3))] * 2 + [np.eye(3) * 0.01] * 2)
    return Model(top, joint_rotation=np.tile([1.0, 0, 0, 0], (4, 1)),
                 joint_translation=[[0, 0, 0], [0, 0, 0], [0, 0, 0], [d1, 0, 0]],
                 mass=[0, 0, 1.0, 1.0], com=[[0, 0, 0]] * 2 + [[d1 / 2, 0, 0], [d2 / 2, 0, 0]],
                 inertia=inertia, frame_translation=[[d2, 0, 0]])


def test_two_rod_leg_eqs_5_to_7():
    n, d1, d2 = 100, 0.45, 0.43
    q = RNG.uniform(-np.pi, np.pi, (n, 4))
    R1 = axis_rotor(2, q[:, 0]) * axis_rotor(0, q[:, 1]) * axis_rotor(2, q[:, 2])
    x_a = RNG.normal(size=(n, 3))
    x_b, x_c = two_rod_leg(x_a, R1, q[:, 3], d1, d2)
    # eqs. 5–6 with the rotated axis n₂′ = R₁e₂R̃₁
    e1 = np.tile([1.0, 0, 0], (n, 1))
    n2 = R1.apply(Vector(np.tile([0, 1.0, 0], (n, 1)))).coeffs
    R2 = Rotor.from_axis_angle(n2, q[:, 3])
    assert np.allclose(x_b, x_a + d1 * R1.apply(Vector(e1)).coeffs, atol=1e-13)
    assert np.allclose(x_c, x_b + d2 * (R2 * R1).apply(Vector(e1)).coeffs, atol=1e-13)
    # the kinematic-tree forward kinematics
    model = two_rod_model(d1, d2)
    tree = jax.jit(jax.vmap(lambda qq: frame_pose(model, qq, "ankle").translation))(jnp.asarray(q))
    knee = jax.jit(jax.vmap(lambda qq: body_poses(model, qq)[1][3]))(jnp.asarray(q))
    assert np.allclose(tree, x_c - x_a, atol=1e-13)
    assert np.allclose(knee, x_b - x_a, atol=1e-13)


def test_insect_leg_rotor_fk_equals_chain_dh_and_tree():
    n = 500
    ang = RNG.uniform(-np.pi, np.pi, (5, n))
    lengths = np.array([0.3, 0.5, 0.6])
    x_a = RNG.normal(size=(n, 3))
    x_b, x_c, x_p = insect_leg_points(*ang, lengths, x_a)
    phi, theta, psi, alpha, beta = ang
    # eqs. 10–13 with rotors about rotated axes, applied in order R_C R_B R_A
    R_A = insect_leg_rotors(*ang)[0]
    e = [np.tile(np.eye(3)[k], (n, 1)) for k in range(3)]
    e1p = R_A.apply(Vector(e[0])).coeffs
    R_B = Rotor.from_axis_angle(e1p, alpha)
    e1pp = (R_B * R_A).apply(Vector(e[0])).coeffs
    R_C = Rotor.from_axis_angle(e1pp, beta)
    l1, l2, l3 = lengths
    xb = x_a + l1 * R_A.apply(Vector(e[1])).coeffs
    xc = xb + l2 * (R_B * R_A).apply(Vector(e[1])).coeffs
    xp = xc + l3 * (R_C * R_B * R_A).apply(Vector(e[1])).coeffs
    for got, ref in ((x_b, xb), (x_c, xc), (x_p, xp)):
        assert np.allclose(got, ref, atol=1e-13)
    # Euler-angle rotor R_A against scipy (intrinsic z–x–z)
    zxz = Rotation.from_euler("ZXZ", np.stack([phi, theta, psi], 1))
    assert same_rotation(R_A, rotor_of(zxz)) < 1e-14
    # DH form, eq. 15 (ψ̃ = ψ + π/2)
    assert np.allclose(insect_leg_dh(phi, theta, psi + np.pi / 2, alpha, beta, lengths),
                       x_p - x_a, atol=1e-13)
    # the kinematic-tree model
    model = insect_leg_model(*lengths)
    q = jnp.asarray(ang.T)
    foot = jax.jit(jax.vmap(lambda qq: frame_pose(model, qq, "foot").translation))(q)
    joints = jax.jit(jax.vmap(lambda qq: body_poses(model, qq)[1]))(q)
    assert np.allclose(foot, x_p - x_a, atol=1e-13)
    assert np.allclose(joints[:, 3], x_b - x_a, atol=1e-13)
    assert np.allclose(joints[:, 4], x_c - x_a, atol=1e-13)


# ---- bivector kinematics (§2.3–2.4) -------------------------------------------------------

def bivector_path(c):
    return lambda t: c[0] + c[1] * t + c[2] * t**2 + c[3] * jnp.sin(3 * t)


def autodiff_omega(path, t):
    """Ω_S = −2ṘR̃ with Ṙ from forward-mode autodiff through exp (independent of eqs. 43–46)."""
    R, Rd = jax.jvp(lambda s: exp(Bivector(path(s))).coeffs, (t,), (jnp.ones_like(t),))
    return spatial_angular_velocity(Rotor(R), Rotor(Rd)).coeffs


@pytest.mark.parametrize("size", [0.0, 1e-12, 1e-6, 1e-3, 0.1, 0.25, 0.26, 1.0, 3.0, np.pi - 1e-4])
def test_angular_velocity_and_acceleration_from_bivector(size):
    """Eqs. 42–47 against autodiff through exp, over |B| = θ/2 from 0 to near π."""
    c = RNG.normal(size=(4, 3))
    n0 = np.linalg.norm(c[0])
    c[0] = c[0] / n0 * size
    path = bivector_path(jnp.asarray(c))
    t = jnp.asarray(0.0)
    B = Bivector(path(t))
    Bd = Bivector(jax.jvp(path, (t,), (1.0,))[1])
    Bdd = Bivector(jax.jvp(lambda s: jax.jvp(path, (s,), (1.0,))[1], (t,), (1.0,))[1])
    w = angular_velocity_from_bivector(B, Bd).coeffs
    wd = angular_acceleration_from_bivector(B, Bd, Bdd).coeffs
    w_ref = autodiff_omega(path, t)
    wd_ref = jax.jvp(lambda s: autodiff_omega(path, s), (t,), (1.0,))[1]
    assert np.allclose(w, w_ref, atol=1e-13, rtol=1e-12)
    assert np.allclose(wd, wd_ref, atol=1e-12, rtol=1e-11)
    # eq. 32: ḟₖ = fₖ × Ω_S for the frame fₖ = R eₖ R̃
    for k in range(3):
        fk = lambda s: exp(Bivector(path(s))).apply(Vector(jnp.eye(3)[k])).coeffs
        fdot = jax.jvp(fk, (t,), (1.0,))[1]
        assert np.allclose(fdot, commutator(Vector(fk(t)), Bivector(w)).coeffs, atol=1e-12)


def fd_jacobian(f, x, h=1e-6):
    return np.stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))], -1)


def test_bivector_kinematics_gradients_at_zero():
    """Forward and reverse derivatives w.r.t. B are finite at B = 0 (the series branch) and
    equal central finite differences there and on the closed-form branch."""
    Bd, Bdd = jnp.asarray([0.3, -0.2, 0.5]), jnp.asarray([-0.1, 0.4, 0.2])
    f = jax.jit(lambda b: angular_acceleration_from_bivector(Bivector(b), Bivector(Bd),
                                                             Bivector(Bdd)).coeffs)
    g = jax.jit(lambda b: angular_velocity_from_bivector(Bivector(b), Bivector(Bd)).coeffs)
    modes = ((f, (jax.jacfwd,)), (g, (jax.jacfwd, jax.jacrev)))  # (f's reverse: slow compile)
    for fn, transforms in modes:
        for transform in transforms:
            jac = jax.jit(transform(fn))
            for b in (jnp.zeros(3), jnp.asarray([0.3, 0.1, -0.2])):
                assert np.allclose(jac(b), fd_jacobian(fn, b), atol=1e-8)


def test_body_velocity_and_point_kinematics():
    c = jnp.asarray(RNG.normal(size=(4, 3)))
    path = bivector_path(c)
    x = jnp.asarray(RNG.normal(size=3))
    d = lambda t: jnp.asarray([0.1, 0.2, -0.3]) * t**2 + jnp.sin(t)
    t = jnp.asarray(0.7)
    R, Rd = jax.jvp(lambda s: exp(Bivector(path(s))).coeffs, (t,), (1.0,))
    R, Rd = Rotor(R), Rotor(Rd)
    ws, wb = spatial_angular_velocity(R, Rd), body_angular_velocity(R, Rd)
    assert np.allclose(R.apply(wb).coeffs, ws.coeffs, atol=1e-13)  # eq. 37
    y = lambda s: exp(Bivector(path(s))).apply(Vector(x)).coeffs + d(s)
    yd = jax.jvp(y, (t,), (1.0,))[1]
    ydd = jax.jvp(lambda s: jax.jvp(y, (s,), (1.0,))[1], (t,), (1.0,))[1]
    dd = jax.jvp(d, (t,), (1.0,))[1]
    ddd = jax.jvp(lambda s: jax.jvp(d, (s,), (1.0,))[1], (t,), (1.0,))[1]
    wsd = jax.jvp(lambda s: autodiff_omega(path, s), (t,), (1.0,))[1]
    assert np.allclose(point_velocity(y(t), d(t), ws, dd), yd, atol=1e-12)  # eq. 39
    assert np.allclose(point_acceleration(y(t), d(t), ws, Bivector(wsd), ddd), ydd, atol=1e-12)


def test_inertial_torque_eq41_against_newton_euler_and_rnea():
    """τ = R[𝓘(Ω_B)×Ω_B + 𝓘(Ω̇_B)]R̃ equals L̇ (autodiff), Euler's equations and the toolkit's
    Newton–Euler recursion (rnea) for a body on three revolute joints; the opposite sign of
    the commutator term fails."""
    r = RNG.normal(size=(5, 3))  # a rigid body's inertia: five unit point masses (+ a sphere)
    J = np.sum(np.einsum("ki,ki->k", r, r)[:, None, None] * np.eye(3) - r[:, :, None] * r[:, None, :],
               axis=0) + np.eye(3)
    # a body spun by z–y–x revolute joints at its centre of mass
    top = Topology(parents=(-1, 0, 1), joint_types=("revolute",) * 3,
                   axes=((0, 0, 1.0), (0, 1.0, 0), (1.0, 0, 0)), joint_names=("z", "y", "x"),
                   body_names=("g1", "g2", "body"))
    model = Model(top, joint_rotation=np.tile([1.0, 0, 0, 0], (3, 1)),
                  joint_translation=np.zeros((3, 3)), mass=[0, 0, 2.0], com=np.zeros((3, 3)), inertia=[np.zeros((3, 3))] * 2 + [J])

    @jax.jit
    def quantities(q, qd, qdd):
        def path(s):
            a = q + qd * s + 0.5 * qdd * s**2
            return (axis_rotor(2, a[0]) * axis_rotor(1, a[1]) * axis_rotor(0, a[2])).coeffs

        def omegas(s):
            R, Rd = jax.jvp(path, (s,), (jnp.ones_like(s),))
            return body_angular_velocity(Rotor(R), Rotor(Rd)).coeffs

        t = jnp.zeros((), q.dtype)
        R = Rotor(path(t))
        wb = omegas(t)
        wbd = jax.jvp(omegas, (t,), (jnp.ones_like(t),))[1]
        tau = inertial_torque(R, J, Bivector(wb), Bivector(wbd)).coeffs
        L = lambda s: Rotor(path(s)).apply(apply_inertia(J, Bivector(omegas(s)))).coeffs
        L_dot = jax.jvp(L, (t,), (jnp.ones_like(t),))[1]
        wrong = R.apply(Bivector(-commutator(apply_inertia(J, Bivector(wb)), Bivector(wb)).coeffs
                                 + J @ wbd)).coeffs
        axes = jnp.stack([jnp.eye(3)[2],
                          axis_rotor(2, q[0]).apply(Vector(jnp.eye(3)[1])).coeffs,
                          R.apply(Vector(jnp.eye(3)[0])).coeffs])
        return R.as_matrix(), wb, wbd, tau, L_dot, wrong, axes

    inverse_dynamics = jax.jit(lambda q, qd, qdd: rnea(model, q, qd, qdd, gravity=jnp.zeros(3)))
    for trial in range(10):
        q, qd, qdd = (jnp.asarray(RNG.normal(size=3)) for _ in range(3))
        Rm, wb, wbd, tau, L_dot, wrong, axes = quantities(q, qd, qdd)
        euler = Rm @ (J @ wbd + np.cross(wb, J @ wb))
        assert np.allclose(tau, euler, atol=1e-12)
        assert np.allclose(tau, L_dot, atol=1e-12)
        assert not np.allclose(wrong, euler, atol=1e-6)
        assert np.allclose(inverse_dynamics(q, qd, qdd), axes @ tau, atol=1e-11)  # τ_j = axis_j · τ
