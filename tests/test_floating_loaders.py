"""Free (floating-base) and ball joints in the loaders, the writers and the peer glue:
``from_urdf(floating_base=True)`` and URDF ``floating`` joints against Pinocchio's free
flyer, MJCF ``free``/``ball`` joints against MuJoCo's qpos/qvel layout, ``to_urdf``/
``to_mjcf`` round trips, the index maps of ``models.robots`` and ``groundtruth``'s
``pinocchio_dynamics``/``mujoco_dynamics`` in the toolkit's coordinates."""

import dataclasses

import jax
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from lietorch_cartan import dynamics
from lietorch_cartan.groundtruth import mujoco_dynamics, pinocchio_dynamics
from lietorch_cartan.models import (MULTI_DOF, ModelError, Topology, configuration, from_mjcf,
                                    from_urdf, load_example_robot, mujoco_dof_index,
                                    mujoco_from_urdf, mujoco_qpos_index, pinocchio_configuration,
                                    pinocchio_indices, robots, to_mjcf, to_urdf, virtual_chain)
from lietorch_cartan.models.model import Model

FIELDS = ("joint_rotation", "joint_translation", "mass", "com", "inertia")

# a floating torso (free joint) with two ball-jointed limbs, one with a hinged shin; joint
# anchors off the body origins, a site on the torso
FLOATING_MJCF = """<mujoco model="floating"><worldbody>
  <body name="torso" pos="0.1 -0.2 1.0" quat="0.9 0.1 -0.3 0.2">
    <freejoint name="root"/>
    <inertial pos="0.02 0 0.05" quat="0.8 0 0.6 0" mass="5" diaginertia="0.2 0.3 0.25"/>
    <site name="imu" pos="0 0 0.1"/>
    <body name="left" pos="0 0.2 0" quat="0.7 0.7 0 0">
      <joint name="left_ball" type="ball" pos="0 0 0.05"/>
      <inertial pos="0 0 -0.2" mass="1.2" diaginertia="0.02 0.02 0.005"/>
      <body name="left_shin" pos="0 0 -0.4">
        <joint name="knee" type="hinge" axis="0 1 0" pos="0 0 0.02"/>
        <inertial pos="0 0 -0.2" mass="0.8" fullinertia="0.01 0.012 0.004 0.001 0 0.0005"/>
      </body>
    </body>
    <body name="right" pos="0 -0.2 0">
      <joint name="right_ball" type="ball"/>
      <inertial pos="0.01 0 -0.2" mass="1.1" diaginertia="0.02 0.021 0.006"/>
    </body>
  </body></worldbody></mujoco>"""

UNIT = '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/>'


def link(name, mass=1.0):
    return (f'<link name="{name}"><inertial><origin xyz="0.1 0 0.05"/><mass value="{mass}"/>'
            f'{UNIT}</inertial></link>')


def joint(name, jtype, parent, child, extra=""):
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{extra}</joint>')


# world → floating "base_joint" (with an origin) → base → revolute → arm
FLOATING_URDF = ('<robot name="f"><link name="world"/>' + link("base", 3.0) + link("arm")
                 + joint("base_joint", "floating", "world", "base",
                         '<origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/>')
                 + joint("shoulder", "revolute", "base", "arm",
                         '<origin xyz="0 0.2 0"/><axis xyz="0 1 0"/>'
                         '<limit lower="-1" upper="1" effort="1" velocity="1"/>')
                 + "</robot>")


def random_states(model, n, seed):
    """(q (n, nq) on the manifold, v, a (n, nv))."""
    keys = jax.random.split(jax.random.PRNGKey(seed), n)
    q = np.stack([np.asarray(configuration.random_configuration(model, k)) for k in keys])
    v, a = np.random.default_rng(seed).normal(size=(2, n, model.nv))
    return q, v, a


def assert_models_equal(a, b, atol=1e-14):
    assert a.topology == b.topology
    for field in FIELDS + ("frame_rotation", "frame_translation"):
        x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
        if x.shape[-1:] == (4,):  # quaternions: same rotation, sign free
            x = x * np.sign(x[..., :1] * y[..., :1])
        np.testing.assert_allclose(x, y, atol=atol, err_msg=field)


def frames_by_name(model):
    """{frame name: (rotation wxyz, translation, body)}."""
    top = model.topology
    return {n: (np.asarray(model.frame_rotation[k]), np.asarray(model.frame_translation[k]),
                top.frame_bodies[k]) for k, n in enumerate(top.frame_names)}


def pin_rotation(wxyz):
    return pin.Quaternion(*np.asarray(wxyz, np.float64)).toRotationMatrix()


# ---- URDF -----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["solo12", "talos"])
def test_floating_base_urdf_matches_pinocchio(name):
    """Sizes, mass, joint map and every joint's placement and inertia equal Pinocchio's
    free-flyer model; the configuration maps to a valid Pinocchio q."""
    model = load_example_robot(name, floating_base=True)
    urdf = str(robots.example_robot_urdf(name))
    pm = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    top = model.topology
    assert (model.nq, model.nv) == (pm.nq, pm.nv)
    assert top.multi_dof == (("free", 0, "root_joint"),) and top.root_name == "world"
    assert top.body_names[5] == "base_link" and "base_link" not in top.frame_names
    np.testing.assert_allclose(float(np.sum(model.mass)), pin.computeTotalMass(pm), rtol=1e-14)
    units = top.joint_units
    assert [u[0] for u in units][0] == "root_joint"
    assert {u[0] for u in units} == {pm.names[j] for j in range(1, pm.njoints)}
    idx_q, nq_j, idx_v = pinocchio_indices(model, pm)
    assert len(idx_q) == len(units) and (idx_q[0], nq_j[0]) == (0, 7)
    assert sorted(idx_v.tolist()) == list(range(pm.nv)) and list(idx_v[:6]) == list(range(6))
    for jname, _, vs, _ in units:
        j, first, real = pm.getJointId(jname), vs.start, vs.stop - 1
        placement, inertia = pm.jointPlacements[j], pm.inertias[j]
        np.testing.assert_allclose(pin_rotation(model.joint_rotation[first]),
                                   placement.rotation, atol=1e-14)
        np.testing.assert_allclose(model.joint_translation[first], placement.translation,
                                   atol=1e-14)
        np.testing.assert_allclose(model.mass[real], inertia.mass, rtol=1e-14)
        np.testing.assert_allclose(model.com[real], inertia.lever, atol=1e-14)
        np.testing.assert_allclose(model.inertia[real], inertia.inertia, atol=1e-14)
    q, _, _ = random_states(model, 3, seed=0)
    for x in q:
        pq = pinocchio_configuration(model, pm, x)
        assert pin.isNormalized(pm, pq)
        ours = np.asarray(configuration.to_pinocchio(model, x))
        for (_, _, _, qs), iq, n in zip(units, idx_q, nq_j):
            np.testing.assert_array_equal(pq[iq:iq + n], ours[qs])


def test_floating_base_peers_agree_in_our_coordinates():
    """Pinocchio's free flyer and MuJoCo's free joint (different velocity coordinates) give
    the same rnea, mass matrix and forward dynamics once both are mapped to ours."""
    name = "solo12"
    model = load_example_robot(name, floating_base=True)
    urdf = str(robots.example_robot_urdf(name))
    pm = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    mj = mujoco_from_urdf(urdf, floating_base=True)
    assert list(mujoco_qpos_index(model, mj)) == list(range(mj.nq))
    assert list(mujoco_dof_index(model, mj)) == list(range(mj.nv))
    q, v, a = random_states(model, 4, seed=1)
    ref = pinocchio_dynamics(model, pm, q=q, qd=v, qdd=a, tau=a)
    out = mujoco_dynamics(model, mj, q=q, qd=v, qdd=a, tau=a)
    for key in ref:
        scale = max(1.0, float(np.max(np.abs(ref[key]))))
        assert np.max(np.abs(out[key] - ref[key])) < 1e-12 * scale, key


def test_floating_joint_in_urdf_and_roundtrips():
    """A URDF floating joint under the world becomes a free joint with its origin as the
    placement (as in Pinocchio); to_urdf writes free joints back as floating joints."""
    model = from_urdf(FLOATING_URDF)
    top = model.topology
    assert top.multi_dof == (("free", 0, "base_joint"),) and top.root_name == "world"
    assert top.body_names[:6] == tuple(r[3] for r in virtual_chain("free", "base_joint", "base"))
    assert (model.nq, model.nv) == (8, 7)
    pm = pin.buildModelFromXML(FLOATING_URDF)
    assert (pm.nq, pm.nv) == (8, 7)
    placement = pm.jointPlacements[pm.getJointId("base_joint")]
    np.testing.assert_allclose(pin_rotation(model.joint_rotation[0]), placement.rotation,
                               atol=1e-15)
    np.testing.assert_allclose(model.joint_translation[0], placement.translation, atol=1e-15)
    np.testing.assert_array_equal(model.mass[:5], 0.0)
    # MuJoCo's URDF parser makes it a free joint whose qpos is the world pose: placement ∘ q
    mj = mujoco_from_urdf(FLOATING_URDF)
    np.testing.assert_allclose(mj.qpos0[:3], [0.1, 0.2, 0.3], atol=1e-15)
    q, v, a = random_states(model, 3, seed=4)
    ref = pinocchio_dynamics(model, pm, q=q, qd=v, qdd=a, tau=a)
    out = mujoco_dynamics(model, mj, q=q, qd=v, qdd=a, tau=a)
    for key in ref:
        assert np.max(np.abs(out[key] - ref[key])) < 1e-12 * max(1.0, np.max(np.abs(ref[key])))
    # a floating joint below a link fixed to the root: its placement composes the origins
    fixed = FLOATING_URDF.replace('type="floating"', 'type="fixed"').replace(
        '"shoulder" type="revolute"', '"shoulder" type="floating"')
    hung, pm = from_urdf(fixed), pin.buildModelFromXML(fixed)
    assert hung.topology.multi_dof == (("free", 0, "shoulder"),)
    assert hung.topology.frame_bodies[hung.topology.frame_names.index("base")] == -1
    placement = pm.jointPlacements[pm.getJointId("shoulder")]
    np.testing.assert_allclose(pin_rotation(hung.joint_rotation[0]), placement.rotation,
                               atol=1e-15)
    np.testing.assert_allclose(hung.joint_translation[0], placement.translation, atol=1e-15)
    assert_models_equal(from_urdf(to_urdf(model)), model, atol=2e-15)
    floating = load_example_robot("solo12", floating_base=True)
    assert_models_equal(from_urdf(to_urdf(floating)), floating, atol=2e-15)
    # the same robot with floating_base: its root link floats, the world is the base
    again = from_urdf(FLOATING_URDF.replace('<link name="world"/>', "").replace(
        joint("base_joint", "floating", "world", "base",
              '<origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/>'), ""), floating_base=True)
    assert again.topology.multi_dof == (("free", 0, "root_joint"),)
    np.testing.assert_array_equal(again.mass, model.mass)


def test_fixed_base_loads_of_legged_robots():
    for name, nb, root in (("solo12", 12, "base_link"), ("go2", 12, "base")):
        model = load_example_robot(name)
        assert (model.nb, model.nq, model.topology.root_name) == (nb, nb, root)
        assert not model.topology.multi_dof
        floating = load_example_robot(name, floating_base=True)
        pm = pin.buildModelFromUrdf(str(robots.example_robot_urdf(name)),
                                    pin.JointModelFreeFlyer())
        np.testing.assert_allclose(float(np.sum(floating.mass)), pin.computeTotalMass(pm),
                                   rtol=1e-14)


@pytest.mark.parametrize("xml, kwargs, message", [
    (FLOATING_URDF.replace('type="floating"', 'type="revolute"').replace(
        '"shoulder" type="revolute"', '"shoulder" type="floating"'), {},
     "joint 'shoulder': a floating joint must hang from the fixed base .*parent link 'base' "
     "moves"),
    (FLOATING_URDF, {"floating_base": True},
     "joint 'base_joint': a floating joint must hang .*floating_base=True the root link"),
    (FLOATING_URDF.replace('"shoulder"', '"root_joint"'), {"floating_base": True},
     "joint 'root_joint': the name is taken by the free joint"),
    (FLOATING_URDF.replace('type="floating"', 'type="planar"'), {},
     "joint 'base_joint': unsupported joint type 'planar'"),
    ('<robot name="r">' + link("base", 0.0) + link("arm")
     + joint("j", "revolute", "base", "arm", '<axis xyz="0 0 1"/>') + "</robot>",
     {"floating_base": True}, "link 'base' .moved by joint 'root_joint'.: <mass> 0.0"),
])
def test_floating_urdf_errors(xml, kwargs, message):
    with pytest.raises(ModelError, match=message):
        from_urdf(xml, **kwargs)


def test_to_urdf_refuses_spherical_joints():
    model = from_mjcf(FLOATING_MJCF)
    with pytest.raises(ModelError, match="spherical joint 'left_ball': URDF has no ball joint"):
        to_urdf(model)


# ---- MJCF -----------------------------------------------------------------------------------

def test_mjcf_free_and_ball_joints():
    """Layout = MuJoCo's qpos/qvel, q at MuJoCo's qpos0 = qpos0, free placement identity,
    ball anchors as body origins, round trip through to_mjcf, dynamics = MuJoCo's."""
    model = from_mjcf(FLOATING_MJCF)
    mj = mujoco.MjModel.from_xml_string(FLOATING_MJCF)
    top = model.topology
    assert top.multi_dof == (("free", 0, "root"), ("spherical", 6, "left_ball"),
                             ("spherical", 10, "right_ball"))
    assert [(u[0], u[1]) for u in top.joint_units] == [
        ("root", "free"), ("left_ball", "spherical"), ("knee", "revolute"),
        ("right_ball", "spherical")]
    assert (model.nq, model.nv) == (mj.nq, mj.nv) == (16, 13)
    assert list(mujoco_qpos_index(model, mj)) == list(range(mj.nq))
    assert list(mujoco_dof_index(model, mj)) == list(range(mj.nv))
    # the free joint's placement is the identity: q is MuJoCo's qpos, qpos0 the MJCF pose
    np.testing.assert_array_equal(model.joint_rotation[:6], np.tile([1.0, 0, 0, 0], (6, 1)))
    np.testing.assert_array_equal(model.joint_translation[:6], 0.0)
    q0 = configuration.from_mujoco(model, mj.qpos0[mujoco_qpos_index(model, mj)])["q"]
    np.testing.assert_allclose(q0, mj.qpos0, atol=1e-15)
    np.testing.assert_allclose(mj.qpos0[:7], [0.1, -0.2, 1.0, *mj.body_quat[1]], atol=1e-15)
    # ball anchor: the joint frame sits at the anchor, the MuJoCo body frame is a frame
    left = top.body_index("left_ball") - 2  # first body of the chain
    np.testing.assert_allclose(model.joint_translation[left], [0.0, 0.15, 0.0], atol=1e-15)
    assert "left/mujoco" in top.frame_names and "imu" in top.frame_names
    assert top.frame_bodies[top.frame_names.index("imu")] == top.body_index("root")
    # round trip (MuJoCo lists sites after bodies' frames: compare frames by name)
    again = from_mjcf(to_mjcf(model))
    assert dataclasses.replace(again.topology, frame_names=(), frame_bodies=()) == \
        dataclasses.replace(top, frame_names=(), frame_bodies=())
    for field in FIELDS:
        x, y = np.asarray(getattr(again, field)), np.asarray(getattr(model, field))
        if field == "joint_rotation":
            x = x * np.sign(x[..., :1] * y[..., :1])
        np.testing.assert_allclose(x, y, atol=1e-14, err_msg=field)
    fa, fm = frames_by_name(again), frames_by_name(model)
    assert fa.keys() == fm.keys()
    for n in fm:
        np.testing.assert_allclose(fa[n][0] * np.sign(fa[n][0][0] * fm[n][0][0]), fm[n][0],
                                   atol=1e-14)
        np.testing.assert_allclose(fa[n][1], fm[n][1], atol=1e-14)
        assert fa[n][2] == fm[n][2]
    assert_models_equal(from_mjcf(to_mjcf(again)), again)
    # dynamics in our coordinates = MuJoCo's mapped
    q, v, a = random_states(model, 3, seed=3)
    ref = mujoco_dynamics(model, robots.rigid_body_only(mj), q=q, qd=v, qdd=a, tau=a)
    M = np.stack([np.asarray(dynamics.mass_matrix(model, x, impl="reference")) for x in q])
    tau = np.stack([np.asarray(dynamics.rnea(model, x, y, z, impl="reference"))
                    for x, y, z in zip(q, v, a)])
    assert np.max(np.abs(M - ref["mass_matrix"])) < 1e-12
    assert np.max(np.abs(tau - ref["rnea"])) < 1e-11 * max(1.0, np.max(np.abs(tau)))


def test_mjcf_multi_dof_errors():
    nested = """<mujoco><worldbody><body name="a"><joint name="h" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="b" pos="1 0 0"><freejoint name="f"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></body></worldbody></mujoco>"""
    with pytest.raises(ModelError, match="free joint can only be used on top level.*'b'"):
        from_mjcf(nested)  # a hinge and a ball on one body: test_models.test_mujoco_errors


# ---- index maps -----------------------------------------------------------------------------

def test_index_maps_refuse_mismatched_joints():
    floating = load_example_robot("solo12", floating_base=True)
    urdf = str(robots.example_robot_urdf("solo12"))
    with pytest.raises(ValueError, match="no joint named 'root_joint'"):
        mujoco_dof_index(floating, mujoco_from_urdf(urdf))
    with pytest.raises(ValueError, match="no joint named 'root_joint'"):
        pinocchio_indices(floating, pin.buildModelFromUrdf(urdf))
    # a model whose free joint is a ball joint in MuJoCo's
    mj = mujoco.MjModel.from_xml_string(FLOATING_MJCF.replace(
        '<freejoint name="root"/>', '<joint name="root" type="ball"/>'))
    with pytest.raises(ValueError, match="joint 'root' .free. has 7 configuration and 6 "
                                         "velocity coordinates here, 4 and 3 in the MuJoCo"):
        mujoco_dof_index(from_mjcf(FLOATING_MJCF), mj)


def test_one_dof_index_maps_unchanged(robot_zoo):
    case = robot_zoo("panda")
    model, pm = case.model, case.pin_model
    n = model.nv
    assert list(mujoco_qpos_index(model, case.mj_model)) == list(range(n))
    idx_q, nq_j, idx_v = pinocchio_indices(model, pm)
    assert len(idx_q) == len(nq_j) == len(idx_v) == n and np.all(nq_j == 1)
    np.testing.assert_array_equal(idx_q, [pm.idx_qs[pm.getJointId(j)] for j in model.joint_names])
    np.testing.assert_array_equal(idx_v, [pm.idx_vs[pm.getJointId(j)] for j in model.joint_names])
    assert set(MULTI_DOF) == {"free", "spherical"}


def test_virtual_chain_models_of_the_brief():
    """The topology of the brief's sanity example builds, and its to_mjcf round-trips."""
    ch = virtual_chain("free", "root", "base") + virtual_chain("spherical", "ball", "link")
    top = Topology(parents=(-1, 0, 1, 2, 3, 4, 5, 6, 7), joint_types=tuple(c[0] for c in ch),
                   axes=tuple(c[1] for c in ch), joint_names=tuple(c[2] for c in ch),
                   body_names=tuple(c[3] for c in ch),
                   multi_dof=(("free", 0, "root"), ("spherical", 6, "ball")))
    nb = top.nb
    mass = np.zeros(nb)
    mass[5], mass[8] = 2.0, 0.5
    inertia = np.zeros((nb, 3, 3))
    inertia[5], inertia[8] = np.diag([0.1, 0.2, 0.25]), np.diag([0.01, 0.02, 0.025])
    trans = np.zeros((nb, 3))
    trans[6] = [0.0, 0.0, -0.3]
    com = np.zeros((nb, 3))
    com[8] = [0.0, 0.0, -0.1]
    model = Model(top, np.tile([1.0, 0, 0, 0], (nb, 1)), trans, mass, com, inertia)
    assert_models_equal(from_mjcf(to_mjcf(model)), model)


def test_r3so3_integration_is_mujocos_integrate_pos():
    """``integrate(free="r3so3")`` in MuJoCo's coordinates is ``mj_integratePos``: the free
    joint's position moved by the world-frame velocity, quaternions by exp(ω dt) on the
    right (free and ball joints), hinges added."""
    model = from_mjcf(FLOATING_MJCF)
    mj = mujoco.MjModel.from_xml_string(FLOATING_MJCF)
    q, v, _ = random_states(model, 3, seed=4)
    for x, w in zip(q, v):
        qpos = np.array(configuration.to_mujoco(model, x)["qpos"])
        qvel = np.asarray(configuration.to_mujoco(model, x, w)["qvel"])
        mujoco.mj_integratePos(mj, qpos, qvel, 0.01)
        ours = configuration.integrate(model, x, w, 0.01, free="r3so3")
        np.testing.assert_allclose(configuration.to_mujoco(model, ours)["qpos"], qpos,
                                   atol=1e-15)
