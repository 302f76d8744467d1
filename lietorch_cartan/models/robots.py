"""Robots of ``example-robot-data`` and the glue to compare them with MuJoCo and Pinocchio.

``example-robot-data`` is installed as a cmeel package: its URDFs live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` (there is no importable
Python module); set ``EXAMPLE_ROBOT_DATA_DIR`` to use another copy.

``mujoco_from_urdf`` compiles a URDF with MuJoCo's own URDF parser (geometry stripped: no
meshes needed) and switches off everything that is not rigid-body dynamics (joint limits,
equality constraints such as URDF mimic joints, contacts, damping, friction loss, armature,
springs), so that ``mj_inverse``/``mj_forward``/``mj_fullM`` compute exactly what
``rnea``/``forward_dynamics``/``mass_matrix`` do. ``mujoco_dof_index`` (velocities),
``mujoco_qpos_index`` (configurations) and ``pinocchio_indices`` map a model's joint order
onto the peers' by joint name (`Topology.joint_units`: a free joint J is the peers' joint J,
7 q and 6 v entries, a spherical one 4 and 3; continuous joints are one coordinate here,
(cos q, sin q) in Pinocchio). They map positions only: the coordinates themselves differ
for free joints (quaternion order in Pinocchio, world-frame linear velocity in MuJoCo:
`lietorch_cartan.models.configuration`). ``pinocchio_configuration`` converts q. The peers'
dynamics at a batch of states in the model's order and coordinates:
`lietorch_cartan.groundtruth.pinocchio_dynamics` and ``mujoco_dynamics``.

Floating bases: ``load_example_robot(name, floating_base=True)`` is ``from_urdf(...,
floating_base=True)``, Pinocchio's ``buildModelFromUrdf(path, pin.JointModelFreeFlyer())``;
``mujoco_from_urdf(source, floating_base=True)`` the same model for MuJoCo (a free joint
``"root_joint"`` on the root link).
"""

from __future__ import annotations

import os
import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np

from lietorch_cartan.models.model import MULTI_DOF, Model
from lietorch_cartan.models.urdf import ROOT_JOINT, _parse_root, from_urdf

#: name → path relative to the robots directory of example-robot-data
EXAMPLE_ROBOTS: dict[str, str] = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_continuous":
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "talos": "talos_data/robots/talos_reduced.urdf",
    "talos_full": "talos_data/robots/talos_full_v2.urdf",
    # legged robots, usually loaded with floating_base=True (ANYmal B is not here: its
    # "base" link's inertia has all six entries 1e-6, no rigid body has it)
    "solo12": "solo_description/robots/solo12.urdf",
    "go2": "go2_description/urdf/go2.urdf",
}

_RELATIVE = pathlib.Path("cmeel.prefix", "share", "example-robot-data", "robots")


def example_robot_data_path(relpath: str = "") -> pathlib.Path:
    """Absolute path of ``relpath`` inside example-robot-data's ``robots`` directory
    (``$EXAMPLE_ROBOT_DATA_DIR`` first, then every ``sys.path`` entry); FileNotFoundError
    if the package is not installed or the file does not exist."""
    candidates = []
    if os.environ.get("EXAMPLE_ROBOT_DATA_DIR"):
        candidates.append(pathlib.Path(os.environ["EXAMPLE_ROBOT_DATA_DIR"]))
    candidates += [pathlib.Path(p) / _RELATIVE for p in sys.path if p]
    for base in candidates:
        if base.is_dir():
            path = base / relpath
            if not path.exists():
                raise FileNotFoundError(f"{relpath!r} not found in example-robot-data at {base}")
            return path
    raise FileNotFoundError("example-robot-data not found (pip install example-robot-data, or "
                            "set EXAMPLE_ROBOT_DATA_DIR to its robots/ directory)")


def example_robot_urdf(name: str) -> pathlib.Path:
    """Path of the URDF of one of ``EXAMPLE_ROBOTS``."""
    if name not in EXAMPLE_ROBOTS:
        raise ValueError(f"unknown example robot {name!r}; choose from {sorted(EXAMPLE_ROBOTS)}")
    return example_robot_data_path(EXAMPLE_ROBOTS[name])


def load_example_robot(name: str, dtype=None, floating_base: bool = False) -> Model:
    """``from_urdf`` of one of ``EXAMPLE_ROBOTS``: fixed base, or with ``floating_base`` the
    root link on a free joint ``"root_joint"``."""
    return from_urdf(example_robot_urdf(name), floating_base=floating_base, dtype=dtype)


def srdf_configuration(model: Model, srdf: str, state: str, extra: dict | None = None) -> np.ndarray:
    """q (nv,) of the SRDF's ``<group_state name=state>`` (``srdf`` a path relative to
    example-robot-data's robots folder, e.g. ``"kinova_description/srdf/kinova.srdf"``) in
    ``model.joint_names`` order; ``extra``: values of joints the state leaves out (the Panda's
    mimic finger joint). 1-DoF joints only."""
    path = example_robot_data_path(srdf)
    root = ET.parse(path).getroot()
    for gs in root.iter("group_state"):
        if gs.get("name") == state:
            values = {j.get("name"): float(j.get("value")) for j in gs.iter("joint")}
            values.update(extra or {})
            missing = [n for n in model.joint_names if n not in values]
            if missing:
                raise ValueError(f"group_state {state!r} of {path} lacks joints {missing}")
            return np.asarray([values[n] for n in model.joint_names])
    raise ValueError(f"no group_state {state!r} in {path}")


def urdf_without_geometry(source) -> str:
    """The URDF (path or XML string) as an XML string without ``<visual>``, ``<collision>``,
    ``<gazebo>``, ``<transmission>`` and ``<material>`` elements."""
    robot = _parse_root(source)
    for link in robot.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for tag in ("gazebo", "transmission", "material", "mujoco"):
        for el in robot.findall(tag):
            robot.remove(el)
    return ET.tostring(robot, encoding="unicode")


def rigid_body_only(mj_model):
    """Switch off, in place, all MuJoCo terms that are not rigid-body dynamics: contacts,
    limits, equality constraints, friction loss, springs, damping, armature, gravity
    compensation. Returns the model."""
    import mujoco

    bits = mujoco.mjtDisableBit
    for flag in ("mjDSBL_CONTACT", "mjDSBL_LIMIT", "mjDSBL_EQUALITY", "mjDSBL_FRICTIONLOSS",
                 "mjDSBL_SPRING", "mjDSBL_DAMPER", "mjDSBL_CONSTRAINT"):
        mj_model.opt.disableflags |= int(getattr(bits, flag))
    for field in ("dof_damping", "dof_armature", "dof_frictionloss", "jnt_stiffness",
                  "body_gravcomp"):
        getattr(mj_model, field)[:] = 0.0
    return mj_model


def mujoco_from_urdf(source, gravity=(0.0, 0.0, -9.81), floating_base: bool = False):
    """A ``mujoco.MjModel`` compiled by MuJoCo's URDF parser from a URDF path or string
    (geometry stripped, fixed links fused, inertias as given), made ``rigid_body_only``.
    ``floating_base``: the root link on a free joint ``"root_joint"`` (as
    ``from_urdf(source, floating_base=True)``; MuJoCo's parser makes a URDF ``floating``
    joint a free joint)."""
    import mujoco

    robot = ET.fromstring(urdf_without_geometry(source))
    if floating_base:
        children = {el.get("link") for el in robot.iter("child")}
        roots = [lk.get("name") for lk in robot.findall("link") if lk.get("name") not in children]
        if len(roots) != 1:
            raise ValueError(f"URDF must have exactly one root link, found {roots}")
        world = "lietorch_cartan_world"
        ET.SubElement(robot, "link", {"name": world})
        joint = ET.SubElement(robot, "joint", {"name": ROOT_JOINT, "type": "floating"})
        ET.SubElement(joint, "parent", {"link": world})
        ET.SubElement(joint, "child", {"link": roots[0]})
    extension = ET.SubElement(robot, "mujoco")
    ET.SubElement(extension, "compiler", {"discardvisual": "true", "fusestatic": "true",
                                          "inertiafromgeom": "false", "balanceinertia": "false",
                                          "angle": "radian"})
    mj_model = mujoco.MjModel.from_xml_string(ET.tostring(robot, encoding="unicode"))
    mj_model.opt.gravity[:] = gravity
    return rigid_body_only(mj_model)


def _mujoco_joint(mj_model, name: str) -> int:
    import mujoco

    jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if jid < 0:
        raise ValueError(f"MuJoCo model has no joint named {name!r}")
    return jid


def _check_kind(peer: str, name: str, kind: str, nq: int, nv: int, want_nq: int, want_nv: int):
    if (nq, nv) != (want_nq, want_nv):
        raise ValueError(f"joint {name!r} ({kind}) has {want_nq} configuration and {want_nv} "
                         f"velocity coordinates here, {nq} and {nv} in the {peer} model")


def mujoco_dof_index(model: Model, mj_model) -> np.ndarray:
    """(nv,) int: ``mj_vector[index]`` is ``model``'s velocity-sized vector (qvel, qacc,
    forces) in ``model``'s order, by joint name (a free or spherical joint's 6 or 3
    entries in order); for the mass matrix ``M_mj[np.ix_(index, index)]``. Without multi-DoF
    joints it indexes qpos too (``mujoco_qpos_index`` in general). The coordinates of a free
    joint differ (``configuration.to_mujoco``)."""
    import mujoco

    sizes = {int(mujoco.mjtJoint.mjJNT_FREE): (7, 6), int(mujoco.mjtJoint.mjJNT_BALL): (4, 3),
             int(mujoco.mjtJoint.mjJNT_HINGE): (1, 1), int(mujoco.mjtJoint.mjJNT_SLIDE): (1, 1)}
    out = []
    for name, kind, vs, qs in model.topology.joint_units:
        jid = _mujoco_joint(mj_model, name)
        _check_kind("MuJoCo", name, kind, *sizes[int(mj_model.jnt_type[jid])],
                    qs.stop - qs.start, vs.stop - vs.start)
        out += range(int(mj_model.jnt_dofadr[jid]), int(mj_model.jnt_dofadr[jid]) + vs.stop
                     - vs.start)
    return np.asarray(out, dtype=np.int64)


def mujoco_qpos_index(model: Model, mj_model) -> np.ndarray:
    """(nq,) int: ``qpos[index]`` is MuJoCo's configuration in ``model``'s order, by joint
    name (7 entries of a free joint, 4 of a ball joint); convert the coordinates with
    ``configuration.from_mujoco``/``to_mujoco``."""
    mujoco_dof_index(model, mj_model)  # the joints exist and have the right sizes
    out = []
    for name, _, _, qs in model.topology.joint_units:
        adr = int(mj_model.jnt_qposadr[_mujoco_joint(mj_model, name)])
        out += range(adr, adr + qs.stop - qs.start)
    return np.asarray(out, dtype=np.int64)


def pinocchio_indices(model: Model, pin_model):
    """(idx_q, nq_j, idx_v): per joint of ``model.topology.joint_units`` (for models without
    multi-DoF joints, per ``model.joint_names``) where its configuration starts in the
    Pinocchio model and its size there (nq_j = 2 for continuous joints: cos, sin; 7 free,
    4 spherical); idx_v (nv,): the Pinocchio velocity index of each of ``model``'s velocity
    coordinates (``v_pin[idx_v] = v``; free-flyer and spherical velocities are ours)."""
    idx_q, nq_j, idx_v = [], [], []
    for name, kind, vs, qs in model.topology.joint_units:
        if not pin_model.existJointName(name):
            raise ValueError(f"Pinocchio model has no joint named {name!r}")
        j = pin_model.getJointId(name)
        if kind in MULTI_DOF:
            _check_kind("Pinocchio", name, kind, pin_model.nqs[j], pin_model.nvs[j],
                        qs.stop - qs.start, vs.stop - vs.start)
        elif pin_model.nvs[j] != 1:
            raise ValueError(f"joint {name!r} ({kind}) has 1 velocity coordinate here, "
                             f"{pin_model.nvs[j]} in the Pinocchio model")
        idx_q.append(pin_model.idx_qs[j])
        nq_j.append(pin_model.nqs[j])
        idx_v += range(pin_model.idx_vs[j], pin_model.idx_vs[j] + vs.stop - vs.start)
    return np.asarray(idx_q), np.asarray(nq_j), np.asarray(idx_v)


def pinocchio_configuration(model: Model, pin_model, q) -> np.ndarray:
    """Pinocchio's configuration vector for ``model``'s q (nq,): (cos, sin) for continuous
    joints, quaternions (x, y, z, w) for free and spherical joints (the numbers of
    ``configuration.to_pinocchio``, computed in float64 NumPy)."""
    idx_q, nq_j, _ = pinocchio_indices(model, pin_model)
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (model.nq,):
        raise ValueError(f"q must have shape ({model.nq},), got {q.shape}")
    out = np.zeros(pin_model.nq)
    for (_, kind, _, qs), iq, n in zip(model.topology.joint_units, idx_q, nq_j):
        x = q[qs]
        if kind in MULTI_DOF:
            out[iq:iq + n] = np.concatenate([x[:-4], x[-3:], x[-4:-3]])  # wxyz → xyzw
        elif n == 2:
            out[iq], out[iq + 1] = np.cos(x[0]), np.sin(x[0])
        else:
            out[iq] = x[0]
    return out
