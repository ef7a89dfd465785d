"""Data-parallel training over processes (`torchrun --nproc_per_node N -m spotter.cli train ...`): every process
steps its own environments (on its own GPU with the Warp backend), rsl-rl-lib's PPO averages the gradients across
them (its `multi_gpu` configuration), and the curriculum sees the statistics averaged over all processes, so every
process takes the same stage decisions. Process 0 alone writes the run folder, evaluates and prints.

The process group is gloo: the statistics' and stop decisions' tensors are CPU tensors, and gloo also all-reduces
PPO's gradients where the learner is (with the Warp backend on `cuda:LOCAL_RANK`, the learner works on that GPU,
where its environment's tensors are; gloo reduces CUDA tensors through the host).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields

import torch

from spotter.assist.curriculum import IterationStats


@dataclass(frozen=True)
class Processes:
    world_size: int = 1
    rank: int = 0
    local_rank: int = 0

    @staticmethod
    def from_env() -> "Processes":
        """What torchrun set (WORLD_SIZE, RANK, LOCAL_RANK); one process without it."""
        return Processes(
            int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0"))
        )

    @property
    def distributed(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def start(self) -> None:
        """Join the process group (once per process)."""
        if self.distributed and not torch.distributed.is_initialized():
            # gloo: it reduces the CPU statistics and the learner's gradients, on the CPU or a GPU
            torch.distributed.init_process_group(backend="gloo", rank=self.rank, world_size=self.world_size)

    def ppo_config(self) -> dict | None:
        """rsl-rl-lib's `multi_gpu` entry: its PPO all-reduces the gradients and the KL with it."""
        if not self.distributed:
            return None
        return {"global_rank": self.rank, "local_rank": self.local_rank, "world_size": self.world_size}

    def mean_stats(self, st: IterationStats) -> IterationStats:
        """The iteration's statistics averaged over the processes (a group none of a process's environments
        belonged to, None there, counts only where it was measured)."""
        if not self.distributed:
            return st
        names = [f.name for f in fields(IterationStats)]
        values, present = [], []
        for name in names:
            v = getattr(st, name)
            items = list(v) if isinstance(v, tuple) else [v]
            values += [0.0 if x is None else float(x) for x in items]
            present += [0.0 if x is None else 1.0 for x in items]
        packed = torch.tensor([values, present], dtype=torch.float64)
        torch.distributed.all_reduce(packed, op=torch.distributed.ReduceOp.SUM)
        sums, counts = packed[0].tolist(), packed[1].tolist()
        means = [s / c if c > 0 else None for s, c in zip(sums, counts)]
        out, k = {}, 0
        for name in names:
            if isinstance(getattr(st, name), tuple):
                n = len(getattr(st, name))
                out[name], k = tuple(means[k : k + n]), k + n
            else:
                out[name], k = means[k], k + 1
        return IterationStats(**out)

    def share(self, value):
        """Process 0's value for everyone (a run folder's name with its timestamp)."""
        if not self.distributed:
            return value
        box = [value]
        torch.distributed.broadcast_object_list(box, src=0)
        return box[0]

    def agree(self, flag: bool) -> bool:
        """Process 0's decision for everyone (stop now?): a budget by wall time ends every process together."""
        if not self.distributed:
            return flag
        t = torch.tensor([1.0 if flag else 0.0])
        torch.distributed.broadcast(t, src=0)
        return bool(t.item())

    def finish(self) -> None:
        if self.distributed and torch.distributed.is_initialized():
            torch.distributed.destroy_process_group()
