"""Run the capture-point walker in a MuJoCo simulation: pushes, fall detection, a joint log, a video.

Log format (`--log PATH`, CSV or NPZ by the extension; the calibration reads either), one row per control
step, SI units (s, rad, N m, m, m/s):
  time; q_<joint> measured joint positions; target_<joint> joint targets sent; tau_<joint> actuator torques;
  base_x, base_y, base_z, base_qw, base_qx, base_qy, base_qz, base_vx, base_vy, base_vz (root body, world);
  contact_left, contact_right (0/1); cmd_vx, cmd_vy, cmd_wz (the velocity command the controller followed).
CSV: a first line `# spotter log, robot=NAME` (optional for logs from elsewhere), then the column names, then
one row per line. NPZ holds the same columns as arrays under those names plus `robot` (its name).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from spotter.baseline.footsteps import LEFT
from spotter.baseline.walker import CapturePointWalker
from spotter.baseline.walker_config import WalkerConfig
from spotter.render import write_video
from spotter.robots import Robot
from spotter.rollout import DelayLine, MjEpisode


@dataclass(frozen=True)
class Push:
    force: float  # [N]
    start_s: float
    duration_s: float = 0.1
    direction: tuple[float, float] = (-1.0, 0.0)  # world xy, normalised; (-1, 0): backward
    body: str = "torso"  # "torso" or "pelvis"
    towards: str = ""  # "swing" or "support": sideways towards that foot's side at the push's onset (not `direction`)


@dataclass
class WalkResult:
    robot: str
    speed_cmd: float
    duration_s: float  # simulated until the end or the fall
    falls: int
    fall_time_s: float | None
    distance_m: float  # net forward displacement of the CoM along the command
    speed_mean: float
    lateral_m: float
    steps: int
    footstep_adjustments: int
    shortened_steps: int
    falling_detected: list[dict]
    wall_s: float
    real_time_factor: float
    pushes: list[dict] = field(default_factory=list)
    physics_s: float = 0.0  # wall seconds inside mj_step (the rest is the controller, pushes, logging)
    # the gait figures and criteria of `spotter eval` (`spotter.evaluate.walk_metrics`), on the same scale
    gait: dict = field(default_factory=dict)
    table: np.ndarray | None = field(default=None, repr=False)  # the log rows, with `walk(record=True)`

    def to_dict(self) -> dict:
        from dataclasses import asdict

        d = asdict(self)
        d.pop("table")
        return d


def walk(
    robot: Robot,
    speed: float,
    duration_s: float,
    pushes: tuple[Push, ...] = (),
    lateral: float = 0.0,
    turn: float = 0.0,
    config: WalkerConfig | None = None,
    log: str | None = None,
    video: str | None = None,
    video_size: tuple[int, int] = (320, 240),
    sim_params: dict[str, float] | None = None,
    latency_steps: int = 0,
    commands: np.ndarray | None = None,
    stop_on_fall: bool = True,
    record: bool = False,
    log_noise_deg: float = 0.0,
    seed: int = 0,
    initial_noise_deg: float = 0.0,
) -> WalkResult:
    """Walk from the home pose at a constant command, or at `commands[k]` (vx, vy,
    wz) on control step k. `sim_params` (physical parameters, see `spotter.robustness.with_params`) and
    `latency_steps` (control steps between a target and the servo) change the simulated robot only: the
    controller keeps its nominal model, as on a real robot. `record` keeps the log table in `result.table`;
    `log_noise_deg` adds N(0, std) encoder noise to the logged joint positions only (synthetic "real" logs);
    `initial_noise_deg` starts every joint N(0, std) off its home angle, as `spotter eval` starts its episodes
    (both drawn from `seed`)."""
    from spotter.robustness import with_params

    m = with_params(robot, sim_params) if sim_params else robot.model
    with MjEpisode(robot, m, video_size=video_size if video else None) as ep:
        walker = CapturePointWalker(robot, config)
        if initial_noise_deg > 0:
            _perturb_joints(ep, initial_noise_deg, seed)
        if commands is None:
            walker.config.check_command(speed, lateral)
        walker.reset(ep.data)
        start_com = ep.data.subtree_com[1].copy()
        keep_rows = bool(log or record)
        command = (speed, lateral, turn)
        wall0 = time.perf_counter()
        run = _control_loop(ep, walker, command, commands, pushes, duration_s, latency_steps, keep_rows, stop_on_fall)
    wall = time.perf_counter() - wall0
    result = _walk_result(ep, walker, speed, pushes, run, start_com, wall)
    table = np.asarray(run.rows)
    if log_noise_deg > 0 and len(run.rows):
        noise = np.random.default_rng(seed).normal(0.0, np.radians(log_noise_deg), (len(run.rows), robot.nu))
        table[:, 1 : 1 + robot.nu] += noise
    if record:
        result.table = table
    if log:
        write_log(log, robot, table)
    if video and ep.frames:
        write_video(ep.frames, video, fps=30)
    return result


def _perturb_joints(ep: MjEpisode, deg: float, seed: int) -> None:
    r, q = ep.robot, ep.data.qpos
    noise = np.random.default_rng(seed).normal(0.0, np.radians(deg), len(r.qpos_adr))
    q[r.qpos_adr] = np.clip(q[r.qpos_adr] + noise, r.joint_range[:, 0], r.joint_range[:, 1])
    mujoco.mj_forward(ep.model, ep.data)


@dataclass
class _Run:
    """What the control loop of `walk` leaves."""

    steps: int  # control steps simulated
    fall_time: float | None
    rows: list[np.ndarray]  # the log rows, when kept
    push_dirs: dict[int, np.ndarray]  # each push's world direction, fixed at its onset
    command: tuple[float, ...]  # the last command given


def _control_loop(
    ep: MjEpisode,
    walker: CapturePointWalker,
    command: tuple[float, ...],
    commands: np.ndarray | None,
    pushes: tuple[Push, ...],
    duration_s: float,
    latency_steps: int,
    keep_rows: bool,
    stop_on_fall: bool,
) -> _Run:
    """Control steps until `duration_s` (or the fall, with `stop_on_fall`): the walker's targets through the
    servo delay, the pushes, the log rows and the video frames."""
    robot, d, dt = ep.robot, ep.data, ep.control_dt
    sensors = {k: robot.sensor(k) for k in ("foot_left_contacts", "foot_right_contacts")}
    push_bodies = {"torso": robot.torso_body, "pelvis": robot.pelvis_body}
    rows: list[np.ndarray] = []
    delay = DelayLine(latency_steps, d.ctrl)  # targets on their way to the servos
    fall_time = None
    push_dirs: dict[int, np.ndarray] = {}
    frame_every = max(1, int(round(1 / (30 * dt))))
    for k in range(int(round(duration_s / dt))):
        t = k * dt
        if commands is not None:
            command = tuple(commands[min(k, len(commands) - 1)])
        target = walker.control(d, command)
        _apply_pushes(d, pushes, t, push_dirs, push_bodies, walker)
        ep.step(delay(target), target)
        if keep_rows:
            rows.append(_log_row(robot, d, t + dt, target, sensors, command))
        if k % frame_every == 0:
            ep.capture()
        if fall_time is None and ep.fallen():
            fall_time = t + dt
            if stop_on_fall:
                break
    return _Run(k + 1, fall_time, rows, push_dirs, command)


def _apply_pushes(
    d: mujoco.MjData,
    pushes: tuple[Push, ...],
    t: float,
    push_dirs: dict[int, np.ndarray],
    push_bodies: dict[str, int],
    walker: CapturePointWalker,
) -> None:
    """The pushes acting at time `t`, as external forces on their bodies (a push's direction fixed at its onset)."""
    d.xfrc_applied[:] = 0.0
    for i, p in enumerate(pushes):
        if p.start_s <= t < p.start_s + p.duration_s:
            if i not in push_dirs:
                push_dirs[i] = _push_direction(p, walker)
            d.xfrc_applied[push_bodies[p.body], :3] += p.force * push_dirs[i]


def _walk_result(
    ep: MjEpisode,
    walker: CapturePointWalker,
    speed: float,
    pushes: tuple[Push, ...],
    run: _Run,
    start_com: np.ndarray,
    wall: float,
) -> WalkResult:
    """The walk's figures: distance and speed of the CoM, steps, footstep changes, falls, pushes, gait."""
    robot = ep.robot
    simulated = run.steps * ep.control_dt
    moved = ep.data.subtree_com[1] - start_com
    heading = np.array([1.0, 0.0])
    events = walker.events
    fall_time = run.fall_time
    return WalkResult(
        robot=robot.name,
        speed_cmd=speed,
        duration_s=round(simulated, 4),
        falls=int(fall_time is not None),
        fall_time_s=fall_time,
        distance_m=float(moved[:2] @ heading),
        speed_mean=float(moved[:2] @ heading / simulated),
        lateral_m=float(moved[1]),
        steps=walker.steps_taken,
        footstep_adjustments=walker.adjustments,
        shortened_steps=sum(e.kind == "shorten" for e in events),
        falling_detected=[{"time_s": round(e.time, 3), **e.detail} for e in events if e.kind == "falling"],
        wall_s=wall,
        real_time_factor=simulated / max(wall, 1e-9),
        pushes=[
            {
                "force_n": p.force,
                "start_s": p.start_s,
                "duration_s": p.duration_s,
                "direction": [round(float(v), 4) for v in run.push_dirs.get(i, _push_direction(p, walker))[:2]],
                "towards": p.towards,
            }
            for i, p in enumerate(pushes)
        ],
        physics_s=ep.physics_s,
        gait=_gait_figures(ep, simulated, fall_time, run.command),
    )


def _gait_figures(ep: MjEpisode, simulated: float, fall_time: float | None, command: tuple[float, ...]) -> dict:
    """The walk as `spotter eval` scores an episode of a learned policy (root displacement, gait figures)."""
    from spotter.evaluate import walk_metrics

    episode = ep.record(fall_time if fall_time is not None else simulated, fall_time is None)
    return walk_metrics({k: np.array([v]) for k, v in episode.items()}, command, ep.robot.base_height)


def _push_direction(push: Push, walker: CapturePointWalker) -> np.ndarray:
    """World unit force direction (3,): `push.direction`, or sideways towards the swing or support foot's side."""
    if push.towards not in ("", "swing", "support"):
        raise ValueError(f"push towards: 'swing' or 'support', got {push.towards!r}")
    if push.towards:
        side = walker.stance if push.towards == "support" else 1 - walker.stance
        yaw = walker.foot_yaw[walker.stance]
        sign = 1.0 if side == LEFT else -1.0  # the left foot is on the +y side of the walking frame
        return np.array([-np.sin(yaw) * sign, np.cos(yaw) * sign, 0.0])
    direction = np.array([*push.direction, 0.0])
    return direction / np.linalg.norm(direction)


def log_columns(robot: Robot) -> list[str]:
    names = robot.joint_names
    base = ["base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz", "base_vx", "base_vy", "base_vz"]
    return (
        ["time"]
        + [f"q_{n}" for n in names]
        + [f"target_{n}" for n in names]
        + [f"tau_{n}" for n in names]
        + base
        + ["contact_left", "contact_right", "cmd_vx", "cmd_vy", "cmd_wz"]
    )


def _log_row(robot: Robot, d: mujoco.MjData, t: float, target, sensors: dict, command) -> np.ndarray:
    contacts = [float(d.sensordata[sensors[k]][0] > 0) for k in ("foot_left_contacts", "foot_right_contacts")]
    return np.concatenate(
        [
            [t],
            d.qpos[robot.qpos_adr],
            target,
            d.actuator_force,
            d.qpos[:7],
            d.qvel[:3],
            contacts,
            command,
        ]
    )


def write_log(path: str, robot: Robot, rows: list[np.ndarray] | np.ndarray) -> Path:
    """CSV or NPZ by the extension, written atomically."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    table = np.asarray(rows)
    columns = log_columns(robot)
    tmp = out.with_name(out.stem + ".tmp" + out.suffix)
    if out.suffix == ".npz":
        np.savez_compressed(tmp, robot=robot.name, **{c: table[:, i] for i, c in enumerate(columns)})
    else:
        header = f"# spotter log, robot={robot.name}\n" + ",".join(columns)
        np.savetxt(tmp, table, delimiter=",", header=header, comments="", fmt="%.8g")
    tmp.replace(out)
    return out
