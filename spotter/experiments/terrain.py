"""terrain: walking over small free-rolling pipes scattered on the floor, with high-friction soles (the seed's
slippery-ground test on KXR, where the model-based controller fell about every 3 steps). Both controllers walk
the same pipe layouts, each at the speed it walks on flat ground (kxr's capture-point controller falls at 0.15 m/s;
the learned walk is trained for and evaluated at 0.15 m/s and may stand at 0.1); falls per metre walked and steps
between falls, with flat ground as the reference.

A walk stops at its first fall; distance is the net forward distance until then; steps are touchdowns (the
capture-point controller's completed steps; the learned policy's feet landing on the floor)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from spotter.experiments.common import ExperimentResult, policy_for
from spotter.robot_args import add_robot_args, load_from_args
from spotter.sim.terrain import pipe_field_for, with_terrain


def learned_walk(policy, robot, speed: float, duration_s: float) -> dict:
    """One unassisted walk of a trained policy on `robot` (with its terrain) until the end or the first fall."""
    from spotter.evaluate import unassisted_env
    from spotter.rollout import policy_steps

    env = unassisted_env(robot, policy.task, (speed, 0.0, 0.0), duration_s)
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


def run(args: argparse.Namespace, out: Path) -> ExperimentResult:
    from spotter.train.checkpoint import load_policy

    ckpt = policy_for(args, robust=True, tag="robust")
    policy = load_policy(str(ckpt))
    learned_speed = (
        args.learned_speed
        if args.learned_speed is not None
        else float(policy.infos.get("eval_command", [args.speed])[0])
    )
    speeds = {"capture point": args.speed, "learned": learned_speed}
    full = load_from_args(args)
    path_m = max(speeds.values()) * args.duration + 0.5
    results: dict[tuple[str, str], list[dict]] = {}
    for layout in range(args.layouts):
        field = pipe_field_for(full, path_m, seed=args.seed + layout)
        field = replace(field, radius=field.radius * args.pipe_scale, length=field.length * args.pipe_scale)
        for ground, fld in (("pipes", field), ("flat", None)):
            if ground == "flat" and layout > 0:
                continue  # flat ground is the same every time
            base_robot = with_terrain(full, fld, args.sole_friction)
            results.setdefault(("capture point", ground), []).append(
                baseline_walk(base_robot, args.speed, args.duration)
            )
            learned_robot = with_terrain(policy.robot, fld, args.sole_friction)
            results.setdefault(("learned", ground), []).append(
                learned_walk(policy, learned_robot, learned_speed, args.duration)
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
        f"{args.robot}: capture point at {args.speed} m/s, learned at {learned_speed} m/s, up to {args.duration:g} s "
        f"per walk; {args.layouts} pipe layouts; "
        f"pipes of radius {1000 * field.radius * args.pipe_scale:.1f} mm, length {100 * field.length * args.pipe_scale:.1f} cm, "
        f"{field.mass * 1000:.0f} g, one per {100 * field.spacing:.0f} cm on average; sole friction {args.sole_friction}.",
        "steps between falls and falls per metre: totals over the walks (None: no fall).",
        f"learned policy: {ckpt}",
    ]
    figure = plot_walks(results, speeds, out / "terrain_walks.png", f"{args.robot} over free-rolling pipes")
    return ExperimentResult(
        name="terrain",
        figures=[figure.name],
        title=f"Free-rolling pipes with high-friction soles ({args.robot})",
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


def add_args(p: argparse.ArgumentParser) -> None:
    add_robot_args(p, default="kxr")
    p.add_argument("--speed", type=float, default=0.1, help="capture-point controller's forward speed [m/s] (0.1)")
    p.add_argument(
        "--learned-speed", type=float, help="learned policy's forward speed [m/s] (default: its evaluation command's)"
    )
    p.add_argument("--duration", type=float, default=20.0, help="seconds per walk (default 20)")
    p.add_argument("--layouts", type=int, default=8, help="pipe layouts, one walk each per controller (default 8)")
    p.add_argument("--pipe-scale", type=float, default=1.0, help="scale of the pipes' radius and length (default 1)")
    p.add_argument("--sole-friction", type=float, default=1.5, help="sliding friction of the soles (default 1.5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first layout")
