"""Whether two checkpoints hold the same networks: every actor and critic tensor equal, bit for bit.

    .venv/bin/python results/gait/fresh-clone-1f55cca-raw/same_weights.py A.pt B.pt
"""
import sys

import torch

a, b = (torch.load(path, map_location="cpu", weights_only=False) for path in sys.argv[1:3])
differing = [
    f"{part}.{name}"
    for part in ("actor_state_dict", "critic_state_dict")
    for name, tensor in a[part].items()
    if not (tensor.shape == b[part][name].shape and torch.equal(tensor, b[part][name]))
]
print("iterations", a["iter"], b["iter"], "NOT equal: " + ", ".join(differing) if differing else "every actor and critic weight equal")
