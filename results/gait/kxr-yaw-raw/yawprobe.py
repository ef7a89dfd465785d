"""Filtered yaw-rate error of a walk policy at a straight command: what eq. 1's yaw kernel pays at several widths."""
import sys
import numpy as np
from spotter.evaluate import unassisted_env
from spotter.rollout import policy_steps
from spotter.train.checkpoint import load_policy

lp = load_policy(sys.argv[1])
cmd = (0.15, 0.0, 0.0) if len(sys.argv) < 3 else tuple(float(x) for x in sys.argv[2].split(","))
env = unassisted_env(lp.robot, lp.task, cmd, 20.0, 8, seed=12345)
errs, yaw = [], []
for k, done, extras in policy_steps(lp, env, int(20.0 / env.dt)):
    errs.append(np.asarray(env.filtered_velocity[:, 2]) - cmd[2])
    yaw.append(np.asarray(env.state.euler[:, 2]))
e = np.array(errs)
print("filtered yaw-rate error: rms", np.sqrt((e**2).mean()), "mean per episode", e.mean(0).round(3))
for w in (0.5, 0.25, 0.15, 0.1):
    print(f"width {w}: kernel pays {np.exp(-4 * (e / w) ** 2).mean():.3f}; with the mean error removed "
          f"{np.exp(-4 * ((e - e.mean(0)) / w) ** 2).mean():.3f}")
print("yaw at 20 s", np.array(yaw)[-1].round(2))
raw = []
env = unassisted_env(lp.robot, lp.task, cmd, 20.0, 1, seed=12345)
for k, done, extras in policy_steps(lp, env, int(20.0 / env.dt)):
    raw.append(float(np.asarray(env.state.yaw_rate)[0]))
raw = np.array(raw)
for tau in (0.2, 0.5, 1.0, 2.0):
    a, f, out = min(1.0, env.dt / tau), 0.0, []
    for r in raw:
        f += a * (r - f); out.append(f)
    out = np.array(out[50:]) - cmd[2]
    print(f"filter {tau} s: rms {np.sqrt((out**2).mean()):.3f}, mean {out.mean():.3f}")
