"""assist-trend: the assistive force of a curriculum run over its training (the seed's Fig. 8 and 9): both
forces as shares of the weight, the 10 % line and the stage switches, and a table of the force at each stage's
start and end and where each force first fell under the threshold."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from spotter.errors import SpotterError
from spotter.config.tree import checked
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for


@dataclass
class Settings(ExperimentSetup):
    run: str | None = checked(
        None, help="a curriculum run folder (default: train --robot's --skill with the curriculum)"
    )
    robot: str = checked("jaxon", help="the robot to train when no --run is given (default jaxon)")
    skill: str = checked("walk", help="skill to train when no --run is given (default walk)")


FIELDS = (
    "iteration",
    "env_steps",
    "Curriculum/stage",
    "Curriculum/assist_left_over_mg",
    "Curriculum/assist_right_over_mg",
    "Curriculum/level",
    "Curriculum/penalty_k_T",
)


def curriculum_rows(run: Path) -> list[dict]:
    """The curriculum columns of a run's metrics.jsonl (or of its trimmed copy curriculum.jsonl)."""
    from spotter.plot import read_jsonl

    rows = read_jsonl(run / "metrics.jsonl") or read_jsonl(run / "curriculum.jsonl")
    if not rows:
        raise SpotterError(f"no metrics.jsonl or curriculum.jsonl in {run}")
    return [{k: r[k] for k in FIELDS if k in r} for r in rows]


def stage_table(rows: list[dict], threshold: float) -> list[list]:
    out = []
    for stage in (1, 2, 3):
        sel = [r for r in rows if int(r["Curriculum/stage"]) == stage]
        if not sel:
            out.append([stage, None, None, None, None, None])
            continue
        first, last = sel[0], sel[-1]
        under = next(
            (
                r["iteration"]
                for r in sel
                if max(r["Curriculum/assist_left_over_mg"], r["Curriculum/assist_right_over_mg"]) < threshold
            ),
            None,
        )
        out.append(
            [
                stage,
                f"{first['iteration']}-{last['iteration']}",
                f"{first['Curriculum/assist_left_over_mg']:.3f} / {first['Curriculum/assist_right_over_mg']:.3f}",
                f"{last['Curriculum/assist_left_over_mg']:.3f} / {last['Curriculum/assist_right_over_mg']:.3f}",
                under,
                last["env_steps"],
            ]
        )
    return out


def run(settings: Settings, out: Path) -> ExperimentResult:
    from spotter.plot import plot_assist_trend

    if settings.run:
        run_dir = Path(settings.run)
    else:
        run_dir = policy_for(settings, skill=settings.skill, policy=None).parent.parent
    rows = curriculum_rows(run_dir)
    from spotter.config.run import recorded_tree

    threshold = recorded_tree(run_dir).get("curriculum", {}).get("threshold", 0.10)
    figure = plot_assist_trend(rows, out / "assist_trend.png", threshold, f"Assistive force: {run_dir.name}")
    return ExperimentResult(
        name="assist-trend",
        title=f"Assistive-force trend of {run_dir.name}",
        columns=[
            "stage",
            "iterations",
            "force / mg at start (left / right)",
            "at end",
            f"first under {threshold:.0%}",
            "env steps at end",
        ],
        rows=stage_table(rows, threshold),
        notes=[f"run: {run_dir}; forces are the batch means of each assist point's force over m g."],
        figures=[figure.name],
        data={"run": str(run_dir), "threshold": threshold},
    )
