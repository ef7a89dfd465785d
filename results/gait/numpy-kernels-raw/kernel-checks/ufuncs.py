import hashlib, sys
import numpy as np
rng = np.random.default_rng(0)
x64 = rng.normal(size=100003) * 3
x32 = x64.astype(np.float32)
out = {}
for name in ["exp", "log1p", "sin", "cos", "tan", "tanh", "arctan2", "arcsin", "sqrt", "log", "expm1", "power", "square", "abs"]:
    f = getattr(np, name)
    for tag, x in (("f64", x64), ("f32", x32)):
        if name == "arctan2": y = f(x, x[::-1])
        elif name == "arcsin": y = f(np.clip(x / 10, -1, 1))
        elif name in ("sqrt", "log"): y = f(np.abs(x) + 0.1)
        elif name == "power": y = f(np.abs(x), 2.3)
        else: y = f(x)
        out[f"{name}.{tag}"] = hashlib.md5(np.ascontiguousarray(y).tobytes()).hexdigest()[:8]
for tag, x in (("f64", x64), ("f32", x32)):
    out[f"sum.{tag}"] = repr(np.sum(x)); out[f"sum_axis.{tag}"] = hashlib.md5(np.sum(x[:100000].reshape(1000, 100), axis=1).tobytes()).hexdigest()[:8]
    out[f"dot.{tag}"] = repr(np.dot(x, x)); out[f"norm.{tag}"] = hashlib.md5(np.linalg.norm(x[:99999].reshape(-1, 3), axis=1).tobytes()).hexdigest()[:8]
    out[f"mean.{tag}"] = repr(np.mean(x))
for k, v in out.items(): print(k, v)
