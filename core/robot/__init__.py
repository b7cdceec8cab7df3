"""The robot description: the shipped stand-in URDF, its crouch pose, and how to load one's own.

See :mod:`gazeintent.robot.description` and ``docs/actuator.md``.
"""

from gazeintent.robot.description import (
    SIDECAR_FORMAT,
    RobotDescription,
    RobotDescriptionError,
    default_urdf_path,
    load_description,
)

__all__ = [
    "SIDECAR_FORMAT",
    "RobotDescription",
    "RobotDescriptionError",
    "default_urdf_path",
    "load_description",
]
