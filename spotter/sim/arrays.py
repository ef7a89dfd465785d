"""Where the environment's arrays live, so that its code is written once against the Python array API standard.

The MuJoCo backend keeps every array in NumPy on the host (float64); the Warp backend keeps them in torch on Warp's
device (float32, the precision Warp simulates in), so that on a GPU the state never crosses the bus: per step only
a few counts and the trainer's logged scalars are read back. Code takes its namespace from `Arrays.xp` (or
`namespace(x)` from an array it was given) and uses only the standard's functions: `xp.concat`, `xp.where`,
`xp.clip`, `xp.acos`, ...

NumPy's own namespace is the standard since NumPy 2.0, so the NumPy path calls NumPy itself (no wrapper, the
same results bit for bit as before); torch's is array_api_compat's thin wrapper. torch is imported only where a
torch array is asked for: the deployment runner (`spotter.deploy`) runs this code without PyTorch.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import torch

Array = Any  # an array of the environment's namespace: a NumPy array, or a torch tensor on the arrays' device


def namespace(*arrays: Any) -> Any:
    """The array namespace of the arrays given: array_api_compat's torch namespace if one is a torch tensor, else
    NumPy itself (NumPy arrays, Python numbers and sequences). Called per step by the array code: the NumPy case
    returns after an isinstance check per argument."""
    for a in arrays:
        if not isinstance(a, (np.ndarray, float, int)) and type(a).__module__.split(".")[0] == "torch":
            import array_api_compat

            return array_api_compat.array_namespace(a)
    return np


def vector_norm(x: Any, axis: int) -> Any:
    """The Euclidean norm over one axis. NumPy: einsum over the last axis, several times faster than linalg.norm
    on the environment's small arrays."""
    if isinstance(x, np.ndarray):
        return np.sqrt(np.einsum("...i,...i->...", x, x)) if axis in (-1, x.ndim - 1) else np.linalg.norm(x, axis=axis)
    return namespace(x).linalg.vector_norm(x, axis=axis)


def host(x: Any) -> np.ndarray:
    """A NumPy view or copy of an array on the host (NumPy arrays pass through)."""
    return x if isinstance(x, np.ndarray) else x.detach().cpu().numpy()


@dataclass(frozen=True)
class Arrays:
    """The namespace, device and float dtype of one environment's arrays."""

    xp: Any
    device: Any  # None: NumPy on the host; else a torch.device
    float_dtype: Any
    on_numpy: bool = field(init=False)  # xp is NumPy; read in every step, so derived once, not a property

    def __post_init__(self) -> None:
        object.__setattr__(self, "on_numpy", self.xp is np)

    @staticmethod
    def numpy() -> "Arrays":
        return Arrays(np, None, np.float64)

    @staticmethod
    def tensors(device: "str | torch.device") -> "Arrays":
        import torch

        return Arrays(namespace(torch.zeros(0)), torch.device(device), torch.float32)

    def zeros(self, shape: int | tuple[int, ...], dtype: Any = None) -> Any:
        return self.xp.zeros(shape, dtype=self.float_dtype if dtype is None else dtype, device=self.device)

    def full(self, shape: int | tuple[int, ...], value: float, dtype: Any = None) -> Any:
        return self.xp.full(shape, value, dtype=self.float_dtype if dtype is None else dtype, device=self.device)

    def bools(self, shape: int | tuple[int, ...], value: bool = False) -> Any:
        return self.xp.full(shape, value, dtype=self.xp.bool, device=self.device)

    def ints(self, shape: int | tuple[int, ...]) -> Any:
        return self.xp.zeros(shape, dtype=self.xp.int64, device=self.device)

    def arange(self, n: int) -> Any:
        return self.xp.arange(n, device=self.device)

    def constant(self, values: Any) -> Any:
        """Host values (a NumPy array, list or number) as an array here: floats in the float dtype, integers as
        int64 indices, bools as masks."""
        a = np.asarray(values)
        if self.on_numpy:
            return a.astype(np.float64) if a.dtype.kind == "f" else a
        import torch

        dtype = {"f": self.float_dtype, "b": torch.bool}.get(a.dtype.kind, torch.int64)
        return torch.as_tensor(a, dtype=dtype, device=self.device)

    def copy(self, x: Any) -> Any:
        return x.copy() if self.on_numpy else x.clone()

    def nonzero(self, mask: Any) -> Any:
        """Indices where a 1-D mask is true (on a GPU this reads the count back: one sync)."""
        return np.flatnonzero(mask) if self.on_numpy else self.xp.nonzero(mask)[0]

    def from_torch(self, t: "torch.Tensor") -> Any:
        """A policy's tensor as an array here, in the float dtype."""
        if self.on_numpy:
            return t.detach().cpu().numpy().astype(np.float64)
        return t.detach().to(device=self.device, dtype=self.float_dtype)

    def to_torch(self, x: Any, dtype: "torch.dtype | None" = None, copy: bool = False) -> "torch.Tensor":
        """An array here as a torch tensor for the learner (default float32; NumPy: always a converted copy;
        torch: the array itself where the dtype matches, unless `copy`)."""
        torch, numpy_dtypes = _torch_and_numpy_dtypes()
        dtype = torch.float32 if dtype is None else dtype
        if self.on_numpy:
            return torch.from_numpy(x.astype(numpy_dtypes[dtype]))
        return x.to(dtype, copy=copy)


@functools.cache
def _torch_and_numpy_dtypes() -> tuple[Any, dict]:
    """torch (imported on first use) and the NumPy dtype of each torch dtype the environment hands over."""
    import torch

    return torch, {torch.float32: np.float32, torch.float64: np.float64, torch.int64: np.int64, torch.bool: np.bool_}


class Random:
    """The environment's random stream: NumPy's Generator on the NumPy path (the same draws, in the same order, as
    before it was wrapped), a torch.Generator on the array's device otherwise."""

    def __init__(self, arrays: Arrays, seed: int):
        self.arrays = arrays
        if arrays.on_numpy:
            self.generator = np.random.default_rng(seed)
        else:
            import torch

            self.generator = torch.Generator(device=arrays.device)
            self.generator.manual_seed(int(seed))

    def _torch(self, name: str, *args: Any, **kw: Any) -> "torch.Tensor":
        import torch

        return getattr(torch, name)(*args, generator=self.generator, device=self.arrays.device, **kw)

    def random(self, shape: tuple[int, ...]) -> Any:
        """Uniform on [0, 1)."""
        if self.arrays.on_numpy:
            return self.generator.random(shape)
        return self._torch("rand", shape, dtype=self.arrays.float_dtype)

    def standard_normal(self, shape: tuple[int, ...]) -> Any:
        if self.arrays.on_numpy:
            return self.generator.standard_normal(shape)
        return self._torch("randn", shape, dtype=self.arrays.float_dtype)

    def exponential(self, scale: float, n: int) -> Any:
        if self.arrays.on_numpy:
            return self.generator.exponential(scale, n)
        out = self.arrays.zeros(n)
        return out.exponential_(1.0 / scale, generator=self.generator)

    def integers(self, low: int, high: int, n: int) -> Any:
        """Uniform integers in [low, high)."""
        if self.arrays.on_numpy:
            return self.generator.integers(low, high, n)
        return self._torch("randint", low, high, (n,))

    def uniform(self, low: Any, high: Any, size: Any) -> Any:
        if self.arrays.on_numpy:
            return self.generator.uniform(low, high, size)
        shape = (size,) if isinstance(size, int) else tuple(size)
        return low + (high - low) * self.random(shape)

    def state_dict(self) -> Any:
        """The stream's position, for checkpoints (NumPy: its bit generator's state, as checkpoints always held)."""
        return self.generator.bit_generator.state if self.arrays.on_numpy else self.generator.get_state()

    def load_state_dict(self, state: Any) -> None:
        if self.arrays.on_numpy:
            self.generator.bit_generator.state = state
        else:
            self.generator.set_state(state)
