"""Test set-up: float64 on (float32 is tested explicitly), example-robot-data paths."""

import jax

jax.config.update("jax_enable_x64", True)


import functools  # noqa: E402
from typing import NamedTuple  # noqa: E402

import pytest  # noqa: E402


class RobotCase(NamedTuple):
    """An example-robot-data robot as our Model and as the peers load it from the same URDF."""

    model: object  # lietorch_cartan.models.Model
    pin_model: object  # pinocchio.Model (fixed base)
    mj_model: object  # mujoco.MjModel, rigid-body dynamics only
    urdf: str


@pytest.fixture(scope="session")
def robot_zoo():
    """``robot_zoo(name)`` → RobotCase, each robot loaded once per session (names as in
    ``lietorch_cartan.models.robots.EXAMPLE_ROBOTS``)."""
    import pinocchio as pin

    from lietorch_cartan.models import robots

    @functools.cache
    def load(name: str) -> RobotCase:
        urdf = str(robots.example_robot_urdf(name))
        return RobotCase(robots.load_example_robot(name), pin.buildModelFromUrdf(urdf),
                         robots.mujoco_from_urdf(urdf), urdf)

    return load
