#!/usr/bin/env python
"""Evaluate a checkpoint as `spotter eval` does, but with PPO's exploration noise on its joint actions: the
policy's mean action plus SCALE x its learned std x N(0, 1), as in training. A policy that walks with the noise
and stands without it relies on the noise to walk: its gait is the exploration noise, not the policy.

    .venv/bin/python scripts/noisy_eval.py runs/RUN/checkpoints/model_1340.pt --scale 1 --episodes 8

Prints one JSON line per scale (0 is `spotter eval`'s deterministic policy).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from spotter.cli.args import command as _command  # noqa: E402  (the CLI's own VX,VY,WZ parser)


class NoisyPolicy:
    """The loaded policy's mean action plus `scale` x its std x N(0, 1) (a seeded generator)."""

    def __init__(self, loaded, scale: float, seed: int) -> None:
        import torch

        self.loaded, self.scale = loaded, scale
        self.std = loaded.model.distribution.std_param.detach().clone()  # rsl-rl's state-independent std
        self.generator = torch.Generator().manual_seed(seed)

    def __call__(self, obs):
        import torch

        mean = self.loaded(obs)
        noise = torch.randn(mean.shape, generator=self.generator, dtype=mean.dtype)
        return mean + self.scale * self.std[: mean.shape[1]] * noise


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("--scale", type=float, nargs="+", default=[0.0, 1.0], help="noise scales (default 0 1)")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--command", type=_command, help="VX,VY,WZ (default: the run's evaluation command)")
    ap.add_argument("--seed", type=int, default=12345)
    args = ap.parse_args()

    from spotter.evaluate import evaluate
    from spotter.train.checkpoint import load_policy

    loaded = load_policy(args.checkpoint)
    command = args.command or loaded.eval_command()
    for scale in args.scale:
        result = evaluate(
            NoisyPolicy(loaded, scale, args.seed), loaded.robot, loaded.task, command, args.episodes, seed=args.seed
        )
        keys = ("fall_rate", "success_rate", "speed_mean", "speed_cmd", "steps_per_s")
        print(json.dumps({"scale": scale} | {k: result[k] for k in keys if k in result}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
