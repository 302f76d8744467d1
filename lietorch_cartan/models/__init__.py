"""Kinematic-tree models: static topology + array parameters, loaders and built-ins.

``Model``/``Topology`` (model.py), ``ModelError`` (errors.py: every malformed or physically
invalid model or model file), URDF (urdf.py) and MuJoCo/MJCF (mjcf.py) readers and
writers, built-in models (builtin.py) and the example-robot-data / peer glue (robots.py).
"""

from lietorch_cartan.models.builtin import (insect_leg, planar_2link, planar_chain,
                                            random_tree, spatial_chain)
from lietorch_cartan.models.errors import ModelError
from lietorch_cartan.models.mjcf import from_mjcf, from_mujoco, to_mjcf
from lietorch_cartan.models import configuration
from lietorch_cartan.models.model import (JOINT_TYPES, MULTI_DOF, Model, Topology,
                                           check_inertial, virtual_chain)
from lietorch_cartan.models.robots import (EXAMPLE_ROBOTS, example_robot_data_path,
                                           example_robot_urdf, load_example_robot,
                                           mujoco_dof_index, mujoco_from_urdf,
                                           mujoco_qpos_index,
                                           pinocchio_configuration, pinocchio_indices,
                                           rigid_body_only, srdf_configuration,
                                           urdf_without_geometry)
from lietorch_cartan.models.urdf import (combine_inertials, from_urdf, to_urdf,
                                          urdf_joint_limits)

__all__ = [
    "EXAMPLE_ROBOTS", "JOINT_TYPES", "MULTI_DOF", "Model", "ModelError", "Topology",
    "check_inertial", "combine_inertials", "configuration", "example_robot_data_path",
    "example_robot_urdf", "from_mjcf", "from_mujoco", "from_urdf", "insect_leg",
    "load_example_robot", "mujoco_dof_index", "mujoco_from_urdf", "mujoco_qpos_index",
    "pinocchio_configuration", "pinocchio_indices", "planar_2link", "planar_chain",
    "random_tree", "rigid_body_only", "spatial_chain", "srdf_configuration", "to_mjcf", "to_urdf",
    "urdf_joint_limits", "urdf_without_geometry", "virtual_chain",
]
