"""The paper's experiments as commands (`spotter experiment NAME`, `spotter report`): each one compares or
measures, prints its table, and writes results.json, table.md and its figures into `--out/NAME/`."""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

from spotter.experiments import assist_trend, asymmetric, friction, push, terrain, torque


@dataclass(frozen=True)
class Experiment:
    module: ModuleType  # with a Settings dataclass and run(settings, out) -> ExperimentResult
    help: str


EXPERIMENTS: dict[str, Experiment] = {
    "torque": Experiment(torque, "joint torque while walking: capture-point controller against the learned policy"),
    "push": Experiment(push, "push recovery: survival per push direction for both controllers"),
    "terrain": Experiment(terrain, "walking over free-rolling pipes: falls per metre for both controllers"),
    "friction": Experiment(friction, "walking at other sole frictions on flat ground: falls, distance, slip"),
    "asymmetric": Experiment(asymmetric, "kxr with its left knee locked learns to walk; eval table and video"),
    "assist-trend": Experiment(assist_trend, "the assistive-force trend of a curriculum run (Fig. 8 and 9)"),
}
