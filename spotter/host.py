"""The machine a command runs on, as run folders, experiment results and benchmarks record it.

A run's outcome depends on more than its seed and code: NumPy picks its SIMD kernels by CPU at import, and its
AVX-512 kernels round differently from its AVX2 ones (`walk/kxr`'s seeds parted between hosts with and without
AVX-512 through its PD prior's `atan2` until the prior took the heading from the quaternion;
`NPY_DISABLE_CPU_FEATURES=X86_V4,AVX512_ICL` on an AVX-512 host repeats the other kind's run to the digit;
PyTorch's dispatch changes nothing), and NumPy takes its linear algebra kernels from OpenBLAS by CPU (the
capture-point controller's walks over rolling pipes change with them). Measured: docs/results.md.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

# the instruction-set extensions whose presence changes float results (vector widths, fused multiply-add)
SIMD_FLAGS = ("avx2", "fma", "avx512f")


def _cpuinfo() -> dict[str, str]:
    """The first processor's fields of /proc/cpuinfo ({} where there is none, as on macOS)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    fields = {}
    for line in text.split("\n\n", 1)[0].splitlines():
        key, sep, value = line.partition(":")
        if sep:
            fields[key.strip()] = value.strip()
    return fields


def cpu_model(cpuinfo: dict[str, str] | None = None) -> str:
    info = _cpuinfo() if cpuinfo is None else cpuinfo
    return info.get("model name") or platform.processor() or platform.machine()


def simd_flags(cpuinfo: dict[str, str] | None = None) -> list[str] | None:
    """Which of `SIMD_FLAGS` the CPU has, or None where the system does not say."""
    info = _cpuinfo() if cpuinfo is None else cpuinfo
    if "flags" not in info:
        return None
    have = set(info["flags"].split())
    return [f for f in SIMD_FLAGS if f in have]


def numpy_simd() -> list[str] | None:
    """The SIMD targets NumPy dispatches to in this process (after `NPY_DISABLE_CPU_FEATURES`), baseline first, or
    None where this NumPy does not say (the names live in a private module)."""
    try:
        from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    except ImportError:
        return None
    return list(__cpu_baseline__) + [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]


def torch_cpu_capability() -> str | None:
    """PyTorch's CPU kernel set ('AVX512', 'AVX2', ...; `ATEN_CPU_CAPABILITY` lowers it), None unless torch is
    loaded already (a host record does not import it)."""
    torch = sys.modules.get("torch")
    if torch is None:
        return None
    try:
        return torch.backends.cpu.get_cpu_capability()
    except AttributeError:
        return None


def source_commit() -> str | None:
    """The git commit Spotter's code runs at ('-dirty' with uncommitted changes), or None outside a checkout."""
    root = Path(__file__).resolve().parents[1]
    if not (root / "pyproject.toml").is_file():  # installed, not a checkout: a git repo around it is someone else's
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty", "--abbrev=40"],
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else None


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def host_info() -> dict:
    """The machine, its software and Spotter's commit, as one JSON-ready dict."""
    info = _cpuinfo()
    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "cpu": cpu_model(info),
        "cpus": os.cpu_count(),
        "simd": simd_flags(info),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "mujoco": _version("mujoco"),
        "torch": _version("torch"),
        "numpy_simd": numpy_simd(),
        "torch_cpu_capability": torch_cpu_capability(),
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "spotter_commit": source_commit(),
    }


def device_name(device: str) -> str:
    """The name of a torch device's hardware ('cuda:0' -> the GPU's model), the device itself otherwise."""
    if device.startswith("cuda"):
        import torch

        return f"{device} ({torch.cuda.get_device_name(device)})"
    return device


def host_summary(info: dict | None = None) -> str:
    """One line for a terminal: CPU, cores, instruction sets, Python and the physics."""
    h = host_info() if info is None else info
    simd = "?" if h["simd"] is None else (" ".join(h["simd"]) or "none of " + "/".join(SIMD_FLAGS))
    numpy_kernels = "" if not h.get("numpy_simd") else f" ({h['numpy_simd'][-1]} kernels)"
    return (
        f"{h['cpu']} ({h['machine']}; {simd}), Python {h['python']}, MuJoCo {h['mujoco']}, "
        f"NumPy {h['numpy']}{numpy_kernels}, torch {h['torch']}"
    )
