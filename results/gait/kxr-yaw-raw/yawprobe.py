"""One 20 s episode of a walk policy at a straight command: its yaw-rate error through the environment's 0.2 s
filter (what eq. 1's yaw kernel pays at several widths) and through slower filters of the raw yaw rate.
Usage: python yawprobe.py CHECKPOINT [vx,vy,wz]"""
import sys

import numpy as np

from spotter.evaluate import unassisted_env
from spotter.rollout import policy_steps
from spotter.train.checkpoint import load_policy

lp = load_policy(sys.argv[1])
cmd = (0.15, 0.0, 0.0) if len(sys.argv) < 3 else tuple(float(x) for x in sys.argv[2].split(","))
env = unassisted_env(lp.robot, lp.task, cmd, 20.0, 1, seed=12345)
filtered, raw = [], []
for _ in policy_steps(lp, env, int(20.0 / env.dt)):
    filtered.append(float(np.asarray(env.filtered_velocity)[0, 2]))
    raw.append(float(np.asarray(env.state.yaw_rate)[0]))
yaw_end = float(np.asarray(env.state.euler)[0, 2])
e = np.array(filtered) - cmd[2]
print(f"filtered yaw-rate error: rms {np.sqrt((e**2).mean())}, mean {e.mean():.3f}")
for w in (0.5, 0.25, 0.15, 0.1):
    print(f"width {w}: kernel pays {np.exp(-4 * (e / w) ** 2).mean():.3f}; with the mean error removed "
          f"{np.exp(-4 * ((e - e.mean()) / w) ** 2).mean():.3f}")
print(f"yaw at 20 s {yaw_end:.2f}")
for tau in (0.2, 0.5, 1.0, 2.0):
    alpha, f, out = min(1.0, env.dt / tau), 0.0, []
    for r in raw:
        f += alpha * (r - f)
        out.append(f)
    out = np.array(out[50:]) - cmd[2]  # after the first second, when the filter has settled
    print(f"filter {tau} s: rms {np.sqrt((out**2).mean()):.3f}, mean {out.mean():.3f}")
