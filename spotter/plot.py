"""`spotter plot RUN`: the assistive-force trend (the seed's Fig. 8 and 9) and learning curves, as PNGs; with
`--torques`, the joint torques of one unassisted episode per joint group (the seed's Fig. 11 and 13)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from spotter.errors import SpotterError  # noqa: E402
from spotter.files import atomic_write_text, save_figure  # noqa: E402


def read_jsonl(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if line:
            rows.append(json.loads(line))
    return rows


def stage_switches(rows: list[dict]) -> list[tuple[int, int]]:
    """(iteration, new stage) wherever the logged stage changes."""
    out, last = [], None
    for r in rows:
        stage = int(r["Curriculum/stage"])
        if last is not None and stage != last:
            out.append((int(r["iteration"]), stage))
        last = stage
    return out


def plot_assist_trend(rows: list[dict], out: Path, threshold: float = 0.10, title: str = "") -> Path:
    it = [r["iteration"] for r in rows]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(it, [r["Curriculum/assist_left_over_mg"] for r in rows], label="|F_T[0:3]| / mg (left point)")
    ax.plot(it, [r["Curriculum/assist_right_over_mg"] for r in rows], label="|F_T[3:6]| / mg (right point)")
    ax.plot(it, [r["Curriculum/level"] * 0.5 for r in rows], "--", color="grey", lw=1, label="cap on each force / mg")
    ax.axhline(threshold, color="red", lw=1, ls=":", label=f"{threshold:.0%} of the weight")
    for k, (x, stage) in enumerate(stage_switches(rows)):
        ax.axvline(x, color="black", lw=1)
        ax.text(x, ax.get_ylim()[1] * (0.95 - 0.08 * k), f" stage {stage}", va="top")
    ax.set_xlabel("iteration")
    ax.set_ylabel("assistive force / robot weight")
    ax.set_title(title or "Assistive force during learning")
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, out)


def plot_learning_curves(rows: list[dict], evals: list[dict], out: Path, title: str = "") -> Path:
    steps = [r["env_steps"] / 1e6 for r in rows]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    ax = axes[0, 0]
    ax.plot(steps, [r["Train/mean_step_reward"] for r in rows])
    ax.set_title("mean reward per step")
    ax = axes[0, 1]
    ax.plot(steps, [r.get("Episode/length_s", float("nan")) for r in rows], label="episode length [s]")
    ax.set_title("episode length at reset [s]")
    ax = axes[1, 0]
    ax.plot(steps, [r.get("Curriculum/tracking", float("nan")) for r in rows], label="command tracking (1 = exact)")
    ax.plot(
        steps,
        [r.get("Curriculum/unassisted_survival", float("nan")) for r in rows],
        label="unassisted survival (training envs)",
    )
    ax.legend(fontsize=8)
    ax.set_title("curriculum statistics")
    ax = axes[1, 1]
    if evals:
        x = [e["env_steps"] / 1e6 for e in evals]
        ax.plot(x, [e["fall_rate"] for e in evals], "o-", label="fall rate")
        ax.plot(x, [e["success_rate"] for e in evals], "s-", label="success rate")
        if evals[0].get("speed_cmd"):
            ax.plot(x, [e["speed_mean"] / e["speed_cmd"] for e in evals], "^-", label="speed / command")
        ax.legend(fontsize=8)
    ax.set_title("periodic unassisted evaluation")
    for a in axes.ravel():
        a.set_xlabel("env steps [M]")
        for x, stage in stage_switches(rows):
            a.axvline(next(r["env_steps"] for r in rows if r["iteration"] == x) / 1e6, color="grey", lw=0.8, ls=":")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out)


def plot_run_torques(
    run: Path,
    command: tuple[float, ...] | None = None,
    duration_s: float | None = None,
    checkpoint: str | None = None,
) -> list[Path]:
    """Roll the run's latest policy (or `checkpoint`) out once, unassisted; write plots/torques.png and
    plots/torques.json."""
    from spotter.evaluate import default_duration
    from spotter.torques import plot_torques, record_policy_torques, torque_averages
    from spotter.train.checkpoint import load_policy

    policy = load_policy(checkpoint or str(run))
    cfg = policy.config
    command = tuple(command or policy.eval_command())
    duration_s = duration_s or default_duration(policy.task)
    try:
        log = record_policy_torques(policy, policy.robot, policy.task, command, duration_s)
    except ValueError as err:
        raise SpotterError(str(err)) from None
    if len(log.time) == 0:
        raise SpotterError(f"the policy of {run} ended its episode at once: no torques to plot")
    fig = plot_torques({f"{cfg.robot.source().stem} {cfg.skill.name}": log}, run / "plots" / "torques.png", run.name)
    table = torque_averages(log, policy.robot.torque_limit) | {
        "command": list(command),
        "fell_at_s": log.fell_at,
        "checkpoint": str(checkpoint or run),
        "flight_s": float(log.airborne.sum() * (log.time[1] - log.time[0])) if len(log.time) > 1 else 0.0,
    }
    out = run / "plots" / "torques.json"
    atomic_write_text(out, json.dumps(table, indent=2))
    return [fig, out]


def plot_run(run: Path) -> list[Path]:
    rows = read_jsonl(run / "metrics.jsonl")
    if not rows:
        raise SpotterError(f"no metrics.jsonl with rows in {run}: is it a run folder?")
    evals = read_jsonl(run / "evals.jsonl")
    from spotter.config.run import recorded_tree

    threshold = recorded_tree(run).get("curriculum", {}).get("threshold", 0.10)
    title = run.name
    return [
        plot_assist_trend(rows, run / "plots" / "assist_trend.png", threshold, title),
        plot_learning_curves(rows, evals, run / "plots" / "learning_curves.png", title),
    ]
