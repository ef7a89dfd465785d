"""Trace a jump policy's leg targets after landing: dominant frequency, step change, sign-flip share."""
import sys, numpy as np
from spotter.train.checkpoint import load_policy
from spotter.evaluate import unassisted_env, default_duration
from spotter.rollout import policy_steps

policy = load_policy(sys.argv[1])
robot, task = policy.robot, policy.task
env = unassisted_env(robot, task, tuple(policy.eval_command()), 6.0, seed=0)
legs = np.asarray(robot.leg_mask, bool)
T, tq, air = [], [], []
for k, done, ex in policy_steps(policy, env, int(6.0 / env.dt)):
    if done[0]: break
    T.append(np.asarray(env.policy_target[0])[legs].copy()); tq.append(np.asarray(env.state.torque[0])[legs].copy())
    air.append(bool(env.flight.airborne[0]))
T, tq, air = np.array(T), np.array(tq), np.array(air)
first = np.argmax(air) if air.any() else 0
land = first + np.argmin(air[first:]) if air.any() else 0  # the first landing
x = T[land + 25:]  # half a second after the first landing on
d = np.diff(x, axis=0)
flips = (np.sign(d[1:]) * np.sign(d[:-1]) < 0).mean()
xx = x - x.mean(0); p = (np.abs(np.fft.rfft(xx, axis=0)) ** 2).sum(1); f = np.fft.rfftfreq(len(x), env.dt)
print(f"dt {env.dt:.3f} s; {len(x)} steps after landing; mean |step change| {np.abs(d).mean():.4f} rad, sign flips {flips:.2f}; "
      f"peak {f[1:][p[1:].argmax()]:.1f} Hz; torque std/limit-free {tq[land+25:].std(0).mean():.0f} N m")
