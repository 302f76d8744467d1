"""Robots of ``example-robot-data`` and the glue to compare them with MuJoCo and Pinocchio.

``example-robot-data`` is installed as a cmeel package: its URDFs live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` (there is no importable
Python module); set ``EXAMPLE_ROBOT_DATA_DIR`` to use another copy.

``mujoco_from_urdf`` compiles a URDF with MuJoCo's own URDF parser (geometry stripped: no
meshes needed) and switches off everything that is not rigid-body dynamics (joint limits,
equality constraints such as URDF mimic joints, contacts, damping, friction loss, armature,
springs), so that ``mj_inverse``/``mj_forward``/``mj_fullM`` compute exactly what
``rnea``/``forward_dynamics``/``mass_matrix`` do. ``mujoco_dof_index`` and
``pinocchio_indices`` map a model's joint order onto the peers' (continuous joints are one
coordinate here, (cos q, sin q) in Pinocchio). The peers' dynamics at a batch of states in
the model's order: `lietorch_cartan.groundtruth.pinocchio_dynamics` and ``mujoco_dynamics``.
"""

from __future__ import annotations

import os
import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np

from lietorch_cartan.models.model import Model
from lietorch_cartan.models.urdf import _parse_root, from_urdf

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


def load_example_robot(name: str, dtype=None) -> Model:
    """``from_urdf`` of one of ``EXAMPLE_ROBOTS`` (fixed base)."""
    return from_urdf(example_robot_urdf(name), dtype=dtype)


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


def mujoco_from_urdf(source, gravity=(0.0, 0.0, -9.81)):
    """A ``mujoco.MjModel`` compiled by MuJoCo's URDF parser from a URDF path or string
    (geometry stripped, fixed links fused, inertias as given), made ``rigid_body_only``."""
    import mujoco

    robot = ET.fromstring(urdf_without_geometry(source))
    extension = ET.SubElement(robot, "mujoco")
    ET.SubElement(extension, "compiler", {"discardvisual": "true", "fusestatic": "true",
                                          "inertiafromgeom": "false", "balanceinertia": "false",
                                          "angle": "radian"})
    mj_model = mujoco.MjModel.from_xml_string(ET.tostring(robot, encoding="unicode"))
    mj_model.opt.gravity[:] = gravity
    return rigid_body_only(mj_model)


def mujoco_dof_index(model: Model, mj_model) -> np.ndarray:
    """(nv,) int: ``mj_vector[index]`` is ``model``'s vector (qpos, qvel, qacc, forces) in
    ``model.joint_names`` order; for the mass matrix ``M_mj[np.ix_(index, index)]``."""
    import mujoco

    out = []
    for name in model.joint_names:
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ValueError(f"MuJoCo model has no joint named {name!r}")
        out.append(int(mj_model.jnt_dofadr[jid]))
    return np.asarray(out)


def pinocchio_indices(model: Model, pin_model):
    """(idx_q, nq_j, idx_v) arrays in ``model.joint_names`` order: where each joint's
    configuration starts (nq_j = 2 for continuous joints: cos, sin) and its velocity index
    in the Pinocchio model."""
    idx_q, nq_j, idx_v = [], [], []
    for name in model.joint_names:
        if not pin_model.existJointName(name):
            raise ValueError(f"Pinocchio model has no joint named {name!r}")
        j = pin_model.getJointId(name)
        idx_q.append(pin_model.idx_qs[j])
        nq_j.append(pin_model.nqs[j])
        idx_v.append(pin_model.idx_vs[j])
    return np.asarray(idx_q), np.asarray(nq_j), np.asarray(idx_v)


def pinocchio_configuration(model: Model, pin_model, q) -> np.ndarray:
    """Pinocchio's configuration vector for ``model``'s q (nq,) (cos, sin for continuous)."""
    idx_q, nq_j, _ = pinocchio_indices(model, pin_model)
    q = np.asarray(q, dtype=np.float64)
    out = np.zeros(pin_model.nq)
    for k, (iq, n) in enumerate(zip(idx_q, nq_j)):
        if n == 2:
            out[iq], out[iq + 1] = np.cos(q[k]), np.sin(q[k])
        else:
            out[iq] = q[k]
    return out
