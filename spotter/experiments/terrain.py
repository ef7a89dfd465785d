"""terrain: walking over small free-rolling pipes scattered on the floor, with high-friction soles (the seed's
slippery-ground test on KXR, where the model-based controller fell about every 3 steps). Both controllers walk
the same pipe layouts, each at the speed it walks on flat ground (kxr's capture-point controller falls at 0.15 m/s;
the learned walk is trained for and evaluated at 0.15 m/s and may stand at 0.1); falls per metre walked and steps
between falls, with flat ground as the reference.

A walk stops at its first fall; distance is the net forward distance until then; steps are touchdowns (the
capture-point controller's completed steps; the learned policy's feet landing on the floor)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from spotter.config.tree import checked
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for, policy_note
from spotter.sim.terrain import pipe_field_for, with_terrain


@dataclass
class Settings(ExperimentSetup):
    robot: str = checked("kxr", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file (default kxr)")
    speed: float = checked(0.1, gt=0, help="capture-point controller's forward speed [m/s] (0.1)")
    learned_speed: float | None = checked(
        None, gt=0, help="learned policy's forward speed [m/s] (default: its evaluation command's)"
    )
    duration: float = checked(20.0, gt=0, help="seconds per walk (default 20)")
    layouts: int = checked(8, gt=0, help="pipe layouts, one walk each per controller (default 8)")
    pipe_scale: float = checked(1.0, gt=0, help="scale of the pipes' radius and length (default 1)")
    sole_friction: float = checked(1.5, gt=0, help="sliding friction of the soles (default 1.5)")
    seed: int = checked(0, help="seed of the first layout")


def learned_walk(policy, task, robot, speed: float, duration_s: float) -> dict:
    """One unassisted walk of a trained policy on `robot` (with its terrain) until the end or the first fall, its
    skill's `task` as the policy's, perhaps with another heading hold."""
    from spotter.evaluate import unassisted_env
    from spotter.rollout import policy_steps

    env = unassisted_env(robot, task, (speed, 0.0, 0.0), duration_s)
    x0 = float(env.sim.qpos[0, 0])
    x, steps, fell = x0, 0, None
    before = env.state.foot_contact[0].copy()
    for k, done, extras in policy_steps(policy, env, int(round(duration_s / env.dt))):
        if done[0]:
            fell = (k + 1) * env.dt if bool(extras["fallen"][0] | extras["diverged"][0]) else None
            break
        contact = env.state.foot_contact[0]
        steps += int((contact & ~before).sum())
        before = contact.copy()
        x = float(env.sim.qpos[0, 0])
    return {"fell": fell is not None, "fall_time_s": fell, "distance_m": x - x0, "steps": steps}


def baseline_walk(robot, speed: float, duration_s: float) -> dict:
    from spotter.baseline.simulate import walk

    r = walk(robot, speed, duration_s)
    return {"fell": bool(r.falls), "fall_time_s": r.fall_time_s, "distance_m": r.distance_m, "steps": r.steps}


def summarize(walks: list[dict]) -> dict:
    falls = sum(w["fell"] for w in walks)
    dist = sum(max(w["distance_m"], 0.0) for w in walks)
    steps = sum(w["steps"] for w in walks)
    return {
        "walks": len(walks),
        "falls": falls,
        "distance_m": dist,
        "steps": steps,
        "falls_per_m": falls / dist if dist > 0 else None,
        "steps_between_falls": steps / falls if falls else None,
    }


def plot_walks(results: dict[tuple[str, str], list[dict]], speeds: dict[str, float], out: Path, title: str) -> Path:
    """Distance walked on each pipe layout per controller, a cross where the walk ended in a fall."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from spotter.files import save_figure

    controllers = list(speeds)
    fig, ax = plt.subplots(figsize=(7.0, 3.5))
    width = 0.8 / len(controllers)
    for j, ctrl in enumerate(controllers):
        walks = results.get((ctrl, "pipes"), [])
        x = np.arange(len(walks)) + j * width
        dist = [max(w["distance_m"], 0.0) for w in walks]
        ax.bar(x, dist, width, label=f"{ctrl} ({speeds[ctrl]:g} m/s)")
        fell = [i for i, w in enumerate(walks) if w["fell"]]
        ax.plot(x[fell], np.asarray(dist)[fell], "kx", markersize=8, label="fell" if j == 0 else None)
    n = max(len(results.get((c, "pipes"), [])) for c in controllers)
    ax.set_xticks(np.arange(n) + width * (len(controllers) - 1) / 2, [str(i + 1) for i in range(n)])
    ax.set_xlabel("pipe layout")
    ax.set_ylabel("forward distance walked [m]")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return save_figure(fig, out)


def run(settings: Settings, out: Path) -> ExperimentResult:
    from spotter.train.checkpoint import load_policy

    ckpt = policy_for(settings, robust=True, tag="robust")
    policy = load_policy(str(ckpt))
    task = settings.policy_task(policy)
    learned_speed = (
        settings.learned_speed
        if settings.learned_speed is not None
        else float(policy.infos.get("eval_command", [settings.speed])[0])
    )
    speeds = {"capture point": settings.speed, "learned": learned_speed}
    full = settings.load_robot()
    path_m = max(speeds.values()) * settings.duration + 0.5
    results: dict[tuple[str, str], list[dict]] = {}
    for layout in range(settings.layouts):
        field = pipe_field_for(full, path_m, seed=settings.seed + layout)
        field = replace(field, radius=field.radius * settings.pipe_scale, length=field.length * settings.pipe_scale)
        for ground, fld in (("pipes", field), ("flat", None)):
            if ground == "flat" and layout > 0:
                continue  # flat ground is the same every time
            base_robot = with_terrain(full, fld, settings.sole_friction)
            results.setdefault(("capture point", ground), []).append(
                baseline_walk(base_robot, settings.speed, settings.duration)
            )
            learned_robot = with_terrain(policy.robot, fld, settings.sole_friction)
            results.setdefault(("learned", ground), []).append(
                learned_walk(policy, task, learned_robot, learned_speed, settings.duration)
            )
    rows, table = [], {}
    for (ctrl, ground), walks in sorted(results.items(), key=lambda kv: (kv[0][1] != "pipes", kv[0][0])):
        s = summarize(walks)
        table[f"{ctrl} / {ground}"] = s | {"per_walk": walks}
        rows.append(
            [
                ctrl,
                ground,
                speeds[ctrl],
                s["walks"],
                s["falls"],
                s["distance_m"],
                s["steps"],
                s["falls_per_m"],
                s["steps_between_falls"],
            ]
        )
    field = pipe_field_for(full, path_m)
    notes = [
        f"{settings.robot}: capture point at {settings.speed} m/s, learned at {learned_speed} m/s, up to {settings.duration:g} s "
        f"per walk; {settings.layouts} pipe layouts; "
        f"pipes of radius {1000 * field.radius * settings.pipe_scale:.1f} mm, length {100 * field.length * settings.pipe_scale:.1f} cm, "
        f"{field.mass * 1000:.0f} g, one per {100 * field.spacing:.0f} cm on average; sole friction {settings.sole_friction}.",
        "steps between falls and falls per metre: totals over the walks (None: no fall).",
        policy_note(ckpt, task),
    ]
    figure = plot_walks(results, speeds, out / "terrain_walks.png", f"{settings.robot} over free-rolling pipes")
    return ExperimentResult(
        name="terrain",
        figures=[figure.name],
        title=f"Free-rolling pipes with high-friction soles ({settings.robot})",
        columns=[
            "controller",
            "ground",
            "speed cmd [m/s]",
            "walks",
            "falls",
            "distance [m]",
            "steps",
            "falls per m",
            "steps between falls",
        ],
        rows=rows,
        notes=notes,
        data={"results": table, "speeds": speeds},
    )
