"""The host record: CPU, instruction sets and commit, as run folders and experiment results keep them."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from spotter.host import SIMD_FLAGS, cpu_model, device_name, host_info, host_summary, numpy_simd, simd_flags


def test_simd_flags_read_from_cpuinfo():
    assert simd_flags({"flags": "fpu sse2 fma avx2 avx512bw"}) == ["avx2", "fma"]  # avx512bw is not avx512f
    assert simd_flags({"flags": "fpu avx512f fma avx2"}) == list(SIMD_FLAGS)
    assert simd_flags({"flags": "fpu sse2"}) == []
    assert simd_flags({}) is None  # no /proc/cpuinfo: unknown, not "none"


def test_cpu_model_prefers_cpuinfo():
    assert cpu_model({"model name": "AMD EPYC"}) == "AMD EPYC"
    assert cpu_model({})  # platform's answer where the system has no cpuinfo


def test_host_info_is_json_and_names_the_commit(monkeypatch):
    monkeypatch.setenv("OPENBLAS_CORETYPE", "SkylakeX")
    info = json.loads(json.dumps(host_info()))
    assert info["openblas_coretype"] == "SkylakeX" and info["cpus"] >= 1
    assert info["mujoco"] and info["torch"] and info["numpy"]
    if (Path(__file__).parents[1] / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", info["spotter_commit"])
    assert info["cpu"] in host_summary(info) and f"MuJoCo {info['mujoco']}" in host_summary(info)


def test_device_name_keeps_a_cpu_device():
    assert device_name("cpu") == "cpu"


def _numpy_simd_in_child(**env: str) -> list[str]:
    """numpy_simd() in a fresh interpreter: NumPy reads NPY_DISABLE_CPU_FEATURES once, at import."""
    code = "import json; from spotter.host import numpy_simd; print(json.dumps(numpy_simd()))"
    out = subprocess.run(
        [sys.executable, "-c", code], env=os.environ | env, capture_output=True, text=True, check=True, timeout=60
    )
    return json.loads(out.stdout)


def test_numpy_simd_names_the_kernels_npy_disable_cpu_features_leaves():
    if numpy_simd() is None:
        pytest.skip("this NumPy does not say which SIMD targets it dispatches to")
    here = _numpy_simd_in_child()
    wide = [f for f in here if f == "X86_V4" or f.startswith("AVX512")]
    narrowed = _numpy_simd_in_child(NPY_DISABLE_CPU_FEATURES=",".join(wide) or "AVX512_SPR")
    assert narrowed == [f for f in here if f not in wide]  # what a host without AVX-512 runs
    assert host_info()["numpy_simd"] == numpy_simd()
