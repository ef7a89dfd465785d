"""push: the seed's push-recovery test (Fig. 4 to 6). While walking at the seed's speed, a push of 500 N for
0.1 s on the torso (scaled by the robot's weight against JAXON's), backward, lateral towards the swing side and
lateral towards the support side; trials spread over one gait cycle; survival per controller and direction.

Directions are in the robot's heading frame at the push. The swing side at a push time: the foot off the floor
in single support; in double support the foot that has stood longer (it lifts next). A trial survives when
the robot has not fallen `--after` seconds after the push."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.config.tree import checked
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for, policy_note
from spotter.rollout import policy_steps
from spotter.sim.policy_io import quat_yaw


@dataclass
class Settings(ExperimentSetup):
    robot: str = checked("jaxon", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file (default jaxon)")
    speed: float = checked(0.2, gt=0, help="forward speed [m/s] (default 0.2)")
    trials: int = checked(20, gt=0, help="push times per direction and controller (default 20)")
    start: float = checked(5.0, ge=0, help="first push time [s] (default 5)")
    after: float = checked(3.0, gt=0, help="seconds standing after the push to survive (default 3)")
    seed: int = checked(0, help="seed of the push times")


DIRECTIONS = ("backward", "swing side", "support side")
JAXON_PUSH_N = 500.0  # the seed's push on JAXON


@dataclass(frozen=True)
class Trial:
    direction: str
    start_s: float


def swing_side(contact_left: np.ndarray, contact_right: np.ndarray, k: int) -> int:
    """0 (left) or 1 (right): the swing foot at row k of a contact log, by the rule in the module docstring."""
    left, right = bool(contact_left[k]), bool(contact_right[k])
    if left != right:
        return 0 if not left else 1
    stood = [0, 0]  # rows each foot has been on the floor up to k
    for side, c in enumerate((contact_left, contact_right)):
        j = k
        while j >= 0 and c[j]:
            j -= 1
        stood[side] = k - j
    return int(np.argmax(stood))


def push_direction(direction: str, yaw: float, swing: int) -> np.ndarray:
    """World xy unit vector: backward, or lateral towards the swing foot's side / the support foot's side."""
    c, s = np.cos(yaw), np.sin(yaw)
    forward, left = np.array([c, s]), np.array([-s, c])
    if direction == "backward":
        return -forward
    swing_sign = 1.0 if swing == 0 else -1.0  # the left foot is on the +y side
    return left * (swing_sign if direction == "swing side" else -swing_sign)


def gait_cycle_s(
    times: np.ndarray, contact_left: np.ndarray, start_s: float, contact_right: np.ndarray | None = None
) -> float:
    """Mean time between touchdowns of the same foot after `start_s` (one full gait cycle), taken from the foot
    that lands more often (a shuffle may keep one foot down)."""
    best = np.array([])
    for contact in (contact_left, contact_right):
        if contact is None:
            continue
        touch = np.flatnonzero((contact[1:] > 0) & (contact[:-1] == 0)) + 1
        t = times[touch]
        t = t[t >= start_s]
        if len(t) > len(best):
            best = t
    if len(best) < 2:
        raise SpotterError("the controller did not step regularly before the pushes: no gait cycle to sample")
    return float(np.diff(best).mean())


def push_times(start_s: float, cycle_s: float, trials: int) -> np.ndarray:
    return start_s + cycle_s * np.arange(trials) / trials


def push_force(robot_mass: float) -> float:
    from spotter.robots import load_builtin

    return JAXON_PUSH_N * robot_mass / load_builtin("jaxon").mass


# ----- the capture-point controller -----
def baseline_trials(settings: Settings) -> tuple[list[dict], dict]:
    from spotter.baseline.simulate import Push, log_columns, walk

    robot = settings.load_robot()
    force = push_force(robot.mass)
    horizon = settings.start + 2.0 + settings.after
    ref = walk(robot, settings.speed, horizon, record=True)
    if ref.falls:
        raise SpotterError(f"the capture-point controller fell without a push at {ref.fall_time_s:.1f} s")
    cols = log_columns(robot)
    tab = ref.table
    times, cl, cr = tab[:, 0], tab[:, cols.index("contact_left")], tab[:, cols.index("contact_right")]
    quat = tab[:, [cols.index(c) for c in ("base_qw", "base_qx", "base_qy", "base_qz")]]
    cycle = gait_cycle_s(times, cl, settings.start - 2.0, cr)
    out = []
    for t0 in push_times(settings.start, cycle, settings.trials):
        k = int(np.searchsorted(times, t0))
        yaw = float(quat_yaw(quat[k]))
        swing = swing_side(cl, cr, k)
        for direction in DIRECTIONS:
            d = push_direction(direction, yaw, swing)
            res = walk(
                robot,
                settings.speed,
                t0 + settings.after,
                pushes=(Push(force, float(t0), 0.1, (float(d[0]), float(d[1]))),),
                record=True,
            )
            out.append(
                {
                    "controller": "capture point",
                    "direction": direction,
                    "start_s": float(t0),
                    "phase": float((t0 - settings.start) / cycle),
                    "swing": "left" if swing == 0 else "right",
                    "survived": not res.falls,
                    "fall_time_s": res.fall_time_s,
                    "footstep_adjustments": res.footstep_adjustments,
                    "_table": res.table,
                }
            )
    return out, {"force_n": force, "gait_cycle_s": cycle, "robot": robot}


def baseline_paths(robot, table: np.ndarray) -> dict[str, np.ndarray]:
    """Torso and foot xy over a capture-point trial, from its log by forward kinematics."""
    from spotter.baseline.simulate import log_columns

    cols = log_columns(robot)
    m, d = robot.model, mujoco.MjData(robot.model)
    q_cols = [cols.index(f"q_{n}") for n in robot.joint_names]
    base_cols = [cols.index(c) for c in ("base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz")]
    sites = [robot.site(n) for n in ("foot_left", "foot_right")]
    torso, feet = [], []
    for row in table:
        d.qpos[:7] = row[base_cols]
        d.qpos[robot.qpos_adr] = row[q_cols]
        mujoco.mj_kinematics(m, d)
        torso.append(d.xpos[robot.torso_body, :2].copy())
        feet.append(d.site_xpos[sites, :2].copy())
    return {"time": table[:, 0], "torso": np.array(torso), "feet": np.array(feet)}


# ----- the learned policy -----
def learned_trials(settings: Settings, ckpt: Path) -> tuple[list[dict], dict]:
    from spotter.evaluate import unassisted_env
    from spotter.train.checkpoint import load_policy

    policy = load_policy(str(ckpt))
    task = settings.policy_task(policy)
    robot, command = policy.robot, (settings.speed, 0.0, 0.0)
    force = push_force(robot.mass)
    horizon = settings.start + 2.0 + settings.after

    def make_env(n: int):
        return unassisted_env(robot, task, command, horizon, n, seed=settings.seed)

    # pass 1, no push: the gait cycle
    env = make_env(1)
    times, cl, cr = [], [], []
    for k, done, _ in policy_steps(policy, env, int(round(settings.start / env.dt))):
        if done[0]:
            raise SpotterError(f"the learned policy fell without a push at {(k + 1) * env.dt:.1f} s")
        times.append((k + 1) * env.dt)
        cl.append(env.state.foot_contact[0, 0])
        cr.append(env.state.foot_contact[0, 1])
    cycle = gait_cycle_s(np.array(times), np.array(cl, dtype=float), settings.start - 2.0, np.array(cr, dtype=float))
    # pass 2: every trial at once, one environment each
    trials = [Trial(d, float(t)) for t in push_times(settings.start, cycle, settings.trials) for d in DIRECTIONS]
    n = len(trials)
    env = make_env(n)
    env.external_force = np.zeros_like(env.sim.xfrc_applied)
    start = np.array([t.start_s for t in trials])
    alive = np.ones(n, dtype=bool)
    fall_time = np.full(n, np.nan)
    swing = np.full(n, -1)
    stood = np.zeros((n, 2), dtype=np.int64)  # control steps each foot has been on the floor
    paths = {"time": [], "torso": [], "feet": []}

    def push(k: int) -> None:
        """Each trial's push, from its start for 0.1 s, its direction fixed at the onset."""
        t = k * env.dt
        s = env.state
        c = s.foot_contact
        stood[:] = np.where(c, stood + 1, 0)
        begin = (swing < 0) & (t >= start)
        for i in np.flatnonzero(begin):
            left, right = bool(c[i, 0]), bool(c[i, 1])
            swing[i] = (0 if not left else 1) if left != right else int(np.argmax(stood[i]))
            d = push_direction(trials[i].direction, float(s.euler[i, 2]), int(swing[i]))
            env.external_force[i, robot.torso_body, :2] = force * d
        pushing = (t >= start) & (t < start + 0.1)
        env.external_force[~pushing] = 0.0

    steps = int(round((start.max() + settings.after) / env.dt))
    for k, done, _ in policy_steps(policy, env, steps, before_step=push):
        ended = done & alive
        fall_time[ended] = (k + 1) * env.dt
        alive &= ~ended
        paths["time"].append((k + 1) * env.dt)
        paths["torso"].append(env.state.torso_pos[:, :2].copy())
        paths["feet"].append(env.state.foot_pos[:, :, :2].copy())
    survived = alive | (fall_time >= start + settings.after)
    out = [
        {
            "controller": "learned",
            "direction": tr.direction,
            "start_s": tr.start_s,
            "phase": float((tr.start_s - settings.start) / cycle),
            "swing": "left" if swing[i] == 0 else "right",
            "survived": bool(survived[i]),
            "fall_time_s": None if np.isnan(fall_time[i]) else float(fall_time[i]),
        }
        for i, tr in enumerate(trials)
    ]
    path_arrays = {k: np.array(v) for k, v in paths.items()}
    return out, {"force_n": force, "gait_cycle_s": cycle, "paths": path_arrays, "policy": str(ckpt), "task": task}


def plot_paths(typical: dict[str, dict[str, dict]], out: Path, title: str) -> Path:
    """Torso (line) and feet (dots) in the floor plane for one typical trial per controller and direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spotter.files import save_figure

    controllers = list(typical)
    fig, axes = plt.subplots(len(controllers), len(DIRECTIONS), figsize=(4.2 * len(DIRECTIONS), 3.6 * len(controllers)))
    axes = np.atleast_2d(axes)
    for r, ctrl in enumerate(controllers):
        for c, direction in enumerate(DIRECTIONS):
            ax = axes[r, c]
            tr = typical[ctrl].get(direction)
            if tr is None:
                ax.set_visible(False)
                continue
            t, torso, feet = tr["time"], tr["torso"], tr["feet"]
            ax.plot(torso[:, 0], torso[:, 1], color="black", lw=1.2, label="torso")
            for side, color in ((0, "tab:blue"), (1, "tab:red")):
                ax.plot(
                    feet[::5, side, 0],
                    feet[::5, side, 1],
                    ".",
                    ms=2,
                    color=color,
                    label=("left", "right")[side] + " foot",
                )
            k = int(np.searchsorted(t, tr["start_s"]))
            if k < len(t):
                d = np.asarray(tr["push_dir"])
                ax.annotate(
                    "", xy=torso[k], xytext=torso[k] - 0.15 * d, arrowprops={"arrowstyle": "->", "color": "green"}
                )
            ax.set_title(f"{ctrl}: {direction} ({'survived' if tr['survived'] else 'fell'})", fontsize=9)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out)


def plot_survival(rows: list[list], out: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spotter.files import save_figure

    controllers = sorted({r[0] for r in rows})
    fig, ax = plt.subplots(figsize=(6.5, 3.5))
    width = 0.8 / len(controllers)
    for j, ctrl in enumerate(controllers):
        rates = [next((r[4] for r in rows if r[0] == ctrl and r[1] == d), 0.0) for d in DIRECTIONS]
        ax.bar(np.arange(len(DIRECTIONS)) + j * width, rates, width, label=ctrl)
    ax.set_xticks(np.arange(len(DIRECTIONS)) + width * (len(controllers) - 1) / 2, DIRECTIONS)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("survival rate")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def run(settings: Settings, out: Path) -> ExperimentResult:
    base, base_info = baseline_trials(settings)
    ckpt = policy_for(settings)
    learned, learned_info = learned_trials(settings, ckpt)
    rows = []
    for ctrl, trials in (("capture point", base), ("learned", learned)):
        for direction in DIRECTIONS:
            sel = [t for t in trials if t["direction"] == direction]
            ok = sum(t["survived"] for t in sel)
            rows.append([ctrl, direction, len(sel), ok, ok / max(len(sel), 1)])
    # one typical trial per controller and direction: the middle push time of the cycle
    middle = settings.trials // 2
    typical: dict[str, dict[str, dict]] = {"capture point": {}, "learned": {}}
    robot = settings.load_robot()
    for direction in DIRECTIONS:
        tr = [t for t in base if t["direction"] == direction][middle]
        path = baseline_paths(robot, tr["_table"])
        yaw_k = int(np.searchsorted(path["time"], tr["start_s"]))
        torso = path["torso"]
        heading = np.arctan2(*(torso[min(yaw_k, len(torso) - 1)] - torso[max(yaw_k - 20, 0)])[::-1])
        path |= {"start_s": tr["start_s"], "survived": tr["survived"]}
        path["push_dir"] = push_direction(direction, float(heading), 0 if tr["swing"] == "left" else 1)
        typical["capture point"][direction] = path
        i = next(k for k, t in enumerate(learned) if t["direction"] == direction and k // len(DIRECTIONS) == middle)
        lp = learned_info["paths"]
        tr = learned[i]
        end = len(lp["time"]) if tr["fall_time_s"] is None else int(np.searchsorted(lp["time"], tr["fall_time_s"]))
        typical["learned"][direction] = {
            "time": lp["time"][:end],
            "torso": lp["torso"][:end, i],
            "feet": lp["feet"][:end, i],
            "start_s": tr["start_s"],
            "survived": tr["survived"],
            "push_dir": push_direction(direction, 0.0, 0 if tr["swing"] == "left" else 1),
        }
    force = base_info["force_n"]
    title = f"{settings.robot} at {settings.speed} m/s, {force:.0f} N for 0.1 s on the torso"
    figures = [
        plot_survival(rows, out / "push_survival.png", f"Push recovery: {title}").name,
        plot_paths(typical, out / "push_trajectories.png", f"Typical trials: {title}").name,
    ]
    for t in base:
        t.pop("_table")
    return ExperimentResult(
        name="push",
        title=f"Push recovery: {title}",
        columns=["controller", "direction", "trials", "survived", "survival rate"],
        rows=rows,
        notes=[
            f"{settings.trials} push times per direction spread over one gait cycle from {settings.start:g} s (capture point "
            f"cycle {base_info['gait_cycle_s']:.2f} s, learned {learned_info['gait_cycle_s']:.2f} s); a trial "
            f"survives when the robot stands {settings.after:g} s after the push.",
            "swing side: the foot off the floor at the push (in double support, the one that has stood longer).",
            policy_note(ckpt, learned_info.pop("task")),
        ],
        figures=figures,
        data={"force_n": force, "trials": base + learned},
    )
