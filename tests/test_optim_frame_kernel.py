"""The native frame kinematics of the placement residual (`optim.problem._frame_kernel`)
against `kinematics.frame_pose` / `frame_jacobian` (body velocity): extra frames and bodies,
revolute, continuous and prismatic joints in the chain (the Panda's finger), float64 and
float32, under jax.vmap; and the cases it leaves to XLA."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import models
from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.groups import SE3
from lietorch_cartan.kinematics import frame_jacobian, frame_pose
from lietorch_cartan.models import robots
from lietorch_cartan.optim import problem as P

pytestmark = pytest.mark.skipif(not native.available(), reason="needs a C++ compiler")

CASES = [("kinova", "j2s6s200_end_effector"), ("panda", "panda_hand_tcp"),
         ("panda", "panda_leftfinger"), ("panda", "panda_finger_joint2")]


@pytest.mark.parametrize("dtype, tol", [(jnp.float64, 1e-13), (jnp.float32, 1e-5)])
@pytest.mark.parametrize("robot, frame", CASES)
def test_frame_kernel_equals_the_xla_kinematics(robot, frame, dtype, tol):
    model = robots.load_example_robot(robot).astype(dtype)
    kernel = P._frame_kernel(model, frame)
    assert kernel is not None
    qs = jnp.asarray(np.random.default_rng(0).uniform(-3.0, 3.0, (9, model.nv)), dtype)
    pose, J = jax.jit(jax.vmap(kernel))(qs)
    ref = jax.vmap(lambda q: frame_pose(model, q, frame))(qs)
    ref_J = jax.vmap(lambda q: frame_jacobian(model, q, frame, velocity="body"))(qs)
    assert J.shape == (9, 6, model.nv) and J.dtype == dtype
    np.testing.assert_allclose(pose.translation, ref.translation, atol=tol, rtol=0)
    np.testing.assert_allclose(pose.rotation.as_matrix(), ref.rotation.as_matrix(), atol=tol,
                               rtol=0)
    np.testing.assert_allclose(J, ref_J, atol=tol, rtol=0)
    if frame.startswith("panda_l") or frame.endswith("joint2"):  # a slide in the chain
        assert float(jnp.max(jnp.abs(J[:, 3:, 7 if "left" in frame else 8]))) > 0.5


def test_frame_kernel_is_first_order_only_and_left_out_where_it_does_not_apply():
    kinova = robots.load_example_robot("kinova")
    kernel = P._frame_kernel(kinova, "j2s6s200_end_effector")
    with pytest.raises(TypeError, match="no \\(further\\) derivative"):
        jax.jacfwd(lambda q: kernel(q)[1])(jnp.zeros(kinova.nv))
    assert P._frame_kernel(kinova, kinova.topology.root_name) is None
    solo = robots.load_example_robot("solo12", floating_base=True)
    assert solo.topology.multi_dof and P._frame_kernel(solo, "FL_FOOT") is None
    assert P._frame_kernel(models.planar_2link(), "tip") is not None


def test_placement_residual_value_from_the_kernel_derivatives_from_xla():
    """`frame_placement`'s residual takes its value from the pose kernel and its derivatives
    (any order) from the XLA residual: value, gradient and Hessian of ½‖r‖² in (x, target)
    against the residual built on `frame_pose` alone."""
    from lietorch_cartan.optim import frame_placement

    kinova = robots.load_example_robot("kinova")
    frame = "j2s6s200_end_effector"
    residual = frame_placement(kinova, frame)
    u = jnp.zeros(kinova.nv)

    def xla(x, t):
        pose = frame_pose(kinova, x[:kinova.nv], frame)
        return (SE3.exp(t).inverse() @ pose).log()

    def ours(x, t):
        return residual(x, u, dict(target=SE3.exp(t)))

    rng = np.random.default_rng(3)
    x = jnp.asarray(rng.uniform(-2.0, 2.0, 2 * kinova.nv))
    t = jnp.asarray(0.5 * rng.normal(size=6))
    np.testing.assert_allclose(ours(x, t), xla(x, t), atol=1e-13, rtol=0)
    assert "lietorch_cartan_frame_" in str(jax.make_jaxpr(ours)(x, t))  # the kernel's value
    for f in (jax.jacrev, jax.jacfwd):
        for argnum in (0, 1):
            np.testing.assert_allclose(f(ours, argnum)(x, t), f(xla, argnum)(x, t), atol=1e-12)
    half = lambda f: lambda x, t: 0.5 * jnp.sum(f(x, t) ** 2)  # noqa: E731
    np.testing.assert_allclose(jax.hessian(half(ours))(x, t), jax.hessian(half(xla))(x, t),
                               atol=1e-11)
    batch = jnp.asarray(rng.uniform(-2.0, 2.0, (5, 2 * kinova.nv)))
    np.testing.assert_allclose(jax.vmap(ours, (0, None))(batch, t),
                               jax.vmap(xla, (0, None))(batch, t), atol=1e-13, rtol=0)


def test_placement_residual_off_the_cpu_is_the_xla_one(monkeypatch):
    """Where the kernel does not run (another backend: the GPU's path), the residual and its
    Gauss–Newton model are the XLA ones and agree with the kernel's to rounding."""
    from lietorch_cartan.optim import frame_placement

    kinova = robots.load_example_robot("kinova")
    residual = frame_placement(kinova, "j2s6s200_end_effector")
    rng = np.random.default_rng(4)
    x = jnp.asarray(rng.uniform(-2.0, 2.0, 2 * kinova.nv))
    u = jnp.zeros(kinova.nv)
    p = dict(target=SE3.exp(jnp.asarray(0.5 * rng.normal(size=6))))
    native_r, native_J = residual.value_and_jacobian(x, u, p)
    native_v = residual(x, u, p)
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    assert "lietorch_cartan_frame_" not in str(jax.make_jaxpr(residual)(x, u, p))
    assert "lietorch_cartan_frame_" not in str(
        jax.make_jaxpr(residual.value_and_jacobian)(x, u, p))
    r, J = residual.value_and_jacobian(x, u, p)
    np.testing.assert_allclose(r, native_r, atol=1e-13, rtol=0)
    np.testing.assert_allclose(J, native_J, atol=1e-12, rtol=0)
    np.testing.assert_allclose(residual(x, u, p), native_v, atol=1e-13, rtol=0)
