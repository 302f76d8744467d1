"""Kinematics: poses and Jacobians vs Pinocchio and autodiff, Cartan connections (Colón) vs
Pinocchio's spatial velocities/accelerations, Craig's example, the insect leg, and the su(2)
representation vs complex 2×2 matrices."""

import jax
import jax.numpy as jnp
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from lietorch_cartan.algebra import bracket_so3, bracket_su2
from lietorch_cartan.groups import SU2
from lietorch_cartan.kinematics import (body_poses, cartan_connections, forward_kinematics,
                                        frame_jacobian, frame_pose, frame_poses)
from lietorch_cartan.kinematics._representation import SO3Representation, SU2Representation
from lietorch_cartan.models import (insect_leg, pinocchio_configuration, pinocchio_indices,
                                    planar_2link, random_tree)


def pin_setup(case, seed):
    model, pm = case.model, case.pin_model
    rng = np.random.default_rng(seed)
    q, qd, qdd = rng.uniform(-np.pi, np.pi, model.nq), rng.normal(size=model.nv), rng.normal(
        size=model.nv)
    _, _, iv = pinocchio_indices(model, pm)
    P = np.zeros((model.nv, pm.nv))
    P[np.arange(model.nv), iv] = 1.0
    return model, pm, pm.createData(), q, qd, qdd, P


@pytest.mark.parametrize("name", ["panda", "talos"])
def test_poses_vs_pinocchio(robot_zoo, name):
    model, pm, pd, q, _, _, _ = pin_setup(robot_zoo(name), 0)
    pin.framesForwardKinematics(pm, pd, pinocchio_configuration(model, pm, q))
    bodies = forward_kinematics(model, q).as_matrix()
    for i, jname in enumerate(model.joint_names):
        np.testing.assert_allclose(bodies[i], pd.oMi[pm.getJointId(jname)].homogeneous,
                                   atol=1e-14)
    frames = frame_poses(model, q).as_matrix()
    for k, fname in enumerate(model.topology.frame_names):
        np.testing.assert_allclose(frames[k], pd.oMf[pm.getFrameId(fname)].homogeneous,
                                   atol=1e-14)
    R, p = body_poses(model, q, "su2")  # the quaternion and matrix paths agree
    Rm, pm_ = body_poses(model, q, "so3")
    np.testing.assert_allclose(SU2(R).to_so3().as_matrix(), Rm, atol=1e-15)
    np.testing.assert_allclose(p, pm_, atol=1e-15)


def test_frame_jacobians(robot_zoo):
    model, pm, pd, q, _, _, P = pin_setup(robot_zoo("panda"), 1)
    pq = pinocchio_configuration(model, pm, q)
    pin.computeJointJacobians(pm, pd, pq)
    pin.updateFramePlacements(pm, pd)
    frame = "panda_hand_tcp"  # merged by fixed joints: an offset frame on the last body
    fid = pm.getFrameId(frame)
    refs = {"spatial": pin.WORLD, "body": pin.LOCAL, "world_aligned": pin.LOCAL_WORLD_ALIGNED}
    for velocity, ref in refs.items():
        J = pin.getFrameJacobian(pm, pd, fid, ref)  # (linear, angular) rows
        np.testing.assert_allclose(frame_jacobian(model, q, frame, velocity),
                                   np.concatenate([J[3:], J[:3]]) @ P.T, atol=1e-14)
    # the spatial Jacobian is the derivative of the pose: [ω]× = Ṙ Rᵀ, v = ṗ − ω × p
    dR, dp = jax.jacfwd(lambda x: (frame_pose(model, x, frame).rotation.as_matrix(),
                                   frame_pose(model, x, frame).translation))(jnp.asarray(q))
    pose = frame_pose(model, q, frame)
    R, p = pose.rotation.as_matrix(), pose.translation
    W = jnp.einsum("ijk,lj->ilk", dR, R)  # (3, 3, nv): Ṙ Rᵀ per joint
    w = jnp.stack([W[2, 1], W[0, 2], W[1, 0]])
    v = dp - jnp.cross(w.T, p).T
    np.testing.assert_allclose(frame_jacobian(model, q, frame), jnp.concatenate([w, v]),
                               atol=1e-13)
    with pytest.raises(ValueError, match="no body or joint named 'nope'"):
        frame_jacobian(model, q, "nope")
    with pytest.raises(ValueError, match="velocity must be one of"):
        frame_jacobian(model, q, "panda_hand", "mixed")


@pytest.mark.parametrize("representation", ["so3", "su2"])
def test_cartan_connections_vs_pinocchio(robot_zoo, representation):
    """Ξ(i) = body angular velocity, ∂ₜΞ(i) = its derivative, v_O, A_O: Pinocchio's local
    spatial velocity/acceleration (classical acceleration a + ω × v for the origin)."""
    model, pm, pd, q, qd, qdd, P = pin_setup(robot_zoo("talos"), 2)
    pin.forwardKinematics(pm, pd, pinocchio_configuration(model, pm, q), P.T @ qd, P.T @ qdd)
    conn = cartan_connections(model, q, qd, qdd, representation)
    for i, name in enumerate(model.joint_names):
        j = pm.getJointId(name)
        v, a = pd.v[j], pd.a[j]
        np.testing.assert_allclose(conn.xi[i], v.angular, atol=1e-12)
        np.testing.assert_allclose(conn.v_origin[i], v.linear, atol=1e-12)
        np.testing.assert_allclose(conn.xi_dot[i], a.angular, atol=1e-12)
        np.testing.assert_allclose(conn.a_origin[i], a.linear + np.cross(v.angular, v.linear),
                                   atol=1e-12)


def test_representations_agree_and_points():
    """so(3) and su(2) paths give the same numbers; Lemmas 3 and 6 for body points equal
    the first and second time derivatives of the points' world positions (autodiff of FK)."""
    model = random_tree(3, 7)
    rng = np.random.default_rng(3)
    q, qd, qdd = (jnp.asarray(x) for x in rng.normal(size=(3, model.nv)))
    so3 = cartan_connections(model, q, qd, qdd, "so3")
    su2 = cartan_connections(model, q, qd, qdd, "su2")
    for field in ("xi", "xi_dot", "v_origin", "a_origin", "translation"):
        np.testing.assert_allclose(getattr(su2, field), getattr(so3, field), atol=1e-14)
    np.testing.assert_allclose(SU2(su2.rotation).to_so3().as_matrix(), so3.rotation, atol=1e-15)
    x = jnp.asarray(rng.normal(size=(model.nb, 3)))

    def world_points(t):
        R, p = body_poses(model, q + qd * t + 0.5 * qdd * t**2)
        return p + jnp.einsum("nij,nj->ni", R, x)

    vel = jax.jacfwd(world_points)(0.0)
    acc = jax.jacfwd(jax.jacfwd(world_points))(0.0)
    R, _ = body_poses(model, q)
    for conn in (so3, su2):
        np.testing.assert_allclose(conn.point_velocity(x), jnp.einsum("nji,nj->ni", R, vel),
                                   atol=1e-13)
        np.testing.assert_allclose(conn.point_acceleration(x), jnp.einsum("nji,nj->ni", R, acc),
                                   atol=1e-12)


def test_craig_example():
    """Colón §6: Ξ(1) = θ̇₁σ̄₃, Ξ(2) = (θ̇₁+θ̇₂)σ̄₃, ∂ₜΞ, A_O(2) (eq. 33), F(2) (eq. 35)."""
    m1, m2, l1, l2 = 1.3, 0.7, 0.9, 0.6
    arm = planar_2link(m1, m2, l1, l2)
    th, thd, thdd = np.array([0.4, -1.1]), np.array([0.8, 0.3]), np.array([-0.5, 1.7])
    conn = cartan_connections(arm, th, thd, thdd, "su2")
    e3 = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(conn.xi, [thd[0] * e3, (thd[0] + thd[1]) * e3], atol=1e-15)
    np.testing.assert_allclose(conn.xi_dot, [thdd[0] * e3, (thdd[0] + thdd[1]) * e3], atol=1e-15)
    s2, c2 = np.sin(th[1]), np.cos(th[1])
    a_o2 = [thdd[0] * l1 * s2 - thd[0] ** 2 * l1 * c2, thd[0] ** 2 * l1 * s2 + thdd[0] * l1 * c2, 0]
    np.testing.assert_allclose(conn.a_origin[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(conn.a_origin[1], a_o2, atol=1e-14)
    F2 = m2 * conn.point_acceleration(arm.com)[1]
    w2 = thd[0] + thd[1]
    F2_ref = [m2 * thdd[0] * l1 * s2 - m2 * thd[0] ** 2 * l1 * c2 - m2 * w2**2 * l2,
              m2 * thd[0] ** 2 * l1 * s2 + m2 * thdd[0] * l1 * c2 + m2 * l2 * (thdd[0] + thdd[1]),
              0.0]
    np.testing.assert_allclose(F2, F2_ref, atol=1e-14)


def test_insect_leg_forward_kinematics():
    """Foot x_P = R_A(l₁e₂ + R_B(l₂e₂ + R_C l₃e₂)), R_A = Rz(φ)Rx(θ)Rz(ψ) (Lasenby eq. 9)."""
    l1, l2, l3 = 0.3, 0.5, 0.6
    leg = insect_leg(l1, l2, l3)
    e2 = np.array([0.0, 1.0, 0.0])
    for q in np.random.default_rng(4).uniform(-np.pi, np.pi, (5, 5)):
        phi, theta, psi, alpha, beta = q
        RA = Rotation.from_euler("ZXZ", [phi, theta, psi]).as_matrix()
        RB = Rotation.from_euler("X", alpha).as_matrix()
        RC = Rotation.from_euler("X", beta).as_matrix()
        foot = RA @ (l1 * e2 + RB @ (l2 * e2 + RC @ (l3 * e2)))
        np.testing.assert_allclose(frame_pose(leg, q, "foot").translation, foot, atol=1e-15)


def test_su2_representation_is_su2():
    """The su(2) path's adjoint action and bracket equal S X S⁻¹ and XY − YX of the complex
    2×2 matrices X = x·σ̄ (normalised Pauli basis), and the algebra module's brackets."""
    key = jax.random.PRNGKey(0)
    S = SU2.sample_uniform(key, (6,))
    x, y = jax.random.normal(jax.random.PRNGKey(1), (2, 6, 3))
    Sm = S.as_matrix()
    X, Y = SU2.hat(x), SU2.hat(y)
    adjoint = SU2.vee(Sm @ X @ jnp.linalg.inv(Sm))
    np.testing.assert_allclose(SU2Representation.act(S.wxyz, x), adjoint, atol=1e-14)
    np.testing.assert_allclose(SU2Representation.act_inv(S.wxyz, adjoint), x, atol=1e-14)
    np.testing.assert_allclose(SU2Representation.bracket(x, y), SU2.vee(X @ Y - Y @ X), atol=1e-14)
    np.testing.assert_allclose(SU2Representation.bracket(x, y), bracket_su2(x, y), atol=1e-14)
    np.testing.assert_allclose(SO3Representation.bracket(x, y), bracket_so3(x, y), atol=1e-14)
    R = SO3Representation.from_quaternion(S.wxyz)
    np.testing.assert_allclose(SO3Representation.act(R, x), adjoint, atol=1e-14)
