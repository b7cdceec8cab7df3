"""Coordinate frames: where the task surface lies in the world (motion-capture) frame.

``surface``: the task screen plane in mm, origin at its top-left corner, x right, y down.
``world``: the motion-capture frame in metres. By default the screen lies flat on the table at
world z = 0 with its top-left corner at the world origin, surface x along world +x and surface y
(down the screen, towards the user) along world -y; the surface normal x × y then points into the
table (world -z). A lab calibrates its own rig in the ``[surface]`` config section.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["SurfacePose", "nominal_handle_pose"]

FloatArray = npt.NDArray[np.float64]


class SurfacePose(BaseModel):
    """Pose of the surface frame in the world frame.

    :param origin_m: world position (m) of the surface's top-left corner.
    :param x_axis: world direction of surface +x (unit vector).
    :param y_axis: world direction of surface +y (unit vector, orthogonal to ``x_axis``).
    :param size_mm: surface width and height in mm (the paper's 40-inch screen is about 885 × 498).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    x_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    y_axis: tuple[float, float, float] = (0.0, -1.0, 0.0)
    size_mm: tuple[float, float] = Field(default=(885.0, 498.0))

    @model_validator(mode="after")
    def _orthonormal(self) -> SurfacePose:
        x, y = np.asarray(self.x_axis), np.asarray(self.y_axis)
        if abs(np.linalg.norm(x) - 1) > 1e-6 or abs(np.linalg.norm(y) - 1) > 1e-6:
            raise ValueError("surface x_axis and y_axis must be unit vectors")
        if abs(float(x @ y)) > 1e-6:
            raise ValueError("surface x_axis and y_axis must be orthogonal")
        return self

    @property
    def rotation(self) -> FloatArray:
        """3×3 rotation whose columns are the surface x, y and normal axes in world coordinates."""
        x, y = np.asarray(self.x_axis, dtype=float), np.asarray(self.y_axis, dtype=float)
        return np.asarray(np.column_stack([x, y, np.cross(x, y)]), dtype=float)

    def to_world(self, x_mm: float, y_mm: float) -> FloatArray:
        """World position (m), shape (3,), of the surface point (x_mm, y_mm)."""
        offset = self.rotation[:, :2] @ np.array([x_mm, y_mm]) / 1000.0
        return np.asarray(np.asarray(self.origin_m, dtype=float) + offset, dtype=float)

    def to_surface(self, p_world_m: FloatArray) -> tuple[float, float]:
        """Surface coordinates (mm) of the projection of a world point (m) onto the surface plane."""
        d = np.asarray(p_world_m, dtype=float) - np.asarray(self.origin_m, dtype=float)
        xy = self.rotation[:, :2].T @ d * 1000.0
        return float(xy[0]), float(xy[1])


def nominal_handle_pose(
    surface: SurfacePose, aim_mm: tuple[float, float], *, height_m: float = 0.30, back_m: float = 0.12
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """A plausible pose of the handle while its user points the robot at ``aim_mm``.

    The handle frame has +x forward (the tip's direction at zero joint angles) and +z up. The user
    holds it ``height_m`` above the surface and ``back_m`` towards themselves (surface +y) from the
    aim point, with +x pointing at the aim point. Used by the simulated participant for its
    HandlePose stream and by kinematics when no pose has arrived.

    :returns: (position in m, unit quaternion x, y, z, w), both in the world frame.
    """
    from scipy.spatial.transform import Rotation

    rot = surface.rotation
    up = -rot[:, 2]
    towards_user = rot[:, 1]
    aim = surface.to_world(*aim_mm)
    position = aim + up * height_m + towards_user * back_m
    x_h = aim - position
    x_h /= np.linalg.norm(x_h)
    z_h = up - (up @ x_h) * x_h
    z_h /= np.linalg.norm(z_h)
    y_h = np.cross(z_h, x_h)
    quat = Rotation.from_matrix(np.column_stack([x_h, y_h, z_h])).as_quat()
    p = (float(position[0]), float(position[1]), float(position[2]))
    q = (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3]))
    return p, q
