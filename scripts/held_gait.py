#!/usr/bin/env python
"""What a policy does held by its spotter, and alone: the same checkpoint rolled out twice at a fixed command,
once with the assistance at full cap in every environment (as in Stage 1) and once without (as `spotter eval`).

    .venv/bin/python scripts/held_gait.py runs/NAME/checkpoints/model_240.pt [--seconds 5] [--command 0.15,0,0]

Prints, for each, the falls, the mean torso tilt and pitch [deg], the spotter's vertical and forward force over
m g (sum of the two points), the forward speed [m/s] and the torso height over its home height, averaged over the
steps of the environments still up. A policy that "walks" only while held shows it here: its unassisted speed is
that of falling forward, its held speed what it walks with the help.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np


def rollout(policy, cfg, robot, held: bool, command: tuple[float, ...], seconds: float, envs: int) -> dict:
    from spotter.rollout import policy_steps
    from spotter.train.trainer import build_env

    mode = cfg.assist.mode if held else "none"
    env = build_env(
        replace(cfg, env=replace(cfg.env, num_envs=envs, nthread=1), assist=replace(cfg.assist, mode=mode)), robot
    )
    if held:
        env.apply_curriculum(level=1.0, unassisted_share=0.0, penalty=0.0)
    up = np.ones(envs, dtype=bool)
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("tilt", "pitch", "lift", "push", "speed", "height")}

    def hold_command(k: int) -> None:
        env.command[:] = command

    # unheld, the env takes the joint actions only (policy_steps passes its num_actions): the assist outputs go nowhere
    for _, _, extras in policy_steps(policy, env, int(round(seconds / env.dt)), before_step=hold_command):
        up &= ~extras["fallen"]
        s, w = env.state, env.scale.weight
        rows["tilt"].append(np.degrees(np.arccos(np.clip(s.up_z[up], -1.0, 1.0))))
        rows["pitch"].append(np.degrees(s.euler[up, 1]))
        rows["lift"].append(env.assist_force[up, :, 2].sum(axis=1) / w)
        rows["push"].append(env.assist_force[up, :, 0].sum(axis=1) / w)
        rows["speed"].append(s.base_linvel_heading[up, 0])
        rows["height"].append(s.torso_pos[up, 2] / env.home_torso_z)
    means = {k: float(np.mean(np.concatenate(v))) if sum(map(len, v)) else float("nan") for k, v in rows.items()}
    return {"held": held, "falls": int(envs - up.sum()), "episodes": envs, **means}


def main() -> None:
    from spotter.train.checkpoint import load_policy

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint", help="a checkpoint file or a run folder (its latest)")
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--command", help="fixed command, e.g. 0.15,0,0 (default: the run's evaluation command)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    args = p.parse_args()
    loaded = load_policy(args.checkpoint)
    command = tuple(float(x) for x in args.command.split(",")) if args.command else loaded.eval_command()
    kinds = (True, False) if loaded.config.assist.mode != "none" else (False,)
    results = [rollout(loaded, loaded.config, loaded.robot, h, command, args.seconds, args.envs) for h in kinds]
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print("| rollout | falls | tilt [deg] | pitch [deg] | lift / m g | push / m g | speed [m/s] | height |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        print(
            f"| {'held' if r['held'] else 'alone'} | {r['falls']}/{r['episodes']} | {r['tilt']:.1f} | {r['pitch']:.1f} "
            f"| {r['lift']:.2f} | {r['push']:.3f} | {r['speed']:.3f} | {r['height']:.2f} |"
        )


if __name__ == "__main__":
    main()
