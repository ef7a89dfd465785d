"""`spotter play POLICY`: replay an exported policy in a fresh MuJoCo simulation through the deployment runner.

The simulation is a plain MjModel/MjData of the robot the policy was trained on (no Spotter environment):
each control step reads the raw signals (IMU quaternion and gyro, joint positions and velocities), asks
`PolicyRunner.act` for joint targets, applies the servo speed limit and the chosen latency, and steps the
physics. `--sim-dt` changes the physics timestep (sim-to-sim), `--latency` delays the targets by whole control
steps. Metrics are the skill's replay figures (`Skill.replay_metrics`): the walk's are those of `spotter eval`; the
replay loop tracks no flights, so a jump's success comes from `spotter eval`.
"""

from __future__ import annotations

import copy
import tempfile
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from spotter.deploy import PolicyRunner
from spotter.errors import SpotterError
from spotter.render import write_video
from spotter.robots import Robot, load_robot
from spotter.robots.source import RobotSource
from spotter.rollout import DelayLine, MjEpisode
from spotter.sim.policy_io import servo_slew
from spotter.skills import skill_named
from spotter.skills.base import TaskConfig


def resolve_policy(path_text: str) -> Path:
    """An ONNX file as is; a run folder or checkpoint is exported to a temporary ONNX file first."""
    path = Path(path_text)
    if path.suffix == ".onnx":
        if not path.is_file():
            raise SpotterError(f"policy file not found: {path}")
        return path
    from spotter.export import export_onnx

    return export_onnx(path_text, str(Path(tempfile.mkdtemp(prefix="spotter-play-")) / "policy.onnx"))


def sim_robot(meta: dict, sim_dt: float | None) -> tuple[Robot, int]:
    if "robot_source" in meta:  # the robot file and config it was trained on, checked against their hashes
        robot = RobotSource(**meta["robot_source"]).load(lock=meta["lock_joints"])
    else:  # exported before robot sources were recorded: a built-in name
        robot = load_robot(meta["robot"], lock=meta["lock_joints"])
    if robot.joint_names != meta["joint_names"]:
        raise SpotterError("the policy's joint order does not match the robot's; was it exported by this version?")
    substeps = int(meta["substeps"])
    if sim_dt is not None:
        substeps = int(round(meta["control_dt"] / sim_dt))
        if substeps < 1 or abs(substeps * sim_dt - meta["control_dt"]) > 1e-9:
            raise SpotterError(f"--sim-dt {sim_dt} must divide the control period {meta['control_dt']} s")
        robot = replace(robot, model=_copy_with_timestep(robot.model, sim_dt))
    return robot, substeps


def _copy_with_timestep(model: mujoco.MjModel, dt: float) -> mujoco.MjModel:
    out = copy.copy(model)
    out.opt.timestep = dt
    return out


def play(
    policy: str,
    episodes: int = 1,
    duration_s: float | None = None,
    command: tuple[float, ...] | None = None,
    sim_dt: float | None = None,
    latency: int = 0,
    video: str | None = None,
    viewer: bool = False,
    seed: int = 0,
    heading_gain: float | None = None,
) -> dict:
    onnx_path = resolve_policy(policy)
    runner = PolicyRunner(onnx_path)
    if heading_gain is not None:
        runner.set_heading_gain(heading_gain)
    meta = runner.meta
    skill = skill_named(meta["skill"])
    robot, substeps = sim_robot(meta, sim_dt)
    command = tuple(command) if command else tuple(meta.get("eval_command") or [0.0] * len(meta["command_names"]))
    if len(command) != len(meta["command_names"]):
        raise SpotterError(
            f"{meta['skill']} takes {len(meta['command_names'])} command values "
            f"({', '.join(meta['command_names'])}), got {len(command)}"
        )
    if latency < 0:
        raise SpotterError(f"--latency must be >= 0 control steps, got {latency}")
    if duration_s is None:  # as `spotter eval`; an export from before the episode length was recorded: 6 s
        duration_s = skill.eval_seconds(float(meta.get("episode_length_s", 6.0)))
    rows = [
        _episode(
            runner,
            robot,
            substeps,
            command,
            duration_s,
            latency,
            video if k == 0 else None,
            viewer and k == 0,
            seed + k,
        )
        for k in range(episodes)
    ]
    ep = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    return skill.replay_metrics(ep, command, robot.base_height) | {
        "skill": meta["skill"],
        "robot": meta["robot"],
        "episodes": episodes,
        "duration_s": duration_s,
        "policy": str(onnx_path),
        "physics_dt": float(robot.model.opt.timestep),
        "substeps": substeps,
        "latency_steps": latency,
    }


def _episode(
    runner: PolicyRunner,
    robot: Robot,
    substeps: int,
    command: tuple[float, ...],
    duration_s: float,
    latency: int,
    video: str | None,
    viewer: bool,
    seed: int,
) -> dict:
    runner.reset()
    gyro, quat = robot.sensor("torso_gyro"), robot.sensor("torso_quat")
    meta = runner.meta  # exports before the thresholds were recorded used the defaults
    fall_test = (meta.get("fall_height", TaskConfig.fall_height), meta.get("fall_up_z", TaskConfig.fall_up_z))
    with MjEpisode(robot, robot.model, substeps, forward=True, video_size=(320, 240) if video else None) as ep:
        if viewer:
            ep.open_viewer()
        d, control_dt = ep.data, ep.control_dt
        max_step = robot.velocity_limit * control_dt
        target = robot.home_joint_pos.copy()
        delay = DelayLine(latency, target)
        fell_at = None
        for k in range(int(round(duration_s / control_dt))):
            desired = runner.act(
                d.sensordata[gyro], d.sensordata[quat], d.qpos[robot.qpos_adr], d.qvel[robot.dof_adr], command
            )
            target = servo_slew(target, delay(desired), max_step)
            ep.step(target)
            if ep.fallen(*fall_test):
                fell_at = (k + 1) * control_dt
                break
            if k % 2 == 0:
                ep.capture()
            if not ep.sync_viewer():
                break
    if video:
        write_video(ep.frames, video, fps=int(round(0.5 / control_dt)))
    t = fell_at if fell_at is not None else duration_s
    return ep.record(t, fell_at is None)
