"""Log every call of NumPy's exp/log/power/... with a hash of its inputs and output, and the call site."""
import hashlib, sys, traceback
import numpy as np
NAMES = ["asin", "acos", "atan", "atan2", "pow", "sin", "cos", "tanh", "sqrt", "hypot", "exp", "log", "power", "log1p", "expm1", "tan", "arcsin", "arccos", "exp2", "log2", "log10", "cbrt", "sinh", "cosh", "arctan", "arcsinh", "arctanh", "float_power"]
log = []
def h(x):
    try:
        return hashlib.md5(np.ascontiguousarray(x).tobytes()).hexdigest()[:10]
    except Exception:
        return "?"
def wrap(name, f):
    def g(*args, **kw):
        out = f(*args, **kw)
        site = [fr for fr in traceback.extract_stack(limit=4)[:-1] if "trace.py" not in fr.filename][-1]
        log.append((name, f"{site.filename.split('/')[-1]}:{site.lineno}", h(args[0]), h(out)))
        return out
    return g
for n in NAMES:
    setattr(np, n, wrap(n, getattr(np, n)))
import torch
from spotter.config.run import resolve_run
from spotter.train.trainer import build_env
from dataclasses import replace
cfg = resolve_run(sys.argv[1])
cfg = replace(cfg, env=replace(cfg.env, num_envs=64))
env = build_env(cfg, training=True)
g = torch.Generator().manual_seed(0)
states = []
for _ in range(200):
    obs, rew, done, extras = env.step(0.5 * torch.randn(env.num_envs, env.num_actions, generator=g))
    states.append((h(np.asarray(env.sim.qpos)), h(rew.numpy()), h(obs["policy"].numpy())))
with open(sys.argv[2] + ".states", "w") as f:
    for row in states: f.write(" ".join(row) + "\n")
with open(sys.argv[2], "w") as f:
    for row in log: f.write(" ".join(row) + "\n")
print(len(log), "calls")
