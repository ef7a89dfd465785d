"""Where a run's robot came from: a built-in name, or a robot file and its config, each with its SHA-256.

A run folder records it (`RunConfig.robot`), and so does an exported policy, so that eval, export, play and
`--resume` rebuild the robot that was trained, and say so plainly when the file has changed or moved.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass
from pathlib import Path

from spotter.errors import SpotterError


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def is_builtin(name: str) -> bool:
    from spotter.robots import BUILTIN

    return name in BUILTIN


@dataclass(frozen=True)
class RobotSource:
    robot: str  # a built-in name, or the robot file's absolute path
    config: str | None = None  # the robot config's absolute path
    robot_sha256: str | None = None
    config_sha256: str | None = None

    @staticmethod
    def of(robot: str, config: str | None = None) -> RobotSource:
        """The source of `--robot ROBOT --robot-config CONFIG` as given now (paths made absolute, files hashed)."""
        if is_builtin(robot):
            if config is not None:
                raise SpotterError(f"--robot-config is for robot files; {robot} is a built-in robot")
            return RobotSource(robot)
        path = Path(robot).resolve()
        if not path.is_file():
            raise SpotterError(f"robot file not found: {robot}")
        cfg = None if config is None else Path(config).resolve()
        if cfg is not None and not cfg.is_file():
            raise SpotterError(f"robot config not found: {config}")
        return RobotSource(
            str(path), None if cfg is None else str(cfg), sha256(path), None if cfg is None else sha256(cfg)
        )

    @property
    def stem(self) -> str:
        """A short name for run folders: the built-in name or the robot file's `robot_name`."""
        return self.robot if is_builtin(self.robot) else robot_name(Path(self.robot))

    def verify(self) -> None:
        """A SpotterError when a recorded file is missing or its content differs from what was recorded."""
        for what, path, digest in (
            ("robot file", self.robot, self.robot_sha256),
            ("robot config", self.config, self.config_sha256),
        ):
            if path is None or digest is None:
                continue  # a built-in robot, no config, or a run from before files were hashed
            p = Path(path)
            if not p.is_file():
                raise SpotterError(f"the {what} this run was trained with is gone (moved or deleted?): {p}")
            if sha256(p) != digest:
                raise SpotterError(
                    f"the {what} {p} changed since this run was trained (sha256 {digest[:12]}... recorded, "
                    f"{sha256(p)[:12]}... now); restore it or train again"
                )

    def load(self, lock: list[str] | None = None):
        """The robot, after `verify`."""
        from spotter.robots import load_robot

        self.verify()
        return load_robot(self.robot, lock=lock, config_path=self.config)

    def as_dict(self) -> dict:
        return asdict(self)


GENERIC_STEMS = ("scene", "robot", "model", "main")  # file names that say nothing of the robot
GENERIC_FOLDERS = ("xml", "xmls", "mjcf", "urdf", "urdfs", "models", "assets", "robots")


def robot_name(path: Path) -> str:
    """The robot's name from its file: the file's stem, unless that is a scene's or model's generic name
    (Menagerie's `unitree_g1/scene.xml`, Playground's `op3/xmls/scene_mjx_feetonly.xml`): then the folder's."""
    first = path.stem.lower().split("_")[0]
    if first not in GENERIC_STEMS:
        return path.stem
    for folder in list(path.resolve().parents)[:3]:  # the file's own folder, or the one above a xmls/ folder
        if folder.name and folder.name.lower() not in GENERIC_FOLDERS:
            return folder.name
    return path.stem
