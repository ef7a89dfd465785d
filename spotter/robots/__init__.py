"""Robots: built-in humanoids generated from their facts, and import of a user's MJCF or URDF.

robot = load_robot("kxr")                          # built-in
robot = load_robot("kxr", lock=["l_knee"])         # the seed's asymmetric robot
robot = load_robot("my_robot.urdf", config_path="my_robot.json")   # a user's own file
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from spotter.errors import SpotterError
from spotter.robots.assembly import assemble
from spotter.robots.builtin import atlas, jaxon, kxr
from spotter.robots.description import RobotDescription
from spotter.robots.mjcf import build_spec
from spotter.robots.robot import ActuatorParams, Robot, RobotConfig

BUILTIN: dict[str, Callable[[], RobotDescription]] = {
    "kxr": kxr.description,
    "jaxon": jaxon.description,
    "atlas": atlas.description,
}
DEFAULT_ROBOT = "kxr"


def config_from_description(desc: RobotDescription) -> RobotConfig:
    joints = desc.joints()
    return RobotConfig(
        name=desc.name,
        torso=desc.torso,
        pelvis=desc.pelvis,
        feet=desc.feet,
        hands=desc.hands,
        assist_points=desc.assist_points,
        actuators={j.name: ActuatorParams(j.kp, j.kd, j.torque, j.velocity, j.home) for j in joints},
        leg_joints=tuple(j.name for j in joints if j.group == "leg"),
        timestep=desc.timestep,
        substeps=desc.substeps,
        foot_friction=desc.foot_friction,
        baseline_speed=desc.baseline_speed,
    )


def load_builtin(name: str, lock: list[str] | None = None) -> Robot:
    if name not in BUILTIN:
        raise SpotterError(
            f"unknown robot {name!r}; built-in robots: {', '.join(BUILTIN)} (or give an .xml/.urdf path)"
        )
    desc = BUILTIN[name]()
    return assemble(build_spec(desc), config_from_description(desc), lock=lock)


def load_robot(name_or_path: str, lock: list[str] | None = None, config_path: str | None = None) -> Robot:
    """A built-in robot by name, or a user's MJCF/URDF file (with an optional JSON config of names)."""
    if name_or_path in BUILTIN:
        if config_path is not None:
            raise SpotterError(f"--robot-config is for robot files; {name_or_path} is a built-in robot")
        return load_builtin(name_or_path, lock)
    if Path(name_or_path).suffix.lower() in (".xml", ".mjcf", ".urdf") or Path(name_or_path).exists():
        from spotter.robots.importer import import_robot

        return import_robot(name_or_path, config_path=config_path, lock=lock)
    return load_builtin(name_or_path, lock)


__all__ = ["BUILTIN", "DEFAULT_ROBOT", "Robot", "RobotConfig", "ActuatorParams", "load_robot", "load_builtin"]
