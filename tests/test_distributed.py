"""Data-parallel training over processes (torchrun, gloo on the CPU here): every process steps its own
environments, the gradients are averaged so the networks stay identical, and process 0 alone writes the run."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = """
import os, sys
from spotter.config.run import resolve_run
from spotter.train.trainer import Trainer, run_trainer

cfg = resolve_run("walk/kxr", sets=("env.num_envs=4", "env.nthread=1", "eval.every=0"), budget={"iterations": 2})
trainer = Trainer(cfg, sys.argv[1], quiet=True)
run_trainer(trainer)
params = sum(float(p.double().sum()) for p in trainer.alg.get_policy().parameters())
obs = float(trainer.env.get_observations()["policy"].double().sum())
# a file per process: two processes' lines on one stdout pipe can interleave
with open(f"{sys.argv[2]}/rank{os.environ['RANK']}.txt", "w") as out:
    out.write(f"{params!r} {obs!r}")
"""


@pytest.mark.slow
def test_two_processes_keep_one_policy_and_one_run_folder(tmp_path):
    torchrun = shutil.which("torchrun", path=str(Path(sys.executable).parent))
    if torchrun is None:
        pytest.skip("torchrun is not installed beside this Python")
    script = tmp_path / "train2.py"
    script.write_text(SCRIPT)
    run = tmp_path / "run"
    cmd = [torchrun, "--nproc_per_node", "2", "--master_port", "29517", str(script), str(run), str(tmp_path)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    ranks = {}
    for result in tmp_path.glob("rank*.txt"):
        params, obs = result.read_text().split()
        ranks[int(result.stem.removeprefix("rank"))] = (float(params), float(obs))
    assert sorted(ranks) == [0, 1]
    assert ranks[0][0] == ranks[1][0]  # the same networks after two averaged updates
    assert ranks[0][1] != ranks[1][1]  # from different environments
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [1, 2]  # written once, by process 0
    assert rows[-1]["env_steps"] == 2 * 24 * 4 * 2  # samples of both processes
    assert (run / "config.toml").is_file() and (run / "summary.json").is_file()
