"""The paper's experiments as commands (`spotter experiment NAME`, `spotter report`): each one compares or
measures, prints its table, and writes results.json, table.md and its figures into `--out/NAME/`."""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

from spotter.experiments import assist_trend, asymmetric, push, terrain, torque


@dataclass(frozen=True)
class Experiment:
    module: ModuleType  # with run(args, out) -> ExperimentResult and add_args(parser)
    help: str
    train_minutes: float  # default budget of the policy it trains when none is given


EXPERIMENTS: dict[str, Experiment] = {
    "torque": Experiment(torque, "joint torque while walking: capture-point controller against the learned policy", 40),
    "push": Experiment(push, "push recovery: survival per push direction for both controllers", 40),
    "terrain": Experiment(terrain, "walking over free-rolling pipes: falls per metre for both controllers", 40),
    "asymmetric": Experiment(asymmetric, "kxr with its left knee locked learns to walk; eval table and video", 40),
    "assist-trend": Experiment(assist_trend, "the assistive-force trend of a curriculum run (Fig. 8 and 9)", 40),
}
