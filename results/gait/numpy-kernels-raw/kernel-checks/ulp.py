import sys, numpy as np
rng = np.random.default_rng(0)
x = rng.normal(size=1_000_000) * 3
np.save(sys.argv[1], np.stack([np.exp(x), np.log(np.abs(x) + 0.1), np.power(np.abs(x), 2.3), np.sin(x), np.tanh(x)]))
