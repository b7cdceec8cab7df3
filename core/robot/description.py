"""The robot description: a URDF plus the few facts a URDF cannot say (tip frame, tip axis, crouch).

The shipped robot is ``handheld.urdf`` beside this module, a stand-in geometry for the cooperative
handheld robot (a handle carrying a 6-DoF tip mechanism of XM430-class servos) to be replaced by the
real robot's file. Its sidecar ``handheld.json`` names the tip frame, the tip's pointing axis in
that frame, and the named joint configurations, of which ``crouch`` (the retreat pose) is required.

A user's robot loads the same way: ``load_description(Path("my_robot.urdf"))`` reads
``my_robot.json`` beside it when it exists; ``tip_frame``/``tip_axis``/``crouch_rad`` given as
arguments override the sidecar (so a URDF without a sidecar loads too).

Sidecar format (``"format": "gazeintent.robot/1"``)::

    {"format": "gazeintent.robot/1", "tip_frame": "tip", "tip_axis": [1, 0, 0],
     "configurations": {"crouch": {"joint_name": angle_rad, ...}, ...}}
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from gazeintent.roles import JointSpec

__all__ = [
    "SIDECAR_FORMAT",
    "RobotDescription",
    "RobotDescriptionError",
    "default_urdf_path",
    "load_description",
]

FloatArray = npt.NDArray[np.float64]

SIDECAR_FORMAT = "gazeintent.robot/1"


class RobotDescriptionError(ValueError):
    """A robot description (URDF or its sidecar) that cannot be used, with what to do about it."""


@dataclass(frozen=True)
class RobotDescription:
    """A loaded robot: its URDF text, joints and named configurations.

    :param urdf_path: where the URDF was read from.
    :param urdf_xml: the URDF's text (Pinocchio builds its model from it).
    :param joints: the actuated joints in URDF (Pinocchio) order, limits in rad and rad/s.
    :param tip_frame: name of the frame at the robot's tip.
    :param tip_axis: unit pointing axis of the tip, in the tip frame, shape (3,).
    :param configurations: name → joint angles (rad), shape (n_joints,), URDF order; has ``crouch``.
    """

    urdf_path: Path
    urdf_xml: str
    joints: tuple[JointSpec, ...]
    tip_frame: str
    tip_axis: FloatArray
    configurations: dict[str, FloatArray]

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in URDF order."""
        return tuple(j.name for j in self.joints)

    @property
    def lower_rad(self) -> FloatArray:
        """Lower joint limits (rad), shape (n_joints,)."""
        return np.array([j.lower_rad for j in self.joints], dtype=float)

    @property
    def upper_rad(self) -> FloatArray:
        """Upper joint limits (rad), shape (n_joints,)."""
        return np.array([j.upper_rad for j in self.joints], dtype=float)

    @property
    def crouch(self) -> FloatArray:
        """The retreat pose (rad), shape (n_joints,), URDF order (a copy)."""
        return self.configurations["crouch"].copy()


def default_urdf_path() -> Path:
    """Path of the shipped stand-in robot's URDF (``gazeintent/robot/handheld.urdf``)."""
    return Path(str(resources.files("gazeintent.robot").joinpath("handheld.urdf")))


def _joint_specs(urdf_xml: str, where: Path) -> tuple[JointSpec, ...]:
    import pinocchio as pin

    try:
        model = pin.buildModelFromXML(urdf_xml)
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"{where}: Pinocchio cannot read this URDF ({exc}); check that it is valid URDF"
        ) from exc
    if model.nq != model.nv:
        raise RobotDescriptionError(
            f"{where}: the model has {model.nq} configuration values for {model.nv} joints; "
            "use `revolute` or `prismatic` joints with limits, not `continuous` or floating ones"
        )
    specs = []
    for i in range(1, model.njoints):
        idx = model.idx_qs[i]
        specs.append(
            JointSpec(
                name=str(model.names[i]),
                lower_rad=float(model.lowerPositionLimit[idx]),
                upper_rad=float(model.upperPositionLimit[idx]),
                max_velocity_rad_s=float(model.velocityLimit[model.idx_vs[i]]),
            )
        )
    for s in specs:
        if not (np.isfinite(s.lower_rad) and np.isfinite(s.upper_rad) and s.lower_rad < s.upper_rad):
            raise RobotDescriptionError(
                f"{where}: joint {s.name!r} has no usable limits; give it <limit lower upper>"
            )
        if not (np.isfinite(s.max_velocity_rad_s) and s.max_velocity_rad_s > 0):
            raise RobotDescriptionError(
                f"{where}: joint {s.name!r} needs a positive <limit velocity=...> (rad/s)"
            )
    return tuple(specs)


def _configuration(
    name: str, value: dict[str, float] | Sequence[float], joints: tuple[JointSpec, ...], where: Path
) -> FloatArray:
    names = [j.name for j in joints]
    if isinstance(value, dict):
        missing = [n for n in names if n not in value]
        extra = [k for k in value if k not in names]
        if missing or extra:
            raise RobotDescriptionError(
                f"{where}: configuration {name!r} must give every joint by name; "
                f"missing {missing}, unknown {extra}"
            )
        q = np.array([float(value[n]) for n in names], dtype=float)
    else:
        q = np.asarray(list(value), dtype=float)
        if q.shape != (len(names),):
            raise RobotDescriptionError(
                f"{where}: configuration {name!r} has {q.size} angles for {len(names)} joints {names}"
            )
    lo = np.array([j.lower_rad for j in joints])
    hi = np.array([j.upper_rad for j in joints])
    outside = [names[i] for i in np.flatnonzero((q < lo) | (q > hi))]
    if outside:
        raise RobotDescriptionError(
            f"{where}: configuration {name!r} puts joints {outside} outside their limits"
        )
    return q


def load_description(
    urdf_path: Path | None = None,
    *,
    tip_frame: str | None = None,
    tip_axis: Sequence[float] | None = None,
    crouch_rad: Sequence[float] | None = None,
) -> RobotDescription:
    """Load a robot: the URDF and its sidecar ``<stem>.json`` (when present), with overrides.

    :param urdf_path: the URDF; None loads the shipped stand-in robot.
    :param tip_frame: tip frame name (overrides the sidecar).
    :param tip_axis: pointing axis in the tip frame, shape (3,) (overrides the sidecar; default +x).
    :param crouch_rad: retreat pose, one angle per joint in URDF order, rad (overrides the sidecar).
    :raises RobotDescriptionError: a missing file, an unreadable URDF, no tip frame or no crouch.
    """
    path = Path(urdf_path) if urdf_path is not None else default_urdf_path()
    if not path.is_file():
        raise RobotDescriptionError(
            f"robot URDF {path} does not exist; set the kinematics param urdf_path to your file"
        )
    xml = path.read_text(encoding="utf-8")
    joints = _joint_specs(xml, path)

    sidecar: dict[str, Any] = {}
    side_path = path.with_suffix(".json")
    if side_path.is_file():
        try:
            sidecar = json.loads(side_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise RobotDescriptionError(f"{side_path}: not valid JSON ({exc})") from exc
        if sidecar.get("format") != SIDECAR_FORMAT:
            raise RobotDescriptionError(f'{side_path}: expected "format": "{SIDECAR_FORMAT}"')

    frame = tip_frame if tip_frame is not None else sidecar.get("tip_frame")
    if not frame:
        raise RobotDescriptionError(
            f"{path}: no tip frame; give tip_frame in the params or in {side_path.name}"
        )
    import pinocchio as pin

    model = pin.buildModelFromXML(xml)
    if not model.existFrame(frame):
        raise RobotDescriptionError(
            f"{path}: no frame named {frame!r}; frames are {[f.name for f in model.frames]}"
        )
    axis = np.asarray(
        tip_axis if tip_axis is not None else sidecar.get("tip_axis", (1.0, 0.0, 0.0)), dtype=float
    )
    if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
        raise RobotDescriptionError(f"{path}: tip_axis must be a non-zero 3-vector, got {axis.tolist()}")
    axis = axis / np.linalg.norm(axis)

    configs: dict[str, FloatArray] = {}
    for name, value in dict(sidecar.get("configurations", {})).items():
        configs[str(name)] = _configuration(str(name), value, joints, side_path)
    if crouch_rad is not None:
        configs["crouch"] = _configuration("crouch", crouch_rad, joints, path)
    if "crouch" not in configs:
        raise RobotDescriptionError(
            f"{path}: no crouch configuration; give crouch_rad in the params "
            f'or a "crouch" entry in {side_path.name}'
        )
    return RobotDescription(
        urdf_path=path,
        urdf_xml=xml,
        joints=joints,
        tip_frame=str(frame),
        tip_axis=axis,
        configurations=configs,
    )
