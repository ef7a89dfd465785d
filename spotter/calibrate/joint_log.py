"""Joint logs for calibration, checked on reading. Format: see `spotter.baseline.simulate` (CSV with an
optional `# spotter log, robot=NAME` first line, then column names; or NPZ). Units: s, rad, rad, N m, m, m/s.

Required: `time` (strictly increasing) and `q_<joint>` for every actuated joint of the robot. Optional:
`target_<joint>` (for open-loop replay), `cmd_vx, cmd_vy, cmd_wz` (the commands a closed-loop controller
followed; zero if absent), `base_x ... base_qz` (the initial base pose; the home pose if absent)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spotter.errors import SpotterError
from spotter.robots import Robot

BASE_POSE = ("base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz")
COMMANDS = ("cmd_vx", "cmd_vy", "cmd_wz")


@dataclass
class JointLog:
    path: str
    time: np.ndarray  # (T,) [s]
    q: np.ndarray  # (T, nu) [rad], in the robot's actuator order
    targets: np.ndarray | None  # (T, nu) [rad] joint targets sent, if logged
    commands: np.ndarray  # (T, 3) vx, vy [m/s], wz [rad/s]
    base_pose: np.ndarray | None  # (T, 7) root position and quaternion, if logged

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.time)))

    def window(self, start_s: float | None, end_s: float | None) -> np.ndarray:
        """Row mask of the loss window [start_s, end_s] (inclusive, in the log's time)."""
        lo = -np.inf if start_s is None else start_s
        hi = np.inf if end_s is None else end_s
        mask = (self.time >= lo) & (self.time <= hi)
        if not mask.any():
            raise SpotterError(f"{self.path}: no rows in the window [{start_s}, {end_s}] s")
        return mask


def _read_table(path: Path) -> tuple[dict[str, np.ndarray], str | None]:
    if path.suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                robot = str(z["robot"]) if "robot" in z.files else None
                return {k: np.asarray(z[k], dtype=float) for k in z.files if k != "robot"}, robot
        except (OSError, ValueError) as err:
            raise SpotterError(f"{path}: not a readable NPZ log ({err})") from None
    lines = path.read_text().splitlines()
    robot = None
    while lines and lines[0].startswith("#"):
        found = re.search(r"robot=(\S+)", lines.pop(0))
        robot = found.group(1) if found else robot
    if not lines:
        raise SpotterError(f"{path}: the log has no header row")
    columns = [c.strip() for c in lines[0].split(",")]
    rows = [line for line in lines[1:] if line.strip()]
    try:
        table = np.array([[float(v) for v in line.split(",")] for line in rows], dtype=float).reshape(-1, len(columns))
    except ValueError:
        raise SpotterError(f"{path}: every row needs {len(columns)} numeric values, one per column") from None
    return {c: table[:, i] for i, c in enumerate(columns)}, robot


def _robot_with_joints(joints: set[str]) -> str | None:
    """The built-in robot whose actuated joints are exactly `joints`, if any (only asked when columns are missing)."""
    from spotter.robots import BUILTIN, load_builtin

    for name in BUILTIN:
        if set(load_builtin(name).joint_names) == joints:
            return name
    return None


def read_log(path: str, robot: Robot) -> JointLog:
    """The log at `path`, checked against `robot`; every problem is a one-line SpotterError."""
    p = Path(path)
    if not p.is_file():
        raise SpotterError(f"{path}: no such log file")
    if p.suffix.lower() not in (".csv", ".npz"):
        raise SpotterError(f"{path}: expected a .csv or .npz log")
    cols, logged_robot = _read_table(p)
    if logged_robot is not None and logged_robot != robot.name:
        raise SpotterError(f"{path}: the log is for robot {logged_robot!r}, not {robot.name!r}")
    if "time" not in cols:
        raise SpotterError(f"{path}: no 'time' column")
    missing = [f"q_{n}" for n in robot.joint_names if f"q_{n}" not in cols]
    if missing:
        owner = _robot_with_joints({c[2:] for c in cols if c.startswith("q_")})
        if owner is not None and owner != robot.name:
            raise SpotterError(f"{path}: the log has the joints of robot {owner!r}, not {robot.name!r}")
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise SpotterError(f"{path}: missing joint columns {', '.join(missing[:3])}{more}")
    time = cols["time"]
    if len(time) < 2:
        raise SpotterError(f"{path}: the log needs at least two rows")
    names = ["time", *(f"q_{n}" for n in robot.joint_names)]
    has_targets = all(f"target_{n}" in cols for n in robot.joint_names)
    if has_targets:
        names += [f"target_{n}" for n in robot.joint_names]
    names += [c for c in (*COMMANDS, *BASE_POSE) if c in cols]
    bad = np.flatnonzero(~np.isfinite(np.stack([cols[c] for c in names], axis=1)).all(axis=1))
    if len(bad):
        raise SpotterError(f"{path}: {len(bad)} rows with NaN or infinite values (first: row {bad[0] + 1})")
    steps = np.diff(time)
    if (steps <= 0).any():
        row = int(np.flatnonzero(steps <= 0)[0]) + 2
        raise SpotterError(f"{path}: time does not increase at row {row} ({time[row - 2]:g} -> {time[row - 1]:g} s)")
    return JointLog(
        path=str(path),
        time=time,
        q=np.stack([cols[f"q_{n}"] for n in robot.joint_names], axis=1),
        targets=np.stack([cols[f"target_{n}"] for n in robot.joint_names], axis=1) if has_targets else None,
        commands=np.stack([cols.get(c, np.zeros_like(time)) for c in COMMANDS], axis=1),
        base_pose=np.stack([cols[c] for c in BASE_POSE], axis=1) if all(c in cols for c in BASE_POSE) else None,
    )
