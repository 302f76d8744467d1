"""Models: URDF/MJCF readers and writers against Pinocchio's and MuJoCo's parsers, round
trips, built-ins and the errors for bad input."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from lietorch_cartan.dynamics import rnea
from lietorch_cartan.models import (Model, ModelError, Topology, example_robot_data_path, from_mjcf,
                                    from_mujoco, from_urdf, insect_leg, load_example_robot,
                                    mujoco_dof_index, mujoco_from_urdf, planar_2link,
                                    planar_chain, random_tree, spatial_chain, to_mjcf, to_urdf,
                                    urdf_without_geometry)

ROBOTS = ["panda", "ur5", "kinova", "double_pendulum", "talos"]


def rot(wxyz):
    w, x, y, z = np.asarray(wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


# ---- URDF against Pinocchio's parser ----------------------------------------------------------

@pytest.mark.parametrize("name", ROBOTS)
def test_urdf_parameters_match_pinocchio(robot_zoo, name):
    """Joint placements and merged inertias (fixed links folded in) equal Pinocchio's."""
    case = robot_zoo(name)
    model, pm = case.model, case.pin_model
    assert set(model.joint_names) == {pm.names[j] for j in range(1, pm.njoints)}
    for i, jname in enumerate(model.joint_names):
        j = pm.getJointId(jname)
        placement, inertia = pm.jointPlacements[j], pm.inertias[j]
        np.testing.assert_allclose(rot(model.joint_rotation[i]), placement.rotation, atol=1e-14)
        np.testing.assert_allclose(model.joint_translation[i], placement.translation, atol=1e-14)
        scale = max(inertia.mass, 1.0)
        np.testing.assert_allclose(model.mass[i], inertia.mass, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(model.com[i], inertia.lever, atol=1e-13 * scale)
        np.testing.assert_allclose(model.inertia[i], inertia.inertia,
                                   atol=1e-13 * max(np.abs(inertia.inertia).max(), 1e-12))
        parent = model.topology.parents[i]
        pin_parent = pm.names[pm.parents[j]]
        assert (parent < 0 and pin_parent == "universe") or model.joint_names[parent] == pin_parent


def test_urdf_order_and_coordinates(robot_zoo):
    """Depth-first in document order; continuous joints have one coordinate; MuJoCo's URDF
    compiler happens to produce the same order for these robots."""
    talos = robot_zoo("talos")
    assert talos.model.nq == 32 and talos.model.joint_names[0] == "torso_1_joint"
    for name in ROBOTS:
        case = robot_zoo(name)
        assert np.array_equal(mujoco_dof_index(case.model, case.mj_model), np.arange(case.model.nv))
    kinova = robot_zoo("kinova")
    assert kinova.model.topology.joint_types.count("continuous") == 3
    assert (kinova.model.nq, kinova.model.nv) == (6, 6)
    assert (kinova.pin_model.nq, kinova.pin_model.nv) == (9, 6)
    panda = robot_zoo("panda").model
    assert "panda_hand" in panda.topology.frame_names  # merged by a fixed joint
    assert panda.topology.root_name == "panda_link0"


URDF = """<robot name="t">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0" rpy="0.3 -0.2 0.5"/><mass value="1.5"/>
    <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0.02" izz="0.25"/></inertial></link>
  <link name="b"><inertial><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.2"/><mass value="0.25"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 0 2"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="1 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="b"/><child link="tool"/>
    <origin xyz="0 0.1 0" rpy="0.5 0 0"/></joint>
</robot>"""


def test_urdf_details_vs_pinocchio():
    """rpy origins, inertial rpy, axis normalisation, fixed-joint merging, against Pinocchio
    (dynamics and parameters) and MuJoCo (dynamics) reading the same XML."""
    import pinocchio as pin

    model = from_urdf(URDF)
    assert model.topology.axes[0] == (0.0, 0.0, 1.0)
    np.testing.assert_allclose(model.topology.axes[1], np.array([1, 1, 0]) / np.sqrt(2), atol=1e-16)
    assert model.topology.frame_names == ("tool",) and model.topology.frame_bodies == (1,)
    pm = pin.buildModelFromXML(URDF)
    pd = pm.createData()
    mj_model = mujoco_from_urdf(URDF)
    md = mujoco.MjData(mj_model)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q, qd, qdd = rng.normal(size=(3, 2))
        tau = rnea(model, q, qd, qdd)
        np.testing.assert_allclose(tau, pin.rnea(pm, pd, q, qd, qdd), rtol=1e-12)
        md.qpos[:], md.qvel[:], md.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(mj_model, md)
        np.testing.assert_allclose(tau, md.qfrc_inverse, rtol=1e-12)


def test_urdf_roundtrip():
    for seed in range(4):
        model = random_tree(seed, 8)
        again = from_urdf(to_urdf(model))
        assert again.topology == model.topology
        for a, b in zip(jax.tree.leaves(again), jax.tree.leaves(model)):
            if a.shape[-1:] == (4,):  # quaternions: same rotation, sign free
                a = a * jnp.sign(a[..., :1] * b[..., :1])
            np.testing.assert_allclose(a, b, atol=2e-15)


def test_mjcf_roundtrip_and_mujoco_loader(robot_zoo):
    for seed in range(3):
        model = random_tree(seed, 8)
        again = from_mjcf(to_mjcf(model))
        revolute = tuple("revolute" if t == "continuous" else t for t in model.topology.joint_types)
        assert again.topology.joint_types == revolute  # MuJoCo hinges carry no 'continuous'
        assert dataclasses.replace(again.topology, joint_types=revolute,
                                   axes=model.topology.axes) == dataclasses.replace(
            model.topology, joint_types=revolute)
        np.testing.assert_allclose(again.topology.axes, model.topology.axes, atol=1e-15)
        for field in ("joint_translation", "mass", "com", "inertia", "frame_translation"):
            np.testing.assert_allclose(getattr(again, field), getattr(model, field), atol=1e-14)
    # MuJoCo's own compilation of the Panda URDF, read back, has our URDF reader's dynamics
    case = robot_zoo("panda")
    from_mj = from_mujoco(case.mj_model)
    assert from_mj.joint_names == case.model.joint_names
    q, qd, qdd = np.random.default_rng(1).normal(size=(3, case.model.nv))
    np.testing.assert_allclose(rnea(from_mj, q, qd, qdd), rnea(case.model, q, qd, qdd),
                               rtol=1e-12, atol=1e-12)


def test_mjcf_joint_anchor():
    """A hinge whose anchor is off the body origin: the body frame moves to the anchor and
    the MuJoCo body frame is kept as a frame; dynamics still equal MuJoCo's."""
    xml = """<mujoco><option gravity="0 0 -9.81"/><worldbody>
      <body name="a" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2">
        <joint name="ja" type="hinge" axis="0 1 0" pos="0.05 0 -0.1"/>
        <inertial pos="0.2 0 0" mass="1.2" diaginertia="0.02 0.03 0.04"/>
        <body name="b" pos="0.3 0 0">
          <joint name="jb" type="slide" axis="1 0 1" pos="0 0.1 0"/>
          <inertial pos="0 0 0.1" quat="0.7 0.7 0 0" mass="0.7" diaginertia="0.01 0.012 0.015"/>
        </body></body></worldbody></mujoco>"""
    model = from_mjcf(xml)
    assert model.topology.frame_names == ("a/mujoco", "b/mujoco")
    mj_model = mujoco.MjModel.from_xml_string(xml)
    md = mujoco.MjData(mj_model)
    q, qd, qdd = np.random.default_rng(2).normal(size=(3, 2))
    md.qpos[:], md.qvel[:], md.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(mj_model, md)
    np.testing.assert_allclose(rnea(model, q, qd, qdd), md.qfrc_inverse, rtol=1e-12)


def test_builtin_chains_vs_peers():
    import pinocchio as pin

    chain = planar_chain(4, lengths=[0.5, 0.4, 0.3, 0.2], masses=[1.0, 0.8, 0.6, 0.4])
    pm = pin.buildModelFromXML(to_urdf(chain))
    q, qd, qdd = np.random.default_rng(3).normal(size=(3, 4))
    np.testing.assert_allclose(rnea(chain, q, qd, qdd), pin.rnea(pm, pm.createData(), q, qd, qdd),
                               rtol=1e-12)
    spatial = spatial_chain(5)
    mj_model = mujoco.MjModel.from_xml_string(to_mjcf(spatial))
    md = mujoco.MjData(mj_model)
    q, qd, qdd = np.random.default_rng(4).normal(size=(3, 5))
    md.qpos[:], md.qvel[:], md.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(mj_model, md)
    np.testing.assert_allclose(rnea(spatial, q, qd, qdd), md.qfrc_inverse, rtol=1e-12)


def test_builtin_models():
    arm = planar_2link(2.0, 3.0, 0.5, 0.25)
    assert arm.joint_names == ("joint1", "joint2")
    np.testing.assert_array_equal(arm.inertia, 0.0)  # point masses are allowed
    np.testing.assert_array_equal(arm.com, [[0.5, 0, 0], [0.25, 0, 0]])
    leg = insect_leg()
    assert leg.joint_names == ("phi", "theta", "psi", "alpha", "beta") and leg.nq == 5
    assert tuple(leg.mass[:2]) == (0.0, 0.0)  # massless intermediate bodies are allowed


# ---- errors -------------------------------------------------------------------------------------

UNIT = '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'


def urdf(joints: str, links=("base", "a", "b")) -> str:
    body = "".join(f'<link name="{n}"><inertial><mass value="1"/>{UNIT}</inertial></link>'
                   for n in links)
    return f'<robot name="t">{body}{joints}</robot>'


def joint(name, jtype, parent, child, extra=""):
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{extra}</joint>')


@pytest.mark.parametrize("xml, message", [
    (urdf(joint("j", "screw", "base", "a") + joint("k", "fixed", "a", "b")),
     "joint 'j': unknown joint type 'screw'"),
    (urdf(joint("j", "revolute", "base", "a") + joint("k", "floating", "a", "b")),
     "joint 'k': a floating joint must hang from the fixed base .* parent link 'a' moves"),
    (urdf(joint("j", "spherical", "base", "a") + joint("k", "fixed", "a", "b")),
     "joint 'j': unsupported joint type 'spherical'"),
    (urdf(joint("j", "planar", "base", "a") + joint("k", "fixed", "a", "b")),
     "joint 'j': unsupported joint type 'planar'"),
    (urdf(joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "b")
          + joint("l", "revolute", "base", "b")), "loop: link 'b' is the child of joints"),
    (urdf(joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "b")
          + joint("l", "revolute", "b", "base")), "exactly one root"),
    (urdf(joint("j", "revolute", "base", "a") + joint("k", "revolute", "a", "c")),
     "joint 'k': child link 'c' is not a <link>"),
    (urdf(joint("j", "revolute", "base", "a", '<axis xyz="0 0 0"/>')
          + joint("k", "fixed", "a", "b")), "joint 'j': zero axis"),
    (urdf(joint("j", "revolute", "base", "a", '<origin xyz="0 x 0"/>')
          + joint("k", "fixed", "a", "b")), "not a list of numbers"),
    (urdf(joint("j", "revolute", "base", "a")), "exactly one root"),
    ("<robot><link name='a'></robot>", "malformed URDF"),
    ("<mujoco/>", "root element must be <robot>"),
    ('<robot><link name="a"/><link name="a"/></robot>', "duplicate link 'a'"),
    (urdf(joint("j", "revolute", "base", "a") + joint("j", "revolute", "a", "b")),
     "duplicate joint 'j'"),
    (urdf(joint("j", "revolute", "base", "a", '<origin xyz="0 nan 0"/>')
          + joint("k", "fixed", "a", "b")),
     "joint 'j' <origin>: attribute xyz='0 nan 0' is not finite"),
    (urdf(joint("j", "revolute", "base", "a", '<origin rpy="0 0 1e400"/>')
          + joint("k", "fixed", "a", "b")), "joint 'j' <origin>: attribute rpy='0 0 1e400' is not"),
    (urdf(joint("j", "revolute", "base", "a") + '<joint name="k" type="fixed"><child link="b"/>'
          "</joint>"), "joint 'k': missing <parent link=...>"),
    (urdf(joint("j", "revolute", "base", "a") + joint("k", "revolute", "b", "b")),
     r"links \['b'\] are not connected to the root 'base': joints \['k'\] form a loop"),
])
def test_urdf_errors(xml, message):
    with pytest.raises(ModelError, match="^<XML string>: .*" + message.replace("(", r"\(")):
        from_urdf(xml)


def test_model_file_errors(tmp_path):
    """Files that are not URDF/MJCF text: ModelError naming the path, never an OSError or a
    decoding error."""
    files = {"missing.urdf": None, "empty.urdf": b"", "blank.xml": b"  \n",
             "latin1.urdf": urdf(joint("j", "revolute", "base", "a")
                                 + joint("k", "fixed", "a", "b")).replace('"a"', '"\xe4"')
             .encode("latin-1"), "binary.xml": bytes(range(1, 128)),
             "latin1.xml": '<mujoco model="\xe4"><worldbody/></mujoco>'.encode("latin-1")}
    expected = {"missing": "cannot read the model file", "empty": "empty", "blank": "empty",
                "latin1.urdf": "malformed URDF XML .*UTF-8", "binary": "MuJoCo refuses",
                "latin1.xml": "not UTF-8 text"}
    for name, data in files.items():
        path = tmp_path / name
        if data is not None:
            path.write_bytes(data)
        message = next(v for k, v in expected.items() if name.startswith(k))
        loader = from_urdf if name.endswith(".urdf") else from_mjcf
        with pytest.raises(ModelError, match=f"^{path}: .*{message}"):
            loader(path)


def test_urdf_inertial_errors():
    def one_link(inertial: str) -> str:
        return ('<robot name="t"><link name="base"/><link name="arm">' + inertial + "</link>"
                + joint("j", "revolute", "base", "arm") + "</robot>")

    with pytest.raises(ModelError, match="link 'arm' <inertial>: negative mass"):
        from_urdf(one_link(f'<inertial><mass value="-1"/>{UNIT}</inertial>'))
    with pytest.raises(ModelError, match="link 'arm' <inertial>: inertia is not positive semi"):
        from_urdf(one_link('<inertial><mass value="1"/><inertia ixx="1" ixy="2" ixz="0" '
                           'iyy="1" iyz="0" izz="1"/></inertial>'))
    # positive definite, but no mass distribution has principal moments 1, 1, 3 (MuJoCo:
    # "inertia must satisfy A + B >= C"; Pinocchio accepts it)
    with pytest.raises(ModelError, match="link 'arm' <inertial>: .* triangle inequality"):
        from_urdf(one_link('<inertial><mass value="1"/>'
                           + UNIT.replace('izz="1"', 'izz="3"') + "</inertial>"))
    with pytest.raises(ModelError, match=r"link 'arm' <inertial>: <inertia> lacks .*'ixy'"):
        from_urdf(one_link('<inertial><mass value="1"/><inertia ixx="1" ixz="0" iyy="1" '
                           'iyz="0" izz="1"/></inertial>'))
    with pytest.raises(ModelError, match="link 'arm' .moved by joint 'j'. has no <inertial>"):
        from_urdf(one_link(""))
    with pytest.raises(ModelError, match="massless leaf"):
        from_urdf(one_link(""), allow_massless_links=True)
    with pytest.raises(ModelError, match="missing <mass"):
        from_urdf(one_link(f'<inertial>{UNIT}</inertial>'))
    with pytest.raises(ModelError, match=r"link 'arm' .moved by joint 'j'.: <mass> 0.0 of a "
                                         "moving body"):
        from_urdf(one_link(f'<inertial><mass value="0"/>{UNIT}</inertial>'))
    with pytest.raises(ModelError, match="link 'arm' <inertial> <mass>: attribute value='inf'"):
        from_urdf(one_link(f'<inertial><mass value="inf"/>{UNIT}</inertial>'))
    with pytest.raises(ModelError, match="mass on the joint axis and no inertia"):
        from_urdf(one_link('<inertial><origin xyz="1 0 0"/><mass value="2"/>'
                           + UNIT.replace('"1"', '"0"') + "</inertial>"))
    # a point mass (zero inertia) off the joint axis (x, default) is legitimate
    point = from_urdf(one_link('<inertial><origin xyz="0 1 0"/><mass value="2"/>'
                               + UNIT.replace('"1"', '"0"') + "</inertial>"))
    np.testing.assert_allclose(point.com, [[0.0, 1.0, 0.0]])


def test_model_and_topology_errors():
    top = Topology(parents=(-1,), joint_types=("revolute",), axes=((0.0, 0.0, 1.0),),
                   joint_names=("j",), body_names=("b",))
    good = dict(joint_rotation=[[1.0, 0, 0, 0]], joint_translation=[[0.0, 0, 0]], mass=[1.0],
                com=[[0.0, 0, 0.1]], inertia=[np.eye(3)])
    Model(top, **good)
    with pytest.raises(ModelError, match="parent index"):
        Topology(parents=(0,), joint_types=("revolute",), axes=((0.0, 0.0, 1.0),),
                 joint_names=("j",), body_names=("b",))
    with pytest.raises(ModelError, match="unsupported joint type 'fixed'"):
        dataclasses.replace(top, joint_types=("fixed",))
    with pytest.raises(ModelError, match="not a unit 3-vector"):
        dataclasses.replace(top, axes=((0.0, 0.0, 2.0),))
    with pytest.raises(ModelError, match="Model.mass has shape"):
        Model(top, **(good | {"mass": [1.0, 2.0]}))
    with pytest.raises(ModelError, match="not a unit quaternion"):
        Model(top, **(good | {"joint_rotation": [[1.0, 1.0, 0, 0]]}))
    with pytest.raises(ModelError, match="body 'b' .joint 'j'.: Model.mass/inertia: inertia is "
                                         "not positive"):
        Model(top, **(good | {"inertia": [np.diag([1.0, 1.0, -1.0])]}))
    with pytest.raises(ModelError, match="negative mass"):
        Model(top, **(good | {"mass": [-1.0]}))
    with pytest.raises(ModelError, match=r"body 'b' .joint 'j'.: Model.com is not finite: "
                                         r"\[0.0, nan, 0.1\]"):
        Model(top, **(good | {"com": [[0.0, np.nan, 0.1]]}))
    with pytest.raises(ModelError, match="triangle inequality"):
        Model(top, **(good | {"inertia": [np.diag([1.0, 1.0, 2.5])]}))
    with pytest.raises(TypeError, match="floating point"):
        Model(top, **(good | {"mass": np.asarray([1.0 + 0j])}))
    assert Model(top, **{k: np.asarray(v, dtype=int) for k, v in good.items()}).dtype == np.float64


def test_mujoco_errors():
    ball = """<mujoco><worldbody><body name="a"><joint name="h" axis="1 0 0"/>
      <joint name="j" type="ball"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      </body></worldbody></mujoco>"""
    with pytest.raises(ModelError, match="body 'a' has 2 joints"):
        from_mjcf(ball)
    two = """<mujoco><worldbody><body name="a"><joint name="j1" axis="1 0 0"/>
      <joint name="j2" axis="0 1 0"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      </body></worldbody></mujoco>"""
    with pytest.raises(ModelError, match="body 'a' has 2 joints"):
        from_mjcf(two)
    ref = """<mujoco><worldbody><body name="a"><joint name="j" axis="1 0 0" ref="0.5"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    with pytest.raises(ModelError, match="joint 'j': nonzero reference"):
        from_mjcf(ref)


def test_mujoco_errors_name_the_element(tmp_path):
    """MuJoCo's refusals come with the element found from MuJoCo's line number and the
    enclosing body; values MuJoCo lets through (nan position, infinite mass) are refused."""
    xml = """<mujoco><worldbody>
      <body name="a" pos="{pos}"><joint name="j" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="{mass}" diaginertia="1 1 1"/></body></worldbody></mujoco>"""
    path = tmp_path / "bad.xml"
    path.write_text(xml.format(pos="0 0 0", mass="abc"))
    with pytest.raises(ModelError, match=f"^{path}: MuJoCo refuses the model: XML Error: bad "
                                         r"format in attribute 'mass'.*\[<inertial> in body 'a', "
                                         "line 3\\]"):
        from_mjcf(path)
    with pytest.raises(ModelError, match=r"^<XML string>: body 'a': MuJoCo body_pos \[nan"):
        from_mjcf(xml.format(pos="nan 0 0", mass="1"))
    with pytest.raises(ModelError, match="body 'a': MuJoCo body_mass inf is not finite"):
        from_mjcf(xml.format(pos="0 0 0", mass="inf"))
    with pytest.raises(ModelError, match="mass and inertia of moving bodies .*Element name 'a'"):
        from_mjcf(xml.format(pos="0 0 0", mass="0"))


def test_model_check_after_edits():
    """Edits that bypass the constructor (``eqx.tree_at``, stacking leaves) are caught by
    ``Model.check``, which names the body, the field and the index in a stack; traced models
    are not checked: grad and vmap work, and under jit the check adds nothing."""
    model = random_tree(0, 3)
    bad = eqx.tree_at(lambda m: m.mass, model, model.mass.at[2].set(-1.0))
    with pytest.raises(ModelError, match=f"^body '{model.body_names[2]}' .*negative mass -1.0"):
        bad.check()
    for writer in (to_urdf, to_mjcf):
        with pytest.raises(ModelError, match="negative mass -1.0"):
            writer(bad)
    nan = eqx.tree_at(lambda m: m.com, model, model.com.at[1, 0].set(jnp.nan))
    with pytest.raises(ModelError, match=f"^body '{model.body_names[1]}'.*Model.com is not "
                                         "finite"):
        nan.check()
    heavy = eqx.tree_at(lambda m: m.mass, model, 2.0 * model.mass)
    stack = jax.tree.map(lambda *xs: jnp.stack(xs), model, heavy, bad)
    with pytest.raises(ModelError, match="^model 2 of the stack: body"):
        stack.check()
    good = jax.tree.map(lambda *xs: jnp.stack(xs), model, heavy)
    assert good.check() is good
    q, qd, qdd = np.random.default_rng(0).normal(size=(3, model.nv))
    taus = jax.vmap(lambda m: rnea(m.check(), q, qd, qdd, impl="reference"))(good)
    np.testing.assert_allclose(taus[1], rnea(heavy, q, qd, qdd, impl="reference"), rtol=1e-13)

    def total(mass):
        return rnea(eqx.tree_at(lambda m: m.mass, model, mass).check(), q, qd, qdd,
                    impl="reference").sum()

    grad = jax.grad(total)(model.mass)
    # rnea is affine in the masses (centres and inertias about them fixed): central
    # differences are exact up to rounding
    h = 1e-3
    fd = [(total(model.mass.at[i].add(h)) - total(model.mass.at[i].add(-h))) / (2 * h)
          for i in range(model.nb)]
    np.testing.assert_allclose(grad, fd, rtol=1e-8)
    # the gradient w.r.t. the whole model is a Model-shaped pytree of non-physical numbers
    # (negative "masses", non-unit "quaternions"): unflattening must not check it
    whole = jax.grad(lambda m: rnea(m, q, qd, qdd, impl="reference").sum())(model)
    np.testing.assert_allclose(whole.mass, grad, rtol=1e-12)
    assert str(jax.make_jaxpr(lambda m: m.check().mass * 2.0)(model)) == str(
        jax.make_jaxpr(lambda m: m.mass * 2.0)(model))


def test_robot_helpers():
    with pytest.raises(FileNotFoundError, match="not found"):
        example_robot_data_path("no_such_robot/robot.urdf")
    with pytest.raises(ValueError, match="unknown example robot"):
        load_example_robot("r2d2")
    stripped = urdf_without_geometry(example_robot_data_path("panda_description/urdf/panda.urdf"))
    assert "<visual" not in stripped and "<collision" not in stripped and "mesh" not in stripped
